//! The SIL campaign runner: samples in parallel (work stealing, each
//! sample seeded by its index, so the results do not depend on the thread
//! count), appended to `samples.jsonl` as they finish so that an
//! interrupted campaign resumes (`--resume`: the finished samples are read
//! back, a trailing partial line dropped, the rest computed), and the
//! files of the result.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::sil::{Campaign, Confusion, FaultResult, SampleRecord, SilError, SilSummary};
use ground_harness::analyses::gamma_map::surface_name;

/// The samples file.
pub const SAMPLES_FILE: &str = "samples.jsonl";
/// The spec file: what a resumed campaign must match.
pub const SPEC_FILE: &str = "spec.json";

fn file_error(path: &Path, message: impl std::fmt::Display) -> SilError {
    SilError::File {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// What a resumed campaign must match.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spec {
    /// The campaign's settings.
    pub config: crate::sil::SilConfig,
    /// SHA-256 of every table image, in upload order.
    pub tables: Vec<String>,
    /// SHA-256 of the design file.
    pub design: String,
}

/// The complete lines of a samples file (a partial last line, from an
/// interrupted run, is dropped) and their records.
fn read_complete_records(path: &Path) -> Result<(String, Vec<SampleRecord>), SilError> {
    let text = std::fs::read_to_string(path).map_err(|e| file_error(path, e))?;
    let complete = text.rfind('\n').map_or("", |end| &text[..=end]).to_string();
    let mut records = Vec::new();
    for (n, line) in complete.lines().enumerate() {
        let record: SampleRecord = serde_json::from_str(line)
            .map_err(|e| file_error(path, format!("line {}: {e}", n + 1)))?;
        records.push(record);
    }
    Ok((complete, records))
}

/// The records of a campaign's samples file (`samples.jsonl`), in file
/// order.
pub fn read_records(path: &Path) -> Result<Vec<SampleRecord>, SilError> {
    read_complete_records(path).map(|(_, records)| records)
}

/// Runs every (surface, sample) of `campaign` not already in `directory`'s
/// samples file; `progress(done, total)` after each. Returns all records,
/// sorted by surface then index.
pub fn run(
    campaign: &Campaign<'_>,
    spec: &Spec,
    directory: &Path,
    resume: bool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<SampleRecord>, SilError> {
    let config = campaign.config();
    let total = config.samples * config.surfaces.len() as u64;
    run_range(campaign, spec, directory, resume, 0..total, progress)
}

/// The campaign's work items in order: (surface, sample index), surface
/// by surface; a shard holds a contiguous range of them.
pub fn work_items(config: &crate::sil::SilConfig) -> Vec<(tables::SurfaceModel, u64)> {
    config
        .surfaces
        .iter()
        .flat_map(|&s| (0..config.samples).map(move |i| (s, i)))
        .collect()
}

/// [`run`] for the work items `items` of [`work_items`] only (a shard):
/// the samples file holds those, and a resumed file must hold no other.
pub fn run_range(
    campaign: &Campaign<'_>,
    spec: &Spec,
    directory: &Path,
    resume: bool,
    items: std::ops::Range<u64>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<SampleRecord>, SilError> {
    let all = work_items(campaign.config());
    let start = usize::try_from(items.start).unwrap_or(usize::MAX);
    let end = usize::try_from(items.end).unwrap_or(usize::MAX);
    let Some(mine) = all.get(start..end) else {
        return Err(file_error(
            directory,
            format!(
                "work items {items:?} are not a range of the campaign's {}",
                all.len()
            ),
        ));
    };
    let mine: BTreeSet<(u16, u64)> = mine.iter().map(|(s, i)| (s.id(), *i)).collect();
    std::fs::create_dir_all(directory).map_err(|e| file_error(directory, e))?;
    let spec_path = directory.join(SPEC_FILE);
    let samples_path = directory.join(SAMPLES_FILE);
    let spec_text = spec_text(spec);
    let mut records: Vec<SampleRecord> = Vec::new();
    if resume && samples_path.exists() {
        let found = std::fs::read_to_string(&spec_path).map_err(|e| file_error(&spec_path, e))?;
        let found: Spec = serde_json::from_str(&found).map_err(|e| file_error(&spec_path, e))?;
        if found != *spec {
            return Err(file_error(
                &spec_path,
                "the earlier campaign had other settings, tables or design; run without --resume or choose another --out",
            ));
        }
        let (complete, read) = read_complete_records(&samples_path)?;
        if let Some(other) = read
            .iter()
            .find(|r| !mine.contains(&(r.surface.id(), r.index)))
        {
            return Err(file_error(
                &samples_path,
                format!(
                    "sample {} of surface {} is not one of this run's work items {}..{} (a row of another shard)",
                    other.index,
                    other.surface.id(),
                    items.start,
                    items.end
                ),
            ));
        }
        let mut seen = BTreeSet::new();
        for record in &read {
            if !seen.insert((record.surface.id(), record.index)) {
                return Err(file_error(
                    &samples_path,
                    format!(
                        "sample {} of surface {} is there twice",
                        record.index,
                        surface_name(record.surface)
                    ),
                ));
            }
            campaign.verify_record(record).map_err(|why| {
                file_error(
                    &samples_path,
                    format!(
                        "sample {} of surface {}: {why}; the file was changed after the run wrote it (start over with --force)",
                        record.index,
                        surface_name(record.surface)
                    ),
                )
            })?;
        }
        records = read;
        std::fs::write(&samples_path, complete).map_err(|e| file_error(&samples_path, e))?;
    } else {
        // A finished or interrupted campaign is never overwritten silently.
        let earlier = std::fs::metadata(&samples_path).is_ok_and(|m| m.len() > 0);
        if earlier {
            return Err(file_error(
                &samples_path,
                "an earlier campaign is here: --resume to continue it, or choose another --out",
            ));
        }
        std::fs::write(&samples_path, "").map_err(|e| file_error(&samples_path, e))?;
    }
    std::fs::write(&spec_path, &spec_text).map_err(|e| file_error(&spec_path, e))?;
    let done: BTreeSet<(u16, u64)> = records.iter().map(|r| (r.surface.id(), r.index)).collect();
    let work: Vec<(tables::SurfaceModel, u64)> = all
        .iter()
        .copied()
        .filter(|(s, i)| mine.contains(&(s.id(), *i)) && !done.contains(&(s.id(), *i)))
        .collect();
    let total = mine.len() as u64;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&samples_path)
        .map_err(|e| file_error(&samples_path, e))?;
    let writer = Mutex::new((std::io::BufWriter::new(file), records.len() as u64));
    let fresh: Vec<SampleRecord> = work
        .par_iter()
        .map(|&(surface, index)| -> Result<SampleRecord, SilError> {
            let record = campaign.sample(surface, index)?;
            let line = serde_json::to_string(&record).unwrap_or_default();
            let mut guard = writer
                .lock()
                .map_err(|_| file_error(&samples_path, "a worker failed while writing"))?;
            writeln!(guard.0, "{line}")
                .and_then(|()| guard.0.flush())
                .map_err(|e| file_error(&samples_path, e))?;
            guard.1 += 1;
            progress(guard.1, total);
            Ok(record)
        })
        .collect::<Result<_, _>>()?;
    records.extend(fresh);
    records.sort_by_key(|r| (r.surface.id(), r.index));
    // The final file in order, byte-identical whatever the thread count.
    std::fs::write(&samples_path, records_text(&records))
        .map_err(|e| file_error(&samples_path, e))?;
    Ok(records)
}

/// The text of a samples file holding `records`, one JSON line each, in
/// the order given.
pub fn records_text(records: &[SampleRecord]) -> String {
    let mut text = String::new();
    for r in records {
        text += &serde_json::to_string(r).unwrap_or_default();
        text.push('\n');
    }
    text
}

/// The text of `spec.json` for `spec`.
pub fn spec_text(spec: &Spec) -> String {
    serde_json::to_string_pretty(spec).unwrap_or_default() + "\n"
}

/// Writes `name` in `directory`.
pub fn write(directory: &Path, name: &str, text: &str) -> Result<(), SilError> {
    let path = directory.join(name);
    std::fs::write(&path, text).map_err(|e| file_error(&path, e))
}

fn csv_line(fields: &[String]) -> String {
    fields
        .iter()
        .map(|f| {
            if f.contains(',') || f.contains('"') {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(",")
        + "\n"
}

/// `samples.csv`: one row per sample.
pub fn samples_csv(records: &[SampleRecord]) -> String {
    let mut text = csv_line(
        &[
            "surface",
            "index",
            "deployment_go",
            "deployment_reasons",
            "deployment_settle_margin",
            "deployment_miss_margin_m",
            "braking_go",
            "braking_reasons",
            "braking_settle_margin",
            "braking_miss_margin_m",
            "combined_go",
            "touched_down",
            "settled",
            "before_braking",
            "outcome",
        ]
        .map(String::from),
    );
    let opt = |v: Option<f32>| v.map_or(String::new(), |v| v.to_string());
    for r in records {
        let b = r.braking.as_ref();
        text += &csv_line(&[
            surface_name(r.surface).to_string(),
            r.index.to_string(),
            r.deployment.go.to_string(),
            crate::sil::reason_names(r.deployment.reasons).join("; "),
            opt(r.deployment.margins.map(|m| m[4])),
            opt(r.deployment.margins.map(|m| m[0])),
            b.map_or(String::new(), |d| d.go.to_string()),
            b.map_or(String::new(), |d| {
                crate::sil::reason_names(d.reasons).join("; ")
            }),
            opt(b.and_then(|d| d.margins.map(|m| m[4]))),
            opt(b.and_then(|d| d.margins.map(|m| m[0]))),
            r.combined_go.to_string(),
            r.touched_down.to_string(),
            r.settled.to_string(),
            r.before_braking.to_string(),
            r.outcome.clone(),
        ]);
    }
    text
}

fn rate(pair: (f64, f64)) -> String {
    format!("{:.4} (≤ {:.4})", pair.0, pair.1)
}

/// `summary.md` of a campaign.
pub fn summary_markdown(
    summary: &SilSummary,
    faults: &[FaultResult],
    header: &str,
    check: Option<&CheckResult>,
) -> String {
    let mut md = String::from("# SIL campaign\n\n");
    md += header;
    md += "\n\n## Confusion matrices\n\nSuccess: touched down on Dimorphos and settled (truth). False GO: GO and failed; false NO-GO: NO-GO and would have settled. Rates per GO (per NO-GO) with the one-sided 95 % Clopper–Pearson upper bound.\n\n";
    md += "| surface / decision | decisions | GO ∧ settled | GO ∧ failed | NO-GO ∧ settled | NO-GO ∧ failed | false-GO rate | false-NO-GO rate |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (name, c) in &summary.confusion {
        md += &format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.total(),
            c.go_success,
            c.go_failure,
            c.no_go_success,
            c.no_go_failure,
            rate(c.false_go_rate()),
            rate(c.false_no_go_rate())
        );
    }
    md += &format!(
        "\n{} samples touched down before the braking time: no braking decision (their combined decision is the deployment's).\n",
        summary.without_braking_decision
    );
    md += "\n## Surrogate error against truth\n\nOutputs at the first touchdown (the deployment surrogate's also before braking); the surrogate evaluated in f32 as on board at the navigated state and the sample's errors, the truth from the full dynamics at the true state. Every error must be within the table's bound.\n\n";
    md += "| surrogate | output | samples | max | RMS | table bound | within bound |\n|---|---|---:|---:|---:|---:|---:|\n";
    for (point, errors) in &summary.errors {
        for e in errors {
            md += &format!(
                "| {point} | {} | {} | {:.4e} | {:.4e} | {:.4e} | {:.2} % |\n",
                e.name,
                e.samples,
                e.max,
                e.rms,
                e.bound,
                100.0 * e.within_bound
            );
        }
    }
    md += "\n## Decision margins\n\nLimit minus prediction with its error margin (positive: the limit holds), over the decisions that computed statistics.\n\n| decision | margin | min | median | max |\n|---|---|---:|---:|---:|\n";
    for (point, rows) in &summary.margins {
        for (name, [lo, median, hi]) in rows {
            md += &format!("| {point} | {name} | {lo:.4} | {median:.4} | {hi:.4} |\n");
        }
    }
    md += "\n## NO-GO reasons\n\n| decision | reason | count |\n|---|---|---:|\n";
    for (point, counts) in &summary.reasons {
        for (reason, count) in counts {
            md += &format!("| {point} | {reason} | {count} |\n");
        }
    }
    md += "\n## Fault cases\n\nEach injected on the navigated states of the campaign's samples; every decision must be a NO-GO with the reason named.\n\n| case | decisions | GO | with the expected reason | reason |\n|---|---:|---:|---:|---|\n";
    for f in faults {
        md += &format!(
            "| {} | {} | {} | {} | {} |\n",
            f.case, f.decisions, f.go, f.expected_reason, f.reason
        );
    }
    if let Some(check) = check {
        md += &format!(
            "\n## Check\n\n{}\n",
            if check.failures.is_empty() {
                format!("passed: {}", check.passed.join("; "))
            } else {
                format!("FAILED: {}", check.failures.join("; "))
            }
        );
    }
    md
}

/// The outcome of `--check`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// What held.
    pub passed: Vec<String>,
    /// What did not.
    pub failures: Vec<String>,
}

/// The CI check: no GO under any fault case; the false-GO rate's 95 %
/// upper bound at most `max_false_go_rate` for every decision point
/// (deployment, braking, combined) on every surface model with a GO;
/// every surrogate error within its table bound.
pub fn check(summary: &SilSummary, faults: &[FaultResult], max_false_go_rate: f64) -> CheckResult {
    let mut result = CheckResult {
        passed: Vec::new(),
        failures: Vec::new(),
    };
    let fault_go: u64 = faults.iter().map(|f| f.go).sum();
    let wrong_reason = faults
        .iter()
        .filter(|f| f.expected_reason != f.decisions)
        .map(|f| f.case.clone())
        .collect::<Vec<_>>();
    if fault_go == 0 && wrong_reason.is_empty() {
        result.passed.push(format!(
            "no GO in {} fault-case decisions, each with its reason",
            faults.iter().map(|f| f.decisions).sum::<u64>()
        ));
    } else {
        result.failures.push(format!(
            "{fault_go} GO under fault cases; cases without their reason: {wrong_reason:?}"
        ));
    }
    for (name, c) in &summary.confusion {
        let (_, upper) = c.false_go_rate();
        let text = format!(
            "{name}: false-GO rate 95 % upper bound {upper:.4} (limit {max_false_go_rate:.4}; {} GO)",
            c.go()
        );
        if c.go() == 0 || upper <= max_false_go_rate {
            result.passed.push(text);
        } else {
            result.failures.push(text);
        }
    }
    for (point, errors) in &summary.errors {
        for e in errors {
            if e.within_bound < 1.0 {
                result.failures.push(format!(
                    "{point} {}: {:.2} % within the table bound {:.4e} (max error {:.4e})",
                    e.name,
                    100.0 * e.within_bound,
                    e.bound,
                    e.max
                ));
            }
        }
    }
    if result
        .failures
        .iter()
        .all(|f| !f.contains("within the table bound"))
    {
        result
            .passed
            .push("every surrogate error within its table bound".into());
    }
    result
}

/// `confusion.csv`.
pub fn confusion_csv(summary: &SilSummary) -> String {
    let mut text = String::from(
        "matrix,decisions,go_settled,go_failed,no_go_settled,no_go_failed,false_go_rate,false_go_rate_upper95,false_no_go_rate,false_no_go_rate_upper95\n",
    );
    for (name, c) in &summary.confusion {
        let Confusion {
            go_success,
            go_failure,
            no_go_success,
            no_go_failure,
        } = *c;
        let (fg, fgu) = c.false_go_rate();
        let (fn_, fnu) = c.false_no_go_rate();
        text += &format!(
            "{name},{},{go_success},{go_failure},{no_go_success},{no_go_failure},{fg},{fgu},{fn_},{fnu}\n",
            c.total()
        );
    }
    text
}

/// DejaVu Sans, the ground's plot font (its licence beside it).
static DEJAVU_SANS: &[u8] = include_bytes!("../../ground/assets/fonts/DejaVuSans.ttf");

/// Registers the font with plotters once.
fn register_font() -> bool {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            DEJAVU_SANS,
        )
        .is_ok()
    })
}

/// A figure per decision point: the settle-probability margin against the
/// miss-distance margin of every decision that computed them, coloured by
/// the truth (settled or not).
pub fn margin_figure(path: &Path, records: &[SampleRecord], braking: bool) -> Result<(), SilError> {
    use plotters::prelude::*;
    let points: Vec<(f64, f64, bool)> = records
        .iter()
        .filter_map(|r| {
            let d = if braking {
                r.braking.as_ref()?
            } else {
                &r.deployment
            };
            let m = d.margins?;
            Some((f64::from(m[4]), f64::from(m[0]), r.settled))
        })
        .filter(|(x, y, _)| x.is_finite() && y.is_finite())
        .collect();
    let fail = |e: String| file_error(path, e);
    if !register_font() {
        return Err(fail("the plot font could not be registered".into()));
    }
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (-1.0f64, 1.0f64, -1.0f64, 1.0f64);
    for (x, y, _) in &points {
        x_lo = x_lo.min(*x);
        x_hi = x_hi.max(*x);
        y_lo = y_lo.min(*y);
        y_hi = y_hi.max(*y);
    }
    let title = format!(
        "{} decision: margins against the truth ({} decisions with statistics)",
        if braking { "braking" } else { "deployment" },
        points.len()
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(|e| fail(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("settle-probability margin (predicted − required)")
        .y_desc("miss-distance margin (m)")
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    for (settled, colour, label) in [
        (true, RGBColor(0, 114, 178), "settled (truth)"),
        (false, RGBColor(213, 94, 0), "failed (truth)"),
    ] {
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.2 == settled)
                    .map(|p| Circle::new((p.0, p.1), 3, colour.filled())),
            )
            .map_err(|e| fail(e.to_string()))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, y_lo), (0.0, y_hi)],
            BLACK.stroke_width(1),
        )))
        .map_err(|e| fail(e.to_string()))?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(x_lo, 0.0), (x_hi, 0.0)],
            BLACK.stroke_width(1),
        )))
        .map_err(|e| fail(e.to_string()))?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    root.present().map_err(|e| fail(e.to_string()))?;
    Ok(())
}
