//! `ServeError`: every reason a predict query can fail, as typed variants.
//!
//! These are hot-path errors (a flood of bad requests must not allocate more than the message),
//! so each failure is a variant carrying what the message needs. [`crate::reply::error_reply`] is
//! the one place that turns a `ServeError` into a wire [`ErrorReply`](neurosym_proto::ErrorReply).

use neurosym_core::error::HistoryError;
use neurosym_proto::{DecodeError, EncodeError};

/// Why a predict query was not answered with a forecast.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The payload did not decode, was too large, or had another protocol version.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// The query's key is a predict key without a plain model name (e.g. a wildcard).
    #[error("key `{key}` names no model: query neurosym/v1/predict/<model> with a model name")]
    NoModelInKey {
        /// The query's key expression.
        key: String,
    },
    /// No loaded model answers to the name in the key.
    #[error("no model named `{name}` is loaded (loaded: {available}); see neurosym/v1/models")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// The names that are loaded, comma-separated.
        available: String,
    },
    /// A configured limit was exceeded; `what` describes the request, `limit` is the config key.
    #[error("{what}; the limit {limit} is {max}")]
    LimitExceeded {
        /// What the request holds, e.g. "scene has 300 agents".
        what: String,
        /// Name of the limit in the server configuration, e.g. `max_agents`.
        limit: &'static str,
        /// The limit's value.
        max: u64,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{field} is not a finite number ({value})")]
    NonFinite {
        /// Which field, e.g. `stamp` or `static_objects[2].x`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// An agent (or static object) has an empty id.
    #[error("{what}[{index}] has an empty id")]
    EmptyId {
        /// `agents` or `static_objects`.
        what: &'static str,
        /// Its index in the snapshot.
        index: usize,
    },
    /// Two agents (or static objects) share an id.
    #[error("{what}: id `{id}` appears more than once")]
    DuplicateId {
        /// `agents` or `static_objects`.
        what: &'static str,
        /// The repeated id.
        id: String,
    },
    /// An agent's history cannot be used (empty, non-finite, unsorted, duplicate time, stale).
    #[error("agent `{agent}`: {source}")]
    History {
        /// The agent's id.
        agent: String,
        /// What is wrong with its history.
        source: HistoryError,
    },
    /// An option has a value outside its domain (samples 0, horizon 0 or not finite).
    #[error("{option}: {reason}")]
    BadOption {
        /// The option, e.g. `options.samples`.
        option: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// The prepared scene does not fit the model (e.g. coordinates so large that resampling
    /// overflows); the model's own check says why.
    #[error("the scene cannot be served by model `{model}`: {reason}")]
    Scene {
        /// The model's name.
        model: String,
        /// The model's reason.
        reason: String,
    },
    /// The horizon is longer than the model serves.
    #[error("horizon of {steps} steps is longer than model `{model}` serves ({max} steps)")]
    HorizonTooLong {
        /// Steps asked for.
        steps: usize,
        /// The model's name.
        model: String,
        /// The model's longest horizon.
        max: usize,
    },
    /// The queue is full.
    #[error(
        "the server's queue is full ({capacity} requests waiting); retry later or on another replica"
    )]
    Overloaded {
        /// The queue's capacity.
        capacity: usize,
    },
    /// The request's deadline (`options.deadline_ms` after its arrival) will have passed
    /// before a forward pass as long as the worker's previous one could end.
    #[error(
        "the request's deadline of {deadline_ms} ms passes before it can be served: it waited          {waited_ms} ms and a forward takes about {forward_ms} ms; it was not run"
    )]
    DeadlineExceeded {
        /// The request's `options.deadline_ms`.
        deadline_ms: u64,
        /// How long it had waited when a worker took it, ms.
        waited_ms: u64,
        /// The worker's previous forward pass, ms (the time the request would still need).
        forward_ms: u64,
    },
    /// The server is draining before exit.
    #[error("the server is shutting down and accepts no new requests; retry on another replica")]
    ShuttingDown,
    /// The forward pass failed.
    #[error("inference failed in model `{model}` version {version}: {source}")]
    Inference {
        /// The model's name.
        model: String,
        /// The model's version.
        version: String,
        /// The model's error (boxed: candle's error is large, and this is the rare path).
        source: Box<neurosym_nets::Error>,
    },
    /// The forecast could not be encoded (never expected).
    #[error("the reply could not be encoded: {0}")]
    Encode(#[from] EncodeError),
    /// A server bug (a panic in a worker, a request dropped without an answer).
    #[error("internal error: {0}")]
    Internal(String),
}
