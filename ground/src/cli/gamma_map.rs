//! `ground gamma-map`: γ̃ maps of surface motion over touchdown speed ×
//! impact angle at one site, for the three surface models, with Monte
//! Carlo checks at a few cells, the γ̃–settle relation, and the settle
//! boundary v_max(θ) as flight-table images (model.md §5.1).

use super::CliError;
use super::args::{argument, check_flag, progress_bar, ranges, thread_pool};
use super::scenario::ScenarioArgs;
use super::shard::{RunFacts, ShardRun, check_shard_items, check_shard_spec};
use crate::plots::{
    ColourScale, Curve, EllipseOutline, ErrorBarSeries, Figure, HeatMap, HeatMapOptions, MapMarker,
    PointSeries, error_bar_plot, heat_map, scatter_projections_series,
};
use crate::provenance::{hex, provenance};
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::analyses::gamma_map::{
    CellCheck, CellResult, DEFAULT_SETTLE_THRESHOLD, GammaMap, GammaMapConfig, GammaMapError,
    MAX_LEVEL, MapProgress, SURFACE_MODELS, SettleBoundary, regular_axis, surface_from_name,
    surface_name,
};
use ground_harness::contact::OutcomeKind;
use ground_harness::result_dir::Request;
use ground_harness::results_file::WriteMode;
use ground_harness::shard::{Shard, ShardRecord};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;
use tables::SurfaceModel;

/// Arguments of `ground gamma-map`.
#[derive(Debug, clap::Args)]
pub struct GammaMapArgs {
    /// Scenario (its Dimorphos gravity model sets the gravity uncertainty).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Site latitude, Dimorphos body frame (deg; default the DART crater).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub latitude_deg: f64,
    /// Site longitude (deg; 0° faces away from Didymos, 90° = DART crater).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    pub longitude_deg: f64,
    /// Azimuth of the tangential velocity (deg, from the projected −x axis
    /// towards Didymos, counter-clockwise about the outward normal).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub azimuth_deg: f64,
    /// Lowest touchdown speed of the grid (cm/s).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub speed_min_cm_s: f64,
    /// Highest touchdown speed (cm/s; included when on the grid).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub speed_max_cm_s: f64,
    /// Speed step (cm/s).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub speed_step_cm_s: f64,
    /// Lowest impact angle (deg from the normal).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub angle_min_deg: f64,
    /// Highest impact angle (deg, < 90; included when on the grid).
    #[arg(long, default_value_t = 85.0, allow_negative_numbers = true)]
    pub angle_max_deg: f64,
    /// Impact-angle step (deg).
    #[arg(long, default_value_t = 2.5, allow_negative_numbers = true)]
    pub angle_step_deg: f64,
    /// Sparse-grid level of the NCI over ξ = (ε, Dimorphos' gravity) per
    /// cell (d = 4: 1, 9, 41, 137, 401, 1105 nodes at levels 0–5).
    #[arg(long, default_value_t = 3)]
    pub level: usize,
    /// Window after touchdown (h): each node is propagated this long and γ̃
    /// is taken at its end.
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    pub hours: f64,
    /// Also compute γ̃ at this time after touchdown (h).
    #[arg(long, allow_negative_numbers = true)]
    pub early_time_h: Option<f64>,
    /// Surface models, comma-separated: smooth, nominal-rocks, flat-rocks.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "smooth,nominal-rocks,flat-rocks"
    )]
    pub surfaces: Vec<String>,
    /// γ̃ (full state, end of the window) below which a cell counts as
    /// settling (with its nominal trajectory settled on Dimorphos).
    #[arg(long, default_value_t = DEFAULT_SETTLE_THRESHOLD, allow_negative_numbers = true)]
    pub threshold: f64,
    /// Cells of the Monte Carlo check, SPEED_CM_S:ANGLE_DEG comma-separated
    /// (each on the grid).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1:0,3:20,5:40,6:60,7:80,8:20,8.5:35,9:7.5,10:40,12:20,15:70,20:0,20:80"
    )]
    pub check_cells: Vec<String>,
    /// Monte Carlo samples per check cell and surface model (0: no check).
    #[arg(long, default_value_t = 200)]
    pub check_samples: usize,
    /// Version written in the settle-boundary table images.
    #[arg(long, default_value_t = 1)]
    pub table_version: u32,
    /// Run seed of the rock draws and the Monte Carlo check.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default out/gamma-map).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep the finished cells of an earlier run in the same directory.
    #[arg(long)]
    pub resume: bool,
    /// Replace whatever --out holds (a finished run, another command's
    /// result) once this run has finished; discard an interrupted run.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Compute only shard K of N of the map's cells (contiguous blocks of
    /// the cells.csv order, 0 <= K < N): one task of a cluster job array.
    /// The shard writes cells.csv, spec.json and shard.json; `ground merge`
    /// combines the N shards, runs the Monte Carlo checks and writes the
    /// files of a single run, byte for byte.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Print the number of work items (cells, and trajectories) of the map
    /// and exit, computing nothing (for sizing cluster jobs).
    #[arg(long)]
    pub work_items: bool,
}

/// The largest number of Monte Carlo samples per check cell.
const MAX_CHECK_SAMPLES: usize = 1_000_000;

fn map_error(error: GammaMapError) -> CliError {
    match error {
        GammaMapError::Parameter {
            name,
            value,
            expected,
        } => CliError::Argument(format!("{name} {value}: {expected}")),
        GammaMapError::Scenario(e) => CliError::Scenario(*e),
        GammaMapError::Io { path, source } => CliError::Io { path, source },
        other => CliError::Other(other.to_string()),
    }
}

/// The map's configuration from the flags, each checked.
fn config_from_args(args: &GammaMapArgs) -> Result<GammaMapConfig, CliError> {
    let speed = |flag: &str, v: f64| check_flag(flag, v, ranges::TOUCHDOWN_SPEED_CM_S);
    let angle = |flag: &str, v: f64| check_flag(flag, v, ranges::IMPACT_ANGLE_DEG);
    let (speed_min, speed_max) = (
        speed("--speed-min-cm-s", args.speed_min_cm_s)?,
        speed("--speed-max-cm-s", args.speed_max_cm_s)?,
    );
    let (angle_min, angle_max) = (
        angle("--angle-min-deg", args.angle_min_deg)?,
        angle("--angle-max-deg", args.angle_max_deg)?,
    );
    if speed_max < speed_min {
        return Err(argument(
            "--speed-max-cm-s",
            speed_max,
            &format!("at least --speed-min-cm-s ({speed_min})"),
        ));
    }
    if angle_max < angle_min {
        return Err(argument(
            "--angle-max-deg",
            angle_max,
            &format!("at least --angle-min-deg ({angle_min})"),
        ));
    }
    let step = |flag: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(argument(flag, v, "a positive step"))
        }
    };
    let speeds_cm_s = regular_axis(
        "--speed-step-cm-s",
        speed_min,
        speed_max,
        step("--speed-step-cm-s", args.speed_step_cm_s)?,
    )
    .map_err(map_error)?;
    let impact_angles_deg = regular_axis(
        "--angle-step-deg",
        angle_min,
        angle_max,
        step("--angle-step-deg", args.angle_step_deg)?,
    )
    .map_err(map_error)?;
    if args.level > MAX_LEVEL {
        return Err(argument(
            "--level",
            args.level,
            &format!("a sparse-grid level in 0..={MAX_LEVEL}"),
        ));
    }
    let mut surfaces = Vec::new();
    for name in &args.surfaces {
        let surface = surface_from_name(name.trim()).ok_or_else(|| {
            argument(
                "--surfaces",
                name,
                "smooth, nominal-rocks or flat-rocks (comma-separated)",
            )
        })?;
        if surfaces.contains(&surface) {
            return Err(argument("--surfaces", name, "each surface model once"));
        }
        surfaces.push(surface);
    }
    surfaces.sort_by_key(|s| SURFACE_MODELS.iter().position(|m| m == s));
    Ok(GammaMapConfig {
        latitude_deg: check_flag("--latitude-deg", args.latitude_deg, ranges::LATITUDE_DEG)?,
        longitude_deg: check_flag("--longitude-deg", args.longitude_deg, ranges::ANGLE_DEG)?,
        azimuth_deg: check_flag("--azimuth-deg", args.azimuth_deg, ranges::ANGLE_DEG)?,
        speeds_cm_s,
        impact_angles_deg,
        level: args.level,
        window_h: check_flag("--hours", args.hours, ranges::DURATION_H)?,
        early_time_h: args
            .early_time_h
            .map(|h| check_flag("--early-time-h", h, ranges::DURATION_H))
            .transpose()?,
        surfaces,
        seed: args.seed,
    })
}

/// The check cells from `--check-cells`, each on the grid.
fn check_cells(args: &GammaMapArgs, config: &GammaMapConfig) -> Result<Vec<(f64, f64)>, CliError> {
    if args.check_samples > MAX_CHECK_SAMPLES {
        return Err(argument(
            "--check-samples",
            args.check_samples,
            &format!("at most {MAX_CHECK_SAMPLES}"),
        ));
    }
    if args.check_samples == 0 {
        return Ok(Vec::new());
    }
    let mut cells = Vec::new();
    for text in &args.check_cells {
        let parsed = text.split_once(':').and_then(|(v, a)| {
            Some((v.trim().parse::<f64>().ok()?, a.trim().parse::<f64>().ok()?))
        });
        let Some((speed, angle)) = parsed else {
            return Err(argument(
                "--check-cells",
                text,
                "SPEED_CM_S:ANGLE_DEG pairs, comma-separated (e.g. 5:20,10:40)",
            ));
        };
        let on_grid = |axis: &[f64], v: f64| axis.iter().copied().find(|a| (a - v).abs() < 1e-9);
        let (Some(speed), Some(angle)) = (
            on_grid(&config.speeds_cm_s, speed),
            on_grid(&config.impact_angles_deg, angle),
        ) else {
            return Err(argument(
                "--check-cells",
                text,
                "a cell of the map's grid (its speed on the speed axis, its angle on the angle axis)",
            ));
        };
        if !cells.contains(&(speed, angle)) {
            cells.push((speed, angle));
        }
    }
    Ok(cells)
}

/// The command, as its results record it.
const COMMAND: &str = "ground gamma-map";

/// Run `ground gamma-map`.
pub fn run(args: GammaMapArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let scenario = args.scenario.load()?;
    let config = config_from_args(&args)?;
    let checks = check_cells(&args, &config)?;
    let threshold = check_flag("--threshold", args.threshold, ranges::GAMMA_THRESHOLD)?;
    let map = GammaMap::new(&scenario, config).map_err(map_error)?;
    if args.work_items {
        let cells = map.cells().len();
        println!(
            "{cells} cells ({} trajectories)",
            cells * map.nodes_per_cell()
        );
        return Ok(());
    }
    let pool = thread_pool(args.threads)?;
    let report = Report::begin(
        args.out.as_deref(),
        "gamma-map",
        Request::campaign(
            COMMAND,
            args.resume,
            args.force,
            &[
                ground_harness::analyses::gamma_map::CELLS_FILE,
                ground_harness::analyses::gamma_map::SPEC_FILE,
            ],
        ),
    )?;
    let mode = if args.resume {
        WriteMode::Resume
    } else {
        WriteMode::Fresh
    };
    let cell_count = map.cells().len();
    let (indices, shard_run) = match args.shard {
        Some(shard) => (
            shard.range_usize(cell_count),
            Some(ShardRun::start(
                &report,
                "gamma-map",
                shard,
                cell_count as u64,
                "cells",
            )?),
        ),
        None => (0..cell_count, None),
    };
    let bar = progress_bar(args.quiet, 0, "");
    bar.set_message("cells");
    let on_progress = |p: MapProgress| {
        if p.computed == 0 {
            bar.set_length((p.total - p.resumed) as u64);
            bar.reset();
        }
        bar.set_position(p.computed as u64);
    };
    let run =
        pool.install(|| map.run_incremental_range(report.root(), mode, indices, &on_progress));
    bar.finish_and_clear();
    let run = run.map_err(map_error)?;
    let map_time_s = started.elapsed().as_secs_f64();
    let computed = run.computed * map.nodes_per_cell();
    let cost_line = format!(
        "cost: {} cells, {} trajectories ({} cells = {} trajectories computed by this run, {} cells resumed from cells.csv); map wall time {:.1} s on {} thread(s) = {:.0} trajectories/s",
        run.cells.len(),
        run.cells.len() * map.nodes_per_cell(),
        run.computed,
        computed,
        run.resumed,
        map_time_s,
        pool.current_num_threads(),
        computed as f64 / map_time_s.max(1e-9)
    );
    let facts = || RunFacts {
        command: "gamma-map".into(),
        threads: pool.current_num_threads(),
        wall_time_s: started.elapsed().as_secs_f64(),
        resumed_items: run.resumed as u64,
        computed_items: run.computed as u64,
        merged_shards: Vec::new(),
    };
    if let Some(shard_run) = shard_run {
        if run.cells.is_empty() {
            // A shard with no cells (more shards than cells): its files all
            // the same, so that the merge can check it like any other.
            for (name, text) in [
                (
                    ground_harness::analyses::gamma_map::CELLS_FILE,
                    map.cells_file_text(&[]),
                ),
                (
                    ground_harness::analyses::gamma_map::SPEC_FILE,
                    map.spec_file_text(),
                ),
            ] {
                let path = report.path(name);
                std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })?;
            }
        }
        facts().write(report.root())?;
        println!("{cost_line}");
        return shard_run.finish(report);
    }
    pool.install(|| derive(&args, &map, &checks, threshold, report, &run.cells, &facts))?;
    println!("{cost_line}");
    Ok(())
}

/// `ground merge` of the shards of a `ground gamma-map` run (`args`, as the
/// shards recorded them): checks that each shard holds its cells of this
/// very map, writes `cells.csv` and `spec.json` as a single run does, then
/// runs the Monte Carlo checks and writes everything derived from the map.
pub fn merge(args: &GammaMapArgs, shards: &[(PathBuf, ShardRecord)]) -> Result<(), CliError> {
    let started = Instant::now();
    let scenario = args.scenario.load()?;
    let config = config_from_args(args)?;
    let checks = check_cells(args, &config)?;
    let threshold = check_flag("--threshold", args.threshold, ranges::GAMMA_THRESHOLD)?;
    let map = GammaMap::new(&scenario, config).map_err(map_error)?;
    let pool = thread_pool(args.threads)?;
    let spec_text = map.spec_file_text();
    let every_cell = map.cells();
    let mut cells = Vec::with_capacity(every_cell.len());
    for (directory, record) in shards {
        check_shard_spec(
            directory,
            ground_harness::analyses::gamma_map::SPEC_FILE,
            &spec_text,
            record,
        )?;
        let cells_path = directory.join(ground_harness::analyses::gamma_map::CELLS_FILE);
        let found = map.read_cells_file(&cells_path).map_err(map_error)?;
        let range = record.shard.range_usize(every_cell.len());
        let expected = every_cell.get(range.clone()).unwrap_or(&[]);
        let keys: Vec<_> = found
            .iter()
            .filter_map(|c| map.key_of(c.surface, c.speed_cm_s, c.impact_angle_deg))
            .collect();
        check_shard_items(directory, record, &keys, expected, true)?;
        cells.extend(found);
    }
    let report = Report::begin(
        args.out.as_deref(),
        "gamma-map",
        Request::campaign(COMMAND, false, args.force, &[]),
    )?;
    let write = |name: &str, text: &str| {
        let path = report.path(name);
        std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })
    };
    write(
        ground_harness::analyses::gamma_map::CELLS_FILE,
        &map.cells_file_text(&cells),
    )?;
    write(ground_harness::analyses::gamma_map::SPEC_FILE, &spec_text)?;
    let facts = || RunFacts::merged("gamma-map", started, cells.len(), shards);
    pool.install(|| derive(args, &map, &checks, threshold, report, &cells, &facts))?;
    println!("merged {} shards: {} cells", shards.len(), cells.len());
    Ok(())
}

/// Everything a map run derives from its cells (in [`GammaMap::cells`]
/// order), on the current pool: the Monte Carlo checks at `checks`, the
/// settle boundaries and their table images, the figures and the summary;
/// `run.json` from `facts` last, before the directory is put in place.
fn derive(
    args: &GammaMapArgs,
    map: &GammaMap,
    checks: &[(f64, f64)],
    threshold: f64,
    mut report: Report,
    cells: &[CellResult],
    facts: &dyn Fn() -> RunFacts,
) -> Result<(), CliError> {
    report.register(ground_harness::analyses::gamma_map::CELLS_FILE);
    report.register(ground_harness::analyses::gamma_map::SPEC_FILE);
    let check_started = Instant::now();
    let jobs: Vec<(SurfaceModel, f64, f64)> = map
        .config()
        .surfaces
        .iter()
        .flat_map(|s| checks.iter().map(move |(v, a)| (*s, *v, *a)))
        .collect();
    let check_bar = progress_bar(args.quiet, 0, "");
    check_bar.set_message("Monte Carlo check cells");
    check_bar.set_length(jobs.len() as u64);
    let results: Result<Vec<CellCheck>, GammaMapError> = jobs
        .par_iter()
        .map(|&(surface, speed, angle)| {
            let check = map.monte_carlo(surface, speed, angle, args.check_samples);
            check_bar.inc(1);
            check
        })
        .collect();
    check_bar.finish_and_clear();
    let checks = results.map_err(map_error)?;
    let check_time_s = check_started.elapsed().as_secs_f64();

    let boundaries: Vec<SettleBoundary> = map
        .config()
        .surfaces
        .iter()
        .map(|s| map.settle_boundary(*s, cells, threshold))
        .collect::<Result<_, _>>()
        .map_err(map_error)?;
    write_checks(&mut report, map, cells, &checks)?;
    let digests = write_boundaries(&mut report, map, &boundaries, threshold, args.table_version)?;
    plot_maps(&mut report, map, cells, &boundaries, &checks, threshold)?;
    plot_relation(&mut report, cells, &checks, threshold)?;
    plot_check_positions(&mut report, map, &checks)?;
    let results = Results {
        cells,
        checks: &checks,
        boundaries: &boundaries,
        digests: &digests,
    };
    let summary = summary(map, &results, threshold, &report);
    facts().write(report.root())?;
    report.finish(&summary)?;
    println!("Monte Carlo checks: wall time {check_time_s:.1} s");
    Ok(())
}

/// The map cell of a check.
fn cell_of<'a>(cells: &'a [CellResult], check: &CellCheck) -> Option<&'a CellResult> {
    cells.iter().find(|c| {
        c.surface == check.surface
            && c.speed_cm_s == check.speed_cm_s
            && c.impact_angle_deg == check.impact_angle_deg
    })
}

fn write_checks(
    report: &mut Report,
    map: &GammaMap,
    cells: &[CellResult],
    checks: &[CellCheck],
) -> Result<(), CliError> {
    if checks.is_empty() {
        return Ok(());
    }
    let mut header = vec![
        "surface".to_string(),
        "speed_cm_s".into(),
        "impact_angle_deg".into(),
        "samples".into(),
        "mc_settle_fraction".into(),
        "mc_settle_fraction_sigma".into(),
        "mc_position_scatter_m".into(),
        "gamma_full".into(),
        "gamma_position".into(),
        "node_settle_fraction".into(),
    ];
    header.extend(
        OutcomeKind::ALL
            .iter()
            .map(|k| format!("mc_{}", k.as_str())),
    );
    let rows: Vec<Vec<String>> = checks
        .iter()
        .map(|check| {
            let cell = cell_of(cells, check);
            let mut row = vec![
                surface_name(check.surface).to_string(),
                format!("{}", check.speed_cm_s),
                format!("{}", check.impact_angle_deg),
                check.outcomes.total().to_string(),
                format!("{:.6}", check.settle_fraction()),
                format!("{:.6}", check.settle_fraction_sigma()),
                format!("{:.6e}", check.position_scatter_m()),
                cell.map_or(String::new(), |c| format!("{:.6e}", c.gamma.full)),
                cell.map_or(String::new(), |c| format!("{:.6e}", c.gamma.position)),
                cell.map_or(String::new(), |c| format!("{:.6}", c.settle_fraction())),
            ];
            row.extend(
                OutcomeKind::ALL
                    .iter()
                    .map(|k| check.outcomes.get(*k).to_string()),
            );
            row
        })
        .collect();
    report.csv("checks.csv", &header, rows)?;
    let positions = checks.iter().flat_map(|check| {
        check
            .final_positions_m
            .iter()
            .zip(&check.final_outcomes)
            .enumerate()
            .map(move |(index, (p, kind))| {
                vec![
                    surface_name(check.surface).to_string(),
                    format!("{}", check.speed_cm_s),
                    format!("{}", check.impact_angle_deg),
                    index.to_string(),
                    kind.as_str().to_string(),
                    format!("{:.4}", p[0]),
                    format!("{:.4}", p[1]),
                    format!("{:.4}", p[2]),
                ]
            })
    });
    report.csv(
        "check_final_positions.csv",
        [
            "surface",
            "speed_cm_s",
            "impact_angle_deg",
            "sample",
            "outcome",
            "x_m",
            "y_m",
            "z_m",
        ],
        positions,
    )?;
    let _ = map;
    Ok(())
}

/// The file of a surface model's settle-boundary table image.
fn boundary_image_name(surface: SurfaceModel) -> String {
    format!("settle_boundary_{}.bin", surface_name(surface))
}

fn write_boundaries(
    report: &mut Report,
    map: &GammaMap,
    boundaries: &[SettleBoundary],
    threshold: f64,
    table_version: u32,
) -> Result<Vec<(SurfaceModel, String)>, CliError> {
    let mut digests = Vec::new();
    let angles = &map.config().impact_angles_deg;
    let mut rows = Vec::new();
    for boundary in boundaries {
        for (k, angle) in angles.iter().enumerate() {
            let v_max = boundary.v_max_cm_s.get(k).copied().flatten();
            let fitted = boundary.fitted.as_ref().and_then(|f| {
                let (lo, hi) = (
                    f64::from(f.table.impact_angle_lo_deg),
                    f64::from(f.table.impact_angle_hi_deg),
                );
                (lo..=hi)
                    .contains(angle)
                    .then(|| f.evaluate_m_s(*angle) * 100.0)
            });
            rows.push(vec![
                surface_name(boundary.surface).to_string(),
                format!("{angle}"),
                v_max.map_or(String::new(), |v| format!("{v}")),
                fitted.map_or(String::new(), |v| format!("{v:.6}")),
            ]);
        }
        if let Some(fitted) = &boundary.fitted {
            let settings = serde_json::json!({
                "gamma_map": map.spec_document(),
                "threshold": threshold,
                "surface": surface_name(boundary.surface),
            });
            let provenance = provenance(
                "ground gamma-map",
                boundary.surface.id(),
                table_version,
                &settings,
            );
            let mut image = vec![0u8; tables::capacity::MAX_IMAGE_LEN];
            let length = tables::encode(&provenance.meta, &fitted.table, &mut image)
                .map_err(|e| CliError::Other(format!("settle boundary table: {e}")))?;
            image.truncate(length);
            let name = boundary_image_name(boundary.surface);
            let path = report.path(&name);
            std::fs::write(&path, &image).map_err(|source| CliError::Io { path, source })?;
            report.register(&name);
            let record =
                ground_harness::table_directory::provenance_path(std::path::Path::new(&name));
            report.text(&record.to_string_lossy(), &provenance.record_text)?;
            digests.push((boundary.surface, hex(&provenance.meta.provenance_digest)));
        }
    }
    report.csv(
        "settle_boundary.csv",
        [
            "surface",
            "impact_angle_deg",
            "v_max_cm_s",
            "fitted_v_max_cm_s",
        ],
        rows,
    )?;
    Ok(digests)
}

/// Cell values of one surface model as a grid for a heat map: rows over
/// angles, columns over speeds.
fn grid_of(
    map: &GammaMap,
    cells: &[CellResult],
    surface: SurfaceModel,
    value: impl Fn(&CellResult) -> f64,
) -> Vec<Vec<Option<f64>>> {
    let config = map.config();
    config
        .impact_angles_deg
        .iter()
        .map(|angle| {
            config
                .speeds_cm_s
                .iter()
                .map(|speed| {
                    cells
                        .iter()
                        .find(|c| {
                            c.surface == surface
                                && c.impact_angle_deg == *angle
                                && c.speed_cm_s == *speed
                        })
                        .map(&value)
                })
                .collect()
        })
        .collect()
}

/// γ̃ is drawn on a log scale; values below this are drawn at it.
const GAMMA_FLOOR: f64 = 1e-6;

fn plot_maps(
    report: &mut Report,
    map: &GammaMap,
    cells: &[CellResult],
    boundaries: &[SettleBoundary],
    checks: &[CellCheck],
    threshold: f64,
) -> Result<(), CliError> {
    let config = map.config();
    for (surface, boundary) in config.surfaces.iter().zip(boundaries) {
        type Value = fn(&CellResult) -> Option<f64>;
        let mut figures: Vec<(&str, &str, Value, f64)> = vec![
            ("", "full state", |c| Some(c.gamma.full), config.window_h),
            (
                "_position",
                "position",
                |c| Some(c.gamma.position),
                config.window_h,
            ),
        ];
        if let Some(early_h) = config.early_time_h {
            figures.push((
                "_early",
                "full state",
                |c| c.gamma_early.map(|g| g.full),
                early_h,
            ));
        }
        for (suffix, label, value, at_h) in figures {
            let values = grid_of(map, cells, *surface, |c| {
                value(c).unwrap_or(0.0).max(GAMMA_FLOOR)
            });
            let mut curves = Vec::new();
            if suffix.is_empty() {
                let points: Vec<(f64, f64)> = config
                    .impact_angles_deg
                    .iter()
                    .zip(&boundary.v_max_cm_s)
                    .filter_map(|(a, v)| v.map(|v| (*a, v)))
                    .collect();
                if !points.is_empty() {
                    curves.push(Curve {
                        label: "v_max per angle".into(),
                        points,
                    });
                }
                if let Some(fitted) = &boundary.fitted {
                    let (lo, hi) = (
                        f64::from(fitted.table.impact_angle_lo_deg),
                        f64::from(fitted.table.impact_angle_hi_deg),
                    );
                    curves.push(Curve {
                        label: format!("settle boundary (degree {})", fitted.degree),
                        points: (0..=200)
                            .map(|k| {
                                let a = lo + (hi - lo) * f64::from(k) / 200.0;
                                (a, fitted.evaluate_m_s(a) * 100.0)
                            })
                            .collect(),
                    });
                }
            }
            let markers: Vec<MapMarker> = checks
                .iter()
                .filter(|c| c.surface == *surface)
                .map(|c| MapMarker {
                    x: c.impact_angle_deg,
                    y: c.speed_cm_s,
                    label: format!("MC {:.0}%", 100.0 * c.settle_fraction()),
                })
                .collect();
            let name = format!("gamma_{}{suffix}.png", surface_name(*surface));
            let title = format!(
                "gamma~ ({label}) at {} h, {}: touchdown at ({}°, {}°), azimuth {}°",
                at_h,
                surface_name(*surface),
                config.latitude_deg,
                config.longitude_deg,
                config.azimuth_deg
            );
            let heat = HeatMap {
                x: config.impact_angles_deg.clone(),
                y: config.speeds_cm_s.clone(),
                values: transpose(&values),
            };
            let options = HeatMapOptions {
                scale: ColourScale::Log,
                colour_label: "gamma~".into(),
                contour: suffix.is_empty().then_some(threshold),
                curves,
                markers,
                points: Vec::new(),
            };
            report.figure(&name, |path| {
                heat_map(
                    &Figure::new(path, title),
                    "impact angle (deg)",
                    "touchdown speed (cm/s)",
                    &heat,
                    &options,
                )
            })?;
        }
    }
    Ok(())
}

/// Rows over angles, columns over speeds → rows over speeds (y), columns
/// over angles (x).
fn transpose(values: &[Vec<Option<f64>>]) -> Vec<Vec<Option<f64>>> {
    let columns = values.first().map_or(0, Vec::len);
    (0..columns)
        .map(|j| values.iter().map(|row| row[j]).collect())
        .collect()
}

fn plot_relation(
    report: &mut Report,
    cells: &[CellResult],
    checks: &[CellCheck],
    threshold: f64,
) -> Result<(), CliError> {
    if checks.is_empty() {
        return Ok(());
    }
    let mut series = Vec::new();
    for (index, surface) in SURFACE_MODELS.iter().enumerate() {
        for nominal_settled in [true, false] {
            let points: Vec<(f64, f64, f64)> = checks
                .iter()
                .filter(|c| c.surface == *surface)
                .filter_map(|c| {
                    let cell = cell_of(cells, c)?;
                    ((cell.nominal_outcome == OutcomeKind::Settled) == nominal_settled).then(|| {
                        (
                            cell.gamma.full.max(GAMMA_FLOOR),
                            c.settle_fraction(),
                            c.settle_fraction_sigma(),
                        )
                    })
                })
                .collect();
            if !points.is_empty() {
                series.push(ErrorBarSeries {
                    label: if nominal_settled {
                        surface_name(*surface).to_string()
                    } else {
                        format!("{}, nominal trajectory not settled", surface_name(*surface))
                    },
                    points,
                    hollow: !nominal_settled,
                    colour_index: index,
                });
            }
        }
    }
    report.figure("gamma_settle_relation.png", |path| {
        error_bar_plot(
            &Figure::new(
                path,
                "Monte Carlo settle fraction against gamma~ (full state, end of window)",
            ),
            "gamma~",
            "settled fraction of the Monte Carlo samples (±1σ binomial)",
            &series,
            Some((threshold, format!("threshold {threshold}"))),
        )
    })?;
    Ok(())
}

fn plot_check_positions(
    report: &mut Report,
    map: &GammaMap,
    checks: &[CellCheck],
) -> Result<(), CliError> {
    if checks.is_empty() {
        return Ok(());
    }
    let outline = EllipseOutline::body("Dimorphos", [0.0; 3], map.dimorphos_semi_axes_m(), 0.0);
    for surface in &map.config().surfaces {
        let series: Vec<PointSeries> = checks
            .iter()
            .filter(|c| c.surface == *surface)
            .enumerate()
            .map(|(index, check)| PointSeries {
                colour_index: index,
                label: format!(
                    "{} cm/s, {}°: {:.0}% settled",
                    check.speed_cm_s,
                    check.impact_angle_deg,
                    100.0 * check.settle_fraction()
                ),
                points_m: check.final_positions_m.clone(),
            })
            .collect();
        let name = format!("check_final_positions_{}.png", surface_name(*surface));
        let title = format!(
            "Final positions of the Monte Carlo checks, {} (Dimorphos frame, m)",
            surface_name(*surface)
        );
        report.figure(&name, |path| {
            scatter_projections_series(
                &Figure::new(path, title),
                &series,
                &[],
                std::slice::from_ref(&outline),
            )
        })?;
    }
    Ok(())
}

/// What the summary reports.
struct Results<'a> {
    cells: &'a [CellResult],
    checks: &'a [CellCheck],
    boundaries: &'a [SettleBoundary],
    digests: &'a [(SurfaceModel, String)],
}

fn summary(map: &GammaMap, results: &Results<'_>, threshold: f64, report: &Report) -> String {
    let Results {
        cells,
        checks,
        boundaries,
        digests,
    } = *results;
    let config = map.config();
    let mut md = Markdown::new();
    md.title("ground gamma-map");
    let inputs: Vec<String> = map
        .inputs()
        .iter()
        .map(|i| format!("{} ∈ [{}, {}]", i.name, i.lo, i.hi))
        .collect();
    md.bullet(format!("scenario: {}", map.scenario_name()));
    md.bullet(format!(
        "site: latitude {}°, longitude {}°; azimuth {}° (the tangential velocity points along the projection of the synodic −x axis, towards Didymos, turned {}° counter-clockwise about the outward normal; at the crater, 0° means a touchdown moving towards Didymos' side of Dimorphos)",
        config.latitude_deg, config.longitude_deg, config.azimuth_deg, config.azimuth_deg
    ));
    md.bullet(format!(
        "grid: {} speeds {}–{} cm/s × {} impact angles {}–{}°; {} surface model(s)",
        config.speeds_cm_s.len(),
        config.speeds_cm_s.first().copied().unwrap_or(0.0),
        config.speeds_cm_s.last().copied().unwrap_or(0.0),
        config.impact_angles_deg.len(),
        config.impact_angles_deg.first().copied().unwrap_or(0.0),
        config.impact_angles_deg.last().copied().unwrap_or(0.0),
        config.surfaces.len()
    ));
    md.bullet(format!(
        "NCI per cell: level {} sparse grid over ξ = ({}), {} nodes, each a {} h propagation from touchdown with all bounces; {}",
        config.level,
        inputs.join(", "),
        map.nodes_per_cell(),
        config.window_h,
        map.gravity().describe()
    ));
    let contact = map.contact();
    md.bullet(format!(
        "contact: Coulomb friction μ = {}, settling below {} mm/s on the {} speed",
        contact.friction_coefficient,
        contact.settle_speed_m_s * 1e3,
        match contact.settle_criterion {
            ground_harness::contact::SettleCriterion::FullSpeed => "full",
            ground_harness::contact::SettleCriterion::NormalSpeed => "normal",
        }
    ));
    md.bullet(format!(
        "cost: {} cells, {} trajectories (wall time and threads of the run: run.json)",
        cells.len(),
        cells.len() * map.nodes_per_cell(),
    ));
    md.bullet(format!(
        "γ̃ threshold for \"settles\": {threshold} (full state, end of the window), i.e. a spread √λ_max of {:.1} m of the uncertain set at rest (t^γ̃ − 1 in units of L, t = {} h in time units); a cell counts as settling when its γ̃ is below it and its nominal trajectory settled on Dimorphos (γ̃ measures compactness, not where the set ends: a set that crashes on Didymos together is compact too). The default 0.03 keeps that spread below Dimorphos' mean radius (76 m): the set comes to rest together near its touchdown; the Monte Carlo checks below show how the settle fraction falls above it (docs/decisions.md).",
        map.spread_at_gamma_m(threshold),
        config.window_h
    ));

    md.heading("Where γ̃ is low");
    for surface in &config.surfaces {
        let of: Vec<&CellResult> = cells.iter().filter(|c| c.surface == *surface).collect();
        let below = of.iter().filter(|c| c.gamma.full < threshold).count();
        let settling = of
            .iter()
            .filter(|c| c.counts_as_settling(threshold))
            .count();
        let all_settled = of.iter().filter(|c| c.settle_fraction() == 1.0).count();
        let min = of
            .iter()
            .map(|c| c.gamma.full)
            .fold(f64::INFINITY, f64::min);
        let max = of.iter().map(|c| c.gamma.full).fold(0.0, f64::max);
        md.bullet(format!(
            "{}: {} of {} cells below the threshold, {} of them counting as settling (nominal trajectory settled); {} cells with every node settled; γ̃ from {:.2e} to {:.2e}",
            surface_name(*surface),
            below,
            of.len(),
            settling,
            all_settled,
            min,
            max
        ));
    }
    if !checks.is_empty() {
        md.heading("γ̃ against Monte Carlo");
        md.line(format!(
            "Each check cell: {} plain Monte Carlo samples of the same ξ (uniform), rocks drawn per sample. The settled fraction p̂ has the binomial 1σ √(p̂(1−p̂)/N); the scatter is the RMS distance of the final positions from their mean. Figure: gamma_settle_relation.png.",
            checks.first().map_or(0, |c| c.outcomes.total())
        ));
        let mut table = Table::new(&[
            ("surface", Align::Left),
            ("|v| (cm/s)", Align::Right),
            ("θ (deg)", Align::Right),
            ("γ̃ full", Align::Right),
            ("γ̃ position", Align::Right),
            ("nodes settled", Align::Right),
            ("MC settled", Align::Right),
            ("MC scatter (m)", Align::Right),
            ("counts as settling", Align::Left),
        ]);
        for check in checks {
            let cell = cell_of(cells, check);
            table.row([
                surface_name(check.surface).to_string(),
                format!("{}", check.speed_cm_s),
                format!("{}", check.impact_angle_deg),
                cell.map_or("–".into(), |c| format!("{:.2e}", c.gamma.full)),
                cell.map_or("–".into(), |c| format!("{:.2e}", c.gamma.position)),
                cell.map_or("–".into(), |c| {
                    format!("{:.0}%", 100.0 * c.settle_fraction())
                }),
                format!(
                    "{:.1}% ± {:.1}%",
                    100.0 * check.settle_fraction(),
                    100.0 * check.settle_fraction_sigma()
                ),
                format!("{:.1}", check.position_scatter_m()),
                cell.map_or("–".into(), |c| {
                    if c.counts_as_settling(threshold) {
                        "yes"
                    } else {
                        "no"
                    }
                    .into()
                }),
            ]);
        }
        md.table(&table);
        let below: Vec<&CellCheck> = checks
            .iter()
            .filter(|c| cell_of(cells, c).is_some_and(|m| m.counts_as_settling(threshold)))
            .collect();
        let above: Vec<&CellCheck> = checks
            .iter()
            .filter(|c| cell_of(cells, c).is_some_and(|m| !m.counts_as_settling(threshold)))
            .collect();
        let worst_below = below
            .iter()
            .map(|c| c.settle_fraction())
            .fold(1.0, f64::min);
        let best_above = above
            .iter()
            .map(|c| c.settle_fraction())
            .fold(0.0, f64::max);
        md.line(format!(
            "Over these cells: of those that count as settling the lowest Monte Carlo settle fraction is {:.1}% ({} cells); of the others the highest is {:.1}% ({} cells).",
            100.0 * worst_below,
            below.len(),
            100.0 * best_above,
            above.len()
        ));
    }
    md.heading("Settle boundary v_max(θ)");
    md.line("At each angle, v_max is the largest speed with it and every lower speed of the column counting as settling (γ̃ below the threshold and the nominal trajectory settled). The series is the SettleBoundary flight table (ids: 0 smooth, 1 nominal rocks, 2 flat rocks), fitted over the longest run of angles that have a v_max; its error bound covers the f32 series against the piecewise-linear boundary between grid angles.");
    let mut table = Table::new(&[
        ("surface", Align::Left),
        ("angles with v_max", Align::Right),
        ("v_max range (cm/s)", Align::Right),
        ("fit interval (deg)", Align::Right),
        ("degree", Align::Right),
        ("error bound (cm/s)", Align::Right),
        ("slope bound (cm/s/deg)", Align::Right),
        ("table image", Align::Left),
    ]);
    for boundary in boundaries {
        let values: Vec<f64> = boundary.v_max_cm_s.iter().flatten().copied().collect();
        let range = if values.is_empty() {
            "–".to_string()
        } else {
            format!(
                "{}–{}",
                values.iter().copied().fold(f64::INFINITY, f64::min),
                values.iter().copied().fold(0.0, f64::max)
            )
        };
        match &boundary.fitted {
            Some(f) => table.row([
                surface_name(boundary.surface).to_string(),
                values.len().to_string(),
                range,
                format!(
                    "{}–{}",
                    f.table.impact_angle_lo_deg, f.table.impact_angle_hi_deg
                ),
                f.degree.to_string(),
                format!("{:.4}", f64::from(f.table.error_bound_m_s) * 100.0),
                format!("{:.4}", f.slope_bound_m_s_per_deg * 100.0),
                format!(
                    "{} (provenance SHA-256 {}…)",
                    boundary_image_name(boundary.surface),
                    digests
                        .iter()
                        .find(|(s, _)| *s == boundary.surface)
                        .map_or("", |(_, d)| d.get(..16).unwrap_or(d))
                ),
            ]),
            None => table.row([
                surface_name(boundary.surface).to_string(),
                values.len().to_string(),
                range,
                "–".into(),
                "–".into(),
                "–".into(),
                "–".into(),
                "none (fewer than two consecutive angles settle)".into(),
            ]),
        };
    }
    md.table(&table);
    md.heading("Files");
    md.line(crate::report::list(
        report
            .files()
            .iter()
            .chain(["summary.md".to_string()].iter()),
    ));
    md.line(
        "cells.csv: one row per cell (γ̃ dimensionless, speed in cm/s, angle in deg, position spread √λ_max in m, node outcome counts). Heat maps gamma_<surface>.png: log colour scale of γ̃, the threshold contour, v_max per angle and the fitted boundary, the check cells with their Monte Carlo settle fraction.",
    );
    md.finish()
}
