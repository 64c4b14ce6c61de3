//! Social GAN and NeuroSyM-SGAN (spec §5, §6).
//!
//! - [`config`]: [`SganConfig`] (SGAN-20VP-20 by default) and the pooling / noise / discriminator choices.
//! - [`scene`]: [`SceneIndex`], the scenes of a batch and the pair index tensors for batched pooling.
//! - [`mlp`], [`init`]: `make_mlp` and the layer builders with SGAN's training init.
//! - [`lstm`]: a one-layer LSTM with PyTorch's parameters and a CPU-friendly cell.
//! - [`encoder`], [`pool`], [`neurosym_pool`], [`decoder`]: the blocks ([`neurosym_pool`] also
//!   holds [`PairWeighting`], the QTC pair weights that NeuroSyM pooling reads).
//! - [`packing`]: the batch layout the SGAN-family predictors share (observations, noise draw,
//!   displacement accumulation).
//! - [`generator`]: [`Generator`] (`encode` → `context` → `decode`, K samples in the batch dimension).
//! - [`discriminator`]: the [`Discriminator`].
//! - [`losses`]: BCE, adversarial, L2 and variety losses.
//!
//! Tensor names equal the PyTorch field paths, so the released SGAN safetensors load with
//! `VarBuilder::from_mmaped_safetensors` / `from_buffered_safetensors` directly.

pub mod config;
pub mod decoder;
pub mod discriminator;
pub mod encoder;
pub mod generator;
pub mod init;
pub mod losses;
pub mod lstm;
pub mod mlp;
pub mod neurosym_pool;
pub mod packing;
pub mod pool;
pub mod scene;
pub mod sobol;

pub use config::{DiscriminatorType, NoiseMixType, NoiseType, Pooling, SganConfig};
pub use discriminator::Discriminator;
pub use generator::{Generator, relative_to_abs};
pub use losses::{
    agent_variety_loss, bce_loss, discriminator_loss, generator_adversarial_loss, l2_loss_raw,
    l2_loss_samples, variety_loss,
};
pub use neurosym_pool::PairWeighting;
pub use scene::SceneIndex;
