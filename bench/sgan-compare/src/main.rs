//! Times a model file on the scenes written by `bench/compare_pytorch.py`, with T worker threads
//! each answering one scene per `predict` call (as the server's workers do), and prints one JSON
//! line: scenes per second over all threads and per-call latency percentiles.
//!
//! `sgan-compare MODEL SCENES.json THREADS SECONDS [fast|candle] [sgan|neurosym]`
//!
//! With the last argument, the line also gives the fast path's FLOPs per scene of the first scene
//! (`neurosym_nets::fast::flops_per_scene` for `SganConfig::sgan_20vp_20()` or
//! `SganConfig::neurosym()`, the configurations of the released SGAN-20VP-20 and of the shipped
//! default) and the achieved GFLOP/s.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use neurosym_nets::fast::{InferenceBackend, flops_per_scene};
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::predictor::{PredictOptions, PreparedScene};
use neurosym_nets::sgan::SganConfig;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    neurosym_nets::default_single_threaded_math();
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        return Err(
            "usage: sgan-compare MODEL SCENES.json THREADS SECONDS [fast|candle] [sgan|neurosym]"
                .into(),
        );
    }
    let backend: InferenceBackend = args.get(5).map(String::as_str).unwrap_or("fast").parse()?;
    let threads: usize = args[3].parse()?;
    let seconds: f64 = args[4].parse()?;
    let model = predictor_from_bytes_with("compare", &std::fs::read(&args[1])?, backend)?;
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[2])?)?;
    let k = doc["samples"].as_u64().ok_or("samples")? as usize;
    let horizon = doc["horizon"].as_u64().ok_or("horizon")? as usize;
    let obs_len = doc["obs_len"].as_u64().ok_or("obs_len")? as usize;
    let mut scenes = Vec::new();
    for s in doc["scenes"].as_array().ok_or("scenes")? {
        // [t][agent][xy]
        let frames = s.as_array().ok_or("scene")?;
        let p = frames[0].as_array().ok_or("frame")?.len();
        let mut positions = Vec::with_capacity(obs_len * p);
        for f in frames {
            for a in f.as_array().ok_or("frame")? {
                positions.push([a[0].as_f64().ok_or("x")?, a[1].as_f64().ok_or("y")?]);
            }
        }
        scenes.push(PreparedScene {
            obs_len,
            num_agents: p,
            positions,
            static_objects: Vec::new(),
        });
    }
    let scenes = Arc::new(scenes);
    let stop = Arc::new(AtomicBool::new(false));
    let start = Instant::now();
    let handles: Vec<_> = (0..threads)
        .map(|w| {
            let (model, scenes, stop) = (model.clone(), scenes.clone(), stop.clone());
            std::thread::spawn(move || -> Vec<Duration> {
                let mut lat = Vec::new();
                let mut i = w;
                while !stop.load(Ordering::Relaxed) {
                    let s = &scenes[i % scenes.len()];
                    let t0 = Instant::now();
                    let out = model.predict(
                        s,
                        PredictOptions {
                            samples: k,
                            horizon,
                            seed: i as u64,
                        },
                    );
                    lat.push(t0.elapsed());
                    std::hint::black_box(out.ok());
                    i += threads;
                }
                lat
            })
        })
        .collect();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    stop.store(true, Ordering::Relaxed);
    let mut lat: Vec<Duration> = Vec::new();
    for h in handles {
        lat.extend(h.join().map_err(|_| "worker panicked")?);
    }
    let wall = start.elapsed().as_secs_f64();
    lat.sort();
    let pct = |q: f64| lat[((lat.len() - 1) as f64 * q) as usize].as_secs_f64() * 1e6;
    let scenes_per_s = lat.len() as f64 / wall;
    let mut line = serde_json::json!({
        "backend": format!("{backend:?}").to_lowercase(),
        "threads": threads,
        "calls": lat.len(),
        "scenes_per_s": scenes_per_s,
        "p50_us": pct(0.5),
        "p99_us": pct(0.99),
    });
    if let Some(family) = args.get(6) {
        let cfg = match family.as_str() {
            "sgan" => SganConfig::sgan_20vp_20(),
            "neurosym" => SganConfig::neurosym(),
            other => return Err(format!("unknown configuration {other:?}").into()),
        };
        let flops = flops_per_scene(&cfg, scenes[0].num_agents, k).flops as f64;
        line["mflop_per_scene"] = (flops / 1e6).into();
        line["gflop_per_s"] = (flops * scenes_per_s / 1e9).into();
    }
    println!("{line}");
    Ok(())
}
