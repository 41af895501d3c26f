//! The `ground` command line: every user-facing analysis, with the embedded
//! default scenario so that each command runs with no set-up.
//!
//! Every command takes `--scenario NAME|FILE` (an embedded scenario or a
//! TOML file overriding one) and writes its files under `--out DIR`
//! (default `out/<command>`). Numbers in files and on screen are SI.

mod args;
mod bench;
mod design;
mod figures;
mod gamma_map;
mod min_velocity;
mod monte_carlo;
mod nci;
mod pipeline;
mod propagate;
mod rocks;
mod scenario;
mod shard;
mod tables;
mod uplink;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Ground segment for ballistic landings on Dimorphos.
#[derive(Debug, Parser)]
#[command(name = "ground", version, about, long_about = None)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Scenarios: show the resolved parameters.
    #[command(subcommand)]
    Scenario(scenario::ScenarioCommand),
    /// Propagate one trajectory (CSV, event log, PNG projections).
    Propagate(propagate::PropagateArgs),
    /// Monte Carlo campaign around a landing condition or initial state:
    /// uncertain restitution, Stokes coefficients, start errors and rocks;
    /// outcome fractions, landing statistics, final-position scatter plots
    /// (incremental, resumable, bit-identical on any thread count).
    MonteCarlo(monte_carlo::MonteCarloArgs),
    /// Rocks: fit the Beta distribution of the perturbed-normal tilt.
    #[command(subcommand)]
    Rocks(rocks::RocksCommand),
    /// Benchmark the dynamics: RHS evaluations/s per gravity model,
    /// landing trajectories/s on 1 and 2 threads, work–precision table
    /// (run with `cargo run --release -p ground -- bench`).
    Bench(bench::BenchArgs),
    /// NCI studies: accuracy along a landing trajectory and convergence
    /// against the number of runs, sparse grid vs Latin-hypercube least
    /// squares vs Monte Carlo.
    #[command(subcommand)]
    Nci(nci::NciCommand),
    /// γ̃ maps of surface motion over touchdown speed × impact angle at a
    /// site, for smooth, nominal-rock and flat-rock surfaces: heat maps,
    /// Monte Carlo checks, the γ̃–settle relation and the settle boundary
    /// as flight-table images (resumable, bit-identical on any thread
    /// count).
    GammaMap(gamma_map::GammaMapArgs),
    /// Minimum touchdown speed from the deployment distance, nominal and
    /// over uncertain GMs and Dimorphos' gravity: maps over the surface and
    /// over the incoming direction, with single-flip and forward checks.
    MinVelocity(min_velocity::MinVelocityArgs),
    /// Landing-trajectory design: the point design by backward shooting
    /// from the target (design.json).
    #[command(subcommand)]
    Design(design::DesignCommand),
    /// Flight tables: build the surrogates, limits and settle boundaries
    /// of a design with their provenance; show any table image.
    #[command(subcommand)]
    Tables(tables::TablesCommand),
    /// The ground side of the uplink: encode table images as link frames,
    /// send them to the flight core over TCP or a serial device
    /// (acknowledged, retried), verify the active tables byte for byte.
    #[command(subcommand)]
    Uplink(uplink::UplinkCommand),
    /// Combine the shards of a `--shard K/N` run (job-array tasks) into the
    /// files of a single run, byte for byte: checks that every shard is
    /// there once, finished, and of the same run (naming any missing,
    /// duplicated or unfinished one).
    Merge(shard::MergeArgs),
    /// The whole chain for a scenario: γ̃ maps → settle boundaries →
    /// minimum speeds → point and robust design → Monte Carlo validation →
    /// flight tables → SIL → report (out/<run>/<stage>/, each stage
    /// recomputed only when its inputs changed; --quick for reduced
    /// grids, --slurm to submit the stages as cluster jobs).
    Pipeline(pipeline::PipelineArgs),
}

/// Parse the command line and run; errors go to stderr with exit code 1,
/// usage errors (from clap) with 2.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", chain(&error));
            ExitCode::FAILURE
        }
    }
}

/// `error` and its sources, `outer: inner: innermost`, each said once (a
/// message that already ends with its source's text is not repeated).
pub(crate) fn chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(inner) = source {
        let said = inner.to_string();
        if !text.ends_with(&said) {
            text = format!("{text}: {said}");
        }
        source = inner.source();
    }
    text
}

/// Run a parsed command.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Scenario(command) => scenario::run(command),
        Command::Propagate(args) => propagate::run(args),
        Command::MonteCarlo(args) => monte_carlo::run(args),
        Command::Rocks(command) => rocks::run(command),
        Command::Bench(args) => bench::run(args),
        Command::Nci(command) => nci::run(command),
        Command::GammaMap(args) => gamma_map::run(args),
        Command::MinVelocity(args) => min_velocity::run(args),
        Command::Design(command) => design::run(command),
        Command::Tables(command) => tables::run(command),
        Command::Uplink(command) => uplink::run(command),
        Command::Merge(args) => shard::run(args),
        Command::Pipeline(args) => pipeline::run(args),
    }
}

/// A command's failure, with the context a user needs (file, field, value).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The scenario could not be loaded or is invalid.
    #[error(transparent)]
    Scenario(#[from] ground_harness::scenario::ScenarioError),
    /// A result directory could not be begun, committed or verified.
    #[error(transparent)]
    ResultDir(#[from] ground_harness::result_dir::ResultDirError),
    /// A propagation could not be set up.
    #[error(transparent)]
    Propagation(#[from] ground_harness::propagation::PropagationError),
    /// A file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An argument value is invalid (named, with what was expected).
    #[error("{0}")]
    Argument(String),
    /// Anything else, described.
    #[error("{0}")]
    Other(String),
}
