//! `neurosym-train tune-cv`: chooses the CV-S spread (heading σ, speed-factor σ) by grid search on
//! the leave-one-out **train** splits, for each best-of-K protocol and horizon.
//!
//! For every horizon, every (angle σ, speed σ) of the grid is scored exactly as `neurosym-train
//! eval --model cv --split train` would score it (same windows, window seeds and selection; one
//! pass scores both protocols on the same samples) on the train split of each of the five
//! leave-one-out scenes (the train files of the other four scenes). The criterion is the plain mean
//! over the five splits of best-of-K ADE ("AVG ADE"), minimised separately per protocol and horizon;
//! ties go to the first grid point (angles outer, speeds inner, both ascending as given). The test
//! and val splits are never read.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

use neurosym_core::cv::ConstantVelocity;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::metrics::Protocol;
use neurosym_core::window::{WindowConfig, WindowSet};
use neurosym_nets::predictor::CvPredictor;

use crate::evaluate::{EvalPlan, evaluate_windows_with};
use crate::report_format::Format;

/// Arguments of `neurosym-train tune-cv`.
#[derive(Debug, Args)]
pub struct TuneCvArgs {
    /// Horizons to tune, steps (0.4 s each).
    #[arg(long, value_delimiter = ',', default_value = "8,12")]
    pred_len: Vec<usize>,
    /// Heading σ values of the grid, degrees.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,1,2,3,4,5,6,7,8,10,12,15,20,25"
    )]
    angles: Vec<f64>,
    /// Speed-factor σ values of the grid.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,0.025,0.05,0.075,0.1,0.125,0.15,0.175,0.2,0.25,0.3"
    )]
    speeds: Vec<f64>,
    /// Samples K for best-of-K.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(2..=1000))]
    samples: u32,
    /// Seed of the sampling (as `eval --seed`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output format: a Markdown summary, or one JSON object with every grid point.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Data root (holds eth_ucy/); defaults to $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    data_root: Option<PathBuf>,
}

/// ADE/FDE of one protocol: the mean over the five train splits, and per split.
#[derive(Debug, Clone, Serialize)]
struct Score {
    ade: f64,
    fde: f64,
    /// Per split (named by its held-out scene), ADE and FDE.
    splits: Vec<(String, f64, f64)>,
}

/// One grid point at one horizon.
#[derive(Debug, Clone, Serialize)]
struct GridPoint {
    pred_len: usize,
    angle_std_deg: f64,
    speed_std: f64,
    scene: Score,
    agent: Score,
}

/// The chosen spread of one protocol and horizon.
#[derive(Debug, Clone, Serialize)]
struct Best {
    pred_len: usize,
    protocol: Protocol,
    angle_std_deg: f64,
    speed_std: f64,
    ade: f64,
    fde: f64,
    /// The same protocol's train AVG with no spread (every sample is CV), for scale.
    cv_ade: Option<f64>,
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct Report {
    split: &'static str,
    criterion: &'static str,
    samples: u32,
    seed: u64,
    best: Vec<Best>,
    grid: Vec<GridPoint>,
}

const CRITERION: &str = "mean over the five leave-one-out train splits of best-of-K ADE";

/// Runs the grid search and prints the report.
pub fn run(args: &TuneCvArgs) -> Result<()> {
    anyhow::ensure!(
        !args.angles.is_empty() && !args.speeds.is_empty() && !args.pred_len.is_empty(),
        "empty grid"
    );
    anyhow::ensure!(
        args.angles
            .iter()
            .chain(&args.speeds)
            .all(|v| v.is_finite() && *v >= 0.0),
        "grid values must be finite and >= 0"
    );
    anyhow::ensure!(
        args.pred_len.iter().all(|p| (1..=64).contains(p)),
        "--pred-len must be in 1..=64"
    );
    let root = data_root(args.data_root.as_deref());
    let protocols = [Protocol::Scene, Protocol::Agent];
    let mut grid = Vec::new();
    let mut best = Vec::new();
    for &pred_len in &args.pred_len {
        let cfg = WindowConfig::sgan(pred_len);
        let sets: Vec<(EthUcyScene, WindowSet)> = EthUcyScene::ALL
            .iter()
            .map(|&scene| {
                WindowSet::eth_ucy(&root, scene, Split::Train, cfg)
                    .with_context(|| {
                        format!("loading the {scene} train split from {}", root.display())
                    })
                    .map(|set| (scene, set))
            })
            .collect::<Result<_>>()?;
        let first = grid.len();
        for &angle in &args.angles {
            for &speed in &args.speeds {
                let spread = ConstantVelocity {
                    angle_std_deg: angle,
                    speed_std: speed,
                };
                let cv = CvPredictor::new(0.4, cfg.obs_len, pred_len).with_model(spread);
                let mut per = [Vec::new(), Vec::new()];
                for (scene, set) in &sets {
                    let plan = EvalPlan {
                        samples: args.samples as usize,
                        protocols: protocols.to_vec(),
                        collisions: false,
                        modes: None,
                        seed: args.seed,
                        stream: *scene as u64,
                    };
                    let o = evaluate_windows_with(&cv, &set.windows, &cfg, &plan)?;
                    for (i, s) in o.summaries.iter().enumerate() {
                        per[i].push((scene.name().to_string(), s.ade, s.fde));
                    }
                }
                let score = |splits: Vec<(String, f64, f64)>| {
                    let n = splits.len() as f64;
                    Score {
                        ade: splits.iter().map(|s| s.1).sum::<f64>() / n,
                        fde: splits.iter().map(|s| s.2).sum::<f64>() / n,
                        splits,
                    }
                };
                let [scene, agent] = per;
                let point = GridPoint {
                    pred_len,
                    angle_std_deg: angle,
                    speed_std: speed,
                    scene: score(scene),
                    agent: score(agent),
                };
                eprintln!(
                    "pred {pred_len} angle {angle} speed {speed}: train AVG ADE/FDE scene {:.4}/{:.4} agent {:.4}/{:.4}",
                    point.scene.ade, point.scene.fde, point.agent.ade, point.agent.fde
                );
                grid.push(point);
            }
        }
        let points = &grid[first..];
        let zero = points
            .iter()
            .find(|g| g.angle_std_deg == 0.0 && g.speed_std == 0.0);
        for protocol in protocols {
            let pick = |g: &GridPoint| match protocol {
                Protocol::Scene => g.scene.clone(),
                Protocol::Agent => g.agent.clone(),
            };
            let mut chosen = &points[0];
            for g in points {
                if pick(g).ade < pick(chosen).ade {
                    chosen = g;
                }
            }
            let s = pick(chosen);
            best.push(Best {
                pred_len,
                protocol,
                angle_std_deg: chosen.angle_std_deg,
                speed_std: chosen.speed_std,
                ade: s.ade,
                fde: s.fde,
                cv_ade: zero.map(|z| pick(z).ade),
            });
        }
    }
    let report = Report {
        split: Split::Train.name(),
        criterion: CRITERION,
        samples: args.samples,
        seed: args.seed,
        best,
        grid,
    };
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        Format::Table => write_table(&mut out, &report, args)?,
    }
    Ok(())
}

fn write_table(out: &mut impl Write, r: &Report, args: &TuneCvArgs) -> Result<()> {
    writeln!(
        out,
        "CV-S spread chosen on the {} splits: minimises the {}; best of {}, seed {}\n",
        r.split, r.criterion, r.samples, r.seed
    )?;
    writeln!(
        out,
        "| pred | protocol | angle σ (°) | speed σ | train AVG ADE | train AVG FDE | no spread ADE |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|")?;
    for b in &r.best {
        writeln!(
            out,
            "| {} | {} | {} | {} | {:.4} | {:.4} | {} |",
            b.pred_len,
            b.protocol,
            b.angle_std_deg,
            b.speed_std,
            b.ade,
            b.fde,
            b.cv_ade.map_or("—".into(), |v| format!("{v:.4}"))
        )?;
    }
    for &pred_len in &args.pred_len {
        for protocol in [Protocol::Scene, Protocol::Agent] {
            writeln!(
                out,
                "\npred {pred_len}, {protocol} protocol: train AVG ADE (rows: angle σ °, columns: speed σ)\n"
            )?;
            write!(out, "| angle \\ speed |")?;
            for s in &args.speeds {
                write!(out, " {s} |")?;
            }
            writeln!(out)?;
            writeln!(out, "|---|{}", "---|".repeat(args.speeds.len()))?;
            for &a in &args.angles {
                write!(out, "| {a} |")?;
                for &s in &args.speeds {
                    let g = r.grid.iter().find(|g| {
                        g.pred_len == pred_len && g.angle_std_deg == a && g.speed_std == s
                    });
                    let v = g.map(|g| match protocol {
                        Protocol::Scene => g.scene.ade,
                        Protocol::Agent => g.agent.ade,
                    });
                    write!(out, " {} |", v.map_or("—".into(), |v| format!("{v:.4}")))?;
                }
                writeln!(out)?;
            }
        }
    }
    Ok(())
}
