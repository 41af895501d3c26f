//! Tables used by the tests of this crate.
#![allow(
    dead_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing
)]

use tables::{
    InputRole, InputSpec, LimitsTable, Measure, OutputSpec, SettleBoundaryTable, SurfaceModel,
    SurrogateTable, TableMeta,
};

pub fn meta(table_id: u16) -> TableMeta {
    TableMeta {
        table_id,
        table_version: 7,
        creation_time_s: 1_790_000_000,
        provenance_digest: core::array::from_fn(|i| i as u8),
    }
}

pub fn input(name: &str, lo: f32, hi: f32, measure: Measure, role: InputRole) -> InputSpec<f32> {
    InputSpec {
        name: name.try_into().unwrap(),
        unit: "m".try_into().unwrap(),
        lo,
        hi,
        measure,
        role,
    }
}

pub fn output(name: &str, unit: &str, error_bound: f32) -> OutputSpec<f32> {
    OutputSpec {
        name: name.try_into().unwrap(),
        unit: unit.try_into().unwrap(),
        error_bound,
    }
}

/// The small surrogate pinned by the golden image: 2 inputs, 2 outputs,
/// 4 terms.
pub fn golden_surrogate() -> SurrogateTable<f32> {
    let mut table = SurrogateTable::new(
        &[
            input("dv", -1.0, 3.0, Measure::Uniform, InputRole::Navigated),
            input(
                "cor",
                0.55,
                0.85,
                Measure::TruncatedGaussian { k_sigma: 3.0 },
                InputRole::Uncertain,
            ),
        ],
        &[output("land_x", "m", 0.5), output("v_land", "m/s", 0.001)],
        3,
    )
    .unwrap();
    table.push_term(&[0, 0], &[10.0, 0.05]).unwrap();
    table.push_term(&[1, 0], &[2.5, -0.01]).unwrap();
    table.push_term(&[0, 2], &[-0.75, 0.002]).unwrap();
    table.push_term(&[3, 1], &[0.125, 1.0e-4]).unwrap();
    table
}

pub fn golden_limits() -> LimitsTable {
    LimitsTable {
        surrogate_id: 0,
        settle_boundary_id: 1,
        landing_position_outputs: [0, 1, 2],
        touchdown_speed_output: 3,
        impact_angle_output: 4,
        target_site_m: [0.0, 87.0, 0.0],
        max_miss_distance_m: 100.0,
        max_mean_touchdown_speed_m_s: 0.10,
        max_mean_impact_angle_deg: 25.0,
        max_footprint_3sigma_m: 150.0,
        min_settle_probability: 0.9,
        sample_count: 256,
    }
}

pub fn golden_settle_boundary() -> SettleBoundaryTable {
    SettleBoundaryTable {
        surface_model: SurfaceModel::NominalRocks,
        impact_angle_lo_deg: 0.0,
        impact_angle_hi_deg: 90.0,
        coefficients_m_s: heapless::Vec::from_slice(&[0.06, -0.02, 0.004]).unwrap(),
        error_bound_m_s: 0.002,
    }
}
