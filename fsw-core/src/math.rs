//! The transcendental functions of a decision, and the error they add.
//!
//! By default they are `libm`'s (the square root correctly rounded; the
//! decisions match the ground bit for bit). With the feature `fast-math`
//! they are `micromath`'s bit-level approximations, cheaper on the
//! Cortex-M4F (measured in `scripts/firmware-bench.sh`) but far less
//! accurate, and the decision adds their error to its margins:
//!
//! - a square root that bounds a statistic from above (miss distance,
//!   footprint, the surrogate's position error) is taken as
//!   [`sqrt_upper`]: the approximation divided by 1 − [`SQRT_RELATIVE_ERROR`];
//! - a quasi-Monte Carlo sample's mapped input is off by at most
//!   [`sample_map_error`] (absolute, in t ∈ [−1, 1]); the touchdown speed
//!   and impact angle of the sample are then off by at most that times
//!   their Markov derivative bound in the input, which widens the settle
//!   check's margin (see `decision`), so that a sample credited as settling
//!   would also settle with the exact map.
//!
//! The bounds are measured exhaustively on the host (the tests of this
//! module): the square root over two binades (its error depends only on
//! the mantissa and the exponent's parity), the sample maps over every
//! coordinate a Sobol' point of a flight table can have (the first 4,096
//! points have 12-bit coordinates) and a grid of truncations (each bound
//! twice the largest error found there).
//!
//! Measured (docs/decisions.md): `micromath` saves instructions — on the
//! Cortex-M4F sqrt 62 → 20, ln 60 → 46, cos 1,271 → 36 — but its square
//! root is off by 6 %, which moves a truncated-Gaussian sample by up to
//! 0.08 in t; the widened margins then cost more decisions than the
//! instructions are worth. It pays for arcsine inputs (libm's cosine works
//! in soft double precision), not for Gaussian ones.

/// Whether the decisions use the fast approximations (feature
/// `fast-math`).
pub const FAST_MATH: bool = cfg!(feature = "fast-math");

/// Largest relative error of [`sqrt`] (0: `libm` rounds correctly; the
/// bound is applied only with `fast-math`).
#[cfg(not(feature = "fast-math"))]
pub const SQRT_RELATIVE_ERROR: f32 = 0.0;
/// Largest relative error of [`sqrt`]: `micromath`'s bit-level square root
/// (`(bits + 0x3f80_0000) >> 1`) is off by up to 6.07 % on normal inputs
/// (exhaustive over two binades), rounded up.
#[cfg(feature = "fast-math")]
pub const SQRT_RELATIVE_ERROR: f32 = 0.061;

/// Largest absolute error in t of the arcsine sample map with `fast-math`:
/// twice the 0.00109 measured (`micromath`'s cosine).
#[cfg(feature = "fast-math")]
const ARCSINE_MAP_ERROR: f32 = 0.0022;
/// Largest absolute error in t of the truncated-Gaussian sample map with
/// `fast-math`: twice the 0.0785 measured (k = 1.55 σ; the square root of
/// the quantile's tail branch dominates).
#[cfg(feature = "fast-math")]
const GAUSSIAN_MAP_ERROR: f32 = 0.16;

/// √x.
#[inline]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(feature = "fast-math")]
    {
        micromath::F32(x).sqrt().0
    }
    #[cfg(not(feature = "fast-math"))]
    {
        libm::sqrtf(x)
    }
}

/// An upper bound of √x for x ≥ 0 (to f32 rounding): [`sqrt`] itself with `libm`; with
/// `fast-math` the approximation over 1 − [`SQRT_RELATIVE_ERROR`], plus
/// 2⁻⁶² for subnormal inputs (where the bit-level method's relative error
/// is not bounded; √x < 1.1·10⁻¹⁹ there).
#[inline]
pub fn sqrt_upper(x: f32) -> f32 {
    #[cfg(feature = "fast-math")]
    {
        sqrt(x) / (1.0 - SQRT_RELATIVE_ERROR) + 2.168_404_3e-19
    }
    #[cfg(not(feature = "fast-math"))]
    {
        sqrt(x)
    }
}

/// ln x.
#[inline]
pub fn ln(x: f32) -> f32 {
    #[cfg(feature = "fast-math")]
    {
        micromath::F32(x).ln().0
    }
    #[cfg(not(feature = "fast-math"))]
    {
        libm::logf(x)
    }
}

/// cos x.
#[inline]
pub fn cos(x: f32) -> f32 {
    #[cfg(feature = "fast-math")]
    {
        micromath::F32(x).cos().0
    }
    #[cfg(not(feature = "fast-math"))]
    {
        libm::cosf(x)
    }
}

/// Largest absolute error in t ∈ [−1, 1] that the fast functions add to a
/// sample of `measure` (0 without `fast-math`; the uniform map uses none).
pub fn sample_map_error(measure: tables::Measure) -> f32 {
    #[cfg(feature = "fast-math")]
    {
        match measure {
            tables::Measure::Uniform => 0.0,
            tables::Measure::Arcsine => ARCSINE_MAP_ERROR,
            tables::Measure::TruncatedGaussian { .. } => GAUSSIAN_MAP_ERROR,
        }
    }
    #[cfg(not(feature = "fast-math"))]
    {
        let _ = measure;
        0.0
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing)]
    use super::*;
    use crate::measure::SampleMap;
    use tables::Measure;

    /// Every coordinate a Sobol' point of a flight table can have (index
    /// below 4,096: 12-bit coordinates), as `Sobol::unit_f32` gives it.
    fn qmc_coordinates() -> impl Iterator<Item = f32> {
        (0u32..4096).map(|i| crate::sobol::Sobol::unit_f32(i << 20))
    }

    /// The map with libm's functions, for comparison.
    fn exact_map(measure: Measure, u: f32) -> f32 {
        SampleMap::new(measure).apply_with(u, libm::cosf, libm::sqrtf, libm::logf)
    }

    /// √x, less its f32 rounding (half an ulp), in f64.
    fn exact_less_rounding(x: f32) -> f64 {
        f64::from(x).sqrt() * (1.0 - f64::from(f32::EPSILON) / 2.0)
    }

    #[test]
    fn the_square_root_bound_holds_over_two_binades_and_elsewhere() {
        let mut worst = 0.0f64;
        // Exhaustive over [1, 4): every mantissa, both exponent parities.
        let (first, last) = (1.0f32.to_bits(), 4.0f32.to_bits());
        for bits in first..last {
            let x = f32::from_bits(bits);
            let exact = f64::from(x).sqrt();
            let relative = (f64::from(sqrt(x)) - exact).abs() / exact;
            worst = worst.max(relative);
            assert!(
                f64::from(sqrt_upper(x)) >= exact_less_rounding(x),
                "sqrt_upper({x})"
            );
        }
        assert!(
            worst <= f64::from(SQRT_RELATIVE_ERROR) + 1e-7,
            "worst relative error {worst}"
        );
        // The same pattern in every other binade, subnormals and 0 below.
        let mut x = 1.0e-30f32;
        while x < 1.0e30 {
            let exact = f64::from(x).sqrt();
            assert!(
                f64::from(sqrt_upper(x)) >= exact_less_rounding(x),
                "sqrt_upper({x})"
            );
            let relative = (f64::from(sqrt(x)) - exact).abs() / exact;
            assert!(relative <= f64::from(SQRT_RELATIVE_ERROR) + 1e-7, "{x}");
            x *= 1.013;
        }
        for x in [0.0f32, 1.0e-45, 1.0e-40, 1.1e-38] {
            assert!(f64::from(sqrt_upper(x)) >= exact_less_rounding(x), "{x}");
        }
    }

    #[test]
    fn the_sample_maps_are_within_their_bound_at_every_qmc_coordinate() {
        let mut measures = std::vec![Measure::Uniform, Measure::Arcsine];
        for step in 0..=118 {
            let k_sigma = tables::capacity::MIN_K_SIGMA + 0.05 * step as f32;
            measures.push(Measure::TruncatedGaussian {
                k_sigma: k_sigma.min(tables::capacity::MAX_K_SIGMA),
            });
        }
        let mut failures = std::vec::Vec::new();
        for measure in measures {
            let map = SampleMap::new(measure);
            let mut worst = 0.0f32;
            for u in qmc_coordinates() {
                worst = worst.max((map.apply(u) - exact_map(measure, u)).abs());
            }
            let bound = sample_map_error(measure);
            if FAST_MATH {
                if worst * 2.0 > bound {
                    failures.push(std::format!("{measure:?}: worst {worst}, bound {bound}"));
                }
            } else {
                assert_eq!(worst, 0.0, "{measure:?}");
                assert_eq!(bound, 0.0);
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    }
}
