//! Chebyshev coefficients that interpolate a sparse grid exactly, by the
//! Smolyak combination technique: the interpolant is
//!
//! A(L, d) = Σ_{L−d+1 ≤ |l−1| ≤ L} (−1)^{L−|l−1|} C(d−1, L−|l−1|) · U^{l_1} ⊗ … ⊗ U^{l_d},
//!
//! with |l−1| = Σ_k (l_k − 1) and U^{l} the 1-D Chebyshev interpolant on the
//! level-l extrema. Each tensor interpolant's coefficients come from a
//! DCT-I along each dimension; the weighted sum gives one coefficient per
//! multi-index of the grid's polynomial space (as many as nodes).

use super::clenshaw_curtis;
use super::sparse_grid::{SparseGrid, for_each_tensor_index, multi_levels};
use std::collections::BTreeMap;

/// Lines of at most this many points use the direct transform; longer ones
/// use `rustdct`. Measured with `cargo bench -p ground-harness --bench nci`
/// (group `dct1_line`): direct 17 / 33 / 72 ns against rustdct 22 / 37 /
/// 100 ns at 3 / 5 / 9 points, but 213 / 810 ns against 113 / 205 ns at
/// 17 / 33 points.
pub const DIRECT_DCT_MAX_POINTS: usize = 9;

/// DCT-I of one line: for f_j at the extrema x_j = cos(πj/N), j = 0..=N,
/// the coefficients a_n of the interpolant Σ_n a_n T_n with
/// a_n = (2/N) Σ''_j f_j cos(πnj/N) (Σ'' halves the first and last terms),
/// a_0 and a_N halved again. Short lines by a direct O(N²) sum with a
/// cosine table, long ones by `rustdct`'s DCT-I (whose output is exactly
/// the Σ'' sum), whichever is faster for the size.
pub struct Dct1 {
    /// Cosine tables of the direct transform (index = number of points).
    cosines: Vec<Vec<f64>>,
    /// FFT-based plans for longer lines (index = number of points).
    plans: Vec<Option<std::sync::Arc<dyn rustdct::Dct1<f64>>>>,
}

impl Default for Dct1 {
    fn default() -> Self {
        Dct1::new()
    }
}

impl Dct1 {
    /// Tables and plans for every rule up to 33 points.
    pub fn new() -> Dct1 {
        let mut cosines = vec![Vec::new(); 34];
        let mut plans = vec![None; 34];
        let mut planner = rustdct::DctPlanner::new();
        for m in 2..34 {
            if m > DIRECT_DCT_MAX_POINTS {
                plans[m] = Some(planner.plan_dct1(m));
                continue;
            }
            let n = m - 1;
            cosines[m] = (0..m * m)
                .map(|ij| {
                    let (i, j) = (ij / m, ij % m);
                    // cos(π i j / N) reduced to an exact argument in [0, 2N).
                    let k = (i * j) % (2 * n);
                    (std::f64::consts::PI * k as f64 / n as f64).cos()
                })
                .collect();
        }
        Dct1 { cosines, plans }
    }

    /// The shared instance (tables and plans are built once per process).
    pub fn shared() -> &'static Dct1 {
        static SHARED: std::sync::OnceLock<Dct1> = std::sync::OnceLock::new();
        SHARED.get_or_init(Dct1::new)
    }

    /// Transform `values` (m ≤ 33 points) into `out` (m coefficients).
    pub fn transform(&self, values: &[f64], out: &mut [f64]) {
        let m = values.len();
        if m == 1 {
            out[0] = values[0];
            return;
        }
        let n = m - 1;
        if let Some(Some(plan)) = self.plans.get(m) {
            out[..m].copy_from_slice(values);
            plan.process_dct1(&mut out[..m]);
            for (i, coefficient) in out.iter_mut().enumerate().take(m) {
                let halve = if i == 0 || i == n { 0.5 } else { 1.0 };
                *coefficient *= 2.0 * halve / n as f64;
            }
            return;
        }
        let table = &self.cosines[m];
        for (i, coefficient) in out.iter_mut().enumerate().take(m) {
            let row = &table[i * m..(i + 1) * m];
            let mut sum = 0.5 * (values[0] * row[0] + values[n] * row[n]);
            for j in 1..n {
                sum += values[j] * row[j];
            }
            let mut a = 2.0 * sum / n as f64;
            if i == 0 || i == n {
                a *= 0.5;
            }
            *coefficient = a;
        }
    }
}

/// Binomial coefficient C(n, k).
fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Interpolating coefficients on `grid` from `values[node][output]`:
/// returns (multi-index, coefficients per output) sorted by multi-index.
pub fn interpolate(
    grid: &SparseGrid,
    values: &[Vec<f64>],
    n_outputs: usize,
) -> Vec<(Vec<u8>, Vec<f64>)> {
    let d = grid.dimension();
    let level = grid.level();
    let dct = Dct1::shared();
    let mut coefficients: BTreeMap<Vec<u8>, Vec<f64>> = BTreeMap::new();
    for levels in multi_levels(d, level) {
        let excess: usize = levels.iter().map(|l| l - 1).sum();
        if excess + d < level + 1 {
            continue;
        }
        let gap = level - excess;
        let weight = if gap.is_multiple_of(2) { 1.0 } else { -1.0 } * binomial(d - 1, gap);
        if weight == 0.0 {
            continue;
        }
        let shape: Vec<usize> = levels.iter().map(|&l| clenshaw_curtis::points(l)).collect();
        let tensor = tensor_coefficients(grid, &levels, &shape, values, n_outputs, dct);
        let mut position = 0;
        for_each_tensor_index(&shape, |index| {
            let multi_index: Vec<u8> = index.iter().map(|&j| j as u8).collect();
            let entry = coefficients
                .entry(multi_index)
                .or_insert_with(|| vec![0.0; n_outputs]);
            for (sum, c) in entry.iter_mut().zip(&tensor[position * n_outputs..]) {
                *sum += weight * c;
            }
            position += 1;
        });
    }
    coefficients.into_iter().collect()
}

/// Chebyshev coefficients of the tensor interpolant on grid `levels`
/// (row-major over `shape`, outputs innermost).
fn tensor_coefficients(
    grid: &SparseGrid,
    levels: &[usize],
    shape: &[usize],
    values: &[Vec<f64>],
    n_outputs: usize,
    dct: &Dct1,
) -> Vec<f64> {
    let total: usize = shape.iter().product();
    let mut data = vec![0.0; total * n_outputs];
    let mut position = 0;
    for_each_tensor_index(shape, |index| {
        // Every tensor node belongs to the sparse grid by construction.
        if let Some(node) = grid.node_index(levels, index) {
            data[position * n_outputs..(position + 1) * n_outputs]
                .copy_from_slice(&values[node][..n_outputs]);
        }
        position += 1;
    });
    // Transform along each axis in turn.
    let mut line = Vec::new();
    let mut transformed = Vec::new();
    let mut stride = total * n_outputs;
    for &m in shape {
        stride /= m;
        if m == 1 {
            continue;
        }
        line.resize(m, 0.0);
        transformed.resize(m, 0.0);
        let block = stride * m;
        for start in (0..data.len()).step_by(block) {
            for offset in 0..stride {
                for (j, value) in line.iter_mut().enumerate() {
                    *value = data[start + offset + j * stride];
                }
                dct.transform(&line, &mut transformed);
                for (j, value) in transformed.iter().enumerate() {
                    data[start + offset + j * stride] = *value;
                }
            }
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dct_recovers_chebyshev_coefficients_of_polynomials() {
        let dct = Dct1::new();
        for level in 2..=6 {
            let m = clenshaw_curtis::points(level);
            let coefficients: Vec<f64> = (0..m).map(|n| 1.0 / (1.0 + n as f64)).collect();
            let values: Vec<f64> = (0..m)
                .map(|j| {
                    let x = clenshaw_curtis::node(level, j);
                    coefficients
                        .iter()
                        .enumerate()
                        .map(|(n, c)| c * (n as f64 * x.acos()).cos())
                        .sum()
                })
                .collect();
            let mut out = vec![0.0; m];
            dct.transform(&values, &mut out);
            for (a, b) in out.iter().zip(&coefficients) {
                assert!((a - b).abs() < 1e-13, "level {level}");
            }
        }
    }

    #[test]
    fn binomials() {
        assert_eq!(binomial(5, 2), 10.0);
        assert_eq!(binomial(0, 0), 1.0);
        assert_eq!(binomial(3, 4), 0.0);
    }
}
