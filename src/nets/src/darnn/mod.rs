//! DA-RNN (Qin et al. 2017) and NeuroSyM DA-RNN (spec §8.5): a dual-stage attention RNN over the
//! N = 2·n* series of a cluster (x and y of every member), predicting the centre's next H positions.
//!
//! - [`DarnnConfig`]: sizes and switches (input attention, alpha scaling), serialised in manifests.
//! - [`model::Darnn`]: the network, all weights shared across steps; shapes at every step in its docs.
//! - [`init`]: TensorFlow's default initialisation (Glorot-uniform kernels, zero biases, forget bias 1),
//!   drawn from the run's seeded RNG; a zero output layer for displacement models.
//! - [`encoding`]: absolute targets (the paper's) or displacements from the centre's last observed
//!   position, normalised, added to a constant-velocity or zero-motion prior.
//! - [`predictor::DarnnPredictor`]: a DA-RNN model file as a [`crate::predictor::Predictor`]: one
//!   cluster per agent of the snapshot, static objects included.

pub mod encoding;
pub mod init;
pub mod model;
pub mod predictor;

use serde::{Deserialize, Serialize};

pub use encoding::{Encoding, Prior};
pub use model::{Darnn, DarnnBatch, DarnnOutput};
pub use predictor::DarnnPredictor;

use crate::{Error, Result};

/// DA-RNN configuration (spec §8.5, §11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DarnnConfig {
    /// Members per cluster n* (N = 2·n* series).
    pub n_star: usize,
    /// Observed frames T (encoder steps).
    pub obs_len: usize,
    /// Predicted steps H (decoder rollout).
    pub pred_len: usize,
    /// Encoder hidden size m.
    pub enc_hidden: usize,
    /// Decoder hidden size p.
    pub dec_hidden: usize,
    /// Input attention on (off: the ablation, the encoder reads the raw series).
    pub input_attention: bool,
    /// NeuroSyM: scale the input-attention scores by alpha before the softmax.
    pub alpha_scaling: bool,
    /// Cluster radius, metres (used when serving).
    pub radius: f64,
    /// The static key objects the model was trained with (used when a scene brings none).
    pub static_objects: Vec<[f64; 2]>,
    /// Inputs and outputs: absolute (the paper's; model files without the field) or displacements.
    #[serde(default)]
    pub encoding: Encoding,
}

impl DarnnConfig {
    /// The spec's model: n* 27, T 5, m = p = 256, input attention on, radius 3.7 m, no objects,
    /// absolute coordinates.
    pub fn spec(pred_len: usize, alpha_scaling: bool) -> Self {
        Self {
            n_star: 27,
            obs_len: 5,
            pred_len,
            enc_hidden: 256,
            dec_hidden: 256,
            input_attention: true,
            alpha_scaling,
            radius: 3.7,
            static_objects: Vec::new(),
            encoding: Encoding::Absolute,
        }
    }

    /// Number of series N = 2·n*.
    pub fn n_series(&self) -> usize {
        2 * self.n_star
    }

    /// Checks sizes (all ≥ 1, T ≥ 2), that alpha scaling has an input attention to scale, and the
    /// encoding's scales.
    pub fn validate(&self) -> Result<()> {
        if self.n_star == 0
            || self.obs_len < 2
            || self.pred_len == 0
            || self.enc_hidden == 0
            || self.dec_hidden == 0
        {
            return Err(Error::Config(format!(
                "DA-RNN sizes must be >= 1 (T >= 2): n* {}, T {}, H {}, m {}, p {}",
                self.n_star, self.obs_len, self.pred_len, self.enc_hidden, self.dec_hidden
            )));
        }
        if self.alpha_scaling && !self.input_attention {
            return Err(Error::Config(
                "alpha scaling needs the input attention it scales".into(),
            ));
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(Error::Config(format!("radius {} must be > 0", self.radius)));
        }
        self.encoding.validate()
    }
}
