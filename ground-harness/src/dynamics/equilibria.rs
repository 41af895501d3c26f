//! Collinear libration points L1, L2, L3 on the synodic x axis.
//!
//! For two point masses they are the real roots of Szebehely's quintics
//! (V. Szebehely, *Theory of Orbits*, 1967, §4.4) in the distance `γ` from the
//! nearer body:
//!
//! ```text
//! L1: γ⁵ − (3 − μ)γ⁴ + (3 − 2μ)γ³ − μγ² + 2μγ − μ = 0,             x = 1 − μ − γ
//! L2: γ⁵ + (3 − μ)γ⁴ + (3 − 2μ)γ³ − μγ² − 2μγ − μ = 0,             x = 1 − μ + γ
//! L3: γ⁵ + (2 + μ)γ⁴ + (1 + 2μ)γ³ − (1 − μ)γ² − 2(1 − μ)γ − (1 − μ) = 0,   x = −μ − γ
//! ```
//!
//! (γ from the secondary for L1 and L2, from the primary for L3). Each has
//! exactly one root in `(0, 1)`, found by Newton's method safeguarded by
//! bisection on `[0, 1]`.
//!
//! For extended bodies ([`Cr3bp::collinear_point_x`]) the point is the zero of
//! `∂Ω/∂x` along the x axis, found by Newton's method (second derivative by
//! central differences of the analytic gradient) safeguarded by a bracket,
//! started at the point-mass solution.

use std::fmt;

use super::{Cr3bp, DynamicsError};

/// One of the three collinear libration points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CollinearPoint {
    /// Between the bodies.
    L1,
    /// Beyond the secondary.
    L2,
    /// Beyond the primary.
    L3,
}

impl fmt::Display for CollinearPoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::L1 => "L1",
            Self::L2 => "L2",
            Self::L3 => "L3",
        })
    }
}

/// Coefficients of Szebehely's quintic for `point`, highest power first:
/// `[1, c₄, c₃, c₂, c₁, c₀]` of `γ⁵ + c₄γ⁴ + … + c₀`.
#[must_use]
pub fn collinear_quintic(mu: f64, point: CollinearPoint) -> [f64; 6] {
    match point {
        CollinearPoint::L1 => [1.0, -(3.0 - mu), 3.0 - 2.0 * mu, -mu, 2.0 * mu, -mu],
        CollinearPoint::L2 => [1.0, 3.0 - mu, 3.0 - 2.0 * mu, -mu, -2.0 * mu, -mu],
        CollinearPoint::L3 => [
            1.0,
            2.0 + mu,
            1.0 + 2.0 * mu,
            -(1.0 - mu),
            -2.0 * (1.0 - mu),
            -(1.0 - mu),
        ],
    }
}

/// A polynomial (highest power first) and its derivative at `x`, by Horner's rule.
fn polynomial_and_derivative(coefficients: &[f64], x: f64) -> (f64, f64) {
    coefficients.iter().fold((0.0, 0.0), |(value, slope), &c| {
        (value * x + c, slope * x + value)
    })
}

/// Largest number of safeguarded Newton iterations; bisection alone halves a
/// bracket of width 1 to the stopping resolution in about 50.
const MAX_ITERATIONS: usize = 200;

/// Root of `f` in the bracket `[lo, hi]` (with `f(lo)`, `f(hi)` of opposite
/// signs), by Newton's method from `guess`, falling back to bisection
/// whenever a step would leave the bracket. `f` returns the value and the
/// derivative. Returns `None` if the bracket does not change sign or the
/// iteration does not settle.
fn safeguarded_newton<F: FnMut(f64) -> (f64, f64)>(
    mut f: F,
    mut lo: f64,
    mut hi: f64,
    guess: f64,
) -> Option<f64> {
    let (f_lo, _) = f(lo);
    let (f_hi, _) = f(hi);
    if f_lo == 0.0 {
        return Some(lo);
    }
    if f_hi == 0.0 {
        return Some(hi);
    }
    if f_lo.signum() == f_hi.signum() || !(f_lo.is_finite() && f_hi.is_finite()) {
        return None;
    }
    let lo_sign = f_lo.signum();
    let mut x = if guess > lo && guess < hi {
        guess
    } else {
        0.5 * (lo + hi)
    };
    for _ in 0..MAX_ITERATIONS {
        let (value, slope) = f(x);
        if value == 0.0 {
            return Some(x);
        }
        if value.signum() == lo_sign {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - value / slope;
        let next = if slope != 0.0 && newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        // Positions and distances here are of order 1 (units of L).
        let resolution = 4.0 * f64::EPSILON * x.abs().max(1.0);
        if (next - x).abs() <= resolution || (hi - lo) <= resolution {
            return Some(next);
        }
        x = next;
    }
    None
}

/// Distance `γ` of a collinear point of the point-mass CR3BP from the
/// nearer body (the secondary for L1, L2; the primary for L3): the root of
/// [`collinear_quintic`] in `(0, 1)`.
pub fn point_mass_collinear_distance(mu: f64, point: CollinearPoint) -> Result<f64, DynamicsError> {
    if !(mu > 0.0 && mu <= 0.5) {
        return Err(DynamicsError::MassRatio(mu));
    }
    let coefficients = collinear_quintic(mu, point);
    let hill = (mu / 3.0).cbrt();
    let guess = match point {
        CollinearPoint::L1 => hill * (1.0 - hill / 3.0),
        CollinearPoint::L2 => hill * (1.0 + hill / 3.0),
        CollinearPoint::L3 => 1.0 - 7.0 * mu / 12.0,
    };
    safeguarded_newton(
        |gamma| polynomial_and_derivative(&coefficients, gamma),
        0.0,
        1.0,
        guess,
    )
    .ok_or(DynamicsError::EquilibriumNotFound {
        point,
        reason: "the quintic's root in (0, 1) did not converge",
    })
}

/// Synodic x coordinate of a collinear point of the point-mass CR3BP with
/// mass ratio `mu` (units of `L`).
pub fn point_mass_collinear_x(mu: f64, point: CollinearPoint) -> Result<f64, DynamicsError> {
    let gamma = point_mass_collinear_distance(mu, point)?;
    Ok(match point {
        CollinearPoint::L1 => 1.0 - mu - gamma,
        CollinearPoint::L2 => 1.0 - mu + gamma,
        CollinearPoint::L3 => -mu - gamma,
    })
}

/// Relative step of the central difference for `∂²Ω/∂x²`.
const CURVATURE_STEP: f64 = 1e-6;

/// Largest number of bracket doublings around the starting point.
const MAX_BRACKET_DOUBLINGS: usize = 80;

impl Cr3bp {
    /// Synodic x coordinate (units of `L`) of the collinear point `point` for
    /// this system's gravity models, at time `t`: the zero of `∂Ω/∂x(x, 0, 0)`
    /// in the point's interval (L1 between the centres, L2 beyond the
    /// secondary, L3 beyond the primary) nearest the point-mass solution.
    ///
    /// It is an equilibrium of the motion when the field is time-independent
    /// and symmetric about the xz plane (so that `∂Ω/∂y = ∂Ω/∂z = 0` on the x
    /// axis), e.g. aligned ellipsoids or harmonics without `S_nm` terms with
    /// the primary frozen at phase 0. For a rotating, non-axisymmetric
    /// primary it is the instantaneous point at time `t`.
    pub fn collinear_point_x(&self, point: CollinearPoint, t: f64) -> Result<f64, DynamicsError> {
        let mu = self.mu();
        let guess = point_mass_collinear_x(mu, point)?;
        let (lower_limit, upper_limit) = match point {
            CollinearPoint::L1 => (-mu, 1.0 - mu),
            CollinearPoint::L2 => (1.0 - mu, f64::INFINITY),
            CollinearPoint::L3 => (f64::NEG_INFINITY, -mu),
        };
        let slope = |x: f64| self.effective_potential_gradient(t, [x, 0.0, 0.0])[0];
        let inside = |x: f64| x > lower_limit && x < upper_limit;

        let mut width = 1e-6;
        let mut bracket = None;
        for _ in 0..MAX_BRACKET_DOUBLINGS {
            let (lo, hi) = (guess - width, guess + width);
            if !(inside(lo) && inside(hi)) {
                break;
            }
            let (g_lo, g_hi) = (slope(lo), slope(hi));
            if g_lo.is_finite() && g_hi.is_finite() && g_lo.signum() != g_hi.signum() {
                bracket = Some((lo, hi));
                break;
            }
            width *= 2.0;
        }
        let (lo, hi) = bracket.ok_or(DynamicsError::EquilibriumNotFound {
            point,
            reason: "∂Ω/∂x does not change sign near the point-mass solution",
        })?;
        safeguarded_newton(
            |x| {
                let h = CURVATURE_STEP * x.abs().max(1.0);
                let curvature = (slope(x + h) - slope(x - h)) / (2.0 * h);
                (slope(x), curvature)
            },
            lo,
            hi,
            guess,
        )
        .ok_or(DynamicsError::EquilibriumNotFound {
            point,
            reason: "Newton's iteration on ∂Ω/∂x did not converge",
        })
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error;

    use super::*;
    use crate::dynamics::PrimarySpin;
    use crate::gravity::GravityModel;

    /// Default mass ratio (model.md §1).
    const MU: f64 = 0.0093;

    /// Minimal complex arithmetic for the Durand–Kerner reference.
    #[derive(Debug, Clone, Copy)]
    struct Complex {
        re: f64,
        im: f64,
    }

    impl Complex {
        fn mul(self, other: Self) -> Self {
            Self {
                re: self.re * other.re - self.im * other.im,
                im: self.re * other.im + self.im * other.re,
            }
        }
        fn sub(self, other: Self) -> Self {
            Self {
                re: self.re - other.re,
                im: self.im - other.im,
            }
        }
        fn div(self, other: Self) -> Self {
            let denominator = other.re * other.re + other.im * other.im;
            Self {
                re: (self.re * other.re + self.im * other.im) / denominator,
                im: (self.im * other.re - self.re * other.im) / denominator,
            }
        }
        fn abs(self) -> f64 {
            self.re.hypot(self.im)
        }
    }

    /// All roots of a monic polynomial (highest power first) by the
    /// Durand–Kerner (Weierstrass) simultaneous iteration: an independent
    /// method from the safeguarded Newton iteration under test.
    fn durand_kerner(coefficients: &[f64; 6]) -> [Complex; 5] {
        let evaluate = |z: Complex| {
            coefficients
                .iter()
                .fold(Complex { re: 0.0, im: 0.0 }, |acc, &c| {
                    let product = acc.mul(z);
                    Complex {
                        re: product.re + c,
                        im: product.im,
                    }
                })
        };
        let seed = Complex { re: 0.4, im: 0.9 };
        let mut roots = [Complex { re: 1.0, im: 0.0 }; 5];
        let mut power = Complex { re: 1.0, im: 0.0 };
        for root in &mut roots {
            *root = power;
            power = power.mul(seed);
        }
        for _ in 0..500 {
            let previous = roots;
            for i in 0..5 {
                let mut denominator = Complex { re: 1.0, im: 0.0 };
                for j in 0..5 {
                    if i != j {
                        denominator = denominator.mul(roots[i].sub(roots[j]));
                    }
                }
                roots[i] = roots[i].sub(evaluate(roots[i]).div(denominator));
            }
            let change: f64 = (0..5).map(|i| roots[i].sub(previous[i]).abs()).sum();
            if change < 1e-17 {
                break;
            }
        }
        roots
    }

    /// The collinear force balance `∂Ω/∂x` on the x axis for point masses,
    /// written directly (not via the polynomial).
    fn force_balance(mu: f64, x: f64) -> f64 {
        let d1 = x + mu;
        let d2 = x - 1.0 + mu;
        x - (1.0 - mu) * d1 / d1.abs().powi(3) - mu * d2 / d2.abs().powi(3)
    }

    /// Bisection of the force balance on `[lo, hi]` to `f64` resolution.
    fn bisect_force_balance(mu: f64, mut lo: f64, mut hi: f64) -> f64 {
        let lo_sign = force_balance(mu, lo).signum();
        assert_ne!(lo_sign, force_balance(mu, hi).signum());
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if force_balance(mu, mid).signum() == lo_sign {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn point_mass_points_match_polynomial_roots_and_force_balance() -> Result<(), DynamicsError> {
        // References: (a) the real root in (0, 1) of the same quintic by
        // Durand–Kerner, tolerance 1e-13; (b) bisection on the force balance
        // ∂Ω/∂x = 0 (a different formulation), tolerance 1e-13.
        for mu in [MU, 0.0093 + 0.0013, 0.01215, 0.1, 0.5] {
            for point in [CollinearPoint::L1, CollinearPoint::L2, CollinearPoint::L3] {
                let gamma = point_mass_collinear_distance(mu, point)?;
                let x = point_mass_collinear_x(mu, point)?;
                let roots = durand_kerner(&collinear_quintic(mu, point));
                let real_in_unit: Vec<f64> = roots
                    .iter()
                    .filter(|z| z.im.abs() < 1e-9 && z.re > 0.0 && z.re < 1.0)
                    .map(|z| z.re)
                    .collect();
                assert_eq!(real_in_unit.len(), 1, "{point} μ = {mu}: {roots:?}");
                let (lo, hi) = match point {
                    CollinearPoint::L1 => (-mu + 1e-9, 1.0 - mu - 1e-9),
                    CollinearPoint::L2 => (1.0 - mu + 1e-9, 3.0),
                    CollinearPoint::L3 => (-3.0, -mu - 1e-9),
                };
                let bisected = bisect_force_balance(mu, lo, hi);
                let polynomial_error = (gamma - real_in_unit[0]).abs();
                let balance_error = (x - bisected).abs();
                println!(
                    "μ = {mu}: {point} x = {x:.15}, γ = {gamma:.15}; |γ − Durand–Kerner| = {polynomial_error:.1e}, |x − bisection| = {balance_error:.1e}"
                );
                assert!(polynomial_error < 1e-13);
                assert!(balance_error < 1e-13);
            }
        }
        Ok(())
    }

    #[test]
    fn point_mass_points_match_small_mu_series() -> Result<(), DynamicsError> {
        // Reference: Szebehely's series in α = (μ/(3(1 − μ)))^(1/3),
        // γ₁ = α − α²/3 − α³/9 − 23α⁴/81, γ₂ = α + α²/3 − α³/9 − 31α⁴/81,
        // truncated after α⁴; tolerance 2α⁵ (the first omitted order).
        for mu in [MU, 1e-3, 1e-5] {
            let alpha = (mu / (3.0 * (1.0 - mu))).cbrt();
            let series_l1 =
                alpha - alpha.powi(2) / 3.0 - alpha.powi(3) / 9.0 - 23.0 * alpha.powi(4) / 81.0;
            let series_l2 =
                alpha + alpha.powi(2) / 3.0 - alpha.powi(3) / 9.0 - 31.0 * alpha.powi(4) / 81.0;
            let gamma_1 = point_mass_collinear_distance(mu, CollinearPoint::L1)?;
            let gamma_2 = point_mass_collinear_distance(mu, CollinearPoint::L2)?;
            let tolerance = 2.0 * alpha.powi(5);
            println!(
                "μ = {mu}: γ1 = {gamma_1:.10} (series {series_l1:.10}, diff {:.2e}), γ2 = {gamma_2:.10} (series {series_l2:.10}, diff {:.2e}), tolerance {tolerance:.1e}",
                gamma_1 - series_l1,
                gamma_2 - series_l2
            );
            assert!((gamma_1 - series_l1).abs() < tolerance);
            assert!((gamma_2 - series_l2).abs() < tolerance);
        }
        Ok(())
    }

    #[test]
    fn general_newton_reproduces_point_masses_for_spheres() -> Result<(), Box<dyn Error>> {
        // Reference: the quintic roots. A homogeneous sphere's exterior field
        // is a point mass's, so the general Newton iteration on ∂Ω/∂x with a
        // spherical Didymos and Dimorphos must land on the same points.
        // Tolerance 1e-12 (the finite-difference curvature only affects the
        // convergence rate, not the root).
        let sphere = |radius: f64| GravityModel::ellipsoid(radius, radius, radius);
        let system = Cr3bp::new(MU, sphere(0.3)?, sphere(0.07)?, PrimarySpin::frozen(0.0))?;
        let point_masses = Cr3bp::point_masses(MU)?;
        for point in [CollinearPoint::L1, CollinearPoint::L2, CollinearPoint::L3] {
            let reference = point_mass_collinear_x(MU, point)?;
            let spheres = system.collinear_point_x(point, 0.0)?;
            let points = point_masses.collinear_point_x(point, 0.0)?;
            println!(
                "{point}: quintic {reference:.15}, spheres {spheres:.15} (diff {:.1e}), point masses via Newton {points:.15} (diff {:.1e})",
                spheres - reference,
                points - reference
            );
            assert!((spheres - reference).abs() < 1e-12);
            assert!((points - reference).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn extended_bodies_shift_the_points_and_zero_the_gradient() -> Result<(), Box<dyn Error>> {
        // Reference: ∂Ω/∂x = 0 at the returned point (tolerance 1e-13), and
        // the exact-ellipsoid and degree-8 harmonic fields of the same bodies
        // agree on the points (both valid outside the Brillouin spheres where
        // L1/L2 lie; tolerance 1e-6 in L, the size of the truncation error).
        let (didymos, dimorphos) = ([425.5, 424.5, 310.0], [88.5, 87.0, 58.0]);
        let scale = |axes: [f64; 3]| axes.map(|axis| axis / 1144.0);
        let [a1, b1, c1] = scale(didymos);
        let [a2, b2, c2] = scale(dimorphos);
        let exact = Cr3bp::new(
            MU,
            GravityModel::ellipsoid(a1, b1, c1)?,
            GravityModel::ellipsoid(a2, b2, c2)?,
            PrimarySpin::frozen(0.0),
        )?;
        let series = Cr3bp::new(
            MU,
            GravityModel::spherical_harmonics_from_ellipsoid(a1, b1, c1, 8)?,
            GravityModel::spherical_harmonics_from_ellipsoid(a2, b2, c2, 8)?,
            PrimarySpin::frozen(0.0),
        )?;
        for point in [CollinearPoint::L1, CollinearPoint::L2] {
            let point_mass = point_mass_collinear_x(MU, point)?;
            let x_exact = exact.collinear_point_x(point, 0.0)?;
            let x_series = series.collinear_point_x(point, 0.0)?;
            let residual = exact.effective_potential_gradient(0.0, [x_exact, 0.0, 0.0])[0];
            println!(
                "{point}: point mass {point_mass:.10}, exact ellipsoids {x_exact:.10} (shift {:.3} m), SH degree 8 {x_series:.10} (diff {:.1e}); ∂Ω/∂x residual {residual:.1e}",
                (x_exact - point_mass) * 1144.0,
                x_series - x_exact
            );
            assert!(residual.abs() < 1e-13);
            assert!((x_series - x_exact).abs() < 1e-6);
            assert!((x_exact - point_mass).abs() > 1e-5);
        }
        Ok(())
    }

    #[test]
    fn invalid_mass_ratio_is_refused() {
        assert_eq!(
            point_mass_collinear_x(0.0, CollinearPoint::L1),
            Err(DynamicsError::MassRatio(0.0))
        );
        assert!(point_mass_collinear_x(0.7, CollinearPoint::L2).is_err());
    }
}
