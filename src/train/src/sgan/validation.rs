//! The SGAN family's validation during training: Social GAN's `check_accuracy` with one sample
//! (mean per-step and final displacement over agents), and the record logged for it.

use anyhow::Result;
use candle_core::Device;
use neurosym_core::rng::Rng;
use neurosym_nets::sgan::{Generator, SganConfig, relative_to_abs};
use serde::{Deserialize, Serialize};

use super::models::noise;
use crate::batch::{Sample, collate};

/// One validation record: a line of `train.log`, kept in the checkpoint and the manifest's
/// `val_history`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ValRecord {
    /// Iterations done.
    pub iteration: u64,
    /// One-sample validation ADE (m).
    pub ade: f64,
    /// One-sample validation FDE (m).
    pub fde: f64,
    /// The last iteration's D loss.
    pub d_loss: f64,
    /// The last iteration's G variety loss.
    pub g_l2: f64,
    /// The last iteration's G adversarial loss.
    pub g_adv: f64,
    /// Best-of-K validation ADE, scene protocol (`--keep best-val`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ade_k: Option<f64>,
    /// Best-of-K validation FDE, scene protocol (`--keep best-val`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fde_k: Option<f64>,
}

/// Social GAN's `check_accuracy` (one sample): mean per-step and final displacement over agents,
/// noise from `rng`.
pub(crate) fn validate_one_sample(
    g: &Generator,
    val: &[&Sample],
    cfg: &SganConfig,
    rng: &mut Rng,
) -> Result<(f64, f64)> {
    let (mut ade, mut fde, mut n) = (0f64, 0f64, 0usize);
    for chunk in val.chunks(64) {
        let b = collate(chunk, cfg.obs_len, cfg.pred_len, &Device::Cpu)?;
        let z = noise(rng, 1, b.scenes.num_scenes(), cfg.noise_dim)?;
        let fake_rel = g.forward(&b.obs_traj, &b.obs_rel, &b.scenes, b.weights.as_ref(), &z)?;
        let fake = relative_to_abs(&fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
        // (T, n, 2) -> (T, n)
        let d = (fake - &b.pred_gt)?.sqr()?.sum(2)?.sqrt()?;
        ade += d.sum_all()?.to_scalar::<f32>()? as f64;
        fde += d.get(cfg.pred_len - 1)?.sum_all()?.to_scalar::<f32>()? as f64;
        n += b.scenes.num_agents();
    }
    Ok((
        ade / (n * cfg.pred_len).max(1) as f64,
        fde / n.max(1) as f64,
    ))
}
