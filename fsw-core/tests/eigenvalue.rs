//! The decision's largest eigenvalue of the 3×3 landing-position
//! covariance (nalgebra's symmetric eigen-solver in f32) against nalgebra
//! in f64 on the same f32 matrices, over spectra with equal and vanishing
//! eigenvalues and scales from 1e−6 to 1e4, and against the closed form
//! it replaced (Smith 1961, kept here as the comparison: its error reached
//! 1,761 ε with two equal largest eigenvalues).

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use fsw_core::decision::largest_eigenvalue_symmetric3;
use nalgebra::{Matrix3, Rotation3, Vector3};
use test_support::SplitMix64;

/// Q diag(λ) Qᵀ for a random rotation Q, rounded to f32.
fn covariance(rng: &mut SplitMix64, eigenvalues: [f64; 3]) -> [[f32; 3]; 3] {
    let axis = Vector3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    let rotation = Rotation3::new(axis.normalize() * rng.range(0.0, 3.0));
    let q = rotation.matrix();
    let m = q * Matrix3::from_diagonal(&Vector3::from(eigenvalues)) * q.transpose();
    core::array::from_fn(|i| core::array::from_fn(|j| 0.5 * (m[(i, j)] + m[(j, i)]) as f32))
}

/// The former closed form (Smith 1961) in f32, as it was in the flight
/// core.
fn smith(a: [[f32; 3]; 3]) -> f32 {
    let scale = a.iter().flatten().fold(0.0f32, |m, v| m.max(v.abs()));
    let [[a00, a01, a02], [_, a11, a12], [_, _, a22]] = a.map(|row| row.map(|v| v / scale));
    let diagonal_max = a00.max(a11).max(a22);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    if off == 0.0 {
        return diagonal_max * scale;
    }
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p = ((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0).sqrt();
    if p.is_nan() || p <= 0.0 {
        return q.max(diagonal_max) * scale;
    }
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det / (p * p * p) / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    (q + 2.0 * p * phi.cos()).max(diagonal_max) * scale
}

#[test]
fn the_largest_eigenvalue_is_accurate_to_a_few_ulps_where_the_closed_form_was_not() {
    let mut rng = SplitMix64::new(17);
    let spectra: [[f64; 3]; 7] = [
        [1.0, 0.5, 0.25],
        [1.0, 1.0, 1.0],
        [1.0, 1.0, 1e-3],
        [1.0, 1e-3, 1e-3],
        [1.0, 1e-6, 0.0],
        [1.0, 0.999_999, 0.999_998],
        [400.0, 300.0, 8.0],
    ];
    let (mut worst, mut worst_smith) = (0.0f64, 0.0f64);
    for spectrum in spectra {
        for scale in [1e-6, 1.0, 1e4] {
            for _ in 0..200 {
                let a = covariance(&mut rng, spectrum.map(|l| l * scale));
                let wide = Matrix3::from_fn(|i, j| f64::from(a[i][j]));
                let reference = wide.symmetric_eigenvalues().max();
                let error = |value: f32| (f64::from(value) - reference).abs() / reference.abs();
                worst = worst.max(error(largest_eigenvalue_symmetric3(a)));
                worst_smith = worst_smith.max(error(smith(a)));
            }
        }
    }
    let epsilon = f64::from(f32::EPSILON);
    println!(
        "worst relative error of λ_max: flight core {:.2} ε, former closed form {:.2} ε",
        worst / epsilon,
        worst_smith / epsilon
    );
    assert!(worst < 16.0 * epsilon, "{worst:e}");
    assert!(worst_smith > 100.0 * worst, "the comparison lost its point");
    // Not finite: NaN, never a number.
    assert!(largest_eigenvalue_symmetric3([[f32::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]]).is_nan());
    assert_eq!(largest_eigenvalue_symmetric3([[0.0; 3]; 3]), 0.0);
}
