//! σ and tanh of the fast kernels as one rational function each, and the LSTM cell's pointwise
//! step with its five nonlinearities sharing two divisions.
//!
//! tanh x ≈ p(x) / q(x) on x clamped to [−c, c], with `p` odd of degree 13 and `q` even of degree 6
//! (Eigen's `generic_fast_tanh_float` coefficients; c = 7.9053, where tanh is 1 − 2.7e−7);
//! σ(x) = (1 + tanh(x/2)) / 2 = (q + p) / 2q at x/2. The maximum absolute error against `f64` is
//! below 3e−7 for both with fused multiply-adds, below 4e−7 unfused (tested on a dense grid below). Against the `exp` + division form of
//! `crate::activation` (what the candle path evaluates) this costs 13 multiply-adds and no `exp`,
//! and since `q ∈ [0.0049, 0.9]` the fractions of a cell multiply out without overflow:
//! `c' = σ(f) c + σ(i) tanh(g)` and `h' = σ(o) tanh(c')` take one division each (two per unit,
//! not five).
//!
//! Everything is branch-free and generic over `FMA` (see `super::madd`), so that loops
//! over it vectorise at the width the caller is compiled for.

use super::madd::madd;

/// The clamp of tanh's argument: beyond it tanh rounds to ±1 within 2.7e−7.
const CLAMP: f32 = 7.905_311;

/// Odd numerator coefficients α1, α3, …, α13.
const ALPHA: [f32; 7] = [
    4.893_524_6e-3,
    6.372_619_5e-4,
    1.485_722_35e-5,
    5.122_297_3e-8,
    -8.604_672e-11,
    2.000_188e-13,
    -2.760_768_4e-16,
];

/// Even denominator coefficients β0, β2, β4, β6.
const BETA: [f32; 4] = [4.893_525e-3, 2.268_434_7e-3, 1.185_347_1e-4, 1.198_258_4e-6];

/// `α_j / (2 · 4^j)` and `2 β_j / 4^j`: the coefficients of `p(x/2)` and `2 q(x/2)` as polynomials
/// in `x` (powers of two: the same values to the bit as evaluating at `x / 2`).
const SIG_ALPHA: [f32; 7] = scaled(ALPHA, 0.5);
const SIG_BETA: [f32; 4] = scaled(BETA, 2.0);

/// `c_j · s / 4^j`.
const fn scaled<const N: usize>(c: [f32; N], s: f32) -> [f32; N] {
    let mut out = c;
    let (mut j, mut f) = (0, s);
    while j < N {
        out[j] = c[j] * f;
        f *= 0.25;
        j += 1;
    }
    out
}

/// `(x · Σ a_j x^2j, Σ b_j x^2j)` for `x` clamped to `[−clamp, clamp]`.
#[inline(always)]
fn odd_even<const FMA: bool>(x: f32, clamp: f32, a: &[f32; 7], b: &[f32; 4]) -> (f32, f32) {
    let x = x.clamp(-clamp, clamp);
    let x2 = x * x;
    let mut p = a[6];
    for &c in a[..6].iter().rev() {
        p = madd::<FMA>(p, x2, c);
    }
    let mut q = b[3];
    for &c in b[..3].iter().rev() {
        q = madd::<FMA>(q, x2, c);
    }
    (x * p, q)
}

/// `(p, q)` with `tanh x ≈ p / q`.
#[inline(always)]
pub(super) fn tanh_pq<const FMA: bool>(x: f32) -> (f32, f32) {
    odd_even::<FMA>(x, CLAMP, &ALPHA, &BETA)
}

/// `(n, d)` with `σ(x) ≈ n / d`: `(q + p, 2q)` of [`tanh_pq`] at `x / 2`.
#[inline(always)]
fn sigmoid_nd<const FMA: bool>(x: f32) -> (f32, f32) {
    let (p, d) = odd_even::<FMA>(x, 2.0 * CLAMP, &SIG_ALPHA, &SIG_BETA);
    (madd::<FMA>(0.5, d, p), d)
}

/// tanh x (one division).
#[inline(always)]
pub(super) fn tanh<const FMA: bool>(x: f32) -> f32 {
    let (p, q) = tanh_pq::<FMA>(x);
    p / q
}

/// σ(x) = 1 / (1 + e^−x) (one division).
#[inline(always)]
pub(super) fn sigmoid<const FMA: bool>(x: f32) -> f32 {
    let (n, d) = sigmoid_nd::<FMA>(x);
    n / d
}

/// One unit of the LSTM cell: gate pre-activations `i, f, g, o` and the previous cell state `c`
/// give `(c', h')` with `c' = σ(f) c + σ(i) tanh(g)`, `h' = σ(o) tanh(c')`, as
/// `c' = (n_f c d_i q_g + n_i p_g d_f) / (d_f d_i q_g)` and `h' = n_o p_c / (d_o q_c)`.
#[inline(always)]
pub(super) fn lstm_unit<const FMA: bool>(i: f32, f: f32, g: f32, o: f32, c: f32) -> (f32, f32) {
    let (ni, di) = sigmoid_nd::<FMA>(i);
    let (nf, df) = sigmoid_nd::<FMA>(f);
    let (pg, qg) = tanh_pq::<FMA>(g);
    let (no, d_o) = sigmoid_nd::<FMA>(o);
    let di_qg = di * qg;
    let cn = madd::<FMA>(nf * c, di_qg, ni * pg * df) / (df * di_qg);
    let (pc, qc) = tanh_pq::<FMA>(cn);
    (cn, no * pc / (d_o * qc))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig(x: f64) -> f64 {
        1.0 / (1.0 + (-x).exp())
    }

    /// Largest |approx(x) − exact(x)| over 2·10⁶ + 1 points of [−20, 20], fused and unfused.
    fn max_err(approx: impl Fn(f32) -> f32, exact: impl Fn(f64) -> f64) -> f64 {
        let n = 2_000_000;
        (0..=n)
            .map(|k| {
                let x = -20.0 + 40.0 * k as f32 / n as f32;
                (approx(x) as f64 - exact(x as f64)).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn tanh_and_sigmoid_within_4e7_of_f64_on_a_dense_grid() {
        for (name, e, bound) in [
            ("tanh fused", max_err(tanh::<true>, f64::tanh), 3e-7),
            ("tanh unfused", max_err(tanh::<false>, f64::tanh), 4e-7),
            ("sigmoid fused", max_err(sigmoid::<true>, sig), 3e-7),
            ("sigmoid unfused", max_err(sigmoid::<false>, sig), 4e-7),
        ] {
            assert!(e < bound, "{name}: max abs error {e:e}");
        }
        // the ends: exactly ±1 / 0..1 in range, and odd / symmetric
        for x in [0.0f32, 1e-3, 0.5, 3.0, 30.0, 1e6] {
            assert_eq!(tanh::<true>(-x), -tanh::<true>(x));
            let s = sigmoid::<true>(x) as f64 + sigmoid::<true>(-x) as f64;
            assert!((s - 1.0).abs() < 3e-7, "σ({x}) + σ(−{x}) = {s}");
        }
        assert!(tanh::<true>(f32::INFINITY) <= 1.0 && sigmoid::<true>(-1e30) >= 0.0);
    }

    /// The folded σ coefficients give the very values of `tanh_pq` at `x / 2`.
    #[test]
    fn folded_sigmoid_equals_tanh_at_half() {
        for k in -4000..=4000 {
            let x = k as f32 * 0.005 + 1e-4;
            let (p, q) = tanh_pq::<true>(0.5 * x);
            assert_eq!(sigmoid_nd::<true>(x), (q + p, 2.0 * q), "x = {x}");
        }
    }

    #[test]
    fn lstm_unit_matches_f64() {
        let mut s = 12_345u32;
        let mut r = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        for _ in 0..200_000 {
            let (i, f, g, o) = (12.0 * r(), 12.0 * r(), 12.0 * r(), 12.0 * r());
            let c = 5.0 * r();
            let cx = sig(f as f64) * c as f64 + sig(i as f64) * (g as f64).tanh();
            let hx = sig(o as f64) * cx.tanh();
            for (cn, hn) in [
                lstm_unit::<true>(i, f, g, o, c),
                lstm_unit::<false>(i, f, g, o, c),
            ] {
                // σ's error scales with |c| in σ(f) c
                assert!(
                    (cn as f64 - cx).abs() < 6e-7 + 3e-7 * c.abs() as f64,
                    "c' {cn} vs {cx}"
                );
                assert!((hn as f64 - hx).abs() < 1e-6, "h' {hn} vs {hx}");
            }
        }
    }
}
