//! `ground design point` end to end: the design file, a touchdown at the
//! crater, both solvers compared, and invalid flags reported by name.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-design-cli");

#[test]
fn the_point_design_writes_a_design_file_that_lands_at_the_crater() {
    let out = scratch("point");
    let output = ground(&[
        "design",
        "point",
        "--max-braking-time-h",
        "1.5",
        "--max-braking-lead-h",
        "0.5",
        "--compare-solvers",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    test_support::assert_files(&out, &["design.json", "summary.md"]);
    let design: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("design.json")).unwrap()).unwrap();
    assert_eq!(design["format"], "ground-design");
    assert_eq!(design["version"], 1);
    assert_eq!(design["kind"], "point");
    let miss = design["predicted"]["miss_distance_m"].as_f64().unwrap();
    assert!(miss < 1.0, "miss {miss} m");
    let speed = design["predicted"]["touchdown"]["speed_cm_s"]
        .as_f64()
        .unwrap();
    assert!(speed <= 10.0 + 1e-6, "touchdown speed {speed} cm/s");
    let braking_time = design["decision"]["braking_time_h"].as_f64().unwrap();
    assert!((0.5..=1.5).contains(&braking_time), "{braking_time} h");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("| slsqp") && summary.contains("| cobyla"),
        "{summary}"
    );
}

#[test]
fn invalid_flags_are_reported_by_name() {
    for (flag, value) in [
        ("--max-speed-cm-s", "-1"),
        ("--max-impact-angle-deg", "95"),
        ("--latitude-deg", "91"),
        ("--deployment-distance-m", "100"),
        ("--min-braking-lead-h", "0"),
        ("--hours", "nan"),
        ("--max-braking-time-h", "0.2"),
        ("--max-braking-lead-h", "0.1"),
    ] {
        let out = scratch("bad");
        let output = ground(&[
            "design",
            "point",
            flag,
            value,
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!output.status.success(), "{flag} {value} accepted");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(flag), "{flag} {value}: {stderr}");
    }
}

#[test]
fn point_robust_and_validate_chain_through_their_design_files() {
    let root = scratch("chain");
    let (point, robust, validate) = (
        root.join("point"),
        root.join("robust"),
        root.join("validate"),
    );
    let run = |args: &[&str]| {
        let output = ground(args);
        assert!(
            output.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    };
    run(&[
        "design",
        "point",
        "--max-braking-time-h",
        "1.5",
        "--max-braking-lead-h",
        "0.5",
        "--quiet",
        "--out",
        point.to_str().unwrap(),
    ]);
    let point_file = point.join("design.json");
    // A small γ̃ map: its settle limit replaces the speed limit of the
    // robust design, and validate draws the touchdowns on it.
    let map = root.join("map");
    run(&[
        "gamma-map",
        "--speed-min-cm-s",
        "2",
        "--speed-max-cm-s",
        "10",
        "--speed-step-cm-s",
        "4",
        "--angle-max-deg",
        "60",
        "--angle-step-deg",
        "30",
        "--level",
        "1",
        "--surfaces",
        "smooth,nominal-rocks",
        "--check-cells",
        "2:0",
        "--check-samples",
        "4",
        "--quiet",
        "--out",
        map.to_str().unwrap(),
    ]);
    let boundary = std::fs::read_to_string(map.join("settle_boundary.csv")).unwrap();
    // The limit: the smallest v_max at the grid angles up to 25° (only 0°
    // here) over both surfaces.
    let expected_limit = boundary
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("0"))
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(expected_limit.is_finite(), "{boundary}");
    // Both a speed flag and a map: refused, naming both.
    let output = ground(&[
        "design",
        "robust",
        "--point",
        point_file.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--max-mean-speed-cm-s",
        "8",
        "--quiet",
        "--out",
        root.join("refused").to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("--max-mean-speed-cm-s") && stderr.contains("--map"),
        "{stderr}"
    );
    // A directory that is not a map: refused, naming --map and the file.
    let output = ground(&[
        "design",
        "robust",
        "--point",
        point_file.to_str().unwrap(),
        "--map",
        point.to_str().unwrap(),
        "--quiet",
        "--out",
        root.join("refused").to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("--map") && stderr.contains("spec.json"),
        "{stderr}"
    );
    run(&[
        "design",
        "robust",
        "--point",
        point_file.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--segment1-level",
        "1",
        "--segment2-level",
        "1",
        "--samples",
        "64",
        "--max-evaluations",
        "20",
        "--quiet",
        "--out",
        robust.to_str().unwrap(),
    ]);
    let robust_file = robust.join("design.json");
    // A robust run into the point design's directory would overwrite its
    // input; so would --samples beyond the cap hold too much. Both refused,
    // and the point design file is intact.
    let before = std::fs::read(&point_file).unwrap();
    for extra in [
        vec!["--out", point.to_str().unwrap()],
        vec!["--samples", "2000000", "--out", robust.to_str().unwrap()],
    ] {
        let mut args = vec![
            "design",
            "robust",
            "--point",
            point_file.to_str().unwrap(),
            "--quiet",
        ];
        args.extend(extra.iter().copied());
        let output = ground(&args);
        assert!(!output.status.success(), "{args:?} accepted");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("--out") || stderr.contains("--samples"),
            "{stderr}"
        );
    }
    assert_eq!(std::fs::read(&point_file).unwrap(), before);
    // The same NLP with the statistics of direct propagation.
    let direct = root.join("direct");
    run(&[
        "design",
        "robust",
        "--point",
        point_file.to_str().unwrap(),
        "--statistics",
        "direct",
        "--samples",
        "16",
        "--segment1-level",
        "1",
        "--segment2-level",
        "1",
        "--max-evaluations",
        "3",
        "--quiet",
        "--out",
        direct.to_str().unwrap(),
    ]);
    let summary = std::fs::read_to_string(direct.join("summary.md")).unwrap();
    assert!(
        summary.contains("direct propagation of the Sobol' samples"),
        "{summary}"
    );
    let design: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&robust_file).unwrap()).unwrap();
    assert_eq!(design["kind"], "robust");
    assert_eq!(
        design["config"]["max_mean_speed_cm_s"].as_f64(),
        Some(expected_limit)
    );
    assert!(
        design["speed_limit_source"]
            .as_str()
            .unwrap()
            .contains("γ̃ map"),
        "{}",
        design["speed_limit_source"]
    );
    // 20 solver calls, each with at most 7 finite differences, plus the
    // final evaluation.
    let evaluations = design["solver"]["evaluations"].as_u64().unwrap();
    assert!((1..=20 * 8 + 1).contains(&evaluations), "{evaluations}");
    let designs = format!("{},{}", point_file.display(), robust_file.display());
    for threads in ["1", "2"] {
        run(&[
            "design",
            "validate",
            "--designs",
            &designs,
            "--samples",
            "30",
            "--threads",
            threads,
            "--map",
            map.to_str().unwrap(),
            "--quiet",
            "--out",
            validate.join(threads).to_str().unwrap(),
        ]);
    }
    test_support::assert_files(
        &validate.join("1"),
        &[
            "validation.csv",
            "validation.json",
            "landing_sites.png",
            "touchdown_speed.png",
            "impact_angle.png",
            "gamma_touchdowns_smooth.png",
            "gamma_touchdowns_nominal-rocks.png",
            "summary.md",
        ],
    );
    let one = std::fs::read_to_string(validate.join("1").join("validation.csv")).unwrap();
    let two = std::fs::read_to_string(validate.join("2").join("validation.csv")).unwrap();
    assert_eq!(one, two, "validation depends on the thread count");
    // A header and one row per design and surface model.
    assert_eq!(one.lines().count(), 1 + 2 * 3, "{one}");
    assert!(
        one.lines().nth(1).unwrap().starts_with("point,smooth,30,"),
        "{one}"
    );
    // A design file of another scenario is refused by name.
    let output = ground(&[
        "design",
        "validate",
        "--designs",
        point_file.to_str().unwrap(),
        "--scenario",
        "literature",
        "--samples",
        "5",
        "--quiet",
        "--out",
        validate.join("x").to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("--scenario"));
}

#[test]
fn every_value_of_a_design_file_is_checked_by_every_reader_naming_the_file_and_field() {
    let root = scratch("design-values");
    let design =
        test_support::small_point_design(env!("CARGO_BIN_EXE_ground"), &root.join("point"));
    let text = std::fs::read_to_string(design).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let map = root.join("map");
    test_support::small_gamma_map(env!("CARGO_BIN_EXE_ground"), &map, &[]);
    for (pointer, value, field) in [
        (
            "/decision/deployment/magnitude_cm_s",
            serde_json::json!(-5.0),
            "decision.deployment.magnitude_cm_s = -5",
        ),
        (
            "/decision/deployment/magnitude_cm_s",
            serde_json::json!(-1e300),
            "decision.deployment.magnitude_cm_s = -1e300",
        ),
        (
            "/decision/braking/magnitude_cm_s",
            serde_json::json!(1e30),
            "decision.braking.magnitude_cm_s = 1e30",
        ),
        (
            "/decision/braking_time_h",
            serde_json::json!(-1.0),
            "decision.braking_time_h = -1",
        ),
        (
            "/decision/braking_time_h",
            serde_json::json!(500.0),
            "decision.braking_time_h = 500",
        ),
        ("/window_h", serde_json::json!(0.0), "window_h = 0"),
        (
            "/deployment/distance_m",
            serde_json::json!(0.5),
            "deployment.distance_m = 0.5",
        ),
        (
            "/target/latitude_deg",
            serde_json::json!("north"),
            "target.latitude_deg = \"north\"",
        ),
    ] {
        let mut bad = good.clone();
        *bad.pointer_mut(pointer).unwrap() = value;
        let file = root.join("bad.json");
        std::fs::write(&file, serde_json::to_string_pretty(&bad).unwrap()).unwrap();
        let f = file.to_str().unwrap();
        let m = map.to_str().unwrap();
        let out = root.join("out");
        let o = out.to_str().unwrap();
        for args in [
            vec![
                "design", "robust", "--point", f, "--map", m, "--quiet", "--out", o,
            ],
            vec![
                "design",
                "validate",
                "--designs",
                f,
                "--samples",
                "4",
                "--quiet",
                "--out",
                o,
            ],
            vec![
                "tables", "build", "--design", f, "--map", m, "--quiet", "--out", o,
            ],
        ] {
            let output = ground(&args);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
            assert!(
                stderr.contains("bad.json") && stderr.contains(field),
                "{args:?}: {stderr}"
            );
            for flag in ["--hours", "--deployment-distance-m", "panicked"] {
                assert!(!stderr.contains(flag), "{args:?}: {stderr}");
            }
            assert!(!out.exists(), "{args:?} wrote its --out");
        }
    }
}

#[test]
fn a_validation_without_dispersion_draws_its_point_mass_ellipses() {
    let root = scratch("zero-dispersion");
    let design =
        test_support::small_point_design(env!("CARGO_BIN_EXE_ground"), &root.join("point"));
    let out = root.join("validate");
    let output = ground(&[
        "design",
        "validate",
        "--designs",
        design.to_str().unwrap(),
        "--samples",
        "6",
        "--position-3sigma-m",
        "0",
        "--magnitude-3sigma-percent",
        "0",
        "--pointing-3sigma-deg",
        "0",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    ground_harness::result_dir::verify(&out).unwrap();
    test_support::assert_files(
        &out,
        &["landing_sites.png", "summary.md", "validation.json"],
    );
}
