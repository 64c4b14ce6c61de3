//! Counters of the two interfaces beside predict, in the stats reply: the QTC labeller
//! ([`QtcStats`]) and the streaming mode ([`StreamStats`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::counts::{LatencySummary, OutcomeCounts};

/// `neurosym/v1/qtc` queries answered, by outcome, and their latency.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct QtcStats {
    /// Queries answered, by outcome (`ok` for labels).
    pub requests: OutcomeCounts,
    /// Arrival to reply of answered queries, microseconds.
    pub latency_us: LatencySummary,
}

/// The streaming mode: streams and agents tracked now, frames and forecasts since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct StreamStats {
    /// Streams tracked now.
    pub streams: u32,
    /// Agents tracked now, over all streams.
    pub agents: u32,
    /// Estimated bytes held by the histories now.
    pub memory_bytes: u64,
    /// Frames received, and what became of them.
    pub frames: FrameCounts,
    /// Forecasts published, and errors published on the stream's error key, by code.
    pub forecasts: OutcomeCounts,
    /// Forecasts skipped because a newer frame of the same stream superseded them before a
    /// worker took them (backpressure).
    pub forecasts_dropped: u64,
    /// Agents dropped after `stream.agent_timeout_s` unseen.
    pub agents_expired: u64,
    /// Streams dropped after `stream.idle_timeout_s` without a frame.
    pub streams_expired: u64,
    /// Frame arrival to forecast publication, microseconds.
    pub latency_us: LatencySummary,
}

/// What became of the frames received on `neurosym/v1/observe/*`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct FrameCounts {
    /// Frames received.
    pub received: u64,
    /// Frames added to a stream's history.
    pub accepted: u64,
    /// Frames refused with an error on the stream's error key (bad frame, limit).
    pub rejected: u64,
    /// Frames dropped unread because newer ones filled the inbox (backpressure).
    pub dropped: u64,
}
