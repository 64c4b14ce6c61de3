//! The multiply-add of the fast kernels (`super::kernels`, `super::rational`), fused or not.

/// `a · b + c`: `f32::mul_add` with `FMA` (one instruction where the caller is compiled with the
/// `fma` target feature, see `super::simd`), else a multiply and an add (the portable build:
/// `mul_add` without hardware FMA would be a libm call).
#[inline(always)]
pub(super) fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}
