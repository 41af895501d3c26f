//! The Sobol' low-discrepancy sequence (32-bit, Gray-code order, Joe & Kuo
//! 2008 direction numbers `new-joe-kuo-6.21201`), in up to
//! [`MAX_SOBOL_DIMENSIONS`] dimensions, with random access by index and no
//! state beyond the direction-number table (`MAX_SOBOL_DIMENSIONS` × 32
//! words).
//!
//! Point n is x_j(n) = ⊕_b gray(n)_b · V_j[b] / 2³², gray(n) = n ⊕ (n >> 1):
//! the same sequence as the unscrambled Sobol' of SciPy or of Joe & Kuo's
//! reference generator.

use tables::capacity::MAX_INPUTS;

/// Dimensions available: one per possible uncertain input.
pub const MAX_SOBOL_DIMENSIONS: usize = MAX_INPUTS;

/// Bits of each coordinate.
const BITS: usize = 32;

/// Primitive polynomial (degree s, coefficient bits a) and initial direction
/// integers m_1..m_s of dimensions 2..=12 (Joe & Kuo 2008). Dimension 1 is
/// the van der Corput sequence.
const JOE_KUO: [(u32, u32, [u32; 5]); MAX_SOBOL_DIMENSIONS - 1] = [
    (1, 0, [1, 0, 0, 0, 0]),
    (2, 1, [1, 3, 0, 0, 0]),
    (3, 1, [1, 3, 1, 0, 0]),
    (3, 2, [1, 1, 1, 0, 0]),
    (4, 1, [1, 1, 3, 3, 0]),
    (4, 4, [1, 3, 5, 13, 0]),
    (5, 2, [1, 1, 5, 5, 17]),
    (5, 4, [1, 1, 5, 5, 5]),
    (5, 7, [1, 1, 7, 11, 19]),
    (5, 11, [1, 1, 5, 1, 1]),
    (5, 13, [1, 1, 1, 3, 11]),
];

/// Direction numbers V_j[b] (scaled by 2³²) for every dimension, computed
/// at compile time (1.5 KB of read-only data).
static DIRECTIONS: [[u32; BITS]; MAX_SOBOL_DIMENSIONS] = direction_numbers();

/// The same numbers by bit, then dimension: one step of the sequence reads
/// one row.
static DIRECTIONS_BY_BIT: [[u32; MAX_SOBOL_DIMENSIONS]; BITS] = transposed(direction_numbers());

/// `directions` by bit, then dimension (at compile time only, see below).
#[allow(clippy::indexing_slicing)]
const fn transposed(
    directions: [[u32; BITS]; MAX_SOBOL_DIMENSIONS],
) -> [[u32; MAX_SOBOL_DIMENSIONS]; BITS] {
    let mut by_bit = [[0u32; MAX_SOBOL_DIMENSIONS]; BITS];
    let mut dim = 0;
    while dim < MAX_SOBOL_DIMENSIONS {
        let mut b = 0;
        while b < BITS {
            by_bit[b][dim] = directions[dim][b];
            b += 1;
        }
        dim += 1;
    }
    by_bit
}

/// The direction numbers from the primitive polynomials and initial values
/// by Bratley & Fox's recurrence. Only ever evaluated at compile time (it
/// initialises a `static`), so an out-of-range index here is a build error,
/// never a run-time panic.
#[allow(clippy::indexing_slicing)]
const fn direction_numbers() -> [[u32; BITS]; MAX_SOBOL_DIMENSIONS] {
    let mut directions = [[0u32; BITS]; MAX_SOBOL_DIMENSIONS];
    // Dimension 1: V[b] = 2^(31 − b).
    let mut b = 0;
    while b < BITS {
        directions[0][b] = 1 << (31 - b);
        b += 1;
    }
    let mut dim = 1;
    while dim < MAX_SOBOL_DIMENSIONS {
        let (s, a, m) = JOE_KUO[dim - 1];
        let s = s as usize;
        let mut v = [0u32; BITS];
        let mut i = 0;
        while i < BITS {
            if i < s {
                v[i] = m[i] << (31 - i);
            } else {
                let mut value = v[i - s] ^ (v[i - s] >> s);
                let mut k = 1;
                while k < s {
                    if (a >> (s - 1 - k)) & 1 == 1 {
                        value ^= v[i - k];
                    }
                    k += 1;
                }
                v[i] = value;
            }
            i += 1;
        }
        directions[dim] = v;
        dim += 1;
    }
    directions
}

/// The Sobol' sequence (a handle on the compile-time direction table).
#[derive(Debug, Clone, Copy, Default)]
pub struct Sobol;

impl Sobol {
    /// The sequence.
    pub const fn new() -> Sobol {
        Sobol
    }

    /// Coordinate `dimension` of point `index` as a 32-bit integer
    /// (the point is that integer / 2³²). `None` past the last dimension.
    pub fn point_bits(&self, index: u32, dimension: usize) -> Option<u32> {
        let v = DIRECTIONS.get(dimension)?;
        let mut gray = index ^ (index >> 1);
        let mut x = 0u32;
        for &direction in v {
            if gray == 0 {
                break;
            }
            if gray & 1 == 1 {
                x ^= direction;
            }
            gray >>= 1;
        }
        Some(x)
    }

    /// Move `state` (the integer coordinates of point `index − 1`, one per
    /// dimension from 0) to point `index` ≥ 1: in Gray-code order
    /// consecutive points differ by one direction number,
    /// x(n) = x(n − 1) ⊕ V[trailing zeros of n]. The sequential sampler
    /// of the decisions (4 instructions a coordinate instead of a loop
    /// over the index's bits); `state` starts at point 0, all zeros.
    #[inline]
    pub fn advance(&self, state: &mut [u32], index: u32) {
        let bit = index.trailing_zeros() as usize;
        if let Some(row) = DIRECTIONS_BY_BIT.get(bit) {
            for (x, &direction) in state.iter_mut().zip(row) {
                *x ^= direction;
            }
        }
    }

    /// [`Self::advance`] into sample lanes: `columns[dimension][lane]`
    /// becomes point `index`, the point after `columns[dimension][previous]`
    /// (point `index − 1`); point 0 is all zeros. The decision's batches
    /// of [`crate::conditioned::SAMPLE_LANES`] points are built so, one
    /// column per uncertain input, with no copy of the state.
    #[inline]
    pub fn advance_lanes<const LANES: usize>(
        &self,
        columns: &mut [[u32; LANES]],
        previous: usize,
        lane: usize,
        index: u32,
    ) {
        let bit = index.trailing_zeros() as usize;
        let row = match DIRECTIONS_BY_BIT.get(bit) {
            Some(row) if index > 0 => row,
            // Point 0 (all zeros), and never a row past the table.
            _ => &[0; MAX_SOBOL_DIMENSIONS],
        };
        for (column, &direction) in columns.iter_mut().zip(row) {
            let before = if index == 0 {
                0
            } else {
                column.get(previous).copied().unwrap_or(0)
            };
            if let Some(x) = column.get_mut(lane) {
                *x = before ^ direction;
            }
        }
    }

    /// The f32 in [0, 1) of an integer coordinate, as [`Self::point`] gives
    /// it (the centre of its 2⁻³² cell): u32 → f32 rounds once, as the
    /// exact f64 of `point` rounded to f32 does.
    pub fn unit_f32(bits: u32) -> f32 {
        (bits as f32 + 0.5) * (1.0 / 4_294_967_296.0)
    }

    /// Coordinate `dimension` of point `index` in [0, 1), shifted to the
    /// centre of its 2⁻³² cell so that it is never exactly 0. `None` past
    /// the last dimension.
    pub fn point<S: crate::real::Real>(&self, index: u32, dimension: usize) -> Option<S> {
        let bits = self.point_bits(index, dimension)?;
        let scale = S::of(1.0 / 4_294_967_296.0);
        Some((S::of(f64::from(bits)) + S::of(0.5)) * scale)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    /// Unscrambled 32-bit Sobol' points of scipy.stats.qmc.Sobol(d=12,
    /// scramble=False, bits=32), scaled by 2³².
    const REFERENCE: [(u32, [u32; 12]); 4] = [
        (
            5,
            [
                3758096384, 3758096384, 536870912, 1610612736, 3758096384, 2684354560, 3758096384,
                1610612736, 1610612736, 536870912, 1610612736, 3758096384,
            ],
        ),
        (
            1000,
            [
                943718400, 415236096, 2227175424, 2906652672, 1203765248, 3896508416, 197132288,
                3862953984, 2151677952, 297795584, 364904448, 1094713344,
            ],
        ),
        (
            4097,
            [
                2149056512, 4168613888, 1442316288, 517472256, 2855796736, 184025088, 896008192,
                1446510592, 699924480, 2124939264, 1482162176, 2625110016,
            ],
        ),
        (
            65535,
            [
                65536, 4294901760, 2421489664, 3271884800, 1085997056, 2344288256, 2221342720,
                3125346304, 3844407296, 703922176, 739180544, 308740096,
            ],
        ),
    ];

    #[test]
    fn matches_the_reference_generator() {
        let sobol = Sobol::new();
        for (index, expected) in REFERENCE {
            for (dimension, &bits) in expected.iter().enumerate() {
                assert_eq!(
                    sobol.point_bits(index, dimension),
                    Some(bits),
                    "point {index}, dimension {dimension}"
                );
            }
        }
        assert_eq!(sobol.point_bits(3, MAX_SOBOL_DIMENSIONS), None);
    }

    #[test]
    fn every_dimension_stratifies_every_dyadic_block() {
        // The first 2^m points of each coordinate hit each interval
        // [k/2^m, (k+1)/2^m) exactly once (a (0, m, 1)-net).
        let sobol = Sobol::new();
        for m in 1..=12u32 {
            for dimension in 0..MAX_SOBOL_DIMENSIONS {
                let mut seen = std::vec![false; 1 << m];
                for index in 0..(1u32 << m) {
                    let cell = (sobol.point_bits(index, dimension).unwrap() >> (32 - m)) as usize;
                    assert!(!seen[cell], "m = {m}, dimension {dimension}");
                    seen[cell] = true;
                }
            }
        }
    }

    #[test]
    fn the_first_two_dimensions_form_a_zero_net() {
        // Any elementary box of area 2^-m (2^a × 2^(m−a) cells) holds one
        // of the first 2^m points of dimensions 1 and 2.
        let sobol = Sobol::new();
        let m = 10u32;
        for a in 0..=m {
            let mut seen = std::vec![false; 1 << m];
            for index in 0..(1u32 << m) {
                let top = |bits: u32, n: u32| if n == 0 { 0 } else { bits >> (32 - n) };
                let x = top(sobol.point_bits(index, 0).unwrap(), a);
                let y = top(sobol.point_bits(index, 1).unwrap(), m - a);
                let cell = ((x << (m - a)) | y) as usize;
                assert!(!seen[cell], "a = {a}");
                seen[cell] = true;
            }
        }
    }

    #[test]
    fn advancing_in_lanes_walks_the_sequence() {
        let sobol = Sobol::new();
        let mut columns = [[0u32; 4]; MAX_SOBOL_DIMENSIONS];
        for index in 0..3000u32 {
            let lane = (index % 4) as usize;
            sobol.advance_lanes(&mut columns, (lane + 3) % 4, lane, index);
            for (dimension, column) in columns.iter().enumerate() {
                assert_eq!(
                    Some(column[lane]),
                    sobol.point_bits(index, dimension),
                    "{index} {dimension}"
                );
            }
        }
    }

    #[test]
    fn advancing_walks_the_sequence_and_unit_f32_is_point_f32() {
        let sobol = Sobol::new();
        let mut state = [0u32; MAX_SOBOL_DIMENSIONS];
        for index in 1..5000u32 {
            sobol.advance(&mut state, index);
            for (dimension, &x) in state.iter().enumerate() {
                assert_eq!(
                    Some(x),
                    sobol.point_bits(index, dimension),
                    "{index} {dimension}"
                );
                assert_eq!(
                    Sobol::unit_f32(x).to_bits(),
                    sobol.point::<f32>(index, dimension).unwrap().to_bits()
                );
            }
        }
        // Never exactly 0 (an infinite quantile).
        assert!(Sobol::unit_f32(0) > 0.0);
    }

    #[test]
    fn the_first_points_lie_on_the_dyadic_grid_of_their_count() {
        // What the decision's tabulated sample maps rely on: the first 2^m
        // points' coordinates are i · 2^(32−m), each i once.
        let sobol = Sobol::new();
        for grid_bits in [6u32, 8, 10] {
            let n = 1u32 << grid_bits;
            for dimension in 0..MAX_SOBOL_DIMENSIONS {
                let mut seen = [false; 1024];
                for index in 0..n {
                    let bits = sobol.point_bits(index, dimension).unwrap();
                    assert_eq!(bits & ((1 << (32 - grid_bits)) - 1), 0);
                    let i = (bits >> (32 - grid_bits)) as usize;
                    assert!(!seen[i], "dimension {dimension}: point {i} twice");
                    seen[i] = true;
                }
            }
        }
    }
}
