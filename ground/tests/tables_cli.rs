//! `ground tables build|show` and `ground uplink encode|send|verify` end to
//! end: tables built twice are byte-identical, their provenance records
//! match the headers, a changed input changes them; the images reach a
//! flight core over TCP and read back byte for byte; bad input is named.

#![allow(clippy::unwrap_used)]

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-tables-cli");

use std::path::Path;

const EPOCH: (&str, &str) = ("SOURCE_DATE_EPOCH", "1790000000");

fn run(args: &[&str]) -> String {
    let output = test_support::run_with_env(env!("CARGO_BIN_EXE_ground"), args, &[EPOCH]);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn refused(args: &[&str], flag: &str) {
    let output = ground(args);
    assert!(!output.status.success(), "{args:?} accepted");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains(flag), "{args:?}: {stderr}");
}

fn build(design: &Path, map: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "tables",
        "build",
        "--design",
        design.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--position-3sigma-m",
        "1",
        "--magnitude-3sigma-percent",
        "0.1",
        "--pointing-3sigma-deg",
        "0.05",
        "--bound-samples",
        "32",
        "--box-samples",
        "32",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args);
}

const IMAGES: [&str; 7] = [
    "surrogate_deployment.bin",
    "limits_deployment.bin",
    "surrogate_braking.bin",
    "limits_braking.bin",
    "settle_boundary_smooth.bin",
    "settle_boundary_nominal-rocks.bin",
    "settle_boundary_flat-rocks.bin",
];

#[test]
fn tables_are_reproducible_traceable_and_reach_the_flight_core() {
    let root = scratch("build");
    let (point, map) = (root.join("point"), root.join("map"));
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
        "--check-cells",
        "2:0",
        "--check-samples",
        "4",
        "--quiet",
        "--out",
        map.to_str().unwrap(),
    ]);
    let design = point.join("design.json");
    // The same command (output directory included: the command line is
    // in the provenance) run three times, the results moved aside.
    let (a, b, c) = (root.join("a"), root.join("b"), root.join("c"));
    let out = root.join("out");
    for (moved, extra) in [(&a, &[][..]), (&b, &[][..]), (&c, &["--seed", "2"][..])] {
        build(&design, &map, &out, extra);
        std::fs::rename(&out, moved).unwrap();
    }
    let mut files: Vec<String> = IMAGES.iter().map(|s| s.to_string()).collect();
    files.extend(IMAGES.iter().map(|s| s.replace(".bin", ".prov.json")));
    files.push("manifest.json".into());
    for file in &files {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(x == y, "{file} differs between two identical builds");
    }
    // Another seed of the error sample: other bounds, other provenance.
    for file in ["surrogate_braking.bin", "surrogate_braking.prov.json"] {
        assert!(
            std::fs::read(a.join(file)).unwrap() != std::fs::read(c.join(file)).unwrap(),
            "{file} did not change with the seed"
        );
    }
    // Every image's header carries its record's SHA-256.
    for image in IMAGES {
        let shown = run(&["tables", "show", a.join(image).to_str().unwrap()]);
        assert!(shown.contains("matches"), "{image}: {shown}");
    }
    let shown = run(&[
        "tables",
        "show",
        a.join("surrogate_braking.bin").to_str().unwrap(),
    ]);
    assert!(shown.contains("10 inputs, 5 outputs"), "{shown}");
    assert!(shown.contains("nav_brk_vx"), "{shown}");
    let record = a.join("surrogate_braking.prov.json");
    let text = std::fs::read_to_string(&record).unwrap();
    for key in [
        "design_sha256",
        "command_line",
        "error_budget",
        "creation_time_s",
        "source_revision",
    ] {
        assert!(text.contains(key), "the record lacks {key}");
    }
    std::fs::write(&record, text.replace("\"seed\": 1", "\"seed\": 7")).unwrap();
    let shown = run(&[
        "tables",
        "show",
        a.join("surrogate_braking.bin").to_str().unwrap(),
    ]);
    assert!(shown.contains("DOES NOT MATCH"), "{shown}");
    std::fs::write(&record, &text).unwrap();

    // The frame stream.
    let stream = root.join("uplink.frames");
    let printed = run(&[
        "uplink",
        "encode",
        "--tables",
        a.to_str().unwrap(),
        "--chunk-len",
        "128",
        "--out",
        stream.to_str().unwrap(),
    ]);
    assert!(printed.contains("7 images"), "{printed}");
    assert!(std::fs::metadata(&stream).unwrap().len() > 0);

    // Send and verify over TCP to the native flight-core loop.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        let mut store = fsw_core::host_store();
        for _ in 0..2 {
            let (mut socket, _) = listener.accept().unwrap();
            ground_harness::uplink::serve_stream(&mut socket, &mut store).unwrap();
        }
        store
    });
    let sent = run(&[
        "uplink",
        "send",
        "--tables",
        a.to_str().unwrap(),
        "--tcp",
        &address,
    ]);
    assert_eq!(sent.matches("uploaded").count(), 7, "{sent}");
    assert!(sent.contains("COMMITTED"), "{sent}");
    let verified = run(&[
        "uplink",
        "verify",
        "--tables",
        a.to_str().unwrap(),
        "--tcp",
        &address,
    ]);
    assert_eq!(verified.matches("verified").count(), 7, "{verified}");
    let store = server.join().unwrap();
    for image in IMAGES {
        let bytes = std::fs::read(a.join(image)).unwrap();
        let key = ground_harness::uplink::key_of(&bytes).unwrap();
        assert!(
            test_support::dump_all(&store, key).unwrap() == bytes,
            "{image}"
        );
    }

    // Bad input, named.
    let d = design.to_str().unwrap();
    let m = map.to_str().unwrap();
    let bad = root.join("bad");
    let o = bad.to_str().unwrap();
    refused(
        &[
            "tables",
            "build",
            "--design",
            d,
            "--map",
            m,
            "--bound-factor",
            "0.5",
            "--out",
            o,
        ],
        "--bound-factor",
    );
    refused(
        &[
            "tables",
            "build",
            "--design",
            d,
            "--map",
            m,
            "--surface",
            "gravel",
            "--out",
            o,
        ],
        "--surface",
    );
    refused(
        &["tables", "build", "--design", d, "--map", d, "--out", o],
        "--map",
    );
    refused(
        &["tables", "build", "--design", m, "--map", m, "--out", o],
        "design",
    );
    refused(
        &[
            "tables",
            "build",
            "--design",
            d,
            "--map",
            m,
            "--qmc-samples",
            "3",
            "--out",
            o,
        ],
        "--qmc-samples",
    );
    refused(
        &["uplink", "send", "--tables", a.to_str().unwrap()],
        "--tcp",
    );
    refused(
        &[
            "uplink",
            "encode",
            "--tables",
            a.to_str().unwrap(),
            "--chunk-len",
            "0",
            "--out",
            o,
        ],
        "--chunk-len",
    );
    refused(&["uplink", "encode", d, "--out", o], "not a table image");
    refused(&["tables", "show", d], "design.json");
}
