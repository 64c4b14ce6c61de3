//! Layer builders with SGAN's training initialisation.
//!
//! The init hints only matter when the `VarBuilder` is backed by a `VarMap` (training from scratch);
//! when loading a checkpoint the stored values are used and the hints are ignored.
//!
//! - `nn.Linear` weights: Kaiming normal, fan_in, gain √2 (std = √(2 / fan_in)), as SGAN's `init_weights`;
//!   biases: U(±1/√fan_in), PyTorch's default. (This is what `candle_nn::linear` does; it is restated here
//!   so the choice is visible and stays pinned.)
//! - `nn.LSTM` parameters (both weights and both biases): U(±1/√h), PyTorch's default; see
//!   [`super::lstm::Lstm`]. (candle's `LSTMConfig::default()` would give Kaiming-uniform weights and zero
//!   biases instead.)

use candle_nn::{Init, Linear, VarBuilder};

use crate::Result;

/// A `Linear(in_dim → out_dim)` named `weight` (out, in) and `bias` (out) under `vb`.
pub fn linear(in_dim: usize, out_dim: usize, vb: VarBuilder) -> Result<Linear> {
    let weight = vb.get_with_hints(
        (out_dim, in_dim),
        "weight",
        candle_nn::init::DEFAULT_KAIMING_NORMAL,
    )?;
    let bound = 1.0 / (in_dim as f64).sqrt();
    let bias = vb.get_with_hints(
        out_dim,
        "bias",
        Init::Uniform {
            lo: -bound,
            up: bound,
        },
    )?;
    Ok(Linear::new(weight, Some(bias)))
}

/// The start of a [`super::config::Decoding::CvResidual`] model: `decoder.hidden2pos` set to zero,
/// so that the untrained generator predicts exactly constant velocity. Does nothing for the
/// other decodings.
pub fn zero_residual_head(vars: &candle_nn::VarMap, cfg: &super::SganConfig) -> Result<()> {
    if cfg.decoding != super::config::Decoding::CvResidual {
        return Ok(());
    }
    let data = vars
        .data()
        .lock()
        .map_err(|_| crate::Error::Config("varmap lock poisoned".into()))?;
    for name in ["decoder.hidden2pos.weight", "decoder.hidden2pos.bias"] {
        let var = data
            .get(name)
            .ok_or_else(|| crate::Error::Config(format!("no variable {name}")))?;
        var.set(&var.as_tensor().zeros_like()?)?;
    }
    Ok(())
}
