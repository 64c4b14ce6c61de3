//! The generator step on the fast path ([`neurosym_nets::fast::FastGeneratorStep`]): the same
//! variety loss and gradient as [`super::step::CandleGeneratorStep`] (tested to 1e-4 per
//! parameter tensor), computed by hand-written backward passes, then the same Adam and clipping.
//!
//! No adversarial term: the fast path is used with the discriminator off (`--discriminator off`,
//! the trainer's default with `--backend fast`). With the original's final ReLU the discriminator
//! is inert within the first iterations of every run (docs/training.md), so its term adds no bit.

use anyhow::{Result, ensure};
use candle_core::Tensor;
use candle_core::backprop::GradStore;
use neurosym_core::rng::Rng;
use neurosym_nets::fast::{FastGeneratorStep, LossWeights, TrainBuffers};
use neurosym_nets::sgan::SganConfig;

use super::models::Models;
use super::step::{GeneratorLosses, GeneratorRecipe, GeneratorStep};
use crate::batch::Batch;

/// The fast generator step and its buffers.
#[derive(Debug)]
pub struct FastStep {
    cfg: SganConfig,
    recipe: GeneratorRecipe,
    step: FastGeneratorStep,
    /// The batch as flat f32 buffers (reused).
    flat: TrainBuffers,
}

fn flat_into(t: &Tensor, out: &mut Vec<f32>) -> Result<()> {
    out.clear();
    out.extend(t.flatten_all()?.to_vec1::<f32>()?);
    Ok(())
}

impl FastStep {
    /// The fast step for generator `cfg` with the recipe's constants.
    pub fn new(cfg: &SganConfig, recipe: GeneratorRecipe) -> Self {
        Self {
            cfg: cfg.clone(),
            recipe,
            step: FastGeneratorStep::new(),
            flat: TrainBuffers::default(),
        }
    }

    fn flatten(&mut self, b: &Batch) -> Result<()> {
        let f = &mut self.flat;
        flat_into(&b.obs_traj, &mut f.obs_abs)?;
        flat_into(&b.obs_rel, &mut f.obs_rel)?;
        flat_into(&b.pred_gt_rel, &mut f.pred_rel)?;
        match &b.weights {
            Some(w) => flat_into(w, &mut f.pair_weights)?,
            None => f.pair_weights.clear(),
        }
        f.sizes.clear();
        f.sizes.extend(b.scenes.ranges().iter().map(|(s, e)| e - s));
        Ok(())
    }
}

impl GeneratorStep for FastStep {
    fn step(&mut self, m: &mut Models, b: &Batch, rng: &mut Rng) -> Result<GeneratorLosses> {
        let (k, s, d) = (
            self.recipe.best_k,
            b.scenes.num_scenes(),
            self.cfg.noise_dim,
        );
        // The candle step's draws, in its order: noise (k, S, d), then y_g (unused here).
        let mut z = vec![0f32; k * s * d];
        rng.fill_normal_f32(&mut z);
        let _y_fake = rng.uniform(0.7, 1.2);
        self.flatten(b)?;
        // (k, S, d) -> (S, k, d)
        let noise = &mut self.flat.noise;
        noise.resize(k * s * d, 0.0);
        for kk in 0..k {
            for sc in 0..s {
                noise[(sc * k + kk) * d..][..d].copy_from_slice(&z[(kk * s + sc) * d..][..d]);
            }
        }
        let batch = self.flat.batch(k);
        let tensors = m.generator_tensors()?;
        let weights = LossWeights {
            l2: self.recipe.l2_weight,
            agent: self.recipe.agent_weight,
        };
        let out = self.step.step(&self.cfg, &tensors, &batch, weights)?;
        ensure!(out.l2.is_finite(), "fast step: non-finite loss");
        let grads = self.step.gradients()?;
        let mut store = GradStore::default();
        let vars = m
            .g_vars
            .data()
            .lock()
            .map_err(|_| anyhow::anyhow!("varmap lock poisoned"))?;
        for (name, var) in vars.iter() {
            let g = grads
                .get(name)
                .ok_or_else(|| anyhow::anyhow!("fast step: no gradient for {name}"))?;
            store.insert(var.as_tensor(), g.clone());
        }
        drop(vars);
        let clip = (self.recipe.clip_g > 0.0).then_some(self.recipe.clip_g);
        m.opt_g.step(&store, clip)?;
        Ok(GeneratorLosses {
            l2: out.l2,
            adv: 0.0,
        })
    }
}
