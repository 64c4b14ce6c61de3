//! `Forecast`: the reply to a predict query, with K sample trajectories per agent.
//!
//! Also the optional interaction block (pairwise QTC states and alpha weights), warnings
//! about the input, and server-side timings.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{default_version, impl_message};

/// A predicted position `[x, y]` in metres, in the snapshot's frame.
///
/// An array rather than an object so that `numpy.asarray(agent["samples"])` is directly an
/// array of shape `(K, horizon, 2)`.
pub type Point2 = [f64; 2];

/// The reply to a snapshot. Travels in the request's codec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Forecast {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The snapshot's `request_id`, echoed.
    pub request_id: String,
    /// The snapshot's `stamp`, echoed; time zero of the forecast.
    pub stamp: f64,
    /// The snapshot's `frame_id`, echoed; the frame of every point.
    pub frame_id: String,
    /// The model that produced the forecast.
    pub model: ModelRef,
    /// Seconds between two forecast points (the model's step).
    pub time_step: f64,
    /// Number of points in every trajectory.
    pub horizon: u32,
    /// One entry per forecast agent, in snapshot order.
    pub agents: Vec<AgentForecast>,
    /// Pairwise QTC states and alpha weights; present only when the snapshot asked with
    /// `include_interactions` and the model uses them (JSON `null` otherwise).
    #[serde(default)]
    pub interactions: Option<Interactions>,
    /// Things the server changed or doubted about the input; empty when all was well.
    #[serde(default)]
    pub warnings: Vec<Warning>,
    /// Where the time went on the server.
    #[serde(default)]
    pub timings: Timings,
}

impl_message!(Forecast, "forecast", bincode: true);

/// Name and version of a served model.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub struct ModelRef {
    /// The model's name, as used in `neurosym/v1/predict/<name>`.
    pub name: String,
    /// The model's version string from its manifest.
    pub version: String,
}

/// The forecast of one agent: K sample trajectories, and its modes when asked for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AgentForecast {
    /// The agent's id from the snapshot.
    pub id: String,
    /// K trajectories, each of `horizon` points; point k (from 0) is at
    /// `stamp + (k+1)·time_step`. A deterministic model returns K = 1. Sample k of every agent
    /// belongs to one joint draw of the scene.
    pub samples: Vec<Vec<Point2>>,
    /// Per-person modes, highest confidence first: at most `options.modes` paths, fewer when
    /// fewer draws differ; empty unless the snapshot asked for modes.
    #[serde(default)]
    pub modes: Vec<PathMode>,
}

/// One mode of one agent: a path and how likely it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PathMode {
    /// The share of the model's draws in this mode's cluster, in (0, 1]; an agent's modes sum
    /// to 1.
    pub confidence: f64,
    /// `horizon` points, timed as the samples.
    pub path: Vec<Point2>,
}

/// The pairwise qualitative interactions (QTC) the model used as input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Interactions {
    /// QTC calculus, for example `"QTC_C"`.
    pub calculus: String,
    /// Distance threshold in metres below which a relative motion counts as zero.
    pub threshold: f64,
    /// Agents taking part, in the order the model saw them.
    pub agent_ids: Vec<String>,
    /// Number of observed steps the states cover.
    pub steps: u32,
    /// One entry per ordered pair (ego, other).
    pub pairs: Vec<PairInteraction>,
}

/// QTC states and alpha weights of one ordered agent pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PairInteraction {
    /// The agent whose point of view the states take.
    pub ego: String,
    /// The other agent.
    pub other: String,
    /// One QTC state per observed step, as symbols, for example `"-0+0"`.
    pub states: Vec<String>,
    /// The alpha weight of the pair per observed frame.
    pub alpha: Vec<f32>,
}

/// A remark about the input that did not stop the forecast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Warning {
    /// Machine-readable code, for example `short_history` (see [`warning_codes`]). The list
    /// is open: clients must accept codes they do not know.
    pub code: String,
    /// The agent concerned, if any.
    #[serde(default)]
    pub agent: Option<String>,
    /// Human-readable explanation.
    pub message: String,
}

/// Warning codes the server uses. Clients must tolerate other codes.
pub mod warning_codes {
    /// The agent's history was shorter than the model's observation length and was extended
    /// by the server's documented policy.
    pub const SHORT_HISTORY: &str = "short_history";
    /// `options.agents` named an agent that is not in the snapshot; it was skipped.
    pub const UNKNOWN_AGENT: &str = "unknown_agent";
    /// A horizon given in seconds was rounded to whole model steps.
    pub const HORIZON_ROUNDED: &str = "horizon_rounded";
}

/// Server-side timings of one request, in microseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Timings {
    /// Time spent waiting in the server's queue.
    pub queue_us: u64,
    /// Time of the batched forward pass that served this request.
    pub inference_us: u64,
    /// Time from the query's arrival to the reply being sent.
    pub total_us: u64,
    /// Number of scenes in the batch this request was part of.
    pub batch_size: u32,
}
