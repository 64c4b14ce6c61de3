//! The fast generator's decoder: every row (scene, sample, agent) from its step-0 gates (the
//! agent's context part and the sample's noise part, `W_hh,z z`, scaled by the agent's noise
//! gate) through all steps in blocks of [`BLOCK`] rows, and the CV-residual decoding; on one
//! thread or split over two.

use super::{BLOCK, BatchInput, CellBuffers, FastScratch, FastSgan, buf, fill_rows};
use crate::fast::simd::{dot, gemm_acc, lstm_cell};
use crate::sgan::config::{Decoding, cv_residual, noise_gate};

impl FastSgan {
    /// The factor of `agent`'s noise (`SganConfig::noise_gate`; 1 when the gate is off, which
    /// leaves the step-0 gates exactly as without it).
    pub(super) fn noise_gate(&self, input: &BatchInput<'_>, n: usize, agent: usize) -> f32 {
        let at = ((self.w.obs_len - 1) * n + agent) * 2;
        let v = [input.obs_rel[at], input.obs_rel[at + 1]];
        noise_gate(self.w.noise_gate_speed, v)
    }

    /// The decoder over all rows: `scratch.out_rel` `(rows, steps, 2)`; with `helper` cell
    /// buffers, the rows' second half on a scoped second thread.
    pub(super) fn decode(
        &self,
        input: &BatchInput<'_>,
        n: usize,
        total_k: usize,
        rows: usize,
        s: &mut FastScratch,
        helper: Option<&mut CellBuffers>,
    ) {
        self.decode_setup(input, total_k, rows, s);
        let out = buf(&mut s.out_rel, rows * input.steps * 2);
        let g4 = 4 * self.w.h_dec;
        let view = DecoderRows {
            dec_p: &s.dec_p[..n * g4],
            dec_q: &s.dec_q[..total_k * g4],
            agent: &s.row_agent[..rows],
            noise: &s.row_noise[..rows],
        };
        let Some(theirs) = helper else {
            return self.decode_rows(input, n, &view, 0..rows, out, &mut s.cell);
        };
        let mid = (rows / 2).div_ceil(BLOCK) * BLOCK;
        let (first, second) = out.split_at_mut(mid * input.steps * 2);
        let cell = &mut s.cell;
        std::thread::scope(|sc| {
            sc.spawn(|| self.decode_rows(input, n, &view, mid..rows, second, theirs));
            self.decode_rows(input, n, &view, 0..mid, first, cell);
        });
    }

    /// The decoder's per-sample step-0 gates `W_hh,z z` and every row's agent and noise indices.
    fn decode_setup(
        &self,
        input: &BatchInput<'_>,
        total_k: usize,
        rows: usize,
        s: &mut FastScratch,
    ) {
        let w = &self.w;
        let (g4, nd) = (4 * w.h_dec, w.noise_dim);
        let dec_q = buf(&mut s.dec_q, total_k * g4);
        dec_q.fill(0.0);
        gemm_acc(input.noise, total_k, nd, &w.dec_whh_z_t, g4, dec_q);
        let row_agent = buf(&mut s.row_agent, rows);
        let row_noise = buf(&mut s.row_noise, rows);
        let (mut r, mut off, mut q) = (0, 0u32, 0u32);
        for (&p, &k) in input.sizes.iter().zip(input.samples) {
            for _ in 0..k {
                for a in 0..p as u32 {
                    row_agent[r] = off + a;
                    row_noise[r] = q;
                    r += 1;
                }
                q += 1;
            }
            off += p as u32;
        }
    }

    /// Decoder rows `range` (block-aligned at its start) into `out` `(range.len(), steps, 2)`.
    fn decode_rows(
        &self,
        input: &BatchInput<'_>,
        n: usize,
        view: &DecoderRows<'_>,
        range: std::ops::Range<usize>,
        out: &mut [f32],
        cell: &mut CellBuffers,
    ) {
        let w = &self.w;
        let (hd, g4, steps) = (w.h_dec, 4 * w.h_dec, input.steps);
        let gates = buf(&mut cell.gates, BLOCK * g4);
        let h = buf(&mut cell.h, BLOCK * hd);
        let c = buf(&mut cell.c, BLOCK * hd);
        let (wx, wy) = (&w.w_pos[..hd], &w.w_pos[hd..2 * hd]);
        let mut r0 = range.start;
        while r0 < range.end {
            let b = BLOCK.min(range.end - r0);
            for r in 0..b {
                let agent = view.agent[r0 + r] as usize;
                let pa = &view.dec_p[agent * g4..][..g4];
                let qk = &view.dec_q[view.noise[r0 + r] as usize * g4..][..g4];
                let gate = self.noise_gate(input, n, agent);
                for ((o, &x), &y) in gates[r * g4..][..g4].iter_mut().zip(pa).zip(qk) {
                    *o = x + gate * y;
                }
            }
            c[..b * hd].fill(0.0);
            let base = r0 - range.start;
            for t in 0..steps {
                if t > 0 {
                    fill_rows(&mut gates[..b * g4], &w.dec_fold_bias, b);
                    gemm_acc(&h[..b * hd], b, hd, &w.dec_fold_t, g4, &mut gates[..b * g4]);
                }
                lstm_cell(&gates[..b * g4], &mut c[..b * hd], &mut h[..b * hd], b, hd);
                for r in 0..b {
                    let hr = &h[r * hd..][..hd];
                    let at = ((base + r) * steps + t) * 2;
                    out[at] = dot(hr, wx) + w.b_pos[0];
                    out[at + 1] = dot(hr, wy) + w.b_pos[1];
                }
            }
            if w.decoding == Decoding::CvResidual {
                let last = (w.obs_len - 1) * n;
                for r in 0..b {
                    let at = (last + view.agent[r0 + r] as usize) * 2;
                    let v = [input.obs_rel[at], input.obs_rel[at + 1]];
                    for o in out[(base + r) * steps * 2..][..steps * 2].chunks_exact_mut(2) {
                        let d = cv_residual(v, [o[0], o[1]]);
                        (o[0], o[1]) = (d[0], d[1]);
                    }
                }
            }
            r0 += b;
        }
    }
}

/// What every decoder row reads: per-agent and per-sample step-0 gates, the row's indices.
struct DecoderRows<'a> {
    dec_p: &'a [f32],
    dec_q: &'a [f32],
    agent: &'a [u32],
    noise: &'a [u32],
}
