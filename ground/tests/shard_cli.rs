//! `--shard K/N` and `ground merge`: the shards of a small Monte Carlo
//! campaign and of a small γ̃ map, for N = 1, 2, 3 and 7, merge into files
//! byte-identical to the single run's; a missing, duplicated, unfinished
//! or foreign shard is refused, naming it; an unfinished shard resumed
//! completes the merge.

test_support::binary_test_helpers!(ground, "CARGO_BIN_EXE_ground", "ground-shard-cli");

use std::path::{Path, PathBuf};

/// A fixed creation time, so that table images are reproducible.
const EPOCH: (&str, &str) = ("SOURCE_DATE_EPOCH", "1790000000");

const CAMPAIGN: [&str; 9] = [
    "monte-carlo",
    "--samples",
    "11",
    "--hours",
    "1",
    "--rocks",
    "nominal",
    "--speed-sigma-cm-s",
    "0.5",
];

const MAP: [&str; 19] = [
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
    "10",
];

#[cfg(test)]
fn run(args: &[&str]) -> std::process::Output {
    test_support::run_with_env(env!("CARGO_BIN_EXE_ground"), args, &[EPOCH])
}

#[cfg(test)]
fn succeeded(output: &std::process::Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

#[cfg(test)]
fn failed(output: &std::process::Output) -> String {
    assert!(
        !output.status.success(),
        "succeeded: {}",
        String::from_utf8_lossy(&output.stdout)
    );
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Runs `command` whole into `out`, and as shard K/N into `shards/K`.
#[cfg(test)]
fn run_into(command: &[&str], out: &Path, shard: Option<(u32, u32)>) {
    let out = out.to_str().unwrap();
    let shard = shard.map(|(k, n)| format!("{k}/{n}"));
    let mut args: Vec<&str> = command.to_vec();
    args.extend(["--quiet", "--threads", "2", "--out", out]);
    if let Some(shard) = &shard {
        args.extend(["--shard", shard]);
    }
    succeeded(&run(&args));
}

/// Every file of the single run but `run.json` is in `merged` with the
/// same bytes, and `merged` has no file the single run lacks.
#[cfg(test)]
fn same_files(single: &Path, merged: &Path) {
    let names = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "run.json")
            .collect();
        names.sort();
        names
    };
    assert_eq!(names(single), names(merged));
    assert!(names(single).len() >= 6, "{:?}", names(single));
    for name in names(single) {
        assert!(
            std::fs::read(single.join(&name)).unwrap()
                == std::fs::read(merged.join(&name)).unwrap(),
            "{name} differs between {} and {}",
            single.display(),
            merged.display()
        );
    }
}

#[cfg(test)]
fn shard_dirs(root: &Path, count: u32) -> Vec<PathBuf> {
    (0..count).map(|k| root.join(k.to_string())).collect()
}

#[cfg(test)]
fn merge(out: &Path, shards: &[PathBuf]) -> std::process::Output {
    let mut args = vec![
        "merge".to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(shards.iter().map(|d| d.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&args)
}

#[cfg(test)]
fn shards_merge_to_the_single_run(command: &[&str], name: &str) {
    let root = scratch(name);
    let single = root.join("single");
    run_into(command, &single, None);
    for count in [1, 2, 3, 7] {
        let shards_root = root.join(format!("shards-{count}"));
        for k in 0..count {
            run_into(command, &shards_root.join(k.to_string()), Some((k, count)));
        }
        let mut shards = shard_dirs(&shards_root, count);
        shards.reverse();
        let merged = root.join(format!("merged-{count}"));
        let stdout = succeeded(&merge(&merged, &shards));
        assert!(
            stdout.contains(&format!("merged {count} shards")),
            "{stdout}"
        );
        same_files(&single, &merged);
    }
}

#[test]
#[cfg(test)]
fn monte_carlo_shards_merge_to_the_single_run() {
    shards_merge_to_the_single_run(&CAMPAIGN, "monte-carlo");
}

#[test]
#[cfg(test)]
fn gamma_map_shards_merge_to_the_single_run() {
    shards_merge_to_the_single_run(&MAP, "gamma-map");
}

#[test]
#[cfg(test)]
fn min_velocity_shards_merge_to_the_single_run() {
    let command = [
        "min-velocity",
        "--latitude-step-deg",
        "90",
        "--longitude-step-deg",
        "120",
        "--angle-step-deg",
        "40",
        "--azimuth-step-deg",
        "120",
        "--level",
        "1",
        "--sweep-every",
        "4",
    ];
    shards_merge_to_the_single_run(&command, "min-velocity");
}

#[test]
#[cfg(test)]
fn design_validation_shards_merge_to_the_single_run() {
    let root = scratch("design-validate");
    let point = root.join("point");
    succeeded(&run(&[
        "design",
        "point",
        "--max-braking-time-h",
        "1.5",
        "--max-braking-lead-h",
        "0.5",
        "--quiet",
        "--out",
        point.to_str().unwrap(),
    ]));
    let design = point.join("design.json");
    let design = design.to_str().unwrap();
    let command = ["design", "validate", "--designs", design, "--samples", "5"];
    shards_merge_to_the_single_run(&command, "design-validate-runs");
}

#[test]
#[cfg(test)]
fn missing_duplicated_unfinished_and_foreign_shards_are_named() {
    let root = scratch("refusals");
    let shards = shard_dirs(&root.join("shards"), 3);
    for (k, dir) in shards.iter().enumerate() {
        run_into(&CAMPAIGN, dir, Some((k as u32, 3)));
    }
    let out = root.join("merged");

    let stderr = failed(&merge(&out, &[shards[0].clone(), shards[2].clone()]));
    assert!(stderr.contains("shard(s) 1 of 3 missing"), "{stderr}");

    let stderr = failed(&merge(
        &out,
        &[
            shards[0].clone(),
            shards[1].clone(),
            shards[1].clone(),
            shards[2].clone(),
        ],
    ));
    assert!(stderr.contains("shard 1/3 is given twice"), "{stderr}");

    // A shard of another run (another seed).
    let foreign = root.join("foreign");
    let mut other: Vec<&str> = CAMPAIGN.to_vec();
    other.extend(["--seed", "5"]);
    run_into(&other, &foreign, Some((1, 3)));
    let stderr = failed(&merge(
        &out,
        &[shards[0].clone(), foreign, shards[2].clone()],
    ));
    assert!(stderr.contains("is a shard of another run"), "{stderr}");
    assert!(stderr.contains("--seed"), "{stderr}");

    // A killed shard: no directory, its rows in <dir>.partial (its record
    // unfinished, its file cut short), as a killed run leaves them. The
    // merge names it; resuming that shard alone completes it.
    let partial = shards[1].with_file_name("1.partial");
    std::fs::rename(&shards[1], &partial).unwrap();
    std::fs::remove_file(partial.join("manifest.json")).unwrap();
    let record_path = partial.join("shard.json");
    let record = std::fs::read_to_string(&record_path).unwrap();
    std::fs::write(
        &record_path,
        record.replace("\"complete\": true", "\"complete\": false"),
    )
    .unwrap();
    let samples = std::fs::read_to_string(partial.join("samples.csv")).unwrap();
    let cut: String = samples.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(partial.join("samples.csv"), cut).unwrap();
    let stderr = failed(&merge(&out, &shards));
    assert!(stderr.contains("not finished"), "{stderr}");
    assert!(
        stderr.contains(&format!("1/3 in {}", shards[1].display())),
        "{stderr}"
    );
    assert!(!out.exists());

    // A finished shard whose rows were cut afterwards: its manifest says
    // so, naming the file.
    let cut_shard = root.join("cut-shard");
    std::fs::create_dir(&cut_shard).unwrap();
    for entry in std::fs::read_dir(&shards[2]).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), cut_shard.join(entry.file_name())).unwrap();
    }
    let rows = std::fs::read_to_string(cut_shard.join("samples.csv")).unwrap();
    let cut: String = rows.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(cut_shard.join("samples.csv"), cut).unwrap();
    let stderr = failed(&merge(
        &out,
        &[shards[0].clone(), partial.clone(), cut_shard],
    ));
    assert!(
        stderr.contains("samples.csv") && stderr.contains("does not match"),
        "{stderr}"
    );

    let mut resume: Vec<&str> = CAMPAIGN.to_vec();
    resume.push("--resume");
    let stdout = {
        let dir = shards[1].to_str().unwrap();
        let mut args = resume.clone();
        args.extend(["--quiet", "--out", dir, "--shard", "1/3"]);
        succeeded(&run(&args))
    };
    assert!(
        stdout.contains("1 resumed from samples.csv, 3 computed"),
        "{stdout}"
    );
    succeeded(&merge(&out, &shards));
    let single = root.join("single");
    run_into(&CAMPAIGN, &single, None);
    same_files(&single, &out);

    // Bad --shard values are refused by name.
    for bad in ["3/3", "1", "a/b", "0/0"] {
        let stderr = failed(&ground(&["monte-carlo", "--samples", "2", "--shard", bad]));
        assert!(stderr.contains("--shard"), "{bad}: {stderr}");
        assert!(stderr.contains("expected K/N"), "{bad}: {stderr}");
    }
    // More shards than samples: the empty shards merge like the others.
    let few: Vec<&str> = ["monte-carlo", "--samples", "2", "--hours", "1"].to_vec();
    let many = root.join("more-shards-than-samples");
    for k in 0..5 {
        run_into(&few, &many.join(k.to_string()), Some((k, 5)));
    }
    let merged = root.join("more-shards-merged");
    succeeded(&merge(&merged, &shard_dirs(&many, 5)));
    let single_few = root.join("more-shards-single");
    run_into(&few, &single_few, None);
    same_files(&single_few, &merged);

    // Merging into a shard's own directory is refused, the shard kept.
    let before = std::fs::read(shards[0].join("samples.csv")).unwrap();
    let stderr = failed(&merge(&shards[0], &shards));
    assert!(stderr.contains("is the directory of a shard"), "{stderr}");
    assert_eq!(
        std::fs::read(shards[0].join("samples.csv")).unwrap(),
        before
    );

    // A finished campaign as --out: refused without --force; with it, the
    // merge replaces it whole.
    let stderr = failed(&merge(&out, &shards));
    assert!(
        stderr.contains("holds a finished run of `ground monte-carlo`"),
        "{stderr}"
    );
    let mut forced = vec![
        "merge".to_string(),
        "--force".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    forced.extend(shards.iter().map(|d| d.display().to_string()));
    let forced: Vec<&str> = forced.iter().map(String::as_str).collect();
    succeeded(&run(&forced));
    same_files(&single, &out);
}

#[test]
#[cfg(test)]
fn equivalent_shards_merge_and_a_real_difference_is_named() {
    let root = scratch("equivalent");
    // Shard 0 as written; shard 1 with its arguments in another order and
    // a default (--seed 1) given explicitly.
    run_into(&CAMPAIGN, &root.join("0"), Some((0, 2)));
    let reordered = [
        "monte-carlo",
        "--speed-sigma-cm-s",
        "0.5",
        "--rocks",
        "nominal",
        "--seed",
        "1",
        "--hours",
        "1.0",
        "--samples",
        "11",
    ];
    run_into(&reordered, &root.join("1"), Some((1, 2)));
    let merged = root.join("merged");
    succeeded(&merge(&merged, &[root.join("0"), root.join("1")]));
    let single = root.join("single");
    run_into(&CAMPAIGN, &single, None);
    same_files(&single, &merged);
    // Another --hours in one shard: named, with both values.
    let mut other: Vec<&str> = CAMPAIGN.to_vec();
    other[4] = "2";
    run_into(&other, &root.join("other"), Some((1, 2)));
    let stderr = failed(&merge(
        &root.join("m2"),
        &[root.join("0"), root.join("other")],
    ));
    assert!(
        stderr.contains("--hours is 2.0 there and 1.0 in the first shard"),
        "{stderr}"
    );

    // γ̃-map shards merged into the Monte Carlo directory: refused; with
    // --force the map replaces it whole (no Monte Carlo file left).
    let map_shard = root.join("map-0");
    run_into(&MAP, &map_shard, Some((0, 1)));
    let stderr = failed(&merge(&merged, std::slice::from_ref(&map_shard)));
    assert!(
        stderr.contains("holds a finished run of `ground monte-carlo`"),
        "{stderr}"
    );
    let args = [
        "merge",
        "--force",
        "--out",
        merged.to_str().unwrap(),
        map_shard.to_str().unwrap(),
    ];
    succeeded(&run(&args));
    assert!(!merged.join("samples.csv").exists());
    assert!(merged.join("cells.csv").exists());
    ground_harness::result_dir::verify(&merged).unwrap();

    // A γ̃ value edited in a shard whose manifest was made to agree: the
    // row's own digest refuses it.
    let forged = root.join("forged-map");
    let staged = ground_harness::result_dir::ResultDir::begin(
        &forged,
        ground_harness::result_dir::Request::replaceable("ground gamma-map", false),
    )
    .unwrap();
    for entry in std::fs::read_dir(&map_shard).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "manifest.json" {
            std::fs::copy(entry.path(), staged.path().join(entry.file_name())).unwrap();
        }
    }
    let cells = std::fs::read_to_string(staged.path().join("cells.csv")).unwrap();
    let mut lines: Vec<String> = cells.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[1].split(',').map(String::from).collect();
    fields[3] = "0.001".into();
    lines[1] = fields.join(",");
    std::fs::write(staged.path().join("cells.csv"), lines.join("\n") + "\n").unwrap();
    staged.commit(serde_json::Value::Null).unwrap();
    let stderr = failed(&merge(&root.join("m3"), &[forged]));
    assert!(stderr.contains("row_sha256"), "{stderr}");
}

#[test]
#[cfg(test)]
fn a_minimum_speed_outside_its_bracket_is_refused_by_the_merge() {
    let root = scratch("bracket");
    let command = [
        "min-velocity",
        "--latitude-step-deg",
        "90",
        "--longitude-step-deg",
        "180",
        "--maps",
        "surface",
        "--nominal-only",
    ];
    let shard = root.join("0");
    run_into(&command, &shard, Some((0, 1)));
    // The speed of the first point edited below its bracket, the manifest
    // made to agree.
    let forged = root.join("forged");
    let staged = ground_harness::result_dir::ResultDir::begin(
        &forged,
        ground_harness::result_dir::Request::replaceable("ground min-velocity", false),
    )
    .unwrap();
    for entry in std::fs::read_dir(&shard).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "manifest.json" {
            std::fs::copy(entry.path(), staged.path().join(entry.file_name())).unwrap();
        }
    }
    let rows = std::fs::read_to_string(staged.path().join("rows.jsonl")).unwrap();
    let mut first: serde_json::Value = serde_json::from_str(rows.lines().next().unwrap()).unwrap();
    let speed = &mut first["results"][0]["nominal"]["speed_cm_s"];
    assert!(speed.as_f64().unwrap() > 0.5, "{speed}");
    *speed = serde_json::json!(0.5);
    let mut edited: Vec<String> = rows.lines().map(String::from).collect();
    edited[0] = first.to_string();
    std::fs::write(staged.path().join("rows.jsonl"), edited.join("\n") + "\n").unwrap();
    staged.commit(serde_json::Value::Null).unwrap();
    let stderr = failed(&merge(&root.join("merged"), &[forged]));
    assert!(stderr.contains("outside its bracket"), "{stderr}");
    // The untouched shard merges.
    succeeded(&merge(&root.join("merged"), &[shard]));
}
