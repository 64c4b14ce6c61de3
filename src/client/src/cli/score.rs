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
use neurosym_core::cafe_windows::cafe_rows;
use neurosym_core::dataset::{Row, read_eth_ucy};
use neurosym_core::metrics::{Evaluation, MetricSummary, Protocol, window_errors};
use neurosym_core::rng::Rng;
use neurosym_core::track::Point;
use neurosym_core::window::{SceneWindow, WindowConfig, windows_from_rows};
use neurosym_proto::{Forecast, Horizon, Snapshot};
use serde::Serialize;

use super::online::{CodecArg, ConnectArgs, OutputFormat};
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
    /// Request codec.
    #[arg(long, value_enum, default_value_t = CodecArg::Bincode)]
    pub codec: CodecArg,
    /// Output format: a table, or one JSON object.
    #[arg(long, value_enum, default_value_t = OutputFormat::Table)]
    pub format: OutputFormat,
    /// Connection flags.
    #[command(flatten)]
    pub connect: ConnectArgs,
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

/// The snapshot that asks for window `index` of a run with `args`.
fn window_request(args: &ScoreArgs, name: &str, index: usize, w: &SceneWindow) -> Snapshot {
    let mut snapshot = window_snapshot(name, w);
    snapshot.options.samples = Some(args.samples);
    snapshot.options.horizon = Some(Horizon::Steps(args.pred_len as u32));
    snapshot.options.seed = Some(Rng::with_stream(args.seed, index as u64).next_u64());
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
    let (mut served_as, mut samples) = (String::new(), 0);
    for (i, w) in windows.iter().enumerate() {
        let snapshot = window_request(args, "score", i, w);
        let forecast = client
            .predict(&snapshot, model)
            .await
            .with_context(|| format!("window {i} with {model}"))?;
        let (predicted, k) = reply_samples(&forecast, &snapshot, args.pred_len)?;
        let gt = w.tail(obs_len);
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
    Ok(ModelScore {
        model: model.to_string(),
        served_as,
        samples,
        summary: evaluation.summary(),
    })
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
    Ok(())
}

/// `neurosym score`: reads the windows, asks every model for each, prints the scores.
pub async fn run(args: &ScoreArgs, mut out: impl Write) -> anyhow::Result<u8> {
    ensure!(args.pred_len > 0, "--pred-len must be > 0");
    ensure!(args.samples > 0, "--samples must be > 0");
    let windows = read_windows(&args.tracks, args.tracks_format, args.pred_len)
        .with_context(|| format!("reading {}", args.tracks.display()))?;
    ensure!(
        !windows.is_empty(),
        "{} has no window of 2+ agents present for all {} frames",
        args.tracks.display(),
        WindowConfig::sgan(args.pred_len).seq_len()
    );
    let client = args.connect.connect(args.codec.into(), true).await?;
    let mut scores = Vec::new();
    for model in &args.models {
        scores.push(score_model(&client, args, model, &windows).await?);
    }
    match args.format {
        OutputFormat::Table => write_table(&scores, args, &mut out)?,
        OutputFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &scores)?;
            writeln!(out)?;
        }
    }
    Ok(0)
}
