//! Limits applied while decoding, before any large allocation.
//!
//! These guard memory only. Semantic limits (agents per scene, history points, samples,
//! horizon) and checks such as "every number is finite" belong to the server.

/// Default for [`DecodeLimits::max_payload_bytes`]: 1 MiB.
///
/// A busy scene (50 agents × 20 history points) is about 25 KiB in bincode and 100 KiB in JSON.
pub const DEFAULT_MAX_PAYLOAD_BYTES: usize = 1 << 20;

/// Cap on what one bincode decode may claim, in bytes of decoded data: 16 MiB.
///
/// bincode 2 counts every string, primitive and length prefix it reads against this cap and
/// fails with "limit exceeded" *before* allocating a string whose length prefix would pass
/// it. A realistic payload claims about 1–1.5× its size, so payloads up to several MiB are
/// unaffected. (Sequences are not pre-claimed; serde caps their preallocation at 1 MiB and
/// each element must then really be present in the payload.)
pub const BINCODE_CLAIM_LIMIT: usize = 16 << 20;

/// Limits for [`Codec::decode`](crate::Codec::decode).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Largest accepted payload, in bytes; checked before decoding starts. Larger payloads
    /// fail with [`DecodeError::TooLarge`](crate::DecodeError::TooLarge).
    pub max_payload_bytes: usize,
}

impl DecodeLimits {
    /// Limits with the given payload cap.
    pub const fn new(max_payload_bytes: usize) -> Self {
        Self { max_payload_bytes }
    }
}

impl Default for DecodeLimits {
    fn default() -> Self {
        Self::new(DEFAULT_MAX_PAYLOAD_BYTES)
    }
}
