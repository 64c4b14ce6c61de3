//! `neurosym score`: how good a running service's forecasts are on recorded trajectories.
//!
//! Every window of a tracks file (8 observed points 0.4 s apart, then `--pred-len` future points:
//! Social GAN's windows, as `neurosym-train eval` cuts them) goes to the service as a snapshot of
//! its observed part; the reply's K samples are scored against the recorded future with the
//! evaluation's best-of-K metrics (scene or agent protocol). So a deployment can be checked on
//! data of its own site, through the very service the planners use, for several models side by
//! side. Window `i` is asked with seed `Rng::with_stream(--seed, i)`, so a run is reproducible.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, ensure};
use clap::{Args, ValueEnum};
use neurosym_core::cafe_windows::{cafe_rows, time_split};
use neurosym_core::dataset::{Row, Split, read_eth_ucy};
use neurosym_core::metrics::{Evaluation, MetricSummary, Protocol, window_errors};
use neurosym_core::mode_metrics::{ModeEvaluation, ModeSummary, mode_errors};
use neurosym_core::modes::Mode;
use neurosym_core::rng::Rng;
use neurosym_core::track::Point;
use neurosym_core::window::{SceneWindow, WindowConfig, windows_from_rows};
use neurosym_proto::{Forecast, Horizon, Snapshot};
use serde::Serialize;

use super::online::{OnlineArgs, OutputFormat};
use crate::client::Client;
use crate::load::scene::window_snapshot;

/// `--tracks-format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TracksFormat {
    /// ETH/UCY text: `frame ped x y` per line, whitespace-separated (Social GAN's files).
    EthUcy,
    /// JRDB-Traj CSV (`data/jrdb/`): frame, pedestrian, x, y, ... per line, 2.5 Hz rows.
    Jrdb,
}

/// Arguments of `neurosym score`.
#[derive(Debug, Clone, Args)]
pub struct ScoreArgs {
    /// The recorded trajectories, one file at 2.5 Hz (0.4 s per row step).
    #[arg(long, value_name = "FILE")]
    pub tracks: PathBuf,
    /// Format of `--tracks`.
    #[arg(long, value_enum, default_value_t = TracksFormat::EthUcy)]
    pub tracks_format: TracksFormat,
    /// Models to score, comma-separated (names, aliases, `default`, `cv`).
    #[arg(long, value_delimiter = ',', default_value = "default")]
    pub models: Vec<String>,
    /// Predicted steps scored (0.4 s each).
    #[arg(long, default_value_t = 12)]
    pub pred_len: usize,
    /// Samples K asked of every model (a deterministic model answers 1).
    #[arg(long, default_value_t = 20)]
    pub samples: u32,
    /// Which sample is scored: `scene` (the one best for the whole window) or `agent` (the best
    /// per agent).
    #[arg(long, default_value_t = Protocol::Scene)]
    pub protocol: Protocol,
    /// Run seed (window `i` is asked with its own seed drawn from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Which windows: `all`, or one split in time (`train`, `val`, `test`: sorted by start, the
    /// first 80 %, the next 10 %, the rest; `neurosym_core::cafe_windows::time_split`).
    #[arg(long, default_value = "all")]
    pub split: String,
    /// Also score per-person modes at these K (comma-separated, e.g. 1,6,10,20): one request
    /// per K and window, each with `options.modes` = K and the same seed (docs/metrics.md).
    #[arg(long, value_delimiter = ',')]
    pub modes: Vec<u32>,
    /// Joint draws M the server reduces to modes (`options.draws`; default: the server's).
    #[arg(long)]
    pub draws: Option<u32>,
    /// Codec, output format and connection.
    #[command(flatten)]
    pub online: OnlineArgs,
}

/// One model's score.
#[derive(Debug, Clone, Serialize)]
pub struct ModelScore {
    /// The model asked.
    pub model: String,
    /// The model's name and version in the replies.
    pub served_as: String,
    /// Samples per agent in the replies.
    pub samples: usize,
    /// ADE/FDE and their spread over agent-windows, metres.
    #[serde(flatten)]
    pub summary: MetricSummary,
    /// The modes' metrics per K asked (`--modes`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModeSummary>,
}

/// The windows of `path` for `pred_len` future steps.
pub fn read_windows(
    path: &Path,
    format: TracksFormat,
    pred_len: usize,
) -> anyhow::Result<Vec<SceneWindow>> {
    let rows: Vec<Row> = match format {
        TracksFormat::EthUcy => read_eth_ucy(path)?,
        TracksFormat::Jrdb => cafe_rows(path)?,
    };
    Ok(windows_from_rows(&rows, &WindowConfig::sgan(pred_len), 0))
}

/// The windows of `--split`: all, or one split in time.
fn select_split(windows: Vec<SceneWindow>, split: &str) -> anyhow::Result<Vec<SceneWindow>> {
    if split == "all" {
        return Ok(windows);
    }
    let split: Split = split.parse().context("--split (all, train, val, test)")?;
    Ok(time_split(windows, split))
}

/// The snapshot that asks for window `index` of a run with `args`.
fn window_request(args: &ScoreArgs, name: &str, index: usize, w: &SceneWindow) -> Snapshot {
    let mut snapshot = window_snapshot(name, w);
    snapshot.options.samples = Some(args.samples);
    snapshot.options.horizon = Some(Horizon::Steps(args.pred_len as u32));
    snapshot.options.seed = Some(Rng::with_stream(args.seed, index as u64).next_u64());
    snapshot.options.draws = args.draws;
    snapshot
}

/// The reply's samples in the order `window_errors` reads them: `(sample * pred_len + t) * p +
/// agent`, agents in the window's order (matched by id).
fn reply_samples(
    forecast: &Forecast,
    snapshot: &Snapshot,
    pred_len: usize,
) -> anyhow::Result<(Vec<Point>, usize)> {
    let p = snapshot.agents.len();
    let agents = snapshot
        .agents
        .iter()
        .map(|a| {
            forecast
                .agents
                .iter()
                .find(|f| f.id == a.id)
                .with_context(|| format!("the reply has no forecast for agent {}", a.id))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let k = agents[0].samples.len();
    ensure!(k > 0, "the reply has no samples");
    let mut out = vec![[0.0; 2]; k * pred_len * p];
    for (a, agent) in agents.iter().enumerate() {
        ensure!(
            agent.samples.len() == k && agent.samples.iter().all(|s| s.len() == pred_len),
            "agent {}: expected {k} samples of {pred_len} points",
            agent.id
        );
        for (s, sample) in agent.samples.iter().enumerate() {
            for (t, pt) in sample.iter().enumerate() {
                out[(s * pred_len + t) * p + a] = *pt;
            }
        }
    }
    Ok((out, k))
}

/// Scores `model` on `windows` through `client`.
async fn score_model(
    client: &Client,
    args: &ScoreArgs,
    model: &str,
    windows: &[SceneWindow],
) -> anyhow::Result<ModelScore> {
    let obs_len = WindowConfig::sgan(args.pred_len).obs_len;
    let mut evaluation = Evaluation::new(args.protocol, args.pred_len);
    let mut modes = vec![ModeEvaluation::default(); args.modes.len()];
    let (mut served_as, mut samples) = (String::new(), 0);
    for (i, w) in windows.iter().enumerate() {
        let gt = w.tail(obs_len);
        let mut snapshot = window_request(args, "score", i, w);
        // One request per K (the same seed, so the same draws); the first one's samples are scored.
        let asks: Vec<Option<u32>> = match args.modes.is_empty() {
            true => vec![None],
            false => args.modes.iter().copied().map(Some).collect(),
        };
        for (j, k) in asks.into_iter().enumerate() {
            snapshot.options.modes = k;
            let forecast = client
                .predict(&snapshot, model)
                .await
                .with_context(|| format!("window {i} with {model}"))?;
            if j == 0 {
                let (predicted, k) = reply_samples(&forecast, &snapshot, args.pred_len)?;
                evaluation.add(&window_errors(
                    &predicted,
                    gt,
                    k,
                    args.pred_len,
                    w.num_agents(),
                ));
                served_as = format!("{} {}", forecast.model.name, forecast.model.version);
                samples = k;
            }
            if k.is_some() {
                add_modes(&mut modes[j], &forecast, &snapshot, gt)?;
            }
        }
    }
    Ok(ModelScore {
        model: model.to_string(),
        served_as,
        samples,
        summary: evaluation.summary(),
        modes: args
            .modes
            .iter()
            .zip(&modes)
            .map(|(k, m)| m.summary(*k as usize))
            .collect(),
    })
}

/// Scores the reply's modes of every agent of the window (`truth` time-major, snapshot order).
fn add_modes(
    sum: &mut ModeEvaluation,
    forecast: &Forecast,
    snapshot: &Snapshot,
    truth: &[Point],
) -> anyhow::Result<()> {
    let p = snapshot.agents.len();
    for (a, agent) in snapshot.agents.iter().enumerate() {
        let f = forecast
            .agents
            .iter()
            .find(|f| f.id == agent.id)
            .with_context(|| format!("the reply has no forecast for agent {}", agent.id))?;
        let modes: Vec<Mode> = f
            .modes
            .iter()
            .map(|m| Mode {
                path: m.path.clone(),
                confidence: m.confidence,
            })
            .collect();
        let gt: Vec<Point> = (0..truth.len() / p).map(|t| truth[t * p + a]).collect();
        let e = mode_errors(&modes, &gt)
            .with_context(|| format!("the reply has no modes for agent {}", agent.id))?;
        sum.add(&e);
    }
    Ok(())
}

/// Writes the scores as a Markdown table.
fn write_table(
    scores: &[ModelScore],
    args: &ScoreArgs,
    mut out: impl Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{}: pred {} ({:.1} s), best of K, {} protocol",
        args.tracks.display(),
        args.pred_len,
        args.pred_len as f64 * 0.4,
        args.protocol
    )?;
    writeln!(
        out,
        "| model | served as | K | windows | agents | ADE | FDE | DE-STD |"
    )?;
    writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|")?;
    for s in scores {
        let m = &s.summary;
        writeln!(
            out,
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} |",
            s.model, s.served_as, s.samples, m.n_windows, m.n_agents, m.ade, m.fde, m.de_std
        )?;
    }
    if scores.iter().all(|s| s.modes.is_empty()) {
        return Ok(());
    }
    writeln!(out, "\nper-person modes:")?;
    writeln!(out, "{}", ModeSummary::markdown_header("model"))?;
    for s in scores {
        for m in &s.modes {
            writeln!(out, "{}", m.markdown_row(&s.model))?;
        }
    }
    Ok(())
}

/// `neurosym score`: reads the windows, asks every model for each, prints the scores.
pub async fn run(args: &ScoreArgs, mut out: impl Write) -> anyhow::Result<u8> {
    ensure!(args.pred_len > 0, "--pred-len must be > 0");
    ensure!(args.samples > 0, "--samples must be > 0");
    ensure!(
        !args.modes.contains(&0),
        "--modes must be at least 1 (options.modes = 0 is a bad request)"
    );
    let windows = read_windows(&args.tracks, args.tracks_format, args.pred_len)
        .with_context(|| format!("reading {}", args.tracks.display()))?;
    let windows = select_split(windows, &args.split)?;
    ensure!(
        !windows.is_empty(),
        "{} has no window of 2+ agents present for all {} frames",
        args.tracks.display(),
        WindowConfig::sgan(args.pred_len).seq_len()
    );
    let client = args.online.connect(true).await?;
    let mut scores = Vec::new();
    for model in &args.models {
        scores.push(score_model(&client, args, model, &windows).await?);
    }
    match args.online.format {
        OutputFormat::Table => write_table(&scores, args, &mut out)?,
        OutputFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &scores)?;
            writeln!(out)?;
        }
    }
    Ok(0)
}
