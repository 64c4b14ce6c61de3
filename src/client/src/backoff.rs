//! `OverloadBackoff`: how long a [`Client`](crate::Client) waits before sending a predict again
//! after an `overloaded` reply: capped exponential delays with jitter (`backon`), so that
//! clients turned away by a full queue neither hammer it nor retry in lockstep.
//!
//! Delay `n` (from 0) is `min(min_delay · 2ⁿ, max_delay)` plus a uniformly random jitter of up
//! to that much again, so it lies in `[base, 2·base)`. The predict's deadline bounds the whole:
//! a delay that would end past it is not waited, the `overloaded` error is returned instead.

use std::time::Duration;

use backon::{BackoffBuilder, ExponentialBuilder};

/// The backoff schedule after `overloaded` replies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverloadBackoff {
    /// The first delay (before jitter).
    pub min_delay: Duration,
    /// The largest delay (before jitter).
    pub max_delay: Duration,
    /// Most `overloaded` replies retried within one predict (the deadline may stop it sooner).
    pub max_retries: usize,
}

impl Default for OverloadBackoff {
    /// 5 ms, doubling up to 200 ms, at most 16 times: a replica's queue (256 requests at
    /// ~1,500/s) drains in ~170 ms, so the later delays wait about as long as it takes.
    fn default() -> Self {
        Self {
            min_delay: Duration::from_millis(5),
            max_delay: Duration::from_millis(200),
            max_retries: 16,
        }
    }
}

impl OverloadBackoff {
    /// The delays of one predict, in order; ends after `max_retries` of them.
    pub fn delays(&self) -> impl Iterator<Item = Duration> + use<> {
        ExponentialBuilder::default()
            .with_min_delay(self.min_delay)
            .with_max_delay(self.max_delay)
            .with_factor(2.0)
            .with_jitter()
            .with_max_times(self.max_retries)
            .build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_grow_to_the_cap_with_jitter_and_stop() {
        let b = OverloadBackoff {
            min_delay: Duration::from_millis(10),
            max_delay: Duration::from_millis(80),
            max_retries: 6,
        };
        let delays: Vec<Duration> = b.delays().collect();
        assert_eq!(delays.len(), 6);
        for (n, d) in delays.iter().enumerate() {
            let base = Duration::from_millis((10u64 << n).min(80));
            assert!(
                *d >= base && *d < base * 2,
                "delay {n}: {d:?}, base {base:?}"
            );
        }
        // Jitter: two schedules are not the same (64 draws, never equal by chance).
        let a: Vec<Duration> = (0..8).flat_map(|_| b.delays()).collect();
        let c: Vec<Duration> = (0..8).flat_map(|_| b.delays()).collect();
        assert_ne!(a, c);
    }
}
