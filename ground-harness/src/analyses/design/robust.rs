//! The robust design: NCI inside the transcription (model.md §5.3).
//!
//! # The uncertainties
//!
//! Gaussian, truncated at 3σ, the 3σ values configurable
//! ([`UncertaintyModel`]): the deployment position per synodic axis, the
//! magnitude of each Δv (a relative error), and each Δv's pointing as a
//! cone: two tilt angles about two axes perpendicular to the commanded
//! direction (the tilt's components are independent, so the pointing
//! error is isotropic about the commanded direction).
//!
//! # The transcription
//!
//! Segment 1 (deployment → braking): NCI on the level-L₁ sparse grid over
//! the 6 deployment uncertainties; each node is a propagation of the
//! nominal dynamics from the perturbed deployment to t_Δv; the surrogate
//! P₁ maps them to the synodic state at t_Δv. The set at t_Δv is
//! re-initialised as the hypercube of P₁'s **coefficient bounds**,
//! c₀ ± Σ_{k≠0} |c_k| per state component: since |T_n| ≤ 1 on the box, it
//! contains the surrogate's image of the whole input box, not only of the
//! samples drawn ([`crate::nci::ChebyshevSurrogate::coefficient_bounds`]).
//! Segment 2 (braking → first touchdown): NCI on the level-L₂ grid over
//! that hypercube (uniform) and the 3 braking uncertainties; each node
//! adds the perturbed braking Δv and propagates to the first touchdown on
//! Dimorphos; P₂ maps them to the touchdown position (body frame, m) and
//! velocity (cm/s).
//!
//! Landing statistics: a fixed Sobol' set (the first `samples` points
//! after the origin, 9 dimensions) through each measure's inverse CDF,
//! pushed through P₁ and then P₂: mean and covariance of the touchdown
//! position, mean speed and mean impact angle (the angle from the
//! predicted velocity and the surface normal at the radial projection of
//! the predicted position).
//!
//! # The NLP
//!
//! Objective: √(max diag Σ_r) (m), the largest landing-position standard
//! deviation (minimising it minimises max diag Σ_r). Constraints (≤ 0):
//! |E[r] − r_target| − the miss limit, E[|v|] − the speed limit,
//! E[θ] − the angle limit.
//!
//! **Misses count against the design through the statistics**, never by
//! dropping samples: a segment-2 node that does not touch down (it
//! passes Dimorphos, crashes on Didymos, escapes) takes as its value the
//! recorded state of closest approach to Dimorphos' surface, which joins
//! the touchdown state continuously at a graze and lies away from the
//! landing region otherwise; samples predicted there enlarge Σ_r and move
//! E[r], so the objective and the miss constraint see them. The predicted
//! touchdown fraction (samples whose predicted point is on the surface)
//! and the number of failed nodes (touching down before braking, or not
//! after it) are reported beside the design.
//!
//! The ξ-nodes are fixed in the unit box; a change of u moves only the
//! nominal trajectory and the segment-2 box it implies (a continuous
//! function of u), and the Sobol' set is fixed, so the objective and the
//! constraints are smooth in u wherever the node set lands, and forward
//! differences are meaningful ([`gradient_check`] verifies them).

use rayon::prelude::*;
use tables::{InputRole, InputSpec, Measure, OutputSpec};

use super::solver::{Evaluation, Iteration, Problem, SolverReport, SolverSettings, minimize};
use super::{DecisionVector, DesignError, DesignProblem, FlightOutcome, Manoeuvre};
use crate::contact::OutcomeKind;
use crate::nci::sampling::to_physical_quantile;
use crate::nci::{ChebyshevSurrogate, fit_on_grid, sparse_grid::SparseGrid, to_physical};
use crate::propagation::{ImpactMode, Request};
use crate::units::{degrees_to_radians, radians_to_degrees};
use crate::vector::{add, distance, dot, norm, orthonormal_basis, scale};
use fsw_core::sobol::Sobol;

/// The manoeuvre and deployment uncertainties (3σ values).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UncertaintyModel {
    /// Deployment position error per synodic axis, 3σ (m).
    pub position_3sigma_m: f64,
    /// Δv magnitude error of both manoeuvres, 3σ (%).
    pub magnitude_3sigma_percent: f64,
    /// Δv pointing error of both manoeuvres, 3σ per tilt axis (deg).
    pub pointing_3sigma_deg: f64,
}

impl Default for UncertaintyModel {
    fn default() -> Self {
        UncertaintyModel {
            position_3sigma_m: 100.0,
            magnitude_3sigma_percent: 5.0,
            pointing_3sigma_deg: 3.0,
        }
    }
}

fn gaussian(name: &str, unit: &str, three_sigma: f64) -> Result<InputSpec<f64>, DesignError> {
    // A zero uncertainty keeps a tiny box: the grid needs lo < hi, and
    // the nodes then all sit at the nominal value to rounding.
    let half = three_sigma.max(1e-9);
    InputSpec::new(
        name,
        unit,
        -half,
        half,
        Measure::TruncatedGaussian { k_sigma: 3.0 },
        InputRole::Uncertain,
    )
    .map_err(|e| DesignError::NoSolution(format!("input {name}: {e}")))
}

impl UncertaintyModel {
    /// The 6 deployment inputs: position errors (m), magnitude error (%),
    /// two pointing tilts (deg).
    pub fn deployment_inputs(&self) -> Result<Vec<InputSpec<f64>>, DesignError> {
        Ok(vec![
            gaussian("dep_dx", "m", self.position_3sigma_m)?,
            gaussian("dep_dy", "m", self.position_3sigma_m)?,
            gaussian("dep_dz", "m", self.position_3sigma_m)?,
            gaussian("dep_dv_mag", "%", self.magnitude_3sigma_percent)?,
            gaussian("dep_tilt_1", "deg", self.pointing_3sigma_deg)?,
            gaussian("dep_tilt_2", "deg", self.pointing_3sigma_deg)?,
        ])
    }

    /// The 3 braking inputs: magnitude error (%), two pointing tilts (deg).
    pub fn braking_inputs(&self) -> Result<Vec<InputSpec<f64>>, DesignError> {
        Ok(vec![
            gaussian("brk_dv_mag", "%", self.magnitude_3sigma_percent)?,
            gaussian("brk_tilt_1", "deg", self.pointing_3sigma_deg)?,
            gaussian("brk_tilt_2", "deg", self.pointing_3sigma_deg)?,
        ])
    }
}

/// The executed Δv (cm/s) of `manoeuvre` with a relative magnitude error
/// `magnitude_percent` and tilts `tilt_1_deg`, `tilt_2_deg` about the two
/// axes perpendicular to its direction ([`orthonormal_basis`]).
pub fn executed_cm_s(
    manoeuvre: &Manoeuvre,
    magnitude_percent: f64,
    tilt_1_deg: f64,
    tilt_2_deg: f64,
) -> [f64; 3] {
    let direction = manoeuvre.direction();
    let (e1, e2) = orthonormal_basis(direction);
    let tilted = add(
        direction,
        add(
            scale(degrees_to_radians(tilt_1_deg).tan(), e1),
            scale(degrees_to_radians(tilt_2_deg).tan(), e2),
        ),
    );
    let length = norm(tilted);
    scale(
        manoeuvre.magnitude_cm_s * (1.0 + 0.01 * magnitude_percent) / length,
        tilted,
    )
}

/// Settings of the robust design.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobustConfig {
    /// The uncertainties.
    pub uncertainty: UncertaintyModel,
    /// Sparse-grid level of segment 1.
    pub segment1_level: usize,
    /// Sparse-grid level of segment 2.
    pub segment2_level: usize,
    /// Size of the Sobol' set of the landing statistics.
    pub samples: u32,
    /// Limit of |E[r_land] − r_target| (m).
    pub max_miss_m: f64,
    /// Limit of E[|v_land|] (cm/s).
    pub max_mean_speed_cm_s: f64,
    /// Limit of E[θ_land] (deg).
    pub max_mean_impact_angle_deg: f64,
    /// The NLP solver.
    pub solver: SolverSettings,
    /// Where the NLP's statistics come from.
    pub statistics: StatisticsSource,
}

/// Where the NLP's landing statistics come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StatisticsSource {
    /// The NCI chain (model.md §5.3; the default).
    Chain,
    /// The same Sobol' samples propagated directly ([`direct_statistics`]):
    /// a Monte Carlo in the loop, for comparison with the chain.
    Direct,
}

impl Default for RobustConfig {
    fn default() -> Self {
        RobustConfig {
            uncertainty: UncertaintyModel::default(),
            segment1_level: 2,
            segment2_level: 2,
            samples: 4096,
            max_miss_m: 100.0,
            max_mean_speed_cm_s: 10.0,
            max_mean_impact_angle_deg: 25.0,
            solver: SolverSettings::default(),
            statistics: StatisticsSource::Chain,
        }
    }
}

/// Landing statistics of a design (predicted by the surrogate chain).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandingStatistics {
    /// Samples behind them.
    pub samples: usize,
    /// Mean touchdown position, Dimorphos body frame (m).
    pub mean_position_m: [f64; 3],
    /// Covariance of the touchdown position (m²).
    pub position_covariance_m2: [[f64; 3]; 3],
    /// |E[r] − r_target| (m).
    pub miss_distance_m: f64,
    /// Mean and standard deviation of the touchdown speed (cm/s).
    pub speed_cm_s: (f64, f64),
    /// Mean and standard deviation of the impact angle (deg).
    pub impact_angle_deg: (f64, f64),
    /// Fraction of the samples whose predicted point is on the surface
    /// (E ≤ [`LANDED_SURFACE_FUNCTION`]): the predicted touchdown fraction.
    pub landed_fraction: f64,
}

/// A predicted point counts as a touchdown when Dimorphos' surface
/// function E = Σ x_i²/a_i² is at most this (1 on the surface; 1.1 is
/// about 4 m above it): a missed node's closest approach lies above.
pub const LANDED_SURFACE_FUNCTION: f64 = 1.1;

impl LandingStatistics {
    /// √(max diag Σ_r) (m).
    pub fn largest_position_sigma_m(&self) -> f64 {
        (0..3)
            .map(|k| self.position_covariance_m2[k][k])
            .fold(0.0_f64, f64::max)
            .sqrt()
    }
}

/// One evaluation of a design by the surrogate chain.
#[derive(Debug, Clone)]
pub struct ChainEvaluation {
    /// The predicted landing statistics.
    pub statistics: LandingStatistics,
    /// Nodes that failed (touchdown before braking, or no touchdown on
    /// Dimorphos after it), over both segments.
    pub failed_nodes: usize,
    /// Nodes of segment 1 and segment 2.
    pub nodes: (usize, usize),
    /// The segment-2 hypercube of the state at t_Δv (dimensionless,
    /// synodic: lower, upper per component).
    pub braking_box: Vec<(f64, f64)>,
    /// Segment 1's surrogate (deployment errors → state at t_Δv).
    pub segment1: ChebyshevSurrogate,
    /// Segment 2's surrogate (state at t_Δv, braking errors → touchdown
    /// position (m) and velocity (cm/s)).
    pub segment2: ChebyshevSurrogate,
}

/// Sampling interval of a missed node's trajectory for its closest
/// approach (s).
const CLOSEST_APPROACH_INTERVAL_S: f64 = 10.0;

/// Dimorphos' surface function E at a synodic state.
fn surface_function(propagator: &crate::propagation::Propagator, y: &[f64; 6]) -> f64 {
    propagator.dimorphos().surface().surface_function(
        propagator
            .dynamics()
            .secondary_body_position([y[0], y[1], y[2]]),
    )
}

/// The state of `run` closest to Dimorphos' surface: the recorded state of
/// smallest surface function E, refined by the vertex of the parabola
/// through it and its two neighbours (the state interpolated by the same
/// quadratic), so that it moves smoothly with the start.
fn closest_approach(
    propagator: &crate::propagation::Propagator,
    run: &crate::propagation::Trajectory,
) -> [f64; 6] {
    let states: Vec<[f64; 6]> = run
        .samples
        .iter()
        .map(|s| s.state)
        .chain(std::iter::once(run.end_state))
        .collect();
    let heights: Vec<f64> = states
        .iter()
        .map(|y| surface_function(propagator, y))
        .collect();
    let Some(k) = (0..heights.len()).min_by(|&a, &b| heights[a].total_cmp(&heights[b])) else {
        return run.end_state;
    };
    if k == 0 || k + 1 >= states.len() {
        return states[k];
    }
    let (e0, e1, e2) = (heights[k - 1], heights[k], heights[k + 1]);
    let curvature = e0 - 2.0 * e1 + e2;
    if curvature <= 0.0 {
        return states[k];
    }
    // Vertex at s ∈ [−1/2, 1/2] samples from k (the samples are evenly
    // spaced but for the last one; close enough for a refinement).
    let s = (0.5 * (e0 - e2) / curvature).clamp(-0.5, 0.5);
    let (w0, w1, w2) = (0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0));
    std::array::from_fn(|i| w0 * states[k - 1][i] + w1 * states[k][i] + w2 * states[k + 1][i])
}

const STATE_NAMES: [&str; 6] = ["x", "y", "z", "vx", "vy", "vz"];
const TOUCHDOWN_NAMES: [(&str, &str); 6] = [
    ("land_x", "m"),
    ("land_y", "m"),
    ("land_z", "m"),
    ("land_vx", "cm/s"),
    ("land_vy", "cm/s"),
    ("land_vz", "cm/s"),
];

fn outputs(names: &[(&str, &str)]) -> Result<Vec<OutputSpec<f64>>, DesignError> {
    names
        .iter()
        .map(|(name, unit)| {
            OutputSpec::new(name, unit, 0.0)
                .map_err(|e| DesignError::NoSolution(format!("output {name}: {e}")))
        })
        .collect()
}

fn nci_error(error: crate::nci::NciError) -> DesignError {
    DesignError::NoSolution(format!("NCI: {error}"))
}

/// The two segments of the chain as black boxes, and the target's
/// geometry: [`DesignProblem`] with the real dynamics, or a stand-in with
/// a known optimum (tests).
pub trait ChainModel: Sync {
    /// `u` admissible (e.g. its braking time inside the window).
    fn check(&self, u: &DecisionVector) -> Result<(), DesignError>;
    /// Segment 1: the synodic state at t_Δv (dimensionless) of the
    /// deployment errors `xi` (6) under `u`, and whether the node failed.
    fn segment1(&self, u: &DecisionVector, xi: &[f64]) -> Result<([f64; 6], bool), DesignError>;
    /// Segment 2: from `state` at t_Δv with the braking errors `xi` (3), the
    /// touchdown position (body frame, m) and velocity (cm/s), or a miss's
    /// closest approach, and whether the node failed.
    fn segment2(
        &self,
        u: &DecisionVector,
        state: &[f64; 6],
        xi: &[f64],
    ) -> Result<([f64; 3], [f64; 3], bool), DesignError>;
    /// The target (body frame, m).
    fn target_position_m(&self) -> [f64; 3];
    /// The surface function E at a body-frame point (m) and the outward
    /// unit normal at its radial projection on the surface.
    fn surface_at(&self, position_m: [f64; 3]) -> (f64, [f64; 3]);
    /// The window after deployment (h).
    fn window_h(&self) -> f64;
}

impl ChainModel for DesignProblem {
    fn check(&self, u: &DecisionVector) -> Result<(), DesignError> {
        let braking_time = self.units().time_from_h(u.braking_time_h);
        if braking_time > 0.0 && braking_time < self.window() {
            Ok(())
        } else {
            Err(DesignError::Parameter {
                name: "braking time",
                value: crate::valid_range::format_number(u.braking_time_h),
                expected: "inside the window".into(),
            })
        }
    }

    fn segment1(&self, u: &DecisionVector, xi: &[f64]) -> Result<([f64; 6], bool), DesignError> {
        let propagator = self.propagator();
        let units = *self.units();
        let offset = units.position_from_m([xi[0], xi[1], xi[2]]);
        let position = add(self.deployment_position(), offset);
        let velocity = self.velocity_of_cm_s(executed_cm_s(&u.deployment, xi[3], xi[4], xi[5]));
        // Through Dimorphos if need be, so that the state at t_Δv is a
        // smooth function of ξ; a node that went inside it (it would have
        // touched down before braking) is a failed node.
        let run = propagator.propagate(&Request {
            impacts: ImpactMode::PassThrough,
            sample_interval: Some(units.time_from_s(CLOSEST_APPROACH_INTERVAL_S)),
            ..Request::from_state(
                0.0,
                super::join(position, velocity),
                units.time_from_h(u.braking_time_h),
            )
        })?;
        let went_inside = run
            .samples
            .iter()
            .any(|s| surface_function(propagator, &s.state) < 1.0);
        Ok((
            run.end_state,
            went_inside || run.outcome.kind() != OutcomeKind::InFlight,
        ))
    }

    fn segment2(
        &self,
        u: &DecisionVector,
        state: &[f64; 6],
        xi: &[f64],
    ) -> Result<([f64; 3], [f64; 3], bool), DesignError> {
        let propagator = self.propagator();
        let units = *self.units();
        let braking_time = units.time_from_h(u.braking_time_h);
        let mut state = *state;
        let dv = self.velocity_of_cm_s(executed_cm_s(&u.braking, xi[0], xi[1], xi[2]));
        for k in 0..3 {
            state[3 + k] += dv[k];
        }
        let request = Request {
            impacts: ImpactMode::Stop,
            sample_interval: Some(units.time_from_s(CLOSEST_APPROACH_INTERVAL_S)),
            ..Request::from_state(braking_time, state, self.window() - braking_time)
        };
        // A corner of the box may lie inside a body: a failed node, its
        // start state standing in as its value.
        let (end, landed) = match propagator.propagate(&request) {
            Ok(run) if run.outcome.kind() == OutcomeKind::ImpactedWithoutBounce => {
                (run.end_state, true)
            }
            // A miss: the state of closest approach to Dimorphos' surface
            // (continuous with the touchdown state at a graze).
            Ok(run) => (closest_approach(propagator, &run), false),
            Err(crate::propagation::PropagationError::InitialState(_)) => (state, false),
            Err(error) => return Err(error.into()),
        };
        let body = propagator
            .dynamics()
            .secondary_body_position([end[0], end[1], end[2]]);
        Ok((
            units.position_to_m(body),
            self.cm_s_of_velocity([end[3], end[4], end[5]]),
            !landed,
        ))
    }

    fn target_position_m(&self) -> [f64; 3] {
        DesignProblem::target_position_m(self)
    }

    fn surface_at(&self, position_m: [f64; 3]) -> (f64, [f64; 3]) {
        let surface = self.propagator().dimorphos().surface();
        let body = self.units().position_from_m(position_m);
        let on_surface = surface.radial_projection(body).unwrap_or(body);
        (
            surface.surface_function(body),
            surface.unit_normal(on_surface).unwrap_or([0.0, 0.0, 1.0]),
        )
    }

    fn window_h(&self) -> f64 {
        self.units().time_to_h(self.window())
    }
}

/// Evaluate `u` by the surrogate chain (module docs).
pub fn evaluate_chain<M: ChainModel>(
    model: &M,
    config: &RobustConfig,
    u: &DecisionVector,
) -> Result<ChainEvaluation, DesignError> {
    model.check(u)?;
    // Segment 1.
    let inputs1 = config.uncertainty.deployment_inputs()?;
    let grid1 = SparseGrid::new(inputs1.len(), config.segment1_level)
        .map_err(|e| DesignError::NoSolution(format!("segment 1 grid: {e}")))?;
    let nodes1: Vec<Vec<f64>> = grid1
        .nodes()
        .iter()
        .map(|t| to_physical(&inputs1, t))
        .collect();
    let runs1: Vec<([f64; 6], bool)> = nodes1
        .par_iter()
        .map(|xi| model.segment1(u, xi))
        .collect::<Result<_, _>>()?;
    let values1: Vec<Vec<f64>> = runs1.iter().map(|(s, _)| s.to_vec()).collect();
    let names1: Vec<(&str, &str)> = STATE_NAMES.iter().map(|n| (*n, "-")).collect();
    let segment1 = fit_on_grid(&inputs1, &outputs(&names1)?, &grid1, &values1);
    let bounds = segment1.coefficient_bounds();
    let braking_box: Vec<(f64, f64)> = bounds
        .lo
        .iter()
        .zip(&bounds.hi)
        .map(|(&lo, &hi)| {
            let pad = 1e-12 * (1.0 + lo.abs().max(hi.abs()));
            (lo - pad, hi + pad)
        })
        .collect();
    // Segment 2.
    let mut inputs2: Vec<InputSpec<f64>> = braking_box
        .iter()
        .zip(STATE_NAMES)
        .map(|(&(lo, hi), name)| {
            InputSpec::new(name, "-", lo, hi, Measure::Uniform, InputRole::Uncertain)
                .map_err(|e| DesignError::NoSolution(format!("segment 2 box {name}: {e}")))
        })
        .collect::<Result<_, _>>()?;
    inputs2.extend(config.uncertainty.braking_inputs()?);
    let grid2 = SparseGrid::new(inputs2.len(), config.segment2_level)
        .map_err(|e| DesignError::NoSolution(format!("segment 2 grid: {e}")))?;
    let nodes2: Vec<Vec<f64>> = grid2
        .nodes()
        .iter()
        .map(|t| to_physical(&inputs2, t))
        .collect();
    let runs2: Vec<(Vec<f64>, bool)> = nodes2
        .par_iter()
        .map(|xi| -> Result<(Vec<f64>, bool), DesignError> {
            let state = [xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]];
            let (position_m, velocity_cm_s, failed) = model.segment2(u, &state, &xi[6..])?;
            let mut values = position_m.to_vec();
            values.extend(velocity_cm_s);
            Ok((values, failed))
        })
        .collect::<Result<_, _>>()?;
    let values2: Vec<Vec<f64>> = runs2.iter().map(|(v, _)| v.clone()).collect();
    let segment2 = fit_on_grid(&inputs2, &outputs(&TOUCHDOWN_NAMES)?, &grid2, &values2);
    let failed_nodes = runs1.iter().filter(|(_, failed)| *failed).count()
        + runs2.iter().filter(|(_, failed)| *failed).count();
    let statistics = chain_statistics(model, config, &inputs1, &inputs2, &segment1, &segment2)?;
    Ok(ChainEvaluation {
        statistics,
        failed_nodes,
        nodes: (nodes1.len(), nodes2.len()),
        braking_box,
        segment1,
        segment2,
    })
}

/// The landing statistics of the Sobol' set through P₁ and P₂.
fn chain_statistics<M: ChainModel>(
    model: &M,
    config: &RobustConfig,
    inputs1: &[InputSpec<f64>],
    inputs2: &[InputSpec<f64>],
    segment1: &ChebyshevSurrogate,
    segment2: &ChebyshevSurrogate,
) -> Result<LandingStatistics, DesignError> {
    let sobol = Sobol;
    let braking = &inputs2[6..];
    let landings: Vec<([f64; 3], [f64; 3])> = (1..=config.samples)
        .into_par_iter()
        .map(|index| -> Result<([f64; 3], [f64; 3]), DesignError> {
            let u = |k: usize| -> Result<f64, DesignError> {
                sobol
                    .point::<f64>(index, k)
                    .ok_or_else(|| DesignError::NoSolution(format!("no Sobol' point {index}")))
            };
            let mut xi1 = Vec::with_capacity(6);
            for (k, spec) in inputs1.iter().enumerate() {
                xi1.push(to_physical_quantile(spec, u(k)?));
            }
            let mut xi2 = segment1.evaluate(&xi1).map_err(nci_error)?;
            for (k, spec) in braking.iter().enumerate() {
                xi2.push(to_physical_quantile(spec, u(6 + k)?));
            }
            // The state is inside the box by the coefficient bound; clamp
            // only the last-bit rounding at its edges.
            for (value, spec) in xi2.iter_mut().zip(inputs2) {
                *value = value.clamp(spec.lo, spec.hi);
            }
            let y = segment2.evaluate(&xi2).map_err(nci_error)?;
            Ok(([y[0], y[1], y[2]], [y[3], y[4], y[5]]))
        })
        .collect::<Result<_, _>>()?;
    Ok(statistics_of(model, &landings))
}

/// A touchdown position (body frame, m) and velocity (cm/s).
pub type Landing = ([f64; 3], [f64; 3]);

/// The statistics of the same Sobol' set as [`evaluate_chain`] pushed
/// through the model's segments directly (no surrogate): the reference
/// the chain's prediction is checked against, and the number of failed
/// samples (touchdown before braking, or no touchdown after it).
pub fn direct_statistics<M: ChainModel>(
    model: &M,
    config: &RobustConfig,
    u: &DecisionVector,
) -> Result<(LandingStatistics, usize), DesignError> {
    model.check(u)?;
    let inputs1 = config.uncertainty.deployment_inputs()?;
    let braking = config.uncertainty.braking_inputs()?;
    let sobol = Sobol;
    let runs: Vec<(Landing, bool)> = (1..=config.samples)
        .into_par_iter()
        .map(|index| -> Result<(Landing, bool), DesignError> {
            let quantile = |k: usize, spec: &InputSpec<f64>| -> Result<f64, DesignError> {
                let p = sobol
                    .point::<f64>(index, k)
                    .ok_or_else(|| DesignError::NoSolution(format!("no Sobol' point {index}")))?;
                Ok(to_physical_quantile(spec, p))
            };
            let xi1: Vec<f64> = inputs1
                .iter()
                .enumerate()
                .map(|(k, spec)| quantile(k, spec))
                .collect::<Result<_, _>>()?;
            let xi2: Vec<f64> = braking
                .iter()
                .enumerate()
                .map(|(k, spec)| quantile(6 + k, spec))
                .collect::<Result<_, _>>()?;
            let (state, failed1) = model.segment1(u, &xi1)?;
            let (position, velocity, failed2) = model.segment2(u, &state, &xi2)?;
            Ok(((position, velocity), failed1 || failed2))
        })
        .collect::<Result<_, _>>()?;
    let landings: Vec<([f64; 3], [f64; 3])> = runs.iter().map(|(l, _)| *l).collect();
    let failed = runs.iter().filter(|(_, f)| *f).count();
    Ok((statistics_of(model, &landings), failed))
}

/// Landing statistics of touchdown positions (body, m) and velocities
/// (cm/s).
pub fn statistics_of<M: ChainModel>(
    model: &M,
    landings: &[([f64; 3], [f64; 3])],
) -> LandingStatistics {
    let n = landings.len().max(1) as f64;
    let mut mean = [0.0; 3];
    for (r, _) in landings {
        for k in 0..3 {
            mean[k] += r[k] / n;
        }
    }
    let mut covariance = [[0.0; 3]; 3];
    let denominator = (landings.len().max(2) - 1) as f64;
    for (r, _) in landings {
        for i in 0..3 {
            for j in 0..3 {
                covariance[i][j] += (r[i] - mean[i]) * (r[j] - mean[j]) / denominator;
            }
        }
    }
    let speeds: Vec<f64> = landings.iter().map(|(_, v)| norm(*v)).collect();
    let angles: Vec<f64> = landings
        .iter()
        .map(|(r, v)| {
            let (_, normal) = model.surface_at(*r);
            let speed = norm(*v);
            if speed > 0.0 {
                radians_to_degrees((-dot(*v, normal) / speed).clamp(-1.0, 1.0).acos())
            } else {
                0.0
            }
        })
        .collect();
    let mean_sd = |values: &[f64]| {
        let m = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / denominator;
        (m, var.sqrt())
    };
    let landed = landings
        .iter()
        .filter(|(r, _)| model.surface_at(*r).0 <= LANDED_SURFACE_FUNCTION)
        .count();
    LandingStatistics {
        landed_fraction: landed as f64 / n,
        samples: landings.len(),
        mean_position_m: mean,
        position_covariance_m2: covariance,
        miss_distance_m: distance(mean, model.target_position_m()),
        speed_cm_s: mean_sd(&speeds),
        impact_angle_deg: mean_sd(&angles),
    }
}

/// The solver's variables of a decision vector: (dep |Δv| cm/s, azimuth
/// deg, elevation deg, brk |Δv| cm/s, azimuth deg, elevation deg, t_Δv h).
pub fn to_variables(u: &DecisionVector) -> Vec<f64> {
    vec![
        u.deployment.magnitude_cm_s,
        u.deployment.azimuth_deg,
        u.deployment.elevation_deg,
        u.braking.magnitude_cm_s,
        u.braking.azimuth_deg,
        u.braking.elevation_deg,
        u.braking_time_h,
    ]
}

/// The decision vector of solver variables ([`to_variables`]).
pub fn from_variables(x: &[f64]) -> DecisionVector {
    DecisionVector {
        deployment: Manoeuvre {
            magnitude_cm_s: x[0],
            azimuth_deg: x[1],
            elevation_deg: x[2],
        },
        braking: Manoeuvre {
            magnitude_cm_s: x[3],
            azimuth_deg: x[4],
            elevation_deg: x[5],
        },
        braking_time_h: x[6],
    }
}

/// Forward-difference steps of the solver variables.
pub const VARIABLE_STEPS: [f64; 7] = [1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-5];

/// The box of the solver variables around a start design: magnitudes
/// within ×0.5…×1.5 (+1 cm/s), directions within ±30°, the braking time
/// within ×0.5…×1.5 (inside the window).
pub fn variable_bounds(start: &DecisionVector, window_h: f64) -> Vec<(f64, f64)> {
    let magnitude = |m: f64| (0.5 * m, 1.5 * m + 1.0);
    let angle = |a: f64| (a - 30.0, a + 30.0);
    vec![
        magnitude(start.deployment.magnitude_cm_s),
        angle(start.deployment.azimuth_deg),
        angle(start.deployment.elevation_deg),
        magnitude(start.braking.magnitude_cm_s),
        angle(start.braking.azimuth_deg),
        angle(start.braking.elevation_deg),
        (
            0.5 * start.braking_time_h,
            (1.5 * start.braking_time_h).min(0.9 * window_h),
        ),
    ]
}

/// The NLP's evaluation of a chain evaluation (module docs).
pub fn nlp_evaluation(config: &RobustConfig, chain: &ChainEvaluation) -> Evaluation {
    statistics_evaluation(config, &chain.statistics)
}

/// The NLP's evaluation of landing statistics.
pub fn statistics_evaluation(config: &RobustConfig, s: &LandingStatistics) -> Evaluation {
    Evaluation {
        objective: s.largest_position_sigma_m(),
        constraints: vec![
            s.miss_distance_m - config.max_miss_m,
            s.speed_cm_s.0 - config.max_mean_speed_cm_s,
            s.impact_angle_deg.0 - config.max_mean_impact_angle_deg,
        ],
    }
}

/// Names of the NLP's constraints, in order.
pub const CONSTRAINT_NAMES: [&str; 3] =
    ["miss distance", "mean touchdown speed", "mean impact angle"];

/// The forward-difference gradient the solver uses against central
/// differences at ten times the step, at one point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GradientCheck {
    /// Per function (objective, then the constraints) and variable:
    /// (forward difference, central difference).
    pub derivatives: Vec<Vec<(f64, f64)>>,
    /// The largest |forward − central| / max(|central|, scale) over all,
    /// with the scale 1e-3 of the function's largest derivative.
    pub worst_relative_difference: f64,
}

/// [`GradientCheck`] of the chain at `u`.
pub fn gradient_check<M: ChainModel>(
    model: &M,
    config: &RobustConfig,
    u: &DecisionVector,
) -> Result<GradientCheck, DesignError> {
    let x = to_variables(u);
    let at = |x: &[f64]| -> Result<Evaluation, DesignError> {
        Ok(nlp_evaluation(
            config,
            &evaluate_chain(model, config, &from_variables(x))?,
        ))
    };
    let centre = at(&x)?;
    let functions = 1 + centre.constraints.len();
    let value = |e: &Evaluation, f: usize| {
        if f == 0 {
            e.objective
        } else {
            e.constraints[f - 1]
        }
    };
    let mut derivatives = vec![Vec::new(); functions];
    for (i, &step) in VARIABLE_STEPS.iter().enumerate() {
        let shifted = |h: f64| {
            let mut y = x.clone();
            y[i] += h;
            at(&y)
        };
        let forward = shifted(step)?;
        let (plus, minus) = (shifted(10.0 * step)?, shifted(-10.0 * step)?);
        for (f, slot) in derivatives.iter_mut().enumerate() {
            slot.push((
                (value(&forward, f) - value(&centre, f)) / step,
                (value(&plus, f) - value(&minus, f)) / (20.0 * step),
            ));
        }
    }
    let mut worst = 0.0_f64;
    for row in &derivatives {
        let largest = row.iter().fold(0.0_f64, |m, (_, c)| m.max(c.abs()));
        for (forward, central) in row {
            let scale = central.abs().max(1e-3 * largest).max(1e-12);
            worst = worst.max((forward - central).abs() / scale);
        }
    }
    Ok(GradientCheck {
        derivatives,
        worst_relative_difference: worst,
    })
}

/// The robust design.
#[derive(Debug, Clone)]
pub struct RobustDesign {
    /// The decision vector.
    pub decision: DecisionVector,
    /// The chain at it.
    pub chain: ChainEvaluation,
    /// The chain at the start design.
    pub start_chain: ChainEvaluation,
    /// The solver's report.
    pub report: SolverReport,
    /// The gradient check at the start.
    pub gradient_check: GradientCheck,
    /// The nominal trajectory's outcome of the robust decision vector.
    pub nominal: FlightOutcome,
    /// The same Sobol' set propagated directly at the design (no
    /// surrogate; [`direct_statistics`]) and its failed samples: the
    /// chain's error is the difference.
    pub direct: (LandingStatistics, usize),
    /// The same at the start design.
    pub start_direct: (LandingStatistics, usize),
}

/// The NLP of the chain of `model` from `start`: the solution, its
/// chain, the chain at the start, the solver's report and the gradient
/// check at the start.
pub fn optimise<M: ChainModel>(
    model: &M,
    config: &RobustConfig,
    start: &DecisionVector,
    on_iteration: &dyn Fn(&Iteration),
) -> Result<
    (
        DecisionVector,
        ChainEvaluation,
        ChainEvaluation,
        SolverReport,
        GradientCheck,
    ),
    DesignError,
> {
    use crate::valid_range::inputs as range;
    super::check_value(
        "--position-3sigma-m",
        config.uncertainty.position_3sigma_m,
        range::POSITION_SIGMA_M,
    )?;
    super::check_value(
        "--magnitude-3sigma-percent",
        config.uncertainty.magnitude_3sigma_percent,
        range::STOKES_PERCENT,
    )?;
    super::check_value(
        "--pointing-3sigma-deg",
        config.uncertainty.pointing_3sigma_deg,
        range::IMPACT_ANGLE_DEG,
    )?;
    if config.samples == 0 {
        return Err(DesignError::Parameter {
            name: "--samples",
            value: "0".into(),
            expected: "at least 1".into(),
        });
    }
    let gradient_check = gradient_check(model, config, start)?;
    let start_chain = evaluate_chain(model, config, start)?;
    let evaluate = |x: &[f64]| -> Result<Evaluation, DesignError> {
        let u = from_variables(x);
        Ok(match config.statistics {
            StatisticsSource::Chain => nlp_evaluation(config, &evaluate_chain(model, config, &u)?),
            StatisticsSource::Direct => {
                statistics_evaluation(config, &direct_statistics(model, config, &u)?.0)
            }
        })
    };
    let nlp = Problem {
        bounds: variable_bounds(start, model.window_h()),
        steps: VARIABLE_STEPS.to_vec(),
        constraint_count: CONSTRAINT_NAMES.len(),
        evaluate: &evaluate,
    };
    let report = minimize(&nlp, &to_variables(start), &config.solver, on_iteration)?;
    let decision = from_variables(&report.x);
    let chain = evaluate_chain(model, config, &decision)?;
    Ok((decision, chain, start_chain, report, gradient_check))
}

/// The robust design of `problem` from the start design `start` (the
/// point design); `on_iteration` sees each solver iteration.
pub fn robust_design(
    problem: &DesignProblem,
    config: &RobustConfig,
    start: &DecisionVector,
    on_iteration: &dyn Fn(&Iteration),
) -> Result<RobustDesign, DesignError> {
    let (decision, chain, start_chain, report, gradient_check) =
        optimise(problem, config, start, on_iteration)?;
    let nominal = problem.fly(&decision)?;
    let direct = direct_statistics(problem, config, &decision)?;
    let start_direct = direct_statistics(problem, config, start)?;
    Ok(RobustDesign {
        decision,
        chain,
        start_chain,
        report,
        gradient_check,
        nominal,
        direct,
        start_direct,
    })
}
