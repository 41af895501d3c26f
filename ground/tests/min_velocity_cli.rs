//! `ground min-velocity` end to end on small maps: the files, the same
//! results on 1 and 2 threads, and invalid flags reported by name.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-min-velocity-cli");

#[cfg(test)]
fn small(out: &std::path::Path, threads: &str) -> std::process::Output {
    ground(&[
        "min-velocity",
        "--latitude-step-deg",
        "60",
        "--longitude-step-deg",
        "120",
        "--angle-step-deg",
        "40",
        "--azimuth-step-deg",
        "180",
        "--level",
        "1",
        "--sweep-every",
        "4",
        "--threads",
        threads,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn small_maps_write_their_files_and_do_not_depend_on_the_thread_count() {
    let one = scratch("one");
    let output = small(&one, "1");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert!(
        stdout.contains("## Over the surface") && stdout.contains("## Over the incoming direction")
    );
    assert!(stdout.contains("forward check (nominal)"), "{stdout}");
    test_support::assert_files(
        &one,
        &[
            "surface.csv",
            "direction.csv",
            "min_speed_surface_nominal.png",
            "min_speed_surface_set.png",
            "min_speed_direction_nominal.png",
            "min_speed_direction_set.png",
            "summary.md",
        ],
    );
    let surface = std::fs::read_to_string(one.join("surface.csv")).unwrap();
    // Latitudes −90, −30, 30, 90 × longitudes 0, 120, 240.
    assert_eq!(surface.lines().count(), 1 + 4 * 3);
    // The poles are one point: every longitude there has the same speeds.
    let pole: Vec<String> = surface
        .lines()
        .filter(|l| l.starts_with("-90,"))
        .map(|l| l.split(',').skip(4).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(pole.len(), 3);
    assert!(pole.iter().all(|p| p == &pole[0]), "{pole:?}");

    let two = scratch("two");
    let output = small(&two, "2");
    assert!(output.status.success());
    for file in ["surface.csv", "direction.csv"] {
        assert_eq!(
            std::fs::read(one.join(file)).unwrap(),
            std::fs::read(two.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn invalid_flags_are_reported_by_name() {
    let dir = scratch("invalid");
    let out = dir.to_str().unwrap();
    for (flags, expected) in [
        (&["--latitude-step-deg", "0"][..], "--latitude-step-deg"),
        (&["--tolerance-cm-s", "0"][..], "--tolerance-cm-s"),
        (&["--max-speed-cm-s", "-3"][..], "--max-speed-cm-s"),
        (&["--level", "7"][..], "--level"),
        (&["--impact-angle-deg", "90"][..], "--impact-angle-deg"),
        (&["--maps", "moon"][..], "--maps"),
        (&["--hours", "0"][..], "--hours"),
        (
            &["--deployment-distance-m", "20000"][..],
            "--deployment-distance-m",
        ),
        // Inside Didymos: refused, not run with blank numbers.
        (
            &["--deployment-distance-m", "1"][..],
            "--deployment-distance-m 1: expected a distance beyond Dimorphos' far side (1221.9 m",
        ),
        // Checked before anything is allocated (these asked for 1.4 TB).
        (
            &["--latitude-step-deg", "1e-9"][..],
            "--latitude-step-deg 1e-9: expected a step giving at most 100,000 points",
        ),
        (
            &["--longitude-step-deg", "1e-7"][..],
            "--longitude-step-deg 1e-7",
        ),
        (&["--angle-step-deg", "1e-9"][..], "--angle-step-deg 1e-9"),
        (
            &["--azimuth-step-deg", "1e-9"][..],
            "--azimuth-step-deg 1e-9",
        ),
        // Two axes within their caps whose map is not.
        (
            &[
                "--latitude-step-deg",
                "0.01",
                "--longitude-step-deg",
                "0.01",
            ][..],
            "at most 1,000,000 points a map",
        ),
        // --work-items checks every value too.
        (
            &["--deployment-distance-m", "NaN", "--work-items"][..],
            "--deployment-distance-m",
        ),
    ] {
        let output = ground(&[&["min-velocity", "--out", out, "--quiet"][..], flags].concat());
        assert!(!output.status.success(), "{flags:?} was accepted");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{flags:?}: {stderr}");
    }
}
