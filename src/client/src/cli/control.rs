//! `neurosym models`, `neurosym health` and `neurosym stats`: the control queries, printed as
//! short tables or as the JSON replies.

use std::io::{self, Write};

use clap::Args;
use neurosym_proto::{
    Codec, Health, HealthStatus, LatencySummary, ModelInfo, ModelList, OutcomeCounts, Stats,
    StatsWindow,
};
use serde::Serialize;

use super::online::{ConnectArgs, OutputFormat};

/// Arguments of `neurosym models` and `neurosym health`.
#[derive(Debug, Clone, Args)]
pub struct ControlArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Table)]
    pub format: OutputFormat,
    /// Connection flags.
    #[command(flatten)]
    pub connect: ConnectArgs,
}

/// Arguments of `neurosym stats`.
#[derive(Debug, Clone, Args)]
pub struct StatsArgs {
    /// The replica's zenoh id [default: every replica that answers].
    #[arg(long)]
    pub zid: Option<String>,
    /// Format and connection flags.
    #[command(flatten)]
    pub control: ControlArgs,
}

fn write_json<T: Serialize>(value: &T, mut out: impl Write) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut out, value)?;
    writeln!(out)
}

/// Writes a model list as a table: one line per model, then what each is for, then the rejected
/// files. The name and version columns widen to their longest entry (a tuned copy's version, e.g.
/// `1798093247-s1-noise0.6`, is longer than a trained file's).
pub fn write_models(list: &ModelList, mut out: impl Write) -> io::Result<()> {
    let width = |min: usize, len: fn(&ModelInfo) -> usize| {
        list.models.iter().map(len).max().unwrap_or(0).max(min)
    };
    let (nw, vw) = (width(24, |m| m.name.len()), width(12, |m| m.version.len()));
    writeln!(
        out,
        "{:<nw$} {:<vw$} {:<16} {:>4} {:>4} {:>6}  aliases",
        "model", "version", "architecture", "obs", "pred", "step"
    )?;
    for m in &list.models {
        writeln!(
            out,
            "{:<nw$} {:<vw$} {:<16} {:>4} {:>4} {:>6}  {}",
            m.name,
            m.version,
            m.architecture,
            m.obs_len,
            m.pred_len,
            m.time_step,
            m.aliases.join(", ")
        )?;
    }
    let purposes: Vec<_> = list
        .models
        .iter()
        .filter_map(|m| m.purpose.as_ref().map(|p| (&m.name, p)))
        .collect();
    if !purposes.is_empty() {
        writeln!(out, "\nask for:")?;
        // indented two, so that the purposes start under the version column unless a name is
        // longer; then they start one after the longest
        let pw = purposes
            .iter()
            .map(|(n, _)| n.len())
            .max()
            .unwrap_or(0)
            .max(nw - 2);
        for (name, purpose) in purposes {
            writeln!(out, "  {name:<pw$} {purpose}")?;
        }
    }
    for r in &list.rejected {
        writeln!(out, "rejected {}: {}", r.file, r.reason)?;
    }
    Ok(())
}

/// Writes replica healths as a table, one line per replica.
pub fn write_health(replicas: &[Health], mut out: impl Write) -> io::Result<()> {
    writeln!(
        out,
        "{:<34} {:<9} {:>10} {:>6} {:>11} {:>7}",
        "replica", "status", "uptime s", "models", "queue", "workers"
    )?;
    for h in replicas {
        let status = serde_json::to_value(h.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        writeln!(
            out,
            "{:<34} {:<9} {:>10.1} {:>6} {:>11} {:>7}",
            h.zid,
            status,
            h.uptime_s,
            h.models,
            format!("{}/{}", h.queue_depth, h.queue_capacity),
            h.workers
        )?;
    }
    Ok(())
}

fn summary(l: &LatencySummary) -> String {
    format!(
        "p50 {} p99 {} max {} µs (n {})",
        l.p50, l.p99, l.max, l.count
    )
}

/// The `name count` pairs of the error outcomes that happened.
fn errors(r: &OutcomeCounts) -> Vec<String> {
    [
        ("bad_request", r.bad_request),
        ("unknown_model", r.unknown_model),
        ("overloaded", r.overloaded),
        ("internal", r.internal),
        ("unsupported_version", r.unsupported_version),
        ("payload_too_large", r.payload_too_large),
        ("shutting_down", r.shutting_down),
        ("deadline_exceeded", r.deadline_exceeded),
    ]
    .iter()
    .filter(|(_, n)| *n > 0)
    .map(|(code, n)| format!("{code} {n}"))
    .collect()
}

/// Writes the last-minute figures of a replica, beside its since-start ones.
fn write_window(w: &StatsWindow, mut out: impl Write) -> io::Result<()> {
    let r = &w.requests;
    let rate = if w.seconds > 0.0 {
        r.total() as f64 / w.seconds
    } else {
        0.0
    };
    writeln!(
        out,
        "  last {:.0} s: {} requests ({rate:.1}/s), {} ok; {} batches",
        w.seconds,
        r.total(),
        r.ok,
        w.batches
    )?;
    let latencies = [&w.latency_us, &w.queue_us, &w.inference_us];
    write_outcomes(&mut out, "    ", r, latencies)
}

/// A block's error outcomes (when there are any), then its latency, queue and inference
/// summaries, a line each, indented by `indent`.
fn write_outcomes(
    out: &mut impl Write,
    indent: &str,
    r: &OutcomeCounts,
    [latency, queue, inference]: [&LatencySummary; 3],
) -> io::Result<()> {
    let errors = errors(r);
    if !errors.is_empty() {
        writeln!(out, "{indent}errors: {}", errors.join(", "))?;
    }
    writeln!(out, "{indent}latency   {}", summary(latency))?;
    writeln!(out, "{indent}queue     {}", summary(queue))?;
    writeln!(out, "{indent}inference {}", summary(inference))
}

/// Writes replica stats, a few lines per replica: since start, then the last minute.
pub fn write_stats(replicas: &[Stats], mut out: impl Write) -> io::Result<()> {
    for s in replicas {
        let r = &s.requests;
        let sizes: u64 = s
            .batch_size_hist
            .iter()
            .map(|(size, n)| *size as u64 * n)
            .sum();
        let mean_batch = if s.batches > 0 {
            sizes as f64 / s.batches as f64
        } else {
            0.0
        };
        writeln!(
            out,
            "replica {} (up {:.1} s): {} requests, {} ok; queue {}/{}; {} batches, mean size {:.2}",
            s.zid,
            s.uptime_s,
            r.total(),
            r.ok,
            s.queue_depth,
            s.queue_capacity,
            s.batches,
            mean_batch
        )?;
        let latencies = [&s.latency_us, &s.queue_us, &s.inference_us];
        write_outcomes(&mut out, "  ", r, latencies)?;
        write_interfaces(s, &mut out)?;
        if let Some(w) = &s.window {
            write_window(w, &mut out)?;
        }
    }
    Ok(())
}

/// The lines of the QTC labeller and the streaming mode, when they saw any traffic.
fn write_interfaces(s: &Stats, mut out: impl Write) -> io::Result<()> {
    let q = &s.qtc;
    if q.requests.total() > 0 {
        writeln!(
            out,
            "  qtc       {} requests, {} ok; {}",
            q.requests.total(),
            q.requests.ok,
            summary(&q.latency_us)
        )?;
    }
    let st = &s.streams;
    if st.frames.received > 0 {
        let f = &st.frames;
        writeln!(
            out,
            "  streams   {} now, {} agents, {} KiB; frames {} received, {} accepted, {} rejected, {} dropped, {} left to other replicas",
            st.streams,
            st.agents,
            st.memory_bytes / 1024,
            f.received,
            f.accepted,
            f.rejected,
            f.dropped,
            f.elsewhere
        )?;
        writeln!(
            out,
            "  forecasts {} published, {} errors, {} superseded; agents expired {}, streams expired {}; {}",
            st.forecasts.ok,
            st.forecasts.total() - st.forecasts.ok,
            st.forecasts_dropped,
            st.agents_expired,
            st.streams_expired,
            summary(&st.latency_us)
        )?;
    }
    Ok(())
}

/// `neurosym models`.
pub async fn models(args: &ControlArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let client = args.connect.connect(Codec::Json, false).await?;
    let list = client.models().await?;
    match args.format {
        OutputFormat::Table => write_models(&list, &mut out)?,
        OutputFormat::Json => write_json(&list, &mut out)?,
    }
    Ok(0)
}

/// `neurosym health`: every replica that answers within the timeout. Exit code 0 when at least
/// one answers and all that answer are `ok`; 1 when none answers or any is `degraded` or
/// `draining` (the list is printed either way).
pub async fn health(args: &ControlArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let client = args.connect.connect(Codec::Json, false).await?;
    let mut replicas = client.health().await?;
    replicas.sort_by(|a, b| a.zid.cmp(&b.zid));
    match args.format {
        OutputFormat::Table => write_health(&replicas, &mut out)?,
        OutputFormat::Json => write_json(&replicas, &mut out)?,
    }
    Ok(health_exit_code(&replicas))
}

/// The exit code of `neurosym health` for these replies (see [`health`]).
pub fn health_exit_code(replicas: &[Health]) -> u8 {
    let all_ok = replicas.iter().all(|h| h.status == HealthStatus::Ok);
    u8::from(replicas.is_empty() || !all_ok)
}

/// `neurosym stats`: one replica (`--zid`) or every replica that answers.
pub async fn stats(args: &StatsArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let client = args.control.connect.connect(Codec::Json, false).await?;
    let mut replicas = match &args.zid {
        Some(zid) => vec![client.stats(zid).await?],
        None => client.stats_all().await?,
    };
    replicas.sort_by(|a, b| a.zid.cmp(&b.zid));
    match args.control.format {
        OutputFormat::Table => write_stats(&replicas, &mut out)?,
        OutputFormat::Json => write_json(&replicas, &mut out)?,
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn replica(status: HealthStatus) -> Health {
        Health {
            version: 1,
            status,
            zid: "z".into(),
            uptime_s: 1.0,
            models: 1,
            queue_depth: 0,
            queue_capacity: 8,
            workers: 1,
        }
    }

    #[test]
    fn stats_show_the_last_minute_beside_since_start() -> io::Result<()> {
        let window = StatsWindow {
            seconds: 60.0,
            requests: OutcomeCounts {
                ok: 117,
                deadline_exceeded: 3,
                ..OutcomeCounts::default()
            },
            batches: 100,
            ..StatsWindow::default()
        };
        let stats = Stats {
            zid: "z".into(),
            uptime_s: 600.0,
            requests: OutcomeCounts {
                ok: 1000,
                ..OutcomeCounts::default()
            },
            queue_capacity: 8,
            batches: 900,
            batch_size_hist: vec![(1, 900)],
            window: Some(window),
            ..Stats::default()
        };
        let mut out = Vec::new();
        write_stats(&[stats], &mut out)?;
        let text = String::from_utf8_lossy(&out);
        assert!(text.contains("1000 requests, 1000 ok"), "{text}");
        assert!(
            text.contains("last 60 s: 120 requests (2.0/s), 117 ok; 100 batches"),
            "{text}"
        );
        assert!(text.contains("    errors: deadline_exceeded 3"), "{text}");
        Ok(())
    }

    /// A model of the list, as `neurosym/v1/models` describes it.
    fn info(name: &str, version: &str, purpose: Option<&str>) -> ModelInfo {
        ModelInfo {
            name: name.into(),
            version: version.into(),
            architecture: "neurosym-sgan".into(),
            file: None,
            loaded_at: 0.0,
            obs_len: 8,
            pred_len: 12,
            time_step: 0.4,
            aliases: vec![],
            manifest: serde_json::Value::Null,
            purpose: purpose.map(str::to_owned),
        }
    }

    #[test]
    fn model_columns_widen_to_a_long_version() -> io::Result<()> {
        let list = ModelList::new(
            vec![
                info("cv", "1", None),
                info("default", "1798093247-s1-noise0.6", None),
            ],
            vec![],
        );
        let mut out = Vec::new();
        write_models(&list, &mut out)?;
        let text = String::from_utf8_lossy(&out);
        let column = |line: &str| line.find("neurosym-sgan").or(line.find("architecture"));
        let starts: Vec<_> = text.lines().map(column).collect();
        assert!(
            starts.iter().all(|&c| c.is_some() && c == starts[0]),
            "{text}"
        );
        Ok(())
    }

    #[test]
    fn purposes_line_up_after_a_long_name() -> io::Result<()> {
        let long = "a-name-longer-than-the-table-minimum";
        let list = ModelList::new(
            vec![
                info("cv", "1", Some("for joint samples")),
                info(long, "1", Some("for joint samples")),
            ],
            vec![],
        );
        let mut out = Vec::new();
        write_models(&list, &mut out)?;
        let text = String::from_utf8_lossy(&out);
        let asks: Vec<_> = text
            .lines()
            .skip_while(|l| *l != "ask for:")
            .skip(1)
            .collect();
        assert_eq!(asks.len(), 2, "{text}");
        let starts: Vec<_> = asks.iter().map(|l| l.find("for joint")).collect();
        assert_eq!(starts, vec![Some(long.len() + 3); 2], "{text}");
        Ok(())
    }

    #[test]
    fn health_exits_non_zero_unless_every_replica_is_ok() {
        use HealthStatus::{Degraded, Draining, Ok};
        assert_eq!(health_exit_code(&[replica(Ok), replica(Ok)]), 0);
        assert_eq!(health_exit_code(&[replica(Ok), replica(Degraded)]), 1);
        assert_eq!(health_exit_code(&[replica(Draining)]), 1);
        assert_eq!(health_exit_code(&[]), 1);
    }
}
