//! `hil-sim`'s command line refuses bad input with a message naming the
//! flag, and exits with status 1.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use ground_harness::result_dir::{Request, ResultDir};
use sha2::{Digest, Sha256};
use tables::TableKind;

/// A finished table directory in `dir` holding `tables` (kind, id,
/// payload image made here with a provenance record whose digest is in
/// its header), with its manifest; `rename` files it under another slot's
/// name (a forged directory).
fn table_directory(dir: &Path, rename: Option<(&str, &str)>) {
    let staged = ResultDir::begin(dir, Request::replaceable("ground tables build", true)).unwrap();
    let mut entries = Vec::new();
    let mut put = |kind: TableKind, id: u16, image_of: &dyn Fn(&tables::TableMeta) -> Vec<u8>| {
        let mut name = ground_harness::table_directory::image_file_name(kind, id).unwrap();
        let record = format!("{{\"table\": \"{name}\"}}\n");
        let meta = tables::TableMeta {
            table_id: id,
            table_version: 1,
            creation_time_s: 1_790_000_000,
            provenance_digest: Sha256::digest(record.as_bytes()).into(),
        };
        if let Some((from, to)) = rename
            && name == from
        {
            name = to.to_string();
        }
        std::fs::write(staged.path().join(&name), image_of(&meta)).unwrap();
        std::fs::write(
            staged.path().join(name.replace(".bin", ".prov.json")),
            &record,
        )
        .unwrap();
        entries.push(serde_json::json!({
            "file": name,
            "kind": ground_harness::table_directory::kind_name(kind),
            "id": id,
        }));
    };
    for id in [0, 1] {
        put(TableKind::Surrogate, id, &|meta| {
            test_support::image_with(meta, &test_support::golden_surrogate())
        });
        put(TableKind::Limits, id, &|meta| {
            let mut limits = test_support::decision_limits();
            limits.surrogate_id = id;
            test_support::image_with(meta, &limits)
        });
    }
    staged
        .commit(serde_json::json!({ "tables": entries }))
        .unwrap();
}

#[test]
fn a_table_directory_is_checked_file_by_file_and_slot_by_slot() {
    let dir = std::env::temp_dir().join(format!("hil-sim-cli-tables-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good");
    table_directory(&good, None);
    let set = hil_sim::sil::TableSet::read(&good).unwrap();
    assert_eq!(set.images.len(), 4);
    // An image changed after the build: refused by the manifest, named.
    std::fs::copy(
        good.join("surrogate_deployment.bin"),
        good.join("surrogate_braking.bin"),
    )
    .unwrap();
    let error = hil_sim::sil::TableSet::read(&good).unwrap_err().to_string();
    assert!(
        error.contains("surrogate_braking.bin") && error.contains("does not match"),
        "{error}"
    );
    // A directory whose manifest agrees but whose braking surrogate is the
    // deployment one: refused by the image's own header.
    let forged = dir.join("forged");
    table_directory(
        &forged,
        Some(("surrogate_deployment.bin", "surrogate_braking.bin")),
    );
    let error = hil_sim::sil::TableSet::read(&forged)
        .unwrap_err()
        .to_string();
    assert!(error.contains("surrogate"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn hil_sim(args: &[&str]) -> (i32, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_hil-sim"))
        .args(args)
        .output()
        .expect("hil-sim runs");
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn pil_names_the_flag_of_bad_input() {
    let dir = std::env::temp_dir().join(format!("hil-sim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("missing");
    let missing = missing.to_str().unwrap();
    let (code, stderr) = hil_sim(&[
        "pil",
        "--tables",
        missing,
        "--sil",
        missing,
        "--tcp",
        "127.0.0.1:1",
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("--tables"), "{stderr}");
    let (code, stderr) = hil_sim(&[
        "pil",
        "--tables",
        missing,
        "--sil",
        missing,
        "--tcp",
        "127.0.0.1:1",
        "--samples",
        "0",
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("--samples 0"), "{stderr}");
    // --qemu with --tcp: one flight core at a time (clap's usage error).
    let (code, stderr) = hil_sim(&[
        "pil",
        "--tables",
        missing,
        "--sil",
        missing,
        "--tcp",
        "127.0.0.1:1",
        "--qemu",
        missing,
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--qemu"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pil_refuses_a_campaign_of_other_tables_by_name() {
    use hil_sim::sil::{DecisionRecord, SampleRecord};
    let dir = std::env::temp_dir().join(format!("hil-sim-cli-other-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (tables, sil) = (dir.join("tables"), dir.join("sil"));
    std::fs::create_dir_all(&dir).unwrap();
    table_directory(&tables, None);
    std::fs::create_dir_all(&sil).unwrap();
    let record = SampleRecord {
        surface: tables::SurfaceModel::Smooth,
        index: 0,
        deployment: DecisionRecord {
            navigated: vec![0.5],
            go: false,
            reasons: 0,
            margins: None,
            statistics: None,
        },
        braking: None,
        combined_go: false,
        touched_down: false,
        settled: false,
        before_braking: false,
        outcome: "escaped".into(),
        deployment_errors: None,
        braking_errors: None,
    };
    std::fs::write(
        sil.join("samples.jsonl"),
        serde_json::to_string(&record).unwrap() + "\n",
    )
    .unwrap();
    let spec = serde_json::json!({
        "config": {"samples": 1, "seed": 1, "surfaces": ["Smooth"]},
        "tables": ["0000"],
        "design": "0000",
    });
    std::fs::write(sil.join("spec.json"), spec.to_string()).unwrap();
    let (code, stderr) = hil_sim(&[
        "pil",
        "--tables",
        tables.to_str().unwrap(),
        "--sil",
        sil.to_str().unwrap(),
        "--tcp",
        "127.0.0.1:1",
    ]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("--sil") && stderr.contains("other tables"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sil_refuses_duplicated_surfaces_and_out_of_range_counts() {
    for (flags, expected) in [
        (
            &["--surfaces", "smooth,smooth"][..],
            "--surfaces smooth: expected each surface model once",
        ),
        (&["--surfaces", "smooth,gravel"][..], "--surfaces gravel"),
        (&["--threads", "1000"][..], "--threads 1000: expected"),
        (&["--threads", "0"][..], "--threads 0: expected"),
        (&["--fault-samples", "0"][..], "--fault-samples 0: expected"),
        (&["--samples", "0"][..], "--samples 0: expected"),
    ] {
        let args = [
            &[
                "sil",
                "--tables",
                "/nonexistent",
                "--design",
                "/nonexistent",
            ][..],
            flags,
        ]
        .concat();
        let (code, stderr) = hil_sim(&args);
        assert_eq!(code, 1, "{flags:?}: {stderr}");
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
    }
}
