//! Predictor forward through the `Predictor` trait (what the server calls): one scene of
//! N ∈ {1, 5, 10, 20, 50} agents, K = 20 samples, horizon 12, for `cv`, SGAN-20VP-20 (the released
//! zara1_12 weights) and NeuroSyM-SGAN (`models/default.safetensors`), each on the candle forward
//! and on the fast path; a server-style batch of 32 ten-agent scenes; and the arithmetic floor of
//! this machine (an FMA loop and a 256³ gemm with the fast kernels, a 256³ candle matmul).
//!
//! For the SGAN family the reported throughput ("elem/s") is FLOP/s of the fast path's arithmetic
//! (`neurosym_nets::fast::flops_per_scene`), for both backends, so the two rows compare directly.
//!
//! The `crowd` group is the crowd curve of the fast path alone: N ∈ {1, 10, 30, 100, 256, 512}
//! agents × K = 20 samples and M = 200 draws (the modes' default), SGAN-20VP-20 and the default;
//! from N = 100 also the same scene split over two threads (`predict_batch_wide`, `…/wide2`).
//!
//! `RAYON_NUM_THREADS=1 cargo bench -p neurosym-nets --bench predictor`

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use candle_core::{Device, Tensor};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use neurosym_nets::fast::{InferenceBackend, flops_per_scene, simd};
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::predictor::{CvPredictor, PredictJob, PredictOptions, Predictor, PreparedScene};
use neurosym_nets::sgan::SganConfig;

const SIZES: [usize; 5] = [1, 5, 10, 20, 50];
const K: usize = 20;
const HORIZON: usize = 12;

/// Walkers on slightly curved lines, spread over a 20 m square (deterministic).
fn scene(p: usize, obs_len: usize) -> PreparedScene {
    let mut positions = Vec::with_capacity(obs_len * p);
    for t in 0..obs_len {
        let t = t as f64;
        for a in 0..p {
            let a_f = a as f64;
            let (x0, y0) = ((a_f * 3.7) % 20.0 - 10.0, (a_f * 5.3) % 20.0 - 10.0);
            let (vx, vy) = (0.5 * (a_f * 0.9).cos(), 0.5 * (a_f * 0.9).sin());
            positions.push([x0 + vx * t + 0.01 * t * t, y0 + vy * t]);
        }
    }
    PreparedScene {
        obs_len,
        num_agents: p,
        positions,
        static_objects: Vec::new(),
    }
}

fn options(seed: u64) -> PredictOptions {
    PredictOptions {
        samples: K,
        horizon: HORIZON,
        seed,
    }
}

fn load(path: &Path, backend: InferenceBackend) -> Arc<dyn Predictor> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    predictor_from_bytes_with("bench", &bytes, backend)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// (label, predictor, FLOP config): cv, then SGAN and NeuroSyM-SGAN on both backends.
fn predictors() -> Vec<(String, Arc<dyn Predictor>, Option<SganConfig>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sgan = neurosym_core::dataset::data_root(None)
        .join(neurosym_core::dataset::SGAN_RELEASED_DIR)
        .join("sgan-20vp-20/zara1_12.safetensors");
    let neurosym = root.join("../../models/default.safetensors");
    let mut out: Vec<(String, Arc<dyn Predictor>, Option<SganConfig>)> = vec![(
        "cv".into(),
        Arc::new(CvPredictor::new(0.4, 8, HORIZON)),
        None,
    )];
    for (label, path, cfg) in [
        ("sgan", &sgan, SganConfig::sgan_20vp_20()),
        ("neurosym-sgan", &neurosym, SganConfig::neurosym()),
    ] {
        for (b, backend) in [
            ("candle", InferenceBackend::Candle),
            ("fast", InferenceBackend::Fast),
        ] {
            out.push((
                format!("{label}/{b}"),
                load(path, backend),
                Some(cfg.clone()),
            ));
        }
    }
    out
}

fn bench_forward(c: &mut Criterion) {
    eprintln!("fast kernels: {}", simd::level().name());
    let preds = predictors();
    let mut g = c.benchmark_group("forward_k20_h12");
    for &p in &SIZES {
        let s = scene(p, 8);
        for (label, pred, cfg) in &preds {
            match cfg {
                Some(cfg) => {
                    let f = flops_per_scene(cfg, p, K);
                    g.throughput(Throughput::Elements(f.flops));
                }
                None => {
                    g.throughput(Throughput::Elements(1));
                }
            }
            g.bench_with_input(BenchmarkId::new(label.as_str(), p), &s, |b, s| {
                b.iter(|| pred.predict(black_box(s), options(7)).expect("forward"))
            });
        }
    }
    g.finish();

    // A server-style batch: 32 concurrent queries of 10 agents in one predict_batch.
    let scenes: Vec<PreparedScene> = (0..32).map(|i| scene(10 + i % 2, 8)).collect();
    let jobs = PredictJob::for_scenes(&scenes, |i| options(i as u64));
    let mut g = c.benchmark_group("batch32_scenes");
    g.throughput(Throughput::Elements(jobs.len() as u64));
    for (label, pred, _) in &preds {
        g.bench_function(label.as_str(), |b| {
            b.iter(|| pred.predict_batch(black_box(&jobs)).expect("batch"))
        });
    }
    g.finish();
}

/// The crowd curve: one scene of N agents, K = 20 and M = 200 samples, fast path only.
fn bench_crowd(c: &mut Criterion) {
    let preds: Vec<_> = predictors()
        .into_iter()
        .filter(|(label, _, _)| label.ends_with("/fast"))
        .collect();
    let mut g = c.benchmark_group("crowd");
    for samples in [K, 200] {
        for p in [1, 10, 30, 100, 256, 512] {
            let s = scene(p, 8);
            for (label, pred, cfg) in &preds {
                let cfg = cfg.as_ref().expect("SGAN family");
                g.throughput(Throughput::Elements(flops_per_scene(cfg, p, samples).flops));
                let id = BenchmarkId::new(format!("{label}/k{samples}"), p);
                let opts = PredictOptions {
                    samples,
                    ..options(7)
                };
                g.bench_with_input(id, &s, |b, s| {
                    b.iter(|| pred.predict(black_box(s), opts).expect("forward"))
                });
                if p >= 100 {
                    // the same scene split over two threads (`predict_batch_wide`)
                    let id = BenchmarkId::new(format!("{label}/k{samples}/wide2"), p);
                    g.bench_with_input(id, &s, |b, s| {
                        let job = [PredictJob {
                            scene: s,
                            options: opts,
                        }];
                        b.iter(|| {
                            pred.predict_batch_wide(black_box(&job), 2)
                                .expect("forward")
                        })
                    });
                }
            }
        }
    }
    g.finish();
}

fn bench_floor(c: &mut Criterion) {
    let mut g = c.benchmark_group("floor");
    let iters = 100_000;
    g.throughput(Throughput::Elements(
        (iters * simd::fma_probe_flops_per_iter()) as u64,
    ));
    g.bench_function(format!("fma_loop/{}", simd::level().name()), |b| {
        b.iter(|| simd::fma_probe(black_box(iters), 1.0))
    });
    let n = 256;
    let a: Vec<f32> = (0..n * n).map(|i| ((i * 7) % 13) as f32 * 0.01).collect();
    let bt: Vec<f32> = (0..n * n).map(|i| ((i * 5) % 11) as f32 * 0.01).collect();
    let mut out = vec![0f32; n * n];
    g.throughput(Throughput::Elements((2 * n * n * n) as u64));
    g.bench_function(format!("gemm256/fast/{}", simd::level().name()), |b| {
        b.iter(|| simd::gemm_acc(black_box(&a), n, n, &bt, n, &mut out))
    });
    let ta = Tensor::from_vec(a.clone(), (n, n), &Device::Cpu).expect("tensor");
    let tb = Tensor::from_vec(bt.clone(), (n, n), &Device::Cpu).expect("tensor");
    g.bench_function("gemm256/candle", |b| {
        b.iter(|| ta.matmul(black_box(&tb)).expect("matmul"))
    });
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1500))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_floor, bench_forward, bench_crowd
}
criterion_main!(benches);
