//! neurosym-train: the trainer and evaluator behind the `neurosym-train` binary.
//!
//! # Layout
//! - [`annotate`]: `neurosym-train annotate`, a model's `purpose` in its manifest.
//! - [`train_command`]: `neurosym-train train sgan|darnn`, one subcommand per model family;
//!   [`legacy_args`] reads the old `train --arch …` spelling.
//! - [`learner`]: the one training loop (run files, resume, validation, checkpoints, progress,
//!   `--stop-after`, the final model file), generic over a [`learner::Trainable`].
//! - [`sgan`]: the SGAN family as a trainable: arguments, models, the D and G steps, validation.
//! - [`darnn`]: DA-RNN / NeuroSyM DA-RNN on the JRDB café scene: data, metrics, the trainable,
//!   evaluation.
//! - [`run_args`], [`qtc_args`]: the flags both families share.
//! - `checkpoint`, `run_files`, `progress`: the loop's plumbing (checkpoint files, the run
//!   directory and its log, the progress bar and wall clock).
//! - [`batch`]: training samples (windows + NeuroSyM weights), collation, the shuffling loader.
//! - [`eval`]: `neurosym-train eval` (arguments, report as a table or JSON).
//! - [`evaluate`]: best-of-K evaluation of any predictor on scene windows; [`mode_scoring`] scores
//!   the per-person modes of its draws.
//! - [`plot`]: `neurosym-train plot`, a PNG of test windows with K samples per model; one panel
//!   of it is [`plot_panel`].
//! - [`curves`]: `neurosym-train curves`, validation ADE/FDE against iterations from model files'
//!   manifests ([`val_history`]).
//! - [`plot_text`]: the font the plots ship and their titles.
//! - [`qtc_stats`]: `neurosym-train qtc-stats`, the QTC state distribution per threshold on ETH/UCY.

pub mod annotate;
pub mod augment;
pub mod batch;
mod checkpoint;
pub mod curves;
pub mod darnn;
pub mod eval;
pub mod evaluate;
pub mod held_out;
pub mod learner;
pub mod legacy_args;
pub mod mode_scoring;
pub mod plot;
pub mod plot_panel;
pub mod plot_ros2;
pub mod plot_text;
mod progress;
pub mod qtc_args;
pub mod qtc_stats;
pub mod report_format;
pub mod run_args;
mod run_files;
pub mod sgan;
pub mod train_command;
pub mod tune_cv;
pub mod tune_noise;
pub mod val_history;
