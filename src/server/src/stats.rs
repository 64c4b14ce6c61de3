//! `ServerStats`: request counters per outcome, batch sizes, latency histograms and model-reload
//! counters of one replica, summarised into the `neurosym/v1/stats/<zid>` reply, since start
//! and over the last minute ([`Window`]); every value recorded here also goes to the
//! Prometheus series ([`Metrics`]).
//!
//! Counters are atomics; histograms (`hdrhistogram`, 3 significant digits, 1 µs to 1 h) sit
//! behind a mutex each, taken once per request or batch for a few nanoseconds.

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use neurosym_proto::{
    ErrorCode, LatencySummary, ModelRef, OutcomeCounts, PROTOCOL_VERSION, ReloadCounts, Stats,
};

use crate::metrics::Metrics;
use crate::outcome::{OUTCOMES, outcome_counts, outcome_index};
use crate::reload_result::ReloadResult;
use crate::window::Window;

/// Highest value a latency histogram tracks, µs (one hour); larger values are clamped.
const MAX_TRACKED_US: u64 = 3_600_000_000;

/// Live counters of one replica.
#[derive(Debug)]
pub struct ServerStats {
    started: Instant,
    outcomes: [AtomicU64; OUTCOMES],
    batches: AtomicU64,
    batch_sizes: Mutex<BTreeMap<u32, u64>>,
    latency: Mutex<Histogram<u64>>,
    queue: Mutex<Histogram<u64>>,
    inference: Mutex<Histogram<u64>>,
    reloads: [AtomicU64; 3],
    window: Window,
    metrics: Metrics,
}

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_TRACKED_US, 3)
        .expect("constant histogram bounds are valid; this is a bug")
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic while recording leaves the histogram usable: recover the guard.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Microseconds of a duration, saturating.
pub fn micros(d: Duration) -> u64 {
    u64::try_from(d.as_micros()).unwrap_or(u64::MAX)
}

impl Default for ServerStats {
    fn default() -> Self {
        Self::new()
    }
}

impl ServerStats {
    /// Empty counters; uptime counts from now.
    pub fn new() -> Self {
        let started = Instant::now();
        Self {
            started,
            outcomes: std::array::from_fn(|_| AtomicU64::new(0)),
            batches: AtomicU64::new(0),
            batch_sizes: Mutex::new(BTreeMap::new()),
            latency: Mutex::new(histogram()),
            queue: Mutex::new(histogram()),
            inference: Mutex::new(histogram()),
            reloads: std::array::from_fn(|_| AtomicU64::new(0)),
            window: Window::new(started),
            metrics: Metrics::new(),
        }
    }

    /// The Prometheus series fed by this replica's records.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Seconds since start.
    pub fn uptime_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Counts one answered predict request of `model` (`""` when none was resolved): `None`
    /// for a forecast, else its error code.
    pub fn record_outcome(&self, model: &str, code: Option<ErrorCode>) {
        let i = outcome_index(code);
        self.outcomes[i].fetch_add(1, Ordering::Relaxed);
        self.window.record_outcome(Instant::now(), i);
        self.metrics.record_outcome(model, code);
    }

    /// Records the latencies of one forecast of `model`: arrival to reply, and time in the
    /// queue.
    pub fn record_request(&self, model: &str, total_us: u64, queue_us: u64) {
        lock(&self.latency).saturating_record(total_us.max(1));
        lock(&self.queue).saturating_record(queue_us.max(1));
        self.window
            .record_request(Instant::now(), total_us, queue_us);
        self.metrics.record_request(model, total_us, queue_us);
    }

    /// Records one forward pass of `size` requests of `model`.
    pub fn record_batch(&self, model: &str, size: usize, inference_us: u64) {
        self.batches.fetch_add(1, Ordering::Relaxed);
        let n = u32::try_from(size).unwrap_or(u32::MAX);
        *lock(&self.batch_sizes).entry(n).or_insert(0) += 1;
        lock(&self.inference).saturating_record(inference_us.max(1));
        self.window.record_batch(Instant::now(), inference_us);
        self.metrics.record_batch(model, size, inference_us);
    }

    /// Counts one model-file event.
    pub fn record_reload(&self, result: ReloadResult) {
        let i = match result {
            ReloadResult::Ok => 0,
            ReloadResult::Error => 1,
            ReloadResult::Unloaded => 2,
        };
        self.reloads[i].fetch_add(1, Ordering::Relaxed);
        self.metrics.record_reload(result);
    }

    /// Requests answered so far, by outcome.
    pub fn outcomes(&self) -> OutcomeCounts {
        outcome_counts(|i| self.outcomes[i].load(Ordering::Relaxed))
    }

    /// The end-to-end latencies recorded so far ([`ServerStats::record_request`]).
    pub fn latency(&self) -> LatencySummary {
        LatencySummary::from(&*lock(&self.latency))
    }

    /// Reload counters so far.
    pub fn reloads(&self) -> ReloadCounts {
        let get = |i: usize| self.reloads[i].load(Ordering::Relaxed);
        ReloadCounts {
            ok: get(0),
            error: get(1),
            unloaded: get(2),
        }
    }

    /// The stats reply of this replica.
    pub fn reply(
        &self,
        zid: &str,
        queue_depth: usize,
        queue_capacity: usize,
        models: Vec<ModelRef>,
    ) -> Stats {
        let to_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        Stats {
            version: PROTOCOL_VERSION,
            zid: zid.to_string(),
            uptime_s: self.uptime_s(),
            requests: self.outcomes(),
            queue_depth: to_u32(queue_depth),
            queue_capacity: to_u32(queue_capacity),
            batches: self.batches.load(Ordering::Relaxed),
            batch_size_hist: lock(&self.batch_sizes)
                .iter()
                .map(|(s, c)| (*s, *c))
                .collect(),
            latency_us: LatencySummary::from(&*lock(&self.latency)),
            queue_us: LatencySummary::from(&*lock(&self.queue)),
            inference_us: LatencySummary::from(&*lock(&self.inference)),
            models,
            qtc: Default::default(),
            streams: Default::default(),
            ros2: Default::default(),
            window: Some(self.window.summary(Instant::now())),
            model_reloads: self.reloads(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_and_summaries_add_up() {
        let s = ServerStats::new();
        s.record_outcome("cv", None);
        s.record_outcome("", Some(ErrorCode::Overloaded));
        s.record_outcome("cv", Some(ErrorCode::ShuttingDown));
        for us in 1..=100 {
            s.record_request("cv", us * 10, us);
        }
        s.record_batch("cv", 2, 50);
        s.record_batch("cv", 2, 70);
        s.record_batch("cv", 5, 90);
        s.record_reload(ReloadResult::Error);
        let r = s.reply("z", 1, 4, vec![]);
        assert_eq!(r.requests.total(), 3);
        assert_eq!((r.requests.overloaded, r.requests.shutting_down), (1, 1));
        assert_eq!(r.batch_size_hist, vec![(2, 2), (5, 1)]);
        assert_eq!(r.latency_us.count, 100);
        assert_eq!(r.latency_us.max, 1000);
        assert!(
            (495..=505).contains(&r.latency_us.p50),
            "{:?}",
            r.latency_us
        );
        assert_eq!(
            r.model_reloads,
            ReloadCounts {
                ok: 0,
                error: 1,
                unloaded: 0
            }
        );
        let json = serde_json::to_value(&r).expect("serialisable");
        assert_eq!(json["model_reloads"]["error"], 1);
        assert_eq!(json["zid"], "z");
        // Everything happened just now: the window holds all of it.
        let window = r.window.expect("a window");
        assert_eq!(window.requests, r.requests);
        assert_eq!((window.batches, window.latency_us.count), (3, 100));
    }
}
