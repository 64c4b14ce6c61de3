//! `ClientOptions`: the codec, the timeout and the retry budget of a [`Client`](crate::Client).

use std::time::Duration;

use neurosym_proto::Codec;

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
    /// How long one attempt waits for its reply. A retry gets a fresh timeout; a predict
    /// takes at most `(retries + 2) ×` this (with `retries` = 0, one timeout).
    pub timeout: Duration,
    /// How many times a failed predict is sent again, each time to a replica not tried yet
    /// (the same one after a timeout when no other is known), when the failure is worth it
    /// (timeout, replica gone, `overloaded`, `shutting_down`). An attempt that reached no
    /// replica at all costs no retry. 0 turns re-sending off: one attempt, whatever happens.
    /// Forecasts are idempotent (same request, same seed, same answer), so a retry is safe.
    pub retries: u32,
    /// Largest reply payload accepted, in bytes.
    pub max_reply_bytes: usize,
    /// Spread predict queries over the replicas found through their liveliness tokens.
    /// `false` sends every query to the shared key, where zenoh picks the nearest replica.
    pub discovery: bool,
}

impl Default for ClientOptions {
    fn default() -> Self {
        Self {
            codec: Codec::Bincode,
            timeout: DEFAULT_TIMEOUT,
            retries: 1,
            max_reply_bytes: DEFAULT_MAX_REPLY_BYTES,
            discovery: true,
        }
    }
}
