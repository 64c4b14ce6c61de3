//! The two payload codecs (JSON and bincode 2), how a zenoh encoding picks one, and the
//! typed decode errors.
//!
//! Decoding is defensive: the payload size is checked first, JSON keeps serde_json's
//! recursion limit (128), and bincode runs with a claim cap so that a lying length prefix
//! fails before it allocates.

use std::fmt;

use bincode::config::{Configuration, Limit, LittleEndian, Varint};
use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

use crate::error_reply::ErrorCode;
use crate::limits::{BINCODE_CLAIM_LIMIT, DecodeLimits};
use crate::message::{Message, PROTOCOL_VERSION};

/// Zenoh encoding string of JSON payloads (zenoh's predefined `application/json`).
pub const ENCODING_JSON: &str = "application/json";

/// Zenoh encoding string of bincode payloads (a custom encoding; zenoh carries it verbatim).
pub const ENCODING_BINCODE: &str = "application/x-neurosym-bincode";

/// Other encoding prefixes read as JSON: zenoh's `text/json`.
const ENCODING_JSON_ALIASES: &[&str] = &["text/json"];

type BincodeConfig = Configuration<LittleEndian, Varint, Limit<BINCODE_CLAIM_LIMIT>>;

/// The bincode configuration of the wire: `standard()` (little endian, varint integers) with
/// the claim cap [`BINCODE_CLAIM_LIMIT`].
const BINCODE_CONFIG: BincodeConfig =
    bincode::config::standard().with_limit::<BINCODE_CLAIM_LIMIT>();

/// A payload codec.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Codec {
    /// UTF-8 JSON; any language. Encoding [`ENCODING_JSON`].
    Json,
    /// bincode 2 serde, `standard()` config; Rust clients built on this crate. Encoding
    /// [`ENCODING_BINCODE`].
    Bincode,
}

impl Codec {
    /// The zenoh encoding string to put on a payload of this codec.
    pub fn encoding(self) -> &'static str {
        match self {
            Codec::Json => ENCODING_JSON,
            Codec::Bincode => ENCODING_BINCODE,
        }
    }

    /// The codec named by a zenoh encoding string, if known.
    ///
    /// Zenoh prints an encoding as `prefix` or `prefix;schema`; only the prefix counts,
    /// compared without case and surrounding spaces. `application/json` and `text/json` are
    /// JSON; `application/x-neurosym-bincode` is bincode.
    pub fn from_encoding(encoding: &str) -> Option<Codec> {
        let prefix = encoding.split(';').next().unwrap_or_default().trim();
        if prefix.eq_ignore_ascii_case(ENCODING_JSON)
            || ENCODING_JSON_ALIASES
                .iter()
                .any(|alias| prefix.eq_ignore_ascii_case(alias))
        {
            Some(Codec::Json)
        } else if prefix.eq_ignore_ascii_case(ENCODING_BINCODE) {
            Some(Codec::Bincode)
        } else {
            None
        }
    }

    /// The codec of a request: its encoding if known ([`Codec::from_encoding`]); otherwise
    /// (for example zenoh's default `zenoh/bytes`) JSON if the first byte that is not JSON
    /// whitespace is `{`, else bincode. (A bincode message starts with its version, byte
    /// `0x01`, never `{`.)
    pub fn detect(encoding: &str, payload: &[u8]) -> Codec {
        if let Some(codec) = Codec::from_encoding(encoding) {
            return codec;
        }
        let first = payload
            .iter()
            .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'));
        if first == Some(&b'{') {
            Codec::Json
        } else {
            Codec::Bincode
        }
    }

    /// Encodes a value. JSON writes non-finite floats as `null` (which no f64 field accepts
    /// back); bincode writes them as they are.
    pub fn encode<T: Serialize>(self, value: &T) -> Result<Vec<u8>, EncodeError> {
        match self {
            Codec::Json => serde_json::to_vec(value).map_err(EncodeError::Json),
            Codec::Bincode => {
                bincode::serde::encode_to_vec(value, BINCODE_CONFIG).map_err(EncodeError::Bincode)
            }
        }
    }

    /// Decodes a top-level message and checks its version.
    ///
    /// In order: the size limit ([`DecodeError::TooLarge`]); the codec's support for the
    /// message ([`DecodeError::JsonOnly`]); the body ([`DecodeError::Json`],
    /// [`DecodeError::Bincode`], [`DecodeError::TrailingBytes`]); then the version
    /// ([`DecodeError::UnsupportedVersion`]). A JSON object whose body does not parse but
    /// whose `version` reads as another number also gets `UnsupportedVersion`: JSON names
    /// the field, so the client meant it. Bincode does not: a body that does not parse there
    /// is a bincode error, whatever its first byte.
    pub fn decode<T: Message>(
        self,
        payload: &[u8],
        limits: &DecodeLimits,
    ) -> Result<T, DecodeError> {
        check_size(payload, limits)?;
        if self == Codec::Bincode && !T::BINCODE {
            return Err(DecodeError::JsonOnly { message: T::NAME });
        }
        match self.decode_body::<T>(payload) {
            Ok(message) => {
                check_version(message.version())?;
                Ok(message)
            }
            Err(DecodeError::Json(err)) => match json_version(payload) {
                Some(got) if got != PROTOCOL_VERSION => Err(unsupported(got)),
                _ => Err(DecodeError::Json(err)),
            },
            Err(err) => Err(err),
        }
    }

    /// Decodes any value with the same limits but no version check: for nested types and
    /// tests. Prefer [`Codec::decode`] for whole messages.
    pub fn decode_unversioned<T: DeserializeOwned>(
        self,
        payload: &[u8],
        limits: &DecodeLimits,
    ) -> Result<T, DecodeError> {
        check_size(payload, limits)?;
        self.decode_body(payload)
    }

    fn decode_body<T: DeserializeOwned>(self, payload: &[u8]) -> Result<T, DecodeError> {
        match self {
            Codec::Json => serde_json::from_slice(payload).map_err(DecodeError::Json),
            Codec::Bincode => {
                let (value, read) = bincode::serde::decode_from_slice(payload, BINCODE_CONFIG)
                    .map_err(DecodeError::Bincode)?;
                if read != payload.len() {
                    return Err(DecodeError::TrailingBytes {
                        extra: payload.len() - read,
                    });
                }
                Ok(value)
            }
        }
    }
}

impl fmt::Display for Codec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Codec::Json => "json",
            Codec::Bincode => "bincode",
        })
    }
}

fn check_size(payload: &[u8], limits: &DecodeLimits) -> Result<(), DecodeError> {
    if payload.len() > limits.max_payload_bytes {
        return Err(DecodeError::TooLarge {
            size: payload.len(),
            limit: limits.max_payload_bytes,
        });
    }
    Ok(())
}

fn check_version(got: u32) -> Result<(), DecodeError> {
    if got == PROTOCOL_VERSION {
        Ok(())
    } else {
        Err(unsupported(got))
    }
}

fn unsupported(got: u32) -> DecodeError {
    DecodeError::UnsupportedVersion {
        got,
        supported: PROTOCOL_VERSION,
    }
}

/// The `version` of a JSON object that failed to decode, if it has a readable one.
fn json_version(payload: &[u8]) -> Option<u32> {
    #[derive(serde::Deserialize)]
    struct Probe {
        version: Option<u32>,
    }
    serde_json::from_slice::<Probe>(payload).ok()?.version
}

/// A payload that could not be decoded.
#[derive(Debug, Error)]
pub enum DecodeError {
    /// The payload is over [`DecodeLimits::max_payload_bytes`]; nothing was decoded.
    #[error("payload is {size} bytes, over the limit of {limit} bytes")]
    TooLarge {
        /// Payload size in bytes.
        size: usize,
        /// The limit in bytes.
        limit: usize,
    },
    /// Not valid JSON, or valid JSON of the wrong shape. The message names the line and
    /// column, and the field or type expected.
    #[error("invalid JSON payload: {0}")]
    Json(#[source] serde_json::Error),
    /// Not a valid bincode encoding of the message.
    #[error("invalid bincode payload: {}", describe_bincode(.0))]
    Bincode(#[source] bincode::error::DecodeError),
    /// A bincode payload with bytes left over after the message: a client built from a
    /// different layout of the types.
    #[error(
        "bincode payload has {extra} bytes left over after the message; \
         client and server were probably built from different neurosym-proto versions"
    )]
    TrailingBytes {
        /// Number of unread bytes.
        extra: usize,
    },
    /// The message is JSON-only (it holds free-form JSON) and was asked for in bincode.
    #[error("{message} messages are JSON-only; send or request them as application/json")]
    JsonOnly {
        /// [`Message::NAME`] of the message.
        message: &'static str,
    },
    /// The message's `version` is not [`PROTOCOL_VERSION`].
    #[error(
        "unsupported protocol version {got}: this side speaks version {supported} \
         (keys under neurosym/v{supported}/)"
    )]
    UnsupportedVersion {
        /// The version in the message.
        got: u32,
        /// The version this crate speaks.
        supported: u32,
    },
}

impl DecodeError {
    /// The error code the server answers this failure with.
    pub fn code(&self) -> ErrorCode {
        match self {
            DecodeError::TooLarge { .. } => ErrorCode::PayloadTooLarge,
            DecodeError::UnsupportedVersion { .. } => ErrorCode::UnsupportedVersion,
            DecodeError::Json(_)
            | DecodeError::Bincode(_)
            | DecodeError::TrailingBytes { .. }
            | DecodeError::JsonOnly { .. } => ErrorCode::BadRequest,
        }
    }
}

/// bincode's own `Display` is its `Debug`; say it in words for common cases.
fn describe_bincode(err: &bincode::error::DecodeError) -> String {
    use bincode::error::DecodeError as E;
    match err {
        E::UnexpectedEnd { additional } => format!(
            "payload ends early ({additional} more bytes needed): truncated, or not a bincode \
             message of this type"
        ),
        E::LimitExceeded => format!(
            "payload declares more data than the {BINCODE_CLAIM_LIMIT} byte decode cap \
             (a corrupt length prefix?)"
        ),
        E::Utf8 { inner } => format!("a string is not valid UTF-8: {inner}"),
        E::UnexpectedVariant {
            type_name, found, ..
        } => format!("variant index {found} is not a valid {type_name}"),
        E::InvalidBooleanValue(v) => format!("byte {v} is not a valid bool"),
        E::Serde(bincode::serde::DecodeError::AnyNotSupported) => {
            "this type holds free-form JSON and cannot be decoded from bincode".to_string()
        }
        E::OtherString(s) => s.clone(),
        E::Other(s) => (*s).to_string(),
        other => other.to_string(),
    }
}

/// A value that could not be encoded (in practice: never, for this crate's types).
#[derive(Debug, Error)]
pub enum EncodeError {
    /// serde_json refused the value.
    #[error("JSON encoding failed: {0}")]
    Json(#[source] serde_json::Error),
    /// bincode refused the value.
    #[error("bincode encoding failed: {0}")]
    Bincode(#[source] bincode::error::EncodeError),
}
