//! `Ros2Counters`: the ROS 2 interface's counters (the `ros2` block of the stats reply, and
//! `neurosym_ros2_*` on /metrics), and the rule that logs each cause of bad input at most once
//! per interval.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use neurosym_proto::{Ros2MessageCounts, Ros2ObjectCounts, Ros2Stats};
use tracing::warn;

use crate::stats::ServerStats;

/// Why a message or an object was not taken. Each is a counter and a log line at most once per
/// `ros2.log_interval_s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// A message dropped unread (inbox full).
    Dropped,
    /// A message that is not valid CDR for its type.
    BadCdr,
    /// A message of another type on an input topic.
    WrongType,
    /// A message not after the topic's last stamp.
    OutOfOrder,
    /// A message in another coordinate frame than the topic's.
    FrameChanged,
    /// A message over a limit.
    Limit,
    /// An object with a label the type does not define.
    UnknownLabel,
    /// An object with a NaN or infinite position, or a repeated id.
    BadValue,
}

impl Cause {
    const ALL: [Cause; 8] = [
        Cause::Dropped,
        Cause::BadCdr,
        Cause::WrongType,
        Cause::OutOfOrder,
        Cause::FrameChanged,
        Cause::Limit,
        Cause::UnknownLabel,
        Cause::BadValue,
    ];

    /// The cause's name in logs and metric labels.
    pub fn name(self) -> &'static str {
        match self {
            Cause::Dropped => "dropped",
            Cause::BadCdr => "bad_cdr",
            Cause::WrongType => "wrong_type",
            Cause::OutOfOrder => "out_of_order",
            Cause::FrameChanged => "frame_changed",
            Cause::Limit => "limit",
            Cause::UnknownLabel => "unknown_label",
            Cause::BadValue => "bad_value",
        }
    }
}

/// Counters since start and the tracks gauge.
#[derive(Debug)]
pub struct Ros2Counters {
    enabled: bool,
    received: AtomicU64,
    accepted: AtomicU64,
    elsewhere: AtomicU64,
    causes: [AtomicU64; Cause::ALL.len()],
    taken: AtomicU64,
    ignored: AtomicU64,
    restarted: AtomicU64,
    /// Forecasts superseded before a worker took them.
    pub forecasts_dropped: AtomicU64,
    /// Gauge: people tracked now.
    pub tracks: AtomicU64,
    /// `PredictedObjects` published (`ok`) and failed forecasts, with latencies.
    pub forecasts: ServerStats,
    /// The service's stats, whose metrics carry `neurosym_ros2_*`.
    service: Arc<ServerStats>,
    log_interval: Duration,
    last_logged: Mutex<[Option<Instant>; Cause::ALL.len()]>,
}

fn add(counter: &AtomicU64, n: u64) {
    counter.fetch_add(n, Ordering::Relaxed);
}

impl Ros2Counters {
    /// Counters at zero, logging each cause at most once per `log_interval`.
    pub fn new(enabled: bool, service: Arc<ServerStats>, log_interval: Duration) -> Self {
        Self {
            enabled,
            received: AtomicU64::new(0),
            accepted: AtomicU64::new(0),
            elsewhere: AtomicU64::new(0),
            causes: Default::default(),
            taken: AtomicU64::new(0),
            ignored: AtomicU64::new(0),
            restarted: AtomicU64::new(0),
            forecasts_dropped: AtomicU64::new(0),
            tracks: AtomicU64::new(0),
            forecasts: ServerStats::new(),
            service,
            log_interval,
            last_logged: Mutex::new([None; Cause::ALL.len()]),
        }
    }

    /// A message received on `topic`.
    pub fn received(&self, topic: &str) {
        add(&self.received, 1);
        self.service.metrics().record_ros2(topic, "received", 1);
    }

    /// A message of `topic` left to the replica that owns the topic.
    pub fn elsewhere(&self, topic: &str) {
        add(&self.elsewhere, 1);
        self.service.metrics().record_ros2(topic, "elsewhere", 1);
    }

    /// A message of `topic` accepted, with `taken` people, `ignored` other objects and
    /// `restarted` new histories.
    pub fn accepted(&self, topic: &str, taken: usize, ignored: usize, restarted: usize) {
        add(&self.accepted, 1);
        add(&self.taken, taken as u64);
        add(&self.ignored, ignored as u64);
        add(&self.restarted, restarted as u64);
        self.service.metrics().record_ros2(topic, "accepted", 1);
    }

    /// `n` messages or objects of `topic` not taken for `cause`; logs `detail` unless the cause
    /// was logged within the interval.
    pub fn refused(&self, topic: &str, cause: Cause, n: usize, detail: &dyn std::fmt::Display) {
        if n == 0 {
            return;
        }
        add(&self.causes[cause as usize], n as u64);
        self.service
            .metrics()
            .record_ros2(topic, cause.name(), n as u64);
        if self.first_in_interval(cause, Instant::now()) {
            warn!(
                topic,
                cause = cause.name(),
                "ROS 2 input refused: {detail} (logged at most once per interval per cause)"
            );
        }
    }

    /// Whether `cause` was not logged within the interval before `now` (and is logged now).
    fn first_in_interval(&self, cause: Cause, now: Instant) -> bool {
        let mut last = self
            .last_logged
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let slot = &mut last[cause as usize];
        let first = slot.is_none_or(|t| now.duration_since(t) >= self.log_interval);
        if first {
            *slot = Some(now);
        }
        first
    }

    /// The stats block.
    pub fn summary(&self) -> Ros2Stats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        let cause = |c: Cause| get(&self.causes[c as usize]);
        Ros2Stats {
            enabled: self.enabled,
            tracks: u32::try_from(get(&self.tracks)).unwrap_or(u32::MAX),
            messages: Ros2MessageCounts {
                received: get(&self.received),
                accepted: get(&self.accepted),
                elsewhere: get(&self.elsewhere),
                dropped: cause(Cause::Dropped),
                bad_cdr: cause(Cause::BadCdr),
                wrong_type: cause(Cause::WrongType),
                out_of_order: cause(Cause::OutOfOrder),
                frame_changed: cause(Cause::FrameChanged),
                limit: cause(Cause::Limit),
            },
            objects: Ros2ObjectCounts {
                taken: get(&self.taken),
                ignored: get(&self.ignored),
                unknown_label: cause(Cause::UnknownLabel),
                bad_value: cause(Cause::BadValue),
                restarted: get(&self.restarted),
            },
            forecasts: self.forecasts.outcomes(),
            forecasts_dropped: get(&self.forecasts_dropped),
            latency_us: self.forecasts.latency(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_logged_at_most_once_per_interval() {
        let c = Ros2Counters::new(true, Arc::new(ServerStats::new()), Duration::from_secs(10));
        let t0 = Instant::now();
        assert!(c.first_in_interval(Cause::BadCdr, t0));
        assert!(!c.first_in_interval(Cause::BadCdr, t0 + Duration::from_secs(9)));
        assert!(c.first_in_interval(Cause::WrongType, t0 + Duration::from_secs(9)));
        assert!(c.first_in_interval(Cause::BadCdr, t0 + Duration::from_secs(10)));
    }

    #[test]
    fn every_cause_counts_under_its_own_name() {
        let c = Ros2Counters::new(true, Arc::new(ServerStats::new()), Duration::from_secs(10));
        for (i, cause) in Cause::ALL.into_iter().enumerate() {
            c.refused("people", cause, i + 1, &"test");
        }
        let s = c.summary();
        assert_eq!(
            [
                s.messages.dropped,
                s.messages.bad_cdr,
                s.messages.wrong_type,
                s.messages.out_of_order,
                s.messages.frame_changed,
                s.messages.limit,
                s.objects.unknown_label,
                s.objects.bad_value,
            ],
            [1, 2, 3, 4, 5, 6, 7, 8]
        );
        let text = c.service.metrics().render().unwrap();
        assert!(
            text.contains("neurosym_ros2_inputs_total{topic=\"people\",outcome=\"bad_cdr\"} 2"),
            "{text}"
        );
    }
}
