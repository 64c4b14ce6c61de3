//! `neurosym predict`: sends a scene file (a JSON `Snapshot`) to the service and prints the
//! forecast, as a short table (per agent: where the samples end, how far they spread, and the
//! path of the first sample) or as the full JSON reply.

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use neurosym_proto::{AgentForecast, Codec, DecodeLimits, Forecast, Point2, Snapshot};

use super::forecast_flags::ForecastFlags;

use super::online::{OnlineArgs, OutputFormat};

/// Largest scene file read, bytes (the server applies its own, smaller, payload limit).
const MAX_SCENE_BYTES: usize = 64 << 20;

/// Paths up to this many points are printed whole; longer ones lose their middle.
const PATH_POINTS_SHOWN: usize = 12;

/// Arguments of `neurosym predict`.
#[derive(Debug, Clone, Args)]
pub struct PredictArgs {
    /// The scene: a JSON `Snapshot` file (see examples/scene-*.json); `-` reads standard input.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// Model to ask: a name, an alias, or `default`.
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Forecast options (each overrides the scene's own).
    #[command(flatten)]
    pub forecast: ForecastFlags,
    /// Codec, output format and connection.
    #[command(flatten)]
    pub online: OnlineArgs,
}

impl PredictArgs {
    /// Applies the option flags to `snapshot`.
    pub fn apply(&self, snapshot: &mut Snapshot) {
        self.forecast.apply(&mut snapshot.options);
    }
}

/// Reads a JSON snapshot from `path` (`-`: standard input).
pub fn read_scene(path: &Path) -> anyhow::Result<Snapshot> {
    let mut bytes = Vec::new();
    if path == Path::new("-") {
        io::stdin()
            .lock()
            .read_to_end(&mut bytes)
            .context("reading the scene from standard input")?;
    } else {
        bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    }
    Codec::Json
        .decode::<Snapshot>(&bytes, &DecodeLimits::new(MAX_SCENE_BYTES))
        .with_context(|| format!("{} is not a JSON snapshot", path.display()))
}

/// Where one agent's samples end and how they spread.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentSummary {
    /// The agent's id.
    pub id: String,
    /// Mean of the samples' final positions.
    pub final_mean: Point2,
    /// Root-mean-square distance of the final positions from their mean, metres (0 for K = 1).
    pub spread: f64,
    /// The first sample's path.
    pub path: Vec<Point2>,
}

/// The summary of one agent's forecast; `None` when it has no sample or empty samples.
pub fn summarize(agent: &AgentForecast) -> Option<AgentSummary> {
    let finals: Vec<Point2> = agent
        .samples
        .iter()
        .filter_map(|s| s.last().copied())
        .collect();
    if finals.is_empty() {
        return None;
    }
    let n = finals.len() as f64;
    let mean = [
        finals.iter().map(|p| p[0]).sum::<f64>() / n,
        finals.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let msd = finals
        .iter()
        .map(|p| (p[0] - mean[0]).powi(2) + (p[1] - mean[1]).powi(2))
        .sum::<f64>()
        / n;
    Some(AgentSummary {
        id: agent.id.clone(),
        final_mean: mean,
        spread: msd.sqrt(),
        path: agent.samples.first().cloned().unwrap_or_default(),
    })
}

fn path_text(path: &[Point2]) -> String {
    let point = |p: &Point2| format!("{:.2},{:.2}", p[0], p[1]);
    if path.len() <= PATH_POINTS_SHOWN {
        return path.iter().map(point).collect::<Vec<_>>().join(" ");
    }
    let head: Vec<String> = path[..PATH_POINTS_SHOWN - 2].iter().map(point).collect();
    let tail: Vec<String> = path[path.len() - 2..].iter().map(point).collect();
    format!("{} ... {}", head.join(" "), tail.join(" "))
}

/// Writes a forecast as a short table.
pub fn write_table(forecast: &Forecast, mut out: impl Write) -> io::Result<()> {
    let k = forecast.agents.first().map_or(0, |a| a.samples.len());
    let t = &forecast.timings;
    writeln!(
        out,
        "forecast {} by {} {}: {} steps of {} s, {} sample(s) per agent; server {:.2} ms \
         (queue {:.2}, forward {:.2}, batch of {})",
        forecast.request_id,
        forecast.model.name,
        forecast.model.version,
        forecast.horizon,
        forecast.time_step,
        k,
        t.total_us as f64 / 1000.0,
        t.queue_us as f64 / 1000.0,
        t.inference_us as f64 / 1000.0,
        t.batch_size,
    )?;
    let width = forecast
        .agents
        .iter()
        .map(|a| a.id.len())
        .max()
        .unwrap_or(5)
        .max(5);
    writeln!(
        out,
        "{:<width$}  {:>8}  {:>8}  {:>6}  path of sample 1 (x,y per step, {})",
        "agent", "final x", "final y", "spread", forecast.frame_id
    )?;
    for agent in &forecast.agents {
        match summarize(agent) {
            Some(s) => writeln!(
                out,
                "{:<width$}  {:>8.2}  {:>8.2}  {:>6.2}  {}",
                s.id,
                s.final_mean[0],
                s.final_mean[1],
                s.spread,
                path_text(&s.path)
            )?,
            None => writeln!(out, "{:<width$}  (no samples)", agent.id)?,
        }
    }
    write_modes(forecast, width, &mut out)?;
    for w in &forecast.warnings {
        match &w.agent {
            Some(agent) => writeln!(out, "warning {} ({agent}): {}", w.code, w.message)?,
            None => writeln!(out, "warning {}: {}", w.code, w.message)?,
        }
    }
    Ok(())
}

/// Writes each agent's modes (when the forecast has any): confidence, end point and path.
fn write_modes(forecast: &Forecast, width: usize, mut out: impl Write) -> io::Result<()> {
    if forecast.agents.iter().all(|a| a.modes.is_empty()) {
        return Ok(());
    }
    writeln!(
        out,
        "{:<width$}  {:>4}  {:>5}  {:>8}  {:>8}  path of the mode",
        "agent", "mode", "conf", "final x", "final y"
    )?;
    for agent in &forecast.agents {
        for (i, mode) in agent.modes.iter().enumerate() {
            let end = mode.path.last().copied().unwrap_or_default();
            writeln!(
                out,
                "{:<width$}  {:>4}  {:>5.2}  {:>8.2}  {:>8.2}  {}",
                agent.id,
                i + 1,
                mode.confidence,
                end[0],
                end[1],
                path_text(&mode.path)
            )?;
        }
    }
    Ok(())
}

/// `neurosym predict`: reads the scene, asks the service, prints the forecast. Exit code 0;
/// failures are returned as errors (a server error reply as a [`ClientError::Server`]).
///
/// [`ClientError::Server`]: crate::ClientError::Server
pub async fn run(args: &PredictArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let mut snapshot = read_scene(&args.scene)?;
    args.apply(&mut snapshot);
    let client = args.online.connect(true).await?;
    let forecast = client
        .predict(&snapshot, &args.model)
        .await
        .with_context(|| format!("forecasting {} with {}", args.scene.display(), args.model))?;
    match args.online.format {
        OutputFormat::Table => write_table(&forecast, &mut out)?,
        OutputFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &forecast)?;
            writeln!(out)?;
        }
    }
    out.flush()?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use neurosym_proto::{ModelRef, Timings};

    fn agent(samples: Vec<Vec<Point2>>) -> AgentForecast {
        AgentForecast {
            id: "ped-1".into(),
            samples,
            modes: Vec::new(),
        }
    }

    #[test]
    fn summary_gives_mean_and_spread_of_final_positions() {
        let a = agent(vec![
            vec![[0.0, 0.0], [1.0, 1.0]],
            vec![[0.0, 0.0], [3.0, 1.0]],
        ]);
        let s = summarize(&a).expect("has samples");
        assert_eq!(s.final_mean, [2.0, 1.0]);
        assert!((s.spread - 1.0).abs() < 1e-12);
        assert_eq!(s.path, vec![[0.0, 0.0], [1.0, 1.0]]);
        assert!(summarize(&agent(vec![])).is_none());
        assert_eq!(
            summarize(&agent(vec![vec![[5.0, 5.0]]])).map(|s| s.spread),
            Some(0.0)
        );
    }

    #[test]
    fn table_names_every_agent_and_elides_long_paths() -> Result<(), Box<dyn std::error::Error>> {
        let long: Vec<Point2> = (0..20).map(|k| [k as f64, 0.0]).collect();
        let forecast = Forecast {
            version: 1,
            request_id: "r1".into(),
            stamp: 0.0,
            frame_id: "map".into(),
            model: ModelRef {
                name: "cv".into(),
                version: "1".into(),
            },
            time_step: 0.4,
            horizon: 20,
            agents: vec![agent(vec![long])],
            interactions: None,
            warnings: vec![],
            timings: Timings::default(),
        };
        let mut text = Vec::new();
        write_table(&forecast, &mut text)?;
        let text = String::from_utf8(text)?;
        assert!(
            text.contains("forecast r1 by cv 1: 20 steps of 0.4 s, 1 sample(s)"),
            "{text}"
        );
        assert!(text.contains("ped-1"), "{text}");
        assert!(
            text.contains("9.00,0.00 ... 18.00,0.00 19.00,0.00"),
            "{text}"
        );
        Ok(())
    }
}
