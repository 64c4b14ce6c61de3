//! The fast generator forward: encoder and pooling once per scene, the decoder for the K samples of
//! every scene, on reusable scratch buffers.
//!
//! Rows of the decoder are ordered scene, sample, agent (as in `SganPredictor`). The encoder and
//! the decoder run in blocks of [`BLOCK`] rows through all their steps, so a block's gates and
//! state stay in the L1 cache.

use super::neurosym_pool::{PoolScene, PoolScratch, pool_scene};
use super::simd::{gemm_acc, lstm_cell, max_rows, relu, relu_sub_rows};
use super::weights::{FastWeights, PoolWeights};
use crate::sgan::config::NoiseDraws;
use crate::{Error, Result};

mod decode;

/// Rows per encoder / decoder block.
const BLOCK: usize = 32;

/// One batch of scenes, already flattened (f32, time-major like the candle path's tensors).
#[derive(Debug, Clone, Copy)]
pub struct BatchInput<'a> {
    /// Agents of each scene (each ≥ 1).
    pub sizes: &'a [usize],
    /// Samples K of each scene (each ≥ 1).
    pub samples: &'a [usize],
    /// Observed positions `(obs_len, n, 2)`, `n = Σ sizes`.
    pub obs_abs: &'a [f32],
    /// Observed displacements `(obs_len, n, 2)` (0 at t = 0).
    pub obs_rel: &'a [f32],
    /// NeuroSyM pair weights `(Σ P², obs_len)`, pair rows `i·P + j` per scene; empty otherwise.
    pub pair_weights: &'a [f32],
    /// Noise `(Σ K, noise_dim)`: scene-major, then sample (one vector per scene and sample).
    pub noise: &'a [f32],
    /// Decoder steps to run (1 ..= pred_len).
    pub steps: usize,
}

/// Reusable buffers of [`FastSgan::forward`]. They only grow, so a stream of similar queries
/// allocates nothing after the first.
#[derive(Debug, Default)]
pub struct FastScratch {
    pub(super) out_rel: Vec<f32>,
    cell: CellBuffers,
    /// Encoder final states `(n, h_enc)`.
    pub(super) enc_h: Vec<f32>,
    pool_u: Vec<f32>,
    pool_v: Vec<f32>,
    pool_x: Vec<f32>,
    pool_y: Vec<f32>,
    /// NeuroSyM pooling's pooled rows of one scene, `(p, bottleneck)`.
    pool_out: Vec<f32>,
    neurosym_pool: PoolScratch,
    /// `[enc_h ; pool]` per agent, `(n, h_enc + bottleneck)`.
    pub(super) ctx_in: Vec<f32>,
    /// `mlp_decoder_context` hidden layer after its ReLU, `(n, mlp)`.
    pub(super) ctx_mid: Vec<f32>,
    /// The context after its ReLU, `(n, ctx)`.
    pub(super) ctx: Vec<f32>,
    dec_p: Vec<f32>,
    dec_q: Vec<f32>,
    row_agent: Vec<u32>,
    row_noise: Vec<u32>,
}

/// Which pair carries the pooling max, per ego and channel: the only pairs a gradient of the
/// pooling output reaches (ties included, as a max's gradient goes to every maximal element).
/// Channels whose max is 0 (every pair's ReLU output is 0) are left out: their gradient stops at
/// the ReLU.
#[derive(Debug, Default)]
pub(super) struct PoolRecord {
    /// `(ego, neighbour, channel)`, agent indices in the batch, egos in increasing order.
    pub active: Vec<(u32, u32, u32)>,
}

impl PoolRecord {
    /// Records ego `ego`'s maximal pairs: `y` `(p, width)` the pair outputs of neighbours
    /// `first ..`, `max` the pooled row.
    pub(super) fn push_ego(&mut self, ego: usize, first: usize, y: &[f32], max: &[f32], p: usize) {
        let width = max.len();
        for (c, &m) in max.iter().enumerate() {
            if m > 0.0 {
                for j in 0..p {
                    if y[j * width + c] == m {
                        self.active.push((ego as u32, (first + j) as u32, c as u32));
                    }
                }
            }
        }
    }
}

/// `v[..len]`, growing `v` if needed (contents unspecified).
fn buf<T: Copy + Default>(v: &mut Vec<T>, len: usize) -> &mut [T] {
    if v.len() < len {
        v.resize(len, T::default());
    }
    &mut v[..len]
}

/// Fills each of the `rows` rows of `out` (`(rows, width)`) with `row`.
fn fill_rows(out: &mut [f32], row: &[f32], rows: usize) {
    let w = row.len();
    for r in 0..rows {
        out[r * w..][..w].copy_from_slice(row);
    }
}

/// `out = bias + x·a_t[0] + y·a_t[1]` (a linear map of a 2-vector, `a_t` `(2, w)`).
fn affine2(out: &mut [f32], bias: &[f32], a_t: &[f32], x: f32, y: f32) {
    let w = bias.len();
    let (ax, ay) = (&a_t[..w], &a_t[w..2 * w]);
    for (((o, &b), &p), &q) in out[..w].iter_mut().zip(bias).zip(ax).zip(ay) {
        *o = b + x * p + y * q;
    }
}

/// Sizes of a checked [`BatchInput`].
#[derive(Debug, Clone, Copy)]
pub(super) struct BatchDims {
    /// Agents.
    pub n: usize,
    /// Samples over all scenes.
    pub total_k: usize,
    /// Decoder rows (`Σ K·P`).
    pub rows: usize,
}

/// The SGAN-family generator on plain f32 buffers.
#[derive(Debug, Clone)]
pub struct FastSgan {
    pub(super) w: FastWeights,
}

impl FastSgan {
    /// Observed steps the model reads.
    pub fn obs_len(&self) -> usize {
        self.w.obs_len
    }

    /// Steps the decoder can run.
    pub fn pred_len(&self) -> usize {
        self.w.pred_len
    }

    /// Noise size.
    pub fn noise_dim(&self) -> usize {
        self.w.noise_dim
    }

    /// Standard deviation of the noise when sampling.
    pub fn noise_std(&self) -> f32 {
        self.w.noise_std
    }

    /// How the noise is drawn when sampling.
    pub fn noise_draws(&self) -> NoiseDraws {
        self.w.noise_draws
    }

    /// Whether the model pools with NeuroSyM pooling (and so reads `pair_weights`).
    pub fn uses_pair_weights(&self) -> bool {
        matches!(self.w.pool, PoolWeights::NeuroSym(_))
    }

    /// Runs the generator; returns the predicted displacements in `scratch`-owned memory,
    /// `(rows, steps, 2)` with rows ordered scene, sample, agent (`rows = Σ K·P`).
    pub fn forward<'s>(
        &self,
        input: &BatchInput<'_>,
        scratch: &'s mut FastScratch,
    ) -> Result<&'s [f32]> {
        let BatchDims { n, total_k, rows } = self.check_input(input)?;
        self.encode(input, n, scratch);
        self.pool_and_context(input, n, scratch, None, None);
        self.decode(input, n, total_k, rows, scratch, None);
        Ok(&scratch.out_rel[..rows * input.steps * 2])
    }

    /// Checks that the buffers of `input` fit each other and the model.
    pub(super) fn check_input(&self, input: &BatchInput<'_>) -> Result<BatchDims> {
        let w = &self.w;
        let t_len = w.obs_len;
        let n: usize = input.sizes.iter().sum();
        let total_k: usize = input.samples.iter().sum();
        let rows: usize = input
            .sizes
            .iter()
            .zip(input.samples)
            .map(|(p, k)| p * k)
            .sum();
        let pairs: usize = input.sizes.iter().map(|p| p * p).sum();
        let need_w = if self.uses_pair_weights() {
            pairs * t_len
        } else {
            0
        };
        if input.sizes.len() != input.samples.len()
            || input.sizes.contains(&0)
            || input.samples.contains(&0)
            || input.obs_abs.len() != t_len * n * 2
            || input.obs_rel.len() != t_len * n * 2
            || input.noise.len() != total_k * w.noise_dim
            || input.pair_weights.len() != need_w
            || input.steps == 0
            || input.steps > w.pred_len
        {
            return Err(Error::Input(format!(
                "fast forward: inconsistent batch (scenes {}/{}, n {n}, K {total_k}, abs {}, rel {}, noise {}, \
                 weights {} of {need_w}, steps {} of {})",
                input.sizes.len(),
                input.samples.len(),
                input.obs_abs.len(),
                input.obs_rel.len(),
                input.noise.len(),
                input.pair_weights.len(),
                input.steps,
                w.pred_len
            )));
        }
        Ok(BatchDims { n, total_k, rows })
    }

    /// The forward after the encoder, for training: `scratch.enc_h` must hold the encoder's final
    /// states; `record` collects the pooling's maximal pairs. `dims` from
    /// [`FastSgan::check_input`]; returns `(rows, steps, 2)`.
    pub(super) fn forward_encoded<'s>(
        &self,
        input: &BatchInput<'_>,
        dims: BatchDims,
        scratch: &'s mut FastScratch,
        record: &mut PoolRecord,
    ) -> &'s [f32] {
        let BatchDims { n, total_k, rows } = dims;
        record.active.clear();
        self.pool_and_context(input, n, scratch, Some(record), None);
        self.decode(input, n, total_k, rows, scratch, None);
        &scratch.out_rel[..rows * input.steps * 2]
    }

    /// Encoder over all agents: `scratch.enc_h` `(n, h_enc)`.
    fn encode(&self, input: &BatchInput<'_>, n: usize, s: &mut FastScratch) {
        let w = &self.w;
        let (he, g4) = (w.h_enc, 4 * w.h_enc);
        let enc_h = buf(&mut s.enc_h, n * he);
        let gates = buf(&mut s.cell.gates, BLOCK * g4);
        let h = buf(&mut s.cell.h, BLOCK * he);
        let c = buf(&mut s.cell.c, BLOCK * he);
        let mut r0 = 0;
        while r0 < n {
            let b = BLOCK.min(n - r0);
            h[..b * he].fill(0.0);
            c[..b * he].fill(0.0);
            for t in 0..w.obs_len {
                for r in 0..b {
                    let at = (t * n + r0 + r) * 2;
                    let (x, y) = (input.obs_rel[at], input.obs_rel[at + 1]);
                    affine2(&mut gates[r * g4..][..g4], &w.enc_bias, &w.enc_a_t, x, y);
                }
                if t > 0 {
                    // h = 0 at t = 0
                    gemm_acc(&h[..b * he], b, he, &w.enc_whh_t, g4, &mut gates[..b * g4]);
                }
                lstm_cell(&gates[..b * g4], &mut c[..b * he], &mut h[..b * he], b, he);
            }
            enc_h[r0 * he..(r0 + b) * he].copy_from_slice(&h[..b * he]);
            r0 += b;
        }
    }

    /// Pooling per scene, then `mlp_decoder_context` and the decoder's per-agent step-0 gates:
    /// `scratch.dec_p` `(n, 4 h_dec)`.
    fn pool_and_context(
        &self,
        input: &BatchInput<'_>,
        n: usize,
        s: &mut FastScratch,
        mut record: Option<&mut PoolRecord>,
        mut helper: Option<&mut PoolScratch>,
    ) {
        let w = &self.w;
        let (he, t_len, bott, hid) = (w.h_enc, w.obs_len, w.bottleneck, w.pool_hid);
        let in_dim = he + bott;
        let ctx_in = buf(&mut s.ctx_in, n * in_dim);
        let enc_h = &s.enc_h[..n * he];
        for a in 0..n {
            ctx_in[a * in_dim..][..he].copy_from_slice(&enc_h[a * he..][..he]);
        }
        let p_max = input.sizes.iter().copied().max().unwrap_or(0);
        let mut off = 0; // first agent of the scene
        let mut pair_off = 0; // first pair row of the scene
        for &p in input.sizes {
            let h_s = &enc_h[off * he..(off + p) * he];
            match &w.pool {
                PoolWeights::None => {}
                PoolWeights::PoolNet(pw) => {
                    // positions relative to the scene's first agent, so that u_j − v_i keeps
                    // the small differences of nearby people in large map coordinates
                    let last = (t_len - 1) * n;
                    let (ox, oy) = (
                        input.obs_abs[(last + off) * 2],
                        input.obs_abs[(last + off) * 2 + 1],
                    );
                    let v = buf(&mut s.pool_v, p * hid);
                    for i in 0..p {
                        let at = (last + off + i) * 2;
                        let (x, y) = (input.obs_abs[at] - ox, input.obs_abs[at + 1] - oy);
                        let vi = &mut v[i * hid..][..hid];
                        for ((o, &mx), &my) in vi.iter_mut().zip(&pw.mt[..hid]).zip(&pw.mt[hid..]) {
                            *o = x * mx + y * my;
                        }
                    }
                    let u = buf(&mut s.pool_u, p * hid);
                    for j in 0..p {
                        for ((o, &vj), &cj) in u[j * hid..][..hid]
                            .iter_mut()
                            .zip(&v[j * hid..][..hid])
                            .zip(&pw.c)
                        {
                            *o = vj + cj;
                        }
                    }
                    gemm_acc(h_s, p, he, &pw.w1h_t, hid, u);
                    let x = buf(&mut s.pool_x, p_max * hid);
                    let y = buf(&mut s.pool_y, p_max * bott);
                    for i in 0..p {
                        let out = &mut ctx_in[(off + i) * in_dim + he..][..bott];
                        relu_sub_rows(u, &v[i * hid..][..hid], x, p, hid);
                        fill_rows(&mut y[..p * bott], &pw.b2, p);
                        gemm_acc(&x[..p * hid], p, hid, &pw.w2_t, bott, &mut y[..p * bott]);
                        out.fill(0.0);
                        max_rows(y, out, p, bott);
                        if let Some(rec) = record.as_deref_mut() {
                            rec.push_ego(off + i, off, y, out, p);
                        }
                    }
                }
                PoolWeights::NeuroSym(nw) => {
                    let scene = PoolScene {
                        p,
                        enc_h: h_s,
                        obs_abs: input.obs_abs,
                        n,
                        off,
                        weights: &input.pair_weights[pair_off * t_len..][..p * p * t_len],
                    };
                    let rows = buf(&mut s.pool_out, p * bott);
                    let rec = record.as_deref_mut();
                    let helper = helper.as_deref_mut();
                    pool_scene(nw, t_len, &scene, &mut s.neurosym_pool, helper, rows, rec);
                    for (i, row) in rows.chunks_exact(bott).enumerate() {
                        ctx_in[(off + i) * in_dim + he..][..bott].copy_from_slice(row);
                    }
                }
            }
            off += p;
            pair_off += p * p;
        }
        // mlp_decoder_context: (n, in) -> (n, mlp) -> (n, ctx), ReLU after both.
        let (mlp, cd, g4) = (w.mlp_dim, w.ctx_dim, 4 * w.h_dec);
        let mid = buf(&mut s.ctx_mid, n * mlp);
        fill_rows(mid, &w.ctx_b1, n);
        gemm_acc(ctx_in, n, in_dim, &w.ctx_w1_t, mlp, mid);
        relu(mid);
        let ctx = buf(&mut s.ctx, n * cd);
        fill_rows(ctx, &w.ctx_b2, n);
        gemm_acc(mid, n, mlp, &w.ctx_w2_t, cd, ctx);
        relu(ctx);
        // Step-0 gates, per-agent part: W_ih (W_se last_rel + b_se) + b + W_hh,ctx ctx.
        let dec_p = buf(&mut s.dec_p, n * g4);
        let last = (t_len - 1) * n;
        for a in 0..n {
            let at = (last + a) * 2;
            let (x, y) = (input.obs_rel[at], input.obs_rel[at + 1]);
            affine2(
                &mut dec_p[a * g4..][..g4],
                &w.dec_a0_bias,
                &w.dec_a0_t,
                x,
                y,
            );
        }
        gemm_acc(ctx, n, cd, &w.dec_whh_ctx_t, g4, dec_p);
    }

    /// [`FastSgan::forward`] with the work split between this thread and one more (a scoped
    /// thread with its own buffers in `helper`) when the batch has at least [`WIDE_ROWS`] decoder
    /// rows: the decoder's rows, and the egos of NeuroSyM pooling's large scenes. Every row is
    /// computed by the same code on the same inputs, so the result is bit-identical to
    /// [`FastSgan::forward`].
    pub fn forward_wide<'s>(
        &self,
        input: &BatchInput<'_>,
        scratch: &'s mut FastScratch,
        helper: &mut FastScratch,
    ) -> Result<&'s [f32]> {
        let BatchDims { n, total_k, rows } = self.check_input(input)?;
        if rows < WIDE_ROWS {
            return self.forward(input, scratch);
        }
        self.encode(input, n, scratch);
        self.pool_and_context(input, n, scratch, None, Some(&mut helper.neurosym_pool));
        self.decode(input, n, total_k, rows, scratch, Some(&mut helper.cell));
        Ok(&scratch.out_rel[..rows * input.steps * 2])
    }
}

/// Decoder rows at least this many are split across two threads by [`FastSgan::forward_wide`]
/// (below, a thread's start costs more than it saves).
pub const WIDE_ROWS: usize = 512;

/// An LSTM block's gates and states, `(BLOCK, 4h)` and `(BLOCK, h)`.
#[derive(Debug, Default)]
pub(super) struct CellBuffers {
    gates: Vec<f32>,
    h: Vec<f32>,
    c: Vec<f32>,
}
