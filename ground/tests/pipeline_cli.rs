//! `ground pipeline` end to end on the smoke profile (the smallest grids):
//! every stage runs and writes its record; a second run computes nothing;
//! changing one input re-runs exactly the stages downstream of it; a stage
//! cut short or whose files were altered is recomputed; the report renders
//! in headless Chromium with every figure loaded and no broken link.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-pipeline-cli");

use std::path::{Path, PathBuf};

const STAGES: [&str; 8] = [
    "maps",
    "min-speed",
    "design-point",
    "design-robust",
    "validation",
    "tables",
    "sil",
    "report",
];

/// `ground pipeline` on the smoke profile, run `test` in `out`, with
/// `extra` arguments and environment.
#[cfg(test)]
fn run_pipeline(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let out = out.to_str().unwrap();
    let mut args = vec![
        "pipeline",
        "--profile",
        "smoke",
        "--run",
        "test",
        "--out",
        out,
        "--threads",
        "2",
    ];
    args.extend(extra);
    let mut env = env.to_vec();
    env.push(("SOURCE_DATE_EPOCH", "1790000000"));
    test_support::run_with_env(env!("CARGO_BIN_EXE_ground"), &args, &env)
}

#[cfg(test)]
fn pipeline(out: &Path, extra: &[&str]) -> String {
    let output = run_pipeline(out, extra, &[]);
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

/// The stages the run computed, from its progress lines.
#[cfg(test)]
fn computed(stdout: &str) -> Vec<&'static str> {
    STAGES
        .iter()
        .copied()
        .filter(|stage| {
            stdout.lines().any(|line| {
                line.split_whitespace().nth(1) == Some(stage) && line.contains("computed in")
            })
        })
        .collect()
}

#[cfg(test)]
fn up_to_date(stdout: &str) -> usize {
    stdout.lines().filter(|l| l.ends_with("up to date")).count()
}

/// The hil-sim binary is the SIL stage's: build it beside ground.
#[cfg(test)]
fn build_hil_sim() {
    let ground = PathBuf::from(env!("CARGO_BIN_EXE_ground"));
    let profile_dir = ground.parent().unwrap();
    let release = profile_dir.ends_with("release");
    // The profile this test was built with (its dependencies are built
    // already): `test` writes to target/debug, as the ground binary is.
    let mut cargo = std::process::Command::new(env!("CARGO"));
    cargo.args(["build", "--quiet", "-p", "hil-sim", "--bin", "hil-sim"]);
    cargo.args(["--profile", if release { "release" } else { "test" }]);
    assert!(cargo.status().unwrap().success());
    assert!(profile_dir.join("hil-sim").exists());
}

#[test]
fn stages_are_cached_and_rerun_downstream_of_a_change() {
    build_hil_sim();
    let out = scratch("caching");
    let first = pipeline(&out, &[]);
    assert_eq!(computed(&first), STAGES, "{first}");
    for stage in STAGES {
        let record = out.join("test/pipeline").join(format!("{stage}.json"));
        assert!(record.exists(), "{}", record.display());
        ground_harness::result_dir::verify(&out.join("test").join(stage)).unwrap();
    }
    let report = out.join("test/report");
    test_support::assert_files(&report, &["report.md", "report.html"]);

    // Unchanged inputs: nothing is computed.
    let again = pipeline(&out, &[]);
    assert_eq!(computed(&again), Vec::<&str>::new(), "{again}");
    assert_eq!(up_to_date(&again), STAGES.len(), "{again}");

    // More SIL samples: the SIL and the report only.
    let sil = pipeline(&out, &["--sil-samples", "6"]);
    assert_eq!(computed(&sil), ["sil", "report"], "{sil}");

    // A stage cut short (no record): it runs again; its files come out the
    // same, so nothing downstream of it does.
    std::fs::remove_file(out.join("test/pipeline/tables.json")).unwrap();
    let cut = pipeline(&out, &["--sil-samples", "6"]);
    assert_eq!(computed(&cut), ["tables"], "{cut}");

    // A run interrupted inside the maps stage (after the maps' inputs
    // changed): its record gone, its pending marker there, and the map's
    // staging directory holding its spec and cells.csv cut after a few
    // rows, as a killed run leaves them. The stage resumes (the log says
    // how many cells it kept), its files come out the same, and nothing
    // below it runs.
    let maps = out.join("test/maps");
    let book = out.join("test/pipeline");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(book.join("maps.json")).unwrap()).unwrap();
    std::fs::remove_file(book.join("maps.json")).unwrap();
    std::fs::write(
        book.join("maps.pending"),
        format!("{}\n", record["inputs_digest"].as_str().unwrap()),
    )
    .unwrap();
    let partial = out.join("test/maps.partial");
    std::fs::create_dir(&partial).unwrap();
    std::fs::copy(maps.join("spec.json"), partial.join("spec.json")).unwrap();
    let cells = std::fs::read_to_string(maps.join("cells.csv")).unwrap();
    let cut: String = cells.lines().take(6).map(|l| format!("{l}\n")).collect();
    std::fs::write(partial.join("cells.csv"), cut).unwrap();
    let resumed = pipeline(&out, &["--sil-samples", "6"]);
    assert_eq!(computed(&resumed), ["maps"], "{resumed}");
    let log = std::fs::read_to_string(book.join("maps.log")).unwrap();
    assert!(log.contains("5 cells resumed from cells.csv"), "{log}");
    assert!(!partial.exists());

    // An altered result file: that stage is recomputed.
    let csv = out.join("test/validation/summary.md");
    std::fs::write(&csv, "edited\n").unwrap();
    let altered = pipeline(&out, &["--sil-samples", "6"]);
    assert_eq!(computed(&altered), ["validation"], "{altered}");

    // A failing stage leaves its previous result: --from-shards 0 is
    // refused by name, and shard directories that are not there are
    // named, the finished sil/ untouched both times.
    let sil_dir = out.join("test/sil");
    let before = ground_harness::result_dir::verify(&sil_dir).unwrap();
    for (count, expected) in [
        ("0", "--from-shards 0: expected"),
        ("2", "no shard directory"),
    ] {
        let output = run_pipeline(
            &out,
            &["--stage", "sil", "--from-shards", count, "--force"],
            &[],
        );
        assert!(!output.status.success(), "--from-shards {count}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{stderr}");
        assert_eq!(
            ground_harness::result_dir::verify(&sil_dir).unwrap(),
            before
        );
    }

    // Tables of other limits copied into the run's tables/: the SIL stage
    // sees the files as they are (it re-runs), and the whole pipeline
    // then rebuilds the tables and re-runs the SIL on them (not "up to
    // date": its last result is of tables that no longer exist).
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("test/pipeline/tables.json")).unwrap(),
    )
    .unwrap();
    let mut build: Vec<String> = record["command"]
        .as_array()
        .unwrap()
        .iter()
        .skip(1)
        .map(|v| v.as_str().unwrap().to_string())
        .filter(|a| a != "--force")
        .collect();
    let other = out.join("other-tables");
    let at = build.iter().position(|a| a == "--out").unwrap();
    build[at + 1] = other.display().to_string();
    build.extend(["--min-settle-probability".into(), "0.01".into()]);
    let build: Vec<&str> = build.iter().map(String::as_str).collect();
    let output = test_support::run_with_env(
        env!("CARGO_BIN_EXE_ground"),
        &build,
        &[("SOURCE_DATE_EPOCH", "1790000000")],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for entry in std::fs::read_dir(&other).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(
            entry.path(),
            out.join("test/tables").join(entry.file_name()),
        )
        .unwrap();
    }
    let sil = pipeline(&out, &["--sil-samples", "6", "--stage", "sil"]);
    assert_eq!(computed(&sil), ["sil"], "{sil}");
    let reported = pipeline(&out, &["--sil-samples", "6", "--stage", "report"]);
    assert_eq!(computed(&reported), ["report"], "{reported}");
    let whole = pipeline(&out, &["--sil-samples", "6"]);
    assert_eq!(computed(&whole), ["tables", "sil", "report"], "{whole}");

    // A changed program re-runs the stages it runs: another hil-sim
    // binary (one byte appended) re-runs the SIL only (its files come out
    // the same, so the report stays).
    let hil_sim = PathBuf::from(env!("CARGO_BIN_EXE_ground")).with_file_name("hil-sim");
    let changed = out.join("hil-sim-changed");
    let mut bytes = std::fs::read(&hil_sim).unwrap();
    bytes.push(0);
    std::fs::write(&changed, bytes).unwrap();
    std::fs::set_permissions(
        &changed,
        std::os::unix::fs::PermissionsExt::from_mode(0o755),
    )
    .unwrap();
    let output = run_pipeline(
        &out,
        &["--sil-samples", "6"],
        &[("GROUND_HIL_SIM", changed.to_str().unwrap())],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(computed(&stdout), ["sil"], "{stdout}");

    // Another pipeline holding the run: this one is refused, naming it.
    let held = ground_harness::result_dir::DirLock::acquire(
        &out.join("test.lock"),
        &out.join("test"),
        true,
    )
    .unwrap();
    let output = run_pipeline(&out, &["--sil-samples", "6"], &[]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&format!("in use by process {}", std::process::id())),
        "{stderr}"
    );
    drop(held);

    // Another restitution range (a scenario file): everything from the
    // maps down.
    let scenario = out.join("narrow-restitution.toml");
    std::fs::write(
        &scenario,
        "base = \"didymos-post-impact\"\n[surface]\nrestitution = [0.6, 0.8]\n",
    )
    .unwrap();
    let narrow = pipeline(
        &out,
        &[
            "--sil-samples",
            "6",
            "--scenario",
            scenario.to_str().unwrap(),
        ],
    );
    assert_eq!(computed(&narrow), STAGES, "{narrow}");

    check_html_in_chromium(&report.join("report.html"));
}

#[test]
fn bad_arguments_are_named() {
    let out = scratch("arguments");
    for (args, expected) in [
        (vec!["--run", "../x"], "--run"),
        (vec!["--run", ""], "--run"),
        (vec!["--slurm", "--stage", "maps"], "--stage"),
        (vec!["--sil-samples", "0"], "--sil-samples"),
        (vec!["--validation-samples", "0"], "--validation-samples"),
        (vec!["--threads", "0"], "--threads"),
    ] {
        let mut all = vec![
            "pipeline",
            "--profile",
            "smoke",
            "--out",
            out.to_str().unwrap(),
        ];
        all.extend(args.iter());
        let output = ground(&all);
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    // A stage whose inputs have not run.
    let output = ground(&[
        "pipeline",
        "--profile",
        "smoke",
        "--out",
        out.to_str().unwrap(),
        "--stage",
        "tables",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("has not finished"), "{stderr}");
}

/// Chromium, if installed (`GROUND_REQUIRE_CHROMIUM=1` makes its absence
/// a failure, as in CI).
#[cfg(test)]
fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|dir| dir.join(name))
                    .find(|path| path.exists())
            })
        });
    if found.is_none() && std::env::var_os("GROUND_REQUIRE_CHROMIUM").is_some() {
        panic!("GROUND_REQUIRE_CHROMIUM is set but no chromium is on PATH");
    }
    found
}

#[cfg(test)]
fn check_html_in_chromium(report: &Path) {
    let Some(browser) = chromium() else {
        eprintln!("no chromium on PATH: the report's browser check is skipped");
        return;
    };
    let check = report
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("browser-check");
    std::fs::create_dir_all(&check).unwrap();
    std::fs::copy(report, check.join("report.html")).unwrap();
    std::fs::write(
        check.join("check.html"),
        r#"<!DOCTYPE html><html><body>
<iframe id="report" src="report.html" style="width:1200px;height:900px"></iframe>
<pre id="result">not loaded</pre>
<script>
const frame = document.getElementById('report');
frame.addEventListener('load', () => {
  const doc = frame.contentDocument;
  const images = [...doc.images];
  const broken = images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt);
  const links = [...doc.querySelectorAll('a[href]')];
  const badLinks = links.map(a => a.getAttribute('href'))
    .filter(h => !(h.startsWith('#') && doc.getElementById(h.slice(1))));
  document.getElementById('result').textContent = 'RESULT ' + JSON.stringify({
    images: images.length, broken, links: links.length, badLinks,
    sections: doc.querySelectorAll('h2').length, tables: doc.querySelectorAll('table').length});
});
</script></body></html>"#,
    )
    .unwrap();
    let profile = check.join("profile");
    let common = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--allow-file-access-from-files",
        "--virtual-time-budget=20000",
    ];
    let user_data = format!("--user-data-dir={}", profile.display());
    let output = std::process::Command::new(&browser)
        .args(common)
        .arg(&user_data)
        .arg("--dump-dom")
        .arg(format!("file://{}", check.join("check.html").display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&output.stdout);
    let start = dom.find("RESULT ").unwrap_or_else(|| {
        panic!(
            "the report did not load in {}: {dom}\n{}",
            browser.display(),
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let text = &dom[start + 7..];
    let text = &text[..text.find("</pre>").unwrap()];
    let text = text
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    let result: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(result["images"].as_u64().unwrap() >= 10, "{result}");
    assert_eq!(result["broken"], serde_json::json!([]), "{result}");
    assert!(result["links"].as_u64().unwrap() >= 8, "{result}");
    assert_eq!(result["badLinks"], serde_json::json!([]), "{result}");
    assert!(result["sections"].as_u64().unwrap() >= 9, "{result}");
    // And it renders to a picture.
    let screenshot = check.join("report.png");
    let status = std::process::Command::new(&browser)
        .args(common)
        .arg(&user_data)
        .arg("--window-size=1200,1600")
        .arg(format!("--screenshot={}", screenshot.display()))
        .arg(format!("file://{}", check.join("report.html").display()))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(std::fs::metadata(&screenshot).unwrap().len() > 10_000);
}
