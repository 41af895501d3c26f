//! `samples.csv`: one row per sample, written in sample order as samples
//! finish, and read back for a resumed run, through the `csv` crate and
//! serde ([`SampleRow`] is the row).
//!
//! Numbers are written in Rust's shortest round-trip form (`{:?}` of an
//! `f64`), so a row read back is bit for bit the result that was written.
//! A field that does not apply (a landing column of a state start, the site
//! of a sample that did not settle, a Stokes factor that does not vary) is
//! empty.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::MonteCarloError;
use super::campaign::{FirstTouchdown, SampleResult, SettledSite};
use super::draws::{DrawnStart, SampleParameters, StokesFactors};
use crate::contact::OutcomeKind;
use crate::propagation::LandingCondition;
use crate::results_file::{
    complete_records, describe_csv_error, rows_reader, shortest, shortest_optional,
};

/// Columns of `samples.csv`, units in the names. `start_*` are the drawn
/// synodic start state (from the barycentre) of a state start, `landing_*`
/// the drawn touchdown of a landing start; `final_*` the final position in
/// the synodic frame from the barycentre; `settled_*` the resting site in
/// Dimorphos' body frame (origin at its centre); `first_touchdown_*` the
/// first impact on Dimorphos. The field order of [`SampleRow`].
pub const SAMPLES_CSV_COLUMNS: [&str; 31] = [
    "sample_index",
    "restitution",
    "c20_factor",
    "c22_factor",
    "c40_factor",
    "c42_factor",
    "c44_factor",
    "start_x_m",
    "start_y_m",
    "start_z_m",
    "start_vx_m_s",
    "start_vy_m_s",
    "start_vz_m_s",
    "landing_latitude_deg",
    "landing_longitude_deg",
    "landing_speed_m_s",
    "landing_impact_angle_deg",
    "landing_azimuth_deg",
    "outcome",
    "end_time_h",
    "bounces",
    "final_x_m",
    "final_y_m",
    "final_z_m",
    "settled_latitude_deg",
    "settled_longitude_deg",
    "settled_x_m",
    "settled_y_m",
    "settled_z_m",
    "first_touchdown_speed_m_s",
    "first_touchdown_angle_deg",
];

/// One row of `samples.csv`, field by field in [`SAMPLES_CSV_COLUMNS`]
/// order (the serde view of a [`SampleResult`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct SampleRow {
    pub sample_index: u64,
    #[serde(with = "shortest")]
    pub restitution: f64,
    #[serde(with = "shortest_optional")]
    pub c20_factor: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub c22_factor: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub c40_factor: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub c42_factor: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub c44_factor: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_x_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_y_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_z_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_vx_m_s: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_vy_m_s: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub start_vz_m_s: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub landing_latitude_deg: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub landing_longitude_deg: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub landing_speed_m_s: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub landing_impact_angle_deg: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub landing_azimuth_deg: Option<f64>,
    pub outcome: OutcomeKind,
    #[serde(with = "shortest")]
    pub end_time_h: f64,
    pub bounces: u32,
    #[serde(with = "shortest")]
    pub final_x_m: f64,
    #[serde(with = "shortest")]
    pub final_y_m: f64,
    #[serde(with = "shortest")]
    pub final_z_m: f64,
    #[serde(with = "shortest_optional")]
    pub settled_latitude_deg: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub settled_longitude_deg: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub settled_x_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub settled_y_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub settled_z_m: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub first_touchdown_speed_m_s: Option<f64>,
    #[serde(with = "shortest_optional")]
    pub first_touchdown_angle_deg: Option<f64>,
}

impl From<&SampleResult> for SampleRow {
    fn from(result: &SampleResult) -> SampleRow {
        let parameters = &result.parameters;
        let [c20, c22, c40, c42, c44] = parameters.stokes.factors;
        let (state, landing) = match parameters.start {
            DrawnStart::State {
                position_m,
                velocity_m_s,
            } => {
                let [x, y, z] = position_m;
                let [vx, vy, vz] = velocity_m_s;
                (Some([x, y, z, vx, vy, vz]), None)
            }
            DrawnStart::Landing(condition) => (None, Some(condition)),
        };
        let state_at = |k: usize| state.and_then(|s| s.get(k).copied());
        let site = result.settled;
        let site_at = |k: usize| site.and_then(|s| s.position_m.get(k).copied());
        let [final_x_m, final_y_m, final_z_m] = result.final_position_m;
        SampleRow {
            sample_index: result.sample_index,
            restitution: parameters.restitution,
            c20_factor: c20,
            c22_factor: c22,
            c40_factor: c40,
            c42_factor: c42,
            c44_factor: c44,
            start_x_m: state_at(0),
            start_y_m: state_at(1),
            start_z_m: state_at(2),
            start_vx_m_s: state_at(3),
            start_vy_m_s: state_at(4),
            start_vz_m_s: state_at(5),
            landing_latitude_deg: landing.map(|c| c.latitude_deg),
            landing_longitude_deg: landing.map(|c| c.longitude_deg),
            landing_speed_m_s: landing.map(|c| c.speed_m_s),
            landing_impact_angle_deg: landing.map(|c| c.impact_angle_deg),
            landing_azimuth_deg: landing.map(|c| c.azimuth_deg),
            outcome: result.outcome,
            end_time_h: result.end_time_h,
            bounces: result.bounces,
            final_x_m,
            final_y_m,
            final_z_m,
            settled_latitude_deg: site.map(|s| s.latitude_deg),
            settled_longitude_deg: site.map(|s| s.longitude_deg),
            settled_x_m: site_at(0),
            settled_y_m: site_at(1),
            settled_z_m: site_at(2),
            first_touchdown_speed_m_s: result.first_touchdown.map(|t| t.speed_m_s),
            first_touchdown_angle_deg: result.first_touchdown.map(|t| t.impact_angle_deg),
        }
    }
}

/// All present (the values) or all absent (`None`); anything else is an error.
fn all_or_none<const N: usize>(
    values: [Option<f64>; N],
    what: &str,
) -> Result<Option<[f64; N]>, String> {
    if values.iter().all(Option::is_some) {
        Ok(Some(values.map(|v| v.unwrap_or(0.0))))
    } else if values.iter().all(Option::is_none) {
        Ok(None)
    } else {
        Err(format!("the {what} columns are partly empty"))
    }
}

impl TryFrom<SampleRow> for SampleResult {
    type Error = String;

    /// The result a row describes; refuses rows whose groups of columns are
    /// partly filled or contradict the outcome.
    fn try_from(row: SampleRow) -> Result<SampleResult, String> {
        let state = [
            row.start_x_m,
            row.start_y_m,
            row.start_z_m,
            row.start_vx_m_s,
            row.start_vy_m_s,
            row.start_vz_m_s,
        ];
        let landing = [
            row.landing_latitude_deg,
            row.landing_longitude_deg,
            row.landing_speed_m_s,
            row.landing_impact_angle_deg,
            row.landing_azimuth_deg,
        ];
        let start = match (
            all_or_none(state, "start state")?,
            all_or_none(landing, "landing")?,
        ) {
            (Some([x, y, z, vx, vy, vz]), None) => DrawnStart::State {
                position_m: [x, y, z],
                velocity_m_s: [vx, vy, vz],
            },
            (
                None,
                Some(
                    [
                        latitude_deg,
                        longitude_deg,
                        speed_m_s,
                        impact_angle_deg,
                        azimuth_deg,
                    ],
                ),
            ) => DrawnStart::Landing(LandingCondition {
                latitude_deg,
                longitude_deg,
                speed_m_s,
                impact_angle_deg,
                azimuth_deg,
            }),
            _ => {
                return Err(
                    "exactly one of the start-state and landing groups must be filled".into(),
                );
            }
        };
        let settled = match (
            all_or_none(
                [row.settled_latitude_deg, row.settled_longitude_deg],
                "settled site",
            )?,
            all_or_none(
                [row.settled_x_m, row.settled_y_m, row.settled_z_m],
                "settled position",
            )?,
        ) {
            (Some([latitude_deg, longitude_deg]), Some(position_m)) => Some(SettledSite {
                latitude_deg,
                longitude_deg,
                position_m,
            }),
            (None, None) => None,
            _ => return Err("the settled-site columns are partly empty".into()),
        };
        let first_touchdown = all_or_none(
            [row.first_touchdown_speed_m_s, row.first_touchdown_angle_deg],
            "first touchdown",
        )?
        .map(|[speed_m_s, impact_angle_deg]| FirstTouchdown {
            speed_m_s,
            impact_angle_deg,
        });
        if (row.outcome == OutcomeKind::Settled) != settled.is_some() {
            return Err("a settled sample needs its site, and only a settled one has one".into());
        }
        Ok(SampleResult {
            sample_index: row.sample_index,
            parameters: SampleParameters {
                restitution: row.restitution,
                stokes: StokesFactors {
                    factors: [
                        row.c20_factor,
                        row.c22_factor,
                        row.c40_factor,
                        row.c42_factor,
                        row.c44_factor,
                    ],
                },
                start,
            },
            outcome: row.outcome,
            end_time_h: row.end_time_h,
            bounces: row.bounces,
            final_position_m: [row.final_x_m, row.final_y_m, row.final_z_m],
            settled,
            first_touchdown,
        })
    }
}

/// A CSV writer of sample rows (no header of its own: rows only).
fn row_writer<W: Write>(out: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(out)
}

/// The header line of `samples.csv`, with its newline.
pub fn samples_csv_header() -> String {
    let mut line = SAMPLES_CSV_COLUMNS.join(",");
    line.push('\n');
    line
}

/// One row of `samples.csv`, with its newline.
pub fn format_sample_row(result: &SampleResult) -> String {
    let mut writer = row_writer(Vec::new());
    // Writing to memory cannot fail, and every field serialises.
    let _ = writer.serialize(SampleRow::from(result));
    let bytes = writer.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// A csv error as a message naming the column.
fn describe(error: &csv::Error) -> String {
    describe_csv_error(error, &SAMPLES_CSV_COLUMNS)
}

/// Parses one row of `samples.csv` (without its newline).
pub fn parse_sample_row(line: &str) -> Result<SampleResult, String> {
    let mut rows = rows_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    if !rows.read_record(&mut record).map_err(|e| describe(&e))? {
        return Err("empty row".into());
    }
    if record.len() != SAMPLES_CSV_COLUMNS.len() {
        return Err(format!(
            "expected {} comma-separated fields, found {}",
            SAMPLES_CSV_COLUMNS.len(),
            record.len()
        ));
    }
    let row: SampleRow = record.deserialize(None).map_err(|e| describe(&e))?;
    SampleResult::try_from(row)
}

/// The finished samples of an existing `samples.csv` (each with its line
/// number, from 1) and the length in bytes of its valid part (header and
/// complete rows). A trailing line without its newline (a write cut short)
/// is not part of it. The rows must be samples 0, 1, 2, … in order.
pub(super) fn read_samples_prefix(
    path: &Path,
    first_index: u64,
) -> Result<(Vec<(usize, SampleResult)>, u64), MonteCarloError> {
    let bytes = std::fs::read(path).map_err(|source| MonteCarloError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let file_error = |line: usize, message: String| MonteCarloError::SamplesFile {
        path: path.to_path_buf(),
        line,
        message,
    };
    let (records, valid) =
        complete_records(&bytes, &samples_csv_header()).map_err(|(line, m)| file_error(line, m))?;
    let mut results = Vec::with_capacity(records.len());
    for (line_number, record) in records {
        let result = if record.len() == SAMPLES_CSV_COLUMNS.len() {
            record
                .deserialize::<SampleRow>(None)
                .map_err(|e| describe(&e))
                .and_then(SampleResult::try_from)
        } else {
            Err(format!(
                "expected {} comma-separated fields, found {}",
                SAMPLES_CSV_COLUMNS.len(),
                record.len()
            ))
        }
        .map_err(|m| file_error(line_number, m))?;
        let expected = first_index + results.len() as u64;
        if result.sample_index != expected {
            return Err(file_error(
                line_number,
                format!(
                    "sample_index {} where sample {expected} was expected (rows must be in order from {first_index})",
                    result.sample_index
                ),
            ));
        }
        results.push((line_number, result));
    }
    Ok((results, valid))
}

/// The finished samples of an existing `samples.csv`, in index order (a
/// trailing partial line is ignored).
pub fn read_samples(path: &Path) -> Result<Vec<SampleResult>, MonteCarloError> {
    read_samples_from(path, 0)
}

/// The finished samples of a `samples.csv` whose rows start at sample
/// `first_index` (a shard's), in index order (a trailing partial line is
/// ignored).
pub fn read_samples_from(
    path: &Path,
    first_index: u64,
) -> Result<Vec<SampleResult>, MonteCarloError> {
    read_samples_prefix(path, first_index)
        .map(|(results, _)| results.into_iter().map(|(_, r)| r).collect())
}

/// Writes sample rows in index order whatever order they arrive in.
///
/// Each [`push`](Self::push) stores the result; whenever the next expected
/// index is present, the contiguous run from it is written and the output
/// flushed. The output therefore always holds a prefix `0..k` of the
/// samples (`first_index..k` for a resumed file), never a gap.
#[derive(Debug)]
pub struct OrderedSampleWriter<W: Write> {
    out: csv::Writer<W>,
    next_index: u64,
    pending: BTreeMap<u64, SampleResult>,
}

fn io_error(error: csv::Error) -> std::io::Error {
    match error.into_kind() {
        csv::ErrorKind::Io(error) => error,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

impl<W: Write> OrderedSampleWriter<W> {
    /// A writer whose first row will be sample `first_index`.
    pub fn new(out: W, first_index: u64) -> Self {
        Self {
            out: row_writer(out),
            next_index: first_index,
            pending: BTreeMap::new(),
        }
    }

    /// Writes the header line and flushes.
    pub fn write_header(&mut self) -> std::io::Result<()> {
        self.out
            .write_record(SAMPLES_CSV_COLUMNS)
            .map_err(io_error)?;
        self.out.flush()
    }

    /// Takes one finished sample; writes and flushes every row that is now
    /// contiguous with those already written. Returns the number of rows
    /// written. A sample already written or already pending is refused.
    pub fn push(&mut self, result: SampleResult) -> std::io::Result<usize> {
        let index = result.sample_index;
        if index < self.next_index || self.pending.contains_key(&index) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("sample {index} was handed to the samples writer twice"),
            ));
        }
        self.pending.insert(index, result);
        let mut written = 0;
        while let Some(next) = self.pending.remove(&self.next_index) {
            self.out
                .serialize(SampleRow::from(&next))
                .map_err(io_error)?;
            self.next_index += 1;
            written += 1;
        }
        if written > 0 {
            self.out.flush()?;
        }
        Ok(written)
    }

    /// Index of the next row to be written.
    pub fn next_index(&self) -> u64 {
        self.next_index
    }

    /// Samples received but waiting for an earlier one.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// Flushes the output.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// The output so far (flushed).
    pub fn get_ref(&mut self) -> std::io::Result<&W> {
        self.out.flush()?;
        Ok(self.out.get_ref())
    }

    /// The output.
    pub fn into_inner(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}
