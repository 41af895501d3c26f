//! The single evaluator of multivariate Chebyshev surrogates, used on board
//! (f32) and by the ground harness (f64).
//!
//! Evaluation maps each input from its box to t ∈ [−1, 1], fills
//! T_0..T_p(t) per input by the three-term recurrence, then sums the sparse
//! expansion over the multi-index set for all outputs at once. Cost:
//! d·p for the recurrences plus terms × (d + m) multiply-adds.

use crate::chebyshev::fill_basis;
use crate::real::Real;
use tables::capacity::{MAX_DEGREE, MAX_INPUTS, MAX_TERMS};
use tables::{InputSpec, SurrogateTable};

/// Why a surrogate could not be evaluated. Each variant prints as a
/// sentence.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, thiserror::Error,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum EvalError {
    /// The surrogate has no inputs.
    #[error("the surrogate has no inputs")]
    NoInputs,
    /// The surrogate has more inputs than the evaluator's capacity.
    #[error("the surrogate has {inputs} inputs, more than the evaluator's {capacity}")]
    InputsOverCapacity {
        /// Inputs of the surrogate.
        inputs: u32,
        /// The capacity.
        capacity: u8,
    },
    /// The surrogate's stated degree exceeds the evaluator's capacity.
    #[error("the surrogate's degree {degree} exceeds the evaluator's {capacity}")]
    DegreeOverCapacity {
        /// Stated degree.
        degree: u32,
        /// The capacity.
        capacity: u8,
    },
    /// Multi-index or coefficient arrays disagree with the dimensions, or a
    /// multi-index entry exceeds the stated degree.
    #[error("the surrogate's arrays disagree with its dimensions")]
    InconsistentSurrogate,
    /// The input slice has the wrong length.
    #[error("{found} input values given, the surrogate takes {expected}")]
    InputLength {
        /// Inputs the surrogate takes.
        expected: u8,
        /// Values given.
        found: u32,
    },
    /// An input number that the surrogate does not have.
    #[error("input {input} does not exist: the surrogate has {inputs} inputs")]
    NoSuchInput {
        /// The number asked for.
        input: u32,
        /// Inputs of the surrogate.
        inputs: u8,
    },
    /// The output slice is shorter than the number of outputs.
    #[error("the output buffer is shorter than the surrogate's {expected} outputs")]
    OutputLength {
        /// Outputs the surrogate gives.
        expected: u8,
    },
    /// Input `input` is NaN or infinite.
    #[error("input {input} is not finite")]
    NonFiniteInput {
        /// Input number.
        input: u8,
    },
    /// Input `input` lies outside the surrogate's box (no extrapolation).
    #[error("input {input} is outside the surrogate's box (no extrapolation)")]
    OutsideBox {
        /// Input number.
        input: u8,
    },
    /// An [`EvaluationPlan`] used with another surrogate than it was
    /// prepared for, or never prepared.
    #[error("the evaluation plan was prepared for another surrogate")]
    PlanMismatch,
    /// The surrogate's terms are not closed downwards (a term whose last
    /// non-zero degree set to zero is not an earlier term): it has no
    /// plan; use [`SurrogateView::evaluate`].
    #[error("the surrogate's terms are not closed downwards: no evaluation plan")]
    NotDownwardClosed,
}

/// `value` as `u8`, saturating (indices and counts in errors).
pub(crate) fn saturating_u8(value: usize) -> u8 {
    u8::try_from(value).unwrap_or(u8::MAX)
}

/// `value` as `u32`, saturating.
pub(crate) fn saturating_u32(value: usize) -> u32 {
    u32::try_from(value).unwrap_or(u32::MAX)
}

/// Chebyshev values T_0..T_MAX_DEGREE for each input.
pub(crate) type BasisTable<S> = [[S; MAX_DEGREE + 1]; MAX_INPUTS];

/// A checked, borrowed view of a surrogate's data: the box and measures,
/// the flat multi-index array (terms × d) and the flat coefficient array
/// (terms × m). The term count is not limited here, so the ground can
/// evaluate surrogates larger than a flight table through this same code.
#[derive(Debug, Clone, Copy)]
pub struct SurrogateView<'a, S> {
    inputs: &'a [InputSpec<S>],
    n_outputs: usize,
    max_degree: usize,
    multi_indices: &'a [u8],
    coefficients: &'a [S],
}

impl<'a, S: Real> SurrogateView<'a, S> {
    /// Check and wrap surrogate data. Input boxes and coefficient values are
    /// not re-validated here (the table decoder did that for uploaded tables).
    pub fn new(
        inputs: &'a [InputSpec<S>],
        n_outputs: usize,
        max_degree: usize,
        multi_indices: &'a [u8],
        coefficients: &'a [S],
    ) -> Result<SurrogateView<'a, S>, EvalError> {
        let d = inputs.len();
        if d == 0 {
            return Err(EvalError::NoInputs);
        }
        if d > MAX_INPUTS {
            return Err(EvalError::InputsOverCapacity {
                inputs: saturating_u32(d),
                capacity: saturating_u8(MAX_INPUTS),
            });
        }
        if max_degree > MAX_DEGREE {
            return Err(EvalError::DegreeOverCapacity {
                degree: saturating_u32(max_degree),
                capacity: saturating_u8(MAX_DEGREE),
            });
        }
        if n_outputs == 0 || !multi_indices.len().is_multiple_of(d) {
            return Err(EvalError::InconsistentSurrogate);
        }
        let terms = multi_indices.len() / d;
        if coefficients.len() != terms.saturating_mul(n_outputs)
            || !degrees_at_most(multi_indices, max_degree)
        {
            return Err(EvalError::InconsistentSurrogate);
        }
        Ok(SurrogateView {
            inputs,
            n_outputs,
            max_degree,
            multi_indices,
            coefficients,
        })
    }

    /// View of a table.
    pub fn of_table(table: &'a SurrogateTable<S>) -> Result<SurrogateView<'a, S>, EvalError> {
        SurrogateView::new(
            &table.inputs,
            usize::from(table.n_outputs),
            usize::from(table.max_degree),
            &table.multi_indices,
            &table.coefficients,
        )
    }

    /// Number of inputs d.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of outputs m.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// Number of terms.
    pub fn n_terms(&self) -> usize {
        self.multi_indices.len() / self.inputs.len()
    }

    /// Stated maximum degree per input.
    pub fn max_degree(&self) -> usize {
        self.max_degree
    }

    /// The inputs (box and measure).
    pub fn inputs(&self) -> &'a [InputSpec<S>] {
        self.inputs
    }

    /// Flat multi-indices, terms × d.
    pub fn multi_indices(&self) -> &'a [u8] {
        self.multi_indices
    }

    /// Flat coefficients, terms × m.
    pub fn coefficients(&self) -> &'a [S] {
        self.coefficients
    }

    /// Terms as (multi-index, coefficients per output) pairs.
    pub fn terms(&self) -> impl Iterator<Item = (&'a [u8], &'a [S])> + 'a {
        self.multi_indices
            .chunks_exact(self.inputs.len())
            .zip(self.coefficients.chunks_exact(self.n_outputs))
    }

    /// Map physical input `input` to t ∈ [−1, 1]: exactly −1 at `lo`, +1 at
    /// `hi`. Refuses NaN/inf and values outside the box.
    pub fn map_input(&self, input: usize, x: S) -> Result<S, EvalError> {
        let index = saturating_u8(input);
        let spec = self.inputs.get(input).ok_or(EvalError::NoSuchInput {
            input: saturating_u32(input),
            inputs: saturating_u8(self.inputs.len()),
        })?;
        if !x.is_finite() {
            return Err(EvalError::NonFiniteInput { input: index });
        }
        if x < spec.lo || x > spec.hi {
            return Err(EvalError::OutsideBox { input: index });
        }
        let t = ((x - spec.lo) - (spec.hi - x)) / (spec.hi - spec.lo);
        // A box whose width overflows gives NaN: refuse rather than clamp.
        if !t.is_finite() {
            return Err(EvalError::NonFiniteInput { input: index });
        }
        Ok(t.max(-S::one()).min(S::one()))
    }

    /// Evaluate all outputs at the physical inputs `x` (d values) into
    /// `out[..m]`.
    ///
    /// ```
    /// use fsw_core::{EvalError, SurrogateView};
    /// use tables::{InputRole, InputSpec, Measure};
    ///
    /// // y = 2 + 3 T_1(t), t the input x ∈ [0, 10] mapped to [−1, 1].
    /// let inputs = [InputSpec::new("x", "m", 0.0, 10.0, Measure::Uniform, InputRole::Uncertain)?];
    /// let view = SurrogateView::new(&inputs, 1, 1, &[0, 1], &[2.0, 3.0])?;
    /// let mut y = [0.0];
    /// view.evaluate(&[7.5], &mut y)?; // t = 0.5
    /// assert_eq!(y[0], 3.5);
    /// // Never extrapolates.
    /// assert_eq!(view.evaluate(&[11.0], &mut y), Err(EvalError::OutsideBox { input: 0 }));
    /// # Ok::<(), Box<dyn core::error::Error>>(())
    /// ```
    pub fn evaluate(&self, x: &[S], out: &mut [S]) -> Result<(), EvalError> {
        let mut unit = [S::zero(); MAX_INPUTS];
        if x.len() != self.inputs.len() {
            return Err(EvalError::InputLength {
                expected: saturating_u8(self.inputs.len()),
                found: saturating_u32(x.len()),
            });
        }
        for (k, (t, &value)) in unit.iter_mut().zip(x).enumerate() {
            *t = self.map_input(k, value)?;
        }
        self.evaluate_unit(unit.get(..x.len()).unwrap_or(&[]), out)
    }

    /// Evaluate all outputs at mapped inputs `t` ∈ [−1, 1]^d into `out[..m]`.
    pub fn evaluate_unit(&self, t: &[S], out: &mut [S]) -> Result<(), EvalError> {
        let d = self.inputs.len();
        if t.len() != d {
            return Err(EvalError::InputLength {
                expected: saturating_u8(d),
                found: saturating_u32(t.len()),
            });
        }
        let Some(out) = out.get_mut(..self.n_outputs) else {
            return Err(EvalError::OutputLength {
                expected: u8::try_from(self.n_outputs).unwrap_or(u8::MAX),
            });
        };
        for (k, &value) in t.iter().enumerate() {
            let index = u8::try_from(k).unwrap_or(u8::MAX);
            if !value.is_finite() {
                return Err(EvalError::NonFiniteInput { input: index });
            }
            if value.abs() > S::one() {
                return Err(EvalError::OutsideBox { input: index });
            }
        }
        let mut basis: BasisTable<S> = [[S::zero(); MAX_DEGREE + 1]; MAX_INPUTS];
        for (row, &value) in basis.iter_mut().zip(t) {
            fill_basis(value, row.get_mut(..=self.max_degree).unwrap_or(&mut []));
        }
        self.sum_terms(&basis, out);
        Ok(())
    }

    /// out = Σ_terms c_t Π_k basis[k][i_tk], for the table's output count
    /// (monomorphised, so that the accumulators live in registers).
    fn sum_terms(&self, basis: &BasisTable<S>, out: &mut [S]) {
        match self.n_outputs {
            1 => self.sum_terms_m::<1>(basis, out),
            2 => self.sum_terms_m::<2>(basis, out),
            3 => self.sum_terms_m::<3>(basis, out),
            4 => self.sum_terms_m::<4>(basis, out),
            5 => self.sum_terms_m::<5>(basis, out),
            6 => self.sum_terms_m::<6>(basis, out),
            7 => self.sum_terms_m::<7>(basis, out),
            8 => self.sum_terms_m::<8>(basis, out),
            // More outputs than a flight table holds (ground analyses):
            // the same sum, accumulated in `out`.
            _ => self.sum_terms_any(basis, out),
        }
    }

    /// The sum for any output count, bit for bit [`Self::sum_terms_m`].
    fn sum_terms_any(&self, basis: &BasisTable<S>, out: &mut [S]) {
        out.iter_mut().for_each(|o| *o = S::zero());
        let d = self.inputs.len();
        let terms = self
            .multi_indices
            .chunks_exact(d.max(1))
            .zip(self.coefficients.chunks_exact(self.n_outputs.max(1)));
        for (index, coefficients) in terms {
            let mut product = S::one();
            for (row, &n) in basis.iter().zip(index) {
                if n != 0 {
                    product = product * row.get(usize::from(n)).copied().unwrap_or(S::zero());
                }
            }
            for (o, &c) in out.iter_mut().zip(coefficients) {
                *o = *o + c * product;
            }
        }
    }

    /// The sum for `M` outputs. Bit for bit the plain loop over every
    /// factor: a degree-0 factor is T₀ = 1 exactly, and multiplying by it
    /// changes nothing, so only the others are multiplied, in input order;
    /// each output adds `c · product` in term order, unfused.
    fn sum_terms_m<const M: usize>(&self, basis: &BasisTable<S>, out: &mut [S]) {
        let d = self.inputs.len();
        let mut accumulators = [S::zero(); M];
        let terms = self
            .multi_indices
            .chunks_exact(d.max(1))
            .zip(self.coefficients.chunks_exact(M));
        for (index, coefficients) in terms {
            let mut product = S::one();
            for (row, &n) in basis.iter().zip(index) {
                if n != 0 {
                    product = product * row.get(usize::from(n)).copied().unwrap_or(S::zero());
                }
            }
            for (accumulator, &c) in accumulators.iter_mut().zip(coefficients) {
                *accumulator = *accumulator + c * product;
            }
        }
        for (o, a) in out.iter_mut().zip(accumulators) {
            *o = a;
        }
    }
}

/// Slots of an [`EvaluationPlan`]'s product buffer: a power of two above
/// [`MAX_TERMS`], so that a masked index needs no bounds check.
const PRODUCT_SLOTS: usize = 2048;
/// The product slot holding 1 (the parent of the constant term).
const ONE_PRODUCT: usize = PRODUCT_SLOTS - 1;
/// Slots of the flat basis buffer (input k, degree n at k·(MAX_DEGREE+1)+n).
const BASIS_SLOTS: usize = 512;
/// The basis slot holding 1 (the constant term's factor).
const ONE_BASIS: usize = BASIS_SLOTS - 1;
/// Stride of one input's row in the flat basis buffer.
const BASIS_ROW: usize = MAX_DEGREE + 1;
const _: () = assert!(MAX_TERMS < ONE_PRODUCT && MAX_INPUTS * BASIS_ROW < ONE_BASIS);

/// A surrogate's evaluation plan: per term, its parent (the term with its
/// last non-zero degree set to zero) and the basis value of that factor,
/// so that each term's product is one multiplication of its parent's
/// product, formed once. The parent's product is the in-order product of
/// every factor but the last, so the planned sum is bit for bit
/// [`SurrogateView::evaluate`]'s. Prepared once per table (O(terms ·
/// log terms · d)); holds the products and basis values of an evaluation
/// (16 KB for `f32`: place it with the caller, e.g. in a `static`).
#[derive(Debug, Clone)]
pub struct EvaluationPlan<S> {
    /// Parent product slot (low 16 bits) and basis slot (high 16 bits).
    entries: [u32; MAX_TERMS],
    terms: usize,
    /// Which surrogate it was prepared for: its multi-index array's
    /// address and length, and its input count.
    prepared_for: (usize, usize, usize),
    products: [S; PRODUCT_SLOTS],
    basis: [S; BASIS_SLOTS],
    /// The Cortex-M4F kernel's form of `entries`: per term, the addresses
    /// of its parent's product and of its basis value, and the buffers'
    /// addresses they were computed for (rebuilt when the plan has moved).
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    addresses: [[u32; 2]; MAX_TERMS],
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    addresses_for: (u32, u32),
    /// Whether the kernel's pairs may run: no even term is the child of
    /// the term just before it.
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    pairable: bool,
}

impl<S: Real> Default for EvaluationPlan<S> {
    fn default() -> Self {
        EvaluationPlan::new()
    }
}

/// The canonical order of multi-indices: total degree, then
/// lexicographically.
fn canonical_cmp(a: &[u8], b: &[u8]) -> core::cmp::Ordering {
    let total = |index: &[u8]| index.iter().map(|&n| u32::from(n)).sum::<u32>();
    (total(a), a).cmp(&(total(b), b))
}

impl<S: Real> EvaluationPlan<S> {
    /// An unprepared plan (usable in a `static`).
    pub const fn new() -> EvaluationPlan<S> {
        EvaluationPlan {
            entries: [0; MAX_TERMS],
            terms: 0,
            prepared_for: (0, 0, 0),
            products: [S::ZERO; PRODUCT_SLOTS],
            basis: [S::ZERO; BASIS_SLOTS],
            #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
            addresses: [[0; 2]; MAX_TERMS],
            #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
            addresses_for: (0, 0),
            #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
            pairable: false,
        }
    }

    /// Prepare the plan of `view` (at most [`MAX_TERMS`] terms, closed
    /// downwards). Parents are found by binary search when the terms are
    /// in canonical order (every table is), else by a linear one.
    pub fn prepare(&mut self, view: &SurrogateView<'_, S>) -> Result<(), EvalError> {
        self.prepared_for = (0, 0, 0);
        let d = view.n_inputs();
        let terms = view.n_terms();
        if terms > MAX_TERMS {
            return Err(EvalError::InconsistentSurrogate);
        }
        let indices = view.multi_indices();
        let canonical = tables::is_canonical(indices, d);
        let term = |t: usize| indices.get(t * d..(t + 1) * d).unwrap_or(&[]);
        let mut parent_index = [0u8; MAX_INPUTS];
        for (t, entry) in self.entries.iter_mut().enumerate().take(terms) {
            let index = term(t);
            let Some(last) = index.iter().rposition(|&n| n != 0) else {
                *entry = (ONE_PRODUCT as u32) | ((ONE_BASIS as u32) << 16);
                continue;
            };
            let parent_key = parent_index.get_mut(..d).unwrap_or(&mut []);
            parent_key.copy_from_slice(index);
            let degree = usize::from(parent_key.get(last).copied().unwrap_or(0));
            if let Some(n) = parent_key.get_mut(last) {
                *n = 0;
            }
            let parent_key: &[u8] = parent_key;
            let parent = if canonical {
                let mut lo = 0usize;
                let mut hi = t;
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    match canonical_cmp(term(mid), parent_key) {
                        core::cmp::Ordering::Less => lo = mid + 1,
                        _ => hi = mid,
                    }
                }
                (lo < t && term(lo) == parent_key).then_some(lo)
            } else {
                // A parent must come first: its product is formed before.
                (0..t).find(|&p| term(p) == parent_key)
            };
            let parent = parent.ok_or(EvalError::NotDownwardClosed)?;
            let slot = last * BASIS_ROW + degree;
            *entry = (parent as u32) | ((slot as u32) << 16);
        }
        self.terms = terms;
        self.prepared_for = (indices.as_ptr().addr(), indices.len(), d);
        #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
        {
            self.pairable = self
                .entries
                .iter()
                .enumerate()
                .take(terms)
                .all(|(t, &entry)| t < 2 || t % 2 == 1 || (entry & 0xffff) as usize != t - 1);
            self.build_addresses();
        }
        Ok(())
    }

    /// [`SurrogateView::evaluate`] through the plan: the same checks, the
    /// same numbers bit for bit. `view` must be the surrogate the plan was
    /// prepared for ([`EvalError::PlanMismatch`] otherwise).
    pub fn evaluate(
        &mut self,
        view: &SurrogateView<'_, S>,
        x: &[S],
        out: &mut [S],
    ) -> Result<(), EvalError> {
        let indices = view.multi_indices();
        if self.prepared_for != (indices.as_ptr().addr(), indices.len(), view.n_inputs()) {
            return Err(EvalError::PlanMismatch);
        }
        let d = view.n_inputs();
        if x.len() != d {
            return Err(EvalError::InputLength {
                expected: saturating_u8(d),
                found: saturating_u32(x.len()),
            });
        }
        let m = view.n_outputs();
        let Some(out) = out.get_mut(..m) else {
            return Err(EvalError::OutputLength {
                expected: saturating_u8(m),
            });
        };
        let p = view.max_degree();
        for (k, &value) in x.iter().enumerate() {
            let t = view.map_input(k, value)?;
            let start = k * BASIS_ROW;
            if let Some(row) = self.basis.get_mut(start..=start + p) {
                fill_basis(t, row);
            }
        }
        if let Some(one) = self.basis.get_mut(ONE_BASIS) {
            *one = S::one();
        }
        if let Some(one) = self.products.get_mut(ONE_PRODUCT) {
            *one = S::one();
        }
        let coefficients = view.coefficients();
        #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
        if m == 8 && self.kernel_sum(coefficients, out) {
            return Ok(());
        }
        let entries = self.entries.get(..self.terms).unwrap_or(&[]);
        let (products, basis) = (&mut self.products, &self.basis);
        match m {
            1 => planned_sum::<S, 1>(entries, coefficients, products, basis, out),
            2 => planned_sum::<S, 2>(entries, coefficients, products, basis, out),
            3 => planned_sum::<S, 3>(entries, coefficients, products, basis, out),
            4 => planned_sum::<S, 4>(entries, coefficients, products, basis, out),
            5 => planned_sum::<S, 5>(entries, coefficients, products, basis, out),
            6 => planned_sum::<S, 6>(entries, coefficients, products, basis, out),
            7 => planned_sum::<S, 7>(entries, coefficients, products, basis, out),
            8 => planned_sum::<S, 8>(entries, coefficients, products, basis, out),
            _ => return view.evaluate(x, out),
        }
        Ok(())
    }
}

#[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
impl<S: Real> EvaluationPlan<S> {
    /// The buffers' addresses now.
    fn buffer_addresses(&self) -> (u32, u32) {
        // Exposed: the kernel reads through these addresses.
        (
            self.products.as_ptr().expose_provenance() as u32,
            self.basis.as_ptr().expose_provenance() as u32,
        )
    }

    /// Every term's two addresses in today's buffers.
    fn build_addresses(&mut self) {
        let bases = self.buffer_addresses();
        let size = core::mem::size_of::<S>() as u32;
        for (address, &entry) in self
            .addresses
            .iter_mut()
            .zip(&self.entries)
            .take(self.terms)
        {
            let parent = entry & (PRODUCT_SLOTS as u32 - 1);
            let slot = (entry >> 16) & (BASIS_SLOTS as u32 - 1);
            *address = [bases.0 + parent * size, bases.1 + slot * size];
        }
        self.addresses_for = bases;
    }

    /// The 8-output sum by the target's kernel ([`Real::planned_sum_8`]):
    /// false if the scalar has none (then the portable loop runs).
    fn kernel_sum(&mut self, coefficients: &[S], out: &mut [S]) -> bool {
        if !self.pairable {
            return false;
        }
        if self.addresses_for != self.buffer_addresses() {
            // Moved since it was prepared.
            self.build_addresses();
        }
        let addresses = self.addresses.get(..self.terms).unwrap_or(&[]);
        S::planned_sum_8(
            addresses,
            coefficients,
            &mut self.products,
            &self.basis,
            out,
        )
    }
}

/// Σ_terms c_t · product_t for `M` outputs, each product its parent's
/// times one basis value; accumulators in registers, masked indices (no
/// bounds checks).
#[inline(never)]
fn planned_sum<S: Real, const M: usize>(
    entries: &[u32],
    coefficients: &[S],
    products: &mut [S; PRODUCT_SLOTS],
    basis: &[S; BASIS_SLOTS],
    out: &mut [S],
) {
    let mut accumulators = [S::ZERO; M];
    for (term, (&entry, row)) in entries.iter().zip(coefficients.chunks_exact(M)).enumerate() {
        let parent = (entry as usize) & (PRODUCT_SLOTS - 1);
        let slot = ((entry >> 16) as usize) & (BASIS_SLOTS - 1);
        let product = products.get(parent).copied().unwrap_or(S::ZERO)
            * basis.get(slot).copied().unwrap_or(S::ZERO);
        if let Some(value) = products.get_mut(term & (PRODUCT_SLOTS - 1)) {
            *value = product;
        }
        for (accumulator, &c) in accumulators.iter_mut().zip(row) {
            *accumulator = *accumulator + c * product;
        }
    }
    for (o, a) in out.iter_mut().zip(accumulators) {
        *o = a;
    }
}

/// Whether every byte of `degrees` is at most `max_degree` (below 128),
/// four bytes a step: per byte, `(b | ((b & 0x7f) + 127 − max)) & 0x80` is
/// set exactly when b > max (b ≥ 128 has the bit already; for b < 128 the
/// sum reaches 128 exactly when b > max, and never carries into the next
/// byte). A decision checks its surrogate's 6,435 degree bytes so, a
/// quarter of the instructions of a byte-wise scan.
fn degrees_at_most(degrees: &[u8], max_degree: usize) -> bool {
    let Ok(max) = u8::try_from(max_degree) else {
        return true;
    };
    if max >= 0x80 {
        return degrees.iter().all(|&b| b <= max);
    }
    let add = u32::from_ne_bytes([0x7f - max; 4]);
    let flagged = |word: u32| (word | ((word & 0x7f7f_7f7f) + add)) & 0x8080_8080;
    let words = degrees.chunks_exact(4);
    let tail_ok = words.remainder().iter().all(|&b| b <= max);
    let mut any = 0u32;
    for word in words {
        // Always four bytes; anything else counts as over the degree.
        let bytes: [u8; 4] = word.try_into().unwrap_or([0xff; 4]);
        any |= flagged(u32::from_ne_bytes(bytes));
    }
    any == 0 && tail_ok
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use tables::capacity::MAX_OUTPUTS;
    use tables::{InputRole, Measure};

    fn spec(lo: f64, hi: f64) -> InputSpec<f64> {
        InputSpec {
            name: tables::Name::new(),
            unit: tables::Unit::new(),
            lo,
            hi,
            measure: Measure::Uniform,
            role: InputRole::Uncertain,
        }
    }

    proptest::proptest! {
        /// The four-bytes-a-step degree check says what a byte-wise scan
        /// says, for every length (the tail) and every degree limit.
        #[test]
        fn the_word_wise_degree_check_is_the_byte_wise_one(
            degrees in proptest::collection::vec(
                proptest::prop_oneof![0u8..=20, proptest::num::u8::ANY], 0..40),
            max_degree in 0usize..300,
        ) {
            let byte_wise = degrees.iter().all(|&b| usize::from(b) <= max_degree);
            proptest::prop_assert_eq!(degrees_at_most(&degrees, max_degree), byte_wise);
        }
    }

    #[test]
    fn a_degree_over_the_stated_maximum_is_refused_in_any_position() {
        let inputs = [spec(-1.0, 1.0), spec(-1.0, 1.0), spec(-1.0, 1.0)];
        let mut indices = [0u8, 1, 2, 2, 2, 0, 1, 1, 1];
        assert!(SurrogateView::new(&inputs, 1, 2, &indices, &[1.0; 3]).is_ok());
        for position in 0..indices.len() {
            let kept = indices[position];
            indices[position] = 3;
            assert_eq!(
                SurrogateView::new(&inputs, 1, 2, &indices, &[1.0; 3]).err(),
                Some(EvalError::InconsistentSurrogate),
                "degree 3 at byte {position}"
            );
            indices[position] = kept;
        }
    }

    #[test]
    fn box_corners_map_to_plus_minus_one() {
        let inputs = [spec(-3.0, 5.0), spec(0.55, 0.85)];
        // y = T_1(t_0) + 10 T_1(t_1): the mapped coordinates themselves.
        let view = SurrogateView::new(&inputs, 1, 1, &[1, 0, 0, 1], &[1.0, 10.0]).unwrap();
        let mut out = [0.0];
        for (x0, t0) in [(-3.0, -1.0), (5.0, 1.0)] {
            for (x1, t1) in [(0.55, -1.0), (0.85, 1.0)] {
                view.evaluate(&[x0, x1], &mut out).unwrap();
                assert_eq!(out[0], t0 + 10.0 * t1, "corner ({x0}, {x1})");
            }
        }
        view.evaluate(&[1.0, 0.7], &mut out).unwrap();
        assert!(out[0].abs() < 1e-14);
    }

    #[test]
    fn refuses_to_extrapolate_and_non_finite_inputs() {
        let inputs = [spec(0.0, 1.0), spec(0.0, 1.0)];
        let view = SurrogateView::new(&inputs, 1, 0, &[0, 0], &[1.0]).unwrap();
        let mut out = [0.0];
        assert_eq!(
            view.evaluate(&[1.0 + 1e-12, 0.5], &mut out),
            Err(EvalError::OutsideBox { input: 0 })
        );
        assert_eq!(
            view.evaluate(&[0.5, f64::NAN], &mut out),
            Err(EvalError::NonFiniteInput { input: 1 })
        );
        assert_eq!(
            view.evaluate(&[0.5, f64::NEG_INFINITY], &mut out),
            Err(EvalError::NonFiniteInput { input: 1 })
        );
        assert_eq!(
            view.evaluate(&[0.5], &mut out),
            Err(EvalError::InputLength {
                expected: 2,
                found: 1
            })
        );
        assert_eq!(
            view.evaluate(&[0.5, 0.5], &mut []),
            Err(EvalError::OutputLength { expected: 1 })
        );
    }

    #[test]
    fn refuses_inconsistent_data() {
        let inputs = [spec(0.0, 1.0)];
        assert_eq!(
            SurrogateView::new(&inputs, 1, 2, &[3], &[1.0]).map(|_| ()),
            Err(EvalError::InconsistentSurrogate)
        );
        assert_eq!(
            SurrogateView::new(&inputs, 2, 2, &[1], &[1.0]).map(|_| ()),
            Err(EvalError::InconsistentSurrogate)
        );
        assert_eq!(
            SurrogateView::new(&inputs, 1, MAX_DEGREE + 1, &[1], &[1.0]).map(|_| ()),
            Err(EvalError::DegreeOverCapacity {
                degree: 33,
                capacity: 32
            })
        );
        assert_eq!(
            SurrogateView::<f64>::new(&[], 1, 2, &[], &[]).map(|_| ()),
            Err(EvalError::NoInputs)
        );
    }

    #[test]
    fn the_planned_sum_is_bit_for_bit_the_evaluator() {
        let mut rng = test_support::SplitMix64::new(11);
        let mut plan_f32 = std::boxed::Box::new(EvaluationPlan::<f32>::new());
        let mut plan_f64 = std::boxed::Box::new(EvaluationPlan::<f64>::new());
        for m in 1..=MAX_OUTPUTS {
            for d in [1usize, 3, 6] {
                let table64 =
                    test_support::random_surrogate(&mut rng, d, m, 4, &[Measure::Uniform]);
                let table = test_support::to_f32(&table64);
                let view = SurrogateView::of_table(&table).unwrap();
                let view64 = SurrogateView::of_table(&table64).unwrap();
                plan_f32.prepare(&view).unwrap();
                plan_f64.prepare(&view64).unwrap();
                for _ in 0..10 {
                    let x: std::vec::Vec<f64> = table64
                        .inputs
                        .iter()
                        .map(|i| rng.range(i.lo, i.hi))
                        .collect();
                    let x32: std::vec::Vec<f32> = x.iter().map(|&v| v as f32).collect();
                    let (mut a, mut b) = ([0.0f32; 8], [0.0f32; 8]);
                    view.evaluate(&x32, &mut a).unwrap();
                    plan_f32.evaluate(&view, &x32, &mut b).unwrap();
                    assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "m {m} d {d}");
                    let (mut a, mut b) = ([0.0f64; 8], [0.0f64; 8]);
                    view64.evaluate(&x, &mut a).unwrap();
                    plan_f64.evaluate(&view64, &x, &mut b).unwrap();
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "m {m} d {d}");
                }
                // The same checks as the evaluator.
                let mut out = [0.0f32; 8];
                let mut outside = x_at_lower_edges(&table);
                outside[0] -= 1.0;
                assert_eq!(
                    plan_f32.evaluate(&view, &outside, &mut out),
                    view.evaluate(&outside, &mut out)
                );
            }
        }
        // Another surrogate than the one prepared, or none.
        let table = test_support::to_f32(&test_support::random_surrogate(
            &mut rng,
            2,
            1,
            2,
            &[Measure::Uniform],
        ));
        let view = SurrogateView::of_table(&table).unwrap();
        let mut out = [0.0f32; 1];
        let x = x_at_lower_edges(&table);
        assert_eq!(
            plan_f32.evaluate(&view, &x, &mut out),
            Err(EvalError::PlanMismatch)
        );
        assert_eq!(
            EvaluationPlan::<f32>::new().evaluate(&view, &x, &mut out),
            Err(EvalError::PlanMismatch)
        );
        // Terms not closed downwards: (0,0), (1,1) lacks (1,0).
        let inputs = [spec(0.0, 1.0), spec(0.0, 1.0)];
        let gappy = SurrogateView::new(&inputs, 1, 1, &[0, 0, 1, 1], &[1.0, 2.0]).unwrap();
        let mut gappy_plan = std::boxed::Box::new(EvaluationPlan::<f64>::new());
        assert_eq!(
            gappy_plan.prepare(&gappy),
            Err(EvalError::NotDownwardClosed)
        );
    }

    fn x_at_lower_edges(table: &tables::SurrogateTable<f32>) -> std::vec::Vec<f32> {
        table.inputs.iter().map(|i| i.lo).collect()
    }

    #[test]
    fn the_register_sum_is_bit_for_bit_the_plain_loop_over_every_factor() {
        let mut rng = test_support::SplitMix64::new(7);
        for m in 1..=MAX_OUTPUTS {
            let table = test_support::to_f32(&test_support::random_surrogate(
                &mut rng,
                5,
                m,
                3,
                &[Measure::Uniform],
            ));
            let view = SurrogateView::of_table(&table).unwrap();
            for _ in 0..10 {
                let t: [f32; 5] = core::array::from_fn(|_| rng.range(-1.0, 1.0) as f32);
                let mut out = [0.0f32; 8];
                view.evaluate_unit(&t, &mut out).unwrap();
                // The plain loop: every factor, T₀ included, accumulated in
                // memory.
                let mut basis: BasisTable<f32> = [[0.0; MAX_DEGREE + 1]; MAX_INPUTS];
                for (row, &value) in basis.iter_mut().zip(&t) {
                    fill_basis(value, &mut row[..=view.max_degree()]);
                }
                let mut reference = [0.0f32; 8];
                for (index, coefficients) in view.terms() {
                    let mut product = 1.0f32;
                    for (row, &n) in basis.iter().zip(index) {
                        product *= row[usize::from(n)];
                    }
                    for (o, &c) in reference.iter_mut().zip(coefficients) {
                        *o += c * product;
                    }
                }
                for o in 0..m {
                    assert_eq!(
                        out[o].to_bits(),
                        reference[o].to_bits(),
                        "m {m}, output {o}"
                    );
                }
            }
        }
        // More outputs than a flight table holds (a ground analysis's
        // surrogate): the general path, the same numbers.
        let inputs = [spec(-1.0, 1.0)];
        let coefficients: [f64; 2 * (MAX_OUTPUTS + 2)] =
            core::array::from_fn(|i| 0.25 * i as f64 - 1.0);
        let view = SurrogateView::new(&inputs, MAX_OUTPUTS + 2, 1, &[0, 1], &coefficients).unwrap();
        let mut out = [0.0f64; MAX_OUTPUTS + 2];
        view.evaluate(&[0.5], &mut out).unwrap();
        for (o, value) in out.iter().enumerate() {
            let expected = coefficients[o] + coefficients[MAX_OUTPUTS + 2 + o] * 0.5;
            assert_eq!(value.to_bits(), expected.to_bits(), "output {o}");
        }
    }
}
