//! The ground's Chebyshev surrogate: f64 coefficients of any size, evaluated
//! and integrated through the flight core's code (`fsw_core`), convertible
//! to a `tables` surrogate and to a quantised flight image.

use super::NciError;
use fsw_core::SurrogateView;
use fsw_core::moments::{Moments, conditional_moments, moments};
use fsw_core::sobol::Sobol;
use tables::capacity::{MAX_INPUTS, MAX_OUTPUTS};
use tables::{InputSpec, OutputSpec, SurrogateTable};

/// A multivariate Chebyshev expansion over a box of inputs, in f64.
#[derive(Debug, Clone, PartialEq)]
pub struct ChebyshevSurrogate {
    /// Inputs: box, measure, role.
    pub inputs: Vec<InputSpec<f64>>,
    /// Outputs: names, units, error bounds (zero until validated).
    pub outputs: Vec<OutputSpec<f64>>,
    /// Largest degree of any single input.
    pub max_degree: usize,
    /// Multi-indices, terms × d, term-major.
    pub multi_indices: Vec<u8>,
    /// Coefficients, terms × m, term-major.
    pub coefficients: Vec<f64>,
}

/// A box [lo, hi] per output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputBounds {
    /// Lower bound per output.
    pub lo: Vec<f64>,
    /// Upper bound per output.
    pub hi: Vec<f64>,
}

impl ChebyshevSurrogate {
    /// Build from (multi-index, coefficients) terms.
    pub fn from_terms(
        inputs: Vec<InputSpec<f64>>,
        outputs: Vec<OutputSpec<f64>>,
        terms: Vec<(Vec<u8>, Vec<f64>)>,
    ) -> ChebyshevSurrogate {
        let max_degree = terms
            .iter()
            .flat_map(|(index, _)| index.iter())
            .copied()
            .max()
            .unwrap_or(0) as usize;
        let mut multi_indices = Vec::with_capacity(terms.len() * inputs.len());
        let mut coefficients = Vec::with_capacity(terms.len() * outputs.len());
        for (index, c) in terms {
            multi_indices.extend_from_slice(&index);
            coefficients.extend_from_slice(&c);
        }
        ChebyshevSurrogate {
            inputs,
            outputs,
            max_degree,
            multi_indices,
            coefficients,
        }
    }

    /// Number of terms.
    pub fn n_terms(&self) -> usize {
        self.multi_indices.len() / self.inputs.len().max(1)
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The flight core's view of this surrogate (its one evaluator).
    pub fn view(&self) -> Result<SurrogateView<'_, f64>, NciError> {
        SurrogateView::new(
            &self.inputs,
            self.outputs.len(),
            self.max_degree,
            &self.multi_indices,
            &self.coefficients,
        )
        .map_err(NciError::Evaluation)
    }

    /// Evaluate at physical inputs `x`.
    pub fn evaluate(&self, x: &[f64]) -> Result<Vec<f64>, NciError> {
        let mut out = vec![0.0; self.outputs.len()];
        self.view()?
            .evaluate(x, &mut out)
            .map_err(NciError::Evaluation)?;
        Ok(out)
    }

    /// Mean and covariance under each input's measure.
    pub fn moments(&self) -> Result<Moments<f64>, NciError> {
        self.check_moment_capacity()?;
        moments(&self.view()?).map_err(NciError::Evaluation)
    }

    /// Mean and covariance with inputs `fixed[k] = Some(x)` held at x.
    pub fn conditional_moments(&self, fixed: &[Option<f64>]) -> Result<Moments<f64>, NciError> {
        self.check_moment_capacity()?;
        conditional_moments(&self.view()?, fixed).map_err(NciError::Evaluation)
    }

    fn check_moment_capacity(&self) -> Result<(), NciError> {
        if self.outputs.len() > MAX_OUTPUTS {
            return Err(NciError::TooManyOutputsForMoments {
                outputs: self.outputs.len(),
                capacity: MAX_OUTPUTS,
            });
        }
        if self.inputs.len() > MAX_INPUTS {
            return Err(NciError::TooManyInputsForMoments {
                inputs: self.inputs.len(),
                capacity: MAX_INPUTS,
            });
        }
        Ok(())
    }

    /// A hypercube that certainly contains the image of the input box: since
    /// |T_n| ≤ 1 on [−1, 1], y_o ∈ c_0o ± Σ_{i≠0} |c_io|.
    pub fn coefficient_bounds(&self) -> OutputBounds {
        let m = self.outputs.len();
        let d = self.inputs.len();
        let mut centre = vec![0.0; m];
        let mut radius = vec![0.0; m];
        for (index, c) in self
            .multi_indices
            .chunks_exact(d)
            .zip(self.coefficients.chunks_exact(m))
        {
            let constant = index.iter().all(|&n| n == 0);
            for o in 0..m {
                if constant {
                    centre[o] += c[o];
                } else {
                    radius[o] += c[o].abs();
                }
            }
        }
        OutputBounds {
            lo: centre.iter().zip(&radius).map(|(c, r)| c - r).collect(),
            hi: centre.iter().zip(&radius).map(|(c, r)| c + r).collect(),
        }
    }

    /// The smallest box containing the surrogate's values at `samples`
    /// Sobol' points of the input box (an inner estimate of the image).
    pub fn sampled_bounds(&self, samples: u32) -> Result<OutputBounds, NciError> {
        let view = self.view()?;
        let d = self.inputs.len();
        let m = self.outputs.len();
        let sobol = Sobol::new();
        let mut lo = vec![f64::INFINITY; m];
        let mut hi = vec![f64::NEG_INFINITY; m];
        let mut t = vec![0.0; d];
        let mut out = vec![0.0; m];
        for n in 0..samples {
            for (k, value) in t.iter_mut().enumerate() {
                let u: f64 = sobol.point(n, k % MAX_INPUTS).unwrap_or(0.5);
                *value = 2.0 * u - 1.0;
            }
            view.evaluate_unit(&t, &mut out)
                .map_err(NciError::Evaluation)?;
            for o in 0..m {
                lo[o] = lo[o].min(out[o]);
                hi[o] = hi[o].max(out[o]);
            }
        }
        Ok(OutputBounds { lo, hi })
    }

    /// As a `tables` surrogate (f64), if it fits the table capacities.
    pub fn to_table(&self) -> Result<SurrogateTable<f64>, NciError> {
        let degree = u8::try_from(self.max_degree).map_err(|_| {
            NciError::Table(tables::TableError::DimensionOverCapacity {
                dimension: tables::Dimension::Degree,
                value: self.max_degree as u32,
                capacity: tables::capacity::MAX_DEGREE as u32,
            })
        })?;
        let mut table =
            SurrogateTable::new(&self.inputs, &self.outputs, degree).map_err(NciError::Table)?;
        let d = self.inputs.len();
        let m = self.outputs.len();
        // In the ICD's canonical order (total degree, then lexicographic),
        // so that the flight core proves the indices distinct in one pass.
        let mut terms: Vec<(&[u8], &[f64])> = self
            .multi_indices
            .chunks_exact(d)
            .zip(self.coefficients.chunks_exact(m))
            .collect();
        terms.sort_by_key(|(index, _)| {
            (
                index.iter().map(|&n| u32::from(n)).sum::<u32>(),
                index.to_vec(),
            )
        });
        for (index, c) in terms {
            table.push_term(index, c).map_err(NciError::Table)?;
        }
        table.check().map_err(NciError::Table)?;
        Ok(table)
    }

    /// The flight (f32) table: coefficients rounded to nearest f32, and each
    /// output's error bound increased by the worst-case effect of that
    /// rounding, Σ_t |c_t − f32(c_t)| (|T| ≤ 1), rounded up. The input box
    /// must be exactly representable in f32 (else the box itself would move).
    pub fn to_flight_table(&self) -> Result<SurrogateTable<f32>, NciError> {
        let table = self.to_table()?;
        let d = self.inputs.len();
        let m = self.outputs.len();
        for (k, input) in self.inputs.iter().enumerate() {
            if f64::from(input.lo as f32) != input.lo || f64::from(input.hi as f32) != input.hi {
                return Err(NciError::BoxNotF32(k));
            }
        }
        let mut quantisation = vec![0.0f64; m];
        for c in table.coefficients.chunks_exact(m) {
            for o in 0..m {
                quantisation[o] += (c[o] - f64::from(c[o] as f32)).abs();
            }
        }
        let inputs: Vec<InputSpec<f32>> = self
            .inputs
            .iter()
            .map(|i| i.map_scalar(|v| v as f32))
            .collect();
        let outputs: Vec<OutputSpec<f32>> = self
            .outputs
            .iter()
            .zip(&quantisation)
            .map(|(o, q)| o.map_scalar(|bound| round_up_f32(bound + q)))
            .collect();
        let mut flight =
            SurrogateTable::new(&inputs, &outputs, table.max_degree).map_err(NciError::Table)?;
        for (index, c) in table
            .multi_indices
            .chunks_exact(d)
            .zip(table.coefficients.chunks_exact(m))
        {
            let rounded: Vec<f32> = c.iter().map(|&v| v as f32).collect();
            flight.push_term(index, &rounded).map_err(NciError::Table)?;
        }
        Ok(flight)
    }
}

/// The smallest f32 ≥ `value`.
fn round_up_f32(value: f64) -> f32 {
    let nearest = value as f32;
    if f64::from(nearest) >= value {
        nearest
    } else {
        nearest.next_up()
    }
}
