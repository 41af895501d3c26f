//! Nested Clenshaw–Curtis rules: the Chebyshev extrema x_j = cos(π j / N).
//!
//! The 1-D rule of level l (l ≥ 1) has m(1) = 1 point (x = 0) and
//! m(l) = 2^(l−1) + 1 points for l ≥ 2, so 1, 3, 5, 9, 17, … points; each
//! level's nodes contain the previous level's (nesting). A node is named by
//! its integer position on the extrema grid of a finest level, which makes
//! nesting and de-duplication exact (no floating-point comparison).

/// Number of points of the level-`level` rule (`level` ≥ 1).
pub fn points(level: usize) -> usize {
    match level {
        0 => 0,
        1 => 1,
        _ => (1usize << (level - 1)) + 1,
    }
}

/// Highest Chebyshev degree the level-`level` rule interpolates exactly:
/// m(l) − 1.
pub fn degree(level: usize) -> usize {
    points(level).saturating_sub(1)
}

/// Node j (0 ≤ j < m(l)) of the level-`level` rule, in [−1, 1],
/// descending from +1: x_j = cos(π j / (m − 1)).
pub fn node(level: usize, j: usize) -> f64 {
    let m = points(level);
    if m <= 1 {
        return 0.0;
    }
    let n = (m - 1) as f64;
    // Symmetric evaluation so that x_{N−j} = −x_j exactly and the centre is 0.
    let j = j as f64;
    let half = n / 2.0;
    if j == half {
        0.0
    } else if j > half {
        -(std::f64::consts::PI * (n - j) / n).cos()
    } else {
        (std::f64::consts::PI * j / n).cos()
    }
}

/// Position of node j of level `level` on the extrema grid of level
/// `finest` (≥ `level`): the integer k with node = cos(π k / 2^(finest−1)).
pub fn key(level: usize, j: usize, finest: usize) -> u32 {
    if level <= 1 {
        // The single centre node.
        return if finest <= 1 { 0 } else { 1u32 << (finest - 2) };
    }
    (j as u32) << (finest - level)
}

/// The node with grid position `key` on the extrema grid of level `finest`.
pub fn node_of_key(key: u32, finest: usize) -> f64 {
    if finest <= 1 {
        return 0.0;
    }
    node(finest, key as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_counts_are_1_3_5_9_17() {
        let counts: Vec<usize> = (1..=6).map(points).collect();
        assert_eq!(counts, [1, 3, 5, 9, 17, 33]);
    }

    #[test]
    fn rules_are_nested_symmetric_and_keyed_consistently() {
        let finest = 6;
        for level in 1..=finest {
            let m = points(level);
            for j in 0..m {
                let x = node(level, j);
                assert_eq!(node(level, m - 1 - j), -x, "symmetry");
                let k = key(level, j, finest);
                assert_eq!(node_of_key(k, finest), x, "level {level} node {j}");
            }
            if level > 1 {
                // Every node of the coarser level is a node of this level.
                for j in 0..points(level - 1) {
                    let x = node(level - 1, j);
                    assert!((0..m).any(|i| node(level, i) == x));
                }
            }
        }
        assert_eq!(node(1, 0), 0.0);
        assert_eq!(node(2, 1), 0.0);
    }
}
