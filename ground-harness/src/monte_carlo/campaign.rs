//! Running a campaign: one propagation per sample, in parallel, with the
//! results written as they complete.

use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rayon::prelude::*;
use serde_json::{Value, json};

use super::draws::{DrawnStart, SampleParameters, StokesFactors, draw_parameters};
use super::samples_csv::{OrderedSampleWriter, read_samples_prefix};
use super::spec::CampaignSpec;
use super::{MonteCarloError, SAMPLES_FILE, SPEC_FILE};
use crate::contact::{ContactParameters, Outcome, OutcomeKind};
use crate::dynamics::Cr3bp;
use crate::gravity::{GravityModel, StokesCoefficients};
use crate::propagation::{ImpactMode, PropagationError, Propagator, Request, Start, position};
use crate::results_file::{self, StagedFiles};
use crate::scenario::Scenario;

/// Value of the `format` key of `spec.json`.
const SPEC_FORMAT: &str = "ground monte-carlo campaign, version 1";

/// Where a settled sample came to rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettledSite {
    /// Planetocentric latitude, Dimorphos body frame, deg.
    pub latitude_deg: f64,
    /// Planetocentric longitude, deg in (−180°, 180°].
    pub longitude_deg: f64,
    /// Resting point, Dimorphos body frame (origin at its centre), m.
    pub position_m: [f64; 3],
}

/// The first touchdown on Dimorphos of a sample (for a landing start, the
/// drawn touchdown itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstTouchdown {
    /// Speed |v⁻| relative to Dimorphos, m/s.
    pub speed_m_s: f64,
    /// Impact angle between −v⁻ and the outward normal, deg.
    pub impact_angle_deg: f64,
}

/// The result of one sample, SI (exactly what `samples.csv` holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleResult {
    /// Index of the sample.
    pub sample_index: u64,
    /// What was drawn.
    pub parameters: SampleParameters,
    /// How the propagation ended.
    pub outcome: OutcomeKind,
    /// Time the outcome was decided (settling impact, escape, crash, or the
    /// end of the span), h from the start.
    pub end_time_h: f64,
    /// Impacts on Dimorphos.
    pub bounces: u32,
    /// Final position, synodic frame from the barycentre, m (a settled
    /// lander: its resting point).
    pub final_position_m: [f64; 3],
    /// Resting site, for a settled sample.
    pub settled: Option<SettledSite>,
    /// First touchdown on Dimorphos, if any.
    pub first_touchdown: Option<FirstTouchdown>,
}

impl SampleResult {
    /// The final position relative to the point `origin_m` (synodic axes,
    /// m from the barycentre; Dimorphos' centre for a Dimorphos-centred
    /// view), m.
    pub fn final_position_relative_to_m(&self, origin_m: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| self.final_position_m[k] - origin_m[k])
    }
}

pub use crate::results_file::WriteMode;

/// Progress of [`Campaign::run_incremental`], reported once before the
/// first sample runs and after each sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CampaignProgress {
    /// Samples found finished in an existing file.
    pub resumed: u64,
    /// Samples finished by this run so far.
    pub computed: u64,
    /// Samples of the campaign, N.
    pub total: u64,
}

/// What [`Campaign::run_incremental`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignRun {
    /// Every sample's result, in index order (those read back and those
    /// computed).
    pub results: Vec<SampleResult>,
    /// Samples found finished in an existing file.
    pub resumed_samples: u64,
    /// Samples computed by this run.
    pub computed_samples: u64,
    /// The samples file.
    pub samples_path: PathBuf,
    /// The spec file.
    pub spec_path: PathBuf,
}

/// A campaign ready to run: the spec, the scenario's propagator with the
/// campaign's rock model, and Dimorphos' nominal Stokes coefficients when
/// they vary.
#[derive(Debug, Clone)]
pub struct Campaign {
    spec: CampaignSpec,
    propagator: Propagator,
    contact: ContactParameters,
    stokes: Option<StokesCoefficients>,
    stokes_terms_present: [bool; 5],
    span: f64,
    scenario_json: Value,
}

impl Campaign {
    /// Prepares `spec` in `scenario`. Fails on an invalid spec, on a
    /// scenario that cannot be propagated, and on Stokes uncertainty with a
    /// Dimorphos gravity model that is not spherical harmonics.
    pub fn new(scenario: &Scenario, spec: CampaignSpec) -> Result<Campaign, MonteCarloError> {
        spec.validate()?;
        let base =
            Propagator::from_scenario(scenario).map_err(|e| MonteCarloError::Setup(Box::new(e)))?;
        let contact = ContactParameters {
            rocks: spec.rocks,
            ..*base.dimorphos().parameters()
        };
        let propagator = base
            .with_contact(contact)
            .map_err(|e| MonteCarloError::Setup(Box::new(e)))?;
        let stokes = if spec.varies_stokes() {
            match propagator.dynamics().secondary_gravity() {
                GravityModel::SphericalHarmonics(field) => Some(field.coefficients().clone()),
                GravityModel::PointMass => {
                    return Err(MonteCarloError::StokesNeedSphericalHarmonics {
                        model: "point-mass",
                    });
                }
                GravityModel::Ellipsoid(_) => {
                    return Err(MonteCarloError::StokesNeedSphericalHarmonics {
                        model: "ellipsoid",
                    });
                }
            }
        } else {
            None
        };
        let stokes_terms_present = StokesFactors::TERMS.map(|(n, m)| {
            stokes
                .as_ref()
                .is_some_and(|c| n <= c.degree() && m <= n.min(c.order()))
        });
        let scenario_json =
            serde_json::to_value(scenario).map_err(|e| MonteCarloError::InvalidSpec {
                parameter: "scenario",
                value: e.to_string(),
                expected: "expected a scenario that serialises to JSON".into(),
            })?;
        let span = propagator.units().time_from_h(spec.span_h);
        Ok(Campaign {
            spec,
            propagator,
            contact,
            stokes,
            stokes_terms_present,
            span,
            scenario_json,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &CampaignSpec {
        &self.spec
    }

    /// The nominal propagator (the campaign's rock model, the scenario's
    /// nominal restitution and gravity).
    pub fn propagator(&self) -> &Propagator {
        &self.propagator
    }

    /// Which of C20, C22, C40, C42, C44 vary (all `false` without Stokes
    /// uncertainty).
    pub fn stokes_terms_varied(&self) -> [bool; 5] {
        self.stokes_terms_present
    }

    /// The parameters of sample `sample_index` (no propagation).
    pub fn draw(&self, sample_index: u64) -> Result<SampleParameters, MonteCarloError> {
        draw_parameters(&self.spec, sample_index, self.stokes_terms_present)
    }

    /// Draws and propagates sample `sample_index`.
    pub fn run_sample(&self, sample_index: u64) -> Result<SampleResult, MonteCarloError> {
        let parameters = self.draw(sample_index)?;
        let sample_error = |source: PropagationError| MonteCarloError::Sample {
            sample_index,
            source: Box::new(source),
        };
        let contact = ContactParameters {
            restitution: parameters.restitution,
            ..self.contact
        };
        let mut propagator = self
            .propagator
            .with_contact(contact)
            .map_err(sample_error)?;
        if let Some(nominal) = &self.stokes {
            propagator = propagator.with_dynamics(self.perturbed_dynamics(
                nominal,
                &parameters.stokes,
                sample_index,
            )?);
        }
        let units = *self.propagator.units();
        let start = match parameters.start {
            DrawnStart::State {
                position_m,
                velocity_m_s,
            } => {
                let r = units.position_from_m(position_m);
                let v = units.velocity_from_m_s(velocity_m_s);
                Start::State {
                    t0: 0.0,
                    state: [r[0], r[1], r[2], v[0], v[1], v[2]],
                }
            }
            DrawnStart::Landing(condition) => Start::Landing { t0: 0.0, condition },
        };
        let request = Request {
            start,
            span: self.span,
            impacts: ImpactMode::Bounce,
            stop_at_deployment_distance: false,
            sample_interval: None,
            run_seed: self.spec.run_seed,
            sample_index,
        };
        let trajectory = propagator.propagate(&request).map_err(sample_error)?;
        let outcome = trajectory.outcome;
        let settled = match outcome {
            Outcome::Settled { site, .. } => Some(SettledSite {
                latitude_deg: site.coordinates.latitude_deg(),
                longitude_deg: site.coordinates.longitude_deg(),
                position_m: units.position_to_m(site.position),
            }),
            _ => None,
        };
        let first_touchdown = trajectory.impacts.first().map(|impact| FirstTouchdown {
            speed_m_s: units.speed_to_m_s(impact.speed_before),
            impact_angle_deg: impact.impact_angle_deg(),
        });
        Ok(SampleResult {
            sample_index,
            parameters,
            outcome: outcome.kind(),
            end_time_h: units.time_to_h(outcome.time()),
            bounces: outcome.bounces(),
            final_position_m: units.position_to_m(position(&trajectory.end_state)),
            settled,
            first_touchdown,
        })
    }

    fn perturbed_dynamics(
        &self,
        nominal: &StokesCoefficients,
        factors: &StokesFactors,
        sample_index: u64,
    ) -> Result<Cr3bp, MonteCarloError> {
        let gravity_error = |message: String| MonteCarloError::SampleGravity {
            sample_index,
            message,
        };
        let mut coefficients = nominal.clone();
        for (&(n, m), factor) in StokesFactors::TERMS.iter().zip(factors.factors) {
            if let Some(factor) = factor {
                coefficients
                    .set(n, m, nominal.cosine(n, m) * factor, nominal.sine(n, m))
                    .map_err(|e| gravity_error(e.to_string()))?;
            }
        }
        let dynamics = self.propagator.dynamics();
        Cr3bp::new(
            dynamics.mu(),
            dynamics.primary_gravity().clone(),
            GravityModel::spherical_harmonics(coefficients),
            dynamics.primary_spin(),
        )
        .map_err(|e| gravity_error(e.to_string()))
    }

    /// Runs the samples `indices` on the current rayon pool (call inside
    /// `ThreadPool::install` to choose the pool) and hands each result to
    /// `on_result` as it completes, in whatever order. Stops at the first
    /// error of a sample or of `on_result`.
    pub fn run_samples<F>(&self, indices: Range<u64>, on_result: F) -> Result<(), MonteCarloError>
    where
        F: Fn(SampleResult) -> Result<(), MonteCarloError> + Sync + Send,
    {
        indices
            .into_par_iter()
            .try_for_each(|index| on_result(self.run_sample(index)?))
    }

    /// Every sample's result in index order, on the current rayon pool,
    /// without writing anything.
    pub fn run_all(&self) -> Result<Vec<SampleResult>, MonteCarloError> {
        (0..self.spec.samples)
            .into_par_iter()
            .map(|index| self.run_sample(index))
            .collect()
    }

    /// The contents of `spec.json`: a format tag, the spec and the resolved
    /// scenario.
    pub fn spec_document(&self) -> Value {
        json!({
            "format": SPEC_FORMAT,
            "spec": self.spec.to_json(),
            "scenario": self.scenario_json,
        })
    }

    /// Runs the campaign on the current rayon pool, writing `spec.json` and
    /// `samples.csv` in `directory` (created if missing). Rows are appended
    /// in sample order as soon as every earlier sample is done, and the file
    /// is flushed each time, so an interrupted run leaves a valid prefix.
    ///
    /// A fresh run writes its files beside any existing ones
    /// (`samples.csv.new`, `spec.json.new`) and moves them into place when
    /// its first row is written: a run that fails before finishing a sample
    /// leaves an earlier campaign's files as they were. With
    /// [`WriteMode::Resume`] the finished rows of an existing file are kept
    /// (a trailing partial line is dropped) after checking that each row's
    /// drawn parameters are, bit for bit, those this campaign draws for its
    /// index; only the remaining samples run. `spec.json` is always written
    /// atomically (a new file renamed over the old). `on_progress` is
    /// called once before the first sample and after each one.
    pub fn run_incremental(
        &self,
        directory: &Path,
        mode: WriteMode,
        on_progress: &(dyn Fn(CampaignProgress) + Sync),
    ) -> Result<CampaignRun, MonteCarloError> {
        self.run_incremental_range(directory, mode, 0..self.spec.samples, on_progress)
    }

    /// [`Self::run_incremental`] for the samples `indices` only (a shard,
    /// see [`crate::shard`]): `samples.csv` holds the rows of `indices`,
    /// from its first; a resumed file must start there. The progress
    /// counts are those of `indices`.
    pub fn run_incremental_range(
        &self,
        directory: &Path,
        mode: WriteMode,
        indices: Range<u64>,
        on_progress: &(dyn Fn(CampaignProgress) + Sync),
    ) -> Result<CampaignRun, MonteCarloError> {
        if indices.start > indices.end || indices.end > self.spec.samples {
            return Err(MonteCarloError::InvalidSpec {
                parameter: "samples",
                value: format!("{indices:?}"),
                expected: format!(
                    "expected a range of the campaign's {} samples",
                    self.spec.samples
                ),
            });
        }
        std::fs::create_dir_all(directory).map_err(io_error(directory))?;
        let samples_path = directory.join(SAMPLES_FILE);
        let spec_path = directory.join(SPEC_FILE);
        let resume = mode == WriteMode::Resume && samples_path.exists();
        let (existing, writer, staged) = if resume {
            self.check_spec_file(&spec_path)?;
            let (existing, valid_bytes) = read_samples_prefix(&samples_path, indices.start)?;
            let finished = existing.len() as u64;
            if finished > indices.end - indices.start {
                return Err(MonteCarloError::SpecMismatch {
                    path: samples_path,
                    differences: format!(
                        "samples: the file holds {finished} finished samples, more than the {} asked for",
                        indices.end - indices.start
                    ),
                });
            }
            self.check_resumed_draws(&samples_path, &existing)?;
            let file = OpenOptions::new()
                .write(true)
                .open(&samples_path)
                .map_err(io_error(&samples_path))?;
            file.set_len(valid_bytes).map_err(io_error(&samples_path))?;
            drop(file);
            let file = OpenOptions::new()
                .append(true)
                .open(&samples_path)
                .map_err(io_error(&samples_path))?;
            write_atomically(&spec_path, &self.spec_text()?)?;
            let existing: Vec<SampleResult> = existing.into_iter().map(|(_, r)| r).collect();
            let mut writer =
                OrderedSampleWriter::new(BufWriter::new(file), indices.start + finished);
            if valid_bytes == 0 {
                writer.write_header().map_err(io_error(&samples_path))?;
            }
            (existing, writer, None)
        } else {
            let staged = StagedFiles::new(directory, &[SAMPLES_FILE, SPEC_FILE]);
            let (samples_staged, spec_staged) = (staged.staged(0), staged.staged(1));
            std::fs::write(spec_staged, self.spec_text()?).map_err(io_error(spec_staged))?;
            let file = File::create(samples_staged).map_err(io_error(samples_staged))?;
            let mut writer = OrderedSampleWriter::new(BufWriter::new(file), indices.start);
            writer.write_header().map_err(io_error(samples_staged))?;
            (Vec::new(), writer, Some(staged))
        };
        let resumed_samples = existing.len() as u64;
        let total = indices.end - indices.start;
        on_progress(CampaignProgress {
            resumed: resumed_samples,
            computed: 0,
            total,
        });
        let state = Mutex::new((writer, Vec::new(), staged));
        let result = self.run_samples(indices.start + resumed_samples..indices.end, |sample| {
            let mut guard = state.lock().map_err(|_| MonteCarloError::Io {
                path: samples_path.clone(),
                source: std::io::Error::other("a writer thread panicked"),
            })?;
            let (writer, computed, staged) = &mut *guard;
            let written = writer.push(sample).map_err(io_error(&samples_path))?;
            if written > 0
                && let Some(staged) = staged.take()
            {
                staged
                    .move_into_place()
                    .map_err(|(path, source)| MonteCarloError::Io { path, source })?;
            }
            computed.push(sample);
            let computed = computed.len() as u64;
            drop(guard);
            on_progress(CampaignProgress {
                resumed: resumed_samples,
                computed,
                total,
            });
            Ok(())
        });
        let (mut writer, mut computed, staged) =
            state.into_inner().map_err(|_| MonteCarloError::Io {
                path: samples_path.clone(),
                source: std::io::Error::other("a writer thread panicked"),
            })?;
        writer.flush().map_err(io_error(&samples_path))?;
        drop(writer);
        if let Some(staged) = staged {
            // Nothing was finished: the earlier files stay as they were.
            staged.discard();
        }
        result?;
        computed.sort_by_key(|s| s.sample_index);
        let computed_samples = computed.len() as u64;
        let mut results = existing;
        results.extend(computed);
        Ok(CampaignRun {
            results,
            resumed_samples,
            computed_samples,
            samples_path,
            spec_path,
        })
    }

    /// The text of `spec.json`.
    pub fn spec_text(&self) -> Result<String, MonteCarloError> {
        serde_json::to_string_pretty(&self.spec_document())
            .map(|text| text + "\n")
            .map_err(|e| MonteCarloError::InvalidSpec {
                parameter: "spec",
                value: e.to_string(),
                expected: "expected a spec that serialises to JSON".into(),
            })
    }

    /// Checks that each resumed row holds the parameters this campaign
    /// draws for its index (bit for bit): rows copied from another
    /// campaign, mixed from two seeds or edited are refused, naming the line.
    fn check_resumed_draws(
        &self,
        path: &Path,
        rows: &[(usize, SampleResult)],
    ) -> Result<(), MonteCarloError> {
        for (line, row) in rows {
            let drawn = self.draw(row.sample_index)?;
            if let Some(field) = first_difference(&drawn, &row.parameters) {
                return Err(MonteCarloError::SamplesFile {
                    path: path.to_path_buf(),
                    line: *line,
                    message: format!(
                        "sample {}: {field} is not what this campaign (run seed {}) draws for it; \
                         the row comes from another campaign or was edited",
                        row.sample_index, self.spec.run_seed
                    ),
                });
            }
        }
        Ok(())
    }

    /// Checks that `spec.json` at `path` describes this campaign (the
    /// sample count aside).
    fn check_spec_file(&self, path: &Path) -> Result<(), MonteCarloError> {
        let text = std::fs::read_to_string(path).map_err(|source| MonteCarloError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let found: Value =
            serde_json::from_str(&text).map_err(|e| MonteCarloError::SamplesFile {
                path: path.to_path_buf(),
                line: e.line(),
                message: format!("not valid JSON: {e}"),
            })?;
        // Compare after the same text round trip the file went through, so
        // that the JSON parser's float rounding cannot make equal values
        // differ.
        let expected = serde_json::to_string(&self.spec_document())
            .ok()
            .and_then(|text| serde_json::from_str::<Value>(&text).ok())
            .unwrap_or_else(|| self.spec_document());
        let mut differences = Vec::new();
        if found.get("format") != expected.get("format") {
            differences.push(format!(
                "format: {} -> {}",
                show(found.get("format")),
                show(expected.get("format"))
            ));
        }
        let keys = [
            "start",
            "restitution",
            "stokes_percent",
            "rocks",
            "run_seed",
            "span_h",
        ];
        for key in keys {
            let old = found.get("spec").and_then(|s| s.get(key));
            let new = expected.get("spec").and_then(|s| s.get(key));
            if old != new {
                differences.push(format!("{key}: {} -> {}", show(old), show(new)));
            }
        }
        if found.get("scenario") != expected.get("scenario") {
            differences.push("scenario: the resolved scenario parameters differ".into());
        }
        if differences.is_empty() {
            Ok(())
        } else {
            Err(MonteCarloError::SpecMismatch {
                path: path.to_path_buf(),
                differences: differences.join("; "),
            })
        }
    }
}

fn show(value: Option<&Value>) -> String {
    value.map_or_else(|| "(missing)".into(), Value::to_string)
}

/// An I/O error on `path`.
fn io_error(path: &Path) -> impl Fn(std::io::Error) -> MonteCarloError + use<> {
    let path = path.to_path_buf();
    move |source| MonteCarloError::Io {
        path: path.clone(),
        source,
    }
}

/// [`results_file::write_atomically`] with the campaign's error.
fn write_atomically(path: &Path, text: &str) -> Result<(), MonteCarloError> {
    results_file::write_atomically(path, text)
        .map_err(|(path, source)| MonteCarloError::Io { path, source })
}

/// The first drawn parameter whose bits differ between `drawn` and `found`.
fn first_difference(drawn: &SampleParameters, found: &SampleParameters) -> Option<String> {
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    let describe = |name: &str, a: f64, b: f64| format!("{name} {b:?} (drawn: {a:?})");
    if !same(drawn.restitution, found.restitution) {
        return Some(describe(
            "restitution",
            drawn.restitution,
            found.restitution,
        ));
    }
    for ((name, a), b) in StokesFactors::NAMES
        .iter()
        .zip(drawn.stokes.factors)
        .zip(found.stokes.factors)
    {
        match (a, b) {
            (Some(a), Some(b)) if same(a, b) => {}
            (None, None) => {}
            (a, b) => {
                return Some(format!("{name}_factor {b:?} (drawn: {a:?})"));
            }
        }
    }
    match (drawn.start, found.start) {
        (
            DrawnStart::State {
                position_m: pa,
                velocity_m_s: va,
            },
            DrawnStart::State {
                position_m: pb,
                velocity_m_s: vb,
            },
        ) => {
            let names = [
                "start_x_m",
                "start_y_m",
                "start_z_m",
                "start_vx_m_s",
                "start_vy_m_s",
                "start_vz_m_s",
            ];
            let a = pa.iter().chain(&va);
            let b = pb.iter().chain(&vb);
            names
                .iter()
                .zip(a.zip(b))
                .find(|(_, (a, b))| !same(**a, **b))
                .map(|(name, (a, b))| describe(name, *a, *b))
        }
        (DrawnStart::Landing(a), DrawnStart::Landing(b)) => [
            ("landing_latitude_deg", a.latitude_deg, b.latitude_deg),
            ("landing_longitude_deg", a.longitude_deg, b.longitude_deg),
            ("landing_speed_m_s", a.speed_m_s, b.speed_m_s),
            (
                "landing_impact_angle_deg",
                a.impact_angle_deg,
                b.impact_angle_deg,
            ),
            ("landing_azimuth_deg", a.azimuth_deg, b.azimuth_deg),
        ]
        .into_iter()
        .find(|(_, a, b)| !same(*a, *b))
        .map(|(name, a, b)| describe(name, a, b)),
        _ => Some("the kind of start (state or landing)".to_string()),
    }
}
