//! `neurosym-train eval`: best-of-K ADE/FDE on the ETH/UCY test splits, as a table or JSON.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use std::path::Path;
use std::sync::Arc;

use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::metrics::{MetricSummary, Protocol};
use neurosym_core::window::{WindowConfig, WindowSet};
use neurosym_nets::loader::load_predictor;
use neurosym_nets::predictor::{CvPredictor, Predictor};

use crate::evaluate::evaluate_windows;
use serde::Serialize;

/// Arguments of `neurosym-train eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Model: `cv` (constant velocity; deterministic with --samples 1, sampled with more) or the path
    /// of a model file (`.safetensors`: a NeuroSyM model file or a released SGAN checkpoint).
    #[arg(long, default_value = "cv")]
    pub model: String,
    /// Test scene, or `all` for the five leave-one-out scenes and their average, or `jrdb-cafe`
    /// (DA-RNN model files and `cv`: RMSE, MAE, ADE, FDE on the café windows; docs/darnn.md).
    #[arg(long, default_value = "all")]
    dataset: String,
    /// Predicted steps (0.4 s each).
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u16).range(1..=64))]
    pred_len: u16,
    /// Samples K for best-of-K.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=1000))]
    samples: u32,
    /// Best-of-K protocol: `scene` (one sample per window, Social GAN) or `agent` (per agent).
    #[arg(long, default_value = "scene")]
    protocol: Protocol,
    /// Seed of the sampling; the same seed gives the same numbers.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Data root (holds eth_ucy/ and jrdb/); defaults to $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    data_root: Option<PathBuf>,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A Markdown table.
    Table,
    /// One JSON object.
    Json,
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct Report {
    pub model: String,
    protocol: Protocol,
    obs_len: usize,
    pred_len: usize,
    samples: u32,
    seed: u64,
    scenes: BTreeMap<String, MetricSummary>,
    average: Option<Average>,
}

/// Plain mean over scenes.
#[derive(Debug, Serialize)]
struct Average {
    ade: f64,
    fde: f64,
    de_std: f64,
    fde_std: f64,
}

/// The model of `--model`: `cv`, or a model file (NeuroSyM manifest, or a released SGAN checkpoint).
fn load_model(spec: &str, pred_len: usize) -> Result<Arc<dyn Predictor>> {
    if spec == "cv" {
        return Ok(Arc::new(CvPredictor::new(0.4, 8, pred_len)));
    }
    let path = Path::new(spec);
    load_predictor(path).with_context(|| format!("loading model file {}", path.display()))
}

/// Runs the evaluation and prints the report.
pub fn run(args: &EvalArgs) -> Result<()> {
    if args.dataset == crate::darnn::JRDB_CAFE {
        return crate::darnn::eval::run(
            &args.model,
            args.pred_len as usize,
            args.data_root.as_deref(),
            args.format,
        );
    }
    let model = load_model(&args.model, args.pred_len as usize)?;
    let scenes: Vec<EthUcyScene> = if args.dataset == "all" {
        EthUcyScene::ALL.to_vec()
    } else {
        vec![args.dataset.parse().context("--dataset")?]
    };
    let root = data_root(args.data_root.as_deref());
    let cfg = WindowConfig::sgan(args.pred_len as usize);
    let mut results = BTreeMap::new();
    for scene in &scenes {
        let set = WindowSet::eth_ucy(&root, *scene, Split::Test, cfg)
            .with_context(|| format!("loading the {scene} test split from {}", root.display()))?;
        // One seed stream per scene: a scene's numbers do not depend on which others are evaluated.
        let summary = evaluate_windows(
            model.as_ref(),
            &set.windows,
            &cfg,
            args.samples as usize,
            args.protocol,
            args.seed,
            *scene as u64,
        )?;
        results.insert(scene.name().to_string(), summary);
    }
    let average = (scenes.len() > 1).then(|| {
        let n = results.len() as f64;
        let mean = |f: fn(&MetricSummary) -> f64| results.values().map(f).sum::<f64>() / n;
        Average {
            ade: mean(|s| s.ade),
            fde: mean(|s| s.fde),
            de_std: mean(|s| s.de_std),
            fde_std: mean(|s| s.fde_std),
        }
    });
    let report = Report {
        model: args.model.clone(),
        protocol: args.protocol,
        obs_len: cfg.obs_len,
        pred_len: cfg.pred_len,
        samples: args.samples,
        seed: args.seed,
        scenes: results,
        average,
    };
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        Format::Table => write_table(&mut out, &report, &scenes)?,
    }
    Ok(())
}

fn write_table(out: &mut impl Write, r: &Report, order: &[EthUcyScene]) -> Result<()> {
    writeln!(
        out,
        "model {}, protocol {}, obs {} pred {}, best of {}, seed {}\n",
        r.model, r.protocol, r.obs_len, r.pred_len, r.samples, r.seed
    )?;
    writeln!(
        out,
        "| scene | ADE | FDE | DE-STD | FDE-STD | windows | agents |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|")?;
    for scene in order {
        if let Some(s) = r.scenes.get(scene.name()) {
            writeln!(
                out,
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} |",
                scene, s.ade, s.fde, s.de_std, s.fde_std, s.n_windows, s.n_agents
            )?;
        }
    }
    if let Some(a) = &r.average {
        writeln!(
            out,
            "| AVG | {:.3} | {:.3} | {:.3} | {:.3} | | |",
            a.ade, a.fde, a.de_std, a.fde_std
        )?;
    }
    Ok(())
}
