//! Compile-time capacities of every table. They fix the static memory of a
//! table slot on board; an image that needs more is rejected with
//! [`TableError::DimensionOverCapacity`](crate::TableError::DimensionOverCapacity).
//!
//! Sized so that a 9-input, 8-output surrogate with 1,600 terms fits, with
//! input headroom up to the 12 dimensions the ground's sparse-grid engine
//! supports.

/// Maximum number of surrogate inputs (uncertain and navigated together).
pub const MAX_INPUTS: usize = 12;
/// Maximum number of surrogate outputs.
pub const MAX_OUTPUTS: usize = 8;
/// Maximum number of terms (multi-indices) of a surrogate.
pub const MAX_TERMS: usize = 1600;
/// Maximum Chebyshev degree in any single input (the "stated degree" bound).
pub const MAX_DEGREE: usize = 32;
/// Maximum number of Chebyshev coefficients of a settle-boundary series.
pub const MAX_SETTLE_COEFFICIENTS: usize = 32;
/// Maximum quasi-Monte Carlo sample count a limits table may ask for.
pub const MAX_QMC_SAMPLES: u16 = 4096;
/// Largest truncation (in σ) of a truncated-Gaussian input measure. The flight
/// core's quadrature of the Gaussian moments is verified up to this value.
pub const MAX_K_SIGMA: f32 = 6.0;
/// Smallest truncation (in σ) of a truncated-Gaussian input measure. Below
/// it the measure is practically uniform and the inverse CDF (t = z/k)
/// would amplify rounding by 1/k.
pub const MIN_K_SIGMA: f32 = 0.1;
/// Smallest quasi-Monte Carlo sample count a limits table may ask for: the
/// settle probability from fewer points is too coarse to decide on.
pub const MIN_QMC_SAMPLES: u16 = 64;
/// Capacity of a name string (inputs and outputs), in bytes of UTF-8.
pub const NAME_LEN: usize = 16;
/// Capacity of a unit string, in bytes of UTF-8.
pub const UNIT_LEN: usize = 8;

/// Length of the flattened multi-index array (terms × inputs, one byte each).
pub const MULTI_INDEX_LEN: usize = MAX_TERMS * MAX_INPUTS;
/// Length of the flattened coefficient array (terms × outputs).
pub const COEFFICIENT_LEN: usize = MAX_TERMS * MAX_OUTPUTS;

/// Upper bound of any payload this crate accepts, in bytes: the largest
/// postcard encoding of any kind (postcard's `MaxSize`, derived from the
/// payload types with every capacity full and every varint at its longest;
/// the surrogate is the largest).
pub const MAX_PAYLOAD_LEN: usize = {
    use postcard::experimental::max_size::MaxSize;
    let surrogate = crate::SurrogateTable::<f32>::POSTCARD_MAX_SIZE;
    let limits = crate::LimitsTable::POSTCARD_MAX_SIZE;
    let settle = crate::SettleBoundaryTable::POSTCARD_MAX_SIZE;
    let larger = if limits > settle { limits } else { settle };
    if surrogate > larger {
        surrogate
    } else {
        larger
    }
};

/// Upper bound of any table image (header + payload + CRC), in bytes.
pub const MAX_IMAGE_LEN: usize = crate::HEADER_LEN + MAX_PAYLOAD_LEN + crate::TRAILER_LEN;

/// Upper bound of an image of `kind` (the header, the kind's largest
/// payload and the CRC), in bytes: 71,197 for a surrogate, 110 for
/// limits, 206 for a settle boundary (pinned by a test).
/// [`crate::decode_header`] refuses a longer image before it reads its
/// payload.
pub const fn max_image_len(kind: crate::TableKind) -> usize {
    use postcard::experimental::max_size::MaxSize;
    crate::HEADER_LEN
        + crate::TRAILER_LEN
        + match kind {
            crate::TableKind::Surrogate => crate::SurrogateTable::<f32>::POSTCARD_MAX_SIZE,
            crate::TableKind::Limits => crate::LimitsTable::POSTCARD_MAX_SIZE,
            crate::TableKind::SettleBoundary => crate::SettleBoundaryTable::POSTCARD_MAX_SIZE,
        }
}
