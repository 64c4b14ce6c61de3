//! Per-person modes: one scene of 10 people, M = 200 joint draws of 12 steps (the server's
//! default M and horizon) reduced to K = 6 modes per person by each cluster rule, in scenes per
//! second. The draws are CV-S-like fans (heading and speed jittered per draw). Run:
//! `cargo bench -p neurosym-core --bench modes`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use neurosym_core::modes::{ClusterRule, ClusterSpace, ModeConfig, Representative, scene_modes};
use neurosym_core::rng::Rng;

const AGENTS: usize = 10;
const DRAWS: usize = 200;
const STEPS: usize = 12;

/// M joint draws, sample-major then time-major (`(m * STEPS + t) * AGENTS + agent`).
fn draws() -> Vec<[f64; 2]> {
    let mut rng = Rng::new(7);
    let mut out = vec![[0.0; 2]; DRAWS * STEPS * AGENTS];
    for m in 0..DRAWS {
        for a in 0..AGENTS {
            let heading = a as f64 + 0.3 * rng.normal();
            let speed = 0.5 * (1.0 + 0.25 * rng.normal());
            for t in 0..STEPS {
                let r = speed * (t + 1) as f64;
                out[(m * STEPS + t) * AGENTS + a] = [r * heading.cos(), r * heading.sin()];
            }
        }
    }
    out
}

fn bench_rules(c: &mut Criterion) {
    let samples = draws();
    let mut group = c.benchmark_group("modes_n10_m200_k6");
    group.throughput(Throughput::Elements(1));
    for rule in [
        ClusterRule::FarthestPoint,
        ClusterRule::KMeans,
        ClusterRule::MinRisk,
    ] {
        let cfg = ModeConfig {
            k: 6,
            rule,
            space: ClusterSpace::Endpoint,
            representative: Representative::Mean,
        };
        group.bench_with_input(BenchmarkId::from_parameter(rule), &cfg, |b, cfg| {
            b.iter(|| scene_modes(black_box(&samples), STEPS, AGENTS, cfg).expect("whole draws"));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_rules);
criterion_main!(benches);
