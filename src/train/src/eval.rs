//! `neurosym-train eval`: best-of-K ADE/FDE and the collision rate (of the model's samples and of
//! the ground truth) on the ETH/UCY test splits, as a table or JSON.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use std::path::Path;
use std::sync::Arc;

use neurosym_core::cafe_windows::cafe_windows;
use neurosym_core::cv::ConstantVelocity;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::fans::Fan;
use neurosym_core::metrics::{COLLISION_DISTANCE, CollisionSummary, MetricSummary, Protocol};
use neurosym_core::mode_metrics::ModeSummary;
use neurosym_core::modes::{ClusterRule, ClusterSpace, ModeConfig, Representative};
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::loader::load_predictor;
use neurosym_nets::predictor::{CvPredictor, Predictor};

use crate::evaluate::{EvalPlan, evaluate_windows_with};
use crate::mode_scoring::ModesPlan;
use crate::report_format::Format;
use crate::sgan::data::union_windows;
use serde::Serialize;

/// Arguments of `neurosym-train eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Model: `cv` (constant velocity; deterministic with --samples 1, sampled "CV-S" with more,
    /// spread by --cv-angle-std and --cv-speed-std), `fan` or `speed-fan` (the hand-made fans,
    /// `neurosym_core::fans`) or the path of a model file (`.safetensors`: a NeuroSyM model file or
    /// a released SGAN checkpoint).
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
    /// What to evaluate on, comma-separated, averaged plainly when more than one: a scene (its
    /// leave-one-out `--split`), `all` (the five scenes), `union` (every ETH/UCY recording's
    /// `--split` file once: the split a model trained with `--dataset all` was validated on),
    /// `cafe` (the JRDB café's Social-GAN windows, split in time: `--split` train / val / test);
    /// or alone `jrdb-cafe` (DA-RNN model files and `cv`: RMSE, MAE, ADE, FDE on the café's
    /// DA-RNN windows; docs/darnn.md).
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
    /// Also score per-person modes at these K (comma-separated, e.g. 1,6,10,20), each reduced
    /// from the same `--draws` joint draws (docs/metrics.md).
    #[arg(long, value_delimiter = ',')]
    modes: Vec<usize>,
    /// Joint draws M per window that the modes are reduced from (at least the largest K).
    #[arg(long, default_value_t = 200)]
    draws: usize,
    /// How each person's draws are grouped into modes.
    #[arg(long, value_enum, default_value_t = ModeConfig::default().rule)]
    cluster_rule: ClusterRule,
    /// What the grouping's distances look at.
    #[arg(long, value_enum, default_value_t = ModeConfig::default().space)]
    cluster_space: ClusterSpace,
    /// Which path stands for a mode.
    #[arg(long, value_enum, default_value_t = ModeConfig::default().representative)]
    representative: Representative,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Data root (holds eth_ucy/ and jrdb/); defaults to $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    data_root: Option<PathBuf>,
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
    /// The per-person modes' metrics, when `--modes` asked for them.
    #[serde(skip_serializing_if = "ModesReport::is_empty")]
    modes: ModesReport,
}

/// The modes' metrics per evaluation set, and their plain mean over the sets.
#[derive(Debug, Serialize)]
struct ModesReport {
    plan: Option<ModesPlanReport>,
    scenes: BTreeMap<String, Vec<ModeSummary>>,
    average: Option<Vec<ModeSummary>>,
}

impl ModesReport {
    fn is_empty(&self) -> bool {
        self.plan.is_none()
    }
}

/// How the modes were made.
#[derive(Debug, Serialize)]
struct ModesPlanReport {
    draws: usize,
    rule: ClusterRule,
    space: ClusterSpace,
    representative: Representative,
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
    if let Ok(fan) = spec.parse::<Fan>() {
        return Ok(Arc::new(CvPredictor::new(0.4, 8, pred_len).with_fan(fan)));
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
    let root = data_root(args.data_root.as_deref());
    let cfg = WindowConfig::sgan(args.pred_len as usize);
    let sets = eval_sets(&args.dataset, &root, args.split, &cfg)?;
    let modes_plan = modes_plan(args)?;
    let mut results = BTreeMap::new();
    let mut collisions = BTreeMap::new();
    let mut modes = BTreeMap::new();
    for set in &sets {
        let plan = EvalPlan {
            samples: args.samples as usize,
            protocols: vec![args.protocol],
            collisions: true,
            modes: modes_plan.clone(),
            seed: args.seed,
            stream: set.stream,
        };
        let outcome = evaluate_windows_with(model.as_ref(), &set.windows, &cfg, &plan)?;
        results.insert(set.name.clone(), outcome.summaries[0]);
        let (m, g): (CollisionSummary, CollisionSummary) = (
            outcome.collisions.unwrap_or_default(),
            outcome.gt_collisions.unwrap_or_default(),
        );
        collisions.insert(
            set.name.clone(),
            SceneCollisions {
                model: m.rate,
                ground_truth: g.rate,
                n_windows: m.n_windows,
            },
        );
        if !outcome.modes.is_empty() {
            modes.insert(set.name.clone(), outcome.modes);
        }
    }
    let several = sets.len() > 1;
    let average = several.then(|| {
        let n = results.len() as f64;
        let mean = |f: fn(&MetricSummary) -> f64| results.values().map(f).sum::<f64>() / n;
        Average {
            ade: mean(|s| s.ade),
            fde: mean(|s| s.fde),
            de_std: mean(|s| s.de_std),
            fde_std: mean(|s| s.fde_std),
        }
    });
    let collision_average = several.then(|| {
        let n = collisions.len() as f64;
        SceneCollisions {
            model: collisions.values().map(|c| c.model).sum::<f64>() / n,
            ground_truth: collisions.values().map(|c| c.ground_truth).sum::<f64>() / n,
            n_windows: collisions.values().map(|c| c.n_windows).sum(),
        }
    });
    let modes_average = (several && !modes.is_empty()).then(|| average_modes(&modes));
    let order: Vec<String> = sets.iter().map(|s| s.name.clone()).collect();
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
        modes: ModesReport {
            plan: modes_plan.map(|p| ModesPlanReport {
                draws: p.draws,
                rule: p.reduction.rule,
                space: p.reduction.space,
                representative: p.reduction.representative,
            }),
            scenes: modes,
            average: modes_average,
        },
    };
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        Format::Table => {
            write_table(&mut out, &report, &order)?;
            write_modes_table(&mut out, &report.modes, &order)?;
        }
    }
    Ok(())
}

fn write_table(out: &mut impl Write, r: &Report, order: &[String]) -> Result<()> {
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
        if let (Some(s), Some(k)) = (r.scenes.get(scene), c.scenes.get(scene)) {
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

/// One set of windows an evaluation scores, with its seed stream.
struct EvalSet {
    name: String,
    windows: Vec<SceneWindow>,
    stream: u64,
}

/// The seed stream of the café's windows (the scenes use their index, 0..5).
const CAFE_STREAM: u64 = 100;
/// The seed stream of the union of the ETH/UCY files.
const UNION_STREAM: u64 = 101;

/// The sets of `--dataset` (comma-separated names; `all` = the five scenes).
fn eval_sets(dataset: &str, root: &Path, split: Split, cfg: &WindowConfig) -> Result<Vec<EvalSet>> {
    let mut sets = Vec::new();
    for name in dataset.split(',').map(str::trim) {
        match name {
            "all" => {
                for scene in EthUcyScene::ALL {
                    sets.push(scene_set(scene, root, split, cfg)?);
                }
            }
            "union" => sets.push(EvalSet {
                name: "union".into(),
                windows: union_windows(root, split, cfg)?,
                stream: UNION_STREAM,
            }),
            "cafe" => sets.push(EvalSet {
                name: "cafe".into(),
                windows: cafe_windows(root, split, cfg, 0)?,
                stream: CAFE_STREAM,
            }),
            scene => {
                let scene: EthUcyScene = scene.parse().context("--dataset")?;
                sets.push(scene_set(scene, root, split, cfg)?);
            }
        }
    }
    Ok(sets)
}

fn scene_set(scene: EthUcyScene, root: &Path, split: Split, cfg: &WindowConfig) -> Result<EvalSet> {
    let set = WindowSet::eth_ucy(root, scene, split, *cfg).with_context(|| {
        format!(
            "loading the {scene} {} split from {}",
            split.name(),
            root.display()
        )
    })?;
    Ok(EvalSet {
        name: scene.name().to_string(),
        windows: set.windows,
        stream: scene as u64,
    })
}

/// The modes plan of `--modes` (none when empty); `--draws` below the largest K is an error.
fn modes_plan(args: &EvalArgs) -> Result<Option<ModesPlan>> {
    if args.modes.is_empty() {
        return Ok(None);
    }
    let largest = args.modes.iter().copied().max().unwrap_or(0);
    anyhow::ensure!(
        !args.modes.contains(&0) && args.draws >= largest,
        "--modes must be at least 1 and --draws ({}) at least the largest of them ({largest})",
        args.draws
    );
    Ok(Some(ModesPlan {
        draws: args.draws,
        ks: args.modes.clone(),
        reduction: ModeConfig {
            k: largest,
            rule: args.cluster_rule,
            space: args.cluster_space,
            representative: args.representative,
        },
    }))
}

/// The plain mean over the sets of each K's metrics (agents summed).
fn average_modes(modes: &BTreeMap<String, Vec<ModeSummary>>) -> Vec<ModeSummary> {
    let n = modes.len().max(1) as f64;
    let first = modes.values().next().cloned().unwrap_or_default();
    first
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mean =
                |f: fn(&ModeSummary) -> f64| modes.values().map(|v| f(&v[i])).sum::<f64>() / n;
            ModeSummary {
                k: s.k,
                n_agents: modes.values().map(|v| v[i].n_agents).sum(),
                min_ade: mean(|m| m.min_ade),
                min_fde: mean(|m| m.min_fde),
                miss_rate: mean(|m| m.miss_rate),
                brier_min_fde: mean(|m| m.brier_min_fde),
            }
        })
        .collect()
}

/// The modes' table: per set and K, minADE / minFDE / MR / brier-minFDE.
fn write_modes_table(out: &mut impl Write, r: &ModesReport, order: &[String]) -> Result<()> {
    let Some(plan) = &r.plan else {
        return Ok(());
    };
    writeln!(
        out,
        "\nPer-person modes from {} draws ({}, {}, {}):\n",
        plan.draws, plan.rule, plan.space, plan.representative
    )?;
    writeln!(out, "{}", ModeSummary::markdown_header("scene"))?;
    let rows = order
        .iter()
        .filter_map(|name| r.scenes.get(name).map(|m| (name.as_str(), m)))
        .chain(r.average.as_ref().map(|m| ("AVG", m)));
    for (name, summaries) in rows {
        for m in summaries {
            writeln!(out, "{}", m.markdown_row(name))?;
        }
    }
    Ok(())
}
