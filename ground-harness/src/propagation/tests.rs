//! Propagation tests: located touchdowns, bounce invariants on real
//! trajectories, settling, outcomes, backward runs.

#![allow(clippy::needless_range_loop)]

use super::*;
use crate::contact::{ContactParameters, Outcome, OutcomeKind};
use crate::scenario::Scenario;

fn propagator(restitution: f64) -> Propagator {
    let scenario = Scenario::builtin("didymos-post-impact").unwrap();
    let base = Propagator::from_scenario(&scenario).unwrap();
    base.with_contact(ContactParameters::smooth(restitution))
        .unwrap()
}

fn crater(speed_m_s: f64, impact_angle_deg: f64) -> LandingCondition {
    LandingCondition::at_dart_crater(speed_m_s, impact_angle_deg, 30.0)
}

#[test]
fn every_located_touchdown_is_on_the_surface_to_1e_12() {
    let p = propagator(0.6);
    let span = p.units().time_from_h(12.0);
    let trajectory = p
        .propagate(&Request::from_landing(0.0, crater(0.03, 40.0), span))
        .unwrap();
    assert!(trajectory.impacts.len() >= 3, "{:?}", trajectory.outcome);
    let surface = p.dimorphos().surface();
    let mut worst = 0.0f64;
    for impact in trajectory.impacts.iter().skip(1) {
        worst = worst.max((surface.surface_function(impact.position) - 1.0).abs());
    }
    println!(
        "{} impacts, worst |E − 1| = {worst:.1e}, outcome {:?}",
        trajectory.impacts.len(),
        trajectory.outcome.kind()
    );
    assert!(worst <= TOUCHDOWN_TOLERANCE);
}

#[test]
fn bounces_on_real_trajectories_keep_their_invariants() {
    let restitution = 0.6;
    let p = propagator(restitution)
        .with_contact(ContactParameters::smooth(restitution).with_friction(0.0))
        .unwrap();
    let span = p.units().time_from_h(12.0);
    let trajectory = p
        .propagate(&Request::from_landing(0.0, crater(0.03, 40.0), span))
        .unwrap();
    let surface = p.dimorphos().surface();
    for impact in &trajectory.impacts {
        let n = surface.unit_normal(impact.position).unwrap();
        let normal_before = dot(impact.velocity_before, n);
        let normal_after = dot(impact.velocity_after, n);
        // Normal kinetic energy scales by exactly ε², to the rounding of the
        // normal components (a few ulp of |v|, relative to |v_n|).
        let ratio = normal_after * normal_after / (normal_before * normal_before);
        let rounding = 20.0 * f64::EPSILON * norm(impact.velocity_before) / normal_before.abs();
        assert!(
            (ratio - restitution * restitution).abs() < rounding.max(1e-12),
            "{ratio}"
        );
        // Tangential velocity is preserved.
        for k in 0..3 {
            let tangential_before = impact.velocity_before[k] - normal_before * n[k];
            let tangential_after = impact.velocity_after[k] - normal_after * n[k];
            assert!((tangential_before - tangential_after).abs() < 1e-15);
        }
    }
    // Every arc between impacts starts at the impact point with the
    // bounced velocity: the samples at the impact times agree.
    for impact in trajectory.impacts.iter().skip(1) {
        assert!(trajectory.samples.iter().any(|s| s.t == impact.time));
    }
}

#[test]
fn a_perpendicular_drop_with_zero_restitution_settles_at_once() {
    let p = propagator(0.0);
    let trajectory = p
        .propagate(&Request::from_landing(0.0, crater(0.05, 0.0), 1.0))
        .unwrap();
    match trajectory.outcome {
        Outcome::Settled { bounces, time, .. } => {
            assert_eq!(bounces, 1);
            assert_eq!(time, 0.0);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(&trajectory.end_state[3..], &[0.0; 3]);
    assert_eq!(trajectory.statistics.function_evaluations, 0);
}

#[test]
fn a_drop_from_above_lands_and_settles_on_dimorphos() {
    let p = propagator(0.3);
    let units = *p.units();
    // 30 m above the leading-side crater, at rest relative to Dimorphos.
    let centre = p.dynamics().secondary_position();
    let b = p.dimorphos().surface().semi_axes()[1];
    let start = [centre[0], b + units.length_from_m(30.0), 0.0, 0.0, 0.0, 0.0];
    let trajectory = p
        .propagate(&Request {
            sample_interval: Some(units.time_from_s(60.0)),
            ..Request::from_state(0.0, start, units.time_from_h(12.0))
        })
        .unwrap();
    assert!(trajectory.outcome.is_settled(), "{:?}", trajectory.outcome);
    let first = &trajectory.impacts[0];
    // Free fall from 30 m in ~Dimorphos' surface gravity (~5e-5 m/s²) and
    // the centrifugal/tidal terms: a touchdown after roughly 0.5–1.5 h at
    // about 5 cm/s or less.
    let hours = units.time_to_h(first.time);
    let speed = units.speed_to_m_s(first.speed_before);
    println!(
        "first touchdown after {hours:.2} h at {:.2} cm/s",
        speed * 100.0
    );
    assert!(hours > 0.2 && hours < 3.0);
    assert!(speed > 0.005 && speed < 0.1);
    // Samples are in time order and the last one is the resting state.
    assert!(trajectory.samples.windows(2).all(|w| w[0].t <= w[1].t));
    assert_eq!(
        trajectory.samples.last().unwrap().state,
        trajectory.end_state
    );
}

#[test]
fn fast_departures_escape_and_slow_ones_do_not() {
    let p = propagator(0.9);
    let span = p.units().time_from_h(12.0);
    let fast = p
        .propagate(&Request::from_landing(0.0, crater(0.5, 10.0), span))
        .unwrap();
    assert!(
        matches!(
            fast.outcome,
            Outcome::Escaped { .. } | Outcome::CrashedOnPrimary { .. }
        ),
        "{:?}",
        fast.outcome
    );
    let slow = p
        .propagate(&Request::from_landing(0.0, crater(0.01, 10.0), span))
        .unwrap();
    assert!(slow.outcome.is_settled() || matches!(slow.outcome, Outcome::InFlight { .. }));
}

#[test]
fn backward_runs_reach_the_deployment_distance_or_stop_at_dimorphos() {
    let p = propagator(0.5);
    let units = *p.units();
    // Leave the far side fast and outward: backward in time from a touchdown
    // with speed v along −n̂ is forward in time from the site with +v n̂.
    let span = -units.time_from_h(12.0);
    let request = |speed_m_s: f64| Request {
        impacts: ImpactMode::Stop,
        stop_at_deployment_distance: true,
        ..Request::from_state(0.0, touchdown_state(&p, speed_m_s), span)
    };
    let fast = p.propagate(&request(0.3)).unwrap();
    assert!(
        matches!(fast.outcome, Outcome::ReachedDeploymentDistance { .. }),
        "{:?}",
        fast.outcome
    );
    assert!(fast.end_time < 0.0);
    let radius = norm(position(&fast.end_state));
    assert!((radius - p.deployment_radius()).abs() < 1e-9);
    let slow = p.propagate(&request(0.02)).unwrap();
    assert!(
        matches!(slow.outcome, Outcome::ImpactedWithoutBounce { .. }),
        "{:?}",
        slow.outcome
    );
}

/// A state at the anti-Didymos point (latitude 0°, longitude 0°) with
/// velocity −v n̂ (a perpendicular touchdown).
fn touchdown_state(p: &Propagator, speed_m_s: f64) -> [f64; 6] {
    let (site, v) = p
        .landing_state(&LandingCondition {
            longitude_deg: 0.0,
            ..crater(speed_m_s, 0.0)
        })
        .unwrap();
    let centre = p.dynamics().secondary_position();
    [site[0] + centre[0], site[1], site[2], v[0], v[1], v[2]]
}

#[test]
fn forward_then_backward_returns_to_the_start() {
    let p = propagator(0.5);
    let units = *p.units();
    // A free arc well away from both bodies.
    let start = [0.3, 0.9, 0.05, 0.02, -0.01, 0.0];
    let span = units.time_from_h(6.0);
    let forward = p.propagate(&Request::from_state(0.0, start, span)).unwrap();
    assert!(matches!(forward.outcome, Outcome::InFlight { .. }));
    let back = p
        .propagate(&Request::from_state(
            forward.end_time,
            forward.end_state,
            -span,
        ))
        .unwrap();
    for k in 0..6 {
        assert!((back.end_state[k] - start[k]).abs() < 1e-8, "component {k}");
    }
    assert!(back.end_time.abs() < 1e-12);
}

#[test]
fn landing_conditions_are_validated_and_mapped() {
    let p = propagator(0.5);
    for bad in [
        LandingCondition {
            speed_m_s: 0.0,
            ..crater(0.0, 0.0)
        },
        LandingCondition {
            impact_angle_deg: 90.0,
            ..crater(0.1, 0.0)
        },
        LandingCondition {
            latitude_deg: 91.0,
            ..crater(0.1, 0.0)
        },
        LandingCondition {
            azimuth_deg: f64::NAN,
            ..crater(0.1, 0.0)
        },
    ] {
        assert!(p.landing_state(&bad).is_err(), "{bad:?}");
    }
    // At the crater the normal is +y: a 0° touchdown comes straight down −y;
    // a 90°-azimuth, 60° one has its tangential part along n̂ × (−x) = +z?
    let (site, v) = p.landing_state(&crater(0.1, 0.0)).unwrap();
    assert!(site[0].abs() < 1e-15 && site[2].abs() < 1e-15 && site[1] > 0.0);
    let speed = p.units().speed_from_m_s(0.1);
    assert!((v[1] + speed).abs() < 1e-15 && v[0].abs() < 1e-15);
    let (_, v) = p
        .landing_state(&LandingCondition {
            azimuth_deg: 0.0,
            ..crater(0.1, 60.0)
        })
        .unwrap();
    // Azimuth 0: tangential part along the projected −x axis.
    assert!((v[0] + speed * 60f64.to_radians().sin()).abs() < 1e-15);
    assert!((v[1] + speed * 60f64.to_radians().cos()).abs() < 1e-15);
    // Starting inside a body is refused.
    let centre = p.dynamics().secondary_position();
    assert!(
        p.propagate(&Request::from_state(
            0.0,
            [centre[0], 0.0, 0.0, 0.0, 0.0, 0.0],
            1.0
        ))
        .is_err()
    );
}

#[test]
fn low_hops_inside_one_loose_step_are_not_missed() {
    // At rtol 1e-6 a 0.4 m hop after the 8th bounce of this landing fits in
    // one step; without the step-end check the lander sank into Dimorphos
    // and the run failed. It must settle like the tight-tolerance run.
    let loose = Scenario::from_toml_str(
        "base = \"didymos-post-impact\"\n[integrator]\nrtol = 1e-6\natol = 1e-8\n",
        "loose",
    )
    .unwrap();
    let tight = Scenario::builtin("didymos-post-impact").unwrap();
    let condition = LandingCondition {
        latitude_deg: 0.0,
        longitude_deg: 90.0,
        speed_m_s: 0.07,
        impact_angle_deg: 45.0,
        azimuth_deg: 0.0,
    };
    let run = |scenario: &Scenario| {
        let p = Propagator::from_scenario(scenario).unwrap();
        let contact = ContactParameters {
            restitution: 0.7,
            rocks: Some(crate::contact::RockModel {
                alpha: 1.5514,
                beta: 2.8973,
            }),
            ..crate::propagation::scenario_contact_parameters(scenario)
        };
        let p = p.with_contact(contact).unwrap();
        let span = p.units().time_from_h(12.0);
        p.propagate(&Request {
            run_seed: 2024,
            ..Request::from_landing(0.0, condition, span)
        })
        .unwrap()
    };
    let (loose, tight) = (run(&loose), run(&tight));
    assert!(tight.outcome.is_settled(), "{:?}", tight.outcome);
    assert!(loose.outcome.is_settled(), "{:?}", loose.outcome);
    println!(
        "tight: {} impacts, loose: {} impacts",
        tight.impacts.len(),
        loose.impacts.len()
    );
    let surface = *Propagator::from_scenario(&Scenario::builtin("didymos-post-impact").unwrap())
        .unwrap()
        .dimorphos()
        .surface();
    for impact in &loose.impacts {
        let e = surface.surface_function(impact.position);
        assert!((e - 1.0).abs() <= TOUCHDOWN_TOLERANCE);
    }
}

/// With friction, every bounce of a real trajectory removes exactly
/// μ (1 + ε) times the approach speed from the tangential speed (or all of
/// it), keeps its direction, and the lander comes to rest.
#[test]
fn friction_acts_on_every_bounce_of_a_real_trajectory() {
    let (restitution, friction) = (0.6, 0.5);
    let p = propagator(restitution)
        .with_contact(ContactParameters::smooth(restitution).with_friction(friction))
        .unwrap();
    let span = p.units().time_from_h(12.0);
    let trajectory = p
        .propagate(&Request::from_landing(0.0, crater(0.03, 40.0), span))
        .unwrap();
    assert!(trajectory.outcome.is_settled(), "{:?}", trajectory.outcome);
    let surface = p.dimorphos().surface();
    for impact in &trajectory.impacts {
        let n = surface.unit_normal(impact.position).unwrap();
        let normal_before = dot(impact.velocity_before, n);
        let normal_after = dot(impact.velocity_after, n);
        assert!((normal_after + restitution * normal_before).abs() < 1e-15);
        let tangential =
            |v: [f64; 3], vn: f64| -> [f64; 3] { std::array::from_fn(|k| v[k] - vn * n[k]) };
        let before = tangential(impact.velocity_before, normal_before);
        let after = tangential(impact.velocity_after, normal_after);
        let (tb, ta) = (norm(before), norm(after));
        let expected = (tb - friction * (1.0 + restitution) * (-normal_before)).max(0.0);
        let speed = norm(impact.velocity_before);
        assert!((ta - expected).abs() < 1e-14 * speed, "{ta} vs {expected}");
        // Same direction: the cosine is 1 to the rounding of |v|.
        let speed = norm(impact.velocity_before);
        assert!((dot(before, after) - tb * ta).abs() < 1e-13 * speed * speed);
    }
}

/// The default scenario with Didymos frozen (a time-independent field, so
/// the Jacobi integral is conserved) and friction coefficient `friction`.
fn frozen_didymos(friction: f64) -> Propagator {
    let scenario = Scenario::from_toml_str(
        &format!(
            "base = \"didymos-post-impact\"\n[bodies.didymos]\nspinning = false\n[surface]\nfriction_coefficient = {friction}\n"
        ),
        "frozen",
    )
    .unwrap();
    Propagator::from_scenario(&scenario).unwrap()
}

/// Without tangential dissipation a grazing lander faster than the lift-off
/// speed √(g R) ≈ 6 cm/s never ends as settled: its hops shrink into a
/// slide that goes on to the final time (or it leaves).
#[test]
fn a_tangential_speed_above_lift_off_never_ends_settled() {
    let scenario = Scenario::builtin("zero-friction").unwrap();
    let p = Propagator::from_scenario(&scenario).unwrap();
    let span = p.units().time_from_h(12.0);
    let mut sliding = 0;
    for azimuth_deg in [0.0, 90.0, 180.0, 270.0] {
        for impact_angle_deg in [85.0, 89.0] {
            let condition = LandingCondition::at_dart_crater(0.15, impact_angle_deg, azimuth_deg);
            let trajectory = p
                .propagate(&Request::from_landing(0.0, condition, span))
                .unwrap();
            assert!(
                !trajectory.outcome.is_settled(),
                "{azimuth_deg}° {impact_angle_deg}°: {:?}",
                trajectory.outcome
            );
            if let Outcome::StillHopping { sliding: true, .. } = trajectory.outcome {
                sliding += 1;
            }
            assert!(
                !matches!(trajectory.outcome, Outcome::IntegrationFailed { .. }),
                "{:?}",
                trajectory.outcome
            );
        }
    }
    println!("{sliding} of 8 still sliding at 12 h");
}

/// With friction a slow grazing touchdown slides to rest close to where it
/// landed, and stays: the final state is on the surface at zero speed.
#[test]
fn with_friction_a_slow_grazing_touchdown_comes_to_rest() {
    let scenario = Scenario::builtin("didymos-post-impact").unwrap();
    let p = Propagator::from_scenario(&scenario).unwrap();
    let span = p.units().time_from_h(12.0);
    for azimuth_deg in [0.0, 120.0, 240.0] {
        let condition = LandingCondition::at_dart_crater(0.03, 85.0, azimuth_deg);
        let trajectory = p
            .propagate(&Request::from_landing(0.0, condition, span))
            .unwrap();
        let Outcome::Settled { site, time, .. } = trajectory.outcome else {
            panic!("{azimuth_deg}°: {:?}", trajectory.outcome);
        };
        let last_impact = trajectory.impacts.last().unwrap().time;
        assert!(
            time > last_impact,
            "it came to rest sliding, after its last impact"
        );
        assert_eq!(velocity(&trajectory.end_state), [0.0; 3]);
        let e = p.dimorphos().surface().surface_function(site.position);
        assert!((e - 1.0).abs() < 1e-12);
        let moved_m = p.units().length_to_m(crate::vector::distance(
            site.position,
            trajectory.impacts[0].position,
        ));
        assert!(moved_m < 100.0, "{moved_m} m");
    }
}

/// A frictionless slide in a time-independent field conserves the Jacobi
/// integral (the normal force does no work in the synodic frame, where the
/// surface is fixed) and stays on the surface; with friction the integral
/// only decreases.
#[test]
fn slides_conserve_or_dissipate_the_jacobi_integral() {
    for friction in [0.0, 0.3] {
        let p = frozen_didymos(friction);
        let span = p.units().time_from_h(12.0);
        let condition = LandingCondition::at_dart_crater(0.05, 88.0, 0.0);
        let trajectory = p
            .propagate(&Request {
                sample_interval: Some(p.units().time_from_h(0.05)),
                ..Request::from_landing(0.0, condition, span)
            })
            .unwrap();
        let last_impact = trajectory.impacts.last().unwrap().time;
        let slide: Vec<_> = trajectory
            .samples
            .iter()
            .filter(|s| s.t > last_impact && norm(velocity(&s.state)) > 0.0)
            .collect();
        assert!(slide.len() > 5, "μ = {friction}: {:?}", trajectory.outcome);
        let jacobi = |s: &StateSample| p.dynamics().jacobi_integral(s.t, &s.state);
        let first = jacobi(slide[0]);
        let mut previous = first;
        for sample in &slide {
            let body = p
                .dynamics()
                .secondary_body_position(position(&sample.state));
            let e = p.dimorphos().surface().surface_function(body);
            assert!((e - 1.0).abs() < 1e-12, "off the surface by {e}");
            let c = jacobi(sample);
            if friction == 0.0 {
                assert!((c - first).abs() < 1e-9 * first.abs(), "{c} vs {first}");
            } else {
                // The Jacobi integral is −2·energy: friction raises it.
                assert!(c >= previous - 1e-12 * first.abs(), "{c} after {previous}");
            }
            previous = c;
        }
        println!(
            "μ = {friction}: {} slide samples, C {first} → {previous}, {:?}",
            slide.len(),
            trajectory.outcome.kind()
        );
    }
}

/// Regression: backwards from a perpendicular touchdown at latitude 0°,
/// longitude 120° at 36.480819 cm/s the path runs through Didymos between
/// two of the event search's samples of one step; it was taken as reaching
/// the deployment distance, and the forward run from there crashed on
/// Didymos. The check inside steps near a body finds the crossing.
#[test]
fn a_chord_through_didymos_between_event_samples_is_a_crash() {
    let p = propagator(0.5);
    let units = *p.units();
    let condition = LandingCondition {
        latitude_deg: 0.0,
        longitude_deg: 120.0,
        speed_m_s: 0.36480819,
        impact_angle_deg: 0.0,
        azimuth_deg: 0.0,
    };
    let (site, v) = p.landing_state(&condition).unwrap();
    let centre = p.dynamics().secondary_position();
    let state = [site[0] + centre[0], site[1], site[2], v[0], v[1], v[2]];
    let trajectory = p
        .propagate(&Request {
            impacts: ImpactMode::Stop,
            stop_at_deployment_distance: true,
            ..Request::from_state(0.0, state, -units.time_from_h(12.0))
        })
        .unwrap();
    assert!(
        matches!(trajectory.outcome, Outcome::CrashedOnPrimary { .. }),
        "{:?}",
        trajectory.outcome
    );
}

#[test]
fn a_pass_through_run_agrees_with_a_stopping_one_until_the_touchdown_and_goes_on_inside() {
    let p = propagator(0.3);
    let units = *p.units();
    let centre = p.dynamics().secondary_position();
    let b = p.dimorphos().surface().semi_axes()[1];
    // 30 m above the leading side, falling at 5 cm/s towards the centre.
    let start = [
        centre[0],
        b + units.length_from_m(30.0),
        0.0,
        0.0,
        -units.speed_from_m_s(0.05),
        0.0,
    ];
    let span = units.time_from_h(0.5);
    let stop = p
        .propagate(&Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(0.0, start, span)
        })
        .unwrap();
    assert_eq!(stop.outcome.kind(), OutcomeKind::ImpactedWithoutBounce);
    let interval = units.time_from_s(1.0);
    let through = p
        .propagate(&Request {
            impacts: ImpactMode::PassThrough,
            sample_interval: Some(interval),
            ..Request::from_state(0.0, start, span)
        })
        .unwrap();
    assert_eq!(
        through.outcome.kind(),
        OutcomeKind::InFlight,
        "{:?}",
        through.outcome
    );
    assert!((through.end_time - span).abs() < 1e-12);
    // The recorded state nearest the touchdown time is within one second's
    // travel of the touchdown point.
    let nearest = through
        .samples
        .iter()
        .min_by(|a, b| {
            (a.t - stop.end_time)
                .abs()
                .total_cmp(&(b.t - stop.end_time).abs())
        })
        .unwrap();
    let gap_m = units.length_to_m(crate::vector::distance(
        position(&nearest.state),
        position(&stop.end_state),
    ));
    assert!(gap_m < 0.1, "{gap_m} m");
    // And it went inside the body.
    let surface = p.dimorphos().surface();
    assert!(through.samples.iter().any(|s| {
        surface.surface_function(p.dynamics().secondary_body_position(position(&s.state))) < 0.5
    }));
}
