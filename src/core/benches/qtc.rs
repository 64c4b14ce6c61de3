//! QTC labelling throughput: all ordered pairs of a scene window of 8 frames (the SGAN
//! observation window) for 10, 20 and 50 agents, in pair-steps per second.
//!
//! One pair-step is one ordered pair (i ≠ j) over one step t−1 → t; a 50-agent window has
//! 50·49 = 2,450 ordered pairs and 7 steps, so 17,150 pair-steps (self pairs are labelled too
//! but not counted). Run: `cargo bench -p neurosym-core --bench qtc`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use neurosym_core::qtc::{Calculus, QtcConfig, SceneLabeller, SceneLabels};

/// Frames per window (SGAN obs_len).
const FRAMES: usize = 8;

/// A deterministic random walk, time-major (`frame * p + agent`), steps of about 0.4 m.
fn scene(p: usize, t: usize) -> Vec<[f64; 2]> {
    let mut s = 0x5EED_u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut pos: Vec<[f64; 2]> = (0..p).map(|_| [20.0 * next(), 20.0 * next()]).collect();
    for f in 1..t {
        for a in 0..p {
            let prev = pos[(f - 1) * p + a];
            pos.push([prev[0] + 0.8 * next(), prev[1] + 0.8 * next()]);
        }
    }
    pos
}

fn bench_config(c: &mut Criterion, name: &str, cfg: &QtcConfig, agents: &[usize]) {
    let labeller = SceneLabeller::new(cfg).expect("valid benchmark configuration");
    let mut group = c.benchmark_group(name);
    for &p in agents {
        let pos = scene(p, FRAMES);
        let pair_steps = (p * (p - 1) * (FRAMES - 1)) as u64;
        group.throughput(Throughput::Elements(pair_steps));
        let mut out = SceneLabels::new();
        group.bench_with_input(BenchmarkId::new("label_into", p), &pos, |b, pos| {
            b.iter(|| labeller.label_into(black_box(pos), None, p, FRAMES, &mut out))
        });
        let mut weights = vec![0.0f32; p * p * FRAMES];
        group.bench_with_input(BenchmarkId::new("weights_into", p), &pos, |b, pos| {
            b.iter(|| labeller.weights_into(black_box(pos), None, p, FRAMES, &mut weights))
        });
    }
    group.finish();
}

fn qtc_labelling(c: &mut Criterion) {
    bench_config(c, "qtc_c", &QtcConfig::default(), &[10, 20, 50]);
    let q = QtcConfig {
        threshold: 0.05,
        ..QtcConfig::default()
    };
    bench_config(c, "qtc_c_q0.05", &q, &[50]);
    bench_config(c, "qtc_bc", &QtcConfig::for_calculus(Calculus::Bc), &[50]);
    bench_config(c, "qtc_c2", &QtcConfig::for_calculus(Calculus::C2), &[50]);
}

criterion_group!(benches, qtc_labelling);
criterion_main!(benches);
