//! `ClientOptions`: the codec, the timeout and the retry budget of a [`Client`](crate::Client).

use std::time::Duration;

use neurosym_proto::Codec;

use crate::backoff::OverloadBackoff;

/// Default per-attempt timeout: generous for a CPU forward of a busy scene with K = 20, short
/// enough for a planner to fall back.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(2);

/// Default cap on a reply's size: 64 MiB (a forecast of 256 agents × 100 samples × 64 steps
/// is about 26 MiB in bincode).
pub const DEFAULT_MAX_REPLY_BYTES: usize = 64 << 20;

/// How a [`Client`](crate::Client) talks to the service.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClientOptions {
    /// Codec of predict requests (the server answers in the same one). Bincode, the default,
    /// is the compact and fast choice for Rust; JSON is there for debugging and parity with
    /// other languages. Control replies (models, health, stats) are JSON regardless.
    pub codec: Codec,
    /// How long one attempt waits for its reply. A retry gets a fresh timeout, within the
    /// predict's bound ([`ClientOptions::predict_bound`]).
    pub timeout: Duration,
    /// How many times a failed predict is sent again, each time to a replica not tried yet
    /// (the same one after a timeout when no other is known), when the failure is worth it
    /// (timeout, replica gone, `overloaded`, `shutting_down`). An attempt that reached no
    /// replica at all costs no retry, nor does an `overloaded` one (it is retried after a
    /// backoff, see [`ClientOptions::backoff`]). 0 turns re-sending off: one attempt, whatever
    /// happens.
    /// Forecasts are idempotent (same request, same seed, same answer), so a retry is safe.
    pub retries: u32,
    /// Largest reply payload accepted, in bytes.
    pub max_reply_bytes: usize,
    /// Spread predict queries over the replicas found through their liveliness tokens.
    /// `false` sends every query to the shared key, where zenoh picks the nearest replica.
    pub discovery: bool,
    /// The delays before sending a predict again after `overloaded`, within its deadline.
    pub backoff: OverloadBackoff,
}

impl ClientOptions {
    /// The longest a [`Client::predict`](crate::Client::predict) takes before it returns:
    /// `(retries + 2) × timeout` (every attempt the retry budget allows, plus up to one timeout
    /// of waiting for a replica to come back), or one `timeout` with retries off; no attempt
    /// runs past it (plus a 200 ms grace for zenoh's own timeout reply).
    pub fn predict_bound(&self) -> Duration {
        if self.retries == 0 {
            self.timeout
        } else {
            self.timeout.saturating_mul(self.retries.saturating_add(2))
        }
    }
}

impl Default for ClientOptions {
    fn default() -> Self {
        Self {
            codec: Codec::Bincode,
            timeout: DEFAULT_TIMEOUT,
            retries: 1,
            max_reply_bytes: DEFAULT_MAX_REPLY_BYTES,
            discovery: true,
            backoff: OverloadBackoff::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_predict_bound_counts_every_attempt_and_one_wait() {
        let opts = |retries| ClientOptions {
            timeout: Duration::from_millis(500),
            retries,
            ..ClientOptions::default()
        };
        assert_eq!(opts(0).predict_bound(), Duration::from_millis(500));
        assert_eq!(opts(1).predict_bound(), Duration::from_millis(1500));
        assert_eq!(opts(3).predict_bound(), Duration::from_millis(2500));
        // No overflow at the extreme.
        assert_eq!(
            opts(u32::MAX).predict_bound(),
            Duration::from_millis(500) * u32::MAX
        );
    }
}
