//! What a campaign varies, around which start, how many times.

use serde_json::{Value, json};

use super::MonteCarloError;
use crate::contact::RockModel;
use crate::propagation::{LandingCondition, scenario_contact_parameters};
use crate::scenario::Scenario;

/// Default number of samples: quick, for a first look and for tests. A
/// mission-analysis run uses a few thousand (the binomial standard error of
/// a 95 % success fraction is 0.5 % at N = 2000).
pub const DEFAULT_SAMPLES: u64 = 200;

/// Largest accepted 1σ of the impact angle, deg. The angle is redrawn until
/// it lies in [0°, 90°); up to this σ at least one draw in five is kept,
/// whatever the nominal angle.
pub const MAX_IMPACT_ANGLE_SIGMA_DEG: f64 = 180.0;

/// The coefficient of restitution of the samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RestitutionSpec {
    /// The same value for every sample, in [0, 1].
    Fixed(f64),
    /// Uniform in `[lower, upper]`, `0 ≤ lower ≤ upper ≤ 1`.
    Uniform {
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
}

/// The nominal start and its Gaussian errors (1σ, independent per
/// component, SI at this edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartSpec {
    /// A synodic state at t = 0 (from the barycentre, x towards Dimorphos, z
    /// along the orbit normal).
    State {
        /// Nominal position, m.
        position_m: [f64; 3],
        /// Nominal velocity, m/s.
        velocity_m_s: [f64; 3],
        /// 1σ of each position component, m.
        position_sigma_m: f64,
        /// 1σ of each velocity component, mm/s.
        velocity_sigma_mm_s: f64,
    },
    /// A touchdown on Dimorphos at t = 0 (the first bounce is applied at
    /// once).
    Landing {
        /// Nominal site and incoming velocity.
        condition: LandingCondition,
        /// 1σ of the touchdown speed, cm/s (redrawn until positive).
        speed_sigma_cm_s: f64,
        /// 1σ of the impact angle, deg (redrawn until in [0°, 90°)), at most
        /// [`MAX_IMPACT_ANGLE_SIGMA_DEG`].
        impact_angle_sigma_deg: f64,
        /// 1σ of the azimuth, deg.
        azimuth_sigma_deg: f64,
    },
}

/// A Monte Carlo campaign: the start, the uncertain parameters, the sample
/// count, the run seed and the span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampaignSpec {
    /// Nominal start and its errors.
    pub start: StartSpec,
    /// Coefficient of restitution.
    pub restitution: RestitutionSpec,
    /// Half-width p of the uniform factor [1 − p, 1 + p] on each of
    /// Dimorphos' C20, C22, C40, C42, C44, in percent (0 = nominal field).
    pub stokes_percent: f64,
    /// Rock model of Dimorphos' surface (`None`: smooth).
    pub rocks: Option<RockModel>,
    /// Number of samples N (indices 0..N).
    pub samples: u64,
    /// Seed of the whole run.
    pub run_seed: u64,
    /// Propagation span from the start, h.
    pub span_h: f64,
}

impl CampaignSpec {
    /// A campaign around `start` with the scenario's defaults: restitution
    /// uniform over `surface.restitution`, nominal Stokes coefficients, the
    /// scenario's rock model, [`DEFAULT_SAMPLES`] samples, run seed 1, span
    /// `outcome.final_time_h`.
    pub fn for_scenario(scenario: &Scenario, start: StartSpec) -> CampaignSpec {
        let range = &scenario.surface.restitution;
        let restitution = match range.as_slice() {
            &[lower, upper] => RestitutionSpec::Uniform { lower, upper },
            _ => RestitutionSpec::Fixed(scenario.surface.restitution_nominal),
        };
        CampaignSpec {
            start,
            restitution,
            stokes_percent: 0.0,
            rocks: scenario_contact_parameters(scenario).rocks,
            samples: DEFAULT_SAMPLES,
            run_seed: 1,
            span_h: scenario.outcome.final_time_h,
        }
    }

    /// Checks every value; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), MonteCarloError> {
        let invalid = |parameter: &'static str, value: f64, expected: &'static str| {
            Err(MonteCarloError::InvalidSpec {
                parameter,
                value: value.to_string(),
                expected,
            })
        };
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        match self.restitution {
            RestitutionSpec::Fixed(value) if !unit(value) => {
                return invalid("restitution", value, "a value in [0, 1]");
            }
            RestitutionSpec::Uniform { lower, upper } => {
                if !unit(lower) {
                    return invalid("restitution lower bound", lower, "a value in [0, 1]");
                }
                if !(unit(upper) && upper >= lower) {
                    return invalid(
                        "restitution upper bound",
                        upper,
                        "a value in [lower bound, 1]",
                    );
                }
            }
            RestitutionSpec::Fixed(_) => {}
        }
        if !(0.0..=100.0).contains(&self.stokes_percent) {
            return invalid("stokes_percent", self.stokes_percent, "a value in [0, 100]");
        }
        let sigma = |v: f64| v.is_finite() && v >= 0.0;
        match self.start {
            StartSpec::State {
                position_m,
                velocity_m_s,
                position_sigma_m,
                velocity_sigma_mm_s,
            } => {
                if let Some(&v) = position_m
                    .iter()
                    .chain(&velocity_m_s)
                    .find(|v| !v.is_finite())
                {
                    return invalid("start state", v, "finite numbers");
                }
                if !sigma(position_sigma_m) {
                    return invalid("position_sigma_m", position_sigma_m, "a finite value >= 0");
                }
                if !sigma(velocity_sigma_mm_s) {
                    return invalid(
                        "velocity_sigma_mm_s",
                        velocity_sigma_mm_s,
                        "a finite value >= 0",
                    );
                }
            }
            StartSpec::Landing {
                condition,
                speed_sigma_cm_s,
                impact_angle_sigma_deg,
                azimuth_sigma_deg,
            } => {
                if !(condition.speed_m_s.is_finite() && condition.speed_m_s > 0.0) {
                    return invalid(
                        "landing speed (m/s)",
                        condition.speed_m_s,
                        "a positive speed",
                    );
                }
                if !(condition.impact_angle_deg.is_finite()
                    && (0.0..90.0).contains(&condition.impact_angle_deg))
                {
                    return invalid(
                        "landing impact angle (deg)",
                        condition.impact_angle_deg,
                        "an angle in [0, 90)",
                    );
                }
                if !sigma(speed_sigma_cm_s) {
                    return invalid("speed_sigma_cm_s", speed_sigma_cm_s, "a finite value >= 0");
                }
                if !(sigma(impact_angle_sigma_deg)
                    && impact_angle_sigma_deg <= MAX_IMPACT_ANGLE_SIGMA_DEG)
                {
                    return invalid(
                        "impact_angle_sigma_deg",
                        impact_angle_sigma_deg,
                        "a value in [0, 180]",
                    );
                }
                if !sigma(azimuth_sigma_deg) {
                    return invalid(
                        "azimuth_sigma_deg",
                        azimuth_sigma_deg,
                        "a finite value >= 0",
                    );
                }
            }
        }
        if let Some(rocks) = &self.rocks
            && rocks.validate().is_err()
        {
            return invalid(
                "rock model alpha",
                rocks.alpha,
                "finite, positive Beta parameters",
            );
        }
        if self.samples == 0 {
            return invalid("samples", 0.0, "at least 1");
        }
        if !(self.span_h.is_finite() && self.span_h > 0.0) {
            return invalid("span_h", self.span_h, "a positive duration in hours");
        }
        Ok(())
    }

    /// Whether the Stokes coefficients vary.
    pub fn varies_stokes(&self) -> bool {
        self.stokes_percent > 0.0
    }

    /// The spec as JSON (units in the keys), for `spec.json` and the
    /// summary.
    pub fn to_json(&self) -> Value {
        let restitution = match self.restitution {
            RestitutionSpec::Fixed(value) => json!({ "fixed": value }),
            RestitutionSpec::Uniform { lower, upper } => {
                json!({ "uniform": { "lower": lower, "upper": upper } })
            }
        };
        let start = match self.start {
            StartSpec::State {
                position_m,
                velocity_m_s,
                position_sigma_m,
                velocity_sigma_mm_s,
            } => json!({ "state": {
                "position_m": position_m,
                "velocity_m_s": velocity_m_s,
                "position_sigma_m": position_sigma_m,
                "velocity_sigma_mm_s": velocity_sigma_mm_s,
            }}),
            StartSpec::Landing {
                condition,
                speed_sigma_cm_s,
                impact_angle_sigma_deg,
                azimuth_sigma_deg,
            } => json!({ "landing": {
                "latitude_deg": condition.latitude_deg,
                "longitude_deg": condition.longitude_deg,
                "speed_m_s": condition.speed_m_s,
                "impact_angle_deg": condition.impact_angle_deg,
                "azimuth_deg": condition.azimuth_deg,
                "speed_sigma_cm_s": speed_sigma_cm_s,
                "impact_angle_sigma_deg": impact_angle_sigma_deg,
                "azimuth_sigma_deg": azimuth_sigma_deg,
            }}),
        };
        let rocks = match self.rocks {
            None => Value::String("off".into()),
            Some(model) => json!({ "beta_alpha": model.alpha, "beta_beta": model.beta }),
        };
        json!({
            "start": start,
            "restitution": restitution,
            "stokes_percent": self.stokes_percent,
            "rocks": rocks,
            "samples": self.samples,
            "run_seed": self.run_seed,
            "span_h": self.span_h,
        })
    }
}
