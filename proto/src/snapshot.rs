//! `Snapshot`: the request a planner sends to `neurosym/v1/predict/<model>`.
//!
//! A snapshot is the scene as the robot sees it now: every tracked agent with its recent
//! positions, a few static key objects, and options for the forecast it wants back.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{PROTOCOL_VERSION, default_version, impl_message};

/// A scene snapshot: the body of a predict query. Travels as JSON or bincode.
///
/// All coordinates are metres in the frame named by `frame_id`; all times are seconds on one
/// clock (the planner's), shared by `stamp` and every history point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Snapshot {
    /// Protocol version; must be 1. JSON clients may leave it out.
    #[serde(default = "default_version")]
    pub version: u32,
    /// Caller's id for this request, echoed in the forecast or error reply.
    pub request_id: String,
    /// Time of the snapshot in seconds. Forecast point k is at `stamp + (k+1)·time_step`.
    pub stamp: f64,
    /// Coordinate frame of every position (for example `"map"`), echoed in the forecast.
    pub frame_id: String,
    /// Tracked agents with their observed histories.
    pub agents: Vec<AgentTrack>,
    /// Static key objects in the scene (doors, counters); empty when absent.
    #[serde(default)]
    pub static_objects: Vec<StaticObject>,
    /// What to predict and how; every option has a server-side default.
    #[serde(default)]
    pub options: PredictOptions,
}

impl Snapshot {
    /// A version-1 snapshot with no static objects and default options.
    pub fn new(
        request_id: impl Into<String>,
        stamp: f64,
        frame_id: impl Into<String>,
        agents: Vec<AgentTrack>,
    ) -> Self {
        Self {
            version: PROTOCOL_VERSION,
            request_id: request_id.into(),
            stamp,
            frame_id: frame_id.into(),
            agents,
            static_objects: Vec::new(),
            options: PredictOptions::default(),
        }
    }
}

impl_message!(Snapshot, "snapshot", bincode: true);

/// One tracked agent and its observed positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AgentTrack {
    /// Agent id, unique within the snapshot; forecasts are keyed by it.
    pub id: String,
    /// What the agent is; `pedestrian` when absent.
    #[serde(default)]
    pub kind: AgentKind,
    /// Observed positions, oldest first, at any rate; the server resamples them to the
    /// model's time step.
    pub history: Vec<StampedPoint>,
}

/// What kind of agent a track belongs to.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AgentKind {
    /// A person walking; the kind the models are trained on.
    #[default]
    Pedestrian,
    /// A robot, for example the ego robot itself.
    Robot,
    /// Anything else. A JSON kind this version does not know also decodes as `other`.
    #[serde(other)]
    Other,
}

/// A position at a time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StampedPoint {
    /// Time in seconds, on the same clock as the snapshot's `stamp`.
    pub t: f64,
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
}

/// A static key object (door, counter, exit) that agents may interact with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StaticObject {
    /// Object id, unique within the snapshot.
    pub id: String,
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
}

/// Options for one prediction. An absent or `null` option means "the server's default".
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct PredictOptions {
    /// How far ahead to predict; default: the model's trained horizon.
    pub horizon: Option<Horizon>,
    /// Number of sample trajectories K per agent; default: the server's configured K.
    pub samples: Option<u32>,
    /// Seed for the sampler, for reproducible samples; default: random.
    pub seed: Option<u64>,
    /// Ids of the agents to forecast; absent or `null` forecasts every agent. All agents are
    /// still used as context.
    pub agents: Option<Vec<String>>,
    /// Whether to return the pairwise QTC states and alpha weights the model used.
    pub include_interactions: bool,
    /// The caller's remaining budget, milliseconds, counted from the request's arrival at the
    /// server: a request still queued when it has passed is answered `deadline_exceeded`
    /// without running the model. Absent: no deadline.
    pub deadline_ms: Option<u64>,
    /// Per-person modes K: each forecast agent also gets up to K paths with a confidence each
    /// (summing to 1 per agent), clustered from `draws` joint draws of the model. Absent or
    /// `null`: no modes. 0, or more than the server's `limits.max_modes`, is `bad_request`.
    pub modes: Option<u32>,
    /// Joint draws M the modes are reduced from (seeded like the samples); default: the
    /// server's `modes.draws`. Fewer than `modes`, or more than `limits.max_samples`, is
    /// `bad_request`; ignored without `modes`.
    pub draws: Option<u32>,
}

/// Forecast horizon, in model steps or in seconds.
///
/// JSON: `{"steps": 12}` or `{"seconds": 4.8}`. Seconds are turned into whole steps of the
/// model's time step by the server.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Horizon {
    /// A number of model steps.
    Steps(u32),
    /// A duration in seconds.
    Seconds(f64),
}
