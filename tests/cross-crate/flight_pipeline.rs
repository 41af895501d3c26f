//! Ground to flight: an NCI surrogate built on the ground becomes a flight
//! table, crosses the uplink as frames, and the flight core's decision on
//! board agrees with the ground's own f64 statistics of the same surrogate.
use fsw_core::DecisionPoint;
use fsw_core::link::{Command, Telemetry, decode_frame};
use ground_harness::nci::sparse_grid_fit;
use tables::{InputRole, LimitsTable, Measure};
use test_support::{exchange, golden_limits, input, install, output, settle_boundary};

/// A smooth stand-in for the landing map: deployment Δv error (navigated,
/// m/s) and restitution (uncertain) to landing position, speed and angle.
fn landing_model(x: &[f64]) -> Vec<f64> {
    let (dv, cor) = (x[0], x[1]);
    vec![
        40.0 * dv + 5.0 * (3.0 * cor).sin(),
        87.0 + 2.0 * dv * dv,
        -3.0 * cor,
        0.05 + 0.02 * dv + 0.01 * (cor - 0.7),
        12.0 + 30.0 * dv * cor,
    ]
}

#[test]
fn a_ground_surrogate_drives_the_flight_decision() {
    let inputs = [
        input(
            "dep_dv",
            -0.25,
            0.25,
            Measure::Uniform,
            InputRole::Navigated,
        ),
        input(
            "cor",
            0.5,
            0.875,
            Measure::TruncatedGaussian { k_sigma: 3.0 },
            InputRole::Uncertain,
        ),
    ];
    let outputs = [
        output("land_x", "m", 0.0),
        output("land_y", "m", 0.0),
        output("land_z", "m", 0.0),
        output("v_land", "m/s", 0.0),
        output("theta", "deg", 0.0),
    ];
    let fit = sparse_grid_fit(&inputs, &outputs, 4, &landing_model).unwrap();
    let flight = fit.surrogate.to_flight_table().unwrap();
    let limits = LimitsTable {
        max_miss_distance_m: 10.0,
        max_footprint_3sigma_m: 30.0,
        min_settle_probability: 0.5,
        sample_count: 512,
        ..golden_limits()
    };
    let mut store = fsw_core::host_store();
    install(&mut store, 0, &flight);
    install(&mut store, 0, &limits);
    install(&mut store, 1, &settle_boundary(&[0.06], 0.0));

    let mut decisions = Vec::new();
    for navigated_dv in [-0.1f64, 0.0, 0.05, 0.2] {
        let navigated = heapless::Vec::from_slice(&[navigated_dv as f32]).unwrap();
        let mut reply = exchange(
            &mut store,
            &Command::Decide {
                point: DecisionPoint::Deployment,
                navigated,
            },
        );
        let Telemetry::Decision(decision) = decode_frame::<Telemetry<'_>>(&mut reply).unwrap()
        else {
            panic!("no decision");
        };
        // The ground's f64 statistics of the same surrogate, conditioned on
        // the same navigated value.
        let ground = fit
            .surrogate
            .conditional_moments(&[Some(f64::from(navigated_dv as f32)), None])
            .unwrap();
        let stats = decision.statistics.unwrap();
        assert!((f64::from(stats.mean_landing_position_m[0]) - ground.mean[0]).abs() < 1e-4);
        assert!((f64::from(stats.mean_touchdown_speed_m_s) - ground.mean[3]).abs() < 1e-6);
        let miss =
            (ground.mean[0].powi(2) + (ground.mean[1] - 87.0).powi(2) + ground.mean[2].powi(2))
                .sqrt();
        assert!((f64::from(stats.miss_distance_m) - miss).abs() < 1e-4);
        // GO exactly when the ground's own check (with the flight margins)
        // passes: here the miss distance decides.
        let position_error: f64 = (0..3)
            .map(|o| f64::from(flight.outputs[o].error_bound).powi(2))
            .sum::<f64>()
            .sqrt();
        let expected_go = miss + position_error <= 10.0;
        assert_eq!(
            decision.go, expected_go,
            "dv = {navigated_dv}: {decision:?}"
        );
        decisions.push(decision.go);
    }
    assert!(
        decisions.contains(&true) && decisions.contains(&false),
        "{decisions:?}"
    );
    // Out of the box: never extrapolated.
    let navigated = heapless::Vec::from_slice(&[0.3]).unwrap();
    let mut reply = exchange(
        &mut store,
        &Command::Decide {
            point: DecisionPoint::Deployment,
            navigated,
        },
    );
    let Telemetry::Decision(decision) = decode_frame::<Telemetry<'_>>(&mut reply).unwrap() else {
        panic!("no decision");
    };
    assert!(
        !decision.go
            && decision
                .reasons
                .contains(fsw_core::Reasons::INPUT_OUTSIDE_BOX)
    );
}
