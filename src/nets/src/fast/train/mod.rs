//! The generator's training step on the fast path: the variety loss (best of K per scene, spec
//! §6.6) and its exact gradient, with hand-written backward passes on the fast kernels.
//!
//! One step, as the candle trainer's `g_losses` computes it:
//! 1. the encoder over all agents, keeping its states ([`tape::LstmTape`]);
//! 2. pooling, context and the decoder for all K samples without a graph (the serving forward,
//!    `FastSgan::forward_encoded`, recording the pooling's maximal pairs);
//! 3. per scene the first sample with the least summed squared displacement error (the winner),
//!    and with a per-agent term ([`LossWeights::agent`]) each agent's own winner too;
//! 4. the winners' decoder again with its states kept (one row per agent and winner), then the
//!    backward: decoder, context MLP, pooling (only through the maximal pairs), encoder.
//!
//! The decoder has no pooling (SGAN's `pool_every_timestep` is off), so an agent's future under
//! one noise depends on the other agents only through its context: decoding an agent alone with
//! its own winner's noise is exact.
//!
//! The gradient is the variety loss's only (no adversarial term): the discriminator is left to
//! the caller. Parameters and gradients use the generator's PyTorch names, so the caller's
//! optimiser and checkpoints are those of the candle path; `tests/fast_train.rs` checks the
//! gradients against candle's autograd.

mod params;
mod pool;
mod reference;
mod tape;
mod winners;

use std::collections::HashMap;

use candle_core::{Device, Tensor};
use neurosym_core::window::SceneWindow;

use self::params::Params;
use self::pool::{PoolInput, PoolScratch};
use self::tape::{LstmTape, buf, linear, linear_backward, relu_backward};
pub use self::winners::LossWeights;
use self::winners::{Row, pick_winners};
use super::forward::{BatchInput, FastScratch, FastSgan, PoolRecord};
use super::weights::FastWeights;
use crate::sgan::SganConfig;
use crate::sgan::config::{Decoding, heading};
use crate::{Error, Result};

/// One training batch, flattened (f32, time-major).
#[derive(Debug, Clone, Copy)]
pub struct TrainBatch<'a> {
    /// Agents of each scene (each ≥ 1).
    pub sizes: &'a [usize],
    /// Observed positions `(obs_len, n, 2)`.
    pub obs_abs: &'a [f32],
    /// Observed displacements `(obs_len, n, 2)` (0 at t = 0).
    pub obs_rel: &'a [f32],
    /// NeuroSyM pair weights `(Σ P², obs_len)`; empty for the other poolings.
    pub pair_weights: &'a [f32],
    /// True future displacements `(pred_len, n, 2)`.
    pub pred_rel: &'a [f32],
    /// Noise `(S, K, noise_dim)`: scene-major, one vector per scene and sample.
    pub noise: &'a [f32],
    /// Samples K of the variety loss.
    pub samples: usize,
}

/// Owned buffers behind a [`TrainBatch`] (what callers fill and reuse).
#[derive(Debug, Clone, Default)]
pub struct TrainBuffers {
    /// Agents of each scene.
    pub sizes: Vec<usize>,
    /// Observed positions `(obs_len, n, 2)`.
    pub obs_abs: Vec<f32>,
    /// Observed displacements `(obs_len, n, 2)`.
    pub obs_rel: Vec<f32>,
    /// NeuroSyM pair weights `(Σ P², obs_len)`, or empty.
    pub pair_weights: Vec<f32>,
    /// True future displacements `(pred_len, n, 2)`.
    pub pred_rel: Vec<f32>,
    /// Noise `(S, K, noise_dim)`.
    pub noise: Vec<f32>,
}

impl TrainBuffers {
    /// Positions and displacements of `windows` (each `obs_len + pred_len` frames), f64 cast to
    /// f32; weights and noise are left empty for the caller.
    pub fn from_windows(windows: &[&SceneWindow], obs_len: usize, pred_len: usize) -> Self {
        let sizes: Vec<usize> = windows.iter().map(|w| w.num_agents()).collect();
        let n: usize = sizes.iter().sum();
        let mut b = Self {
            obs_abs: vec![0.0; obs_len * n * 2],
            obs_rel: vec![0.0; obs_len * n * 2],
            pred_rel: vec![0.0; pred_len * n * 2],
            sizes,
            ..Self::default()
        };
        let mut off = 0;
        for w in windows {
            for a in 0..w.num_agents() {
                for t in 0..obs_len + pred_len {
                    let (p, r) = (w.pos(t, a), w.rel(t, a));
                    let r = [r[0] as f32, r[1] as f32];
                    if t < obs_len {
                        let at = (t * n + off + a) * 2;
                        b.obs_abs[at..at + 2].copy_from_slice(&[p[0] as f32, p[1] as f32]);
                        b.obs_rel[at..at + 2].copy_from_slice(&r);
                    } else {
                        let at = ((t - obs_len) * n + off + a) * 2;
                        b.pred_rel[at..at + 2].copy_from_slice(&r);
                    }
                }
            }
            off += w.num_agents();
        }
        b
    }

    /// The batch these buffers hold, with `samples` samples per scene.
    pub fn batch(&self, samples: usize) -> TrainBatch<'_> {
        TrainBatch {
            sizes: &self.sizes,
            obs_abs: &self.obs_abs,
            obs_rel: &self.obs_rel,
            pair_weights: &self.pair_weights,
            pred_rel: &self.pred_rel,
            noise: &self.noise,
            samples,
        }
    }
}

/// What one step measured.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// `l2_weight` × (variety loss + agent weight × per-agent variety loss), the value of
    /// candle's `variety_loss` and `agent_variety_loss`.
    pub l2: f64,
    /// The winning sample of each scene.
    pub winners: Vec<usize>,
    /// Distinct (ego, neighbour) pairs the pooling backward went through.
    pub pool_pairs: usize,
}

/// The training step with its reusable buffers and the last step's gradients.
#[derive(Debug, Default)]
pub struct FastGeneratorStep {
    /// The last step's gradients and the configuration they were computed for.
    grads: Option<(Params, SganConfig)>,
    fwd: FastScratch,
    record: PoolRecord,
    enc: LstmTape,
    dec: LstmTape,
    pool: PoolScratch,
    b: Buffers,
}

/// Per-step buffers.
#[derive(Debug, Default)]
struct Buffers {
    samples: Vec<usize>,
    /// The decoder rows of the winners' decode.
    rows: Vec<Row>,
    /// Each row's last observed displacement `(rows, 2)`.
    last: Vec<f32>,
    h0: Vec<f32>,
    out: Vec<f32>,
    dout: Vec<f32>,
    dh: Vec<f32>,
    dc: Vec<f32>,
    dx: Vec<f32>,
    dx_next: Vec<f32>,
    dctx: Vec<f32>,
    dmid: Vec<f32>,
    dctx_in: Vec<f32>,
    d_enc_h: Vec<f32>,
    dpool: Vec<f32>,
    loss_sk: Vec<f64>,
}

impl FastGeneratorStep {
    /// A step with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs one step of the generator `cfg` with parameters `tensors` (PyTorch names) on
    /// `batch`; the gradients of the loss `weights` define are then in
    /// [`FastGeneratorStep::gradients`].
    pub fn step(
        &mut self,
        cfg: &SganConfig,
        tensors: &HashMap<String, Tensor>,
        batch: &TrainBatch<'_>,
        weights: LossWeights,
    ) -> Result<StepOutput> {
        let p = Params::load(cfg, tensors)?;
        let model = FastSgan {
            w: FastWeights::from_tensors(cfg, tensors).map_err(|e| Error::Config(e.to_string()))?,
        };
        let (s, k) = (batch.sizes.len(), batch.samples);
        let mut samples = std::mem::take(&mut self.b.samples);
        samples.clear();
        samples.resize(s, k);
        let input = BatchInput {
            sizes: batch.sizes,
            samples: &samples,
            obs_abs: batch.obs_abs,
            obs_rel: batch.obs_rel,
            pair_weights: batch.pair_weights,
            noise: batch.noise,
            steps: cfg.pred_len,
        };
        let dims = model.check_input(&input)?;
        let n = dims.n;
        if batch.pred_rel.len() != cfg.pred_len * n * 2 {
            return Err(Error::Input(format!(
                "fast step: pred_rel has {} values, expected {}",
                batch.pred_rel.len(),
                cfg.pred_len * n * 2
            )));
        }
        self.encode(&p, cfg, batch, n);
        buf(&mut self.fwd.enc_h, n * p.enc.h)
            .copy_from_slice(self.enc.h(&p.enc, Some(cfg.obs_len - 1)));
        let all = model.forward_encoded(&input, dims, &mut self.fwd, &mut self.record);
        let (winners, l2) = pick_winners(
            all,
            batch,
            cfg.pred_len,
            weights,
            &mut self.b.loss_sk,
            &mut self.b.rows,
        );
        self.b.samples = samples;
        // The last step's gradient buffers, zeroed, when they fit this configuration.
        let mut g = match self.grads.take() {
            Some((mut g, was)) if was == *cfg => {
                g.visit_mut(|v| v.fill(0.0));
                g
            }
            _ => p.zeros(),
        };
        self.decode_winners(&p, cfg, batch, n);
        self.backward(&p, cfg, batch, n, &mut g);
        let mut pairs: Vec<(u32, u32)> = self.record.active.iter().map(|a| (a.0, a.1)).collect();
        pairs.dedup();
        self.grads = Some((g, cfg.clone()));
        Ok(StepOutput {
            l2,
            winners,
            pool_pairs: pairs.len(),
        })
    }

    /// The last step's gradients as tensors under the parameters' names.
    pub fn gradients(&self) -> Result<HashMap<String, Tensor>> {
        let mut out = HashMap::new();
        let Some((g, _)) = &self.grads else {
            return Ok(out);
        };
        let mut err = None;
        g.visit(
            |name, dims, v| match Tensor::from_slice(v, dims.as_slice(), &Device::Cpu) {
                Ok(t) => {
                    out.insert(name, t);
                }
                Err(e) => err = Some(e),
            },
        );
        match err {
            Some(e) => Err(e.into()),
            None => Ok(out),
        }
    }

    /// The encoder over all agents, states kept.
    fn encode(&mut self, p: &Params, cfg: &SganConfig, batch: &TrainBatch<'_>, n: usize) {
        let t_len = cfg.obs_len;
        self.enc.start(&p.enc, n, t_len, None);
        for t in 0..t_len {
            let x = self.enc.input_mut(&p.enc, t);
            linear(&p.enc_emb, &batch.obs_rel[t * n * 2..][..n * 2], n, x);
            self.enc.step(&p.enc, t);
        }
    }

    /// The decoder for each row of `b.rows` (an agent with a winner's noise), states and outputs
    /// kept.
    fn decode_winners(&mut self, p: &Params, cfg: &SganConfig, batch: &TrainBatch<'_>, n: usize) {
        let (hd, nd, steps) = (p.dec.h, cfg.noise_dim, cfg.pred_len);
        let cd = hd - nd;
        let b = &mut self.b;
        let m = b.rows.len();
        let h0 = buf(&mut b.h0, m * hd);
        let last = buf(&mut b.last, m * 2);
        let last_obs = &batch.obs_rel[(cfg.obs_len - 1) * n * 2..][..n * 2];
        for (r, row) in b.rows.iter().enumerate() {
            let a = row.agent;
            let v = [last_obs[2 * a], last_obs[2 * a + 1]];
            last[2 * r..][..2].copy_from_slice(&v);
            h0[r * hd..][..cd].copy_from_slice(&self.fwd.ctx[a * cd..][..cd]);
            let gate = cfg.noise_gate(v);
            let z = &batch.noise[row.noise * nd..][..nd];
            for (o, &x) in h0[r * hd + cd..][..nd].iter_mut().zip(z) {
                *o = gate * x;
            }
        }
        self.dec.start(&p.dec, m, steps, Some(h0));
        let out = buf(&mut b.out, steps * m * 2);
        for t in 0..steps {
            let x = self.dec.input_mut(&p.dec, t);
            if t == 0 {
                linear(&p.dec_emb, last, m, x);
            } else {
                linear(&p.dec_emb, &out[(t - 1) * m * 2..][..m * 2], m, x);
            }
            self.dec.step(&p.dec, t);
            linear(
                &p.pos,
                self.dec.h(&p.dec, Some(t)),
                m,
                &mut out[t * m * 2..][..m * 2],
            );
        }
    }

    /// dL/d(decoder output) of every step, `(pred_len, rows, 2)`: each row's squared error
    /// against its agent's truth, scaled by the row's weight, through the residual frame if any.
    fn output_gradient(&mut self, cfg: &SganConfig, batch: &TrainBatch<'_>, n: usize) {
        let steps = cfg.pred_len;
        let b = &mut self.b;
        let m = b.rows.len();
        let out = &b.out[..steps * m * 2];
        let dout = buf(&mut b.dout, steps * m * 2);
        for (r, row) in b.rows.iter().enumerate() {
            let (a, scale) = (row.agent, row.scale);
            let v = [b.last[2 * r], b.last[2 * r + 1]];
            let (c, s) = match cfg.decoding {
                Decoding::Absolute => (1.0, 0.0),
                Decoding::CvResidual => heading(v),
            };
            for t in 0..steps {
                let (at, truth) = ((t * m + r) * 2, (t * n + a) * 2);
                let (rx, ry) = (out[at], out[at + 1]);
                let (dx, dy) = match cfg.decoding {
                    Decoding::Absolute => (rx, ry),
                    Decoding::CvResidual => (v[0] + c * rx - s * ry, v[1] + s * rx + c * ry),
                };
                let ex = scale * (dx - batch.pred_rel[truth]);
                let ey = scale * (dy - batch.pred_rel[truth + 1]);
                // Rᵀ e
                dout[at] = c * ex + s * ey;
                dout[at + 1] = -s * ex + c * ey;
            }
        }
    }

    /// The backward of the whole generator for the winners; gradients accumulate in `g`.
    fn backward(
        &mut self,
        p: &Params,
        cfg: &SganConfig,
        batch: &TrainBatch<'_>,
        n: usize,
        g: &mut Params,
    ) {
        self.output_gradient(cfg, batch, n);
        self.decoder_backward(p, cfg, g);
        let b = &mut self.b;
        let dh0 = &b.dh[..b.rows.len() * p.dec.h];
        // mlp_decoder_context: ctx = relu(relu(ctx_in W1ᵀ + b1) W2ᵀ + b2)
        let (hd, nd) = (p.dec.h, cfg.noise_dim);
        let cd = hd - nd;
        let dctx = buf(&mut b.dctx, n * cd);
        dctx.fill(0.0);
        for (r, row) in b.rows.iter().enumerate() {
            let d = &mut dctx[row.agent * cd..][..cd];
            for (o, &x) in d.iter_mut().zip(&dh0[r * hd..][..cd]) {
                *o += x;
            }
        }
        let (mid, ctx) = (&self.fwd.ctx_mid[..n * p.ctx1.out], &self.fwd.ctx[..n * cd]);
        let ctx_in = &self.fwd.ctx_in[..n * p.ctx1.inp];
        relu_backward(ctx, dctx);
        let dmid = buf(&mut b.dmid, n * p.ctx1.out);
        linear_backward(&p.ctx2, mid, dctx, n, &mut g.ctx2, Some(dmid));
        relu_backward(mid, dmid);
        let dctx_in = buf(&mut b.dctx_in, n * p.ctx1.inp);
        linear_backward(&p.ctx1, ctx_in, dmid, n, &mut g.ctx1, Some(dctx_in));
        let he = p.enc.h;
        let d_enc_h = buf(&mut b.d_enc_h, n * he);
        for a in 0..n {
            d_enc_h[a * he..][..he].copy_from_slice(&dctx_in[a * p.ctx1.inp..][..he]);
        }
        if p.pool.is_some() {
            let bott = p.ctx1.inp - he;
            let dpool = buf(&mut b.dpool, n * bott);
            for a in 0..n {
                dpool[a * bott..][..bott].copy_from_slice(&dctx_in[a * p.ctx1.inp + he..][..bott]);
            }
            let inp = PoolInput {
                sizes: batch.sizes,
                obs_abs: batch.obs_abs,
                pair_weights: batch.pair_weights,
                obs_len: cfg.obs_len,
                enc_h: &self.fwd.enc_h[..n * he],
            };
            pool::backward(
                p,
                &inp,
                &self.record.active,
                dpool,
                g,
                d_enc_h,
                &mut self.pool,
            );
        }
        self.encoder_backward(p, cfg, batch, n, g);
    }

    /// The decoder's backward from `b.dout`; leaves dL/dh0 `(rows, h_dec)` in `b.dh`.
    fn decoder_backward(&mut self, p: &Params, cfg: &SganConfig, g: &mut Params) {
        let (hd, emb, steps) = (p.dec.h, p.dec.inp, cfg.pred_len);
        let b = &mut self.b;
        let m = b.rows.len();
        let out = &b.out[..steps * m * 2];
        let dout = &mut b.dout[..steps * m * 2];
        let dh = buf(&mut b.dh, m * hd);
        dh.fill(0.0);
        let dc = buf(&mut b.dc, m * hd);
        dc.fill(0.0);
        buf(&mut b.dx, m * emb);
        buf(&mut b.dx_next, m * emb);
        for t in (0..steps).rev() {
            let dout_t = &mut dout[t * m * 2..][..m * 2];
            if t + 1 < steps {
                // x_{t+1} = out_t W_seᵀ + b_se
                linear_backward(
                    &p.dec_emb,
                    &out[t * m * 2..][..m * 2],
                    &b.dx_next,
                    m,
                    &mut g.dec_emb,
                    None,
                );
                crate::fast::simd::gemm_acc(&b.dx_next, m, emb, &p.dec_emb.w, 2, dout_t);
            }
            // out_t = h_t W_posᵀ + b_pos
            let h_t = self.dec.h(&p.dec, Some(t));
            linear_backward(&p.pos, h_t, dout_t, m, &mut g.pos, None);
            crate::fast::simd::gemm_acc(dout_t, m, 2, &p.pos.w, hd, dh);
            self.dec
                .backward_step(&p.dec, t, dh, dc, &mut b.dx, &mut g.dec);
            std::mem::swap(&mut b.dx, &mut b.dx_next);
        }
        // x_0 = last_rel W_seᵀ + b_se
        linear_backward(
            &p.dec_emb,
            &b.last[..m * 2],
            &b.dx_next,
            m,
            &mut g.dec_emb,
            None,
        );
    }

    /// The encoder's backward from `b.d_enc_h`.
    fn encoder_backward(
        &mut self,
        p: &Params,
        cfg: &SganConfig,
        batch: &TrainBatch<'_>,
        n: usize,
        g: &mut Params,
    ) {
        let (he, emb) = (p.enc.h, p.enc.inp);
        let b = &mut self.b;
        let dh = buf(&mut b.dh, n * he);
        dh.copy_from_slice(&b.d_enc_h[..n * he]);
        let dc = buf(&mut b.dc, n * he);
        dc.fill(0.0);
        let dx = buf(&mut b.dx, n * emb);
        for t in (0..cfg.obs_len).rev() {
            self.enc.backward_step(&p.enc, t, dh, dc, dx, &mut g.enc);
            linear_backward(
                &p.enc_emb,
                &batch.obs_rel[t * n * 2..][..n * 2],
                dx,
                n,
                &mut g.enc_emb,
                None,
            );
        }
    }
}
