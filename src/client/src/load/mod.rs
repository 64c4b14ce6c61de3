//! `neurosym load`: the load tester. Drives a server with forecasts, open loop at a fixed
//! arrival rate (`--rate`) or closed loop with C requesters (`--concurrency`), and reports
//! throughput, latency quantiles (HDR histogram, µs), errors by code, and the server's own
//! queue, inference and batch figures over the run.
//!
//! It targets this machine by default: without `-e` or a zenoh config file it connects only to
//! [`DEFAULT_ENDPOINT`], with multicast and gossip scouting off.
//!
//! # Layout
//! - [`schedule`]: the open-loop timeline and its pacer.
//! - [`scene`]: synthetic walkers and replayed ETH/UCY windows.
//! - [`driver`]: open- and closed-loop drives.
//! - [`recorder`]: per-query outcomes and HDR histograms.
//! - [`server_side`]: the servers' side of a run, from their stats before and after.
//! - [`report`]: the summary, as a table or JSON.

pub mod driver;
pub mod recorder;
pub mod report;
pub mod scene;
pub mod schedule;
pub mod server_side;

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use neurosym_core::dataset::{EthUcyScene, data_root};
use neurosym_proto::Snapshot;

use crate::cli::online::{CodecArg, OutputFormat};
use crate::client::Client;
use crate::options::ClientOptions;
use crate::zenoh_args::ZenohArgs;
use driver::{Drive, Plan};
use report::{Report, RunInfo};
use server_side::ServerSide;

/// Where `neurosym load` connects when no peer is named: a server or zenohd router on this
/// machine at zenoh's usual port (start the server with `-l tcp/127.0.0.1:7447`).
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// Hard cap of `--requests`.
pub const MAX_REQUESTS: u64 = 10_000_000;

/// Hard cap of `--duration`, seconds (one hour).
pub const MAX_DURATION_S: f64 = 3600.0;

/// Hard cap of `--warmup`, seconds.
pub const MAX_WARMUP_S: f64 = 600.0;

/// Hard cap of `--rate`, queries per second.
pub const MAX_RATE: f64 = 1_000_000.0;

/// How long the tester waits for a server's liveliness token before giving up.
const DISCOVERY_WAIT: Duration = Duration::from_secs(5);

/// `--replay` values: the ETH/UCY leave-one-out scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReplayArg {
    /// ETH (biwi_eth).
    Eth,
    /// HOTEL (biwi_hotel).
    Hotel,
    /// UNIV (students001, students003).
    Univ,
    /// ZARA1 (crowds_zara01).
    Zara1,
    /// ZARA2 (crowds_zara02).
    Zara2,
}

impl From<ReplayArg> for EthUcyScene {
    fn from(r: ReplayArg) -> Self {
        match r {
            ReplayArg::Eth => EthUcyScene::Eth,
            ReplayArg::Hotel => EthUcyScene::Hotel,
            ReplayArg::Univ => EthUcyScene::Univ,
            ReplayArg::Zara1 => EthUcyScene::Zara1,
            ReplayArg::Zara2 => EthUcyScene::Zara2,
        }
    }
}

fn parse_seconds(s: &str, max: f64) -> Result<Duration, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if !(0.0..=max).contains(&v) {
        return Err(format!("{v} s is outside 0..={max} s"));
    }
    Ok(Duration::from_secs_f64(v))
}

fn parse_duration(s: &str) -> Result<Duration, String> {
    let d = parse_seconds(s, MAX_DURATION_S)?;
    if d.is_zero() {
        return Err("the duration must be positive".into());
    }
    Ok(d)
}

fn parse_warmup(s: &str) -> Result<Duration, String> {
    parse_seconds(s, MAX_WARMUP_S)
}

fn parse_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("{s:?} is not a rate"))?;
    if !(v > 0.0 && v <= MAX_RATE) {
        return Err(format!("the rate must be in (0, {MAX_RATE}] queries/s"));
    }
    Ok(v)
}

/// Arguments of `neurosym load`.
#[derive(Debug, Clone, Args)]
pub struct LoadArgs {
    /// Open loop: send this many queries per second on a fixed timeline, whatever the
    /// replies do; latency counts from each query's intended send time, so a stalled server
    /// shows up in the quantiles instead of slowing the test down.
    #[arg(long, value_parser = parse_rate, conflicts_with = "concurrency")]
    pub rate: Option<f64>,
    /// Closed loop: this many requesters, each sending its next query when the last one is
    /// answered (the default, with 1: a ping-pong that measures bare latency).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub concurrency: Option<u32>,
    /// Agents per synthetic scene (walkers at 1.0-1.5 m/s, 8 points 0.4 s apart).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub agents: u32,
    /// Number of distinct scenes to cycle through (synthetic, or windows of the replayed split).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub scenes: u32,
    /// Replay scenes from this ETH/UCY test split instead of synthetic ones.
    #[arg(long, value_enum)]
    pub replay: Option<ReplayArg>,
    /// Data root of the datasets for --replay [default: $NEUROSYM_DATA, else the checkout's data/].
    #[arg(long, value_name = "DIR")]
    pub data_root: Option<PathBuf>,
    /// Seed of the synthetic scenes and of every request's sampler.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Samples K per agent [default: the server's].
    #[arg(long)]
    pub samples: Option<u32>,
    /// Horizon in model steps [default: the model's].
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Per-person modes K asked for in every query [default: none, joint samples only].
    #[arg(long)]
    pub modes: Option<u32>,
    /// Joint draws M the modes are reduced from [default: the server's `modes.draws`].
    #[arg(long, requires = "modes")]
    pub draws: Option<u32>,
    /// Model to query (a name, an alias, or `default`).
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Request codec.
    #[arg(long, value_enum, default_value_t = CodecArg::Bincode)]
    pub codec: CodecArg,
    /// Stop after this many queries (at most 10 million).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_REQUESTS))]
    pub requests: Option<u64>,
    /// Stop sending after this many seconds (at most 3600).
    #[arg(long, default_value = "10", value_parser = parse_duration, value_name = "SECONDS")]
    pub duration: Duration,
    /// Run this long first, unmeasured, to warm up connections and the server (at most 600).
    #[arg(long, default_value = "1", value_parser = parse_warmup, value_name = "SECONDS")]
    pub warmup: Duration,
    /// Per-query timeout, milliseconds; a query past it counts as `timeout`.
    #[arg(long, default_value_t = 2000, value_name = "MS")]
    pub timeout_ms: u64,
    /// Retries on another replica (0: every failure is counted, none hidden).
    #[arg(long, default_value_t = 0)]
    pub retries: u32,
    /// Report format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Table)]
    pub format: OutputFormat,
    /// Write the run's scenes to FILE (a JSON array of snapshots) and exit without
    /// connecting: the same scenes for an in-process benchmark.
    #[arg(long, value_name = "FILE")]
    pub write_scenes: Option<PathBuf>,
    /// Zenoh session flags (without -e or -c: only tcp/127.0.0.1:7447).
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

/// A load run, ready to go.
#[derive(Debug, Clone)]
pub struct LoadConfig {
    /// Open or closed loop.
    pub drive: Drive,
    /// What to send and for how long.
    pub plan: Plan,
    /// Unmeasured run before the measured one.
    pub warmup: Duration,
    /// The scenes to cycle through (not empty).
    pub scenes: Vec<Snapshot>,
    /// What the scenes are, for the report.
    pub scenes_desc: String,
}

impl LoadArgs {
    /// The client options of the run.
    pub fn client_options(&self) -> ClientOptions {
        ClientOptions {
            codec: self.codec.into(),
            timeout: Duration::from_millis(self.timeout_ms),
            retries: self.retries,
            ..ClientOptions::default()
        }
    }

    /// The run these arguments describe, with its scenes built (or read).
    pub fn config(&self) -> anyhow::Result<LoadConfig> {
        let (scenes, scenes_desc) = match self.replay {
            Some(replay) => {
                let root = data_root(self.data_root.as_deref());
                let scene = EthUcyScene::from(replay);
                let scenes = scene::replay_scenes(&root, scene, self.scenes as usize)
                    .with_context(|| {
                        format!("reading the {scene} test split under {}", root.display())
                    })?;
                let desc = format!("{} windows of the {scene} test split", scenes.len());
                (scenes, desc)
            }
            None => {
                let scenes =
                    scene::synthetic_scenes(self.agents as usize, self.seed, self.scenes as usize);
                let desc = format!(
                    "{} synthetic scenes of {} agents",
                    scenes.len(),
                    self.agents
                );
                (scenes, desc)
            }
        };
        if scenes.is_empty() {
            bail!("no scenes to send");
        }
        let drive = match (self.rate, self.concurrency) {
            (Some(rate), _) => Drive::Open { rate },
            (None, c) => Drive::Closed {
                concurrency: c.unwrap_or(1),
            },
        };
        let opts = self.client_options();
        Ok(LoadConfig {
            drive,
            plan: Plan {
                model: self.model.clone(),
                samples: self.samples,
                horizon: self.horizon,
                modes: self.modes,
                draws: self.draws,
                seed: self.seed,
                requests: self.requests.unwrap_or(MAX_REQUESTS),
                duration: self.duration,
                // Long enough for every query out to end by itself (a predict's bound, retries
                // and waits included).
                drain: opts.predict_bound() + Duration::from_secs(1),
            },
            warmup: self.warmup,
            scenes,
            scenes_desc,
        })
    }
}

/// Runs `cfg` with `client`: waits for a server, warms up, reads the servers' stats, drives the
/// measured run, reads the stats again, and sums it all up.
pub async fn run_load(client: &Client, cfg: LoadConfig) -> anyhow::Result<Report> {
    if client.wait_for_replicas(1, DISCOVERY_WAIT).await == 0 {
        bail!(
            "no neurosym server found within {} s (is one running and reachable? without -e, \
             neurosym load only connects to {DEFAULT_ENDPOINT})",
            DISCOVERY_WAIT.as_secs()
        );
    }
    let scenes = Arc::new(cfg.scenes);
    if !cfg.warmup.is_zero() {
        let warm = Plan {
            duration: cfg.warmup,
            ..cfg.plan.clone()
        };
        driver::run(client, scenes.clone(), &warm, cfg.drive).await;
    }
    let before = client.stats_all().await.ok();
    let outcome = driver::run(client, scenes, &cfg.plan, cfg.drive).await;
    // The server counts a reply just after sending it: give the last ones a moment.
    tokio::time::sleep(Duration::from_millis(20)).await;
    let after = client.stats_all().await.ok();
    let server = match (before, after) {
        (Some(before), Some(after)) => Some(ServerSide::between(&before, &after)),
        _ => None,
    };
    let opts = client.options();
    let (mode, rate, concurrency) = match cfg.drive {
        Drive::Open { rate } => ("open", Some(rate), None),
        Drive::Closed { concurrency } => ("closed", None, Some(concurrency)),
    };
    let run = RunInfo {
        mode,
        rate,
        concurrency,
        model: cfg.plan.model.clone(),
        codec: opts.codec.to_string(),
        scenes: cfg.scenes_desc,
        samples: cfg.plan.samples,
        horizon: cfg.plan.horizon,
        modes: cfg.plan.modes,
        draws: cfg.plan.draws,
        warmup_s: cfg.warmup.as_secs_f64(),
    };
    Ok(Report::new(run, &outcome.recorder, outcome.elapsed, server))
}

/// `neurosym load`: connects (to [`DEFAULT_ENDPOINT`] unless told otherwise), runs, and writes
/// the report. Exit code 0 when the run completed, whatever the errors it counted.
pub async fn run(args: &LoadArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let cfg = args.config()?;
    if let Some(path) = &args.write_scenes {
        let json = serde_json::to_vec(&cfg.scenes)?;
        std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?;
        return Ok(0);
    }
    let zenoh_args = args.zenoh.or_only(DEFAULT_ENDPOINT);
    let zenoh = zenoh::Config::try_from(&zenoh_args).context("building the zenoh configuration")?;
    let client = Client::connect(zenoh, args.client_options()).await?;
    let report = run_load(&client, cfg).await?;
    match args.format {
        OutputFormat::Table => report.write_table(&mut out)?,
        OutputFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &report)?;
            writeln!(out)?;
        }
    }
    out.flush()?;
    if let Err(e) = client.close().await {
        tracing::debug!(cause = %e, "closing the session");
    }
    Ok(0)
}
