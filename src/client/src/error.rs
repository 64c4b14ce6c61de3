//! `ClientError`: every way a query to the service can fail, as a typed variant, and which of
//! them the client may retry on another replica.

use std::time::Duration;

use neurosym_proto::{DecodeError, EncodeError, ErrorCode};
use thiserror::Error;

/// The result of a client call.
pub type Result<T, E = ClientError> = std::result::Result<T, E>;

/// A query that did not produce the expected reply.
#[derive(Debug, Error)]
pub enum ClientError {
    /// The server answered with an `ErrorReply` (through `reply_err`).
    #[error("server replied {code}: {message}")]
    Server {
        /// What kind of failure, for programs.
        code: ErrorCode,
        /// What went wrong, for people.
        message: String,
        /// The request id the server echoed (`""` when it could not decode the request).
        request_id: String,
    },
    /// No reply arrived within the timeout: the server is stalled, overloaded past its queue,
    /// or unreachable halfway through.
    #[error("no reply on {key} within {} ms", timeout.as_millis())]
    Timeout {
        /// The key queried.
        key: String,
        /// The timeout of the attempt.
        timeout: Duration,
    },
    /// The query ended with no reply at all: no queryable matched the key (no server running,
    /// not reachable through this zenoh session, or the replica has just gone).
    #[error(
        "no reply on {key}: no server answered (none is running, or none is reachable \
         through this zenoh session; see the -e/--connect and -m/--mode flags)"
    )]
    NoReply {
        /// The key queried.
        key: String,
    },
    /// A reply arrived but its payload could not be decoded.
    #[error("cannot decode the {what} reply on {key}")]
    Decode {
        /// The key queried.
        key: String,
        /// The message that was expected (`"forecast"`, `"error_reply"`, ...).
        what: &'static str,
        /// Why.
        #[source]
        source: DecodeError,
    },
    /// An error reply that is not a neurosym `ErrorReply` (zenoh itself, or a foreign
    /// queryable on the key).
    #[error("error reply on {key} that is not a neurosym error: {message}")]
    Foreign {
        /// The key queried.
        key: String,
        /// The reply's payload as text.
        message: String,
    },
    /// The request could not be encoded (in practice: never, for the proto types).
    #[error("cannot encode the request")]
    Encode(#[from] EncodeError),
    /// The model name is not a single key chunk (it contains `/`, `*`, `$`, `?` or `#`, or is
    /// empty).
    #[error("invalid model name {name:?}: a model name is one key chunk without / * $ ? #")]
    InvalidModel {
        /// The name given.
        name: String,
    },
    /// The stream name is not a single key chunk (as a model name).
    #[error("invalid stream name {name:?}: a stream name is one key chunk without / * $ ? #")]
    InvalidStream {
        /// The name given.
        name: String,
    },
    /// A zenoh call failed (opening the session, declaring, sending a query).
    #[error("zenoh: {context}: {reason}")]
    Zenoh {
        /// What was being done.
        context: String,
        /// Zenoh's reason.
        reason: String,
    },
}

impl ClientError {
    /// The wrapped server error code, if the server answered with an error reply.
    pub fn code(&self) -> Option<ErrorCode> {
        match self {
            ClientError::Server { code, .. } => Some(*code),
            _ => None,
        }
    }

    /// Whether the same request may succeed on another replica: a timeout, a replica that
    /// answered nothing (gone), or the server codes `overloaded` and `shutting_down`. Other
    /// server errors (`bad_request`, `unknown_model`, `internal`, ...) are the request's or
    /// the model's, and are returned at once.
    pub fn is_retryable_elsewhere(&self) -> bool {
        match self {
            ClientError::Timeout { .. } | ClientError::NoReply { .. } => true,
            ClientError::Server { code, .. } => {
                matches!(code, ErrorCode::Overloaded | ErrorCode::ShuttingDown)
            }
            _ => false,
        }
    }

    /// A short, stable label of the outcome, for counting: the server's error code
    /// (`"overloaded"`, ...), `"timeout"`, `"lost"` (no reply at all), `"decode"`,
    /// `"foreign"`, `"encode"`, `"invalid_model"`, `"invalid_stream"` or `"zenoh"`.
    pub fn label(&self) -> &'static str {
        match self {
            ClientError::Server { code, .. } => code.as_str(),
            ClientError::Timeout { .. } => "timeout",
            ClientError::NoReply { .. } => "lost",
            ClientError::Decode { .. } => "decode",
            ClientError::Foreign { .. } => "foreign",
            ClientError::Encode(_) => "encode",
            ClientError::InvalidModel { .. } => "invalid_model",
            ClientError::InvalidStream { .. } => "invalid_stream",
            ClientError::Zenoh { .. } => "zenoh",
        }
    }

    pub(crate) fn zenoh(context: impl Into<String>, err: impl std::fmt::Display) -> Self {
        ClientError::Zenoh {
            context: context.into(),
            reason: err.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn server(code: ErrorCode) -> ClientError {
        ClientError::Server {
            code,
            message: String::new(),
            request_id: String::new(),
        }
    }

    #[test]
    fn only_transient_failures_are_retried_elsewhere() {
        let key = String::from("k");
        assert!(
            ClientError::Timeout {
                key: key.clone(),
                timeout: Duration::from_millis(5)
            }
            .is_retryable_elsewhere()
        );
        assert!(ClientError::NoReply { key: key.clone() }.is_retryable_elsewhere());
        assert!(server(ErrorCode::Overloaded).is_retryable_elsewhere());
        assert!(server(ErrorCode::ShuttingDown).is_retryable_elsewhere());
        for code in [
            ErrorCode::BadRequest,
            ErrorCode::UnknownModel,
            ErrorCode::Internal,
            ErrorCode::UnsupportedVersion,
            ErrorCode::PayloadTooLarge,
            ErrorCode::DeadlineExceeded,
        ] {
            assert!(!server(code).is_retryable_elsewhere(), "{code}");
        }
        assert!(!ClientError::InvalidModel { name: key }.is_retryable_elsewhere());
        assert_eq!(server(ErrorCode::Overloaded).label(), "overloaded");
    }
}
