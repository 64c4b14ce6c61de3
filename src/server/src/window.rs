//! `Window`: the last minute of one replica, beside the since-start counters of
//! [`ServerStats`](crate::stats::ServerStats): outcomes, forward passes and latency histograms
//! in [`SLOTS`] slots of [`SLOT`] each, the oldest dropped as time moves on.
//!
//! The window is the current slot plus the [`SLOTS`]` - 1` before it, so it covers the last
//! 50 to 60 s (less right after start); its `seconds` says exactly how much. One mutex guards
//! all slots, taken once per recorded request or batch.

use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use neurosym_proto::{LatencySummary, StatsWindow};

use crate::outcome::{OUTCOMES, outcome_counts};

/// Length of one slot.
pub const SLOT: Duration = Duration::from_secs(10);

/// Slots kept: the window spans `SLOTS × SLOT` at most.
pub const SLOTS: usize = 6;

/// Largest latency a window histogram tracks, µs (one minute); larger values are clamped.
const MAX_TRACKED_US: u64 = 60_000_000;

fn histogram() -> Histogram<u64> {
    // Two significant digits: a window holds 3 × SLOTS of them, so they are kept small.
    Histogram::new_with_bounds(1, MAX_TRACKED_US, 2)
        .expect("constant histogram bounds are valid; this is a bug")
}

/// One slot's figures.
#[derive(Debug)]
struct Slot {
    /// Which slot since start this holds (`u64::MAX`: none yet).
    index: u64,
    outcomes: [u64; OUTCOMES],
    batches: u64,
    latency: Histogram<u64>,
    queue: Histogram<u64>,
    inference: Histogram<u64>,
}

impl Slot {
    fn empty() -> Self {
        Self {
            index: u64::MAX,
            outcomes: [0; OUTCOMES],
            batches: 0,
            latency: histogram(),
            queue: histogram(),
            inference: histogram(),
        }
    }

    fn reset(&mut self, index: u64) {
        self.index = index;
        self.outcomes = [0; OUTCOMES];
        self.batches = 0;
        self.latency.reset();
        self.queue.reset();
        self.inference.reset();
    }
}

/// The last minute of a replica. See the module docs.
#[derive(Debug)]
pub struct Window {
    started: Instant,
    slots: Mutex<Vec<Slot>>,
}

impl Window {
    /// An empty window; slots count from `started`.
    pub fn new(started: Instant) -> Self {
        Self {
            started,
            slots: Mutex::new((0..SLOTS).map(|_| Slot::empty()).collect()),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Vec<Slot>> {
        // Nothing panics while it is held; if something did, the counters are still sound.
        self.slots.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn index_at(&self, now: Instant) -> u64 {
        let since = now.saturating_duration_since(self.started);
        u64::try_from(since.as_nanos() / SLOT.as_nanos()).unwrap_or(u64::MAX - 1)
    }

    /// Runs `f` on the slot of `now`, emptied first if it held an older slot.
    fn with_slot(&self, now: Instant, f: impl FnOnce(&mut Slot)) {
        let index = self.index_at(now);
        let mut slots = self.lock();
        let slot = &mut slots[(index % SLOTS as u64) as usize];
        if slot.index != index {
            slot.reset(index);
        }
        f(slot);
    }

    /// Counts one answered request in outcome slot `outcome` (see `crate::outcome`).
    pub fn record_outcome(&self, now: Instant, outcome: usize) {
        self.with_slot(now, |s| s.outcomes[outcome] += 1);
    }

    /// Records a forecast's total and queue latencies, µs.
    pub fn record_request(&self, now: Instant, total_us: u64, queue_us: u64) {
        self.with_slot(now, |s| {
            s.latency.saturating_record(total_us.max(1));
            s.queue.saturating_record(queue_us.max(1));
        });
    }

    /// Records one forward pass of `inference_us`.
    pub fn record_batch(&self, now: Instant, inference_us: u64) {
        self.with_slot(now, |s| {
            s.batches += 1;
            s.inference.saturating_record(inference_us.max(1));
        });
    }

    /// The window as of `now`: the slots of the last `SLOTS × SLOT`, merged.
    pub fn summary(&self, now: Instant) -> StatsWindow {
        let current = self.index_at(now);
        let oldest = current.saturating_sub(SLOTS as u64 - 1);
        let mut outcomes = [0u64; OUTCOMES];
        let mut batches = 0;
        let (mut latency, mut queue, mut inference) = (histogram(), histogram(), histogram());
        for slot in self.lock().iter() {
            if slot.index == u64::MAX || slot.index < oldest || slot.index > current {
                continue;
            }
            for (total, n) in outcomes.iter_mut().zip(slot.outcomes) {
                *total += n;
            }
            batches += slot.batches;
            // Same bounds on both sides: adding cannot fail.
            let _ = latency.add(&slot.latency);
            let _ = queue.add(&slot.queue);
            let _ = inference.add(&slot.inference);
        }
        let window_start = self.started + SLOT * u32::try_from(oldest).unwrap_or(u32::MAX);
        StatsWindow {
            seconds: now.saturating_duration_since(window_start).as_secs_f64(),
            requests: outcome_counts(|i| outcomes[i]),
            batches,
            latency_us: LatencySummary::from(&latency),
            queue_us: LatencySummary::from(&queue),
            inference_us: LatencySummary::from(&inference),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcome::outcome_index;

    #[test]
    fn the_window_keeps_the_last_slots_and_drops_older_ones() {
        let t0 = Instant::now();
        let w = Window::new(t0);
        let at = |s: u64| t0 + Duration::from_secs(s);
        w.record_outcome(at(1), outcome_index(None));
        w.record_request(at(1), 900, 100);
        w.record_batch(at(1), 500);
        w.record_outcome(at(35), outcome_index(None));
        w.record_request(at(35), 300, 10);
        let early = w.summary(at(40));
        assert_eq!(early.requests.ok, 2);
        assert_eq!(early.batches, 1);
        assert_eq!(early.latency_us.count, 2);
        assert!((early.seconds - 40.0).abs() < 1e-9, "{}", early.seconds);
        // At 65 s the window starts at 10 s: the request at 1 s is out, the one at 35 s in.
        let later = w.summary(at(65));
        assert_eq!(later.requests.ok, 1);
        // Two significant digits: 300 µs is read back within 1 %.
        assert_eq!(later.batches, 0);
        assert!(
            (297..=303).contains(&later.latency_us.max),
            "{:?}",
            later.latency_us
        );
        assert!((later.seconds - 55.0).abs() < 1e-9, "{}", later.seconds);
        // A slot reused for a later period starts empty.
        w.record_outcome(at(61), outcome_index(None));
        assert_eq!(w.summary(at(65)).requests.ok, 2);
        assert_eq!(w.summary(at(200)).requests.total(), 0);
    }
}
