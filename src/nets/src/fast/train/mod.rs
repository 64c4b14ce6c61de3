//! The generator's training step on the fast path: the variety loss (best of K per scene, spec
//! §6.6) and its exact gradient, with hand-written backward passes on the fast kernels.
//!
//! One step, as the candle trainer's `g_losses` computes it:
//! 1. the encoder over all agents, keeping its states ([`tape::LstmTape`]);
//! 2. pooling, context and the decoder for all K samples without a graph (the serving forward,
//!    `FastSgan::forward_encoded`, recording the pooling's maximal pairs);
//! 3. per scene the first sample with the least summed squared displacement error (the winner);
//! 4. the winners' decoder again with its states kept, then the backward: decoder, context MLP,
//!    pooling (only through the maximal pairs), encoder.
//!
//! The gradient is the variety loss's only (no adversarial term): the discriminator is left to
//! the caller. Parameters and gradients use the generator's PyTorch names, so the caller's
//! optimiser and checkpoints are those of the candle path; `tests/fast_train.rs` checks the
//! gradients against candle's autograd.

mod params;
mod pool;
mod tape;

use std::collections::HashMap;

use candle_core::{Device, Tensor};
use neurosym_core::window::SceneWindow;

use self::params::Params;
use self::pool::{PoolInput, PoolScratch};
use self::tape::{LstmTape, buf, linear, linear_backward, relu_backward};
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
    /// The variety loss × `l2_weight` (the value candle's `variety_loss` gives).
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
    /// `batch`; the gradients of `l2_weight` × variety loss are then in
    /// [`FastGeneratorStep::gradients`].
    pub fn step(
        &mut self,
        cfg: &SganConfig,
        tensors: &HashMap<String, Tensor>,
        batch: &TrainBatch<'_>,
        l2_weight: f64,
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
        let (winners, l2) = pick_winners(all, batch, cfg.pred_len, l2_weight, &mut self.b.loss_sk);
        self.b.samples = samples;
        // The last step's gradient buffers, zeroed, when they fit this configuration.
        let mut g = match self.grads.take() {
            Some((mut g, was)) if was == *cfg => {
                g.visit_mut(|v| v.fill(0.0));
                g
            }
            _ => p.zeros(),
        };
        self.decode_winners(&p, cfg, batch, &winners, n);
        self.backward(&p, cfg, batch, n, l2_weight, &mut g);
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

    /// The decoder for each agent with its scene's winning noise, states and outputs kept.
    fn decode_winners(
        &mut self,
        p: &Params,
        cfg: &SganConfig,
        batch: &TrainBatch<'_>,
        winners: &[usize],
        n: usize,
    ) {
        let (hd, nd, steps) = (p.dec.h, cfg.noise_dim, cfg.pred_len);
        let cd = hd - nd;
        let h0 = buf(&mut self.b.h0, n * hd);
        let last = &batch.obs_rel[(cfg.obs_len - 1) * n * 2..][..n * 2];
        let mut a = 0;
        for (sc, &sz) in batch.sizes.iter().enumerate() {
            let z = &batch.noise[(sc * batch.samples + winners[sc]) * nd..][..nd];
            for _ in 0..sz {
                h0[a * hd..][..cd].copy_from_slice(&self.fwd.ctx[a * cd..][..cd]);
                let gate = cfg.noise_gate([last[2 * a], last[2 * a + 1]]);
                for (o, &x) in h0[a * hd + cd..][..nd].iter_mut().zip(z) {
                    *o = gate * x;
                }
                a += 1;
            }
        }
        self.dec.start(&p.dec, n, steps, Some(h0));
        let out = buf(&mut self.b.out, steps * n * 2);
        for t in 0..steps {
            let x = self.dec.input_mut(&p.dec, t);
            if t == 0 {
                linear(&p.dec_emb, last, n, x);
            } else {
                linear(&p.dec_emb, &out[(t - 1) * n * 2..][..n * 2], n, x);
            }
            self.dec.step(&p.dec, t);
            linear(
                &p.pos,
                self.dec.h(&p.dec, Some(t)),
                n,
                &mut out[t * n * 2..][..n * 2],
            );
        }
    }

    /// dL/d(decoder output) of every step, `(pred_len, n, 2)`: the squared error of the winner
    /// against the truth, per scene over `P·pred_len`, through the residual frame if any.
    fn output_gradient(
        &mut self,
        cfg: &SganConfig,
        batch: &TrainBatch<'_>,
        n: usize,
        l2_weight: f64,
    ) {
        let steps = cfg.pred_len;
        let last = &batch.obs_rel[(cfg.obs_len - 1) * n * 2..][..n * 2];
        let out = &self.b.out[..steps * n * 2];
        let dout = buf(&mut self.b.dout, steps * n * 2);
        let mut a = 0;
        for &sz in batch.sizes {
            let scale = (2.0 * l2_weight / (sz * steps) as f64) as f32;
            for _ in 0..sz {
                let v = [last[2 * a], last[2 * a + 1]];
                let (c, s) = match cfg.decoding {
                    Decoding::Absolute => (1.0, 0.0),
                    Decoding::CvResidual => heading(v),
                };
                for t in 0..steps {
                    let at = (t * n + a) * 2;
                    let (rx, ry) = (out[at], out[at + 1]);
                    let (dx, dy) = match cfg.decoding {
                        Decoding::Absolute => (rx, ry),
                        Decoding::CvResidual => (v[0] + c * rx - s * ry, v[1] + s * rx + c * ry),
                    };
                    let ex = scale * (dx - batch.pred_rel[at]);
                    let ey = scale * (dy - batch.pred_rel[at + 1]);
                    // Rᵀ e
                    dout[at] = c * ex + s * ey;
                    dout[at + 1] = -s * ex + c * ey;
                }
                a += 1;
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
        l2_weight: f64,
        g: &mut Params,
    ) {
        self.output_gradient(cfg, batch, n, l2_weight);
        self.decoder_backward(p, cfg, batch, n, g);
        let b = &mut self.b;
        let dh0 = &b.dh[..n * p.dec.h];
        // mlp_decoder_context: ctx = relu(relu(ctx_in W1ᵀ + b1) W2ᵀ + b2)
        let (hd, nd) = (p.dec.h, cfg.noise_dim);
        let cd = hd - nd;
        let dctx = buf(&mut b.dctx, n * cd);
        for a in 0..n {
            dctx[a * cd..][..cd].copy_from_slice(&dh0[a * hd..][..cd]);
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

    /// The decoder's backward from `b.dout`; leaves dL/dh0 `(n, h_dec)` in `b.dh`.
    fn decoder_backward(
        &mut self,
        p: &Params,
        cfg: &SganConfig,
        batch: &TrainBatch<'_>,
        n: usize,
        g: &mut Params,
    ) {
        let (hd, emb, steps) = (p.dec.h, p.dec.inp, cfg.pred_len);
        let b = &mut self.b;
        let out = &b.out[..steps * n * 2];
        let dout = &mut b.dout[..steps * n * 2];
        let dh = buf(&mut b.dh, n * hd);
        dh.fill(0.0);
        let dc = buf(&mut b.dc, n * hd);
        dc.fill(0.0);
        buf(&mut b.dx, n * emb);
        buf(&mut b.dx_next, n * emb);
        for t in (0..steps).rev() {
            let dout_t = &mut dout[t * n * 2..][..n * 2];
            if t + 1 < steps {
                // x_{t+1} = out_t W_seᵀ + b_se
                linear_backward(
                    &p.dec_emb,
                    &out[t * n * 2..][..n * 2],
                    &b.dx_next,
                    n,
                    &mut g.dec_emb,
                    None,
                );
                crate::fast::simd::gemm_acc(&b.dx_next, n, emb, &p.dec_emb.w, 2, dout_t);
            }
            // out_t = h_t W_posᵀ + b_pos
            let h_t = self.dec.h(&p.dec, Some(t));
            linear_backward(&p.pos, h_t, dout_t, n, &mut g.pos, None);
            crate::fast::simd::gemm_acc(dout_t, n, 2, &p.pos.w, hd, dh);
            self.dec
                .backward_step(&p.dec, t, dh, dc, &mut b.dx, &mut g.dec);
            std::mem::swap(&mut b.dx, &mut b.dx_next);
        }
        // x_0 = last_rel W_seᵀ + b_se
        let last = &batch.obs_rel[(cfg.obs_len - 1) * n * 2..][..n * 2];
        linear_backward(&p.dec_emb, last, &b.dx_next, n, &mut g.dec_emb, None);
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

/// Per scene, the first sample with the least summed squared displacement error; returns the
/// winners and `l2_weight · Σ_s best_s / (P_s · pred_len)`. `all` is `(rows, steps, 2)`, rows
/// ordered scene, sample, agent.
fn pick_winners(
    all: &[f32],
    batch: &TrainBatch<'_>,
    steps: usize,
    l2_weight: f64,
    loss: &mut Vec<f64>,
) -> (Vec<usize>, f64) {
    let n: usize = batch.sizes.iter().sum();
    let k = batch.samples;
    let mut winners = Vec::with_capacity(batch.sizes.len());
    let (mut row, mut first, mut total) = (0, 0, 0f64);
    for &sz in batch.sizes {
        loss.clear();
        for _ in 0..k {
            // f32 per agent as candle's l2_loss_samples, summed per scene in f32 too
            let mut scene = 0f32;
            for a in 0..sz {
                let r = &all[row * steps * 2..][..steps * 2];
                let mut e = 0f32;
                for t in 0..steps {
                    let at = (t * n + first + a) * 2;
                    let (dx, dy) = (
                        r[2 * t] - batch.pred_rel[at],
                        r[2 * t + 1] - batch.pred_rel[at + 1],
                    );
                    e += dx * dx + dy * dy;
                }
                scene += e;
                row += 1;
            }
            loss.push(scene as f64);
        }
        let best = (0..k).fold(0, |b, j| if loss[j] < loss[b] { j } else { b });
        total += loss[best] / (sz * steps) as f64;
        winners.push(best);
        first += sz;
    }
    (winners, total * l2_weight)
}
