//! `ServerSide`: what the servers did during a load run, from each replica's `stats` read
//! before and after it: differences of the counters and the batch-size histogram, and the
//! exact means over the run of the queue wait, the forward pass and the server latency.
//!
//! The server keeps its latency summaries since start only, so quantiles over the run cannot
//! be recovered; means can (from each summary's mean and count), and the since-start
//! quantiles are reported as they are.

use std::collections::BTreeMap;

use neurosym_proto::{LatencySummary, OutcomeCounts, Stats};
use serde::Serialize;

/// One replica's side of the run: differences of its stats after and before.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicaRun {
    /// The replica's zenoh id.
    pub zid: String,
    /// Predict requests it answered during the run, by outcome.
    pub requests: OutcomeCounts,
    /// Forward passes run during the run.
    pub batches: u64,
    /// Batch sizes during the run: `[size, count]`.
    pub batch_size_hist: Vec<(u32, u64)>,
    /// Mean scenes per forward pass during the run.
    pub mean_batch_size: f64,
    /// Queue waits recorded during the run.
    pub queue_samples: u64,
    /// Mean queue wait during the run, µs.
    pub queue_us_mean: f64,
    /// Forward passes timed during the run.
    pub inference_samples: u64,
    /// Mean forward-pass time during the run, µs (per batch).
    pub inference_us_mean: f64,
    /// Mean server-side latency (arrival to reply) during the run, µs.
    pub latency_us_mean: f64,
    /// Queue wait quantiles since the replica started (the server keeps no per-run ones).
    pub queue_us_since_start: LatencySummary,
    /// Forward-pass quantiles since the replica started.
    pub inference_us_since_start: LatencySummary,
    /// Server-side latency (arrival to reply) quantiles since the replica started.
    pub latency_us_since_start: LatencySummary,
}

/// The servers' side of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServerSide {
    /// Every replica that answered the final stats query.
    pub replicas: Vec<ReplicaRun>,
    /// Requests of all replicas during the run, by outcome.
    pub requests: OutcomeCounts,
    /// Forward passes of all replicas during the run.
    pub batches: u64,
    /// Mean scenes per forward pass over all replicas.
    pub mean_batch_size: f64,
    /// Mean queue wait over all replicas, µs.
    pub queue_us_mean: f64,
    /// Mean forward-pass time over all replicas, µs.
    pub inference_us_mean: f64,
}

/// The mean of the values recorded between two summaries of the same growing distribution.
fn mean_between(before: &LatencySummary, after: &LatencySummary) -> f64 {
    let n = after.count.saturating_sub(before.count);
    if n == 0 {
        return 0.0;
    }
    let sum = after.mean * after.count as f64 - before.mean * before.count as f64;
    (sum / n as f64).max(0.0)
}

fn outcomes_between(b: &OutcomeCounts, a: &OutcomeCounts) -> OutcomeCounts {
    OutcomeCounts {
        ok: a.ok.saturating_sub(b.ok),
        bad_request: a.bad_request.saturating_sub(b.bad_request),
        unknown_model: a.unknown_model.saturating_sub(b.unknown_model),
        overloaded: a.overloaded.saturating_sub(b.overloaded),
        internal: a.internal.saturating_sub(b.internal),
        unsupported_version: a.unsupported_version.saturating_sub(b.unsupported_version),
        payload_too_large: a.payload_too_large.saturating_sub(b.payload_too_large),
        shutting_down: a.shutting_down.saturating_sub(b.shutting_down),
        deadline_exceeded: a.deadline_exceeded.saturating_sub(b.deadline_exceeded),
    }
}

fn add_outcomes(total: &mut OutcomeCounts, x: &OutcomeCounts) {
    total.ok += x.ok;
    total.bad_request += x.bad_request;
    total.unknown_model += x.unknown_model;
    total.overloaded += x.overloaded;
    total.internal += x.internal;
    total.unsupported_version += x.unsupported_version;
    total.payload_too_large += x.payload_too_large;
    total.shutting_down += x.shutting_down;
    total.deadline_exceeded += x.deadline_exceeded;
}

fn hist_between(before: &[(u32, u64)], after: &[(u32, u64)]) -> Vec<(u32, u64)> {
    let before: BTreeMap<u32, u64> = before.iter().copied().collect();
    after
        .iter()
        .map(|(size, n)| {
            (
                *size,
                n.saturating_sub(before.get(size).copied().unwrap_or(0)),
            )
        })
        .filter(|(_, n)| *n > 0)
        .collect()
}

fn mean_size(hist: &[(u32, u64)]) -> f64 {
    let n: u64 = hist.iter().map(|(_, c)| c).sum();
    if n == 0 {
        return 0.0;
    }
    hist.iter().map(|(s, c)| *s as f64 * *c as f64).sum::<f64>() / n as f64
}

impl ReplicaRun {
    /// The run of one replica from its stats before (`None`: it appeared during the run) and
    /// after.
    pub fn between(before: Option<&Stats>, after: &Stats) -> Self {
        let zero = Stats {
            version: after.version,
            zid: after.zid.clone(),
            queue_capacity: after.queue_capacity,
            ..Stats::default()
        };
        let b = before.unwrap_or(&zero);
        let batch_size_hist = hist_between(&b.batch_size_hist, &after.batch_size_hist);
        Self {
            zid: after.zid.clone(),
            requests: outcomes_between(&b.requests, &after.requests),
            batches: after.batches.saturating_sub(b.batches),
            mean_batch_size: mean_size(&batch_size_hist),
            batch_size_hist,
            queue_samples: after.queue_us.count.saturating_sub(b.queue_us.count),
            queue_us_mean: mean_between(&b.queue_us, &after.queue_us),
            inference_samples: after
                .inference_us
                .count
                .saturating_sub(b.inference_us.count),
            inference_us_mean: mean_between(&b.inference_us, &after.inference_us),
            latency_us_mean: mean_between(&b.latency_us, &after.latency_us),
            queue_us_since_start: after.queue_us,
            inference_us_since_start: after.inference_us,
            latency_us_since_start: after.latency_us,
        }
    }
}

impl ServerSide {
    /// The run of every replica in `after`, matched by zid with `before`.
    pub fn between(before: &[Stats], after: &[Stats]) -> Self {
        let mut replicas: Vec<ReplicaRun> = after
            .iter()
            .map(|a| ReplicaRun::between(before.iter().find(|b| b.zid == a.zid), a))
            .collect();
        replicas.sort_by(|x, y| x.zid.cmp(&y.zid));
        let mut requests = OutcomeCounts::default();
        let mut hist: BTreeMap<u32, u64> = BTreeMap::new();
        let (mut queue_sum, mut queue_n, mut inf_sum, mut inf_n) = (0.0, 0u64, 0.0, 0u64);
        for r in &replicas {
            add_outcomes(&mut requests, &r.requests);
            for (s, c) in &r.batch_size_hist {
                *hist.entry(*s).or_default() += c;
            }
            queue_sum += r.queue_us_mean * r.queue_samples as f64;
            queue_n += r.queue_samples;
            inf_sum += r.inference_us_mean * r.inference_samples as f64;
            inf_n += r.inference_samples;
        }
        let hist: Vec<(u32, u64)> = hist.into_iter().collect();
        Self {
            batches: replicas.iter().map(|r| r.batches).sum(),
            mean_batch_size: mean_size(&hist),
            queue_us_mean: if queue_n > 0 {
                queue_sum / queue_n as f64
            } else {
                0.0
            },
            inference_us_mean: if inf_n > 0 {
                inf_sum / inf_n as f64
            } else {
                0.0
            },
            requests,
            replicas,
        }
    }

    /// The batch sizes of all replicas during the run, `[size, count]`.
    pub fn replicas_hist(&self) -> Vec<(u32, u64)> {
        let mut hist: BTreeMap<u32, u64> = BTreeMap::new();
        for r in &self.replicas {
            for (s, c) in &r.batch_size_hist {
                *hist.entry(*s).or_default() += c;
            }
        }
        hist.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(mean: f64, count: u64) -> LatencySummary {
        LatencySummary {
            mean,
            count,
            ..LatencySummary::default()
        }
    }

    fn stats(zid: &str, ok: u64, hist: Vec<(u32, u64)>, queue: LatencySummary) -> Stats {
        Stats {
            zid: zid.into(),
            uptime_s: 1.0,
            requests: OutcomeCounts {
                ok,
                ..OutcomeCounts::default()
            },
            queue_capacity: 8,
            batches: hist.iter().map(|(_, c)| c).sum(),
            batch_size_hist: hist,
            latency_us: queue,
            queue_us: queue,
            inference_us: summary(100.0, 1),
            ..Stats::default()
        }
    }

    #[test]
    fn server_side_is_the_difference_over_the_run() {
        // Before: 10 requests with mean queue 50 µs; after: 30 with mean 110 → the 20 of the
        // run averaged (30·110 − 10·50) / 20 = 140 µs.
        let before = [stats("a", 10, vec![(1, 10)], summary(50.0, 10))];
        let after = [
            stats("a", 30, vec![(1, 14), (2, 8)], summary(110.0, 30)),
            stats("b", 5, vec![(5, 1)], summary(10.0, 5)),
        ];
        let s = ServerSide::between(&before, &after);
        assert_eq!(s.replicas.len(), 2);
        let a = &s.replicas[0];
        assert_eq!(a.requests.ok, 20);
        assert_eq!(a.batch_size_hist, vec![(1, 4), (2, 8)]);
        assert_eq!(a.batches, 12);
        assert!((a.mean_batch_size - 20.0 / 12.0).abs() < 1e-9);
        assert!((a.queue_us_mean - 140.0).abs() < 1e-9);
        // "b" appeared during the run: all of it counts.
        assert_eq!(s.replicas[1].requests.ok, 5);
        assert_eq!(s.requests.ok, 25);
        assert_eq!(s.batches, 13);
        assert!((s.queue_us_mean - (140.0 * 20.0 + 10.0 * 5.0) / 25.0).abs() < 1e-9);
        assert_eq!(s.replicas_hist(), vec![(1, 4), (2, 8), (5, 1)]);
    }
}
