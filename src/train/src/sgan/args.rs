//! `neurosym-train train sgan`: the arguments of an SGAN-family run (SGAN-20VP-20's recipe by
//! default) and the architecture variants.

use clap::{Args, ValueEnum};
use neurosym_nets::model_file::AlphaMode;
use neurosym_nets::predictor::Architecture;
use neurosym_nets::sgan::config::Decoding;
use serde::Serialize;

use super::step::{GeneratorRecipe, Scores};
use crate::qtc_args::QtcArgs;
use crate::run_args::RunArgs;

/// The SGAN-family architectures (`--arch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SganArch {
    /// Social GAN (SGAN-20VP-20's generator), no QTC.
    Sgan,
    /// NeuroSyM-SGAN: the intended pooling of spec §5.2, neighbours weighted by QTC alpha.
    NeurosymSgan,
    /// The ablation: every neighbour weight at t ≥ 1 is one constant (--alpha-constant).
    NeurosymSganConst,
}

impl SganArch {
    /// The model file's architecture and how its pair weights are made.
    pub fn architecture(self) -> (Architecture, AlphaMode) {
        match self {
            SganArch::Sgan => (Architecture::Sgan, AlphaMode::None),
            SganArch::NeurosymSgan => (Architecture::NeurosymSgan, AlphaMode::Cnd),
            SganArch::NeurosymSganConst => (Architecture::NeurosymSganConst, AlphaMode::Constant),
        }
    }
}

/// How the generator's training step is computed (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// Hand-written forward and backward on the fast kernels (`neurosym_nets::fast`); no
    /// adversarial term.
    Fast,
    /// candle autograd, the reference.
    Candle,
}

/// What the decoder's output means (`--decoding`; `SganConfig::decoding`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DecodingArg {
    /// SGAN: each step's displacement.
    Absolute,
    /// A residual on constant velocity in the agent's heading frame; starts at CV.
    CvResidual,
}

impl From<DecodingArg> for Decoding {
    fn from(d: DecodingArg) -> Self {
        match d {
            DecodingArg::Absolute => Decoding::Absolute,
            DecodingArg::CvResidual => Decoding::CvResidual,
        }
    }
}

/// The discriminator (`--discriminator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiscriminatorArg {
    /// SGAN's, with the final ReLU of the original: a D step every iteration and the adversarial
    /// term in the G loss (candle backend only).
    Relu,
    /// SGAN's without the final ReLU on its score, so BCE reads a logit and D never goes inert:
    /// a D step every iteration and the adversarial term in the G loss (candle backend only).
    Linear,
    /// No discriminator: the generator learns from the variety loss alone (what the original's
    /// inert discriminator amounts to; docs/training.md).
    Off,
}

impl DiscriminatorArg {
    /// How the D step and the adversarial term read D's scores; `None` for no discriminator.
    pub fn scores(self) -> Option<Scores> {
        match self {
            Self::Relu => Some(Scores::Relu),
            Self::Linear => Some(Scores::Logits),
            Self::Off => None,
        }
    }
}

/// Which generator state the model file holds (`--keep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum KeepArg {
    /// The last (SGAN's `g_state`).
    Last,
    /// The one with the lowest validation ADE, best of `--eval-samples`, scene protocol,
    /// measured at every validation (early stopping on the val split).
    BestVal,
}

/// Arguments of `neurosym-train train sgan`.
///
/// Serialised (the fields not marked `skip` in [`RunArgs`]), they are the arguments a checkpoint
/// records and `--resume` compares.
#[derive(Debug, Clone, Args, Serialize)]
pub struct SganArgs {
    /// Architecture.
    #[arg(long, value_enum, default_value_t = SganArch::NeurosymSgan)]
    pub arch: SganArch,
    /// Held-out scene (train on the other four, leave-one-out), or `all` (train on the union of the
    /// five train splits, validate on the union of the val splits; no test split).
    #[arg(long)]
    pub dataset: String,
    /// Predicted steps (8 or 12).
    #[arg(long, default_value_t = 12)]
    pub pred_len: usize,
    /// Epochs, used when --iterations is absent: iterations = int(epochs × train scenes / batch).
    #[arg(long, default_value_t = 200.0)]
    pub epochs: f64,
    /// Scenes per batch.
    #[arg(long, default_value_t = 64)]
    pub batch_size: usize,
    /// Constant weight of neurosym-sgan-const (default: mean neighbour alpha over the training set).
    #[arg(long)]
    pub alpha_constant: Option<f32>,
    /// Generator learning rate.
    #[arg(long, default_value_t = 1e-4)]
    pub g_lr: f64,
    /// Cosine decay of the generator learning rate from --g-lr at the first iteration to this at
    /// the last (default: constant --g-lr, as SGAN).
    #[arg(long)]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g_lr_final: Option<f64>,
    /// Discriminator learning rate.
    #[arg(long, default_value_t = 1e-3)]
    pub d_lr: f64,
    /// Generator gradient-norm clip (0 = off).
    #[arg(long, default_value_t = 2.0)]
    pub clip_g: f64,
    /// Samples of the variety loss.
    #[arg(long, default_value_t = 20)]
    pub best_k: usize,
    /// Weight of the variety (L2) loss.
    #[arg(long, default_value_t = 1.0)]
    pub l2_weight: f64,
    /// Weight of the per-agent variety term (each agent's own best of the `--best-k` samples),
    /// relative to the scene variety loss; 0 = off, as SGAN (docs/training.md).
    #[arg(long, default_value_t = 0.0)]
    #[serde(skip_serializing_if = "is_zero")]
    pub agent_variety_weight: f64,
    /// Samples of the final evaluation (best of N, scene protocol).
    #[arg(long, default_value_t = 20)]
    pub eval_samples: usize,
    /// How the generator step is computed.
    #[arg(long, value_enum, default_value_t = Backend::Fast)]
    pub backend: Backend,
    /// What the decoder's output means.
    #[arg(long, value_enum, default_value_t = DecodingArg::Absolute)]
    pub decoding: DecodingArg,
    /// Speed-gated noise: scale each agent's z by min(1, |v| / this), v its last observed
    /// displacement in metres per step (0 = off, as SGAN); see docs/training.md.
    #[arg(long, default_value_t = 0.0)]
    pub noise_gate_speed: f32,
    /// Rotate every training scene by a random angle (full circle) and mirror it with
    /// probability 1/2.
    #[arg(long)]
    pub augment: bool,
    /// With `--augment`, also scale every training scene about the origin by a factor drawn
    /// log-uniformly in [1/this, this]: every speed and distance times the factor (1 = off;
    /// why: docs/training.md, "The CV-residual recipe").
    #[arg(long, default_value_t = 1.0, requires = "augment", value_parser = scale_at_least_one)]
    #[serde(skip_serializing_if = "is_one")]
    pub augment_speed: f64,
    /// With `--augment-speed`, leave the café's training windows at their own scale (only the
    /// ETH/UCY windows are scaled).
    #[arg(long, requires = "augment_speed")]
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub augment_speed_skip_cafe: bool,
    /// With `--augment-speed F`, scale up only: factors log-uniform in [1, F], so no training
    /// scene is slowed down (docs/training.md, "The CV-residual recipe").
    #[arg(long, requires = "augment_speed")]
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub augment_speed_up_only: bool,
    /// Add the JRDB café's train windows to training and its val windows to validation (the
    /// café split in time, `neurosym_core::cafe_windows`), repeated this many times in the
    /// training set (0 = ETH/UCY only, as before).
    #[arg(long, default_value_t = 0)]
    #[serde(skip_serializing_if = "is_zero_usize")]
    pub cafe_repeat: usize,
    /// The discriminator.
    #[arg(long, value_enum, default_value_t = DiscriminatorArg::Off)]
    pub discriminator: DiscriminatorArg,
    /// Which generator state the model file holds.
    #[arg(long, value_enum, default_value_t = KeepArg::Last)]
    pub keep: KeepArg,
    /// QTC settings of the alpha weights.
    #[command(flatten)]
    #[serde(flatten)]
    pub qtc: QtcArgs,
    /// Seed, budget, checkpoints, output.
    #[command(flatten)]
    #[serde(flatten)]
    pub run: RunArgs,
}

impl SganArgs {
    /// The generator step's constants (`--best-k`, `--l2-weight`, `--agent-variety-weight`,
    /// `--clip-g`).
    pub fn generator_recipe(&self) -> GeneratorRecipe {
        GeneratorRecipe {
            best_k: self.best_k,
            l2_weight: self.l2_weight,
            agent_weight: self.agent_variety_weight,
            clip_g: self.clip_g,
            adversarial: self.discriminator.scores(),
        }
    }
}

/// Whether an optional weight is off; such a weight is left out of the recorded arguments, so
/// checkpoints of runs from before it existed still resume.
fn is_zero(w: &f64) -> bool {
    *w == 0.0
}

/// Whether `--augment-speed` is off; left out of the recorded arguments like [`is_zero`].
fn is_one(f: &f64) -> bool {
    *f == 1.0
}

/// `--augment-speed`: a finite factor of at least 1.
fn scale_at_least_one(s: &str) -> std::result::Result<f64, String> {
    let f: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if f.is_finite() && f >= 1.0 {
        Ok(f)
    } else {
        Err(format!("{s} is not a finite factor ≥ 1"))
    }
}

/// serde's `skip_serializing_if` for counts that are off at 0 (checkpoints of runs without them
/// keep resuming).
fn is_zero_usize(n: &usize) -> bool {
    *n == 0
}
