//! `samples.csv`: one row per sample, written in sample order as samples
//! finish, and read back for a resumed run.
//!
//! Numbers are written in Rust's shortest round-trip form (`{:?}` of an
//! `f64`), so a row read back is bit for bit the result that was written.
//! A field that does not apply (a landing column of a state start, the site
//! of a sample that did not settle, a Stokes factor that does not vary) is
//! empty.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use super::MonteCarloError;
use super::campaign::{FirstTouchdown, SampleResult, SettledSite};
use super::draws::{DrawnStart, SampleParameters, StokesFactors};
use crate::contact::OutcomeKind;
use crate::propagation::LandingCondition;

/// Columns of `samples.csv`, units in the names. `start_*` are the drawn
/// synodic start state (from the barycentre) of a state start, `landing_*`
/// the drawn touchdown of a landing start; `final_*` the final position in
/// the synodic frame from the barycentre; `settled_*` the resting site in
/// Dimorphos' body frame (origin at its centre); `first_touchdown_*` the
/// first impact on Dimorphos.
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

/// The header line of `samples.csv`, with its newline.
pub fn samples_csv_header() -> String {
    let mut line = SAMPLES_CSV_COLUMNS.join(",");
    line.push('\n');
    line
}

fn number(text: &mut String, value: f64) {
    let _ = write!(text, ",{value:?}");
}

fn optional(text: &mut String, value: Option<f64>) {
    match value {
        Some(value) => number(text, value),
        None => text.push(','),
    }
}

/// One row of `samples.csv`, with its newline.
pub fn format_sample_row(result: &SampleResult) -> String {
    let mut text = result.sample_index.to_string();
    let parameters = &result.parameters;
    number(&mut text, parameters.restitution);
    for factor in parameters.stokes.factors {
        optional(&mut text, factor);
    }
    let (state, landing) = match parameters.start {
        DrawnStart::State {
            position_m,
            velocity_m_s,
        } => {
            let mut state = [0.0; 6];
            state[..3].copy_from_slice(&position_m);
            state[3..].copy_from_slice(&velocity_m_s);
            (Some(state), None)
        }
        DrawnStart::Landing(condition) => (None, Some(condition)),
    };
    for k in 0..6 {
        optional(&mut text, state.and_then(|s| s.get(k).copied()));
    }
    let landing_fields = landing.map(|c| {
        [
            c.latitude_deg,
            c.longitude_deg,
            c.speed_m_s,
            c.impact_angle_deg,
            c.azimuth_deg,
        ]
    });
    for k in 0..5 {
        optional(&mut text, landing_fields.and_then(|f| f.get(k).copied()));
    }
    let _ = write!(text, ",{}", result.outcome.as_str());
    number(&mut text, result.end_time_h);
    let _ = write!(text, ",{}", result.bounces);
    for value in result.final_position_m {
        number(&mut text, value);
    }
    let site = result.settled;
    optional(&mut text, site.map(|s| s.latitude_deg));
    optional(&mut text, site.map(|s| s.longitude_deg));
    for k in 0..3 {
        optional(&mut text, site.and_then(|s| s.position_m.get(k).copied()));
    }
    let touchdown = result.first_touchdown;
    optional(&mut text, touchdown.map(|t| t.speed_m_s));
    optional(&mut text, touchdown.map(|t| t.impact_angle_deg));
    text.push('\n');
    text
}

/// Fields of one row, read in column order.
struct Fields<'a> {
    fields: std::iter::Enumerate<std::str::Split<'a, char>>,
}

impl<'a> Fields<'a> {
    fn next(&mut self) -> Result<(&'static str, &'a str), String> {
        let (index, field) = self.fields.next().ok_or_else(|| {
            format!(
                "expected {} comma-separated fields",
                SAMPLES_CSV_COLUMNS.len()
            )
        })?;
        let name = SAMPLES_CSV_COLUMNS.get(index).copied().unwrap_or("?");
        Ok((name, field))
    }

    fn number(&mut self) -> Result<f64, String> {
        let (name, field) = self.next()?;
        field
            .parse::<f64>()
            .map_err(|_| format!("{name} = `{field}`: expected a number"))
    }

    fn optional(&mut self) -> Result<Option<f64>, String> {
        let (name, field) = self.next()?;
        if field.is_empty() {
            return Ok(None);
        }
        field
            .parse::<f64>()
            .map(Some)
            .map_err(|_| format!("{name} = `{field}`: expected a number or nothing"))
    }

    fn integer<T: std::str::FromStr>(&mut self) -> Result<T, String> {
        let (name, field) = self.next()?;
        field
            .parse::<T>()
            .map_err(|_| format!("{name} = `{field}`: expected a non-negative integer"))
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

/// Parses one row of `samples.csv` (without its newline).
pub fn parse_sample_row(line: &str) -> Result<SampleResult, String> {
    let mut fields = Fields {
        fields: line.split(',').enumerate(),
    };
    let sample_index = fields.integer::<u64>()?;
    let restitution = fields.number()?;
    let mut stokes = StokesFactors::default();
    for slot in &mut stokes.factors {
        *slot = fields.optional()?;
    }
    let mut state = [None; 6];
    for slot in &mut state {
        *slot = fields.optional()?;
    }
    let mut landing = [None; 5];
    for slot in &mut landing {
        *slot = fields.optional()?;
    }
    let start = match (
        all_or_none(state, "start state")?,
        all_or_none(landing, "landing")?,
    ) {
        (Some(s), None) => DrawnStart::State {
            position_m: [s[0], s[1], s[2]],
            velocity_m_s: [s[3], s[4], s[5]],
        },
        (None, Some(l)) => DrawnStart::Landing(LandingCondition {
            latitude_deg: l[0],
            longitude_deg: l[1],
            speed_m_s: l[2],
            impact_angle_deg: l[3],
            azimuth_deg: l[4],
        }),
        _ => return Err("exactly one of the start-state and landing groups must be filled".into()),
    };
    let (name, field) = fields.next()?;
    let outcome = OutcomeKind::ALL
        .into_iter()
        .find(|kind| kind.as_str() == field)
        .ok_or_else(|| format!("{name} = `{field}`: not an outcome kind"))?;
    let end_time_h = fields.number()?;
    let bounces = fields.integer::<u32>()?;
    let final_position_m = [fields.number()?, fields.number()?, fields.number()?];
    let latitude = fields.optional()?;
    let longitude = fields.optional()?;
    let site_position = [fields.optional()?, fields.optional()?, fields.optional()?];
    let settled = match (
        all_or_none([latitude, longitude], "settled site")?,
        all_or_none(site_position, "settled position")?,
    ) {
        (Some([latitude_deg, longitude_deg]), Some(position_m)) => Some(SettledSite {
            latitude_deg,
            longitude_deg,
            position_m,
        }),
        (None, None) => None,
        _ => return Err("the settled-site columns are partly empty".into()),
    };
    let first_touchdown = all_or_none([fields.optional()?, fields.optional()?], "first touchdown")?
        .map(|[speed_m_s, impact_angle_deg]| FirstTouchdown {
            speed_m_s,
            impact_angle_deg,
        });
    if fields.fields.next().is_some() {
        return Err(format!("more than {} fields", SAMPLES_CSV_COLUMNS.len()));
    }
    if (outcome == OutcomeKind::Settled) != settled.is_some() {
        return Err("a settled sample needs its site, and only a settled one has one".into());
    }
    Ok(SampleResult {
        sample_index,
        parameters: SampleParameters {
            restitution,
            stokes,
            start,
        },
        outcome,
        end_time_h,
        bounces,
        final_position_m,
        settled,
        first_touchdown,
    })
}

/// The finished samples of an existing `samples.csv` and the length in
/// bytes of its valid part (header and complete rows). A trailing line
/// without its newline (a write cut short) is not part of it. The rows must
/// be samples 0, 1, 2, … in order.
pub(super) fn read_samples_prefix(
    path: &Path,
) -> Result<(Vec<SampleResult>, u64), MonteCarloError> {
    let text = std::fs::read_to_string(path).map_err(|source| MonteCarloError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let header = samples_csv_header();
    let file_error = |line: usize, message: String| MonteCarloError::SamplesFile {
        path: path.to_path_buf(),
        line,
        message,
    };
    if !text.starts_with(&header) {
        if header.starts_with(&text) {
            // Empty, or the header itself was cut short.
            return Ok((Vec::new(), 0));
        }
        return Err(file_error(
            1,
            format!(
                "the header is not that of a samples file: expected `{}`",
                header.trim_end()
            ),
        ));
    }
    let mut results = Vec::new();
    let mut valid = header.len();
    let body = text.get(header.len()..).unwrap_or("");
    for (offset, chunk) in body.split_inclusive('\n').enumerate() {
        let Some(line) = chunk.strip_suffix('\n') else {
            break;
        };
        let line_number = offset + 2;
        let result = parse_sample_row(line).map_err(|m| file_error(line_number, m))?;
        let expected = results.len() as u64;
        if result.sample_index != expected {
            return Err(file_error(
                line_number,
                format!(
                    "sample_index {} where sample {expected} was expected (rows must be in order from 0)",
                    result.sample_index
                ),
            ));
        }
        results.push(result);
        valid += chunk.len();
    }
    Ok((results, valid as u64))
}

/// The finished samples of an existing `samples.csv`, in index order (a
/// trailing partial line is ignored).
pub fn read_samples(path: &Path) -> Result<Vec<SampleResult>, MonteCarloError> {
    read_samples_prefix(path).map(|(results, _)| results)
}

/// Writes sample rows in index order whatever order they arrive in.
///
/// Each [`push`](Self::push) stores the result; whenever the next expected
/// index is present, the contiguous run from it is written and the output
/// flushed. The output therefore always holds a prefix `0..k` of the
/// samples (`first_index..k` for a resumed file), never a gap.
#[derive(Debug)]
pub struct OrderedSampleWriter<W: Write> {
    out: W,
    next_index: u64,
    pending: BTreeMap<u64, SampleResult>,
}

impl<W: Write> OrderedSampleWriter<W> {
    /// A writer whose first row will be sample `first_index`.
    pub fn new(out: W, first_index: u64) -> Self {
        Self {
            out,
            next_index: first_index,
            pending: BTreeMap::new(),
        }
    }

    /// Writes the header line and flushes.
    pub fn write_header(&mut self) -> std::io::Result<()> {
        self.out.write_all(samples_csv_header().as_bytes())?;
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
            self.out.write_all(format_sample_row(&next).as_bytes())?;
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

    /// The output so far.
    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// The output.
    pub fn into_inner(self) -> W {
        self.out
    }
}
