//! `neurosym stream --replay FILE`: replays an ETH/UCY track file (`frame ped x y`) through the
//! streaming mode at its frame rate: one [`Observation`] per frame on
//! `neurosym/v1/observe/<stream>`, printing what the server publishes for them (forecasts, and
//! errors) as it arrives.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use neurosym_core::dataset::{Row, read_eth_ucy};
use neurosym_proto::{Observation, ObservedAgent, PredictOptions};

use super::forecast_flags::ForecastFlags;
use super::online::{OnlineArgs, OutputFormat};
use crate::stream::{StreamEvent, StreamHandle};

/// Arguments of `neurosym stream`.
#[derive(Debug, Clone, Args)]
pub struct StreamArgs {
    /// ETH/UCY track file to replay (`frame ped x y`, e.g. data/eth_ucy/zara1/test/*.txt).
    #[arg(long, value_name = "FILE")]
    pub replay: PathBuf,
    /// Stream name: frames go to `neurosym/v1/observe/<stream>`.
    #[arg(long, default_value = "replay")]
    pub stream: String,
    /// Model the stream asks for: a name or `default`.
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Forecast options (the same for every frame's forecast).
    #[command(flatten)]
    pub forecast: ForecastFlags,
    /// Frame ids per second of the file (the Social-GAN files: 25, frames 10 apart = 0.4 s).
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Replay speed: 1 is the file's own rate, 2 twice as fast.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// First frame id to replay (default: the file's first).
    #[arg(long)]
    pub start: Option<i64>,
    /// Number of frames to replay (default: all from --start).
    #[arg(long)]
    pub frames: Option<usize>,
    /// How long to wait for the last forecasts after the last frame, milliseconds.
    #[arg(long, default_value_t = 2000)]
    pub linger_ms: u64,
    /// Codec, output format and connection.
    #[command(flatten)]
    pub online: OnlineArgs,
}

impl StreamArgs {
    /// The forecast options every frame carries.
    pub fn options(&self) -> PredictOptions {
        self.forecast.options()
    }
}

/// The frames of an ETH/UCY file: one per frame id (ascending) from `start`, at most `count`,
/// each with every pedestrian of that frame (ids as text, in file order) at stamp
/// `frame / fps`; `seq` counts from 0.
pub fn replay_frames(
    rows: &[Row],
    fps: f64,
    start: Option<i64>,
    count: Option<usize>,
    model: &str,
    options: &PredictOptions,
) -> Vec<Observation> {
    let mut frames: BTreeMap<i64, Vec<ObservedAgent>> = BTreeMap::new();
    for row in rows.iter().filter(|r| start.is_none_or(|s| r.frame >= s)) {
        frames
            .entry(row.frame)
            .or_default()
            .push(ObservedAgent::pedestrian(row.ped.to_string(), row.x, row.y));
    }
    frames
        .into_iter()
        .take(count.unwrap_or(usize::MAX))
        .enumerate()
        .map(|(seq, (frame, agents))| Observation {
            model: Some(model.to_string()),
            options: options.clone(),
            ..Observation::new(seq as u64, frame as f64 / fps, "world", agents)
        })
        .collect()
}

/// Writes one event as a line.
fn write_event(
    event: &StreamEvent,
    format: OutputFormat,
    mut out: impl Write,
) -> anyhow::Result<()> {
    match (format, event) {
        (OutputFormat::Json, StreamEvent::Forecast(f)) => serde_json::to_writer(&mut out, f)?,
        (OutputFormat::Json, StreamEvent::Error(e)) => serde_json::to_writer(&mut out, e)?,
        (OutputFormat::Table, StreamEvent::Forecast(f)) => write!(
            out,
            "forecast {} at {:.2} s by {} {}: {} agents x {} samples x {} steps; server {:.2} ms{}",
            f.request_id,
            f.stamp,
            f.model.name,
            f.model.version,
            f.agents.len(),
            f.agents.first().map_or(0, |a| a.samples.len()),
            f.horizon,
            f.timings.total_us as f64 / 1000.0,
            if f.warnings.is_empty() {
                String::new()
            } else {
                format!(" ({} warnings)", f.warnings.len())
            }
        )?,
        (OutputFormat::Table, StreamEvent::Error(e)) => {
            write!(out, "error {} {}: {}", e.request_id, e.code, e.message)?
        }
    }
    writeln!(out)?;
    Ok(())
}

/// Prints every event that has arrived; how many were forecasts and errors.
fn drain(
    stream: &StreamHandle,
    format: OutputFormat,
    mut out: impl Write,
) -> anyhow::Result<(usize, usize)> {
    let (mut forecasts, mut errors) = (0, 0);
    while let Some(event) = stream.try_next()? {
        match &event {
            StreamEvent::Forecast(_) => forecasts += 1,
            StreamEvent::Error(_) => errors += 1,
        }
        write_event(&event, format, &mut out)?;
    }
    Ok((forecasts, errors))
}

/// `neurosym stream`: replays the file, printing forecasts and errors. Exit code 0 when every
/// frame got its forecast and no error came, 1 otherwise.
pub async fn run(args: &StreamArgs, mut out: impl Write) -> anyhow::Result<u8> {
    anyhow::ensure!(
        args.fps.is_finite() && args.fps > 0.0 && args.speed.is_finite() && args.speed > 0.0,
        "--fps and --speed must be finite numbers > 0"
    );
    let rows =
        read_eth_ucy(&args.replay).with_context(|| format!("reading {}", args.replay.display()))?;
    let frames = replay_frames(
        &rows,
        args.fps,
        args.start,
        args.frames,
        &args.model,
        &args.options(),
    );
    anyhow::ensure!(!frames.is_empty(), "no frame to replay");
    let client = args.online.connect(false).await?;
    let stream = client.open_stream(&args.stream).await?;
    let (mut forecasts, mut errors) = (0, 0);
    let started = tokio::time::Instant::now();
    let first = frames[0].stamp;
    for frame in &frames {
        let at = Duration::from_secs_f64((frame.stamp - first) / args.speed);
        tokio::time::sleep_until(started + at).await;
        stream.publish(frame).await?;
        let (f, e) = drain(&stream, args.online.format, &mut out)?;
        (forecasts, errors) = (forecasts + f, errors + e);
    }
    let linger = tokio::time::Instant::now() + Duration::from_millis(args.linger_ms);
    while forecasts + errors < frames.len() {
        let left = linger.saturating_duration_since(tokio::time::Instant::now());
        match stream.next(left).await? {
            Some(event) => {
                match &event {
                    StreamEvent::Forecast(_) => forecasts += 1,
                    StreamEvent::Error(_) => errors += 1,
                }
                write_event(&event, args.online.format, &mut out)?;
            }
            None => break,
        }
    }
    out.flush()?;
    eprintln!(
        "neurosym stream: {} frames published on {}, {forecasts} forecasts and {errors} errors received",
        frames.len(),
        neurosym_proto::keys::observe(&args.stream)
    );
    Ok(u8::from(errors > 0 || forecasts < frames.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_group_rows_by_frame_id_in_order() {
        let row = |frame, ped, x| Row {
            frame,
            ped,
            x,
            y: 0.0,
        };
        let rows = [
            row(10, 1, 1.0),
            row(0, 1, 0.0),
            row(0, 2, 5.0),
            row(20, 2, 4.0),
        ];
        let frames = replay_frames(&rows, 25.0, None, None, "cv", &PredictOptions::default());
        let summary: Vec<(u64, f64, Vec<&str>)> = frames
            .iter()
            .map(|f| {
                let ids = f.agents.iter().map(|a| a.id.as_str()).collect();
                (f.seq, f.stamp, ids)
            })
            .collect();
        assert_eq!(
            summary,
            [
                (0, 0.0, vec!["1", "2"]),
                (1, 0.4, vec!["1"]),
                (2, 0.8, vec!["2"])
            ]
        );
        let later = replay_frames(
            &rows,
            25.0,
            Some(10),
            Some(1),
            "cv",
            &PredictOptions::default(),
        );
        assert_eq!((later.len(), later[0].stamp), (1, 0.4));
        assert_eq!(later[0].model.as_deref(), Some("cv"));
    }
}
