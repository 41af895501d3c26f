//! `ground monte-carlo` end to end: every file written, resume, and each
//! invalid value reported with its flag.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-monte-carlo-cli");

use ground_harness::contact::OutcomeKind;

#[test]
fn the_command_writes_every_file_and_resumes() {
    let dir = scratch("cli");
    let out = dir.to_str().unwrap();
    let common = [
        "monte-carlo",
        "--hours",
        "2",
        "--restitution-range",
        "0.55,0.85",
        "--rocks",
        "nominal",
        "--speed-sigma-cm-s",
        "0.5",
        "--threads",
        "2",
        "--quiet",
        "--out",
        out,
    ];
    let output = ground(&[&common[..], &["--samples", "6"]].concat());
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    for kind in OutcomeKind::ALL {
        assert!(
            stdout.contains(&format!("| {} |", kind.as_str())),
            "{stdout}"
        );
    }
    for file in [
        "samples.csv",
        "spec.json",
        "summary.json",
        "summary.md",
        "final_positions_system.png",
        "final_positions_dimorphos.png",
    ] {
        let length = std::fs::metadata(dir.join(file)).unwrap().len();
        assert!(length > 0, "{file} is empty");
    }
    let csv = std::fs::read_to_string(dir.join("samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.starts_with("sample_index,restitution,"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let outcomes = summary["statistics"]["outcomes"].as_array().unwrap();
    assert_eq!(outcomes.len(), OutcomeKind::ALL.len());
    let total: f64 = outcomes
        .iter()
        .map(|o| o["fraction"].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-12);

    let output = ground(&[&common[..], &["--samples", "8", "--resume"]].concat());
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert!(
        stdout.contains("6 resumed from samples.csv, 2 computed"),
        "{stdout}"
    );
    let csv_grown = std::fs::read_to_string(dir.join("samples.csv")).unwrap();
    assert_eq!(csv_grown.lines().count(), 9);
    assert!(csv_grown.starts_with(&csv));
}

#[test]
fn invalid_values_are_reported_with_their_flag() {
    let dir = scratch("cli-invalid");
    let out = dir.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--restitution-range", "0.9,0.5"],
            &["--restitution-range", "0.9,0.5", "LO <= HI"],
        ),
        (
            &["--restitution", "1.5"],
            &["--restitution", "1.5", "[0, 1]"],
        ),
        (
            &["--position-sigma-m", "3"],
            &["--position-sigma-m", "--state"],
        ),
        (
            &["--speed-sigma-cm-s", "-1"],
            &["--speed-sigma-cm-s -1", "[0, 1000] cm/s"],
        ),
        (&["--threads", "0"], &["--threads", "0", "at least 1"]),
        (
            &["--threads", "100000"],
            &["--threads 100000", "at most", "4 per hardware thread"],
        ),
        (
            &["--impact-angle-deg", "95"],
            &["--impact-angle-deg", "95", "[0, 90)"],
        ),
        // Huge finite values are refused up front, naming the flag.
        (&["--hours", "1e308"], &["--hours 1e308", "(0, 1000] h"]),
        (&["--speed-cm-s", "1e308"], &["--speed-cm-s 1e308", "cm/s"]),
        (
            &["--speed-sigma-cm-s", "1e308"],
            &["--speed-sigma-cm-s 1e308", "cm/s"],
        ),
        (
            &[
                "--state",
                "1300,0,0,0,0,0",
                "--velocity-sigma-mm-s",
                "1e308",
            ],
            &["--velocity-sigma-mm-s 1e308", "mm/s"],
        ),
    ];
    for &(args, expected) in cases {
        let output = ground(
            &[
                &["monte-carlo", "--samples", "2", "--quiet", "--out", out][..],
                args,
            ]
            .concat(),
        );
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        let message = String::from_utf8(output.stderr).unwrap();
        for text in expected {
            assert!(message.contains(text), "{args:?}: {message}");
        }
    }
    // Stokes uncertainty with an exact-ellipsoid Dimorphos.
    let scenario = dir.join("exact.toml");
    std::fs::write(
        &scenario,
        "base = \"didymos-post-impact\"\n[bodies.dimorphos.gravity]\nmodel = \"ellipsoid\"\n",
    )
    .unwrap();
    let output = ground(&[
        "monte-carlo",
        "--scenario",
        scenario.to_str().unwrap(),
        "--stokes-percent",
        "10",
        "--quiet",
        "--out",
        out,
    ]);
    assert_eq!(output.status.code(), Some(1));
    let message = String::from_utf8(output.stderr).unwrap();
    assert!(
        message.contains("--stokes-percent") && message.contains("spherical-harmonics"),
        "{message}"
    );
    // A malformed range is refused naming the flag; a non-number is a
    // usage error (clap, exit 2) naming it too.
    let output = ground(&["monte-carlo", "--restitution-range", "0.5", "--out", out]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        String::from_utf8(output.stderr)
            .unwrap()
            .contains("--restitution-range: 1 value(s) given")
    );
    let output = ground(&["monte-carlo", "--restitution-range", "0.5,x", "--out", out]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        String::from_utf8(output.stderr)
            .unwrap()
            .contains("--restitution-range")
    );
}

#[test]
fn a_killed_campaign_over_a_finished_one_leaves_it_whole_and_resumes() {
    let dir = scratch("killed");
    let out = dir.join("campaign");
    let args = |samples: &str, extra: &[&str]| -> Vec<String> {
        let mut args: Vec<String> = [
            "monte-carlo",
            "--samples",
            samples,
            "--threads",
            "1",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(ToString::to_string)
        .collect();
        args.extend(extra.iter().map(ToString::to_string));
        args
    };
    let run = |args: &[String]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ground(&args)
    };
    assert!(run(&args("20", &[])).status.success());
    let finished = std::fs::read(out.join("samples.csv")).unwrap();
    let summary = std::fs::read(out.join("summary.md")).unwrap();
    // A fresh run over it: refused.
    let output = run(&args("20", &[]));
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("--resume"));
    // A forced, larger run killed partway.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ground"))
        .args(args("20000", &["--force"]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.join("campaign.partial");
    let rows = || {
        std::fs::read_to_string(partial.join("samples.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    test_support::wait_for_lines(&mut child, &partial.join("samples.csv"), 50);
    child.kill().unwrap();
    child.wait().unwrap();
    // The finished campaign, whole: its rows and its summary together.
    assert_eq!(std::fs::read(out.join("samples.csv")).unwrap(), finished);
    assert_eq!(std::fs::read(out.join("summary.md")).unwrap(), summary);
    ground_harness::result_dir::verify(&out).unwrap();
    // Resumed with fewer samples than it planned, the kill's rows re-drawn
    // and checked: it completes and equals an uninterrupted run.
    let kept = rows() - 1;
    let output = run(&args(&(kept + 5).to_string(), &["--resume"]));
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(&format!("{kept} resumed from samples.csv, 5 computed")),
        "{stdout}"
    );
    let whole = dir.join("whole");
    let output = ground(&[
        "monte-carlo",
        "--samples",
        &(kept + 5).to_string(),
        "--quiet",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert!(output.status.success());
    for file in ["samples.csv", "spec.json", "summary.json", "manifest.json"] {
        assert!(
            std::fs::read(out.join(file)).unwrap() == std::fs::read(whole.join(file)).unwrap(),
            "{file} differs"
        );
    }
}
