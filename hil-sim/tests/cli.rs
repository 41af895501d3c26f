//! `hil-sim`'s command line refuses bad input with a message naming the
//! flag, and exits with status 1.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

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
    let (tables, sil) = (dir.join("tables"), dir.join("sil"));
    std::fs::create_dir_all(&tables).unwrap();
    std::fs::create_dir_all(&sil).unwrap();
    let image = test_support::image(&test_support::golden_surrogate(), 0);
    std::fs::write(tables.join("surrogate_deployment.bin"), &image).unwrap();
    std::fs::write(tables.join("surrogate_deployment.prov.json"), "{}").unwrap();
    std::fs::write(
        tables.join("manifest.json"),
        r#"[{"file": "surrogate_deployment.bin", "provenance": "surrogate_deployment.prov.json"}]"#,
    )
    .unwrap();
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
