//! The `fast-math` decisions (`cargo test -p fsw-core --features fast-math
//! --test fast_math`): the error of the fast functions is inside what the
//! decision adds to its margins, on the 715-term benchmark tables.
#![cfg(feature = "fast-math")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use fsw_core::measure::{Marginal, SampleMap};
use fsw_core::sobol::Sobol;
use fsw_core::{DecisionPoint, DecisionWorkspace, decide, math};
use tables::{InputRole, SurrogateTable};

const SURROGATE: &[u8] = include_bytes!("../../hil-sim/firmware/tables/surrogate_deployment.bin");
const IMAGES: [&[u8]; 5] = [
    SURROGATE,
    include_bytes!("../../hil-sim/firmware/tables/surrogate_braking.bin"),
    include_bytes!("../../hil-sim/firmware/tables/limits_deployment.bin"),
    include_bytes!("../../hil-sim/firmware/tables/limits_braking.bin"),
    include_bytes!("../../hil-sim/firmware/tables/settle_boundary.bin"),
];

/// Navigated states across the box.
fn navigated_states(table: &SurrogateTable<f32>) -> Vec<[f32; 3]> {
    let navigated: Vec<_> = table
        .inputs
        .iter()
        .filter(|i| i.role == InputRole::Navigated)
        .collect();
    (0..5)
        .map(|case| {
            std::array::from_fn(|k| {
                let fraction = ((case * 3 + k * 2) % 7) as f32 / 6.0;
                navigated[k].lo + (navigated[k].hi - navigated[k].lo) * fraction
            })
        })
        .collect()
}

#[test]
fn every_sample_moves_less_than_the_margin_it_adds() {
    let (_, table) = tables::decode::<SurrogateTable<f32>>(SURROGATE).unwrap();
    let view = fsw_core::SurrogateView::of_table(&table).unwrap();
    let mut workspace = Box::new(DecisionWorkspace::new());
    let sobol = Sobol::new();
    for navigated in navigated_states(&table) {
        let mut values = navigated.iter();
        let marginals: Vec<Marginal<f32>> = table
            .inputs
            .iter()
            .enumerate()
            .map(|(k, spec)| match spec.role {
                InputRole::Navigated => {
                    Marginal::Fixed(view.map_input(k, *values.next().unwrap()).unwrap())
                }
                InputRole::Uncertain => Marginal::Measure(spec.measure),
            })
            .collect();
        workspace
            .condition(&view, &marginals, [0, 1, 2, 3, 4])
            .unwrap();
        let (speed_effect, angle_effect) = workspace.sample_map_effect();
        assert!(speed_effect > 0.0 && angle_effect > 0.0);
        let n = workspace.n_uncertain();
        let maps: Vec<SampleMap> = (0..n)
            .map(|k| SampleMap::new(workspace.measure(k).unwrap()))
            .collect();
        let mut state = vec![0u32; n];
        let (mut worst_speed, mut worst_angle) = (0.0f32, 0.0f32);
        for index in 0..1024u32 {
            if index > 0 {
                sobol.advance(&mut state, index);
            }
            let u: Vec<f32> = state.iter().map(|&b| Sobol::unit_f32(b)).collect();
            let fast: Vec<f32> = maps.iter().zip(&u).map(|(m, &u)| m.apply(u)).collect();
            let exact: Vec<f32> = maps.iter().zip(&u).map(|(m, &u)| m.apply_libm(u)).collect();
            let (speed_fast, angle_fast) = workspace.speed_and_angle(&fast);
            let (speed_exact, angle_exact) = workspace.speed_and_angle(&exact);
            worst_speed = worst_speed.max((speed_fast - speed_exact).abs());
            worst_angle = worst_angle.max((angle_fast - angle_exact).abs());
        }
        assert!(
            worst_speed <= speed_effect && worst_angle <= angle_effect,
            "speed {worst_speed} ≤ {speed_effect}, angle {worst_angle} ≤ {angle_effect}"
        );
    }
}

#[test]
fn the_margins_bound_the_exact_statistics() {
    let mut store = fsw_core::host_store();
    for image in IMAGES {
        store.install(image).unwrap();
    }
    let (_, table) = tables::decode::<SurrogateTable<f32>>(SURROGATE).unwrap();
    let limits = store
        .active_limits(DecisionPoint::Deployment)
        .unwrap()
        .table;
    let mut workspace = Box::new(DecisionWorkspace::new());
    for navigated in navigated_states(&table) {
        let decision = decide(
            &store,
            &mut workspace,
            DecisionPoint::Deployment,
            &navigated,
        );
        let (Some(statistics), Some(margins)) = (decision.statistics, decision.margins) else {
            panic!("{decision:?}");
        };
        // The miss distance with libm's square root, and the position error.
        let [mx, my, mz] = statistics.mean_landing_position_m;
        let [tx, ty, tz] = limits.target_site_m;
        let exact_miss =
            libm::sqrtf((mx - tx) * (mx - tx) + (my - ty) * (my - ty) + (mz - tz) * (mz - tz));
        let [px, py, pz] = limits.landing_position_outputs;
        let e = |o: u8| table.outputs[usize::from(o)].error_bound;
        let position_error = libm::sqrtf(e(px) * e(px) + e(py) * e(py) + e(pz) * e(pz));
        let exact_margin = limits.max_miss_distance_m - (exact_miss + position_error);
        assert!(
            margins.miss_distance_m <= exact_margin,
            "{} > {exact_margin}",
            margins.miss_distance_m
        );
        assert!(statistics.settle_probability.is_finite());
        const { assert!(math::FAST_MATH) };
    }
}
