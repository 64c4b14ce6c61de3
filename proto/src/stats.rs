//! `Stats`: the reply of `neurosym/v1/stats/<zid>`: counters and latency summaries of one
//! replica since it started. JSON-only.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::counts::{LatencySummary, OutcomeCounts, ReloadCounts};
use crate::forecast::ModelRef;
use crate::message::{default_version, impl_message};
use crate::service_stats::{QtcStats, Ros2Stats, StreamStats};

/// Counters and latencies of one replica since start. JSON-only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Stats {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The replica's zenoh id.
    pub zid: String,
    /// Seconds since the server started.
    pub uptime_s: f64,
    /// Predict requests answered, by outcome.
    pub requests: OutcomeCounts,
    /// Scenes waiting in the queue now.
    pub queue_depth: u32,
    /// Capacity of the queue.
    pub queue_capacity: u32,
    /// Forward passes run.
    pub batches: u64,
    /// Batch sizes seen: `[size, count]` pairs, ascending by size, sizes never seen left out.
    pub batch_size_hist: Vec<(u32, u64)>,
    /// End-to-end latency of answered requests (arrival to reply), microseconds.
    pub latency_us: LatencySummary,
    /// Time requests waited in the queue, microseconds.
    pub queue_us: LatencySummary,
    /// Time of the forward passes, microseconds (one value per batch).
    pub inference_us: LatencySummary,
    /// Models loaded now.
    pub models: Vec<ModelRef>,
    /// The QTC labeller's queries (`neurosym/v1/qtc`); zero from servers without it.
    #[serde(default)]
    pub qtc: QtcStats,
    /// The streaming mode (`neurosym/v1/observe/*`); zero from servers without it.
    #[serde(default)]
    pub streams: StreamStats,
    /// The ROS 2 interface; zero (`enabled: false`) from servers without it.
    #[serde(default)]
    pub ros2: Ros2Stats,
    /// The same figures over the last minute only (absent from servers that keep none).
    #[serde(default)]
    pub window: Option<StatsWindow>,
    /// Model files loaded, rejected and unloaded since start; zero from servers without them.
    #[serde(default)]
    pub model_reloads: ReloadCounts,
}

impl Default for Stats {
    /// A replica that has done nothing: version 1, every count zero, no id.
    fn default() -> Self {
        Self {
            version: default_version(),
            zid: String::new(),
            uptime_s: 0.0,
            requests: OutcomeCounts::default(),
            queue_depth: 0,
            queue_capacity: 0,
            batches: 0,
            batch_size_hist: Vec::new(),
            latency_us: LatencySummary::default(),
            queue_us: LatencySummary::default(),
            inference_us: LatencySummary::default(),
            models: Vec::new(),
            qtc: QtcStats::default(),
            streams: StreamStats::default(),
            ros2: Ros2Stats::default(),
            window: None,
            model_reloads: ReloadCounts::default(),
        }
    }
}

/// A replica's figures over a recent window (the last 50 to 60 s): what `Stats` counts since
/// start, over `seconds` only.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct StatsWindow {
    /// How many seconds the window covers.
    pub seconds: f64,
    /// Predict requests answered in the window, by outcome.
    pub requests: OutcomeCounts,
    /// Forward passes run in the window.
    pub batches: u64,
    /// End-to-end latency of the window's forecasts, microseconds.
    pub latency_us: LatencySummary,
    /// Queue waits of the window's forecasts, microseconds.
    pub queue_us: LatencySummary,
    /// The window's forward passes, microseconds (one value per batch).
    pub inference_us: LatencySummary,
}

impl_message!(Stats, "stats", bincode: false);
