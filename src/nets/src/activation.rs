//! The scalar LSTM nonlinearities of the candle path's fused LSTM cell (`sgan::lstm`). The fast
//! path evaluates rational approximations of them (`fast::rational`, within 4e−7 of the exact
//! functions).

/// e^x for f32, branch-free so that loops over it vectorise: Cephes' `expf` (range reduction by ln 2,
/// degree-6 polynomial; relative error below 1e-7), input clamped to [−87, 88] so that 2^n stays a
/// normal number; deliberately without `mul_add`, so that its value does not depend on the
/// instruction set.
#[inline(always)]
pub(crate) fn exp_f32(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5 · 2^23: adding it rounds to the nearest integer n, kept in the low mantissa bits
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let t = x * std::f32::consts::LOG2_E + ROUND;
    let n = t - ROUND;
    let r = x - n * LN2_HI - n * LN2_LO;
    let p = 1.987_569_1e-4_f32;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 1.666_666_5e-1;
    let p = p * r + 0.5;
    let e = p * r * r + r + 1.0;
    // 2^n from the bits of t: (n + 127) << 23, n in [−126, 127]
    let two_n = (t.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(127)) << 23;
    e * f32::from_bits(two_n)
}

/// The logistic function 1 / (1 + e^−x).
#[inline(always)]
pub(crate) fn sigmoid_f32(x: f32) -> f32 {
    1.0 / (1.0 + exp_f32(-x))
}

/// tanh x = 2 σ(2x) − 1.
#[inline(always)]
pub(crate) fn tanh_f32(x: f32) -> f32 {
    2.0 * sigmoid_f32(2.0 * x) - 1.0
}
