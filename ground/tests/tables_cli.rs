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

/// A small point design and γ̃ map in `root` (`point/`, `map/`).
fn design_and_map(root: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let design =
        test_support::small_point_design(env!("CARGO_BIN_EXE_ground"), &root.join("point"));
    let map = root.join("map");
    test_support::small_gamma_map(env!("CARGO_BIN_EXE_ground"), &map, &[]);
    (design, map)
}

/// Every file of `dir` with its bytes, by name.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

#[test]
fn tables_are_reproducible_traceable_and_reach_the_flight_core() {
    let root = scratch("build");
    let (design, map) = design_and_map(&root);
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
    // A record that does not match: shown, and the exit status says so.
    let output = ground(&[
        "tables",
        "show",
        a.join("surrogate_braking.bin").to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let shown = String::from_utf8_lossy(&output.stdout);
    assert!(shown.contains("DOES NOT MATCH"), "{shown}");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("surrogate_braking.prov.json"), "{stderr}");
    std::fs::write(&record, &text).unwrap();
    // No record beside the image: likewise.
    let lone = root.join("lone.bin");
    std::fs::copy(a.join("limits_braking.bin"), &lone).unwrap();
    let output = ground(&["tables", "show", lone.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(
        String::from_utf8_lossy(&output.stdout).contains("no record beside the image"),
        "{}",
        String::from_utf8_lossy(&output.stdout)
    );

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

#[test]
fn a_failed_rebuild_leaves_the_tables_whole_and_an_image_in_the_wrong_slot_is_refused() {
    let root = scratch("transaction");
    let (design, map) = design_and_map(&root);
    let tables = root.join("tables");
    build(&design, &map, &tables, &[]);
    let before = snapshot(&tables);
    let encode = |dir: &Path| {
        ground(&[
            "uplink",
            "encode",
            "--tables",
            dir.to_str().unwrap(),
            "--out",
            root.join("frames").to_str().unwrap(),
        ])
    };
    assert!(encode(&tables).status.success());

    // A limit the flight table cannot hold is refused before any work.
    let mut args = vec![
        "tables",
        "build",
        "--design",
        design.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--quiet",
        "--out",
        tables.to_str().unwrap(),
    ];
    args.extend(["--max-footprint-m", "0"]);
    refused(&args, "--max-footprint-m 0");
    assert!(snapshot(&tables) == before);

    // A rebuild that fails late (a settle boundary whose record was
    // replaced, in an otherwise consistent map directory): the finished
    // tables stay as they were, byte for byte, and still check out.
    let bad_map = root.join("bad-map");
    let staged = ground_harness::result_dir::ResultDir::begin(
        &bad_map,
        ground_harness::result_dir::Request::replaceable("ground gamma-map", false),
    )
    .unwrap();
    for (name, bytes) in snapshot(&map) {
        if name != "manifest.json" {
            std::fs::write(staged.path().join(&name), bytes).unwrap();
        }
    }
    std::fs::write(
        staged.path().join("settle_boundary_flat-rocks.prov.json"),
        "{}\n",
    )
    .unwrap();
    staged.commit(serde_json::Value::Null).unwrap();
    let output = test_support::run_with_env(
        env!("CARGO_BIN_EXE_ground"),
        &[
            "tables",
            "build",
            "--design",
            design.to_str().unwrap(),
            "--map",
            bad_map.to_str().unwrap(),
            "--position-3sigma-m",
            "1",
            "--bound-samples",
            "16",
            "--box-samples",
            "16",
            "--level",
            "1",
            "--quiet",
            "--out",
            tables.to_str().unwrap(),
        ],
        &[EPOCH],
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("settle_boundary_flat-rocks"), "{stderr}");
    assert!(
        snapshot(&tables) == before,
        "a failed build changed the tables"
    );
    assert!(!root.join("tables.partial").exists());
    assert!(encode(&tables).status.success());

    // A deployment surrogate copied over the braking one: refused by the
    // manifest's digest, naming the file.
    let swapped = root.join("swapped");
    std::fs::create_dir(&swapped).unwrap();
    for (name, bytes) in &before {
        std::fs::write(swapped.join(name), bytes).unwrap();
    }
    std::fs::copy(
        swapped.join("surrogate_deployment.bin"),
        swapped.join("surrogate_braking.bin"),
    )
    .unwrap();
    let output = encode(&swapped);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("surrogate_braking.bin") && stderr.contains("does not match"),
        "{stderr}"
    );
    // The same with the manifest made to agree (and the braking record
    // replaced by the deployment's): refused by the image's own slot.
    let forged = root.join("forged");
    let staged = ground_harness::result_dir::ResultDir::begin(
        &forged,
        ground_harness::result_dir::Request::replaceable("ground tables build", false),
    )
    .unwrap();
    for (name, bytes) in &before {
        if name != "manifest.json" {
            std::fs::write(staged.path().join(name), bytes).unwrap();
        }
    }
    for (from, to) in [
        ("surrogate_deployment.bin", "surrogate_braking.bin"),
        (
            "surrogate_deployment.prov.json",
            "surrogate_braking.prov.json",
        ),
    ] {
        std::fs::copy(staged.path().join(from), staged.path().join(to)).unwrap();
    }
    let manifest: serde_json::Value = serde_json::from_slice(&before["manifest.json"]).unwrap();
    staged.commit(manifest["contents"].clone()).unwrap();
    let output = encode(&forged);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("surrogate_braking.bin") && stderr.contains("header says Surrogate id 0"),
        "{stderr}"
    );

    // A foreign directory is not replaced without --force.
    let foreign = root.join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let args = [
        "tables",
        "build",
        "--design",
        design.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--quiet",
        "--out",
        foreign.to_str().unwrap(),
    ];
    refused(&args, "--force");
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn uplink_flags_are_checked_and_errors_are_sentences() {
    let image = test_support::image(&test_support::golden_limits(), 0);
    let dir = scratch("uplink-flags");
    let file = dir.join("limits.bin");
    std::fs::write(&file, &image).unwrap();
    let f = file.to_str().unwrap();
    for (flag, value) in [
        ("--attempts", "0"),
        ("--timeout-ms", "0"),
        ("--timeout-ms", "18446744073709551615"),
    ] {
        let output = ground(&["uplink", "send", f, "--tcp", "127.0.0.1:1", flag, value]);
        assert!(!output.status.success(), "{flag} {value} accepted");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains(&format!("{flag} {value}: expected")),
            "{stderr}"
        );
    }
    // A flight core that never answers: the error is a sentence, and a
    // verify does not speak of an upload.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        for _ in 0..2 {
            let (socket, _) = listener.accept().unwrap();
            std::thread::sleep(std::time::Duration::from_millis(400));
            drop(socket);
        }
    });
    let common = [
        "--tcp",
        address.as_str(),
        "--timeout-ms",
        "20",
        "--attempts",
        "2",
    ];
    let output = ground(&[&["uplink", "verify", f][..], &common].concat());
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("no valid reply to the") && !stderr.contains("upload"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("TABLEKEY") && !stderr.contains("KIND:"),
        "{stderr}"
    );
    let output = ground(&[&["uplink", "send", f][..], &common].concat());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("the upload was aborted"), "{stderr}");
    assert!(stderr.contains("limits table 0"), "{stderr}");
    server.join().unwrap();
}
