//! `ground min-velocity`: the minimum touchdown speed from the deployment
//! distance (model.md §5.2), nominal and for the uncertain set, mapped over
//! Dimorphos' surface and, at one site, over the incoming direction.

use super::CliError;
use super::args::{argument, check_flag, progress_bar, ranges, thread_pool};
use super::scenario::ScenarioArgs;
use crate::plots::{ColourScale, Figure, HeatMap, HeatMapOptions, MapMarker, heat_map};
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::analyses::min_velocity::{
    DEFAULT_MAX_SPEED_CM_S, DEFAULT_TOLERANCE_CM_S, FORWARD_POSITION_LIMIT_M,
    FORWARD_SPEED_LIMIT_CM_S, ForwardCheck, MAX_LEVEL, MinVelocity, MinVelocityError, SearchConfig,
    SpeedResult, Touchdown, TouchdownResult,
};
use ground_harness::propagation::LandingCondition;
use ground_harness::result_dir::Request;
use ground_harness::valid_range::format_number;
use std::path::PathBuf;
use std::time::Instant;

/// Which maps to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MapKind {
    /// Over the surface: latitude × longitude.
    Surface,
    /// At one site: impact angle × azimuth.
    Direction,
}

/// Arguments of `ground min-velocity`.
#[derive(Debug, clap::Args)]
pub struct MinVelocityArgs {
    /// Scenario (its Dimorphos gravity model sets the gravity uncertainty).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Maps to compute, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "surface,direction"
    )]
    pub maps: Vec<MapKind>,
    /// Latitude step of the surface map (deg; −90° to 90°).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub latitude_step_deg: f64,
    /// Longitude step of the surface map (deg; 0° to below 360°).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub longitude_step_deg: f64,
    /// Impact angle of every touchdown of the surface map (deg from the
    /// inward normal; 0 = perpendicular).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub impact_angle_deg: f64,
    /// Azimuth of every touchdown of the surface map (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub azimuth_deg: f64,
    /// Site latitude of the direction map (deg; default the DART crater).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub latitude_deg: f64,
    /// Site longitude of the direction map (deg).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    pub longitude_deg: f64,
    /// Impact-angle step of the direction map (deg; 0° to 85°).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub angle_step_deg: f64,
    /// Largest impact angle of the direction map (deg, < 90).
    #[arg(long, default_value_t = 85.0, allow_negative_numbers = true)]
    pub angle_max_deg: f64,
    /// Azimuth step of the direction map (deg; 0° to below 360°).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub azimuth_step_deg: f64,
    /// Sparse-grid level of the set version over the GM of each body and
    /// Dimorphos' gravity uncertainty (d = 5: 1, 11, 61, 241, 801 nodes).
    #[arg(long, default_value_t = 2)]
    pub level: usize,
    /// Nominal dynamics only (no set version).
    #[arg(long)]
    pub nominal_only: bool,
    /// Bisection tolerance (cm/s).
    #[arg(long, default_value_t = DEFAULT_TOLERANCE_CM_S, allow_negative_numbers = true)]
    pub tolerance_cm_s: f64,
    /// Highest speed searched (cm/s).
    #[arg(long, default_value_t = DEFAULT_MAX_SPEED_CM_S, allow_negative_numbers = true)]
    pub max_speed_cm_s: f64,
    /// Deployment distance from the barycentre (m; default the scenario's,
    /// 2000 m).
    #[arg(long, allow_negative_numbers = true)]
    pub deployment_distance_m: Option<f64>,
    /// Backward window (h): the deployment distance must be reached within it.
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    pub hours: f64,
    /// Sweep the speed finely at every N-th point of each map (checks that
    /// the verdict flips once; 0: only where the check above the result
    /// fails).
    #[arg(long, default_value_t = 50)]
    pub sweep_every: usize,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default out/min-velocity).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a finished run, another command's
    /// result) once this run has finished; discard an interrupted run.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Compute only shard K of N of the maps' rows (latitude rows of the
    /// surface map, then impact-angle rows of the direction map; each row
    /// is searched in order, so rows are the work items; contiguous blocks,
    /// 0 <= K < N): one task of a cluster job array. The shard writes
    /// rows.jsonl, spec.json and shard.json; `ground merge` combines the N
    /// shards into the files of a single run, byte for byte.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<ground_harness::shard::Shard>,
    /// Print the number of work items (rows, and points) and exit,
    /// computing nothing (for sizing cluster jobs).
    #[arg(long)]
    pub work_items: bool,
}

fn velocity_error(error: MinVelocityError) -> CliError {
    match error {
        MinVelocityError::Parameter {
            name,
            value,
            expected,
        } => CliError::Argument(format!("{name} {value}: {expected}")),
        MinVelocityError::Scenario(e) => CliError::Scenario(*e),
        other => CliError::Other(other.to_string()),
    }
}

/// `start, start + step, …` while below `stop` (inclusive when `stop` is
/// on it, to 1e-9 of a step); `step` must be positive.
fn axis(
    flag: &str,
    start: f64,
    stop: f64,
    step: f64,
    inclusive: bool,
) -> Result<Vec<f64>, CliError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(argument(flag, format_number(step), "a positive step"));
    }
    // The count is checked before anything is allocated.
    let intervals = ((stop - start) / step + 1e-9).floor();
    if intervals.is_nan() || intervals >= MAX_AXIS_POINTS as f64 {
        return Err(argument(
            flag,
            format_number(step),
            &format!(
                "a step giving at most {} points",
                format_count(MAX_AXIS_POINTS)
            ),
        ));
    }
    let count = intervals as usize;
    let mut values: Vec<f64> = (0..=count).map(|k| start + step * k as f64).collect();
    if !inclusive
        && values
            .last()
            .is_some_and(|v| (v - stop).abs() < 1e-9 * step)
    {
        values.pop();
    }
    Ok(values)
}

/// The most points of one axis of a map.
const MAX_AXIS_POINTS: usize = 100_000;
/// The most points of one map (rows × columns), checked before its rows
/// are built.
const MAX_MAP_POINTS: usize = 1_000_000;

/// `n` with thousands separators.
fn format_count(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Refuses a map of more than [`MAX_MAP_POINTS`] points, naming both step
/// flags.
fn check_map_size(rows: usize, columns: usize, flags: &str) -> Result<(), CliError> {
    if rows.saturating_mul(columns) > MAX_MAP_POINTS {
        return Err(CliError::Argument(format!(
            "{flags}: {} × {} = {} points; expected at most {} points a map",
            format_count(rows),
            format_count(columns),
            format_count(rows.saturating_mul(columns)),
            format_count(MAX_MAP_POINTS)
        )));
    }
    Ok(())
}

/// One map's rows of touchdowns and how to read them.
struct MapPlan {
    kind: MapKind,
    rows: Vec<Vec<Touchdown>>,
    /// Row axis values and label, column axis values and label.
    row_axis: (Vec<f64>, &'static str),
    column_axis: (Vec<f64>, &'static str),
}

fn plans(args: &MinVelocityArgs) -> Result<Vec<MapPlan>, CliError> {
    let mut plans = Vec::new();
    let mut kinds = args.maps.clone();
    kinds.dedup();
    for kind in kinds {
        match kind {
            MapKind::Surface => {
                let latitudes = axis(
                    "--latitude-step-deg",
                    -90.0,
                    90.0,
                    args.latitude_step_deg,
                    true,
                )?;
                let longitudes = axis(
                    "--longitude-step-deg",
                    0.0,
                    360.0,
                    args.longitude_step_deg,
                    false,
                )?;
                let angle = check_flag(
                    "--impact-angle-deg",
                    args.impact_angle_deg,
                    ranges::IMPACT_ANGLE_DEG,
                )?;
                let azimuth = check_flag("--azimuth-deg", args.azimuth_deg, ranges::ANGLE_DEG)?;
                check_map_size(
                    latitudes.len(),
                    longitudes.len(),
                    "--latitude-step-deg and --longitude-step-deg",
                )?;
                let rows = latitudes
                    .iter()
                    .map(|lat| {
                        longitudes
                            .iter()
                            .map(|lon| Touchdown {
                                latitude_deg: *lat,
                                longitude_deg: *lon,
                                impact_angle_deg: angle,
                                azimuth_deg: azimuth,
                            })
                            .collect()
                    })
                    .collect();
                plans.push(MapPlan {
                    kind,
                    rows,
                    row_axis: (latitudes, "latitude (deg)"),
                    column_axis: (longitudes, "longitude (deg)"),
                });
            }
            MapKind::Direction => {
                let latitude =
                    check_flag("--latitude-deg", args.latitude_deg, ranges::LATITUDE_DEG)?;
                let longitude =
                    check_flag("--longitude-deg", args.longitude_deg, ranges::ANGLE_DEG)?;
                let angle_max = check_flag(
                    "--angle-max-deg",
                    args.angle_max_deg,
                    ranges::IMPACT_ANGLE_DEG,
                )?;
                let angles = axis(
                    "--angle-step-deg",
                    0.0,
                    angle_max,
                    args.angle_step_deg,
                    true,
                )?;
                let azimuths = axis(
                    "--azimuth-step-deg",
                    0.0,
                    360.0,
                    args.azimuth_step_deg,
                    false,
                )?;
                check_map_size(
                    angles.len(),
                    azimuths.len(),
                    "--angle-step-deg and --azimuth-step-deg",
                )?;
                let rows = angles
                    .iter()
                    .map(|angle| {
                        azimuths
                            .iter()
                            .map(|azimuth| Touchdown {
                                latitude_deg: latitude,
                                longitude_deg: longitude,
                                impact_angle_deg: *angle,
                                azimuth_deg: *azimuth,
                            })
                            .collect()
                    })
                    .collect();
                plans.push(MapPlan {
                    kind,
                    rows,
                    row_axis: (angles, "impact angle (deg)"),
                    column_axis: (azimuths, "azimuth (deg)"),
                });
            }
        }
    }
    Ok(plans)
}

/// A computed map.
struct MapRun {
    plan: MapPlan,
    results: Vec<Vec<TouchdownResult>>,
    wall_time_s: f64,
}

impl MapRun {
    fn all(&self) -> impl Iterator<Item = &TouchdownResult> {
        self.results.iter().flatten()
    }

    fn trajectories(&self) -> u64 {
        self.all()
            .map(|r| r.nominal.trajectories + r.set.map_or(0, |s| s.trajectories))
            .sum()
    }

    fn name(&self) -> &'static str {
        match self.plan.kind {
            MapKind::Surface => "surface",
            MapKind::Direction => "direction",
        }
    }
}

/// One line of a shard's `rows.jsonl`: one map row's results.
#[derive(serde::Serialize, serde::Deserialize)]
struct RowLine {
    map: usize,
    row: usize,
    results: Vec<TouchdownResult>,
}

/// The `spec.json` of a run: what decides its results (the scenario, the
/// search settings, the maps' axes and fixed angles, the sweep).
fn spec_text(
    scenario: &ground_harness::scenario::Scenario,
    config: &SearchConfig,
    plans: &[MapPlan],
    sweep_every: usize,
) -> String {
    let maps: Vec<serde_json::Value> = plans
        .iter()
        .map(|plan| {
            serde_json::json!({
                "rows": plan.row_axis.0,
                "columns": plan.column_axis.0,
                "first": plan.rows.first().and_then(|r| r.first()),
            })
        })
        .collect();
    let spec = serde_json::json!({
        "format": "ground min-velocity, version 1",
        "window_h": config.window_h,
        "tolerance_cm_s": config.tolerance_cm_s,
        "max_speed_cm_s": config.max_speed_cm_s,
        "set_level": config.set_level,
        "deployment_distance_m": config.deployment_distance_m,
        "sweep_every": sweep_every,
        "maps": maps,
        "scenario": scenario,
    });
    serde_json::to_string_pretty(&spec).unwrap_or_default() + "\n"
}

/// The command, as its results record it.
const COMMAND: &str = "ground min-velocity";

/// Run `ground min-velocity`.
pub fn run(args: MinVelocityArgs) -> Result<(), CliError> {
    velocity_or_merge(&args, None)
}

/// `ground merge` of the shards of a `ground min-velocity` run.
pub fn merge(
    args: &MinVelocityArgs,
    shards: &[(PathBuf, ground_harness::shard::ShardRecord)],
) -> Result<(), CliError> {
    velocity_or_merge(args, Some(shards))
}

/// The rows of the shards, by (map, row), checked against each shard's
/// range of the flattened rows.
fn read_shard_rows(
    shards: &[(PathBuf, ground_harness::shard::ShardRecord)],
    spec: &str,
    plans: &[MapPlan],
    config: &SearchConfig,
) -> Result<std::collections::BTreeMap<(usize, usize), Vec<TouchdownResult>>, CliError> {
    let row_counts: Vec<usize> = plans.iter().map(|p| p.rows.len()).collect();
    let flat: Vec<(usize, usize)> = row_counts
        .iter()
        .enumerate()
        .flat_map(|(m, &n)| (0..n).map(move |r| (m, r)))
        .collect();
    let mut rows = std::collections::BTreeMap::new();
    for (directory, record) in shards {
        super::shard::check_shard_spec(directory, "spec.json", spec, record)?;
        let found: Vec<RowLine> = super::shard::read_json_lines(&directory.join("rows.jsonl"))?;
        let range = record.shard.range_usize(flat.len());
        let expected = flat.get(range.clone()).unwrap_or(&[]);
        let keys: Vec<(usize, usize)> = found.iter().map(|l| (l.map, l.row)).collect();
        super::shard::check_shard_items(directory, record, &keys, expected, false)?;
        for line in found {
            // Every point of the row: the plan's touchdown, a consistent
            // speed.
            let planned = plans
                .get(line.map)
                .and_then(|p| p.rows.get(line.row))
                .cloned()
                .unwrap_or_default();
            let bad = |column: usize, why: String| {
                CliError::Other(format!(
                    "{}: map {} row {} point {column}: {why}",
                    directory.join("rows.jsonl").display(),
                    line.map,
                    line.row
                ))
            };
            if line.results.len() != planned.len() {
                return Err(bad(
                    line.results.len(),
                    format!(
                        "{} points where the map has {}",
                        line.results.len(),
                        planned.len()
                    ),
                ));
            }
            for (column, (result, touchdown)) in line.results.iter().zip(&planned).enumerate() {
                if result.touchdown != *touchdown {
                    return Err(bad(
                        column,
                        "not the touchdown of this point of the map".into(),
                    ));
                }
                for (which, speed) in [
                    ("nominal", Some(&result.nominal)),
                    ("set", result.set.as_ref()),
                ] {
                    if let Some(speed) = speed {
                        speed
                            .check(config.tolerance_cm_s, config.max_speed_cm_s)
                            .map_err(|why| bad(column, format!("{which} minimum: {why}")))?;
                    }
                }
            }
            rows.insert((line.map, line.row), line.results);
        }
    }
    Ok(rows)
}

/// The run of `args`, or (with `shards`) the merge of its shards.
fn velocity_or_merge(
    args: &MinVelocityArgs,
    shards: Option<&[(PathBuf, ground_harness::shard::ShardRecord)]>,
) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    if args.level > MAX_LEVEL {
        return Err(argument(
            "--level",
            args.level,
            &format!("a sparse-grid level in 0..={MAX_LEVEL}"),
        ));
    }
    let config = SearchConfig {
        window_h: check_flag("--hours", args.hours, ranges::DURATION_H)?,
        tolerance_cm_s: check_flag(
            "--tolerance-cm-s",
            args.tolerance_cm_s,
            ranges::SPEED_TOLERANCE_CM_S,
        )?,
        max_speed_cm_s: check_flag(
            "--max-speed-cm-s",
            args.max_speed_cm_s,
            ranges::TOUCHDOWN_SPEED_CM_S,
        )?,
        set_level: (!args.nominal_only).then_some(args.level),
        deployment_distance_m: args.deployment_distance_m,
    };
    let plans = plans(args)?;
    let row_counts: Vec<usize> = plans.iter().map(|p| p.rows.len()).collect();
    let total_rows: usize = row_counts.iter().sum();
    // Every value is checked, --work-items or not.
    let analysis = MinVelocity::new(&scenario, config).map_err(velocity_error)?;
    if args.work_items {
        let points: usize = plans.iter().flat_map(|p| &p.rows).map(Vec::len).sum();
        println!("{total_rows} rows ({points} points)");
        return Ok(());
    }
    let spec = spec_text(&scenario, &config, &plans, args.sweep_every);
    let pool = thread_pool(args.threads)?;
    let request = match shards {
        Some(_) => Request::campaign(COMMAND, false, args.force, &[]),
        None => Request::replaceable(COMMAND, args.force),
    };
    let mut report = Report::begin(args.out.as_deref(), "min-velocity", request)?;
    let mut merged = match shards {
        Some(shards) => Some(read_shard_rows(shards, &spec, &plans, &config)?),
        None => None,
    };
    let shard_run = args
        .shard
        .map(|shard| {
            super::shard::ShardRun::start(&report, "min-velocity", shard, total_rows as u64, "rows")
        })
        .transpose()?;
    let range = args
        .shard
        .map_or(0..total_rows, |shard| shard.range_usize(total_rows));
    let sweep_every = args.sweep_every;
    let mut runs = Vec::new();
    let mut shard_lines = String::new();
    let mut offset = 0;
    for (map_index, plan) in plans.into_iter().enumerate() {
        let count = plan.rows.len();
        let (lo, hi) = (
            range.start.clamp(offset, offset + count) - offset,
            range.end.clamp(offset, offset + count) - offset,
        );
        offset += count;
        let started = Instant::now();
        let results = if let Some(rows) = merged.as_mut() {
            (0..count)
                .map(|r| rows.remove(&(map_index, r)).unwrap_or_default())
                .collect()
        } else {
            if lo == hi {
                continue;
            }
            let part = plan.rows.get(lo..hi).unwrap_or(&[]);
            let points: usize = part.iter().map(Vec::len).sum();
            let bar = progress_bar(
                args.quiet,
                points as u64,
                match plan.kind {
                    MapKind::Surface => "sites",
                    MapKind::Direction => "directions",
                },
            );
            let columns = plan.column_axis.0.len();
            let same_as: Box<dyn Fn(&Touchdown) -> bool + Sync> = match plan.kind {
                MapKind::Surface => Box::new(|t: &Touchdown| t.latitude_deg.abs() == 90.0),
                MapKind::Direction => Box::new(|t: &Touchdown| t.impact_angle_deg == 0.0),
            };
            let sweep = move |r: usize, c: usize| {
                sweep_every > 0 && (r * columns + c).is_multiple_of(sweep_every)
            };
            let results =
                pool.install(|| analysis.map_rows(part, lo, &*same_as, &sweep, &|| bar.inc(1)));
            bar.finish_and_clear();
            results.map_err(velocity_error)?
        };
        if shard_run.is_some() {
            for (k, row) in results.into_iter().enumerate() {
                let line = RowLine {
                    map: map_index,
                    row: lo + k,
                    results: row,
                };
                shard_lines.push_str(&serde_json::to_string(&line).unwrap_or_default());
                shard_lines.push('\n');
            }
            continue;
        }
        runs.push(MapRun {
            plan,
            results,
            wall_time_s: started.elapsed().as_secs_f64(),
        });
    }
    if let Some(shard_run) = shard_run {
        for (name, text) in [("rows.jsonl", &shard_lines), ("spec.json", &spec)] {
            let path = report.path(name);
            std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })?;
        }
        return shard_run.finish(report);
    }
    let path = report.path("spec.json");
    std::fs::write(&path, &spec).map_err(|source| CliError::Io { path, source })?;
    report.register("spec.json");
    for run in &runs {
        write_csv(&mut report, run)?;
        plot(&mut report, run, &analysis)?;
    }
    let summary = summary(&analysis, &runs, &report);
    report.finish(&summary)?;
    for run in &runs {
        let trajectories = run.trajectories();
        match shards {
            Some(shards) => println!(
                "merged {} shards: {} map, {} points",
                shards.len(),
                run.name(),
                run.all().count()
            ),
            None => println!(
                "{} map: {} backward trajectories in {:.1} s on {} thread(s) = {:.0} trajectories/s",
                run.name(),
                trajectories,
                run.wall_time_s,
                pool.current_num_threads(),
                trajectories as f64 / run.wall_time_s.max(1e-9)
            ),
        }
    }
    Ok(())
}

fn number(v: Option<f64>, precision: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.precision$}"))
}

fn write_csv(report: &mut Report, run: &MapRun) -> Result<(), CliError> {
    let header = [
        "latitude_deg",
        "longitude_deg",
        "impact_angle_deg",
        "azimuth_deg",
        "nominal_min_speed_cm_s",
        "nominal_bracket_lo_cm_s",
        "nominal_multiple_flips",
        "nominal_first_sufficient_cm_s",
        "swept",
        "nominal_forward_position_error_m",
        "nominal_forward_speed_error_cm_s",
        "nominal_forward_outcome",
        "nominal_raised_cm_s",
        "set_min_speed_cm_s",
        "set_bracket_lo_cm_s",
        "set_critical_node",
        "set_forward_position_error_m",
        "set_forward_speed_error_cm_s",
        "set_forward_outcome",
        "set_raised_cm_s",
        "trajectories",
    ];
    let rows = run.all().map(|r| {
        let t = r.touchdown;
        let set = r.set;
        vec![
            format!("{}", t.latitude_deg),
            format!("{}", t.longitude_deg),
            format!("{}", t.impact_angle_deg),
            format!("{}", t.azimuth_deg),
            number(r.nominal.speed_cm_s, 6),
            number(r.nominal.bracket.map(|b| b.lo_cm_s), 6),
            r.nominal.multiple_flips.to_string(),
            number(r.nominal.first_sufficient_cm_s, 6),
            r.swept.to_string(),
            number(r.nominal.forward.map(|f| f.position_error_m), 6),
            number(r.nominal.forward.map(|f| f.speed_error_cm_s), 9),
            r.nominal
                .forward
                .map_or(String::new(), |f| f.outcome.as_str().into()),
            format!("{:.6}", r.nominal.raised_cm_s),
            number(set.and_then(|s| s.speed_cm_s), 6),
            number(set.and_then(|s| s.bracket.map(|b| b.lo_cm_s)), 6),
            set.and_then(|s| s.critical_node)
                .map_or(String::new(), |n| n.to_string()),
            number(set.and_then(|s| s.forward.map(|f| f.position_error_m)), 6),
            number(set.and_then(|s| s.forward.map(|f| f.speed_error_cm_s)), 9),
            set.and_then(|s| s.forward)
                .map_or(String::new(), |f| f.outcome.as_str().into()),
            number(set.map(|s| s.raised_cm_s), 6),
            (r.nominal.trajectories + set.map_or(0, |s| s.trajectories)).to_string(),
        ]
    });
    report.csv(&format!("{}.csv", run.name()), header, rows)?;
    Ok(())
}

/// The extreme of `values` by `better` with where it lies.
fn extreme(
    run: &MapRun,
    value: impl Fn(&TouchdownResult) -> Option<f64>,
    lowest: bool,
) -> Option<(f64, &TouchdownResult)> {
    run.all()
        .filter_map(|r| value(r).map(|v| (v, r)))
        .reduce(|a, b| {
            if (b.0 < a.0) == lowest && b.0 != a.0 {
                b
            } else {
                a
            }
        })
}

fn plot(report: &mut Report, run: &MapRun, analysis: &MinVelocity) -> Result<(), CliError> {
    for (version, value) in versions(analysis) {
        let values: Vec<Vec<Option<f64>>> = run
            .results
            .iter()
            .map(|row| row.iter().map(&value).collect())
            .collect();
        if values.iter().flatten().all(Option::is_none) {
            continue;
        }
        let mut markers = Vec::new();
        if let Some((v, at)) = extreme(run, value, true) {
            let (x, y) = position(run.plan.kind, &at.touchdown);
            markers.push(MapMarker {
                x,
                y,
                label: format!("min {v:.2} cm/s"),
            });
        }
        if run.plan.kind == MapKind::Surface {
            markers.push(MapMarker {
                x: LandingCondition::DART_CRATER_LONGITUDE_DEG,
                y: LandingCondition::DART_CRATER_LATITUDE_DEG,
                label: "DART crater".into(),
            });
            markers.push(MapMarker {
                x: 180.0,
                y: 0.0,
                label: "sub-Didymos".into(),
            });
        }
        let (title, x_label, y_label) = match run.plan.kind {
            MapKind::Surface => {
                let t = run.plan.rows.first().and_then(|r| r.first());
                (
                    format!(
                        "Minimum touchdown speed from {} m ({version}), impact angle {}°",
                        analysis
                            .propagator()
                            .units()
                            .length_to_m(analysis.propagator().deployment_radius())
                            .round(),
                        t.map_or(0.0, |t| t.impact_angle_deg)
                    ),
                    "longitude (deg; 0° faces away from Didymos)",
                    "latitude (deg)",
                )
            }
            MapKind::Direction => {
                let t = run.plan.rows.first().and_then(|r| r.first());
                (
                    format!(
                        "Minimum touchdown speed ({version}) over incoming direction at ({}°, {}°)",
                        t.map_or(0.0, |t| t.latitude_deg),
                        t.map_or(0.0, |t| t.longitude_deg)
                    ),
                    "azimuth (deg, from the projected −x axis towards Didymos)",
                    "impact angle (deg)",
                )
            }
        };
        let present: Vec<f64> = values.iter().flatten().flatten().copied().collect();
        let span = present.iter().copied().fold(0.0, f64::max)
            / present.iter().copied().fold(f64::INFINITY, f64::min);
        let heat = HeatMap {
            x: run.plan.column_axis.0.clone(),
            y: run.plan.row_axis.0.clone(),
            values,
        };
        let options = HeatMapOptions {
            // Log scale when the speeds span a decade or more (near the
            // sub-Didymos point they are 20 times those elsewhere).
            scale: ColourScale::logarithmic(span >= 10.0),
            colour_label: "minimum speed (cm/s)".into(),
            contour: None,
            curves: Vec::new(),
            markers,
            points: Vec::new(),
        };
        let name = format!("min_speed_{}_{version}.png", run.name());
        report.figure(&name, |path| {
            heat_map(&Figure::new(path, title), x_label, y_label, &heat, &options)
        })?;
    }
    Ok(())
}

/// Reads one version's speed from a result.
type Pick = fn(&TouchdownResult) -> Option<f64>;

/// The versions computed: nominal, and the set unless nominal only.
fn versions(analysis: &MinVelocity) -> Vec<(&'static str, Pick)> {
    let mut versions: Vec<(&'static str, Pick)> = vec![("nominal", |r| r.nominal.speed_cm_s)];
    if analysis.set_nodes() > 0 {
        versions.push(("set", |r| r.set.and_then(|s| s.speed_cm_s)));
    }
    versions
}

/// Plot position (x, y) of a touchdown on its map.
fn position(kind: MapKind, t: &Touchdown) -> (f64, f64) {
    match kind {
        MapKind::Surface => (t.longitude_deg, t.latitude_deg),
        MapKind::Direction => (t.azimuth_deg, t.impact_angle_deg),
    }
}

fn describe(kind: MapKind, t: &Touchdown) -> String {
    match kind {
        MapKind::Surface => format!(
            "latitude {}°, longitude {}°",
            t.latitude_deg, t.longitude_deg
        ),
        MapKind::Direction => format!(
            "impact angle {}°, azimuth {}°",
            t.impact_angle_deg, t.azimuth_deg
        ),
    }
}

/// The forward checks of one version: the worst passing errors, how many
/// passed, the raised speeds and the points that still fail.
struct ForwardSummary<'a> {
    worst_position_m: f64,
    worst_speed_cm_s: f64,
    passed: usize,
    raised: Vec<(&'a TouchdownResult, f64)>,
    failed: Vec<(&'a TouchdownResult, ForwardCheck)>,
}

fn forward_summary<'a>(
    run: &'a MapRun,
    pick: impl Fn(&TouchdownResult) -> Option<&SpeedResult>,
) -> ForwardSummary<'a> {
    let mut summary = ForwardSummary {
        worst_position_m: 0.0,
        worst_speed_cm_s: 0.0,
        passed: 0,
        raised: Vec::new(),
        failed: Vec::new(),
    };
    for r in run.all() {
        let Some(result) = pick(r) else { continue };
        if result.raised_cm_s > 0.0 {
            summary.raised.push((r, result.raised_cm_s));
        }
        if let Some(f) = result.forward {
            if f.passes() {
                summary.passed += 1;
                summary.worst_position_m = summary.worst_position_m.max(f.position_error_m);
                summary.worst_speed_cm_s = summary.worst_speed_cm_s.max(f.speed_error_cm_s);
            } else {
                summary.failed.push((r, f));
            }
        }
    }
    summary
}

fn forward_lines(md: &mut Markdown, kind: MapKind, label: &str, f: &ForwardSummary<'_>) {
    md.bullet(format!(
        "forward check ({label}): {} of {} found speeds land within {FORWARD_POSITION_LIMIT_M} m of the site and {FORWARD_SPEED_LIMIT_CM_S} cm/s of the speed; worst {:.3e} m, {:.3e} cm/s",
        f.passed,
        f.passed + f.failed.len(),
        f.worst_position_m,
        f.worst_speed_cm_s
    ));
    if !f.raised.is_empty() {
        let largest = f.raised.iter().map(|(_, r)| *r).fold(0.0, f64::max);
        md.bullet(format!(
            "  {} of them were raised above the bisection's result for their forward check to pass (at most {largest:.2e} cm/s): minima set by a graze of Didymos, where the path found backwards touches Didymos when integrated forwards",
            f.raised.len()
        ));
    }
    for (r, check) in f.failed.iter().take(10) {
        md.bullet(format!(
            "  FAILED at {}: the forward run ended {} (reported speed kept, flagged in the CSV)",
            describe(kind, &r.touchdown),
            check.outcome.as_str()
        ));
    }
}

fn summary(analysis: &MinVelocity, runs: &[MapRun], report: &Report) -> String {
    let config = analysis.config();
    let mut md = Markdown::new();
    md.title("ground min-velocity");
    let units = analysis.propagator().units();
    md.bullet(format!("scenario: {}", analysis.scenario_name()));
    md.bullet(format!(
        "verdict: from the touchdown (t = 0) backwards for {} h; reaching {:.0} m from the barycentre suffices, a re-impact on Dimorphos, a crash on Didymos or the whole window without reaching it is too low; bisection to {} cm/s (the result is the upper end of the final bracket, a speed shown to suffice), searched up to {} cm/s",
        config.window_h,
        units.length_to_m(analysis.propagator().deployment_radius()),
        config.tolerance_cm_s,
        config.max_speed_cm_s
    ));
    match config.set_level {
        Some(level) => {
            let inputs: Vec<String> = analysis
                .inputs()
                .iter()
                .map(|i| format!("{} ∈ [{}, {}]", i.name, i.lo, i.hi))
                .collect();
            md.bullet(format!(
                "set version: level {level} sparse grid over ({}), {} nodes; a speed suffices only if every node's backward run reaches the deployment distance (stopped at the first failing node, the last failing node tried first)",
                inputs.join(", "),
                analysis.set_nodes()
            ));
        }
        None => {
            md.bullet("set version: not run (--nominal-only)");
        }
    }
    for run in runs {
        let trajectories = run.trajectories();
        md.heading(match run.plan.kind {
            MapKind::Surface => "Over the surface",
            MapKind::Direction => "Over the incoming direction",
        });
        let points = run.all().count();
        md.bullet(format!(
            "{} points ({} × {}); {} backward trajectories (wall time and threads: stdout)",
            points,
            run.plan.row_axis.0.len(),
            run.plan.column_axis.0.len(),
            trajectories,
        ));
        if run.plan.kind == MapKind::Surface {
            let t = run.plan.rows.first().and_then(|r| r.first());
            md.bullet(format!(
                "every touchdown at impact angle {}°, azimuth {}°",
                t.map_or(0.0, |t| t.impact_angle_deg),
                t.map_or(0.0, |t| t.azimuth_deg)
            ));
        }
        let mut table = Table::new(&[
            ("version", Align::Left),
            ("lowest (cm/s)", Align::Right),
            ("where", Align::Left),
            ("highest (cm/s)", Align::Right),
            ("where", Align::Left),
            ("none up to the maximum", Align::Right),
        ]);
        for (version, value) in versions(analysis) {
            let low = extreme(run, value, true);
            let high = extreme(run, value, false);
            let missing = run.all().filter(|r| value(r).is_none()).count();
            table.row([
                version.to_string(),
                low.map_or("–".into(), |(v, _)| format!("{v:.4}")),
                low.map_or("–".into(), |(_, r)| describe(run.plan.kind, &r.touchdown)),
                high.map_or("–".into(), |(v, _)| format!("{v:.4}")),
                high.map_or("–".into(), |(_, r)| describe(run.plan.kind, &r.touchdown)),
                missing.to_string(),
            ]);
        }
        md.table(&table);
        if run.plan.kind == MapKind::Surface
            && let Some(crater) = run.all().find(|r| {
                r.touchdown.latitude_deg == LandingCondition::DART_CRATER_LATITUDE_DEG
                    && r.touchdown.longitude_deg == LandingCondition::DART_CRATER_LONGITUDE_DEG
            })
        {
            md.bullet(format!(
                "at the DART crater: nominal {} cm/s, set {} cm/s",
                number(crater.nominal.speed_cm_s, 4),
                number(crater.set.and_then(|s| s.speed_cm_s), 4)
            ));
        }
        forward_lines(
            &mut md,
            run.plan.kind,
            "nominal",
            &forward_summary(run, |r| Some(&r.nominal)),
        );
        if analysis.set_nodes() > 0 {
            forward_lines(
                &mut md,
                run.plan.kind,
                "set, on its critical node",
                &forward_summary(run, |r| r.set.as_ref()),
            );
        }
        let swept = run.all().filter(|r| r.swept).count();
        let flipped: Vec<&TouchdownResult> =
            run.all().filter(|r| r.nominal.multiple_flips).collect();
        md.bullet(format!(
            "single-flip check: {swept} points swept finely ({} speeds from half to twice the result, every --sweep-every-th point and wherever one of the speeds 5, 10, 20 % above the result was too low); {} point(s) flip more than once",
            ground_harness::analyses::min_velocity::SWEEP_STEPS,
            flipped.len()
        ));
        if flipped.len() > 20 {
            md.bullet(format!(
                "  the first 20 are listed; every one is flagged in {}.csv (nominal_multiple_flips)",
                run.name()
            ));
        }
        for r in flipped.iter().take(20) {
            md.bullet(format!(
                "  {}: reported {} cm/s = the lowest speed above which every swept speed suffices; the lowest swept speed that suffices is {} cm/s",
                describe(run.plan.kind, &r.touchdown),
                number(r.nominal.speed_cm_s, 4),
                number(r.nominal.first_sufficient_cm_s, 4)
            ));
        }
    }
    md.heading("Files");
    md.line(crate::report::list(
        report
            .files()
            .iter()
            .chain(["summary.md".to_string()].iter()),
    ));
    md.finish()
}
