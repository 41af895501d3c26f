//! `ground tables`: the flight tables of a design (`build`) and a reader of
//! any table image (`show`).
//!
//! `build` writes, per decision point, the surrogate and the limits, and
//! copies the three settle boundaries of a γ̃ map; every image has its
//! provenance record beside it (`<name>.prov.json`), whose SHA-256 is the
//! image header's digest, and `manifest.json` lists them with their sizes.

use super::CliError;
use super::args::{argument, check_flag, progress_bar, thread_pool};
use super::design::{design_error, problem_of, read_design};
use super::scenario::ScenarioArgs;
use crate::provenance::{hex, provenance};
use crate::report::{Align, Markdown, Report, Table};
use ground_harness::analyses::design::robust::UncertaintyModel;
use ground_harness::analyses::flight_tables::{
    ANGLE_OUTPUT, FlightModel, FlightSurrogate, FlightTableConfig, POSITION_OUTPUTS, SPEED_OUTPUT,
};
use ground_harness::analyses::gamma_map::{
    MapDirectory, SURFACE_MODELS, surface_from_name, surface_name,
};
use ground_harness::table_directory::check_provenance;
use ground_harness::valid_range::inputs as ranges;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tables::{DecisionPoint, LimitsTable, TableKind};

/// `ground tables` commands.
#[derive(Debug, clap::Subcommand)]
pub enum TablesCommand {
    /// Build the flight tables of a design file: one surrogate and one
    /// limits table per decision point, and the settle boundaries of a γ̃
    /// map, each with its provenance (manifest.json, summary.md).
    Build(Box<BuildArgs>),
    /// Print a table image: header, dimensions, boxes, bounds, and whether
    /// its provenance record matches the header's digest.
    Show(ShowArgs),
}

/// Arguments of `ground tables build`.
#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// Scenario (must be the design's).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The design file (`ground design point|robust`).
    #[arg(long)]
    pub design: PathBuf,
    /// A γ̃ map's directory (`ground gamma-map` over the three surface
    /// models): its settle boundaries become tables 0, 1, 2.
    #[arg(long)]
    pub map: PathBuf,
    /// Deployment position dispersion per synodic axis, 3σ (m; default
    /// the design file's uncertainty, else 100).
    #[arg(long, allow_negative_numbers = true)]
    pub position_3sigma_m: Option<f64>,
    /// Δv magnitude error of both manoeuvres, 3σ (%; default the design's,
    /// else 5).
    #[arg(long, allow_negative_numbers = true)]
    pub magnitude_3sigma_percent: Option<f64>,
    /// Δv pointing error per tilt axis, 3σ (deg; default the design's, else
    /// 3).
    #[arg(long, allow_negative_numbers = true)]
    pub pointing_3sigma_deg: Option<f64>,
    /// Sparse-grid level of both surrogates.
    #[arg(long, default_value_t = 2)]
    pub level: usize,
    /// Independent propagations that measure each surrogate's error.
    #[arg(long, default_value_t = 512)]
    pub bound_samples: usize,
    /// Factor on the largest measured error.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub bound_factor: f64,
    /// Relative margin of the navigated boxes over the dispersion and the
    /// 3σ navigation error.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub box_margin: f64,
    /// Sobol' samples of the deployment errors that size the braking box.
    #[arg(long, default_value_t = 1024)]
    pub box_samples: u32,
    /// Seed of the error-bound sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Surface model of the settle boundary the limits use.
    #[arg(long, default_value = "nominal-rocks")]
    pub surface: String,
    /// Allowed miss distance of the mean landing point (m; default the
    /// design's constraint).
    #[arg(long, allow_negative_numbers = true)]
    pub max_miss_m: Option<f64>,
    /// Largest mean touchdown speed (cm/s; default the design's).
    #[arg(long, allow_negative_numbers = true)]
    pub max_mean_speed_cm_s: Option<f64>,
    /// Largest mean impact angle (deg; default the design's). A design on
    /// its constraint gives NO-GO once the error margin is added: give the
    /// flight limits slack here.
    #[arg(long, allow_negative_numbers = true)]
    pub max_mean_impact_angle_deg: Option<f64>,
    /// Largest 3σ footprint of the conditioned landing distribution (m).
    #[arg(long, default_value_t = 200.0, allow_negative_numbers = true)]
    pub max_footprint_m: f64,
    /// Required settle probability.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub min_settle_probability: f64,
    /// Quasi-Monte Carlo samples of the settle probability on board.
    #[arg(long, default_value_t = 1024)]
    pub qmc_samples: u16,
    /// Version written into every table's header.
    #[arg(long, default_value_t = 1)]
    pub table_version: u32,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default tables/data/<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `ground tables show`.
#[derive(Debug, clap::Args)]
pub struct ShowArgs {
    /// The image.
    pub file: PathBuf,
}

/// Run a `ground tables` command.
pub fn run(command: TablesCommand) -> Result<(), CliError> {
    match command {
        TablesCommand::Build(args) => run_build(*args),
        TablesCommand::Show(args) => run_show(&args.file),
    }
}

pub use ground_harness::table_directory::{point_file_name as point_name, provenance_path};

fn io(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |source| CliError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A design-file number at one of `pointers`, or `default`.
fn design_number(document: &serde_json::Value, pointers: &[&str], default: f64) -> f64 {
    pointers
        .iter()
        .find_map(|p| document.pointer(p).and_then(serde_json::Value::as_f64))
        .unwrap_or(default)
}

fn run_build(args: BuildArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let scenario = args.scenario.load()?;
    let design = read_design("--design", &args.design)?;
    let problem = problem_of(&design, &scenario)?;
    let map = MapDirectory::read(&args.map)
        .map_err(|e| CliError::Argument(format!("--map {}: {e}", args.map.display())))?;
    let surface = surface_from_name(&args.surface).ok_or_else(|| {
        argument(
            "--surface",
            &args.surface,
            "smooth, nominal-rocks or flat-rocks",
        )
    })?;
    if !(1..=4).contains(&args.level) {
        return Err(argument("--level", args.level, "1 to 4"));
    }
    if !(16..=100_000).contains(&args.bound_samples) {
        return Err(argument(
            "--bound-samples",
            args.bound_samples,
            "16 to 100000",
        ));
    }
    check_flag("--bound-factor", args.bound_factor, ranges::FACTOR)?;
    check_flag("--box-margin", args.box_margin, ranges::FRACTION)?;
    if !(16..=1_000_000).contains(&args.box_samples) {
        return Err(argument("--box-samples", args.box_samples, "16 to 1000000"));
    }
    check_flag(
        "--max-footprint-m",
        args.max_footprint_m,
        ranges::LIMIT_DISTANCE_M,
    )?;
    check_flag(
        "--min-settle-probability",
        args.min_settle_probability,
        ranges::FRACTION,
    )?;
    if !(tables::capacity::MIN_QMC_SAMPLES..=tables::capacity::MAX_QMC_SAMPLES)
        .contains(&args.qmc_samples)
    {
        return Err(argument(
            "--qmc-samples",
            args.qmc_samples,
            &format!(
                "{} to {}",
                tables::capacity::MIN_QMC_SAMPLES,
                tables::capacity::MAX_QMC_SAMPLES
            ),
        ));
    }
    let mut uncertainty: UncertaintyModel = design.uncertainty;
    if let Some(v) = args.position_3sigma_m {
        uncertainty.position_3sigma_m =
            check_flag("--position-3sigma-m", v, ranges::POSITION_SIGMA_M)?;
    }
    if let Some(v) = args.magnitude_3sigma_percent {
        uncertainty.magnitude_3sigma_percent =
            check_flag("--magnitude-3sigma-percent", v, ranges::STOKES_PERCENT)?;
    }
    if let Some(v) = args.pointing_3sigma_deg {
        uncertainty.pointing_3sigma_deg =
            check_flag("--pointing-3sigma-deg", v, ranges::IMPACT_ANGLE_DEG)?;
    }
    let restitution = match scenario.surface.restitution.as_slice() {
        [lo, hi] => (*lo, *hi),
        [value] => (*value, *value),
        _ => (0.55, 0.85),
    };
    let config = FlightTableConfig {
        level: args.level,
        bound_samples: args.bound_samples,
        bound_factor: args.bound_factor,
        box_margin: args.box_margin,
        box_samples: args.box_samples,
        seed: args.seed,
        uncertainty,
        navigation: scenario.navigation,
        restitution,
    };
    let scenario_name = args
        .scenario
        .scenario
        .as_deref()
        .map(|s| {
            Path::new(s)
                .file_stem()
                .map_or(s.to_string(), |f| f.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "didymos-post-impact".to_string());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("tables").join("data").join(&scenario_name));
    let max_miss_m = design_number(&design.document, &["/config/max_miss_m"], 100.0);
    let max_speed_cm_s = design_number(
        &design.document,
        &["/config/max_mean_speed_cm_s", "/config/max_speed_cm_s"],
        10.0,
    );
    let max_angle_deg = design_number(
        &design.document,
        &[
            "/config/max_mean_impact_angle_deg",
            "/config/max_impact_angle_deg",
        ],
        25.0,
    );
    let max_miss_m = match args.max_miss_m {
        Some(v) => check_flag("--max-miss-m", v, ranges::LIMIT_DISTANCE_M)?,
        None => max_miss_m,
    };
    let max_speed_cm_s = match args.max_mean_speed_cm_s {
        Some(v) => check_flag("--max-mean-speed-cm-s", v, ranges::TOUCHDOWN_SPEED_CM_S)?,
        None => max_speed_cm_s,
    };
    let max_angle_deg = match args.max_mean_impact_angle_deg {
        Some(v) => check_flag("--max-mean-impact-angle-deg", v, ranges::LIMIT_ANGLE_DEG)?,
        None => max_angle_deg,
    };
    let target = problem.target_position_m();
    let limits_of = |point: DecisionPoint| LimitsTable {
        surrogate_id: point.id(),
        settle_boundary_id: surface.id(),
        landing_position_outputs: POSITION_OUTPUTS,
        touchdown_speed_output: SPEED_OUTPUT,
        impact_angle_output: ANGLE_OUTPUT,
        target_site_m: target.map(|v| v as f32),
        max_miss_distance_m: max_miss_m as f32,
        max_mean_touchdown_speed_m_s: (max_speed_cm_s / 100.0) as f32,
        max_mean_impact_angle_deg: max_angle_deg as f32,
        max_footprint_3sigma_m: args.max_footprint_m as f32,
        min_settle_probability: args.min_settle_probability as f32,
        sample_count: args.qmc_samples,
    };
    // The limits tables are checked before anything is computed.
    for point in DecisionPoint::ALL {
        tables::encoded_len(&limits_of(point)).map_err(|e| {
            CliError::Argument(format!(
                "the {} limits (from {} and the flags): {e}",
                point_name(point),
                design.path.display()
            ))
        })?;
    }
    let pool = thread_pool(args.threads)?;
    let model = pool
        .install(|| FlightModel::new(&problem, design.decision, config.clone()))
        .map_err(design_error)?;
    let mut built: Vec<FlightSurrogate> = Vec::new();
    for point in [DecisionPoint::Deployment, DecisionPoint::Braking] {
        let inputs = model.inputs(point).map_err(design_error)?.len();
        let nodes = ground_harness::nci::sparse_grid::SparseGrid::new(inputs, args.level)
            .map_err(|e| CliError::Other(format!("grid: {e}")))?
            .len();
        let bar = progress_bar(
            args.quiet,
            (nodes + args.bound_samples) as u64,
            format!("{} surrogate", point_name(point)),
        );
        let surrogate = pool
            .install(|| model.build(point, &|| bar.inc(1)))
            .map_err(design_error)?;
        bar.finish_and_clear();
        built.push(surrogate);
    }
    let mut report = Report::new(Some(&out), "tables", "ground tables build", args.force)?;
    let design_digest = hex(&Sha256::digest(&design.bytes));
    let command_line: Vec<String> = std::env::args().collect();
    let scenario_json = serde_json::to_value(&scenario).unwrap_or(serde_json::Value::Null);
    let mut manifest = Vec::new();
    let mut write_image = |report: &mut Report,
                           name: &str,
                           kind: TableKind,
                           id: u16,
                           image: &[u8],
                           record_text: &str,
                           extra: serde_json::Value|
     -> Result<(), CliError> {
        let path = report.path(name);
        std::fs::write(&path, image).map_err(io(&path))?;
        report.register(name);
        let record = provenance_path(Path::new(name));
        report.text(&record.to_string_lossy(), record_text)?;
        manifest.push(serde_json::json!({
            "file": name,
            "kind": format!("{kind:?}"),
            "id": id,
            "bytes": image.len(),
            "image_sha256": hex(&Sha256::digest(image)),
            "provenance": record.to_string_lossy(),
            "provenance_sha256": hex(&Sha256::digest(record_text.as_bytes())),
            "details": extra,
        }));
        Ok(())
    };
    let settings = |point: Option<DecisionPoint>, extra: serde_json::Value| {
        serde_json::json!({
            "scenario": scenario_json,
            "design_file": design.path.display().to_string(),
            "design_sha256": design_digest,
            "decision": design.decision,
            "command_line": command_line,
            "config": config,
            "decision_point": point.map(point_name),
            "table": extra,
        })
    };
    let mut summary_rows = Vec::new();
    for surrogate in &built {
        let point = surrogate.point;
        let budget = serde_json::to_value(&surrogate.budget).unwrap_or_default();
        let details = serde_json::json!({
            "inputs": surrogate.table.inputs.iter().map(|i| serde_json::json!({
                "name": i.name.as_str(), "unit": i.unit.as_str(), "lo": i.lo, "hi": i.hi,
                "role": format!("{:?}", i.role), "measure": format!("{:?}", i.measure),
            })).collect::<Vec<_>>(),
            "terms": surrogate.table.n_terms,
            "nodes": surrogate.nodes,
            "bound_samples_inside_box": surrogate.bound_samples.0,
            "bound_samples_outside_box": surrogate.bound_samples.1,
            "error_budget": budget,
            "nominal_braking_state": model.nominal_braking_state(),
        });
        let prov = provenance(
            "ground tables build",
            point.id(),
            args.table_version,
            &settings(Some(point), details.clone()),
        );
        let image = encode(&prov.meta, &surrogate.table)?;
        let name = format!("surrogate_{}.bin", point_name(point));
        write_image(
            &mut report,
            &name,
            TableKind::Surrogate,
            point.id(),
            &image,
            &prov.record_text,
            details,
        )?;
        summary_rows.push((name, image.len(), surrogate.table.n_terms));
        let limits = limits_of(point);
        let details = serde_json::to_value(limits).unwrap_or_default();
        let prov = provenance(
            "ground tables build",
            point.id(),
            args.table_version,
            &settings(Some(point), details.clone()),
        );
        let image = encode(&prov.meta, &limits)?;
        let name = format!("limits_{}.bin", point_name(point));
        write_image(
            &mut report,
            &name,
            TableKind::Limits,
            point.id(),
            &image,
            &prov.record_text,
            details,
        )?;
        summary_rows.push((name, image.len(), 0));
    }
    for model_surface in SURFACE_MODELS {
        let source = map.boundary_image(model_surface);
        let image = std::fs::read(&source).map_err(|e| {
            CliError::Argument(format!(
                "--map {}: no settle boundary for {} ({}: {e})",
                args.map.display(),
                surface_name(model_surface),
                source.display()
            ))
        })?;
        let record_path = provenance_path(&source);
        let header = tables::decode::<tables::SettleBoundaryTable>(&image)
            .map(|(header, _)| header)
            .map_err(|e| CliError::Argument(format!("--map: {}: {e}", source.display())))?;
        if header.meta.table_id != model_surface.id() {
            return Err(CliError::Argument(format!(
                "--map: {} holds the settle boundary of slot {}, not of {} (slot {})",
                source.display(),
                header.meta.table_id,
                surface_name(model_surface),
                model_surface.id()
            )));
        }
        let record = check_provenance(&source, &header, &record_path)
            .map_err(|e| CliError::Argument(format!("--map: {e}")))?;
        let record_text = String::from_utf8(record).map_err(|_| {
            CliError::Argument(format!("--map: {}: not UTF-8 text", record_path.display()))
        })?;
        let name = format!("settle_boundary_{}.bin", surface_name(model_surface));
        write_image(
            &mut report,
            &name,
            TableKind::SettleBoundary,
            model_surface.id(),
            &image,
            &record_text,
            serde_json::json!({"copied_from": source.display().to_string()}),
        )?;
        summary_rows.push((name, image.len(), 0));
    }
    let mut md = Markdown::new();
    md.title("Flight tables");
    md.line(format!(
        "From {} (design kind {}, SHA-256 {}) and the γ̃ map {}; level {}, {} independent propagations per error bound (× {}), navigated boxes with a {} % margin.",
        design.path.display(),
        design.kind,
        &design_digest[..16],
        args.map.display(),
        args.level,
        args.bound_samples,
        args.bound_factor,
        100.0 * args.box_margin,
    ));
    println!("tables built in {:.1} s", started.elapsed().as_secs_f64());
    let mut table = Table::new(&[
        ("image", Align::Left),
        ("bytes", Align::Right),
        ("terms", Align::Right),
    ]);
    for (name, bytes, terms) in &summary_rows {
        table.row([
            name.clone(),
            bytes.to_string(),
            if *terms > 0 {
                terms.to_string()
            } else {
                String::new()
            },
        ]);
    }
    md.table(&table);
    for surrogate in &built {
        md.heading(&format!(
            "Error budget: {} surrogate ({} nodes; {} samples in the box, {} outside)",
            point_name(surrogate.point),
            surrogate.nodes,
            surrogate.bound_samples.0,
            surrogate.bound_samples.1
        ));
        let mut table = Table::new(&[
            ("output", Align::Left),
            ("measured max", Align::Right),
            ("measured RMS", Align::Right),
            ("× factor", Align::Right),
            ("f32 evaluation", Align::Right),
            ("f32 coefficients", Align::Right),
            ("bound", Align::Right),
        ]);
        for b in &surrogate.budget {
            table.row([
                format!("{} ({})", b.name, b.unit),
                format!("{:.4e}", b.measured_max),
                format!("{:.4e}", b.measured_rms),
                format!("{:.4e}", b.interpolation),
                format!("{:.2e}", b.evaluation_rounding),
                format!("{:.2e}", b.coefficient_rounding),
                format!("{:.4e}", b.bound),
            ]);
        }
        md.table(&table);
    }
    md.line("Each image's header carries the SHA-256 of its `.prov.json` record (scenario, design file digest, source revision, command line, seeds, levels, error budget, creation time; `SOURCE_DATE_EPOCH` fixes the time). `ground tables show FILE` prints an image and checks the match.");
    report.finish_with(&md.finish(), serde_json::json!({ "tables": manifest }))
}

fn encode<T: tables::TablePayload>(
    meta: &tables::TableMeta,
    table: &T,
) -> Result<Vec<u8>, CliError> {
    let mut image = vec![0u8; tables::capacity::MAX_IMAGE_LEN];
    let len = tables::encode(meta, table, &mut image)
        .map_err(|e| CliError::Other(format!("encoding a table: {e}")))?;
    image.truncate(len);
    Ok(image)
}

/// The text of `ground tables show`, and whether the image checks out:
/// its provenance record beside it hashes to the header's digest and, in
/// a result directory, the image matches the directory's manifest.
pub fn describe(file: &Path) -> Result<(String, Result<(), String>), CliError> {
    let image = std::fs::read(file).map_err(io(file))?;
    let invalid = |e: tables::TableError| CliError::Argument(format!("{}: {e}", file.display()));
    let header = tables::decode_header(&image).map_err(invalid)?;
    let mut text = format!(
        "{}: {:?} table, id {}, version {}, {} bytes (payload {}), created {} s after 1970\nprovenance digest {}\n",
        file.display(),
        header.kind,
        header.meta.table_id,
        header.meta.table_version,
        image.len(),
        header.payload_len,
        header.meta.creation_time_s,
        hex(&header.meta.provenance_digest)
    );
    match header.kind {
        TableKind::Surrogate => {
            let (_, table) =
                tables::decode::<tables::SurrogateTable<f32>>(&image).map_err(invalid)?;
            text += &format!(
                "{} inputs, {} outputs, {} terms, degree ≤ {}\n",
                table.n_inputs, table.n_outputs, table.n_terms, table.max_degree
            );
            for spec in &table.inputs {
                text += &format!(
                    "  input  {:<14} [{}, {}] {:<5} {:?}, {:?}\n",
                    spec.name.as_str(),
                    spec.lo,
                    spec.hi,
                    spec.unit.as_str(),
                    spec.role,
                    spec.measure
                );
            }
            for spec in &table.outputs {
                text += &format!(
                    "  output {:<14} ± {} {}\n",
                    spec.name.as_str(),
                    spec.error_bound,
                    spec.unit.as_str()
                );
            }
        }
        TableKind::Limits => {
            let (_, table) = tables::decode::<LimitsTable>(&image).map_err(invalid)?;
            text += &format!("{table:#?}\n");
        }
        TableKind::SettleBoundary => {
            let (_, table) =
                tables::decode::<tables::SettleBoundaryTable>(&image).map_err(invalid)?;
            text += &format!(
                "{:?}: v_max over [{}, {}] deg, {} Chebyshev coefficients (m/s), error bound {} m/s\n",
                table.surface_model,
                table.impact_angle_lo_deg,
                table.impact_angle_hi_deg,
                table.coefficients_m_s.len(),
                table.error_bound_m_s
            );
        }
    }
    let record = provenance_path(file);
    let mut verdict = Ok(());
    if record.exists() {
        match check_provenance(file, &header, &record) {
            Ok(_) => text += &format!("provenance: {} matches\n", record.display()),
            Err(e) => {
                let digest = std::fs::read(&record)
                    .map(|b| hex(&Sha256::digest(&b)))
                    .unwrap_or_default();
                text += &format!(
                    "provenance: {} DOES NOT MATCH (its SHA-256 is {digest})\n",
                    record.display()
                );
                verdict = Err(e.to_string());
            }
        }
    } else {
        text += &format!(
            "provenance: no record beside the image ({})\n",
            record.display()
        );
        verdict = Err(format!(
            "{}: no provenance record beside the image ({})",
            file.display(),
            record.display()
        ));
    }
    match ground_harness::result_dir::verify_file(file) {
        Ok(Some(_)) => text += "manifest: the image matches its directory's manifest.json\n",
        Ok(None) => {}
        Err(e) => {
            text += &format!("manifest: {e}\n");
            verdict = verdict.and(Err(e.to_string()));
        }
    }
    Ok((text, verdict))
}

fn run_show(file: &Path) -> Result<(), CliError> {
    let (text, verdict) = describe(file)?;
    print!("{text}");
    verdict.map_err(CliError::Other)
}
