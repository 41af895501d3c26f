use super::point::{PointDesignConfig, point_design};
use super::*;
use crate::scenario::Scenario;

fn crater_problem() -> DesignProblem {
    let scenario = Scenario::builtin(Scenario::DEFAULT_NAME).unwrap();
    DesignProblem::new(&scenario, None, 0.0, 90.0, 12.0).unwrap()
}

#[test]
fn the_point_design_touches_down_at_the_crater_within_a_metre() {
    let problem = crater_problem();
    let config = PointDesignConfig {
        start_azimuths_deg: vec![90.0],
        start_braking_times_h: vec![1.0, 2.0],
        ..PointDesignConfig::default()
    };
    let design = point_design(&problem, &config, &|_, _| {}).unwrap();
    assert!(design.miss_distance_m < 1.0, "{design:#?}");
    assert!(design.touchdown.speed_cm_s <= config.max_speed_cm_s + 1e-6);
    assert!(design.touchdown.impact_angle_deg <= config.max_impact_angle_deg + 1e-6);
}

/// The point design from one start.
fn default_point_design(problem: &DesignProblem) -> super::point::PointDesign {
    let config = PointDesignConfig {
        start_azimuths_deg: vec![90.0],
        start_braking_times_h: vec![2.0],
        ..PointDesignConfig::default()
    };
    point_design(problem, &config, &|_, _| {}).unwrap()
}

#[test]
fn the_braking_box_contains_the_true_states_of_random_deployments() {
    use super::robust::{RobustConfig, evaluate_chain, executed_cm_s};
    use crate::propagation::{ImpactMode, Request};
    let problem = crater_problem();
    let point = default_point_design(&problem);
    let config = RobustConfig {
        segment1_level: 2,
        segment2_level: 2,
        samples: 256,
        ..RobustConfig::default()
    };
    let chain = evaluate_chain(&problem, &config, &point.decision).unwrap();
    let units = *problem.units();
    let mut rng = test_support::SplitMix64::new(17);
    let braking_time = units.time_from_h(point.decision.braking_time_h);
    for _ in 0..40 {
        // The deployment errors' own measure: Gaussian, truncated at 3σ.
        let mut xi = [0.0; 6];
        let three_sigma = [100.0, 100.0, 100.0, 5.0, 3.0, 3.0];
        for k in 0..6 {
            xi[k] = loop {
                // Box–Muller.
                let (u1, u2) = (rng.uniform().max(1e-300), rng.uniform());
                let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                if z.abs() <= 3.0 {
                    break z * three_sigma[k] / 3.0;
                }
            };
        }
        let position = crate::vector::add(
            problem.deployment_position(),
            units.position_from_m([xi[0], xi[1], xi[2]]),
        );
        let velocity = problem.velocity_of_cm_s(executed_cm_s(
            &point.decision.deployment,
            xi[3],
            xi[4],
            xi[5],
        ));
        let run = problem
            .propagator()
            .propagate(&Request {
                impacts: ImpactMode::Stop,
                ..Request::from_state(0.0, join(position, velocity), braking_time)
            })
            .unwrap();
        for (k, (lo, hi)) in chain.braking_box.iter().enumerate() {
            assert!(
                (*lo..=*hi).contains(&run.end_state[k]),
                "component {k} of the state of {xi:?}: {} outside [{lo}, {hi}]",
                run.end_state[k]
            );
        }
    }
}
