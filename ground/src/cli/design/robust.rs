//! `ground design robust`: the robust design from a point design.

use super::*;

pub(super) fn run_robust(args: RobustArgs) -> Result<(), CliError> {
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
