//! One SGAN-family training step's arithmetic (spec §6.6): the discriminator step, and the
//! generator step behind the [`GeneratorStep`] trait, whose reference implementation is candle
//! autograd ([`CandleGeneratorStep`]).
//!
//! D: bce(real, y_r) + bce(fake, 0) with y_r ~ U(0.7, 1.2). G: variety loss (best of `best_k`
//! samples in the batch dimension, relative displacements) × `l2_weight` plus the adversarial
//! bce(fake of the last sample, y_g), y_g ~ U(0.7, 1.2), gradient 2-norm clipped at `clip_g`.
//! Where D is inert (every logit < 0, so its ReLU output and every gradient through it are exactly
//! 0; docs/training.md) the backward through D is skipped: the result is the same bits. With
//! [`Scores::Logits`] (`--discriminator linear`) the scores are the logits themselves and D is
//! never inert.

use anyhow::Result;
use candle_core::{Device, Tensor};
use neurosym_core::rng::Rng;
use neurosym_nets::fast::LossWeights;
use neurosym_nets::sgan::{
    SganConfig, discriminator_loss, generator_adversarial_loss, l2_loss_samples, relative_to_abs,
    variety_loss,
};

use super::models::{Models, noise};
use crate::batch::Batch;

/// The losses of one generator step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GeneratorLosses {
    /// Variety loss × `l2_weight`.
    pub l2: f64,
    /// Adversarial loss of the last sample.
    pub adv: f64,
}

/// The recipe constants of the generator step (`--best-k`, `--l2-weight`,
/// `--agent-variety-weight`, `--clip-g`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneratorRecipe {
    /// Samples of the variety loss.
    pub best_k: usize,
    /// Weight of the variety loss.
    pub l2_weight: f64,
    /// Weight of the per-agent variety term relative to the scene one; 0 = off.
    pub agent_weight: f64,
    /// Gradient 2-norm clip; 0 = off.
    pub clip_g: f64,
    /// The adversarial term of the G loss and how D's scores are read (`--discriminator relu`
    /// or `linear`); `None`: no adversarial term (`--discriminator off`).
    pub adversarial: Option<Scores>,
}

/// How the discriminator's scores come out of its classifier's last Linear (`--discriminator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scores {
    /// `relu(logits)`, the original's (spec §6.5): ≥ 0, so BCE never sees a negative logit,
    /// and D goes inert once every logit is < 0.
    Relu,
    /// The logits themselves: BCE reads them as logits, as it expects, and D never goes inert.
    Logits,
}

impl Scores {
    /// The scores of `logits` `(n, 1)`, and whether every gradient through them is exactly zero.
    fn of(self, logits: &Tensor) -> Result<(Tensor, bool)> {
        match self {
            Self::Relu => Ok((logits.relu()?, all_negative(logits)?)),
            Self::Logits => Ok((logits.clone(), false)),
        }
    }
}

/// How the generator's training step is computed. The trainer calls [`GeneratorStep::step`] once
/// per iteration and reads the weights only from [`Models`] (validation, checkpoints, the model
/// file), after [`GeneratorStep::sync`].
pub trait GeneratorStep {
    /// One G step on batch `b`: draws the noise `(best_k, scenes, noise_dim)` then the label y_g
    /// from `rng` (that order keeps runs comparable), and updates G's variables and `opt_g` in `m`.
    fn step(&mut self, m: &mut Models, b: &Batch, rng: &mut Rng) -> Result<GeneratorLosses>;

    /// Writes any weights or optimiser state the implementation keeps outside `m` back into `m`;
    /// called before the trainer reads `m`. The candle step keeps none.
    fn sync(&mut self, _m: &mut Models) -> Result<()> {
        Ok(())
    }

    /// Reloads any state kept outside `m` from `m`, after `m` was restored from a checkpoint.
    fn reload(&mut self, _m: &Models) -> Result<()> {
        Ok(())
    }
}

/// The reference generator step: candle autograd, the winner-only variety backward.
#[derive(Debug, Clone)]
pub struct CandleGeneratorStep {
    /// The model configuration (obs/pred lengths, noise size).
    pub cfg: SganConfig,
    /// The recipe constants.
    pub recipe: GeneratorRecipe,
}

impl GeneratorStep for CandleGeneratorStep {
    fn step(&mut self, m: &mut Models, b: &Batch, rng: &mut Rng) -> Result<GeneratorLosses> {
        let (cfg, recipe) = (&self.cfg, &self.recipe);
        let z = noise(rng, recipe.best_k, b.scenes.num_scenes(), cfg.noise_dim)?;
        let y_fake = rng.uniform(0.7, 1.2) as f32;
        // Without the term the loss is still reported, read as the original reads it.
        let scores = recipe.adversarial.unwrap_or(Scores::Relu);
        let weights = LossWeights {
            l2: recipe.l2_weight,
            agent: recipe.agent_weight,
        };
        let (l2, adv, adv_inert) = g_losses(m, b, cfg, weights, scores, &z, y_fake)?;
        // Where D is inert on the fake batch the adversarial gradient is exactly zero; adding it
        // changes no bit of the sum, so only the variety loss is back-propagated.
        let loss = if adv_inert || recipe.adversarial.is_none() {
            l2.clone()
        } else {
            (&l2 + &adv)?
        };
        let clip = (recipe.clip_g > 0.0).then_some(recipe.clip_g);
        m.opt_g.step(&loss.backward()?, clip)?;
        Ok(GeneratorLosses {
            l2: l2.to_scalar::<f32>()? as f64,
            adv: adv.to_scalar::<f32>()? as f64,
        })
    }
}

/// One discriminator step on batch `b`: fake futures from G (one sample, detached), D loss on
/// real and fake scores read as `scores` says, Adam. Draws the noise `(1, scenes, noise_dim)`
/// then the label y_r from `rng`. Returns the D loss.
pub fn discriminator_step(
    m: &mut Models,
    b: &Batch,
    cfg: &SganConfig,
    scores: Scores,
    rng: &mut Rng,
) -> Result<f64> {
    let z = noise(rng, 1, b.scenes.num_scenes(), cfg.noise_dim)?;
    let fake_rel =
        m.g.forward(&b.obs_traj, &b.obs_rel, &b.scenes, b.weights.as_ref(), &z)?
            .detach();
    let fake = relative_to_abs(&fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
    let traj_real = Tensor::cat(&[&b.obs_traj, &b.pred_gt], 0)?;
    let traj_real_rel = Tensor::cat(&[&b.obs_rel, &b.pred_gt_rel], 0)?;
    let traj_fake = Tensor::cat(&[&b.obs_traj, &fake], 0)?;
    let traj_fake_rel = Tensor::cat(&[&b.obs_rel, &fake_rel], 0)?;
    let logits_fake = m.d.forward_logits(&traj_fake, &traj_fake_rel, &b.scenes)?;
    let logits_real = m.d.forward_logits(&traj_real, &traj_real_rel, &b.scenes)?;
    let y_real = rng.uniform(0.7, 1.2) as f32;
    let (scores_real, real_inert) = scores.of(&logits_real)?;
    let (scores_fake, fake_inert) = scores.of(&logits_fake)?;
    let loss = discriminator_loss(&scores_real, &scores_fake, y_real)?;
    if real_inert && fake_inert {
        // D is inert on this batch: every gradient is exactly zero (see
        // Discriminator::forward_logits). Step with explicit zeros, which is what the backward
        // would have produced (D's moments decay), without paying for it.
        m.opt_d.step_with_zero_gradients()?;
    } else {
        m.opt_d.step(&loss.backward()?, None)?;
    }
    Ok(loss.to_scalar::<f32>()? as f64)
}

/// Whether every element is < 0 (strictly: candle's ReLU passes gradient at 0).
fn all_negative(t: &Tensor) -> Result<bool> {
    Ok(t.flatten_all()?.max(0)?.to_scalar::<f32>()? < 0.0)
}

/// The G losses (variety terms weighted by `w`, adversarial with D's `scores`) for noise `z`
/// `(k, S, noise_dim)`, and whether D is inert on the adversarial sample.
///
/// The variety loss is a min over the k samples per scene, so its gradient is the gradient of the
/// winning sample alone. All k are decoded without a graph (detached context) to find the winners;
/// then only the winner of each scene and the last sample (the adversarial term uses the last of
/// the k samples, as Social GAN) are decoded with gradients, and with the per-agent term each
/// agent's own winner. Same loss and gradient as back-propagating through all k samples, up to
/// f32 summation order (tested against `g_losses_all_k`); docs/training.md.
fn g_losses(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    w: LossWeights,
    scores: Scores,
    z: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, Tensor, bool)> {
    let n = b.scenes.num_agents();
    let final_h = m.g.encode(&b.obs_rel)?;
    let ctx =
        m.g.context(&final_h, &b.obs_traj, &b.scenes, b.weights.as_ref())?;
    let last_obs_rel = b.obs_rel.get(cfg.obs_len - 1)?;
    let all_rel =
        m.g.decode(&ctx.detach(), z, &b.scenes, &last_obs_rel)?
            .detach();
    // (k, n) -> (k, S)
    let per_agent = l2_loss_samples(&all_rel, &b.pred_gt_rel, None)?;
    let per_scene = b.scenes.scene_sums(&per_agent)?.to_vec2::<f32>()?;
    let z_pick = winners_then_last(&per_scene, z)?;
    // (pred_len, 2·n, 2): the winners, then the last sample
    let picked_rel = m.g.decode(&ctx, &z_pick, &b.scenes, &last_obs_rel)?;
    let best_rel = picked_rel.narrow(1, 0, n)?;
    let mut l2 = variety_loss(&best_rel, &b.pred_gt_rel, None, &b.scenes)?;
    if w.agent > 0.0 {
        // decoder_h0's (k·n) rows are sample-major: agent a's own winner is row best_a · n + a
        let rows = own_winner_rows(&per_agent)?;
        let h0 = m.g.decoder_h0(&ctx, z, &b.scenes, &last_obs_rel)?;
        let own_rel =
            m.g.decode_rows(&h0.index_select(&rows, 0)?, &last_obs_rel)?;
        // one sample per agent: the scene loss of it is the per-agent loss
        let own = variety_loss(&own_rel, &b.pred_gt_rel, None, &b.scenes)?;
        l2 = (l2 + (own * w.agent)?)?;
    }
    let l2 = (l2 * w.l2)?;
    let last_rel = picked_rel.narrow(1, n, n)?;
    let (adv, inert) = adversarial(m, b, cfg, scores, &last_rel, y_fake)?;
    Ok((l2, adv, inert))
}

/// The noise `(2, S, d)` of each scene's winning sample (the first minimum of `per_scene[k][s]`,
/// as torch.min), then of the last sample.
fn winners_then_last(per_scene: &[Vec<f32>], z: &Tensor) -> Result<Tensor> {
    let (k, s, d) = z.dims3()?;
    let zv = z.to_vec3::<f32>()?;
    let mut z_pick = Vec::with_capacity(2 * s * d);
    for scene in 0..s {
        let best = (0..k).fold(0, |best, j| {
            if per_scene[j][scene] < per_scene[best][scene] {
                j
            } else {
                best
            }
        });
        z_pick.extend_from_slice(&zv[best][scene]);
    }
    for z_last in &zv[k - 1] {
        z_pick.extend_from_slice(z_last);
    }
    Ok(Tensor::from_vec(z_pick, (2, s, d), &Device::Cpu)?)
}

/// The decoder rows `(n,)` of each agent's own winner among `per_agent` `(k, n)`: `best_a · n + a`,
/// best_a its first minimum over k (candle's `argmin`, as torch.min).
fn own_winner_rows(per_agent: &Tensor) -> Result<Tensor> {
    let best = per_agent.argmin(0)?.to_vec1::<u32>()?;
    let n = best.len() as u32;
    let rows: Vec<u32> = (0..n).map(|a| best[a as usize] * n + a).collect();
    Ok(Tensor::from_vec(rows, best.len(), &Device::Cpu)?)
}

/// The adversarial G loss of one sample `fake_rel` `(pred_len, n, 2)` with D's `scores`, and
/// whether D is inert on it (so its gradient is exactly zero).
fn adversarial(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    scores: Scores,
    fake_rel: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, bool)> {
    let fake = relative_to_abs(fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
    let traj_fake = Tensor::cat(&[&b.obs_traj, &fake], 0)?;
    let traj_fake_rel = Tensor::cat(&[&b.obs_rel, fake_rel], 0)?;
    let logits = m.d.forward_logits(&traj_fake, &traj_fake_rel, &b.scenes)?;
    let (scores, inert) = scores.of(&logits)?;
    Ok((generator_adversarial_loss(&scores, y_fake)?, inert))
}

/// [`g_losses`] the direct way, back-propagating through all k samples: the reference its test
/// compares against.
#[cfg(test)]
fn g_losses_all_k(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    w: LossWeights,
    z: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, Tensor)> {
    let n = b.scenes.num_agents();
    let k = z.dim(0)?;
    let final_h = m.g.encode(&b.obs_rel)?;
    let ctx =
        m.g.context(&final_h, &b.obs_traj, &b.scenes, b.weights.as_ref())?;
    // (pred_len, k·n, 2), sample-major
    let fake_rel =
        m.g.decode(&ctx, z, &b.scenes, &b.obs_rel.get(cfg.obs_len - 1)?)?;
    use neurosym_nets::sgan::agent_variety_loss;
    let scene = variety_loss(&fake_rel, &b.pred_gt_rel, None, &b.scenes)?;
    let agent = agent_variety_loss(&fake_rel, &b.pred_gt_rel, &b.scenes)?;
    let l2 = ((scene + (agent * w.agent)?)? * w.l2)?;
    let last_rel = fake_rel.narrow(1, (k - 1) * n, n)?;
    let (adv, _) = adversarial(m, b, cfg, Scores::Relu, &last_rel, y_fake)?;
    Ok((l2, adv))
}
#[cfg(test)]
mod tests {
    use neurosym_core::dataset::{EthUcyScene, Split, data_root};
    use neurosym_core::qtc::QtcConfig;
    use neurosym_core::window::{WindowConfig, WindowSet};
    use neurosym_nets::model_file::{AlphaMode, QtcSettings};
    use neurosym_nets::sgan_predictor::PairWeighting;

    use super::super::models::named_vars;
    use super::*;
    use crate::batch::{Sample, collate, make_samples};

    fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
        (a - b)
            .and_then(|d| d.abs())
            .and_then(|d| d.flatten_all())
            .and_then(|d| d.max(0))
            .and_then(|d| d.to_scalar::<f32>())
            .expect("difference")
    }

    /// Where every D logit is < 0, back-propagating the D loss gives exactly zero gradients: the
    /// premise of skipping D's backward (D becomes inert early in training, docs/training.md).
    #[test]
    fn inert_discriminator_has_exactly_zero_gradients() {
        let (b, cfg) = hotel_batch();
        let mut rng = Rng::new(5);
        let m = Models::new(&cfg, 1e-3, 1e-3, &mut rng).expect("models");
        // Make D inert the way training does: the classifier's last bias far below zero.
        let bias = last_bias(&m);
        bias.set(&Tensor::new(&[-100f32], &Device::Cpu).expect("bias"))
            .expect("set bias");
        let traj = Tensor::cat(&[&b.obs_traj, &b.pred_gt], 0).expect("traj");
        let traj_rel = Tensor::cat(&[&b.obs_rel, &b.pred_gt_rel], 0).expect("traj_rel");
        let logits =
            m.d.forward_logits(&traj, &traj_rel, &b.scenes)
                .expect("logits");
        assert!(all_negative(&logits).expect("max"), "D is not inert");
        let scores = m.d.forward(&traj, &traj_rel, &b.scenes).expect("scores");
        assert_eq!(
            scores
                .flatten_all()
                .and_then(|s| s.to_vec1::<f32>())
                .expect("scores"),
            vec![0.0; b.scenes.num_agents()]
        );
        let loss = discriminator_loss(&logits.relu().expect("relu"), &scores, 0.9).expect("loss");
        let grads = loss.backward().expect("backward");
        let mut seen = 0;
        let vars = named_vars(&m.d_vars).expect("vars");
        let total = vars.len();
        for (name, var) in vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                let max = g.abs().and_then(|g| g.flatten_all()).and_then(|g| g.max(0));
                assert_eq!(
                    max.and_then(|m| m.to_scalar::<f32>()).expect("max"),
                    0.0,
                    "{name}"
                );
                seen += 1;
            }
        }
        // Every variable gets a (zero) gradient, so the real step decays every moment, as
        // Adam::step_with_zero_gradients does.
        assert_eq!(seen, total, "D variables without a gradient");
    }

    /// D's last classifier bias (the one that makes it inert when far below zero).
    fn last_bias(m: &Models) -> candle_core::Var {
        named_vars(&m.d_vars)
            .expect("vars")
            .into_iter()
            .find(|(name, _)| name == "real_classifier.2.bias")
            .expect("last classifier bias")
            .1
    }

    /// With every logit far below zero the original D (ReLU scores) learns nothing from a D
    /// step; without the ReLU (`--discriminator linear`) it learns, and the G loss gets an
    /// adversarial gradient.
    #[test]
    fn linear_discriminator_learns_where_the_relu_one_is_inert() {
        let (b, cfg) = hotel_batch();
        for (scores, learns) in [(Scores::Relu, false), (Scores::Logits, true)] {
            let mut rng = Rng::new(5);
            let mut m = Models::new(&cfg, 1e-3, 1e-3, &mut rng).expect("models");
            let bias = last_bias(&m);
            bias.set(&Tensor::new(&[-100f32], &Device::Cpu).expect("bias"))
                .expect("set bias");
            discriminator_step(&mut m, &b, &cfg, scores, &mut rng).expect("D step");
            let after = bias.as_tensor().to_vec1::<f32>().expect("bias")[0];
            assert_eq!(after != -100.0, learns, "{scores:?}: bias {after}");
            let z = noise(&mut rng, 4, b.scenes.num_scenes(), cfg.noise_dim).expect("noise");
            let (_, adv, inert) =
                g_losses(&m, &b, &cfg, LossWeights::scene(1.0), scores, &z, 0.9).expect("losses");
            assert_eq!(inert, !learns, "{scores:?}");
            let grads = adv.backward().expect("backward");
            let encoder = named_vars(&m.g_vars)
                .expect("vars")
                .into_iter()
                .find(|(name, _)| name.starts_with("encoder."))
                .expect("an encoder variable")
                .1;
            let g = grads
                .get(encoder.as_tensor())
                .expect("adversarial gradient");
            let max = max_abs_diff(g, &g.zeros_like().expect("zeros"));
            assert_eq!(max > 0.0, learns, "{scores:?}: |grad| {max}");
        }
    }

    fn hotel_batch() -> (Batch, SganConfig) {
        let root = data_root(None);
        let windows = WindowSet::eth_ucy(
            &root,
            EthUcyScene::Hotel,
            Split::Val,
            WindowConfig::sgan(12),
        )
        .expect("hotel val split")
        .windows;
        let cfg = SganConfig::neurosym();
        let weighting = PairWeighting::new(&QtcSettings {
            config: QtcConfig::default(),
            alpha_mode: AlphaMode::Cnd,
            alpha_constant: None,
        })
        .expect("weighting");
        let samples = make_samples(windows, cfg.obs_len, Some(&weighting)).expect("samples");
        let picked: Vec<&Sample> = samples
            .iter()
            .step_by(samples.len() / 12)
            .take(12)
            .collect();
        let b = collate(&picked, cfg.obs_len, cfg.pred_len, &Device::Cpu).expect("batch");
        (b, cfg)
    }

    /// Decoding only the winners with gradients gives the loss and gradient of back-propagating
    /// through all k samples, with and without the per-agent term.
    #[test]
    fn winner_only_variety_gradient_equals_all_k() {
        for agent in [0.0, 0.5] {
            winner_only_equals_all_k(LossWeights { l2: 1.0, agent });
        }
    }

    fn winner_only_equals_all_k(w: LossWeights) {
        let (b, cfg) = hotel_batch();
        let mut rng = Rng::new(3);
        let m = Models::new(&cfg, 1e-3, 1e-3, &mut rng).expect("models");
        let z = noise(&mut rng, 20, b.scenes.num_scenes(), cfg.noise_dim).expect("noise");
        let (l2_a, adv_a, _) =
            g_losses(&m, &b, &cfg, w, Scores::Relu, &z, 0.9).expect("winner losses");
        let (l2_b, adv_b) = g_losses_all_k(&m, &b, &cfg, w, &z, 0.9).expect("all-k losses");
        let (la, lb) = (
            l2_a.to_scalar::<f32>().expect("l2"),
            l2_b.to_scalar::<f32>().expect("l2"),
        );
        assert!((la - lb).abs() <= 1e-5 * lb.abs().max(1.0), "{la} vs {lb}");
        assert!(max_abs_diff(&adv_a, &adv_b) <= 1e-6);
        let ga = (&l2_a + &adv_a)
            .and_then(|l| l.backward())
            .expect("backward");
        let gb = (&l2_b + &adv_b)
            .and_then(|l| l.backward())
            .expect("backward");
        let mut compared = 0;
        for (name, var) in named_vars(&m.g_vars).expect("vars") {
            let (a, b) = (ga.get(var.as_tensor()), gb.get(var.as_tensor()));
            match (a, b) {
                (Some(a), Some(b)) => {
                    let scale = b.abs().and_then(|t| t.flatten_all()).and_then(|t| t.max(0));
                    let scale = scale.and_then(|t| t.to_scalar::<f32>()).expect("scale");
                    let diff = max_abs_diff(a, b);
                    assert!(
                        diff <= 1e-4 * scale.max(1e-3),
                        "{w:?}: {name}: {diff} (scale {scale})"
                    );
                    compared += 1;
                }
                (None, None) => {}
                _ => panic!("{name}: a gradient on one side only"),
            }
        }
        assert!(compared > 10, "only {compared} gradients compared");
    }
}
