//! The SGAN family (SGAN, NeuroSyM-SGAN, the constant-alpha ablation; spec §6.6–6.7) behind
//! `neurosym-train train sgan`.
//!
//! - [`args`]: the subcommand's arguments and the architecture variants.
//! - [`models`]: G and D, their variables and optimisers, SGAN's init.
//! - [`step`]: the D step and the swappable G step ([`GeneratorStep`]; candle autograd is the
//!   reference); `fast_step`: the same step on the fast path (`--backend fast`).
//! - `best`: the best validated generator (`--keep best-val`).
//! - `schedule`: the generator's learning-rate schedule (`--g-lr-final`).
//! - `data`: windows and weighted samples of a run.
//! - [`validation`]: the one-sample validation and its record.
//! - [`trainer`]: [`SganTrainer`], the family as a [`crate::learner::Trainable`].
//!
//! Everything random (init, batches, noise, labels) comes from the run's RNG, so a run is
//! reproducible and resumes bit for bit (single-threaded CPU).

pub mod args;
mod best;
pub(crate) mod data;
mod fast_step;
pub mod models;
mod schedule;
pub mod step;
pub mod trainer;
pub mod validation;

pub use args::{SganArch, SganArgs};
pub use fast_step::FastStep;
pub use models::Models;
pub use step::{CandleGeneratorStep, GeneratorLosses, GeneratorRecipe, GeneratorStep};
pub use trainer::{SganTrainer, StepLosses};
