//! Qualitative Trajectory Calculus (spec §2), its conceptual neighbourhood (§3) and the alpha
//! weights NeuroSyM consumes (§3.6, §5.1).
//!
//! # Layout
//! - [`symbol`], [`state`]: `-`/`0`/`+` symbols and states printed as `-0+0` (parse back with
//!   `FromStr`), with base-3 codes.
//! - [`calculus`]: QTC_B, QTC_C, QTC_BC, QTC_C2 and their dense state indices.
//! - [`config`]: [`QtcConfig`] (serde, `Default`) and the documented defaults.
//! - [`step`]: the closed-form double cross of one step (projection or distance rule for q1 q2,
//!   strict comparisons against the threshold q, the degenerate case).
//! - [`pipeline`]: raw per-step states of a pair, `collapse`, `validate`.
//! - [`cnd`]: the CND generated from the rules R1 continuity (+ R2 dominance).
//! - [`alpha`]: [`AlphaTable`], 1/N(s) per state index.
//! - [`scene`]: dense labelling of all ordered pairs of a scene window ([`SceneLabeller`]).
//!
//! # Example
//! ```
//! use neurosym_core::qtc::{QtcConfig, qtc_sequence};
//! // Head-on: k walks +x, l walks −x towards it.
//! let k = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
//! let l = [[5.0, 0.0], [4.0, 0.0], [3.0, 0.0]];
//! let seq = qtc_sequence(&k, &l, &QtcConfig::default())?;
//! let text: Vec<String> = seq.states.iter().map(|s| s.to_string()).collect();
//! assert_eq!(text, ["--00", "--00"]);
//! # Ok::<(), neurosym_core::qtc::QtcError>(())
//! ```

pub mod alpha;
pub mod calculus;
pub mod cnd;
pub mod config;
pub mod error;
pub mod pipeline;
pub mod scene;
pub mod state;
pub mod step;
pub mod symbol;

#[cfg(test)]
mod encounter_tests;

pub use alpha::AlphaTable;
pub use calculus::{BC_B_OFFSET, Calculus, UnknownCalculus};
pub use cnd::{Cnd, are_neighbours};
pub use config::{
    CndRule, DEFAULT_ANGLE_THRESHOLD, DEFAULT_BC_DISTANCE, DEFAULT_THRESHOLD, Q12Rule, QtcConfig,
};
pub use error::{QtcError, Result};
pub use pipeline::{QtcSequence, collapse, intermediate, qtc_sequence, raw_states, validate};
pub use scene::{NO_STATE, SceneLabeller, SceneLabels, StepFlag, label_scene};
pub use state::{MAX_SYMBOLS, QtcState};
pub use step::{Point, Quantiser, StepState, step_state};
pub use symbol::Symbol;
