//! Times a model file on the scenes written by `bench/compare_pytorch.py`, with T worker threads
//! each answering one scene per `predict` call (as the server's workers do), and prints one JSON
//! line: scenes per second over all threads and per-call latency percentiles.
//!
//! `sgan-compare MODEL SCENES.json THREADS SECONDS [fast|candle]`

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use neurosym_nets::fast::InferenceBackend;
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::predictor::{PredictOptions, PreparedScene};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    neurosym_nets::default_single_threaded_math();
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        return Err("usage: sgan-compare MODEL SCENES.json THREADS SECONDS [fast|candle]".into());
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
    println!(
        "{}",
        serde_json::json!({
            "backend": format!("{backend:?}").to_lowercase(),
            "threads": threads,
            "calls": lat.len(),
            "scenes_per_s": lat.len() as f64 / wall,
            "p50_us": pct(0.5),
            "p99_us": pct(0.99),
        })
    );
    Ok(())
}
