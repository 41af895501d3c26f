//! Monte Carlo campaigns: N propagations of one landing (or release) with
//! uncertain parameters, run in parallel, written incrementally and
//! summarised as an analyst would report them (model.md §3–5).
//!
//! # Uncertain parameters
//!
//! A [`CampaignSpec`] names the nominal start and what varies:
//!
//! - the coefficient of restitution ε, uniform in a range (default the
//!   scenario's `surface.restitution`, [0.55, 0.85]) or fixed;
//! - Dimorphos' Stokes coefficients C20, C22, C40, C42, C44 (those present in
//!   its spherical-harmonics field), each multiplied by its own factor
//!   uniform in [1 − p, 1 + p]; the `S_nm` are left as they are;
//! - Gaussian errors of the start: per-axis position (m) and velocity
//!   (mm/s) for a synodic state; speed (cm/s), impact angle (deg) and
//!   azimuth (deg) for a touchdown, with the speed redrawn until positive and
//!   the impact angle redrawn until in [0°, 90°) (a truncated Gaussian);
//! - the rock model (off, or a Beta tilt distribution).
//!
//! # Randomness and determinism
//!
//! Sample `i` of run seed `s` draws its parameters from
//! `DrawKey::new(s, i, 0).rng(PARAMETER_STREAM)` in a fixed order
//! (restitution, the five Stokes factors, then the start errors), whether or
//! not each parameter is uncertain, so switching one uncertainty on does not
//! change the others' draws. The propagation request carries `(s, i)` too,
//! so the rock draws are keyed by `(s, i, impact index)` on their own stream
//! ([`crate::contact::ROCK_NORMAL_STREAM`]). A sample's result therefore
//! depends only on the spec and its index, never on the thread count or the
//! order samples finish in.
//!
//! # Files
//!
//! [`Campaign::run_incremental`] writes `spec.json` (the spec and the
//! resolved scenario) and `samples.csv`, one row per sample in index order,
//! appended and flushed as soon as the samples before it are done
//! ([`OrderedSampleWriter`]). An interrupted run leaves a valid prefix; a
//! resumed run checks the header and the spec, keeps the finished rows and
//! computes only the rest, so its file is byte for byte the uninterrupted
//! run's. Every number is written in its shortest round-trip form, so
//! reading the file back gives the same bits.
//!
//! [`CampaignStatistics`] summarises the results: the fraction of every
//! outcome kind with its binomial standard error, the settled sites'
//! latitude, longitude and position (mean ± 1σ), the final time and bounce
//! count, and the first-touchdown speed and angle.

mod campaign;
mod draws;
mod samples_csv;
mod spec;
mod statistics;

#[cfg(test)]
mod tests;

pub use campaign::{
    Campaign, CampaignProgress, CampaignRun, FirstTouchdown, SampleResult, SettledSite, WriteMode,
};
pub use draws::{DrawnStart, PARAMETER_STREAM, SampleParameters, StokesFactors, draw_parameters};
pub use samples_csv::{
    OrderedSampleWriter, SAMPLES_CSV_COLUMNS, format_sample_row, parse_sample_row, read_samples,
    read_samples_from, samples_csv_header,
};
pub use spec::{CampaignSpec, DEFAULT_SAMPLES, RestitutionSpec, StartSpec};
pub use statistics::{CampaignStatistics, OutcomeFraction, SiteStatistics, Summary};

use std::path::PathBuf;

use crate::propagation::PropagationError;

/// File name of the per-sample results.
pub const SAMPLES_FILE: &str = "samples.csv";
/// File name of the campaign spec written beside the samples.
pub const SPEC_FILE: &str = "spec.json";

/// Why a campaign could not be set up, run, written or resumed.
#[derive(Debug, thiserror::Error)]
pub enum MonteCarloError {
    /// A spec value is out of range.
    #[error("{parameter} = {value}: {expected}")]
    InvalidSpec {
        /// The parameter (as named in the spec).
        parameter: &'static str,
        /// The value given.
        value: String,
        /// What was expected (`expected …`).
        expected: String,
    },
    /// Stokes-coefficient uncertainty asked for a Dimorphos gravity model
    /// that has no coefficients.
    #[error(
        "Stokes-coefficient uncertainty needs a spherical-harmonics gravity model for Dimorphos; the scenario uses the {model} model (set bodies.dimorphos.gravity.model = \"spherical-harmonics\")"
    )]
    StokesNeedSphericalHarmonics {
        /// The model in use.
        model: &'static str,
    },
    /// The scenario's propagator could not be built.
    #[error("setting up the propagation: {0}")]
    Setup(#[source] Box<PropagationError>),
    /// One sample could not be propagated.
    #[error("sample {sample_index}: {source}")]
    Sample {
        /// The sample.
        sample_index: u64,
        /// What went wrong.
        #[source]
        source: Box<PropagationError>,
    },
    /// One sample's perturbed gravity field could not be built.
    #[error("sample {sample_index}: perturbed gravity field: {message}")]
    SampleGravity {
        /// The sample.
        sample_index: u64,
        /// What went wrong.
        message: String,
    },
    /// A truncated Gaussian kept no draw (σ far outside the validated
    /// range).
    #[error("sample {sample_index}: no {parameter} draw fell in its valid range")]
    Truncation {
        /// The sample.
        sample_index: u64,
        /// The parameter.
        parameter: &'static str,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
    /// A line of an existing samples file is not a valid row.
    #[error("{path}, line {line}: {message}")]
    SamplesFile {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The spec of a resumed run differs from the one written beside the
    /// samples.
    #[error("{path}: the campaign differs from the one being resumed: {differences}")]
    SpecMismatch {
        /// The spec file.
        path: PathBuf,
        /// The differing fields, `name: file value -> new value`.
        differences: String,
    },
}
