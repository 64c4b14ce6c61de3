//! SGAN's `TrajectoryGenerator` (spec §6.4), with the pooling chosen by [`Pooling`], split so that K
//! samples cost one encoder and one pooling pass.
//!
//! `encode` → `context` (pooling + `mlp_decoder_context`) depend only on the observations; `decode` runs
//! the decoder once with the K samples in the batch dimension (batch index = sample·n + agent,
//! sample-major), decoder h0 = `[ctx ; z]`, c0 = 0. With batch norm and dropout off this is exactly the
//! original's K separate generator calls, at a fraction of the cost.
//!
//! Tensor names: `encoder.*`, `pool_net.*` (SGAN pooling) or `pool_net_g.*` (NeuroSyM pooling, as in the
//! original NeuroSyM code), `mlp_decoder_context.{0,2}.*`, `decoder.*`.

use candle_core::Tensor;
use candle_nn::{Module, VarBuilder};

use super::config::{Decoding, NoiseMixType, Pooling, SganConfig, heading};
use super::decoder::Decoder;
use super::encoder::Encoder;
use super::mlp::Mlp;
use super::neurosym_pool::NeuroSymPool;
use super::pool::PoolHiddenNet;
use super::scene::SceneIndex;
use crate::{Error, Result};

/// The generator's pooling layer.
#[derive(Debug, Clone)]
enum GeneratorPool {
    PoolNet(PoolHiddenNet),
    NeuroSym(NeuroSymPool),
}

/// The SGAN / NeuroSyM-SGAN generator.
#[derive(Debug, Clone)]
pub struct Generator {
    cfg: SganConfig,
    encoder: Encoder,
    pool: Option<GeneratorPool>,
    mlp_decoder_context: Mlp,
    decoder: Decoder,
}

impl Generator {
    /// Builds the generator; with a `VarMap`-backed builder the parameters get SGAN's training init.
    pub fn new(cfg: &SganConfig, vb: VarBuilder) -> Result<Self> {
        cfg.validate()?;
        let encoder = Encoder::new(cfg.embedding_dim, cfg.encoder_h_dim_g, vb.pp("encoder"))?;
        let pool = match cfg.pooling {
            Pooling::None => None,
            Pooling::PoolNet => Some(GeneratorPool::PoolNet(PoolHiddenNet::new(
                cfg.embedding_dim,
                cfg.encoder_h_dim_g,
                cfg.pool_mlp_dim,
                cfg.bottleneck_dim,
                vb.pp("pool_net"),
            )?)),
            Pooling::NeuroSym => Some(GeneratorPool::NeuroSym(NeuroSymPool::new(
                cfg.obs_len,
                cfg.embedding_dim,
                cfg.encoder_h_dim_g,
                cfg.pool_mlp_dim,
                cfg.bottleneck_dim,
                vb.pp("pool_net_g"),
            )?)),
        };
        let mlp_decoder_context = Mlp::new(
            &[cfg.context_in_dim(), cfg.mlp_dim, cfg.context_out_dim()],
            vb.pp("mlp_decoder_context"),
        )?;
        let decoder = Decoder::new(
            cfg.pred_len,
            cfg.embedding_dim,
            cfg.decoder_h_dim_g,
            vb.pp("decoder"),
        )?;
        Ok(Self {
            cfg: cfg.clone(),
            encoder,
            pool,
            mlp_decoder_context,
            decoder,
        })
    }

    /// The configuration the generator was built with.
    pub fn config(&self) -> &SganConfig {
        &self.cfg
    }

    /// Encodes the observed displacements `(obs_len, n, 2)` into the final hidden state `(n, h_enc)`.
    pub fn encode(&self, obs_rel: &Tensor) -> Result<Tensor> {
        self.check_time("obs_rel", obs_rel, self.cfg.obs_len)?;
        self.encoder.forward(obs_rel)
    }

    /// The pooling output `(n, bottleneck)`, or `None` without pooling.
    ///
    /// `obs_traj` `(obs_len, n, 2)` are the absolute observed positions (SGAN pooling reads the last step);
    /// `weights` `(Σ P², obs_len)` in pair-row order are required by NeuroSyM pooling and ignored otherwise.
    pub fn pool(
        &self,
        final_h: &Tensor,
        obs_traj: &Tensor,
        scenes: &SceneIndex,
        weights: Option<&Tensor>,
    ) -> Result<Option<Tensor>> {
        self.check_time("obs_traj", obs_traj, self.cfg.obs_len)?;
        match &self.pool {
            None => Ok(None),
            Some(GeneratorPool::PoolNet(pool)) => {
                // (obs_len, n, 2) -> (n, 2)
                let last_pos = obs_traj.get(self.cfg.obs_len - 1)?;
                Ok(Some(pool.forward(final_h, &last_pos, scenes)?))
            }
            Some(GeneratorPool::NeuroSym(pool)) => {
                let weights = weights.ok_or_else(|| {
                    Error::Input("NeuroSyM pooling needs the (Σ P², obs_len) pair weights".into())
                })?;
                Ok(Some(pool.forward(final_h, obs_traj, weights, scenes)?))
            }
        }
    }

    /// Pooling followed by `mlp_decoder_context`: `(n, h_enc) -> (n, h_dec − noise_dim)`.
    ///
    /// See [`Generator::pool`] for `obs_traj` and `weights`.
    pub fn context(
        &self,
        final_h: &Tensor,
        obs_traj: &Tensor,
        scenes: &SceneIndex,
        weights: Option<&Tensor>,
    ) -> Result<Tensor> {
        let input = match self.pool(final_h, obs_traj, scenes, weights)? {
            None => final_h.clone(),
            // (n, h_enc) ++ (n, bottleneck) -> (n, h_enc + bottleneck)
            Some(pool_h) => Tensor::cat(&[final_h, &pool_h], 1)?,
        };
        // (n, context_in) -> (n, h_dec − noise_dim)
        Ok(self.mlp_decoder_context.forward(&input)?)
    }

    /// The decoder's initial hidden state for K samples: `[ctx ; z]`, `(k·n, h_dec)`, sample-major.
    ///
    /// `noise` is `(k, S, noise_dim)` for global noise (one z per scene per sample) or `(k, n, noise_dim)`
    /// for per-agent noise; `last_rel` `(n, 2)` the last observed displacements, which scale each
    /// agent's z when the config gates the noise by speed ([`SganConfig::noise_gate`]).
    pub fn decoder_h0(
        &self,
        ctx: &Tensor,
        noise: &Tensor,
        scenes: &SceneIndex,
        last_rel: &Tensor,
    ) -> Result<Tensor> {
        let n = scenes.num_agents();
        let c = self.cfg.context_out_dim();
        if ctx.dims() != [n, c] {
            return Err(Error::Input(format!(
                "ctx must be ({n}, {c}), got {:?}",
                ctx.dims()
            )));
        }
        let (k, groups, d) = noise.dims3()?;
        let expected = match self.cfg.noise_mix_type {
            NoiseMixType::Global => scenes.num_scenes(),
            NoiseMixType::Ped => n,
        };
        if groups != expected || d != self.cfg.noise_dim || k == 0 {
            return Err(Error::Input(format!(
                "noise must be (k > 0, {expected}, {}), got {:?}",
                self.cfg.noise_dim,
                noise.dims()
            )));
        }
        let z = match self.cfg.noise_mix_type {
            // (k, S, d) -> (k, n, d)
            NoiseMixType::Global => noise.index_select(scenes.agent_scene(), 1)?,
            NoiseMixType::Ped => noise.clone(),
        };
        let z = match self.noise_gates(last_rel)? {
            // (k, n, d) * (1, n, 1)
            Some(g) => z.broadcast_mul(&g.reshape((1, n, 1))?)?,
            None => z,
        };
        // (n, c) -> (k, n, c)
        let ctx = ctx.unsqueeze(0)?.broadcast_as((k, n, c))?;
        // (k, n, c) ++ (k, n, d) -> (k, n, h_dec) -> (k·n, h_dec)
        Ok(Tensor::cat(&[&ctx, &z], 2)?.reshape((k * n, c + d))?)
    }

    /// Each agent's noise factor `(n,)` from its last observed displacement `(n, 2)`, or `None`
    /// when the config does not gate the noise.
    fn noise_gates(&self, last_rel: &Tensor) -> Result<Option<Tensor>> {
        let g = f64::from(self.cfg.noise_gate_speed);
        if g <= 0.0 {
            return Ok(None);
        }
        let speed = last_rel.sqr()?.sum(1)?.sqrt()?;
        Ok(Some(speed.affine(1.0 / g, 0.0)?.clamp(0f32, 1f32)?))
    }

    /// Decodes K samples at once: `ctx` `(n, h_dec − noise_dim)`, `noise` as in [`Generator::decoder_h0`],
    /// `last_rel` `(n, 2)` the last observed displacement; returns displacements `(pred_len, k·n, 2)`,
    /// batch index = sample·n + agent.
    ///
    /// The decoder runs once with batch k·n. The last observed *position* is not needed here (it would
    /// only be with `pool_every_timestep`); use [`relative_to_abs`] for absolute positions.
    pub fn decode(
        &self,
        ctx: &Tensor,
        noise: &Tensor,
        scenes: &SceneIndex,
        last_rel: &Tensor,
    ) -> Result<Tensor> {
        let h0 = self.decoder_h0(ctx, noise, scenes, last_rel)?;
        let k = noise.dim(0)?;
        // (n, 2) -> (k·n, 2), sample-major
        let last_rel = last_rel.repeat((k, 1))?;
        // (k·n, h_dec), (k·n, 2) -> (pred_len, k·n, 2)
        self.decode_rows(&h0, &last_rel)
    }

    /// Runs the decoder on caller-built rows: `h0` `(m, h_dec)` (context and noise already joined,
    /// e.g. rows of several jobs with different sample counts) and the last observed displacement of
    /// each row `(m, 2)`; returns displacements `(pred_len, m, 2)`.
    pub fn decode_rows(&self, h0: &Tensor, last_rel: &Tensor) -> Result<Tensor> {
        let out = self.decoder.forward(h0, last_rel)?;
        match self.cfg.decoding {
            Decoding::Absolute => Ok(out),
            Decoding::CvResidual => cv_residual_rows(&out, last_rel),
        }
    }

    /// encode → context → decode: observed absolute positions and displacements `(obs_len, n, 2)`, NeuroSyM
    /// weights if needed, noise `(k, S or n, noise_dim)`; returns displacements `(pred_len, k·n, 2)`.
    pub fn forward(
        &self,
        obs_traj: &Tensor,
        obs_rel: &Tensor,
        scenes: &SceneIndex,
        weights: Option<&Tensor>,
        noise: &Tensor,
    ) -> Result<Tensor> {
        // (obs_len, n, 2) -> (n, h_enc)
        let final_h = self.encode(obs_rel)?;
        // (n, h_enc) -> (n, h_dec − noise_dim)
        let ctx = self.context(&final_h, obs_traj, scenes, weights)?;
        // (obs_len, n, 2) -> (n, 2)
        let last_rel = obs_rel.get(self.cfg.obs_len - 1)?;
        // -> (pred_len, k·n, 2)
        self.decode(&ctx, noise, scenes, &last_rel)
    }

    fn check_time(&self, name: &str, t: &Tensor, len: usize) -> Result<()> {
        match t.dims() {
            [tl, _, 2] if *tl == len => Ok(()),
            d => Err(Error::Input(format!(
                "{name} must be ({len}, n, 2), got {d:?}"
            ))),
        }
    }
}

/// [`Decoding::CvResidual`] on decoder outputs `r` `(T, m, 2)` with each row's last observed
/// displacement `v` `(m, 2)`: `v + R(v) r_t` (the rotation has no gradient: it depends on the
/// observations only).
fn cv_residual_rows(r: &Tensor, v: &Tensor) -> Result<Tensor> {
    let m = v.dim(0)?;
    let vs = v.to_dtype(candle_core::DType::F32)?.to_vec2::<f32>()?;
    let (mut cos, mut sin) = (Vec::with_capacity(m), Vec::with_capacity(m));
    for row in &vs {
        let (c, s) = heading([row[0], row[1]]);
        cos.push(c);
        sin.push(s);
    }
    let dev = r.device();
    // (m,) -> (1, m, 1)
    let cos = Tensor::from_vec(cos, (1, m, 1), dev)?;
    let sin = Tensor::from_vec(sin, (1, m, 1), dev)?;
    let (rx, ry) = (r.narrow(2, 0, 1)?, r.narrow(2, 1, 1)?);
    // (T, m, 1) each
    let dx = (rx.broadcast_mul(&cos)? - ry.broadcast_mul(&sin)?)?;
    let dy = (rx.broadcast_mul(&sin)? + ry.broadcast_mul(&cos)?)?;
    // (T, m, 2) + (1, m, 2)
    Ok(Tensor::cat(&[&dx, &dy], 2)?.broadcast_add(&v.unsqueeze(0)?)?)
}

/// Displacements to positions: `start_pos + cumsum_t(rel)`.
///
/// `rel` is `(T, m, 2)` and `start_pos` `(n, 2)` with `m = k·n` (sample-major; `k = 1` is SGAN's
/// `relative_to_abs`); `start_pos` is repeated for each sample. Returns `(T, m, 2)`.
pub fn relative_to_abs(rel: &Tensor, start_pos: &Tensor) -> Result<Tensor> {
    let (_, m, _) = rel.dims3()?;
    let (n, _) = start_pos.dims2()?;
    if n == 0 || m % n != 0 {
        return Err(Error::Input(format!(
            "rel has {m} trajectories, not a multiple of the {n} start positions"
        )));
    }
    // (n, 2) -> (k·n, 2)
    let start = start_pos.repeat((m / n, 1))?;
    // (T, m, 2) -> (T, m, 2)
    Ok(rel.cumsum(0)?.broadcast_add(&start)?)
}
