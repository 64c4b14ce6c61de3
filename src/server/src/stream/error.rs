//! `StreamError`: why a frame was refused or a stream forecast failed, published as an
//! `ErrorReply` on `neurosym/v1/forecast/<stream>/error`.

use neurosym_proto::ErrorCode;

use crate::error::ServeError;
use crate::reply::error_code;

/// Why a frame was refused or its forecast failed.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// The frame did not decode or broke a rule or limit of predict (ids, finite numbers,
    /// agents, static objects, samples), or its forecast failed as a predict query would.
    #[error(transparent)]
    Serve(#[from] ServeError),
    /// Already `max` streams are tracked.
    #[error(
        "the server tracks {max} streams already (its limit stream.max_streams); retry once a stream idles out, or on another replica"
    )]
    TooManyStreams {
        /// The limit.
        max: usize,
    },
    /// The stream would track more agents than its limit.
    #[error(
        "the stream would track {count} agents (seen, or unseen for less than stream.agent_timeout_s); the limit stream.max_agents is {max}"
    )]
    TooManyAgents {
        /// Agents it would track.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// The histories would hold more bytes than the limit.
    #[error(
        "the stream histories would hold about {needed} bytes; the limit stream.max_memory_bytes is {max}"
    )]
    Memory {
        /// Estimated bytes after the frame.
        needed: usize,
        /// The limit.
        max: usize,
    },
    /// The frame is not newer than the stream's last frame.
    #[error(
        "frame stamp {stamp} is not after the stream's last frame ({last}); stamps must increase"
    )]
    OutOfOrder {
        /// The frame's stamp.
        stamp: f64,
        /// The last accepted stamp.
        last: f64,
    },
    /// The frame's coordinate frame is not the stream's.
    #[error(
        "frame_id `{now}` differs from the stream's `{was}`; a stream keeps one coordinate frame (use another stream)"
    )]
    FrameChanged {
        /// The stream's frame.
        was: String,
        /// The frame's.
        now: String,
    },
    /// The model name in the frame cannot be a model name.
    #[error("model `{0}` is not a model name (one key chunk without / * $ ? #)")]
    BadModelName(String),
}

impl StreamError {
    /// The wire code of the error reply.
    pub fn code(&self) -> ErrorCode {
        match self {
            StreamError::Serve(e) => error_code(e),
            StreamError::TooManyStreams { .. } | StreamError::Memory { .. } => {
                ErrorCode::Overloaded
            }
            StreamError::TooManyAgents { .. }
            | StreamError::OutOfOrder { .. }
            | StreamError::FrameChanged { .. }
            | StreamError::BadModelName(_) => ErrorCode::BadRequest,
        }
    }
}
