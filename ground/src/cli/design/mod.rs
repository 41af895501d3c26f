//! `ground design`: landing-trajectory design (model.md §5.3). `point`:
//! the point design, by single shooting backwards from the target, the
//! baseline of the robust design and its initial guess.

use super::CliError;
use super::scenario::ScenarioArgs;
use crate::cli::args::thread_pool;
use crate::cli::args::{argument, check_flag};
use crate::plots::{
    ColourScale, Curve, EllipseOutline, Figure, HeatMap, HeatMapOptions, Histogram, MapPoints,
    PointSeries, heat_map, histogram_with_curve, scatter_projections_series,
};
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::analyses::design::Touchdown;
use ground_harness::analyses::design::point::{PointDesign, PointDesignConfig, point_design};
use ground_harness::analyses::design::robust::{
    CONSTRAINT_NAMES, RobustConfig, StatisticsSource, UncertaintyModel, robust_design,
};
use ground_harness::analyses::design::solver::{Solver, SolverSettings};
use ground_harness::analyses::design::validate::{
    Validation, ValidationConfig, ValidationSample, ValidationStatistics, statistics,
};
use ground_harness::analyses::design::{DecisionVector, DesignError, DesignProblem};
use ground_harness::analyses::gamma_map::{MapDirectory, SURFACE_MODELS, surface_name};
use ground_harness::result_dir::Request;
use ground_harness::valid_range::inputs as ranges;
use std::path::PathBuf;
use std::time::Instant;

/// Version of the design file's format.
pub use ground_harness::analyses::design::file::DESIGN_FILE_VERSION;

/// `ground design` commands.
#[derive(Debug, clap::Subcommand)]
pub enum DesignCommand {
    /// The point design: nominal trajectory, no uncertainty, minimum total
    /// Δv, by single shooting backwards from the target (design.json).
    Point(PointArgs),
    /// The robust design from a point design: NCI over the manoeuvre and
    /// deployment errors inside the NLP (design.json).
    Robust(RobustArgs),
    /// Monte Carlo validation of design files with the true dynamics,
    /// bounces and settling on each surface model (validation.md/.csv/.json).
    Validate(ValidateArgs),
}

/// The uncertainty flags shared by `robust` and `validate`.
#[derive(Debug, clap::Args)]
pub struct UncertaintyArgs {
    /// Deployment position error per synodic axis, 3σ (m).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub position_3sigma_m: f64,
    /// Δv magnitude error of both manoeuvres, 3σ (%).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub magnitude_3sigma_percent: f64,
    /// Δv pointing error of both manoeuvres, 3σ per tilt axis (deg).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub pointing_3sigma_deg: f64,
}

impl UncertaintyArgs {
    fn model(&self) -> Result<UncertaintyModel, CliError> {
        Ok(UncertaintyModel {
            position_3sigma_m: check_flag(
                "--position-3sigma-m",
                self.position_3sigma_m,
                ranges::POSITION_SIGMA_M,
            )?,
            magnitude_3sigma_percent: check_flag(
                "--magnitude-3sigma-percent",
                self.magnitude_3sigma_percent,
                ranges::STOKES_PERCENT,
            )?,
            pointing_3sigma_deg: check_flag(
                "--pointing-3sigma-deg",
                self.pointing_3sigma_deg,
                ranges::IMPACT_ANGLE_DEG,
            )?,
        })
    }
}

/// Where the robust NLP's statistics come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StatisticsArg {
    /// The NCI chain.
    Chain,
    /// Direct propagation of the Sobol' samples.
    Direct,
}

/// Arguments of `ground design robust`.
#[derive(Debug, clap::Args)]
pub struct RobustArgs {
    /// Scenario (must be the point design's).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The point design file (from `ground design point`): the start.
    #[arg(long)]
    pub point: PathBuf,
    /// The uncertainties.
    #[command(flatten)]
    pub uncertainty: UncertaintyArgs,
    /// Sparse-grid level of segment 1 (6 inputs: 13, 85, 389 nodes).
    #[arg(long, default_value_t = 2)]
    pub segment1_level: usize,
    /// Sparse-grid level of segment 2 (9 inputs: 19, 181, 1177 nodes).
    #[arg(long, default_value_t = 2)]
    pub segment2_level: usize,
    /// Size of the Sobol' set of the landing statistics.
    #[arg(long, default_value_t = 4096)]
    pub samples: u32,
    /// Limit of |E[r_land] − r_target| (m).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub max_miss_m: f64,
    /// Limit of E[|v_land|] (cm/s; default 10, or the map's with --map).
    #[arg(long, allow_negative_numbers = true)]
    pub max_mean_speed_cm_s: Option<f64>,
    /// A γ̃ map's directory (`ground gamma-map`): the speed limit becomes
    /// the smallest v_max over its surface models at the grid angles up to
    /// the angle limit.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Limit of E[θ_land] (deg).
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
    pub max_mean_impact_angle_deg: f64,
    /// NLP solver.
    #[arg(long, value_enum, default_value = "slsqp")]
    pub solver: SolverArg,
    /// Where the NLP's landing statistics come from: the NCI chain, or the
    /// same Sobol' samples propagated directly (Monte Carlo in the loop,
    /// for comparison).
    #[arg(long, value_enum, default_value = "chain")]
    pub statistics: StatisticsArg,
    /// Most function calls of the solver (SLSQP adds 7 finite-difference
    /// evaluations of the chain to each gradient call).
    #[arg(long, default_value_t = 2000)]
    pub max_evaluations: usize,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default out/design-robust).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// No per-iteration progress.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `ground design validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Scenario (must be the designs').
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Design files, comma-separated (e.g. the point and the robust design).
    #[arg(long, value_delimiter = ',', required = true)]
    pub designs: Vec<PathBuf>,
    /// The uncertainties.
    #[command(flatten)]
    pub uncertainty: UncertaintyArgs,
    /// Samples per design and surface model.
    #[arg(long, default_value_t = 10_000)]
    pub samples: u64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A γ̃ map's directory (`ground gamma-map`): the first touchdowns
    /// are drawn on its maps (gamma_touchdowns_<surface>.png).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Output directory (default out/design-validate).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Compute only shard K of N of the (design, surface model, sample)
    /// work items (contiguous blocks, 0 <= K < N): one task of a cluster
    /// job array. The shard writes samples.jsonl, spec.json and
    /// shard.json; `ground merge` combines the N shards into the files of
    /// a single run, byte for byte.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<ground_harness::shard::Shard>,
    /// Print the number of work items (samples × surface models × designs)
    /// and exit, computing nothing (for sizing cluster jobs).
    #[arg(long)]
    pub work_items: bool,
}

/// The NLP solver on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverArg {
    /// SLSQP with forward-difference gradients.
    Slsqp,
    /// COBYLA, derivative-free.
    Cobyla,
}

impl From<SolverArg> for Solver {
    fn from(arg: SolverArg) -> Solver {
        match arg {
            SolverArg::Slsqp => Solver::Slsqp,
            SolverArg::Cobyla => Solver::Cobyla,
        }
    }
}

/// Arguments of `ground design point`.
#[derive(Debug, clap::Args)]
pub struct PointArgs {
    /// Scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Target latitude on Dimorphos (deg; default the DART crater).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub latitude_deg: f64,
    /// Target longitude (deg).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    pub longitude_deg: f64,
    /// Deployment distance on the synodic +x axis from the barycentre (m;
    /// default the scenario's, 2000 m).
    #[arg(long, allow_negative_numbers = true)]
    pub deployment_distance_m: Option<f64>,
    /// Largest touchdown speed (cm/s; default 10, or the map's with --map).
    #[arg(long, allow_negative_numbers = true)]
    pub max_speed_cm_s: Option<f64>,
    /// A γ̃ map's directory (`ground gamma-map`): the speed limit becomes
    /// the smallest v_max over its surface models at the grid angles up to
    /// the angle limit.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Largest impact angle (deg from the inward normal).
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
    pub max_impact_angle_deg: f64,
    /// Least time from the braking manoeuvre to the touchdown (h).
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true)]
    pub min_braking_lead_h: f64,
    /// Most time from the braking manoeuvre to the touchdown (h).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub max_braking_lead_h: f64,
    /// Earliest braking time after deployment (h).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub min_braking_time_h: f64,
    /// Latest braking time after deployment (h).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub max_braking_time_h: f64,
    /// Window after deployment (h).
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    pub hours: f64,
    /// NLP solver.
    #[arg(long, value_enum, default_value = "slsqp")]
    pub solver: SolverArg,
    /// Also solve with the other solver and compare (iterations,
    /// evaluations, result) in the summary.
    #[arg(long)]
    pub compare_solvers: bool,
    /// Output directory (default out/design-point).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// No per-iteration progress.
    #[arg(long)]
    pub quiet: bool,
}

/// Default touchdown-speed limit without a map (cm/s, model.md §5.3).
const DEFAULT_SPEED_LIMIT_CM_S: f64 = 10.0;

/// The speed limit of `speed_flag` (its value, or the default) or, with
/// `--map`, the map's, and where it came from.
fn speed_limit(
    speed_flag: &'static str,
    speed: Option<f64>,
    map: Option<&std::path::Path>,
    max_impact_angle_deg: f64,
) -> Result<(f64, String), CliError> {
    match (speed, map) {
        (Some(_), Some(_)) => Err(CliError::Argument(format!(
            "{speed_flag} and --map both set the speed limit: give one"
        ))),
        (Some(v), None) => Ok((
            check_flag(speed_flag, v, ranges::TOUCHDOWN_SPEED_CM_S)?,
            speed_flag.to_string(),
        )),
        (None, None) => Ok((DEFAULT_SPEED_LIMIT_CM_S, "default".to_string())),
        (None, Some(directory)) => {
            let map = MapDirectory::read(directory)
                .map_err(|e| CliError::Argument(format!("--map {}: {e}", directory.display())))?;
            let limit = map.speed_limit_cm_s(max_impact_angle_deg).ok_or_else(|| {
                CliError::Argument(format!(
                    "--map {}: some surface model has no settling speed at an angle up to {max_impact_angle_deg}°",
                    directory.display()
                ))
            })?;
            Ok((
                limit,
                format!(
                    "γ̃ map {}: smallest v_max over {} at angles ≤ {max_impact_angle_deg}°",
                    directory.display(),
                    map.surfaces
                        .iter()
                        .map(|s| surface_name(*s))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    }
}

pub(super) fn design_error(error: DesignError) -> CliError {
    match error {
        DesignError::Parameter {
            name,
            value,
            expected,
        } => CliError::Argument(format!("{name} {value}: {expected}")),
        DesignError::Scenario(e) => CliError::Scenario(*e),
        other => CliError::Other(other.to_string()),
    }
}

/// Run a `ground design` command.
pub fn run(command: DesignCommand) -> Result<(), CliError> {
    match command {
        DesignCommand::Point(args) => run_point(args),
        DesignCommand::Robust(args) => run_robust(args),
        DesignCommand::Validate(args) => run_validate(args),
    }
}

/// Writes `run.json` (how the run was carried out: wall times; never part
/// of the results) in the report's directory.
fn write_run_json(report: &Report, facts: &serde_json::Value) -> Result<(), CliError> {
    let path = report.path("run.json");
    let text = serde_json::to_string_pretty(facts).unwrap_or_default() + "\n";
    std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })
}

/// Most Sobol' samples of the robust design's statistics (2²⁰: the
/// statistics hold every sample in memory at each evaluation).
const MAX_CHAIN_SAMPLES: u32 = 1 << 20;

/// Refuse an output directory that would overwrite the input design file
/// `input` (a run's `design.json` written over the file it started from).
fn refuse_overwriting(
    input: &std::path::Path,
    out: Option<&std::path::Path>,
    command: &str,
) -> Result<(), CliError> {
    let out = out.map_or_else(|| PathBuf::from("out").join(command), PathBuf::from);
    let target = out.join("design.json");
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(&target)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(CliError::Argument(format!(
            "--out {}: would overwrite the input design file {}",
            out.display(),
            input.display()
        )));
    }
    Ok(())
}

pub(super) use ground_harness::analyses::design::file::DesignFile;

/// The design file at `path`, given by `flag`, every value checked
/// (errors name the flag, the file and the field).
pub(super) fn read_design(flag: &str, path: &std::path::Path) -> Result<DesignFile, CliError> {
    DesignFile::read(path).map_err(|e| {
        let text = super::chain(&e);
        let prefix = format!("{}: ", path.display());
        let text = text.strip_prefix(&prefix).unwrap_or(&text);
        CliError::Argument(format!("{flag} {}: {text}", path.display()))
    })
}

/// The problem of a design file, checked against the scenario in use.
pub(super) fn problem_of(
    design: &DesignFile,
    scenario: &ground_harness::scenario::Scenario,
) -> Result<DesignProblem, CliError> {
    design
        .problem(scenario)
        .map_err(|e| CliError::Argument(super::chain(&e)))
}

/// The decision vector's variables with their names and units, and the
/// total Δv.
fn decision_values(u: &DecisionVector) -> [(&'static str, f64); 8] {
    [
        ("deployment Δv (cm/s)", u.deployment.magnitude_cm_s),
        ("deployment azimuth (deg)", u.deployment.azimuth_deg),
        ("deployment elevation (deg)", u.deployment.elevation_deg),
        ("braking Δv (cm/s)", u.braking.magnitude_cm_s),
        ("braking azimuth (deg)", u.braking.azimuth_deg),
        ("braking elevation (deg)", u.braking.elevation_deg),
        ("braking time t_Δv (h)", u.braking_time_h),
        ("total Δv (cm/s)", u.total_delta_v_cm_s()),
    ]
}

fn decision_rows(table: &mut Table, u: &DecisionVector) {
    for (name, value) in decision_values(u) {
        table.row([name.to_string(), format!("{value:.4}")]);
    }
}

mod point;
mod robust;
mod validate;

use point::run_point;
use robust::run_robust;
pub use validate::merge_validate;
use validate::run_validate;
