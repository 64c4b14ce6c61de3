//! NeuroSyM pooling of one scene, with the first layer factorised per agent.
//!
//! The pair row of NeuroSyM pooling is `u_ij = [w_t·dx_t, w_t·dy_t ; w_t]` over the observed steps
//! t (`w` the pair's QTC weights, `d` = position of j − position of i), and its first layer
//! `z_ij = H W1_hᵀ_j + b1 + Σ_t w_t·(M_t d_t + c_t)` (rows of `Vᵀ`, `fast::weights`). A pair's weight
//! often stays the same at every step after the first (whose weight is 0): then, with `c` that
//! weight,
//!
//! `Σ_t w_t (M_t d_t + c_t) = c·(S_j − S_i + Σ_{t≥1} c_t)`, `S_a = Σ_{t≥1} M_t p_a,t`,
//!
//! so the pair costs one multiply-add per hidden unit instead of 3T, and S is computed once per
//! agent. A step whose weight differs from `c` (and step 0 when its weight is not 0: the self pair)
//! adds `(w_t − ref_t)·(M_t d_t + c_t)` to the row, computed from the pair's own `d_t`. Positions are
//! taken relative to one agent of the scene before S is formed, so `S_j − S_i` does not lose the
//! small differences of nearby people to large map coordinates. The result equals the unfactorised
//! first layer to float rounding (`tests/fast_equivalence.rs` checks forecasts to 1e-5 m, with
//! coordinates far from the origin too).

use super::forward::PoolRecord;
use super::simd::{gemm_acc, max_rows, relu, relu_affine_row};
use super::weights::NeuroSymWeights;

/// One scene as NeuroSyM pooling reads it.
#[derive(Debug, Clone, Copy)]
pub(super) struct PoolScene<'a> {
    /// Agents of the scene.
    pub p: usize,
    /// Encoder final states of the scene's agents, `(p, h)`.
    pub enc_h: &'a [f32],
    /// Observed positions of the whole batch, `(T, n, 2)`.
    pub obs_abs: &'a [f32],
    /// Agents in the batch.
    pub n: usize,
    /// The scene's first agent in the batch.
    pub off: usize,
    /// The scene's pair weights, `(p², T)`, row `i·p + j`.
    pub weights: &'a [f32],
}

/// Buffers of [`pool_scene`]; they only grow.
#[derive(Debug, Default)]
pub(super) struct PoolScratch {
    /// `H W1_hᵀ + b1`, `(p, hid)`.
    hw: Vec<f32>,
    /// `S_a`, `(p, hid)`.
    s: Vec<f32>,
    /// Positions relative to the scene's first agent at the last observed step, `(T, p, 2)`.
    pos: Vec<f32>,
    /// One thread's buffers of the ego loop.
    ego: EgoScratch,
}

/// The ego loop's buffers (one set per thread).
#[derive(Debug, Default)]
struct EgoScratch {
    /// `Σ_{t≥1} c_t − S_i` of the current ego, `(hid)`.
    dm: Vec<f32>,
    /// The current ego's first-layer rows after their ReLU, `(p, hid)`.
    x: Vec<f32>,
    /// Second-layer outputs of the current ego's pairs, `(p, bottleneck)`.
    y: Vec<f32>,
}

/// What every ego reads: the per-agent terms of the scene.
struct AgentTerms<'a> {
    /// `H W1_hᵀ + b1`, `(p, hid)`.
    hw: &'a [f32],
    /// `S_a`, `(p, hid)`.
    sums: &'a [f32],
    /// Centred positions, `(T, p, 2)`.
    pos: &'a [f32],
}

/// Egos at least this many are split across two threads when [`pool_scene`] has a helper.
const WIDE_EGOS: usize = 32;

/// `v[..len]`, growing `v` if needed (contents unspecified).
fn buf(v: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if v.len() < len {
        v.resize(len, 0.0);
    }
    &mut v[..len]
}

/// NeuroSyM pooling of one scene: `out` `(p, bottleneck)` gets each ego's pooled row (the max over
/// its neighbours of the second layer, and 0); `record` the pairs that carry the maxima. With a
/// `helper` scratch set (and no record), a scene of at least [`WIDE_EGOS`] agents splits its egos
/// between this thread and a scoped one: each ego's row is computed by the same code either way.
pub(super) fn pool_scene(
    nw: &NeuroSymWeights,
    t_len: usize,
    scene: &PoolScene<'_>,
    s: &mut PoolScratch,
    helper: Option<&mut PoolScratch>,
    out: &mut [f32],
    record: Option<&mut PoolRecord>,
) {
    let p = scene.p;
    let hid = nw.b1.len();
    let bott = nw.b2.len();
    let he = nw.w1h_t.len() / hid;
    let PoolScratch {
        hw,
        s: sums,
        pos,
        ego,
    } = s;
    let hw = buf(hw, p * hid);
    for row in hw.chunks_exact_mut(hid) {
        row.copy_from_slice(&nw.b1);
    }
    gemm_acc(scene.enc_h, p, he, &nw.w1h_t, hid, hw);
    let pos = centred_positions(scene, t_len, pos);
    let sums = buf(sums, p * hid);
    agent_sums(nw, t_len, pos, p, sums);
    let terms = AgentTerms { hw, sums, pos };
    let inputs = EgoInputs {
        nw,
        t_len,
        scene,
        terms: &terms,
    };
    match helper {
        Some(helper) if record.is_none() && p >= WIDE_EGOS => {
            let mid = p / 2;
            let (first, second) = out.split_at_mut(mid * bott);
            let (inputs, theirs) = (&inputs, &mut helper.ego);
            std::thread::scope(|sc| {
                sc.spawn(|| egos(inputs, mid..p, theirs, second, None));
                egos(inputs, 0..mid, ego, first, None);
            });
        }
        _ => egos(&inputs, 0..p, ego, out, record),
    }
}

/// What every ego's pooled row reads: the weights, the window length, the scene and its
/// per-agent terms.
struct EgoInputs<'a> {
    nw: &'a NeuroSymWeights,
    t_len: usize,
    scene: &'a PoolScene<'a>,
    terms: &'a AgentTerms<'a>,
}

/// Pooled rows of the egos `range` into `out` `(range.len(), bottleneck)` (one thread's share of
/// [`pool_scene`]).
fn egos(
    inputs: &EgoInputs<'_>,
    range: std::ops::Range<usize>,
    s: &mut EgoScratch,
    out: &mut [f32],
    mut record: Option<&mut PoolRecord>,
) {
    let EgoInputs {
        nw,
        t_len,
        scene,
        terms,
    } = *inputs;
    let p = scene.p;
    let (hid, bott) = (nw.b1.len(), nw.b2.len());
    let AgentTerms { hw, sums, pos } = *terms;
    let dm = buf(&mut s.dm, hid);
    let x = buf(&mut s.x, p * hid);
    let y = buf(&mut s.y, p * bott);
    for i in range.clone() {
        for ((d, &cs), &si) in dm.iter_mut().zip(&nw.c_sum).zip(&sums[i * hid..][..hid]) {
            *d = cs - si;
        }
        for j in 0..p {
            let w = &scene.weights[(i * p + j) * t_len..][..t_len];
            let c = w[t_len - 1];
            let xj = &mut x[j * hid..][..hid];
            let row = [&hw[j * hid..][..hid], &sums[j * hid..][..hid], &*dm];
            if w[0] == 0.0 && w[1..].iter().all(|&v| v == c) {
                relu_affine_row(xj, row, c);
            } else {
                for (((o, &a), &b), &d) in xj.iter_mut().zip(row[0]).zip(row[1]).zip(row[2]) {
                    *o = a + c * (b + d);
                }
                for (t, &wt) in w.iter().enumerate() {
                    let step = wt - if t == 0 { 0.0 } else { c };
                    if step != 0.0 {
                        add_step(nw, t_len, pos, p, [i, j, t], step, xj);
                    }
                }
                relu(xj);
            }
        }
        for row in y.chunks_exact_mut(bott) {
            row.copy_from_slice(&nw.b2);
        }
        gemm_acc(x, p, hid, &nw.w2_t, bott, y);
        let pooled = &mut out[(i - range.start) * bott..][..bott];
        pooled.fill(0.0);
        max_rows(y, pooled, p, bott);
        if let Some(rec) = record.as_deref_mut() {
            rec.push_ego(scene.off + i, scene.off, y, pooled, p);
        }
    }
}

/// The scene's positions relative to its first agent at the last observed step, `(T, p, 2)`.
fn centred_positions<'s>(scene: &PoolScene<'_>, t_len: usize, out: &'s mut Vec<f32>) -> &'s [f32] {
    let (p, n, off) = (scene.p, scene.n, scene.off);
    let at0 = ((t_len - 1) * n + off) * 2;
    let (ox, oy) = (scene.obs_abs[at0], scene.obs_abs[at0 + 1]);
    let pos = buf(out, t_len * p * 2);
    for t in 0..t_len {
        let src = &scene.obs_abs[(t * n + off) * 2..][..p * 2];
        for (d, xy) in pos[t * p * 2..][..p * 2]
            .chunks_exact_mut(2)
            .zip(src.chunks_exact(2))
        {
            d[0] = xy[0] - ox;
            d[1] = xy[1] - oy;
        }
    }
    pos
}

/// `S_a = Σ_{t≥1} M_t p_a,t` for every agent, `(p, hid)`.
fn agent_sums(nw: &NeuroSymWeights, t_len: usize, pos: &[f32], p: usize, out: &mut [f32]) {
    let hid = nw.b1.len();
    out.fill(0.0);
    for t in 1..t_len {
        let (mx, my) = (
            &nw.vt[2 * t * hid..][..hid],
            &nw.vt[(2 * t + 1) * hid..][..hid],
        );
        for a in 0..p {
            let (x, y) = (pos[(t * p + a) * 2], pos[(t * p + a) * 2 + 1]);
            for ((o, &vx), &vy) in out[a * hid..][..hid].iter_mut().zip(mx).zip(my) {
                *o += x * vx + y * vy;
            }
        }
    }
}

/// `z += step·(M_t d_t + c_t)` for pair `(i, j)` at step `t` (`ijt`).
fn add_step(
    nw: &NeuroSymWeights,
    t_len: usize,
    pos: &[f32],
    p: usize,
    [i, j, t]: [usize; 3],
    step: f32,
    z: &mut [f32],
) {
    let hid = z.len();
    let (pi, pj) = ((t * p + i) * 2, (t * p + j) * 2);
    let (dx, dy) = (pos[pj] - pos[pi], pos[pj + 1] - pos[pi + 1]);
    let mx = &nw.vt[2 * t * hid..][..hid];
    let my = &nw.vt[(2 * t + 1) * hid..][..hid];
    let ct = &nw.vt[(2 * t_len + t) * hid..][..hid];
    for (((o, &vx), &vy), &vc) in z.iter_mut().zip(mx).zip(my).zip(ct) {
        *o += step * (dx * vx + dy * vy + vc);
    }
}
