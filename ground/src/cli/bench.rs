//! `ground bench`: throughput and accuracy of the dynamics
//! ([`crate::bench`]): RHS evaluations per second per gravity model,
//! 12-hour landing trajectories per second on 1 and 2 threads, and the
//! work–precision table. Writes `bench.md` and `bench.json`.

use super::CliError;
use crate::bench::report::{RELEASE_COMMAND, debug_build_warning};
use crate::bench::{BenchError, BenchPlan, Durations, machine};
use crate::report::Report;
use ground_harness::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `ground bench`.
#[derive(Debug, clap::Args)]
#[command(
    after_long_help = "Measures: (1) right-hand-side evaluations per second of the CR3BP \
state derivative and of each gravity model's bare acceleration (point masses, spherical \
harmonics of degree 2, 4, 8, exact ellipsoids, the scenario's models); (2) 12-hour landing \
trajectories with bounces per second on local thread pools of 1 and 2 threads, checking that \
every trajectory is bit-identical on both; (3) a work-precision table (steps, evaluations, wall \
time, error against a tight-tolerance reference) over rtol 1e-6 ... 1e-13 on a ballistic \
approach arc and on a full landing with bounces; (4) the landing-safety maps (three γ̃ maps, \
the surface minimum-speed map with its set version) on reduced grids, extrapolated to full \
size (--maps-full also runs them at full size); (5) the landing design (the point design, one \
evaluation of the robust design's NCI chain, a short robust solve, the Monte Carlo validation \
on a reduced sample, extrapolated).\n\n\
Timings mean something only in a release build; run it as\n\n    \
cargo run --release -p ground -- bench\n\n\
A debug build runs, with a loud warning. Files: bench.md and bench.json in --out \
(default out/bench)."
)]
pub struct BenchArgs {
    /// Scenario: an embedded name or a TOML file (default: didymos-post-impact).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Output directory (default out/bench).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// Short run: every section at minimal sizes (4 trajectories, one run
    /// per tolerance, 5 ms per RHS row); the numbers are noisy.
    #[arg(long)]
    pub quick: bool,
    /// Minimum timed wall time of each RHS row and each thread pool (s;
    /// default 0.5, or 0.005 with --quick). The work–precision rows use
    /// 40 % of it.
    #[arg(long)]
    pub min_time_s: Option<f64>,
    /// Trajectories in the landing set (default 64, or 4 with --quick).
    #[arg(long)]
    pub trajectories: Option<usize>,
    /// Thread counts of the trajectory pools, comma-separated; speed-ups
    /// are relative to the first.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 2])]
    pub threads: Vec<usize>,
    /// Seed of the evaluation points, the landing set and the rock draws.
    #[arg(long, default_value_t = 2024)]
    pub seed: u64,
    /// Skip the work–precision sweep on the full landing with bounces.
    #[arg(long)]
    pub no_bouncing_sweep: bool,
    /// Skip the landing-design section.
    #[arg(long)]
    pub no_design: bool,
    /// Skip the landing-safety maps section.
    #[arg(long)]
    pub no_maps: bool,
    /// Also run the γ̃ maps and the surface minimum-speed map once at full
    /// size (about 5 minutes on 2 cores).
    #[arg(long)]
    pub maps_full: bool,
}

impl From<BenchError> for CliError {
    fn from(error: BenchError) -> Self {
        match error {
            BenchError::Scenario(error) => CliError::Scenario(error),
            BenchError::Propagation(error) => CliError::Propagation(error),
            BenchError::Plan(message) => CliError::Argument(message),
            other => CliError::Other(other.to_string()),
        }
    }
}

/// The plan of a run from the arguments.
fn plan(args: &BenchArgs) -> Result<BenchPlan, CliError> {
    let mut plan = if args.quick {
        BenchPlan::quick()
    } else {
        BenchPlan::full()
    };
    if let Some(min_time_s) = args.min_time_s {
        if !(min_time_s.is_finite() && min_time_s >= 0.0) {
            return Err(CliError::Argument(format!(
                "--min-time-s {min_time_s}: expected a finite number of seconds ≥ 0"
            )));
        }
        let durations = Durations::from_measure_s(min_time_s);
        plan.rhs.durations = durations;
        plan.trajectories.durations = durations;
        plan.work_precision.durations = Durations::from_measure_s(0.4 * min_time_s);
    }
    if let Some(count) = args.trajectories {
        if count == 0 {
            return Err(CliError::Argument(
                "--trajectories 0: expected at least 1".into(),
            ));
        }
        plan.trajectories.count = count;
    }
    if args.threads.is_empty() || args.threads.contains(&0) {
        return Err(CliError::Argument(format!(
            "--threads {:?}: expected thread counts ≥ 1",
            args.threads
        )));
    }
    plan.trajectories.threads.clone_from(&args.threads);
    plan.rhs.seed = args.seed;
    plan.trajectories.seed = args.seed;
    plan.work_precision.seed = args.seed;
    plan.work_precision.bouncing = !args.no_bouncing_sweep;
    plan.maps.skip = args.no_maps;
    plan.design.skip = args.no_design;
    plan.maps.full = args.maps_full;
    Ok(plan)
}

/// Run `ground bench`.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    if !machine::is_release_build() {
        eprintln!(
            "\n{}\n{}\n{}\n",
            "!".repeat(78),
            debug_build_warning(),
            "!".repeat(78)
        );
    }
    let scenario = Scenario::load(args.scenario.as_deref())?;
    let plan = plan(&args)?;
    let mut out = Report::new(args.out.as_deref(), "bench", "ground bench", args.force)?;
    let mut progress = |what: &str| {
        eprintln!("bench: {what}");
        let _ = std::io::stderr().flush();
    };
    let report = crate::bench::run(&scenario, &plan, &mut progress)?;
    let markdown = report.to_markdown();
    out.text("bench.md", &markdown)?;
    out.json("bench.json", &report)?;
    let target = out.target().to_path_buf();
    out.commit()?;
    print!("{markdown}");
    if !report.machine.release_build {
        eprintln!("\n{}\n", debug_build_warning());
    }
    println!("files in {} (bench.md, bench.json)", target.display());
    if !report.machine.release_build {
        println!("(debug build: rerun as `{RELEASE_COMMAND}` for representative numbers)");
    }
    Ok(())
}
