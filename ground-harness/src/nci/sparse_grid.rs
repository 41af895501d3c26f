//! The Smolyak sparse grid of nested Clenshaw–Curtis rules.
//!
//! Level convention (the one of Tasmanian's `level` and of Burkardt's
//! `sparse_grid_cc`): the sparse grid of level L in d dimensions is the
//! union of the tensor grids of 1-D levels l = (l_1, …, l_d), l_k ≥ 1, with
//! Σ_k (l_k − 1) ≤ L. Level 0 is the centre point, level 1 has 2d + 1
//! points, level 2 has 2d² + 2d + 1, and so on.

use super::clenshaw_curtis;
use std::collections::HashMap;

/// Largest dimension supported (the flight tables' input capacity).
pub const MAX_DIMENSION: usize = tables::capacity::MAX_INPUTS;
/// Largest level supported: 1-D rules up to level L + 1 = 6 (33 points,
/// Chebyshev degree 32 = the flight tables' degree capacity).
pub const MAX_LEVEL: usize = 5;

/// A sparse grid: its nodes in [−1, 1]^d and the multi-levels it is built
/// from.
#[derive(Debug, Clone)]
pub struct SparseGrid {
    dimension: usize,
    level: usize,
    /// Finest 1-D level in use (L + 1), the reference of node keys.
    finest: usize,
    /// Node keys: per node, d integer positions on the finest 1-D grid.
    keys: Vec<Vec<u32>>,
    /// Node coordinates in [−1, 1]^d, same order as `keys`.
    nodes: Vec<Vec<f64>>,
    index_of: HashMap<Vec<u32>, usize>,
}

/// Why a grid cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// Dimension zero or above [`MAX_DIMENSION`].
    #[error("sparse-grid dimension {0} is outside 1..={MAX_DIMENSION}")]
    Dimension(usize),
    /// Level above [`MAX_LEVEL`].
    #[error("sparse-grid level {0} is above the maximum {MAX_LEVEL}")]
    Level(usize),
}

/// All multi-levels l ≥ 1 in d dimensions with Σ(l_k − 1) ≤ `level`, in
/// lexicographic order.
pub fn multi_levels(dimension: usize, level: usize) -> Vec<Vec<usize>> {
    fn extend(prefix: &mut Vec<usize>, d: usize, budget: usize, out: &mut Vec<Vec<usize>>) {
        if prefix.len() == d {
            out.push(prefix.clone());
            return;
        }
        for extra in 0..=budget {
            prefix.push(extra + 1);
            extend(prefix, d, budget - extra, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    extend(
        &mut Vec::with_capacity(dimension),
        dimension,
        level,
        &mut out,
    );
    out
}

/// Iterate over all index tuples of a tensor grid with `shape[k]` points per
/// dimension (last dimension fastest).
pub(crate) fn for_each_tensor_index(shape: &[usize], mut visit: impl FnMut(&[usize])) {
    if shape.contains(&0) {
        return;
    }
    let mut index = vec![0usize; shape.len()];
    loop {
        visit(&index);
        let mut k = shape.len();
        loop {
            if k == 0 {
                return;
            }
            k -= 1;
            index[k] += 1;
            if index[k] < shape[k] {
                break;
            }
            index[k] = 0;
        }
    }
}

impl SparseGrid {
    /// The level-`level` grid in `dimension` dimensions.
    pub fn new(dimension: usize, level: usize) -> Result<SparseGrid, GridError> {
        if dimension == 0 || dimension > MAX_DIMENSION {
            return Err(GridError::Dimension(dimension));
        }
        if level > MAX_LEVEL {
            return Err(GridError::Level(level));
        }
        let finest = level + 1;
        let mut grid = SparseGrid {
            dimension,
            level,
            finest,
            keys: Vec::new(),
            nodes: Vec::new(),
            index_of: HashMap::new(),
        };
        for levels in multi_levels(dimension, level) {
            let shape: Vec<usize> = levels.iter().map(|&l| clenshaw_curtis::points(l)).collect();
            for_each_tensor_index(&shape, |index| {
                let key: Vec<u32> = levels
                    .iter()
                    .zip(index)
                    .map(|(&l, &j)| clenshaw_curtis::key(l, j, finest))
                    .collect();
                if !grid.index_of.contains_key(&key) {
                    let node = key
                        .iter()
                        .map(|&k| clenshaw_curtis::node_of_key(k, finest))
                        .collect();
                    grid.index_of.insert(key.clone(), grid.keys.len());
                    grid.keys.push(key);
                    grid.nodes.push(node);
                }
            });
        }
        Ok(grid)
    }

    /// Dimension d.
    pub fn dimension(&self) -> usize {
        self.dimension
    }

    /// Level L.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the grid has no nodes (never: level 0 has one).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Node coordinates in [−1, 1]^d.
    pub fn nodes(&self) -> &[Vec<f64>] {
        &self.nodes
    }

    /// Index of the node of tensor grid `levels` with 1-D indices `index`.
    pub(crate) fn node_index(&self, levels: &[usize], index: &[usize]) -> Option<usize> {
        let key: Vec<u32> = levels
            .iter()
            .zip(index)
            .map(|(&l, &j)| clenshaw_curtis::key(l, j, self.finest))
            .collect();
        self.index_of.get(&key).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Node counts of the level-L Clenshaw–Curtis sparse grid (Burkardt,
    /// `sparse_grid_cc_size`; Tasmanian gives the same for `level` L).
    const STANDARD_COUNTS: &[(usize, &[usize])] = &[
        (1, &[1, 3, 5, 9, 17, 33]),
        (2, &[1, 5, 13, 29, 65, 145]),
        (3, &[1, 7, 25, 69, 177, 441]),
        (4, &[1, 9, 41, 137, 401, 1105]),
        (6, &[1, 13, 85, 389, 1457]),
        (10, &[1, 21, 221, 1581]),
    ];

    #[test]
    fn node_counts_are_the_standard_counts() {
        for &(d, counts) in STANDARD_COUNTS {
            for (level, &count) in counts.iter().enumerate() {
                let grid = SparseGrid::new(d, level).unwrap();
                assert_eq!(grid.len(), count, "d = {d}, level {level}");
            }
        }
        // Closed forms for levels 1 and 2 in any dimension.
        for d in 1..=MAX_DIMENSION {
            assert_eq!(SparseGrid::new(d, 1).unwrap().len(), 2 * d + 1);
            assert_eq!(SparseGrid::new(d, 2).unwrap().len(), 2 * d * d + 2 * d + 1);
        }
    }

    #[test]
    fn grids_are_nested_and_symmetric() {
        for d in [1, 2, 3, 5] {
            for level in 0..4 {
                let coarse = SparseGrid::new(d, level).unwrap();
                let fine = SparseGrid::new(d, level + 1).unwrap();
                let fine_nodes: std::collections::HashSet<Vec<u64>> = fine
                    .nodes()
                    .iter()
                    .map(|n| n.iter().map(|x| x.to_bits()).collect())
                    .collect();
                for node in coarse.nodes() {
                    let bits: Vec<u64> = node.iter().map(|x| x.to_bits()).collect();
                    assert!(
                        fine_nodes.contains(&bits),
                        "d = {d}: level {level} ⊄ {}",
                        level + 1
                    );
                    // Reflection of any coordinate stays in the grid.
                    for k in 0..d {
                        let mut mirrored = node.clone();
                        mirrored[k] = -mirrored[k] + 0.0;
                        let bits: Vec<u64> = mirrored.iter().map(|x| x.to_bits()).collect();
                        assert!(fine_nodes.contains(&bits), "asymmetric in {k}");
                    }
                }
            }
        }
    }

    #[test]
    fn invalid_requests_are_refused() {
        assert_eq!(SparseGrid::new(0, 1).unwrap_err(), GridError::Dimension(0));
        assert_eq!(
            SparseGrid::new(13, 1).unwrap_err(),
            GridError::Dimension(13)
        );
        assert_eq!(SparseGrid::new(2, 6).unwrap_err(), GridError::Level(6));
    }
}
