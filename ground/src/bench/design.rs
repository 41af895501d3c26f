//! The design's cost: the point design (backward shootings), one
//! evaluation of the robust design's NCI chain at the default levels
//! (its propagations), a short robust solve, and the Monte Carlo
//! validation on a reduced sample count extrapolated to the default
//! 2 designs × 3 surface models × 10,000 samples.
//!
//! The robust solve's full cost is its number of chain evaluations times
//! the cost of one; the number depends on the problem, so the section
//! reports the cost of one evaluation and the evaluations that fit the
//! 15-minute budget, and the short solve's evaluations per iteration.

use super::BenchError;
use ground_harness::analyses::design::DesignProblem;
use ground_harness::analyses::design::point::{PointDesignConfig, point_design};
use ground_harness::analyses::design::robust::{RobustConfig, evaluate_chain, robust_design};
use ground_harness::analyses::design::solver::SolverSettings;
use ground_harness::analyses::design::validate::{Validation, ValidationConfig};
use ground_harness::analyses::gamma_map::SURFACE_MODELS;
use ground_harness::scenario::Scenario;
use serde::Serialize;
use std::time::Instant;

/// The budget of the robust optimisation (s).
pub const ROBUST_BUDGET_S: f64 = 900.0;
/// The budget of the validation of two designs (s).
pub const VALIDATION_BUDGET_S: f64 = 300.0;
/// Samples of the default validation: 2 designs × 3 surfaces × 10,000.
pub const FULL_VALIDATION_SAMPLES: u64 = 2 * 3 * 10_000;

/// Sizes of the design section.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPlan {
    /// Skip the section.
    pub skip: bool,
    /// Solver calls of the short robust solve.
    pub robust_calls: usize,
    /// Samples per surface model of the reduced validation (one design).
    pub validation_samples: u64,
    /// Levels of the chain (segment 1, segment 2).
    pub levels: (usize, usize),
}

impl DesignPlan {
    /// The default sizes.
    pub fn full_plan() -> DesignPlan {
        DesignPlan {
            skip: false,
            robust_calls: 10,
            validation_samples: 1000,
            levels: (2, 2),
        }
    }

    /// Minimal sizes (smoke tests).
    pub fn quick() -> DesignPlan {
        DesignPlan {
            skip: false,
            robust_calls: 2,
            validation_samples: 4,
            levels: (1, 1),
        }
    }
}

/// The section's measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    /// Threads of the pool.
    pub threads: usize,
    /// Point design: wall time (s) and backward shootings.
    pub point_s: f64,
    /// See `point_s`.
    pub point_shootings: usize,
    /// Levels of the chain.
    pub levels: (usize, usize),
    /// Nodes of one chain evaluation (= its propagations).
    pub chain_nodes: usize,
    /// Wall time of one chain evaluation (s).
    pub chain_s: f64,
    /// Chain evaluations that fit the robust budget.
    pub evaluations_in_budget: f64,
    /// Short robust solve: solver iterations, chain evaluations, wall time
    /// (s; includes its gradient check of 1 + 21 evaluations).
    pub robust_iterations: usize,
    /// See `robust_iterations`.
    pub robust_evaluations: usize,
    /// See `robust_iterations`.
    pub robust_s: f64,
    /// Reduced validation: samples and wall time (s).
    pub validation_samples: u64,
    /// See `validation_samples`.
    pub validation_s: f64,
    /// The default validation extrapolated (s).
    pub validation_full_s: f64,
    /// The budgets (s).
    pub budgets_s: (f64, f64),
}

fn design_error(error: impl std::fmt::Display) -> BenchError {
    BenchError::Map(format!("design: {error}"))
}

/// Runs the section on the current rayon pool.
pub fn run(
    scenario: &Scenario,
    plan: &DesignPlan,
    progress: &mut dyn FnMut(&str),
) -> Result<Option<DesignReport>, BenchError> {
    if plan.skip {
        return Ok(None);
    }
    let problem = DesignProblem::new(scenario, None, 0.0, 90.0, 12.0).map_err(design_error)?;
    progress("design: point design");
    let started = Instant::now();
    let point =
        point_design(&problem, &PointDesignConfig::default(), &|_, _| {}).map_err(design_error)?;
    let point_s = started.elapsed().as_secs_f64();
    let config = RobustConfig {
        segment1_level: plan.levels.0,
        segment2_level: plan.levels.1,
        solver: SolverSettings {
            max_evaluations: plan.robust_calls.max(1),
            ..SolverSettings::default()
        },
        ..RobustConfig::default()
    };
    progress("design: one evaluation of the robust chain");
    let started = Instant::now();
    let chain = evaluate_chain(&problem, &config, &point.decision).map_err(design_error)?;
    let chain_s = started.elapsed().as_secs_f64();
    progress("design: a short robust solve");
    let started = Instant::now();
    let robust =
        robust_design(&problem, &config, &point.decision, &|_| {}).map_err(design_error)?;
    let robust_s = started.elapsed().as_secs_f64();
    progress("design: Monte Carlo validation on a reduced sample");
    let validation = Validation::new(&problem, scenario).map_err(design_error)?;
    let validation_config = ValidationConfig {
        samples: plan.validation_samples.max(1),
        ..ValidationConfig::default()
    };
    let started = Instant::now();
    for surface in SURFACE_MODELS {
        validation
            .run(&point.decision, &validation_config, surface, &|| {})
            .map_err(design_error)?;
    }
    let validation_s = started.elapsed().as_secs_f64();
    let validation_samples = validation_config.samples * SURFACE_MODELS.len() as u64;
    let nodes = chain.nodes.0 + chain.nodes.1;
    Ok(Some(DesignReport {
        threads: rayon::current_num_threads(),
        point_s,
        point_shootings: point.total_evaluations,
        levels: plan.levels,
        chain_nodes: nodes,
        chain_s,
        evaluations_in_budget: ROBUST_BUDGET_S / chain_s.max(1e-9),
        robust_iterations: robust.report.iterations,
        robust_evaluations: robust.report.evaluations,
        robust_s,
        validation_samples,
        validation_s,
        validation_full_s: validation_s * FULL_VALIDATION_SAMPLES as f64
            / validation_samples.max(1) as f64,
        budgets_s: (ROBUST_BUDGET_S, VALIDATION_BUDGET_S),
    }))
}
