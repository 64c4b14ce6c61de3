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

/// What the network regresses (`--targets`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DarnnTargets {
    /// Displacements from the centre's last observed position, normalised with train-split
    /// scales, added to the `--prior` (docs/darnn.md §7).
    Displacement,
    /// Absolute robot-frame positions, raw metres (the paper's, spec §8.6).
    Absolute,
}

/// The prior a displacement model's output is added to (`--prior`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DarnnPrior {
    /// Constant velocity.
    Cv,
    /// No motion.
    Zero,
}

/// The training loss (`--loss`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DarnnLoss {
    /// Mean squared error over (B, H, 2) (the spec's).
    Mse,
    /// Mean Euclidean distance over (B, H) (ADE), √(dx² + dy² + 1e-6) so the gradient stays finite.
    Ade,
}

/// The validation metric early stopping minimises (`--select-on`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelectOn {
    /// Val RMSE.
    Rmse,
    /// Val ADE.
    Ade,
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
    /// What the network regresses (default: the spec's absolute positions, so every default is
    /// the spec's recipe; the recipe of docs/darnn.md §7 is `--targets displacement`).
    #[arg(long, value_enum, default_value_t = DarnnTargets::Absolute)]
    pub targets: DarnnTargets,
    /// The prior of `--targets displacement`.
    #[arg(long, value_enum, default_value_t = DarnnPrior::Cv)]
    pub prior: DarnnPrior,
    /// The training loss.
    #[arg(long, value_enum, default_value_t = DarnnLoss::Mse)]
    pub loss: DarnnLoss,
    /// Early stopping: end the run after this many validations without a lower `--select-on`
    /// metric, and write the weights of the best validation; 0 = off (the file holds the last state).
    #[arg(long, default_value_t = 0)]
    pub patience: u64,
    /// The val metric of early stopping.
    #[arg(long, value_enum, default_value_t = SelectOn::Rmse)]
    pub select_on: SelectOn,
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
