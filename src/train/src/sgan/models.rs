//! The state one SGAN-family iteration updates: generator and discriminator, their variables
//! (separate VarMaps, so each optimiser sees only its own) and their Adam optimisers; SGAN's
//! initialisation drawn from the run's RNG; and the checkpoint tensors of it all.

use std::collections::HashMap;

use anyhow::{Context, Result, bail};
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{VarBuilder, VarMap};
use neurosym_core::rng::Rng;
use neurosym_nets::init::redraw_in_name_order;
use neurosym_nets::optim::{Adam, AdamConfig};
use neurosym_nets::sgan::{Discriminator, Generator, SganConfig};

use crate::checkpoint::{self, tensors_with_prefix};

/// Generator and discriminator with their variables and optimisers.
pub struct Models {
    /// The generator (its variables live in `g_vars`).
    pub g: Generator,
    /// The discriminator (its variables live in `d_vars`).
    pub d: Discriminator,
    /// G's variables, under their PyTorch names (the model file's tensors).
    pub g_vars: VarMap,
    /// D's variables.
    pub d_vars: VarMap,
    /// G's Adam.
    pub opt_g: Adam,
    /// D's Adam.
    pub opt_d: Adam,
}

impl Models {
    /// Builds G and D for `cfg` with SGAN's init drawn from `rng` (G's variables, then D's, each in
    /// name order), and their Adam optimisers (torch semantics, no weight decay).
    pub fn new(cfg: &SganConfig, g_lr: f64, d_lr: f64, rng: &mut Rng) -> Result<Self> {
        let dev = Device::Cpu;
        let g_vars = VarMap::new();
        let g = Generator::new(cfg, VarBuilder::from_varmap(&g_vars, DType::F32, &dev))?;
        let d_vars = VarMap::new();
        let d = Discriminator::new(cfg, VarBuilder::from_varmap(&d_vars, DType::F32, &dev))?;
        reinit(&g_vars, rng)?;
        reinit(&d_vars, rng)?;
        neurosym_nets::sgan::init::zero_residual_head(&g_vars, cfg)?;
        let adam = |lr| AdamConfig {
            lr,
            ..AdamConfig::default()
        };
        let opt_g = Adam::new(named_vars(&g_vars)?, adam(g_lr))?;
        let opt_d = Adam::new(named_vars(&d_vars)?, adam(d_lr))?;
        Ok(Self {
            g,
            d,
            g_vars,
            d_vars,
            opt_g,
            opt_d,
        })
    }

    /// The generator's tensors under their PyTorch names: the model file's tensors.
    pub fn generator_tensors(&self) -> Result<HashMap<String, Tensor>> {
        Ok(tensors_with_prefix(&named_vars(&self.g_vars)?, ""))
    }

    /// The checkpoint tensors: `g.*`, `d.*` variables and both Adams' moments (`opt_g.*`,
    /// `opt_d.*`).
    pub(crate) fn checkpoint_tensors(&self) -> Result<HashMap<String, Tensor>> {
        let mut all = tensors_with_prefix(&named_vars(&self.g_vars)?, "g.");
        all.extend(tensors_with_prefix(&named_vars(&self.d_vars)?, "d."));
        all.extend(self.opt_g.state_tensors("opt_g."));
        all.extend(self.opt_d.state_tensors("opt_d."));
        Ok(all)
    }

    /// Restores [`Self::checkpoint_tensors`] and the Adams' step counts.
    pub(crate) fn restore(
        &mut self,
        tensors: &HashMap<String, Tensor>,
        opt_g_steps: u64,
        opt_d_steps: u64,
    ) -> Result<()> {
        checkpoint::restore_vars(tensors, "g.", named_vars(&self.g_vars)?)?;
        checkpoint::restore_vars(tensors, "d.", named_vars(&self.d_vars)?)?;
        self.opt_g.load_state("opt_g.", tensors, opt_g_steps)?;
        self.opt_d.load_state("opt_d.", tensors, opt_d_steps)?;
        Ok(())
    }
}

/// Every variable of `varmap`, in name order.
pub(crate) fn named_vars(varmap: &VarMap) -> Result<Vec<(String, Var)>> {
    checkpoint::named_vars(varmap, "")
}

/// Re-draws every variable of a VarMap with SGAN's init from the run's RNG, in name order:
/// Kaiming-normal Linear weights, U(±1/√fan_in) biases, U(±1/√h) LSTM parameters.
fn reinit(varmap: &VarMap, rng: &mut Rng) -> Result<()> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| anyhow::anyhow!("varmap lock poisoned"))?;
    redraw_in_name_order(&data, rng, |name, dims, shapes, rng| {
        let n: usize = dims.iter().product();
        let lstm = ["weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"]
            .iter()
            .any(|s| name.ends_with(s));
        Ok(if lstm {
            let bound = 1.0 / ((dims[0] / 4) as f64).sqrt();
            (0..n).map(|_| rng.uniform(-bound, bound) as f32).collect()
        } else if name.ends_with(".weight") {
            let std = (2.0 / dims[1] as f64).sqrt();
            (0..n).map(|_| (rng.normal() * std) as f32).collect()
        } else if let Some(prefix) = name.strip_suffix(".bias") {
            let fan_in = shapes
                .get(&format!("{prefix}.weight"))
                .map(|d| d[1])
                .context("bias without weight")?;
            let bound = 1.0 / (fan_in as f64).sqrt();
            (0..n).map(|_| rng.uniform(-bound, bound) as f32).collect()
        } else {
            bail!("no init rule for variable {name}");
        })
    })
}

/// Standard-normal noise `(k, scenes, dim)` from `rng`.
pub fn noise(rng: &mut Rng, k: usize, scenes: usize, dim: usize) -> Result<Tensor> {
    let mut z = vec![0f32; k * scenes * dim];
    rng.fill_normal_f32(&mut z);
    Ok(Tensor::from_vec(z, (k, scenes, dim), &Device::Cpu)?)
}
