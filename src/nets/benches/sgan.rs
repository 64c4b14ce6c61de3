//! Generator forward (encode + context + decode) for one 10-agent scene with K = 20 samples, pred 12,
//! for SGAN pooling and NeuroSyM pooling; plus one G training step's forward + backward (variety loss)
//! on a batch of 64 scenes of 12 agents.
//!
//! `RAYON_NUM_THREADS=1 cargo bench -p neurosym-nets --bench sgan` for single-thread numbers.

use std::hint::black_box;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use criterion::{Criterion, criterion_group, criterion_main};
use neurosym_nets::Result;
use neurosym_nets::sgan::{Generator, Pooling, SceneIndex, SganConfig, variety_loss};

/// Deterministic inputs for `sizes` scenes: walkers on straight lines, NeuroSyM weights 1 on the
/// self pairs, 0 at t = 0, 0.5 after.
struct Inputs {
    scenes: SceneIndex,
    obs_traj: Tensor,
    obs_rel: Tensor,
    gt_rel: Tensor,
    weights: Tensor,
    noise: Tensor,
}

fn inputs(cfg: &SganConfig, sizes: &[usize], k: usize) -> Result<Inputs> {
    let dev = Device::Cpu;
    let scenes = SceneIndex::from_sizes(sizes, &dev)?;
    let n = scenes.num_agents();
    let seq = cfg.seq_len();
    let mut abs = Vec::with_capacity(seq * n * 2);
    for t in 0..seq {
        for a in 0..n {
            let (vx, vy) = (
                0.3 * ((a % 7) as f32 - 3.0) / 3.0,
                0.2 + 0.05 * (a % 3) as f32,
            );
            abs.extend([
                a as f32 * 0.7 + vx * t as f32,
                (a % 5) as f32 + vy * t as f32,
            ]);
        }
    }
    let traj = Tensor::from_vec(abs, (seq, n, 2), &dev)?;
    let rel = Tensor::cat(
        &[
            traj.narrow(0, 0, 1)?.zeros_like()?,
            (traj.narrow(0, 1, seq - 1)? - traj.narrow(0, 0, seq - 1)?)?,
        ],
        0,
    )?;
    let mut w = Vec::new();
    for &p in sizes {
        for i in 0..p {
            for j in 0..p {
                for t in 0..cfg.obs_len {
                    w.push(if i == j {
                        1f32
                    } else if t == 0 {
                        0.0
                    } else {
                        0.5
                    });
                }
            }
        }
    }
    let weights = Tensor::from_vec(w, (scenes.num_pairs(), cfg.obs_len), &dev)?;
    let noise = Tensor::randn(0f32, 1f32, (k, scenes.num_scenes(), cfg.noise_dim), &dev)?;
    Ok(Inputs {
        obs_traj: traj.narrow(0, 0, cfg.obs_len)?,
        obs_rel: rel.narrow(0, 0, cfg.obs_len)?,
        gt_rel: rel.narrow(0, cfg.obs_len, cfg.pred_len)?,
        weights,
        noise,
        scenes,
    })
}

fn model(pooling: Pooling) -> Result<(SganConfig, VarMap, Generator)> {
    let cfg = SganConfig {
        pooling,
        ..SganConfig::default()
    };
    let varmap = VarMap::new();
    let g = Generator::new(
        &cfg,
        VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu),
    )?;
    Ok((cfg, varmap, g))
}

fn forward(g: &Generator, x: &Inputs) -> Result<Tensor> {
    g.forward(
        &x.obs_traj,
        &x.obs_rel,
        &x.scenes,
        Some(&x.weights),
        &x.noise,
    )
}

fn bench_forward(c: &mut Criterion) {
    let mut group = c.benchmark_group("generator_forward_n10_k20_pred12");
    for (name, pooling) in [
        ("sgan_pool_net", Pooling::PoolNet),
        ("neurosym", Pooling::NeuroSym),
    ] {
        let (cfg, _vars, g) = model(pooling).expect("building the generator failed; this is a bug");
        let x = inputs(&cfg, &[10], 20).expect("building the inputs failed; this is a bug");
        group.bench_function(name, |b| {
            b.iter(|| black_box(forward(&g, &x).expect("generator forward failed")))
        });
    }
    group.finish();
}

/// The three stages separately (SGAN pooling), to see where the forward time goes.
fn bench_parts(c: &mut Criterion) {
    let mut group = c.benchmark_group("generator_parts_n10_k20_pred12");
    let (cfg, _vars, g) =
        model(Pooling::PoolNet).expect("building the generator failed; this is a bug");
    let x = inputs(&cfg, &[10], 20).expect("building the inputs failed; this is a bug");
    let final_h = g.encode(&x.obs_rel).expect("encode failed");
    let ctx = g
        .context(&final_h, &x.obs_traj, &x.scenes, None)
        .expect("context failed");
    let last_rel = x.obs_rel.get(cfg.obs_len - 1).expect("last step");
    group.bench_function("encode", |b| {
        b.iter(|| black_box(g.encode(&x.obs_rel).expect("encode failed")))
    });
    group.bench_function("context_pool_net", |b| {
        b.iter(|| {
            black_box(
                g.context(&final_h, &x.obs_traj, &x.scenes, None)
                    .expect("context failed"),
            )
        })
    });
    group.bench_function("decode_k20", |b| {
        b.iter(|| {
            black_box(
                g.decode(&ctx, &x.noise, &x.scenes, &last_rel)
                    .expect("decode failed"),
            )
        })
    });
    group.finish();
}

fn bench_train_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("generator_variety_fwd_bwd_64x12_k20_pred12");
    group.sample_size(10);
    for (name, pooling) in [
        ("sgan_pool_net", Pooling::PoolNet),
        ("neurosym", Pooling::NeuroSym),
    ] {
        let (cfg, _vars, g) = model(pooling).expect("building the generator failed; this is a bug");
        let x = inputs(&cfg, &[12; 64], 20).expect("building the inputs failed; this is a bug");
        group.bench_function(name, |b| {
            b.iter(|| {
                let fake = forward(&g, &x).expect("generator forward failed");
                let loss =
                    variety_loss(&fake, &x.gt_rel, None, &x.scenes).expect("variety loss failed");
                black_box(loss.backward().expect("backward failed"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_forward, bench_parts, bench_train_step);
criterion_main!(benches);
