//! SGAN's `Decoder` (without `pool_every_timestep`): an LSTM rolled out for `pred_len` steps, each step's
//! displacement fed back through `spatial_embedding`.

use candle_core::Tensor;
use candle_nn::{Linear, Module, VarBuilder};

use super::init::linear;
use super::lstm::Lstm;
use crate::{Error, Result};

/// Decoder; names `decoder.*` (LSTM), `spatial_embedding.*` and `hidden2pos.*` under its prefix.
#[derive(Debug, Clone)]
pub struct Decoder {
    decoder: Lstm,
    spatial_embedding: Linear,
    hidden2pos: Linear,
    pred_len: usize,
    h_dim: usize,
}

impl Decoder {
    /// Builds the decoder with embedding width `embedding_dim` and LSTM hidden size `h_dim`.
    pub fn new(
        pred_len: usize,
        embedding_dim: usize,
        h_dim: usize,
        vb: VarBuilder,
    ) -> Result<Self> {
        Ok(Self {
            decoder: Lstm::new(embedding_dim, h_dim, vb.pp("decoder"))?,
            spatial_embedding: linear(2, embedding_dim, vb.pp("spatial_embedding"))?,
            hidden2pos: linear(h_dim, 2, vb.pp("hidden2pos"))?,
            pred_len,
            h_dim,
        })
    }

    /// Rolls out from `h0` `(m, h)` (c0 = 0), first input the embedding of the last observed displacement
    /// `(m, 2)`: returns the predicted displacements `(pred_len, m, 2)`.
    pub fn forward(&self, h0: &Tensor, last_rel: &Tensor) -> Result<Tensor> {
        let m = h0.dim(0)?;
        if h0.dims() != [m, self.h_dim] || last_rel.dims() != [m, 2] {
            return Err(Error::Input(format!(
                "decoder expects h0 ({m}, {}) and last_rel ({m}, 2), got {:?} and {:?}",
                self.h_dim,
                h0.dims(),
                last_rel.dims()
            )));
        }
        let cell = self.decoder.cell()?;
        // feature-major state: (m, h) -> (h, m)
        let mut h = h0.t()?.contiguous()?;
        let mut c = h.zeros_like()?;
        // (m, 2) -> (m, emb) -> (4h, m)
        let mut input_gates = cell.input_gates(&self.spatial_embedding.forward(last_rel)?)?;
        let (w_pos, b_pos) = feature_major(&self.hidden2pos)?;
        let (w_emb, b_emb) = feature_major(&self.spatial_embedding)?;
        let mut rels = Vec::with_capacity(self.pred_len);
        for t in 0..self.pred_len {
            // (4h, m), (h, m), (h, m) -> (h, m), (h, m)
            (h, c) = cell.step(&input_gates, &h, &c)?;
            // (2, h) @ (h, m) + (2, 1) -> (2, m)
            let rel = w_pos.matmul(&h)?.broadcast_add(&b_pos)?;
            if t + 1 < self.pred_len {
                // (emb, 2) @ (2, m) + (emb, 1) -> (emb, m) -> (4h, m)
                let x = w_emb.matmul(&rel)?.broadcast_add(&b_emb)?;
                input_gates = cell.input_gates_fm(&x)?;
            }
            rels.push(rel);
        }
        // pred_len × (2, m) -> (pred_len, 2, m) -> (pred_len, m, 2)
        Ok(Tensor::stack(&rels, 0)?.transpose(1, 2)?.contiguous()?)
    }
}

/// A Linear's weight `(out, in)` and bias as a column `(out, 1)`, for feature-major inputs `(in, m)`.
fn feature_major(layer: &Linear) -> Result<(Tensor, Tensor)> {
    let bias = layer
        .bias()
        .ok_or_else(|| Error::Config("SGAN linear layers have a bias".into()))?
        .unsqueeze(1)?;
    Ok((layer.weight().clone(), bias))
}
