//! SGAN's `TrajectoryDiscriminator` (spec §6.5).
//!
//! Encoder (h = `encoder_h_dim_d`, 48) on the full displacement sequence (obs + pred); with `d_type
//! global`, `PoolHiddenNet` (h = bottleneck = 48, MLP `[emb + 48 → 512 → 48]`) on the encoder states and
//! the **start** positions `traj[0]`; then `real_classifier` `[48 → mlp_dim → 1]` with a ReLU after both
//! layers, so the scores are ≥ 0 (SGAN quirk, kept). The NeuroSyM discriminator is the same (it receives
//! the weights in the original and ignores them).

use candle_core::Tensor;
use candle_nn::{Module, VarBuilder};

use super::config::{DiscriminatorType, SganConfig};
use super::encoder::Encoder;
use super::mlp::Mlp;
use super::pool::PoolHiddenNet;
use super::scene::SceneIndex;
use crate::{Error, Result};

/// The discriminator; names `encoder.*`, `pool_net.*` (global only) and `real_classifier.{0,2}.*`.
#[derive(Debug, Clone)]
pub struct Discriminator {
    encoder: Encoder,
    pool_net: Option<PoolHiddenNet>,
    real_classifier: Mlp,
    seq_len: usize,
}

impl Discriminator {
    /// Builds the discriminator; with a `VarMap`-backed builder the parameters get SGAN's training init.
    pub fn new(cfg: &SganConfig, vb: VarBuilder) -> Result<Self> {
        cfg.validate()?;
        let h = cfg.encoder_h_dim_d;
        let encoder = Encoder::new(cfg.embedding_dim, h, vb.pp("encoder"))?;
        let pool_net = match cfg.d_type {
            DiscriminatorType::Local => None,
            DiscriminatorType::Global => Some(PoolHiddenNet::new(
                cfg.embedding_dim,
                h,
                cfg.pool_mlp_dim,
                h,
                vb.pp("pool_net"),
            )?),
        };
        let real_classifier = Mlp::new(&[h, cfg.mlp_dim, 1], vb.pp("real_classifier"))?;
        Ok(Self {
            encoder,
            pool_net,
            real_classifier,
            seq_len: cfg.seq_len(),
        })
    }

    /// Scores whole trajectories: absolute positions and displacements `(seq_len, n, 2)` (obs + pred,
    /// real or fake) -> `(n, 1)`, every score ≥ 0.
    pub fn forward(&self, traj: &Tensor, traj_rel: &Tensor, scenes: &SceneIndex) -> Result<Tensor> {
        // (n, 1): the classifier's final ReLU on its last Linear
        Ok(self.forward_logits(traj, traj_rel, scenes)?.relu()?)
    }

    /// As [`Discriminator::forward`], but returns the classifier's last Linear before its ReLU
    /// (`scores = relu(logits)`): `(n, 1)`.
    ///
    /// The trainer uses it to see when D is inert on a batch: where every logit is < 0 the final
    /// ReLU passes no gradient (candle's ReLU gradient is 1 only for inputs ≥ 0), so every gradient
    /// through D is exactly zero and the backward can be skipped without changing the result.
    pub fn forward_logits(
        &self,
        traj: &Tensor,
        traj_rel: &Tensor,
        scenes: &SceneIndex,
    ) -> Result<Tensor> {
        let n = scenes.num_agents();
        let expected = [self.seq_len, n, 2];
        if traj.dims() != expected || traj_rel.dims() != expected {
            return Err(Error::Input(format!(
                "discriminator expects traj and traj_rel {expected:?}, got {:?} and {:?}",
                traj.dims(),
                traj_rel.dims()
            )));
        }
        // (seq_len, n, 2) -> (n, h)
        let final_h = self.encoder.forward(traj_rel)?;
        let mut x = match &self.pool_net {
            None => final_h,
            // (n, h), (n, 2) -> (n, h)
            Some(pool) => pool.forward(&final_h, &traj.get(0)?, scenes)?,
        };
        let layers = self.real_classifier.layers();
        for layer in &layers[..layers.len() - 1] {
            x = layer.forward(&x)?.relu()?;
        }
        // (n, mlp_dim) -> (n, 1), no ReLU
        Ok(layers[layers.len() - 1].forward(&x)?)
    }
}
