//! The point design: the decision vector of the nominal trajectory, no
//! uncertainty, found by single shooting backwards from the crater
//! (model.md §5.3). It is the baseline the robust design is judged
//! against, and the robust NLP's initial guess.
//!
//! # The shooting
//!
//! The unknowns are the touchdown (speed v_T, impact angle θ_T, azimuth
//! α_T at the target site: the incoming velocity of a
//! [`LandingCondition`]), the braking lead time τ (from the braking
//! manoeuvre to the touchdown) and the braking time t_Δv. For given
//! unknowns the touchdown state at T = t_Δv + τ is propagated backwards
//! for τ to the braking point B (the state right after the braking
//! manoeuvre); then the velocity v_B⁻ right before the manoeuvre is solved
//! for by Newton's method (Jacobian by finite differences) so that the
//! backward propagation from (r_B, v_B⁻) over t_Δv ends at the deployment
//! position. The braking Δv is v_B⁺ − v_B⁻; the deployment Δv is the
//! velocity at t = 0 (the station is at rest in the synodic frame).
//!
//! The touchdown is at the target by construction, so of the landing
//! constraints only the speed and the angle remain, and they are bounds of
//! the unknowns: v_T ≤ the speed limit, θ_T ≤ the angle limit. Without
//! uncertainty the robust objective (the landing covariance) is zero, so
//! the point design minimises the total Δv instead, with the braking lead
//! time at least `min_braking_lead_h` (a manoeuvre right at the surface is
//! not a plan). A backward arc that meets Dimorphos, or a Newton solve
//! that does not converge, makes the point infeasible (the objective is
//! `+∞`-like, a penalty, so the solver steps back).
//!
//! Several start points are tried (azimuths and braking times), each
//! solved to its optimum; the best is kept, and its forward trajectory
//! from the deployment station is checked to touch down at the target.

use super::solver::{Evaluation, Iteration, Problem, SolverReport, SolverSettings, minimize};
use super::{DecisionVector, DesignError, DesignProblem, FlightOutcome, Manoeuvre, Touchdown};
use crate::contact::OutcomeKind;
use crate::propagation::{ImpactMode, LandingCondition, Request};
use crate::vector::{distance, norm, sub};

/// Settings of the point design.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PointDesignConfig {
    /// Largest touchdown speed (cm/s).
    pub max_speed_cm_s: f64,
    /// Largest impact angle (deg).
    pub max_impact_angle_deg: f64,
    /// Least time from the braking manoeuvre to the touchdown (h).
    pub min_braking_lead_h: f64,
    /// Most time from the braking manoeuvre to the touchdown (h).
    pub max_braking_lead_h: f64,
    /// Range of the braking time after deployment (h).
    pub braking_time_range_h: (f64, f64),
    /// Start azimuths of the touchdown velocity (deg, [`LandingCondition`]).
    pub start_azimuths_deg: Vec<f64>,
    /// Start braking times (h).
    pub start_braking_times_h: Vec<f64>,
    /// The NLP solver and its stopping rules.
    pub solver: SolverSettings,
}

impl Default for PointDesignConfig {
    fn default() -> Self {
        PointDesignConfig {
            max_speed_cm_s: 10.0,
            max_impact_angle_deg: 25.0,
            min_braking_lead_h: 0.25,
            max_braking_lead_h: 1.0,
            braking_time_range_h: (0.5, 3.0),
            start_azimuths_deg: vec![0.0, 90.0, 180.0, 270.0],
            start_braking_times_h: vec![1.0, 2.0],
            solver: SolverSettings::default(),
        }
    }
}

/// Newton's tolerance on the deployment position (m).
const NEWTON_TOLERANCE_M: f64 = 1e-6;
/// Newton iterations before a solve is given up.
const NEWTON_ITERATIONS: usize = 30;
/// Objective of an infeasible point (cm/s): far above any real total Δv.
const INFEASIBLE_DELTA_V_CM_S: f64 = 1e4;

/// The backward-shooting unknowns, scaled for the solver: v_T (cm/s),
/// θ_T (deg), α_T (deg), τ (h), t_Δv (h).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShootingUnknowns {
    /// Touchdown speed (cm/s).
    pub speed_cm_s: f64,
    /// Impact angle (deg).
    pub impact_angle_deg: f64,
    /// Azimuth of the touchdown velocity (deg, [`LandingCondition`]).
    pub azimuth_deg: f64,
    /// Braking lead time τ (h).
    pub braking_lead_h: f64,
    /// Braking time t_Δv (h).
    pub braking_time_h: f64,
}

impl ShootingUnknowns {
    fn from_slice(x: &[f64]) -> ShootingUnknowns {
        ShootingUnknowns {
            speed_cm_s: x[0],
            impact_angle_deg: x[1],
            azimuth_deg: x[2],
            braking_lead_h: x[3],
            braking_time_h: x[4],
        }
    }

    fn to_vec(self) -> Vec<f64> {
        vec![
            self.speed_cm_s,
            self.impact_angle_deg,
            self.azimuth_deg,
            self.braking_lead_h,
            self.braking_time_h,
        ]
    }
}

/// The point design.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointDesign {
    /// The decision vector.
    pub decision: DecisionVector,
    /// The shooting unknowns it came from.
    pub unknowns: ShootingUnknowns,
    /// The solver's report of the best start.
    pub report: SolverReport,
    /// Evaluations over all starts.
    pub total_evaluations: usize,
    /// The forward trajectory's touchdown from the deployment station.
    pub touchdown: Touchdown,
    /// Its distance from the target (m).
    pub miss_distance_m: f64,
}

/// The backward shooting of one set of unknowns: the decision vector, or
/// `None` when the point is infeasible (a backward arc meets Dimorphos or
/// leaves, or Newton does not converge).
pub fn shoot(
    problem: &DesignProblem,
    unknowns: &ShootingUnknowns,
    newton_start: Option<[f64; 3]>,
) -> Result<Option<(DecisionVector, [f64; 3])>, DesignError> {
    let propagator = problem.propagator();
    let units = *problem.units();
    let (latitude_deg, longitude_deg) = problem.target_deg();
    let (site, incoming) = propagator.landing_state(&LandingCondition {
        latitude_deg,
        longitude_deg,
        speed_m_s: unknowns.speed_cm_s * 0.01,
        impact_angle_deg: unknowns.impact_angle_deg,
        azimuth_deg: unknowns.azimuth_deg,
    })?;
    let centre = propagator.dynamics().secondary_position();
    let touchdown = super::join(
        [
            site[0] + centre[0],
            site[1] + centre[1],
            site[2] + centre[2],
        ],
        incoming,
    );
    let braking_time = units.time_from_h(unknowns.braking_time_h);
    let lead = units.time_from_h(unknowns.braking_lead_h);
    let back = propagator.propagate(&Request {
        impacts: ImpactMode::Stop,
        ..Request::from_state(braking_time + lead, touchdown, -lead)
    })?;
    if back.outcome.kind() != OutcomeKind::InFlight {
        return Ok(None);
    }
    let after_braking = back.end_state;
    let r_b = [after_braking[0], after_braking[1], after_braking[2]];
    let target = problem.deployment_position();
    // The residual r(0) − r_dep (m) of a pre-braking velocity.
    // The miss (m) and the velocity at t = 0, or `None` off a feasible arc.
    type Residual = Option<([f64; 3], [f64; 3])>;
    let residual = |velocity: [f64; 3]| -> Result<Residual, DesignError> {
        let run = propagator.propagate(&Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(braking_time, super::join(r_b, velocity), -braking_time)
        })?;
        if run.outcome.kind() != OutcomeKind::InFlight {
            return Ok(None);
        }
        let end = run.end_state;
        let miss = units.position_to_m(sub([end[0], end[1], end[2]], target));
        Ok(Some((miss, [end[3], end[4], end[5]])))
    };
    let mut velocity = newton_start.unwrap_or_else(|| {
        // A straight line from the station to B in t_Δv.
        sub(r_b, target).map(|d| d / braking_time)
    });
    let Some((mut miss, mut start_velocity)) = residual(velocity)? else {
        return Ok(None);
    };
    let speed_scale = units.speed_from_m_s(1e-4);
    let mut converged = false;
    for _ in 0..NEWTON_ITERATIONS {
        if norm(miss) < NEWTON_TOLERANCE_M {
            converged = true;
            break;
        }
        let mut jacobian = nalgebra::Matrix3::<f64>::zeros();
        for j in 0..3 {
            let mut shifted = velocity;
            shifted[j] += speed_scale;
            let Some((shifted_miss, _)) = residual(shifted)? else {
                return Ok(None);
            };
            for i in 0..3 {
                jacobian[(i, j)] = (shifted_miss[i] - miss[i]) / speed_scale;
            }
        }
        let Some(inverse) = jacobian.try_inverse() else {
            return Ok(None);
        };
        let step = inverse * nalgebra::Vector3::from(miss);
        // Damped: halve the step until the miss shrinks.
        let mut scale = 1.0;
        let mut accepted = false;
        for _ in 0..20 {
            let trial = [
                velocity[0] - scale * step[0],
                velocity[1] - scale * step[1],
                velocity[2] - scale * step[2],
            ];
            if let Some((trial_miss, trial_start)) = residual(trial)?
                && norm(trial_miss) < norm(miss)
            {
                velocity = trial;
                miss = trial_miss;
                start_velocity = trial_start;
                accepted = true;
                break;
            }
            scale *= 0.5;
        }
        if !accepted {
            return Ok(None);
        }
    }
    if !converged && norm(miss) >= NEWTON_TOLERANCE_M {
        return Ok(None);
    }
    let braking_dv = problem.cm_s_of_velocity(sub(
        [after_braking[3], after_braking[4], after_braking[5]],
        velocity,
    ));
    let deployment_dv = problem.cm_s_of_velocity(start_velocity);
    Ok(Some((
        DecisionVector {
            deployment: Manoeuvre::from_vector_cm_s(deployment_dv),
            braking: Manoeuvre::from_vector_cm_s(braking_dv),
            braking_time_h: unknowns.braking_time_h,
        },
        velocity,
    )))
}

/// The point design of `problem` with `config`; `on_iteration` sees every
/// solver iteration with the index of its start.
pub fn point_design(
    problem: &DesignProblem,
    config: &PointDesignConfig,
    on_iteration: &dyn Fn(usize, &Iteration),
) -> Result<PointDesign, DesignError> {
    use crate::valid_range::inputs as range;
    super::check_value(
        "--max-speed-cm-s",
        config.max_speed_cm_s,
        range::TOUCHDOWN_SPEED_CM_S,
    )?;
    super::check_value(
        "--max-impact-angle-deg",
        config.max_impact_angle_deg,
        range::IMPACT_ANGLE_DEG,
    )?;
    super::check_value(
        "--min-braking-lead-h",
        config.min_braking_lead_h,
        range::DURATION_H,
    )?;
    if config.max_braking_lead_h <= config.min_braking_lead_h {
        return Err(DesignError::Parameter {
            name: "--max-braking-lead-h",
            value: crate::valid_range::format_number(config.max_braking_lead_h),
            expected: "above --min-braking-lead-h".into(),
        });
    }
    let (t_low, t_high) = config.braking_time_range_h;
    let window_h = problem.units().time_to_h(problem.window());
    if !(t_low > 0.0 && t_high > t_low && t_high + config.max_braking_lead_h < window_h) {
        return Err(DesignError::Parameter {
            name: "--min-braking-time-h/--max-braking-time-h",
            value: format!("{t_low}..{t_high}"),
            expected: format!(
                "0 < start < end, end + the braking lead ({} h) inside the window ({window_h} h)",
                config.max_braking_lead_h
            ),
        });
    }
    let bounds = vec![
        (0.5_f64.min(config.max_speed_cm_s), config.max_speed_cm_s),
        (0.0, config.max_impact_angle_deg),
        (-360.0, 720.0),
        (config.min_braking_lead_h, config.max_braking_lead_h),
        (t_low, t_high),
    ];
    let newton_memory = std::cell::RefCell::new(None::<[f64; 3]>);
    // Every feasible shot by the bits of its unknowns: the solver's best
    // point is one of them (a fresh Newton solve from the straight-line
    // guess may not converge where the warm-started one did).
    let shots = std::cell::RefCell::new(std::collections::HashMap::new());
    let evaluate = |x: &[f64]| -> Result<Evaluation, DesignError> {
        let unknowns = ShootingUnknowns::from_slice(x);
        let start = *newton_memory.borrow();
        let mut shot = shoot(problem, &unknowns, start)?;
        if shot.is_none() && start.is_some() {
            shot = shoot(problem, &unknowns, None)?;
        }
        Ok(match shot {
            Some((decision, velocity)) => {
                *newton_memory.borrow_mut() = Some(velocity);
                let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
                shots.borrow_mut().insert(key, decision);
                Evaluation {
                    objective: decision.total_delta_v_cm_s(),
                    constraints: vec![],
                }
            }
            None => Evaluation {
                objective: INFEASIBLE_DELTA_V_CM_S,
                constraints: vec![],
            },
        })
    };
    let nlp = Problem {
        steps: vec![1e-5, 1e-4, 1e-4, 1e-6, 1e-6],
        bounds,
        constraint_count: 0,
        evaluate: &evaluate,
    };
    let mut best: Option<SolverReport> = None;
    let mut total_evaluations = 0;
    let mut start_index = 0;
    for &braking_time_h in &config.start_braking_times_h {
        for &azimuth_deg in &config.start_azimuths_deg {
            let x0 = ShootingUnknowns {
                speed_cm_s: 0.8 * config.max_speed_cm_s,
                impact_angle_deg: 0.5 * config.max_impact_angle_deg,
                azimuth_deg,
                braking_lead_h: config.min_braking_lead_h,
                braking_time_h: braking_time_h.clamp(t_low, t_high),
            };
            *newton_memory.borrow_mut() = None;
            if shoot(problem, &x0, None)?.is_none() {
                // Not a start: the solver would see a flat penalty.
                continue;
            }
            let index = start_index;
            let report = minimize(&nlp, &x0.to_vec(), &config.solver, &|it| {
                on_iteration(index, it)
            })?;
            start_index += 1;
            total_evaluations += report.evaluations;
            if report.objective < INFEASIBLE_DELTA_V_CM_S
                && best.as_ref().is_none_or(|b| report.objective < b.objective)
            {
                best = Some(report);
            }
        }
    }
    let report = best.ok_or_else(|| {
        DesignError::NoSolution(
            "no start point of the backward shooting reached the deployment station".into(),
        )
    })?;
    let unknowns = ShootingUnknowns::from_slice(&report.x);
    let key: Vec<u64> = report.x.iter().map(|v| v.to_bits()).collect();
    let decision =
        shots.borrow().get(&key).copied().ok_or_else(|| {
            DesignError::NoSolution("the solver's best point was never shot".into())
        })?;
    let touchdown = match problem.fly(&decision)? {
        FlightOutcome::Touchdown(touchdown) => touchdown,
        other => {
            return Err(DesignError::NoSolution(format!(
                "the point design flown forwards does not touch down: {other:?}"
            )));
        }
    };
    let miss_distance_m = distance(touchdown.position_m, problem.target_position_m());
    Ok(PointDesign {
        decision,
        unknowns,
        report,
        total_evaluations,
        touchdown,
        miss_distance_m,
    })
}
