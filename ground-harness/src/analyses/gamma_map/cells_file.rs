//! `cells.csv` of a γ̃ map: one row per cell, appended as cells finish
//! (in completion order) and rewritten sorted at the end, and `spec.json`,
//! what a resumed run must match.
//!
//! Numbers are in shortest round-trip form, so a resumed run's rows are bit
//! for bit those that were written and the final sorted file of a resumed
//! run equals that of an uninterrupted one byte for byte.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;

use rayon::prelude::*;
use serde_json::{Value, json};

use super::{CellKey, CellResult, Gamma, GammaMap, GammaMapError, surface_from_name, surface_name};
use crate::contact::{OutcomeCounts, OutcomeKind};
use crate::results_file::{StagedFiles, WriteMode, complete_records, write_atomically};

/// The cells file.
pub const CELLS_FILE: &str = "cells.csv";
/// The spec file.
pub const SPEC_FILE: &str = "spec.json";
/// Format tag of `spec.json`.
const SPEC_FORMAT: &str = "ground gamma-map spec v1";

/// Columns before the per-outcome counts.
const LEADING_COLUMNS: [&str; 10] = [
    "surface",
    "speed_cm_s",
    "impact_angle_deg",
    "gamma_full",
    "gamma_position",
    "gamma_full_early",
    "gamma_position_early",
    "position_spread_m",
    "settle_fraction",
    "nodes",
];
/// Columns after them. `row_sha256` is the first 16 hexadecimal digits of
/// the SHA-256 of the map's `spec.json` digest and the row's other
/// fields: a row edited by hand, or carried from another map, is refused
/// when it is read back (resumed or merged).
const TRAILING_COLUMNS: [&str; 3] = ["mean_bounces", "nominal_outcome", "row_sha256"];

/// The row digest of the fields `fields` of a map whose spec has the
/// SHA-256 `spec_sha256`.
fn row_digest(spec_sha256: &str, fields: &[&str]) -> String {
    let mut text = String::from(spec_sha256);
    for field in fields {
        text.push(',');
        text.push_str(field);
    }
    crate::result_dir::sha256_hex(text.as_bytes())
        .get(..16)
        .unwrap_or_default()
        .to_string()
}

/// The header line of `cells.csv` (with its newline): γ̃ dimensionless,
/// units in the other names, one `nodes_<outcome>` count per outcome.
pub fn cells_header() -> String {
    let mut columns: Vec<String> = LEADING_COLUMNS.iter().map(|c| (*c).to_string()).collect();
    columns.extend(
        OutcomeKind::ALL
            .iter()
            .map(|kind| format!("nodes_{}", kind.as_str())),
    );
    columns.extend(TRAILING_COLUMNS.iter().map(|c| (*c).to_string()));
    columns.join(",") + "\n"
}

fn column_count() -> usize {
    LEADING_COLUMNS.len() + OutcomeKind::ALL.len() + TRAILING_COLUMNS.len()
}

/// One cell of the map whose spec has the SHA-256 `spec_sha256` as a row
/// (with its newline).
pub fn format_cell(cell: &CellResult, spec_sha256: &str) -> String {
    let number = |v: f64| format!("{v:?}");
    let optional = |v: Option<f64>| v.map(number).unwrap_or_default();
    let mut fields = vec![
        surface_name(cell.surface).to_string(),
        number(cell.speed_cm_s),
        number(cell.impact_angle_deg),
        number(cell.gamma.full),
        number(cell.gamma.position),
        optional(cell.gamma_early.map(|g| g.full)),
        optional(cell.gamma_early.map(|g| g.position)),
        number(cell.position_spread_m),
        number(cell.settle_fraction()),
        cell.outcomes.total().to_string(),
    ];
    fields.extend(cell.outcomes.0.iter().map(u32::to_string));
    fields.push(number(cell.mean_bounces));
    fields.push(cell.nominal_outcome.as_str().to_string());
    let texts: Vec<&str> = fields.iter().map(String::as_str).collect();
    let digest = row_digest(spec_sha256, &texts);
    fields.push(digest);
    fields.join(",") + "\n"
}

/// Parses one record of the `cells.csv` of the map whose spec has the
/// SHA-256 `spec_sha256`, its row digest checked.
pub(super) fn parse_cell(
    record: &csv::StringRecord,
    spec_sha256: &str,
) -> Result<CellResult, String> {
    if record.len() != column_count() {
        return Err(format!(
            "expected {} comma-separated fields, found {}",
            column_count(),
            record.len()
        ));
    }
    let fields: Vec<&str> = record.iter().collect();
    if let Some((found, others)) = fields.split_last()
        && row_digest(spec_sha256, others) != *found
    {
        return Err(format!(
            "row_sha256: `{found}` is not the digest of this row of this map (the row was changed after it was written, or comes from another map)"
        ));
    }
    let field = |k: usize| record.get(k).unwrap_or("");
    let name_of = |k: usize| LEADING_COLUMNS.get(k).copied().unwrap_or("nodes_<outcome>");
    let number = |k: usize| -> Result<f64, String> {
        field(k)
            .parse::<f64>()
            .map_err(|_| format!("{}: `{}` is not a number", name_of(k), field(k)))
    };
    let optional = |k: usize| -> Result<Option<f64>, String> {
        if field(k).is_empty() {
            Ok(None)
        } else {
            number(k).map(Some)
        }
    };
    let count = |k: usize| -> Result<u32, String> {
        field(k)
            .parse::<u32>()
            .map_err(|_| format!("column {}: `{}` is not a count", k + 1, field(k)))
    };
    let surface = surface_from_name(field(0))
        .ok_or_else(|| format!("surface: `{}` is not a surface model", field(0)))?;
    let gamma_early = match (optional(5)?, optional(6)?) {
        (Some(full), Some(position)) => Some(Gamma { full, position }),
        (None, None) => None,
        _ => return Err("gamma_full_early and gamma_position_early: both or neither".into()),
    };
    let mut outcomes = OutcomeCounts::default();
    let first = LEADING_COLUMNS.len();
    for (k, slot) in outcomes.0.iter_mut().enumerate() {
        *slot = count(first + k)?;
    }
    if count(9)? != outcomes.total() {
        return Err("nodes: not the sum of the outcome counts".into());
    }
    let trailing = first + OutcomeKind::ALL.len();
    let nominal = field(trailing + 1);
    let nominal_outcome = OutcomeKind::ALL
        .iter()
        .copied()
        .find(|k| k.as_str() == nominal)
        .ok_or_else(|| format!("nominal_outcome: `{nominal}` is not an outcome"))?;
    Ok(CellResult {
        surface,
        speed_cm_s: number(1)?,
        impact_angle_deg: number(2)?,
        gamma: Gamma {
            full: number(3)?,
            position: number(4)?,
        },
        gamma_early,
        position_spread_m: number(7)?,
        outcomes,
        mean_bounces: number(trailing)?,
        nominal_outcome,
    })
}

/// Progress of [`GammaMap::run_incremental`], reported once before the
/// first cell runs and after each cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapProgress {
    /// Cells found finished in an existing file.
    pub resumed: usize,
    /// Cells finished by this run so far.
    pub computed: usize,
    /// Cells of the map.
    pub total: usize,
}

/// What [`GammaMap::run_incremental`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct MapRun {
    /// Every cell, in [`GammaMap::cells`] order.
    pub cells: Vec<CellResult>,
    /// Cells read back from an earlier run.
    pub resumed: usize,
    /// Cells computed by this run.
    pub computed: usize,
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> GammaMapError + use<> {
    let path = path.to_path_buf();
    move |source| GammaMapError::Io {
        path: path.clone(),
        source,
    }
}

fn file_error(path: &Path, line: usize, message: String) -> GammaMapError {
    GammaMapError::ResultsFile {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// The complete records of a cells file (line numbers from 1) and the
/// length of its valid part.
fn read_complete_records(
    path: &Path,
) -> Result<(Vec<(usize, csv::StringRecord)>, u64), GammaMapError> {
    let bytes = std::fs::read(path).map_err(io_error(path))?;
    complete_records(&bytes, &cells_header())
        .map_err(|(line, message)| file_error(path, line, message))
}

/// The complete records of a cells file (line numbers from 1).
pub(super) fn read_records(path: &Path) -> Result<Vec<(usize, csv::StringRecord)>, GammaMapError> {
    Ok(read_complete_records(path)?.0)
}

impl GammaMap {
    /// The contents of `spec.json`: the format, the configuration, the
    /// inputs and the resolved scenario (everything that decides a cell).
    pub fn spec_document(&self) -> Value {
        let inputs: Vec<Value> = self
            .inputs
            .iter()
            .map(|i| json!({"name": i.name.as_str(), "lo": i.lo, "hi": i.hi}))
            .collect();
        json!({
            "format": SPEC_FORMAT,
            "config": serde_json::to_value(&self.config).unwrap_or(Value::Null),
            "inputs": inputs,
            "scenario": self.scenario_json,
        })
    }

    fn spec_text(&self) -> String {
        serde_json::to_string_pretty(&self.spec_document()).unwrap_or_default() + "\n"
    }

    /// The differences between `spec.json` at `path` and this map's spec.
    fn check_spec_file(&self, path: &Path) -> Result<(), GammaMapError> {
        let text = std::fs::read_to_string(path).map_err(io_error(path))?;
        let found: Value = serde_json::from_str(&text)
            .map_err(|e| file_error(path, e.line(), format!("not valid JSON: {e}")))?;
        let expected: Value = serde_json::from_str(&self.spec_text()).unwrap_or(Value::Null);
        let mut differences = Vec::new();
        for key in ["format", "inputs", "scenario"] {
            if found.get(key) != expected.get(key) {
                differences.push(format!("{key} differs"));
            }
        }
        let (old, new) = (found.get("config"), expected.get("config"));
        if let Some(Value::Object(new)) = new {
            for (key, value) in new {
                let previous = old.and_then(|o| o.get(key));
                if previous != Some(value) {
                    differences.push(format!(
                        "{key}: {} -> {value}",
                        previous.map_or_else(|| "(missing)".into(), Value::to_string)
                    ));
                }
            }
        }
        if differences.is_empty() {
            Ok(())
        } else {
            Err(GammaMapError::SpecMismatch {
                path: path.to_path_buf(),
                differences: differences.join("; "),
            })
        }
    }

    /// The finished cells of a `cells.csv` of this map (a shard's, to be
    /// merged), in [`GammaMap::cells`] order.
    pub fn read_cells_file(&self, path: &Path) -> Result<Vec<CellResult>, GammaMapError> {
        let (mut by_key, _) = self.read_cells(path)?;
        Ok(self
            .cells()
            .iter()
            .filter_map(|k| by_key.remove(k))
            .collect())
    }

    /// The text of `spec.json`.
    pub fn spec_file_text(&self) -> String {
        self.spec_text()
    }

    /// The text of `cells.csv` holding `cells` (in the order given).
    pub fn cells_file_text(&self, cells: &[CellResult]) -> String {
        let spec = self.spec_sha256();
        let mut text = cells_header();
        for cell in cells {
            text.push_str(&format_cell(cell, &spec));
        }
        text
    }

    /// The SHA-256 of `spec.json`'s text, which every row digest covers.
    pub fn spec_sha256(&self) -> String {
        crate::result_dir::sha256_hex(self.spec_text().as_bytes())
    }

    /// The finished cells of an existing `cells.csv`, by key, and the
    /// length of its valid part.
    fn read_cells(
        &self,
        path: &Path,
    ) -> Result<(BTreeMap<CellKey, CellResult>, u64), GammaMapError> {
        let (records, valid) = read_complete_records(path)?;
        let spec = self.spec_sha256();
        let mut cells = BTreeMap::new();
        for (line, record) in records {
            let cell = parse_cell(&record, &spec).map_err(|m| file_error(path, line, m))?;
            let key = self
                .key_of(cell.surface, cell.speed_cm_s, cell.impact_angle_deg)
                .ok_or_else(|| {
                    file_error(
                        path,
                        line,
                        format!(
                            "{} {} cm/s {}° is not a cell of this map",
                            surface_name(cell.surface),
                            cell.speed_cm_s,
                            cell.impact_angle_deg
                        ),
                    )
                })?;
            if cell.outcomes.total() as usize != self.nodes_per_cell() {
                return Err(file_error(
                    path,
                    line,
                    format!(
                        "{} nodes where the level-{} grid has {}",
                        cell.outcomes.total(),
                        self.config.level,
                        self.nodes_per_cell()
                    ),
                ));
            }
            if cells.insert(key, cell).is_some() {
                return Err(file_error(path, line, "a second row for this cell".into()));
            }
        }
        Ok((cells, valid))
    }

    /// Computes the map on the current rayon pool (cells shared out by work
    /// stealing), writing `spec.json` and `cells.csv` in `directory`.
    ///
    /// Rows are appended as cells finish and flushed, so an interrupted run
    /// leaves every finished cell; at the end the file is rewritten in
    /// [`GammaMap::cells`] order. A fresh run stages its files beside an
    /// earlier run's and moves them in with its first row. With
    /// [`WriteMode::Resume`] the cells of an existing file are kept after
    /// checking that `spec.json` describes the same map (a trailing partial
    /// line is dropped) and only the others run.
    pub fn run_incremental(
        &self,
        directory: &Path,
        mode: WriteMode,
        on_progress: &(dyn Fn(MapProgress) + Sync),
    ) -> Result<MapRun, GammaMapError> {
        self.run_incremental_range(directory, mode, 0..self.cells().len(), on_progress)
    }

    /// [`Self::run_incremental`] for the cells `indices` of
    /// [`GammaMap::cells`] only (a shard, see [`crate::shard`]): `cells.csv`
    /// holds those cells, and a resumed file must hold no other.
    pub fn run_incremental_range(
        &self,
        directory: &Path,
        mode: WriteMode,
        indices: std::ops::Range<usize>,
        on_progress: &(dyn Fn(MapProgress) + Sync),
    ) -> Result<MapRun, GammaMapError> {
        let every_cell = self.cells();
        let Some(all) = every_cell.get(indices.clone()) else {
            return Err(GammaMapError::Parameter {
                name: "cells",
                value: format!("{indices:?}"),
                expected: format!("a range of the map's {} cells", every_cell.len()),
            });
        };
        std::fs::create_dir_all(directory).map_err(io_error(directory))?;
        let cells_path = directory.join(CELLS_FILE);
        let spec_path = directory.join(SPEC_FILE);
        let resume = mode == WriteMode::Resume && cells_path.exists();
        let (done, out, staged) = if resume {
            self.check_spec_file(&spec_path)?;
            let (done, valid) = self.read_cells(&cells_path)?;
            if let Some(key) = done.keys().find(|k| !all.contains(k)) {
                return Err(GammaMapError::SpecMismatch {
                    path: cells_path,
                    differences: format!(
                        "cell {key:?} is not one of this run's cells {}..{} (a row of another shard)",
                        indices.start, indices.end
                    ),
                });
            }
            let file = OpenOptions::new()
                .write(true)
                .open(&cells_path)
                .map_err(io_error(&cells_path))?;
            file.set_len(valid).map_err(io_error(&cells_path))?;
            drop(file);
            let file = OpenOptions::new()
                .append(true)
                .open(&cells_path)
                .map_err(io_error(&cells_path))?;
            let mut out = BufWriter::new(file);
            if valid == 0 {
                out.write_all(cells_header().as_bytes())
                    .and_then(|()| out.flush())
                    .map_err(io_error(&cells_path))?;
            }
            (done, out, None)
        } else {
            let staged = StagedFiles::new(directory, &[CELLS_FILE, SPEC_FILE]);
            let (cells_staged, spec_staged) = (staged.staged(0), staged.staged(1));
            std::fs::write(spec_staged, self.spec_text()).map_err(io_error(spec_staged))?;
            let file = File::create(cells_staged).map_err(io_error(cells_staged))?;
            let mut out = BufWriter::new(file);
            out.write_all(cells_header().as_bytes())
                .map_err(io_error(cells_staged))?;
            (BTreeMap::new(), out, Some(staged))
        };
        let todo: Vec<CellKey> = all
            .iter()
            .filter(|k| !done.contains_key(k))
            .copied()
            .collect();
        let resumed = done.len();
        let total = all.len();
        on_progress(MapProgress {
            resumed,
            computed: 0,
            total,
        });
        let spec = self.spec_sha256();
        let state = Mutex::new((out, BTreeMap::new(), staged));
        let poisoned = || GammaMapError::Io {
            path: cells_path.clone(),
            source: std::io::Error::other("a writer thread panicked"),
        };
        let result: Result<(), GammaMapError> = todo.par_iter().try_for_each(|&key| {
            let cell = self.cell(key)?;
            let mut guard = state.lock().map_err(|_| poisoned())?;
            let (out, computed, staged) = &mut *guard;
            out.write_all(format_cell(&cell, &spec).as_bytes())
                .and_then(|()| out.flush())
                .map_err(io_error(&cells_path))?;
            if let Some(staged) = staged.take() {
                staged
                    .move_into_place()
                    .map_err(|(path, source)| GammaMapError::Io { path, source })?;
            }
            computed.insert(key, cell);
            let count = computed.len();
            drop(guard);
            on_progress(MapProgress {
                resumed,
                computed: count,
                total,
            });
            Ok(())
        });
        let (out, computed, staged) = state.into_inner().map_err(|_| poisoned())?;
        drop(out);
        if let Some(staged) = staged {
            staged.discard();
        }
        result?;
        let computed_count = computed.len();
        let mut by_key = done;
        by_key.extend(computed);
        let cells: Vec<CellResult> = all.iter().filter_map(|k| by_key.remove(k)).collect();
        let text = self.cells_file_text(&cells);
        write_atomically(&cells_path, &text)
            .map_err(|(path, source)| GammaMapError::Io { path, source })?;
        Ok(MapRun {
            cells,
            resumed,
            computed: computed_count,
        })
    }
}
