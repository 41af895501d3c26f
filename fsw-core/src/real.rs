//! The scalar the flight core computes in: `f32` on board (single-precision
//! FPU), `f64` on the ground, through the same generic code.

use num_traits::{Float, FloatConst};

/// A floating-point scalar usable by the evaluator, moments and sampler.
pub trait Real: Float + FloatConst + Default + core::fmt::Debug + 'static {
    /// Convert from `f64` (rounding to nearest).
    fn of(value: f64) -> Self;
    /// Convert from `f32` (exact).
    fn of_f32(value: f32) -> Self;
    /// Convert to `f64` (exact).
    fn to_f64_lossless(self) -> f64;
    /// Complementary error function, erfc(x) = 1 − erf(x).
    fn erfc(self) -> Self;
    /// Unit roundoff of the type.
    fn unit_roundoff() -> Self;
    /// Zero, as a constant (for `const` buffers).
    const ZERO: Self;
    /// The 8-output planned sum (see `surrogate::EvaluationPlan`) by the
    /// target's own kernel, into `out[..8]`: per term (`addresses[t]` the
    /// addresses of its parent's product and of its basis value), the
    /// product stored in `products[t]` and accumulated with the term's 8
    /// coefficients. False where there is no kernel (the portable loop then
    /// runs); on the Cortex-M4F the kernel is bit for bit that loop.
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    fn planned_sum_8(
        addresses: &[[u32; 2]],
        coefficients: &[Self],
        products: &mut [Self; 2048],
        basis: &[Self; 512],
        out: &mut [Self],
    ) -> bool {
        let _ = (addresses, coefficients, products, basis, out);
        false
    }
    /// One, as a constant.
    const ONE: Self;
}

impl Real for f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    fn planned_sum_8(
        addresses: &[[u32; 2]],
        coefficients: &[f32],
        products: &mut [f32; 2048],
        basis: &[f32; 512],
        out: &mut [f32],
    ) -> bool {
        crate::kernel::planned_sum_8(addresses, coefficients, products, basis, out)
    }
    fn of(value: f64) -> Self {
        value as f32
    }
    fn of_f32(value: f32) -> Self {
        value
    }
    fn to_f64_lossless(self) -> f64 {
        f64::from(self)
    }
    fn erfc(self) -> Self {
        libm::erfcf(self)
    }
    fn unit_roundoff() -> Self {
        f32::EPSILON / 2.0
    }
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
}

impl Real for f64 {
    fn of(value: f64) -> Self {
        value
    }
    fn of_f32(value: f32) -> Self {
        f64::from(value)
    }
    fn to_f64_lossless(self) -> f64 {
        self
    }
    fn erfc(self) -> Self {
        libm::erfc(self)
    }
    fn unit_roundoff() -> Self {
        f64::EPSILON / 2.0
    }
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
}
