//! Seeded re-initialisation of a model's variables: the part the init schemes share (SGAN's in the
//! trainer, TensorFlow's defaults in [`crate::darnn::init`]). Every variable is re-drawn in name
//! order from the run's [`Rng`], so the random stream, and with it a training run, is reproducible;
//! what a variable is drawn from is the scheme's rule.

use std::collections::HashMap;

use candle_core::{Device, Tensor, Var};
use neurosym_core::rng::Rng;

/// Shapes of all variables, by name: what a rule looks up for a variable's partners (the weight of
/// a bias, the input part of an LSTM).
pub type Shapes = HashMap<String, Vec<usize>>;

/// Re-draws every variable of `vars` (a locked `VarMap`'s data) in name order: `rule(name, dims,
/// shapes, rng)` gives the variable's values, row-major.
pub fn redraw_in_name_order<E: From<candle_core::Error>>(
    vars: &HashMap<String, Var>,
    rng: &mut Rng,
    mut rule: impl FnMut(&str, &[usize], &Shapes, &mut Rng) -> Result<Vec<f32>, E>,
) -> Result<(), E> {
    let shapes: Shapes = vars
        .iter()
        .map(|(k, v)| (k.clone(), v.dims().to_vec()))
        .collect();
    let mut names: Vec<&String> = vars.keys().collect();
    names.sort();
    for name in names {
        let var = &vars[name];
        let dims = var.dims().to_vec();
        let values = rule(name, &dims, &shapes, rng)?;
        var.set(&Tensor::from_vec(values, dims.as_slice(), &Device::Cpu)?)?;
    }
    Ok(())
}
