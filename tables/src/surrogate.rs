//! The surrogate table: a sparse multivariate Chebyshev expansion
//! y(ξ) ≈ Σ_t c_t Π_k T_{i_tk}(t_k(ξ_k)) over a box of inputs, with the
//! measure of each input and a validated error bound per output.

use crate::capacity::{
    COEFFICIENT_LEN, MAX_DEGREE, MAX_INPUTS, MAX_K_SIGMA, MAX_OUTPUTS, MAX_TERMS, MIN_K_SIGMA,
    MULTI_INDEX_LEN, NAME_LEN, UNIT_LEN,
};
use crate::error::{Dimension, Field, TableError};
use crate::header::{HEADER_LEN, TRAILER_LEN, TableHeader, TableKind};
use crate::image::TablePayload;
use crate::reader::Reader;
use heapless::Vec;
use serde::{Deserialize, Serialize};

/// An input or output name (UTF-8, at most [`NAME_LEN`] bytes).
pub type Name = heapless::String<NAME_LEN>;
/// A unit string (UTF-8, at most [`UNIT_LEN`] bytes), e.g. `"m"`, `"m/s"`, `"deg"`.
pub type Unit = heapless::String<UNIT_LEN>;

/// The probability measure of an input over its box, in the box's mapped
/// coordinate t ∈ [−1, 1].
#[derive(
    Debug, Clone, Copy, PartialEq, Serialize, Deserialize, postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Measure {
    /// Uniform on [−1, 1].
    Uniform,
    /// Chebyshev (arcsine) density 1/(π√(1−t²)).
    Arcsine,
    /// Gaussian centred on the box, σ = half-width / `k_sigma`, truncated at
    /// ±`k_sigma` σ (the box edges).
    TruncatedGaussian {
        /// Truncation in standard deviations, in [[`MIN_K_SIGMA`], [`MAX_K_SIGMA`]].
        k_sigma: f32,
    },
}

/// How the flight core treats an input when it takes a decision.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum InputRole {
    /// Known on board at decision time (part of the navigated state): fixed
    /// to the navigation solution (conditioning).
    Navigated,
    /// Unknown (manoeuvre execution error, surface property): integrated over
    /// its measure.
    Uncertain,
}

/// One surrogate input.
#[derive(
    Debug, Clone, PartialEq, Serialize, Deserialize, postcard::experimental::max_size::MaxSize,
)]
pub struct InputSpec<S> {
    /// What the input is, e.g. `"dep_dv_mag"`.
    pub name: Name,
    /// Unit of `lo` and `hi`.
    pub unit: Unit,
    /// Lower edge of the box (in `unit`).
    pub lo: S,
    /// Upper edge of the box (in `unit`); `lo < hi`.
    pub hi: S,
    /// Measure of the input over the box.
    pub measure: Measure,
    /// Known at decision time, or uncertain.
    pub role: InputRole,
}

/// `text` as a bounded string, or [`TableError::TextTooLong`].
fn bounded<const N: usize>(text: &str) -> Result<heapless::String<N>, TableError> {
    heapless::String::try_from(text).map_err(|_| TableError::TextTooLong {
        len: u32::try_from(text.len()).unwrap_or(u32::MAX),
        capacity: u32::try_from(N).unwrap_or(u32::MAX),
    })
}

impl<S> InputSpec<S> {
    /// An input named `name` (at most [`NAME_LEN`] bytes) in `unit` (at
    /// most [`UNIT_LEN`] bytes) over the box `[lo, hi]` with its measure
    /// and role. Values are checked when the table is validated.
    pub fn new(
        name: &str,
        unit: &str,
        lo: S,
        hi: S,
        measure: Measure,
        role: InputRole,
    ) -> Result<InputSpec<S>, TableError> {
        Ok(InputSpec {
            name: bounded(name)?,
            unit: bounded(unit)?,
            lo,
            hi,
            measure,
            role,
        })
    }
}

impl<S> OutputSpec<S> {
    /// An output named `name` in `unit` with its validated error bound.
    pub fn new(name: &str, unit: &str, error_bound: S) -> Result<OutputSpec<S>, TableError> {
        Ok(OutputSpec {
            name: bounded(name)?,
            unit: bounded(unit)?,
            error_bound,
        })
    }
}

impl<S: Copy> InputSpec<S> {
    /// The same input with its box converted by `convert` (e.g. f64 → f32).
    pub fn map_scalar<T>(&self, convert: impl Fn(S) -> T) -> InputSpec<T> {
        InputSpec {
            name: self.name.clone(),
            unit: self.unit.clone(),
            lo: convert(self.lo),
            hi: convert(self.hi),
            measure: self.measure,
            role: self.role,
        }
    }
}

/// One surrogate output.
#[derive(
    Debug, Clone, PartialEq, Serialize, Deserialize, postcard::experimental::max_size::MaxSize,
)]
pub struct OutputSpec<S> {
    /// What the output is, e.g. `"land_x"`.
    pub name: Name,
    /// Unit of the output and of its error bound.
    pub unit: Unit,
    /// Validated maximum absolute error of the surrogate for this output
    /// (against Monte Carlo truth, plus quantisation), ≥ 0.
    pub error_bound: S,
}

impl<S: Copy> OutputSpec<S> {
    /// The same output with its error bound converted by `convert`.
    pub fn map_scalar<T>(&self, convert: impl Fn(S) -> T) -> OutputSpec<T> {
        OutputSpec {
            name: self.name.clone(),
            unit: self.unit.clone(),
            error_bound: convert(self.error_bound),
        }
    }
}

/// A sparse multivariate Chebyshev surrogate, generic over its scalar: the
/// ground keeps `f64` for its analyses, flight images carry `f32`.
///
/// Multi-indices and coefficients are stored flat, term-major: term `t`'s
/// degree in input `k` is `multi_indices[t * n_inputs + k]`, its coefficient
/// for output `o` is `coefficients[t * n_outputs + o]`.
#[derive(
    Debug,
    Clone,
    PartialEq,
    Default,
    Serialize,
    Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
pub struct SurrogateTable<S> {
    /// Number of inputs d (1 ..= [`MAX_INPUTS`]).
    pub n_inputs: u8,
    /// Number of outputs m (1 ..= [`MAX_OUTPUTS`]).
    pub n_outputs: u8,
    /// Number of terms (1 ..= [`MAX_TERMS`]).
    pub n_terms: u16,
    /// Stated maximum degree of any single input (≤ [`MAX_DEGREE`]).
    pub max_degree: u8,
    /// The inputs, d of them.
    pub inputs: Vec<InputSpec<S>, MAX_INPUTS>,
    /// The outputs, m of them.
    pub outputs: Vec<OutputSpec<S>, MAX_OUTPUTS>,
    /// Multi-indices, terms × d, term-major.
    #[serde(serialize_with = "serialize_byte_sequence")]
    pub multi_indices: Vec<u8, MULTI_INDEX_LEN>,
    /// Coefficients, terms × m, term-major.
    pub coefficients: Vec<S, COEFFICIENT_LEN>,
}

/// A byte vector as serde bytes: in postcard the same wire bytes as a
/// sequence of `u8` (a varint length, then the raw bytes), written at once
/// instead of one call per byte (a sixth of a 715-term table's load on the
/// Cortex-M4F, whose canonical check re-serialises the table).
fn serialize_byte_sequence<Z: serde::Serializer, B: AsRef<[u8]>>(
    bytes: &B,
    serializer: Z,
) -> Result<Z::Ok, Z::Error> {
    serializer.serialize_bytes(bytes.as_ref())
}

/// Scalars a table can hold.
pub trait TableScalar: Copy + PartialOrd + Default {
    /// Whether the value is neither NaN nor infinite.
    fn finite(self) -> bool;
    /// Whether `self − other` is finite (no overflow).
    fn difference_finite(self, other: Self) -> bool;
}

impl TableScalar for f32 {
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn difference_finite(self, other: Self) -> bool {
        (self - other).is_finite()
    }
}

impl TableScalar for f64 {
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn difference_finite(self, other: Self) -> bool {
        (self - other).is_finite()
    }
}

fn over_capacity(dimension: Dimension, value: usize, capacity: usize) -> TableError {
    TableError::DimensionOverCapacity {
        dimension,
        value: u32::try_from(value).unwrap_or(u32::MAX),
        capacity: u32::try_from(capacity).unwrap_or(u32::MAX),
    }
}

/// Check declared dimensions against zero and capacity.
fn check_dimensions(
    n_inputs: usize,
    n_outputs: usize,
    n_terms: usize,
    max_degree: usize,
) -> Result<(), TableError> {
    for (dimension, value, capacity) in [
        (Dimension::Inputs, n_inputs, MAX_INPUTS),
        (Dimension::Outputs, n_outputs, MAX_OUTPUTS),
        (Dimension::Terms, n_terms, MAX_TERMS),
    ] {
        if value == 0 {
            return Err(TableError::DimensionZero { dimension });
        }
        if value > capacity {
            return Err(over_capacity(dimension, value, capacity));
        }
    }
    if max_degree > MAX_DEGREE {
        return Err(over_capacity(Dimension::Degree, max_degree, MAX_DEGREE));
    }
    Ok(())
}

impl<S> SurrogateTable<S> {
    /// An all-empty placeholder (no inputs, no terms; not a valid table):
    /// the value of an empty table slot.
    pub const fn empty() -> SurrogateTable<S> {
        SurrogateTable {
            n_inputs: 0,
            n_outputs: 0,
            n_terms: 0,
            max_degree: 0,
            inputs: Vec::new(),
            outputs: Vec::new(),
            multi_indices: Vec::new(),
            coefficients: Vec::new(),
        }
    }
}

impl<S: TableScalar> SurrogateTable<S> {
    /// An empty surrogate (no terms yet) over `inputs` with `outputs`;
    /// add terms with [`push_term`](Self::push_term).
    pub fn new(
        inputs: &[InputSpec<S>],
        outputs: &[OutputSpec<S>],
        max_degree: u8,
    ) -> Result<SurrogateTable<S>, TableError> {
        check_dimensions(inputs.len(), outputs.len(), 1, usize::from(max_degree))?;
        let mut table = SurrogateTable {
            n_inputs: u8::try_from(inputs.len()).unwrap_or(u8::MAX),
            n_outputs: u8::try_from(outputs.len()).unwrap_or(u8::MAX),
            n_terms: 0,
            max_degree,
            inputs: Vec::new(),
            outputs: Vec::new(),
            multi_indices: Vec::new(),
            coefficients: Vec::new(),
        };
        for input in inputs {
            table
                .inputs
                .push(input.clone())
                .map_err(|_| over_capacity(Dimension::Inputs, inputs.len(), MAX_INPUTS))?;
        }
        for output in outputs {
            table
                .outputs
                .push(output.clone())
                .map_err(|_| over_capacity(Dimension::Outputs, outputs.len(), MAX_OUTPUTS))?;
        }
        Ok(table)
    }

    /// Append a term: its multi-index (d entries) and its coefficients
    /// (m entries). Values are checked by [`validate`](TablePayload::validate).
    pub fn push_term(&mut self, multi_index: &[u8], coefficients: &[S]) -> Result<(), TableError> {
        if multi_index.len() != usize::from(self.n_inputs) {
            return Err(TableError::InconsistentDimensions {
                dimension: Dimension::Inputs,
            });
        }
        if coefficients.len() != usize::from(self.n_outputs) {
            return Err(TableError::InconsistentDimensions {
                dimension: Dimension::Outputs,
            });
        }
        let terms = usize::from(self.n_terms) + 1;
        if terms > MAX_TERMS {
            return Err(over_capacity(Dimension::Terms, terms, MAX_TERMS));
        }
        self.multi_indices
            .extend_from_slice(multi_index)
            .map_err(|_| over_capacity(Dimension::Terms, terms, MAX_TERMS))?;
        self.coefficients
            .extend_from_slice(coefficients)
            .map_err(|_| over_capacity(Dimension::Terms, terms, MAX_TERMS))?;
        self.n_terms = u16::try_from(terms).unwrap_or(u16::MAX);
        Ok(())
    }

    /// Multi-index of term `term`, if it exists.
    pub fn multi_index(&self, term: usize) -> Option<&[u8]> {
        let d = usize::from(self.n_inputs);
        let start = term.checked_mul(d)?;
        self.multi_indices.get(start..start.checked_add(d)?)
    }

    /// Coefficients (one per output) of term `term`, if it exists.
    pub fn term_coefficients(&self, term: usize) -> Option<&[S]> {
        let m = usize::from(self.n_outputs);
        let start = term.checked_mul(m)?;
        self.coefficients.get(start..start.checked_add(m)?)
    }

    /// Check every value; see [`TablePayload::validate`].
    pub fn check(&self) -> Result<(), TableError> {
        check_parts(
            Declared {
                n_inputs: self.n_inputs,
                n_outputs: self.n_outputs,
                n_terms: self.n_terms,
                max_degree: self.max_degree,
            },
            &self.inputs,
            &self.outputs,
            &self.multi_indices,
            self.coefficients.len(),
            self.coefficients.iter().copied(),
        )
    }
}

/// The leading fields of a surrogate, as declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
struct Declared {
    n_inputs: u8,
    n_outputs: u8,
    n_terms: u16,
    max_degree: u8,
}

/// Every check of a surrogate's values, over its parts (a decoded table or
/// an image read in place): dimensions, boxes, measures, error bounds,
/// finite coefficients, degrees, no repeated multi-index.
fn check_parts<S: TableScalar>(
    declared: Declared,
    inputs: &[InputSpec<S>],
    outputs: &[OutputSpec<S>],
    multi_indices: &[u8],
    coefficient_count: usize,
    coefficients: impl Iterator<Item = S> + Clone,
) -> Result<(), TableError> {
    let d = usize::from(declared.n_inputs);
    let m = usize::from(declared.n_outputs);
    let terms = usize::from(declared.n_terms);
    check_dimensions(d, m, terms, usize::from(declared.max_degree))?;
    for (dimension, len, expected) in [
        (Dimension::Inputs, inputs.len(), d),
        (Dimension::Outputs, outputs.len(), m),
        (Dimension::Terms, multi_indices.len(), terms * d),
        (Dimension::Terms, coefficient_count, terms * m),
    ] {
        if len != expected {
            return Err(TableError::InconsistentDimensions { dimension });
        }
    }
    for (index, input) in (0u8..).zip(inputs.iter()) {
        if !input.lo.finite() {
            return Err(TableError::NonFinite {
                field: Field::InputLower(index),
            });
        }
        if !input.hi.finite() {
            return Err(TableError::NonFinite {
                field: Field::InputUpper(index),
            });
        }
        if input.lo >= input.hi {
            return Err(TableError::EmptyBox { input: index });
        }
        // The width itself must be finite (hi − lo can overflow).
        if !input.hi.difference_finite(input.lo) {
            return Err(TableError::OutOfRange {
                field: Field::InputUpper(index),
            });
        }
        if let Measure::TruncatedGaussian { k_sigma } = input.measure {
            if !k_sigma.is_finite() {
                return Err(TableError::NonFinite {
                    field: Field::InputKSigma(index),
                });
            }
            if !(MIN_K_SIGMA..=MAX_K_SIGMA).contains(&k_sigma) {
                return Err(TableError::OutOfRange {
                    field: Field::InputKSigma(index),
                });
            }
        }
    }
    for (index, output) in (0u8..).zip(outputs.iter()) {
        if !output.error_bound.finite() {
            return Err(TableError::NonFinite {
                field: Field::OutputErrorBound(index),
            });
        }
        if output.error_bound < S::default() {
            return Err(TableError::OutOfRange {
                field: Field::OutputErrorBound(index),
            });
        }
    }
    let max_degree = declared.max_degree;
    if multi_indices.iter().any(|&k| k > max_degree) {
        for (term, index) in (0u16..).zip(multi_indices.chunks_exact(d)) {
            if let Some(input) = index.iter().position(|&k| k > max_degree) {
                return Err(TableError::IndexBeyondDegree {
                    term,
                    input: u8::try_from(input).unwrap_or(u8::MAX),
                });
            }
        }
    }
    // Terms in canonical order — strictly increasing by total degree,
    // then lexicographically, the order the ground writes — cannot
    // repeat: one pass proves it. Any other order falls back to the
    // quadratic search (an early exit per pair: at 1,600 terms about
    // 1.3 M comparisons), which sorting would replace only at the cost
    // of a scratch permutation the size of the table.
    if !is_canonical(multi_indices, d) {
        for (second, later) in (0u16..).zip(multi_indices.chunks_exact(d)) {
            let earlier = multi_indices.chunks_exact(d).take(usize::from(second));
            if let Some(first) = (0u16..).zip(earlier).find(|(_, e)| *e == later) {
                return Err(TableError::DuplicateMultiIndex {
                    first: first.0,
                    second,
                });
            }
        }
    }
    // The coefficients (field 8) after the multi-indices (field 7): values
    // are checked in payload order. One flat pass for the common case
    // (every value good); the per-term pass only to name the culprit.
    if !coefficients.clone().all(|value| value.finite()) {
        let position = coefficients.clone().position(|value| !value.finite());
        if let Some(position) = position {
            return Err(TableError::NonFinite {
                field: Field::Coefficient {
                    term: u16::try_from(position / m.max(1)).unwrap_or(u16::MAX),
                    output: u8::try_from(position % m.max(1)).unwrap_or(u8::MAX),
                },
            });
        }
    }
    Ok(())
}

/// Whether the multi-indices (`d` per term) are strictly increasing in the
/// canonical order: by total degree, then lexicographically.
pub fn is_canonical(multi_indices: &[u8], d: usize) -> bool {
    let key = |index: &[u8]| index.iter().map(|&n| u32::from(n)).sum::<u32>();
    let mut terms = multi_indices.chunks_exact(d.max(1));
    let Some(mut previous) = terms.next() else {
        return true;
    };
    let mut previous_degree = key(previous);
    for term in terms {
        let degree = key(term);
        if (degree, term) <= (previous_degree, previous) {
            return false;
        }
        previous = term;
        previous_degree = degree;
    }
    true
}

/// Every field of a surrogate but the coefficients' values, encoded as in
/// the table (the coefficient count last): what postcard re-encodes in the
/// canonical check, the coefficient bytes being compared directly.
#[derive(Serialize)]
struct SurrogatePrefix<'a> {
    n_inputs: u8,
    n_outputs: u8,
    n_terms: u16,
    max_degree: u8,
    inputs: &'a [InputSpec<f32>],
    outputs: &'a [OutputSpec<f32>],
    #[serde(serialize_with = "serialize_byte_sequence")]
    multi_indices: &'a [u8],
    /// A sequence's length is a varint `usize`; as a `u32` it has the same
    /// bytes.
    coefficient_count: u32,
}

impl TablePayload for SurrogateTable<f32> {
    const KIND: TableKind = TableKind::Surrogate;

    /// The canonical check in two parts: postcard re-encodes every field up
    /// to the coefficient count; the rest of the payload must then be the
    /// coefficients' little-endian bytes exactly (how postcard writes an
    /// f32), and nothing after them. Streaming 5,720 coefficients through
    /// postcard was a third of a 715-term table's load on the Cortex-M4F.
    fn is_encoding_of_self(&self, payload: &[u8]) -> bool {
        let Ok(coefficient_count) = u32::try_from(self.coefficients.len()) else {
            return false;
        };
        let Some(coefficient_bytes) = self.coefficients.len().checked_mul(4) else {
            return false;
        };
        let Some(split) = payload.len().checked_sub(coefficient_bytes) else {
            return false;
        };
        let (head, tail) = payload.split_at(split);
        let prefix = SurrogatePrefix {
            n_inputs: self.n_inputs,
            n_outputs: self.n_outputs,
            n_terms: self.n_terms,
            max_degree: self.max_degree,
            inputs: &self.inputs,
            outputs: &self.outputs,
            multi_indices: &self.multi_indices,
            coefficient_count,
        };
        crate::image::reproduces(&prefix, head)
            && tail
                .chunks_exact(4)
                .zip(self.coefficients.iter())
                .all(|(bytes, value)| bytes == value.to_le_bytes())
    }

    fn check_declared_dimensions(payload: &[u8]) -> Result<(), TableError> {
        let (declared, _) = postcard::take_from_bytes::<Declared>(payload)
            .map_err(|_| TableError::PayloadMalformed)?;
        check_dimensions(
            usize::from(declared.n_inputs),
            usize::from(declared.n_outputs),
            usize::from(declared.n_terms),
            usize::from(declared.max_degree),
        )
    }

    fn validate(&self) -> Result<(), TableError> {
        self.check()
    }

    /// Parses straight into the existing vectors of `place`, so that
    /// decoding a 70 KB table on board needs a few hundred bytes of stack.
    fn parse_into(payload: &[u8], place: &mut Self) -> Result<(), TableError> {
        let parts = SurrogateParts::parse(payload)?;
        place.n_inputs = parts.declared.n_inputs;
        place.n_outputs = parts.declared.n_outputs;
        place.n_terms = parts.declared.n_terms;
        place.max_degree = parts.declared.max_degree;
        place.inputs = parts.inputs;
        place.outputs = parts.outputs;
        place.multi_indices.clear();
        place
            .multi_indices
            .extend_from_slice(parts.multi_indices)
            .map_err(|_| TableError::PayloadMalformed)?;
        let count = parts.coefficient_bytes.len() / 4;
        if count > COEFFICIENT_LEN {
            return Err(TableError::PayloadMalformed);
        }
        // One tight conversion loop (per-value reads and pushes were a
        // third of a 715-term table's load on the Cortex-M4F).
        place.coefficients.clear();
        place
            .coefficients
            .resize(count, 0.0)
            .map_err(|_| TableError::PayloadMalformed)?;
        for (value, bytes) in place
            .coefficients
            .iter_mut()
            .zip(parts.coefficient_bytes.chunks_exact(4))
        {
            *value = le_f32(bytes);
        }
        Ok(())
    }
}

/// An f32 from its 4 little-endian bytes (0 for a shorter slice).
fn le_f32(bytes: &[u8]) -> f32 {
    let mut word = [0u8; 4];
    crate::copy_bytes(&mut word, bytes);
    f32::from_le_bytes(word)
}

/// Read the head of a surrogate payload — the declared dimensions, the
/// inputs and outputs (into the given vectors, built where the caller
/// keeps them: no kilobyte-sized value moves through the stack), and the
/// multi-index array's length (what comes before the large arrays).
fn read_head(
    reader: &mut Reader<'_>,
    inputs: &mut Vec<InputSpec<f32>, MAX_INPUTS>,
    outputs: &mut Vec<OutputSpec<f32>, MAX_OUTPUTS>,
) -> Result<(Declared, usize), TableError> {
    let declared = Declared {
        n_inputs: reader.u8()?,
        n_outputs: reader.u8()?,
        n_terms: reader.u16()?,
        max_degree: reader.u8()?,
    };
    inputs.clear();
    for _ in 0..reader.length()? {
        let spec = InputSpec {
            name: reader.string()?,
            unit: reader.string()?,
            lo: reader.f32()?,
            hi: reader.f32()?,
            measure: match reader.length()? {
                0 => Measure::Uniform,
                1 => Measure::Arcsine,
                2 => Measure::TruncatedGaussian {
                    k_sigma: reader.f32()?,
                },
                _ => return Err(TableError::PayloadMalformed),
            },
            role: match reader.length()? {
                0 => InputRole::Navigated,
                1 => InputRole::Uncertain,
                _ => return Err(TableError::PayloadMalformed),
            },
        };
        inputs
            .push(spec)
            .map_err(|_| TableError::PayloadMalformed)?;
    }
    outputs.clear();
    for _ in 0..reader.length()? {
        let spec = OutputSpec {
            name: reader.string()?,
            unit: reader.string()?,
            error_bound: reader.f32()?,
        };
        outputs
            .push(spec)
            .map_err(|_| TableError::PayloadMalformed)?;
    }
    Ok((declared, reader.length()?))
}

/// A surrogate payload read in place: the small fields parsed, the
/// multi-index and coefficient arrays borrowed from the image (no copy).
/// This is how the flight core reads a surrogate kept in non-volatile
/// memory: RAM holds the inputs and outputs (under a kilobyte), the
/// expansion is read where it is stored.
#[derive(Debug, Clone)]
pub struct SurrogateParts<'a> {
    declared: Declared,
    /// The inputs, d of them.
    pub inputs: Vec<InputSpec<f32>, MAX_INPUTS>,
    /// The outputs, m of them.
    pub outputs: Vec<OutputSpec<f32>, MAX_OUTPUTS>,
    /// Multi-indices, terms × d, term-major.
    pub multi_indices: &'a [u8],
    /// Coefficients, terms × m, term-major, as little-endian f32 bytes.
    pub coefficient_bytes: &'a [u8],
    /// Offset of `coefficient_bytes` in the payload.
    coefficient_offset: usize,
}

impl<'a> SurrogateParts<'a> {
    /// Parse the structure of a surrogate payload (values unchecked).
    fn parse(payload: &'a [u8]) -> Result<SurrogateParts<'a>, TableError> {
        let mut parts = SurrogateParts {
            declared: Declared {
                n_inputs: 0,
                n_outputs: 0,
                n_terms: 0,
                max_degree: 0,
            },
            inputs: Vec::new(),
            outputs: Vec::new(),
            multi_indices: &[],
            coefficient_bytes: &[],
            coefficient_offset: 0,
        };
        let mut reader = Reader::new(payload);
        let (declared, multi_index_len) =
            read_head(&mut reader, &mut parts.inputs, &mut parts.outputs)?;
        parts.declared = declared;
        parts.multi_indices = reader.bytes(multi_index_len)?;
        let count = reader.length()?;
        if count > COEFFICIENT_LEN {
            return Err(TableError::PayloadMalformed);
        }
        parts.coefficient_offset = reader.position();
        parts.coefficient_bytes =
            reader.bytes(count.checked_mul(4).ok_or(TableError::PayloadMalformed)?)?;
        Ok(parts)
    }

    /// Number of inputs d.
    pub fn n_inputs(&self) -> u8 {
        self.declared.n_inputs
    }

    /// Number of outputs m.
    pub fn n_outputs(&self) -> u8 {
        self.declared.n_outputs
    }

    /// Number of terms.
    pub fn n_terms(&self) -> u16 {
        self.declared.n_terms
    }

    /// Stated maximum degree of any single input.
    pub fn max_degree(&self) -> u8 {
        self.declared.max_degree
    }

    /// Every value check of [`SurrogateTable::check`], on the parts.
    fn check(&self) -> Result<(), TableError> {
        check_parts(
            self.declared,
            &self.inputs,
            &self.outputs,
            self.multi_indices,
            self.coefficient_bytes.len() / 4,
            self.coefficient_bytes.chunks_exact(4).map(le_f32),
        )
    }

    /// Whether `payload` (the one these parts were read from) is the
    /// canonical encoding: postcard re-encodes every field up to the
    /// coefficient count, and nothing follows the coefficients.
    fn is_canonical_payload(&self, payload: &[u8]) -> bool {
        let Ok(coefficient_count) = u32::try_from(self.coefficient_bytes.len() / 4) else {
            return false;
        };
        let prefix = SurrogatePrefix {
            n_inputs: self.declared.n_inputs,
            n_outputs: self.declared.n_outputs,
            n_terms: self.declared.n_terms,
            max_degree: self.declared.max_degree,
            inputs: &self.inputs,
            outputs: &self.outputs,
            multi_indices: self.multi_indices,
            coefficient_count,
        };
        payload.len() == self.coefficient_offset + self.coefficient_bytes.len()
            && payload
                .get(..self.coefficient_offset)
                .is_some_and(|head| crate::image::reproduces(&prefix, head))
    }
}

/// The image offset of a surrogate's coefficient array, from the image's
/// first bytes (`None` if they are not a surrogate's or do not reach its
/// multi-index length). The flight core places an upload in storage so
/// that this offset falls on a 4-byte boundary, and reads the coefficients
/// in place as `f32`. The coefficient count's own length is taken from the
/// declared dimensions: an image where it differs is refused on commit.
pub fn surrogate_coefficient_offset(image_start: &[u8]) -> Option<usize> {
    let header = TableHeader::parse(image_start.get(..HEADER_LEN)?).ok()?;
    if header.kind != TableKind::Surrogate {
        return None;
    }
    let mut reader = Reader::new(image_start.get(HEADER_LEN..)?);
    let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
    let (declared, multi_index_len) = read_head(&mut reader, &mut inputs, &mut outputs).ok()?;
    let count = usize::from(declared.n_terms) * usize::from(declared.n_outputs);
    let count_len = match count {
        0..0x80 => 1,
        0x80..0x4000 => 2,
        _ => 3,
    };
    Some(HEADER_LEN + reader.position() + multi_index_len + count_len)
}

/// The most image bytes [`surrogate_coefficient_offset`] needs: a header
/// and the largest head a surrogate payload can have.
pub const SURROGATE_HEAD_MAX_LEN: usize = HEADER_LEN
    + <SurrogateTable<f32> as postcard::experimental::max_size::MaxSize>::POSTCARD_MAX_SIZE
    - MULTI_INDEX_LEN
    - 4 * COEFFICIENT_LEN;

/// Decode and fully validate a surrogate image in place: every check of
/// [`decode_into`](crate::decode_into), in the same order with the same
/// errors, without copying the arrays.
pub fn decode_surrogate_in_place(
    image: &[u8],
) -> Result<(TableHeader, SurrogateParts<'_>), TableError> {
    let (header, payload) = surrogate_payload(crate::image::decode_header(image)?, image)?;
    <SurrogateTable<f32> as TablePayload>::check_declared_dimensions(payload)?;
    let parts = SurrogateParts::parse(payload)?;
    parts.check()?;
    if !parts.is_canonical_payload(payload) {
        return Err(TableError::NonCanonicalPayload);
    }
    Ok((header, parts))
}

/// Read a surrogate image that was validated before (by
/// [`decode_surrogate_in_place`]) in place: the framing without the CRC
/// and the payload's structure, O(inputs + outputs). For tables in
/// storage, read at every use.
pub fn read_surrogate_in_place(
    image: &[u8],
) -> Result<(TableHeader, SurrogateParts<'_>), TableError> {
    let (header, payload) = surrogate_payload(crate::image::read_header(image)?, image)?;
    Ok((header, SurrogateParts::parse(payload)?))
}

/// The payload of `image`, whose framing gave `header`, if it is a
/// surrogate's.
fn surrogate_payload(
    header: TableHeader,
    image: &[u8],
) -> Result<(TableHeader, &[u8]), TableError> {
    if header.kind != TableKind::Surrogate {
        return Err(TableError::WrongKind {
            expected: TableKind::Surrogate,
            found: header.kind,
        });
    }
    let payload = image
        .get(HEADER_LEN..image.len() - TRAILER_LEN)
        .ok_or(TableError::PayloadMalformed)?;
    Ok((header, payload))
}
