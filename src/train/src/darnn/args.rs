//! `neurosym-train train darnn`: the arguments of a DA-RNN run on the JRDB café scene (spec §8.5's
//! recipe by default) and the architecture variants.

use clap::{Args, ValueEnum};
use neurosym_nets::predictor::Architecture;
use serde::Serialize;

use crate::qtc_args::QtcArgs;
use crate::run_args::RunArgs;

/// The DA-RNN architectures (`--arch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DarnnArch {
    /// DA-RNN (dual-stage attention), no QTC.
    Darnn,
    /// NeuroSyM DA-RNN: the input series scaled by QTC alpha.
    NeurosymDarnn,
}

impl DarnnArch {
    /// The model file's architecture.
    pub fn architecture(self) -> Architecture {
        match self {
            DarnnArch::Darnn => Architecture::Darnn,
            DarnnArch::NeurosymDarnn => Architecture::NeurosymDarnn,
        }
    }
}

/// Arguments of `neurosym-train train darnn` (docs/darnn.md).
#[derive(Debug, Clone, Args, Serialize)]
pub struct DarnnArgs {
    /// Architecture.
    #[arg(long, value_enum, default_value_t = DarnnArch::NeurosymDarnn)]
    pub arch: DarnnArch,
    /// The scene (only `jrdb-cafe`).
    #[arg(long, default_value = super::JRDB_CAFE)]
    pub dataset: String,
    /// Predicted steps H.
    #[arg(long, default_value_t = 12)]
    pub pred_len: usize,
    /// Windows per batch.
    #[arg(long, default_value_t = 5)]
    pub batch_size: usize,
    /// Epochs, used when --iterations is absent (iterations = epochs × ⌊train / batch⌋).
    #[arg(long, default_value_t = 80.0)]
    pub epochs: f64,
    /// Initial learning rate of both Adams.
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// Staircase learning-rate decay factor.
    #[arg(long, default_value_t = 0.99)]
    pub lr_decay: f64,
    /// Batches between learning-rate decays.
    #[arg(long, default_value_t = 1000)]
    pub decay_every: u64,
    /// Global-norm gradient clip per group (encoder, decoder); 0 = off.
    #[arg(long, default_value_t = 5.0)]
    pub clip: f64,
    /// Encoder and decoder hidden size (m = p).
    #[arg(long, default_value_t = 256)]
    pub hidden: usize,
    /// The ablation without input attention (the encoder reads the raw series).
    #[arg(long)]
    pub no_input_attention: bool,
    /// Cluster radius, metres.
    #[arg(long, default_value_t = 3.7)]
    pub radius: f64,
    /// Members per cluster n*.
    #[arg(long, default_value_t = 27)]
    pub n_star: usize,
    /// Observed frames T.
    #[arg(long, default_value_t = 5)]
    pub obs_len: usize,
    /// QTC settings of the alpha weights.
    #[command(flatten)]
    #[serde(flatten)]
    pub qtc: QtcArgs,
    /// Seed, budget, checkpoints, output.
    #[command(flatten)]
    #[serde(flatten)]
    pub run: RunArgs,
}
