//! `ground gamma-map` end to end on a small map: the files, bit-identical
//! results on 1 and 2 threads, a resumed run equal to an uninterrupted one
//! byte for byte, and invalid flags reported by name.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-gamma-map-cli");

use std::path::Path;

/// A fixed creation time, so the table images are reproducible.
const EPOCH: (&str, &str) = ("SOURCE_DATE_EPOCH", "1790000000");

/// Files whose bytes depend only on the inputs (not on timing).
const DETERMINISTIC: [&str; 8] = [
    "cells.csv",
    "spec.json",
    "checks.csv",
    "check_final_positions.csv",
    "settle_boundary.csv",
    "settle_boundary_smooth.bin",
    "settle_boundary_smooth.prov.json",
    "settle_boundary_nominal-rocks.bin",
];

#[cfg(test)]
fn small_map(out: &Path, threads: &str, extra: &[&str]) -> std::process::Output {
    let out = out.to_str().unwrap();
    let args = [
        &[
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
            "2:0,10:60",
            "--check-samples",
            "20",
            "--threads",
            threads,
            "--quiet",
            "--out",
            out,
        ][..],
        extra,
    ]
    .concat();
    test_support::run_with_env(env!("CARGO_BIN_EXE_ground"), &args, &[EPOCH])
}

#[cfg(test)]
fn succeeded(output: &std::process::Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout.clone()).unwrap()
}

#[cfg(test)]
fn same_files(a: &Path, b: &Path) {
    for file in DETERMINISTIC {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(
            x == y,
            "{file} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn one_and_two_threads_give_the_same_files_and_a_resumed_map_equals_an_uninterrupted_one() {
    let one = scratch("one-thread");
    let stdout = succeeded(&small_map(&one, "1", &[]));
    assert!(stdout.contains("## Settle boundary"), "{stdout}");
    test_support::assert_files(
        &one,
        &[
            "summary.md",
            "gamma_smooth.png",
            "gamma_smooth_position.png",
            "gamma_nominal-rocks.png",
            "gamma_settle_relation.png",
            "check_final_positions_smooth.png",
        ],
    );
    let cells = std::fs::read_to_string(one.join("cells.csv")).unwrap();
    // 3 speeds × 3 angles × 2 surfaces, plus the header.
    assert_eq!(cells.lines().count(), 19);
    assert!(cells.starts_with("surface,speed_cm_s,impact_angle_deg,gamma_full,"));
    let image = std::fs::read(one.join("settle_boundary_smooth.bin")).unwrap();
    let decoded = tables::decode::<tables::SettleBoundaryTable>(&image).unwrap();
    assert_eq!(decoded.0.meta.table_id, 0);
    assert_eq!(decoded.0.meta.creation_time_s, 1_790_000_000);

    let two = scratch("two-threads");
    succeeded(&small_map(&two, "2", &[]));
    same_files(&one, &two);

    // An interrupted run: five finished cells in completion order (not
    // sorted) and a row cut short by the power failure.
    let resumed = scratch("resumed");
    std::fs::copy(one.join("spec.json"), resumed.join("spec.json")).unwrap();
    let mut lines: Vec<&str> = cells.lines().collect();
    let header = lines.remove(0);
    let mut partial = format!("{header}\n");
    for index in [7, 2, 11, 0, 16] {
        partial.push_str(lines[index]);
        partial.push('\n');
    }
    partial.push_str(&lines[5][..lines[5].len() / 2]);
    std::fs::write(resumed.join("cells.csv"), partial).unwrap();
    let stdout = succeeded(&small_map(&resumed, "2", &["--resume"]));
    assert!(
        stdout.contains("13 cells = 117 trajectories computed by this run, 5 cells resumed"),
        "{stdout}"
    );
    same_files(&one, &resumed);

    // Resuming another map is refused, naming what differs.
    let output = small_map(&resumed, "2", &["--resume", "--seed", "9"]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("seed: 1 -> 9"), "{stderr}");
}

#[test]
fn invalid_flags_are_reported_by_name() {
    let dir = scratch("invalid");
    let out = dir.to_str().unwrap();
    for (flags, expected) in [
        (&["--speed-step-cm-s", "0"][..], "--speed-step-cm-s"),
        (&["--speed-min-cm-s", "-1"][..], "--speed-min-cm-s"),
        (&["--angle-max-deg", "95"][..], "--angle-max-deg"),
        (&["--level", "9"][..], "--level"),
        (&["--surfaces", "smooth,gravel"][..], "--surfaces"),
        (&["--check-cells", "3.3:7"][..], "--check-cells"),
        (&["--check-cells", "fast"][..], "--check-cells"),
        (&["--threshold", "0"][..], "--threshold"),
        (&["--early-time-h", "0.5"][..], "--early-time-h"),
        (&["--hours", "nan"][..], "--hours"),
        // A value in an error is written compactly, not in 300 digits.
        (
            &["--speed-step-cm-s", "1e-300"][..],
            "--speed-step-cm-s 1..20 step 1e-300",
        ),
        (
            &["--surfaces", "smooth,smooth"][..],
            "each surface model once",
        ),
    ] {
        let output = ground(&[&["gamma-map", "--out", out, "--quiet"][..], flags].concat());
        assert!(!output.status.success(), "{flags:?} was accepted");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{flags:?}: {stderr}");
    }
}

/// A map of a few seconds on one thread (level 3, 20 cells).
#[cfg(test)]
fn slow_map_args(out: &Path, hours: &str) -> Vec<String> {
    [
        "gamma-map",
        "--speed-min-cm-s",
        "2",
        "--speed-max-cm-s",
        "10",
        "--speed-step-cm-s",
        "2",
        "--angle-max-deg",
        "60",
        "--angle-step-deg",
        "20",
        "--level",
        "3",
        "--surfaces",
        "smooth",
        "--check-samples",
        "0",
        "--hours",
        hours,
        "--threads",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(ToString::to_string)
    .collect()
}

#[cfg(test)]
fn ground_owned(args: &[String]) -> std::process::Output {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    test_support::run_with_env(env!("CARGO_BIN_EXE_ground"), &args, &[EPOCH])
}

#[test]
fn a_finished_map_survives_a_fresh_run_a_second_run_and_a_kill() {
    let root = scratch("transaction");
    let out = root.join("map");
    succeeded(&ground_owned(&slow_map_args(&out, "12")));
    let finished = std::fs::read(out.join("cells.csv")).unwrap();
    ground_harness::result_dir::verify(&out).unwrap();

    // A fresh run over it is refused, naming what to do.
    let output = ground_owned(&slow_map_args(&out, "11"));
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("holds a finished run of `ground gamma-map`")
            && stderr.contains("--resume")
            && stderr.contains("--force"),
        "{stderr}"
    );

    // A forced run over it, killed partway: a second run meanwhile is
    // refused naming the first; after the kill the finished map is
    // whole and the killed run's rows wait in map.partial.
    let mut forced = slow_map_args(&out, "11");
    forced.push("--force".into());
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ground"))
        .args(&forced)
        .env(EPOCH.0, EPOCH.1)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = root.join("map.partial");
    let rows = |p: &Path| {
        std::fs::read_to_string(p.join("cells.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    test_support::wait_for_lines(&mut child, &partial.join("cells.csv"), 4);
    let second = ground_owned(&slow_map_args(&out, "11"));
    assert!(!second.status.success());
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        stderr.contains(&format!("in use by process {}", child.id())),
        "{stderr}"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(out.join("cells.csv")).unwrap(), finished);
    ground_harness::result_dir::verify(&out).unwrap();
    assert!(rows(&partial) >= 4);

    // A fresh run now would discard those rows: refused without --force.
    let output = ground_owned(&slow_map_args(&out, "11"));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("interrupted run"), "{stderr}");

    // Resumed, it finishes into place (the dead run's lock taken over),
    // and equals an uninterrupted run of the same map.
    let mut resume = slow_map_args(&out, "11");
    resume.push("--resume".into());
    let output = ground_owned(&resume);
    let stdout = succeeded(&output);
    assert!(stdout.contains("cells resumed from cells.csv"), "{stdout}");
    assert!(!partial.exists());
    let whole = root.join("whole");
    succeeded(&ground_owned(&slow_map_args(&whole, "11")));
    for file in [
        "cells.csv",
        "spec.json",
        "settle_boundary_smooth.bin",
        "manifest.json",
    ] {
        assert!(
            std::fs::read(out.join(file)).unwrap() == std::fs::read(whole.join(file)).unwrap(),
            "{file} of the resumed map differs from the uninterrupted one"
        );
    }
}
