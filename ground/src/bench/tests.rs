//! Benchmark machinery at tiny sizes: every section is produced, the
//! landing set and the evaluation points are deterministic and where they
//! should be, the timing loop counts what it runs. No timing is asserted:
//! performance numbers live in `ground bench`, never in tests.

use super::timing::measure;
use super::*;
use ground_harness::scenario::Scenario;
use std::time::Duration;

fn default_scenario() -> Scenario {
    Scenario::builtin(Scenario::DEFAULT_NAME).unwrap()
}

#[test]
fn the_timing_loop_counts_every_measured_batch_and_skips_a_zero_warm_up() {
    // Reference: the documented contract of `measure` (a zero warm-up runs
    // no batch, a zero measurement runs exactly one).
    let mut calls = 0;
    let timing = measure(
        Durations {
            warm_up: Duration::ZERO,
            measure: Duration::ZERO,
        },
        || {
            calls += 1;
            7
        },
    );
    assert_eq!(calls, 1);
    assert_eq!(timing.batches, 1);
    assert_eq!(timing.operations, 7);

    let mut calls = 0;
    let timing = measure(
        Durations {
            warm_up: Duration::from_nanos(1),
            measure: Duration::ZERO,
        },
        || {
            calls += 1;
            3
        },
    );
    // At least one warm-up batch besides the measured ones.
    assert!(
        calls > timing.batches,
        "{calls} calls, {} measured",
        timing.batches
    );
    assert_eq!(timing.operations, 3 * timing.batches);
}

#[test]
fn the_landing_set_is_seeded_per_sample_and_inside_its_ranges() {
    let scenario = default_scenario();
    let plan = TrajectoryPlan {
        count: 32,
        ..TrajectoryPlan::quick()
    };
    let set = trajectories::landing_set(&scenario, &plan).unwrap();
    assert_eq!(set, trajectories::landing_set(&scenario, &plan).unwrap());
    // Keyed per sample: a smaller set is a prefix of a larger one.
    let small = trajectories::landing_set(&scenario, &TrajectoryPlan::quick()).unwrap();
    assert_eq!(small[..], set[..small.len()]);
    let restitution = trajectories::restitution_range(&scenario).unwrap();
    for sample in &set {
        let c = sample.condition;
        assert_eq!((c.latitude_deg, c.longitude_deg), (0.0, 90.0));
        assert!((0.02..=0.10).contains(&c.speed_m_s), "{c:?}");
        assert!((0.0..=60.0).contains(&c.impact_angle_deg), "{c:?}");
        assert!((0.0..=360.0).contains(&c.azimuth_deg), "{c:?}");
        assert!((restitution[0]..=restitution[1]).contains(&sample.restitution));
    }
}

#[test]
fn evaluation_points_lie_outside_both_bodies_and_near_dimorphos_where_asked() {
    let scenario = default_scenario();
    let system = scenario.system().unwrap();
    let points = rhs::evaluation_points(&system, 64, 7);
    assert_eq!(points, rhs::evaluation_points(&system, 64, 7));
    let dynamics = &system.dynamics;
    let ellipsoid_function = |axes: [f64; 3], r: [f64; 3]| {
        (0..3)
            .map(|k| r[k] * r[k] / (axes[k] * axes[k]))
            .sum::<f64>()
    };
    let dimorphos_radius_m = system.units.length_to_m(system.dimorphos_semi_axes[0]);
    for (index, point) in points.iter().enumerate() {
        let r = [point.state[0], point.state[1], point.state[2]];
        let dimorphos = dynamics.secondary_body_position(r);
        let didymos = dynamics.primary_body_position(point.t, r);
        assert!(ellipsoid_function(system.dimorphos_semi_axes, dimorphos) > 1.0);
        assert!(ellipsoid_function(system.didymos_semi_axes, didymos) > 1.0);
        if index % 2 == 0 {
            let distance_m = system
                .units
                .length_to_m(ground_harness::vector::norm(dimorphos));
            assert!(distance_m < 4.0 * dimorphos_radius_m, "{distance_m} m");
        }
    }
}

#[test]
fn a_tiny_run_produces_every_section() {
    let scenario = default_scenario();
    let mut plan = BenchPlan::quick();
    plan.rhs.points = 4;
    plan.trajectories.count = 2;
    plan.trajectories.span_h = 3.0;
    plan.work_precision.rtols = vec![1e-6, 1e-9];
    plan.work_precision.reference_rtols = vec![1e-12];
    plan.work_precision.bouncing_span_h = 3.0;
    let mut steps = Vec::new();
    let report = run(&scenario, &plan, &mut |what| steps.push(what.to_string())).unwrap();
    assert!(!steps.is_empty());

    // 5 kinds of model for both bodies, then the scenario's own pair.
    assert_eq!(report.rhs.state_derivative.len(), 6);
    assert_eq!(report.rhs.acceleration.len(), 10);
    assert!(
        report
            .rhs
            .state_derivative
            .iter()
            .all(|row| row.timing.operations > 0)
    );
    assert_eq!(report.trajectories.pools.len(), 2);
    assert!(report.trajectories.identical_across_threads);
    assert_eq!(report.trajectories.mismatched_trajectories, 0);
    assert!(report.trajectories.mean_rhs_evaluations > 0.0);

    let wp = &report.work_precision;
    assert_eq!(wp.reference_rtol, 1e-12);
    assert_eq!(wp.approach_rows.len(), 2);
    assert_eq!(wp.bouncing_rows.len(), 2);
    // Reference: the deployment distance of the scenario, to the event
    // location tolerance (1e-9 m is far looser than the located root).
    assert!((wp.approach.deployment_distance_m - 2000.0).abs() < 1e-6);
    // Tighter tolerance, smaller error (convergence, not speed).
    let errors: Vec<f64> = wp
        .approach_rows
        .iter()
        .map(|row| row.position_error_m.unwrap())
        .collect();
    assert!(errors[1] < errors[0], "{errors:?}");

    let markdown = report.to_markdown();
    for heading in [
        "# ground bench",
        "## 1. Right-hand side",
        "## 2. Landing trajectories",
        "## 3. Work–precision",
        "bit-identical",
        "hardware thread",
    ] {
        assert!(markdown.contains(heading), "{heading} missing:\n{markdown}");
    }
    let json = serde_json::to_value(&report).unwrap();
    for section in ["machine", "rhs", "trajectories", "work_precision"] {
        assert!(json.get(section).is_some(), "{section}");
    }
}

#[test]
fn invalid_plans_are_refused_with_their_values() {
    let scenario = default_scenario();
    let plan = TrajectoryPlan {
        threads: vec![0],
        ..TrajectoryPlan::quick()
    };
    let error = trajectories::run(&scenario, &plan, &mut |_| {}).unwrap_err();
    assert!(matches!(error, BenchError::Plan(_)), "{error}");
    let plan = RhsPlan {
        points: 1,
        ..RhsPlan::QUICK
    };
    let error = rhs::run(&scenario, &plan, &mut |_| {}).unwrap_err();
    assert!(error.to_string().contains("= 1"), "{error}");
}

#[test]
fn the_maps_section_measures_both_maps_and_extrapolates_by_the_cell_ratio() {
    let report = maps::run(&default_scenario(), &MapsPlan::quick(), &mut |_| {})
        .unwrap()
        .unwrap();
    assert_eq!(report.runs.len(), 2);
    for run in &report.runs {
        assert!(run.trajectories > 0 && run.cells > 0, "{run:?}");
        let expected = run.wall_time_s * run.full_cells as f64 / run.cells as f64;
        assert!((run.extrapolated_full_s - expected).abs() <= 1e-12 * expected.max(1.0));
        assert!(!run.is_full);
    }
    // γ̃: 2 speeds × 2 angles × 3 surfaces of 137 nodes each.
    assert_eq!(report.runs[0].cells, 12);
    assert_eq!(report.runs[0].trajectories, 12 * 137);
    let skipped = MapsPlan {
        skip: true,
        ..MapsPlan::quick()
    };
    assert!(
        maps::run(&default_scenario(), &skipped, &mut |_| {})
            .unwrap()
            .is_none()
    );
}

#[test]
fn the_design_section_counts_the_chain_nodes_and_extrapolates_the_validation() {
    let report = design::run(&default_scenario(), &DesignPlan::quick(), &mut |_| {})
        .unwrap()
        .unwrap();
    // Levels 1/1: 1 + 2·6 and 1 + 2·9 Clenshaw–Curtis nodes.
    assert_eq!(report.chain_nodes, 13 + 19);
    assert!(report.point_shootings > 0 && report.robust_evaluations > 0);
    assert_eq!(report.validation_samples, 3 * 4);
    let expected = report.validation_s * 60_000.0 / 12.0;
    assert!((report.validation_full_s - expected).abs() <= 1e-9 * expected.max(1.0));
    let skipped = DesignPlan {
        skip: true,
        ..DesignPlan::quick()
    };
    assert!(
        design::run(&default_scenario(), &skipped, &mut |_| {})
            .unwrap()
            .is_none()
    );
}
