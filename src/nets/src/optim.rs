//! Adam (PyTorch semantics, no weight decay) with a checkpointable state.
//!
//! candle-nn's `AdamW` with `weight_decay = 0` computes the same update, but its moments are private,
//! so a resumed run could not continue exactly. This optimiser keeps the moments as tensors that
//! [`Adam::state_tensors`] exports and [`Adam::load_state`] restores, with the step count.
//! It also implements the global-norm gradient clipping of `torch.nn.utils.clip_grad_norm_`.

use std::collections::HashMap;

use candle_core::backprop::GradStore;
use candle_core::{Tensor, Var};

use crate::{Error, Result};

/// Adam hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// ε.
    pub eps: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam over a fixed, named set of variables.
#[derive(Debug)]
pub struct Adam {
    cfg: AdamConfig,
    vars: Vec<(String, Var, Tensor, Tensor)>,
    step: u64,
}

impl Adam {
    /// An optimiser over `vars` (name → variable), zero moments.
    pub fn new(vars: Vec<(String, Var)>, cfg: AdamConfig) -> Result<Self> {
        let mut out = Vec::with_capacity(vars.len());
        for (name, var) in vars {
            let m = var.as_tensor().zeros_like()?;
            let v = var.as_tensor().zeros_like()?;
            out.push((name, var, m, v));
        }
        out.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(Self {
            cfg,
            vars: out,
            step: 0,
        })
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Sets the learning rate (schedules).
    pub fn set_lr(&mut self, lr: f64) {
        self.cfg.lr = lr;
    }

    /// Global 2-norm of the gradients of this optimiser's variables (missing gradients count 0).
    pub fn grad_norm(&self, grads: &GradStore) -> Result<f64> {
        let mut total = 0f64;
        for (_, var, _, _) in &self.vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                total += g.sqr()?.sum_all()?.to_scalar::<f32>()? as f64;
            }
        }
        Ok(total.sqrt())
    }

    /// One Adam update from `grads`. With `clip = Some(max_norm)` the gradients are first scaled by
    /// `min(1, max_norm / (norm + 1e-6))` (PyTorch `clip_grad_norm_`). Returns the pre-clip norm.
    pub fn step(&mut self, grads: &GradStore, clip: Option<f64>) -> Result<f64> {
        let norm = self.grad_norm(grads)?;
        let scale = match clip {
            Some(max) if max > 0.0 => (max / (norm + 1e-6)).min(1.0),
            _ => 1.0,
        };
        self.update(|var| {
            let Some(g) = grads.get(var.as_tensor()) else {
                return Ok(None);
            };
            // Gradients carry the op graph of the step that produced them; detach so the moments
            // kept across steps do not hold every past step's graph (and its activations) alive.
            let g = g.detach();
            Ok(Some(if scale < 1.0 { (g * scale)? } else { g }))
        })?;
        Ok(norm)
    }

    /// The step [`Adam::step`] takes when every gradient is zero, without materialising them:
    /// the moments decay (`m ← β1 m`, `v ← β2 v`, the same values as adding zero) and the
    /// parameters move by the decayed moments (not at all while both are still zero).
    pub fn step_with_zero_gradients(&mut self) -> Result<()> {
        self.update(|_| Ok(Some(Gradient::Zero)))
    }

    fn update<G: Into<Gradient>>(
        &mut self,
        mut grad_of: impl FnMut(&Var) -> Result<Option<G>>,
    ) -> Result<()> {
        self.step += 1;
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.cfg;
        let t = self.step as i32;
        let bc1 = 1.0 - beta1.powi(t);
        let bc2 = 1.0 - beta2.powi(t);
        for (_, var, m, v) in &mut self.vars {
            let Some(g) = grad_of(var)? else {
                continue;
            };
            let (new_m, new_v) = match g.into() {
                Gradient::Dense(g) => (
                    ((&*m * beta1)? + (&g * (1.0 - beta1))?)?,
                    ((&*v * beta2)? + (g.sqr()? * (1.0 - beta2))?)?,
                ),
                Gradient::Zero => ((&*m * beta1)?, (&*v * beta2)?),
            };
            // p -= lr * m_hat / (sqrt(v_hat) + eps), m_hat = m / bc1, v_hat = v / bc2 (torch.optim.Adam).
            let denom = ((&new_v / bc2)?.sqrt()? + eps)?;
            let update = ((&new_m / bc1)? / denom)?;
            var.set(&var.as_tensor().sub(&(update * lr)?)?)?;
            *m = new_m.detach();
            *v = new_v.detach();
        }
        Ok(())
    }

    /// The moments as named tensors (`<prefix><var>.m`, `.v`), for a checkpoint.
    pub fn state_tensors(&self, prefix: &str) -> HashMap<String, Tensor> {
        let mut out = HashMap::new();
        for (name, _, m, v) in &self.vars {
            out.insert(format!("{prefix}{name}.m"), m.clone());
            out.insert(format!("{prefix}{name}.v"), v.clone());
        }
        out
    }

    /// Restores moments saved by [`Adam::state_tensors`] and the step count.
    pub fn load_state(
        &mut self,
        prefix: &str,
        tensors: &HashMap<String, Tensor>,
        step: u64,
    ) -> Result<()> {
        for (name, var, m, v) in &mut self.vars {
            for (suffix, slot) in [("m", m), ("v", v)] {
                let key = format!("{prefix}{name}.{suffix}");
                let t = tensors
                    .get(&key)
                    .ok_or_else(|| Error::Config(format!("checkpoint lacks {key}")))?;
                if t.dims() != var.dims() {
                    return Err(Error::Config(format!(
                        "checkpoint {key} has shape {:?}, expected {:?}",
                        t.dims(),
                        var.dims()
                    )));
                }
                *slot = t.clone();
            }
        }
        self.step = step;
        Ok(())
    }
}

/// A gradient for [`Adam`]'s update: a tensor, or known to be zero.
enum Gradient {
    Dense(Tensor),
    Zero,
}

impl From<Tensor> for Gradient {
    fn from(t: Tensor) -> Self {
        Gradient::Dense(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    /// A zero-gradient step without gradients is bit-identical to a step on real zero gradients,
    /// after ordinary steps have made the moments non-zero.
    #[test]
    fn step_with_zero_gradients_equals_a_step_on_zeros() -> Result<()> {
        let run = |skip: bool| -> Result<Vec<f32>> {
            let p = Var::new(&[1f32, -2.0, 0.5], &Device::Cpu)?;
            let mut opt = Adam::new(vec![("p".into(), p.clone())], AdamConfig::default())?;
            for _ in 0..3 {
                let loss = p.as_tensor().sqr()?.sum_all()?;
                opt.step(&loss.backward()?, None)?;
            }
            for _ in 0..2 {
                if skip {
                    opt.step_with_zero_gradients()?;
                } else {
                    let zeros = p.as_tensor().zeros_like()?;
                    let loss = (p.as_tensor() * zeros)?.sum_all()?;
                    opt.step(&loss.backward()?, None)?;
                }
            }
            let loss = p.as_tensor().sqr()?.sum_all()?;
            opt.step(&loss.backward()?, None)?;
            Ok(p.as_tensor().to_vec1::<f32>()?)
        };
        let (a, b) = (run(true)?, run(false)?);
        assert_eq!(a, b);
        assert_ne!(a, vec![1.0, -2.0, 0.5]);
        Ok(())
    }

    #[test]
    fn adam_matches_the_torch_update_by_hand() -> Result<()> {
        // f(p) = p^2 at p = 1: g = 2. Step 1: m = 0.2, v = 0.004, m_hat = 2, v_hat = 4,
        // update = lr * 2 / (2 + eps) = 0.1 (lr 0.1) -> p = 0.9.
        let p = Var::new(&[1f32], &Device::Cpu)?;
        let mut opt = Adam::new(
            vec![("p".into(), p.clone())],
            AdamConfig {
                lr: 0.1,
                ..AdamConfig::default()
            },
        )?;
        let loss = p.as_tensor().sqr()?.sum_all()?;
        opt.step(&loss.backward()?, None)?;
        let v = p.as_tensor().to_vec1::<f32>()?[0];
        assert!((v - 0.9).abs() < 1e-6, "{v}");
        Ok(())
    }

    #[test]
    fn clipping_scales_to_the_max_norm() -> Result<()> {
        // g = (6, 8), norm 10, clip 2 -> scaled (1.2, 1.6); Adam's first step is sign-like anyway,
        // so check the reported norm and that the step equals lr per coordinate.
        let p = Var::new(&[3f32, 4.0], &Device::Cpu)?;
        let mut opt = Adam::new(
            vec![("p".into(), p.clone())],
            AdamConfig {
                lr: 0.01,
                ..AdamConfig::default()
            },
        )?;
        let loss = p.as_tensor().sqr()?.sum_all()?;
        let norm = opt.step(&loss.backward()?, Some(2.0))?;
        assert!((norm - 10.0).abs() < 1e-5);
        let v = p.as_tensor().to_vec1::<f32>()?;
        assert!(
            (v[0] - 2.99).abs() < 1e-5 && (v[1] - 3.99).abs() < 1e-5,
            "{v:?}"
        );
        Ok(())
    }

    #[test]
    fn state_round_trip_continues_identically() -> Result<()> {
        let run = |resume: bool| -> Result<Vec<f32>> {
            let p = Var::new(&[1f32, -2.0], &Device::Cpu)?;
            let mut opt = Adam::new(vec![("p".into(), p.clone())], AdamConfig::default())?;
            for i in 0..6 {
                if resume && i == 3 {
                    let saved = opt.state_tensors("opt.");
                    let steps = opt.steps();
                    let p2 = Var::new(p.as_tensor().to_vec1::<f32>()?.as_slice(), &Device::Cpu)?;
                    let mut opt2 =
                        Adam::new(vec![("p".into(), p2.clone())], AdamConfig::default())?;
                    opt2.load_state("opt.", &saved, steps)?;
                    for _ in i..6 {
                        let loss = p2.as_tensor().sqr()?.sqr()?.sum_all()?;
                        opt2.step(&loss.backward()?, None)?;
                    }
                    return Ok(p2.as_tensor().to_vec1::<f32>()?);
                }
                let loss = p.as_tensor().sqr()?.sqr()?.sum_all()?;
                opt.step(&loss.backward()?, None)?;
            }
            Ok(p.as_tensor().to_vec1::<f32>()?)
        };
        assert_eq!(run(false)?, run(true)?);
        Ok(())
    }
}
