//! The decision's surrogate conditioned on the navigated state.
//!
//! With the navigated inputs fixed at the navigation solution t̂, a table
//! Σ_k c_k Π_i T_{k_i}(t_i) collapses onto its uncertain inputs: the terms
//! that share their uncertain multi-index u merge into one, with
//! c̃_u = Σ_{k : k_U = u} c_k Π_{i navigated} T_{k_i}(t̂_i). The deployment
//! benchmark table (3 navigated and 6 uncertain inputs, total degree 4)
//! goes from 715 terms to 210. Only the outputs a decision reads are kept
//! ([`DECISION_OUTPUTS`]: the landing position, the touchdown speed, the
//! impact angle).
//!
//! **Index set.** The conditioned multi-indices are closed downwards (every
//! index with one degree lowered is added, with a zero coefficient, if the
//! table lacks it) and ordered canonically (total degree, then
//! lexicographically), so that the parent of a term (its last non-zero
//! degree set to zero) comes before it.
//!
//! **Means** are Σ_u c̃_u Π_i E[T_{u_i}], products of one-dimensional
//! moments with nothing subtracted.
//!
//! **The landing-position covariance is a sum of squares.** For each
//! uncertain input, its Chebyshev basis is written in the orthonormal basis
//! φ of its measure, T_a = Σ_{b≤a} L_ab φ_b, with L the Cholesky factor of
//! the 1-D Gram matrix G_ab = E[T_a T_b] = (μ_{a+b} + μ_{|a−b|})/2; the
//! coefficients are converted along one input at a time (the set being
//! closed downwards, each fibre a_i = 0, 1, … is complete), and then
//! Σ = Σ_{u≠0} d_u d_uᵀ: a variance is non-negative by construction. The
//! closed-form double sum Σ_ij c_i c_j (G_ij − g_i g_j) it replaces could
//! cancel to a negative variance in f32.
//!
//! **Samples** (the settle check) go through the conditioned expansion for
//! the two outputs the check reads, [`SAMPLE_LANES`] samples at a time, each
//! term's basis product formed once per sample, from its parent's product
//! and one basis value. The lanes are independent: each sample's sums are
//! the same operations in the same order as for a sample alone.
//!
//! Cost: the conditioning is one hash lookup per table term, the moments
//! O(terms × degree × inputs), a sample O(conditioned terms).

use crate::chebyshev::fill_basis;
use crate::measure::{Marginal, QuantileTable, chebyshev_moments_prefix};
use crate::surrogate::SurrogateView;
use tables::Measure;
use tables::capacity::{MAX_DEGREE, MAX_INPUTS};

/// Largest number of terms of a conditioned expansion (after closing it
/// downwards). A table that needs more is refused by the decision
/// ([`ConditionError::Capacity`]), never truncated.
pub const MAX_CONDITIONED_TERMS: usize = 512;

/// Outputs a decision reads, in this order: landing position x, y, z, the
/// touchdown speed, the impact angle.
pub const DECISION_OUTPUTS: usize = 5;

/// The first three decision outputs are the landing position (then the
/// touchdown speed, then the impact angle).
const POSITION_OUTPUTS: usize = 3;

/// Slots of the open-addressing index of the keys (a power of two, at
/// least twice the capacity).
const HASH_SLOTS: usize = 2 * MAX_CONDITIONED_TERMS;
/// Values of one input's basis row.
const BASIS_ROW: usize = MAX_DEGREE + 1;
/// The products (one per term), then a basis row per uncertain input, then
/// the constant 1 in the last slot (a power of two, so that a masked index
/// needs no bounds check); each slot holds one value per sample lane.
const VALUES_LEN: usize = 1024;
/// Samples evaluated together (one value of each slot per lane).
pub const SAMPLE_LANES: usize = 4;
/// Bytes of one slot of `values` (its lanes).
const SLOT_BYTES: u32 = (4 * SAMPLE_LANES) as u32;
const BASIS_BASE: usize = MAX_CONDITIONED_TERMS;
const ONE_SLOT: usize = VALUES_LEN - 1;
const VALUES_MASK: usize = VALUES_LEN - 1;
const _: () = assert!(BASIS_BASE + MAX_INPUTS * BASIS_ROW < ONE_SLOT);
const _: () = assert!(VALUES_LEN.is_power_of_two() && HASH_SLOTS.is_power_of_two());
/// Lower-triangular (degree + 1)² Cholesky factor, packed.
const TRIANGLE_LEN: usize = BASIS_ROW * (BASIS_ROW + 1) / 2;
/// 1-D moments E[T_n], n ≤ 2 · degree.
const MOMENTS_LEN: usize = 2 * MAX_DEGREE + 1;

/// Why an expansion could not be conditioned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConditionError {
    /// The conditioned expansion needs more than [`MAX_CONDITIONED_TERMS`]
    /// terms.
    Capacity,
    /// The marginals or outputs do not fit the table.
    Mismatch,
    /// A Gram matrix was not positive definite in f32, or a value is not
    /// finite.
    Numerical,
}

/// Mean and landing-position covariance of the conditioned expansion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionedMoments {
    /// Means of the [`DECISION_OUTPUTS`].
    pub mean: [f32; DECISION_OUTPUTS],
    /// Covariance of the landing position (the first three outputs),
    /// symmetric, with a non-negative diagonal.
    pub position_covariance: [[f32; 3]; 3],
}

/// A key is a u128 read big-endian from 16 bytes: the total degree (u16)
/// in bytes 0–1, zeros in 2–3, then one byte per uncertain input, the
/// first one first, so that keys order canonically (total degree, then
/// lexicographically).
const KEY_FIRST_INPUT_BYTE: usize = 4;
const _: () = assert!(KEY_FIRST_INPUT_BYTE + MAX_INPUTS <= 16 && MAX_DEGREE <= u8::MAX as usize);

/// The key of one degree more in uncertain input `position`.
const UNIT_KEYS: [u128; MAX_INPUTS] = unit_keys();

/// Only ever evaluated at compile time (it initialises a `const`), so an
/// out-of-range index here is a build error, never a run-time panic.
#[allow(clippy::indexing_slicing)]
const fn unit_keys() -> [u128; MAX_INPUTS] {
    let mut keys = [0u128; MAX_INPUTS];
    let mut position = 0;
    while position < MAX_INPUTS {
        let input_shift = 8 * (15 - KEY_FIRST_INPUT_BYTE - position) as u32;
        keys[position] = (1u128 << input_shift) | (1u128 << 112);
        position += 1;
    }
    keys
}

/// The key one degree up in uncertain input `position`.
fn unit_key(position: usize) -> u128 {
    UNIT_KEYS.get(position).copied().unwrap_or(0)
}

/// Degree of uncertain input `position` in `key`.
fn key_degree(key: u128, position: usize) -> usize {
    usize::from(
        key.to_be_bytes()
            .get(KEY_FIRST_INPUT_BYTE + position)
            .copied()
            .unwrap_or(0),
    )
}

/// Slot of a key in the hash index (multiplicative hashing of both halves).
fn hash_slot(key: u128) -> usize {
    let folded = (key as u64) ^ ((key >> 64) as u64).rotate_left(29);
    (folded.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 54) as usize & (HASH_SLOTS - 1)
}

/// Working memory of a decision: the conditioned expansion and its
/// scratch. It lives with the caller (one static on board) so that a
/// decision needs only a small stack.
#[derive(Debug, Clone)]
pub struct DecisionWorkspace {
    terms: usize,
    n_uncertain: usize,
    max_degree: usize,
    measures: [Measure; MAX_INPUTS],
    keys: [u128; MAX_CONDITIONED_TERMS],
    coefficients: [[f32; DECISION_OUTPUTS]; MAX_CONDITIONED_TERMS],
    /// Per term, what a sample needs, contiguous: the references of its
    /// parent's product and of its basis value in `values`
    /// (`plan_base` + [`SLOT_BYTES`] × slot), then the touchdown speed's
    /// and impact angle's coefficients (bits). On the Cortex-M4F
    /// `plan_base` is the address of `values`, so that the kernel reads
    /// through the references; elsewhere it is 0.
    plan: [[u32; 4]; MAX_CONDITIONED_TERMS],
    plan_base: u32,
    /// Terms up to the last parent: a sample needs only their products.
    parents_end: usize,
    /// Term index + 1 per hash slot (0: empty).
    index: [u16; HASH_SLOTS],
    values: [[f32; SAMPLE_LANES]; VALUES_LEN],
    /// The Cholesky factor of a 1-D Gram matrix (2.2 KB: here rather than
    /// on the decision's stack).
    factor: [f32; TRIANGLE_LEN],
    /// The settle check's sample maps, tabulated for its run.
    pub(crate) quantiles: QuantileTable,
}

impl Default for DecisionWorkspace {
    fn default() -> Self {
        DecisionWorkspace::new()
    }
}

impl DecisionWorkspace {
    /// An empty workspace (usable in a `static`).
    pub const fn new() -> DecisionWorkspace {
        DecisionWorkspace {
            terms: 0,
            n_uncertain: 0,
            max_degree: 0,
            measures: [Measure::Uniform; MAX_INPUTS],
            keys: [0; MAX_CONDITIONED_TERMS],
            coefficients: [[0.0; DECISION_OUTPUTS]; MAX_CONDITIONED_TERMS],
            plan: [[0; 4]; MAX_CONDITIONED_TERMS],
            plan_base: 0,
            parents_end: 0,
            index: [0; HASH_SLOTS],
            values: [[0.0; SAMPLE_LANES]; VALUES_LEN],
            factor: [0.0; TRIANGLE_LEN],
            quantiles: QuantileTable::new(),
        }
    }

    /// Terms of the current conditioned expansion.
    pub fn n_terms(&self) -> usize {
        self.terms
    }

    /// Uncertain inputs of the current conditioned expansion.
    pub fn n_uncertain(&self) -> usize {
        self.n_uncertain
    }

    /// The measure of uncertain input `position` (in table order among the
    /// uncertain inputs).
    pub fn measure(&self, position: usize) -> Option<Measure> {
        self.measures
            .get(..self.n_uncertain)?
            .get(position)
            .copied()
    }

    /// Condition `view` on `marginals` (one per input: `Fixed` for a
    /// navigated input at its mapped value, `Measure` for an uncertain one)
    /// keeping `outputs` (table output numbers of the decision outputs).
    pub fn condition(
        &mut self,
        view: &SurrogateView<'_, f32>,
        marginals: &[Marginal<f32>],
        outputs: [usize; DECISION_OUTPUTS],
    ) -> Result<(), ConditionError> {
        let d = view.n_inputs();
        if marginals.len() != d || outputs.iter().any(|&o| o >= view.n_outputs()) {
            return Err(ConditionError::Mismatch);
        }
        self.terms = 0;
        self.max_degree = view.max_degree();
        self.index.iter_mut().for_each(|slot| *slot = 0);
        // Navigated basis rows; uncertain inputs numbered in table order.
        let mut fixed_basis = [[0.0f32; BASIS_ROW]; MAX_INPUTS];
        let mut position_of = [usize::MAX; MAX_INPUTS];
        let mut n_uncertain = 0usize;
        for ((marginal, row), position) in marginals
            .iter()
            .zip(fixed_basis.iter_mut())
            .zip(position_of.iter_mut())
        {
            match *marginal {
                Marginal::Fixed(t) => {
                    if !t.is_finite() || t.abs() > 1.0 {
                        return Err(ConditionError::Numerical);
                    }
                    fill_basis(t, row);
                }
                Marginal::Measure(measure) => {
                    if let Some(slot) = self.measures.get_mut(n_uncertain) {
                        *slot = measure;
                    }
                    *position = n_uncertain;
                    n_uncertain += 1;
                }
            }
        }
        self.n_uncertain = n_uncertain;
        // The constant term first: the root of every parent chain.
        self.insert(0)?;
        for (index, coefficients) in view.terms() {
            let mut bytes = [0u8; 16];
            let mut total = 0u16;
            let mut factor = 1.0f32;
            for ((&degree, row), &position) in index.iter().zip(&fixed_basis).zip(&position_of) {
                if degree == 0 {
                    continue;
                }
                if position == usize::MAX {
                    factor *= row.get(usize::from(degree)).copied().unwrap_or(f32::NAN);
                } else if let Some(byte) = bytes.get_mut(KEY_FIRST_INPUT_BYTE + position) {
                    *byte = degree;
                    total += u16::from(degree);
                }
            }
            let [high, low] = total.to_be_bytes();
            bytes[0] = high;
            bytes[1] = low;
            let term = self.insert(u128::from_be_bytes(bytes))?;
            if let Some(row) = self.coefficients.get_mut(term) {
                for (value, &output) in row.iter_mut().zip(&outputs) {
                    *value += factor * coefficients.get(output).copied().unwrap_or(f32::NAN);
                }
            }
        }
        self.close_downwards()?;
        self.sort_canonically();
        self.link_parents()
    }

    /// The index of `key`, inserting it with zero coefficients if new.
    fn insert(&mut self, key: u128) -> Result<usize, ConditionError> {
        let mut slot = hash_slot(key);
        loop {
            let entry = self.index.get(slot).copied().unwrap_or(0);
            if entry == 0 {
                break;
            }
            let term = usize::from(entry) - 1;
            if self.keys.get(term) == Some(&key) {
                return Ok(term);
            }
            slot = (slot + 1) & (HASH_SLOTS - 1);
        }
        let term = self.terms;
        if term >= MAX_CONDITIONED_TERMS {
            return Err(ConditionError::Capacity);
        }
        if let (Some(k), Some(c), Some(s)) = (
            self.keys.get_mut(term),
            self.coefficients.get_mut(term),
            self.index.get_mut(slot),
        ) {
            *k = key;
            *c = [0.0; DECISION_OUTPUTS];
            *s = u16::try_from(term + 1).unwrap_or(0);
        }
        self.terms += 1;
        Ok(term)
    }

    /// The index of `key`, if present.
    fn find(&self, key: u128) -> Option<usize> {
        let mut slot = hash_slot(key);
        loop {
            let entry = usize::from(*self.index.get(slot)?);
            if entry == 0 {
                return None;
            }
            if self.keys.get(entry - 1) == Some(&key) {
                return Some(entry - 1);
            }
            slot = (slot + 1) & (HASH_SLOTS - 1);
        }
    }

    /// Add every index with one degree lowered (zero coefficients), until
    /// the set is closed downwards.
    fn close_downwards(&mut self) -> Result<(), ConditionError> {
        let mut term = 0;
        while term < self.terms {
            let key = self.keys.get(term).copied().unwrap_or(0);
            let degrees = key.to_be_bytes();
            let degrees = degrees.get(KEY_FIRST_INPUT_BYTE..).unwrap_or(&[]);
            for (position, &degree) in degrees.iter().enumerate().take(self.n_uncertain) {
                if degree > 0 {
                    self.insert(key - unit_key(position))?;
                }
            }
            term += 1;
        }
        Ok(())
    }

    /// Order the terms by key (canonically) if they are not already, and
    /// rebuild the hash index. Tables written by the ground are canonical,
    /// so this is the rare path (insertion sort, quadratic).
    fn sort_canonically(&mut self) {
        let n = self.terms;
        let keys = self.keys.get(..n).unwrap_or(&[]);
        if keys.windows(2).all(|pair| pair.first() < pair.get(1)) {
            return;
        }
        for i in 1..n {
            let mut j = i;
            while j > 0 && self.keys.get(j - 1) > self.keys.get(j) {
                self.keys.swap(j - 1, j);
                self.coefficients.swap(j - 1, j);
                j -= 1;
            }
        }
        self.index.iter_mut().for_each(|slot| *slot = 0);
        for term in 0..n {
            let key = self.keys.get(term).copied().unwrap_or(0);
            let mut slot = hash_slot(key);
            while self.index.get(slot).is_some_and(|&entry| entry != 0) {
                slot = (slot + 1) & (HASH_SLOTS - 1);
            }
            if let Some(entry) = self.index.get_mut(slot) {
                *entry = u16::try_from(term + 1).unwrap_or(0);
            }
        }
    }

    /// Each term's parent (its last non-zero degree set to zero) and the
    /// basis slot of the dropped factor.
    fn link_parents(&mut self) -> Result<(), ConditionError> {
        let mut parents_end = 0usize;
        for term in 0..self.terms {
            let key = self.keys.get(term).copied().unwrap_or(0);
            let mut bytes = key.to_be_bytes();
            let last = bytes
                .get(KEY_FIRST_INPUT_BYTE..KEY_FIRST_INPUT_BYTE + self.n_uncertain)
                .and_then(|degrees| degrees.iter().rposition(|&degree| degree > 0));
            let (parent, slot) = match last {
                None => (ONE_SLOT, ONE_SLOT),
                Some(position) => {
                    let degree = key_degree(key, position);
                    let [high, low] = (u16::from_be_bytes([bytes[0], bytes[1]])
                        - u16::try_from(degree).unwrap_or(0))
                    .to_be_bytes();
                    bytes[0] = high;
                    bytes[1] = low;
                    if let Some(byte) = bytes.get_mut(KEY_FIRST_INPUT_BYTE + position) {
                        *byte = 0;
                    }
                    let parent = self
                        .find(u128::from_be_bytes(bytes))
                        .ok_or(ConditionError::Mismatch)?;
                    (parent, BASIS_BASE + position * BASIS_ROW + degree)
                }
            };
            let [_, _, _, speed, angle] = self
                .coefficients
                .get(term)
                .copied()
                .unwrap_or([f32::NAN; DECISION_OUTPUTS]);
            if parent != ONE_SLOT {
                parents_end = parents_end.max(parent + 1);
            }
            if let Some(entry) = self.plan.get_mut(term) {
                *entry = [
                    slot_reference(0, parent),
                    slot_reference(0, slot),
                    speed.to_bits(),
                    angle.to_bits(),
                ];
            }
        }
        self.plan_base = 0;
        self.parents_end = parents_end;
        Ok(())
    }

    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    /// Re-base the plan's references on `base` (the kernel reads through
    /// them: on the Cortex-M4F, the address of `values`).
    fn rebase_plan(&mut self, base: u32) {
        let old = self.plan_base;
        for entry in self.plan.iter_mut().take(self.terms) {
            let [parent, slot, _, _] = entry;
            *parent = parent.wrapping_sub(old).wrapping_add(base);
            *slot = slot.wrapping_sub(old).wrapping_add(base);
        }
        self.plan_base = base;
    }

    /// Every term's product from the current basis rows, in every lane, and
    /// the speed and angle sums per lane: the kernel on the Cortex-M4F, else
    /// the portable loop (the same numbers). The products are kept for
    /// every term if `keep_products`, else at least for the parents.
    fn sum(&mut self, keep_products: bool) -> ([f32; SAMPLE_LANES], [f32; SAMPLE_LANES]) {
        if let Some(one) = self.values.get_mut(ONE_SLOT) {
            *one = [1.0; SAMPLE_LANES];
        }
        let stored = if keep_products {
            self.terms
        } else {
            self.parents_end
        };
        #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
        {
            // Exposed: the kernel reads through these addresses.
            let base = self.values.as_ptr().expose_provenance() as u32;
            if self.plan_base != base {
                self.rebase_plan(base);
            }
            let plan = self.plan.get(..self.terms).unwrap_or(&[]);
            if let Some(sums) = crate::kernel::sample_sum_lanes(plan, stored, &mut self.values) {
                return sums;
            }
        }
        sample_sum(
            self.plan.get(..self.terms).unwrap_or(&[]),
            stored,
            self.plan_base,
            &mut self.values,
        )
    }

    /// Means and landing-position covariance (see the module docs).
    pub fn moments(&mut self) -> Result<ConditionedMoments, ConditionError> {
        let p = self.max_degree;
        // 1-D moments E[T_n], n ≤ 2p (what the Gram matrices need), computed
        // once per run of equal measures and shared by both passes.
        let mut moments_1d = [0.0f32; MOMENTS_LEN];
        let moments_len = (2 * p + 1).min(MOMENTS_LEN);
        let mut moments_of: Option<Measure> = None;
        let mut fill = |measure: Measure, moments_1d: &mut [f32; MOMENTS_LEN]| {
            if moments_of != Some(measure) {
                let prefix = moments_1d.get_mut(..moments_len).unwrap_or(&mut []);
                chebyshev_moments_prefix(Marginal::Measure(measure), prefix);
                moments_of = Some(measure);
            }
        };
        // Means: basis rows = 1-D moments E[T_a], a ≤ p.
        for position in 0..self.n_uncertain {
            let measure = self.measure(position).ok_or(ConditionError::Mismatch)?;
            fill(measure, &mut moments_1d);
            let base = BASIS_BASE + position * BASIS_ROW;
            for (a, &mu) in moments_1d.iter().enumerate().take(p + 1) {
                if let Some(value) = self.values.get_mut(base + a) {
                    *value = [mu; SAMPLE_LANES];
                }
            }
        }
        // Every term's product of its rows' entries (the sums are unused).
        let _ = self.sum(true);
        let mut mean = [0.0f32; DECISION_OUTPUTS];
        for (row, &[g, ..]) in self
            .coefficients
            .iter()
            .zip(self.values.iter())
            .take(self.terms)
        {
            for (m, &c) in mean.iter_mut().zip(row) {
                *m += c * g;
            }
        }
        // Covariance: convert the position columns (no longer needed in
        // the Chebyshev basis) to the orthonormal bases, one input at a
        // time, in place.
        let mut factor_of: Option<Measure> = None;
        for position in 0..self.n_uncertain {
            let measure = self.measure(position).ok_or(ConditionError::Mismatch)?;
            if factor_of != Some(measure) {
                fill(measure, &mut moments_1d);
                cholesky_of_gram(&moments_1d, p, &mut self.factor)?;
                factor_of = Some(measure);
            }
            self.convert_along(position);
        }
        let mut position_covariance = [[0.0f32; 3]; 3];
        for d in self.coefficients.iter().take(self.terms).skip(1) {
            for (row, &da) in position_covariance.iter_mut().zip(d) {
                for (entry, &db) in row.iter_mut().zip(d.iter().take(POSITION_OUTPUTS)) {
                    *entry += da * db;
                }
            }
        }
        let finite = mean.iter().all(|v| v.is_finite())
            && position_covariance.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(ConditionError::Numerical);
        }
        Ok(ConditionedMoments {
            mean,
            position_covariance,
        })
    }

    /// Apply d_b = Σ_{a≥b} L_ab c_a along uncertain input `position` to
    /// every fibre (the terms that differ only in that input's degree).
    fn convert_along(&mut self, position: usize) {
        let factor = &self.factor;
        let unit = unit_key(position);
        let mut fibre = [0usize; BASIS_ROW];
        // The key's byte of this input (its degree), as a mask.
        let degree_mask = unit.wrapping_sub(1u128 << 112).wrapping_mul(0xff);
        for term in 0..self.terms {
            let key = self.keys.get(term).copied().unwrap_or(0);
            if key & degree_mask != 0 {
                continue;
            }
            let mut len = 0usize;
            let mut member = Some(term);
            let mut next_key = key;
            while let Some(index) = member {
                if let Some(slot) = fibre.get_mut(len) {
                    *slot = index;
                    len += 1;
                } else {
                    break;
                }
                next_key += unit;
                member = self.find(next_key);
            }
            // In place, ascending b: d_b needs c_a for a ≥ b only.
            for b in 0..len {
                let mut sum = [0.0f32; POSITION_OUTPUTS];
                for a in b..len {
                    let l_ab = factor.get(a * (a + 1) / 2 + b).copied().unwrap_or(0.0);
                    let c_a = fibre
                        .get(a)
                        .and_then(|&i| self.coefficients.get(i))
                        .copied()
                        .unwrap_or([0.0; DECISION_OUTPUTS]);
                    for (s, c) in sum.iter_mut().zip(c_a) {
                        *s += l_ab * c;
                    }
                }
                if let Some(target) = fibre.get(b).and_then(|&i| self.coefficients.get_mut(i)) {
                    for (t, s) in target.iter_mut().zip(sum) {
                        *t = s;
                    }
                }
            }
        }
    }

    /// The largest change of a sample's (touchdown speed, impact angle)
    /// that the sample maps' error ([`crate::math::sample_map_error`]) can
    /// cause: Σ_k e_k · Σ_terms |c| n_k², Markov's bound |T_n'| ≤ n² on
    /// each uncertain input's derivative. Zero without `fast-math`.
    pub fn sample_map_effect(&self) -> (f32, f32) {
        let (mut speed, mut angle) = (0.0f32, 0.0f32);
        for position in 0..self.n_uncertain {
            let error = self
                .measure(position)
                .map_or(0.0, crate::math::sample_map_error);
            if error == 0.0 {
                continue;
            }
            let (mut speed_slope, mut angle_slope) = (0.0f32, 0.0f32);
            for (key, &[_, _, speed_bits, angle_bits]) in
                self.keys.iter().zip(&self.plan).take(self.terms)
            {
                let n = key_degree(*key, position) as f32;
                speed_slope += libm::fabsf(f32::from_bits(speed_bits)) * n * n;
                angle_slope += libm::fabsf(f32::from_bits(angle_bits)) * n * n;
            }
            speed += error * speed_slope;
            angle += error * angle_slope;
        }
        // The sums' own rounding (a few ulps), and never below zero.
        (speed * 1.001, angle * 1.001)
    }

    /// The touchdown speed and impact angle at mapped uncertain inputs
    /// `t_uncertain` (one per uncertain input, in [−1, 1]).
    pub fn speed_and_angle(&mut self, t_uncertain: &[f32]) -> (f32, f32) {
        let mut lanes = [[0.0f32; SAMPLE_LANES]; MAX_INPUTS];
        for (lane, &t) in lanes.iter_mut().zip(t_uncertain) {
            *lane = [t; SAMPLE_LANES];
        }
        let ([speed, ..], [angle, ..]) =
            self.speed_and_angle_lanes(lanes.get(..t_uncertain.len()).unwrap_or(&[]));
        (speed, angle)
    }

    /// The touchdown speeds and impact angles of [`SAMPLE_LANES`] samples
    /// at once: `t_uncertain[position][lane]` is uncertain input
    /// `position` of sample `lane` (mapped, in [−1, 1]). Each lane's
    /// numbers are those of [`Self::speed_and_angle`] on that sample alone.
    pub fn speed_and_angle_lanes(
        &mut self,
        t_uncertain: &[[f32; SAMPLE_LANES]],
    ) -> ([f32; SAMPLE_LANES], [f32; SAMPLE_LANES]) {
        let p = self.max_degree;
        for (position, t) in t_uncertain.iter().enumerate().take(self.n_uncertain) {
            let base = BASIS_BASE + position * BASIS_ROW;
            if let Some(row) = self.values.get_mut(base..=base + p) {
                fill_basis_lanes(*t, row);
            }
        }
        self.sum(false)
    }

    /// The conditioned terms as (degrees per uncertain input, the decision
    /// outputs' coefficients), for tests and telemetry. After
    /// [`Self::moments`] the position columns hold the orthonormal-basis
    /// coefficients.
    pub fn term(&self, term: usize) -> Option<([u8; MAX_INPUTS], [f32; DECISION_OUTPUTS])> {
        if term >= self.terms {
            return None;
        }
        let key = *self.keys.get(term)?;
        let mut degrees = [0u8; MAX_INPUTS];
        for (position, degree) in degrees.iter_mut().enumerate().take(self.n_uncertain) {
            *degree = u8::try_from(key_degree(key, position)).unwrap_or(u8::MAX);
        }
        Some((degrees, *self.coefficients.get(term)?))
    }
}

/// The reference of slot `slot` of `values` for a plan based at `base`.
fn slot_reference(base: u32, slot: usize) -> u32 {
    base.wrapping_add(SLOT_BYTES.wrapping_mul((slot & VALUES_MASK) as u32))
}

/// `row[n] = T_n(t)` in every lane: [`fill_basis`]'s operations, lane by
/// lane.
fn fill_basis_lanes(t: [f32; SAMPLE_LANES], row: &mut [[f32; SAMPLE_LANES]]) {
    let two_t = t.map(|t| t + t);
    if let Some(first) = row.first_mut() {
        *first = [1.0; SAMPLE_LANES];
    }
    if let Some(second) = row.get_mut(1) {
        *second = t;
    }
    let (mut previous, mut current) = ([1.0f32; SAMPLE_LANES], t);
    for value in row.iter_mut().skip(2) {
        let mut next = [0.0f32; SAMPLE_LANES];
        for (((n, &two_t), &c), &p) in next.iter_mut().zip(&two_t).zip(&current).zip(&previous) {
            *n = two_t * c - p;
        }
        previous = current;
        current = next;
        *value = next;
    }
}

/// Σ_terms (c_speed, c_angle) · product over `plan` (based at `base`), in
/// every lane, forming each product from its parent's (kept for the first
/// `stored` terms). Out of line, so
/// that the plan and the values are pointers in registers.
#[inline(never)]
fn sample_sum(
    plan: &[[u32; 4]],
    stored: usize,
    base: u32,
    values: &mut [[f32; SAMPLE_LANES]; VALUES_LEN],
) -> ([f32; SAMPLE_LANES], [f32; SAMPLE_LANES]) {
    let slot = |reference: u32| (reference.wrapping_sub(base) / SLOT_BYTES) as usize & VALUES_MASK;
    let mut speed = [0.0f32; SAMPLE_LANES];
    let mut angle = [0.0f32; SAMPLE_LANES];
    for (term, &[parent, basis, speed_bits, angle_bits]) in plan.iter().enumerate() {
        // Masked indices into a power-of-two array: no bounds checks.
        let parent = values
            .get(slot(parent))
            .copied()
            .unwrap_or([0.0; SAMPLE_LANES]);
        let basis = values
            .get(slot(basis))
            .copied()
            .unwrap_or([0.0; SAMPLE_LANES]);
        let mut product = [0.0f32; SAMPLE_LANES];
        for ((p, &a), &b) in product.iter_mut().zip(&parent).zip(&basis) {
            *p = a * b;
        }
        if term < stored
            && let Some(value) = values.get_mut(term & VALUES_MASK)
        {
            *value = product;
        }
        let (c_speed, c_angle) = (f32::from_bits(speed_bits), f32::from_bits(angle_bits));
        for (s, &p) in speed.iter_mut().zip(&product) {
            *s += c_speed * p;
        }
        for (a, &p) in angle.iter_mut().zip(&product) {
            *a += c_angle * p;
        }
    }
    (speed, angle)
}

/// The Cholesky factor L (packed lower triangle) of the Gram matrix
/// G_ab = (μ_{a+b} + μ_{|a−b|})/2, a, b ≤ p, of one input's Chebyshev basis.
fn cholesky_of_gram(
    moments: &[f32; MOMENTS_LEN],
    p: usize,
    factor: &mut [f32; TRIANGLE_LEN],
) -> Result<(), ConditionError> {
    let mu = |n: usize| moments.get(n).copied().unwrap_or(f32::NAN);
    let at = |factor: &[f32; TRIANGLE_LEN], a: usize, b: usize| {
        factor.get(a * (a + 1) / 2 + b).copied().unwrap_or(f32::NAN)
    };
    for a in 0..=p {
        for b in 0..=a {
            let gram = (mu(a + b) + mu(a - b)) * 0.5;
            let mut sum = gram;
            for k in 0..b {
                sum -= at(factor, a, k) * at(factor, b, k);
            }
            let value = if a == b {
                if sum.is_nan() || sum <= 0.0 {
                    return Err(ConditionError::Numerical);
                }
                libm::sqrtf(sum)
            } else {
                sum / at(factor, b, b)
            };
            if let Some(entry) = factor.get_mut(a * (a + 1) / 2 + b) {
                *entry = value;
            }
        }
    }
    Ok(())
}
