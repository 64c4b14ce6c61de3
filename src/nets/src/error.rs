//! The crate's error type.
//!
//! Tensor errors from candle pass through unchanged ([`Error::Candle`]); the other variants say which
//! caller-side contract was broken (a bad configuration, or input tensors whose shapes do not fit the
//! model or the scene index).

/// Errors of the neural models.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A candle tensor operation failed (shape mismatch inside an op, missing tensor in a checkpoint, …).
    #[error(transparent)]
    Candle(#[from] candle_core::Error),

    /// A model configuration that the implementation does not support or that is inconsistent.
    #[error("invalid model configuration: {0}")]
    Config(String),

    /// An input tensor or scene description that does not fit the model (wrong shape, bad scene ranges).
    #[error("invalid input: {0}")]
    Input(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
