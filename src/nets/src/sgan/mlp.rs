//! SGAN's `make_mlp`: Linear → ReLU after every Linear, **including the last**.
//!
//! Batch norm is off and dropout is 0 in every run, so neither is implemented. The PyTorch `Sequential`
//! holds `[Linear, ReLU, Linear, ReLU, …]`, so the Linears are named `.0`, `.2`, `.4`, ….
//! Because of the final ReLU, every output is ≥ 0 (the pooling's max relies on it).

use candle_core::Tensor;
use candle_nn::{Linear, Module, VarBuilder};

use super::init::linear;
use crate::{Error, Result};

/// A `make_mlp(dims)` stack: `dims.len() - 1` Linears, each followed by a ReLU.
#[derive(Debug, Clone)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Builds the stack for `dims = [in, hidden…, out]`; layer `l` is named `{2·l}` under `vb`.
    pub fn new(dims: &[usize], vb: VarBuilder) -> Result<Self> {
        if dims.len() < 2 {
            return Err(Error::Config(format!(
                "an MLP needs at least 2 dims, got {dims:?}"
            )));
        }
        let layers = dims
            .windows(2)
            .enumerate()
            .map(|(l, w)| linear(w[0], w[1], vb.pp(2 * l)))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { layers })
    }

    /// The Linears, in order.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }
}

impl Module for Mlp {
    fn forward(&self, xs: &Tensor) -> candle_core::Result<Tensor> {
        let mut x = xs.clone();
        for layer in &self.layers {
            // (…, d_l) -> (…, d_{l+1}), then ReLU
            x = layer.forward(&x)?.relu()?;
        }
        Ok(x)
    }
}
