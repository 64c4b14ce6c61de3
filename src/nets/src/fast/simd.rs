//! Runtime dispatch of the kernels (the private module `fast::kernels`) to AVX-512F or AVX2 + FMA
//! builds, the only `unsafe` of the fast path.
//!
//! The workspace builds for the baseline x86-64 target (SSE2: 4 lanes, no FMA). The kernels are
//! `#[inline(always)]` generic functions; here each is instantiated inside functions compiled with
//! `#[target_feature(enable = "avx512f,avx2,fma")]` (16 lanes) and `"avx2,fma"` (8 lanes, fused
//! multiply-add), and the widest build the CPU reports is called; otherwise the portable
//! instantiation runs. The choice is made once per process ([`level`]); `NEUROSYM_FAST_SIMD=avx2`
//! or `=portable` caps it (for comparison).

#![allow(unsafe_code)]

use std::sync::OnceLock;

use super::kernels as k;

/// Which kernel build runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimdLevel {
    /// AVX-512F (16 lanes) with FMA (x86-64, detected at run time).
    Avx512,
    /// AVX2 with FMA (x86-64, detected at run time).
    Avx2Fma,
    /// The baseline target's instructions (SSE2 on x86-64), multiply and add unfused.
    Portable,
}

impl SimdLevel {
    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Avx512 => "avx512f",
            Self::Avx2Fma => "avx2+fma",
            Self::Portable => "portable",
        }
    }
}

/// The kernel build this process uses: the widest the CPU supports, or a narrower one named by
/// `NEUROSYM_FAST_SIMD` (`avx2`, `portable`); detected once.
pub fn level() -> SimdLevel {
    static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
    *LEVEL.get_or_init(|| {
        let cap = std::env::var("NEUROSYM_FAST_SIMD").unwrap_or_default();
        if cap == "portable" {
            return SimdLevel::Portable;
        }
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 =
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
            if avx2 && cap != "avx2" && std::is_x86_feature_detected!("avx512f") {
                return SimdLevel::Avx512;
            }
            if avx2 {
                return SimdLevel::Avx2Fma;
            }
        }
        SimdLevel::Portable
    })
}

/// A module of every kernel compiled with the target features `$features`, the gemm kernels with
/// `$lanes` independent accumulator vectors.
macro_rules! target_build {
    ($name:ident, $features:literal, $lanes:literal) => {
        #[cfg(target_arch = "x86_64")]
        mod $name {
            use super::k;

            #[target_feature(enable = $features)]
            pub(super) fn gemm_acc(
                a: &[f32],
                m: usize,
                kd: usize,
                bt: &[f32],
                n: usize,
                out: &mut [f32],
            ) {
                k::gemm_acc::<true, $lanes>(a, m, kd, bt, n, out);
            }

            #[target_feature(enable = $features)]
            pub(super) fn gemm_tn_acc(
                a: &[f32],
                m: usize,
                kd: usize,
                b: &[f32],
                n: usize,
                out: &mut [f32],
            ) {
                k::gemm_tn_acc::<true, $lanes>(a, m, kd, b, n, out);
            }

            #[target_feature(enable = $features)]
            pub(super) fn lstm_cell(
                gates: &[f32],
                c: &mut [f32],
                h: &mut [f32],
                rows: usize,
                hd: usize,
            ) {
                k::lstm_cell::<true>(gates, c, h, rows, hd);
            }

            #[target_feature(enable = $features)]
            pub(super) fn lstm_cell_backward(
                gates: &[f32],
                c_prev: &[f32],
                c_next: &[f32],
                dh: &[f32],
                dc: &mut [f32],
                dg: &mut [f32],
                hd: usize,
            ) {
                k::lstm_cell_backward::<true>(gates, c_prev, c_next, dh, dc, dg, hd);
            }

            #[target_feature(enable = $features)]
            pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
                k::dot::<true>(a, b)
            }

            #[target_feature(enable = $features)]
            pub(super) fn relu_sub_rows(
                u: &[f32],
                v_i: &[f32],
                out: &mut [f32],
                p: usize,
                hid: usize,
            ) {
                k::relu_sub_rows(u, v_i, out, p, hid);
            }

            #[target_feature(enable = $features)]
            pub(super) fn relu_affine_row(out: &mut [f32], abd: [&[f32]; 3], c: f32) {
                k::relu_affine_row::<true>(out, abd, c);
            }

            #[target_feature(enable = $features)]
            pub(super) fn relu(x: &mut [f32]) {
                k::relu(x);
            }

            #[target_feature(enable = $features)]
            pub(super) fn max_rows(y: &[f32], out: &mut [f32], p: usize, width: usize) {
                k::max_rows(y, out, p, width);
            }

            #[target_feature(enable = $features)]
            pub(super) fn fma_probe(iters: usize, seed: f32) -> f32 {
                k::fma_probe::<true>(iters, seed)
            }
        }
    };
}

target_build!(avx2, "avx2,fma", 4);
target_build!(avx512, "avx512f,avx2,fma", 8);

/// Calls the `avx512::` or `avx2::` build of a kernel when [`level`] says so, else the portable
/// expression.
macro_rules! dispatch {
    ($f:ident ( $($arg:expr),* ), $portable:expr) => {{
        #[cfg(target_arch = "x86_64")]
        match level() {
            // SAFETY: `level()` returns `Avx512` only after `is_x86_feature_detected!` reported
            // `avx512f`, `avx2` and `fma` on this CPU, the features the called function is compiled for.
            SimdLevel::Avx512 => return unsafe { avx512::$f($($arg),*) },
            // SAFETY: as above, `Avx2Fma` only after `avx2` and `fma` were detected.
            SimdLevel::Avx2Fma => return unsafe { avx2::$f($($arg),*) },
            SimdLevel::Portable => {}
        }
        $portable
    }};
}

/// `out (m, n) += a (m, k) · bt (k, n)` (row-major).
pub fn gemm_acc(a: &[f32], m: usize, kd: usize, bt: &[f32], n: usize, out: &mut [f32]) {
    dispatch!(
        gemm_acc(a, m, kd, bt, n, out),
        k::gemm_acc::<false, 4>(a, m, kd, bt, n, out)
    )
}

/// `out (m, n) += aᵀ · b`, `a` `(k, m)`, `b` `(k, n)` (row-major).
pub fn gemm_tn_acc(a: &[f32], m: usize, kd: usize, b: &[f32], n: usize, out: &mut [f32]) {
    dispatch!(
        gemm_tn_acc(a, m, kd, b, n, out),
        k::gemm_tn_acc::<false, 4>(a, m, kd, b, n, out)
    )
}

/// LSTM pointwise step (see [`k::lstm_cell`]).
pub(super) fn lstm_cell(gates: &[f32], c: &mut [f32], h: &mut [f32], rows: usize, hd: usize) {
    dispatch!(
        lstm_cell(gates, c, h, rows, hd),
        k::lstm_cell::<false>(gates, c, h, rows, hd)
    )
}

/// Backward of the LSTM pointwise step (see [`k::lstm_cell_backward`]).
pub(super) fn lstm_cell_backward(
    gates: &[f32],
    c_prev: &[f32],
    c_next: &[f32],
    dh: &[f32],
    dc: &mut [f32],
    dg: &mut [f32],
    hd: usize,
) {
    dispatch!(
        lstm_cell_backward(gates, c_prev, c_next, dh, dc, dg, hd),
        k::lstm_cell_backward::<false>(gates, c_prev, c_next, dh, dc, dg, hd)
    )
}

/// Dot product with 8 partial sums.
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
    dispatch!(dot(a, b), k::dot::<false>(a, b))
}

/// `out[j] = max(u[j] − v_i, 0)` for `p` rows of width `hid`.
pub(super) fn relu_sub_rows(u: &[f32], v_i: &[f32], out: &mut [f32], p: usize, hid: usize) {
    dispatch!(
        relu_sub_rows(u, v_i, out, p, hid),
        k::relu_sub_rows(u, v_i, out, p, hid)
    )
}

/// `out = max(a + c·(b + d), 0)` (see [`k::relu_affine_row`]).
pub(super) fn relu_affine_row(out: &mut [f32], abd: [&[f32]; 3], c: f32) {
    dispatch!(
        relu_affine_row(out, abd, c),
        k::relu_affine_row::<false>(out, abd, c)
    )
}

/// `x = max(x, 0)`.
pub(super) fn relu(x: &mut [f32]) {
    dispatch!(relu(x), k::relu(x))
}

/// Column-wise running max over `p` rows.
pub(super) fn max_rows(y: &[f32], out: &mut [f32], p: usize, width: usize) {
    dispatch!(max_rows(y, out, p, width), k::max_rows(y, out, p, width))
}

/// Runs the FMA throughput probe: `iters` rounds of [`fma_probe_flops_per_iter`] FLOPs; returns a
/// value that depends on all the work (feed it to `black_box`).
pub fn fma_probe(iters: usize, seed: f32) -> f32 {
    dispatch!(fma_probe(iters, seed), k::fma_probe::<false>(iters, seed))
}

/// FLOPs per round of [`fma_probe`] (one multiply-add = 2 FLOPs).
pub fn fma_probe_flops_per_iter() -> usize {
    2 * k::FMA_PROBE_LANES
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(len: usize, seed: u32) -> Vec<f32> {
        let mut s = seed.wrapping_mul(2_654_435_761).max(1);
        (0..len)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s as f32 / u32::MAX as f32) * 2.0 - 1.0
            })
            .collect()
    }

    /// One build of a gemm under test, run on an output buffer.
    type GemmRun<'a> = &'a dyn Fn(&mut [f32]);

    /// Checks the dispatched and the portable build of a gemm (`runs`, each on a copy of `init`)
    /// of shape `(m, kd, n)` against the f64 sums `init + Σ_k a(i, k) · b[k][j]`.
    fn check_gemm(
        (m, kd, n): (usize, usize, usize),
        a_at: impl Fn(usize, usize) -> f32,
        b: &[f32],
        init: &[f32],
        runs: [GemmRun<'_>; 2],
    ) {
        for run in runs {
            let mut out = init.to_vec();
            run(&mut out);
            for i in 0..m {
                for j in 0..n {
                    let mut s = init[i * n + j] as f64;
                    for kk in 0..kd {
                        s += a_at(i, kk) as f64 * b[kk * n + j] as f64;
                    }
                    let tol = 1e-5 * (kd as f64).sqrt().max(1.0);
                    assert!(
                        (out[i * n + j] as f64 - s).abs() < tol,
                        "({m},{kd},{n}) at {i},{j}"
                    );
                }
            }
        }
    }

    /// Both gemms (the left operand row-major and transposed), dispatched and portable, against
    /// a naive triple loop, on sizes that hit every tile and tail of either.
    #[test]
    fn gemm_matches_naive_in_both_layouts() {
        for &(m, kd, n) in &[
            (1, 1, 1),
            (5, 3, 7),
            (4, 32, 128),
            (9, 24, 512),
            (13, 512, 8),
            (6, 40, 64),
            (3, 7, 25),
            (128, 9, 32),
            (512, 13, 24),
            (9, 4, 17),
        ] {
            let (a, b, init) = (data(m * kd, 1), data(kd * n, 2), data(m * n, 3));
            check_gemm(
                (m, kd, n),
                |i, kk| a[i * kd + kk],
                &b,
                &init,
                [&|out| gemm_acc(&a, m, kd, &b, n, out), &|out| {
                    k::gemm_acc::<false, 4>(&a, m, kd, &b, n, out)
                }],
            );
            check_gemm(
                (m, kd, n),
                |i, kk| a[kk * m + i],
                &b,
                &init,
                [&|out| gemm_tn_acc(&a, m, kd, &b, n, out), &|out| {
                    k::gemm_tn_acc::<false, 4>(&a, m, kd, &b, n, out)
                }],
            );
        }
    }

    #[test]
    fn dot_agrees_across_builds() {
        let a = data(37, 4);
        let b = data(37, 5);
        let exact: f64 = a.iter().zip(&b).map(|(x, y)| *x as f64 * *y as f64).sum();
        assert!((dot(&a, &b) as f64 - exact).abs() < 1e-5);
        assert!((k::dot::<false>(&a, &b) as f64 - exact).abs() < 1e-5);
    }

    fn sig(x: f32) -> f64 {
        1.0 / (1.0 + (-x as f64).exp())
    }

    /// The dispatched and the portable cell against `f64` (37 units: vector body and tail).
    #[test]
    fn cell_matches_f64_in_every_build() {
        let (rows, hd) = (3, 37);
        let gates: Vec<f32> = data(rows * 4 * hd, 6).iter().map(|v| 6.0 * v).collect();
        let c0: Vec<f32> = data(rows * hd, 7).iter().map(|v| 3.0 * v).collect();
        let (mut c1, mut h1) = (c0.clone(), vec![0f32; rows * hd]);
        let (mut c2, mut h2) = (c0.clone(), h1.clone());
        lstm_cell(&gates, &mut c1, &mut h1, rows, hd);
        k::lstm_cell::<false>(&gates, &mut c2, &mut h2, rows, hd);
        for r in 0..rows {
            for u in 0..hd {
                let g = |blk: usize| gates[r * 4 * hd + blk * hd + u];
                let cn = sig(g(1)) * c0[r * hd + u] as f64 + sig(g(0)) * (g(2) as f64).tanh();
                let hn = sig(g(3)) * cn.tanh();
                for (c, h) in [(&c1, &h1), (&c2, &h2)] {
                    assert!((c[r * hd + u] as f64 - cn).abs() < 2e-6, "c' at {r},{u}");
                    assert!((h[r * hd + u] as f64 - hn).abs() < 1e-6, "h' at {r},{u}");
                }
            }
        }
    }

    /// The dispatched and the portable cell backward against the `f64` chain rule.
    #[test]
    fn cell_backward_matches_f64_in_every_build() {
        let (rows, hd) = (3, 37);
        let n = rows * hd;
        let gates: Vec<f32> = data(4 * n, 11).iter().map(|v| 6.0 * v).collect();
        let c_prev: Vec<f32> = data(n, 12).iter().map(|v| 3.0 * v).collect();
        let (mut c_next, mut h) = (c_prev.clone(), vec![0f32; n]);
        lstm_cell(&gates, &mut c_next, &mut h, rows, hd);
        let (dh, dc0) = (data(n, 13), data(n, 14));
        let (mut dc1, mut dg1) = (dc0.clone(), vec![0f32; 4 * n]);
        let (mut dc2, mut dg2) = (dc0.clone(), vec![0f32; 4 * n]);
        lstm_cell_backward(&gates, &c_prev, &c_next, &dh, &mut dc1, &mut dg1, hd);
        k::lstm_cell_backward::<false>(&gates, &c_prev, &c_next, &dh, &mut dc2, &mut dg2, hd);
        for r in 0..rows {
            for u in 0..hd {
                let at = r * hd + u;
                let g = |blk: usize| gates[r * 4 * hd + blk * hd + u];
                let (i, f, o) = (sig(g(0)), sig(g(1)), sig(g(3)));
                let t = (g(2) as f64).tanh();
                let cp = c_prev[at] as f64;
                let tc = (f * cp + i * t).tanh();
                let dct = dc0[at] as f64 + dh[at] as f64 * o * (1.0 - tc * tc);
                let want = [
                    dct * t * i * (1.0 - i),
                    dct * cp * f * (1.0 - f),
                    dct * i * (1.0 - t * t),
                    dh[at] as f64 * tc * o * (1.0 - o),
                ];
                for (dc, dg) in [(&dc1, &dg1), (&dc2, &dg2)] {
                    assert!((dc[at] as f64 - dct * f).abs() < 2e-6, "dc at {r},{u}");
                    for (blk, w) in want.iter().enumerate() {
                        let got = dg[r * 4 * hd + blk * hd + u] as f64;
                        assert!(
                            (got - w).abs() < 2e-6,
                            "d gate {blk} at {r},{u}: {got} vs {w}"
                        );
                    }
                }
            }
        }
    }
}
