//! The pipeline's report: `report.md` (figures linked from the stage
//! directories) and `report.html` (the same text with every figure embedded
//! as a data URI, so the file stands alone), read top to bottom by a
//! reviewer: the scenario, then each stage's results with what they mean.

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;
use sha2::{Digest, Sha256};

use super::{Run, StageName, read_record};
use crate::cli::CliError;
use crate::provenance::hex;

/// What a stage's numbers mean, said once above its summary.
fn explanation(stage: StageName) -> &'static str {
    match stage {
        StageName::Maps => {
            "The pseudo-diffusion indicator γ̃ over touchdown speed × impact angle at the target site, for the smooth, nominal-rock and flat-rock surfaces (model.md §5.1). Low γ̃ means the uncertain set of landers (restitution, Dimorphos' gravity) comes to rest together; a cell counts as settling below the threshold with its nominal trajectory settled. The settle boundary v_max(θ) fitted to those cells becomes a flight table; the Monte Carlo check cells show how the settle fraction follows γ̃."
        }
        StageName::MinSpeed => {
            "The smallest touchdown speed that a lander released at the deployment distance can have at each point of the surface and, at the target, for each incoming direction: nominal, and over the uncertain GMs and Dimorphos' gravity (the set). A design's touchdown speed cannot be below it."
        }
        StageName::DesignPoint => {
            "The deterministic design: the release state and braking manoeuvre found by backward shooting from the target with the maps' speed limit (docs/decisions.md, Landing-trajectory design)."
        }
        StageName::DesignRobust => {
            "The robust design: the same problem with the landing statistics over the deployment and manoeuvre errors (NCI chain), constraints on the mean miss, speed and impact angle."
        }
        StageName::Validation => {
            "Both designs propagated with independent Monte Carlo samples of the errors for each surface model: the fraction that settles and the landing dispersion. This is the test of the designs; the robust design is not assumed better, it is measured."
        }
        StageName::Tables => {
            "The flight tables built from the point design: Chebyshev surrogates of the landing outputs at the deployment and braking decision points, limits, and the settle boundaries, each with its error budget and provenance record (its SHA-256 in the image header)."
        }
        StageName::Sil => {
            "The flight core (fsw-core, f32, as on board) deciding GO / NO-GO with those tables for Monte Carlo samples whose truth is propagated: the confusion matrix counts GO decisions that did not settle (false GO, the dangerous case) and NO-GO decisions that would have settled (lost opportunities)."
        }
        StageName::Report => "",
    }
}

fn title(stage: StageName) -> &'static str {
    match stage {
        StageName::Maps => "γ̃ maps and settle boundaries",
        StageName::MinSpeed => "Minimum touchdown speeds",
        StageName::DesignPoint => "Point design",
        StageName::DesignRobust => "Robust design",
        StageName::Validation => "Monte Carlo validation of both designs",
        StageName::Tables => "Flight tables",
        StageName::Sil => "SIL campaign",
        StageName::Report => "Report",
    }
}

/// A stage's `summary.md` with its headings moved one level down and its
/// title line dropped (the report gives the section its own title).
fn demoted_summary(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("summary.md")).ok()?;
    let mut out = String::new();
    let mut previous = "";
    for line in text.lines() {
        // A table right under a paragraph line would be read as part of
        // the paragraph: separate them.
        if line.starts_with('|') && !previous.trim().is_empty() && !previous.starts_with('|') {
            out.push('\n');
        }
        previous = line;
        if let Some(rest) = line.strip_prefix("# ") {
            let _ = writeln!(out, "*{}*", rest.trim());
        } else if line.starts_with('#') {
            let _ = writeln!(out, "#{line}");
        } else {
            let _ = writeln!(out, "{line}");
        }
    }
    Some(out)
}

/// The figures of a stage directory (PNG, SVG), in name order.
fn figures(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Sizes and digests of the table images of the tables stage.
fn tables_listing(dir: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".bin"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut text = String::from(
        "\n| image | bytes | SHA-256 of the image (first 16 hex) | SHA-256 of its provenance record (first 16 hex) |\n|---|---:|---|---|\n",
    );
    for name in &names {
        let Ok(bytes) = std::fs::read(dir.join(name)) else {
            continue;
        };
        let provenance = std::fs::read(
            dir.join(
                name.strip_suffix(".bin")
                    .map_or_else(String::new, |stem| format!("{stem}.prov.json")),
            ),
        )
        .map(|p| hex(&Sha256::digest(&p)))
        .unwrap_or_else(|_| "–".into());
        let _ = writeln!(
            text,
            "| {name} | {} | {} | {} |",
            bytes.len(),
            &hex(&Sha256::digest(&bytes))[..16],
            provenance.get(..16).unwrap_or(&provenance)
        );
    }
    text
}

/// How a figure is referenced: a path relative to the report (Markdown) or
/// the data itself (HTML).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Figures {
    Linked,
    Embedded,
}

fn figure_reference(dir: &Path, stage: StageName, name: &str, mode: Figures) -> String {
    match mode {
        Figures::Linked => format!("../{}/{name}", stage.as_str()),
        Figures::Embedded => {
            let bytes = std::fs::read(dir.join(name)).unwrap_or_default();
            let mime = if name.ends_with(".svg") {
                "image/svg+xml"
            } else {
                "image/png"
            };
            format!(
                "data:{mime};base64,{}",
                base64::engine::general_purpose::STANDARD.encode(bytes)
            )
        }
    }
}

fn markdown(run: &Run, mode: Figures) -> String {
    let mut md = String::new();
    let run_name = run
        .root
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let _ = writeln!(md, "# Landing analysis `{run_name}` {{#top}}\n");
    let _ = writeln!(
        md,
        "From scenario to verified flight tables: each section below is one stage of `ground pipeline`, its directory `{run_name}/<stage>/` beside this report. Numbers are SI unless a unit says otherwise.\n"
    );
    let _ = writeln!(md, "## Contents {{#contents}}\n");
    let _ = writeln!(md, "- [Scenario](#scenario)\n- [Stages](#stages)");
    for stage in StageName::ALL {
        if stage != StageName::Report {
            let _ = writeln!(md, "- [{}](#{})", title(stage), stage.as_str());
        }
    }
    let _ = writeln!(md, "\n## Scenario {{#scenario}}\n");
    let _ = writeln!(
        md,
        "Every stage used this resolved scenario (`ground scenario show`):\n\n```text\n{}\n```\n",
        run.scenario_text.trim_end()
    );
    let _ = writeln!(md, "## Stages {{#stages}}\n");
    let _ = writeln!(
        md,
        "| stage | wall time (s) | outputs digest (first 16 hex) |\n|---|---:|---|"
    );
    for stage in StageName::ALL {
        if stage == StageName::Report {
            continue;
        }
        match read_record(&run.bookkeeping(stage, ".json")) {
            Some(record) => {
                let _ = writeln!(
                    md,
                    "| [{}](#{}) | {:.1} | {} |",
                    stage.as_str(),
                    stage.as_str(),
                    record.wall_time_s,
                    record.outputs_digest.get(..16).unwrap_or("")
                );
            }
            None => {
                let _ = writeln!(md, "| {} | – | not run |", stage.as_str());
            }
        }
    }
    md.push('\n');
    for stage in StageName::ALL {
        if stage == StageName::Report {
            continue;
        }
        let dir = run.dir(stage);
        let _ = writeln!(md, "## {} {{#{}}}\n", title(stage), stage.as_str());
        let _ = writeln!(md, "{}\n", explanation(stage));
        match demoted_summary(&dir) {
            Some(summary) => md.push_str(&summary),
            None => {
                let _ = writeln!(md, "(this stage wrote no summary.md)");
            }
        }
        if stage == StageName::Tables {
            md.push_str(&tables_listing(&dir));
        }
        for name in figures(&dir) {
            let _ = writeln!(
                md,
                "\n![{name}]({})\n\n*{}/{name}*\n",
                figure_reference(&dir, stage, &name, mode),
                stage.as_str()
            );
        }
        let _ = writeln!(md, "\n[back to the contents](#contents)\n");
    }
    md
}

const STYLE: &str = "body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.2em .5em}\
th{background:#eee}td{font-variant-numeric:tabular-nums}img{max-width:100%;border:1px solid #ddd}\
pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em}code{background:#f3f3f3}";

/// Writes `report.md` and `report.html` into `dir`.
pub(super) fn write(run: &Run, target: &Path) -> Result<(), CliError> {
    let result = ground_harness::result_dir::ResultDir::begin(
        target,
        ground_harness::result_dir::Request::replaceable("ground pipeline (report)", true),
    )?;
    let dir = result.path();
    let linked = markdown(run, Figures::Linked);
    let path = dir.join("report.md");
    std::fs::write(&path, &linked).map_err(|source| CliError::Io { path, source })?;
    let embedded = markdown(run, Figures::Embedded);
    let options =
        pulldown_cmark::Options::ENABLE_TABLES | pulldown_cmark::Options::ENABLE_HEADING_ATTRIBUTES;
    let parser = pulldown_cmark::Parser::new_ext(&embedded, options);
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, parser);
    let run_name = run
        .root
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>Landing analysis {run_name}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n"
    );
    let path = dir.join("report.html");
    std::fs::write(&path, html).map_err(|source| CliError::Io { path, source })?;
    result.commit(serde_json::Value::Null)?;
    Ok(())
}
