//! `--shard K/N` of the campaign-like commands and `ground merge`, which
//! combines the shards of one run into the files a single run writes, byte
//! for byte (see [`ground_harness::shard`] for the partition).
//!
//! A shard run writes its results for its items and `shard.json` (marked
//! complete only when every item is done), and no summary or figures: those
//! are the merge's, drawn from the merged data. The run facts that depend
//! on how a run was carried out (wall time, threads, resumed items) are
//! never in the merged files; every command writes them to `run.json`.

use std::path::PathBuf;

use clap::Parser;
use ground_harness::shard::{Shard, ShardError, ShardRecord, check_shards, defining_arguments};
use serde::Serialize;

use super::{Cli, CliError, Command};
use crate::report::Report;

/// Arguments of `ground merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard directories of one run (each with its shard.json), in any
    /// order; every shard 0..N−1 exactly once.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
    /// Output directory (default out/<command>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads for what the merge computes (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Replace whatever --out holds once the merge has finished.
    #[arg(long)]
    pub force: bool,
}

/// A shard of the current command's run, from `--shard`, with its record.
#[derive(Debug)]
pub struct ShardRun {
    /// The record written in the output directory.
    pub record: ShardRecord,
}

impl ShardRun {
    /// Starts shard `shard` of a run of `command` over `total_items`
    /// `item_name`, writing its record (not complete) in `report`'s
    /// directory. The defining arguments are this process's command line.
    pub fn start(
        report: &Report,
        command: &str,
        shard: Shard,
        total_items: u64,
        item_name: &str,
    ) -> Result<ShardRun, CliError> {
        // The program, then the command's words (`design validate`).
        let words = command.split_whitespace().count();
        let arguments: Vec<String> = std::env::args().skip(1 + words).collect();
        let record = ShardRecord::new(
            command,
            defining_arguments(&arguments),
            shard,
            total_items,
            item_name,
        );
        record.write(report.root()).map_err(shard_error)?;
        Ok(ShardRun { record })
    }

    /// Marks the shard complete, puts its directory in place and says so
    /// on stdout.
    pub fn finish(mut self, report: Report) -> Result<(), CliError> {
        self.record.complete = true;
        self.record.write(report.root()).map_err(shard_error)?;
        let target = report.target().to_path_buf();
        report.commit()?;
        let [start, end] = self.record.items;
        println!(
            "shard {} of `ground {}`: {} {start}..{end} of {} done in {}; combine the shards with `ground merge --out DIR SHARD_DIR...`",
            self.record.shard,
            self.record.command,
            self.record.item_name,
            self.record.total_items,
            target.display()
        );
        Ok(())
    }
}

/// Checks that the `spec_file` of the shard in `directory` is, byte for
/// byte, `expected` (the spec its recorded arguments give now): a scenario
/// file or an option edited since the shard ran is refused.
pub fn check_shard_spec(
    directory: &std::path::Path,
    spec_file: &str,
    expected: &str,
    record: &ShardRecord,
) -> Result<(), CliError> {
    let spec_path = directory.join(spec_file);
    let found = std::fs::read_to_string(&spec_path).map_err(|source| CliError::Io {
        path: spec_path.clone(),
        source,
    })?;
    if found == expected {
        Ok(())
    } else {
        Err(CliError::Other(format!(
            "{}: not the spec of the run the shards recorded (the scenario or an option of `ground {}` changed since shard {} ran)",
            spec_path.display(),
            record.command,
            record.shard
        )))
    }
}

/// The records of a shard's JSON-lines results file (one record a line),
/// an unreadable line named with its number.
pub fn read_json_lines<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
) -> Result<Vec<T>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .map(|(n, line)| {
            serde_json::from_str(line)
                .map_err(|e| CliError::Other(format!("{}: line {}: {e}", path.display(), n + 1)))
        })
        .collect()
}

/// Checks that a shard's items (`found`, in file order) are exactly those
/// of its range (`expected`), else an error naming the shard, how many of
/// its `item_name` it holds, and how to re-run it (`--resume` where the
/// command has it).
pub fn check_shard_items<K: PartialEq>(
    directory: &std::path::Path,
    record: &ShardRecord,
    found: &[K],
    expected: &[K],
    resumable: bool,
) -> Result<(), CliError> {
    if found == expected {
        return Ok(());
    }
    let [start, end] = record.items;
    Err(CliError::Other(format!(
        "shard {} in {} holds {} of its {} {} ({start}..{end}) or {} of another shard; re-run it with --shard {}{}",
        record.shard,
        directory.display(),
        found.iter().filter(|k| expected.contains(k)).count(),
        expected.len(),
        record.item_name,
        record.item_name,
        record.shard,
        if resumable { " --resume" } else { "" }
    )))
}

/// A shard error as a command error.
pub fn shard_error(error: ShardError) -> CliError {
    match error {
        ShardError::Io { path, source } => CliError::Io { path, source },
        other => CliError::Other(other.to_string()),
    }
}

/// What `run.json` holds: how a run was carried out (none of it changes a
/// result, so none of it is in the other files).
#[derive(Debug, Serialize)]
pub struct RunFacts {
    /// The command.
    pub command: String,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the run, s.
    pub wall_time_s: f64,
    /// Items found finished in an existing file.
    pub resumed_items: u64,
    /// Items computed by this run.
    pub computed_items: u64,
    /// For a merge: the shard directories merged, in shard order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub merged_shards: Vec<String>,
}

impl RunFacts {
    /// The facts of a merge of `shards` into `items` items, started at
    /// `started`.
    pub fn merged(
        command: &str,
        started: std::time::Instant,
        items: usize,
        shards: &[(PathBuf, ShardRecord)],
    ) -> RunFacts {
        RunFacts {
            command: command.into(),
            threads: rayon::current_num_threads(),
            wall_time_s: started.elapsed().as_secs_f64(),
            resumed_items: items as u64,
            computed_items: 0,
            merged_shards: shards
                .iter()
                .map(|(d, _)| d.display().to_string())
                .collect(),
        }
    }

    /// Writes `run.json` in `directory` (not listed among the result
    /// files).
    pub fn write(&self, directory: &std::path::Path) -> Result<(), CliError> {
        let path = directory.join("run.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| CliError::Other(format!("run.json: {e}")))?
            + "\n";
        std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })
    }
}

/// Run `ground merge`.
pub fn run(args: MergeArgs) -> Result<(), CliError> {
    let parser = <Cli as clap::CommandFactory>::command();
    let shards = check_shards(&args.shards, &|record, first| {
        ground_harness::shard::parsed_difference(&parser, record, first)
    })
    .map_err(shard_error)?;
    let Some((_, first)) = shards.first().cloned() else {
        return Err(shard_error(ShardError::NoShards));
    };
    if first.command == "hil-sim sil" {
        return merge_with_hil_sim(&args);
    }
    let mut argv = vec!["ground".to_string()];
    argv.extend(first.command.split_whitespace().map(ToString::to_string));
    argv.extend(first.arguments.iter().cloned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(first.command.replace(' ', "-")));
    argv.push("--out".into());
    argv.push(out.display().to_string());
    if let Some(threads) = args.threads {
        argv.push("--threads".into());
        argv.push(threads.to_string());
    }
    if args.force {
        argv.push("--force".into());
    }
    let cli = Cli::try_parse_from(&argv).map_err(|e| {
        CliError::Other(format!(
            "the shards' command line `{}` no longer parses: {}",
            argv.join(" "),
            e.render().to_string().trim()
        ))
    })?;
    // The merge replaces --out whole: it must not be, or hold, a shard.
    let inside = |shard: &std::path::Path, out: &std::path::Path| match (
        shard.canonicalize(),
        out.canonicalize(),
    ) {
        (Ok(shard), Ok(out)) => shard.starts_with(out),
        _ => shard == out,
    };
    if let Some((directory, _)) = shards.iter().find(|(d, _)| inside(d, &out)) {
        return Err(CliError::Argument(format!(
            "--out {}: is the directory of a shard, or holds one ({}); merge into another directory",
            out.display(),
            directory.display()
        )));
    }
    match cli.command {
        Command::MonteCarlo(ref run) => super::monte_carlo::merge(run, &shards),
        Command::GammaMap(ref run) => super::gamma_map::merge(run, &shards),
        Command::MinVelocity(ref run) => super::min_velocity::merge(run, &shards),
        Command::Design(super::design::DesignCommand::Validate(ref run)) => {
            super::design::merge_validate(run, &shards)
        }
        _ => Err(CliError::Other(format!(
            "`ground {}` has no shards to merge",
            first.command
        ))),
    }
}

/// SIL shards are `hil-sim`'s: `hil-sim merge` (beside this binary, or
/// `$GROUND_HIL_SIM`) combines them, with the same arguments.
fn merge_with_hil_sim(args: &MergeArgs) -> Result<(), CliError> {
    let me = std::env::current_exe()
        .map_err(|e| CliError::Other(format!("cannot find the ground binary: {e}")))?;
    let program = std::env::var_os("GROUND_HIL_SIM").map_or_else(
        || me.with_file_name(format!("hil-sim{}", std::env::consts::EXE_SUFFIX)),
        PathBuf::from,
    );
    let mut command = std::process::Command::new(&program);
    command.arg("merge");
    if let Some(out) = &args.out {
        command.arg("--out").arg(out);
    }
    if let Some(threads) = args.threads {
        command.arg("--threads").arg(threads.to_string());
    }
    if args.force {
        command.arg("--force");
    }
    command.args(&args.shards);
    let status = command.status().map_err(|e| {
        CliError::Other(format!(
            "SIL shards are merged by hil-sim ({}): {e}; build it with cargo build --release -p hil-sim",
            program.display()
        ))
    })?;
    if status.success() {
        Ok(())
    } else {
        Err(CliError::Other(format!("hil-sim merge failed ({status})")))
    }
}
