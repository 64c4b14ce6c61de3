//! TensorFlow's default initialisation of the original model (spec §8.3, §8.5), drawn from the
//! run's seeded [`Rng`] so a training run is reproducible:
//!
//! - Dense kernels (`*.weight`, shape (out, in)): Glorot uniform, U(±√(6 / (in + out))).
//! - Dense biases (`*.bias`): 0.
//! - LSTM (`weight_ih_l0` (4h, in), `weight_hh_l0` (4h, h)): TF's `LSTMCell` has one kernel
//!   (in + h, 4h), Glorot uniform over that shape, i.e. U(±√(6 / (in + h + 4h))) for both parts.
//! - LSTM biases: 0, except the forget block (rows h..2h, gate order i, f, g, o) of `bias_ih_l0`,
//!   which starts at 1. TF adds `forget_bias = 1` as a constant inside the cell; here it is the
//!   initial value of a trainable bias (the same function at initialisation).
//!
//! Variables are drawn in name order.
//!
//! A displacement model ([`super::Encoding::Displacement`]) then sets its output layer
//! (`dec.head.v.*`) to 0 ([`zero_output_layer`]): its forecast starts as exactly the prior.

use candle_core::Tensor;
use candle_nn::VarMap;
use neurosym_core::rng::Rng;

use crate::init::redraw_in_name_order;
use crate::{Error, Result};

/// Re-draws every variable of `varmap` with the rules above.
pub fn tf_init(varmap: &VarMap, rng: &mut Rng) -> Result<()> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| Error::Config("varmap lock poisoned".into()))?;
    redraw_in_name_order(&data, rng, |name, dims, shapes, rng| {
        let n: usize = dims.iter().product();
        let uniform = |rng: &mut Rng, limit: f64| -> Vec<f32> {
            (0..n).map(|_| rng.uniform(-limit, limit) as f32).collect()
        };
        Ok(
            if name.ends_with("weight_ih_l0") || name.ends_with("weight_hh_l0") {
                let prefix = &name[..name.len() - "weight_ih_l0".len()];
                let ih = shapes
                    .get(&format!("{prefix}weight_ih_l0"))
                    .ok_or_else(|| Error::Config(format!("{name} without weight_ih_l0")))?;
                let h = dims[0] / 4;
                let limit = (6.0 / (ih[1] + h + 4 * h) as f64).sqrt();
                uniform(rng, limit)
            } else if name.ends_with("bias_ih_l0") {
                let h = dims[0] / 4;
                (0..n)
                    .map(|i| if (h..2 * h).contains(&i) { 1.0 } else { 0.0 })
                    .collect()
            } else if name.ends_with("bias_hh_l0") || name.ends_with(".bias") {
                vec![0.0; n]
            } else if name.ends_with(".weight") && dims.len() == 2 {
                let limit = (6.0 / (dims[0] + dims[1]) as f64).sqrt();
                uniform(rng, limit)
            } else {
                return Err(Error::Config(format!("no init rule for variable {name}")));
            },
        )
    })
}

/// The output layer's variables.
const OUTPUT_LAYER: [&str; 2] = ["dec.head.v.weight", "dec.head.v.bias"];

/// Sets the output layer (`dec.head.v.weight`, `dec.head.v.bias`) to 0, so that the network's
/// output is exactly its prior.
pub fn zero_output_layer(varmap: &VarMap) -> Result<()> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| Error::Config("varmap lock poisoned".into()))?;
    for name in OUTPUT_LAYER {
        let var = data
            .get(name)
            .ok_or_else(|| Error::Config(format!("no variable {name}")))?;
        var.set(&Tensor::zeros_like(var.as_tensor())?)?;
    }
    Ok(())
}
