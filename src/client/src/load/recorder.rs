//! `Recorder`: what one load run saw, query by query: HDR histograms of latency and send lag
//! (microseconds) and a count of every outcome.

use std::collections::BTreeMap;
use std::time::Duration;

use hdrhistogram::Histogram;

use crate::error::ClientError;

/// Largest latency a histogram tracks: one hour, in µs (longer values are clamped to it).
const MAX_TRACKABLE_US: u64 = 3_600_000_000;

/// Label of queries that got no reply at all: closed unanswered, or still out when the run
/// ended.
pub const LOST: &str = "lost";

/// A latency histogram in µs, 3 significant digits, from 1 µs to one hour.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_TRACKABLE_US, 3)
        .expect("1 µs .. 1 h at 3 digits are valid histogram bounds; this is a bug")
}

fn micros(d: Duration) -> u64 {
    u64::try_from(d.as_micros()).unwrap_or(u64::MAX).max(1)
}

/// Outcomes and latencies of a run.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// Latency of each query answered with a forecast, µs.
    pub latency: Histogram<u64>,
    /// Open loop: how late each query left after its due time, µs.
    pub send_lag: Histogram<u64>,
    /// Queries sent.
    pub sent: u64,
    /// Queries answered with a forecast.
    pub ok: u64,
    /// Queries answered with an error reply (any server code).
    pub answered_errors: u64,
    /// Failed queries by label ([`ClientError::label`], plus [`LOST`]).
    pub errors: BTreeMap<String, u64>,
    /// Queries the client sent more than once (after a timeout, a lost replica,
    /// `shutting_down` or `overloaded`), whatever their outcome.
    pub retried: u64,
}

impl Default for Recorder {
    fn default() -> Self {
        Self::new()
    }
}

impl Recorder {
    /// An empty recorder.
    pub fn new() -> Self {
        Self {
            latency: histogram(),
            send_lag: histogram(),
            sent: 0,
            ok: 0,
            answered_errors: 0,
            errors: BTreeMap::new(),
            retried: 0,
        }
    }

    /// One query went out, `lag` after its due time (zero in closed loop, where there is no
    /// due time).
    pub fn record_sent(&mut self, lag: Option<Duration>) {
        self.sent += 1;
        if let Some(lag) = lag {
            self.send_lag.saturating_record(micros(lag));
        }
    }

    /// A forecast came back `latency` after the query's due (or send) time.
    pub fn record_ok(&mut self, latency: Duration) {
        self.ok += 1;
        self.latency.saturating_record(micros(latency));
    }

    /// A query took `attempts` sends (0: it failed before any, e.g. an invalid model name).
    pub fn record_attempts(&mut self, attempts: u32) {
        if attempts > 1 {
            self.retried += 1;
        }
    }

    /// A query failed.
    pub fn record_error(&mut self, err: &ClientError) {
        if err.code().is_some() {
            self.answered_errors += 1;
        }
        self.count(err.label(), 1);
    }

    /// `n` queries were still unanswered when the run gave up on them.
    pub fn record_lost(&mut self, n: u64) {
        if n > 0 {
            self.count(LOST, n);
        }
    }

    /// Queries that got a reply: a forecast or an error reply.
    pub fn answered(&self) -> u64 {
        self.ok + self.answered_errors
    }

    /// Queries that finished one way or another (answered or failed on the client side).
    pub fn finished(&self) -> u64 {
        self.ok + self.errors.values().sum::<u64>()
    }

    /// Adds another recorder's counts and histograms to this one.
    pub fn merge(&mut self, other: &Recorder) {
        // Both histograms have the same bounds, so adding cannot fail.
        let _ = self.latency.add(&other.latency);
        let _ = self.send_lag.add(&other.send_lag);
        self.sent += other.sent;
        self.ok += other.ok;
        self.answered_errors += other.answered_errors;
        self.retried += other.retried;
        for (label, n) in &other.errors {
            self.count(label, *n);
        }
    }

    fn count(&mut self, label: &str, n: u64) {
        *self.errors.entry(label.to_string()).or_default() += n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neurosym_proto::ErrorCode;

    #[test]
    fn outcomes_are_counted_by_label() {
        let mut r = Recorder::new();
        for _ in 0..3 {
            r.record_sent(Some(Duration::from_micros(20)));
        }
        r.record_ok(Duration::from_micros(500));
        r.record_error(&ClientError::Server {
            code: ErrorCode::Overloaded,
            message: "full".into(),
            request_id: "r".into(),
        });
        r.record_error(&ClientError::Timeout {
            key: "k".into(),
            timeout: Duration::from_secs(1),
        });
        r.record_lost(2);
        r.record_lost(0);
        for attempts in [1, 2, 0, 5] {
            r.record_attempts(attempts);
        }
        assert_eq!(r.retried, 2);
        assert_eq!((r.sent, r.ok, r.answered()), (3, 1, 2));
        assert_eq!(r.errors.get("overloaded"), Some(&1));
        assert_eq!(r.errors.get("timeout"), Some(&1));
        assert_eq!(r.errors.get(LOST), Some(&2));
        assert_eq!(r.finished(), 5);
        let mut total = Recorder::new();
        total.merge(&r);
        total.merge(&r);
        assert_eq!((total.sent, total.ok, total.answered()), (6, 2, 4));
        assert_eq!(total.errors.get(LOST), Some(&4));
        assert_eq!(total.latency.len(), 2);
        assert_eq!(total.send_lag.len(), 6);
    }
}
