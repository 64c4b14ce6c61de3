//! Hyper-parameters of the SGAN family (`SganConfig`), with SGAN-20VP-20 as the default.
//!
//! Field names follow SGAN's `train.py` arguments, so a released checkpoint's `args` map onto it
//! ([`SganConfig::from_sgan_args`]).

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Which pooling the generator applies between the encoder and the decoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Pooling {
    /// No pooling (SGAN-20V-20): the decoder context sees only the agent's own encoding.
    #[serde(rename = "none")]
    None,
    /// SGAN's `PoolHiddenNet` on the last observed positions (SGAN-20VP-20).
    #[default]
    #[serde(rename = "pool_net")]
    PoolNet,
    /// NeuroSyM pooling (spec §5.2): relative positions at every observed step, weighted per step.
    #[serde(rename = "neurosym")]
    NeuroSym,
}

/// Distribution of the generator noise z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum NoiseType {
    /// z ~ N(0, I).
    #[default]
    #[serde(rename = "gaussian")]
    Gaussian,
    /// z ~ U(−1, 1).
    #[serde(rename = "uniform")]
    Uniform,
}

/// How a forecast's noise vectors z are drawn (serving and evaluation; training always draws
/// independent normals).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum NoiseDraws {
    /// Independent normal vectors from the job's seeded generator (SGAN).
    #[default]
    #[serde(rename = "iid")]
    Iid,
    /// A randomised quasi-Monte Carlo set: sample `k` is point `k` of an Owen-scrambled Sobol
    /// sequence seeded by the job's seed, mapped to normals with Box–Muller on pairs of
    /// dimensions. Every draw is still N(0, I), but the K draws of one forecast cover the noise
    /// space evenly instead of by chance (`super::sobol`).
    #[serde(rename = "sobol")]
    Sobol,
}

impl NoiseDraws {
    /// `skip_serializing_if`: [`NoiseDraws::Iid`] is left out of written configs, so files from
    /// before the field stay byte-identical.
    pub fn is_iid(&self) -> bool {
        *self == NoiseDraws::Iid
    }
}

/// How noise vectors are shared between agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum NoiseMixType {
    /// One z per scene (window), shared by all its agents (all released models).
    #[default]
    #[serde(rename = "global")]
    Global,
    /// One z per agent.
    #[serde(rename = "ped")]
    Ped,
}

/// Input of the discriminator's classifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum DiscriminatorType {
    /// The encoder's final state only.
    #[serde(rename = "local")]
    Local,
    /// `PoolHiddenNet` over the scene on the encoder states, positions at the first step (SGAN-20VP-20).
    #[default]
    #[serde(rename = "global")]
    Global,
}

/// What the decoder's output means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Decoding {
    /// SGAN: `hidden2pos` gives each step's displacement in world coordinates.
    #[default]
    #[serde(rename = "absolute")]
    Absolute,
    /// A residual on top of constant velocity, in the agent's heading frame: the displacement of
    /// every step is `v + R(v) r_t`, `v` the last observed displacement, `R(v)` the rotation that
    /// takes the x axis onto `v` (the identity when `|v|` < [`HEADING_MIN_SPEED`]), `r_t` the
    /// `hidden2pos` output (also what the decoder feeds back). With `hidden2pos` at zero the model
    /// is exactly constant velocity, and a standing agent stays put.
    #[serde(rename = "cv_residual")]
    CvResidual,
}

/// Below this displacement per step (metres) an agent has no heading: its residual frame is the
/// world frame.
pub const HEADING_MIN_SPEED: f32 = 1e-4;

/// The displacement of one step under [`Decoding::CvResidual`]: `v + R(v) r`.
#[inline]
pub fn cv_residual(v: [f32; 2], r: [f32; 2]) -> [f32; 2] {
    let (c, s) = heading(v);
    [v[0] + c * r[0] - s * r[1], v[1] + s * r[0] + c * r[1]]
}

/// The factor of an agent's z for its last observed displacement `v` under a speed gate `g`
/// (m per step): `min(1, |v| / g)`, or exactly 1 when `g` ≤ 0 (no gate).
#[inline]
pub fn noise_gate(g: f32, v: [f32; 2]) -> f32 {
    if g > 0.0 {
        (v[0].hypot(v[1]) / g).min(1.0)
    } else {
        1.0
    }
}

/// `(cos, sin)` of the heading of displacement `v` (`(1, 0)` below [`HEADING_MIN_SPEED`]).
#[inline]
pub fn heading(v: [f32; 2]) -> (f32, f32) {
    let norm = v[0].hypot(v[1]);
    if norm < HEADING_MIN_SPEED {
        (1.0, 0.0)
    } else {
        (v[0] / norm, v[1] / norm)
    }
}

/// Hyper-parameters of the SGAN generator and discriminator.
///
/// `Default` is SGAN-20VP-20 (pred_len 12); [`SganConfig::sgan_20v_20`] and [`SganConfig::neurosym`]
/// give the other two models. Missing fields in a serialised config take the default's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SganConfig {
    /// Observed steps (8).
    pub obs_len: usize,
    /// Predicted steps (8 or 12).
    pub pred_len: usize,
    /// Width of every `spatial_embedding` (2 → 16).
    pub embedding_dim: usize,
    /// Generator encoder LSTM hidden size (32).
    pub encoder_h_dim_g: usize,
    /// Generator decoder LSTM hidden size (32).
    pub decoder_h_dim_g: usize,
    /// Hidden width of `mlp_decoder_context` and of the discriminator's classifier (64).
    pub mlp_dim: usize,
    /// Size of z (8). Must be > 0 and < `decoder_h_dim_g`.
    pub noise_dim: usize,
    /// Distribution of z.
    pub noise_type: NoiseType,
    /// One z per scene or per agent.
    pub noise_mix_type: NoiseMixType,
    /// Generator pooling.
    pub pooling: Pooling,
    /// Output size of the generator's pooling (8).
    pub bottleneck_dim: usize,
    /// Hidden width of every `mlp_pre_pool` (512, hard-coded in SGAN).
    pub pool_mlp_dim: usize,
    /// Discriminator encoder LSTM hidden size (48); also its pooling's output size.
    pub encoder_h_dim_d: usize,
    /// Discriminator classifier input.
    pub d_type: DiscriminatorType,
    /// What the decoder's output means (SGAN: absolute displacements).
    pub decoding: Decoding,
    /// Standard deviation of z when the model samples forecasts (serving and evaluation): a
    /// sampling temperature, 1 unless chosen on the val split after training
    /// (`neurosym-train tune-noise`). Training always draws z ~ N(0, 1).
    pub noise_std: f32,
    /// How the sampled z are drawn (independent, or a scrambled Sobol set); like `noise_std`, a
    /// choice made on val after training (`neurosym-train tune-noise --draws`).
    #[serde(skip_serializing_if = "NoiseDraws::is_iid")]
    pub noise_draws: NoiseDraws,
    /// Speed-gated noise (0 = off, SGAN): each agent's z is scaled by `min(1, |v| / g)`, `v` its
    /// last observed displacement (m per step), `g` this value, in training, serving and
    /// evaluation alike; so an agent standing still gets (nearly) the same forecast in every
    /// sample. See [`SganConfig::noise_gate`].
    #[serde(skip_serializing_if = "is_zero")]
    pub noise_gate_speed: f32,
}

/// `skip_serializing_if` for the fields whose 0 means "off" (old files stay as they were).
fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

impl Default for SganConfig {
    fn default() -> Self {
        Self::sgan_20vp_20()
    }
}

impl SganConfig {
    /// SGAN-20VP-20 (`sgan-p-models`): pool_net, global noise, global discriminator, pred_len 12.
    pub fn sgan_20vp_20() -> Self {
        Self {
            obs_len: 8,
            pred_len: 12,
            embedding_dim: 16,
            encoder_h_dim_g: 32,
            decoder_h_dim_g: 32,
            mlp_dim: 64,
            noise_dim: 8,
            noise_type: NoiseType::Gaussian,
            noise_mix_type: NoiseMixType::Global,
            pooling: Pooling::PoolNet,
            bottleneck_dim: 8,
            pool_mlp_dim: 512,
            encoder_h_dim_d: 48,
            d_type: DiscriminatorType::Global,
            decoding: Decoding::Absolute,
            noise_std: 1.0,
            noise_draws: NoiseDraws::Iid,
            noise_gate_speed: 0.0,
        }
    }

    /// SGAN-20V-20 (`sgan-models`): as SGAN-20VP-20 without pooling in the generator.
    pub fn sgan_20v_20() -> Self {
        Self {
            pooling: Pooling::None,
            ..Self::sgan_20vp_20()
        }
    }

    /// NeuroSyM-SGAN (spec §5): as SGAN-20VP-20 with NeuroSyM pooling in the generator.
    pub fn neurosym() -> Self {
        Self {
            pooling: Pooling::NeuroSym,
            ..Self::sgan_20vp_20()
        }
    }

    /// Returns a copy with another prediction horizon.
    pub fn with_pred_len(mut self, pred_len: usize) -> Self {
        self.pred_len = pred_len;
        self
    }

    /// The factor of an agent's z for its last observed displacement `v`: `min(1, |v| / g)` with
    /// `g` = [`SganConfig::noise_gate_speed`], or 1 when the gate is off.
    #[inline]
    pub fn noise_gate(&self, v: [f32; 2]) -> f32 {
        noise_gate(self.noise_gate_speed, v)
    }

    /// Observed plus predicted steps (the discriminator's sequence length).
    pub fn seq_len(&self) -> usize {
        self.obs_len + self.pred_len
    }

    /// Input width of `mlp_decoder_context`: h_enc, plus the bottleneck when the generator pools.
    pub fn context_in_dim(&self) -> usize {
        match self.pooling {
            Pooling::None => self.encoder_h_dim_g,
            Pooling::PoolNet | Pooling::NeuroSym => self.encoder_h_dim_g + self.bottleneck_dim,
        }
    }

    /// Output width of `mlp_decoder_context`: h_dec − noise_dim (24).
    pub fn context_out_dim(&self) -> usize {
        self.decoder_h_dim_g.saturating_sub(self.noise_dim)
    }

    /// Checks the sizes the implementation relies on.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("obs_len", self.obs_len),
            ("pred_len", self.pred_len),
            ("embedding_dim", self.embedding_dim),
            ("encoder_h_dim_g", self.encoder_h_dim_g),
            ("decoder_h_dim_g", self.decoder_h_dim_g),
            ("mlp_dim", self.mlp_dim),
            ("bottleneck_dim", self.bottleneck_dim),
            ("pool_mlp_dim", self.pool_mlp_dim),
            ("encoder_h_dim_d", self.encoder_h_dim_d),
        ];
        if let Some((name, _)) = positive.iter().find(|(_, v)| *v == 0) {
            return Err(Error::Config(format!("{name} must be > 0")));
        }
        if self.noise_dim == 0 {
            return Err(Error::Config(
                "noise_dim must be > 0 (the noise-free SGAN variant is not implemented)".into(),
            ));
        }
        if !(self.noise_std.is_finite() && self.noise_std > 0.0) {
            return Err(Error::Config(format!(
                "noise_std must be finite and > 0, not {}",
                self.noise_std
            )));
        }
        if !(self.noise_gate_speed.is_finite() && self.noise_gate_speed >= 0.0) {
            return Err(Error::Config(format!(
                "noise_gate_speed must be finite and >= 0, not {}",
                self.noise_gate_speed
            )));
        }
        if self.noise_dim >= self.decoder_h_dim_g {
            return Err(Error::Config(format!(
                "noise_dim ({}) must be smaller than decoder_h_dim_g ({})",
                self.noise_dim, self.decoder_h_dim_g
            )));
        }
        Ok(())
    }

    /// Builds the config from a released checkpoint's `args` (SGAN's `train.py` arguments as JSON).
    ///
    /// Unsupported settings (`pool_every_timestep`, `batch_norm`, `dropout` > 0, `num_layers` ≠ 1,
    /// `pooling_type = spool`) are rejected. Missing keys keep the SGAN-20VP-20 value.
    pub fn from_sgan_args(args: &serde_json::Value) -> Result<Self> {
        let mut cfg = Self::sgan_20vp_20();
        let int = |key: &str, into: &mut usize| -> Result<()> {
            if let Some(v) = args.get(key) {
                let n = v
                    .as_u64()
                    .ok_or_else(|| Error::Config(format!("args.{key} is not an integer: {v}")))?;
                *into = n as usize;
            }
            Ok(())
        };
        int("obs_len", &mut cfg.obs_len)?;
        int("pred_len", &mut cfg.pred_len)?;
        int("embedding_dim", &mut cfg.embedding_dim)?;
        int("encoder_h_dim_g", &mut cfg.encoder_h_dim_g)?;
        int("decoder_h_dim_g", &mut cfg.decoder_h_dim_g)?;
        int("mlp_dim", &mut cfg.mlp_dim)?;
        int("bottleneck_dim", &mut cfg.bottleneck_dim)?;
        int("encoder_h_dim_d", &mut cfg.encoder_h_dim_d)?;
        match args.get("noise_dim") {
            None | Some(serde_json::Value::Null) => {}
            Some(v) => {
                let first = v.as_array().and_then(|a| a.first()).unwrap_or(v);
                cfg.noise_dim = first.as_u64().ok_or_else(|| {
                    Error::Config(format!(
                        "args.noise_dim is not an integer or [integer]: {v}"
                    ))
                })? as usize;
            }
        }
        let noise_types = [
            ("gaussian", NoiseType::Gaussian),
            ("uniform", NoiseType::Uniform),
        ];
        choice(args, "noise_type", &noise_types, &mut cfg.noise_type)?;
        let mix_types = [("global", NoiseMixType::Global), ("ped", NoiseMixType::Ped)];
        choice(args, "noise_mix_type", &mix_types, &mut cfg.noise_mix_type)?;
        match args.get("pooling_type") {
            None => {}
            Some(serde_json::Value::Null) => cfg.pooling = Pooling::None,
            Some(v) => {
                cfg.pooling = match v.as_str() {
                    Some("none") => Pooling::None,
                    Some("pool_net") => Pooling::PoolNet,
                    Some("neurosym") => Pooling::NeuroSym,
                    _ => return Err(Error::Config(format!("unsupported pooling_type {v}"))),
                };
            }
        }
        let d_types = [
            ("local", DiscriminatorType::Local),
            ("global", DiscriminatorType::Global),
        ];
        choice(args, "d_type", &d_types, &mut cfg.d_type)?;
        let truthy = |key: &str| match args.get(key) {
            Some(serde_json::Value::Bool(b)) => *b,
            Some(serde_json::Value::Number(n)) => n.as_f64().is_some_and(|x| x != 0.0),
            _ => false,
        };
        for key in ["pool_every_timestep", "batch_norm", "dropout"] {
            if truthy(key) {
                return Err(Error::Config(format!("args.{key} is set; not supported")));
            }
        }
        if let Some(n) = args.get("num_layers").and_then(|v| v.as_u64())
            && n != 1
        {
            return Err(Error::Config(format!(
                "num_layers = {n}; only 1 is supported"
            )));
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Sets `into` to the value `choices` names by the string `args[key]`; an absent key (or one that
/// is not a string) keeps it, a name not in `choices` is an error.
fn choice<T: Copy>(
    args: &serde_json::Value,
    key: &str,
    choices: &[(&str, T)],
    into: &mut T,
) -> Result<()> {
    let Some(name) = args.get(key).and_then(|v| v.as_str()) else {
        return Ok(());
    };
    *into = choices
        .iter()
        .find(|&&(n, _)| n == name)
        .map(|&(_, value)| value)
        .ok_or_else(|| Error::Config(format!("unknown {key} {name:?}")))?;
    Ok(())
}
