//! `ground pipeline --slurm`: the stages that are not up to date submitted
//! as Slurm jobs (`sbatch --wrap`), each depending (`afterok`) on the jobs
//! of the stages it reads; the job ids go to `<run>/slurm-jobs.txt`. A
//! stage runs as `ground pipeline … --stage NAME`; a campaign stage (maps,
//! min-speed, validation, sil) with `--slurm-shards N` > 1 runs as a job
//! array of its command with `--shard K/N` into `<run>/<stage>.shards/K`
//! and a merge job, `ground pipeline … --stage NAME --from-shards N`,
//! which merges them into the stage directory (byte for byte what the
//! command writes in one piece) and writes the stage's record.

use std::collections::BTreeMap;

use super::{PipelineArgs, Profile, Run, StageName, inputs_digest, program_path, up_to_date};
use crate::cli::CliError;

/// A shell word: `'…'` with any `'` written `'\''`.
fn quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// The time limit of a stage's job (minutes): the profile's measured time
/// on the reference machine (2 cores), several times over.
fn time_limit_min(profile: Profile, stage: StageName) -> u32 {
    match profile {
        Profile::Smoke => 15,
        Profile::Quick => 30,
        Profile::Full => match stage {
            StageName::DesignRobust => 24 * 60,
            StageName::Report => 30,
            _ => 4 * 60,
        },
    }
}

/// Submit the run's stages (see the module documentation).
pub(super) fn submit(run: &Run, args: &PipelineArgs, profile: Profile) -> Result<(), CliError> {
    let me = std::env::current_exe()
        .map_err(|e| CliError::Other(format!("cannot find the ground binary: {e}")))?;
    let cpus = args.threads.unwrap_or(2);
    let mut jobs: BTreeMap<StageName, String> = BTreeMap::new();
    let mut listing = String::new();
    for stage in &run.stages {
        let upstream_submitted = stage.reads.iter().any(|r| jobs.contains_key(r));
        if !upstream_submitted
            && !args.force
            && inputs_digest(run, stage).is_ok_and(|inputs| up_to_date(run, stage, &inputs))
        {
            println!("{:<13} up to date", stage.name.as_str());
            continue;
        }
        let dependencies: Vec<String> = stage
            .reads
            .iter()
            .filter_map(|r| jobs.get(r).cloned())
            .collect();
        let time = time_limit_min(profile, stage.name);
        let log = |suffix: &str| {
            run.root
                .join(format!("{}{suffix}.slurm.out", stage.name.as_str()))
                .display()
                .to_string()
        };
        let mut stage_argv = pipeline_argv(&me, run, args, profile, cpus, stage.name);
        let (id, how) = if stage.shardable && args.slurm_shards > 1 {
            let count = args.slurm_shards;
            let shards = run.shards_dir(stage.name);
            if shards.exists() {
                std::fs::remove_dir_all(&shards).map_err(|source| CliError::Io {
                    path: shards.clone(),
                    source,
                })?;
            }
            std::fs::create_dir_all(&shards).map_err(|source| CliError::Io {
                path: shards.clone(),
                source,
            })?;
            // The stage's own command, its --out replaced by the shard's.
            let mut words = vec![quote(&program_path(stage.program)?.display().to_string())];
            let mut arguments = stage.arguments.iter();
            while let Some(argument) = arguments.next() {
                if argument == "--out" {
                    arguments.next();
                } else {
                    words.push(quote(argument));
                }
            }
            let task = format!(
                "{} --out {}/\"$SLURM_ARRAY_TASK_ID\" --shard \"$SLURM_ARRAY_TASK_ID/{count}\"{}",
                words.join(" "),
                quote(&shards.display().to_string()),
                if stage.resumable { " --resume" } else { "" }
            );
            let array = sbatch(
                &format!("ground-{}-{}-shard", args.run, stage.name.as_str()),
                &log("-%a"),
                cpus,
                time,
                &dependencies,
                Some(count),
                &task,
            )?;
            stage_argv.extend(["--from-shards".into(), count.to_string()]);
            let wrap: Vec<String> = stage_argv.iter().map(|a| quote(a)).collect();
            let merge = sbatch(
                &format!("ground-{}-{}-merge", args.run, stage.name.as_str()),
                &log(""),
                cpus,
                time,
                std::slice::from_ref(&array),
                None,
                &wrap.join(" "),
            )?;
            listing.push_str(&format!("{}-shards {array}\n", stage.name.as_str()));
            (
                merge,
                format!(" (merge of {count} shards, array job {array})"),
            )
        } else {
            let wrap: Vec<String> = stage_argv.iter().map(|a| quote(a)).collect();
            let id = sbatch(
                &format!("ground-{}-{}", args.run, stage.name.as_str()),
                &log(""),
                cpus,
                time,
                &dependencies,
                None,
                &wrap.join(" "),
            )?;
            (id, String::new())
        };
        println!(
            "{:<13} submitted as job {id}{how}{}",
            stage.name.as_str(),
            if dependencies.is_empty() {
                String::new()
            } else {
                format!(" (after {})", dependencies.join(", "))
            }
        );
        listing.push_str(&format!("{} {id}\n", stage.name.as_str()));
        jobs.insert(stage.name, id);
    }
    let path = run.root.join("slurm-jobs.txt");
    std::fs::write(&path, listing).map_err(|source| CliError::Io { path, source })?;
    Ok(())
}

/// `ground pipeline` with the run's settings and `--stage NAME`, as a job
/// runs it.
fn pipeline_argv(
    me: &std::path::Path,
    run: &Run,
    args: &PipelineArgs,
    profile: Profile,
    cpus: usize,
    stage: StageName,
) -> Vec<String> {
    let base = run
        .root
        .parent()
        .map_or_else(|| run.root.clone(), std::path::Path::to_path_buf);
    let mut argv = vec![me.display().to_string(), "pipeline".into()];
    if let Some(scenario) = &args.scenario.scenario {
        argv.extend(["--scenario".into(), scenario.clone()]);
    }
    let profile_name = match profile {
        Profile::Full => "full",
        Profile::Quick => "quick",
        Profile::Smoke => "smoke",
    };
    argv.extend([
        "--profile".into(),
        profile_name.into(),
        "--run".into(),
        args.run.clone(),
        "--out".into(),
        base.display().to_string(),
        "--seed".into(),
        args.seed.to_string(),
        "--threads".into(),
        cpus.to_string(),
        "--stage".into(),
        stage.as_str().into(),
    ]);
    if let Some(n) = args.sil_samples {
        argv.extend(["--sil-samples".into(), n.to_string()]);
    }
    if let Some(n) = args.validation_samples {
        argv.extend(["--validation-samples".into(), n.to_string()]);
    }
    if args.force {
        argv.push("--force".into());
    }
    argv
}

/// Submits one job (`count`: an array of that many tasks) running the
/// shell command `wrap`; returns its id.
fn sbatch(
    name: &str,
    output: &str,
    cpus: usize,
    time_min: u32,
    dependencies: &[String],
    count: Option<u32>,
    wrap: &str,
) -> Result<String, CliError> {
    let mut sbatch = std::process::Command::new("sbatch");
    sbatch.args([
        "--parsable".to_string(),
        format!("--job-name={name}"),
        format!("--output={output}"),
        format!("--cpus-per-task={cpus}"),
        "--mem-per-cpu=2048".to_string(),
        format!("--time={time_min}"),
    ]);
    if let Some(count) = count {
        sbatch.arg(format!("--array=0-{}", count - 1));
    }
    if !dependencies.is_empty() {
        sbatch.arg(format!("--dependency=afterok:{}", dependencies.join(":")));
    }
    sbatch.arg(format!("--wrap={wrap}"));
    let output = sbatch.output().map_err(|e| {
        CliError::Other(format!(
            "sbatch: {e} (is Slurm installed and SLURM_CONF set? scripts/slurm/cluster.sh starts a single-node cluster)"
        ))
    })?;
    if !output.status.success() {
        return Err(CliError::Other(format!(
            "sbatch refused job {name}: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&output.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_string())
}
