//! `Health`: the reply of `neurosym/v1/health`, one per replica. JSON-only.
//!
//! A query on the health key reaches every replica; each answers with its own `zid`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{default_version, impl_message};

/// A replica's health. JSON-only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Health {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// Overall state.
    pub status: HealthStatus,
    /// The replica's zenoh id, as in `neurosym/v1/replica/<zid>/...` and
    /// `neurosym/v1/alive/<zid>`.
    pub zid: String,
    /// Seconds since the server started.
    pub uptime_s: f64,
    /// Number of loaded models.
    pub models: u32,
    /// Scenes waiting in the queue now.
    pub queue_depth: u32,
    /// Capacity of the queue; past it, requests get `overloaded`.
    pub queue_capacity: u32,
    /// Inference worker threads.
    pub workers: u32,
}

impl_message!(Health, "health", bincode: false);

/// A replica's overall state. JSON: `"ok"`, `"degraded"` or `"draining"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HealthStatus {
    /// Serving normally.
    Ok,
    /// Serving, but something is wrong: a rejected model file, or a queue near capacity.
    Degraded,
    /// Shutting down: finishing accepted work, refusing new work with `shutting_down`.
    Draining,
}
