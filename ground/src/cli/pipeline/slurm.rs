//! `ground pipeline --slurm`: the stages that are not up to date submitted
//! as Slurm jobs (`sbatch --wrap`), each running `ground pipeline …
//! --stage NAME` and depending (`afterok`) on the jobs of the stages it
//! reads; the job ids go to `<run>/slurm-jobs.txt`.

use std::collections::BTreeMap;

use super::{PipelineArgs, Profile, Run, StageName, inputs_digest, up_to_date};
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
    let base = run
        .root
        .parent()
        .map_or_else(|| run.root.clone(), std::path::Path::to_path_buf);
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
            stage.name.as_str().into(),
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
        let wrap: Vec<String> = argv.iter().map(|a| quote(a)).collect();
        let mut sbatch = std::process::Command::new("sbatch");
        sbatch.args([
            "--parsable".to_string(),
            format!("--job-name=ground-{}-{}", args.run, stage.name.as_str()),
            format!(
                "--output={}",
                run.root
                    .join(format!("{}.slurm.out", stage.name.as_str()))
                    .display()
            ),
            format!("--cpus-per-task={cpus}"),
            "--mem-per-cpu=2048".to_string(),
            format!("--time={}", time_limit_min(profile, stage.name)),
        ]);
        let dependencies: Vec<&str> = stage
            .reads
            .iter()
            .filter_map(|r| jobs.get(r).map(String::as_str))
            .collect();
        if !dependencies.is_empty() {
            sbatch.arg(format!("--dependency=afterok:{}", dependencies.join(":")));
        }
        sbatch.arg(format!("--wrap={}", wrap.join(" ")));
        let output = sbatch.output().map_err(|e| {
            CliError::Other(format!(
                "sbatch: {e} (is Slurm installed and SLURM_CONF set? scripts/slurm/cluster.sh starts a single-node cluster)"
            ))
        })?;
        if !output.status.success() {
            return Err(CliError::Other(format!(
                "sbatch refused stage {}: {}",
                stage.name.as_str(),
                String::from_utf8_lossy(&output.stderr).trim()
            )));
        }
        let id = String::from_utf8_lossy(&output.stdout)
            .trim()
            .split(';')
            .next()
            .unwrap_or("")
            .to_string();
        println!(
            "{:<13} submitted as job {id}{}",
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
