//! One training iteration (a D step then a G step, batch of 64 real zara1-split training scenes,
//! best of 20) for SGAN and NeuroSyM-SGAN: the cost behind docs/training.md. Run with
//! `RAYON_NUM_THREADS=1 cargo bench -p neurosym-train --bench train_step`.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use candle_core::Device;
use clap::Parser;
use criterion::{Criterion, criterion_group, criterion_main};
use neurosym_core::dataset::{EthUcyScene, Split};
use neurosym_core::qtc::QtcConfig;
use neurosym_core::rng::Rng;
use neurosym_core::window::{WindowConfig, WindowSet};
use neurosym_nets::model_file::{AlphaMode, QtcSettings};
use neurosym_nets::sgan::SganConfig;
use neurosym_nets::sgan_predictor::PairWeighting;
use neurosym_train::batch::{Sample, collate, make_samples};
use neurosym_train::trainer::{Models, TrainArgs};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: TrainArgs,
}

fn bench(c: &mut Criterion) {
    // As the trainer binary does.
    neurosym_nets::keep_freed_memory();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets");
    let windows = WindowSet::eth_ucy(
        &root,
        EthUcyScene::Zara1,
        Split::Train,
        WindowConfig::sgan(12),
    )
    .expect("zara1 train split (../shared/datasets)")
    .windows;
    let args = Cli::try_parse_from(["train", "--dataset", "zara1", "--out", "unused.safetensors"])
        .expect("default train arguments")
        .args;
    let mut group = c.benchmark_group("train_iteration_batch64_k20_pred12");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(40))
        .warm_up_time(Duration::from_secs(5));
    for (name, cfg) in [
        ("sgan", SganConfig::sgan_20vp_20()),
        ("neurosym_sgan", SganConfig::neurosym()),
    ] {
        let weighting = (name == "neurosym_sgan").then(|| {
            let q = QtcConfig {
                threshold: 0.01,
                ..QtcConfig::default()
            };
            PairWeighting::new(&QtcSettings {
                config: q,
                alpha_mode: AlphaMode::Cnd,
                alpha_constant: None,
            })
            .expect("QTC settings")
        });
        let samples =
            make_samples(windows.clone(), cfg.obs_len, weighting.as_ref()).expect("samples");
        // Two fixed batches of 64 scenes, taken evenly over the split (dense and sparse scenes alike).
        let pick = |offset: usize| -> Vec<&Sample> {
            (0..64)
                .map(|i| &samples[(offset + i * samples.len() / 64) % samples.len()])
                .collect()
        };
        let (b1, b2) = (pick(0), pick(17));
        let d_batch = collate(&b1, cfg.obs_len, cfg.pred_len, &Device::Cpu).expect("batch");
        let g_batch = collate(&b2, cfg.obs_len, cfg.pred_len, &Device::Cpu).expect("batch");
        let mut rng = Rng::new(0);
        let mut models = Models::new(&cfg, args.g_lr, args.d_lr, &mut rng).expect("models");
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    models
                        .iteration(&d_batch, &g_batch, &cfg, &args, &mut rng)
                        .expect("iteration"),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
