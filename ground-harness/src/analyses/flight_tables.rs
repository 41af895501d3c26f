//! The flight surrogates of a design: one per decision point, fitted by
//! NCI on the design's nominal dynamics, with error bounds that hold on
//! board.
//!
//! # Inputs
//!
//! **Deployment** (table id 0): navigated — the mothership's navigated
//! position offset from the design's deployment point (synodic x, y, z,
//! m). Its velocity is not an input: the design holds the station at rest
//! in the synodic frame, and a station-keeping velocity knowledge error
//! (`navigation.velocity_3sigma_mm_s`, 1 mm/s) is a tenth of the
//! deployment Δv's execution error (5 % of 21 cm/s, 3σ); its effect is in
//! the measured error bound. Uncertain — the deployment and braking
//! manoeuvres' execution errors (magnitude %, two tilts deg each; the
//! landing depends on the braking errors whichever way the braking
//! decision goes) and the surface restitution.
//!
//! **Braking** (table id 1): navigated — the lander's navigated state at
//! t_Δv as offsets from the design's nominal state there (synodic x, y, z
//! in m, vx, vy, vz in cm/s). Uncertain — the braking errors and the
//! restitution.
//!
//! The restitution is an input as the ICD's decision points list it; the
//! outputs are first-touchdown quantities, which no restitution changes
//! (its coefficients vanish to round-off): its effect on settling is in
//! the settle boundary, which the γ̃ maps computed over the restitution
//! range.
//!
//! # Boxes
//!
//! The navigated inputs span what navigation can deliver, so that a state
//! outside is a NO-GO by design: deployment, ±(3σ dispersion of the
//! deployment point + 3σ navigation error) × (1 + margin) per axis;
//! braking, ±(the largest offset of the true state at t_Δv over a Sobol'
//! set of the design's deployment errors + 3σ navigation error) × (1 +
//! margin) per component. Uncertain inputs: ±3σ (truncated Gaussian) and
//! the restitution range (uniform). Every box edge is rounded outwards to
//! an f32.
//!
//! # Outputs
//!
//! Landing position x, y, z (Dimorphos body frame, m), touchdown speed
//! (m/s) and impact angle (deg from the inward normal) at the first
//! touchdown on Dimorphos — what `fsw_core::decide` reads. For the
//! deployment surrogate that is the touchdown before the braking time when
//! the lander gets there first (the SIL showed GOs on landers that touched
//! down unbraked when the surrogate followed them through the body), else
//! the touchdown after braking. A node that misses takes its closest
//! approach, as in the design's chain.
//!
//! # Error bound per output
//!
//! `bound_factor × max |surrogate − propagation|` over an independent
//! random sample (the decision's situation: true state = nominal +
//! dispersion, navigated = true + navigation error, so the bound also
//! covers the unmodelled navigation error), plus the f32 evaluation on
//! board, 8 · (ε/2) · Σ|c| (the evaluator's tested bound) plus the input
//! mapping's rounding, 2ε · Σ|c|·Σ_k n_k² (|T_n'| ≤ n², |δt| ≤ 2ε), plus the
//! coefficients' rounding to f32, Σ|c − f32(c)|, added when the flight
//! table is made.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tables::{DecisionPoint, InputRole, InputSpec, Measure, OutputSpec, SurrogateTable};

use super::design::robust::{ChainModel, UncertaintyModel};
use super::design::validate::truncated_normal;
use super::design::{DecisionVector, DesignError, DesignProblem};
use crate::contact::DrawKey;
use crate::nci::sampling::to_physical_quantile;
use crate::nci::sparse_grid::SparseGrid;
use crate::nci::{ChebyshevSurrogate, fit_on_grid, to_physical};
use crate::scenario::NavigationParameters;
use crate::units::radians_to_degrees;
use crate::vector::{dot, norm};
use fsw_core::sobol::Sobol;

/// Output names and units of both flight surrogates.
pub const OUTPUTS: [(&str, &str); 5] = [
    ("land_x", "m"),
    ("land_y", "m"),
    ("land_z", "m"),
    ("speed", "m/s"),
    ("angle", "deg"),
];
/// Outputs holding the landing position.
pub const POSITION_OUTPUTS: [u8; 3] = [0, 1, 2];
/// Output holding the touchdown speed.
pub const SPEED_OUTPUT: u8 = 3;
/// Output holding the impact angle.
pub const ANGLE_OUTPUT: u8 = 4;

/// Random stream of the error-bound sample's draws.
const BOUND_STREAM: u64 = u64::from_le_bytes(*b"tblbound");

/// Settings of a table build.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlightTableConfig {
    /// Sparse-grid level of both surrogates.
    pub level: usize,
    /// Independent propagations that measure the error bound.
    pub bound_samples: usize,
    /// Factor on the measured largest error.
    pub bound_factor: f64,
    /// Relative margin of the navigated boxes.
    pub box_margin: f64,
    /// Sobol' samples of the deployment errors that size the braking box.
    pub box_samples: u32,
    /// Seed of the error-bound sample.
    pub seed: u64,
    /// The design's uncertainties.
    pub uncertainty: UncertaintyModel,
    /// The scenario's navigation errors.
    pub navigation: NavigationParameters,
    /// The scenario's restitution range.
    pub restitution: (f64, f64),
}

impl Default for FlightTableConfig {
    fn default() -> Self {
        FlightTableConfig {
            level: 2,
            bound_samples: 512,
            bound_factor: 2.0,
            box_margin: 0.1,
            box_samples: 1024,
            seed: 1,
            uncertainty: UncertaintyModel::default(),
            navigation: NavigationParameters::default(),
            restitution: (0.55, 0.85),
        }
    }
}

/// One output's error budget.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputBudget {
    /// Output name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Largest |surrogate − propagation| on the independent sample.
    pub measured_max: f64,
    /// Root mean square of the same.
    pub measured_rms: f64,
    /// `bound_factor × measured_max`.
    pub interpolation: f64,
    /// f32 evaluation and input mapping on board.
    pub evaluation_rounding: f64,
    /// Rounding of the coefficients to f32.
    pub coefficient_rounding: f64,
    /// The table's bound (f32, rounded up; at least the sum).
    pub bound: f32,
}

/// A built flight surrogate.
#[derive(Debug, Clone)]
pub struct FlightSurrogate {
    /// Its decision point.
    pub point: DecisionPoint,
    /// The f64 surrogate (error bounds before coefficient rounding).
    pub surrogate: ChebyshevSurrogate,
    /// The flight table.
    pub table: SurrogateTable<f32>,
    /// Per output.
    pub budget: Vec<OutputBudget>,
    /// Sparse-grid nodes propagated.
    pub nodes: usize,
    /// Independent samples inside the box (used for the bound) and
    /// outside it (a NO-GO by design; not used).
    pub bound_samples: (usize, usize),
}

/// One sample's draws: the truth and the navigation error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NavigationDraws {
    /// Navigation error of the deployment point (m).
    pub deployment_position_m: [f64; 3],
    /// Navigation error of the lander's state at t_Δv (m, m, m, cm/s,
    /// cm/s, cm/s).
    pub braking_state: [f64; 6],
}

impl NavigationDraws {
    /// Gaussian navigation errors truncated at 3σ, per axis.
    pub fn draw(navigation: &NavigationParameters, rng: &mut ChaCha8Rng) -> NavigationDraws {
        let position = navigation.position_3sigma_m / 3.0;
        let velocity_cm_s = navigation.velocity_3sigma_mm_s / 30.0;
        let mut z = || truncated_normal(rng);
        NavigationDraws {
            deployment_position_m: [z() * position, z() * position, z() * position],
            braking_state: [
                z() * position,
                z() * position,
                z() * position,
                z() * velocity_cm_s,
                z() * velocity_cm_s,
                z() * velocity_cm_s,
            ],
        }
    }
}

/// The smallest f32 ≤ `value` (as f64).
fn f32_down(value: f64) -> f64 {
    let nearest = value as f32;
    let down = if f64::from(nearest) <= value {
        nearest
    } else {
        nearest.next_down()
    };
    f64::from(down)
}

/// The largest f32 ≥ `value` (as f64).
fn f32_up(value: f64) -> f64 {
    -f32_down(-value)
}

fn input(
    name: &str,
    unit: &str,
    lo: f64,
    hi: f64,
    measure: Measure,
    role: InputRole,
) -> Result<InputSpec<f64>, DesignError> {
    InputSpec::new(name, unit, f32_down(lo), f32_up(hi), measure, role)
        .map_err(|e| DesignError::NoSolution(format!("input {name}: {e}")))
}

/// The flight-table model of a design: the decision points' inputs,
/// boxes, and the propagation behind every output.
pub struct FlightModel<'a> {
    problem: &'a DesignProblem,
    decision: DecisionVector,
    config: FlightTableConfig,
    nominal_braking_state: [f64; 6],
    braking_half_widths: [f64; 6],
}

impl<'a> FlightModel<'a> {
    /// The model of `decision` on `problem`: propagates the nominal
    /// trajectory and the Sobol' set that sizes the braking box.
    pub fn new(
        problem: &'a DesignProblem,
        decision: DecisionVector,
        config: FlightTableConfig,
    ) -> Result<Self, DesignError> {
        problem.check(&decision)?;
        let (nominal_braking_state, _) = problem.segment1(&decision, &[0.0; 6])?;
        let mut model = FlightModel {
            problem,
            decision,
            config,
            nominal_braking_state,
            braking_half_widths: [0.0; 6],
        };
        let inputs = model.config.uncertainty.deployment_inputs()?;
        let sobol = Sobol;
        let offsets: Vec<[f64; 6]> = (1..=model.config.box_samples.max(1))
            .into_par_iter()
            .map(|index| -> Result<[f64; 6], DesignError> {
                let mut xi = [0.0; 6];
                for (k, spec) in inputs.iter().enumerate() {
                    let u = sobol.point::<f64>(index, k).ok_or_else(|| {
                        DesignError::NoSolution(format!("no Sobol' point {index}"))
                    })?;
                    xi[k] = to_physical_quantile(spec, u);
                }
                let (state, _) = problem.segment1(&model.decision, &xi)?;
                Ok(model.braking_offsets(&state))
            })
            .collect::<Result<_, _>>()?;
        let navigation = [
            model.config.navigation.position_3sigma_m,
            model.config.navigation.position_3sigma_m,
            model.config.navigation.position_3sigma_m,
            model.config.navigation.velocity_3sigma_mm_s / 10.0,
            model.config.navigation.velocity_3sigma_mm_s / 10.0,
            model.config.navigation.velocity_3sigma_mm_s / 10.0,
        ];
        for k in 0..6 {
            let spread = offsets.iter().map(|o| o[k].abs()).fold(0.0, f64::max);
            model.braking_half_widths[k] =
                ((spread + navigation[k]) * (1.0 + model.config.box_margin)).max(1e-6);
        }
        Ok(model)
    }

    /// The design.
    pub fn decision(&self) -> &DecisionVector {
        &self.decision
    }

    /// The settings.
    pub fn config(&self) -> &FlightTableConfig {
        &self.config
    }

    /// The nominal synodic state at t_Δv (dimensionless).
    pub fn nominal_braking_state(&self) -> [f64; 6] {
        self.nominal_braking_state
    }

    /// Offsets of a synodic state at t_Δv from the nominal one (m, cm/s):
    /// the braking decision's navigated inputs.
    pub fn braking_offsets(&self, state: &[f64; 6]) -> [f64; 6] {
        let units = self.problem.units();
        let position = units.position_to_m([
            state[0] - self.nominal_braking_state[0],
            state[1] - self.nominal_braking_state[1],
            state[2] - self.nominal_braking_state[2],
        ]);
        let velocity = self.problem.cm_s_of_velocity([
            state[3] - self.nominal_braking_state[3],
            state[4] - self.nominal_braking_state[4],
            state[5] - self.nominal_braking_state[5],
        ]);
        [
            position[0],
            position[1],
            position[2],
            velocity[0],
            velocity[1],
            velocity[2],
        ]
    }

    fn uncertain_inputs(&self, point: DecisionPoint) -> Result<Vec<InputSpec<f64>>, DesignError> {
        let u = &self.config.uncertainty;
        let gaussian = |name: &str, unit: &str, three_sigma: f64| {
            let half = three_sigma.max(1e-6);
            input(
                name,
                unit,
                -half,
                half,
                Measure::TruncatedGaussian { k_sigma: 3.0 },
                InputRole::Uncertain,
            )
        };
        let mut inputs = Vec::new();
        if point == DecisionPoint::Deployment {
            inputs.push(gaussian("dep_dv_mag", "%", u.magnitude_3sigma_percent)?);
            inputs.push(gaussian("dep_tilt_1", "deg", u.pointing_3sigma_deg)?);
            inputs.push(gaussian("dep_tilt_2", "deg", u.pointing_3sigma_deg)?);
        }
        inputs.push(gaussian("brk_dv_mag", "%", u.magnitude_3sigma_percent)?);
        inputs.push(gaussian("brk_tilt_1", "deg", u.pointing_3sigma_deg)?);
        inputs.push(gaussian("brk_tilt_2", "deg", u.pointing_3sigma_deg)?);
        let (lo, hi) = self.config.restitution;
        let (lo, hi) = if hi > lo { (lo, hi) } else { (lo, lo + 1e-6) };
        inputs.push(input(
            "restitution",
            "-",
            lo,
            hi,
            Measure::Uniform,
            InputRole::Uncertain,
        )?);
        Ok(inputs)
    }

    /// The surrogate inputs of `point`, navigated first.
    pub fn inputs(&self, point: DecisionPoint) -> Result<Vec<InputSpec<f64>>, DesignError> {
        let mut inputs = Vec::new();
        match point {
            DecisionPoint::Deployment => {
                let half = (self.config.uncertainty.position_3sigma_m
                    + self.config.navigation.position_3sigma_m)
                    * (1.0 + self.config.box_margin);
                for name in ["nav_dep_x", "nav_dep_y", "nav_dep_z"] {
                    inputs.push(input(
                        name,
                        "m",
                        -half,
                        half,
                        Measure::Uniform,
                        InputRole::Navigated,
                    )?);
                }
            }
            DecisionPoint::Braking => {
                let names = [
                    ("nav_brk_x", "m"),
                    ("nav_brk_y", "m"),
                    ("nav_brk_z", "m"),
                    ("nav_brk_vx", "cm/s"),
                    ("nav_brk_vy", "cm/s"),
                    ("nav_brk_vz", "cm/s"),
                ];
                for ((name, unit), half) in names.iter().zip(self.braking_half_widths) {
                    inputs.push(input(
                        name,
                        unit,
                        -half,
                        half,
                        Measure::Uniform,
                        InputRole::Navigated,
                    )?);
                }
            }
        }
        inputs.extend(self.uncertain_inputs(point)?);
        Ok(inputs)
    }

    /// The outputs of a touchdown (body frame m, cm/s).
    fn outputs_of(&self, position_m: [f64; 3], velocity_cm_s: [f64; 3]) -> [f64; 5] {
        let (_, normal) = self.problem.surface_at(position_m);
        let speed_cm_s = norm(velocity_cm_s);
        let angle_deg = if speed_cm_s > 0.0 {
            radians_to_degrees(
                (-dot(velocity_cm_s, normal) / speed_cm_s)
                    .clamp(-1.0, 1.0)
                    .acos(),
            )
        } else {
            0.0
        };
        [
            position_m[0],
            position_m[1],
            position_m[2],
            speed_cm_s / 100.0,
            angle_deg,
        ]
    }

    /// The outputs from the true deployment offset (m) and both
    /// manoeuvres' errors (nominal dynamics): the first touchdown on
    /// Dimorphos — before the braking time if the lander gets there first
    /// (it then never brakes), else after braking, or a miss's closest
    /// approach.
    pub fn deployment_truth(
        &self,
        offset_m: [f64; 3],
        deployment_error: [f64; 3],
        braking_error: [f64; 3],
    ) -> Result<[f64; 5], DesignError> {
        let xi = [
            offset_m[0],
            offset_m[1],
            offset_m[2],
            deployment_error[0],
            deployment_error[1],
            deployment_error[2],
        ];
        let (state, touched_before_braking) = self.problem.segment1(&self.decision, &xi)?;
        if touched_before_braking {
            let units = self.problem.units();
            let position = crate::vector::add(
                self.problem.deployment_position(),
                units.position_from_m(offset_m),
            );
            let velocity = self
                .problem
                .velocity_of_cm_s(super::design::robust::executed_cm_s(
                    &self.decision.deployment,
                    deployment_error[0],
                    deployment_error[1],
                    deployment_error[2],
                ));
            let run = self
                .problem
                .propagator()
                .propagate(&crate::propagation::Request {
                    impacts: crate::propagation::ImpactMode::Stop,
                    ..crate::propagation::Request::from_state(
                        0.0,
                        super::design::join(position, velocity),
                        units.time_from_h(self.decision.braking_time_h),
                    )
                })?;
            if run.outcome.kind() == crate::contact::OutcomeKind::ImpactedWithoutBounce {
                let end = run.end_state;
                let body = self
                    .problem
                    .propagator()
                    .dynamics()
                    .secondary_body_position([end[0], end[1], end[2]]);
                return Ok(self.outputs_of(
                    units.position_to_m(body),
                    self.problem.cm_s_of_velocity([end[3], end[4], end[5]]),
                ));
            }
        }
        self.braking_truth(&state, braking_error)
    }

    /// The outputs from the true synodic state at t_Δv (dimensionless)
    /// and the braking errors.
    pub fn braking_truth(
        &self,
        state: &[f64; 6],
        braking_error: [f64; 3],
    ) -> Result<[f64; 5], DesignError> {
        let (position, velocity, _) =
            self.problem
                .segment2(&self.decision, state, &braking_error)?;
        Ok(self.outputs_of(position, velocity))
    }

    /// The synodic state (dimensionless) of braking offsets (m, cm/s).
    pub fn braking_state_of_offsets(&self, offsets: &[f64]) -> [f64; 6] {
        let units = self.problem.units();
        let position = units.position_from_m([offsets[0], offsets[1], offsets[2]]);
        let velocity = self
            .problem
            .velocity_of_cm_s([offsets[3], offsets[4], offsets[5]]);
        let n = self.nominal_braking_state;
        [
            n[0] + position[0],
            n[1] + position[1],
            n[2] + position[2],
            n[3] + velocity[0],
            n[4] + velocity[1],
            n[5] + velocity[2],
        ]
    }

    /// The outputs at a node (physical inputs in table order).
    fn node_outputs(&self, point: DecisionPoint, x: &[f64]) -> Result<[f64; 5], DesignError> {
        match point {
            DecisionPoint::Deployment => {
                self.deployment_truth([x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], x[8]])
            }
            DecisionPoint::Braking => {
                let state = self.braking_state_of_offsets(&x[..6]);
                self.braking_truth(&state, [x[6], x[7], x[8]])
            }
        }
    }

    /// Fits the surrogate of `point`, measures its error on the
    /// independent sample and makes the flight table. `progress` is
    /// called after every propagation.
    pub fn build(
        &self,
        point: DecisionPoint,
        progress: &(dyn Fn() + Sync),
    ) -> Result<FlightSurrogate, DesignError> {
        let inputs = self.inputs(point)?;
        let outputs: Vec<OutputSpec<f64>> = OUTPUTS
            .iter()
            .map(|(name, unit)| {
                OutputSpec::new(name, unit, 0.0)
                    .map_err(|e| DesignError::NoSolution(format!("output {name}: {e}")))
            })
            .collect::<Result<_, _>>()?;
        let grid = SparseGrid::new(inputs.len(), self.config.level)
            .map_err(|e| DesignError::NoSolution(format!("grid: {e}")))?;
        let values: Vec<Vec<f64>> = grid
            .nodes()
            .par_iter()
            .map(|t| {
                let x = to_physical(&inputs, t);
                let y = self.node_outputs(point, &x);
                progress();
                y.map(|y| y.to_vec())
            })
            .collect::<Result<_, _>>()?;
        let mut surrogate = fit_on_grid(&inputs, &outputs, &grid, &values);
        // The independent sample: the decision's own situation.
        let errors: Vec<Option<[f64; 5]>> = (0..self.config.bound_samples as u64)
            .into_par_iter()
            .map(|index| -> Result<Option<[f64; 5]>, DesignError> {
                let result = self.sample_error(point, &surrogate, self.config.seed, index);
                progress();
                result
            })
            .collect::<Result<_, _>>()?;
        let inside: Vec<[f64; 5]> = errors.iter().flatten().copied().collect();
        let outside = errors.len() - inside.len();
        let d = inputs.len();
        let m = outputs.len();
        let epsilon = f64::from(f32::EPSILON);
        let mut budget = Vec::with_capacity(m);
        for (o, (name, unit)) in OUTPUTS.iter().enumerate() {
            let measured_max = inside.iter().map(|e| e[o]).fold(0.0, f64::max);
            let measured_rms = if inside.is_empty() {
                0.0
            } else {
                (inside.iter().map(|e| e[o] * e[o]).sum::<f64>() / inside.len() as f64).sqrt()
            };
            let mut sum_abs = 0.0;
            let mut slope = 0.0;
            for (index, c) in surrogate
                .multi_indices
                .chunks_exact(d)
                .zip(surrogate.coefficients.chunks_exact(m))
            {
                sum_abs += c[o].abs();
                let markov: f64 = index.iter().map(|&n| f64::from(n) * f64::from(n)).sum();
                slope += c[o].abs() * markov;
            }
            let evaluation_rounding = 8.0 * 0.5 * epsilon * sum_abs + 2.0 * epsilon * slope;
            let interpolation = self.config.bound_factor * measured_max;
            budget.push(OutputBudget {
                name: (*name).to_string(),
                unit: (*unit).to_string(),
                measured_max,
                measured_rms,
                interpolation,
                evaluation_rounding,
                coefficient_rounding: 0.0,
                bound: 0.0,
            });
            surrogate.outputs[o].error_bound = interpolation + evaluation_rounding;
        }
        let table = surrogate
            .to_flight_table()
            .map_err(|e| DesignError::NoSolution(format!("flight table: {e}")))?;
        for (o, entry) in budget.iter_mut().enumerate() {
            entry.bound = table.outputs[o].error_bound;
            entry.coefficient_rounding =
                (f64::from(entry.bound) - surrogate.outputs[o].error_bound).max(0.0);
        }
        Ok(FlightSurrogate {
            point,
            surrogate,
            table,
            budget,
            nodes: grid.len(),
            bound_samples: (inside.len(), outside),
        })
    }

    /// Sample `index` of the seed-`seed` error sample of `point`:
    /// |surrogate − propagation| per output, or `None` when the navigated
    /// state is outside the box.
    pub fn sample_error(
        &self,
        point: DecisionPoint,
        surrogate: &ChebyshevSurrogate,
        seed: u64,
        index: u64,
    ) -> Result<Option<[f64; 5]>, DesignError> {
        let mut rng = DrawKey::new(seed, index, 0).rng(BOUND_STREAM);
        let u = &self.config.uncertainty;
        let mut z = || truncated_normal(&mut rng);
        let offset_m = [0, 1, 2].map(|_| z() * u.position_3sigma_m / 3.0);
        let deployment_error = [
            z() * u.magnitude_3sigma_percent / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
        ];
        let braking_error = [
            z() * u.magnitude_3sigma_percent / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
        ];
        let (lo, hi) = self.config.restitution;
        let restitution = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        let navigation = NavigationDraws::draw(&self.config.navigation, &mut rng);
        let xi = [
            offset_m[0],
            offset_m[1],
            offset_m[2],
            deployment_error[0],
            deployment_error[1],
            deployment_error[2],
        ];
        let (true_state, _) = self.problem.segment1(&self.decision, &xi)?;
        let truth = match point {
            DecisionPoint::Deployment => {
                self.deployment_truth(offset_m, deployment_error, braking_error)?
            }
            DecisionPoint::Braking => self.braking_truth(&true_state, braking_error)?,
        };
        let mut x: Vec<f64> = match point {
            DecisionPoint::Deployment => {
                let mut x: Vec<f64> = (0..3)
                    .map(|k| offset_m[k] + navigation.deployment_position_m[k])
                    .collect();
                x.extend(deployment_error);
                x
            }
            DecisionPoint::Braking => {
                let offsets = self.braking_offsets(&true_state);
                (0..6)
                    .map(|k| offsets[k] + navigation.braking_state[k])
                    .collect()
            }
        };
        x.extend(braking_error);
        x.push(restitution.clamp(lo, hi.max(lo)));
        if x.iter()
            .zip(&surrogate.inputs)
            .any(|(v, spec)| !(spec.lo..=spec.hi).contains(v))
        {
            return Ok(None);
        }
        let predicted = surrogate
            .evaluate(&x)
            .map_err(|e| DesignError::NoSolution(format!("surrogate: {e}")))?;
        Ok(Some(std::array::from_fn(|o| {
            (predicted[o] - truth[o]).abs()
        })))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analyses::design::point::{PointDesignConfig, point_design};

    #[test]
    fn a_built_table_s_bound_holds_on_an_independent_sample() {
        let scenario = crate::scenario::Scenario::load(None).unwrap();
        let problem = DesignProblem::new(&scenario, None, 0.0, 90.0, 12.0).unwrap();
        let design = point_design(
            &problem,
            &PointDesignConfig {
                braking_time_range_h: (0.5, 1.5),
                max_braking_lead_h: 0.5,
                ..PointDesignConfig::default()
            },
            &|_, _| {},
        )
        .unwrap();
        let config = FlightTableConfig {
            bound_samples: 128,
            box_samples: 64,
            uncertainty: UncertaintyModel {
                position_3sigma_m: 1.0,
                magnitude_3sigma_percent: 0.1,
                pointing_3sigma_deg: 0.05,
            },
            navigation: NavigationParameters {
                position_3sigma_m: 1.0,
                velocity_3sigma_mm_s: 0.1,
            },
            ..FlightTableConfig::default()
        };
        let model = FlightModel::new(&problem, design.decision, config).unwrap();
        for point in [DecisionPoint::Deployment, DecisionPoint::Braking] {
            let built = model.build(point, &|| {}).unwrap();
            // The braking box is sized by 64 Sobol' samples: a random
            // sample may fall just outside it (a NO-GO by design).
            assert_eq!(built.bound_samples.0 + built.bound_samples.1, 128);
            assert!(built.bound_samples.1 <= 3, "{:?}", built.bound_samples);
            // The bound covers the measured error, the f32 evaluation and
            // the coefficient rounding.
            for (o, b) in built.budget.iter().enumerate() {
                assert!(f64::from(b.bound) >= b.interpolation + b.evaluation_rounding);
                assert_eq!(built.table.outputs[o].error_bound, b.bound);
                assert!(
                    b.measured_max > 0.0,
                    "{point:?} {}: no error measured",
                    b.name
                );
            }
            // A second sample, drawn with another seed, stays inside.
            let mut inside = 0;
            for index in 0..64 {
                let Some(errors) = model
                    .sample_error(point, &built.surrogate, 2, index)
                    .unwrap()
                else {
                    continue;
                };
                inside += 1;
                for (o, e) in errors.iter().enumerate() {
                    assert!(
                        *e <= f64::from(built.budget[o].bound),
                        "{point:?} {}: error {e} over the bound {}",
                        built.budget[o].name,
                        built.budget[o].bound
                    );
                }
            }
            assert!(inside >= 58, "{inside} of 64 inside the box");
            // Restitution does not move a first touchdown: its terms vanish.
            let d = built.surrogate.inputs.len();
            let m = built.surrogate.outputs.len();
            for (index, c) in built
                .surrogate
                .multi_indices
                .chunks_exact(d)
                .zip(built.surrogate.coefficients.chunks_exact(m))
            {
                if index[d - 1] > 0 {
                    assert!(c.iter().all(|v| v.abs() < 1e-9), "{index:?}: {c:?}");
                }
            }
        }
    }
}
