#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ground-result-dir-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.canonicalize().unwrap()
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

fn one_shot(out: &Path, text: &str) -> Manifest {
    let run = ResultDir::begin(out, Request::replaceable("ground test", false)).unwrap();
    write(run.path(), "result.csv", text);
    write(run.path(), RUN_FACTS_FILE, "{\"wall_time_s\": 1}\n");
    run.commit(serde_json::Value::Null).unwrap()
}

#[test]
fn a_committed_run_appears_whole_with_its_manifest_and_nothing_beside_it() {
    let base = scratch("commit");
    let out = base.join("result");
    let run = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
    assert!(!out.exists(), "nothing at --out before the commit");
    assert!(base.join("result.lock").exists());
    std::fs::create_dir(run.path().join("figures")).unwrap();
    write(run.path(), "a.csv", "x_m\n1\n");
    write(&run.path().join("figures"), "b.svg", "<svg/>");
    let manifest = run.commit(serde_json::json!({"k": 1})).unwrap();
    let names: Vec<&str> = manifest.files.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["a.csv", "figures/b.svg"]);
    // SHA-256("x_m\n1\n") computed independently of the module's hashing.
    assert_eq!(manifest.files[0].sha256, sha256_hex(b"x_m\n1\n"));
    assert_eq!(manifest.files[0].bytes, 6);
    assert_eq!(verify(&out).unwrap(), manifest);
    let mut left: Vec<String> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["result"], "no lock or staging directory left");
}

#[test]
fn a_failed_run_leaves_the_finished_result_as_it_was() {
    let base = scratch("fail");
    let out = base.join("r");
    one_shot(&out, "old\n");
    let before = read(&out, MANIFEST_FILE);
    {
        let run = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
        write(run.path(), "result.csv", "new, half written");
        // Dropped without a commit: the command failed.
    }
    assert_eq!(read(&out, "result.csv"), "old\n");
    assert_eq!(read(&out, MANIFEST_FILE), before);
    assert!(!base.join("r.partial").exists());
    // A replacement that finishes swaps in whole.
    one_shot(&out, "new\n");
    assert_eq!(read(&out, "result.csv"), "new\n");
    verify(&out).unwrap();
}

#[test]
fn a_second_run_into_a_locked_directory_is_refused_naming_the_first() {
    let base = scratch("lock");
    let out = base.join("r");
    let first = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
    let error = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap_err();
    let text = error.to_string();
    assert!(matches!(error, ResultDirError::Locked { .. }), "{text}");
    assert!(
        text.contains(&format!("process {}", std::process::id())),
        "{text}"
    );
    drop(first);
    ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
}

#[test]
fn the_lock_of_a_dead_process_is_taken_over_with_a_note() {
    let base = scratch("stale");
    let out = base.join("r");
    // What a killed run leaves: its lock file with its pid, unlocked (the
    // kernel released the flock with the process).
    write(
        &base,
        "r.lock",
        "{\"pid\": 4194301, \"command_line\": [\"ground\", \"gamma-map\"]}\n",
    );
    let run = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
    let notes = run.notes().join("\n");
    assert!(
        notes.contains("process 4194301 (`ground gamma-map`)"),
        "{notes}"
    );
    assert!(notes.contains("no longer running"), "{notes}");
}

#[test]
fn a_campaign_refuses_a_finished_or_foreign_directory_without_force() {
    let base = scratch("campaign");
    let out = base.join("r");
    let carried = ["rows.csv"];
    let run =
        ResultDir::begin(&out, Request::campaign("ground c", false, false, &carried)).unwrap();
    write(run.path(), "rows.csv", "1\n");
    run.commit(serde_json::Value::Null).unwrap();
    let error =
        ResultDir::begin(&out, Request::campaign("ground c", false, false, &carried)).unwrap_err();
    assert!(
        error
            .to_string()
            .contains("holds a finished run of `ground c`"),
        "{error}"
    );
    assert!(error.to_string().contains("--resume"), "{error}");
    // A foreign non-empty directory, for both kinds.
    let foreign = base.join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    write(&foreign, "notes.txt", "mine");
    for request in [
        Request::campaign("ground c", false, false, &carried),
        Request::replaceable("ground test", false),
    ] {
        let error = ResultDir::begin(&foreign, request).unwrap_err();
        assert!(error.to_string().contains("no manifest.json"), "{error}");
    }
    // A finished result of another command is foreign to a one-shot run.
    let error = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap_err();
    assert!(error.to_string().contains("`ground c`"), "{error}");
    // --force replaces, once finished.
    let run = ResultDir::begin(&foreign, Request::replaceable("ground test", true)).unwrap();
    assert_eq!(read(&foreign, "notes.txt"), "mine");
    write(run.path(), "result.csv", "r\n");
    run.commit(serde_json::Value::Null).unwrap();
    assert!(!foreign.join("notes.txt").exists());
}

#[test]
fn an_interrupted_campaign_keeps_its_rows_for_resume_and_a_fresh_run_needs_force() {
    let base = scratch("resume");
    let out = base.join("r");
    let carried = ["rows.csv", "spec.json"];
    {
        let run =
            ResultDir::begin(&out, Request::campaign("ground c", false, false, &carried)).unwrap();
        write(run.path(), "spec.json", "{}");
        write(run.path(), "rows.csv", "1\n2\n");
        // Killed here.
    }
    assert!(!out.exists());
    assert_eq!(read(&base.join("r.partial"), "rows.csv"), "1\n2\n");
    let error =
        ResultDir::begin(&out, Request::campaign("ground c", false, false, &carried)).unwrap_err();
    assert!(error.to_string().contains("interrupted run"), "{error}");
    let run = ResultDir::begin(&out, Request::campaign("ground c", true, false, &carried)).unwrap();
    assert_eq!(run.start(), &Start::Interrupted);
    assert_eq!(read(run.path(), "rows.csv"), "1\n2\n");
    write(run.path(), "rows.csv", "1\n2\n3\n");
    write(run.path(), "summary.md", "3 rows\n");
    run.commit(serde_json::Value::Null).unwrap();
    // Extending the finished run: only the carried files come along, and
    // the finished result stays until the extension has finished.
    {
        let run =
            ResultDir::begin(&out, Request::campaign("ground c", true, false, &carried)).unwrap();
        assert_eq!(run.start(), &Start::Extended);
        assert_eq!(read(run.path(), "rows.csv"), "1\n2\n3\n");
        assert!(!run.path().join("summary.md").exists());
        write(run.path(), "rows.csv", "1\n2\n3\n4\n");
    }
    assert_eq!(read(&out, "rows.csv"), "1\n2\n3\n");
    verify(&out).unwrap();
    // A campaign that failed before its first row leaves nothing behind.
    std::fs::remove_dir_all(base.join("r.partial")).unwrap();
    let fresh = base.join("fresh");
    {
        let run = ResultDir::begin(
            &fresh,
            Request::campaign("ground c", false, false, &carried),
        )
        .unwrap();
        write(run.path(), "spec.json", "{}");
    }
    assert!(!base.join("fresh.partial").exists());
}

#[test]
fn verification_names_the_changed_missing_or_added_file() {
    let base = scratch("verify");
    let out = base.join("r");
    one_shot(&out, "1,2\n");
    write(&out, "result.csv", "1,3\n");
    let error = verify(&out).unwrap_err();
    assert!(matches!(error, ResultDirError::Mismatch { .. }), "{error}");
    assert!(error.to_string().contains("result.csv"), "{error}");
    std::fs::remove_file(out.join("result.csv")).unwrap();
    let error = verify(&out).unwrap_err();
    assert!(error.to_string().contains("missing"), "{error}");
    write(&out, "result.csv", "1,2\n");
    verify(&out).unwrap();
    write(&out, "extra.bin", "x");
    let error = verify(&out).unwrap_err();
    assert!(error.to_string().contains("extra.bin"), "{error}");
    // run.json is never a result: changing it changes nothing.
    std::fs::remove_file(out.join("extra.bin")).unwrap();
    write(&out, RUN_FACTS_FILE, "{\"wall_time_s\": 9}\n");
    verify(&out).unwrap();
    verify_file(&out.join("result.csv")).unwrap();
    // A file with no manifest beside it is read as it is.
    write(&base, "hand-made.json", "{}");
    assert!(verify_file(&base.join("hand-made.json")).unwrap().is_none());
    let unfinished = base.join("unfinished");
    std::fs::create_dir(&unfinished).unwrap();
    assert!(matches!(
        verify(&unfinished),
        Err(ResultDirError::Unfinished(_))
    ));
}

#[test]
fn identical_results_have_identical_manifests() {
    let base = scratch("identical");
    one_shot(&base.join("a"), "same\n");
    one_shot(&base.join("b"), "same\n");
    assert_eq!(
        read(&base.join("a"), MANIFEST_FILE),
        read(&base.join("b"), MANIFEST_FILE)
    );
}

#[test]
fn a_replacement_cut_between_its_renames_is_put_right_by_the_next_run() {
    let base = scratch("previous");
    let out = base.join("r");
    one_shot(&out, "old\n");
    // What the two-rename fallback leaves when cut after its first rename.
    std::fs::rename(&out, base.join("r.previous")).unwrap();
    let run = ResultDir::begin(&out, Request::replaceable("ground test", false)).unwrap();
    assert!(
        run.notes().join(" ").contains("restored"),
        "{:?}",
        run.notes()
    );
    drop(run);
    assert_eq!(read(&out, "result.csv"), "old\n");
    verify(&out).unwrap();
}

#[test]
fn a_file_as_out_is_refused() {
    let base = scratch("file");
    write(&base, "plain", "x");
    let error = ResultDir::begin(
        &base.join("plain"),
        Request::replaceable("ground test", true),
    )
    .unwrap_err();
    assert!(error.to_string().contains("not a directory"), "{error}");
}
