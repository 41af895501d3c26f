//! `ground propagate`: one trajectory, from an initial state or from a
//! landing condition, to its outcome; writes the trajectory (CSV, SI), the
//! event log (every bounce), a Markdown summary and PNG projections.

use super::CliError;
use super::args::{ContactArgs, LandingArgs, StateArg, argument, check_flag, propagator, ranges};
use super::figures::{body_outlines, position_m};
use super::scenario::ScenarioArgs;
use crate::plots::{Figure, scatter_projections};
use crate::report::{Align, Report, Table, list};
use ground_harness::contact::Outcome;
use ground_harness::propagation::{Propagator, Request, Start, Trajectory};
use ground_harness::units::Units;
use std::path::PathBuf;

/// Most rows `trajectory.csv` may get (about 100 MB).
const MAX_TRAJECTORY_ROWS: f64 = 1e6;

/// Arguments of `ground propagate`.
#[derive(Debug, clap::Args)]
pub struct PropagateArgs {
    /// Scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Synodic start state.
    #[command(flatten)]
    pub state: StateArg,
    /// Landing condition (used unless --state is given): the first bounce
    /// is applied at t = 0.
    #[command(flatten)]
    pub landing: LandingArgs,
    /// Contact overrides.
    #[command(flatten)]
    pub contact: ContactArgs,
    /// Duration (h); default: the scenario's final time.
    #[arg(long, allow_negative_numbers = true)]
    pub hours: Option<f64>,
    /// Integrate backwards in time (no bouncing: a touchdown ends the run).
    #[arg(long)]
    pub backward: bool,
    /// Trajectory output interval (s).
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub sample_interval_s: f64,
    /// Seed of the rock draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (default out/propagate).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
}

/// Run `ground propagate`.
pub fn run(args: PropagateArgs) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    let propagator = propagator(&scenario, &args.contact)?;
    let units = *propagator.units();
    let hours = check_flag(
        "--hours",
        args.hours.unwrap_or(scenario.outcome.final_time_h),
        ranges::DURATION_H,
    )?;
    let interval_s = check_flag(
        "--sample-interval-s",
        args.sample_interval_s,
        ranges::SAMPLE_INTERVAL_S,
    )?;
    let rows = hours * 3600.0 / interval_s;
    if rows > MAX_TRAJECTORY_ROWS {
        return Err(argument(
            "--sample-interval-s",
            interval_s,
            &format!(
                "a longer interval: {hours} h every {interval_s} s is {rows:.0} rows of trajectory.csv, \
                 more than {MAX_TRAJECTORY_ROWS:.0}"
            ),
        ));
    }
    let span = units.time_from_h(hours) * if args.backward { -1.0 } else { 1.0 };
    let start = match args.state.state()? {
        Some(state_si) => {
            let r = units.position_from_m([state_si[0], state_si[1], state_si[2]]);
            let v = units.velocity_from_m_s([state_si[3], state_si[4], state_si[5]]);
            Start::State {
                t0: 0.0,
                state: [r[0], r[1], r[2], v[0], v[1], v[2]],
            }
        }
        None => Start::Landing {
            t0: 0.0,
            condition: args.landing.condition()?,
        },
    };
    let request = Request {
        start,
        span,
        impacts: if args.backward {
            ground_harness::propagation::ImpactMode::Stop
        } else {
            ground_harness::propagation::ImpactMode::Bounce
        },
        stop_at_deployment_distance: args.backward,
        sample_interval: Some(units.time_from_s(interval_s)),
        run_seed: args.seed,
        sample_index: 0,
    };
    if args.backward && matches!(start, Start::Landing { .. }) {
        return Err(CliError::Argument(
            "--backward needs --state (the touchdown state to integrate back from)".into(),
        ));
    }
    let trajectory = propagator.propagate(&request)?;
    let mut report = Report::new(
        args.out.as_deref(),
        "propagate",
        "ground propagate",
        args.force,
    )?;
    write_trajectory(&mut report, &propagator, &trajectory)?;
    write_events(&mut report, &units, &trajectory)?;
    plot(&mut report, &propagator, &trajectory)?;
    let summary = summary(
        &scenario.source.label(),
        &args,
        &units,
        &trajectory,
        report.files(),
    );
    report.finish(&summary)
}

fn write_trajectory(
    report: &mut Report,
    propagator: &Propagator,
    trajectory: &Trajectory,
) -> Result<(), CliError> {
    let units = propagator.units();
    let header = [
        "t_h",
        "x_m",
        "y_m",
        "z_m",
        "vx_m_s",
        "vy_m_s",
        "vz_m_s",
        "distance_from_dimorphos_m",
    ];
    let rows = trajectory.samples.iter().map(|sample| {
        let s = sample.state;
        let r = units.position_to_m([s[0], s[1], s[2]]);
        let v = units.velocity_to_m_s([s[3], s[4], s[5]]);
        let d = position_m(propagator, [s[0], s[1], s[2]], true);
        let distance = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [
            units.time_to_h(sample.t),
            r[0],
            r[1],
            r[2],
            v[0],
            v[1],
            v[2],
            distance,
        ]
        .map(|v| format!("{v:.9e}"))
    });
    report.csv("trajectory.csv", header, rows)?;
    Ok(())
}

fn write_events(
    report: &mut Report,
    units: &Units,
    trajectory: &Trajectory,
) -> Result<(), CliError> {
    let header = [
        "bounce",
        "t_h",
        "latitude_deg",
        "longitude_deg",
        "speed_cm_s",
        "impact_angle_deg",
        "normal_speed_before_mm_s",
        "normal_speed_after_mm_s",
        "restitution",
        "rock_tilt_deg",
        "ground_rebound",
    ];
    let rows = trajectory.impacts.iter().map(|impact| {
        [
            (impact.impact_index + 1).to_string(),
            format!("{:.9}", units.time_to_h(impact.time)),
            format!("{:.6}", impact.site.latitude_deg()),
            format!("{:.6}", impact.site.longitude_deg()),
            format!("{:.6}", units.speed_to_cm_s(impact.speed_before)),
            format!("{:.6}", impact.impact_angle_deg()),
            format!("{:.6}", units.speed_to_mm_s(impact.normal_speed_before)),
            format!("{:.6}", units.speed_to_mm_s(impact.normal_speed_after)),
            format!("{}", impact.restitution),
            format!("{:.6}", impact.perturbation_tilt_deg()),
            impact.ground_rebound.to_string(),
        ]
    });
    report.csv("events.csv", header, rows)?;
    Ok(())
}

fn plot(
    report: &mut Report,
    propagator: &Propagator,
    trajectory: &Trajectory,
) -> Result<(), CliError> {
    for (name, title, centred) in [
        (
            "trajectory_system.png",
            "Trajectory, synodic frame, origin at the barycentre",
            false,
        ),
        (
            "trajectory_dimorphos.png",
            "Trajectory, synodic frame, origin at Dimorphos",
            true,
        ),
    ] {
        let track: Vec<[f64; 3]> = trajectory
            .samples
            .iter()
            .map(|s| position_m(propagator, [s.state[0], s.state[1], s.state[2]], centred))
            .collect();
        let impacts: Vec<[f64; 3]> = trajectory
            .impacts
            .iter()
            .map(|i| {
                let c = propagator.dynamics().secondary_position();
                position_m(
                    propagator,
                    [
                        i.position[0] + c[0],
                        i.position[1] + c[1],
                        i.position[2] + c[2],
                    ],
                    centred,
                )
            })
            .collect();
        let mut bodies = body_outlines(propagator, trajectory.end_time, centred);
        if centred {
            // Zoomed on Dimorphos: Didymos is off the panels.
            bodies.retain(|b| b.label == "Dimorphos");
        }
        report.figure(name, |path| {
            scatter_projections(
                &Figure::new(path, title).with_size(1800, 640),
                &impacts,
                &[track],
                &bodies,
            )
        })?;
    }
    Ok(())
}

fn summary(
    scenario: &str,
    args: &PropagateArgs,
    units: &Units,
    trajectory: &Trajectory,
    files: &[String],
) -> String {
    use std::fmt::Write;
    let mut text = String::new();
    let _ = writeln!(text, "# ground propagate\n");
    let _ = writeln!(text, "- scenario: {scenario}");
    match &args.state.values {
        Some(s) => {
            let _ = writeln!(text, "- start: state {s:?} (m, m/s, synodic)");
        }
        None => {
            let l = args.landing;
            let _ = writeln!(
                text,
                "- start: touchdown at latitude {}°, longitude {}°, {} cm/s, impact angle {}°, azimuth {}°",
                l.latitude_deg, l.longitude_deg, l.speed_cm_s, l.impact_angle_deg, l.azimuth_deg
            );
        }
    }
    let _ = writeln!(
        text,
        "- outcome: **{}** at t = {:.4} h after {} bounce(s)",
        trajectory.outcome.kind().as_str(),
        units.time_to_h(trajectory.outcome.time()),
        trajectory.outcome.bounces()
    );
    match trajectory.outcome {
        Outcome::Settled { site, .. } => {
            let _ = writeln!(
                text,
                "- resting site: latitude {:.3}°, longitude {:.3}°",
                site.coordinates.latitude_deg(),
                site.coordinates.longitude_deg()
            );
        }
        Outcome::CrashedOnPrimary { speed, .. } => {
            let _ = writeln!(
                text,
                "- impact speed on Didymos: {:.2} cm/s",
                units.speed_to_cm_s(speed)
            );
        }
        Outcome::Escaped {
            distance_from_barycentre,
            ..
        } => {
            let _ = writeln!(
                text,
                "- escape radius crossed at {:.0} m",
                units.length_to_m(distance_from_barycentre)
            );
        }
        _ => {}
    }
    let s = trajectory.statistics;
    let _ = writeln!(
        text,
        "- integrator: {} accepted / {} rejected steps, {} derivative evaluations",
        s.accepted_steps, s.rejected_steps, s.function_evaluations
    );
    if !trajectory.impacts.is_empty() {
        let mut table = Table::new(&[
            ("bounce", Align::Right),
            ("t (h)", Align::Right),
            ("latitude (deg)", Align::Right),
            ("longitude (deg)", Align::Right),
            ("speed (cm/s)", Align::Right),
            ("impact angle (deg)", Align::Right),
        ]);
        for impact in &trajectory.impacts {
            table.row([
                (impact.impact_index + 1).to_string(),
                format!("{:.4}", units.time_to_h(impact.time)),
                format!("{:.2}", impact.site.latitude_deg()),
                format!("{:.2}", impact.site.longitude_deg()),
                format!("{:.3}", units.speed_to_cm_s(impact.speed_before)),
                format!("{:.1}", impact.impact_angle_deg()),
            ]);
        }
        let _ = write!(text, "\n{table}");
    }
    let _ = writeln!(text, "\nfiles: {}", list(files));
    text
}
