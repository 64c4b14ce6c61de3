//! One training iteration exactly as `neurosym-train train sgan` runs it ([`Trainable::step`] of
//! [`SganTrainer`] with the default recipe: the discriminator off, so one G step on a batch of 64
//! scenes of the zara1 leave-one-out training split, best of 20, pred 12) for SGAN, NeuroSyM-SGAN
//! (q = 0.01) and the constant-alpha ablation on the fast backend, and SGAN and NeuroSyM-SGAN on
//! the candle backend beside them: the cost behind docs/training.md. Every timed call starts from
//! the same loader and RNG state, so it draws the same batch and noise, while the weights keep
//! training as in a run. Run with
//! `RAYON_NUM_THREADS=1 cargo bench -p neurosym-train --bench train_step`.

use std::hint::black_box;
use std::time::Duration;

use clap::Parser;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use neurosym_core::rng::Rng;
use neurosym_train::learner::Trainable;
use neurosym_train::sgan::{SganArgs, SganTrainer};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: SganArgs,
}

/// The trainer of `train sgan --arch <arch> --backend <backend> --dataset zara1` with the default
/// recipe (discriminator off), and the run's RNG after its init.
fn trainer(arch: &str, backend: &str) -> (SganTrainer, Rng) {
    let argv = [
        "sgan",
        "--arch",
        arch,
        "--backend",
        backend,
        "--dataset",
        "zara1",
        "--qtc-threshold",
        "0.01",
        "--out",
        "unused.safetensors",
    ];
    let args = Cli::try_parse_from(argv)
        .expect("default train arguments")
        .args;
    let mut rng = Rng::new(args.run.seed);
    let trainer =
        SganTrainer::new(&args, &mut rng).expect("zara1 training data (data/, or NEUROSYM_DATA)");
    (trainer, rng)
}

fn bench(c: &mut Criterion) {
    // As the trainer binary does.
    neurosym_nets::keep_freed_memory();
    let mut group = c.benchmark_group("train_iteration_batch64_k20_pred12");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(40))
        .warm_up_time(Duration::from_secs(5));
    for (name, arch, backend) in [
        ("sgan/fast", "sgan", "fast"),
        ("neurosym_sgan/fast", "neurosym-sgan", "fast"),
        ("neurosym_sgan_const/fast", "neurosym-sgan-const", "fast"),
        ("sgan/candle", "sgan", "candle"),
        ("neurosym_sgan/candle", "neurosym-sgan", "candle"),
    ] {
        let (mut trainer, rng) = trainer(arch, backend);
        let loader = trainer.loader();
        group.bench_function(name, |b| {
            b.iter_batched_ref(
                || (loader.clone(), rng.clone()),
                |(loader, rng)| black_box(trainer.step(0, loader, rng).expect("step")),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
