//! The arithmetic of the fast path as plain, safe Rust written so that LLVM vectorises it: fixed-size
//! register tiles, equal-length slices indexed by one counter, no reductions over a loop-carried
//! scalar. Every kernel is generic over `FMA`: with `true` the multiply-adds are `f32::mul_add`
//! (one instruction when compiled with the `fma` target feature, see [`super::simd`]), with `false`
//! a multiply and an add (the portable build; `mul_add` without hardware FMA would be a libm call).
//!
//! Layouts are row-major; a matrix "transposed" (`bt`, `(k, n)`) is stored so that the inner loop
//! runs over contiguous output columns.

use super::madd::madd;
use super::rational::{lstm_unit, sigmoid, tanh};

/// `out (m, n) += a (m, k) · bt (k, n)`.
///
/// Tiles of `MR` rows × 16 (then 8) columns are accumulated in registers over the whole `k` loop
/// (MR = 4: 8 AVX2 registers; MR = 8 with AVX-512: 8 zmm registers, enough independent chains to
/// cover the FMA latency), the remaining columns and rows with narrower loops.
#[inline(always)]
pub(super) fn gemm_acc<const FMA: bool, const MR: usize>(
    a: &[f32],
    m: usize,
    k: usize,
    bt: &[f32],
    n: usize,
    out: &mut [f32],
) {
    assert!(
        a.len() >= m * k && bt.len() >= k * n && out.len() >= m * n,
        "gemm_acc: buffers too small for ({m}, {k}) x ({k}, {n})"
    );
    let mut j0 = 0;
    while j0 + 16 <= n {
        column_block::<FMA, MR, 16>(a, m, k, bt, n, out, j0);
        j0 += 16;
    }
    while j0 + 8 <= n {
        column_block::<FMA, MR, 8>(a, m, k, bt, n, out, j0);
        j0 += 8;
    }
    if j0 < n {
        for i in 0..m {
            let ar = &a[i * k..][..k];
            for j in j0..n {
                let mut s = out[i * n + j];
                for (kk, &av) in ar.iter().enumerate() {
                    s = madd::<FMA>(av, bt[kk * n + j], s);
                }
                out[i * n + j] = s;
            }
        }
    }
}

/// Columns `j0 .. j0 + NR` of [`gemm_acc`], all rows.
#[inline(always)]
fn column_block<const FMA: bool, const MR: usize, const NR: usize>(
    a: &[f32],
    m: usize,
    k: usize,
    bt: &[f32],
    n: usize,
    out: &mut [f32],
    j0: usize,
) {
    let mut i0 = 0;
    while i0 + MR <= m {
        let mut acc = [[0f32; NR]; MR];
        for (r, acc_r) in acc.iter_mut().enumerate() {
            acc_r.copy_from_slice(&out[(i0 + r) * n + j0..][..NR]);
        }
        let rows: [&[f32]; MR] = std::array::from_fn(|r| &a[(i0 + r) * k..][..k]);
        for kk in 0..k {
            let b = &bt[kk * n + j0..][..NR];
            for (acc_r, row) in acc.iter_mut().zip(&rows) {
                let av = row[kk];
                for c in 0..NR {
                    acc_r[c] = madd::<FMA>(av, b[c], acc_r[c]);
                }
            }
        }
        for (r, acc_r) in acc.iter().enumerate() {
            out[(i0 + r) * n + j0..][..NR].copy_from_slice(acc_r);
        }
        i0 += MR;
    }
    while i0 < m {
        let mut acc = [0f32; NR];
        acc.copy_from_slice(&out[i0 * n + j0..][..NR]);
        let row = &a[i0 * k..][..k];
        for (kk, &av) in row.iter().enumerate() {
            let b = &bt[kk * n + j0..][..NR];
            for c in 0..NR {
                acc[c] = madd::<FMA>(av, b[c], acc[c]);
            }
        }
        out[i0 * n + j0..][..NR].copy_from_slice(&acc);
        i0 += 1;
    }
}

/// `out (m, n) += aᵀ · b` with `a` stored `(k, m)` and `b` `(k, n)`: the weight gradient
/// `dW += dYᵀ X` of a linear layer over `k` rows.
///
/// Same register tiles as [`gemm_acc`]; the `MR` entries of a column of `a` are read with a
/// stride of `m`.
#[inline(always)]
pub(super) fn gemm_tn_acc<const FMA: bool, const MR: usize>(
    a: &[f32],
    m: usize,
    k: usize,
    b: &[f32],
    n: usize,
    out: &mut [f32],
) {
    assert!(
        a.len() >= m * k && b.len() >= k * n && out.len() >= m * n,
        "gemm_tn_acc: buffers too small for ({k}, {m})ᵀ x ({k}, {n})"
    );
    let mut j0 = 0;
    while j0 + 16 <= n {
        tn_column_block::<FMA, MR, 16>(a, m, k, b, n, out, j0);
        j0 += 16;
    }
    while j0 + 8 <= n {
        tn_column_block::<FMA, MR, 8>(a, m, k, b, n, out, j0);
        j0 += 8;
    }
    if j0 < n {
        for kk in 0..k {
            for i in 0..m {
                let av = a[kk * m + i];
                for j in j0..n {
                    out[i * n + j] = madd::<FMA>(av, b[kk * n + j], out[i * n + j]);
                }
            }
        }
    }
}

/// Columns `j0 .. j0 + NR` of [`gemm_tn_acc`], all rows.
#[inline(always)]
fn tn_column_block<const FMA: bool, const MR: usize, const NR: usize>(
    a: &[f32],
    m: usize,
    k: usize,
    b: &[f32],
    n: usize,
    out: &mut [f32],
    j0: usize,
) {
    let mut i0 = 0;
    while i0 + MR <= m {
        let mut acc = [[0f32; NR]; MR];
        for (r, acc_r) in acc.iter_mut().enumerate() {
            acc_r.copy_from_slice(&out[(i0 + r) * n + j0..][..NR]);
        }
        for kk in 0..k {
            let bv = &b[kk * n + j0..][..NR];
            let av = &a[kk * m + i0..][..MR];
            for (acc_r, &x) in acc.iter_mut().zip(av) {
                for c in 0..NR {
                    acc_r[c] = madd::<FMA>(x, bv[c], acc_r[c]);
                }
            }
        }
        for (r, acc_r) in acc.iter().enumerate() {
            out[(i0 + r) * n + j0..][..NR].copy_from_slice(acc_r);
        }
        i0 += MR;
    }
    while i0 < m {
        let mut acc = [0f32; NR];
        acc.copy_from_slice(&out[i0 * n + j0..][..NR]);
        for kk in 0..k {
            let x = a[kk * m + i0];
            let bv = &b[kk * n + j0..][..NR];
            for c in 0..NR {
                acc[c] = madd::<FMA>(x, bv[c], acc[c]);
            }
        }
        out[i0 * n + j0..][..NR].copy_from_slice(&acc);
        i0 += 1;
    }
}

/// The LSTM pointwise step for `rows` rows: `gates (rows, 4h)` with blocks i, f, g, o per row
/// (PyTorch order), state `c`, `h` `(rows, h)` updated in place:
/// `c' = σ(f) c + σ(i) tanh(g)`, `h' = σ(o) tanh(c')` ([`lstm_unit`]: two divisions per unit).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // one counter over equal-length slices vectorises; a 6-way zip does not
pub(super) fn lstm_cell<const FMA: bool>(
    gates: &[f32],
    c: &mut [f32],
    h: &mut [f32],
    rows: usize,
    hd: usize,
) {
    for r in 0..rows {
        let g = &gates[r * 4 * hd..][..4 * hd];
        let (gi, gf, gg, go) = (&g[..hd], &g[hd..2 * hd], &g[2 * hd..3 * hd], &g[3 * hd..]);
        let cr = &mut c[r * hd..][..hd];
        let hr = &mut h[r * hd..][..hd];
        for u in 0..hd {
            let (cn, hn) = lstm_unit::<FMA>(gi[u], gf[u], gg[u], go[u], cr[u]);
            cr[u] = cn;
            hr[u] = hn;
        }
    }
}

/// The backward of [`lstm_cell`] for `rows = dh.len() / hd` rows: from the step's gate
/// pre-activations `gates` `(rows, 4h)`, the states before (`c_prev`) and after (`c_next`) the
/// step and the incoming gradients `dh`, `dc` `(rows, h)`, writes the gate gradients `dg`
/// `(rows, 4h)` and replaces `dc` with dL/dc_{t−1} (the gradient through
/// `c' = σ(f) c + σ(i) tanh(g)`, `h' = σ(o) tanh(c')`).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // as in `lstm_cell`
pub(super) fn lstm_cell_backward<const FMA: bool>(
    gates: &[f32],
    c_prev: &[f32],
    c_next: &[f32],
    dh: &[f32],
    dc: &mut [f32],
    dg: &mut [f32],
    hd: usize,
) {
    for r in 0..dh.len() / hd {
        let g = &gates[r * 4 * hd..][..4 * hd];
        let (gi, gf, gg, go) = (&g[..hd], &g[hd..2 * hd], &g[2 * hd..3 * hd], &g[3 * hd..]);
        let d = &mut dg[r * 4 * hd..][..4 * hd];
        let (di, rest) = d.split_at_mut(hd);
        let (df, rest) = rest.split_at_mut(hd);
        let (dgg, d_o) = rest.split_at_mut(hd);
        let (cp, cn) = (&c_prev[r * hd..][..hd], &c_next[r * hd..][..hd]);
        let (dhr, dcr) = (&dh[r * hd..][..hd], &mut dc[r * hd..][..hd]);
        for u in 0..hd {
            let (i, f) = (sigmoid::<FMA>(gi[u]), sigmoid::<FMA>(gf[u]));
            let (t, o) = (tanh::<FMA>(gg[u]), sigmoid::<FMA>(go[u]));
            let tc = tanh::<FMA>(cn[u]);
            let dct = madd::<FMA>(dhr[u] * o, 1.0 - tc * tc, dcr[u]);
            di[u] = dct * t * i * (1.0 - i);
            df[u] = dct * cp[u] * f * (1.0 - f);
            dgg[u] = dct * i * (1.0 - t * t);
            d_o[u] = dhr[u] * tc * o * (1.0 - o);
            dcr[u] = dct * f;
        }
    }
}

/// `Σ a_i b_i` over equal-length slices with 8 partial sums (vectorised; the summation order is
/// fixed, so the result does not depend on the instruction set beyond fusing).
#[inline(always)]
pub(super) fn dot<const FMA: bool>(a: &[f32], b: &[f32]) -> f32 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [0f32; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..8 {
            acc[l] = madd::<FMA>(x[l], y[l], acc[l]);
        }
    }
    let mut s = 0f32;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s = madd::<FMA>(*x, *y, s);
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + s
}

/// `x = max(x, 0)` elementwise.
#[inline(always)]
pub(super) fn relu(x: &mut [f32]) {
    for v in x {
        *v = v.max(0.0);
    }
}

/// Pair rows of SGAN pooling for one ego: `out[j] = max(u[j] − v_i, 0)` for the `p` rows of `u`
/// (`(p, hid)`), `v_i` of length `hid`.
#[inline(always)]
pub(super) fn relu_sub_rows(u: &[f32], v_i: &[f32], out: &mut [f32], p: usize, hid: usize) {
    let v_i = &v_i[..hid];
    for j in 0..p {
        let uj = &u[j * hid..][..hid];
        let oj = &mut out[j * hid..][..hid];
        for ((o, &a), &b) in oj.iter_mut().zip(uj).zip(v_i) {
            *o = (a - b).max(0.0);
        }
    }
}

/// One hidden row of a factorised pooling layer: `out = max(a + c·(b + d), 0)` elementwise
/// (NeuroSyM's constant-weight pair: `a = H W1_hᵀ_j + b1`, `b = S_j`, `d = Σc − S_i`, `c = w`).
#[inline(always)]
pub(super) fn relu_affine_row<const FMA: bool>(out: &mut [f32], [a, b, d]: [&[f32]; 3], c: f32) {
    for (((o, &x), &y), &z) in out.iter_mut().zip(a).zip(b).zip(d) {
        *o = madd::<FMA>(c, y + z, x).max(0.0);
    }
}

/// `out[c] = max(out[c], max_j y[j][c])` over the `p` rows of `y` `(p, width)`.
#[inline(always)]
pub(super) fn max_rows(y: &[f32], out: &mut [f32], p: usize, width: usize) {
    let out = &mut out[..width];
    for j in 0..p {
        for (o, &v) in out.iter_mut().zip(&y[j * width..][..width]) {
            *o = o.max(v);
        }
    }
}

/// A throughput probe: `iters` rounds of 16 independent 8-lane multiply-add chains (enough chains
/// to cover the FMA latency on two ports). Returns a sum of the lanes so the work is not removed.
#[inline(always)]
pub(super) fn fma_probe<const FMA: bool>(iters: usize, seed: f32) -> f32 {
    let mut acc = [[0f32; 8]; 16];
    for (i, a) in acc.iter_mut().enumerate() {
        for (l, v) in a.iter_mut().enumerate() {
            *v = seed + (i * 8 + l) as f32 * 1e-3;
        }
    }
    let (x, y) = (0.999_999_f32, 1e-7_f32 * seed);
    for _ in 0..iters {
        for a in acc.iter_mut() {
            for v in a.iter_mut() {
                *v = madd::<FMA>(*v, x, y);
            }
        }
    }
    acc.iter().flatten().sum()
}

/// Multiply-adds (hence ×2 FLOPs) per round of [`fma_probe`].
pub(super) const FMA_PROBE_LANES: usize = 16 * 8;
