//! neurosym-train: the trainer and evaluator behind the `neurosym-train` binary.
//!
//! # Layout
//! - [`darnn`]: DA-RNN / NeuroSyM DA-RNN on the JRDB café scene: data, metrics, training, evaluation.
//! - [`eval`]: `neurosym-train eval` (arguments, report as a table or JSON).
//! - [`evaluate`]: best-of-K evaluation of any predictor on scene windows.
//! - [`batch`]: training samples (windows + NeuroSyM weights), collation, the shuffling loader.
//! - `checkpoint`: the run plumbing both trainers share (run directory and log, checkpoint files,
//!   resume checks, progress bar, `--stop-after`).
//! - [`plot`]: `neurosym-train plot`, a PNG of test windows with K samples per model.
//! - [`qtc_stats`]: `neurosym-train qtc-stats`, the QTC state distribution per threshold on ETH/UCY.
//! - [`trainer`]: `neurosym-train train`, the SGAN-family training loop with checkpoints and resume.

pub mod batch;
mod checkpoint;
pub mod darnn;
pub mod eval;
pub mod evaluate;
pub mod plot;
pub mod qtc_stats;
pub mod trainer;
