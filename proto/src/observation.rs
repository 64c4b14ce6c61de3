//! `Observation`: one frame a planner publishes on `neurosym/v1/observe/<stream>` in the
//! streaming mode: the current position of every tracked agent, no history. The server keeps
//! the history per stream and agent and publishes a [`Forecast`](crate::Forecast) on
//! `neurosym/v1/forecast/<stream>`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{PROTOCOL_VERSION, default_version, impl_message};
use crate::snapshot::{AgentKind, PredictOptions, StaticObject};

/// One frame of a stream. Travels as JSON or bincode (the publication's encoding says which;
/// the stream's forecasts use the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Observation {
    /// Protocol version; must be 1. JSON clients may leave it out.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The sender's frame counter, echoed in the forecast's `request_id` as `<stream>/<seq>`.
    #[serde(default)]
    pub seq: u64,
    /// Time of the frame, seconds; strictly increasing within a stream.
    pub stamp: f64,
    /// Coordinate frame of every position (for example `"map"`); fixed for a stream.
    pub frame_id: String,
    /// The agents seen in this frame, with their current positions. Agents left out are kept
    /// (not forecast) until unseen for the server's `stream.agent_timeout_s`.
    pub agents: Vec<ObservedAgent>,
    /// Static key objects in the scene now; empty when absent.
    #[serde(default)]
    pub static_objects: Vec<StaticObject>,
    /// Model to forecast with (a name or `default`); `null` is `default`.
    #[serde(default)]
    pub model: Option<String>,
    /// Forecast options (horizon, samples K, seed, agents, interactions), as in a snapshot.
    #[serde(default)]
    pub options: PredictOptions,
}

impl_message!(Observation, "observation", bincode: true);

impl Observation {
    /// Frame `seq` at `stamp` in `frame_id`, seeing `agents`: no static objects, the default
    /// model and options.
    pub fn new(
        seq: u64,
        stamp: f64,
        frame_id: impl Into<String>,
        agents: Vec<ObservedAgent>,
    ) -> Self {
        Self {
            version: PROTOCOL_VERSION,
            seq,
            stamp,
            frame_id: frame_id.into(),
            agents,
            static_objects: Vec::new(),
            model: None,
            options: PredictOptions::default(),
        }
    }
}

/// One agent seen in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ObservedAgent {
    /// Agent id, unique within the frame and stable across the stream's frames.
    pub id: String,
    /// What the agent is; `pedestrian` when absent.
    #[serde(default)]
    pub kind: AgentKind,
    /// x in metres, at the frame's `stamp`.
    pub x: f64,
    /// y in metres, at the frame's `stamp`.
    pub y: f64,
}

impl ObservedAgent {
    /// A pedestrian `id` at `(x, y)`.
    pub fn pedestrian(id: impl Into<String>, x: f64, y: f64) -> Self {
        Self {
            id: id.into(),
            kind: AgentKind::Pedestrian,
            x,
            y,
        }
    }
}
