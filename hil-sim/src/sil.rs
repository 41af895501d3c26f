//! The software-in-the-loop campaign: the flight core (`fsw-core`, f32,
//! linked natively) with the tables of `ground tables build`, uploaded
//! through the link frames; every sample's truth from the ground
//! dynamics (full bounces, the sample's restitution and rocks).
//!
//! Per sample (seeded by index; the same draws on every surface model):
//! the true deployment point is the design's plus the dispersion, the
//! navigated estimate the truth plus the navigation error; the flight
//! core decides at deployment; the truth flies the design (both
//! manoeuvres, as planned) to its outcome; at t_Δv, if the lander is still
//! in flight, the flight core decides again from its navigated state. The
//! simulator adds no logic to the decisions: they are `fsw_core::decide`
//! on the store the frames filled.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fsw_core::HostStore;

use fsw_core::{Decision, DecisionPoint, DecisionWorkspace, Reasons, decide};
use ground_harness::analyses::design::file::DesignFile;
use ground_harness::analyses::design::validate::{Validation, ValidationConfig};
use ground_harness::analyses::design::{DecisionVector, DesignProblem};
use ground_harness::analyses::flight_tables::{FlightModel, FlightTableConfig, NavigationDraws};
use ground_harness::contact::{DrawKey, OutcomeKind};
use ground_harness::table_directory::{TableDirectory, image_file_name};
use ground_harness::uplink::{LinkFaults, MemoryLink, Session, UplinkSettings};
use serde::{Deserialize, Serialize};
use tables::SurfaceModel;

/// Random stream of the navigation errors.
const NAVIGATION_STREAM: u64 = u64::from_le_bytes(*b"silnavig");

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum SilError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The tables, the design or the scenario do not fit together.
    #[error("{0}")]
    Inconsistent(String),
    /// The design model failed.
    #[error(transparent)]
    Design(#[from] ground_harness::analyses::design::DesignError),
    /// The upload failed.
    #[error(transparent)]
    Uplink(#[from] ground_harness::uplink::UplinkError),
}

/// The flight tables of a directory (`manifest.json` of `ground tables
/// build`), in manifest order.
#[derive(Debug, Clone)]
pub struct TableSet {
    /// Where they are.
    pub directory: PathBuf,
    /// (file name, image).
    pub images: Vec<(String, Vec<u8>)>,
    /// The deployment surrogate's provenance record (its settings: the
    /// scenario, the design, the build configuration).
    pub provenance: serde_json::Value,
}

impl TableSet {
    /// Reads `directory`: a finished `ground tables build` whose every
    /// file matches its manifest, each image in the slot its name and the
    /// manifest give, each with its provenance
    /// ([`ground_harness::table_directory::TableDirectory::read`]). Every
    /// decision point's surrogate and limits must be there.
    pub fn read(directory: &Path) -> Result<TableSet, SilError> {
        let set =
            TableDirectory::read(directory).map_err(|e| SilError::Inconsistent(e.to_string()))?;
        for point in tables::DecisionPoint::ALL {
            for kind in [tables::TableKind::Surrogate, tables::TableKind::Limits] {
                if set.get(kind, point.id()).is_none() {
                    return Err(SilError::Inconsistent(format!(
                        "{}: no {} in its manifest",
                        directory.display(),
                        image_file_name(kind, point.id()).unwrap_or_default()
                    )));
                }
            }
        }
        let provenance = set
            .get(
                tables::TableKind::Surrogate,
                tables::DecisionPoint::Deployment.id(),
            )
            .map(|f| f.provenance.clone())
            .unwrap_or_default();
        Ok(TableSet {
            directory: directory.to_path_buf(),
            images: set.files.into_iter().map(|f| (f.name, f.image)).collect(),
            provenance,
        })
    }

    /// The build configuration recorded in the provenance.
    pub fn build_config(&self) -> Result<FlightTableConfig, SilError> {
        serde_json::from_value(self.provenance["settings"]["config"].clone()).map_err(|e| {
            SilError::Inconsistent(format!("the tables' provenance has no build config: {e}"))
        })
    }

    /// The design's SHA-256 recorded in the provenance.
    pub fn design_sha256(&self) -> Option<&str> {
        self.provenance["settings"]["design_sha256"].as_str()
    }

    /// A store with every table uploaded through the link frames (an
    /// in-memory flight core behind `fsw_core::link::handle_frame`).
    pub fn upload(&self, faults: LinkFaults, seed: u64) -> Result<HostStore, SilError> {
        let mut link = MemoryLink::new(fsw_core::host_store(), faults, seed);
        let mut log = |_: &str| {};
        let mut session = Session::new(&mut link, UplinkSettings::default(), &mut log);
        for (_, image) in &self.images {
            session.upload(image)?;
        }
        Ok(link.store)
    }
}

/// One decision as recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionRecord {
    /// The navigated inputs given (f32 bits are kept exactly through JSON's
    /// shortest round-trip of f32 values).
    pub navigated: Vec<f32>,
    /// GO.
    pub go: bool,
    /// Reason bits.
    pub reasons: u32,
    /// Margins (miss m, speed m/s, angle deg, footprint m, settle).
    pub margins: Option<[f32; 5]>,
    /// Statistics (miss m, mean speed m/s, mean angle deg, footprint m,
    /// settle probability).
    pub statistics: Option<[f32; 5]>,
}

impl DecisionRecord {
    /// Equal bit for bit (f32 values compared by their bits).
    pub fn same_bits(&self, other: &DecisionRecord) -> bool {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let opt = |v: &Option<[f32; 5]>| v.map(|a| a.map(f32::to_bits));
        bits(&self.navigated) == bits(&other.navigated)
            && self.go == other.go
            && self.reasons == other.reasons
            && opt(&self.margins) == opt(&other.margins)
            && opt(&self.statistics) == opt(&other.statistics)
    }

    pub(crate) fn of(navigated: &[f32], decision: &Decision) -> DecisionRecord {
        DecisionRecord {
            navigated: navigated.to_vec(),
            go: decision.go,
            reasons: decision.reasons.0,
            margins: decision.margins.map(|m| {
                [
                    m.miss_distance_m,
                    m.touchdown_speed_m_s,
                    m.impact_angle_deg,
                    m.footprint_3sigma_m,
                    m.settle_probability,
                ]
            }),
            statistics: decision.statistics.map(|s| {
                [
                    s.miss_distance_m,
                    s.mean_touchdown_speed_m_s,
                    s.mean_impact_angle_deg,
                    s.footprint_3sigma_m,
                    s.settle_probability,
                ]
            }),
        }
    }
}

/// One sample of the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleRecord {
    /// The truth's surface model.
    pub surface: SurfaceModel,
    /// Sample index.
    pub index: u64,
    /// The deployment decision.
    pub deployment: DecisionRecord,
    /// The braking decision (none when the lander touched down before
    /// t_Δv).
    pub braking: Option<DecisionRecord>,
    /// GO at deployment and (when taken) at braking.
    pub combined_go: bool,
    /// Touched down on Dimorphos within the window.
    pub touched_down: bool,
    /// Settled on Dimorphos: the success.
    pub settled: bool,
    /// Touched down before the braking time.
    pub before_braking: bool,
    /// The truth's outcome.
    pub outcome: String,
    /// |surrogate − truth| per output of the deployment surrogate at the
    /// first touchdown (none without one).
    pub deployment_errors: Option<[f64; 5]>,
    /// The same for the braking surrogate.
    pub braking_errors: Option<[f64; 5]>,
}

/// Settings of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SilConfig {
    /// Samples per surface model.
    pub samples: u64,
    /// Run seed.
    pub seed: u64,
    /// Truth surface models.
    pub surfaces: Vec<SurfaceModel>,
}

/// Everything a campaign needs: the flight core's store, the truth model.
pub struct Campaign<'a> {
    store: &'a HostStore,
    problem: &'a DesignProblem,
    decision: DecisionVector,
    flight: FlightModel<'a>,
    validation: Validation<'a>,
    validation_config: ValidationConfig,
    config: SilConfig,
}

/// The f32 value of the surrogate of `point` in `store` at `x`.
fn surrogate_value(store: &HostStore, point: DecisionPoint, x: &[f32]) -> Option<[f32; 5]> {
    let surrogate = store.active_surrogate(point)?;
    let view = surrogate.view().ok()?;
    let mut out = [0.0f32; 8];
    view.evaluate(x, &mut out[..view.n_outputs()]).ok()?;
    Some([out[0], out[1], out[2], out[3], out[4]])
}

impl<'a> Campaign<'a> {
    /// A campaign of `decision` on `problem` (the design the tables were
    /// built from) with the flight core's `store`.
    pub fn new(
        store: &'a HostStore,
        problem: &'a DesignProblem,
        scenario: &ground_harness::scenario::Scenario,
        decision: DecisionVector,
        build: FlightTableConfig,
        config: SilConfig,
    ) -> Result<Self, SilError> {
        let validation_config = ValidationConfig {
            uncertainty: build.uncertainty,
            samples: config.samples,
            seed: config.seed,
        };
        Ok(Campaign {
            store,
            problem,
            decision,
            flight: FlightModel::new(problem, decision, build)?,
            validation: Validation::new(problem, scenario)?,
            validation_config,
            config,
        })
    }

    /// The navigation errors of sample `index` (the same on every surface).
    pub fn navigation(&self, index: u64) -> NavigationDraws {
        let mut rng = DrawKey::new(self.config.seed, index, 0).rng(NAVIGATION_STREAM);
        NavigationDraws::draw(&self.flight.config().navigation, &mut rng)
    }

    /// Sample `index` on `surface`.
    pub fn sample(&self, surface: SurfaceModel, index: u64) -> Result<SampleRecord, SilError> {
        let (truth, draws) = self.validation.sample_with_truth(
            &self.decision,
            &self.validation_config,
            surface,
            index,
        )?;
        let navigation = self.navigation(index);
        let nav_deployment: Vec<f32> = (0..3)
            .map(|k| (draws.offset_m[k] + navigation.deployment_position_m[k]) as f32)
            .collect();
        let mut workspace = Box::new(DecisionWorkspace::new());
        let deployment = decide(
            self.store,
            &mut workspace,
            DecisionPoint::Deployment,
            &nav_deployment,
        );
        let braking_navigated: Option<Vec<f32>> = draws.braking_state.map(|state| {
            let offsets = self.flight.braking_offsets(&state);
            (0..6)
                .map(|k| (offsets[k] + navigation.braking_state[k]) as f32)
                .collect()
        });
        let braking = braking_navigated.as_ref().map(|nav| {
            (
                nav,
                decide(self.store, &mut workspace, DecisionPoint::Braking, nav),
            )
        });
        let combined_go = deployment.go && braking.as_ref().is_none_or(|(_, d)| d.go);
        // Surrogate errors at the first touchdown.
        let truth_outputs = truth.first_touchdown.map(|t| {
            [
                t.position_m[0],
                t.position_m[1],
                t.position_m[2],
                t.speed_cm_s / 100.0,
                t.impact_angle_deg,
            ]
        });
        let uncertain = |with_deployment: bool| -> Vec<f32> {
            let mut x = Vec::new();
            if with_deployment {
                x.extend(draws.deployment_error.map(|v| v as f32));
            }
            x.extend(draws.braking_error.map(|v| v as f32));
            x.push(draws.restitution as f32);
            x
        };
        let errors = |point: DecisionPoint, navigated: &[f32]| -> Option<[f64; 5]> {
            let truth = truth_outputs?;
            let mut x = navigated.to_vec();
            x.extend(uncertain(point == DecisionPoint::Deployment));
            let value = surrogate_value(self.store, point, &x)?;
            Some(std::array::from_fn(|o| {
                (f64::from(value[o]) - truth[o]).abs()
            }))
        };
        let deployment_errors = errors(DecisionPoint::Deployment, &nav_deployment);
        let braking_errors = braking_navigated
            .as_ref()
            .and_then(|nav| errors(DecisionPoint::Braking, nav));
        Ok(SampleRecord {
            surface,
            index,
            deployment: DecisionRecord::of(&nav_deployment, &deployment),
            braking: braking.map(|(nav, d)| DecisionRecord::of(nav, &d)),
            combined_go,
            touched_down: truth.first_touchdown.is_some(),
            settled: truth.outcome == OutcomeKind::Settled,
            before_braking: truth.before_braking,
            outcome: format!("{:?}", truth.outcome),
            deployment_errors,
            braking_errors,
        })
    }

    /// Checks a record read back (a resumed row, a shard's row): both
    /// decisions re-taken from its navigated inputs must equal the
    /// recorded ones bit for bit, its combined decision must follow from
    /// them, and its truth must be self-consistent (settled only after a
    /// touchdown; no braking decision after a touchdown before braking).
    /// The truth itself is not re-propagated: that would cost what the row
    /// cost.
    pub fn verify_record(&self, record: &SampleRecord) -> Result<(), String> {
        let mut workspace = Box::new(DecisionWorkspace::new());
        let retaken = |point: DecisionPoint,
                       recorded: &DecisionRecord,
                       ws: &mut DecisionWorkspace| {
            let decision = decide(self.store, ws, point, &recorded.navigated);
            let again = DecisionRecord::of(&recorded.navigated, &decision);
            if again.same_bits(recorded) {
                Ok(())
            } else {
                Err(format!(
                    "its {} decision is not the flight core's (recorded GO {} reasons {:#x}, re-taken GO {} reasons {:#x})",
                    match point {
                        DecisionPoint::Deployment => "deployment",
                        DecisionPoint::Braking => "braking",
                    },
                    recorded.go,
                    recorded.reasons,
                    again.go,
                    again.reasons
                ))
            }
        };
        retaken(
            DecisionPoint::Deployment,
            &record.deployment,
            &mut workspace,
        )?;
        if let Some(braking) = &record.braking {
            retaken(DecisionPoint::Braking, braking, &mut workspace)?;
        }
        let combined = record.deployment.go && record.braking.as_ref().is_none_or(|b| b.go);
        if combined != record.combined_go {
            return Err(format!(
                "its combined decision (GO {}) does not follow from its decisions",
                record.combined_go
            ));
        }
        if record.settled && !record.touched_down {
            return Err("it settled without touching down".into());
        }
        if record.before_braking && record.braking.is_some() {
            return Err("it has a braking decision after touching down before braking".into());
        }
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &SilConfig {
        &self.config
    }

    /// The design problem.
    pub fn problem(&self) -> &DesignProblem {
        self.problem
    }
}

/// A confusion matrix.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Confusion {
    /// GO and settled.
    pub go_success: u64,
    /// GO and failed: a false GO.
    pub go_failure: u64,
    /// NO-GO and would have settled: a false NO-GO.
    pub no_go_success: u64,
    /// NO-GO and failed.
    pub no_go_failure: u64,
}

impl Confusion {
    fn add(&mut self, go: bool, success: bool) {
        match (go, success) {
            (true, true) => self.go_success += 1,
            (true, false) => self.go_failure += 1,
            (false, true) => self.no_go_success += 1,
            (false, false) => self.no_go_failure += 1,
        }
    }

    /// Decisions counted.
    pub fn total(&self) -> u64 {
        self.go_success + self.go_failure + self.no_go_success + self.no_go_failure
    }

    /// GO decisions.
    pub fn go(&self) -> u64 {
        self.go_success + self.go_failure
    }

    /// False GOs per GO, and its one-sided 95 % upper bound (Clopper–
    /// Pearson); with no GO, (0, 1).
    pub fn false_go_rate(&self) -> (f64, f64) {
        let n = self.go();
        if n == 0 {
            return (0.0, 1.0);
        }
        (
            self.go_failure as f64 / n as f64,
            binomial_upper_bound(self.go_failure, n, 0.05),
        )
    }

    /// False NO-GOs per NO-GO and its 95 % upper bound.
    pub fn false_no_go_rate(&self) -> (f64, f64) {
        let n = self.no_go_success + self.no_go_failure;
        if n == 0 {
            return (0.0, 1.0);
        }
        (
            self.no_go_success as f64 / n as f64,
            binomial_upper_bound(self.no_go_success, n, 0.05),
        )
    }
}

/// P(X ≤ k) for X ~ Binomial(n, p).
fn binomial_cdf(k: u64, n: u64, p: f64) -> f64 {
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return if k >= n { 1.0 } else { 0.0 };
    }
    let (ln_p, ln_q) = (p.ln(), (1.0 - p).ln());
    let mut ln_choose = 0.0f64;
    let mut total = 0.0;
    for j in 0..=k.min(n) {
        if j > 0 {
            ln_choose += ((n - j + 1) as f64).ln() - (j as f64).ln();
        }
        total += (ln_choose + j as f64 * ln_p + (n - j) as f64 * ln_q).exp();
    }
    total.min(1.0)
}

/// The one-sided upper confidence bound (level 1 − `alpha`) of a binomial
/// proportion with `k` of `n` (Clopper–Pearson: the p with P(X ≤ k) =
/// alpha), by bisection.
pub fn binomial_upper_bound(k: u64, n: u64, alpha: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    let (mut lo, mut hi) = (k as f64 / n as f64, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if binomial_cdf(k, n, mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Per output: the surrogate's error against truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorSummary {
    /// Output.
    pub name: String,
    /// Samples.
    pub samples: u64,
    /// Largest error.
    pub max: f64,
    /// Root mean square.
    pub rms: f64,
    /// The table's bound.
    pub bound: f64,
    /// Fraction within the bound.
    pub within_bound: f64,
}

/// The campaign's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SilSummary {
    /// Per (surface model, decision point: deployment, braking,
    /// combined).
    pub confusion: BTreeMap<String, Confusion>,
    /// Per decision point, over all surfaces.
    pub errors: BTreeMap<String, Vec<ErrorSummary>>,
    /// NO-GO reasons counted per decision point.
    pub reasons: BTreeMap<String, BTreeMap<String, u64>>,
    /// Samples without a braking decision (touched down before t_Δv).
    pub without_braking_decision: u64,
    /// Per decision point and margin: (min, median, max) over the
    /// decisions that computed statistics.
    pub margins: BTreeMap<String, Vec<(String, [f64; 3])>>,
}

/// Names of the margins, in `DecisionRecord::margins` order.
pub const MARGIN_NAMES: [&str; 5] = [
    "miss distance (m)",
    "touchdown speed (m/s)",
    "impact angle (deg)",
    "footprint 3σ (m)",
    "settle probability",
];

/// Names of the reason bits.
pub const REASON_NAMES: [(Reasons, &str); 16] = [
    (Reasons::NO_LIMITS, "no limits"),
    (Reasons::NO_SURROGATE, "no surrogate"),
    (Reasons::NO_SETTLE_BOUNDARY, "no settle boundary"),
    (Reasons::TABLE_MISMATCH, "table mismatch"),
    (Reasons::INPUT_COUNT, "input count"),
    (Reasons::NON_FINITE_INPUT, "non-finite input"),
    (Reasons::INPUT_OUTSIDE_BOX, "input outside the box"),
    (Reasons::NUMERICAL_FAILURE, "numerical failure"),
    (Reasons::MISS_DISTANCE, "miss distance"),
    (Reasons::MEAN_TOUCHDOWN_SPEED, "mean touchdown speed"),
    (Reasons::MEAN_IMPACT_ANGLE, "mean impact angle"),
    (Reasons::FOOTPRINT, "footprint"),
    (Reasons::SETTLE_PROBABILITY, "settle probability"),
    (Reasons::INVALID_TABLE, "invalid table"),
    (Reasons::CONDITIONED_CAPACITY, "conditioned capacity"),
    (Reasons::CORRUPTED_TABLE, "corrupted table"),
];

/// The names of the set bits of `reasons`.
pub fn reason_names(reasons: u32) -> Vec<&'static str> {
    REASON_NAMES
        .iter()
        .filter(|(r, _)| Reasons(reasons).contains(*r) && r.0 != 0)
        .map(|(_, n)| *n)
        .collect()
}

/// Output names of the surrogates.
const OUTPUT_NAMES: [&str; 5] = [
    "land_x (m)",
    "land_y (m)",
    "land_z (m)",
    "speed (m/s)",
    "angle (deg)",
];

/// Aggregate `records` (bounds: the surrogates' per point).
pub fn summarise(records: &[SampleRecord], store: &HostStore) -> SilSummary {
    let mut confusion: BTreeMap<String, Confusion> = BTreeMap::new();
    let mut reasons: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
    let mut without_braking_decision = 0;
    for r in records {
        let surface = ground_harness::analyses::gamma_map::surface_name(r.surface);
        confusion
            .entry(format!("{surface} / deployment"))
            .or_default()
            .add(r.deployment.go, r.settled);
        if let Some(b) = &r.braking {
            confusion
                .entry(format!("{surface} / braking"))
                .or_default()
                .add(b.go, r.settled);
        } else {
            without_braking_decision += 1;
        }
        confusion
            .entry(format!("{surface} / combined"))
            .or_default()
            .add(r.combined_go, r.settled);
        for (point, decision) in [
            ("deployment", Some(&r.deployment)),
            ("braking", r.braking.as_ref()),
        ] {
            if let Some(d) = decision {
                let counts = reasons.entry(point.to_string()).or_default();
                for name in reason_names(d.reasons) {
                    *counts.entry(name.to_string()).or_default() += 1;
                }
            }
        }
    }
    let mut errors = BTreeMap::new();
    for (point, name) in [
        (DecisionPoint::Deployment, "deployment"),
        (DecisionPoint::Braking, "braking"),
    ] {
        let bounds: Vec<f64> = store
            .active_surrogate(point)
            .map_or(vec![f64::INFINITY; 5], |s| {
                s.outputs.iter().map(|o| f64::from(o.error_bound)).collect()
            });
        let samples: Vec<[f64; 5]> = records
            .iter()
            .filter_map(|r| match point {
                DecisionPoint::Deployment => r.deployment_errors,
                DecisionPoint::Braking => r.braking_errors,
            })
            .collect();
        let summary: Vec<ErrorSummary> = (0..5)
            .map(|o| {
                let n = samples.len() as u64;
                let bound = bounds.get(o).copied().unwrap_or(f64::INFINITY);
                ErrorSummary {
                    name: OUTPUT_NAMES[o].to_string(),
                    samples: n,
                    max: samples.iter().map(|e| e[o]).fold(0.0, f64::max),
                    rms: if n == 0 {
                        0.0
                    } else {
                        (samples.iter().map(|e| e[o] * e[o]).sum::<f64>() / n as f64).sqrt()
                    },
                    bound,
                    within_bound: if n == 0 {
                        1.0
                    } else {
                        samples.iter().filter(|e| e[o] <= bound).count() as f64 / n as f64
                    },
                }
            })
            .collect();
        errors.insert(name.to_string(), summary);
    }
    let mut margins = BTreeMap::new();
    for (name, braking) in [("deployment", false), ("braking", true)] {
        let values: Vec<[f32; 5]> = records
            .iter()
            .filter_map(|r| {
                if braking {
                    r.braking.as_ref()?.margins
                } else {
                    r.deployment.margins
                }
            })
            .collect();
        if values.is_empty() {
            continue;
        }
        let rows = MARGIN_NAMES
            .iter()
            .enumerate()
            .map(|(k, label)| {
                let mut column: Vec<f64> = values.iter().map(|m| f64::from(m[k])).collect();
                column.sort_by(f64::total_cmp);
                let n = column.len();
                (
                    (*label).to_string(),
                    [column[0], column[n / 2], column[n - 1]],
                )
            })
            .collect();
        margins.insert(name.to_string(), rows);
    }
    SilSummary {
        confusion,
        errors,
        reasons,
        without_braking_decision,
        margins,
    }
}

/// A fault case of the campaign runner and what the flight core did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultResult {
    /// What was injected.
    pub case: String,
    /// Decisions taken under it.
    pub decisions: u64,
    /// GOs among them (must be 0).
    pub go: u64,
    /// Decisions with the expected reason.
    pub expected_reason: u64,
    /// The reason expected.
    pub reason: String,
}

/// The fault cases on the navigated states of `navigated` (per sample: the
/// deployment and braking navigated inputs): a table missing, a corrupted
/// upload, a state outside the box, NaN in the navigation.
pub fn fault_cases(
    tables: &TableSet,
    store: &HostStore,
    navigated: &[(Vec<f32>, Option<Vec<f32>>)],
) -> Result<Vec<FaultResult>, SilError> {
    let mut results = Vec::new();
    let mut run =
        |case: &str, reason: Reasons, store: &HostStore, inputs: Vec<(DecisionPoint, Vec<f32>)>| {
            let mut result = FaultResult {
                case: case.to_string(),
                decisions: 0,
                go: 0,
                expected_reason: 0,
                reason: reason_names(reason.0).join(", "),
            };
            let mut workspace = Box::new(DecisionWorkspace::new());
            for (point, x) in inputs {
                let d = decide(store, &mut workspace, point, &x);
                result.decisions += 1;
                result.go += u64::from(d.go);
                result.expected_reason += u64::from(d.reasons.contains(reason));
            }
            results.push(result);
        };
    let all_inputs = |point: DecisionPoint| -> Vec<(DecisionPoint, Vec<f32>)> {
        navigated
            .iter()
            .filter_map(|(dep, brk)| match point {
                DecisionPoint::Deployment => Some((point, dep.clone())),
                DecisionPoint::Braking => brk.clone().map(|b| (point, b)),
            })
            .collect()
    };
    // A table missing: every table but the braking surrogate.
    let missing = TableSet {
        images: tables
            .images
            .iter()
            .filter(|(name, _)| name != "surrogate_braking.bin")
            .cloned()
            .collect(),
        ..tables.clone()
    };
    let missing_store = missing.upload(LinkFaults::default(), 1)?;
    run(
        "braking surrogate missing",
        Reasons::NO_SURROGATE,
        &missing_store,
        all_inputs(DecisionPoint::Braking),
    );
    // A corrupted upload of the braking surrogate into a store that lacks
    // it: refused, the slot stays empty; and over an active one: refused,
    // the active table untouched (same decisions as before).
    let mut link = MemoryLink::new(missing_store, LinkFaults::default(), 2);
    let corrupted: Vec<u8> = tables
        .images
        .iter()
        .find(|(name, _)| name == "surrogate_braking.bin")
        .map(|(_, image)| {
            let mut image = image.clone();
            let middle = image.len() / 2;
            image[middle] ^= 0x10;
            image
        })
        .unwrap_or_default();
    {
        let mut log = |_: &str| {};
        let mut session = Session::new(&mut link, UplinkSettings::default(), &mut log);
        let key = fsw_core::store::TableKey {
            kind: tables::TableKind::Surrogate,
            table_id: DecisionPoint::Braking.id(),
        };
        let meta = tables::TableMeta {
            table_id: DecisionPoint::Braking.id(),
            table_version: 0,
            creation_time_s: 0,
            provenance_digest: [0; 32],
        };
        if session.upload_unchecked(key, &meta, &corrupted).is_ok() {
            return Err(SilError::Inconsistent(
                "a corrupted image was accepted by the flight core".into(),
            ));
        }
    }
    run(
        "corrupted braking surrogate upload",
        Reasons::NO_SURROGATE,
        &link.store,
        all_inputs(DecisionPoint::Braking),
    );
    // Outside the box: the first navigated input pushed past its upper
    // edge.
    for point in [DecisionPoint::Deployment, DecisionPoint::Braking] {
        let hi = store
            .active_surrogate(point)
            .and_then(|s| s.inputs.first().map(|i| i.hi))
            .unwrap_or(f32::MAX);
        let inputs: Vec<(DecisionPoint, Vec<f32>)> = all_inputs(point)
            .into_iter()
            .map(|(p, mut x)| {
                if let Some(first) = x.first_mut() {
                    *first = hi * 1.01 + 1.0;
                }
                (p, x)
            })
            .collect();
        run(
            &format!("{point:?} navigated state outside the box"),
            Reasons::INPUT_OUTSIDE_BOX,
            store,
            inputs,
        );
        let inputs: Vec<(DecisionPoint, Vec<f32>)> = all_inputs(point)
            .into_iter()
            .map(|(p, mut x)| {
                if let Some(last) = x.last_mut() {
                    *last = f32::NAN;
                }
                (p, x)
            })
            .collect();
        run(
            &format!("{point:?} NaN in the navigation"),
            Reasons::NON_FINITE_INPUT,
            store,
            inputs,
        );
    }
    Ok(results)
}

/// The design problem and decision of a design file.
pub fn design_of(
    path: &Path,
    scenario: &ground_harness::scenario::Scenario,
) -> Result<(DesignProblem, DecisionVector, Vec<u8>), SilError> {
    let design = DesignFile::read(path).map_err(|e| SilError::Inconsistent(e.to_string()))?;
    let problem = design
        .problem(scenario)
        .map_err(|e| SilError::Inconsistent(e.to_string()))?;
    Ok((problem, design.decision, design.bytes))
}
