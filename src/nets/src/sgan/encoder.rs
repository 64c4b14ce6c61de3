//! SGAN's `Encoder`: `spatial_embedding` (Linear 2 → emb) then a one-layer LSTM from a zero state.

use candle_core::Tensor;
use candle_nn::{Linear, Module, VarBuilder};

use super::init::linear;
use super::lstm::Lstm;
use crate::{Error, Result};

/// Trajectory encoder; names `spatial_embedding.*` and `encoder.*` (the LSTM) under its prefix.
#[derive(Debug, Clone)]
pub struct Encoder {
    spatial_embedding: Linear,
    encoder: Lstm,
    h_dim: usize,
}

impl Encoder {
    /// Builds the encoder with embedding width `embedding_dim` and LSTM hidden size `h_dim`.
    pub fn new(embedding_dim: usize, h_dim: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            spatial_embedding: linear(2, embedding_dim, vb.pp("spatial_embedding"))?,
            encoder: Lstm::new(embedding_dim, h_dim, vb.pp("encoder"))?,
            h_dim,
        })
    }

    /// LSTM hidden size.
    pub fn h_dim(&self) -> usize {
        self.h_dim
    }

    /// Encodes displacements `(T, n, 2)` into the final hidden state `(n, h)`.
    pub fn forward(&self, traj_rel: &Tensor) -> Result<Tensor> {
        let (t_len, n, xy) = traj_rel.dims3()?;
        if xy != 2 || t_len == 0 {
            return Err(Error::Input(format!(
                "encoder input must be (T > 0, n, 2), got {:?}",
                traj_rel.dims()
            )));
        }
        let cell = self.encoder.cell()?;
        let mut h = cell.zero_state(n)?;
        let mut c = h.clone();
        for t in 0..t_len {
            // Step by step, not one (T, 4h, n) projection sliced per step: the backward of each slice
            // of a tensor in the graph is a zero-padded full-size (T, 4h, n) tensor, which made
            // training memory-bound. Slicing the input `(T, n, 2)` costs nothing.
            // (n, 2) -> (n, emb) -> (4h, n)
            let x = self.spatial_embedding.forward(&traj_rel.get(t)?)?;
            let input_gates = cell.input_gates(&x)?;
            // (4h, n), (h, n), (h, n) -> (h, n), (h, n)
            (h, c) = cell.step(&input_gates, &h, &c)?;
        }
        // (h, n) -> (n, h)
        Ok(h.t()?.contiguous()?)
    }
}
