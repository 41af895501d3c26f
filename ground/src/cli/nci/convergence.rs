//! `ground nci convergence`: error against the number of black-box runs for
//! sparse-grid NCI, Latin-hypercube least squares and plain Monte Carlo, on
//! the state at a few probe times.

use super::super::CliError;
use super::super::args::argument;
use super::super::scenario::ScenarioArgs;
use super::trajectory::{
    Bars, LOG_FLOOR, TrajectoryArgs, check_level, check_storage, describe_trajectory, floored,
    study_error, trajectory,
};
use crate::plots::{Curve, Figure, LineOptions, line_plot};
use crate::report::{Align, Report, Table};
use ground_harness::analyses::nci_convergence::{
    self, ConvergenceConfig, ConvergenceRow, ConvergenceStudy, Method, Metric,
};
use ground_harness::analyses::typical_trajectory::{STATE_LEN, StateBlackBox, TypicalTrajectory};
use ground_harness::nci::SparseGrid;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `ground nci convergence`.
#[derive(Debug, clap::Args)]
pub struct ConvergenceArgs {
    /// Scenario (its Dimorphos gravity model sets the uncertain inputs:
    /// the shape for the exact ellipsoid, C20, C22, C40 for harmonics).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The trajectory.
    #[command(flatten)]
    pub trajectory: TrajectoryArgs,
    /// Finest sparse-grid level L (1–5): NCI at levels 1..=L (d = 4: 9, 41,
    /// 137, 401, 1105 nodes), least squares at the same sample counts.
    #[arg(long, default_value_t = 4)]
    pub level: usize,
    /// Monte Carlo reference samples (the truth).
    #[arg(long, default_value_t = 20_000)]
    pub mc_samples: usize,
    /// Largest plain Monte Carlo estimator (sizes 2, 4, 8, … up to it).
    #[arg(long, default_value_t = 2048)]
    pub mc_max_samples: usize,
    /// Independent replicates of each Monte Carlo estimator.
    #[arg(long, default_value_t = 8)]
    pub replicates: usize,
    /// Probe times (h after deployment, comma-separated; each moved to the
    /// nearest output time). Default: the middle of the arc, 1 h after
    /// the nominal touchdown and the end of the window.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub probes_h: Option<Vec<f64>>,
    /// Run seed (reference: seed + 2, Monte Carlo: seed + 3, Latin
    /// hypercube of level l: seed + 10 + l).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (default out/nci-convergence).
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

/// Output-time indices of the probes: the given times (h), or the middle
/// of the arc, 1 h after the nominal touchdown (if inside the window) and
/// the end of the window.
fn probe_indices(
    trajectory: &TypicalTrajectory,
    probes_h: Option<&[f64]>,
) -> Result<Vec<usize>, CliError> {
    let times = trajectory.output_times_h();
    let last = times.len().saturating_sub(1);
    let window = times.last().copied().unwrap_or(0.0);
    let nearest = |t: f64| {
        times
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
            .map_or(0, |(i, _)| i)
    };
    let mut indices = match probes_h {
        Some(list) => {
            let mut indices = Vec::new();
            for &t in list {
                if !(t.is_finite() && t > 0.0 && t <= window + 1e-9) {
                    return Err(argument(
                        "--probes-h",
                        t,
                        &format!("times in (0, {window}] h (the window)"),
                    ));
                }
                indices.push(nearest(t));
            }
            indices
        }
        None => {
            let arc = trajectory.setup().arc_h;
            let touchdown = trajectory
                .nominal_impact_times_h()
                .first()
                .copied()
                .unwrap_or(arc);
            let mut indices = vec![nearest(0.5 * arc)];
            if touchdown + 1.0 < window {
                indices.push(nearest(touchdown + 1.0));
            }
            indices.push(last);
            indices
        }
    };
    let mut seen = std::collections::HashSet::new();
    indices.retain(|i| seen.insert(*i));
    if indices.is_empty() {
        return Err(argument("--probes-h", "[]", "at least one time"));
    }
    Ok(indices)
}

/// Run `ground nci convergence`.
pub fn run(args: &ConvergenceArgs) -> Result<(), CliError> {
    let started = Instant::now();
    check_level(args.level, 1)?;
    if args.mc_samples < 2 {
        return Err(argument(
            "--mc-samples",
            args.mc_samples,
            "at least 2 reference samples",
        ));
    }
    if args.mc_max_samples < 2 {
        return Err(argument(
            "--mc-max-samples",
            args.mc_max_samples,
            "at least 2 samples",
        ));
    }
    if args.replicates == 0 {
        return Err(argument("--replicates", 0, "at least 1 replicate"));
    }
    let (scenario, trajectory) = trajectory(&args.scenario, &args.trajectory)?;
    let probes = probe_indices(&trajectory, args.probes_h.as_deref())?;
    let outputs = STATE_LEN * probes.len();
    check_storage("--mc-samples", args.mc_samples, outputs)?;
    check_storage(
        "--mc-max-samples",
        args.mc_max_samples.saturating_mul(args.replicates),
        outputs,
    )?;
    let grid_nodes = SparseGrid::new(trajectory.inputs().len(), args.level)
        .map(|g| g.len())
        .unwrap_or(0);
    let mut report = Report::new(
        args.out.as_deref(),
        "nci-convergence",
        "ground nci convergence",
        args.force,
    )?;
    let bars = Bars::new(args.quiet);
    let config = ConvergenceConfig {
        probes,
        max_level: args.level,
        reference_samples: args.mc_samples,
        mc_max_samples: args.mc_max_samples,
        mc_replicates: args.replicates,
        seed: args.seed,
    };
    let study =
        nci_convergence::run(&trajectory, trajectory.units(), config, &bars).map_err(study_error);
    bars.finish();
    let study = study?;
    write_convergence_csv(&mut report, &study)?;
    plot_convergence(&mut report, &study)?;
    let figures = report.figures();
    let elapsed = started.elapsed().as_secs_f64();
    let summary = convergence_summary(
        &scenario,
        &trajectory,
        &study,
        grid_nodes,
        &figures,
        elapsed,
    );
    report.finish(&summary)
}

fn write_convergence_csv(report: &mut Report, study: &ConvergenceStudy) -> Result<(), CliError> {
    let header = [
        "method",
        "probe_t_h",
        "samples",
        "level",
        "total_degree",
        "terms",
        "mean_position_error_m",
        "mean_velocity_error_cm_s",
        "rmse_position_m",
        "rmse_velocity_cm_s",
        "mc_expected_mean_position_error_m",
        "mc_equivalent_samples",
        "reference_standard_error_m",
        "rounding_floor_m",
    ];
    let optional = |v: Option<usize>| v.map_or_else(String::new, |v| v.to_string());
    let optional_f = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.6e}"));
    let rows = study.rows.iter().map(|row| {
        let probe = &study.probes[row.probe];
        [
            row.method.as_str().to_string(),
            format!("{:.6}", probe.t_h),
            row.samples.to_string(),
            optional(row.level),
            optional(row.total_degree),
            optional(row.terms),
            format!("{:.6e}", row.mean_position_error_m),
            format!("{:.6e}", row.mean_velocity_error_cm_s),
            optional_f(row.rmse_position_m),
            optional_f(row.rmse_velocity_cm_s),
            format!("{:.6e}", probe.expected_mc_error_m(row.samples)),
            format!(
                "{:.6e}",
                probe.mc_equivalent_samples(row.mean_position_error_m)
            ),
            format!("{:.6e}", probe.standard_error_m),
            format!("{:.6e}", probe.rounding_floor_m),
        ]
    });
    report.csv("convergence.csv", header, rows)?;
    Ok(())
}

/// File name of the plot of probe `p`.
fn convergence_plot_name(study: &ConvergenceStudy, p: usize) -> String {
    let last = study.probes.len().saturating_sub(1);
    if p == last {
        "convergence.png".into()
    } else {
        format!("convergence_t{:.2}h.png", study.probes[p].t_h)
    }
}

fn plot_convergence(report: &mut Report, study: &ConvergenceStudy) -> Result<(), CliError> {
    for (p, probe) in study.probes.iter().enumerate() {
        let series_of = |method: Method, label: &str, rmse: bool| -> Curve {
            let rows: Vec<&ConvergenceRow> = study.series(method, p);
            Curve {
                label: label.into(),
                points: floored(rows.iter().filter_map(|r| {
                    let y = if rmse {
                        r.rmse_position_m?
                    } else {
                        r.mean_position_error_m
                    };
                    Some((r.samples as f64, y))
                })),
            }
        };
        // Reference lines run to the reference's own size, which also
        // keeps the measured curves clear of the legend.
        let reach = study
            .rows
            .iter()
            .map(|r| r.samples)
            .chain([study.config.reference_samples])
            .max()
            .unwrap_or(2)
            .max(2);
        let line = |label: String, value: &dyn Fn(usize) -> f64| Curve {
            label,
            points: floored([1usize, reach].iter().map(|&n| (n as f64, value(n)))),
        };
        let mut series = vec![
            series_of(Method::SparseGrid, "NCI: mean error", false),
            series_of(Method::LatinHypercube, "LHS: mean error", false),
            series_of(
                Method::MonteCarlo,
                &format!("MC: mean error (RMS of {})", study.config.mc_replicates),
                false,
            ),
            series_of(Method::SparseGrid, "NCI: RMSE", true),
            series_of(Method::LatinHypercube, "LHS: RMSE", true),
            line("MC expected σ/√N".into(), &|n| {
                probe.expected_mc_error_m(n)
            }),
            line("reference std. error".into(), &|_| probe.standard_error_m),
        ];
        let smallest = study
            .rows
            .iter()
            .filter(|r| r.probe == p)
            .flat_map(|r| [Some(r.mean_position_error_m), r.rmse_position_m])
            .flatten()
            .fold(f64::INFINITY, f64::min);
        if smallest < 1e3 * probe.rounding_floor_m {
            series.push(line("rounding (100 ε |r|)".into(), &|_| {
                probe.rounding_floor_m
            }));
        }
        let name = convergence_plot_name(study, p);
        report.figure(&name, |path| {
            line_plot(
                &Figure::new(
                    path,
                    format!(
                        "Position at t = {:.2} h: error against a Monte Carlo reference",
                        probe.t_h
                    ),
                )
                .with_size(1400, 900),
                "black-box runs N",
                "position error (m)",
                &series,
                &LineOptions {
                    log_x: true,
                    log_y: true,
                    markers: Vec::new(),
                },
            )
        })?;
    }
    Ok(())
}

fn convergence_summary(
    scenario: &str,
    trajectory: &TypicalTrajectory,
    study: &ConvergenceStudy,
    grid_nodes: usize,
    figures: &[String],
    elapsed_s: f64,
) -> String {
    let mut text = String::new();
    let config = &study.config;
    let _ = writeln!(text, "# ground nci convergence\n");
    describe_trajectory(&mut text, scenario, trajectory);
    let lhs_runs: usize = study
        .rows
        .iter()
        .filter(|r| r.method == Method::LatinHypercube && r.probe == 0)
        .map(|r| r.samples)
        .sum();
    let _ = writeln!(
        text,
        "- NCI levels 1..={} (nested grids, {} runs); LHS least squares at the same sizes ({} runs); \
         Monte Carlo estimators up to {} samples × {} replicates; reference {} samples; seed {}; \
         wall time {:.1} s",
        config.max_level,
        grid_nodes,
        lhs_runs,
        config.mc_max_samples,
        config.mc_replicates,
        config.reference_samples,
        config.seed,
        elapsed_s
    );
    let _ = writeln!(
        text,
        "\nOutput: the state at each probe time. Mean error = |estimated mean position − reference mean| (m): \
         NCI and LHS from the surrogate's closed-form mean, Monte Carlo from the N-sample mean (RMS over the \
         replicates; expected σ/√N). RMSE = RMS over the reference samples of |surrogate position − true position| (m); \
         a surrogate's mean error is at most its RMSE. Reference mean = Monte Carlo mean with the finest NCI surrogate \
         as control variate (unbiased, standard error RMS(y − s_L)/√N_ref); mean errors below about twice that \
         are not resolved and are left out of the slopes.\n"
    );
    for (p, probe) in study.probes.iter().enumerate() {
        let _ = writeln!(
            text,
            "## t = {:.2} h\n\nσ (RMS distance from the mean) = {:.3e} m, {:.3e} cm/s; standard error of the reference mean \
             {:.2e} m (control variate; plain Monte Carlo {:.2e} m; the two means differ by {:.2e} m); rounding floor {:.1e} m\n",
            probe.t_h,
            probe.position_spread_m,
            probe.velocity_spread_cm_s,
            probe.standard_error_m,
            probe.plain_standard_error_m,
            probe.plain_minus_reference_m,
            probe.rounding_floor_m
        );
        let mut table = Table::new(&[
            ("method", Align::Left),
            ("N", Align::Right),
            ("level / degree", Align::Right),
            ("mean error (m)", Align::Right),
            ("RMSE (m)", Align::Right),
            ("MC expected σ/√N (m)", Align::Right),
            ("MC runs for the same mean error", Align::Right),
        ]);
        for row in study.rows.iter().filter(|r| r.probe == p) {
            let shown = match row.method {
                Method::SparseGrid => row.level.map(|l| format!("L{l}")),
                Method::LatinHypercube => row.total_degree.map(|q| format!("p{q}")),
                Method::MonteCarlo => None,
            }
            .unwrap_or_default();
            let equivalent = if row.method == Method::MonteCarlo {
                "–".into()
            } else if row.mean_position_error_m <= probe.resolved_mean_error_m() {
                format!(
                    "> {:.1e} (unresolved)",
                    probe.mc_equivalent_samples(probe.resolved_mean_error_m())
                )
            } else {
                format!(
                    "{:.1e}",
                    probe.mc_equivalent_samples(row.mean_position_error_m)
                )
            };
            table.row([
                row.method.label().to_string(),
                row.samples.to_string(),
                shown,
                format!("{:.2e}", row.mean_position_error_m),
                row.rmse_position_m
                    .map_or_else(|| "–".into(), |v| format!("{v:.2e}")),
                format!("{:.2e}", probe.expected_mc_error_m(row.samples)),
                equivalent,
            ]);
        }
        let _ = write!(text, "{table}");
        let slope = |method, metric| {
            study
                .slope(method, p, metric)
                .map_or_else(|| "–".into(), |s| format!("{s:.2}"))
        };
        let _ = writeln!(
            text,
            "\nlog–log slopes (error ∝ N^slope, resolved errors only): mean error NCI {}, LHS {}, MC {} (expected −0.5); RMSE NCI {}, LHS {}\n",
            slope(Method::SparseGrid, Metric::MeanPosition),
            slope(Method::LatinHypercube, Metric::MeanPosition),
            slope(Method::MonteCarlo, Metric::MeanPosition),
            slope(Method::SparseGrid, Metric::RmsePosition),
            slope(Method::LatinHypercube, Metric::RmsePosition),
        );
    }
    let _ = writeln!(
        text,
        "Plots: NCI = sparse-grid NCI, LHS = Latin-hypercube least squares, MC = plain Monte Carlo; reference std. error = standard error \
         of the reference mean; errors below {LOG_FLOOR:e} are drawn at {LOG_FLOOR:e}. Files: convergence.csv, {}, summary.md",
        figures.join(", ")
    );
    text
}
