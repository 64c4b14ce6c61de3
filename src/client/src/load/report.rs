//! `Report`: a load run summed up: throughput, the client's latency quantiles, errors by code,
//! and the server's side over the run ([`ServerSide`]), as a table or JSON.

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::time::Duration;

use neurosym_proto::LatencySummary;
use serde::Serialize;

use super::recorder::Recorder;
use super::server_side::ServerSide;

/// Quantiles of a latency histogram, µs: the protocol's [`LatencySummary`], so the load tester's
/// numbers and the server's `stats` read the same way (`LatencySummary::from(&histogram)`).
pub type LatencyStats = LatencySummary;

/// How the run was driven, echoed in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// `"open"` (fixed arrival rate) or `"closed"` (fixed number of requesters).
    pub mode: &'static str,
    /// Open loop: queries per second.
    pub rate: Option<f64>,
    /// Closed loop: concurrent requesters.
    pub concurrency: Option<u32>,
    /// Model name queried.
    pub model: String,
    /// Request codec.
    pub codec: String,
    /// What the scenes were, e.g. `64 synthetic scenes of 4 agents`.
    pub scenes: String,
    /// Samples K asked for (`None`: the server's default).
    pub samples: Option<u32>,
    /// Horizon in steps asked for (`None`: the model's).
    pub horizon: Option<u32>,
    /// Per-person modes K asked for (`None`: none).
    pub modes: Option<u32>,
    /// Joint draws M asked for (`None`: the server's).
    pub draws: Option<u32>,
    /// Warm-up before measuring, seconds.
    pub warmup_s: f64,
}

/// A load run, summed up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// How the run was driven.
    pub run: RunInfo,
    /// Measured time, seconds: from the first query to the last reply (or the give-up).
    pub elapsed_s: f64,
    /// Queries sent.
    pub sent: u64,
    /// Queries that got a reply (a forecast or an error reply).
    pub answered: u64,
    /// Queries answered with a forecast.
    pub ok: u64,
    /// Replies per second (`answered / elapsed_s`).
    pub throughput_per_s: f64,
    /// Forecasts per second.
    pub ok_per_s: f64,
    /// Latency of the forecasts, µs: open loop from each query's intended send time, closed
    /// loop from its actual send time.
    pub latency_us: LatencyStats,
    /// Open loop: how late queries left after their intended time, µs (the client's own lag,
    /// included in `latency_us`).
    pub send_lag_us: Option<LatencyStats>,
    /// Failed queries by code: server codes, `timeout` (no reply in time), `lost` (no reply at
    /// all), and other client-side failures.
    pub errors: BTreeMap<String, u64>,
    /// Queries the client sent more than once (retried after a timeout, a lost replica,
    /// `shutting_down` or `overloaded`), whatever their outcome.
    pub retried: u64,
    /// The servers' side, from their stats before and after the run (`None` if they did not
    /// answer the stats query).
    pub server: Option<ServerSide>,
}

impl Report {
    /// The report of a run recorded by `rec` over `elapsed`.
    pub fn new(
        run: RunInfo,
        rec: &Recorder,
        elapsed: Duration,
        server: Option<ServerSide>,
    ) -> Self {
        let secs = elapsed.as_secs_f64();
        let per_s = |n: u64| if secs > 0.0 { n as f64 / secs } else { 0.0 };
        let open = run.mode == "open";
        Self {
            elapsed_s: secs,
            sent: rec.sent,
            answered: rec.answered(),
            ok: rec.ok,
            throughput_per_s: per_s(rec.answered()),
            ok_per_s: per_s(rec.ok),
            latency_us: LatencyStats::from(&rec.latency),
            send_lag_us: open.then(|| LatencyStats::from(&rec.send_lag)),
            errors: rec.errors.clone(),
            retried: rec.retried,
            server,
            run,
        }
    }

    /// Writes the report as a few lines of text.
    pub fn write_table(&self, mut out: impl Write) -> io::Result<()> {
        let r = &self.run;
        let drive = match (r.rate, r.concurrency) {
            (Some(rate), _) => format!("open loop at {rate}/s"),
            (None, Some(c)) => format!("closed loop, {c} requester(s)"),
            (None, None) => r.mode.to_string(),
        };
        let opt = |v: Option<u32>| v.map_or("server default".to_string(), |v| v.to_string());
        writeln!(
            out,
            "neurosym load: {drive}, model {}, {}, {}, K {}, horizon {}{}",
            r.model,
            r.codec,
            r.scenes,
            opt(r.samples),
            opt(r.horizon),
            r.modes.map_or(String::new(), |k| format!(
                ", modes {k} from {} draws",
                opt(r.draws)
            ))
        )?;
        writeln!(
            out,
            "measured {:.2} s after {:.1} s warm-up: sent {}, answered {} ({:.1}/s), forecasts {} ({:.1}/s)",
            self.elapsed_s,
            r.warmup_s,
            self.sent,
            self.answered,
            self.throughput_per_s,
            self.ok,
            self.ok_per_s
        )?;
        let from = if r.mode == "open" {
            "from the intended send time"
        } else {
            "from the send time"
        };
        writeln!(out, "latency of forecasts, µs, {from}:")?;
        writeln!(out, "  {}", quantiles(&self.latency_us))?;
        if let Some(lag) = &self.send_lag_us {
            writeln!(
                out,
                "send lag, µs (actual - intended send): p50 {}  p99 {}  max {}",
                lag.p50, lag.p99, lag.max
            )?;
        }
        if self.errors.is_empty() {
            writeln!(out, "errors: none")?;
        } else {
            let list: Vec<String> = self
                .errors
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            writeln!(out, "errors: {}", list.join(", "))?;
        }
        if self.retried > 0 {
            let share = 100.0 * self.retried as f64 / self.sent.max(1) as f64;
            writeln!(out, "retried: {} ({share:.2} % of sent)", self.retried)?;
        }
        match &self.server {
            None => writeln!(out, "server: no stats (the stats query was not answered)")?,
            Some(s) => write_server(&mut out, s)?,
        }
        Ok(())
    }
}

fn quantiles(l: &LatencyStats) -> String {
    format!(
        "p50 {}  p90 {}  p99 {}  p99.9 {}  max {}  mean {:.1}  (n = {})",
        l.p50, l.p90, l.p99, l.p999, l.max, l.mean, l.count
    )
}

fn hist_text(hist: &[(u32, u64)]) -> String {
    let parts: Vec<String> = hist.iter().map(|(s, c)| format!("{s}x{c}")).collect();
    parts.join(" ")
}

fn write_server(out: &mut impl Write, s: &ServerSide) -> io::Result<()> {
    let errors = s.requests.total() - s.requests.ok;
    writeln!(
        out,
        "server, over the run ({} replica(s)): {} ok, {} errors; {} batches, mean batch {:.2} [{}]",
        s.replicas.len(),
        s.requests.ok,
        errors,
        s.batches,
        s.mean_batch_size,
        hist_text(&s.replicas_hist())
    )?;
    writeln!(
        out,
        "  queue wait mean {:.1} µs, forward pass mean {:.1} µs",
        s.queue_us_mean, s.inference_us_mean
    )?;
    for r in &s.replicas {
        writeln!(
            out,
            "  {}: {} ok, mean batch {:.2}, server latency mean {:.1} µs; since start: server latency p50 {} p99 {} µs, queue p50 {} p99 {} µs, forward p50 {} p99 {} µs",
            r.zid,
            r.requests.ok,
            r.mean_batch_size,
            r.latency_us_mean,
            r.latency_us_since_start.p50,
            r.latency_us_since_start.p99,
            r.queue_us_since_start.p50,
            r.queue_us_since_start.p99,
            r.inference_us_since_start.p50,
            r.inference_us_since_start.p99
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_sums_up_the_recorder() -> Result<(), Box<dyn std::error::Error>> {
        let mut rec = Recorder::new();
        for us in 1..=1000u64 {
            rec.record_sent(Some(Duration::from_micros(10)));
            rec.record_ok(Duration::from_micros(us));
        }
        rec.record_sent(None);
        rec.record_lost(1);
        let run = RunInfo {
            mode: "open",
            rate: Some(500.0),
            concurrency: None,
            model: "cv".into(),
            codec: "bincode".into(),
            scenes: "1 synthetic scene of 2 agents".into(),
            samples: Some(20),
            horizon: None,
            modes: None,
            draws: None,
            warmup_s: 0.0,
        };
        let report = Report::new(run, &rec, Duration::from_secs(2), None);
        assert_eq!(
            (report.sent, report.answered, report.ok),
            (1001, 1000, 1000)
        );
        assert!((report.throughput_per_s - 500.0).abs() < 1e-9);
        let l = report.latency_us;
        assert!((498..=502).contains(&l.p50), "{l:?}");
        assert!((989..=991).contains(&l.p99), "{l:?}");
        assert!((999..=1001).contains(&l.max), "{l:?}");
        assert!((l.mean - 500.5).abs() < 1.0, "{l:?}");
        assert_eq!(report.errors.get("lost"), Some(&1));
        assert_eq!(report.send_lag_us.map(|s| s.max), Some(10));
        let mut text = Vec::new();
        report.write_table(&mut text)?;
        let text = String::from_utf8(text)?;
        assert!(text.contains("open loop at 500/s"), "{text}");
        assert!(text.contains("errors: lost 1"), "{text}");
        let json = serde_json::to_value(&report)?;
        assert_eq!(json["latency_us"]["count"], 1000);
        assert_eq!(json["errors"]["lost"], 1);
        Ok(())
    }
}
