//! `neurosym-proto`: the wire contract between the neurosym forecast server and its clients.
//!
//! A planner sends a [`Snapshot`] as the payload of a zenoh query on
//! [`keys::predict`]`(model)`; the server answers with one [`Forecast`], or with an
//! [`ErrorReply`] through `reply_err`. The request's zenoh encoding picks the [`Codec`]
//! (JSON or bincode), and the reply uses the same one. Control queries ([`keys::MODELS`],
//! [`keys::HEALTH`], [`keys::stats`]) are answered in JSON only.
//!
//! This crate holds types and bytes only: by default it does not depend on zenoh (the server hands
//! the encoding string to [`Codec::detect`]) and does not check meaning (finite numbers,
//! scene limits): the server does. The optional feature `zenoh` adds `zenoh_args`, the connection
//! flags every neurosym binary parses.
//!
//! # Layout
//!
//! - [`message`]: [`PROTOCOL_VERSION`] and the [`Message`] trait of top-level messages.
//! - [`snapshot`]: the request, [`Snapshot`], with tracks, static objects and options.
//! - [`forecast`]: the reply, [`Forecast`], with samples, interactions, warnings, timings.
//! - [`error_reply`]: [`ErrorReply`] and the [`ErrorCode`]s.
//! - [`qtc_labels`]: the QTC labeller's reply, [`QtcLabels`], and its selector parameters
//!   [`QtcParams`].
//! - [`observation`]: [`Observation`], one frame of the streaming mode.
//! - [`model_info`], [`health`], [`stats`]: the JSON-only control replies;
//!   [`service_stats`]: the labeller's and the streams' counters inside [`Stats`]; [`counts`]:
//!   the outcome counters and latency quantiles they all use.
//! - [`codec`]: [`Codec`] (JSON, bincode), encoding strings, [`DecodeError`].
//! - [`limits`]: [`DecodeLimits`], the memory guards applied while decoding.
//! - [`keys`]: every key expression, with builders and parsers.
//! - [`schema`]: the JSON Schemas checked in under `proto/schema/`.
//! - `zenoh_args` (feature `zenoh`): `ZenohArgs`, zenoh's example flags, into a `zenoh::Config`.
//!
//! # Which codec carries what
//!
//! | message | JSON | bincode |
//! | --- | --- | --- |
//! | [`Snapshot`], [`Forecast`], [`ErrorReply`], [`QtcLabels`], [`Observation`] | yes | yes |
//! | [`ModelList`], [`Health`], [`Stats`] | yes | no: control replies are JSON by design ([`ModelList`] holds free-form JSON) |
//!
//! bincode's serde mode cannot drive `deserialize_any`, so the bincode types use no
//! `untagged`, `flatten`, `skip_serializing_if` or `serde_json::Value`; a test keeps it so.

pub mod codec;
pub mod counts;
pub mod error_reply;
pub mod forecast;
pub mod health;
pub mod keys;
pub mod limits;
pub mod message;
pub mod model_info;
pub mod observation;
pub mod qtc_labels;
pub mod schema;
pub mod service_stats;
pub mod snapshot;
pub mod stats;
#[cfg(feature = "zenoh")]
pub mod zenoh_args;

pub use codec::{Codec, DecodeError, ENCODING_BINCODE, ENCODING_JSON, EncodeError};
pub use counts::{LatencySummary, OutcomeCounts, ReloadCounts};
pub use error_reply::{ErrorCode, ErrorReply};
pub use forecast::{
    AgentForecast, Forecast, Interactions, ModelRef, PairInteraction, PathMode, Point2, Timings,
    Warning, warning_codes,
};
pub use health::{Health, HealthStatus};
pub use limits::{BINCODE_CLAIM_LIMIT, DEFAULT_MAX_PAYLOAD_BYTES, DecodeLimits};
pub use message::{Message, PROTOCOL_VERSION};
pub use model_info::{ModelInfo, ModelList, RejectedModel};
pub use observation::{Observation, ObservedAgent};
pub use qtc_labels::{ParamError, Q12, QtcCalculus, QtcLabels, QtcParams};
pub use service_stats::{
    FrameCounts, QtcStats, Ros2MessageCounts, Ros2ObjectCounts, Ros2Stats, StreamStats,
};
pub use snapshot::{
    AgentKind, AgentTrack, Horizon, PredictOptions, Snapshot, StampedPoint, StaticObject,
};
pub use stats::{Stats, StatsWindow};
