//! Ground to flight: an NCI surrogate built on the ground becomes a flight
//! table, crosses the uplink as frames, and the flight core's decision on
//! board agrees with the ground's own f64 statistics of the same surrogate.
#![allow(clippy::unwrap_used)]

use fsw_core::link::{
    Command, MAX_CHUNK_LEN, MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame, handle_frame,
};
use fsw_core::store::TableKey;
use fsw_core::{DecisionPoint, TableStore};
use ground_harness::nci::sparse_grid_fit;
use tables::{
    InputRole, InputSpec, LimitsTable, Measure, OutputSpec, SettleBoundaryTable, SurfaceModel,
    TableKind, TableMeta, TablePayload,
};

fn input(name: &str, lo: f64, hi: f64, measure: Measure, role: InputRole) -> InputSpec<f64> {
    InputSpec {
        name: name.try_into().unwrap(),
        unit: "-".try_into().unwrap(),
        lo,
        hi,
        measure,
        role,
    }
}

fn output(name: &str, unit: &str) -> OutputSpec<f64> {
    OutputSpec {
        name: name.try_into().unwrap(),
        unit: unit.try_into().unwrap(),
        error_bound: 0.0,
    }
}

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

fn frames(store: &mut TableStore, command: &Command<'_>) -> Vec<u8> {
    let mut frame = vec![0u8; MAX_FRAME_LEN];
    let len = encode_frame(command, &mut frame).unwrap();
    let mut reply = vec![0u8; MAX_FRAME_LEN];
    let n = handle_frame(store, &mut frame[..len], &mut reply).unwrap();
    reply.truncate(n);
    reply
}

fn upload<T: TablePayload>(store: &mut TableStore, kind: TableKind, table_id: u16, table: &T) {
    let meta = TableMeta {
        table_id,
        table_version: 1,
        creation_time_s: 1_800_000_000,
        provenance_digest: [3; 32],
    };
    let mut image = vec![0u8; tables::capacity::MAX_IMAGE_LEN];
    let len = tables::encode(&meta, table, &mut image).unwrap();
    let key = TableKey { kind, table_id };
    let mut ack = |command: Command<'_>| {
        let mut reply = frames(store, &command);
        let telemetry: Telemetry<'_> = decode_frame(&mut reply).unwrap();
        assert!(
            matches!(telemetry, Telemetry::Ack | Telemetry::Committed(_)),
            "{telemetry:?}"
        );
    };
    ack(Command::Begin {
        key,
        total: len as u32,
    });
    for (i, chunk) in image[..len].chunks(MAX_CHUNK_LEN).enumerate() {
        ack(Command::Chunk {
            offset: (i * MAX_CHUNK_LEN) as u32,
            data: chunk,
        });
    }
    ack(Command::Commit);
    ack(Command::Activate { key });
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
        output("land_x", "m"),
        output("land_y", "m"),
        output("land_z", "m"),
        output("v_land", "m/s"),
        output("theta", "deg"),
    ];
    let fit = sparse_grid_fit(&inputs, &outputs, 4, &landing_model).unwrap();
    let flight = fit.surrogate.to_flight_table().unwrap();
    let limits = LimitsTable {
        surrogate_id: 0,
        settle_boundary_id: 1,
        landing_position_outputs: [0, 1, 2],
        touchdown_speed_output: 3,
        impact_angle_output: 4,
        target_site_m: [0.0, 87.0, 0.0],
        max_miss_distance_m: 10.0,
        max_mean_touchdown_speed_m_s: 0.1,
        max_mean_impact_angle_deg: 25.0,
        max_footprint_3sigma_m: 30.0,
        min_settle_probability: 0.5,
        sample_count: 512,
    };
    let boundary = SettleBoundaryTable {
        surface_model: SurfaceModel::NominalRocks,
        impact_angle_lo_deg: 0.0,
        impact_angle_hi_deg: 90.0,
        coefficients_m_s: heapless::Vec::from_slice(&[0.06]).unwrap(),
        error_bound_m_s: 0.0,
    };
    let mut store = Box::new(TableStore::new());
    upload(&mut store, TableKind::Surrogate, 0, &flight);
    upload(&mut store, TableKind::Limits, 0, &limits);
    upload(&mut store, TableKind::SettleBoundary, 1, &boundary);

    let mut decisions = Vec::new();
    for navigated_dv in [-0.1f64, 0.0, 0.05, 0.2] {
        let navigated = heapless::Vec::from_slice(&[navigated_dv as f32]).unwrap();
        let mut reply = frames(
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
    let mut reply = frames(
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
