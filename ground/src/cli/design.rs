//! `ground design`: landing-trajectory design (model.md §5.3). `point`:
//! the point design, by single shooting backwards from the target, the
//! baseline of the robust design and its initial guess.

use super::CliError;
use super::args::thread_pool;
use super::args::{argument, check_flag};
use super::scenario::ScenarioArgs;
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
    MeanSigma, Validation, ValidationConfig, ValidationSample, ValidationStatistics, statistics,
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

fn run_point(args: PointArgs) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    let window_h = check_flag("--hours", args.hours, ranges::DURATION_H)?;
    for (flag, value) in [
        ("--min-braking-lead-h", args.min_braking_lead_h),
        ("--max-braking-lead-h", args.max_braking_lead_h),
        ("--min-braking-time-h", args.min_braking_time_h),
        ("--max-braking-time-h", args.max_braking_time_h),
    ] {
        check_flag(flag, value, ranges::DURATION_H)?;
    }
    let problem = DesignProblem::new(
        &scenario,
        args.deployment_distance_m,
        args.latitude_deg,
        args.longitude_deg,
        window_h,
    )
    .map_err(design_error)?;
    let (max_speed_cm_s, speed_limit_source) = speed_limit(
        "--max-speed-cm-s",
        args.max_speed_cm_s,
        args.map.as_deref(),
        args.max_impact_angle_deg,
    )?;
    let config_for = |solver: Solver| PointDesignConfig {
        max_speed_cm_s,
        max_impact_angle_deg: args.max_impact_angle_deg,
        min_braking_lead_h: args.min_braking_lead_h,
        max_braking_lead_h: args.max_braking_lead_h,
        braking_time_range_h: (args.min_braking_time_h, args.max_braking_time_h),
        solver: SolverSettings {
            solver,
            ..SolverSettings::default()
        },
        ..PointDesignConfig::default()
    };
    let mut report = Report::new(
        args.out.as_deref(),
        "design-point",
        "ground design point",
        args.force,
    )?;
    let solvers: Vec<Solver> = if args.compare_solvers {
        let chosen = Solver::from(args.solver);
        let other = match chosen {
            Solver::Slsqp => Solver::Cobyla,
            Solver::Cobyla => Solver::Slsqp,
        };
        vec![chosen, other]
    } else {
        vec![args.solver.into()]
    };
    let mut results: Vec<(PointDesignConfig, PointDesign, f64)> = Vec::new();
    for solver in solvers {
        let config = config_for(solver);
        let started = Instant::now();
        let quiet = args.quiet;
        let design = point_design(&problem, &config, &|start, it| {
            if !quiet {
                eprintln!(
                    "design point [{}] start {start} iteration {:>3}: total Δv {:.6} cm/s, violation {:.3e}, step {:.3e}, {} evaluations",
                    solver.as_str(),
                    it.iteration,
                    it.objective,
                    it.max_violation,
                    it.step,
                    it.evaluations
                );
            }
        })
        .map_err(design_error)?;
        results.push((config, design, started.elapsed().as_secs_f64()));
    }
    let (config, design, _) = &results[0];
    let document = serde_json::json!({
        "format": "ground-design",
        "version": DESIGN_FILE_VERSION,
        "kind": "point",
        "scenario": serde_json::to_value(&scenario).unwrap_or(serde_json::Value::Null),
        "target": {
            "latitude_deg": args.latitude_deg,
            "longitude_deg": args.longitude_deg,
            "position_m": problem.target_position_m(),
        },
        "deployment": {
            "distance_m": problem.deployment_distance_m(),
            "frame": "synodic; the station at rest; angles: azimuth in x-y from +x towards +y, elevation towards +z",
        },
        "window_h": window_h,
        "uncertainty": serde_json::Value::Null,
        "config": config,
        "speed_limit_source": speed_limit_source,
        "solver": design.report,
        "decision": design.decision,
        "total_delta_v_cm_s": design.decision.total_delta_v_cm_s(),
        "shooting": design.unknowns,
        "predicted": {
            "touchdown": design.touchdown,
            "miss_distance_m": design.miss_distance_m,
        },
    });
    report.json("design.json", &document)?;
    let mut md = Markdown::new();
    md.title("Point design");
    md.line(format!(
        "Deployment on the synodic +x axis {:.1} m from the barycentre, at rest; target ({}°, {}°). Angles in the synodic frame: azimuth in the x–y plane from +x towards +y, elevation towards +z. Minimum total Δv with touchdown speed ≤ {} cm/s ({speed_limit_source}), impact angle ≤ {}°, braking {}–{} h before touchdown, braking time {}–{} h.",
        problem.deployment_distance_m(),
        args.latitude_deg,
        args.longitude_deg,
        max_speed_cm_s,
        args.max_impact_angle_deg,
        args.min_braking_lead_h,
        args.max_braking_lead_h,
        args.min_braking_time_h,
        args.max_braking_time_h
    ));
    let mut table = Table::new(&[("variable", Align::Left), ("value", Align::Right)]);
    let u = &design.decision;
    let touchdown_rows = [
        ("touchdown time (h)", design.touchdown.time_h),
        ("touchdown speed (cm/s)", design.touchdown.speed_cm_s),
        ("impact angle (deg)", design.touchdown.impact_angle_deg),
        ("miss distance, forward flight (m)", design.miss_distance_m),
    ];
    for (name, value) in decision_values(u).into_iter().chain(touchdown_rows) {
        let text = if name.starts_with("miss") {
            format!("{value:.3e}")
        } else {
            format!("{value:.6}")
        };
        table.row([name.to_string(), text]);
    }
    md.table(&table);
    md.heading("Solvers");
    let mut solvers = Table::new(&[
        ("solver", Align::Left),
        ("iterations (best start)", Align::Right),
        ("evaluations (all starts)", Align::Right),
        ("total Δv (cm/s)", Align::Right),
        ("status", Align::Left),
    ]);
    for (_, design, _) in &results {
        solvers.row([
            design.report.solver.as_str().to_string(),
            design.report.iterations.to_string(),
            design.total_evaluations.to_string(),
            format!("{:.6}", design.decision.total_delta_v_cm_s()),
            design.report.status.clone(),
        ]);
    }
    md.table(&solvers);
    md.line(
        "An evaluation is one backward shooting (two backward arcs and a Newton solve of about 4 propagations per iteration). Wall times: stdout and run.json.",
    );
    let times: Vec<serde_json::Value> = results
        .iter()
        .map(|(_, design, wall_time_s)| {
            serde_json::json!({"solver": design.report.solver.as_str(), "wall_time_s": wall_time_s})
        })
        .collect();
    write_run_json(
        &report,
        &serde_json::json!({"command": "design point", "solvers": times}),
    )?;
    report.finish(&md.finish())?;
    for (_, design, wall_time_s) in &results {
        println!(
            "{}: {} evaluations in {wall_time_s:.1} s",
            design.report.solver.as_str(),
            design.total_evaluations
        );
    }
    Ok(())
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

fn run_robust(args: RobustArgs) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    let point = read_design("--point", &args.point)?;
    let problem = problem_of(&point, &scenario)?;
    if !(1..=MAX_CHAIN_SAMPLES).contains(&args.samples) {
        return Err(argument(
            "--samples",
            args.samples,
            &format!("1 to {MAX_CHAIN_SAMPLES} Sobol' samples"),
        ));
    }
    refuse_overwriting(&args.point, args.out.as_deref(), "design-robust")?;
    for (flag, level) in [
        ("--segment1-level", args.segment1_level),
        ("--segment2-level", args.segment2_level),
    ] {
        if level > 4 {
            return Err(argument(flag, level, "a sparse-grid level in 0..=4"));
        }
    }
    let (max_mean_speed_cm_s, speed_limit_source) = speed_limit(
        "--max-mean-speed-cm-s",
        args.max_mean_speed_cm_s,
        args.map.as_deref(),
        args.max_mean_impact_angle_deg,
    )?;
    let config = RobustConfig {
        uncertainty: args.uncertainty.model()?,
        segment1_level: args.segment1_level,
        segment2_level: args.segment2_level,
        samples: args.samples,
        max_miss_m: check_flag("--max-miss-m", args.max_miss_m, ranges::POSITION_SIGMA_M)?,
        max_mean_speed_cm_s,
        max_mean_impact_angle_deg: check_flag(
            "--max-mean-impact-angle-deg",
            args.max_mean_impact_angle_deg,
            ranges::IMPACT_ANGLE_DEG,
        )?,
        solver: SolverSettings {
            solver: args.solver.into(),
            max_evaluations: args.max_evaluations.max(1),
            ..SolverSettings::default()
        },
        statistics: match args.statistics {
            StatisticsArg::Chain => StatisticsSource::Chain,
            StatisticsArg::Direct => StatisticsSource::Direct,
        },
    };
    let pool = thread_pool(args.threads)?;
    let mut report = Report::new(
        args.out.as_deref(),
        "design-robust",
        "ground design robust",
        args.force,
    )?;
    let started = Instant::now();
    let quiet = args.quiet;
    let design = pool
        .install(|| {
            robust_design(&problem, &config, &point.decision, &|it| {
                if !quiet {
                    eprintln!(
                        "design robust iteration {:>3}: max σ_r {:.3} m, violation {:.3e}, step {:.3e}, {} evaluations",
                        it.iteration, it.objective, it.max_violation, it.step, it.evaluations
                    );
                }
            })
        })
        .map_err(design_error)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let document = serde_json::json!({
        "format": "ground-design",
        "version": DESIGN_FILE_VERSION,
        "kind": "robust",
        "scenario": serde_json::to_value(&scenario).unwrap_or(serde_json::Value::Null),
        "target": {
            "latitude_deg": point.latitude_deg,
            "longitude_deg": point.longitude_deg,
            "position_m": problem.target_position_m(),
        },
        "deployment": {
            "distance_m": problem.deployment_distance_m(),
            "frame": "synodic; the station at rest; angles: azimuth in x-y from +x towards +y, elevation towards +z",
        },
        "window_h": point.window_h,
        "start": args.point.display().to_string(),
        "uncertainty": config.uncertainty,
        "config": config,
        "speed_limit_source": speed_limit_source,
        "solver": design.report,
        "gradient_check": design.gradient_check,
        "decision": design.decision,
        "total_delta_v_cm_s": design.decision.total_delta_v_cm_s(),
        "predicted": {
            "statistics": design.chain.statistics,
            "failed_nodes": design.chain.failed_nodes,
            "nodes": design.chain.nodes,
            "braking_box": design.chain.braking_box,
        },
        "direct": {
            "statistics": design.direct.0,
            "failed_samples": design.direct.1,
        },
        "direct_at_start": {
            "statistics": design.start_direct.0,
            "failed_samples": design.start_direct.1,
        },
        "predicted_at_start": {
            "statistics": design.start_chain.statistics,
            "failed_nodes": design.start_chain.failed_nodes,
        },
        "nominal_flight": format!("{:?}", design.nominal),
    });
    write_run_json(
        &report,
        &serde_json::json!({"command": "design robust", "wall_time_s": wall_time_s}),
    )?;
    println!("robust design: {wall_time_s:.1} s");
    report.json("design.json", &document)?;
    let mut md = Markdown::new();
    md.title("Robust design");
    md.line(format!(
        "NLP statistics from {}; segment 1 level {} ({} nodes), segment 2 level {} ({} nodes), {} Sobol' samples; {} iterations, {} evaluations, status {}.",
        match config.statistics {
            StatisticsSource::Chain => "the NCI chain",
            StatisticsSource::Direct => "direct propagation of the Sobol' samples (Monte Carlo in the loop)",
        },
        config.segment1_level,
        design.chain.nodes.0,
        config.segment2_level,
        design.chain.nodes.1,
        config.samples,
        design.report.iterations,
        design.report.evaluations,
        design.report.status,
    ));
    md.line(format!(
        "Constraints: |E[r] − r_target| < {} m, E[|v|] < {} cm/s ({speed_limit_source}), E[θ] < {}°.",
        config.max_miss_m, config.max_mean_speed_cm_s, config.max_mean_impact_angle_deg
    ));
    let mut table = Table::new(&[("variable", Align::Left), ("value", Align::Right)]);
    decision_rows(&mut table, &design.decision);
    md.table(&table);
    md.heading("Landing statistics: the surrogate chain against the same samples propagated");
    md.line("First touchdown (a miss: its closest approach) of the same Sobol' set, predicted by the chain and propagated directly with the nominal dynamics; the difference is the chain's error at each design.");
    let mut stats = Table::new(&[
        ("", Align::Left),
        ("start: chain", Align::Right),
        ("start: direct", Align::Right),
        ("robust: chain", Align::Right),
        ("robust: direct", Align::Right),
    ]);
    let (a, b) = (&design.start_chain.statistics, &design.chain.statistics);
    let (a_direct, b_direct) = (&design.start_direct.0, &design.direct.0);
    type Pick = fn(&ground_harness::analyses::design::robust::LandingStatistics) -> f64;
    let picks: [(&str, Pick); 5] = [
        ("max σ_r (m)", |s| s.largest_position_sigma_m()),
        ("‖E[r] − r_target‖ (m)", |s| s.miss_distance_m),
        ("E[‖v‖] (cm/s)", |s| s.speed_cm_s.0),
        ("E[θ] (deg)", |s| s.impact_angle_deg.0),
        ("touchdown fraction", |s| s.landed_fraction),
    ];
    for (name, pick) in picks {
        stats.row([
            name.to_string(),
            format!("{:.4}", pick(a)),
            format!("{:.4}", pick(a_direct)),
            format!("{:.4}", pick(b)),
            format!("{:.4}", pick(b_direct)),
        ]);
    }
    stats.row([
        "failed nodes / samples".to_string(),
        design.start_chain.failed_nodes.to_string(),
        design.start_direct.1.to_string(),
        design.chain.failed_nodes.to_string(),
        design.direct.1.to_string(),
    ]);
    md.table(&stats);
    md.line(format!(
        "Constraints ({}): violation {:.4} at the end. Gradient check at the start (forward against central differences): worst relative difference {:.3e}.",
        CONSTRAINT_NAMES.join(", "),
        design.report.max_violation,
        design.gradient_check.worst_relative_difference
    ));
    report.finish(&md.finish())
}

fn mean_sigma(value: Option<MeanSigma>) -> String {
    value.map_or("–".into(), |v| format!("{:.3} ± {:.3}", v.mean, v.sigma))
}

/// One campaign of a validation: the design's index, the surface model,
/// the statistics and the samples.
type ValidationRun = (
    usize,
    tables::SurfaceModel,
    ValidationStatistics,
    Vec<ValidationSample>,
);

/// The `spec.json` of a validation: what decides its samples (the
/// scenario, each design file's SHA-256, the uncertainties, samples, seed).
fn validation_spec_text(
    scenario: &ground_harness::scenario::Scenario,
    designs: &[DesignFile],
    config: &ValidationConfig,
) -> Result<String, CliError> {
    let mut digests = Vec::new();
    for design in designs {
        let bytes = std::fs::read(&design.path).map_err(|source| CliError::Io {
            path: design.path.clone(),
            source,
        })?;
        digests.push(crate::provenance::hex(
            &<sha2::Sha256 as sha2::Digest>::digest(&bytes),
        ));
    }
    let spec = serde_json::json!({
        "format": "ground design validate, version 1",
        "designs": digests,
        "uncertainty": config.uncertainty,
        "samples": config.samples,
        "seed": config.seed,
        "scenario": scenario,
    });
    Ok(serde_json::to_string_pretty(&spec).unwrap_or_default() + "\n")
}

/// One line of a validation shard's `samples.jsonl`.
#[derive(serde::Serialize, serde::Deserialize)]
struct ValidationLine {
    design: usize,
    surface: u16,
    sample: ValidationSample,
}

fn run_validate(args: ValidateArgs) -> Result<(), CliError> {
    validate_or_merge(&args, None)
}

/// `ground merge` of the shards of a `ground design validate` run.
pub fn merge_validate(
    args: &ValidateArgs,
    shards: &[(PathBuf, ground_harness::shard::ShardRecord)],
) -> Result<(), CliError> {
    validate_or_merge(args, Some(shards))
}

/// The validation of `args`, or (with `shards`) the merge of its shards.
fn validate_or_merge(
    args: &ValidateArgs,
    shards: Option<&[(PathBuf, ground_harness::shard::ShardRecord)]>,
) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    if !(1..=ranges::MAX_SAMPLES).contains(&args.samples) {
        return Err(argument(
            "--samples",
            args.samples,
            &format!(
                "1 to {} samples per design and surface model",
                ranges::MAX_SAMPLES
            ),
        ));
    }
    let designs: Vec<DesignFile> = args
        .designs
        .iter()
        .map(|p| read_design("--designs", p))
        .collect::<Result<_, _>>()?;
    let total = designs.len() as u64 * SURFACE_MODELS.len() as u64 * args.samples;
    if args.work_items {
        println!("{total} samples");
        return Ok(());
    }
    let map = args
        .map
        .as_deref()
        .map(|directory| {
            MapDirectory::read(directory)
                .map_err(|e| CliError::Argument(format!("--map {}: {e}", directory.display())))
        })
        .transpose()?;
    let config = ValidationConfig {
        uncertainty: args.uncertainty.model()?,
        samples: args.samples,
        seed: args.seed,
    };
    let spec_text = validation_spec_text(&scenario, &designs, &config)?;
    let pool = thread_pool(args.threads)?;
    let request = match shards {
        Some(_) => Request::campaign("ground design validate", false, args.force, &[]),
        None => Request::replaceable("ground design validate", args.force),
    };
    let mut report = Report::begin(args.out.as_deref(), "design-validate", request)?;
    let shard_run = args
        .shard
        .map(|shard| {
            super::shard::ShardRun::start(&report, "design validate", shard, total, "samples")
        })
        .transpose()?;
    let range = args.shard.map_or(0..total, |shard| shard.range(total));
    let mut merged: Vec<ValidationLine> = Vec::new();
    if let Some(shards) = shards {
        for (directory, record) in shards {
            super::shard::check_shard_spec(directory, "spec.json", &spec_text, record)?;
            let lines: Vec<ValidationLine> =
                super::shard::read_json_lines(&directory.join("samples.jsonl"))?;
            let flat: Vec<u64> = lines
                .iter()
                .map(|line| {
                    let surface = SURFACE_MODELS
                        .iter()
                        .position(|s| s.id() == line.surface)
                        .unwrap_or(usize::MAX) as u64;
                    (line.design as u64 * SURFACE_MODELS.len() as u64 + surface) * args.samples
                        + line.sample.index
                })
                .collect();
            let expected: Vec<u64> = record.range().collect();
            super::shard::check_shard_items(directory, record, &flat, &expected, false)?;
            merged.extend(lines);
        }
        let path = report.path("spec.json");
        std::fs::write(&path, &spec_text).map_err(|source| CliError::Io { path, source })?;
    }
    let mut results: Vec<ValidationRun> = Vec::new();
    let mut shard_lines = String::new();
    let mut first_problem = None;
    let started = Instant::now();
    for (index, design) in designs.iter().enumerate() {
        let problem = problem_of(design, &scenario)?;
        let validation = Validation::new(&problem, &scenario).map_err(design_error)?;
        if first_problem.is_none() {
            first_problem = Some(problem.clone());
        }
        for (surface_index, surface) in SURFACE_MODELS.into_iter().enumerate() {
            let base = (index * SURFACE_MODELS.len() + surface_index) as u64 * config.samples;
            let samples = if shards.is_some() {
                merged
                    .iter()
                    .filter(|l| l.design == index && l.surface == surface.id())
                    .map(|l| l.sample.clone())
                    .collect()
            } else {
                let start = range.start.clamp(base, base + config.samples) - base;
                let end = range.end.clamp(base, base + config.samples) - base;
                if start == end {
                    continue;
                }
                let bar = super::args::progress_bar(
                    args.quiet,
                    end - start,
                    format!("{} {}", design.kind, surface_name(surface)),
                );
                let samples = pool
                    .install(|| {
                        validation.run_range(
                            &design.decision,
                            &config,
                            surface,
                            start..end,
                            &|| bar.inc(1),
                        )
                    })
                    .map_err(design_error)?;
                bar.finish_and_clear();
                samples
            };
            if shard_run.is_some() {
                for sample in &samples {
                    let line = ValidationLine {
                        design: index,
                        surface: surface.id(),
                        sample: sample.clone(),
                    };
                    shard_lines.push_str(&serde_json::to_string(&line).unwrap_or_default());
                    shard_lines.push('\n');
                }
                continue;
            }
            let stats = statistics(&problem, &samples);
            results.push((index, surface, stats, samples));
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    if let Some(shard_run) = shard_run {
        for (name, text) in [("samples.jsonl", &shard_lines), ("spec.json", &spec_text)] {
            let path = report.path(name);
            std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })?;
        }
        println!("validation: {:.1} s", wall_time_s);
        return shard_run.finish(report);
    }
    match shards {
        None => {
            let path = report.path("spec.json");
            std::fs::write(&path, &spec_text).map_err(|source| CliError::Io { path, source })?;
            println!("validation: {:.1} s", wall_time_s);
        }
        Some(shards) => println!("merged {} shards: {} samples", shards.len(), merged.len()),
    }
    let label = |index: usize| {
        format!(
            "{} ({})",
            designs[index].kind,
            designs[index].path.display()
        )
    };
    let mut md = Markdown::new();
    md.title("Design validation by Monte Carlo");
    md.line(format!(
        "{} samples per design and surface model, true dynamics with bounces, friction and settling, restitution over the scenario's range; deployment position 3σ {} m per axis, Δv magnitude 3σ {} %, pointing 3σ {}° per axis (truncated at 3σ); seed {}.",
        config.samples,
        config.uncertainty.position_3sigma_m,
        config.uncertainty.magnitude_3sigma_percent,
        config.uncertainty.pointing_3sigma_deg,
        config.seed,
    ));
    md.heading("Designs");
    let mut columns = vec![("variable", Align::Left)];
    let names: Vec<String> = (0..designs.len()).map(label).collect();
    for name in &names {
        columns.push((name.as_str(), Align::Right));
    }
    let mut table = Table::new(&columns);
    for (row, (name, _)) in decision_values(&designs[0].decision).iter().enumerate() {
        let mut cells = vec![name.to_string()];
        cells.extend(
            designs
                .iter()
                .map(|d| format!("{:.4}", decision_values(&d.decision)[row].1)),
        );
        table.row(cells);
    }
    md.table(&table);
    md.heading("Landing statistics");
    let mut table = Table::new(&[
        ("design", Align::Left),
        ("surface", Align::Left),
        ("touched down", Align::Right),
        ("settled", Align::Right),
        ("before braking", Align::Right),
        ("latitude (deg)", Align::Right),
        ("longitude (deg)", Align::Right),
        ("impact angle (deg)", Align::Right),
        ("touchdown speed (cm/s)", Align::Right),
        ("3σ footprint (m)", Align::Right),
        ("mean miss (m)", Align::Right),
    ]);
    let fraction = |f: &ground_harness::analyses::design::validate::Fraction| {
        format!("{:.2} ± {:.2} %", 100.0 * f.fraction, 100.0 * f.sigma)
    };
    for (index, surface, stats, _) in &results {
        table.row([
            designs[*index].kind.clone(),
            surface_name(*surface).to_string(),
            fraction(&stats.touched_down),
            fraction(&stats.settled),
            fraction(&stats.before_braking),
            mean_sigma(stats.latitude_deg),
            mean_sigma(stats.longitude_deg),
            mean_sigma(stats.impact_angle_deg),
            mean_sigma(stats.speed_cm_s),
            stats
                .footprint_3sigma_m
                .map_or("–".into(), |(a, b)| format!("{a:.1} × {b:.1}")),
            stats.mean_miss_m.map_or("–".into(), |m| format!("{m:.1}")),
        ]);
    }
    md.table(&table);
    md.line("Touched down: a first touchdown on Dimorphos within the window (not escaped, not on Didymos, not in flight); settled: at rest on Dimorphos at the end. Fractions ± binomial 1σ. Latitude, longitude (circular), angle and speed at the first touchdown, mean ± 1σ; footprint: 3σ semi-axes of the first touchdowns in the target's tangent plane; mean miss: |mean touchdown − target|.");
    let predicted: Vec<&ValidationRun> = results
        .iter()
        .filter(|r| r.1 == tables::SurfaceModel::Smooth && designs[r.0].predicted.is_some())
        .collect();
    if !predicted.is_empty() {
        md.heading("The surrogate chain's prediction against the Monte Carlo (smooth surface)");
        md.line("The prediction is the design file's (first touchdown of the chain's Sobol' set, a miss counted at its closest approach, nominal dynamics, no restitution); the Monte Carlo counts first touchdowns only.");
        let mut table = Table::new(&[
            ("design", Align::Left),
            ("statistic", Align::Left),
            ("chain", Align::Right),
            ("Monte Carlo", Align::Right),
            ("error", Align::Right),
        ]);
        for (index, _, stats, _) in predicted {
            let Some(chain) = &designs[*index].predicted else {
                continue;
            };
            let rows = [
                (
                    "touchdown fraction",
                    chain.landed_fraction,
                    Some(stats.touched_down.fraction),
                ),
                (
                    "mean touchdown speed (cm/s)",
                    chain.speed_cm_s.0,
                    stats.speed_cm_s.map(|v| v.mean),
                ),
                (
                    "mean impact angle (deg)",
                    chain.impact_angle_deg.0,
                    stats.impact_angle_deg.map(|v| v.mean),
                ),
                (
                    "largest position σ per axis (m)",
                    chain.largest_position_sigma_m(),
                    stats
                        .position_sigma_m
                        .map(|s| s.iter().copied().fold(0.0, f64::max)),
                ),
            ];
            for (name, chain_value, mc) in rows {
                table.row([
                    designs[*index].kind.clone(),
                    name.to_string(),
                    format!("{chain_value:.4}"),
                    mc.map_or("–".into(), |v| format!("{v:.4}")),
                    mc.map_or("–".into(), |v| format!("{:+.4}", chain_value - v)),
                ]);
            }
        }
        md.table(&table);
    }
    let json: Vec<serde_json::Value> = results
        .iter()
        .map(|(index, surface, stats, _)| {
            serde_json::json!({
                "design": designs[*index].path.display().to_string(),
                "kind": designs[*index].kind,
                "decision": designs[*index].decision,
                "surface": surface_name(*surface),
                "statistics": stats,
            })
        })
        .collect();
    report.json("validation.json", &json)?;
    if let Some(problem) = &first_problem {
        validation_figures(&mut report, &designs, &results, problem)?;
    }
    if let Some(map) = &map {
        touchdowns_on_maps(&mut report, map, &designs, &results)?;
        md.line(format!(
            "gamma_touchdowns_<surface>.png: the first touchdowns (impact angle, speed) of every design drawn on the γ̃ map of {} (site ({}°, {}°), azimuth {}°; the touchdowns' own sites differ) with its settle boundary v_max per angle; touchdowns outside the map's grid are counted in the legend, not drawn.",
            map.directory.display(),
            map.latitude_deg,
            map.longitude_deg,
            map.azimuth_deg
        ));
    }
    report.csv(
        "validation.csv",
        [
            "design",
            "surface",
            "samples",
            "touched_down",
            "touched_down_sigma",
            "settled",
            "settled_sigma",
            "before_braking",
            "latitude_mean_deg",
            "latitude_sigma_deg",
            "longitude_mean_deg",
            "longitude_sigma_deg",
            "impact_angle_mean_deg",
            "impact_angle_sigma_deg",
            "speed_mean_cm_s",
            "speed_sigma_cm_s",
            "footprint_major_3sigma_m",
            "footprint_minor_3sigma_m",
            "mean_miss_m",
        ],
        results.iter().map(|(index, surface, s, _)| {
            let ms = |v: Option<MeanSigma>| {
                v.map_or([String::new(), String::new()], |v| {
                    [v.mean.to_string(), v.sigma.to_string()]
                })
            };
            let mut row = vec![
                designs[*index].kind.clone(),
                surface_name(*surface).to_string(),
                s.samples.to_string(),
                s.touched_down.fraction.to_string(),
                s.touched_down.sigma.to_string(),
                s.settled.fraction.to_string(),
                s.settled.sigma.to_string(),
                s.before_braking.fraction.to_string(),
            ];
            for v in [
                s.latitude_deg,
                s.longitude_deg,
                s.impact_angle_deg,
                s.speed_cm_s,
            ] {
                row.extend(ms(v));
            }
            let (major, minor) = s
                .footprint_3sigma_m
                .map_or((String::new(), String::new()), |(a, b)| {
                    (a.to_string(), b.to_string())
                });
            row.push(major);
            row.push(minor);
            row.push(s.mean_miss_m.map_or(String::new(), |m| m.to_string()));
            row
        }),
    )?;
    report.finish(&md.finish())
}

/// γ̃ is drawn on a log scale; values below this are drawn at it.
const GAMMA_FLOOR: f64 = 1e-6;

/// The first touchdowns (impact angle, speed) of every design on each
/// surface model the map has, drawn on that surface's γ̃ map with the
/// map's v_max per angle.
fn touchdowns_on_maps(
    report: &mut Report,
    map: &MapDirectory,
    designs: &[DesignFile],
    results: &[ValidationRun],
) -> Result<(), CliError> {
    let (Some(angle_lo), Some(angle_hi), Some(speed_lo), Some(speed_hi)) = (
        map.impact_angles_deg.first(),
        map.impact_angles_deg.last(),
        map.speeds_cm_s.first(),
        map.speeds_cm_s.last(),
    ) else {
        return Ok(());
    };
    for surface in &map.surfaces {
        let points: Vec<MapPoints> = results
            .iter()
            .filter(|r| r.1 == *surface)
            .map(|(index, _, _, samples)| {
                let points: Vec<(f64, f64)> = samples
                    .iter()
                    .filter_map(|s| {
                        s.first_touchdown
                            .map(|t| (t.impact_angle_deg, t.speed_cm_s))
                    })
                    .collect();
                let inside = points
                    .iter()
                    .filter(|(a, v)| {
                        (*angle_lo..=*angle_hi).contains(a) && (*speed_lo..=*speed_hi).contains(v)
                    })
                    .count();
                MapPoints {
                    label: format!(
                        "{}: {inside} of {} touchdowns in the map",
                        designs[*index].kind,
                        points.len()
                    ),
                    points,
                    colour_index: *index,
                }
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let boundary: Vec<(f64, f64)> = map
            .boundary
            .iter()
            .filter(|p| p.surface == *surface)
            .filter_map(|p| p.v_max_cm_s.map(|v| (p.impact_angle_deg, v)))
            .collect();
        let heat = HeatMap {
            x: map.impact_angles_deg.clone(),
            y: map.speeds_cm_s.clone(),
            values: map
                .gamma_grid(*surface)
                .into_iter()
                .map(|row| {
                    row.into_iter()
                        .map(|v| v.map(|g| g.max(GAMMA_FLOOR)))
                        .collect()
                })
                .collect(),
        };
        let options = HeatMapOptions {
            scale: ColourScale::Log,
            colour_label: "gamma~".into(),
            contour: None,
            curves: if boundary.is_empty() {
                Vec::new()
            } else {
                vec![Curve {
                    label: "v_max per angle".into(),
                    points: boundary,
                }]
            },
            markers: Vec::new(),
            points,
        };
        let name = format!("gamma_touchdowns_{}.png", surface_name(*surface));
        let title = format!(
            "first touchdowns on the gamma~ map, {} (map site ({}°, {}°))",
            surface_name(*surface),
            map.latitude_deg,
            map.longitude_deg
        );
        report.figure(&name, |path| {
            heat_map(
                &Figure::new(path, title),
                "impact angle (deg)",
                "touchdown speed (cm/s)",
                &heat,
                &options,
            )
        })?;
    }
    Ok(())
}

/// Sample mean and covariance (m, m²) of at least two points.
fn mean_and_covariance(points_m: &[[f64; 3]]) -> Option<([f64; 3], [[f64; 3]; 3])> {
    if points_m.len() < 2 {
        return None;
    }
    let n = points_m.len() as f64;
    let mut mean = [0.0; 3];
    for p in points_m {
        for k in 0..3 {
            mean[k] += p[k] / n;
        }
    }
    let mut covariance = [[0.0; 3]; 3];
    for p in points_m {
        for i in 0..3 {
            for j in 0..3 {
                covariance[i][j] += (p[i] - mean[i]) * (p[j] - mean[j]) / (n - 1.0);
            }
        }
    }
    Some((mean, covariance))
}

/// Figures of a validation: first touchdowns of every design on the
/// smooth surface in three projections about Dimorphos, and histograms
/// of touchdown speed and impact angle (counts on shared bins; the first
/// design as bars, the others as step curves).
fn validation_figures(
    report: &mut Report,
    designs: &[DesignFile],
    results: &[(
        usize,
        tables::SurfaceModel,
        ValidationStatistics,
        Vec<ValidationSample>,
    )],
    problem: &DesignProblem,
) -> Result<(), CliError> {
    let smooth: Vec<&(
        usize,
        tables::SurfaceModel,
        ValidationStatistics,
        Vec<ValidationSample>,
    )> = results
        .iter()
        .filter(|r| r.1 == tables::SurfaceModel::Smooth)
        .collect();
    let mut series: Vec<PointSeries> = smooth
        .iter()
        .map(|(index, _, stats, samples)| PointSeries {
            label: format!(
                "{} ({} of {} touched down)",
                designs[*index].kind, stats.touched_down.count, stats.samples
            ),
            points_m: samples
                .iter()
                .filter_map(|s| s.first_touchdown.map(|t| t.position_m))
                .collect(),
            colour_index: *index,
        })
        .collect();
    series.push(PointSeries {
        label: "target".into(),
        points_m: vec![problem.target_position_m()],
        colour_index: 3,
    });
    let units = problem.units();
    let axes = problem.propagator().dimorphos().surface().semi_axes();
    let dimorphos = EllipseOutline::body(
        "Dimorphos",
        [0.0; 3],
        axes.map(|a| units.length_to_m(a)),
        0.0,
    );
    // 3σ ellipsoid of each design's first touchdowns (sample mean and
    // covariance; its projections are the marginals' 3σ ellipses).
    let mut outlines = vec![dimorphos];
    for (points, (index, _, _, _)) in series.iter().zip(&smooth) {
        if let Some((mean, covariance)) = mean_and_covariance(&points.points_m) {
            outlines.push(EllipseOutline::confidence(
                format!("{} 3σ", designs[*index].kind),
                mean,
                covariance,
                3.0,
                *index,
            ));
        }
    }
    report.figure("landing_sites.png", |path| {
        scatter_projections_series(
            &Figure::new(
                path,
                "First touchdowns on the smooth surface, Dimorphos body frame (m)",
            )
            .with_size(1800, 640),
            &series,
            &[],
            &outlines,
        )
    })?;
    type Pick = fn(&Touchdown) -> f64;
    for (name, what, unit, pick) in [
        (
            "touchdown_speed.png",
            "touchdown speed",
            "cm/s",
            (|t: &Touchdown| t.speed_cm_s) as Pick,
        ),
        (
            "impact_angle.png",
            "impact angle",
            "deg",
            |t: &Touchdown| t.impact_angle_deg,
        ),
    ] {
        let values: Vec<Vec<f64>> = smooth
            .iter()
            .map(|(_, _, _, samples)| {
                samples
                    .iter()
                    .filter_map(|s| s.first_touchdown.as_ref().map(pick))
                    .collect()
            })
            .collect();
        let all: Vec<f64> = values.iter().flatten().copied().collect();
        let (Some(lo), Some(hi)) = (
            all.iter().copied().reduce(f64::min),
            all.iter().copied().reduce(f64::max),
        ) else {
            continue;
        };
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let bins = 40;
        let width = (hi - lo) / bins as f64;
        let edges: Vec<f64> = (0..=bins).map(|k| lo + width * k as f64).collect();
        let counts = |values: &[f64]| {
            let mut heights = vec![0.0; bins];
            for v in values {
                let k = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
                heights[k] += 1.0;
            }
            heights
        };
        let histogram = Histogram {
            bin_edges: edges.clone(),
            heights: counts(&values[0]),
            y_label: "first touchdowns per bin".into(),
            label: designs[smooth[0].0].kind.clone(),
        };
        let curves: Vec<Curve> = values
            .iter()
            .zip(&smooth)
            .skip(1)
            .map(|(v, (index, _, _, _))| {
                let heights = counts(v);
                let mut points = Vec::new();
                for (k, h) in heights.iter().enumerate() {
                    points.push((edges[k], *h));
                    points.push((edges[k + 1], *h));
                }
                Curve {
                    label: designs[*index].kind.clone(),
                    points,
                }
            })
            .collect();
        report.figure(name, |path| {
            histogram_with_curve(
                &Figure::new(
                    path,
                    format!("{what} at the first touchdown, smooth surface"),
                ),
                &format!("{what} ({unit})"),
                &histogram,
                &curves,
            )
        })?;
    }
    Ok(())
}
