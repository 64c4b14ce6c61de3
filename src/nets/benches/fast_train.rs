//! The generator's training step on the fast path ([`FastGeneratorStep::step`]: K = 20 samples
//! forward, winners' backward) on batches of 64 scenes of the zara1 leave-one-out training split,
//! pred 12, for SGAN-20VP-20, NeuroSyM-SGAN and SGAN-20V-20, beside the candle forward + autograd
//! of the same loss, and this core's FMA peak. Throughput is the step's FLOPs
//! ([`train_step_flops`]). The trainer's whole iteration (batching, Adam) is
//! `cargo bench -p neurosym-train --bench train_step`.
//!
//! `RAYON_NUM_THREADS=1 cargo bench -p neurosym-nets --bench fast_train`

use std::collections::HashMap;
use std::hint::black_box;
use std::time::{Duration, Instant};

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::fast::{FastGeneratorStep, LossWeights, TrainBuffers, simd, train_step_flops};
use neurosym_nets::sgan::{Generator, Pooling, SganConfig, variety_loss};

const K: usize = 20;
const SCENES: usize = 64;

/// A batch of `windows`, flattened as the step reads it, with constant pair weights (the step's
/// time does not depend on their values) and standard-normal noise.
fn flat(windows: &[&SceneWindow], cfg: &SganConfig, rng: &mut Rng) -> TrainBuffers {
    let mut f = TrainBuffers::from_windows(windows, cfg.obs_len, cfg.pred_len);
    if cfg.pooling == Pooling::NeuroSym {
        f.pair_weights = vec![0.5; f.sizes.iter().map(|p| p * p).sum::<usize>() * cfg.obs_len];
    }
    f.noise = vec![0.0; f.sizes.len() * K * cfg.noise_dim];
    rng.fill_normal_f32(&mut f.noise);
    f
}

/// The candle forward of all K samples and the autograd of the variety loss.
fn candle_step(g: &Generator, f: &TrainBuffers, cfg: &SganConfig) -> f32 {
    let run = || -> neurosym_nets::Result<f32> {
        let (fake, gt, scenes) = f.candle_forward(g, cfg, K, &Device::Cpu)?;
        let loss = variety_loss(&fake, &gt, None, &scenes)?;
        let grads = loss.backward()?;
        black_box(grads);
        Ok(loss.to_scalar::<f32>()?)
    };
    run().expect("candle step")
}

/// Measured FMA throughput of one core with the fast kernels, GFLOP/s.
fn peak_gflops() -> f64 {
    let iters = 20_000_000;
    let t = Instant::now();
    black_box(simd::fma_probe(iters, 1.0));
    (iters * simd::fma_probe_flops_per_iter()) as f64 / t.elapsed().as_secs_f64() / 1e9
}

fn bench(c: &mut Criterion) {
    let root = data_root(None);
    let windows = WindowSet::eth_ucy(
        &root,
        EthUcyScene::Zara1,
        Split::Train,
        WindowConfig::sgan(12),
    )
    .expect("zara1 training split")
    .windows;
    let mut rng = Rng::new(0);
    let picked: Vec<&SceneWindow> = (0..SCENES)
        .map(|_| &windows[rng.below(windows.len())])
        .collect();
    let peak = peak_gflops();
    eprintln!(
        "fast_train: {} ({peak:.1} GFLOP/s FMA peak on one core)",
        simd::level().name()
    );
    let mut group = c.benchmark_group("generator_step_batch64_k20_pred12");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for (name, cfg) in [
        ("sgan", SganConfig::sgan_20vp_20()),
        ("neurosym_sgan", SganConfig::neurosym()),
        ("sgan_no_pool", SganConfig::sgan_20v_20()),
    ] {
        let vars = VarMap::new();
        let g = Generator::new(
            &cfg,
            VarBuilder::from_varmap(&vars, DType::F32, &Device::Cpu),
        )
        .expect("generator");
        let tensors: HashMap<String, Tensor> = vars
            .data()
            .lock()
            .expect("vars")
            .iter()
            .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
            .collect();
        let f = flat(&picked, &cfg, &mut rng);
        let mut step = FastGeneratorStep::new();
        let out = step
            .step(&cfg, &tensors, &f.batch(K), LossWeights::scene(1.0))
            .expect("step");
        let work = train_step_flops(&cfg, &f.sizes, K, out.pool_pairs);
        let t = Instant::now();
        let reps = 5;
        for _ in 0..reps {
            black_box(
                step.step(&cfg, &tensors, &f.batch(K), LossWeights::scene(1.0))
                    .expect("step"),
            );
        }
        let secs = t.elapsed().as_secs_f64() / reps as f64;
        eprintln!(
            "fast_train {name}: {} agents, {:.3} GFLOP + {:.1} M σ/tanh per step; {:.1} ms → {:.1} GFLOP/s \
             ({:.1} % of peak; the FLOPs alone need {:.1} ms at peak)",
            f.sizes.iter().sum::<usize>(),
            work.flops as f64 / 1e9,
            work.transcendentals as f64 / 1e6,
            secs * 1e3,
            work.flops as f64 / secs / 1e9,
            100.0 * work.flops as f64 / secs / 1e9 / peak,
            work.flops as f64 / peak / 1e6,
        );
        group.throughput(Throughput::Elements(work.flops));
        group.bench_function(format!("{name}/fast"), |b| {
            b.iter(|| {
                black_box(
                    step.step(&cfg, &tensors, &f.batch(K), LossWeights::scene(1.0))
                        .expect("step"),
                )
            })
        });
        group.bench_function(format!("{name}/candle"), |b| {
            b.iter(|| black_box(candle_step(&g, &f, &cfg)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
