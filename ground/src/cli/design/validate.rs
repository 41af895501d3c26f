//! `ground design validate`: the Monte Carlo validation of design files
//! (and the merge of its shards), its statistics, tables and figures.

use super::*;
use ground_harness::analyses::design::validate::STATISTICS;

/// One campaign of a validation: the design's index, the surface model,
/// the statistics and the samples.
type ValidationRun = (
    usize,
    tables::SurfaceModel,
    ValidationStatistics,
    Vec<ValidationSample>,
);

/// The `spec.json` of a validation: what decides its samples (the
/// scenario, each design file's SHA-256, the uncertainties, samples, seed).
fn validation_spec_text(
    scenario: &ground_harness::scenario::Scenario,
    designs: &[DesignFile],
    config: &ValidationConfig,
) -> Result<String, CliError> {
    let mut digests = Vec::new();
    for design in designs {
        let bytes = std::fs::read(&design.path).map_err(|source| CliError::Io {
            path: design.path.clone(),
            source,
        })?;
        digests.push(crate::provenance::hex(
            &<sha2::Sha256 as sha2::Digest>::digest(&bytes),
        ));
    }
    let spec = serde_json::json!({
        "format": "ground design validate, version 1",
        "designs": digests,
        "uncertainty": config.uncertainty,
        "samples": config.samples,
        "seed": config.seed,
        "scenario": scenario,
    });
    Ok(serde_json::to_string_pretty(&spec).unwrap_or_default() + "\n")
}

/// One line of a validation shard's `samples.jsonl`.
#[derive(serde::Serialize, serde::Deserialize)]
struct ValidationLine {
    design: usize,
    surface: u16,
    sample: ValidationSample,
}

pub(super) fn run_validate(args: ValidateArgs) -> Result<(), CliError> {
    validate_or_merge(&args, None)
}

/// `ground merge` of the shards of a `ground design validate` run.
pub fn merge_validate(
    args: &ValidateArgs,
    shards: &[(PathBuf, ground_harness::shard::ShardRecord)],
) -> Result<(), CliError> {
    validate_or_merge(args, Some(shards))
}

/// The validation of `args`, or (with `shards`) the merge of its shards.
fn validate_or_merge(
    args: &ValidateArgs,
    shards: Option<&[(PathBuf, ground_harness::shard::ShardRecord)]>,
) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    if !(1..=ranges::MAX_SAMPLES).contains(&args.samples) {
        return Err(argument(
            "--samples",
            args.samples,
            &format!(
                "1 to {} samples per design and surface model",
                ranges::MAX_SAMPLES
            ),
        ));
    }
    let designs: Vec<DesignFile> = args
        .designs
        .iter()
        .map(|p| read_design("--designs", p))
        .collect::<Result<_, _>>()?;
    let total = designs.len() as u64 * SURFACE_MODELS.len() as u64 * args.samples;
    if args.work_items {
        println!("{total} samples");
        return Ok(());
    }
    let map = args
        .map
        .as_deref()
        .map(|directory| {
            MapDirectory::read(directory)
                .map_err(|e| CliError::Argument(format!("--map {}: {e}", directory.display())))
        })
        .transpose()?;
    let config = ValidationConfig {
        uncertainty: args.uncertainty.model()?,
        samples: args.samples,
        seed: args.seed,
    };
    let spec_text = validation_spec_text(&scenario, &designs, &config)?;
    let pool = thread_pool(args.threads)?;
    let request = match shards {
        Some(_) => Request::campaign("ground design validate", false, args.force, &[]),
        None => Request::replaceable("ground design validate", args.force),
    };
    let report = Report::begin(args.out.as_deref(), "design-validate", request)?;
    let shard_run = args
        .shard
        .map(|shard| {
            crate::cli::shard::ShardRun::start(&report, "design validate", shard, total, "samples")
        })
        .transpose()?;
    let range = args.shard.map_or(0..total, |shard| shard.range(total));
    let merged = match shards {
        Some(shards) => {
            let merged = read_shard_lines(shards, &spec_text, args.samples)?;
            let path = report.path("spec.json");
            std::fs::write(&path, &spec_text).map_err(|source| CliError::Io { path, source })?;
            merged
        }
        None => Vec::new(),
    };
    let mut results: Vec<ValidationRun> = Vec::new();
    let mut shard_lines = String::new();
    let mut first_problem = None;
    let started = Instant::now();
    for (index, design) in designs.iter().enumerate() {
        let problem = problem_of(design, &scenario)?;
        let validation = Validation::new(&problem, &scenario).map_err(design_error)?;
        if first_problem.is_none() {
            first_problem = Some(problem.clone());
        }
        for (surface_index, surface) in SURFACE_MODELS.into_iter().enumerate() {
            let base = (index * SURFACE_MODELS.len() + surface_index) as u64 * config.samples;
            let samples = if shards.is_some() {
                merged
                    .iter()
                    .filter(|l| l.design == index && l.surface == surface.id())
                    .map(|l| l.sample.clone())
                    .collect()
            } else {
                let start = range.start.clamp(base, base + config.samples) - base;
                let end = range.end.clamp(base, base + config.samples) - base;
                if start == end {
                    continue;
                }
                let bar = crate::cli::args::progress_bar(
                    args.quiet,
                    end - start,
                    format!("{} {}", design.kind, surface_name(surface)),
                );
                let samples = pool
                    .install(|| {
                        validation.run_range(
                            &design.decision,
                            &config,
                            surface,
                            start..end,
                            &|| bar.inc(1),
                        )
                    })
                    .map_err(design_error)?;
                bar.finish_and_clear();
                samples
            };
            if shard_run.is_some() {
                for sample in &samples {
                    let line = ValidationLine {
                        design: index,
                        surface: surface.id(),
                        sample: sample.clone(),
                    };
                    shard_lines.push_str(&serde_json::to_string(&line).unwrap_or_default());
                    shard_lines.push('\n');
                }
                continue;
            }
            let stats = statistics(&problem, &samples);
            results.push((index, surface, stats, samples));
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    if let Some(shard_run) = shard_run {
        for (name, text) in [("samples.jsonl", &shard_lines), ("spec.json", &spec_text)] {
            let path = report.path(name);
            std::fs::write(&path, text).map_err(|source| CliError::Io { path, source })?;
        }
        println!("validation: {:.1} s", wall_time_s);
        return shard_run.finish(report);
    }
    match shards {
        None => {
            let path = report.path("spec.json");
            std::fs::write(&path, &spec_text).map_err(|source| CliError::Io { path, source })?;
            println!("validation: {:.1} s", wall_time_s);
        }
        Some(shards) => println!("merged {} shards: {} samples", shards.len(), merged.len()),
    }
    write_validation(
        report,
        &designs,
        &results,
        map.as_ref(),
        &config,
        first_problem.as_ref(),
    )
}

/// γ̃ is drawn on a log scale; values below this are drawn at it.
const GAMMA_FLOOR: f64 = 1e-6;

/// The first touchdowns (impact angle, speed) of every design on each
/// surface model the map has, drawn on that surface's γ̃ map with the
/// map's v_max per angle.
fn touchdowns_on_maps(
    report: &mut Report,
    map: &MapDirectory,
    designs: &[DesignFile],
    results: &[ValidationRun],
) -> Result<(), CliError> {
    let (Some(angle_lo), Some(angle_hi), Some(speed_lo), Some(speed_hi)) = (
        map.impact_angles_deg.first(),
        map.impact_angles_deg.last(),
        map.speeds_cm_s.first(),
        map.speeds_cm_s.last(),
    ) else {
        return Ok(());
    };
    for surface in &map.surfaces {
        let points: Vec<MapPoints> = results
            .iter()
            .filter(|r| r.1 == *surface)
            .map(|(index, _, _, samples)| {
                let points: Vec<(f64, f64)> = samples
                    .iter()
                    .filter_map(|s| {
                        s.first_touchdown
                            .map(|t| (t.impact_angle_deg, t.speed_cm_s))
                    })
                    .collect();
                let inside = points
                    .iter()
                    .filter(|(a, v)| {
                        (*angle_lo..=*angle_hi).contains(a) && (*speed_lo..=*speed_hi).contains(v)
                    })
                    .count();
                MapPoints {
                    label: format!(
                        "{}: {inside} of {} touchdowns in the map",
                        designs[*index].kind,
                        points.len()
                    ),
                    points,
                    colour_index: *index,
                }
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let boundary: Vec<(f64, f64)> = map
            .boundary
            .iter()
            .filter(|p| p.surface == *surface)
            .filter_map(|p| p.v_max_cm_s.map(|v| (p.impact_angle_deg, v)))
            .collect();
        let heat = HeatMap {
            x: map.impact_angles_deg.clone(),
            y: map.speeds_cm_s.clone(),
            values: map
                .gamma_grid(*surface)
                .into_iter()
                .map(|row| {
                    row.into_iter()
                        .map(|v| v.map(|g| g.max(GAMMA_FLOOR)))
                        .collect()
                })
                .collect(),
        };
        let options = HeatMapOptions {
            scale: ColourScale::Log,
            colour_label: "gamma~".into(),
            contour: None,
            curves: if boundary.is_empty() {
                Vec::new()
            } else {
                vec![Curve {
                    label: "v_max per angle".into(),
                    points: boundary,
                }]
            },
            markers: Vec::new(),
            points,
        };
        let name = format!("gamma_touchdowns_{}.png", surface_name(*surface));
        let title = format!(
            "first touchdowns on the gamma~ map, {} (map site ({}°, {}°))",
            surface_name(*surface),
            map.latitude_deg,
            map.longitude_deg
        );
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
    Ok(())
}

/// Sample mean and covariance (m, m²) of at least two points.
fn mean_and_covariance(points_m: &[[f64; 3]]) -> Option<([f64; 3], [[f64; 3]; 3])> {
    if points_m.len() < 2 {
        return None;
    }
    let n = points_m.len() as f64;
    let mut mean = [0.0; 3];
    for p in points_m {
        for k in 0..3 {
            mean[k] += p[k] / n;
        }
    }
    let mut covariance = [[0.0; 3]; 3];
    for p in points_m {
        for i in 0..3 {
            for j in 0..3 {
                covariance[i][j] += (p[i] - mean[i]) * (p[j] - mean[j]) / (n - 1.0);
            }
        }
    }
    Some((mean, covariance))
}

/// Figures of a validation: first touchdowns of every design on the
/// smooth surface in three projections about Dimorphos, and histograms
/// of touchdown speed and impact angle (counts on shared bins; the first
/// design as bars, the others as step curves).
fn validation_figures(
    report: &mut Report,
    designs: &[DesignFile],
    results: &[(
        usize,
        tables::SurfaceModel,
        ValidationStatistics,
        Vec<ValidationSample>,
    )],
    problem: &DesignProblem,
) -> Result<(), CliError> {
    let smooth: Vec<&(
        usize,
        tables::SurfaceModel,
        ValidationStatistics,
        Vec<ValidationSample>,
    )> = results
        .iter()
        .filter(|r| r.1 == tables::SurfaceModel::Smooth)
        .collect();
    let mut series: Vec<PointSeries> = smooth
        .iter()
        .map(|(index, _, stats, samples)| PointSeries {
            label: format!(
                "{} ({} of {} touched down)",
                designs[*index].kind, stats.touched_down.count, stats.samples
            ),
            points_m: samples
                .iter()
                .filter_map(|s| s.first_touchdown.map(|t| t.position_m))
                .collect(),
            colour_index: *index,
        })
        .collect();
    series.push(PointSeries {
        label: "target".into(),
        points_m: vec![problem.target_position_m()],
        colour_index: 3,
    });
    let units = problem.units();
    let axes = problem.propagator().dimorphos().surface().semi_axes();
    let dimorphos = EllipseOutline::body(
        "Dimorphos",
        [0.0; 3],
        axes.map(|a| units.length_to_m(a)),
        0.0,
    );
    // 3σ ellipsoid of each design's first touchdowns (sample mean and
    // covariance; its projections are the marginals' 3σ ellipses).
    let mut outlines = vec![dimorphos];
    for (points, (index, _, _, _)) in series.iter().zip(&smooth) {
        if let Some((mean, covariance)) = mean_and_covariance(&points.points_m) {
            outlines.push(EllipseOutline::confidence(
                format!("{} 3σ", designs[*index].kind),
                mean,
                covariance,
                3.0,
                *index,
            ));
        }
    }
    report.figure("landing_sites.png", |path| {
        scatter_projections_series(
            &Figure::new(
                path,
                "First touchdowns on the smooth surface, Dimorphos body frame (m)",
            )
            .with_size(1800, 640),
            &series,
            &[],
            &outlines,
        )
    })?;
    type Pick = fn(&Touchdown) -> f64;
    for (name, what, unit, pick) in [
        (
            "touchdown_speed.png",
            "touchdown speed",
            "cm/s",
            (|t: &Touchdown| t.speed_cm_s) as Pick,
        ),
        (
            "impact_angle.png",
            "impact angle",
            "deg",
            |t: &Touchdown| t.impact_angle_deg,
        ),
    ] {
        let values: Vec<Vec<f64>> = smooth
            .iter()
            .map(|(_, _, _, samples)| {
                samples
                    .iter()
                    .filter_map(|s| s.first_touchdown.as_ref().map(pick))
                    .collect()
            })
            .collect();
        let all: Vec<f64> = values.iter().flatten().copied().collect();
        let (Some(lo), Some(hi)) = (
            all.iter().copied().reduce(f64::min),
            all.iter().copied().reduce(f64::max),
        ) else {
            continue;
        };
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let bins = 40;
        let width = (hi - lo) / bins as f64;
        let edges: Vec<f64> = (0..=bins).map(|k| lo + width * k as f64).collect();
        let counts = |values: &[f64]| {
            let mut heights = vec![0.0; bins];
            for v in values {
                let k = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
                heights[k] += 1.0;
            }
            heights
        };
        let histogram = Histogram {
            bin_edges: edges.clone(),
            heights: counts(&values[0]),
            y_label: "first touchdowns per bin".into(),
            label: designs[smooth[0].0].kind.clone(),
        };
        let curves: Vec<Curve> = values
            .iter()
            .zip(&smooth)
            .skip(1)
            .map(|(v, (index, _, _, _))| {
                let heights = counts(v);
                let mut points = Vec::new();
                for (k, h) in heights.iter().enumerate() {
                    points.push((edges[k], *h));
                    points.push((edges[k + 1], *h));
                }
                Curve {
                    label: designs[*index].kind.clone(),
                    points,
                }
            })
            .collect();
        report.figure(name, |path| {
            histogram_with_curve(
                &Figure::new(
                    path,
                    format!("{what} at the first touchdown, smooth surface"),
                ),
                &format!("{what} ({unit})"),
                &histogram,
                &curves,
            )
        })?;
    }
    Ok(())
}

/// The lines of a validation's shards, each shard's spec and items
/// checked (`samples` per design and surface model).
fn read_shard_lines(
    shards: &[(PathBuf, ground_harness::shard::ShardRecord)],
    spec_text: &str,
    samples: u64,
) -> Result<Vec<ValidationLine>, CliError> {
    let mut merged: Vec<ValidationLine> = Vec::new();
    for (directory, record) in shards {
        crate::cli::shard::check_shard_spec(directory, "spec.json", spec_text, record)?;
        let lines: Vec<ValidationLine> =
            crate::cli::shard::read_json_lines(&directory.join("samples.jsonl"))?;
        let flat: Vec<u64> = lines
            .iter()
            .map(|line| {
                let surface = SURFACE_MODELS
                    .iter()
                    .position(|s| s.id() == line.surface)
                    .unwrap_or(usize::MAX) as u64;
                (line.design as u64 * SURFACE_MODELS.len() as u64 + surface) * samples
                    + line.sample.index
            })
            .collect();
        let expected: Vec<u64> = record.range().collect();
        crate::cli::shard::check_shard_items(directory, record, &flat, &expected, false)?;
        merged.extend(lines);
    }
    Ok(merged)
}

/// The files of a validation from its runs (one per design and surface
/// model): the summary (designs, landing statistics, the chain's
/// prediction against the Monte Carlo), `validation.json`,
/// `validation.csv` and the figures, then the directory put in place.
fn write_validation(
    mut report: Report,
    designs: &[DesignFile],
    results: &[ValidationRun],
    map: Option<&MapDirectory>,
    config: &ValidationConfig,
    first_problem: Option<&DesignProblem>,
) -> Result<(), CliError> {
    let label = |index: usize| {
        format!(
            "{} ({})",
            designs[index].kind,
            designs[index].path.display()
        )
    };
    let mut md = Markdown::new();
    md.title("Design validation by Monte Carlo");
    md.line(format!(
        "{} samples per design and surface model, true dynamics with bounces, friction and settling, restitution over the scenario's range; deployment position 3σ {} m per axis, Δv magnitude 3σ {} %, pointing 3σ {}° per axis (truncated at 3σ); seed {}.",
        config.samples,
        config.uncertainty.position_3sigma_m,
        config.uncertainty.magnitude_3sigma_percent,
        config.uncertainty.pointing_3sigma_deg,
        config.seed,
    ));
    md.heading("Designs");
    let mut columns = vec![("variable", Align::Left)];
    let names: Vec<String> = (0..designs.len()).map(label).collect();
    for name in &names {
        columns.push((name.as_str(), Align::Right));
    }
    let mut table = Table::new(&columns);
    for (row, (name, _)) in decision_values(&designs[0].decision).iter().enumerate() {
        let mut cells = vec![name.to_string()];
        cells.extend(
            designs
                .iter()
                .map(|d| format!("{:.4}", decision_values(&d.decision)[row].1)),
        );
        table.row(cells);
    }
    md.table(&table);
    md.heading("Landing statistics");
    let mut columns = vec![("design", Align::Left), ("surface", Align::Left)];
    columns.extend(
        STATISTICS
            .iter()
            .filter_map(|statistic| statistic.title.map(|t| (t, Align::Right))),
    );
    let mut table = Table::new(&columns);
    for (index, surface, stats, _) in results {
        let mut cells = vec![
            designs[*index].kind.clone(),
            surface_name(*surface).to_string(),
        ];
        cells.extend(
            STATISTICS
                .iter()
                .filter(|statistic| statistic.title.is_some())
                .map(|statistic| statistic.summary_cell(stats)),
        );
        table.row(cells);
    }
    md.table(&table);
    md.line("Touched down: a first touchdown on Dimorphos within the window (not escaped, not on Didymos, not in flight); settled: at rest on Dimorphos at the end. Fractions ± binomial 1σ. Latitude, longitude (circular), angle and speed at the first touchdown, mean ± 1σ; footprint: 3σ semi-axes of the first touchdowns in the target's tangent plane; mean miss: |mean touchdown − target|.");
    let predicted: Vec<&ValidationRun> = results
        .iter()
        .filter(|r| r.1 == tables::SurfaceModel::Smooth && designs[r.0].predicted.is_some())
        .collect();
    if !predicted.is_empty() {
        md.heading("The surrogate chain's prediction against the Monte Carlo (smooth surface)");
        md.line("The prediction is the design file's (first touchdown of the chain's Sobol' set, a miss counted at its closest approach, nominal dynamics, no restitution); the Monte Carlo counts first touchdowns only.");
        let mut table = Table::new(&[
            ("design", Align::Left),
            ("statistic", Align::Left),
            ("chain", Align::Right),
            ("Monte Carlo", Align::Right),
            ("error", Align::Right),
        ]);
        for (index, _, stats, _) in predicted {
            let Some(chain) = &designs[*index].predicted else {
                continue;
            };
            let rows = [
                (
                    "touchdown fraction",
                    chain.landed_fraction,
                    Some(stats.touched_down.fraction),
                ),
                (
                    "mean touchdown speed (cm/s)",
                    chain.speed_cm_s.0,
                    stats.speed_cm_s.map(|v| v.mean),
                ),
                (
                    "mean impact angle (deg)",
                    chain.impact_angle_deg.0,
                    stats.impact_angle_deg.map(|v| v.mean),
                ),
                (
                    "largest position σ per axis (m)",
                    chain.largest_position_sigma_m(),
                    stats
                        .position_sigma_m
                        .map(|s| s.iter().copied().fold(0.0, f64::max)),
                ),
            ];
            for (name, chain_value, mc) in rows {
                table.row([
                    designs[*index].kind.clone(),
                    name.to_string(),
                    format!("{chain_value:.4}"),
                    mc.map_or("–".into(), |v| format!("{v:.4}")),
                    mc.map_or("–".into(), |v| format!("{:+.4}", chain_value - v)),
                ]);
            }
        }
        md.table(&table);
    }
    let json: Vec<serde_json::Value> = results
        .iter()
        .map(|(index, surface, stats, _)| {
            serde_json::json!({
                "design": designs[*index].path.display().to_string(),
                "kind": designs[*index].kind,
                "decision": designs[*index].decision,
                "surface": surface_name(*surface),
                "statistics": stats,
            })
        })
        .collect();
    report.json("validation.json", &json)?;
    if let Some(problem) = first_problem {
        validation_figures(&mut report, designs, results, problem)?;
    }
    if let Some(map) = map {
        touchdowns_on_maps(&mut report, map, designs, results)?;
        md.line(format!(
            "gamma_touchdowns_<surface>.png: the first touchdowns (impact angle, speed) of every design drawn on the γ̃ map of {} (site ({}°, {}°), azimuth {}°; the touchdowns' own sites differ) with its settle boundary v_max per angle; touchdowns outside the map's grid are counted in the legend, not drawn.",
            map.directory.display(),
            map.latitude_deg,
            map.longitude_deg,
            map.azimuth_deg
        ));
    }
    let mut header = vec!["design", "surface"];
    header.extend(
        STATISTICS
            .iter()
            .flat_map(|statistic| statistic.csv.iter().copied()),
    );
    report.csv(
        "validation.csv",
        header,
        results.iter().map(|(index, surface, stats, _)| {
            let mut row = vec![
                designs[*index].kind.clone(),
                surface_name(*surface).to_string(),
            ];
            row.extend(
                STATISTICS
                    .iter()
                    .flat_map(|statistic| statistic.csv_values(stats)),
            );
            row
        }),
    )?;
    report.finish(&md.finish())
}
