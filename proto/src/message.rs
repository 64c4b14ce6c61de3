//! The protocol version and the [`Message`] trait that every top-level message implements.
//!
//! A message is what travels as one zenoh payload: a query body or a reply body. Nested
//! types (an agent's track, a sample trajectory) are not messages and carry no version.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// The protocol version this crate speaks; it is also the `v1` in every key expression.
///
/// Every top-level message carries it in its `version` field. Additive, backwards-compatible
/// changes keep version 1; a breaking change moves to version 2 and `neurosym/v2/...` keys.
pub const PROTOCOL_VERSION: u32 = 1;

/// Serde default for a missing `version` field: JSON clients may leave it out.
pub(crate) fn default_version() -> u32 {
    PROTOCOL_VERSION
}

/// A top-level message: one zenoh payload, with a protocol version.
///
/// [`Codec::decode`](crate::Codec::decode) takes any `Message` and rejects a payload whose
/// `version` is not [`PROTOCOL_VERSION`] with
/// [`DecodeError::UnsupportedVersion`](crate::DecodeError::UnsupportedVersion).
pub trait Message: Serialize + DeserializeOwned {
    /// Short, stable name of the message (`"snapshot"`, `"forecast"`, ...): the schema file
    /// name without `.json`, and the word used in error messages.
    const NAME: &'static str;

    /// Whether the message can travel as bincode. Control messages (model list, health,
    /// stats) hold free-form JSON and are JSON-only.
    const BINCODE: bool;

    /// The protocol version written in this message.
    fn version(&self) -> u32;
}

/// Implements [`Message`] for a struct with a `version: u32` field.
macro_rules! impl_message {
    ($ty:ty, $name:literal, bincode: $bincode:literal) => {
        impl $crate::message::Message for $ty {
            const NAME: &'static str = $name;
            const BINCODE: bool = $bincode;
            fn version(&self) -> u32 {
                self.version
            }
        }
    };
}
pub(crate) use impl_message;
