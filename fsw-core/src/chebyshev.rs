//! One-dimensional Chebyshev building blocks: the three-term recurrence and
//! Clenshaw summation.

use crate::real::Real;

/// Fill `out[n] = T_n(t)` for every `n < out.len()` by the recurrence
/// T_0 = 1, T_1 = t, T_{n+1} = 2t T_n − T_{n−1}.
pub fn fill_basis<S: Real>(t: S, out: &mut [S]) {
    let two_t = t + t;
    if let Some(first) = out.first_mut() {
        *first = S::one();
    }
    if let Some(second) = out.get_mut(1) {
        *second = t;
    }
    let (mut previous, mut current) = (S::one(), t);
    for value in out.iter_mut().skip(2) {
        let next = two_t * current - previous;
        previous = current;
        current = next;
        *value = next;
    }
}

/// Σ_n a_n T_n(t) by Clenshaw's recurrence (backward-stable).
pub fn series<S: Real>(coefficients: &[S], t: S) -> S {
    let two_t = t + t;
    let (mut b1, mut b2) = (S::zero(), S::zero());
    let Some((&a0, rest)) = coefficients.split_first() else {
        return S::zero();
    };
    for &a in rest.iter().rev() {
        let b0 = a + two_t * b1 - b2;
        b2 = b1;
        b1 = b0;
    }
    a0 + t * b1 - b2
}

/// An upper bound of |d/dt Σ_n a_n T_n(t)| on [−1, 1], from Markov's
/// inequality |T_n'| ≤ n².
pub fn derivative_bound<S: Real>(coefficients: &[S]) -> S {
    let mut bound = S::zero();
    let mut n = S::zero();
    for &a in coefficients {
        bound = bound + n * n * a.abs();
        n = n + S::one();
    }
    bound
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn recurrence_matches_the_trigonometric_definition() {
        let mut values = [0.0f64; 20];
        for step in 0..=200 {
            let t = -1.0 + 2.0 * f64::from(step) / 200.0;
            fill_basis(t, &mut values);
            for (n, &value) in values.iter().enumerate() {
                let reference = libm::cos(n as f64 * libm::acos(t));
                assert!((value - reference).abs() < 1e-13, "T_{n}({t})");
            }
        }
    }

    #[test]
    fn clenshaw_matches_the_direct_sum() {
        let coefficients = [0.5, -1.25, 0.75, 0.125, -0.0625, 0.03];
        let mut basis = [0.0f64; 6];
        for step in 0..=50 {
            let t = -1.0 + f64::from(step) / 25.0;
            fill_basis(t, &mut basis);
            let direct: f64 = coefficients.iter().zip(&basis).map(|(a, b)| a * b).sum();
            assert!((series(&coefficients, t) - direct).abs() < 1e-14);
        }
        assert_eq!(series::<f64>(&[], 0.3), 0.0);
        assert_eq!(series(&[2.0f64], 0.3), 2.0);
    }

    #[test]
    fn derivative_bound_holds_on_a_grid() {
        let coefficients = [0.1, 0.4, -0.3, 0.2, 0.05];
        let bound = derivative_bound(&coefficients);
        let h = 1e-6;
        for step in 0..=100 {
            let t = (-1.0 + f64::from(step) / 50.0).clamp(-1.0 + h, 1.0 - h);
            let slope = (series(&coefficients, t + h) - series(&coefficients, t - h)) / (2.0 * h);
            assert!(slope.abs() <= bound + 1e-6);
        }
    }
}
