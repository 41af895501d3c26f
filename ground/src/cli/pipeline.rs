//! `ground pipeline`: the whole chain for one scenario, from the γ̃ maps to
//! verified flight tables and a report, each stage in its own directory of
//! the run (`out/<run>/<stage>/`) and recomputed only when its inputs
//! changed.
//!
//! A stage is a command line of `ground` (or `hil-sim`), run as a child
//! process into its stage directory, which the child writes as a result
//! directory ([`ground_harness::result_dir`]: staged, locked, put in place
//! with its manifest only when it has finished, so a failing stage leaves
//! the previous good result in place); the report is drawn in this
//! process the same way. The pipeline's own files are in
//! `<run>/pipeline/`: `<stage>.json` (the record of the stage's last
//! finished run), `<stage>.log` (its last run's output) and
//! `<stage>.pending` (a run begun and not finished).
//!
//! A stage's inputs digest is the SHA-256 of its name, its command line
//! (with the run directory written `<run>`, without `--threads`, which
//! changes no result), the resolved scenario, the SHA-256 of the program
//! that runs it (the `ground` or `hil-sim` binary itself: any rebuild that
//! changes the binary re-runs the stages it runs), and, for each stage it
//! reads, the manifest of that stage's directory as it is now (verified
//! file by file first, so the digest covers the files it reads, not a
//! record's word for them). Its outputs digest is the SHA-256 of its own
//! manifest. A stage whose record has the current inputs digest and whose
//! directory still verifies with the recorded outputs digest is up to
//! date. A stage that was cut short (`<stage>.pending` with the same
//! inputs and the child's staging directory there) resumes where its
//! command can (`gamma-map --resume`, `hil-sim sil --resume`) and starts
//! over otherwise.
//!
//! One pipeline at a time holds a run (`<out>/<run>.lock`); `--stage`
//! jobs (Slurm) share it and each holds its stage (`<run>/pipeline/
//! <stage>.lock`), so two runs of one stage cannot both go ahead.
//!
//! With `--slurm`, the stages that are not up to date are submitted as
//! Slurm jobs, each `ground pipeline … --stage NAME`, depending
//! (`afterok`) on the jobs of the stages it reads.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::CliError;
use super::scenario::ScenarioArgs;
use crate::provenance::hex;
use ground_harness::result_dir::DirLock;

/// The stages, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum StageName {
    /// γ̃ maps of the three surface models, with the settle boundaries.
    Maps,
    /// Minimum touchdown speeds from the deployment distance.
    MinSpeed,
    /// The point design (backward shooting, the maps' speed limit).
    DesignPoint,
    /// The robust design (NCI statistics).
    DesignRobust,
    /// Monte Carlo validation of both designs.
    Validation,
    /// Flight tables with provenance (from the point design).
    Tables,
    /// The SIL campaign of the flight core with those tables.
    Sil,
    /// `report.md` and `report.html`.
    Report,
}

impl StageName {
    /// Every stage, in order.
    pub const ALL: [StageName; 8] = [
        StageName::Maps,
        StageName::MinSpeed,
        StageName::DesignPoint,
        StageName::DesignRobust,
        StageName::Validation,
        StageName::Tables,
        StageName::Sil,
        StageName::Report,
    ];

    /// The stage's directory name (and its name on the command line).
    pub fn as_str(self) -> &'static str {
        match self {
            StageName::Maps => "maps",
            StageName::MinSpeed => "min-speed",
            StageName::DesignPoint => "design-point",
            StageName::DesignRobust => "design-robust",
            StageName::Validation => "validation",
            StageName::Tables => "tables",
            StageName::Sil => "sil",
            StageName::Report => "report",
        }
    }
}

/// Grid and sample sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// Each command's defaults: full resolution (see the README for its
    /// time on the reference machine).
    Full,
    /// Reduced grids and samples: the whole chain in minutes on a 2-core
    /// machine; numbers indicative only.
    Quick,
    /// The smallest grids and samples that exercise every stage (for
    /// tests of the pipeline itself; the numbers mean nothing).
    Smoke,
}

/// Arguments of `ground pipeline`.
#[derive(Debug, clap::Args)]
pub struct PipelineArgs {
    /// Scenario of every stage.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Grid and sample sizes.
    #[arg(long, value_enum, default_value_t = Profile::Full)]
    pub profile: Profile,
    /// The same as --profile quick.
    #[arg(long)]
    pub quick: bool,
    /// Name of the run: its files are in <out>/<run>/<stage>/.
    #[arg(long, default_value = "default")]
    pub run: String,
    /// Directory of the runs (default out).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// SIL samples per surface model (default: the profile's).
    #[arg(long)]
    pub sil_samples: Option<u64>,
    /// Monte Carlo validation samples per surface model and design
    /// (default: the profile's).
    #[arg(long)]
    pub validation_samples: Option<u64>,
    /// Run seed of the sampled stages.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Recompute every stage, up to date or not.
    #[arg(long)]
    pub force: bool,
    /// Run this stage only (its inputs must be complete); what the jobs of
    /// --slurm run.
    #[arg(long, value_enum)]
    pub stage: Option<StageName>,
    /// Submit the stages that are not up to date as Slurm jobs with their
    /// dependencies instead of running them here (needs sbatch; see
    /// scripts/slurm/).
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: the campaign stages (maps, min-speed, validation, sil)
    /// as a job array of this many shards and a merge job (1: one job per
    /// stage).
    #[arg(long, default_value_t = 4)]
    pub slurm_shards: u32,
    /// The merge job of a sharded stage under --slurm (with --stage):
    /// `ground merge` of the stage's N shards in <run>/<stage>.shards/,
    /// then the stage's record.
    #[arg(long, requires = "stage", value_name = "N")]
    pub from_shards: Option<u32>,
    /// Worker threads of each stage (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bars in the stages.
    #[arg(long)]
    pub quiet: bool,
}

/// Which program runs a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Program {
    Ground,
    HilSim,
    /// This process (the report).
    Here,
}

/// A stage: what runs, with which arguments, reading which stages.
#[derive(Debug, Clone)]
struct Stage {
    name: StageName,
    program: Program,
    arguments: Vec<String>,
    reads: Vec<StageName>,
    resumable: bool,
    /// Its command takes --shard K/N.
    shardable: bool,
}

/// The record of a finished stage (`<stage>/stage.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StageRecord {
    stage: String,
    inputs_digest: String,
    outputs_digest: String,
    command: Vec<String>,
    wall_time_s: f64,
}

/// The directory of the pipeline's own files in a run.
const BOOKKEEPING: &str = "pipeline";

/// The run's directories and settings, resolved.
struct Run {
    root: PathBuf,
    stages: Vec<Stage>,
    scenario_json: String,
    scenario_text: String,
}

impl Run {
    fn dir(&self, stage: StageName) -> PathBuf {
        self.root.join(stage.as_str())
    }

    /// `<run>/pipeline/<stage><suffix>`: the stage's record, log,
    /// pending mark and lock.
    fn bookkeeping(&self, stage: StageName, suffix: &str) -> PathBuf {
        self.root
            .join(BOOKKEEPING)
            .join(format!("{}{suffix}", stage.as_str()))
    }

    /// Where the shards of a stage run under `--slurm` go.
    fn shards_dir(&self, stage: StageName) -> PathBuf {
        self.root.join(format!("{}.shards", stage.as_str()))
    }

    fn stage(&self, name: StageName) -> Result<&Stage, CliError> {
        self.stages
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| CliError::Other(format!("no stage {}", name.as_str())))
    }
}

fn strings(items: &[&str]) -> Vec<String> {
    items.iter().map(ToString::to_string).collect()
}

/// The stages of a run in `root` for `args`.
fn plan(args: &PipelineArgs, profile: Profile, root: &Path, threads: Option<usize>) -> Vec<Stage> {
    let dir = |s: StageName| root.join(s.as_str()).display().to_string();
    let mut common = Vec::new();
    if let Some(scenario) = &args.scenario.scenario {
        common.extend(["--scenario".to_string(), scenario.clone()]);
    }
    let threads: Vec<String> = threads
        .map(|t| vec!["--threads".to_string(), t.to_string()])
        .unwrap_or_default();
    // Every stage but the point design (one thread) takes --threads.
    let with = |mut head: Vec<String>, tail: Vec<String>, out: StageName| {
        head.extend(tail);
        head.extend(common.iter().cloned());
        if out != StageName::DesignPoint {
            head.extend(threads.iter().cloned());
        }
        head.extend(["--quiet".to_string(), "--out".to_string(), dir(out)]);
        head
    };
    let seed = args.seed.to_string();
    let maps = match profile {
        Profile::Full => strings(&[]),
        Profile::Quick => strings(&[
            "--speed-step-cm-s",
            "1",
            "--angle-step-deg",
            "10",
            "--level",
            "2",
            "--check-cells",
            "3:20,6:60,9:0,12:20,20:80",
            "--check-samples",
            "50",
        ]),
        Profile::Smoke => strings(&[
            "--speed-min-cm-s",
            "2",
            "--speed-max-cm-s",
            "14",
            "--speed-step-cm-s",
            "4",
            "--angle-max-deg",
            "80",
            "--angle-step-deg",
            "20",
            "--level",
            "1",
            "--check-cells",
            "2:0,10:60",
            "--check-samples",
            "4",
        ]),
    };
    let min_speed = match profile {
        Profile::Full => strings(&[]),
        Profile::Quick => strings(&[
            "--latitude-step-deg",
            "30",
            "--longitude-step-deg",
            "30",
            "--angle-step-deg",
            "20",
            "--azimuth-step-deg",
            "60",
            "--level",
            "1",
        ]),
        Profile::Smoke => strings(&[
            "--latitude-step-deg",
            "90",
            "--longitude-step-deg",
            "90",
            "--angle-step-deg",
            "40",
            "--azimuth-step-deg",
            "120",
            "--nominal-only",
        ]),
    };
    let robust = match profile {
        Profile::Full => strings(&[]),
        Profile::Quick => strings(&["--max-evaluations", "400"]),
        Profile::Smoke => strings(&[
            "--segment1-level",
            "1",
            "--segment2-level",
            "1",
            "--max-evaluations",
            "20",
        ]),
    };
    let validation_samples = args.validation_samples.map_or_else(
        || match profile {
            Profile::Full => "10000".to_string(),
            Profile::Quick => "500".to_string(),
            Profile::Smoke => "10".to_string(),
        },
        |n| n.to_string(),
    );
    let tables = match profile {
        Profile::Full => strings(&[]),
        Profile::Quick => strings(&["--bound-samples", "128"]),
        Profile::Smoke => strings(&[
            "--level",
            "1",
            "--bound-samples",
            "16",
            "--box-samples",
            "16",
        ]),
    };
    let sil_samples = args.sil_samples.map_or_else(
        || match profile {
            Profile::Full => "10000".to_string(),
            Profile::Quick => "200".to_string(),
            Profile::Smoke => "5".to_string(),
        },
        |n| n.to_string(),
    );
    let point = format!("{}/design.json", dir(StageName::DesignPoint));
    let robust_design = format!("{}/design.json", dir(StageName::DesignRobust));
    vec![
        Stage {
            name: StageName::Maps,
            program: Program::Ground,
            arguments: with(
                strings(&["gamma-map", "--seed", &seed]),
                maps,
                StageName::Maps,
            ),
            reads: vec![],
            resumable: true,
            shardable: true,
        },
        Stage {
            name: StageName::MinSpeed,
            program: Program::Ground,
            arguments: with(strings(&["min-velocity"]), min_speed, StageName::MinSpeed),
            reads: vec![],
            resumable: false,
            shardable: true,
        },
        Stage {
            name: StageName::DesignPoint,
            program: Program::Ground,
            arguments: with(
                vec![
                    "design".into(),
                    "point".into(),
                    "--map".into(),
                    dir(StageName::Maps),
                ],
                vec![],
                StageName::DesignPoint,
            ),
            reads: vec![StageName::Maps],
            resumable: false,
            shardable: false,
        },
        Stage {
            name: StageName::DesignRobust,
            program: Program::Ground,
            arguments: with(
                vec![
                    "design".into(),
                    "robust".into(),
                    "--point".into(),
                    point.clone(),
                    "--map".into(),
                    dir(StageName::Maps),
                ],
                robust,
                StageName::DesignRobust,
            ),
            reads: vec![StageName::Maps, StageName::DesignPoint],
            resumable: false,
            shardable: false,
        },
        Stage {
            name: StageName::Validation,
            program: Program::Ground,
            arguments: with(
                vec![
                    "design".into(),
                    "validate".into(),
                    "--designs".into(),
                    format!("{point},{robust_design}"),
                    "--map".into(),
                    dir(StageName::Maps),
                    "--samples".into(),
                    validation_samples,
                    "--seed".into(),
                    seed.clone(),
                ],
                vec![],
                StageName::Validation,
            ),
            reads: vec![
                StageName::Maps,
                StageName::DesignPoint,
                StageName::DesignRobust,
            ],
            resumable: false,
            shardable: true,
        },
        Stage {
            name: StageName::Tables,
            program: Program::Ground,
            arguments: with(
                vec![
                    "tables".into(),
                    "build".into(),
                    "--design".into(),
                    point.clone(),
                    "--map".into(),
                    dir(StageName::Maps),
                    "--seed".into(),
                    seed.clone(),
                ],
                tables,
                StageName::Tables,
            ),
            reads: vec![StageName::Maps, StageName::DesignPoint],
            resumable: false,
            shardable: false,
        },
        Stage {
            name: StageName::Sil,
            program: Program::HilSim,
            arguments: with(
                vec![
                    "sil".into(),
                    "--tables".into(),
                    dir(StageName::Tables),
                    "--design".into(),
                    point,
                    "--samples".into(),
                    sil_samples,
                    "--seed".into(),
                    seed,
                ],
                vec![],
                StageName::Sil,
            ),
            reads: vec![StageName::DesignPoint, StageName::Tables],
            resumable: true,
            shardable: true,
        },
        Stage {
            name: StageName::Report,
            program: Program::Here,
            arguments: vec!["report".into()],
            reads: StageName::ALL
                .iter()
                .copied()
                .filter(|s| *s != StageName::Report)
                .collect(),
            resumable: false,
            shardable: false,
        },
    ]
}

/// The outputs digest of a stage directory: the SHA-256 of its manifest,
/// after every file has been checked against it.
fn outputs_digest(dir: &Path) -> Result<String, CliError> {
    let manifest = ground_harness::result_dir::verify(dir)?;
    Ok(ground_harness::result_dir::sha256_hex(
        ground_harness::result_dir::manifest_text(&manifest).as_bytes(),
    ))
}

fn read_record(path: &Path) -> Option<StageRecord> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// SHA-256 of a program's binary, computed once per path.
fn program_digest(path: &Path) -> Result<String, CliError> {
    static DIGESTS: std::sync::Mutex<Vec<(PathBuf, String)>> = std::sync::Mutex::new(Vec::new());
    let mut known = DIGESTS
        .lock()
        .map_err(|_| CliError::Other("program digests: a thread panicked".into()))?;
    if let Some((_, digest)) = known.iter().find(|(p, _)| p == path) {
        return Ok(digest.clone());
    }
    let (_, digest) = ground_harness::result_dir::file_sha256(path)?;
    known.push((path.to_path_buf(), digest.clone()));
    Ok(digest)
}

/// The inputs digest of `stage`: fails if a stage it reads has not
/// finished or its files no longer match its manifest.
fn inputs_digest(run: &Run, stage: &Stage) -> Result<String, CliError> {
    let root = run.root.display().to_string();
    let program = program_digest(&program_path(stage.program)?)?;
    let mut hasher = Sha256::new();
    let mut field = |bytes: &[u8]| {
        hasher.update((bytes.len() as u64).to_le_bytes());
        hasher.update(bytes);
    };
    field(stage.name.as_str().as_bytes());
    // The thread count changes no result: it is left out.
    let mut arguments = stage.arguments.iter();
    while let Some(argument) = arguments.next() {
        if argument == "--threads" {
            arguments.next();
            continue;
        }
        field(argument.replace(&root, "<run>").as_bytes());
    }
    field(run.scenario_json.as_bytes());
    field(env!("CARGO_PKG_VERSION").as_bytes());
    field(program.as_bytes());
    for read in &stage.reads {
        let digest = outputs_digest(&run.dir(*read)).map_err(|e| {
            let why = match &e {
                CliError::ResultDir(ground_harness::result_dir::ResultDirError::Unfinished(_)) => {
                    "which has not finished".to_string()
                }
                other => format!(
                    "whose files no longer match its manifest ({})",
                    super::chain(other)
                ),
            };
            CliError::Other(format!(
                "stage {} reads stage {}, {why}; run the pipeline without --stage, or that stage first",
                stage.name.as_str(),
                read.as_str(),
            ))
        })?;
        field(read.as_str().as_bytes());
        field(digest.as_bytes());
    }
    Ok(hex(&hasher.finalize()))
}

/// Whether `stage` is up to date: its record has `inputs` and its
/// directory still verifies with the recorded outputs digest.
fn up_to_date(run: &Run, stage: &Stage, inputs: &str) -> bool {
    read_record(&run.bookkeeping(stage.name, ".json")).is_some_and(|record| {
        record.inputs_digest == inputs
            && outputs_digest(&run.dir(stage.name)).is_ok_and(|d| d == record.outputs_digest)
    })
}

/// What happened to a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    UpToDate,
    Computed,
}

fn program_path(program: Program) -> Result<PathBuf, CliError> {
    let me = std::env::current_exe()
        .map_err(|e| CliError::Other(format!("cannot find the ground binary: {e}")))?;
    match program {
        Program::Ground | Program::Here => Ok(me),
        Program::HilSim => {
            let path = std::env::var_os("GROUND_HIL_SIM").map_or_else(
                || me.with_file_name(format!("hil-sim{}", std::env::consts::EXE_SUFFIX)),
                PathBuf::from,
            );
            if path.exists() {
                Ok(path)
            } else {
                Err(CliError::Other(format!(
                    "the SIL stage needs the hil-sim binary beside ground or at $GROUND_HIL_SIM ({}); build both: cargo build --release -p ground -p hil-sim",
                    path.display()
                )))
            }
        }
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |source| CliError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs `stage` unless it is up to date (or `force`); with `from_shards`,
/// merges its N shards (computed by a job array) instead of running its
/// command. The child writes the stage directory as a result directory:
/// if it fails, the previous result stays.
fn run_stage(
    run: &Run,
    stage: &Stage,
    force: bool,
    from_shards: Option<u32>,
) -> Result<Outcome, CliError> {
    let inputs = inputs_digest(run, stage)?;
    if !force && up_to_date(run, stage, &inputs) {
        return Ok(Outcome::UpToDate);
    }
    let dir = run.dir(stage.name);
    let shard_dirs: Vec<PathBuf> = match from_shards {
        Some(count) => {
            let shards = run.shards_dir(stage.name);
            let dirs: Vec<PathBuf> = (0..count).map(|k| shards.join(k.to_string())).collect();
            let missing: Vec<String> = dirs
                .iter()
                .filter(|d| !d.is_dir())
                .map(|d| d.display().to_string())
                .collect();
            if !missing.is_empty() {
                return Err(CliError::Other(format!(
                    "--from-shards {count}: no shard directory {} (the stage's job array has not finished); stage {} left as it was",
                    missing.join(", "),
                    stage.name.as_str()
                )));
            }
            dirs
        }
        None => Vec::new(),
    };
    let record_path = run.bookkeeping(stage.name, ".json");
    let pending = run.bookkeeping(stage.name, ".pending");
    let staging = dir.with_file_name(format!("{}.partial", stage.name.as_str()));
    let resume = stage.resumable
        && from_shards.is_none()
        && !force
        && staging.is_dir()
        && std::fs::read_to_string(&pending).is_ok_and(|text| text.trim() == inputs);
    if let Some(parent) = pending.parent() {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    write_file(&pending, &format!("{inputs}\n"))?;
    let started = Instant::now();
    let mut command_line: Vec<String> = Vec::new();
    if stage.program == Program::Here {
        report::write(run, &dir)?;
        command_line.push("ground pipeline (report)".into());
    } else {
        let (program, arguments) = if from_shards.is_some() {
            let mut arguments = vec![
                "merge".to_string(),
                "--force".to_string(),
                "--out".to_string(),
                dir.display().to_string(),
            ];
            arguments.extend(shard_dirs.iter().map(|d| d.display().to_string()));
            (program_path(Program::Ground)?, arguments)
        } else {
            let mut arguments = stage.arguments.clone();
            // The pipeline owns its stage directories: a stage that is not
            // up to date replaces its directory once it has finished.
            arguments.push(if resume { "--resume" } else { "--force" }.into());
            (program_path(stage.program)?, arguments)
        };
        let log_path = run.bookkeeping(stage.name, ".log");
        let log = std::fs::File::create(&log_path).map_err(io(&log_path))?;
        let log_err = log.try_clone().map_err(io(&log_path))?;
        let status = std::process::Command::new(&program)
            .args(&arguments)
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log_err)
            .status()
            .map_err(io(&program))?;
        if !status.success() {
            let text = std::fs::read_to_string(&log_path).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(12).collect();
            let tail: Vec<&str> = tail.into_iter().rev().collect();
            return Err(CliError::Other(format!(
                "stage {} failed ({status}); its previous result, if any, is unchanged; its log {}:\n{}",
                stage.name.as_str(),
                log_path.display(),
                tail.join("\n")
            )));
        }
        command_line.push(program.display().to_string());
        command_line.extend(arguments);
    }
    let record = StageRecord {
        stage: stage.name.as_str().to_string(),
        inputs_digest: inputs,
        outputs_digest: outputs_digest(&dir)?,
        command: command_line,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    let text = serde_json::to_string_pretty(&record)
        .map_err(|e| CliError::Other(format!("{}: {e}", record_path.display())))?
        + "\n";
    write_file(&record_path, &text)?;
    std::fs::remove_file(&pending).map_err(io(&pending))?;
    Ok(Outcome::Computed)
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    ground_harness::results_file::write_atomically(path, text)
        .map_err(|(path, source)| CliError::Io { path, source })
}

/// Run `ground pipeline`.
pub fn run(args: PipelineArgs) -> Result<(), CliError> {
    let profile = if args.quick {
        Profile::Quick
    } else {
        args.profile
    };
    if args.run.is_empty()
        || !args
            .run
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        || args.run.starts_with('.')
    {
        return Err(super::args::argument(
            "--run",
            &args.run,
            "a name of letters, digits, '-', '_' and '.' (not starting with '.')",
        ));
    }
    // Each stage checks its --threads too; say it once, by name, here.
    super::args::thread_pool(args.threads)?;
    if let Some(n) = args.sil_samples
        && !(1..=10_000_000).contains(&n)
    {
        return Err(super::args::argument(
            "--sil-samples",
            n,
            "1 to 10000000 samples per surface model",
        ));
    }
    if let Some(n) = args.validation_samples
        && !(1..=super::args::ranges::MAX_SAMPLES).contains(&n)
    {
        return Err(super::args::argument(
            "--validation-samples",
            n,
            &format!(
                "1 to {} samples per design and surface model",
                super::args::ranges::MAX_SAMPLES
            ),
        ));
    }
    if args.slurm_shards == 0 || args.slurm_shards > ground_harness::shard::MAX_SHARDS {
        return Err(super::args::argument(
            "--slurm-shards",
            args.slurm_shards,
            &format!("1 to {} shards", ground_harness::shard::MAX_SHARDS),
        ));
    }
    if let Some(count) = args.from_shards
        && !(1..=ground_harness::shard::MAX_SHARDS).contains(&count)
    {
        return Err(super::args::argument(
            "--from-shards",
            count,
            &format!("1 to {} shards", ground_harness::shard::MAX_SHARDS),
        ));
    }
    if args.slurm && args.stage.is_some() {
        return Err(CliError::Argument(
            "--slurm submits every stage that is not up to date; --stage runs one (they do not go together)".into(),
        ));
    }
    let scenario = args.scenario.load()?;
    let scenario_json =
        serde_json::to_string(&scenario).map_err(|e| CliError::Other(format!("scenario: {e}")))?;
    let base = args.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    std::fs::create_dir_all(&base).map_err(io(&base))?;
    let base = base.canonicalize().map_err(io(&base))?;
    let root = base.join(&args.run);
    // One pipeline a run; --stage jobs (and the --slurm submission, whose
    // jobs may start before it ends) share the run, each job holding its
    // stage.
    let _run_lock = DirLock::acquire(
        &base.join(format!("{}.lock", args.run)),
        &root,
        args.stage.is_none() && !args.slurm,
    )?;
    std::fs::create_dir_all(root.join(BOOKKEEPING)).map_err(io(&root))?;
    let _stage_lock = match args.stage {
        Some(stage) => Some(DirLock::acquire(
            &root
                .join(BOOKKEEPING)
                .join(format!("{}.lock", stage.as_str())),
            &root.join(stage.as_str()),
            true,
        )?),
        None => None,
    };
    let run = Run {
        // A Slurm job gets its CPUs, not the node's: every stage is told.
        stages: plan(
            &args,
            profile,
            &root,
            if args.slurm {
                Some(args.threads.unwrap_or(2))
            } else {
                args.threads
            },
        ),
        root,
        scenario_json,
        scenario_text: scenario.render_resolved(),
    };
    if let Some(stage) = args.stage
        && args.from_shards.is_some()
        && !run.stage(stage)?.shardable
    {
        return Err(CliError::Argument(format!(
            "--from-shards: stage {} has no shards (only maps, min-speed, validation, sil)",
            stage.as_str()
        )));
    }
    if args.slurm {
        return slurm::submit(&run, &args, profile);
    }
    let selected: Vec<&Stage> = match args.stage {
        Some(name) => vec![run.stage(name)?],
        None => run.stages.iter().collect(),
    };
    let started = Instant::now();
    let total = selected.len();
    for (k, stage) in selected.iter().enumerate() {
        print!("[{}/{total}] {:<13} ", k + 1, stage.name.as_str());
        let _ = std::io::stdout().flush();
        let stage_started = Instant::now();
        match run_stage(&run, stage, args.force, args.from_shards)? {
            Outcome::UpToDate => println!("up to date"),
            Outcome::Computed => {
                println!("computed in {:.1} s", stage_started.elapsed().as_secs_f64())
            }
        }
    }
    println!(
        "pipeline {} ({:?} profile) in {:.1} s: {}",
        args.run,
        profile,
        started.elapsed().as_secs_f64(),
        run.dir(StageName::Report).join("report.md").display()
    );
    Ok(())
}

mod report;
mod slurm;
