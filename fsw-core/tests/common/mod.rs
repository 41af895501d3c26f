//! Shared helpers of the fsw-core tests: a seeded generator of random
//! surrogates and the naive reference evaluator.
#![allow(
    dead_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use tables::{InputRole, InputSpec, Measure, OutputSpec, SurrogateTable};

/// SplitMix64: a small, well-known generator for reproducible test data.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
}

pub fn input<S: Copy>(lo: S, hi: S, measure: Measure, role: InputRole) -> InputSpec<S> {
    InputSpec {
        name: "x".try_into().unwrap(),
        unit: "-".try_into().unwrap(),
        lo,
        hi,
        measure,
        role,
    }
}

pub fn output<S: Copy>(name: &str, unit: &str, error_bound: S) -> OutputSpec<S> {
    OutputSpec {
        name: name.try_into().unwrap(),
        unit: unit.try_into().unwrap(),
        error_bound,
    }
}

/// All multi-indices of total degree ≤ `degree` in `d` inputs, in graded
/// lexicographic order.
pub fn total_degree_set(d: usize, degree: u8) -> Vec<Vec<u8>> {
    fn extend(prefix: &mut Vec<u8>, d: usize, budget: u8, out: &mut Vec<Vec<u8>>) {
        if prefix.len() == d {
            out.push(prefix.clone());
            return;
        }
        for k in 0..=budget {
            prefix.push(k);
            extend(prefix, d, budget - k, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    extend(&mut Vec::new(), d, degree, &mut out);
    out.sort_by_key(|index| index.iter().map(|&k| u32::from(k)).sum::<u32>());
    out
}

/// A random f64 surrogate: `d` inputs with random boxes and the given
/// measures, `m` outputs, the total-degree set of `degree`, coefficients
/// decaying like 1/(1+|i|)².
pub fn random_surrogate(
    rng: &mut SplitMix,
    d: usize,
    m: usize,
    degree: u8,
    measures: &[Measure],
) -> SurrogateTable<f64> {
    let inputs: Vec<_> = (0..d)
        .map(|k| {
            let lo = rng.range(-100.0, 100.0);
            let width = rng.range(0.01, 50.0);
            input(
                lo,
                lo + width,
                measures[k % measures.len()],
                InputRole::Uncertain,
            )
        })
        .collect();
    let outputs: Vec<_> = (0..m).map(|_| output("y", "m", 0.0)).collect();
    let mut table = SurrogateTable::new(&inputs, &outputs, degree).unwrap();
    for index in total_degree_set(d, degree) {
        let order: f64 = index.iter().map(|&k| f64::from(k)).sum();
        let coefficients: Vec<f64> = (0..m)
            .map(|_| rng.range(-1.0, 1.0) / (1.0 + order).powi(2))
            .collect();
        table.push_term(&index, &coefficients).unwrap();
    }
    table
}

/// The same surrogate rounded to f32.
pub fn to_f32(table: &SurrogateTable<f64>) -> SurrogateTable<f32> {
    let inputs: Vec<_> = table
        .inputs
        .iter()
        .map(|i| i.map_scalar(|v| v as f32))
        .collect();
    let outputs: Vec<_> = table
        .outputs
        .iter()
        .map(|o| o.map_scalar(|v| v as f32))
        .collect();
    let mut out = SurrogateTable::new(&inputs, &outputs, table.max_degree).unwrap();
    for t in 0..usize::from(table.n_terms) {
        let c: Vec<f32> = table
            .term_coefficients(t)
            .unwrap()
            .iter()
            .map(|&c| c as f32)
            .collect();
        out.push_term(table.multi_index(t).unwrap(), &c).unwrap();
    }
    out
}

/// Naive reference: T_k(t) = cos(k·arccos t), t mapped as
/// (2x − lo − hi)/(hi − lo), summed term by term in f64.
pub fn naive_evaluate<S: tables::TableScalar + Into<f64>>(
    table: &SurrogateTable<S>,
    x: &[f64],
) -> Vec<f64> {
    let d = usize::from(table.n_inputs);
    let m = usize::from(table.n_outputs);
    let t: Vec<f64> = (0..d)
        .map(|k| {
            let (lo, hi) = (table.inputs[k].lo.into(), table.inputs[k].hi.into());
            ((2.0 * x[k] - lo - hi) / (hi - lo)).clamp(-1.0, 1.0)
        })
        .collect();
    let mut out = vec![0.0; m];
    for term in 0..usize::from(table.n_terms) {
        let index = table.multi_index(term).unwrap();
        let basis: f64 = index
            .iter()
            .zip(&t)
            .map(|(&n, &tk)| (f64::from(n) * tk.acos()).cos())
            .product();
        for (o, &c) in out.iter_mut().zip(table.term_coefficients(term).unwrap()) {
            *o += c.into() * basis;
        }
    }
    out
}

/// A random point inside the surrogate's box (corners included with
/// probability 1/4 per coordinate).
pub fn random_point<S: Copy + Into<f64>>(
    rng: &mut SplitMix,
    table: &SurrogateTable<S>,
) -> Vec<f64> {
    table
        .inputs
        .iter()
        .map(|spec| {
            let (lo, hi) = (spec.lo.into(), spec.hi.into());
            match rng.below(8) {
                0 => lo,
                1 => hi,
                _ => rng.range(lo, hi),
            }
        })
        .collect()
}
