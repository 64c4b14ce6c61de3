//! The counters and latency quantiles every stats block shares: requests per outcome
//! ([`OutcomeCounts`]), a latency distribution's quantiles ([`LatencySummary`]), and model-file
//! events ([`ReloadCounts`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Number of predict requests per outcome: `ok` plus one counter per [`ErrorCode`].
///
/// [`ErrorCode`]: crate::ErrorCode
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct OutcomeCounts {
    /// Answered with a forecast.
    pub ok: u64,
    /// Answered `bad_request`.
    pub bad_request: u64,
    /// Answered `unknown_model`.
    pub unknown_model: u64,
    /// Answered `overloaded`.
    pub overloaded: u64,
    /// Answered `internal`.
    pub internal: u64,
    /// Answered `unsupported_version`.
    pub unsupported_version: u64,
    /// Answered `payload_too_large`.
    pub payload_too_large: u64,
    /// Answered `shutting_down`.
    pub shutting_down: u64,
    /// Answered `deadline_exceeded`.
    pub deadline_exceeded: u64,
}

impl OutcomeCounts {
    /// Sum of all counters.
    pub fn total(&self) -> u64 {
        self.ok
            + self.bad_request
            + self.unknown_model
            + self.overloaded
            + self.internal
            + self.unsupported_version
            + self.payload_too_large
            + self.shutting_down
            + self.deadline_exceeded
    }
}

/// Quantiles of a latency distribution, in microseconds. All zero when `count` is 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct LatencySummary {
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest value recorded.
    pub max: u64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Number of values recorded.
    pub count: u64,
}

#[cfg(feature = "hdr")]
impl From<&hdrhistogram::Histogram<u64>> for LatencySummary {
    /// The quantiles of a histogram of microseconds (all zero when it is empty).
    fn from(h: &hdrhistogram::Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self::default();
        }
        Self {
            p50: h.value_at_quantile(0.50),
            p90: h.value_at_quantile(0.90),
            p99: h.value_at_quantile(0.99),
            p999: h.value_at_quantile(0.999),
            max: h.max(),
            mean: h.mean(),
            count: h.len(),
        }
    }
}

/// Model-file events of a replica's models folder since start (the Prometheus series
/// `neurosym_model_reload_total{result}`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct ReloadCounts {
    /// Files loaded (`result="ok"`).
    pub ok: u64,
    /// Files rejected (`result="error"`); the previous model of that name keeps serving.
    pub error: u64,
    /// Models unloaded because their file was deleted (`result="unloaded"`).
    pub unloaded: u64,
}
