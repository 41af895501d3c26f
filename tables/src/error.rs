//! Every way a table image can be refused, one variant each.

use crate::header::TableKind;

/// A dimension of a table that has a compile-time capacity.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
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
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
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
    /// Limits: the id of the surrogate they apply to.
    SurrogateId,
    /// Limits: the id of the settle boundary they use.
    SettleBoundaryId,
}

impl core::fmt::Display for Dimension {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Dimension::Inputs => "number of inputs",
            Dimension::Outputs => "number of outputs",
            Dimension::Terms => "number of terms",
            Dimension::Degree => "degree per input",
            Dimension::SettleCoefficients => "number of settle-boundary coefficients",
            Dimension::Samples => "quasi-Monte Carlo sample count",
            Dimension::ImageLength => "image length",
        })
    }
}

impl core::fmt::Display for Field {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Field::InputLower(i) => write!(f, "lower box edge of input {i}"),
            Field::InputUpper(i) => write!(f, "upper box edge of input {i}"),
            Field::InputKSigma(i) => write!(f, "truncation k of input {i}"),
            Field::OutputErrorBound(o) => write!(f, "error bound of output {o}"),
            Field::Coefficient { term, output } => {
                write!(f, "coefficient of term {term}, output {output}")
            }
            Field::TargetSite(axis) => write!(f, "target site coordinate {axis}"),
            Field::MaxMissDistance => f.write_str("allowed miss distance"),
            Field::MaxMeanTouchdownSpeed => f.write_str("maximum mean touchdown speed"),
            Field::MaxMeanImpactAngle => f.write_str("maximum mean impact angle"),
            Field::MaxFootprint => f.write_str("maximum 3σ footprint"),
            Field::MinSettleProbability => f.write_str("required settle probability"),
            Field::OutputIndex => f.write_str("output index of the limits"),
            Field::SampleCount => f.write_str("quasi-Monte Carlo sample count"),
            Field::ImpactAngleLower => f.write_str("lower end of the impact-angle interval"),
            Field::ImpactAngleUpper => f.write_str("upper end of the impact-angle interval"),
            Field::SettleCoefficient(i) => write!(f, "settle-boundary coefficient {i}"),
            Field::SettleErrorBound => f.write_str("settle-boundary error bound"),
            Field::SurrogateId => f.write_str("surrogate id of the limits"),
            Field::SettleBoundaryId => f.write_str("settle-boundary id of the limits"),
        }
    }
}

/// Why an image was refused by [`decode`](crate::decode) or could not be
/// written by [`encode`](crate::encode). Each variant prints as a sentence.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    thiserror::Error,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TableError {
    /// Fewer bytes than a header and a CRC.
    #[error("the image has {len} bytes, fewer than a header and a CRC")]
    TooShort {
        /// Bytes received.
        len: u32,
    },
    /// The first four bytes are not [`MAGIC`](crate::MAGIC).
    #[error("the image does not start with the magic \"DTBL\"")]
    BadMagic,
    /// The format version is not [`FORMAT_VERSION`](crate::FORMAT_VERSION).
    #[error(
        "format version {found} is not the supported version {}",
        crate::FORMAT_VERSION
    )]
    UnsupportedVersion {
        /// Version found in the header.
        found: u16,
    },
    /// The kind byte names no known table kind.
    #[error("table kind {found} is not a known kind")]
    UnknownKind {
        /// Kind byte found in the header.
        found: u8,
    },
    /// A reserved header byte is not zero.
    #[error("a reserved header byte is not zero")]
    ReservedNotZero,
    /// The image length does not equal header + declared payload + CRC.
    #[error(
        "the header declares a {declared_payload}-byte payload but the image holds {actual_payload}"
    )]
    LengthMismatch {
        /// Payload length declared in the header.
        declared_payload: u32,
        /// Payload length implied by the bytes received.
        actual_payload: u32,
    },
    /// The stored CRC does not match the header and payload.
    #[error("CRC mismatch: stored {stored:#010x}, computed {computed:#010x}")]
    CrcMismatch {
        /// CRC stored in the image.
        stored: u32,
        /// CRC computed over header and payload.
        computed: u32,
    },
    /// The image is of another kind than the one asked for.
    #[error("the image is a {found:?} table where a {expected:?} table was expected")]
    WrongKind {
        /// Kind asked for.
        expected: TableKind,
        /// Kind in the header.
        found: TableKind,
    },
    /// The payload does not parse as the kind's postcard structure.
    #[error("the payload does not parse as its kind's structure")]
    PayloadMalformed,
    /// The payload parses but is not the canonical encoding of its value
    /// (trailing bytes, over-long varints): re-encoding would not reproduce
    /// the uploaded bytes.
    #[error(
        "the payload is not the canonical encoding of its value (trailing bytes or over-long integers)"
    )]
    NonCanonicalPayload,
    /// A dimension exceeds its compile-time capacity.
    #[error("{dimension} is {value}, over the capacity of {capacity}")]
    DimensionOverCapacity {
        /// Which dimension.
        dimension: Dimension,
        /// Declared value.
        value: u32,
        /// Capacity.
        capacity: u32,
    },
    /// A dimension is zero where at least one is required.
    #[error("{dimension} is zero")]
    DimensionZero {
        /// Which dimension.
        dimension: Dimension,
    },
    /// A declared dimension disagrees with the length of its array.
    #[error("the declared {dimension} disagrees with the length of its array")]
    InconsistentDimensions {
        /// Which dimension.
        dimension: Dimension,
    },
    /// An input box has `lo >= hi`.
    #[error("the box of input {input} is empty (lower edge not below upper edge)")]
    EmptyBox {
        /// Input number.
        input: u8,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("the {field} is not finite")]
    NonFinite {
        /// Which value.
        field: Field,
    },
    /// A finite value outside its allowed range (negative bound, probability
    /// above one, `k` outside [`MIN_K_SIGMA`, `MAX_K_SIGMA`], a box whose
    /// width overflows, angle interval outside [0°, 90°]).
    #[error("the {field} is out of its valid range")]
    OutOfRange {
        /// Which value.
        field: Field,
    },
    /// A multi-index entry exceeds the table's stated maximum degree.
    #[error("term {term} has a degree in input {input} beyond the stated maximum degree")]
    IndexBeyondDegree {
        /// Term number.
        term: u16,
        /// Input number.
        input: u8,
    },
    /// Two terms have the same multi-index.
    #[error("terms {first} and {second} have the same multi-index")]
    DuplicateMultiIndex {
        /// First term with that multi-index.
        first: u16,
        /// Later term with the same multi-index.
        second: u16,
    },
    /// The caller's buffer is too small for the encoded image.
    #[error("the buffer is too small: the image needs {needed} bytes")]
    BufferTooSmall {
        /// Bytes the image needs.
        needed: u32,
    },
    /// The value could not be serialised (should not happen for a validated
    /// table; reported rather than hidden).
    #[error("the table could not be serialised")]
    SerializeFailed,
    /// A name or unit is longer than its capacity.
    #[error("a name or unit of {len} bytes is longer than its capacity of {capacity}")]
    TextTooLong {
        /// Bytes of UTF-8 given.
        len: u32,
        /// Capacity.
        capacity: u32,
    },
    /// The header's table id is not the slot of the table's content (a
    /// settle boundary's id must be its surface model's). Not a slot of
    /// the kind at all: [`TableError::NoSlot`].
    #[error(
        "table id {table_id} is not the slot of this table's content, which belongs in slot {expected}"
    )]
    SlotMismatch {
        /// Table id in the header.
        table_id: u16,
        /// The slot the content belongs in.
        expected: u16,
    },
    /// The header's table id is no slot of its kind (surrogates and
    /// limits have slots 0 and 1, settle boundaries 0, 1 and 2).
    #[error("table id {table_id} is no slot of a {kind:?} table (its slots are 0 to {last})")]
    NoSlot {
        /// The kind in the header.
        kind: TableKind,
        /// Table id in the header.
        table_id: u16,
        /// The kind's last slot.
        last: u16,
    },
}
