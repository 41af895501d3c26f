//! Least-squares fit of a total-degree Chebyshev basis on any node set: the
//! comparison method for NCI on the sparse grid.

use super::{ChebyshevSurrogate, NciError};
use fsw_core::chebyshev::fill_basis;
use nalgebra::DMatrix;
use tables::{InputSpec, OutputSpec};

/// All multi-indices of total degree ≤ `degree` in `d` inputs (graded, then
/// lexicographic).
pub fn total_degree_set(d: usize, degree: usize) -> Vec<Vec<u8>> {
    fn extend(prefix: &mut Vec<u8>, d: usize, budget: usize, out: &mut Vec<Vec<u8>>) {
        if prefix.len() == d {
            out.push(prefix.clone());
            return;
        }
        for k in 0..=budget {
            prefix.push(k as u8);
            extend(prefix, d, budget - k, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    extend(&mut Vec::with_capacity(d), d, degree, &mut out);
    out.sort_by_key(|index| index.iter().map(|&k| usize::from(k)).sum::<usize>());
    out
}

/// Number of total-degree terms C(p + d, d).
fn term_count(d: usize, degree: usize) -> usize {
    (1..=d).fold(1usize, |acc, k| acc * (degree + k) / k)
}

/// The largest total degree whose basis has at most `samples` terms.
pub fn total_degree_for_samples(d: usize, samples: usize) -> usize {
    let mut degree = 0;
    while term_count(d, degree + 1) <= samples && degree < 32 {
        degree += 1;
    }
    degree
}

/// Fit the total-degree-`degree` basis to `values` at physical `points` by
/// linear least squares (SVD, so that rank-deficient designs still give the
/// minimum-norm solution).
pub fn least_squares_fit(
    inputs: &[InputSpec<f64>],
    outputs: &[OutputSpec<f64>],
    points: &[Vec<f64>],
    values: &[Vec<f64>],
    degree: usize,
) -> Result<ChebyshevSurrogate, NciError> {
    let d = inputs.len();
    let m = outputs.len();
    if points.len() != values.len() {
        return Err(NciError::Samples(format!(
            "{} points but {} value rows",
            points.len(),
            values.len()
        )));
    }
    let basis = total_degree_set(d, degree);
    if points.len() < basis.len() {
        return Err(NciError::Underdetermined {
            samples: points.len(),
            terms: basis.len(),
        });
    }
    let mut design = DMatrix::<f64>::zeros(points.len(), basis.len());
    let mut rhs = DMatrix::<f64>::zeros(points.len(), m);
    let mut per_input = vec![vec![0.0; degree + 1]; d];
    for (row, (x, y)) in points.iter().zip(values).enumerate() {
        if x.len() != d || y.len() != m {
            return Err(NciError::Samples(format!(
                "sample {row} has the wrong size"
            )));
        }
        for (k, spec) in inputs.iter().enumerate() {
            let t = ((x[k] - spec.lo) - (spec.hi - x[k])) / (spec.hi - spec.lo);
            fill_basis(t.clamp(-1.0, 1.0), &mut per_input[k]);
        }
        for (column, index) in basis.iter().enumerate() {
            design[(row, column)] = index
                .iter()
                .zip(&per_input)
                .map(|(&n, values)| values[usize::from(n)])
                .product();
        }
        for o in 0..m {
            rhs[(row, o)] = y[o];
        }
    }
    let solution = design
        .svd(true, true)
        .solve(&rhs, 1e-13)
        .map_err(|e| NciError::Samples(e.to_string()))?;
    let terms = basis
        .into_iter()
        .enumerate()
        .map(|(i, index)| (index, (0..m).map(|o| solution[(i, o)]).collect()))
        .collect();
    Ok(ChebyshevSurrogate::from_terms(
        inputs.to_vec(),
        outputs.to_vec(),
        terms,
    ))
}
