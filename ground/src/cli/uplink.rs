//! `ground uplink`: table images to the flight core as link frames —
//! `encode` (the frame stream to a file), `send` (over TCP or a serial
//! device, acknowledged, with retries and an abort on repeated failure)
//! and `verify` (dump the active tables back and compare byte for byte).
//! Every exchange is printed as text.

use super::CliError;
use super::args::argument;
use ground_harness::table_directory::TableDirectory;
use ground_harness::uplink::{
    FrameLink, Session, UplinkSettings, encode_uploads, serial_link, tcp_link,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `ground uplink` commands.
#[derive(Debug, clap::Subcommand)]
pub enum UplinkCommand {
    /// Write the begin / chunk / commit / activate frames of the images to
    /// a file.
    Encode(EncodeArgs),
    /// Upload the images over a link, each acknowledged.
    Send(SendArgs),
    /// Dump the active tables of the images' slots and compare them with
    /// the images byte for byte.
    Verify(SendArgs),
}

/// The images: files, or every image of a `ground tables build`
/// directory in its manifest's order.
#[derive(Debug, clap::Args)]
pub struct ImageArgs {
    /// Table images.
    pub images: Vec<PathBuf>,
    /// A `ground tables build` directory: its images in manifest order.
    #[arg(long)]
    pub tables: Option<PathBuf>,
    /// Bytes per chunk (1 to 256).
    #[arg(long, default_value_t = 256)]
    pub chunk_len: usize,
}

/// Arguments of `ground uplink encode`.
#[derive(Debug, clap::Args)]
pub struct EncodeArgs {
    /// The images.
    #[command(flatten)]
    pub images: ImageArgs,
    /// The frame stream's file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `ground uplink send` and `verify`.
#[derive(Debug, clap::Args)]
pub struct SendArgs {
    /// The images.
    #[command(flatten)]
    pub images: ImageArgs,
    /// The flight core at a TCP address (e.g. QEMU's `-serial tcp::4444,server`).
    #[arg(long, value_name = "HOST:PORT")]
    pub tcp: Option<String>,
    /// The flight core on a serial device.
    #[arg(long, value_name = "DEVICE")]
    pub serial: Option<String>,
    /// Baud rate of --serial.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Wait for each reply (ms).
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
    /// Attempts per command before the upload is aborted.
    #[arg(long, default_value_t = 5)]
    pub attempts: u32,
    /// No per-frame lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Run a `ground uplink` command.
pub fn run(command: UplinkCommand) -> Result<(), CliError> {
    match command {
        UplinkCommand::Encode(args) => encode(&args),
        UplinkCommand::Send(args) => send(&args, false),
        UplinkCommand::Verify(args) => send(&args, true),
    }
}

fn read(path: &Path) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The images named (files, then the directory's).
fn images(args: &ImageArgs) -> Result<Vec<(PathBuf, Vec<u8>)>, CliError> {
    if !(1..=fsw_core::link::MAX_CHUNK_LEN).contains(&args.chunk_len) {
        return Err(argument(
            "--chunk-len",
            args.chunk_len,
            &format!("1 to {}", fsw_core::link::MAX_CHUNK_LEN),
        ));
    }
    let mut images = Vec::new();
    for path in &args.images {
        let image = read(path)?;
        tables::decode_header(&image).map_err(|e| {
            CliError::Argument(format!("{}: not a table image: {e}", path.display()))
        })?;
        images.push((path.clone(), image));
    }
    if let Some(dir) = &args.tables {
        // Every image checked against the directory's manifest, its slot
        // and its provenance before a byte is sent.
        let set = TableDirectory::read(dir)
            .map_err(|e| CliError::Argument(format!("--tables {}: {e}", dir.display())))?;
        images.extend(set.files.into_iter().map(|f| (dir.join(&f.name), f.image)));
    }
    if images.is_empty() {
        return Err(CliError::Argument(
            "no images: give image files or --tables DIR".into(),
        ));
    }
    Ok(images)
}

/// The largest reply timeout (10 minutes).
const MAX_TIMEOUT_MS: u64 = 600_000;
/// The most attempts per command.
const MAX_ATTEMPTS: u32 = 100;

/// The link settings of `args`, each flag checked.
fn settings(args: &SendArgs) -> Result<UplinkSettings, CliError> {
    if !(1..=MAX_TIMEOUT_MS).contains(&args.timeout_ms) {
        return Err(argument(
            "--timeout-ms",
            args.timeout_ms,
            &format!("1 to {MAX_TIMEOUT_MS} ms"),
        ));
    }
    if !(1..=MAX_ATTEMPTS).contains(&args.attempts) {
        return Err(argument(
            "--attempts",
            args.attempts,
            &format!("1 to {MAX_ATTEMPTS} attempts per command"),
        ));
    }
    Ok(UplinkSettings {
        chunk_len: args.images.chunk_len,
        timeout: Duration::from_millis(args.timeout_ms),
        attempts: args.attempts,
        drain: Duration::from_millis(5),
    })
}

fn encode(args: &EncodeArgs) -> Result<(), CliError> {
    let images = images(&args.images)?;
    let bytes: Vec<Vec<u8>> = images.iter().map(|(_, i)| i.clone()).collect();
    let stream = encode_uploads(&bytes, args.images.chunk_len)
        .map_err(|e| CliError::Other(e.to_string()))?;
    ground_harness::results_file::write_bytes_atomically(&args.out, &stream)
        .map_err(|(path, source)| CliError::Io { path, source })?;
    let frames = stream.iter().filter(|&&b| b == 0).count();
    println!(
        "{} images, {} frames, {} bytes in {}",
        images.len(),
        frames,
        stream.len(),
        args.out.display()
    );
    Ok(())
}

fn session_run<L: FrameLink>(
    link: &mut L,
    args: &SendArgs,
    images: &[(PathBuf, Vec<u8>)],
    verify: bool,
) -> Result<(), CliError> {
    let settings = settings(args)?;
    let quiet = args.quiet;
    let mut log = |line: &str| {
        if !quiet {
            println!("  {line}");
        }
    };
    let mut session = Session::new(link, settings, &mut log);
    for (path, image) in images {
        let key = if verify {
            session.verify(image)
        } else {
            session.upload(image)
        }
        .map_err(|e| CliError::Other(format!("{}: {e}", path.display())))?;
        println!(
            "{} {}: {} ({} bytes)",
            if verify { "verified" } else { "uploaded" },
            path.display(),
            ground_harness::uplink::slot_words(key),
            image.len()
        );
    }
    let (frames, retries) = (session.frames_sent, session.retries);
    println!("{frames} frames sent, {retries} commands sent again");
    Ok(())
}

fn send(args: &SendArgs, verify: bool) -> Result<(), CliError> {
    let timeout = settings(args)?.timeout;
    let images = images(&args.images)?;
    match (&args.tcp, &args.serial) {
        (Some(address), None) => {
            let mut link = tcp_link(address, timeout)
                .map_err(|e| CliError::Argument(format!("--tcp {address}: {e}")))?;
            session_run(&mut link, args, &images, verify)
        }
        (None, Some(device)) => {
            let mut link = serial_link(device, args.baud)
                .map_err(|e| CliError::Argument(format!("--serial {device}: {e}")))?;
            session_run(&mut link, args, &images, verify)
        }
        _ => Err(CliError::Argument(
            "give exactly one of --tcp HOST:PORT and --serial DEVICE".into(),
        )),
    }
}
