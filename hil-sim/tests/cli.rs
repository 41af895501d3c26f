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
