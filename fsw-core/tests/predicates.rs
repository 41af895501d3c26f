//! Go/no-go predicates: every NO-GO reason, and the GO/NO-GO boundary
//! exactly where each limit says.

use fsw_core::decision::largest_eigenvalue_symmetric3;
use fsw_core::{Decision, DecisionPoint, DecisionWorkspace, Reasons, decide, decide_with_tables};
use tables::{LimitsTable, SettleBoundaryTable, SurrogateTable};
use test_support::{
    decision_limits as limits, flat_settle_boundary, install,
    linear_decision_surrogate as surrogate,
};

/// v_max = 0.055 m/s at every angle in [0°, 90°].
fn boundary() -> SettleBoundaryTable {
    flat_settle_boundary(0.055)
}

fn decide_tables(
    s: &SurrogateTable<f32>,
    l: &LimitsTable,
    b: &SettleBoundaryTable,
    nav: &[f32],
) -> Decision {
    decide_with_tables(
        &mut DecisionWorkspace::new(),
        DecisionPoint::Deployment,
        s,
        l,
        b,
        nav,
    )
}

#[test]
fn nominal_case_is_go_with_the_analytic_statistics() {
    let decision = decide_tables(&surrogate(0.0, 0.0, 0.0), &limits(), &boundary(), &[0.25]);
    assert!(decision.go, "{decision:?}");
    assert_eq!(decision.reasons, Reasons::NONE);
    let s = decision.statistics.unwrap();
    assert_eq!(s.mean_landing_position_m, [11.25, 87.0, 0.0]);
    assert_eq!(s.miss_distance_m, 1.25);
    assert!((s.mean_touchdown_speed_m_s - 0.05).abs() < 1e-8);
    assert_eq!(s.mean_impact_angle_deg, 11.25);
    assert!((s.footprint_3sigma_m - 3.0 * (4.0f32 / 3.0).sqrt()).abs() < 1e-5);
    // Speed uniform on [0.04, 0.06], settles below 0.055: P = 3/4.
    assert!(
        (s.settle_probability - 0.75).abs() <= 2.0 / 1024.0,
        "{}",
        s.settle_probability
    );
    assert_eq!(s.samples, 1024);
}

#[test]
fn error_bounds_are_added_as_margin() {
    // e_v = 2.5 mm/s: settles only below 0.0525 → P = 5/8.
    let decision = decide_tables(
        &surrogate(0.5, 0.0025, 1.0),
        &limits(),
        &boundary(),
        &[0.25],
    );
    let s = decision.statistics.unwrap();
    assert!((s.settle_probability - 0.625).abs() <= 2.0 / 1024.0);
    let m = decision.margins.unwrap();
    assert_eq!(m.miss_distance_m, 100.0 - (1.25 + 0.5));
    assert_eq!(m.impact_angle_deg, 25.0 - (11.25 + 1.0));
    assert!((m.footprint_3sigma_m - (50.0 - 3.0 * ((4.0f32 / 3.0).sqrt() + 0.5))).abs() < 1e-5);
    // A settle boundary's own error and an angle error (through the slope
    // bound of v_max) count too: v_max = 0.055 + 0.009 T_1, slope bound
    // 0.009 / 45 per degree; with e_θ = 1°, margin 0.0002 + e_b.
    let sloped = SettleBoundaryTable {
        coefficients_m_s: heapless::Vec::from_slice(&[0.055, 0.009]).unwrap(),
        error_bound_m_s: 0.0003,
        ..boundary()
    };
    let with_slope = decide_tables(&surrogate(0.0, 0.0, 1.0), &limits(), &sloped, &[0.25]);
    // v_max(11.25°) = 0.055 + 0.009·(11.25/45 − 1) = 0.04825; threshold
    // 0.04825 − 0.0005 = 0.04775 → P = (0.04775 − 0.04)/0.02 = 0.3875.
    let p = with_slope.statistics.unwrap().settle_probability;
    assert!((p - 0.3875).abs() <= 2.0 / 1024.0, "{p}");
}

#[test]
fn every_limit_switches_exactly_at_its_value() {
    let s = surrogate(0.5, 0.001, 1.0);
    let b = boundary();
    let base = decide_tables(&s, &limits(), &b, &[0.25]);
    let stats = base.statistics.unwrap();
    let e_r = 0.5f32;
    type SetLimit = Box<dyn Fn(&mut LimitsTable, bool)>;
    let cases: [(&str, Reasons, SetLimit); 5] = [
        (
            "miss",
            Reasons::MISS_DISTANCE,
            Box::new(move |l, over| {
                let at = stats.miss_distance_m + e_r;
                l.max_miss_distance_m = if over { at.next_down() } else { at };
            }),
        ),
        (
            "speed",
            Reasons::MEAN_TOUCHDOWN_SPEED,
            Box::new(move |l, over| {
                let at = stats.mean_touchdown_speed_m_s + 0.001;
                l.max_mean_touchdown_speed_m_s = if over { at.next_down() } else { at };
            }),
        ),
        (
            "angle",
            Reasons::MEAN_IMPACT_ANGLE,
            Box::new(move |l, over| {
                let at = stats.mean_impact_angle_deg + 1.0;
                l.max_mean_impact_angle_deg = if over { at.next_down() } else { at };
            }),
        ),
        (
            "footprint",
            Reasons::FOOTPRINT,
            Box::new(move |l, over| {
                let at = 3.0 * (stats.footprint_3sigma_m / 3.0 + e_r);
                l.max_footprint_3sigma_m = if over { at.next_down() } else { at };
            }),
        ),
        (
            "settle",
            Reasons::SETTLE_PROBABILITY,
            Box::new(move |l, over| {
                let at = stats.settle_probability;
                l.min_settle_probability = if over { at.next_up() } else { at };
            }),
        ),
    ];
    for (what, reason, set) in cases {
        let mut on_limit = limits();
        set(&mut on_limit, false);
        let decision = decide_tables(&s, &on_limit, &b, &[0.25]);
        assert!(decision.go, "{what}: on the limit must be GO: {decision:?}");
        let mut past = limits();
        set(&mut past, true);
        let decision = decide_tables(&s, &past, &b, &[0.25]);
        assert!(!decision.go, "{what}: past the limit must be NO-GO");
        assert_eq!(decision.reasons, reason, "{what}: only its own reason");
        assert!(decision.statistics.is_some());
    }
    // Several violations at once are all reported.
    let strict = LimitsTable {
        max_miss_distance_m: 0.1,
        max_mean_impact_angle_deg: 1.0,
        min_settle_probability: 1.0,
        ..limits()
    };
    let decision = decide_tables(&s, &strict, &b, &[0.25]);
    assert!(decision.reasons.contains(Reasons::MISS_DISTANCE));
    assert!(decision.reasons.contains(Reasons::MEAN_IMPACT_ANGLE));
    assert!(decision.reasons.contains(Reasons::SETTLE_PROBABILITY));
    assert!(!decision.reasons.contains(Reasons::FOOTPRINT));
}

#[test]
fn bad_inputs_are_no_go_and_never_extrapolated() {
    let (s, l, b) = (surrogate(0.0, 0.0, 0.0), limits(), boundary());
    for (navigated, reason) in [
        (vec![f32::NAN], Reasons::NON_FINITE_INPUT),
        (vec![f32::INFINITY], Reasons::NON_FINITE_INPUT),
        (vec![f32::NEG_INFINITY], Reasons::NON_FINITE_INPUT),
        (vec![1.0f32.next_up()], Reasons::INPUT_OUTSIDE_BOX),
        (vec![-1.5], Reasons::INPUT_OUTSIDE_BOX),
        (vec![], Reasons::INPUT_COUNT),
        (vec![0.0, 0.0], Reasons::INPUT_COUNT),
    ] {
        let decision = decide_tables(&s, &l, &b, &navigated);
        assert!(!decision.go);
        assert!(
            decision.reasons.contains(reason),
            "{navigated:?}: {decision:?}"
        );
        assert!(decision.statistics.is_none());
    }
    // The box edges themselves are inside.
    assert!(decide_tables(&s, &l, &b, &[-1.0]).reasons.is_empty());
    assert!(decide_tables(&s, &l, &b, &[1.0]).reasons.is_empty());
    // Limits naming an output the surrogate lacks.
    let mismatched = LimitsTable {
        impact_angle_output: 6,
        ..limits()
    };
    assert_eq!(
        decide_tables(&s, &mismatched, &b, &[0.0]).reasons,
        Reasons::TABLE_MISMATCH
    );
}

#[test]
fn missing_tables_are_no_go_with_their_reason() {
    let mut store = test_support::store();
    let point = DecisionPoint::Deployment;
    assert_eq!(
        decide(&store, &mut DecisionWorkspace::new(), point, &[0.0]).reasons,
        Reasons::NO_LIMITS
    );
    assert_eq!(
        decide(&store, &mut DecisionWorkspace::new(), point, &[f32::NAN]).reasons,
        Reasons(Reasons::NO_LIMITS.0 | Reasons::NON_FINITE_INPUT.0)
    );
    install(&mut store, 0, &limits());
    assert_eq!(
        decide(&store, &mut DecisionWorkspace::new(), point, &[0.0]).reasons,
        Reasons(Reasons::NO_SURROGATE.0 | Reasons::NO_SETTLE_BOUNDARY.0)
    );
    install(&mut store, 0, &surrogate(0.0, 0.0, 0.0));
    assert_eq!(
        decide(&store, &mut DecisionWorkspace::new(), point, &[0.0]).reasons,
        Reasons::NO_SETTLE_BOUNDARY
    );
    install(&mut store, 1, &boundary());
    let decision = decide(&store, &mut DecisionWorkspace::new(), point, &[0.25]);
    assert!(decision.go, "{decision:?}");
    assert_eq!(
        decision,
        decide_tables(&surrogate(0.0, 0.0, 0.0), &limits(), &boundary(), &[0.25])
    );
    // The braking point has its own limits table (id 1), not installed.
    assert_eq!(
        decide(
            &store,
            &mut DecisionWorkspace::new(),
            DecisionPoint::Braking,
            &[0.25]
        )
        .reasons,
        Reasons::NO_LIMITS
    );
}

#[test]
fn largest_eigenvalue_matches_known_spectra() {
    // Diagonal, and a rotated diag(4, 2, 1).
    assert_eq!(
        largest_eigenvalue_symmetric3([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0]]),
        3.0
    );
    let (c, s) = (0.6f32, 0.8f32);
    // R = rotation about z by (c, s); A = R diag(4, 2, 1) Rᵀ.
    let a = [
        [4.0 * c * c + 2.0 * s * s, (4.0 - 2.0) * c * s, 0.0],
        [(4.0 - 2.0) * c * s, 4.0 * s * s + 2.0 * c * c, 0.0],
        [0.0, 0.0, 1.0],
    ];
    assert!((largest_eigenvalue_symmetric3(a) - 4.0).abs() < 1e-5);
    // [[2, 1, 0], [1, 2, 1], [0, 1, 2]]: eigenvalues 2 − √2, 2, 2 + √2.
    let b = [[2.0, 1.0, 0.0], [1.0, 2.0, 1.0], [0.0, 1.0, 2.0]];
    assert!((largest_eigenvalue_symmetric3(b) - (2.0 + 2.0f32.sqrt())).abs() < 1e-5);
    assert_eq!(largest_eigenvalue_symmetric3([[0.0; 3]; 3]), 0.0);
}

#[test]
fn degenerate_and_huge_covariances_never_shrink_the_footprint() {
    // Entries ~1e14 overflow the cubic closed form unless scaled.
    let huge = [[1e14f32, 1e14, 0.0], [1e14, 1.04e14, 0.0], [0.0, 0.0, 0.0]];
    let lambda = largest_eigenvalue_symmetric3(huge);
    assert!(lambda.is_finite() && lambda >= 1.04e14, "{lambda}");
    assert!(largest_eigenvalue_symmetric3([[f32::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]]).is_nan());
    // Near-degenerate: never below the largest diagonal entry.
    let near = [[1.0f32, 1e-4, 0.0], [1e-4, 1.0, 1e-4], [0.0, 1e-4, 1.0]];
    assert!(largest_eigenvalue_symmetric3(near) >= 1.0);
}

#[test]
fn the_settle_boundary_is_never_used_outside_its_interval() {
    // Boundary on [0°, 20°]; predicted angle 11.25° ± 10° reaches past 20°:
    // no sample may count as settled.
    let narrow = SettleBoundaryTable {
        impact_angle_hi_deg: 20.0,
        ..boundary()
    };
    let decision = decide_tables(&surrogate(0.0, 0.0, 10.0), &limits(), &narrow, &[0.25]);
    assert_eq!(decision.statistics.unwrap().settle_probability, 0.0);
    assert!(decision.reasons.contains(Reasons::SETTLE_PROBABILITY));
    // With the interval inside, they count.
    let decision = decide_tables(&surrogate(0.0, 0.0, 5.0), &limits(), &narrow, &[0.25]);
    assert!(decision.statistics.unwrap().settle_probability > 0.7);
}

#[test]
fn tables_given_directly_are_validated() {
    let bad_limits = LimitsTable {
        sample_count: 0,
        min_settle_probability: 0.0,
        ..limits()
    };
    let decision = decide_tables(&surrogate(0.0, 0.0, 0.0), &bad_limits, &boundary(), &[0.25]);
    assert!(!decision.go);
    assert_eq!(decision.reasons, Reasons::INVALID_TABLE);
    let mut bad_surrogate = surrogate(0.0, 0.0, 0.0);
    bad_surrogate.outputs[0].error_bound = -1.0;
    let decision = decide_tables(&bad_surrogate, &limits(), &boundary(), &[0.25]);
    assert_eq!(decision.reasons, Reasons::INVALID_TABLE);
}

/// A bit flipped in storage after the tables were verified (at their
/// activation, then at the boot that restored them): the next decision is
/// a NO-GO naming the corruption, for each of the three tables it reads;
/// after another reset the image fails its CRC and is not restored.
#[test]
fn a_bit_flipped_in_a_table_after_activation_is_a_no_go() {
    use fsw_core::nv::Storage;
    use tables::TableKind;
    for (kind, id) in [
        (TableKind::Surrogate, 0),
        (TableKind::Limits, 0),
        (TableKind::SettleBoundary, 1),
    ] {
        let mut store = test_support::store();
        install(&mut store, 0, &surrogate(0.0, 0.0, 0.0));
        install(&mut store, 0, &limits());
        install(&mut store, 1, &boundary());
        assert!(store.verify_active(test_support::key(kind, id)));
        // A reset: the tables are restored (CRC verified, checksums taken).
        let mut store = fsw_core::store::TableStore::open(store.into_storage())
            .unwrap()
            .0;
        let mut workspace = DecisionWorkspace::new();
        let before = decide(&store, &mut workspace, DecisionPoint::Deployment, &[0.25]);
        assert!(before.go, "{before:?}");
        let key = test_support::key(kind, id);
        let image = test_support::dump_all(&store, key).unwrap();
        assert!(store.verify_active(key));
        // One bit in the middle of the stored image.
        let at = store
            .storage()
            .contents()
            .windows(image.len())
            .position(|w| w == image.as_slice())
            .unwrap()
            + image.len() / 2;
        let flipped = store.storage().contents()[at] ^ 0x10;
        store
            .storage_mut_for_fault_injection()
            .program(at, &[flipped])
            .unwrap();
        assert!(!store.verify_active(key), "{kind:?}");
        let after = decide(&store, &mut workspace, DecisionPoint::Deployment, &[0.25]);
        assert!(!after.go, "{kind:?}: {after:?}");
        assert!(
            after.reasons.contains(Reasons::CORRUPTED_TABLE),
            "{kind:?}: {after:?}"
        );
        // After a reset the flipped image fails its CRC: not restored.
        let reopened = fsw_core::store::TableStore::open(store.into_storage())
            .unwrap()
            .0;
        assert!(reopened.active_meta(key).is_none(), "{kind:?}");
    }
}
