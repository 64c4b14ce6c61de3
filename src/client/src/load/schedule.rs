//! The open-loop timeline: query `i` is due at `start + i / rate`, whatever happened to the
//! queries before it, and the pacer that sends each query at its due time.
//!
//! Latency is measured from the due time, not from the moment the query actually left, so a
//! server (or a client) that stalls cannot hide behind coordinated omission: the queries that
//! should have been sent during a stall are sent late, at once, and their wait counts.

use std::time::{Duration, Instant};

/// A fixed arrival timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    start: Instant,
    rate: f64,
}

impl Schedule {
    /// Queries at `rate` per second from `start` on. `rate` must be positive and finite (the
    /// CLI checks it).
    pub fn new(start: Instant, rate: f64) -> Self {
        Self { start, rate }
    }

    /// When the timeline starts.
    pub fn start(&self) -> Instant {
        self.start
    }

    /// Queries per second.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Offset of query `i` from the start: `i / rate`. Computed from `i` each time, so no
    /// rounding error accumulates over millions of queries.
    pub fn offset(&self, i: u64) -> Duration {
        Duration::from_secs_f64(i as f64 / self.rate)
    }

    /// The intended send time of query `i`.
    pub fn due(&self, i: u64) -> Instant {
        self.start + self.offset(i)
    }

    /// How many queries fall due strictly within the first `window` of the timeline.
    pub fn count_within(&self, window: Duration) -> u64 {
        let n = (window.as_secs_f64() * self.rate).ceil();
        // Float rounding can put query n exactly on the edge; the edge belongs to the next window.
        let n = n as u64;
        if n > 0 && self.offset(n - 1) >= window {
            n - 1
        } else {
            n
        }
    }
}

/// Runs the timeline on the calling thread: for `i` in `0..limit`, while `due(i) < until`,
/// sleeps until `due(i)` and calls `send(i, due)`. `send` must hand the query off and return
/// (spawn it): the pacer never waits for replies. A `send` that is late (the thread was
/// descheduled, or `send` itself was slow) does not move later due times; the queries that
/// fell due meanwhile are sent at once. Returns how many were sent.
///
/// It sleeps with `std::thread::sleep` (tens of µs late on Linux) rather than a tokio timer
/// (1 ms granularity), which would add up to a millisecond to every measured latency.
pub fn pace(
    schedule: &Schedule,
    limit: u64,
    until: Instant,
    mut send: impl FnMut(u64, Instant),
) -> u64 {
    let mut sent = 0;
    while sent < limit {
        let due = schedule.due(sent);
        if due >= until {
            break;
        }
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        send(sent, due);
        sent += 1;
    }
    sent
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn due_times_follow_the_rate_exactly() {
        let start = Instant::now();
        let s = Schedule::new(start, 250.0);
        assert_eq!(s.due(0), start);
        assert_eq!(s.offset(1), Duration::from_millis(4));
        assert_eq!(s.offset(1000), Duration::from_secs(4));
        // No accumulated drift after ten million queries at an awkward rate.
        let odd = Schedule::new(start, 3.0);
        let far = odd.offset(10_000_000).as_secs_f64();
        assert!((far - 10_000_000.0 / 3.0).abs() < 1e-6, "{far}");
        assert_eq!(s.count_within(Duration::from_secs(1)), 250);
        assert_eq!(s.count_within(Duration::from_millis(1001)), 251);
        assert_eq!(s.count_within(Duration::ZERO), 0);
    }

    #[test]
    fn pace_sends_on_the_timeline_even_after_a_stall() {
        let start = Instant::now() + Duration::from_millis(5);
        let s = Schedule::new(start, 1000.0);
        let mut log = Vec::new();
        let sent = pace(&s, 40, start + Duration::from_secs(5), |i, due| {
            log.push((i, due, Instant::now()));
            if i == 10 {
                // A 15 ms stall of the sending side: queries 11..=25 fall due meanwhile.
                std::thread::sleep(Duration::from_millis(15));
            }
        });
        assert_eq!(sent, 40);
        for (i, due, at) in &log {
            assert_eq!(*due, s.due(*i), "due time of {i} moved");
            assert!(*at >= *due, "query {i} sent before it was due");
        }
        // The queries delayed by the stall went out right after it, not 1 ms apart.
        let (_, _, after_stall) = log[11];
        let (_, _, caught_up) = log[20];
        assert!(caught_up - after_stall < Duration::from_millis(5));
        // Measured from the due time, the stall shows up as latency of those queries.
        assert!(log[11].2 - log[11].1 >= Duration::from_millis(10));
    }

    #[test]
    fn pace_stops_at_the_limit_or_the_end() {
        let start = Instant::now();
        let s = Schedule::new(start, 10_000.0);
        assert_eq!(pace(&s, 7, start + Duration::from_secs(1), |_, _| {}), 7);
        let until = start + Duration::from_millis(2);
        let mut count = 0;
        let sent = pace(&s, u64::MAX, until, |_, due| {
            assert!(due < until);
            count += 1;
        });
        assert_eq!(sent, count);
        assert_eq!(sent, s.count_within(Duration::from_millis(2)));
    }
}
