//! The candle generator on a [`TrainBuffers`] batch: the reference that `tests/fast_train.rs`
//! checks the fast step's loss and gradients against, and `benches/fast_train.rs` times it beside.

use candle_core::{Device, Tensor};

use super::TrainBuffers;
use crate::Result;
use crate::sgan::{Generator, SceneIndex, SganConfig};

impl TrainBuffers {
    /// The candle forward of `samples` samples per scene of this batch, on the graph (for
    /// autograd): the predicted displacements `(pred_len, samples·n, 2)`, the true ones
    /// `(pred_len, n, 2)` and the scenes.
    pub fn candle_forward(
        &self,
        g: &Generator,
        cfg: &SganConfig,
        samples: usize,
        dev: &Device,
    ) -> Result<(Tensor, Tensor, SceneIndex)> {
        let n: usize = self.sizes.iter().sum();
        let scenes = SceneIndex::from_sizes(&self.sizes, dev)?;
        let obs_abs = Tensor::from_slice(&self.obs_abs, (cfg.obs_len, n, 2), dev)?;
        let obs_rel = Tensor::from_slice(&self.obs_rel, (cfg.obs_len, n, 2), dev)?;
        let pred_rel = Tensor::from_slice(&self.pred_rel, (cfg.pred_len, n, 2), dev)?;
        let weights = (!self.pair_weights.is_empty())
            .then(|| {
                let rows = self.pair_weights.len() / cfg.obs_len;
                Tensor::from_slice(&self.pair_weights, (rows, cfg.obs_len), dev)
            })
            .transpose()?;
        // (S, K, d) -> (K, S, d)
        let z = Tensor::from_slice(&self.noise, (self.sizes.len(), samples, cfg.noise_dim), dev)?
            .transpose(0, 1)?
            .contiguous()?;
        let fake = g.forward(&obs_abs, &obs_rel, &scenes, weights.as_ref(), &z)?;
        Ok((fake, pred_rel, scenes))
    }
}
