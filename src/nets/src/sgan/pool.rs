//! SGAN's `PoolHiddenNet`, batched over all scenes of a batch.
//!
//! For every ordered pair (i, j) of a scene (j including i): `z_ij = [phi(p_j − p_i) ; H_j]`,
//! `m_ij = MLP(z_ij)` (`[emb + h → 512 → bottleneck]`, ReLU after both), `P_i = max_j m_ij`.
//! The generator uses the last observed positions, the discriminator the first positions of the sequence.
//!
//! **Factorised first layer.** `phi` is linear (`phi(d) = A d + a`), so the first Linear of the MLP,
//! `W1 [phi(p_j − p_i) ; H_j] + b1 = W1_e A (p_j − p_i) + W1_e a + W1_h H_j + b1`, splits into per-agent
//! terms: `u_j − v_i + c` with `v = p (W1_e A)^T`, `u = v + H W1_h^T`, `c = W1_e a + b1`. This is the
//! same function (and the same gradients) as the concatenation, at O(n·hidden) multiply-adds for the
//! first layer instead of O(Σ P² · (emb + h) · hidden); only the second layer remains per pair. The
//! golden-vector tests check it against the original to 1e-5.

use candle_core::Tensor;
use candle_nn::{Linear, Module, VarBuilder};

use super::init::linear;
use super::mlp::Mlp;
use super::scene::SceneIndex;
use crate::{Error, Result};

/// The layers of a pooling under `vb`: phi `Linear(2 → embedding_dim)` (`spatial_embedding`) and
/// the MLP `[input_dim → mlp_dim → bottleneck_dim]` (`mlp_pre_pool`).
pub(super) fn pre_pool_layers(
    embedding_dim: usize,
    input_dim: usize,
    mlp_dim: usize,
    bottleneck_dim: usize,
    vb: &VarBuilder,
) -> Result<(Linear, Mlp)> {
    Ok((
        linear(2, embedding_dim, vb.pp("spatial_embedding"))?,
        Mlp::new(&[input_dim, mlp_dim, bottleneck_dim], vb.pp("mlp_pre_pool"))?,
    ))
}

/// `PoolHiddenNet`; names `spatial_embedding.*` and `mlp_pre_pool.{0,2}.*` under its prefix.
#[derive(Debug, Clone)]
pub struct PoolHiddenNet {
    spatial_embedding: Linear,
    mlp_pre_pool: Mlp,
    h_dim: usize,
}

impl PoolHiddenNet {
    /// Builds the pooling for hidden states of size `h_dim`: MLP `[embedding_dim + h_dim → mlp_dim →
    /// bottleneck_dim]`.
    pub fn new(
        embedding_dim: usize,
        h_dim: usize,
        mlp_dim: usize,
        bottleneck_dim: usize,
        vb: VarBuilder,
    ) -> Result<Self> {
        let (spatial_embedding, mlp_pre_pool) = pre_pool_layers(
            embedding_dim,
            embedding_dim + h_dim,
            mlp_dim,
            bottleneck_dim,
            &vb,
        )?;
        Ok(Self {
            spatial_embedding,
            mlp_pre_pool,
            h_dim,
        })
    }

    fn spatial_bias(&self) -> Result<Tensor> {
        match self.spatial_embedding.bias() {
            Some(b) => Ok(b.clone()),
            None => Ok(Tensor::zeros(
                self.spatial_embedding.weight().dim(0)?,
                self.spatial_embedding.weight().dtype(),
                self.spatial_embedding.weight().device(),
            )?),
        }
    }

    /// Pools hidden states `(n, h)` with positions `(n, 2)` over each scene: `-> (n, bottleneck)`.
    pub fn forward(&self, h: &Tensor, pos: &Tensor, scenes: &SceneIndex) -> Result<Tensor> {
        let n = scenes.num_agents();
        if h.dims() != [n, self.h_dim] || pos.dims() != [n, 2] {
            return Err(Error::Input(format!(
                "pool_net expects h ({n}, {}) and positions ({n}, 2), got {:?} and {:?}",
                self.h_dim,
                h.dims(),
                pos.dims()
            )));
        }
        // First layer factorised (exact algebra, see the module doc): W1 [phi(p_j − p_i) ; H_j] + b1
        // = u_j − v_i + c with per-agent u = p M^T + H W1_h^T, v = p M^T, M = W1_e A, c = W1_e a + b1.
        let first = &self.mlp_pre_pool.layers()[0];
        let emb = self.spatial_embedding.weight().dim(0)?;
        let w1 = first.weight();
        // (hidden, emb + h) -> (hidden, emb), (hidden, h)
        let w1_e = w1.narrow(1, 0, emb)?;
        let w1_h = w1.narrow(1, emb, self.h_dim)?;
        // (hidden, emb) x (emb, 2) -> (hidden, 2)
        let m = w1_e.matmul(self.spatial_embedding.weight())?;
        // (hidden, emb) x (emb, 1) -> (hidden,)
        let mut c = w1_e
            .matmul(&self.spatial_bias()?.unsqueeze(1)?)?
            .squeeze(1)?;
        if let Some(b1) = first.bias() {
            c = (c + b1)?;
        }
        // (n, 2) x (2, hidden) -> (n, hidden)
        let v = pos.matmul(&m.t()?)?;
        // (n, h) x (h, hidden) + (n, hidden) -> (n, hidden)
        let u = (h.matmul(&w1_h.t()?)? + &v)?;
        // (R, hidden): u_j − v_i + c
        let pre = (u.index_select(scenes.pair_neighbour(), 0)?
            - v.index_select(scenes.pair_ego(), 0)?)?
        .broadcast_add(&c)?;
        // (R, hidden) -> (R, bottleneck), ReLU after both layers
        let mut x = pre.relu()?;
        for layer in &self.mlp_pre_pool.layers()[1..] {
            x = layer.forward(&x)?.relu()?;
        }
        let m = x;
        // (R, bottleneck) -> (n, bottleneck)
        scenes.max_over_neighbours(&m)
    }
}
