//! neurosym-core: everything NeuroSyM needs that is not a neural network.
//!
//! # Layout
//! - [`error`]: the crate's error type; every reader error names its file and line.
//! - [`track`]: points, stamped points and per-agent tracks.
//! - [`dataset`]: readers for the ETH/UCY text files and the JRDB `bytes-cafe` CSV, and the data root.
//! - [`window`]: Social-GAN scene windows (`obs_len + pred_len` frames, agents present throughout).
//! - [`cafe_windows`]: the JRDB café's Social-GAN windows, split in time (train / val / test).
//! - [`resample`]: timestamped histories at any rate → the model's fixed step, with the short-history policy.
//! - [`modes`]: per-person modes (K paths with confidences) clustered from M joint draws.
//! - [`mode_metrics`]: minADE_K, minFDE_K, miss rate and brier-minFDE_K of per-person modes.
//! - [`metrics`]: ADE/FDE, best-of-K under the `scene` and `agent` protocols, DE-STD and FDE-STD.
//! - [`cluster`]: DA-RNN clusters on JRDB (radius neighbours, static objects, padding, alpha) and windows.
//! - [`cv`]: the constant-velocity predictor (`cv`), deterministic and sampled.
//! - [`fans`]: the hand-made fans (`fan`, `speed-fan`): constant velocity with a fixed or fitted spread.
//! - [`rng`]: a small, seedable, checkpointable random number generator (same stream on every platform).
//! - [`qtc`]: the Qualitative Trajectory Calculus, its conceptual neighbourhood and the alpha weights.
//!
//! No candle, no tokio, no zenoh: `cargo test -p neurosym-core` builds in seconds.

pub mod cafe_windows;
pub mod cluster;
pub mod cv;
pub mod dataset;
pub mod error;
pub mod fans;
pub mod metrics;
pub mod mode_metrics;
pub mod modes;
pub mod qtc;
pub mod resample;
pub mod rng;
pub mod track;
pub mod window;

pub use error::{Error, Result};
