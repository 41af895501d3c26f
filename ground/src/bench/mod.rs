//! Throughput and accuracy measurements of the dynamics, run by
//! `ground bench`:
//!
//! - [`rhs`]: right-hand-side evaluations per second of the CR3BP state
//!   derivative for each gravity configuration, and of each body's bare
//!   [`GravityModel::acceleration`](ground_harness::gravity::GravityModel::acceleration);
//! - [`trajectories`]: 12-hour landing trajectories (with bounces) per
//!   second on local thread pools, with a check that every trajectory is
//!   bit-identical whatever the thread count;
//! - [`work_precision`]: steps, evaluations, wall time and error against a
//!   tight-tolerance reference of DOP853 over a tolerance sweep, on a
//!   ballistic approach arc and on a full trajectory with bounces;
//! - [`maps`]: the γ̃ maps and the surface minimum-speed map on reduced
//!   grids, extrapolated to full size (and optionally run at full size);
//! - [`report`]: the collected results as Markdown and JSON;
//! - [`machine`]: the conditions of the run (cores, build profile, load).
//!
//! This module measures and reports; it never asserts a performance number.
//! Timings are wall-clock ([`std::time::Instant`]) and mean something only
//! in a release build: see [`machine::is_release_build`]. Every size (time
//! per measurement, number of trajectories, tolerances) comes in through a
//! plan with a quick setting for tests and a full setting for real runs.

pub mod design;
pub mod machine;
pub mod maps;
pub mod report;
pub mod rhs;
pub mod timing;
pub mod trajectories;
pub mod work_precision;

#[cfg(test)]
mod tests;

use ground_harness::dynamics::DynamicsError;
use ground_harness::gravity::GravityError;
use ground_harness::propagation::PropagationError;
use ground_harness::scenario::ScenarioError;

pub use design::DesignPlan;
pub use machine::MachineInfo;
pub use maps::MapsPlan;
pub use report::BenchReport;
pub use rhs::RhsPlan;
pub use timing::Durations;
pub use trajectories::TrajectoryPlan;
pub use work_precision::WorkPrecisionPlan;

/// Why a benchmark could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A gravity configuration could not be built from the scenario's shapes.
    #[error("gravity configuration: {0}")]
    Gravity(#[from] GravityError),
    /// The CR3BP refused a configuration.
    #[error("dynamics: {0}")]
    Dynamics(#[from] DynamicsError),
    /// A propagation failed to start.
    #[error(transparent)]
    Propagation(#[from] PropagationError),
    /// A map could not be set up or computed.
    #[error("map: {0}")]
    Map(String),
    /// A local thread pool could not be built.
    #[error("thread pool of {threads} thread(s): {message}")]
    ThreadPool {
        /// Requested number of threads.
        threads: usize,
        /// What went wrong.
        message: String,
    },
    /// A plan's size or range is invalid (named, with what was expected).
    #[error("benchmark plan: {0}")]
    Plan(String),
    /// The reference arc of the work–precision table could not be built.
    #[error("work–precision reference: {0}")]
    Reference(String),
}

/// The plans of the three measurements of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchPlan {
    /// Right-hand-side throughput.
    pub rhs: RhsPlan,
    /// Landing-trajectory throughput.
    pub trajectories: TrajectoryPlan,
    /// Work–precision sweeps.
    pub work_precision: WorkPrecisionPlan,
    /// The landing-safety maps.
    pub maps: MapsPlan,
    /// The design.
    pub design: DesignPlan,
    /// Whether these are the quick sizes (reported).
    pub quick: bool,
}

impl BenchPlan {
    /// Full sizes, for real runs in a release build.
    #[must_use]
    pub fn full() -> BenchPlan {
        BenchPlan {
            rhs: RhsPlan::FULL,
            trajectories: TrajectoryPlan::full(),
            work_precision: WorkPrecisionPlan::full(),
            maps: MapsPlan::full_plan(),
            design: DesignPlan::full_plan(),
            quick: false,
        }
    }

    /// Quick sizes: every section, minimal timing (smoke tests).
    #[must_use]
    pub fn quick() -> BenchPlan {
        BenchPlan {
            rhs: RhsPlan::QUICK,
            trajectories: TrajectoryPlan::quick(),
            work_precision: WorkPrecisionPlan::quick(),
            maps: MapsPlan::quick(),
            design: DesignPlan::quick(),
            quick: true,
        }
    }
}

/// Runs every measurement of `plan` in `scenario`; `progress` is told
/// what runs next (for a progress line on stderr).
pub fn run(
    scenario: &ground_harness::scenario::Scenario,
    plan: &BenchPlan,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport, BenchError> {
    let start = std::time::Instant::now();
    let mut machine = MachineInfo::now();
    let rhs = rhs::run(scenario, &plan.rhs, progress)?;
    let trajectories = trajectories::run(scenario, &plan.trajectories, progress)?;
    let work_precision = work_precision::run(scenario, &plan.work_precision, progress)?;
    let maps = maps::run(scenario, &plan.maps, progress)?;
    let design = design::run(scenario, &plan.design, progress)?;
    machine.record_end();
    Ok(BenchReport {
        machine,
        scenario: scenario.source.label(),
        quick: plan.quick,
        rhs,
        trajectories,
        work_precision,
        maps,
        design,
        total_wall_time_s: start.elapsed().as_secs_f64(),
    })
}
