//! `ground nci accuracy`: RMSE and max error of the state along the
//! typical trajectory, sparse-grid NCI and Latin-hypercube least squares
//! against Monte Carlo.

use super::super::CliError;
use super::super::args::argument;
use super::super::scenario::ScenarioArgs;
use super::trajectory::{
    Bars, LOG_FLOOR, TrajectoryArgs, check_level, check_storage, describe_trajectory, floored,
    study_error, touchdown_markers, trajectory,
};
use crate::plots::{Curve, Figure, LineOptions, VerticalMarker, line_plot};
use crate::report::{Align, Report, Table};
use ground_harness::analyses::nci_accuracy::{
    self, AccuracyConfig, AccuracyRow, AccuracyStudy, ErrorStatistics,
};
use ground_harness::analyses::typical_trajectory::{STATE_LEN, StateBlackBox, TypicalTrajectory};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `ground nci accuracy`.
#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// Scenario (its Dimorphos gravity model sets the uncertain inputs:
    /// the shape for the exact ellipsoid, C20, C22, C40 for harmonics).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The trajectory.
    #[command(flatten)]
    pub trajectory: TrajectoryArgs,
    /// Sparse-grid level (0–5; d = 4 gives 1, 9, 41, 137, 401, 1105
    /// nodes); the Latin hypercube gets as many points.
    #[arg(long, default_value_t = 3)]
    pub level: usize,
    /// Monte Carlo samples (the truth the surrogates are compared with).
    #[arg(long, default_value_t = 1000)]
    pub mc_samples: usize,
    /// Run seed (Latin hypercube: seed, Monte Carlo: seed + 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (default out/nci-accuracy).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Run `ground nci accuracy`.
pub fn run(args: &AccuracyArgs) -> Result<(), CliError> {
    let started = Instant::now();
    check_level(args.level, 0)?;
    if args.mc_samples == 0 {
        return Err(argument("--mc-samples", 0, "at least 1 Monte Carlo sample"));
    }
    let (scenario, trajectory) = trajectory(&args.scenario, &args.trajectory)?;
    let outputs = STATE_LEN * trajectory.output_times().len();
    check_storage("--mc-samples", args.mc_samples, outputs)?;
    let mut report = Report::new(
        args.out.as_deref(),
        "nci-accuracy",
        "ground nci accuracy",
        args.force,
    )?;
    let bars = Bars::new(args.quiet);
    let config = AccuracyConfig {
        level: args.level,
        mc_samples: args.mc_samples,
        seed: args.seed,
    };
    let study =
        nci_accuracy::run(&trajectory, trajectory.units(), config, &bars).map_err(study_error);
    bars.finish();
    let study = study?;
    let outcomes = trajectory
        .outcome_counts(&study.mc_points)
        .map_err(study_error)?;

    write_accuracy_csv(&mut report, &study)?;
    let markers = touchdown_markers(&trajectory);
    plot_accuracy(&mut report, &study, &markers)?;
    let elapsed = started.elapsed().as_secs_f64();
    let summary = accuracy_summary(&scenario, &trajectory, &study, &outcomes, elapsed);
    report.finish(&summary)
}

fn write_accuracy_csv(report: &mut Report, study: &AccuracyStudy) -> Result<(), CliError> {
    let mut header = vec!["t_h".to_string()];
    for method in ["nci", "lhs"] {
        for column in [
            "position_rmse_m",
            "position_max_m",
            "velocity_rmse_cm_s",
            "velocity_max_cm_s",
            "state_rmse_dimensionless",
            "state_max_dimensionless",
        ] {
            header.push(format!("{method}_{column}"));
        }
    }
    header.push("mc_position_spread_m".into());
    header.push("mc_velocity_spread_cm_s".into());
    let stats = |s: &ErrorStatistics| {
        [
            s.position_rmse_m,
            s.position_max_m,
            s.velocity_rmse_cm_s,
            s.velocity_max_cm_s,
            s.state_rmse,
            s.state_max,
        ]
    };
    let rows = study.rows.iter().map(|row| {
        let mut record = vec![format!("{:.6}", row.t_h)];
        record.extend(
            stats(&row.nci)
                .iter()
                .chain(&stats(&row.lhs))
                .chain(&[row.mc_position_spread_m, row.mc_velocity_spread_cm_s])
                .map(|v| format!("{v:.6e}")),
        );
        record
    });
    report.csv("accuracy.csv", &header, rows)?;
    Ok(())
}

/// One accuracy figure: which quantity it draws.
struct Panel {
    file: &'static str,
    y_label: &'static str,
    title: &'static str,
    rmse: fn(&ErrorStatistics) -> f64,
    max: fn(&ErrorStatistics) -> f64,
    spread: fn(&AccuracyRow) -> f64,
}

fn plot_accuracy(
    report: &mut Report,
    study: &AccuracyStudy,
    markers: &[VerticalMarker],
) -> Result<(), CliError> {
    let n = study.grid_nodes;
    let options = LineOptions {
        log_x: false,
        log_y: true,
        markers: markers.to_vec(),
    };
    let panels = [
        Panel {
            file: "accuracy.png",
            y_label: "position error (m)",
            title: "Position error of the surrogates against Monte Carlo (vertical lines: nominal impacts)",
            rmse: |s| s.position_rmse_m,
            max: |s| s.position_max_m,
            spread: |r| r.mc_position_spread_m,
        },
        Panel {
            file: "accuracy_velocity.png",
            y_label: "velocity error (cm/s)",
            title: "Velocity error of the surrogates against Monte Carlo (vertical lines: nominal impacts)",
            rmse: |s| s.velocity_rmse_cm_s,
            max: |s| s.velocity_max_cm_s,
            spread: |r| r.mc_velocity_spread_cm_s,
        },
    ];
    for Panel {
        file: name,
        y_label,
        title,
        rmse,
        max,
        spread,
    } in panels
    {
        let curve = |label: String, value: &dyn Fn(&AccuracyRow) -> f64| Curve {
            label,
            points: floored(study.rows.iter().map(|r| (r.t_h, value(r)))),
        };
        let series = [
            curve(
                format!("NCI L{} ({n} runs): RMSE", study.config.level),
                &|r| rmse(&r.nci),
            ),
            curve("NCI: max".into(), &|r| max(&r.nci)),
            curve(
                format!("LHS p{} ({n} runs): RMSE", study.lhs_degree),
                &|r| rmse(&r.lhs),
            ),
            curve("LHS: max".into(), &|r| max(&r.lhs)),
            curve(
                format!("MC spread ({} samples)", study.config.mc_samples),
                &|r| spread(r),
            ),
        ];
        report.figure(name, |path| {
            line_plot(
                &Figure::new(path, title).with_size(1400, 800),
                "time after deployment (h)",
                y_label,
                &series,
                &options,
            )
        })?;
    }
    Ok(())
}

fn accuracy_summary(
    scenario: &str,
    trajectory: &TypicalTrajectory,
    study: &AccuracyStudy,
    outcomes: &std::collections::BTreeMap<&'static str, usize>,
    elapsed_s: f64,
) -> String {
    let mut text = String::new();
    let config = study.config;
    let _ = writeln!(text, "# ground nci accuracy\n");
    describe_trajectory(&mut text, scenario, trajectory);
    let _ = writeln!(
        text,
        "- NCI: level {} sparse grid, {} nodes, {} terms; LHS least squares: {} Latin-hypercube points, total degree {} ({} terms); Monte Carlo truth: {} samples; seed {}",
        config.level,
        study.grid_nodes,
        study.nci_terms,
        study.grid_nodes,
        study.lhs_degree,
        study.lhs_terms,
        config.mc_samples,
        config.seed
    );
    let _ = writeln!(
        text,
        "- Monte Carlo outcomes at the end of the window: {}",
        outcomes
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        text,
        "- black-box runs: {} (grid) + {} (hypercube) + {} (Monte Carlo); wall time {:.1} s",
        study.grid_nodes, study.grid_nodes, config.mc_samples, elapsed_s
    );
    let _ = writeln!(
        text,
        "\nError at time t: |x_surrogate(ξ_j, t) − x(ξ_j, t)| over the Monte Carlo samples ξ_j, \
         RMSE and max; position in m, velocity in cm/s (accuracy.csv also has the 6-D dimensionless \
         state norm). MC spread: RMS distance of the samples from their mean.\n"
    );
    let mut table = Table::new(&[
        ("t (h)", Align::Right),
        ("NCI RMSE (m)", Align::Right),
        ("NCI max (m)", Align::Right),
        ("LHS RMSE (m)", Align::Right),
        ("LHS max (m)", Align::Right),
        ("MC spread (m)", Align::Right),
        ("NCI RMSE (cm/s)", Align::Right),
        ("LHS RMSE (cm/s)", Align::Right),
    ]);
    let window = trajectory.setup().window_h;
    let step = (window / 8.0).max(0.25);
    let mut next = step;
    for (i, row) in study.rows.iter().enumerate() {
        let last = i + 1 == study.rows.len();
        if row.t_h + 1e-9 < next && !last {
            continue;
        }
        next = row.t_h + step;
        table.row([
            format!("{:.2}", row.t_h),
            format!("{:.2e}", row.nci.position_rmse_m),
            format!("{:.2e}", row.nci.position_max_m),
            format!("{:.2e}", row.lhs.position_rmse_m),
            format!("{:.2e}", row.lhs.position_max_m),
            format!("{:.2e}", row.mc_position_spread_m),
            format!("{:.2e}", row.nci.velocity_rmse_cm_s),
            format!("{:.2e}", row.lhs.velocity_rmse_cm_s),
        ]);
    }
    let _ = write!(text, "{table}");
    let impacts = trajectory.nominal_impact_times_h();
    let t1 = impacts.first().copied().unwrap_or(f64::INFINITY);
    let t2 = impacts.get(1).copied().unwrap_or(f64::INFINITY);
    let phases = [
        ("ballistic arc", 0.0, 0.9 * t1),
        ("around the first touchdown", 0.9 * t1, 1.1 * t1),
        ("first hop", 1.1 * t1, 0.9 * t2),
        ("later bounces", 0.9 * t2, f64::INFINITY),
    ];
    let _ = writeln!(
        text,
        "\nLargest position RMSE by phase of the nominal run (first impacts at {t1:.3} h and {t2:.3} h):\n"
    );
    let mut phases_table = Table::new(&[
        ("phase", Align::Left),
        ("t (h)", Align::Left),
        ("NCI (m)", Align::Right),
        ("LHS (m)", Align::Right),
        ("MC spread (m)", Align::Right),
    ]);
    for (name, from, to) in phases {
        let rows: Vec<_> = study
            .rows
            .iter()
            .filter(|r| r.t_h >= from && r.t_h < to)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let worst =
            |pick: fn(&AccuracyRow) -> f64| rows.iter().map(|r| pick(r)).fold(0.0f64, f64::max);
        phases_table.row([
            name.to_string(),
            format!(
                "{:.2}–{:.2}",
                rows.first().map_or(0.0, |r| r.t_h),
                rows.last().map_or(0.0, |r| r.t_h)
            ),
            format!("{:.2e}", worst(|r| r.nci.position_rmse_m)),
            format!("{:.2e}", worst(|r| r.lhs.position_rmse_m)),
            format!("{:.2e}", worst(|r| r.mc_position_spread_m)),
        ]);
    }
    let _ = write!(text, "{phases_table}");
    let _ = writeln!(
        text,
        "\nPlots: NCI L = sparse-grid level, LHS p = total degree of the least-squares basis; vertical lines = impacts of the nominal run \
         (numbered after the first touchdown, crowded ones left out); errors below {LOG_FLOOR:e} are drawn at {LOG_FLOOR:e}. \
         Files: accuracy.csv, accuracy.png (position), accuracy_velocity.png (velocity), summary.md"
    );
    text
}
