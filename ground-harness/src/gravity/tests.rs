//! Cross-model checks of the gravity models: every acceleration is the
//! gradient of its potential, and the spherical-harmonic series of an
//! ellipsoid converges to the exact ellipsoid field.

use super::test_support::{
    DIDYMOS_SEMI_AXES, DIMORPHOS_SEMI_AXES, SplitMix64, fibonacci_directions,
    finite_difference_gradient, norm, on_scaled_ellipsoid, relative_vector_error,
};
use super::{GravityError, GravityModel, StokesCoefficients};

/// A model with the points to test it at.
struct ModelCase {
    name: String,
    model: GravityModel,
    points: Vec<[f64; 3]>,
}

/// Every kind of model, with points to test it at (all outside the body for
/// the ellipsoid-shaped ones, some within 1–10 % of the surface, plus interior
/// points for the exact ellipsoid).
fn models_and_points() -> Result<Vec<ModelCase>, GravityError> {
    let mut rng = SplitMix64::new(21);
    let [a, b, c] = DIMORPHOS_SEMI_AXES;
    let [big_a, big_b, big_c] = DIDYMOS_SEMI_AXES;
    let mut cases = Vec::new();

    let spread = |rng: &mut SplitMix64, axes: [f64; 3], low: f64, high: f64, count: usize| {
        (0..count)
            .map(|_| {
                let scale = rng.between(low, high);
                on_scaled_ellipsoid(axes, rng.direction(), scale)
            })
            .collect::<Vec<_>>()
    };

    let mut far = spread(&mut rng, DIMORPHOS_SEMI_AXES, 1.5, 20.0, 20);
    far.push([0.0, 0.0, 3.0 * c]);
    cases.push(ModelCase {
        name: "point mass".to_string(),
        model: GravityModel::PointMass,
        points: far,
    });

    for degree in [2, 4, 8] {
        let mut points = spread(&mut rng, DIMORPHOS_SEMI_AXES, 1.01, 1.1, 10);
        points.extend(spread(&mut rng, DIMORPHOS_SEMI_AXES, 1.1, 20.0, 10));
        points.push([0.0, 0.0, 1.05 * c]);
        cases.push(ModelCase {
            name: format!("Dimorphos SH degree {degree}"),
            model: GravityModel::spherical_harmonics_from_ellipsoid(a, b, c, degree)?,
            points,
        });
    }

    // A field with every C and S of degree ≤ 10 set (odd, tesseral, sine).
    let degree = 10;
    let mut set = StokesCoefficients::new(1.0, degree, degree)?;
    for n in 1..=degree {
        for m in 0..=n {
            let size: f64 = 0.05 * (n - m + 1..=n + m).map(|k| 1.0 / k as f64).product::<f64>();
            let sine = if m == 0 {
                0.0
            } else {
                size * rng.between(-1.0, 1.0)
            };
            set.set(n, m, size * rng.between(-1.0, 1.0), sine)?;
        }
    }
    let points = (0..20)
        .map(|_| {
            let distance = rng.between(1.1, 10.0);
            rng.direction().map(|d| d * distance)
        })
        .collect();
    cases.push(ModelCase {
        name: "random SH degree 10".to_string(),
        model: GravityModel::spherical_harmonics(set),
        points,
    });

    for (name, axes) in [
        ("Dimorphos ellipsoid", [a, b, c]),
        ("Didymos ellipsoid", [big_a, big_b, big_c]),
    ] {
        let mut points = spread(&mut rng, axes, 1.01, 1.1, 15);
        points.extend(spread(&mut rng, axes, 1.1, 30.0, 10));
        points.extend(spread(&mut rng, axes, 0.1, 0.99, 5));
        points.push([0.0, 0.0, 1.02 * axes[2]]);
        points.push([1.02 * axes[0], 0.0, 0.0]);
        cases.push(ModelCase {
            name: name.to_string(),
            model: GravityModel::ellipsoid(axes[0], axes[1], axes[2])?,
            points,
        });
    }
    Ok(cases)
}

#[test]
fn acceleration_is_gradient_of_potential_for_every_model() -> Result<(), GravityError> {
    // Reference: central differences of the potential with step h = 1e-5·|r|.
    // Truncation error ~ (h/d)² with d the distance to the nearest
    // singularity or surface (≥ 1 % of |r| here), round-off ~ ε/(h/|r|) ≈ 1e-11:
    // tolerance 1e-7 relative to |∇U|.
    for ModelCase {
        name,
        model,
        points,
    } in models_and_points()?
    {
        let mut worst: f64 = 0.0;
        for r in points {
            let step = 1e-5 * norm(r);
            let reference = finite_difference_gradient(&model, r, step);
            let (potential, acceleration) = model.potential_and_acceleration(r);
            let error = relative_vector_error(acceleration, reference);
            worst = worst.max(error);
            assert!(error < 1e-7, "{name} at {r:?}: relative error {error:e}");
            // The combined call agrees with the separate ones.
            assert!(relative_vector_error(model.acceleration(r), acceleration) < 1e-15);
            assert!(((model.potential(r) - potential) / potential).abs() < 1e-15);
        }
        println!("{name:<24} max |g − ∇U_fd|/|g| = {worst:.2e}");
    }
    Ok(())
}

/// Largest relative acceleration error of `series` against `exact` over
/// `directions`, at `distance` from the centre.
fn max_relative_error(
    series: &GravityModel,
    exact: &GravityModel,
    directions: &[[f64; 3]],
    distance: f64,
) -> f64 {
    directions
        .iter()
        .map(|direction| {
            let r = direction.map(|d| d * distance);
            relative_vector_error(series.acceleration(r), exact.acceleration(r))
        })
        .fold(0.0, f64::max)
}

#[test]
fn spherical_harmonics_converge_to_exact_ellipsoid() -> Result<(), GravityError> {
    // Reference: the exact Dimorphos ellipsoid. Measured: the largest relative
    // acceleration error of the degree-2, 4, 6, 8 series over 400 directions at
    // 3, 5 and 10 times the largest semi-axis a (the Brillouin radius). It
    // must decrease with degree and with distance and stay under the bounds
    // below (about twice the measured values).
    let [a, b, c] = DIMORPHOS_SEMI_AXES;
    let exact = GravityModel::ellipsoid(a, b, c)?;
    let directions = fibonacci_directions(400);
    let degrees = [2, 4, 6, 8];
    let distances = [3.0, 5.0, 10.0];
    let bounds = [
        [3e-3, 4e-4, 3e-5],
        [1.5e-4, 7e-6, 1.1e-7],
        [7e-6, 1.3e-7, 5e-10],
        [4e-7, 2.5e-9, 3e-12],
    ];
    println!(
        "max relative acceleration error, SH vs exact ellipsoid (Dimorphos), r in units of a = {a} m"
    );
    println!("degree      r = 3a      r = 5a     r = 10a");
    let mut previous_row: Option<[f64; 3]> = None;
    for (degree, row_bounds) in degrees.into_iter().zip(bounds) {
        let series = GravityModel::spherical_harmonics_from_ellipsoid(a, b, c, degree)?;
        let row = distances.map(|k| max_relative_error(&series, &exact, &directions, k * a));
        println!(
            "{degree:>6}  {:>10.3e}  {:>10.3e}  {:>10.3e}",
            row[0], row[1], row[2]
        );
        for (column, (&error, bound)) in row.iter().zip(row_bounds).enumerate() {
            assert!(
                error < bound,
                "degree {degree} at {}a: {error:e} >= {bound:e}",
                distances[column]
            );
        }
        assert!(
            row[0] > row[1] && row[1] > row[2],
            "degree {degree}: error must fall with distance"
        );
        if let Some(previous) = previous_row {
            for column in 0..3 {
                assert!(
                    row[column] < previous[column],
                    "error must fall with degree"
                );
            }
        }
        previous_row = Some(row);
    }
    Ok(())
}

#[test]
fn degree_four_error_near_dimorphos_surface() -> Result<(), GravityError> {
    // Measured, not hidden: near and inside the Brillouin sphere (r ≤ a) the
    // series is not a convergent approximation of the exact field. Points at
    // 1.0, 1.05 and 1.1 times the surface along the long axis (x), the
    // intermediate axis (y) and the poles (z). Degrees 2 and 8 are printed for
    // comparison. The degree-4 bounds only guard against regressions (about
    // twice the measured values).
    let [a, b, c] = DIMORPHOS_SEMI_AXES;
    let exact = GravityModel::ellipsoid(a, b, c)?;
    let cases = [
        ("long axis +x", [a, 0.0, 0.0]),
        ("intermediate +y", [0.0, b, 0.0]),
        ("pole +z", [0.0, 0.0, c]),
    ];
    let degree_four_bounds = [
        [5.5e-2, 4e-2, 3e-2],
        [5e-2, 3.5e-2, 2.5e-2],
        [1.2, 0.9, 0.7],
    ];
    let scales = [1.0, 1.05, 1.1];
    println!("SH vs exact ellipsoid near the Dimorphos surface: relative acceleration error");
    println!(
        "{:<18} {:>6} {:>10} {:>10} {:>10}   (U error at 1.00×)",
        "direction", "degree", "1.00×", "1.05×", "1.10×"
    );
    for degree in [2, 4, 8] {
        let series = GravityModel::spherical_harmonics_from_ellipsoid(a, b, c, degree)?;
        for ((name, surface), bounds) in cases.into_iter().zip(degree_four_bounds) {
            let errors = scales.map(|scale| {
                let r = surface.map(|x| x * scale);
                relative_vector_error(series.acceleration(r), exact.acceleration(r))
            });
            let potential_error = (series.potential(surface) - exact.potential(surface)).abs()
                / exact.potential(surface);
            println!(
                "{name:<18} {degree:>6} {:>10.3e} {:>10.3e} {:>10.3e}   ({potential_error:.3e})",
                errors[0], errors[1], errors[2]
            );
            for (&error, bound) in errors.iter().zip(bounds) {
                assert!(error.is_finite(), "{name}, degree {degree}: {error}");
                if degree == 4 {
                    assert!(error < bound, "{name}: {error:e} >= {bound:e}");
                }
            }
        }
    }
    Ok(())
}

#[test]
fn explicit_rows_equal_derived_ellipsoid_coefficients() -> Result<(), GravityError> {
    // Reference: the degree-2 Dimorphos set derived from the semi-axes. The
    // same numbers entered as explicit rows must give the same field.
    // Tolerance 1e-15 relative.
    let [a, b, c] = DIMORPHOS_SEMI_AXES;
    let derived = super::ellipsoid_stokes_coefficients(a, b, c, 2)?;
    let explicit = GravityModel::spherical_harmonics_from_rows(
        derived.reference_radius(),
        &[
            vec![1.0],
            vec![0.0, 0.0],
            vec![derived.cosine(2, 0), 0.0, derived.cosine(2, 2)],
        ],
        &[vec![0.0], vec![0.0, 0.0], vec![0.0, 0.0, 0.0]],
    )?;
    let derived = GravityModel::spherical_harmonics(derived);
    for direction in fibonacci_directions(50) {
        let r = direction.map(|d| d * 2.0 * a);
        let (u_explicit, g_explicit) = explicit.potential_and_acceleration(r);
        let (u_derived, g_derived) = derived.potential_and_acceleration(r);
        assert!(((u_explicit - u_derived) / u_derived).abs() < 1e-15);
        assert!(relative_vector_error(g_explicit, g_derived) < 1e-15);
    }
    Ok(())
}
