//! The benchmark tables the firmware embeds (`hil-sim/firmware/tables/`):
//! the 9-input, 8-output, 715-term surrogate of the flight core's criterion
//! benchmark (3 navigated + 6 uncertain inputs), in both decision slots,
//! with limits asking for 256 (deployment) and 1,024 (braking) quasi-Monte
//! Carlo samples and a settle boundary. The committed images must equal
//! what this test builds; `FIRMWARE_TABLES_BLESS=1` rewrites them.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use tables::{InputRole, LimitsTable, Measure, SurfaceModel, SurrogateTable};
use test_support::{SplitMix64, random_surrogate, to_f32};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/firmware/tables");

fn bench_surrogate() -> SurrogateTable<f32> {
    let mut rng = SplitMix64::new(42);
    let mut table = to_f32(&random_surrogate(&mut rng, 9, 8, 4, &[Measure::Uniform]));
    for (k, input) in table.inputs.iter_mut().enumerate() {
        if k < 3 {
            input.role = InputRole::Navigated;
        } else {
            input.measure = Measure::TruncatedGaussian { k_sigma: 3.0 };
        }
    }
    table.check().unwrap();
    table
}

fn limits(surrogate_id: u16, sample_count: u16) -> LimitsTable {
    LimitsTable {
        surrogate_id,
        settle_boundary_id: SurfaceModel::NominalRocks.id(),
        landing_position_outputs: [0, 1, 2],
        touchdown_speed_output: 3,
        impact_angle_output: 4,
        target_site_m: [0.0, 0.0, 0.0],
        max_miss_distance_m: 100.0,
        max_mean_touchdown_speed_m_s: 1.0,
        max_mean_impact_angle_deg: 45.0,
        max_footprint_3sigma_m: 50.0,
        min_settle_probability: 0.5,
        sample_count,
    }
}

#[test]
fn the_firmware_s_benchmark_tables_are_up_to_date() {
    let surrogate = bench_surrogate();
    assert_eq!(surrogate.n_terms, 715);
    let images = [
        (
            "surrogate_deployment.bin",
            test_support::image(&surrogate, 0),
        ),
        ("surrogate_braking.bin", test_support::image(&surrogate, 1)),
        (
            "limits_deployment.bin",
            test_support::image(&limits(0, 256), 0),
        ),
        (
            "limits_braking.bin",
            test_support::image(&limits(1, 1024), 1),
        ),
        (
            "settle_boundary.bin",
            test_support::image(
                &test_support::flat_settle_boundary(0.5),
                SurfaceModel::NominalRocks.id(),
            ),
        ),
    ];
    for (name, image) in images {
        let path = format!("{DIR}/{name}");
        if std::env::var_os("FIRMWARE_TABLES_BLESS").is_some() {
            std::fs::write(&path, &image).unwrap();
        }
        let committed = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{path}: {e} (bless with FIRMWARE_TABLES_BLESS=1)"));
        assert!(
            committed == image,
            "{name} is stale: rewrite with FIRMWARE_TABLES_BLESS=1 cargo test -p hil-sim --test firmware_tables"
        );
        // Every image loads into a store.
        let mut store = test_support::store();
        store.install(&image).unwrap();
    }
}

/// The on-target test suite compares each section of the checks with the
/// host's fingerprint in `hil-sim/firmware/tests/expected.txt`: that file
/// must be what the host computes today.
#[test]
fn the_on_target_tests_expect_what_the_host_computes() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/firmware/tests/expected.txt");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_firmware-reference"))
        .arg("--expected")
        .output()
        .unwrap();
    assert!(output.status.success(), "the host's checks fail");
    let computed = String::from_utf8(output.stdout).unwrap();
    if std::env::var_os("FIRMWARE_TABLES_BLESS").is_some() {
        std::fs::write(path, &computed).unwrap();
    }
    let committed = std::fs::read_to_string(path).unwrap();
    assert!(
        committed == computed,
        "{path} is stale:\n{computed}rewrite with FIRMWARE_TABLES_BLESS=1 cargo test -p hil-sim --test firmware_tables"
    );
}
