//! The backward of both poolings (SGAN's and NeuroSyM's) through the pairs that carry the max.
//!
//! A pooled output `P_i = max_j relu(relu(z_ij W1ᵀ + b1) W2ᵀ + b2)` passes its gradient only to
//! the maximal pairs of each channel (at most `bottleneck` pairs per ego, recorded by the forward),
//! so the backward recomputes the first layer for those pairs only. The first layer is taken in its
//! factorised form (module doc of `sgan::neurosym_pool`): with `phi(d) = A d + a`,
//! `z_ij W1ᵀ = Σ_t u_ij(t) V_tᵀ + (H W1_hᵀ)_j` where `u_ij(t) = [w d_x, w d_y, w]` and
//! `V_t = [W1_e,t A | W1_e,t a]`. SGAN pooling is the case of one step (the last observed
//! positions) with weight 1.

use super::params::{Params, Pool};
use super::tape::{add_col_sums, buf};
use crate::fast::simd::{gemm_acc, gemm_tn_acc};

/// What the pooling backward reads of the batch.
pub(super) struct PoolInput<'a> {
    /// Agents per scene.
    pub sizes: &'a [usize],
    /// Observed positions `(obs_len, n, 2)`.
    pub obs_abs: &'a [f32],
    /// NeuroSyM pair weights `(Σ P², obs_len)` (empty for SGAN pooling).
    pub pair_weights: &'a [f32],
    /// Observed steps.
    pub obs_len: usize,
    /// Encoder final states `(n, h)`.
    pub enc_h: &'a [f32],
}

/// Reusable buffers of [`backward`].
#[derive(Debug, Default)]
pub(super) struct PoolScratch {
    hw: Vec<f32>,
    dneigh: Vec<f32>,
    vt: Vec<f32>,
    dvt: Vec<f32>,
    u: Vec<f32>,
    pre: Vec<f32>,
    dpre2: Vec<f32>,
    dx: Vec<f32>,
    x: Vec<f32>,
    w1h: Vec<f32>,
    w1h_t: Vec<f32>,
    dw1h: Vec<f32>,
    nbs: Vec<usize>,
}

/// Where each agent's scene starts: `(first agent, agents, first pair row)`.
fn scene_of(sizes: &[usize]) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    let (mut off, mut pair) = (0, 0);
    for &p in sizes {
        out.extend(std::iter::repeat_n((off, p, pair), p));
        off += p;
        pair += p * p;
    }
    out
}

/// `u_ij` `(3·steps)` of the pair (`ego`, `nb`), layout `[w d (2·steps) ; w (steps)]`.
fn pair_row(
    inp: &PoolInput<'_>,
    steps: usize,
    ego: usize,
    nb: usize,
    at: (usize, usize, usize),
    u: &mut [f32],
) {
    let n: usize = inp.sizes.iter().sum();
    let (first, p, pair) = at;
    let t0 = inp.obs_len - steps;
    for s in 0..steps {
        let t = t0 + s;
        let w = if inp.pair_weights.is_empty() {
            1.0
        } else {
            inp.pair_weights[(pair + (ego - first) * p + (nb - first)) * inp.obs_len + t]
        };
        let (ai, aj) = ((t * n + ego) * 2, (t * n + nb) * 2);
        u[2 * s] = w * (inp.obs_abs[aj] - inp.obs_abs[ai]);
        u[2 * s + 1] = w * (inp.obs_abs[aj + 1] - inp.obs_abs[ai + 1]);
        u[2 * steps + s] = w;
    }
}

/// `Vᵀ` `(3·steps, hid)` of the factorised first layer, from the unfolded parameters.
fn factor_vt(pool: &Pool, vt: &mut [f32]) {
    let (hid, emb, steps) = (pool.l1.out, pool.emb.out, pool.steps);
    let (w1, a, bias) = (&pool.l1.w, &pool.emb.w, &pool.emb.b);
    for s in 0..steps {
        for o in 0..hid {
            let row = &w1[o * pool.l1.inp + s * emb..][..emb];
            let (mut mx, mut my, mut c) = (0f32, 0f32, 0f32);
            for e in 0..emb {
                mx += row[e] * a[e * 2];
                my += row[e] * a[e * 2 + 1];
                c += row[e] * bias[e];
            }
            vt[(2 * s) * hid + o] = mx;
            vt[(2 * s + 1) * hid + o] = my;
            vt[(2 * steps + s) * hid + o] = c;
        }
    }
}

/// Maps `dVᵀ` back to `mlp_pre_pool.0.weight` (its embedding columns) and `spatial_embedding`.
fn unfactor(pool: &Pool, dvt: &[f32], grad: &mut Pool) {
    let (hid, emb, steps, inp) = (pool.l1.out, pool.emb.out, pool.steps, pool.l1.inp);
    let (w1, a, bias) = (&pool.l1.w, &pool.emb.w, &pool.emb.b);
    for s in 0..steps {
        for o in 0..hid {
            let (dmx, dmy) = (dvt[(2 * s) * hid + o], dvt[(2 * s + 1) * hid + o]);
            let dc = dvt[(2 * steps + s) * hid + o];
            let row = &w1[o * inp + s * emb..][..emb];
            let grow = &mut grad.l1.w[o * inp + s * emb..][..emb];
            for e in 0..emb {
                grow[e] += dmx * a[e * 2] + dmy * a[e * 2 + 1] + dc * bias[e];
                grad.emb.w[e * 2] += row[e] * dmx;
                grad.emb.w[e * 2 + 1] += row[e] * dmy;
                grad.emb.b[e] += row[e] * dc;
            }
        }
    }
}

/// Back-propagates `dpool` `(n, bott)` through the pooling: parameter gradients into `grad`,
/// the encoder-state gradient added to `d_enc_h` `(n, h)`. `active` as `fast::forward::PoolRecord`.
pub(super) fn backward(
    p: &Params,
    inp: &PoolInput<'_>,
    active: &[(u32, u32, u32)],
    dpool: &[f32],
    grad: &mut Params,
    d_enc_h: &mut [f32],
    s: &mut PoolScratch,
) {
    let (Some(pool), Some(gpool)) = (&p.pool, &mut grad.pool) else {
        return;
    };
    let n: usize = inp.sizes.iter().sum();
    let (hid, bott, steps) = (pool.l1.out, pool.l2.out, pool.steps);
    let (he, k3) = (pool.l1.inp - steps * pool.emb.out, 3 * steps);
    let e0 = steps * pool.emb.out;
    // W1_h (hid, h) and H W1_hᵀ + b1 (n, hid)
    let w1h = buf(&mut s.w1h, hid * he);
    for o in 0..hid {
        w1h[o * he..][..he].copy_from_slice(&pool.l1.w[o * pool.l1.inp + e0..][..he]);
    }
    let w1h_t = buf(&mut s.w1h_t, he * hid);
    for o in 0..hid {
        for i in 0..he {
            w1h_t[i * hid + o] = w1h[o * he + i];
        }
    }
    let hw = buf(&mut s.hw, n * hid);
    for row in hw.chunks_exact_mut(hid) {
        row.copy_from_slice(&pool.l1.b);
    }
    gemm_acc(inp.enc_h, n, he, w1h_t, hid, hw);
    let vt = buf(&mut s.vt, k3 * hid);
    factor_vt(pool, vt);
    let dvt = buf(&mut s.dvt, k3 * hid);
    dvt.fill(0.0);
    let dneigh = buf(&mut s.dneigh, n * hid);
    dneigh.fill(0.0);
    let at = scene_of(inp.sizes);
    let mut e = 0;
    while e < active.len() {
        let ego = active[e].0 as usize;
        let mut end = e;
        while end < active.len() && active[end].0 as usize == ego {
            end += 1;
        }
        // The ego's distinct maximal neighbours and their output gradients.
        let nbs = &mut s.nbs;
        nbs.clear();
        nbs.extend(active[e..end].iter().map(|a| a.1 as usize));
        nbs.sort_unstable();
        nbs.dedup();
        let m = nbs.len();
        let u = buf(&mut s.u, m * k3);
        let dpre2 = buf(&mut s.dpre2, m * bott);
        dpre2.fill(0.0);
        for &(_, nb, c) in &active[e..end] {
            let r = nbs.binary_search(&(nb as usize)).unwrap_or(0);
            dpre2[r * bott + c as usize] = dpool[ego * bott + c as usize];
        }
        for (r, &nb) in nbs.iter().enumerate() {
            pair_row(inp, steps, ego, nb, at[ego], &mut u[r * k3..][..k3]);
        }
        // pre1 = u Vᵀ + (H W1_hᵀ + b1)_j, x = relu(pre1)
        let pre = buf(&mut s.pre, m * hid);
        for (r, &nb) in nbs.iter().enumerate() {
            pre[r * hid..][..hid].copy_from_slice(&hw[nb * hid..][..hid]);
        }
        gemm_acc(u, m, k3, vt, hid, pre);
        let x = buf(&mut s.x, m * hid);
        for (o, &v) in x.iter_mut().zip(pre.iter()) {
            *o = v.max(0.0);
        }
        gemm_tn_acc(dpre2, bott, m, x, hid, &mut gpool.l2.w);
        add_col_sums(dpre2, &mut gpool.l2.b);
        let dx = buf(&mut s.dx, m * hid);
        dx.fill(0.0);
        gemm_acc(dpre2, m, bott, &pool.l2.w, hid, dx);
        for (d, &v) in dx.iter_mut().zip(pre.iter()) {
            if v < 0.0 {
                *d = 0.0;
            }
        }
        gemm_tn_acc(u, k3, m, dx, hid, dvt);
        add_col_sums(dx, &mut gpool.l1.b);
        for (r, &nb) in nbs.iter().enumerate() {
            for (o, &v) in dneigh[nb * hid..][..hid]
                .iter_mut()
                .zip(&dx[r * hid..][..hid])
            {
                *o += v;
            }
        }
        e = end;
    }
    // dW1_h = Σ_j D_jᵀ H_j; dH += D W1_h
    let dw1h = buf(&mut s.dw1h, hid * he);
    dw1h.fill(0.0);
    gemm_tn_acc(dneigh, hid, n, inp.enc_h, he, dw1h);
    for o in 0..hid {
        for (g, &v) in gpool.l1.w[o * pool.l1.inp + e0..][..he]
            .iter_mut()
            .zip(&dw1h[o * he..][..he])
        {
            *g += v;
        }
    }
    gemm_acc(dneigh, n, hid, w1h, he, d_enc_h);
    unfactor(pool, dvt, gpool);
}
