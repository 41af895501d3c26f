//! Unit tests of the Monte Carlo module: parameter draws against their
//! distributions, the ordered writer against a sorted reference, row
//! round trips, statistics against direct computations. No propagation.

use super::*;
use crate::contact::{OutcomeKind, ROCK_NORMAL_STREAM};
use crate::propagation::LandingCondition;
use crate::scenario::Scenario;

fn scenario() -> Scenario {
    Scenario::builtin(Scenario::DEFAULT_NAME).unwrap()
}

fn crater(speed_m_s: f64, impact_angle_deg: f64) -> LandingCondition {
    LandingCondition::at_dart_crater(speed_m_s, impact_angle_deg, 0.0)
}

fn landing_spec(speed_sigma_cm_s: f64, angle: f64, angle_sigma_deg: f64) -> CampaignSpec {
    CampaignSpec::for_scenario(
        &scenario(),
        StartSpec::Landing {
            condition: crater(0.05, angle),
            speed_sigma_cm_s,
            impact_angle_sigma_deg: angle_sigma_deg,
            azimuth_sigma_deg: 5.0,
        },
    )
}

/// Mean and unbiased variance.
fn moments(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, variance)
}

const DRAWS: u64 = 4000;

#[test]
fn restitution_is_uniform_over_the_scenario_range() {
    let spec = landing_spec(0.0, 20.0, 0.0);
    assert_eq!(
        spec.restitution,
        RestitutionSpec::Uniform {
            lower: 0.55,
            upper: 0.85
        }
    );
    let values: Vec<f64> = (0..DRAWS)
        .map(|i| draw_parameters(&spec, i, [false; 5]).unwrap().restitution)
        .collect();
    assert!(values.iter().all(|e| (0.55..0.85).contains(e)));
    // Uniform on [a, b]: mean (a + b)/2, variance w²/12, and the variance
    // of (X − μ)² is w⁴/80 − w⁴/144.
    let w: f64 = 0.30;
    let n = DRAWS as f64;
    let (mean, variance) = moments(&values);
    let mean_se = (w * w / 12.0 / n).sqrt();
    assert!((mean - 0.70).abs() < 4.0 * mean_se, "mean {mean}");
    let variance_se = ((w.powi(4) / 80.0 - w.powi(4) / 144.0) / n).sqrt();
    assert!(
        (variance - w * w / 12.0).abs() < 4.0 * variance_se,
        "variance {variance}"
    );
}

#[test]
fn fixed_restitution_is_the_same_for_every_sample() {
    let mut spec = landing_spec(0.0, 20.0, 0.0);
    spec.restitution = RestitutionSpec::Fixed(0.6);
    for i in 0..50 {
        assert_eq!(
            draw_parameters(&spec, i, [true; 5]).unwrap().restitution,
            0.6
        );
    }
}

#[test]
fn stokes_factors_are_independent_uniforms_on_the_band() {
    let mut spec = landing_spec(0.0, 20.0, 0.0);
    spec.stokes_percent = 10.0;
    let present = [true, true, true, false, true];
    let draws: Vec<StokesFactors> = (0..DRAWS)
        .map(|i| draw_parameters(&spec, i, present).unwrap().stokes)
        .collect();
    assert!(draws.iter().all(|s| s.factors[3].is_none()));
    let n = DRAWS as f64;
    let w: f64 = 0.2;
    let column = |k: usize| -> Vec<f64> { draws.iter().map(|s| s.factors[k].unwrap()).collect() };
    for k in [0, 1, 2, 4] {
        let values = column(k);
        assert!(values.iter().all(|f| (0.9..1.1).contains(f)));
        let (mean, variance) = moments(&values);
        assert!(
            (mean - 1.0).abs() < 4.0 * (w * w / 12.0 / n).sqrt(),
            "{k}: {mean}"
        );
        let variance_se = ((w.powi(4) / 80.0 - w.powi(4) / 144.0) / n).sqrt();
        assert!((variance - w * w / 12.0).abs() < 4.0 * variance_se);
    }
    // Independent: the sample correlation of C20 and C22 factors is within
    // 4/√n of zero.
    let (a, b) = (column(0), column(1));
    let (ma, va) = moments(&a);
    let (mb, vb) = moments(&b);
    let covariance = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / (n - 1.0);
    let correlation = covariance / (va * vb).sqrt();
    assert!(
        correlation.abs() < 4.0 / n.sqrt(),
        "correlation {correlation}"
    );
}

#[test]
fn varying_stokes_leaves_the_other_draws_unchanged() {
    let plain = landing_spec(1.0, 20.0, 5.0);
    let mut with_stokes = plain;
    with_stokes.stokes_percent = 10.0;
    for i in 0..100 {
        let a = draw_parameters(&plain, i, [true; 5]).unwrap();
        let b = draw_parameters(&with_stokes, i, [true; 5]).unwrap();
        assert_eq!(a.stokes, StokesFactors::default());
        assert!(b.stokes.factors.iter().all(Option::is_some));
        assert_eq!(a.restitution.to_bits(), b.restitution.to_bits());
        assert_eq!(a.start, b.start);
    }
}

#[test]
fn state_errors_are_gaussian_with_the_given_sigmas() {
    let spec = CampaignSpec::for_scenario(
        &scenario(),
        StartSpec::State {
            position_m: [2000.0, 0.0, 0.0],
            velocity_m_s: [-0.05, 0.0, 0.0],
            position_sigma_m: 10.0,
            velocity_sigma_mm_s: 2.0,
        },
    );
    let draws: Vec<([f64; 3], [f64; 3])> = (0..DRAWS)
        .map(
            |i| match draw_parameters(&spec, i, [false; 5]).unwrap().start {
                DrawnStart::State {
                    position_m,
                    velocity_m_s,
                } => (position_m, velocity_m_s),
                DrawnStart::Landing(_) => panic!("a state start draws a state"),
            },
        )
        .collect();
    let n = DRAWS as f64;
    // Normal: mean within 4σ/√n, standard deviation within 4σ/√(2n).
    let check = |values: Vec<f64>, mean: f64, sigma: f64| {
        let (m, v) = moments(&values);
        assert!(
            (m - mean).abs() < 4.0 * sigma / n.sqrt(),
            "mean {m} vs {mean}"
        );
        assert!(
            (v.sqrt() - sigma).abs() < 4.0 * sigma / (2.0 * n).sqrt(),
            "sigma {} vs {sigma}",
            v.sqrt()
        );
    };
    let nominal = [2000.0, 0.0, 0.0];
    let nominal_v = [-0.05, 0.0, 0.0];
    for k in 0..3 {
        check(draws.iter().map(|d| d.0[k]).collect(), nominal[k], 10.0);
        check(draws.iter().map(|d| d.1[k]).collect(), nominal_v[k], 2e-3);
    }
}

fn landing_draws(spec: &CampaignSpec) -> Vec<LandingCondition> {
    (0..DRAWS)
        .map(
            |i| match draw_parameters(spec, i, [false; 5]).unwrap().start {
                DrawnStart::Landing(c) => c,
                DrawnStart::State { .. } => panic!("a landing start draws a landing"),
            },
        )
        .collect()
}

#[test]
fn impact_angle_is_truncated_to_its_range() {
    // Nominal 0°, σ = 10°: the draws kept in [0°, 90°) are a half-normal,
    // mean σ√(2/π), standard deviation σ√(1 − 2/π).
    let draws = landing_draws(&landing_spec(0.0, 0.0, 10.0));
    let angles: Vec<f64> = draws.iter().map(|c| c.impact_angle_deg).collect();
    assert!(angles.iter().all(|a| (0.0..90.0).contains(a)));
    let (mean, variance) = moments(&angles);
    let pi = std::f64::consts::PI;
    let expected_mean = 10.0 * (2.0 / pi).sqrt();
    let expected_sd = 10.0 * (1.0 - 2.0 / pi).sqrt();
    let n = DRAWS as f64;
    assert!(
        (mean - expected_mean).abs() < 4.0 * expected_sd / n.sqrt(),
        "mean {mean} vs {expected_mean}"
    );
    assert!((variance.sqrt() - expected_sd).abs() < 0.05 * expected_sd);
    // Near the grazing limit the angle stays below 90°.
    let grazing = landing_draws(&landing_spec(0.0, 89.0, 30.0));
    assert!(
        grazing
            .iter()
            .all(|c| (0.0..90.0).contains(&c.impact_angle_deg))
    );
}

#[test]
fn speed_is_redrawn_until_positive_and_azimuth_is_gaussian() {
    // Nominal 5 cm/s, σ = 5 cm/s: about 16 % of the raw draws are negative.
    let draws = landing_draws(&landing_spec(5.0, 20.0, 0.0));
    assert!(draws.iter().all(|c| c.speed_m_s > 0.0));
    assert!(draws.iter().all(|c| c.impact_angle_deg == 20.0));
    assert!(
        draws
            .iter()
            .all(|c| c.latitude_deg == 0.0 && c.longitude_deg == 90.0)
    );
    let azimuths: Vec<f64> = draws.iter().map(|c| c.azimuth_deg).collect();
    let (mean, variance) = moments(&azimuths);
    let n = DRAWS as f64;
    assert!(mean.abs() < 4.0 * 5.0 / n.sqrt(), "azimuth mean {mean}");
    assert!((variance.sqrt() - 5.0).abs() < 4.0 * 5.0 / (2.0 * n).sqrt());
    // Without a sigma the nominal values come back exactly.
    let exact = landing_draws(&landing_spec(0.0, 20.0, 0.0));
    assert!(exact.iter().all(|c| c.speed_m_s == 0.05));
}

#[test]
fn draws_depend_only_on_the_run_seed_and_the_sample_index() {
    assert_ne!(PARAMETER_STREAM, ROCK_NORMAL_STREAM);
    let spec = landing_spec(1.0, 20.0, 5.0);
    let forward: Vec<SampleParameters> = (0..64)
        .map(|i| draw_parameters(&spec, i, [false; 5]).unwrap())
        .collect();
    for i in (0..64).rev() {
        assert_eq!(
            draw_parameters(&spec, i, [false; 5]).unwrap(),
            forward[i as usize]
        );
    }
    let mut reseeded = spec;
    reseeded.run_seed = 2;
    let other = draw_parameters(&reseeded, 0, [false; 5]).unwrap();
    assert_ne!(other.restitution, forward[0].restitution);
    assert_ne!(forward[0].restitution, forward[1].restitution);
}

#[test]
fn invalid_specs_name_the_parameter() {
    let cases: Vec<(CampaignSpec, &str)> = vec![
        (
            CampaignSpec {
                restitution: RestitutionSpec::Uniform {
                    lower: 0.8,
                    upper: 0.5,
                },
                ..landing_spec(0.0, 20.0, 0.0)
            },
            "restitution upper bound",
        ),
        (
            CampaignSpec {
                restitution: RestitutionSpec::Fixed(1.5),
                ..landing_spec(0.0, 20.0, 0.0)
            },
            "restitution",
        ),
        (
            CampaignSpec {
                stokes_percent: -1.0,
                ..landing_spec(0.0, 20.0, 0.0)
            },
            "stokes_percent",
        ),
        (landing_spec(-1.0, 20.0, 0.0), "speed_sigma_cm_s"),
        (landing_spec(0.0, 20.0, 200.0), "impact_angle_sigma_deg"),
        (landing_spec(0.0, 90.0, 0.0), "landing impact angle (deg)"),
        (
            CampaignSpec {
                samples: 0,
                ..landing_spec(0.0, 20.0, 0.0)
            },
            "samples",
        ),
        (
            CampaignSpec {
                span_h: 0.0,
                ..landing_spec(0.0, 20.0, 0.0)
            },
            "span_h",
        ),
    ];
    for (spec, parameter) in cases {
        match spec.validate() {
            Err(MonteCarloError::InvalidSpec { parameter: p, .. }) => assert_eq!(p, parameter),
            other => panic!("{parameter}: {other:?}"),
        }
    }
}

#[test]
fn stokes_uncertainty_needs_spherical_harmonics() {
    let ellipsoid = Scenario::from_toml_str(
        "base = \"didymos-post-impact\"\n[bodies.dimorphos.gravity]\nmodel = \"ellipsoid\"\n",
        "exact-dimorphos",
    )
    .unwrap();
    let mut spec = landing_spec(0.0, 20.0, 0.0);
    spec.stokes_percent = 10.0;
    let error = Campaign::new(&ellipsoid, spec).unwrap_err();
    assert!(
        matches!(
            error,
            MonteCarloError::StokesNeedSphericalHarmonics { model: "ellipsoid" }
        ),
        "{error}"
    );
    assert!(error.to_string().contains("spherical-harmonics"));
    // Without Stokes uncertainty the exact ellipsoid is fine.
    spec.stokes_percent = 0.0;
    assert!(Campaign::new(&ellipsoid, spec).is_ok());
    // The literature scenario's degree-4 field holds all five terms.
    spec.stokes_percent = 10.0;
    let literature = Scenario::builtin("literature").unwrap();
    let campaign = Campaign::new(&literature, spec).unwrap();
    assert_eq!(campaign.stokes_terms_varied(), [true; 5]);
}

/// A made-up result (no propagation) with every kind of field filled.
fn synthetic(sample_index: u64, outcome: OutcomeKind) -> SampleResult {
    let x = sample_index as f64;
    let start = if sample_index.is_multiple_of(2) {
        DrawnStart::Landing(crater(0.05 + 1e-3 * x, 20.0 + 0.1 * x))
    } else {
        DrawnStart::State {
            position_m: [2000.0 + x, -0.0, 1e-300],
            velocity_m_s: [-0.05, 5e-324, x / 3.0],
        }
    };
    let settled = (outcome == OutcomeKind::Settled).then_some(SettledSite {
        latitude_deg: x - 10.0,
        longitude_deg: 90.0 + x / 7.0,
        position_m: [1.0 / 3.0, -x, 2.0_f64.sqrt()],
    });
    SampleResult {
        sample_index,
        parameters: SampleParameters {
            restitution: 0.55 + 0.3 * (x / 17.0).fract(),
            stokes: StokesFactors {
                factors: [Some(1.0 + x * 1e-3), None, Some(0.9), Some(1.1), None],
            },
            start,
        },
        outcome,
        end_time_h: 0.1 * x + 1.0 / 7.0,
        bounces: (sample_index % 13) as u32,
        final_position_m: [1144.0 - x, x * 1e-7, -x],
        settled,
        first_touchdown: (!sample_index.is_multiple_of(3)).then_some(FirstTouchdown {
            speed_m_s: 0.05 + x * 1e-4,
            impact_angle_deg: 20.0 - x * 1e-2,
        }),
    }
}

fn kind_of(index: u64) -> OutcomeKind {
    OutcomeKind::ALL[(index as usize * 5) % 7]
}

/// Every number of a result, as bits, in a fixed order.
fn bits(result: &SampleResult) -> Vec<Option<u64>> {
    let mut out = vec![Some(result.sample_index), Some(u64::from(result.bounces))];
    let p = &result.parameters;
    out.push(Some(p.restitution.to_bits()));
    out.extend(p.stokes.factors.iter().map(|f| f.map(f64::to_bits)));
    match p.start {
        DrawnStart::State {
            position_m,
            velocity_m_s,
        } => out.extend(
            position_m
                .iter()
                .chain(&velocity_m_s)
                .map(|v| Some(v.to_bits())),
        ),
        DrawnStart::Landing(c) => out.extend(
            [
                c.latitude_deg,
                c.longitude_deg,
                c.speed_m_s,
                c.impact_angle_deg,
                c.azimuth_deg,
            ]
            .iter()
            .map(|v| Some(v.to_bits())),
        ),
    }
    out.push(Some(result.end_time_h.to_bits()));
    out.extend(result.final_position_m.iter().map(|v| Some(v.to_bits())));
    if let Some(s) = result.settled {
        out.push(Some(s.latitude_deg.to_bits()));
        out.push(Some(s.longitude_deg.to_bits()));
        out.extend(s.position_m.iter().map(|v| Some(v.to_bits())));
    }
    if let Some(t) = result.first_touchdown {
        out.push(Some(t.speed_m_s.to_bits()));
        out.push(Some(t.impact_angle_deg.to_bits()));
    }
    out
}

#[test]
fn rows_round_trip_bit_for_bit() {
    for index in 0..40 {
        let result = synthetic(index, kind_of(index));
        let row = format_sample_row(&result);
        assert!(row.ends_with('\n'));
        assert_eq!(row.matches(',').count(), SAMPLES_CSV_COLUMNS.len() - 1);
        let back = parse_sample_row(row.trim_end_matches('\n')).unwrap();
        assert_eq!(bits(&back), bits(&result), "row {row}");
        assert_eq!(back.outcome, result.outcome);
    }
    assert!(parse_sample_row("1,2,3").is_err());
    let settled = format_sample_row(&synthetic(0, OutcomeKind::Settled));
    let relabelled = settled.replace(",settled,", ",escaped,");
    assert!(parse_sample_row(relabelled.trim_end()).is_err());
}

/// A permutation of 0..n from a small linear congruential generator.
fn shuffled(n: u64, seed: u64) -> Vec<u64> {
    let mut order: Vec<u64> = (0..n).collect();
    let mut state = seed;
    for i in (1..order.len()).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let j = (state >> 33) as usize % (i + 1);
        order.swap(i, j);
    }
    order
}

#[test]
fn the_writer_emits_rows_in_sample_order_whatever_the_completion_order() {
    let n = 50;
    let results: Vec<SampleResult> = (0..n).map(|i| synthetic(i, kind_of(i))).collect();
    // Reference: the header and the rows formatted in index order.
    let mut expected = samples_csv_header();
    for result in &results {
        expected.push_str(&format_sample_row(result));
    }
    for seed in [1, 2, 3] {
        let order = shuffled(n, seed);
        assert_ne!(order, (0..n).collect::<Vec<_>>());
        let mut writer = OrderedSampleWriter::new(Vec::new(), 0);
        writer.write_header().unwrap();
        let mut rows = 0;
        for &index in &order {
            rows += writer.push(results[index as usize]).unwrap();
            let written = std::str::from_utf8(writer.get_ref().unwrap()).unwrap();
            // Always a prefix of the reference, ending on a whole row.
            assert!(expected.starts_with(written));
            assert!(written.ends_with('\n'));
            assert_eq!(rows as u64, writer.next_index());
        }
        assert_eq!(writer.pending(), 0);
        assert!(writer.push(results[3]).is_err());
        assert_eq!(
            String::from_utf8(writer.into_inner().unwrap()).unwrap(),
            expected
        );
    }
}

#[test]
fn a_file_cut_mid_row_keeps_its_complete_rows() {
    let dir = std::env::temp_dir().join(format!("monte-carlo-unit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cut.csv");
    let mut text = samples_csv_header();
    let results: Vec<SampleResult> = (0..6).map(|i| synthetic(i, kind_of(i))).collect();
    for result in &results[..5] {
        text.push_str(&format_sample_row(result));
    }
    let valid = text.len() as u64;
    let partial = format_sample_row(&results[5]);
    text.push_str(&partial[..partial.len() / 2]);
    std::fs::write(&path, &text).unwrap();
    let (read, valid_bytes) = samples_csv::read_samples_prefix(&path, 0).unwrap();
    assert_eq!(valid_bytes, valid);
    assert_eq!(read.len(), 5);
    for ((line, a), b) in read.iter().zip(&results) {
        assert_eq!(bits(a), bits(b));
        assert_eq!(*line as u64, a.sample_index + 2);
    }
    // Rows out of order are refused, naming the line.
    let mut swapped = samples_csv_header();
    swapped.push_str(&format_sample_row(&results[1]));
    std::fs::write(&path, &swapped).unwrap();
    let error = read_samples(&path).unwrap_err().to_string();
    assert!(error.contains("line 2"), "{error}");
    // A header cut short reads as an empty file; another header is refused.
    std::fs::write(&path, &samples_csv_header()[..10]).unwrap();
    assert_eq!(samples_csv::read_samples_prefix(&path, 0).unwrap().1, 0);
    std::fs::write(&path, "index,value\n").unwrap();
    assert!(read_samples(&path).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn outcome_fractions_cover_every_kind_and_sum_to_one() {
    // 10 settled, 5 escaped, 3 crashed, 2 in flight; four kinds absent.
    let counts = [
        (OutcomeKind::Settled, 10_u32),
        (OutcomeKind::Escaped, 5),
        (OutcomeKind::CrashedOnPrimary, 3),
        (OutcomeKind::InFlight, 2),
    ];
    let mut results = Vec::new();
    for (kind, count) in counts {
        for _ in 0..count {
            let index = results.len() as u64;
            results.push(synthetic(index, kind));
        }
    }
    let stats = CampaignStatistics::from_results(&results);
    assert_eq!(stats.samples, 20);
    let kinds: Vec<OutcomeKind> = stats.outcomes.iter().map(|o| o.kind).collect();
    assert_eq!(kinds, OutcomeKind::ALL.to_vec());
    let total: f64 = stats.outcomes.iter().map(|o| o.fraction).sum();
    assert!((total - 1.0).abs() < 1e-12);
    assert_eq!(stats.outcomes.iter().map(|o| o.count).sum::<u64>(), 20);
    for (kind, count) in counts {
        let o = stats.outcome(kind).unwrap();
        let p = f64::from(count) / 20.0;
        assert_eq!(o.count, u64::from(count));
        assert_eq!(o.fraction, p);
        assert!((o.standard_error - (p * (1.0 - p) / 20.0).sqrt()).abs() < 1e-15);
    }
    for kind in [
        OutcomeKind::StillHopping,
        OutcomeKind::ReachedDeploymentDistance,
        OutcomeKind::ImpactedWithoutBounce,
        OutcomeKind::IntegrationFailed,
    ] {
        let o = stats.outcome(kind).unwrap();
        assert_eq!((o.count, o.fraction, o.standard_error), (0, 0.0, 0.0));
    }
    let json = serde_json::to_value(&stats).unwrap();
    assert_eq!(
        json["outcomes"].as_array().unwrap().len(),
        OutcomeKind::ALL.len()
    );
    // Settling times are those of the settled samples only.
    let settling = stats.settling_time_h.unwrap();
    assert_eq!(settling.count, 10);
    assert_eq!(stats.settled_site.unwrap().latitude_deg.count, 10);
}

#[test]
fn summaries_match_direct_computations() {
    let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!((s.count, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
    assert!((s.standard_deviation - (5.0_f64 / 3.0).sqrt()).abs() < 1e-15);
    assert_eq!(Summary::of(&[7.0]).unwrap().standard_deviation, 0.0);
    assert!(Summary::of(&[]).is_none());
    // Longitudes straddling ±180°: the circular summary is centred on 180°
    // with the spread of the deviations (±10°).
    let l = Summary::of_angles_deg(&[170.0, -170.0]).unwrap();
    assert!(
        (l.mean.rem_euclid(360.0) - 180.0).abs() < 1e-9,
        "{}",
        l.mean
    );
    assert!((l.standard_deviation - 200.0_f64.sqrt()).abs() < 1e-9);
    // Away from ±180° it agrees with the plain summary.
    let values = [80.0, 85.0, 95.0, 100.0, 92.0];
    let (plain, circular) = (
        Summary::of(&values).unwrap(),
        Summary::of_angles_deg(&values).unwrap(),
    );
    assert!((plain.mean - circular.mean).abs() < 1e-9);
    assert!((plain.standard_deviation - circular.standard_deviation).abs() < 1e-9);
    assert!((plain.max - circular.max).abs() < 1e-9);
}
