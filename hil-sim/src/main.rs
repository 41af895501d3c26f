//! `hil-sim`: the in-the-loop simulators of the flight core.
//!
//! `hil-sim sil --tables DIR --design FILE` runs the SIL campaign on the
//! tables of `ground tables build` (uploaded through the link frames) and
//! writes `samples.jsonl` / `samples.csv`, `confusion.csv`,
//! `summary.json`, `summary.md` and the margin figures; `--check` makes
//! the exit status the CI verdict. `hil-sim pil --tables DIR --sil DIR
//! --qemu ELF` re-takes that campaign's decisions on the firmware in QEMU
//! over its UART and fails on any difference.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use ground_harness::analyses::gamma_map::surface_from_name;
use ground_harness::result_dir::{Request, ResultDir};
use ground_harness::shard::{Shard, ShardRecord, check_shards, defining_arguments};
use ground_harness::uplink::LinkFaults;
use hil_sim::campaign::{self, Spec};
use hil_sim::sil::{Campaign, SilConfig, TableSet, design_of, fault_cases, summarise};
use sha2::{Digest, Sha256};

/// The command a SIL shard records in its shard.json.
const SIL_COMMAND: &str = "hil-sim sil";
/// The most samples the fault cases reuse.
const MAX_FAULT_SAMPLES: usize = 100_000;

/// In-the-loop simulators of the flight core.
#[derive(Debug, Parser)]
#[command(name = "hil-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Software in the loop: the flight core linked natively decides on
    /// every sample of a Monte Carlo campaign; the confusion matrix
    /// against the truth, the surrogate errors, the NO-GO reasons and the
    /// fault cases.
    Sil(SilArgs),
    /// Processor in the loop: the tables uploaded to the firmware in QEMU
    /// (or any flight core on a serial line or TCP socket) over its UART,
    /// then the decisions of a SIL campaign re-taken there; every decision
    /// must equal the SIL's and the native flight core's bit for bit.
    Pil(PilArgs),
    /// Combine the shards of a `sil --shard K/N` run into the files of a
    /// single run, byte for byte (`ground merge` hands SIL shards here).
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
struct MergeArgs {
    /// The shard directories of one `hil-sim sil` run, in any order.
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Output directory (default out/sil).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Replace whatever --out holds once the merge has finished.
    #[arg(long)]
    force: bool,
}

#[derive(Debug, clap::Args)]
struct PilArgs {
    /// The tables' directory (`ground tables build`), the SIL's.
    #[arg(long)]
    tables: PathBuf,
    /// The SIL campaign whose decisions are re-taken (its directory or
    /// its samples.jsonl).
    #[arg(long, value_name = "DIR|FILE")]
    sil: PathBuf,
    /// Samples of the SIL campaign (in file order) re-taken.
    #[arg(long, default_value_t = 30)]
    samples: usize,
    /// Start QEMU (mps2-an386) with this firmware (the `pil` binary of
    /// hil-sim/firmware) and talk to its UART over a local TCP socket.
    #[arg(long, value_name = "ELF", conflicts_with_all = ["tcp", "serial"])]
    qemu: Option<PathBuf>,
    /// A flight core at a TCP address (e.g. QEMU's `-serial tcp::4444,server=on`).
    #[arg(long, value_name = "HOST:PORT", conflicts_with = "serial")]
    tcp: Option<String>,
    /// A flight core on a serial device.
    #[arg(long, value_name = "DEVICE")]
    serial: Option<String>,
    /// Baud rate of --serial.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// Wait for each reply (ms).
    #[arg(long, default_value_t = 5000)]
    timeout_ms: u64,
    /// With --qemu: write the firmware's defmt log stream (QEMU's
    /// semihosting output) to this file; decode it with `defmt-print -e ELF
    /// < FILE`.
    #[arg(long, value_name = "FILE", requires = "qemu")]
    firmware_log: Option<PathBuf>,
    /// Output directory (default out/pil).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    force: bool,
    /// No progress.
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, clap::Args)]
struct SilArgs {
    /// The tables' directory (`ground tables build`, with manifest.json).
    #[arg(long)]
    tables: PathBuf,
    /// The design file the tables were built from.
    #[arg(long)]
    design: PathBuf,
    /// Scenario (embedded name or TOML file; the design's).
    #[arg(long, value_name = "NAME|FILE")]
    scenario: Option<String>,
    /// Samples per surface model.
    #[arg(long, default_value_t = 1000)]
    samples: u64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Truth surface models, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "smooth,nominal-rocks,flat-rocks"
    )]
    surfaces: Vec<String>,
    /// Samples whose navigated states the fault cases reuse.
    #[arg(long, default_value_t = 50)]
    fault_samples: usize,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Continue the interrupted campaign of --out (its rows in
    /// <out>.partial/), or extend a finished one; every resumed row's
    /// decisions are re-taken and must match bit for bit.
    #[arg(long)]
    resume: bool,
    /// Replace whatever --out holds once this campaign has finished, and
    /// discard an interrupted campaign's rows.
    #[arg(long)]
    force: bool,
    /// Exit with status 1 unless: no GO under the fault cases, the false-GO
    /// rate's 95 % upper bound within --max-false-go-rate for every
    /// decision point and surface model, every surrogate error within its
    /// table bound.
    #[arg(long)]
    check: bool,
    /// The false-GO limit of --check (default 1 − the limits tables'
    /// required settle probability: a GO promises at least that).
    #[arg(long)]
    max_false_go_rate: Option<f64>,
    /// Output directory (default out/sil).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress.
    #[arg(long)]
    quiet: bool,
    /// Compute only shard K of N of the (surface, sample) work items
    /// (contiguous blocks, 0 <= K < N): one task of a cluster job array.
    /// The shard writes samples.jsonl, spec.json and shard.json;
    /// `ground merge` (or `hil-sim merge`) combines the N shards into the
    /// files of a single run, byte for byte.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Print the number of work items (samples × surface models) and exit,
    /// computing nothing (for sizing cluster jobs).
    #[arg(long)]
    work_items: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Sil(args) => verdict(sil(args)),
        Command::Pil(args) => verdict(pil(args)),
        Command::Merge(args) => verdict(merge(args)),
    }
}

fn verdict(result: Result<bool, String>) -> ExitCode {
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn sil(args: SilArgs) -> Result<bool, String> {
    sil_or_merge(args, None)
}

/// `hil-sim merge`: the recorded arguments of the shards re-parsed, then
/// the SIL's files written from the shards' records.
fn merge(args: MergeArgs) -> Result<bool, String> {
    let parser = <Cli as clap::CommandFactory>::command();
    let shards = check_shards(&args.shards, &|record, first| {
        ground_harness::shard::parsed_difference(&parser, record, first)
    })
    .map_err(|e| e.to_string())?;
    let Some((_, first)) = shards.first() else {
        return Err("no shard directories given".into());
    };
    if first.command != SIL_COMMAND {
        return Err(format!(
            "{}: a shard of `{}`, not of `{SIL_COMMAND}` (merge it with `ground merge`)",
            args.shards
                .first()
                .map_or(String::new(), |p| p.display().to_string()),
            first.command
        ));
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out/sil"));
    if let Some(shard) = args.shards.iter().find(|d| inside_directory(d, &out)) {
        return Err(format!(
            "--out {}: is the directory of a shard, or holds one ({}); merge into another directory",
            out.display(),
            shard.display()
        ));
    }
    let mut argv = vec!["hil-sim".to_string(), "sil".to_string()];
    argv.extend(first.arguments.iter().cloned());
    argv.extend(["--out".to_string(), out.display().to_string()]);
    if let Some(threads) = args.threads {
        argv.extend(["--threads".to_string(), threads.to_string()]);
    }
    if args.force {
        argv.push("--force".to_string());
    }
    let cli = Cli::try_parse_from(&argv).map_err(|e| {
        format!(
            "the shards' command line `{}` no longer parses: {}",
            argv.join(" "),
            e.render().to_string().trim()
        )
    })?;
    match cli.command {
        Command::Sil(sil_args) => sil_or_merge(sil_args, Some(&shards)),
        _ => Err(format!("`{}` is not a SIL run", argv.join(" "))),
    }
}

/// The SIL campaign of `args`, or (with `shards`) the merge of its shards.
fn sil_or_merge(args: SilArgs, shards: Option<&[(PathBuf, ShardRecord)]>) -> Result<bool, String> {
    let started = Instant::now();
    if !(1..=10_000_000).contains(&args.samples) {
        return Err(format!(
            "--samples {}: expected 1 to 10000000",
            args.samples
        ));
    }
    let mut surfaces = Vec::new();
    for name in &args.surfaces {
        let surface = surface_from_name(name.trim()).ok_or_else(|| {
            format!(
                "--surfaces {name}: expected smooth, nominal-rocks or flat-rocks (comma-separated)"
            )
        })?;
        if surfaces.contains(&surface) {
            return Err(format!(
                "--surfaces {name}: expected each surface model once"
            ));
        }
        surfaces.push(surface);
    }
    if let Some(rate) = args.max_false_go_rate
        && !(0.0..=1.0).contains(&rate)
    {
        return Err(format!("--max-false-go-rate {rate}: expected 0 to 1"));
    }
    if !(1..=MAX_FAULT_SAMPLES).contains(&args.fault_samples) {
        return Err(format!(
            "--fault-samples {}: expected 1 to {MAX_FAULT_SAMPLES} samples",
            args.fault_samples
        ));
    }
    let threads = args.threads.unwrap_or(0);
    let max_threads = 4 * std::thread::available_parallelism().map_or(1, usize::from);
    if let Some(n) = args.threads
        && !(1..=max_threads).contains(&n)
    {
        return Err(format!(
            "--threads {n}: expected at least 1 thread and at most {max_threads} (4 per hardware thread)"
        ));
    }
    if args.work_items {
        println!("{} samples", args.samples * surfaces.len() as u64);
        return Ok(true);
    }
    // Large stacks: the flight model holds fixed-capacity tables by value
    // (as `ground`'s worker pool does).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(32 << 20)
        .build()
        .map_err(|e| format!("--threads: {e}"))?;
    let scenario = ground_harness::scenario::Scenario::load(args.scenario.as_deref())
        .and_then(|s| s.validate().map(|()| s))
        .map_err(|e| format!("--scenario: {e}"))?;
    let tables = TableSet::read(&args.tables).map_err(|e| format!("--tables: {e}"))?;
    let (problem, decision, design_bytes) =
        design_of(&args.design, &scenario).map_err(|e| format!("--design: {e}"))?;
    let design_sha = hex(&Sha256::digest(&design_bytes));
    if tables.design_sha256() != Some(design_sha.as_str()) {
        return Err(format!(
            "--design {}: not the design the tables were built from (its SHA-256 {} differs from the tables' provenance)",
            args.design.display(),
            &design_sha[..16]
        ));
    }
    let build = tables.build_config().map_err(|e| e.to_string())?;
    // The tables reach the flight core through the link frames.
    let store = tables
        .upload(LinkFaults::default(), args.seed)
        .map_err(|e| format!("uploading the tables: {e}"))?;
    let config = SilConfig {
        samples: args.samples,
        seed: args.seed,
        surfaces,
    };
    let campaign = Campaign::new(&store, &problem, &scenario, decision, build, config.clone())
        .map_err(|e| e.to_string())?;
    let spec = Spec {
        config: config.clone(),
        tables: tables
            .images
            .iter()
            .map(|(_, image)| hex(&Sha256::digest(image)))
            .collect(),
        design: design_sha,
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out/sil"));
    let request = match shards {
        Some(_) => Request::campaign(SIL_COMMAND, false, args.force, &[]),
        None => Request::campaign(
            SIL_COMMAND,
            args.resume,
            args.force,
            &[campaign::SAMPLES_FILE, campaign::SPEC_FILE],
        ),
    };
    let result_dir = ResultDir::begin(&out, request).map_err(|e| e.to_string())?;
    for note in result_dir.notes() {
        eprintln!("note: {note}");
    }
    let target = result_dir.target().to_path_buf();
    let out = result_dir.path().to_path_buf();
    let quiet = args.quiet;
    let total = args.samples * config.surfaces.len() as u64;
    let records = if let Some(shards) = shards {
        let expected = campaign::spec_text(&spec);
        let all = campaign::work_items(&config);
        let mut records = Vec::new();
        for (directory, record) in shards {
            ground_harness::result_dir::verify(directory).map_err(|e| e.to_string())?;
            let spec_path = directory.join(campaign::SPEC_FILE);
            let found = std::fs::read_to_string(&spec_path)
                .map_err(|e| format!("{}: {e}", spec_path.display()))?;
            if found != expected {
                return Err(format!(
                    "{}: not the spec of the run the shards recorded (tables, design or settings changed since shard {} ran)",
                    spec_path.display(),
                    record.shard
                ));
            }
            let read = campaign::read_records(&directory.join(campaign::SAMPLES_FILE))
                .map_err(|e| e.to_string())?;
            let range = record.shard.range_usize(all.len());
            let wanted = all.get(range.clone()).unwrap_or(&[]);
            let keys: Vec<(u16, u64)> = read.iter().map(|r| (r.surface.id(), r.index)).collect();
            let wanted_keys: Vec<(u16, u64)> = wanted.iter().map(|(s, i)| (s.id(), *i)).collect();
            if keys != wanted_keys {
                return Err(format!(
                    "shard {} in {} holds {} of its {} samples ({}..{}); re-run it with --shard {} --resume",
                    record.shard,
                    directory.display(),
                    keys.iter().filter(|k| wanted_keys.contains(k)).count(),
                    wanted_keys.len(),
                    range.start,
                    range.end,
                    record.shard
                ));
            }
            for r in &read {
                campaign.verify_record(r).map_err(|why| {
                    format!(
                        "{}: sample {} of surface {}: {why}",
                        directory.join(campaign::SAMPLES_FILE).display(),
                        r.index,
                        r.surface.id()
                    )
                })?;
            }
            records.extend(read);
        }
        let text = |e: hil_sim::sil::SilError| e.to_string();
        campaign::write(&out, campaign::SPEC_FILE, &expected).map_err(text)?;
        campaign::write(
            &out,
            campaign::SAMPLES_FILE,
            &campaign::records_text(&records),
        )
        .map_err(text)?;
        records
    } else {
        let (items, mut shard_record) = match args.shard {
            Some(shard) => {
                let arguments: Vec<String> = std::env::args().skip(2).collect();
                let record = ShardRecord::new(
                    SIL_COMMAND,
                    defining_arguments(&arguments),
                    shard,
                    total,
                    "samples",
                );
                record.write(&out).map_err(|e| e.to_string())?;
                (shard.range(total), Some(record))
            }
            None => (0..total, None),
        };
        let step = ((items.end - items.start) / 20).max(1);
        let records = pool
            .install(|| {
                campaign::run_range(
                    &campaign,
                    &spec,
                    &out,
                    args.resume,
                    items,
                    &|done, total| {
                        if !quiet && (done % step == 0 || done == total) {
                            eprintln!("sil: {done} / {total} samples");
                        }
                    },
                )
            })
            .map_err(|e| e.to_string())?;
        if let Some(record) = shard_record.as_mut() {
            record.complete = true;
            record.write(&out).map_err(|e| e.to_string())?;
            result_dir
                .commit(serde_json::Value::Null)
                .map_err(|e| e.to_string())?;
            let [start, end] = record.items;
            println!(
                "shard {} of `{SIL_COMMAND}`: samples {start}..{end} of {total} done in {}, {:.1} s; combine the shards with `ground merge --out DIR SHARD_DIR...`",
                record.shard,
                target.display(),
                started.elapsed().as_secs_f64()
            );
            return Ok(true);
        }
        records
    };
    let summary = summarise(&records, &store);
    let navigated: Vec<(Vec<f32>, Option<Vec<f32>>)> = records
        .iter()
        .take(args.fault_samples)
        .map(|r| {
            (
                r.deployment.navigated.clone(),
                r.braking.as_ref().map(|b| b.navigated.clone()),
            )
        })
        .collect();
    let faults = fault_cases(&tables, &store, &navigated).map_err(|e| e.to_string())?;
    let required = [
        tables::DecisionPoint::Deployment,
        tables::DecisionPoint::Braking,
    ]
    .iter()
    .filter_map(|p| store.active_limits(*p))
    .map(|l| f64::from(l.table.min_settle_probability))
    .fold(0.0, f64::max);
    let max_false_go_rate = args.max_false_go_rate.unwrap_or(1.0 - required);
    let check = args
        .check
        .then(|| campaign::check(&summary, &faults, max_false_go_rate));
    let header = format!(
        "Tables {} (uploaded through the link frames), design {}, {} samples × {} surface models, seed {}; navigation 3σ {} m, {} mm/s.",
        args.tables.display(),
        args.design.display(),
        args.samples,
        config.surfaces.len(),
        args.seed,
        scenario.navigation.position_3sigma_m,
        scenario.navigation.velocity_3sigma_mm_s,
    );
    let text = |e: hil_sim::sil::SilError| e.to_string();
    campaign::write(&out, "samples.csv", &campaign::samples_csv(&records)).map_err(text)?;
    campaign::write(&out, "confusion.csv", &campaign::confusion_csv(&summary)).map_err(text)?;
    let json = serde_json::json!({
        "config": config,
        "summary": summary,
        "faults": faults,
        "check": check,
        "max_false_go_rate": max_false_go_rate,
    });
    campaign::write(
        &out,
        "summary.json",
        &(serde_json::to_string_pretty(&json).unwrap_or_default() + "\n"),
    )
    .map_err(text)?;
    for (braking, name) in [
        (false, "margins_deployment.svg"),
        (true, "margins_braking.svg"),
    ] {
        campaign::margin_figure(&out.join(name), &records, braking).map_err(text)?;
    }
    let md = campaign::summary_markdown(&summary, &faults, &header, check.as_ref());
    campaign::write(&out, "summary.md", &md).map_err(text)?;
    result_dir
        .commit(serde_json::Value::Null)
        .map_err(|e| e.to_string())?;
    print!("{md}");
    println!(
        "files in {} ({:.1} s)",
        target.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(check.is_none_or(|c| c.failures.is_empty()))
}

/// QEMU running the PIL firmware, its UART on a local TCP port; stopped
/// when dropped.
struct Qemu {
    child: std::process::Child,
    address: String,
}

impl Qemu {
    fn start(firmware: &std::path::Path, log: Option<&std::path::Path>) -> Result<Qemu, String> {
        if !firmware.is_file() {
            return Err(format!(
                "--qemu {}: no such firmware (build it: cd hil-sim/firmware && cargo build --release --bin pil)",
                firmware.display()
            ));
        }
        // A free port: bound by the system, released for QEMU.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(|e| format!("finding a free port: {e}"))?
            .port();
        let address = format!("127.0.0.1:{port}");
        let child = std::process::Command::new("qemu-system-arm")
            .args([
                "-machine",
                "mps2-an386",
                "-cpu",
                "cortex-m4",
                "-nographic",
                "-monitor",
                "none",
                "-semihosting-config",
                "enable=on,target=native",
                "-serial",
                &format!("tcp:{address},server=on,wait=off,nodelay=on"),
                "-kernel",
            ])
            .arg(firmware)
            .stdin(std::process::Stdio::null())
            .stdout(match log {
                Some(path) => {
                    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                        std::fs::create_dir_all(parent)
                            .map_err(|e| format!("--firmware-log {}: {e}", path.display()))?;
                    }
                    std::fs::File::create(path)
                        .map_err(|e| format!("--firmware-log {}: {e}", path.display()))?
                        .into()
                }
                None => std::process::Stdio::null(),
            })
            .spawn()
            .map_err(|e| format!("--qemu: starting qemu-system-arm: {e} (install it: apt-get install qemu-system-arm)"))?;
        Ok(Qemu { child, address })
    }

    /// Connect to the UART, waiting for QEMU to listen.
    fn connect(
        &mut self,
        timeout: std::time::Duration,
    ) -> Result<ground_harness::uplink::StreamLink<std::net::TcpStream>, String> {
        let deadline = Instant::now() + std::time::Duration::from_secs(20);
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Err(format!("qemu-system-arm exited before listening: {status}"));
            }
            match ground_harness::uplink::tcp_link(&self.address, timeout) {
                Ok(link) => return Ok(link),
                Err(e) if Instant::now() > deadline => {
                    return Err(format!(
                        "connecting to QEMU's UART at {}: {e}",
                        self.address
                    ));
                }
                Err(_) => std::thread::sleep(std::time::Duration::from_millis(100)),
            }
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn pil(args: PilArgs) -> Result<bool, String> {
    if args.samples == 0 {
        return Err("--samples 0: expected at least 1".into());
    }
    if !(1..=600_000).contains(&args.timeout_ms) {
        return Err(format!(
            "--timeout-ms {}: expected 1 to 600000 ms",
            args.timeout_ms
        ));
    }
    let tables = TableSet::read(&args.tables).map_err(|e| format!("--tables: {e}"))?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out/pil"));
    let result_dir = ResultDir::begin(&out, Request::replaceable("hil-sim pil", args.force))
        .map_err(|e| e.to_string())?;
    let records_path = if args.sil.is_dir() {
        args.sil.join(campaign::SAMPLES_FILE)
    } else {
        args.sil.clone()
    };
    ground_harness::result_dir::verify_file(&records_path).map_err(|e| format!("--sil: {e}"))?;
    let records = campaign::read_records(&records_path).map_err(|e| format!("--sil: {e}"))?;
    if records.is_empty() {
        return Err(format!("--sil {}: no samples", records_path.display()));
    }
    // A campaign of other tables would only show as mismatches: refuse it
    // by its spec's table digests.
    let spec_path = records_path.with_file_name(campaign::SPEC_FILE);
    if let Ok(text) = std::fs::read_to_string(&spec_path) {
        let spec: Spec = serde_json::from_str(&text)
            .map_err(|e| format!("--sil {}: {e}", spec_path.display()))?;
        let digests: Vec<String> = tables
            .images
            .iter()
            .map(|(_, image)| hex(&Sha256::digest(image)))
            .collect();
        if spec.tables != digests {
            return Err(format!(
                "--sil {}: that campaign ran on other tables than --tables {}",
                records_path.display(),
                args.tables.display()
            ));
        }
    }
    // The native reference: the same images, through the same frames.
    let native = tables
        .upload(LinkFaults::default(), 1)
        .map_err(|e| format!("uploading the tables natively: {e}"))?;
    let settings = ground_harness::uplink::UplinkSettings {
        timeout: std::time::Duration::from_millis(args.timeout_ms),
        ..Default::default()
    };
    let quiet = args.quiet;
    let mut log = |line: &str| {
        if !quiet {
            eprintln!("{line}");
        }
    };
    let timeout = settings.timeout;
    // QEMU (if started) lives until the run is over.
    let mut qemu = None;
    let mut link: Box<dyn ground_harness::uplink::FrameLink> =
        match (&args.qemu, &args.tcp, &args.serial) {
            (Some(firmware), _, _) => {
                let firmware_log = args
                    .firmware_log
                    .as_deref()
                    .map(|path| inside_result(path, &result_dir));
                let started = qemu.insert(Qemu::start(firmware, firmware_log.as_deref())?);
                let link = started.connect(timeout)?;
                log(&format!(
                    "pil: QEMU mps2-an386 running {}, UART at {}",
                    firmware.display(),
                    started.address
                ));
                Box::new(link)
            }
            (None, Some(address), _) => Box::new(
                ground_harness::uplink::tcp_link(address, timeout)
                    .map_err(|e| format!("--tcp {address}: {e}"))?,
            ),
            (None, None, Some(device)) => Box::new(
                ground_harness::uplink::serial_link(device, args.baud)
                    .map_err(|e| format!("--serial {device}: {e}"))?,
            ),
            (None, None, None) => {
                return Err(
                    "the flight core: give --qemu ELF, --tcp HOST:PORT or --serial DEVICE".into(),
                );
            }
        };
    let summary = hil_sim::pil::run(
        &mut link,
        settings,
        &tables,
        &native,
        &records,
        args.samples,
        &mut log,
    )
    .map_err(|e| e.to_string())?;
    drop(link);
    drop(qemu);
    let text = |e: hil_sim::sil::SilError| e.to_string();
    let out = result_dir.path().to_path_buf();
    campaign::write(
        &out,
        "pil.json",
        &(serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n"),
    )
    .map_err(text)?;
    let md = summary.markdown();
    campaign::write(&out, "pil.md", &md).map_err(text)?;
    let target = result_dir.target().to_path_buf();
    result_dir
        .commit(serde_json::Value::Null)
        .map_err(|e| e.to_string())?;
    print!("{md}");
    println!("files in {}", target.display());
    Ok(summary.passed())
}

/// `path`, or, when it names a file of the run's `--out` directory, that
/// file in the run's staging directory (it is put in place with the rest;
/// written straight into `--out` it would be replaced by the commit).
fn inside_result(path: &std::path::Path, result: &ResultDir) -> PathBuf {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    match (std::path::absolute(parent), path.file_name()) {
        (Ok(parent), Some(name)) if parent == result.target() => result.path().join(name),
        _ => path.to_path_buf(),
    }
}

/// Whether the directory `inner` is `outer` or inside it (canonically,
/// where both exist): a merge replaces its `--out` whole.
fn inside_directory(inner: &std::path::Path, outer: &std::path::Path) -> bool {
    match (inner.canonicalize(), outer.canonicalize()) {
        (Ok(inner), Ok(outer)) => inner.starts_with(outer),
        _ => inner == outer,
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
