//! Monte Carlo validation of a design with the true dynamics (model.md
//! §5.3): every sample draws the deployment position error, both
//! manoeuvres' magnitude and pointing errors (the robust design's
//! [`UncertaintyModel`], Gaussian truncated at 3σ), the surface's
//! restitution (uniform over the scenario's range) and, per surface model,
//! its rock draws; it flies the design with all bounces, friction and
//! settling for the window.
//!
//! A sample that touches Dimorphos before the braking time bounces on
//! without braking (the whole run is repeated from the deployment with
//! bounces and no braking manoeuvre): it is reported as "touched down
//! before braking", and counted as landed or settled by what it then did.
//! Nothing is dropped: every sample ends in exactly one outcome.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use tables::SurfaceModel;

use super::robust::{UncertaintyModel, executed_cm_s};
use super::{DecisionVector, DesignError, DesignProblem, Touchdown};
use crate::contact::{ContactParameters, DrawKey, OutcomeKind, RockModel as ContactRockModel};
use crate::monte_carlo::Summary;
use crate::propagation::{ImpactMode, Request, scenario_contact_parameters};
use crate::scenario::{RockModel, RockTilts, Scenario};
use crate::vector::{add, distance, dot, orthonormal_basis, sub};

/// Random streams of a sample's draws.
const DRAW_STREAM: u64 = u64::from_le_bytes(*b"designmc");

/// One validation campaign's settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ValidationConfig {
    /// The uncertainties.
    pub uncertainty: UncertaintyModel,
    /// Samples per design and surface model.
    pub samples: u64,
    /// Run seed.
    pub seed: u64,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            uncertainty: UncertaintyModel::default(),
            samples: 10_000,
            seed: 1,
        }
    }
}

/// One sample's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ValidationSample {
    /// Its index.
    pub index: u64,
    /// The first touchdown on Dimorphos, if any.
    pub first_touchdown: Option<Touchdown>,
    /// It touched down before the braking time (and never braked).
    pub before_braking: bool,
    /// How the run ended.
    pub outcome: OutcomeKind,
    /// Where it settled (body frame, m).
    pub settled_position_m: Option<[f64; 3]>,
}

/// A sample's draws and the true state at the braking time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleTruth {
    /// Deployment position error (synodic, m).
    pub offset_m: [f64; 3],
    /// Deployment Δv errors (magnitude %, two tilts deg).
    pub deployment_error: [f64; 3],
    /// Braking Δv errors.
    pub braking_error: [f64; 3],
    /// Restitution.
    pub restitution: f64,
    /// The synodic state at t_Δv before the braking Δv (dimensionless),
    /// when the lander was still in flight then.
    pub braking_state: Option<[f64; 6]>,
}

/// A fraction with its binomial 1σ.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fraction {
    /// Samples counted.
    pub count: usize,
    /// count / samples.
    pub fraction: f64,
    /// √(p(1 − p)/n).
    pub sigma: f64,
}

impl Fraction {
    fn of(count: usize, samples: usize) -> Fraction {
        let n = samples.max(1) as f64;
        let p = count as f64 / n;
        Fraction {
            count,
            fraction: p,
            sigma: (p * (1.0 - p) / n).sqrt(),
        }
    }
}

/// Mean and standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeanSigma {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sigma: f64,
}

impl From<Summary> for MeanSigma {
    fn from(summary: Summary) -> Self {
        MeanSigma {
            mean: summary.mean,
            sigma: summary.standard_deviation,
        }
    }
}

/// The statistics of one campaign (one design, one surface model).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ValidationStatistics {
    /// Samples.
    pub samples: usize,
    /// Touched down on Dimorphos (first touchdown exists).
    pub touched_down: Fraction,
    /// Settled on Dimorphos.
    pub settled: Fraction,
    /// Touched down before the braking time.
    pub before_braking: Fraction,
    /// Count of each final outcome.
    pub outcomes: Vec<(OutcomeKind, usize)>,
    /// First-touchdown latitude (deg).
    pub latitude_deg: Option<MeanSigma>,
    /// First-touchdown longitude (deg, circular).
    pub longitude_deg: Option<MeanSigma>,
    /// Touchdown speed at the first touchdown (cm/s).
    pub speed_cm_s: Option<MeanSigma>,
    /// Impact angle at the first touchdown (deg).
    pub impact_angle_deg: Option<MeanSigma>,
    /// 3σ semi-axes of the first touchdowns in the target's tangent plane
    /// (major, minor; m).
    pub footprint_3sigma_m: Option<(f64, f64)>,
    /// |mean first-touchdown position − target| (m).
    pub mean_miss_m: Option<f64>,
    /// Mean distance of the first touchdowns from the target (m).
    pub mean_distance_m: Option<f64>,
    /// Standard deviation of the first touchdowns per body axis (m).
    pub position_sigma_m: Option<[f64; 3]>,
}

/// How one statistic of a validation is read from its
/// [`ValidationStatistics`].
#[derive(Debug, Clone, Copy)]
pub enum StatisticValue {
    /// A count.
    Count(fn(&ValidationStatistics) -> usize),
    /// A fraction with its binomial σ (`with_sigma`: the σ also in the
    /// CSV).
    Fraction {
        /// The fraction.
        of: fn(&ValidationStatistics) -> &Fraction,
        /// Whether the CSV has its σ column.
        with_sigma: bool,
    },
    /// A mean ± 1σ, if any sample had it.
    MeanSigma(fn(&ValidationStatistics) -> Option<MeanSigma>),
    /// Two values (major × minor), if any.
    Pair(fn(&ValidationStatistics) -> Option<(f64, f64)>),
    /// One value, if any.
    Value(fn(&ValidationStatistics) -> Option<f64>),
}

/// One statistic of a validation, declared once: its CSV columns, its
/// summary-table title and how it is written. `ground design validate`
/// writes `validation.csv` and the Markdown table from [`STATISTICS`], in
/// this order (the JSON is [`ValidationStatistics`] itself).
#[derive(Debug, Clone, Copy)]
pub struct Statistic {
    /// CSV column names (units in them), one per value.
    pub csv: &'static [&'static str],
    /// Title of its column in the summary table (with the unit), or `None`
    /// when the summary does not show it.
    pub title: Option<&'static str>,
    /// Decimals in the summary.
    pub decimals: usize,
    /// Its value.
    pub value: StatisticValue,
}

/// Every statistic of a validation, in column order.
pub const STATISTICS: [Statistic; 10] = [
    Statistic {
        csv: &["samples"],
        title: None,
        decimals: 0,
        value: StatisticValue::Count(|s| s.samples),
    },
    Statistic {
        csv: &["touched_down", "touched_down_sigma"],
        title: Some("touched down"),
        decimals: 2,
        value: StatisticValue::Fraction {
            of: |s| &s.touched_down,
            with_sigma: true,
        },
    },
    Statistic {
        csv: &["settled", "settled_sigma"],
        title: Some("settled"),
        decimals: 2,
        value: StatisticValue::Fraction {
            of: |s| &s.settled,
            with_sigma: true,
        },
    },
    Statistic {
        csv: &["before_braking"],
        title: Some("before braking"),
        decimals: 2,
        value: StatisticValue::Fraction {
            of: |s| &s.before_braking,
            with_sigma: false,
        },
    },
    Statistic {
        csv: &["latitude_mean_deg", "latitude_sigma_deg"],
        title: Some("latitude (deg)"),
        decimals: 3,
        value: StatisticValue::MeanSigma(|s| s.latitude_deg),
    },
    Statistic {
        csv: &["longitude_mean_deg", "longitude_sigma_deg"],
        title: Some("longitude (deg)"),
        decimals: 3,
        value: StatisticValue::MeanSigma(|s| s.longitude_deg),
    },
    Statistic {
        csv: &["impact_angle_mean_deg", "impact_angle_sigma_deg"],
        title: Some("impact angle (deg)"),
        decimals: 3,
        value: StatisticValue::MeanSigma(|s| s.impact_angle_deg),
    },
    Statistic {
        csv: &["speed_mean_cm_s", "speed_sigma_cm_s"],
        title: Some("touchdown speed (cm/s)"),
        decimals: 3,
        value: StatisticValue::MeanSigma(|s| s.speed_cm_s),
    },
    Statistic {
        csv: &["footprint_major_3sigma_m", "footprint_minor_3sigma_m"],
        title: Some("3σ footprint (m)"),
        decimals: 1,
        value: StatisticValue::Pair(|s| s.footprint_3sigma_m),
    },
    Statistic {
        csv: &["mean_miss_m"],
        title: Some("mean miss (m)"),
        decimals: 1,
        value: StatisticValue::Value(|s| s.mean_miss_m),
    },
];

impl Statistic {
    /// Its CSV values (shortest round-trip numbers; empty when absent).
    pub fn csv_values(&self, s: &ValidationStatistics) -> Vec<String> {
        let pair = |v: Option<(f64, f64)>| {
            v.map_or([String::new(), String::new()], |(a, b)| {
                [a.to_string(), b.to_string()]
            })
        };
        match self.value {
            StatisticValue::Count(of) => vec![of(s).to_string()],
            StatisticValue::Fraction { of, with_sigma } => {
                let f = of(s);
                let mut values = vec![f.fraction.to_string()];
                if with_sigma {
                    values.push(f.sigma.to_string());
                }
                values
            }
            StatisticValue::MeanSigma(of) => pair(of(s).map(|v| (v.mean, v.sigma))).to_vec(),
            StatisticValue::Pair(of) => pair(of(s)).to_vec(),
            StatisticValue::Value(of) => vec![of(s).map_or(String::new(), |v| v.to_string())],
        }
    }

    /// Its cell in the summary table (`–` when absent).
    pub fn summary_cell(&self, s: &ValidationStatistics) -> String {
        let d = self.decimals;
        match self.value {
            StatisticValue::Count(of) => of(s).to_string(),
            StatisticValue::Fraction { of, .. } => {
                let f = of(s);
                format!("{:.d$} ± {:.d$} %", 100.0 * f.fraction, 100.0 * f.sigma)
            }
            StatisticValue::MeanSigma(of) => of(s).map_or("–".into(), |v| {
                format!("{:.d$} ± {:.d$}", v.mean, v.sigma)
            }),
            StatisticValue::Pair(of) => {
                of(s).map_or("–".into(), |(a, b)| format!("{a:.d$} × {b:.d$}"))
            }
            StatisticValue::Value(of) => of(s).map_or("–".into(), |v| format!("{v:.d$}")),
        }
    }
}

/// The rock model of a surface model with the scenario's fitted tilts.
pub fn rocks_of(tilts: &RockTilts, surface: SurfaceModel) -> Option<ContactRockModel> {
    let model = match surface {
        SurfaceModel::Smooth => RockModel::Off,
        SurfaceModel::NominalRocks => RockModel::Nominal,
        SurfaceModel::FlatRocks => RockModel::Flat,
    };
    tilts.for_model(model).map(|beta| ContactRockModel {
        alpha: beta.alpha,
        beta: beta.beta,
    })
}

/// A standard normal truncated at ±3.
pub(crate) fn truncated_normal(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let z: f64 = StandardNormal.sample(rng);
        if z.abs() <= 3.0 {
            return z;
        }
    }
}

/// A Monte Carlo campaign of one design on one surface model.
pub struct Validation<'a> {
    problem: &'a DesignProblem,
    contact: ContactParameters,
    restitution_range: (f64, f64),
    tilts: RockTilts,
}

impl<'a> Validation<'a> {
    /// The campaign of `problem` in `scenario`.
    pub fn new(problem: &'a DesignProblem, scenario: &Scenario) -> Result<Self, DesignError> {
        let restitution_range = match scenario.surface.restitution.as_slice() {
            [lo, hi] => (*lo, *hi),
            [value] => (*value, *value),
            other => {
                return Err(DesignError::Parameter {
                    name: "surface.restitution",
                    value: format!("{other:?}"),
                    expected: "one value or a range of two".into(),
                });
            }
        };
        Ok(Validation {
            problem,
            contact: scenario_contact_parameters(scenario),
            restitution_range,
            tilts: scenario.surface.rock_tilt,
        })
    }

    /// Sample `index` of `decision` on `surface`.
    pub fn sample(
        &self,
        decision: &DecisionVector,
        config: &ValidationConfig,
        surface: SurfaceModel,
        index: u64,
    ) -> Result<ValidationSample, DesignError> {
        self.sample_with_truth(decision, config, surface, index)
            .map(|(sample, _)| sample)
    }

    /// Sample `index` of `decision` on `surface`, with its draws and the
    /// true state at the braking time.
    pub fn sample_with_truth(
        &self,
        decision: &DecisionVector,
        config: &ValidationConfig,
        surface: SurfaceModel,
        index: u64,
    ) -> Result<(ValidationSample, SampleTruth), DesignError> {
        let problem = self.problem;
        let units = *problem.units();
        let mut rng =
            DrawKey::new(config.seed ^ u64::from(surface.id()), index, 0).rng(DRAW_STREAM);
        let u = &config.uncertainty;
        let mut z = || truncated_normal(&mut rng);
        let offset_m = [
            z() * u.position_3sigma_m / 3.0,
            z() * u.position_3sigma_m / 3.0,
            z() * u.position_3sigma_m / 3.0,
        ];
        let deployment_error = [
            z() * u.magnitude_3sigma_percent / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
        ];
        let braking_error = [
            z() * u.magnitude_3sigma_percent / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
            z() * u.pointing_3sigma_deg / 3.0,
        ];
        let (lo, hi) = self.restitution_range;
        let restitution = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        let propagator = problem.propagator().with_contact(ContactParameters {
            restitution,
            rocks: rocks_of(&self.tilts, surface),
            ..self.contact
        })?;
        let position = add(
            problem.deployment_position(),
            units.position_from_m(offset_m),
        );
        let velocity = problem.velocity_of_cm_s(executed_cm_s(
            &decision.deployment,
            deployment_error[0],
            deployment_error[1],
            deployment_error[2],
        ));
        let start = super::join(position, velocity);
        let braking_time = units.time_from_h(decision.braking_time_h);
        let keyed = |request: Request| Request {
            run_seed: config.seed ^ u64::from(surface.id()),
            sample_index: index,
            ..request
        };
        let first = propagator.propagate(&keyed(Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(0.0, start, braking_time)
        }))?;
        let braking_state =
            (first.outcome.kind() == OutcomeKind::InFlight).then_some(first.end_state);
        let (trajectory, before_braking) = match first.outcome.kind() {
            OutcomeKind::InFlight => {
                let mut state = first.end_state;
                let dv = problem.velocity_of_cm_s(executed_cm_s(
                    &decision.braking,
                    braking_error[0],
                    braking_error[1],
                    braking_error[2],
                ));
                for k in 0..3 {
                    state[3 + k] += dv[k];
                }
                let run = propagator.propagate(&keyed(Request::from_state(
                    braking_time,
                    state,
                    problem.window() - braking_time,
                )))?;
                (run, false)
            }
            OutcomeKind::ImpactedWithoutBounce => {
                let run = propagator.propagate(&keyed(Request::from_state(
                    0.0,
                    start,
                    problem.window(),
                )))?;
                (run, true)
            }
            _ => (first, false),
        };
        let first_touchdown = match trajectory.impacts.first() {
            Some(impact) => {
                let centre = propagator.dynamics().secondary_position();
                let body = impact.position;
                let synodic = add(body, centre);
                let v = impact.velocity_before;
                Some(problem.touchdown(
                    impact.time,
                    &[synodic[0], synodic[1], synodic[2], v[0], v[1], v[2]],
                )?)
            }
            None => None,
        };
        let settled_position_m = match trajectory.outcome {
            crate::contact::Outcome::Settled { site, .. } => {
                Some(units.position_to_m(site.position))
            }
            _ => None,
        };
        Ok((
            ValidationSample {
                index,
                first_touchdown,
                before_braking,
                outcome: trajectory.outcome.kind(),
                settled_position_m,
            },
            SampleTruth {
                offset_m,
                deployment_error,
                braking_error,
                restitution,
                braking_state,
            },
        ))
    }

    /// All samples of `decision` on `surface`, in index order (parallel on
    /// the current rayon pool; independent of the thread count).
    pub fn run(
        &self,
        decision: &DecisionVector,
        config: &ValidationConfig,
        surface: SurfaceModel,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<ValidationSample>, DesignError> {
        self.run_range(decision, config, surface, 0..config.samples, progress)
    }

    /// The samples `indices` of [`Self::run`] only (a shard's), in index
    /// order.
    pub fn run_range(
        &self,
        decision: &DecisionVector,
        config: &ValidationConfig,
        surface: SurfaceModel,
        indices: std::ops::Range<u64>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<ValidationSample>, DesignError> {
        indices
            .into_par_iter()
            .map(|index| {
                let sample = self.sample(decision, config, surface, index);
                progress();
                sample
            })
            .collect()
    }
}

/// The statistics of `samples` against `problem`'s target.
pub fn statistics(problem: &DesignProblem, samples: &[ValidationSample]) -> ValidationStatistics {
    let n = samples.len();
    let touchdowns: Vec<&Touchdown> = samples
        .iter()
        .filter_map(|s| s.first_touchdown.as_ref())
        .collect();
    let settled = samples
        .iter()
        .filter(|s| s.outcome == OutcomeKind::Settled)
        .count();
    let before = samples.iter().filter(|s| s.before_braking).count();
    let mut outcomes: Vec<(OutcomeKind, usize)> = Vec::new();
    for sample in samples {
        match outcomes
            .iter_mut()
            .find(|(kind, _)| *kind == sample.outcome)
        {
            Some((_, count)) => *count += 1,
            None => outcomes.push((sample.outcome, 1)),
        }
    }
    outcomes.sort();
    let of = |values: Vec<f64>| Summary::of(&values).map(MeanSigma::from);
    let target = problem.target_position_m();
    let (footprint, mean_miss, mean_distance) = if touchdowns.is_empty() {
        (None, None, None)
    } else {
        let count = touchdowns.len() as f64;
        let mut mean = [0.0; 3];
        for t in &touchdowns {
            for (m, p) in mean.iter_mut().zip(t.position_m) {
                *m += p / count;
            }
        }
        let surface = problem.propagator().dimorphos().surface();
        let normal = surface
            .unit_normal(problem.units().position_from_m(target))
            .unwrap_or([0.0, 0.0, 1.0]);
        let (e1, e2) = orthonormal_basis(normal);
        let (mut c11, mut c12, mut c22) = (0.0, 0.0, 0.0);
        let denominator = (touchdowns.len().max(2) - 1) as f64;
        for t in &touchdowns {
            let d = sub(t.position_m, mean);
            let (a, b) = (dot(d, e1), dot(d, e2));
            c11 += a * a / denominator;
            c12 += a * b / denominator;
            c22 += b * b / denominator;
        }
        let half_trace = 0.5 * (c11 + c22);
        let root = (0.25 * (c11 - c22) * (c11 - c22) + c12 * c12).sqrt();
        let major = (half_trace + root).max(0.0).sqrt();
        let minor = (half_trace - root).max(0.0).sqrt();
        let mean_distance = touchdowns
            .iter()
            .map(|t| distance(t.position_m, target))
            .sum::<f64>()
            / count;
        (
            Some((3.0 * major, 3.0 * minor)),
            Some(distance(mean, target)),
            Some(mean_distance),
        )
    };
    ValidationStatistics {
        samples: n,
        touched_down: Fraction::of(touchdowns.len(), n),
        settled: Fraction::of(settled, n),
        before_braking: Fraction::of(before, n),
        outcomes,
        latitude_deg: of(touchdowns.iter().map(|t| t.latitude_deg).collect()),
        longitude_deg: Summary::of_angles_deg(
            &touchdowns
                .iter()
                .map(|t| t.longitude_deg)
                .collect::<Vec<_>>(),
        )
        .map(MeanSigma::from),
        speed_cm_s: of(touchdowns.iter().map(|t| t.speed_cm_s).collect()),
        impact_angle_deg: of(touchdowns.iter().map(|t| t.impact_angle_deg).collect()),
        position_sigma_m: (touchdowns.len() > 1).then(|| {
            std::array::from_fn(|k| {
                Summary::of(
                    &touchdowns
                        .iter()
                        .map(|t| t.position_m[k])
                        .collect::<Vec<_>>(),
                )
                .map_or(0.0, |s| s.standard_deviation)
            })
        }),
        footprint_3sigma_m: footprint,
        mean_miss_m: mean_miss,
        mean_distance_m: mean_distance,
    }
}

#[cfg(test)]
mod statistic_tests {
    use super::*;

    /// Every statistic gives as many CSV values as it names columns, with
    /// and without its optional values, and the columns are unique.
    #[test]
    fn each_statistic_writes_one_value_per_column() {
        let full = ValidationStatistics {
            samples: 10,
            touched_down: Fraction::of(7, 10),
            settled: Fraction::of(5, 10),
            before_braking: Fraction::of(1, 10),
            outcomes: Vec::new(),
            latitude_deg: Some(MeanSigma {
                mean: 1.0,
                sigma: 0.5,
            }),
            longitude_deg: Some(MeanSigma {
                mean: 90.0,
                sigma: 2.0,
            }),
            speed_cm_s: Some(MeanSigma {
                mean: 6.0,
                sigma: 1.0,
            }),
            impact_angle_deg: Some(MeanSigma {
                mean: 20.0,
                sigma: 5.0,
            }),
            footprint_3sigma_m: Some((30.0, 10.0)),
            mean_miss_m: Some(4.5),
            mean_distance_m: Some(12.0),
            position_sigma_m: Some([1.0, 2.0, 3.0]),
        };
        let empty = ValidationStatistics {
            latitude_deg: None,
            longitude_deg: None,
            speed_cm_s: None,
            impact_angle_deg: None,
            footprint_3sigma_m: None,
            mean_miss_m: None,
            ..full.clone()
        };
        let mut names = std::collections::BTreeSet::new();
        for statistic in STATISTICS {
            for s in [&full, &empty] {
                assert_eq!(
                    statistic.csv_values(s).len(),
                    statistic.csv.len(),
                    "{:?}",
                    statistic.csv
                );
            }
            for name in statistic.csv {
                assert!(names.insert(*name), "{name} twice");
            }
        }
        let settled = STATISTICS
            .iter()
            .find(|s| s.csv[0] == "settled")
            .unwrap_or(&STATISTICS[0]);
        assert_eq!(settled.summary_cell(&full), "50.00 ± 15.81 %");
        assert_eq!(settled.csv_values(&full), ["0.5", "0.15811388300841897"]);
    }
}
