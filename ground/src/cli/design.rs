//! `ground design`: landing-trajectory design (model.md §5.3). `point`:
//! the point design, by single shooting backwards from the target, the
//! baseline of the robust design and its initial guess.

use super::CliError;
use super::args::check_flag;
use super::scenario::ScenarioArgs;
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::analyses::design::point::{PointDesign, PointDesignConfig, point_design};
use ground_harness::analyses::design::solver::{Solver, SolverSettings};
use ground_harness::analyses::design::{DesignError, DesignProblem};
use ground_harness::valid_range::inputs as ranges;
use std::path::PathBuf;
use std::time::Instant;

/// Version of the design file's format.
pub const DESIGN_FILE_VERSION: u32 = 1;

/// `ground design` commands.
#[derive(Debug, clap::Subcommand)]
pub enum DesignCommand {
    /// The point design: nominal trajectory, no uncertainty, minimum total
    /// Δv, by single shooting backwards from the target (design.json).
    Point(PointArgs),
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
    /// Largest touchdown speed (cm/s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub max_speed_cm_s: f64,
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
    /// No per-iteration progress.
    #[arg(long)]
    pub quiet: bool,
}

fn design_error(error: DesignError) -> CliError {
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
    let config_for = |solver: Solver| PointDesignConfig {
        max_speed_cm_s: args.max_speed_cm_s,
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
    let mut report = Report::new(args.out.as_deref(), "design-point")?;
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
    let (config, design, wall_time_s) = &results[0];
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
        "uncertainty": serde_json::Value::Null,
        "config": config,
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
        "Deployment on the synodic +x axis {:.1} m from the barycentre, at rest; target ({}°, {}°). Angles in the synodic frame: azimuth in the x–y plane from +x towards +y, elevation towards +z. Minimum total Δv with touchdown speed ≤ {} cm/s, impact angle ≤ {}°, braking {}–{} h before touchdown, braking time {}–{} h.",
        problem.deployment_distance_m(),
        args.latitude_deg,
        args.longitude_deg,
        args.max_speed_cm_s,
        args.max_impact_angle_deg,
        args.min_braking_lead_h,
        args.max_braking_lead_h,
        args.min_braking_time_h,
        args.max_braking_time_h
    ));
    let mut table = Table::new(&[("variable", Align::Left), ("value", Align::Right)]);
    let u = &design.decision;
    for (name, value) in [
        ("deployment Δv (cm/s)", u.deployment.magnitude_cm_s),
        ("deployment azimuth (deg)", u.deployment.azimuth_deg),
        ("deployment elevation (deg)", u.deployment.elevation_deg),
        ("braking Δv (cm/s)", u.braking.magnitude_cm_s),
        ("braking azimuth (deg)", u.braking.azimuth_deg),
        ("braking elevation (deg)", u.braking.elevation_deg),
        ("braking time t_Δv (h)", u.braking_time_h),
        ("total Δv (cm/s)", u.total_delta_v_cm_s()),
        ("touchdown time (h)", design.touchdown.time_h),
        ("touchdown speed (cm/s)", design.touchdown.speed_cm_s),
        ("impact angle (deg)", design.touchdown.impact_angle_deg),
        ("miss distance, forward flight (m)", design.miss_distance_m),
    ] {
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
        ("wall time (s)", Align::Right),
    ]);
    for (_, design, wall_time_s) in &results {
        solvers.row([
            design.report.solver.as_str().to_string(),
            design.report.iterations.to_string(),
            design.total_evaluations.to_string(),
            format!("{:.6}", design.decision.total_delta_v_cm_s()),
            design.report.status.clone(),
            format!("{wall_time_s:.1}"),
        ]);
    }
    md.table(&solvers);
    md.line(format!(
        "An evaluation is one backward shooting (two backward arcs and a Newton solve of about 4 propagations per iteration). Wall time of the first: {wall_time_s:.1} s."
    ));
    report.finish(&md.finish())
}
