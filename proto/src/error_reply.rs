//! `ErrorReply`: what the server sends with `reply_err` when it cannot answer a query.
//!
//! Every failed query gets exactly one of these, in the request's codec (JSON when the
//! request could not even be decoded far enough to tell).

use std::fmt;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{PROTOCOL_VERSION, default_version, impl_message};

/// An error answer to a query. Travels as JSON or bincode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct ErrorReply {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The request's `request_id`, or `""` when the request could not be decoded.
    #[serde(default)]
    pub request_id: String,
    /// What kind of failure, for programs.
    pub code: ErrorCode,
    /// What went wrong, for people: names the field, limit or model concerned.
    pub message: String,
}

impl ErrorReply {
    /// A version-1 error reply.
    pub fn new(request_id: impl Into<String>, code: ErrorCode, message: impl Into<String>) -> Self {
        Self {
            version: PROTOCOL_VERSION,
            request_id: request_id.into(),
            code,
            message: message.into(),
        }
    }
}

impl fmt::Display for ErrorReply {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.code, self.message)
    }
}

impl_message!(ErrorReply, "error_reply", bincode: true);

/// Why a query failed. JSON: the snake_case name, for example `"bad_request"`.
///
/// The set is closed in v1: a new code is a breaking change, except `deadline_exceeded`,
/// which only answers requests carrying `options.deadline_ms` (clients that know it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The payload could not be decoded, or it broke a limit (agents, history points,
    /// samples, horizon) or a rule (non-finite number, unknown option). Fix the request;
    /// retrying it unchanged fails again.
    BadRequest,
    /// No model of the name in the key is loaded. `neurosym/v1/models` lists those that are.
    UnknownModel,
    /// The server's queue is full. Retry later, or on another replica.
    Overloaded,
    /// A bug or a failed forward pass on the server. Retrying may work; report it if it
    /// persists.
    Internal,
    /// The message's `version` is not one this server speaks.
    UnsupportedVersion,
    /// The payload is larger than the server's `max_payload_bytes`.
    PayloadTooLarge,
    /// The server is draining before exit and accepts no new work. Retry on another replica.
    ShuttingDown,
    /// The request's `options.deadline_ms` passed while it waited, so it was not run. Sent
    /// only to requests that carry a deadline. Not worth retrying: its caller has given up.
    DeadlineExceeded,
}

impl ErrorCode {
    /// Every code, in declaration order.
    pub const ALL: [ErrorCode; 8] = [
        ErrorCode::BadRequest,
        ErrorCode::UnknownModel,
        ErrorCode::Overloaded,
        ErrorCode::Internal,
        ErrorCode::UnsupportedVersion,
        ErrorCode::PayloadTooLarge,
        ErrorCode::ShuttingDown,
        ErrorCode::DeadlineExceeded,
    ];

    /// The wire name, as in JSON (`"bad_request"`).
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::BadRequest => "bad_request",
            ErrorCode::UnknownModel => "unknown_model",
            ErrorCode::Overloaded => "overloaded",
            ErrorCode::Internal => "internal",
            ErrorCode::UnsupportedVersion => "unsupported_version",
            ErrorCode::PayloadTooLarge => "payload_too_large",
            ErrorCode::ShuttingDown => "shutting_down",
            ErrorCode::DeadlineExceeded => "deadline_exceeded",
        }
    }

    /// Whether the same request may succeed if sent again later (or to another replica).
    pub fn is_retryable(self) -> bool {
        matches!(
            self,
            ErrorCode::Overloaded | ErrorCode::Internal | ErrorCode::ShuttingDown
        )
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn as_str_matches_serde_name() {
        for code in ErrorCode::ALL {
            let json = serde_json::to_string(&code).unwrap();
            assert_eq!(json, format!("\"{}\"", code.as_str()));
        }
    }
}
