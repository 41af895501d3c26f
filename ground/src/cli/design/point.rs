//! `ground design point`: the point design by backward shooting from the
//! target.

use super::*;

pub(super) fn run_point(args: PointArgs) -> Result<(), CliError> {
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
