//! NeuroSyM pooling (spec §5.2), batched over all scenes of a batch, and [`PairWeighting`], which
//! makes the pair weights W it reads from observed positions (the predictors and the trainer use
//! the same one).
//!
//! For every ordered pair (i, j) of a scene (j including i), pair row r (see [`SceneIndex`]):
//!
//! ```text
//! e_ij(t) = W[r, t] · phi(X[t, j] − X[t, i])        t = 0 .. obs_len−1, phi = Linear(2 → emb), bias included
//! z_ij    = [e_ij(0) ; … ; e_ij(obs_len−1) ; H_j]    obs_len·emb + h  (8·16 + 32 = 160)
//! m_ij    = MLP(z_ij)                                 [160 → 512 → bottleneck], ReLU after both
//! P_i     = max_j m_ij
//! ```
//!
//! The self pair has zero displacement, so its embedding is phi's bias (times W = 1); neighbours at t = 0
//! have W = 0 and contribute zeros. The weights W `(Σ P², obs_len)` come from the QTC/CND alphas computed
//! by the caller (row order of the pair index); the "constant alpha" ablation is the same network fed a
//! constant W (e.g. all ones), so the model needs nothing extra for it.
//!
//! **Factorised first layer.** phi is linear (`phi(d) = A d + a`), so with `W1 = [W1_e,0 … W1_e,T−1 | W1_h]`
//! the first Linear is `Σ_t W[r,t]·(M_t d_ij(t) + c_t) + W1_h H_j + b1` with `M_t = W1_e,t A` (hidden × 2)
//! and `c_t = W1_e,t a`: one `(Σ P², 3T) × (3T, hidden)` product on `[W⊙d ; W]` plus the per-agent
//! `H W1_h^T` gathered per neighbour, instead of `(Σ P², T·emb + h) × (…, hidden)` — 24 instead of 160
//! multiply-adds per hidden unit and pair. Same function and gradients as the concatenation (tested).

use candle_core::Tensor;
use candle_nn::{Linear, Module, VarBuilder};
use neurosym_core::qtc::{QtcConfig, SceneLabeller};
use neurosym_core::track::Point;

use super::mlp::Mlp;
use super::pool::pre_pool_layers;
use super::scene::SceneIndex;
use crate::model_file::{AlphaMode, QtcSettings};
use crate::{Error, Result};

/// Turns observed positions into the `(P·P, obs_len)` pair weights of NeuroSyM pooling (spec §5.1).
#[derive(Debug, Clone)]
pub struct PairWeighting {
    config: QtcConfig,
    labeller: SceneLabeller,
    mode: AlphaMode,
    constant: f32,
}

impl PairWeighting {
    /// Weighting for the given settings; [`AlphaMode::Constant`] needs `alpha_constant`.
    pub fn new(settings: &QtcSettings) -> Result<Self> {
        let labeller =
            SceneLabeller::new(&settings.config).map_err(|e| Error::Config(e.to_string()))?;
        let constant = match settings.alpha_mode {
            AlphaMode::Cnd => 0.0,
            AlphaMode::None => 1.0,
            AlphaMode::Constant => settings
                .alpha_constant
                .filter(|c| c.is_finite() && *c >= 0.0)
                .ok_or_else(|| {
                    Error::Config("alpha_mode constant needs a finite alpha_constant >= 0".into())
                })?,
        };
        Ok(Self {
            config: settings.config,
            labeller,
            mode: settings.alpha_mode,
            constant,
        })
    }

    /// The QTC configuration behind the weights.
    pub fn qtc(&self) -> &QtcConfig {
        &self.config
    }

    /// How weights are made from the states.
    pub fn mode(&self) -> AlphaMode {
        self.mode
    }

    /// Appends the weights of one scene (`positions` time-major, `obs_len * p` points) to `out`:
    /// row `i·P + j`, column t. `cnd`: alpha of the QTC state of step t−1 → t (0 at t = 0, 1 for
    /// self); `constant` / `none`: self 1, others 0 at t = 0 and the constant (1 for `none`) after.
    pub fn append(
        &self,
        positions: &[Point],
        p: usize,
        obs_len: usize,
        out: &mut Vec<f32>,
    ) -> Result<()> {
        let start = out.len();
        out.resize(start + p * p * obs_len, 0.0);
        let w = &mut out[start..];
        match self.mode {
            AlphaMode::Cnd => self
                .labeller
                .weights_into(positions, None, p, obs_len, w)
                .map_err(|e| Error::Input(e.to_string()))?,
            AlphaMode::Constant | AlphaMode::None => {
                for i in 0..p {
                    for j in 0..p {
                        let row = &mut w[(i * p + j) * obs_len..(i * p + j + 1) * obs_len];
                        if i == j {
                            row.fill(1.0);
                        } else {
                            row.fill(self.constant);
                            row[0] = 0.0;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// NeuroSyM pooling; names `spatial_embedding.*` and `mlp_pre_pool.{0,2}.*` under its prefix
/// (`pool_net_g` in the generator).
#[derive(Debug, Clone)]
pub struct NeuroSymPool {
    spatial_embedding: Linear,
    mlp_pre_pool: Mlp,
    obs_len: usize,
    embedding_dim: usize,
    h_dim: usize,
}

impl NeuroSymPool {
    /// Builds the pooling: phi `Linear(2 → embedding_dim)`, MLP `[obs_len·embedding_dim + h_dim → mlp_dim
    /// → bottleneck_dim]`.
    pub fn new(
        obs_len: usize,
        embedding_dim: usize,
        h_dim: usize,
        mlp_dim: usize,
        bottleneck_dim: usize,
        vb: VarBuilder,
    ) -> Result<Self> {
        let (spatial_embedding, mlp_pre_pool) = pre_pool_layers(
            embedding_dim,
            obs_len * embedding_dim + h_dim,
            mlp_dim,
            bottleneck_dim,
            &vb,
        )?;
        Ok(Self {
            spatial_embedding,
            mlp_pre_pool,
            obs_len,
            embedding_dim,
            h_dim,
        })
    }

    /// Pools hidden states `(n, h)` with observed positions `(obs_len, n, 2)` and pair weights
    /// `(Σ P², obs_len)`: `-> (n, bottleneck)`.
    pub fn forward(
        &self,
        h: &Tensor,
        obs_traj: &Tensor,
        weights: &Tensor,
        scenes: &SceneIndex,
    ) -> Result<Tensor> {
        let (n, r, t_len) = (scenes.num_agents(), scenes.num_pairs(), self.obs_len);
        if h.dims() != [n, self.h_dim]
            || obs_traj.dims() != [t_len, n, 2]
            || weights.dims() != [r, t_len]
        {
            return Err(Error::Input(format!(
                "neurosym pool expects h ({n}, {}), obs_traj ({t_len}, {n}, 2) and weights ({r}, {t_len}), got \
                 {:?}, {:?} and {:?}",
                self.h_dim,
                h.dims(),
                obs_traj.dims(),
                weights.dims()
            )));
        }
        // First layer factorised (exact algebra, see the module doc):
        // W1 [w(t)·phi(d(t)) for t ; H_j] + b1 = [w⊙d ; w] V^T + (H W1_h^T)_j + b1.
        let first = &self.mlp_pre_pool.layers()[0];
        let (emb, hid) = (self.embedding_dim, first.weight().dim(0)?);
        let w1 = first.weight();
        // (hid, T·emb) -> (hid·T, emb), t-major inside each row
        let w1_e = w1.narrow(1, 0, t_len * emb)?.reshape((hid * t_len, emb))?;
        let w1_h = w1.narrow(1, t_len * emb, self.h_dim)?;
        // (hid·T, emb) x (emb, 2) -> (hid, T·2): M_t = W1_e,t A, column t·2 + xy
        let m = w1_e
            .matmul(self.spatial_embedding.weight())?
            .reshape((hid, t_len * 2))?;
        // (hid·T, emb) x (emb, 1) -> (hid, T): c_t = W1_e,t a
        let a = match self.spatial_embedding.bias() {
            Some(b) => b.clone(),
            None => Tensor::zeros(emb, w1.dtype(), w1.device())?,
        };
        let c = w1_e.matmul(&a.unsqueeze(1)?)?.reshape((hid, t_len))?;
        // (hid, 3T)
        let v = Tensor::cat(&[&m, &c], 1)?;
        // (T, n, 2) -> (T, R, 2) -> (R, T, 2): d_ij(t) = X[t, j] − X[t, i]
        let d = (obs_traj.index_select(scenes.pair_neighbour(), 1)?
            - obs_traj.index_select(scenes.pair_ego(), 1)?)?
        .transpose(0, 1)?;
        // (R, T, 2) * (R, T, 1) -> (R, 2T); ++ (R, T) -> (R, 3T)
        let wd = d
            .broadcast_mul(&weights.unsqueeze(2)?)?
            .reshape((r, t_len * 2))?;
        let u = Tensor::cat(&[&wd, weights], 1)?;
        // (n, h) x (h, hid) -> (n, hid) -> (R, hid)
        let hw = h
            .matmul(&w1_h.t()?)?
            .index_select(scenes.pair_neighbour(), 0)?;
        // (R, 3T) x (3T, hid) + (R, hid) -> (R, hid)
        let mut pre = (u.matmul(&v.t()?)? + hw)?;
        if let Some(b1) = first.bias() {
            pre = pre.broadcast_add(b1)?;
        }
        // (R, hid) -> (R, bottleneck), ReLU after both layers
        let mut x = pre.relu()?;
        for layer in &self.mlp_pre_pool.layers()[1..] {
            x = layer.forward(&x)?.relu()?;
        }
        let m = x;
        // (R, bottleneck) -> (n, bottleneck)
        scenes.max_over_neighbours(&m)
    }
}
