//! `neurosym-train eval`: best-of-K ADE/FDE and the collision rate (of the model's samples and of
//! the ground truth) on the ETH/UCY test splits, as a table or JSON.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use std::path::Path;
use std::sync::Arc;

use neurosym_core::cv::ConstantVelocity;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::metrics::{COLLISION_DISTANCE, CollisionSummary, MetricSummary, Protocol};
use neurosym_core::window::{WindowConfig, WindowSet};
use neurosym_nets::loader::load_predictor;
use neurosym_nets::predictor::{CvPredictor, Predictor};

use crate::evaluate::evaluate_windows_with;
use serde::Serialize;

/// Arguments of `neurosym-train eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Model: `cv` (constant velocity; deterministic with --samples 1, sampled "CV-S" with more,
    /// spread by --cv-angle-std and --cv-speed-std) or the path of a model file (`.safetensors`: a
    /// NeuroSyM model file or a released SGAN checkpoint).
    #[arg(long, default_value = "cv")]
    pub model: String,
    /// CV-S: σ of the heading rotation per agent and sample, degrees. Default: the value tuned on
    /// the train splits for --protocol and --pred-len (`ConstantVelocity::tuned`; Schöller's
    /// CVM-S is 25 with --cv-speed-std 0).
    #[arg(long, value_name = "DEG")]
    pub cv_angle_std: Option<f64>,
    /// CV-S: σ of the speed factor (mean 1, clamped at 0) per agent and sample. Default: the value
    /// tuned on the train splits for --protocol and --pred-len.
    #[arg(long, value_name = "STD")]
    pub cv_speed_std: Option<f64>,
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
    /// Split of each leave-one-out scene: `test` (the held-out scene), or `train` / `val` (the
    /// other four scenes' files), e.g. to check a choice made on them.
    #[arg(long, default_value = "test")]
    split: Split,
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
    /// The CV-S spread, for `cv` with more than one sample.
    #[serde(skip_serializing_if = "Option::is_none")]
    cv: Option<ConstantVelocity>,
    protocol: Protocol,
    split: &'static str,
    obs_len: usize,
    pred_len: usize,
    samples: u32,
    seed: u64,
    scenes: BTreeMap<String, MetricSummary>,
    average: Option<Average>,
    collision: CollisionReport,
}

/// Collision rates (docs/metrics.md): of the model's samples and of the ground-truth futures.
#[derive(Debug, Serialize)]
struct CollisionReport {
    /// Agents closer than this (metres) at one predicted step collide.
    threshold_m: f64,
    scenes: BTreeMap<String, SceneCollisions>,
    /// Plain mean over scenes.
    average: Option<SceneCollisions>,
}

/// Collision rates of one scene.
#[derive(Debug, Clone, Copy, Serialize)]
struct SceneCollisions {
    /// Of the model's samples.
    model: f64,
    /// Of the ground truth.
    ground_truth: f64,
    /// Windows with at least two agents (those counted).
    n_windows: usize,
}

/// Plain mean over scenes.
#[derive(Debug, Serialize)]
struct Average {
    ade: f64,
    fde: f64,
    de_std: f64,
    fde_std: f64,
}

/// The CV-S spread of `args`: the flags, else the tuned defaults for its protocol and horizon.
pub fn cv_spread(args: &EvalArgs) -> ConstantVelocity {
    let tuned = ConstantVelocity::tuned(args.protocol, args.pred_len as usize);
    ConstantVelocity {
        angle_std_deg: args.cv_angle_std.unwrap_or(tuned.angle_std_deg),
        speed_std: args.cv_speed_std.unwrap_or(tuned.speed_std),
    }
}

/// The model of `--model`: `cv` (with the spread `cv`), or a model file (NeuroSyM manifest, or a
/// released SGAN checkpoint).
pub(crate) fn load_model(
    spec: &str,
    pred_len: usize,
    cv: ConstantVelocity,
) -> Result<Arc<dyn Predictor>> {
    if spec == "cv" {
        return Ok(Arc::new(CvPredictor::new(0.4, 8, pred_len).with_model(cv)));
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
    let spread = cv_spread(args);
    anyhow::ensure!(
        spread.angle_std_deg.is_finite()
            && spread.angle_std_deg >= 0.0
            && spread.speed_std.is_finite()
            && spread.speed_std >= 0.0,
        "--cv-angle-std and --cv-speed-std must be finite and >= 0"
    );
    let model = load_model(&args.model, args.pred_len as usize, spread)?;
    let scenes: Vec<EthUcyScene> = if args.dataset == "all" {
        EthUcyScene::ALL.to_vec()
    } else {
        vec![args.dataset.parse().context("--dataset")?]
    };
    let root = data_root(args.data_root.as_deref());
    let cfg = WindowConfig::sgan(args.pred_len as usize);
    let mut results = BTreeMap::new();
    let mut collisions = BTreeMap::new();
    for scene in &scenes {
        let split = args.split;
        let set = WindowSet::eth_ucy(&root, *scene, split, cfg).with_context(|| {
            format!(
                "loading the {scene} {} split from {}",
                split.name(),
                root.display()
            )
        })?;
        // One seed stream per scene: a scene's numbers do not depend on which others are evaluated.
        let outcome = evaluate_windows_with(
            model.as_ref(),
            &set.windows,
            &cfg,
            args.samples as usize,
            &[args.protocol],
            true,
            args.seed,
            *scene as u64,
        )?;
        results.insert(scene.name().to_string(), outcome.summaries[0]);
        let (m, g): (CollisionSummary, CollisionSummary) = (
            outcome.collisions.unwrap_or_default(),
            outcome.gt_collisions.unwrap_or_default(),
        );
        collisions.insert(
            scene.name().to_string(),
            SceneCollisions {
                model: m.rate,
                ground_truth: g.rate,
                n_windows: m.n_windows,
            },
        );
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
    let collision_average = (scenes.len() > 1).then(|| {
        let n = collisions.len() as f64;
        SceneCollisions {
            model: collisions.values().map(|c| c.model).sum::<f64>() / n,
            ground_truth: collisions.values().map(|c| c.ground_truth).sum::<f64>() / n,
            n_windows: collisions.values().map(|c| c.n_windows).sum(),
        }
    });
    let report = Report {
        model: args.model.clone(),
        cv: (args.model == "cv" && args.samples > 1).then_some(spread),
        protocol: args.protocol,
        split: args.split.name(),
        obs_len: cfg.obs_len,
        pred_len: cfg.pred_len,
        samples: args.samples,
        seed: args.seed,
        scenes: results,
        average,
        collision: CollisionReport {
            threshold_m: COLLISION_DISTANCE,
            scenes: collisions,
            average: collision_average,
        },
    };
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        Format::Table => write_table(&mut out, &report, &scenes)?,
    }
    Ok(())
}

fn write_table(out: &mut impl Write, r: &Report, order: &[EthUcyScene]) -> Result<()> {
    let spread = r.cv.map_or(String::new(), |c| {
        format!(
            ", CV-S angle std {}°, speed std {}",
            c.angle_std_deg, c.speed_std
        )
    });
    writeln!(
        out,
        "model {}{spread}, protocol {}, {} split, obs {} pred {}, best of {}, seed {}\n",
        r.model, r.protocol, r.split, r.obs_len, r.pred_len, r.samples, r.seed
    )?;
    writeln!(
        out,
        "| scene | ADE | FDE | DE-STD | FDE-STD | CR % | CR GT % | windows | agents |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|---|")?;
    let c = &r.collision;
    for scene in order {
        if let (Some(s), Some(k)) = (r.scenes.get(scene.name()), c.scenes.get(scene.name())) {
            writeln!(
                out,
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} |",
                scene,
                s.ade,
                s.fde,
                s.de_std,
                s.fde_std,
                100.0 * k.model,
                100.0 * k.ground_truth,
                s.n_windows,
                s.n_agents
            )?;
        }
    }
    if let (Some(a), Some(k)) = (&r.average, &c.average) {
        writeln!(
            out,
            "| AVG | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | | |",
            a.ade,
            a.fde,
            a.de_std,
            a.fde_std,
            100.0 * k.model,
            100.0 * k.ground_truth
        )?;
    }
    writeln!(
        out,
        "\nCR: collision rate in percent, the share of agent pairs closer than {} m at some predicted step, \
         per sample, averaged over samples and windows with two or more agents (docs/metrics.md).",
        c.threshold_m
    )?;
    Ok(())
}
