//! SGAN's losses (`sgan/losses.py`, spec §6.6), batched over scenes and samples.
//!
//! The soft labels y_r, y_g ~ U(0.7, 1.2) are drawn by the caller and passed in as scalars.
//! Masks are `(n, pred_len)` (SGAN's `loss_mask[:, obs_len:]`); `None` means all ones.

use candle_core::Tensor;

use super::scene::SceneIndex;
use crate::{Error, Result};

/// SGAN's `bce_loss`: `mean(max(x, 0) − x·y + log(1 + exp(−|x|)))` over all elements, a scalar tensor.
pub fn bce_loss(logits: &Tensor, target: f32) -> Result<Tensor> {
    // log(1 + exp(−|x|)), elementwise
    let softplus = logits.abs()?.neg()?.exp()?.affine(1.0, 1.0)?.log()?;
    // max(x, 0) − x·y + log(1 + exp(−|x|)) -> mean
    let loss = ((logits.relu()? - (logits * f64::from(target))?)? + softplus)?;
    Ok(loss.mean_all()?)
}

/// Discriminator loss: `bce(real, y_real) + bce(fake, 0)`.
pub fn discriminator_loss(
    scores_real: &Tensor,
    scores_fake: &Tensor,
    y_real: f32,
) -> Result<Tensor> {
    Ok((bce_loss(scores_real, y_real)? + bce_loss(scores_fake, 0.0)?)?)
}

/// Generator adversarial loss: `bce(fake, y_fake)`.
pub fn generator_adversarial_loss(scores_fake: &Tensor, y_fake: f32) -> Result<Tensor> {
    bce_loss(scores_fake, y_fake)
}

/// Masked squared error per sample and agent: `Σ_t Σ_xy mask · (gt_rel − pred_rel)²`.
///
/// `pred_rel` `(T, k·n, 2)` (sample-major), `gt_rel` `(T, n, 2)`, `mask` `(n, T)`: returns `(k, n)`.
pub fn l2_loss_samples(
    pred_rel: &Tensor,
    gt_rel: &Tensor,
    mask: Option<&Tensor>,
) -> Result<Tensor> {
    let (t_len, n, _) = gt_rel.dims3()?;
    let (t_pred, m, _) = pred_rel.dims3()?;
    if t_pred != t_len || n == 0 || m % n != 0 {
        return Err(Error::Input(format!(
            "pred_rel {:?} does not fit gt_rel {:?}",
            pred_rel.dims(),
            gt_rel.dims()
        )));
    }
    let k = m / n;
    // (T, k·n, 2) -> (T, k, n, 2)
    let pred = pred_rel.reshape((t_len, k, n, 2))?;
    // (T, k, n, 2) - (T, 1, n, 2) -> (T, k, n)
    let sq = pred.broadcast_sub(&gt_rel.unsqueeze(1)?)?.sqr()?.sum(3)?;
    let sq = match mask {
        None => sq,
        Some(mask) => {
            if mask.dims() != [n, t_len] {
                return Err(Error::Input(format!(
                    "mask must be ({n}, {t_len}), got {:?}",
                    mask.dims()
                )));
            }
            // (n, T) -> (T, 1, n)
            sq.broadcast_mul(&mask.t()?.unsqueeze(1)?)?
        }
    };
    // (T, k, n) -> (k, n)
    Ok(sq.sum(0)?)
}

/// SGAN's `l2_loss(mode = 'raw')`: `(T, n, 2)` prediction and truth -> `(n,)`.
pub fn l2_loss_raw(pred_rel: &Tensor, gt_rel: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
    if pred_rel.dims() != gt_rel.dims() {
        return Err(Error::Input(format!(
            "pred_rel {:?} and gt_rel {:?} differ",
            pred_rel.dims(),
            gt_rel.dims()
        )));
    }
    // (1, n) -> (n,)
    Ok(l2_loss_samples(pred_rel, gt_rel, mask)?.squeeze(0)?)
}

/// The per-agent variety loss: each agent's own best of the k samples, `min_k L`, summed per scene
/// and divided by the scene's P·pred_len, summed over scenes (the scene variety loss with the min
/// taken per agent instead of per scene, so never larger). A scalar tensor; shapes as
/// [`variety_loss`] (no mask).
pub fn agent_variety_loss(
    fake_rel: &Tensor,
    gt_rel: &Tensor,
    scenes: &SceneIndex,
) -> Result<Tensor> {
    let t_len = check_agents(gt_rel, scenes)?;
    // (k, n) -> (n,) -> (S,)
    let per_scene = scenes.scene_sums(&first_min(&l2_loss_samples(fake_rel, gt_rel, None)?)?)?;
    Ok((per_scene / scene_steps(scenes, t_len, gt_rel.device())?)?.sum_all()?)
}

/// The variety (best-of-k) loss: per sample per scene `Σ_agents L`, min over the k samples, divided by
/// the scene's `Σ mask` (P·pred_len), summed over scenes. A scalar tensor.
///
/// `fake_rel` `(T, k·n, 2)` sample-major as returned by `Generator::decode`, `gt_rel` `(T, n, 2)`. SGAN's
/// `l2_loss_weight` multiplies before the min; a positive weight commutes with it, so scale the result.
pub fn variety_loss(
    fake_rel: &Tensor,
    gt_rel: &Tensor,
    mask: Option<&Tensor>,
    scenes: &SceneIndex,
) -> Result<Tensor> {
    let t_len = check_agents(gt_rel, scenes)?;
    // (k, n)
    let per_agent = l2_loss_samples(fake_rel, gt_rel, mask)?;
    // (k, n) -> (k, S) -> (S,)
    let best = first_min(&scenes.scene_sums(&per_agent)?)?;
    // (S,)
    let denom = match mask {
        None => scene_steps(scenes, t_len, gt_rel.device())?,
        // (n, T) -> (n,) -> (S,)
        Some(mask) => scenes.scene_sums(&mask.sum(1)?)?,
    };
    Ok((best / denom)?.sum_all()?)
}

/// The minimum over dim 0 of `t` `(k, m)`, `(m,)`, with its gradient going to the first minimum
/// only, as torch.min's (candle's `min` passes it to every tied entry, e.g. to all k identical
/// samples of a standing agent under speed-gated noise).
fn first_min(t: &Tensor) -> Result<Tensor> {
    let first = t.argmin_keepdim(0)?;
    Ok(t.contiguous()?.gather(&first, 0)?.squeeze(0)?)
}

/// The steps of `gt_rel` `(T, n, 2)` after checking that its n agents are the scene index's.
fn check_agents(gt_rel: &Tensor, scenes: &SceneIndex) -> Result<usize> {
    let (t_len, n, _) = gt_rel.dims3()?;
    if n != scenes.num_agents() {
        return Err(Error::Input(format!(
            "gt_rel has {n} agents, the scene index {}",
            scenes.num_agents()
        )));
    }
    Ok(t_len)
}

/// Each scene's P·T `(S,)`, the variety losses' denominators without a mask.
fn scene_steps(scenes: &SceneIndex, t_len: usize, device: &candle_core::Device) -> Result<Tensor> {
    let sizes: Vec<f32> = scenes
        .ranges()
        .iter()
        .map(|(a, b)| ((b - a) * t_len) as f32)
        .collect();
    Ok(Tensor::from_vec(sizes, scenes.num_scenes(), device)?)
}
