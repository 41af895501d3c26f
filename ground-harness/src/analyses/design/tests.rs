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

/// A linear stand-in for the dynamics: the state at braking is the
/// deployment errors themselves, and the touchdown position's x
/// component is Σ_j (u_j − c_j)·z_j + 10·z₇ (m), with z the errors in
/// units of their σ; y and z hold u-independent terms smaller than 10 m.
/// Hence Σ_xx = 100 + |u − c|² (m²) dominates the diagonal, and the
/// optimum of √(max diag Σ_r) is u = c, objective 10 m.
struct LinearStandIn {
    optimum: [f64; 7],
    sigmas: [f64; 9],
}

impl super::robust::ChainModel for LinearStandIn {
    fn check(&self, _: &DecisionVector) -> Result<(), DesignError> {
        Ok(())
    }

    fn segment1(&self, _: &DecisionVector, xi: &[f64]) -> Result<([f64; 6], bool), DesignError> {
        Ok(([xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]], false))
    }

    fn segment2(
        &self,
        u: &DecisionVector,
        state: &[f64; 6],
        xi: &[f64],
    ) -> Result<([f64; 3], [f64; 3], bool), DesignError> {
        let x = super::robust::to_variables(u);
        let z: Vec<f64> = state
            .iter()
            .chain(xi)
            .zip(&self.sigmas)
            .map(|(v, s)| v / s)
            .collect();
        let mut along = 10.0 * z[7];
        for j in 0..7 {
            along += (x[j] - self.optimum[j]) * z[j];
        }
        Ok(([along, 2.0 * z[8], 80.0 + z[0]], [0.0, 0.0, -5.0], false))
    }

    fn target_position_m(&self) -> [f64; 3] {
        [0.0, 0.0, 80.0]
    }

    fn surface_at(&self, _: [f64; 3]) -> (f64, [f64; 3]) {
        (1.0, [0.0, 0.0, 1.0])
    }

    fn window_h(&self) -> f64 {
        12.0
    }
}

#[test]
fn the_transcription_and_the_solver_find_the_known_optimum_of_a_linear_stand_in() {
    use super::robust::{RobustConfig, from_variables, optimise};
    let config = RobustConfig {
        segment1_level: 1,
        segment2_level: 1,
        samples: 4096,
        ..RobustConfig::default()
    };
    let u = config.uncertainty;
    let sigmas = [
        u.position_3sigma_m / 3.0,
        u.position_3sigma_m / 3.0,
        u.position_3sigma_m / 3.0,
        u.magnitude_3sigma_percent / 3.0,
        u.pointing_3sigma_deg / 3.0,
        u.pointing_3sigma_deg / 3.0,
        u.magnitude_3sigma_percent / 3.0,
        u.pointing_3sigma_deg / 3.0,
        u.pointing_3sigma_deg / 3.0,
    ];
    let optimum = [20.0, -120.0, 5.0, 8.0, -110.0, 3.0, 2.5];
    let model = LinearStandIn { optimum, sigmas };
    let start = from_variables(&[24.0, -105.0, -10.0, 10.0, -125.0, 15.0, 3.0]);
    let (decision, chain, start_chain, report, _) =
        optimise(&model, &config, &start, &|_| {}).unwrap();
    let found = super::robust::to_variables(&decision);
    for j in 0..7 {
        assert!(
            (found[j] - optimum[j]).abs() < 0.05,
            "variable {j}: {} against {} ({report:?})",
            found[j],
            optimum[j]
        );
    }
    // The Sobol' estimate of σ_x = √(100 + |u − c|²) at the optimum is 10 m
    // within its sampling error (a truncated Gaussian's σ is 0.986 of the
    // untruncated one, so about 9.9 m).
    let sigma = chain.statistics.largest_position_sigma_m();
    assert!((9.7..=10.1).contains(&sigma), "{sigma}");
    assert!(start_chain.statistics.largest_position_sigma_m() > 20.0);
}

#[test]
fn the_chain_predicts_a_direct_monte_carlo_of_the_same_samples_for_small_errors() {
    use super::robust::{RobustConfig, UncertaintyModel, direct_statistics, evaluate_chain};
    // Errors a twentieth of the defaults: every node lands and the maps
    // are smooth, so the level-2 chain should reproduce the direct
    // propagation of the same 256 Sobol' samples closely.
    let problem = crater_problem();
    let point = default_point_design(&problem);
    let config = RobustConfig {
        uncertainty: UncertaintyModel {
            position_3sigma_m: 5.0,
            magnitude_3sigma_percent: 0.25,
            pointing_3sigma_deg: 0.15,
        },
        samples: 256,
        ..RobustConfig::default()
    };
    let chain = evaluate_chain(&problem, &config, &point.decision).unwrap();
    let (direct, failed) = direct_statistics(&problem, &config, &point.decision).unwrap();
    // Every sample lands directly; the chain's box corners may not (its
    // box bounds the 6-D corners of the deployment errors).
    assert_eq!(failed, 0);
    assert!(
        chain.failed_nodes <= 2,
        "{} failed nodes",
        chain.failed_nodes
    );
    let (c, d) = (&chain.statistics, &direct);
    // Measured on this case: 0.55 m, σ 2.89 against 2.48 m, 0.07 cm/s,
    // 0.15°; the limits are about twice that.
    let mean_gap = crate::vector::distance(c.mean_position_m, d.mean_position_m);
    assert!(mean_gap < 1.0, "mean touchdown {mean_gap} m apart");
    let (cs, ds) = (c.largest_position_sigma_m(), d.largest_position_sigma_m());
    assert!((cs - ds).abs() < 0.3 * ds, "σ {cs} against {ds} m");
    assert!(
        (c.speed_cm_s.0 - d.speed_cm_s.0).abs() < 0.15,
        "{c:?} {d:?}"
    );
    assert!(
        (c.impact_angle_deg.0 - d.impact_angle_deg.0).abs() < 0.3,
        "{c:?} {d:?}"
    );
    assert_eq!(d.landed_fraction, 1.0);
    assert_eq!(c.landed_fraction, 1.0);
}
