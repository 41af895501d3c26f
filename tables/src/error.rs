//! Every way a table image can be refused, one variant each.

use crate::header::TableKind;

/// A dimension of a table that has a compile-time capacity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Dimension {
    /// Number of surrogate inputs.
    Inputs,
    /// Number of surrogate outputs.
    Outputs,
    /// Number of surrogate terms.
    Terms,
    /// Maximum Chebyshev degree per input.
    Degree,
    /// Number of settle-boundary coefficients.
    SettleCoefficients,
    /// Quasi-Monte Carlo sample count.
    Samples,
    /// Total image length.
    ImageLength,
}

/// A field of a table whose value can be invalid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Field {
    /// Lower bound of input `index`'s box.
    InputLower(u8),
    /// Upper bound of input `index`'s box.
    InputUpper(u8),
    /// Truncation `k` (in σ) of input `index`'s truncated-Gaussian measure.
    InputKSigma(u8),
    /// Error bound of output `index`.
    OutputErrorBound(u8),
    /// Coefficient `term` of output `output`.
    Coefficient {
        /// Term (multi-index) number.
        term: u16,
        /// Output number.
        output: u8,
    },
    /// A coordinate of the limits table's target site.
    TargetSite(u8),
    /// Limits: allowed miss distance.
    MaxMissDistance,
    /// Limits: maximum mean touchdown speed.
    MaxMeanTouchdownSpeed,
    /// Limits: maximum mean impact angle.
    MaxMeanImpactAngle,
    /// Limits: maximum 3σ footprint.
    MaxFootprint,
    /// Limits: required settle probability.
    MinSettleProbability,
    /// Limits: an output index that is out of range or repeated.
    OutputIndex,
    /// Limits: a sample count below the minimum.
    SampleCount,
    /// Settle boundary: lower end of the impact-angle interval.
    ImpactAngleLower,
    /// Settle boundary: upper end of the impact-angle interval.
    ImpactAngleUpper,
    /// Settle boundary: coefficient `index`.
    SettleCoefficient(u8),
    /// Settle boundary: error bound.
    SettleErrorBound,
}

/// Why an image was refused by [`decode`](crate::decode) or could not be
/// written by [`encode`](crate::encode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TableError {
    /// Fewer bytes than a header and a CRC.
    TooShort {
        /// Bytes received.
        len: u32,
    },
    /// The first four bytes are not [`MAGIC`](crate::MAGIC).
    BadMagic,
    /// The format version is not [`FORMAT_VERSION`](crate::FORMAT_VERSION).
    UnsupportedVersion {
        /// Version found in the header.
        found: u16,
    },
    /// The kind byte names no known table kind.
    UnknownKind {
        /// Kind byte found in the header.
        found: u8,
    },
    /// A reserved header byte is not zero.
    ReservedNotZero,
    /// The image length does not equal header + declared payload + CRC.
    LengthMismatch {
        /// Payload length declared in the header.
        declared_payload: u32,
        /// Payload length implied by the bytes received.
        actual_payload: u32,
    },
    /// The stored CRC does not match the header and payload.
    CrcMismatch {
        /// CRC stored in the image.
        stored: u32,
        /// CRC computed over header and payload.
        computed: u32,
    },
    /// The image is of another kind than the one asked for.
    WrongKind {
        /// Kind asked for.
        expected: TableKind,
        /// Kind in the header.
        found: TableKind,
    },
    /// The payload does not parse as the kind's postcard structure.
    PayloadMalformed,
    /// The payload parses but is not the canonical encoding of its value
    /// (trailing bytes, over-long varints): re-encoding would not reproduce
    /// the uploaded bytes.
    NonCanonicalPayload,
    /// A dimension exceeds its compile-time capacity.
    DimensionOverCapacity {
        /// Which dimension.
        dimension: Dimension,
        /// Declared value.
        value: u32,
        /// Capacity.
        capacity: u32,
    },
    /// A dimension is zero where at least one is required.
    DimensionZero {
        /// Which dimension.
        dimension: Dimension,
    },
    /// A declared dimension disagrees with the length of its array.
    InconsistentDimensions {
        /// Which dimension.
        dimension: Dimension,
    },
    /// An input box has `lo >= hi`.
    EmptyBox {
        /// Input number.
        input: u8,
    },
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Which value.
        field: Field,
    },
    /// A finite value outside its allowed range (negative bound, probability
    /// above one, `k` outside [`MIN_K_SIGMA`, `MAX_K_SIGMA`], a box whose
    /// width overflows, angle interval outside [0°, 90°]).
    OutOfRange {
        /// Which value.
        field: Field,
    },
    /// A multi-index entry exceeds the table's stated maximum degree.
    IndexBeyondDegree {
        /// Term number.
        term: u16,
        /// Input number.
        input: u8,
    },
    /// Two terms have the same multi-index.
    DuplicateMultiIndex {
        /// First term with that multi-index.
        first: u16,
        /// Later term with the same multi-index.
        second: u16,
    },
    /// The caller's buffer is too small for the encoded image.
    BufferTooSmall {
        /// Bytes the image needs.
        needed: u32,
    },
    /// The value could not be serialised (should not happen for a validated
    /// table; reported rather than hidden).
    SerializeFailed,
}
