//! `ground monte-carlo`: N propagations around a landing condition or an
//! initial state with uncertain restitution, Stokes coefficients, start
//! errors and rocks; per-sample results written as they finish
//! (`samples.csv`, resumable), outcome fractions and landing statistics
//! (`summary.json`, `summary.md`) and the final-position scatter an analyst
//! would show (`final_positions_system.png`, `final_positions_dimorphos.png`,
//! `settling_time.png`).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use super::CliError;
use super::args::{
    ContactArgs, LandingArgs, RocksArg, StateArg, argument, check_flag, ranges, thread_pool,
};
use super::figures::body_outlines;
use super::scenario::ScenarioArgs;
use super::shard::{RunFacts, ShardRun, check_shard_spec};
use crate::plots::{
    Figure, Histogram, PointSeries, histogram_with_curve, scatter_projections_series,
};
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::contact::OutcomeKind;
use ground_harness::monte_carlo::{
    Campaign, CampaignProgress, CampaignSpec, CampaignStatistics, DEFAULT_SAMPLES, MonteCarloError,
    OrderedSampleWriter, RestitutionSpec, SAMPLES_FILE, SPEC_FILE, SampleResult, StartSpec,
    StokesFactors, Summary, WriteMode, read_samples_from,
};
use ground_harness::propagation::Propagator;
use ground_harness::result_dir::Request;
use ground_harness::shard::{Shard, ShardRecord};
use ground_harness::valid_range::ValidRange;

/// Half-width of the Dimorphos-centred view, in Dimorphos semi-major axes.
const DIMORPHOS_VIEW_SEMI_AXES: f64 = 5.0;

/// Arguments of `ground monte-carlo`: what the campaign is (its spec,
/// recorded in `spec.json` and checked on `--resume`), and how this run is
/// carried out and reported (which cannot change a result).
#[derive(Debug, clap::Args)]
pub struct MonteCarloArgs {
    /// The campaign.
    #[command(flatten)]
    pub campaign: CampaignArgs,
    /// The run.
    #[command(flatten)]
    pub run: RunArgs,
}

/// The options that define a campaign: they become its [`CampaignSpec`].
#[derive(Debug, clap::Args)]
pub struct CampaignArgs {
    /// Scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of samples N (a few thousand for mission analysis).
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    pub samples: u64,
    /// Run seed: sample i draws its parameters and rocks from generators
    /// keyed by (seed, i), whatever the thread count.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Synodic start state.
    #[command(flatten)]
    pub state: StateArg,
    /// Nominal landing condition (used unless --state is given): the first
    /// bounce is applied at t = 0.
    #[command(flatten)]
    pub landing: LandingArgs,
    /// Restitution uniform in [LO, HI] (default: the scenario's range,
    /// 0.55,0.85 for the default scenario).
    #[arg(
        long,
        value_name = "LO,HI",
        value_delimiter = ',',
        conflicts_with = "restitution"
    )]
    pub restitution_range: Option<Vec<f64>>,
    /// Fixed restitution in [0, 1] for every sample.
    #[arg(long)]
    pub restitution: Option<f64>,
    /// Each of Dimorphos' C20, C22, C40, C42, C44 times an independent
    /// factor uniform in [1 − P/100, 1 + P/100] (needs spherical-harmonics
    /// gravity for Dimorphos).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub stokes_percent: f64,
    /// 1σ of each position component of a --state start (m).
    #[arg(long, allow_negative_numbers = true)]
    pub position_sigma_m: Option<f64>,
    /// 1σ of each velocity component of a --state start (mm/s).
    #[arg(long, allow_negative_numbers = true)]
    pub velocity_sigma_mm_s: Option<f64>,
    /// 1σ of the touchdown speed of a landing start (cm/s; redrawn until
    /// positive).
    #[arg(long, allow_negative_numbers = true)]
    pub speed_sigma_cm_s: Option<f64>,
    /// 1σ of the impact angle of a landing start (deg, at most 180;
    /// redrawn until in [0°, 90°)).
    #[arg(long, allow_negative_numbers = true)]
    pub impact_angle_sigma_deg: Option<f64>,
    /// 1σ of the azimuth of a landing start (deg).
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth_sigma_deg: Option<f64>,
    /// Rock model (default: the scenario's).
    #[arg(long, value_enum)]
    pub rocks: Option<RocksArg>,
    /// Duration of each propagation from the start (h); default: the
    /// scenario's final time.
    #[arg(long, allow_negative_numbers = true)]
    pub hours: Option<f64>,
}

/// How a run is carried out and reported; none of these changes a result.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Worker threads (default: rayon's, one per core; at most 4 per
    /// hardware thread). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default out/monte-carlo).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep the finished samples of an existing samples.csv in --out (same
    /// campaign; --samples may grow) and run only the others.
    #[arg(long)]
    pub resume: bool,
    /// Replace whatever --out holds (a finished run, another command's
    /// result) once this run has finished; discard an interrupted run.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Compute only shard K of N of the samples (contiguous blocks, 0 <= K
    /// < N): one task of a cluster job array. The shard writes samples.csv,
    /// spec.json and shard.json; `ground merge` combines the N shards into
    /// the files of a single run, byte for byte.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Print the number of work items (samples) of the campaign and exit,
    /// computing nothing (for sizing cluster jobs).
    #[arg(long)]
    pub work_items: bool,
}

fn sigma(flag: &str, value: Option<f64>, range: ValidRange) -> Result<f64, CliError> {
    value.map_or(Ok(0.0), |v| check_flag(flag, v, range))
}

/// The campaign spec from the arguments, each value checked with its flag.
fn spec_from_args(
    args: &CampaignArgs,
    scenario: &ground_harness::scenario::Scenario,
) -> Result<CampaignSpec, CliError> {
    let state_only = [
        ("--position-sigma-m", args.position_sigma_m),
        ("--velocity-sigma-mm-s", args.velocity_sigma_mm_s),
    ];
    let landing_only = [
        ("--speed-sigma-cm-s", args.speed_sigma_cm_s),
        ("--impact-angle-sigma-deg", args.impact_angle_sigma_deg),
        ("--azimuth-sigma-deg", args.azimuth_sigma_deg),
    ];
    let start = match args.state.state()? {
        Some(state) => {
            if let Some((flag, _)) = landing_only.iter().find(|(_, v)| v.is_some()) {
                return Err(CliError::Argument(format!(
                    "{flag} applies to a landing-condition start, not to --state (use --position-sigma-m / --velocity-sigma-mm-s)"
                )));
            }
            StartSpec::State {
                position_m: [state[0], state[1], state[2]],
                velocity_m_s: [state[3], state[4], state[5]],
                position_sigma_m: sigma(
                    "--position-sigma-m",
                    args.position_sigma_m,
                    ranges::POSITION_SIGMA_M,
                )?,
                velocity_sigma_mm_s: sigma(
                    "--velocity-sigma-mm-s",
                    args.velocity_sigma_mm_s,
                    ranges::VELOCITY_SIGMA_MM_S,
                )?,
            }
        }
        None => {
            if let Some((flag, _)) = state_only.iter().find(|(_, v)| v.is_some()) {
                return Err(CliError::Argument(format!(
                    "{flag} applies to a --state start; a landing-condition start takes --speed-sigma-cm-s, --impact-angle-sigma-deg, --azimuth-sigma-deg"
                )));
            }
            StartSpec::Landing {
                condition: args.landing.condition()?,
                speed_sigma_cm_s: sigma(
                    "--speed-sigma-cm-s",
                    args.speed_sigma_cm_s,
                    ranges::SPEED_SIGMA_CM_S,
                )?,
                impact_angle_sigma_deg: sigma(
                    "--impact-angle-sigma-deg",
                    args.impact_angle_sigma_deg,
                    ranges::IMPACT_ANGLE_SIGMA_DEG,
                )?,
                azimuth_sigma_deg: sigma(
                    "--azimuth-sigma-deg",
                    args.azimuth_sigma_deg,
                    ranges::AZIMUTH_SIGMA_DEG,
                )?,
            }
        }
    };
    let mut spec = CampaignSpec::for_scenario(scenario, start);
    if let Some(range) = args.restitution_range.as_deref() {
        let &[lo, hi] = range else {
            return Err(CliError::Argument(format!(
                "--restitution-range: {} value(s) given, expected two comma-separated numbers LO,HI",
                range.len()
            )));
        };
        if !(ranges::RESTITUTION.contains(lo) && ranges::RESTITUTION.contains(hi) && lo <= hi) {
            return Err(argument(
                "--restitution-range",
                format!("{lo},{hi}"),
                "LO,HI with 0 <= LO <= HI <= 1",
            ));
        }
        spec.restitution = RestitutionSpec::Uniform {
            lower: lo,
            upper: hi,
        };
    }
    if let Some(value) = args.restitution {
        spec.restitution =
            RestitutionSpec::Fixed(check_flag("--restitution", value, ranges::RESTITUTION)?);
    }
    spec.stokes_percent = check_flag(
        "--stokes-percent",
        args.stokes_percent,
        ranges::STOKES_PERCENT,
    )?;
    if let Some(rocks) = args.rocks {
        let contact = ContactArgs {
            restitution: None,
            rocks: Some(rocks),
        };
        spec.rocks = contact.parameters(scenario)?.rocks;
    }
    if !(1..=ranges::MAX_SAMPLES).contains(&args.samples) {
        return Err(argument(
            "--samples",
            args.samples,
            &format!("at least 1 and at most {} samples", ranges::MAX_SAMPLES),
        ));
    }
    spec.samples = args.samples;
    spec.run_seed = args.seed;
    if let Some(hours) = args.hours {
        spec.span_h = check_flag("--hours", hours, ranges::DURATION_H)?;
    }
    Ok(spec)
}

fn campaign_error(error: MonteCarloError) -> CliError {
    match error {
        MonteCarloError::Io { path, source } => CliError::Io { path, source },
        MonteCarloError::StokesNeedSphericalHarmonics { .. } => {
            CliError::Argument(format!("--stokes-percent: {error}"))
        }
        other => CliError::Other(other.to_string()),
    }
}

fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{wide_bar}] {pos}/{len} samples  {per_sec}  ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The `summary.json` document (keys sorted when written): the results
/// only, so that a merged run's is byte for byte a single run's (how the
/// run was carried out is in `run.json`).
#[derive(Serialize)]
struct SummaryDocument<'a> {
    command: &'static str,
    scenario: &'a str,
    spec: &'a CampaignSpec,
    statistics: &'a CampaignStatistics,
    files: &'a [String],
}

/// The command, as its results record it.
const COMMAND: &str = "ground monte-carlo";

/// Run `ground monte-carlo`.
pub fn run(args: MonteCarloArgs) -> Result<(), CliError> {
    let scenario = args.campaign.scenario.load()?;
    let spec = spec_from_args(&args.campaign, &scenario)?;
    let campaign = Campaign::new(&scenario, spec).map_err(campaign_error)?;
    if args.run.work_items {
        println!("{} samples", campaign.spec().samples);
        return Ok(());
    }
    let pool = thread_pool(args.run.threads)?;
    let report = Report::begin(
        args.run.out.as_deref(),
        "monte-carlo",
        Request::campaign(
            COMMAND,
            args.run.resume,
            args.run.force,
            &[SAMPLES_FILE, SPEC_FILE],
        ),
    )?;
    let mode = if args.run.resume {
        WriteMode::Resume
    } else {
        WriteMode::Fresh
    };
    let samples = campaign.spec().samples;
    let (indices, shard_run) = match args.run.shard {
        Some(shard) => (
            shard.range(samples),
            Some(ShardRun::start(
                &report,
                "monte-carlo",
                shard,
                samples,
                "samples",
            )?),
        ),
        None => (0..samples, None),
    };
    let bar = progress_bar(args.run.quiet);
    let on_progress = |progress: CampaignProgress| {
        if progress.computed == 0 {
            bar.set_length(progress.total - progress.resumed);
            bar.reset();
        }
        bar.set_position(progress.computed);
    };
    let started = Instant::now();
    let run = pool
        .install(|| campaign.run_incremental_range(report.root(), mode, indices, &on_progress))
        .map_err(campaign_error);
    bar.finish_and_clear();
    let run = run?;
    let facts = RunFacts {
        command: "monte-carlo".into(),
        threads: pool.current_num_threads(),
        wall_time_s: started.elapsed().as_secs_f64(),
        resumed_items: run.resumed_samples,
        computed_items: run.computed_samples,
        merged_shards: Vec::new(),
    };
    facts.write(report.root())?;
    let run_line = format!(
        "run: {} samples ({} resumed from samples.csv, {} computed) on {} thread(s), wall time {:.1} s",
        run.results.len(),
        facts.resumed_items,
        facts.computed_items,
        facts.threads,
        facts.wall_time_s
    );
    if let Some(shard_run) = shard_run {
        if run.results.is_empty() {
            // A shard with no samples (more shards than samples): its files
            // all the same, so that the merge can check it like any other.
            write_empty_shard(&report, &campaign)?;
        }
        println!("{run_line}");
        return shard_run.finish(report);
    }
    write_results(report, &scenario.source.label(), &campaign, &run.results)?;
    println!("{run_line}");
    Ok(())
}

/// `ground merge` of the shards of a `ground monte-carlo` run (`args`, as
/// the shards recorded them): checks that each shard holds its samples of
/// this very campaign, then writes `samples.csv`, `spec.json`, the
/// statistics, figures and summaries exactly as a single run does.
pub fn merge(args: &MonteCarloArgs, shards: &[(PathBuf, ShardRecord)]) -> Result<(), CliError> {
    let started = Instant::now();
    let scenario = args.campaign.scenario.load()?;
    let spec = spec_from_args(&args.campaign, &scenario)?;
    let campaign = Campaign::new(&scenario, spec).map_err(campaign_error)?;
    let spec_text = campaign.spec_text().map_err(campaign_error)?;
    let mut results = Vec::new();
    for (directory, record) in shards {
        check_shard_spec(directory, SPEC_FILE, &spec_text, record)?;
        let range = record.range();
        let rows = read_samples_from(&directory.join(SAMPLES_FILE), range.start)
            .map_err(campaign_error)?;
        if rows.len() as u64 != range.end - range.start {
            return Err(CliError::Other(format!(
                "shard {} in {} holds {} of its {} samples ({}..{}); re-run it with --shard {} --resume",
                record.shard,
                directory.display(),
                rows.len(),
                range.end - range.start,
                range.start,
                range.end,
                record.shard
            )));
        }
        results.extend(rows);
    }
    let report = Report::begin(
        args.run.out.as_deref(),
        "monte-carlo",
        Request::campaign(COMMAND, false, args.run.force, &[]),
    )?;
    let mut writer = OrderedSampleWriter::new(Vec::new(), 0);
    let samples_path = report.path(SAMPLES_FILE);
    let io = |source| CliError::Io {
        path: samples_path.clone(),
        source,
    };
    writer.write_header().map_err(io)?;
    for result in &results {
        writer.push(*result).map_err(io)?;
    }
    let bytes = writer.into_inner().map_err(io)?;
    std::fs::write(&samples_path, bytes).map_err(io)?;
    let spec_path = report.path(SPEC_FILE);
    std::fs::write(&spec_path, &spec_text).map_err(|source| CliError::Io {
        path: spec_path.clone(),
        source,
    })?;
    let root = report.root().to_path_buf();
    RunFacts::merged("monte-carlo", started, results.len(), shards).write(&root)?;
    write_results(report, &scenario.source.label(), &campaign, &results)?;
    println!("merged {} shards: {} samples", shards.len(), results.len());
    Ok(())
}

/// `spec.json` and a `samples.csv` with its header only, for a shard that
/// holds no samples (a fresh run writes its files only with its first row).
fn write_empty_shard(report: &Report, campaign: &Campaign) -> Result<(), CliError> {
    let samples_path = report.path(SAMPLES_FILE);
    let io = |source| CliError::Io {
        path: samples_path.clone(),
        source,
    };
    let mut writer = OrderedSampleWriter::new(Vec::new(), 0);
    writer.write_header().map_err(io)?;
    std::fs::write(&samples_path, writer.into_inner().map_err(io)?).map_err(io)?;
    let spec_path = report.path(SPEC_FILE);
    let spec = campaign.spec_text().map_err(campaign_error)?;
    std::fs::write(&spec_path, spec).map_err(|source| CliError::Io {
        path: spec_path.clone(),
        source,
    })
}

/// The files a run derives from its samples (in index order): figures,
/// `summary.json`, `summary.md`.
fn write_results(
    mut report: Report,
    scenario_label: &str,
    campaign: &Campaign,
    results: &[SampleResult],
) -> Result<(), CliError> {
    let statistics = CampaignStatistics::from_results(results);
    report.register(SAMPLES_FILE);
    report.register(SPEC_FILE);
    plot(&mut report, campaign, results)?;
    report.register("summary.json");
    report.register("summary.md");
    let files = report.files().to_vec();
    report.json(
        "summary.json",
        &SummaryDocument {
            command: COMMAND,
            scenario: scenario_label,
            spec: campaign.spec(),
            statistics: &statistics,
            files: &files,
        },
    )?;
    let markdown = MarkdownSummary {
        scenario: scenario_label.to_string(),
        campaign,
        statistics: &statistics,
        files: &files,
    }
    .markdown();
    report.finish(&markdown)
}

/// Colour (palette index) and drawing order of each outcome in the scatter
/// plots: rarer outcomes first, settled samples on top.
const OUTCOME_STYLE: [(OutcomeKind, usize); 8] = [
    (OutcomeKind::IntegrationFailed, 7),
    (OutcomeKind::StillHopping, 3),
    (OutcomeKind::ImpactedWithoutBounce, 6),
    (OutcomeKind::ReachedDeploymentDistance, 9),
    (OutcomeKind::CrashedOnPrimary, 4),
    (OutcomeKind::Escaped, 1),
    (OutcomeKind::InFlight, 0),
    (OutcomeKind::Settled, 2),
];

/// Point series of the final positions by outcome, relative to `origin_m`,
/// keeping those for which `keep` holds; outcomes that did not occur are
/// left out. With `partial`, the labels say how many of each are shown.
fn outcome_series(
    results: &[SampleResult],
    origin_m: [f64; 3],
    keep: impl Fn(&[f64; 3]) -> bool,
    partial: bool,
) -> Vec<PointSeries> {
    OUTCOME_STYLE
        .iter()
        .filter_map(|&(kind, colour_index)| {
            let points_m: Vec<[f64; 3]> = results
                .iter()
                .filter(|r| r.outcome == kind)
                .map(|r| r.final_position_relative_to_m(origin_m))
                .filter(|p| keep(p))
                .collect();
            let total = results.iter().filter(|r| r.outcome == kind).count();
            let name = kind.as_str().replace('_', " ");
            let label = if partial {
                format!("{name} ({} of {total} shown)", points_m.len())
            } else {
                format!("{name} ({total})")
            };
            (total > 0).then_some(PointSeries {
                label,
                points_m,
                colour_index,
            })
        })
        .collect()
}

fn plot(
    report: &mut Report,
    campaign: &Campaign,
    results: &[SampleResult],
) -> Result<(), CliError> {
    let propagator: &Propagator = campaign.propagator();
    let units = propagator.units();
    let span = units.time_from_h(campaign.spec().span_h);
    let n = results.len();
    let series = outcome_series(results, [0.0; 3], |_| true, false);
    let title = format!(
        "Final positions of {n} samples by outcome, synodic frame, origin at the barycentre (Didymos at t = {:.1} h)",
        campaign.spec().span_h
    );
    report.figure("final_positions_system.png", |path| {
        scatter_projections_series(
            &Figure::new(path, title).with_size(1800, 640),
            &series,
            &[],
            &body_outlines(propagator, span, false),
        )
    })?;

    let dimorphos_m = units.position_to_m(propagator.dynamics().secondary_position());
    let a_m = units.length_to_m(propagator.dimorphos().surface().semi_axes()[0]);
    let window_m = DIMORPHOS_VIEW_SEMI_AXES * a_m;
    let inside = |p: &[f64; 3]| p.iter().all(|c| c.abs() <= window_m);
    let series = outcome_series(results, dimorphos_m, inside, true);
    let shown: usize = series.iter().map(|s| s.points_m.len()).sum();
    let title = format!(
        "Final positions near Dimorphos, origin at its centre: {shown} of {n} samples within ±{window_m:.0} m"
    );
    let mut bodies = body_outlines(propagator, span, true);
    bodies.retain(|b| b.label == "Dimorphos");
    report.figure("final_positions_dimorphos.png", |path| {
        scatter_projections_series(
            &Figure::new(path, title).with_size(1800, 640),
            &series,
            &[],
            &bodies,
        )
    })?;

    let settling: Vec<f64> = results
        .iter()
        .filter(|r| r.settled.is_some())
        .map(|r| r.end_time_h)
        .collect();
    if let Some(histogram) = count_histogram(&settling) {
        report.figure("settling_time.png", |path| {
            histogram_with_curve(
                &Figure::new(
                    path,
                    format!("Settling time of the {} settled samples", settling.len()),
                ),
                "settling time after the start (h)",
                &histogram,
                &[],
            )
        })?;
    }
    Ok(())
}

/// Counts of `values` in √n bins (between 5 and 40) over their range.
fn count_histogram(values: &[f64]) -> Option<Histogram> {
    let summary = Summary::of(values)?;
    let bins = ((values.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
    let (lo, hi) = if summary.max > summary.min {
        (summary.min, summary.max)
    } else {
        (summary.min - 0.5, summary.max + 0.5)
    };
    let width = (hi - lo) / bins as f64;
    let bin_edges: Vec<f64> = (0..=bins).map(|k| lo + width * k as f64).collect();
    let mut heights = vec![0.0; bins];
    for v in values {
        let k = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
        if let Some(h) = heights.get_mut(k) {
            *h += 1.0;
        }
    }
    Some(Histogram {
        bin_edges,
        heights,
        y_label: "samples per bin".into(),
        label: "settled samples".into(),
    })
}

/// Everything the Markdown summary shows.
struct MarkdownSummary<'a> {
    scenario: String,
    campaign: &'a Campaign,
    statistics: &'a CampaignStatistics,
    files: &'a [String],
}

impl MarkdownSummary<'_> {
    fn markdown(&self) -> String {
        let spec = self.campaign.spec();
        let stats = self.statistics;
        let mut text = Markdown::new();
        text.title("ground monte-carlo");
        text.bullet(format!("scenario: {}", self.scenario));
        text.bullet(match spec.start {
            StartSpec::State {
                position_m,
                velocity_m_s,
                position_sigma_m,
                velocity_sigma_mm_s,
            } => format!(
                "start: state r = {position_m:?} m, v = {velocity_m_s:?} m/s (synodic, from the barycentre); 1σ per axis {position_sigma_m} m, {velocity_sigma_mm_s} mm/s"
            ),
            StartSpec::Landing {
                condition: c,
                speed_sigma_cm_s,
                impact_angle_sigma_deg,
                azimuth_sigma_deg,
            } => format!(
                "start: touchdown at latitude {}°, longitude {}°, {} cm/s, impact angle {}°, azimuth {}°; 1σ: speed {speed_sigma_cm_s} cm/s, angle {impact_angle_sigma_deg}°, azimuth {azimuth_sigma_deg}°",
                c.latitude_deg,
                c.longitude_deg,
                c.speed_m_s * 1e2,
                c.impact_angle_deg,
                c.azimuth_deg
            ),
        });
        text.bullet(match spec.restitution {
            RestitutionSpec::Fixed(value) => format!("restitution: fixed {value}"),
            RestitutionSpec::Uniform { lower, upper } => {
                format!("restitution: uniform in [{lower}, {upper}]")
            }
        });
        let varied: Vec<&str> = StokesFactors::NAMES
            .iter()
            .zip(self.campaign.stokes_terms_varied())
            .filter(|(_, varied)| *varied)
            .map(|(name, _)| *name)
            .collect();
        if varied.is_empty() {
            text.bullet("Dimorphos Stokes coefficients: nominal");
        } else {
            let p = spec.stokes_percent;
            text.bullet(format!(
                "Dimorphos Stokes coefficients: {} each × U[{}, {}] (±{p} %)",
                varied.join(", ").to_uppercase(),
                1.0 - p / 100.0,
                1.0 + p / 100.0
            ));
        }
        text.bullet(match spec.rocks {
            None => "rocks: off (smooth surface)".to_string(),
            Some(r) => format!(
                "rocks: normal tilt 90° × Beta(α = {}, β = {})",
                r.alpha, r.beta
            ),
        });
        text.bullet(format!(
            "samples: {} (seed {}), span {} h (wall time and threads of the run: run.json)",
            stats.samples, spec.run_seed, spec.span_h,
        ));
        let mut outcomes = Table::new(&[
            ("outcome", Align::Left),
            ("samples", Align::Right),
            ("fraction", Align::Right),
            ("1σ (binomial)", Align::Right),
        ]);
        for o in &stats.outcomes {
            outcomes.row([
                o.kind.as_str().to_string(),
                o.count.to_string(),
                format!("{:.4}", o.fraction),
                format!("{:.4}", o.standard_error),
            ]);
        }
        text.heading("Outcomes").table(&outcomes);
        let summary_table = || {
            Table::new(&[
                ("quantity", Align::Left),
                ("samples", Align::Right),
                ("mean", Align::Right),
                ("1σ", Align::Right),
                ("min", Align::Right),
                ("max", Align::Right),
            ])
        };
        let row = |table: &mut Table, name: &str, s: Option<&Summary>, digits: usize| {
            match s {
                Some(s) => table.row([
                    name.to_string(),
                    s.count.to_string(),
                    format!("{:.digits$}", s.mean),
                    format!("{:.digits$}", s.standard_deviation),
                    format!("{:.digits$}", s.min),
                    format!("{:.digits$}", s.max),
                ]),
                None => table.row([name, "0", "–", "–", "–", "–"]),
            };
        };
        let site = stats.settled_site;
        let mut sites = summary_table();
        row(
            &mut sites,
            "latitude (deg)",
            site.as_ref().map(|s| &s.latitude_deg),
            3,
        );
        row(
            &mut sites,
            "longitude (deg)",
            site.as_ref().map(|s| &s.longitude_deg),
            3,
        );
        let position = site.map(|s| s.position_m());
        for (k, axis) in ["x (m)", "y (m)", "z (m)"].iter().enumerate() {
            row(
                &mut sites,
                axis,
                position.as_ref().and_then(|p| p.get(k)),
                2,
            );
        }
        text.heading("Settled sites (Dimorphos body frame)")
            .table(&sites);
        let mut times = summary_table();
        row(
            &mut times,
            "settling time (h)",
            stats.settling_time_h.as_ref(),
            3,
        );
        row(
            &mut times,
            "end time, all samples (h)",
            stats.end_time_h.as_ref(),
            3,
        );
        row(&mut times, "bounces", stats.bounces.as_ref(), 2);
        row(
            &mut times,
            "first touchdown speed (cm/s)",
            stats.first_touchdown_speed_cm_s.as_ref(),
            3,
        );
        row(
            &mut times,
            "first touchdown angle (deg)",
            stats.first_touchdown_angle_deg.as_ref(),
            2,
        );
        text.heading("Times and touchdowns").table(&times);
        text.line(format!("\nfiles: {}", self.files.join(", ")));
        text.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every outcome has a colour in the scatter plots, so no sample is
    /// left out of them.
    #[test]
    fn every_outcome_is_drawn() {
        for kind in OutcomeKind::ALL {
            assert!(
                OUTCOME_STYLE.iter().any(|(k, _)| *k == kind),
                "{kind:?} has no style"
            );
        }
    }
}
