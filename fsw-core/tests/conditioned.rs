//! The decision's conditioned surrogate against the closed-form moments of
//! the whole table (`moments_with_marginals`, the former decision path,
//! kept as the oracle and run in f64 on the same f32 coefficients), its
//! samples against the evaluator, and the cancellation it removes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use fsw_core::conditioned::{
    ConditionError, DecisionWorkspace, MAX_CONDITIONED_TERMS, SAMPLE_LANES,
};
use fsw_core::measure::Marginal;
use fsw_core::moments::moments_with_marginals;
use fsw_core::surrogate::SurrogateView;
use fsw_core::{DecisionPoint, Reasons, decide_with_tables};
use tables::{InputRole, LimitsTable, Measure, SurrogateTable};
use test_support::{SplitMix64, decision_limits, flat_settle_boundary, input, output};

/// The same table in f64 (every coefficient and box edge exact).
fn to_f64(table: &SurrogateTable<f32>) -> SurrogateTable<f64> {
    let inputs: Vec<_> = table
        .inputs
        .iter()
        .map(|i| i.map_scalar(f64::from))
        .collect();
    let outputs: Vec<_> = table
        .outputs
        .iter()
        .map(|o| o.map_scalar(f64::from))
        .collect();
    let mut out = SurrogateTable::new(&inputs, &outputs, table.max_degree).unwrap();
    for t in 0..usize::from(table.n_terms) {
        let c: Vec<f64> = table
            .term_coefficients(t)
            .unwrap()
            .iter()
            .map(|&c| f64::from(c))
            .collect();
        out.push_term(table.multi_index(t).unwrap(), &c).unwrap();
    }
    out
}

/// A random f32 table: `navigated` navigated inputs first, then
/// `uncertain` uncertain ones with the given measures, total degree
/// `degree`, 5 outputs.
fn random_table(
    rng: &mut SplitMix64,
    navigated: usize,
    uncertain: usize,
    degree: u8,
    measures: &[Measure],
) -> SurrogateTable<f32> {
    let mut table = test_support::to_f32(&test_support::random_surrogate(
        rng,
        navigated + uncertain,
        5,
        degree,
        measures,
    ));
    for (k, spec) in table.inputs.iter_mut().enumerate() {
        if k < navigated {
            spec.role = InputRole::Navigated;
        }
    }
    table
}

/// Marginals: navigated inputs fixed at `t_navigated`, the others over
/// their measure.
fn marginals<S: Copy>(table: &SurrogateTable<f32>, t_navigated: &[S]) -> Vec<Marginal<S>> {
    let mut fixed = t_navigated.iter();
    table
        .inputs
        .iter()
        .map(|spec| match spec.role {
            InputRole::Navigated => Marginal::Fixed(*fixed.next().unwrap()),
            InputRole::Uncertain => Marginal::Measure(spec.measure),
        })
        .collect()
}

/// Means of the five decision outputs and the landing-position covariance:
/// the conditioned ones (f32), then the oracle's (f64).
type BothMoments = ([f32; 5], [[f32; 3]; 3], [f64; 5], [[f64; 3]; 3]);

/// Conditioned means and position covariance of `table` at mapped
/// navigated values `t`, and the f64 oracle's.
fn both(workspace: &mut DecisionWorkspace, table: &SurrogateTable<f32>, t: &[f32]) -> BothMoments {
    let view = SurrogateView::of_table(table).unwrap();
    workspace
        .condition(&view, &marginals(table, t), [0, 1, 2, 3, 4])
        .unwrap();
    let conditioned = workspace.moments().unwrap();
    let wide = to_f64(table);
    let view64 = SurrogateView::of_table(&wide).unwrap();
    let t64: Vec<f64> = t.iter().map(|&v| f64::from(v)).collect();
    let oracle = moments_with_marginals(&view64, &marginals(table, &t64)).unwrap();
    let mean: [f64; 5] = core::array::from_fn(|o| oracle.mean[o]);
    let covariance: [[f64; 3]; 3] =
        core::array::from_fn(|a| core::array::from_fn(|b| oracle.covariance[a][b]));
    (
        conditioned.mean,
        conditioned.position_covariance,
        mean,
        covariance,
    )
}

/// Σ|c| of output `o` (the scale of its rounding error).
fn coefficient_sum(table: &SurrogateTable<f32>, o: usize) -> f64 {
    (0..usize::from(table.n_terms))
        .map(|t| f64::from(table.term_coefficients(t).unwrap()[o].abs()))
        .sum()
}

#[test]
fn conditioned_moments_equal_the_closed_form_to_f32_rounding() {
    let mut rng = SplitMix64::new(11);
    let mut workspace = Box::new(DecisionWorkspace::new());
    let gaussian = Measure::TruncatedGaussian { k_sigma: 3.0 };
    let cases: [(usize, usize, u8, &[Measure]); 6] = [
        (3, 6, 4, &[gaussian]),
        (6, 4, 4, &[Measure::Uniform, gaussian]),
        (1, 1, 6, &[Measure::Arcsine]),
        (2, 3, 3, &[Measure::Uniform, Measure::Arcsine, gaussian]),
        (0, 4, 3, &[Measure::TruncatedGaussian { k_sigma: 1.0 }]),
        (3, 2, 6, &[Measure::TruncatedGaussian { k_sigma: 6.0 }]),
    ];
    let epsilon = f64::from(f32::EPSILON);
    let mut worst_mean = 0.0f64;
    let mut worst_covariance = 0.0f64;
    for (navigated, uncertain, degree, measures) in cases {
        for _ in 0..4 {
            let table = random_table(&mut rng, navigated, uncertain, degree, measures);
            let t: Vec<f32> = (0..navigated)
                .map(|_| rng.range(-1.0, 1.0) as f32)
                .collect();
            let (mean, covariance, oracle_mean, oracle_covariance) =
                both(&mut workspace, &table, &t);
            for o in 0..5 {
                let scale = coefficient_sum(&table, o);
                let error = (f64::from(mean[o]) - oracle_mean[o]).abs() / scale;
                worst_mean = worst_mean.max(error / epsilon);
                assert!(
                    error < 8.0 * epsilon,
                    "{navigated}+{uncertain} deg {degree}: mean {o}"
                );
            }
            for a in 0..3 {
                for b in 0..3 {
                    let scale = coefficient_sum(&table, a) * coefficient_sum(&table, b);
                    let error =
                        (f64::from(covariance[a][b]) - oracle_covariance[a][b]).abs() / scale;
                    worst_covariance = worst_covariance.max(error / epsilon);
                    assert!(
                        error < 8.0 * epsilon,
                        "{navigated}+{uncertain} deg {degree}: covariance {a}{b}: {} against {}",
                        covariance[a][b],
                        oracle_covariance[a][b]
                    );
                }
                assert!(covariance[a][a] >= 0.0);
            }
        }
    }
    // The errors seen, in units of ε · Σ|c| (resp. ε · Σ|c_a| Σ|c_b|).
    println!("worst mean error {worst_mean:.2} ε, worst covariance error {worst_covariance:.2} ε");
}

#[test]
fn tables_out_of_canonical_order_or_with_gaps_condition_the_same() {
    let mut rng = SplitMix64::new(5);
    let table = random_table(
        &mut rng,
        2,
        3,
        3,
        &[
            Measure::TruncatedGaussian { k_sigma: 3.0 },
            Measure::Uniform,
        ],
    );
    let mut workspace = Box::new(DecisionWorkspace::new());
    let t = [0.3f32, -0.7];
    // Reversed term order, and with every term of uncertain degree 1 in
    // the last input removed (a set that is not closed downwards).
    let mut reversed =
        SurrogateTable::new(&table.inputs, &table.outputs, table.max_degree).unwrap();
    let mut gapped = reversed.clone();
    for term in (0..usize::from(table.n_terms)).rev() {
        let index = table.multi_index(term).unwrap();
        let coefficients = table.term_coefficients(term).unwrap();
        reversed.push_term(index, coefficients).unwrap();
        if index[4] != 1 {
            gapped.push_term(index, coefficients).unwrap();
        }
    }
    for candidate in [&reversed, &gapped] {
        let (mean, covariance, oracle_mean, oracle_covariance) =
            both(&mut workspace, candidate, &t);
        for o in 0..5 {
            let scale = coefficient_sum(candidate, o);
            assert!((f64::from(mean[o]) - oracle_mean[o]).abs() < 8.0 * 1.2e-7 * scale);
        }
        for a in 0..3 {
            for b in 0..3 {
                let scale = coefficient_sum(candidate, a) * coefficient_sum(candidate, b);
                assert!(
                    (f64::from(covariance[a][b]) - oracle_covariance[a][b]).abs()
                        < 8.0 * 1.2e-7 * scale
                );
            }
        }
    }
    // 2 navigated + 3 uncertain at total degree 3: the 56 terms collapse
    // onto the C(6, 3) = 20 uncertain multi-indices.
    let view = SurrogateView::of_table(&table).unwrap();
    workspace
        .condition(&view, &marginals(&table, &t), [0, 1, 2, 3, 4])
        .unwrap();
    assert_eq!((table.n_terms, workspace.n_terms()), (56, 20));
}

#[test]
fn samples_of_the_conditioned_surrogate_are_the_surrogate_s_values() {
    let mut rng = SplitMix64::new(3);
    let table = random_table(&mut rng, 3, 4, 4, &[Measure::Uniform]);
    let view = SurrogateView::of_table(&table).unwrap();
    let mut workspace = Box::new(DecisionWorkspace::new());
    let t_navigated = [0.25f32, -0.5, 0.9];
    workspace
        .condition(&view, &marginals(&table, &t_navigated), [0, 1, 2, 3, 4])
        .unwrap();
    let speed_scale = coefficient_sum(&table, 3);
    let angle_scale = coefficient_sum(&table, 4);
    for _ in 0..50 {
        let t_uncertain: [f32; 4] = core::array::from_fn(|_| rng.range(-1.0, 1.0) as f32);
        let (speed, angle) = workspace.speed_and_angle(&t_uncertain);
        let mut all = [0.0f32; 7];
        all[..3].copy_from_slice(&t_navigated);
        all[3..].copy_from_slice(&t_uncertain);
        let mut out = [0.0f32; 5];
        view.evaluate_unit(&all, &mut out).unwrap();
        assert!(f64::from((speed - out[3]).abs()) < 8.0 * 1.2e-7 * speed_scale);
        assert!(f64::from((angle - out[4]).abs()) < 8.0 * 1.2e-7 * angle_scale);
    }
}

#[test]
fn samples_in_lanes_are_each_sample_alone_bit_for_bit() {
    let mut rng = SplitMix64::new(11);
    let table = random_table(
        &mut rng,
        3,
        4,
        4,
        &[
            Measure::TruncatedGaussian { k_sigma: 2.0 },
            Measure::Arcsine,
        ],
    );
    let view = SurrogateView::of_table(&table).unwrap();
    let mut workspace = Box::new(DecisionWorkspace::new());
    workspace
        .condition(
            &view,
            &marginals(&table, &[0.1, -0.7, 0.4]),
            [0, 1, 2, 3, 4],
        )
        .unwrap();
    for _ in 0..20 {
        let mut lanes = [[0.0f32; SAMPLE_LANES]; 4];
        for position in lanes.iter_mut() {
            for value in position.iter_mut() {
                *value = rng.range(-1.0, 1.0) as f32;
            }
        }
        let (speeds, angles) = workspace.speed_and_angle_lanes(&lanes);
        for lane in 0..SAMPLE_LANES {
            let alone: [f32; 4] = core::array::from_fn(|position| lanes[position][lane]);
            let (speed, angle) = workspace.speed_and_angle(&alone);
            assert_eq!(speed.to_bits(), speeds[lane].to_bits(), "lane {lane}");
            assert_eq!(angle.to_bits(), angles[lane].to_bits(), "lane {lane}");
        }
    }
}

/// The case of the flight-core issue: nav ∈ [−1, 3] (uniform, navigated),
/// cor ∈ [0.55, 0.85] (uniform, uncertain), z = 0.3·T₀(nav)T₁(cor) −
/// 0.3·T₁(nav)T₁(cor), at nav = 2.99963. The true variance of z is
/// (0.3 (1 − t̂))² / 3 ≈ 4e−9 m²; the double sum cancelled to a negative
/// value in f32 (NUMERICAL_FAILURE | FOOTPRINT); the sum of squares cannot.
#[test]
fn a_near_cancelling_variance_stays_non_negative_and_the_decision_is_go() {
    let mut table = SurrogateTable::new(
        &[
            input("nav", -1.0f32, 3.0, Measure::Uniform, InputRole::Navigated),
            input("cor", 0.55f32, 0.85, Measure::Uniform, InputRole::Uncertain),
        ],
        &[
            output("land_x", "m", 0.0f32),
            output("land_y", "m", 0.0),
            output("land_z", "m", 0.0),
            output("v_land", "m/s", 0.0),
            output("theta_land", "deg", 0.0),
        ],
        1,
    )
    .unwrap();
    table
        .push_term(&[0, 0], &[10.0, 87.0, 0.0, 0.05, 10.0])
        .unwrap();
    table
        .push_term(&[0, 1], &[0.0, 0.0, 0.3, 0.0, 0.0])
        .unwrap();
    table
        .push_term(&[1, 1], &[0.0, 0.0, -0.3, 0.0, 0.0])
        .unwrap();
    let limits: LimitsTable = decision_limits();
    let boundary = flat_settle_boundary(0.055);
    let navigated = 2.99963f32;

    // The former path, the double sum in f32: a negative variance.
    let view = SurrogateView::of_table(&table).unwrap();
    let t = view.map_input(0, navigated).unwrap();
    let old = moments_with_marginals(
        &view,
        &[Marginal::Fixed(t), Marginal::Measure(Measure::Uniform)],
    )
    .unwrap();
    assert!(old.covariance[2][2] < 0.0, "{}", old.covariance[2][2]);

    let mut workspace = Box::new(DecisionWorkspace::new());
    let decision = decide_with_tables(
        &mut workspace,
        DecisionPoint::Deployment,
        &table,
        &limits,
        &boundary,
        &[navigated],
    );
    assert_eq!(decision.reasons, Reasons::NONE, "{decision:?}");
    assert!(decision.go);
    let footprint = decision.statistics.unwrap().footprint_3sigma_m;
    let exact = 3.0 * 0.3 * (1.0 - f64::from(t)) / 3.0f64.sqrt();
    assert!(
        (f64::from(footprint) - exact).abs() < 1e-3 * exact,
        "{footprint} against {exact}"
    );
}

#[test]
fn an_expansion_over_the_capacity_is_refused_never_truncated() {
    let mut rng = SplitMix64::new(9);
    // 5 uncertain inputs at total degree 7: C(12, 7) = 792 terms.
    let table = random_table(&mut rng, 0, 5, 7, &[Measure::Uniform]);
    assert!(usize::from(table.n_terms) > MAX_CONDITIONED_TERMS);
    let view = SurrogateView::of_table(&table).unwrap();
    let mut workspace = Box::new(DecisionWorkspace::new());
    assert_eq!(
        workspace.condition(&view, &marginals(&table, &[] as &[f32]), [0, 1, 2, 3, 4]),
        Err(ConditionError::Capacity)
    );
    let limits = decision_limits();
    let decision = decide_with_tables(
        &mut workspace,
        DecisionPoint::Deployment,
        &table,
        &limits,
        &flat_settle_boundary(0.055),
        &[],
    );
    assert_eq!(decision.reasons, Reasons::CONDITIONED_CAPACITY);
    // The same inputs with two of them navigated: 792 terms collapse onto
    // C(10, 7) = 120 and the decision has its statistics.
    let mut conditioned = table.clone();
    for spec in conditioned.inputs.iter_mut().take(2) {
        spec.role = InputRole::Navigated;
    }
    let decision = decide_with_tables(
        &mut workspace,
        DecisionPoint::Deployment,
        &conditioned,
        &limits,
        &flat_settle_boundary(0.055),
        &[conditioned.inputs[0].lo, conditioned.inputs[1].hi],
    );
    assert!(decision.statistics.is_some(), "{decision:?}");
    assert_eq!(workspace.n_terms(), 120);
}

/// Edge cases of the conditioning: every input navigated (one conditioned
/// term, no uncertainty: a zero covariance), every input uncertain, and
/// a constant table (degree 0); each agrees with the oracle.
#[test]
fn all_navigated_all_uncertain_and_constant_tables_condition_correctly() {
    let mut rng = SplitMix64::new(23);
    let mut workspace = Box::new(DecisionWorkspace::new());
    for (navigated, uncertain, degree) in [(3, 0, 3), (0, 3, 3), (2, 2, 0)] {
        let table = random_table(&mut rng, navigated, uncertain, degree, &[Measure::Uniform]);
        let t: Vec<f32> = (0..navigated)
            .map(|_| rng.range(-1.0, 1.0) as f32)
            .collect();
        let (mean, covariance, oracle_mean, oracle_covariance) = both(&mut workspace, &table, &t);
        for o in 0..5 {
            let scale = coefficient_sum(&table, o).max(1e-30);
            assert!((f64::from(mean[o]) - oracle_mean[o]).abs() < 8.0 * 1.2e-7 * scale);
        }
        for a in 0..3 {
            for b in 0..3 {
                let scale = (coefficient_sum(&table, a) * coefficient_sum(&table, b)).max(1e-30);
                assert!(
                    (f64::from(covariance[a][b]) - oracle_covariance[a][b]).abs()
                        < 8.0 * 1.2e-7 * scale
                );
                if uncertain == 0 || degree == 0 {
                    assert_eq!(
                        covariance[a][b], 0.0,
                        "{navigated}+{uncertain} deg {degree}"
                    );
                }
            }
        }
        if uncertain == 0 || degree == 0 {
            assert_eq!(workspace.n_terms(), 1);
        }
        let mut limits = decision_limits();
        limits.sample_count = 64;
        let decision = decide_with_tables(
            &mut workspace,
            DecisionPoint::Deployment,
            &table,
            &limits,
            &flat_settle_boundary(0.055),
            &table.inputs[..navigated]
                .iter()
                .map(|s| 0.5 * (s.lo + s.hi))
                .collect::<Vec<_>>(),
        );
        assert!(decision.statistics.is_some(), "{decision:?}");
        assert!(!decision.reasons.contains(Reasons::NUMERICAL_FAILURE));
    }
}
