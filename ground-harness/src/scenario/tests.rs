//! Scenario loading, overrides, validation messages and derived models.

use std::collections::{BTreeMap, BTreeSet};
use std::error::Error;
use std::path::PathBuf;

use super::*;
use crate::gravity::GravityModel;

type TestResult = Result<(), Box<dyn Error>>;

/// `text` as an override of the default scenario.
fn override_default(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(
        &format!("base = \"didymos-post-impact\"\n{text}"),
        "test-override",
    )
}

/// Every leaf of a TOML table as `dotted.path -> value`.
fn flatten(prefix: &str, table: &toml::Table, out: &mut BTreeMap<String, String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner) => flatten(&path, inner, out),
            leaf => {
                out.insert(path, leaf.to_string());
            }
        }
    }
}

fn leaves(scenario: &Scenario) -> Result<BTreeMap<String, String>, Box<dyn Error>> {
    let table = toml::Table::try_from(scenario)?;
    let mut out = BTreeMap::new();
    flatten("", &table, &mut out);
    Ok(out)
}

/// Paths whose values differ between two scenarios (present in one only, or changed).
fn changed_paths(a: &Scenario, b: &Scenario) -> Result<BTreeSet<String>, Box<dyn Error>> {
    let (a, b) = (leaves(a)?, leaves(b)?);
    let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    Ok(keys
        .into_iter()
        .filter(|key| a.get(*key) != b.get(*key))
        .cloned()
        .collect())
}

/// A scratch directory for file-based tests, removed on drop.
struct ScratchDirectory(PathBuf);

impl ScratchDirectory {
    fn new(name: &str) -> std::io::Result<Self> {
        let path = std::env::temp_dir().join(format!(
            "ground-harness-scenario-{}-{name}",
            std::process::id()
        ));
        std::fs::create_dir_all(&path)?;
        Ok(Self(path))
    }

    fn write(&self, file: &str, text: &str) -> std::io::Result<PathBuf> {
        let path = self.0.join(file);
        std::fs::write(&path, text)?;
        Ok(path)
    }
}

impl Drop for ScratchDirectory {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn every_embedded_scenario_loads_validates_and_builds() -> TestResult {
    // Reference: each scenario's defining numbers from model.md §1 and §6,
    // exactly as written in the files.
    assert_eq!(Scenario::builtin_names()[0], Scenario::DEFAULT_NAME);
    assert_eq!(Scenario::builtin_names().len(), 6);
    for &name in Scenario::builtin_names() {
        let scenario = Scenario::load(Some(name))?;
        scenario.validate()?;
        let system = scenario.system()?;
        assert_eq!(scenario.source.name, name);
        assert_eq!(scenario.source.origin, ScenarioOrigin::Embedded);
        println!("{}", scenario.render_resolved());
        println!(
            "{name}: μ = {}, Didymos spin {:.6} n, Dimorphos semi-axes {:?} L",
            system.mu(),
            system.didymos_spin().rate,
            system.dimorphos_semi_axes
        );
    }

    let pre = Scenario::load(Some("didymos-pre-impact"))?;
    assert_eq!(pre.system.separation_m, Measured::exact(1206.0));
    assert_eq!(pre.system.period_h, Measured::exact(11.92148));
    assert_eq!(pre.source.bases, vec!["didymos-post-impact".to_string()]);

    let shape = Scenario::load(Some("dimorphos-post-dart-shape"))?;
    assert_eq!(
        shape.bodies.dimorphos.extents_m,
        Measured::exact(vec![192.0, 148.0, 118.0])
    );

    let paper = Scenario::load(Some("paper-coefficients"))?.system()?;
    let coefficients = |model: &GravityModel| match model {
        GravityModel::SphericalHarmonics(field) => {
            let set = field.coefficients();
            Some((set.degree(), set.cosine(2, 0), set.cosine(2, 2)))
        }
        _ => None,
    };
    assert_eq!(
        coefficients(paper.dimorphos_gravity()),
        Some((2, -0.13, 0.035))
    );
    assert_eq!(
        coefficients(paper.didymos_gravity()),
        Some((2, -0.016, 0.0))
    );
    Ok(())
}

#[test]
fn default_scenario_matches_model_description() -> TestResult {
    // Reference: model.md §1 table and §6 derived coefficients (Dimorphos
    // C20 ≈ −0.161, C22 ≈ 0.0024 to the quoted digits); spin rate relative
    // to the synodic frame P/P_rot − 1 = 11.372/2.26 − 1 (tolerance 1e-12);
    // semi-axes = extents / 2 / L (tolerance 1e-15).
    let scenario = Scenario::load(None)?;
    assert_eq!(scenario.source.name, "didymos-post-impact");
    let system = &scenario.system;
    assert_eq!(system.mass_kg, Measured::with_sigma(5.28e11, 0.54e11));
    assert_eq!(system.mass_ratio, Measured::with_sigma(0.0093, 0.0013));
    assert_eq!(system.separation_m, Measured::with_sigma(1144.0, 70.0));
    assert_eq!(system.period_h, Measured::with_sigma(11.372, 0.0055));
    assert_eq!(
        scenario.bodies.didymos.extents_m,
        Measured::with_sigma(vec![851.0, 849.0, 620.0], vec![15.0; 3])
    );
    assert_eq!(
        scenario.bodies.didymos.rotation_period_h,
        Measured::with_sigma(2.26, 0.0001)
    );
    assert_eq!(
        scenario.bodies.dimorphos.extents_m,
        Measured::with_sigma(vec![177.0, 174.0, 116.0], vec![2.0, 4.0, 2.0])
    );
    assert_eq!(scenario.surface.restitution, vec![0.55, 0.85]);
    assert_eq!(scenario.surface.settle_speed_mm_s, 1.0);
    assert_eq!(scenario.outcome.final_time_h, 12.0);
    assert_eq!(scenario.outcome.deployment_distance_m, 2000.0);
    assert_eq!(scenario.rock_tilt(), None);

    let model = scenario.system()?;
    assert_eq!(model.mu(), 0.0093);
    let spin = model.didymos_spin();
    let expected_rate = 11.372 / 2.26 - 1.0;
    println!(
        "Didymos spin relative to synodic frame: {:.12} n (expected {expected_rate:.12})",
        spin.rate
    );
    assert!((spin.rate - expected_rate).abs() < 1e-12);
    assert_eq!(spin.initial_phase_rad, 0.0);
    for (axis, expected) in model
        .dimorphos_semi_axes
        .iter()
        .zip([88.5, 87.0, 58.0].map(|a: f64| a / 1144.0))
    {
        assert!((axis - expected).abs() < 1e-15);
    }
    for (axis, expected) in model
        .didymos_semi_axes
        .iter()
        .zip([425.5, 424.5, 310.0].map(|a: f64| a / 1144.0))
    {
        assert!((axis - expected).abs() < 1e-15);
    }
    // Dimorphos is the exact ellipsoid of its extents; the literature
    // scenario keeps its degree-4 series, whose coefficients model.md §6
    // derives.
    let GravityModel::Ellipsoid(body) = model.dimorphos_gravity() else {
        return Err("Dimorphos should be the exact ellipsoid".into());
    };
    assert_eq!(body.semi_axes(), model.dimorphos_semi_axes);
    assert!(matches!(
        model.didymos_gravity(),
        GravityModel::SphericalHarmonics(_)
    ));
    assert_eq!(scenario.surface.friction_coefficient, 0.5);
    let literature = Scenario::builtin("literature")?.system()?;
    assert_eq!(literature.didymos_spin().rate, 0.0);
    let GravityModel::SphericalHarmonics(field) = literature.dimorphos_gravity() else {
        return Err("the literature scenario's Dimorphos uses spherical harmonics".into());
    };
    let set = field.coefficients();
    println!(
        "Dimorphos: degree {}, R = {:.6} L, C20 = {:.6}, C22 = {:.6e}",
        set.degree(),
        set.reference_radius(),
        set.cosine(2, 0),
        set.cosine(2, 2)
    );
    assert_eq!(set.degree(), 4);
    assert!((set.cosine(2, 0) - (-0.161)).abs() < 5e-4);
    assert!((set.cosine(2, 2) - 0.0024).abs() < 5e-5);
    let tolerance = scenario.integrator_tolerance();
    assert_eq!(tolerance.relative, [1e-10; 6]);
    assert_eq!(tolerance.absolute, [1e-12; 6]);
    Ok(())
}

#[test]
fn every_invalid_value_gets_its_own_message() -> TestResult {
    // Reference: the rule that every invalid value is reported once, under
    // its own dotted path, with the value and what was expected.
    let explicit = "[bodies.dimorphos.gravity]\nmodel = \"spherical-harmonics\"\ncoefficients = \"explicit\"\n";
    let cases: Vec<(String, &str, &str)> = vec![
        (
            "[system]\nmass_kg = -1".into(),
            "system.mass_kg",
            "expected total mass M in (0, 1e18] kg",
        ),
        (
            "[system]\nmass_kg = { value = 5e11, sigma = -1 }".into(),
            "system.mass_kg.sigma",
            "expected a 1σ uncertainty in [0, 1e18] kg",
        ),
        (
            "[system]\nmass_ratio = 0.7".into(),
            "system.mass_ratio",
            "in (0, 0.5]",
        ),
        (
            "[system]\nmass_ratio = { value = 0.0093, sigma = nan }".into(),
            "system.mass_ratio.sigma",
            "1σ uncertainty in [0, 0.5]",
        ),
        (
            "[system]\nseparation_m = 0".into(),
            "system.separation_m",
            "separation L (length unit) in (0, 1e6] m",
        ),
        (
            "[system]\nseparation_m = 500".into(),
            "system.separation_m",
            "the bodies would overlap",
        ),
        // Finite but absurd values are refused where they are written
        // (they used to pass and fail later, naming something else).
        (
            "[system]\nperiod_h = 1e300".into(),
            "system.period_h",
            "1e300: expected orbital period P in (0, 10000] h",
        ),
        (
            "[system]\nseparation_m = 1e308".into(),
            "system.separation_m",
            "1e308: expected separation L (length unit) in (0, 1e6] m",
        ),
        (
            "[system]\nmass_kg = 1e30".into(),
            "system.mass_kg",
            "1e30: expected total mass M",
        ),
        (
            "[system]\nperiod_h = -11".into(),
            "system.period_h",
            "orbital period P in (0, 10000] h",
        ),
        (
            "[system]\nperiod_h = { value = 11, sigma = -0.1 }".into(),
            "system.period_h.sigma",
            "1σ uncertainty in [0, 10000] h",
        ),
        (
            "[bodies.didymos]\nextents_m = [851, 849]".into(),
            "bodies.didymos.extents_m",
            "three full axes",
        ),
        (
            "[bodies.didymos]\nextents_m = [851, 849, -620]".into(),
            "bodies.didymos.extents_m[2]",
            "extents (full axes, x × y × z) in (0, 100000] m",
        ),
        (
            "[bodies.dimorphos]\nextents_m = [177, -4, 116]".into(),
            "bodies.dimorphos.extents_m[1]",
            "extents (full axes, x × y × z) in (0, 100000] m",
        ),
        (
            "[bodies.dimorphos]\nextents_m = [100, 150, 50]".into(),
            "bodies.dimorphos.extents_m",
            "ordered longest first",
        ),
        (
            "[bodies.dimorphos]\nextents_m = { value = [177, 174, 116], sigma = [2, 4] }".into(),
            "bodies.dimorphos.extents_m.sigma",
            "three 1σ uncertainties",
        ),
        (
            "[bodies.dimorphos]\nextents_m = { value = [177, 174, 116], sigma = [2, -4, 2] }"
                .into(),
            "bodies.dimorphos.extents_m.sigma[1]",
            "1σ uncertainty in [0, 100000] m",
        ),
        (
            "[bodies.didymos]\nrotation_period_h = 0".into(),
            "bodies.didymos.rotation_period_h",
            "rotation period P_rot in (0, 10000] h",
        ),
        (
            "[bodies.didymos]\nrotation_period_h = { value = 2.26, sigma = -1 }".into(),
            "bodies.didymos.rotation_period_h.sigma",
            "1σ uncertainty in [0, 10000] h",
        ),
        (
            "[bodies.didymos]\ninitial_phase_deg = inf".into(),
            "bodies.didymos.initial_phase_deg",
            "initial phase in [-360, 360] deg",
        ),
        (
            "[bodies.didymos.gravity]\ndegree = 17".into(),
            "bodies.didymos.gravity.degree",
            "degree in [0, 16]",
        ),
        (
            "[bodies.didymos.gravity]\nmodel = \"point-mass\"\ndegree = 4".into(),
            "bodies.didymos.gravity.degree",
            "only used with model = \"spherical-harmonics\"",
        ),
        (
            "[bodies.didymos.gravity]\nmodel = \"ellipsoid\"\ncoefficients = \"balmino\"".into(),
            "bodies.didymos.gravity.coefficients",
            "only used with model = \"spherical-harmonics\"",
        ),
        (
            explicit.to_string(),
            "bodies.dimorphos.gravity.cosine",
            "expected rows",
        ),
        (
            format!("{explicit}degree = 2\ncosine = [[1.0]]"),
            "bodies.dimorphos.gravity.degree",
            "take their degree from the number of cosine rows",
        ),
        (
            format!("{explicit}cosine = [[1.0], [0.0, 0.0], [-0.1, 0.0]]"),
            "bodies.dimorphos.gravity.cosine[2]",
            "expected 3 values",
        ),
        (
            format!("{explicit}cosine = [[2.0]]"),
            "bodies.dimorphos.gravity.cosine[0][0]",
            "C00 = 1",
        ),
        (
            format!("{explicit}cosine = [[1.0], [0.0, nan]]"),
            "bodies.dimorphos.gravity.cosine[1][1]",
            "coefficient C_nm in [-1, 1]",
        ),
        (
            format!("{explicit}cosine = [[1.0], [0.0, 0.0]]\nsine = [[0.0], [0.1, 0.0]]"),
            "bodies.dimorphos.gravity.sine[1][0]",
            "S_n0",
        ),
        (
            format!("{explicit}cosine = [[1.0], [0.0, 0.0]]\nsine = [[0.0]]"),
            "bodies.dimorphos.gravity.sine",
            "as many rows as cosine",
        ),
        (
            format!("{explicit}cosine = [[1.0]]\nreference_radius_m = -5"),
            "bodies.dimorphos.gravity.reference_radius_m",
            "reference radius R in (0, 100000] m",
        ),
        (
            "[bodies.dimorphos.gravity]\nmodel = \"spherical-harmonics\"\nreference_radius_m = 90"
                .into(),
            "bodies.dimorphos.gravity.reference_radius_m",
            "only used with coefficients = \"explicit\"",
        ),
        (
            "[bodies.dimorphos.gravity]\nmodel = \"spherical-harmonics\"\ncosine = [[1.0]]".into(),
            "bodies.dimorphos.gravity.cosine",
            "only used with coefficients = \"explicit\"",
        ),
        (
            "[surface]\nrestitution = [0.9, 0.5]".into(),
            "surface.restitution",
            "lower bound must not exceed upper bound",
        ),
        (
            "[surface]\nrestitution = [0.5]".into(),
            "surface.restitution",
            "two values",
        ),
        (
            "[surface]\nrestitution = [0.5, 1.2]".into(),
            "surface.restitution[1]",
            "in [0, 1]",
        ),
        (
            "[surface]\nrestitution_nominal = 0.9".into(),
            "surface.restitution_nominal",
            "within surface.restitution",
        ),
        (
            "[surface]\nrestitution_nominal = -0.1".into(),
            "surface.restitution_nominal",
            "in [0, 1]",
        ),
        (
            "[surface.rock_tilt.nominal]\nalpha = 0".into(),
            "surface.rock_tilt.nominal.alpha",
            "in (0, 1000]",
        ),
        (
            "[surface.rock_tilt.nominal]\nbeta = -1".into(),
            "surface.rock_tilt.nominal.beta",
            "in (0, 1000]",
        ),
        (
            "[surface.rock_tilt.flat]\nalpha = nan".into(),
            "surface.rock_tilt.flat.alpha",
            "in (0, 1000]",
        ),
        (
            "[surface.rock_tilt.flat]\nbeta = inf".into(),
            "surface.rock_tilt.flat.beta",
            "in (0, 1000]",
        ),
        (
            "[surface]\nsettle_speed_mm_s = 0".into(),
            "surface.settle_speed_mm_s",
            "settling speed in (0, 100] mm/s",
        ),
        (
            "[surface]\nmax_bounces = 0".into(),
            "surface.max_bounces",
            "bounce limit in [1, 100000]",
        ),
        (
            "[integrator]\nrtol = 1e-20".into(),
            "integrator.rtol",
            "relative tolerance",
        ),
        (
            "[integrator]\natol = 0".into(),
            "integrator.atol",
            "absolute tolerance atol in (0, 1]",
        ),
        (
            "[outcome]\nescape_radius_m = -1".into(),
            "outcome.escape_radius_m",
            "escape radius in (0, 1e8] m",
        ),
        (
            "[outcome]\nescape_radius_m = 1500".into(),
            "outcome.escape_radius_m",
            "beyond outcome.deployment_distance_m",
        ),
        (
            "[outcome]\nfinal_time_h = 0".into(),
            "outcome.final_time_h",
            "final time in (0, 1000] h",
        ),
        (
            "[outcome]\ndeployment_distance_m = -2".into(),
            "outcome.deployment_distance_m",
            "deployment distance in (0, 1e7] m",
        ),
    ];
    let mut messages = BTreeSet::new();
    for (text, path, expected) in &cases {
        let error = match override_default(text) {
            Err(error) => error,
            Ok(_) => return Err(format!("accepted:\n{text}").into()),
        };
        let errors = error.field_errors();
        assert_eq!(errors.len(), 1, "{text}\n→ {error}");
        let message = errors[0].to_string();
        println!("{message}");
        assert_eq!(errors[0].path, *path, "{text}");
        assert!(message.contains(expected), "{message} lacks `{expected}`");
        assert!(error.to_string().contains(&message));
        messages.insert(message);
    }
    assert_eq!(messages.len(), cases.len(), "messages are not all distinct");

    // The message format, verbatim, for two fields.
    let error = override_default("[bodies.dimorphos]\nextents_m = [177, -4, 116]")
        .err()
        .ok_or("accepted")?;
    assert_eq!(
        error.field_errors()[0].to_string(),
        "bodies.dimorphos.extents_m[1] = -4: expected extents (full axes, x × y × z) in (0, 100000] m"
    );
    let error = override_default("[surface]\nrestitution = [0.9, 0.5]")
        .err()
        .ok_or("accepted")?;
    assert_eq!(
        error.field_errors()[0].to_string(),
        "surface.restitution = [0.9, 0.5]: lower bound must not exceed upper bound"
    );
    Ok(())
}

#[test]
fn several_invalid_values_are_all_reported() -> TestResult {
    // Reference: one message per invalid field, in one error.
    let error = override_default(
        "[system]\nperiod_h = -1\n[surface]\nmax_bounces = 0\n[integrator]\natol = -1",
    )
    .err()
    .ok_or("accepted")?;
    let paths: Vec<&str> = error
        .field_errors()
        .iter()
        .map(|e| e.path.as_str())
        .collect();
    println!("{error}");
    assert_eq!(
        paths,
        ["system.period_h", "surface.max_bounces", "integrator.atol"]
    );
    Ok(())
}

#[test]
fn override_changes_only_what_it_names() -> TestResult {
    // Reference: the default scenario, leaf by leaf.
    let default = Scenario::load(None)?;
    let text = "[system]\nperiod_h.value = 11.9\nseparation_m = 1200.0\n\
                [bodies.didymos.gravity]\ndegree = 6\n\
                [surface]\nrocks = \"flat\"\n[surface.rock_tilt.flat]\nalpha = 2.5\n";
    let changed = override_default(text)?;
    let paths = changed_paths(&default, &changed)?;
    println!("changed: {paths:?}");
    let expected: BTreeSet<String> = [
        "description",
        "system.period_h.value",
        // A plain value replaces the measured quantity whole, sigma included.
        "system.separation_m",
        "system.separation_m.value",
        "system.separation_m.sigma",
        "bodies.didymos.gravity.degree",
        "surface.rocks",
        "surface.rock_tilt.flat.alpha",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(paths, expected);
    assert_eq!(changed.system.period_h, Measured::with_sigma(11.9, 0.0055));
    assert_eq!(changed.system.separation_m, Measured::exact(1200.0));
    assert_eq!(
        changed.rock_tilt(),
        Some(BetaParameters {
            alpha: 2.5,
            beta: 4.9151
        })
    );
    assert_eq!(changed.description, None);

    // The shipped override files change only what they name.
    let pre = Scenario::load(Some("didymos-pre-impact"))?;
    let expected: BTreeSet<String> = [
        "description",
        "system.separation_m",
        "system.separation_m.value",
        "system.separation_m.sigma",
        "system.period_h",
        "system.period_h.value",
        "system.period_h.sigma",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(changed_paths(&default, &pre)?, expected);
    Ok(())
}

#[test]
fn gravity_table_with_model_replaces_the_base_table() -> TestResult {
    // Reference: the merge rules of the module docs; the ellipsoid's
    // semi-axes are the extents / 2 / L (tolerance 1e-15).
    let scenario = override_default("[bodies.dimorphos.gravity]\nmodel = \"ellipsoid\"")?;
    assert_eq!(
        scenario.bodies.dimorphos.gravity,
        GravitySpec {
            model: GravityKind::Ellipsoid,
            coefficients: None,
            degree: None,
            reference_radius_m: None,
            cosine: None,
            sine: None,
        }
    );
    let system = scenario.system()?;
    let GravityModel::Ellipsoid(body) = system.dimorphos_gravity() else {
        return Err("expected the exact ellipsoid".into());
    };
    for (axis, expected) in body
        .semi_axes()
        .iter()
        .zip([88.5, 87.0, 58.0].map(|a: f64| a / 1144.0))
    {
        assert!((axis - expected).abs() < 1e-15);
    }
    Ok(())
}

#[test]
fn frozen_didymos_has_no_relative_spin() -> TestResult {
    // Reference: spinning = false freezes Didymos (rate 0) at its phase.
    let scenario = override_default("[bodies.didymos]\nspinning = false\ninitial_phase_deg = 30")?;
    let spin = scenario.system()?.didymos_spin();
    assert_eq!(spin.rate, 0.0);
    assert!((spin.initial_phase_rad - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
    assert!(scenario.system()?.dynamics.is_time_independent());
    Ok(())
}

#[test]
fn unknown_keys_and_wrong_types_are_named() {
    // Reference: deny_unknown_fields at every level; the message names the
    // key and the table it is in.
    let cases = [
        ("colour = \"red\"", ["colour"].as_slice()),
        (
            "[system]\nseparation_km = 1.1",
            &["separation_km", "system"],
        ),
        (
            "[bodies.ganymede]\nextents_m = [1, 1, 1]",
            &["ganymede", "bodies"],
        ),
        (
            "[bodies.dimorphos.gravity]\ndegre = 4",
            &["degre", "bodies.dimorphos.gravity"],
        ),
        (
            "[system]\nseparation_m = { value = 1144, sgma = 70 }",
            &["sgma", "system.separation_m"],
        ),
        (
            "[surface.rock_tilt.nominal]\ngamma = 1.0",
            &["gamma", "surface.rock_tilt.nominal"],
        ),
        ("[system]\nseparation_m = \"far\"", &["system.separation_m"]),
        (
            "[bodies.dimorphos.gravity]\nmodel = \"cube\"",
            &["cube", "bodies.dimorphos.gravity.model"],
        ),
        (
            "[surface]\nrocks = \"boulders\"",
            &["boulders", "surface.rocks"],
        ),
        (
            "[surface]\nmax_bounces = -3",
            &["-3", "surface.max_bounces"],
        ),
    ];
    for (text, needles) in cases {
        match override_default(text) {
            Err(error @ ScenarioError::Schema { .. }) => {
                let message = error.to_string();
                println!("{message}\n");
                for needle in needles {
                    assert!(message.contains(needle), "{message} lacks `{needle}`");
                }
            }
            other => panic!("{text}: expected a schema error, got {other:?}"),
        }
    }
}

#[test]
fn missing_fields_are_named() {
    // Reference: a file without `base` must be complete; serde names the field.
    let text = Scenario::builtin_names()
        .first()
        .and_then(|name| super::embedded(name))
        .and_then(|document| document.text().ok())
        .unwrap_or_default()
        .replace("period_h = { value = 11.372, sigma = 0.0055 }", "");
    let error = Scenario::from_toml_str(&text, "incomplete").err();
    let message = error.map(|e| e.to_string()).unwrap_or_default();
    println!("{message}");
    assert!(message.contains("missing field `period_h`"), "{message}");
    assert!(message.contains("system"), "{message}");
}

#[test]
fn syntax_errors_keep_line_and_column() {
    // Reference: the toml crate's own position report.
    let text = "base = \"didymos-post-impact\"\n[system]\nseparation_m = = 3\n";
    let error = Scenario::from_toml_str(text, "broken").err();
    let message = error.as_ref().map(ToString::to_string).unwrap_or_default();
    println!("{message}");
    assert!(matches!(error, Some(ScenarioError::Syntax { .. })));
    assert!(message.contains("line 3"), "{message}");
    assert!(message.contains("column"), "{message}");
    assert!(message.starts_with("scenario broken"), "{message}");
}

#[test]
fn names_paths_and_bases_resolve() -> TestResult {
    // Reference: load() takes embedded names or file paths; bases are
    // embedded names or paths relative to the overriding file.
    let unknown = Scenario::load(Some("didymos-post-impakt")).err();
    let message = unknown.map(|e| e.to_string()).unwrap_or_default();
    println!("{message}");
    assert!(message.contains("didymos-post-impakt") && message.contains("paper-coefficients"));

    let directory = ScratchDirectory::new("bases")?;
    directory.write(
        "middle.toml",
        "base = \"didymos-pre-impact\"\n[surface]\nrocks = \"nominal\"\n",
    )?;
    let top = directory.write(
        "top.toml",
        "description = \"test\"\nbase = \"middle.toml\"\n[outcome]\nfinal_time_h = 24\n",
    )?;
    let scenario = Scenario::load(Some(&top.display().to_string()))?;
    assert_eq!(scenario.source.name, "top");
    assert_eq!(scenario.source.origin, ScenarioOrigin::File(top.clone()));
    assert_eq!(scenario.source.bases.len(), 3);
    assert_eq!(scenario.outcome.final_time_h, 24.0);
    assert_eq!(scenario.surface.rocks, RockModel::Nominal);
    assert_eq!(scenario.system.separation_m.value, 1206.0);
    assert_eq!(scenario.description.as_deref(), Some("test"));
    println!("{}", scenario.render_resolved());

    let a = directory.write("a.toml", "base = \"b.toml\"\n")?;
    directory.write("b.toml", "base = \"a.toml\"\n")?;
    let error = Scenario::from_file(&a).err();
    let message = error.as_ref().map(ToString::to_string).unwrap_or_default();
    println!("{message}");
    assert!(
        matches!(error, Some(ScenarioError::BaseChain { .. })),
        "{message}"
    );

    let missing = directory.0.join("absent.toml");
    let error = Scenario::load(Some(&missing.display().to_string())).err();
    assert!(matches!(error, Some(ScenarioError::Read { .. })));

    assert!(override_default("").is_ok());
    let error = Scenario::from_toml_str("base = 3\n", "numeric-base").err();
    assert!(matches!(error, Some(ScenarioError::InvalidBase { .. })));
    Ok(())
}

#[test]
fn resolved_toml_round_trips() -> TestResult {
    // Reference: the resolved scenario itself; writing it out and reading
    // it back must give identical parameters.
    for &name in Scenario::builtin_names() {
        let scenario = Scenario::load(Some(name))?;
        let text = scenario.to_toml_string()?;
        if name == Scenario::DEFAULT_NAME {
            println!("{text}");
        }
        let back = Scenario::from_toml_str(&text, name)?;
        assert_eq!(back.system, scenario.system, "{name}");
        assert_eq!(back.bodies, scenario.bodies, "{name}");
        assert_eq!(back.surface, scenario.surface, "{name}");
        assert_eq!(back.integrator, scenario.integrator, "{name}");
        assert_eq!(back.outcome, scenario.outcome, "{name}");
        assert_eq!(back.description, scenario.description, "{name}");
    }
    Ok(())
}

#[test]
fn rendering_shows_units_and_derived_quantities() -> TestResult {
    // Reference: model.md §1 values and units (velocity unit ≈ 0.1755 m/s,
    // 12 h ≈ 6.63 time units, spin P/P_rot − 1 ≈ 4.0319).
    let text = Scenario::load(None)?.render_resolved();
    for needle in [
        "scenario didymos-post-impact (embedded)",
        "1144 m ± 70 m (1σ)",
        "11.372 h ± 0.0055 h (1σ)",
        "5.28e11 kg ± 5.4e10 kg (1σ)",
        "851 × 849 × 620 m ± [15, 15, 15] m (1σ)",
        "0.175577 m/s",
        "4.031858 n",
        "6.630",
        "effective GM = n²L³",
        "range [0.55, 0.85], nominal 0.7",
        "Beta(α = 1.5514, β = 2.8973)",
        "1 mm/s",
        "C20 = -1.21",
        "exact homogeneous ellipsoid of the extents",
        "friction coefficient μ",
        "2000 m (1.748252 L)",
    ] {
        assert!(text.contains(needle), "rendering lacks `{needle}`:\n{text}");
    }
    Ok(())
}

/// The field table is the one description of each field: every key of
/// every embedded scenario is in it, and in the default file the comment
/// just above each key carries the table's one-line meaning.
#[test]
fn the_field_table_describes_every_key_and_the_default_file_repeats_it() {
    use super::fields;
    fn normalise(text: &str) -> String {
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    }
    fn key_paths(table: &toml::Table, prefix: &str, out: &mut BTreeSet<String>) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(inner)
                    if !matches!(
                        key.as_str(),
                        "mass_kg"
                            | "mass_ratio"
                            | "separation_m"
                            | "period_h"
                            | "extents_m"
                            | "rotation_period_h"
                    ) =>
                {
                    key_paths(inner, &path, out);
                }
                _ => {
                    out.insert(path);
                }
            }
        }
    }
    let known: BTreeSet<&str> = fields::all().map(|f| f.path).collect();
    for (name, text) in super::EMBEDDED {
        let table: toml::Table = text.parse().unwrap();
        let mut paths = BTreeSet::new();
        key_paths(&table, "", &mut paths);
        for path in &paths {
            assert!(
                known.contains(path.as_str()),
                "{name}: `{path}` is not in the field table"
            );
        }
    }
    let default = super::EMBEDDED[0].1;
    let mut section = String::new();
    let mut comment = String::new();
    let mut documented = BTreeSet::new();
    for line in default.lines() {
        if let Some(text) = line.strip_prefix('#') {
            comment.push_str(text);
            comment.push(' ');
        } else if line.starts_with('[') && line.trim_end().ends_with(']') {
            section = line.trim().trim_matches(['[', ']']).to_string();
            comment.clear();
        } else if let Some((key, _)) = line.split_once('=')
            && !line.starts_with(' ')
        {
            let key = key.trim();
            let path = if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            };
            let spec = fields::field(&path);
            assert_eq!(spec.path, path, "`{path}` is not in the field table");
            if path != "description" {
                assert!(
                    normalise(&comment).contains(&normalise(spec.doc)),
                    "the comment above `{path}` does not carry the table's meaning:\n  comment: {}\n  table:   {}",
                    normalise(&comment),
                    spec.doc
                );
            }
            documented.insert(path);
            comment.clear();
        } else {
            comment.clear();
        }
    }
    // Every field the default file can hold is documented there; the
    // table flags the others (explicit coefficients, overrides).
    for spec in fields::all() {
        assert!(
            documented.contains(spec.path) || spec.optional,
            "`{}` is in the table but not in the default file, and not flagged optional",
            spec.path
        );
        if let Some(range) = spec.range {
            let (lo, hi) = range.ends();
            assert!(lo.is_finite() && hi.is_finite() && lo < hi, "{}", spec.path);
        }
    }
}

#[test]
fn a_long_label_keeps_its_distance_from_its_value() {
    let scenario = Scenario::load(None).unwrap();
    let text = scenario.render_resolved();
    assert!(
        text.contains("navigation position error (3σ per axis)  10 m"),
        "{text}"
    );
    for spec in fields::all() {
        assert!(
            !text.contains(&format!("{}{}", spec.label, "1")) || spec.label.ends_with(' '),
            "{} runs into its value",
            spec.label
        );
    }
}

#[test]
fn every_field_of_the_table_is_rendered_by_hand_or_from_the_table() {
    // The default scenario renders every field in its section (by hand,
    // with its derived quantities): nothing is left for the table's
    // fallback, which a field added to the table alone would reach.
    let scenario = Scenario::load(None).unwrap();
    let text = scenario.render_resolved();
    assert!(!text.contains("other fields"), "{text}");
}
