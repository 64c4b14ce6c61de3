//! Errors of the QTC module: state parsing, track and scene shapes, configuration values.
//!
//! All variants are cheap to build (no allocation except the parsed input), so they can be
//! returned from the labelling hot path. This file imports nothing from the other QTC modules
//! (they all return these errors), so the module graph has no cycle.

/// Result type of the QTC module.
pub type Result<T> = std::result::Result<T, QtcError>;

/// Everything that can go wrong in the QTC module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QtcError {
    /// A state string has a character other than `-`, `0`, `+`.
    #[error(
        "invalid QTC state {input:?}: character {found:?} at position {position} is not one of '-', '0', '+'"
    )]
    InvalidSymbol {
        /// The string that failed to parse.
        input: String,
        /// Zero-based character position of the bad character.
        position: usize,
        /// The bad character.
        found: char,
    },
    /// A state has a number of symbols other than 2, 4 or 6.
    #[error(
        "invalid QTC state {input:?}: {len} symbols, expected 2 (QTC_B), 4 (QTC_C) or 6 (QTC_C2)"
    )]
    InvalidLength {
        /// The string (or symbols) that failed to parse.
        input: String,
        /// Its number of symbols.
        len: usize,
    },
    /// A state exists but is not a state of the given calculus (e.g. 6 symbols for QTC_C).
    #[error("state {state} is not a {calculus} state")]
    StateNotInCalculus {
        /// The state, printed.
        state: String,
        /// The calculus's name (`qtc_c`, …).
        calculus: &'static str,
    },
    /// The two tracks of a pair have different lengths.
    #[error("tracks have different lengths: k has {k} samples, l has {l}")]
    LengthMismatch {
        /// Samples of k.
        k: usize,
        /// Samples of l.
        l: usize,
    },
    /// A pair needs at least two samples for one state.
    #[error("tracks need at least 2 samples for a QTC state, got {len}")]
    TooFewSamples {
        /// Samples given.
        len: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("non-finite coordinate in {track} at sample {index}")]
    NonFinite {
        /// Which input (`"k"`, `"l"` or `"agent <n>"`).
        track: String,
        /// Sample (or frame) index.
        index: usize,
    },
    /// A scene buffer does not have the size its shape requires.
    #[error("scene {what} has {found} entries, expected {expected}")]
    SceneShape {
        /// Which buffer (`"positions"`, `"present"`, `"weights"`).
        what: &'static str,
        /// Entries required by (p, t).
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// P·P·T does not fit in memory sizes.
    #[error("scene of {p} agents and {t} frames is too large to label")]
    SceneTooLarge {
        /// Agents.
        p: usize,
        /// Frames.
        t: usize,
    },
    /// A configuration value is out of its domain (negative or non-finite threshold, …).
    #[error("invalid QTC configuration: {field} = {value} (must be finite and >= 0)")]
    InvalidConfig {
        /// The field name as in the serde form.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}
