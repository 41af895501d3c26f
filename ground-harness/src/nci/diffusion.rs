//! The pseudo-diffusion indicator (Vasile 2022; model.md §4):
//! γ̃ = log(√λ_max + 1) / log t, with λ_max the largest eigenvalue of the
//! state covariance in dimensionless CR3BP units and t > 1 the
//! dimensionless time. Low γ̃: the uncertain set stays compact; high γ̃: it
//! spreads.

use nalgebra::{DMatrix, SymmetricEigen};

/// Which part of the state the indicator looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateSubset {
    /// Position and velocity (6 × 6), the default.
    FullState,
    /// Position only (the upper-left 3 × 3 block).
    Position,
}

/// Why γ̃ cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiffusionError {
    /// γ̃ needs t > 1 (log t > 0).
    #[error("pseudo-diffusion needs dimensionless time t > 1, got {0}")]
    TimeNotAboveOne(f64),
    /// The covariance is not square, too small for the subset, or not finite.
    #[error("covariance must be a finite square matrix of at least {0} rows")]
    BadCovariance(usize),
}

/// Largest eigenvalue of a symmetric matrix.
pub fn largest_eigenvalue(covariance: &DMatrix<f64>) -> f64 {
    SymmetricEigen::new(covariance.clone())
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// γ̃ of `covariance` (rows/columns ordered x, y, z, vx, vy, vz in
/// dimensionless units) at dimensionless time `t`.
pub fn pseudo_diffusion(
    covariance: &DMatrix<f64>,
    t: f64,
    subset: StateSubset,
) -> Result<f64, DiffusionError> {
    if t.is_nan() || t <= 1.0 || !t.is_finite() {
        return Err(DiffusionError::TimeNotAboveOne(t));
    }
    let size = match subset {
        StateSubset::FullState => 6,
        StateSubset::Position => 3,
    };
    if covariance.nrows() != covariance.ncols()
        || covariance.nrows() < size
        || covariance.iter().any(|v| !v.is_finite())
    {
        return Err(DiffusionError::BadCovariance(size));
    }
    let block = covariance.view((0, 0), (size, size)).into_owned();
    let lambda = largest_eigenvalue(&block).max(0.0);
    Ok((lambda.sqrt() + 1.0).ln() / t.ln())
}
