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
    /// Frames of streams another replica serves, left to it (with several replicas each stream
    /// has one owner among them; docs/protocol.md, section 17).
    pub elsewhere: u64,
}

/// The ROS 2 interface: tracks kept now, messages and objects received, forecasts published.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct Ros2Stats {
    /// Whether the server is a ROS 2 node (`[ros2] enabled`).
    pub enabled: bool,
    /// People tracked now, over the input topics.
    pub tracks: u32,
    /// Messages received on the input topics, and what became of them.
    pub messages: Ros2MessageCounts,
    /// Objects of accepted messages, and what became of them.
    pub objects: Ros2ObjectCounts,
    /// `PredictedObjects` published (`ok`) and forecasts that failed, by code.
    pub forecasts: OutcomeCounts,
    /// Forecasts skipped because a newer message of the same topic superseded them before a
    /// worker took them (backpressure).
    pub forecasts_dropped: u64,
    /// Message arrival to `PredictedObjects` publication, microseconds.
    pub latency_us: LatencySummary,
}

/// What became of the messages received on the ROS 2 input topics. Every refused message is
/// counted under one cause.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct Ros2MessageCounts {
    /// Messages received.
    pub received: u64,
    /// Messages whose people were added to the histories.
    pub accepted: u64,
    /// Messages of input topics another replica serves, left to it (with several replicas each
    /// input topic has one owner among them, as a stream does; docs/ros2.md).
    pub elsewhere: u64,
    /// Dropped unread because newer ones filled the inbox (backpressure).
    pub dropped: u64,
    /// Not valid CDR for the topic's type.
    pub bad_cdr: u64,
    /// Another type (or type hash) than the topic's.
    pub wrong_type: u64,
    /// A stamp not after the topic's last one.
    pub out_of_order: u64,
    /// A `frame_id` other than the topic's.
    pub frame_changed: u64,
    /// Over a limit of the histories (people, memory) or of predict.
    pub limit: u64,
}

/// What became of the objects (people) in accepted ROS 2 messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
pub struct Ros2ObjectCounts {
    /// Taken as people and forecast.
    pub taken: u64,
    /// Left out: their most probable label is not one of `ros2.labels`.
    pub ignored: u64,
    /// Left out: a label the message type does not define.
    pub unknown_label: u64,
    /// Left out: a NaN or infinite position, or an id already in the message.
    pub bad_value: u64,
    /// Taken, with a new history: the track jumped further than `ros2.jump_distance_m`.
    pub restarted: u64,
}
