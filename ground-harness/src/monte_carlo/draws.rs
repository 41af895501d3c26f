//! The random parameters of one sample, from its own keyed generator.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::MonteCarloError;
use super::spec::{CampaignSpec, RestitutionSpec, StartSpec};
use crate::contact::DrawKey;
use crate::propagation::LandingCondition;

/// Stream tag of the Monte Carlo parameter draws (the ASCII bytes
/// `"mcparams"`), distinct from [`crate::contact::ROCK_NORMAL_STREAM`]: the
/// parameters of sample `i` come from
/// `DrawKey::new(run_seed, i, 0).rng(PARAMETER_STREAM)`.
pub const PARAMETER_STREAM: u64 = u64::from_le_bytes(*b"mcparams");

/// Most draws of one truncated Gaussian before giving up. With the spec's
/// limits (positive nominal speed; nominal angle in [0°, 90°) and
/// σ ≤ 180°) a draw is kept with probability at least 0.19, so the cap is
/// never reached in practice (probability below 10⁻⁹⁰).
const MAX_TRUNCATION_DRAWS: u32 = 1000;

/// Multiplicative factors drawn for Dimorphos' Stokes coefficients, in
/// the order C20, C22, C40, C42, C44; `None` where the coefficient is not
/// varied (no Stokes uncertainty, or the field's degree or order does not
/// hold it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StokesFactors {
    /// Factors on C20, C22, C40, C42, C44 (dimensionless).
    pub factors: [Option<f64>; 5],
}

impl StokesFactors {
    /// The `(n, m)` of each factor.
    pub const TERMS: [(usize, usize); 5] = [(2, 0), (2, 2), (4, 0), (4, 2), (4, 4)];
    /// Column-name stems of each factor.
    pub const NAMES: [&'static str; 5] = ["c20", "c22", "c40", "c42", "c44"];
}

/// The drawn start of one sample (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DrawnStart {
    /// A synodic state at t = 0.
    State {
        /// Position, m, from the barycentre.
        position_m: [f64; 3],
        /// Velocity, m/s.
        velocity_m_s: [f64; 3],
    },
    /// A touchdown at t = 0.
    Landing(LandingCondition),
}

/// Everything drawn for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleParameters {
    /// Coefficient of restitution ε.
    pub restitution: f64,
    /// Factors on Dimorphos' Stokes coefficients.
    pub stokes: StokesFactors,
    /// The start.
    pub start: DrawnStart,
}

/// Draws the parameters of sample `sample_index` of a campaign.
///
/// Order of the draws on the sample's generator: one uniform for the
/// restitution, five uniforms for the Stokes factors (always drawn, used
/// only where `stokes_terms_present` is true and the spec varies them),
/// then the start errors: six standard normals (x, y, z, vx, vy, vz) for a
/// state; for a touchdown the speed (redrawn until positive), the impact
/// angle (redrawn until in [0°, 90°)) and the azimuth.
///
/// `stokes_terms_present[k]` says whether the field holds term
/// [`StokesFactors::TERMS`]`[k]`.
pub fn draw_parameters(
    spec: &CampaignSpec,
    sample_index: u64,
    stokes_terms_present: [bool; 5],
) -> Result<SampleParameters, MonteCarloError> {
    let mut rng = DrawKey::new(spec.run_seed, sample_index, 0).rng(PARAMETER_STREAM);
    let u: f64 = rng.random();
    let restitution = match spec.restitution {
        RestitutionSpec::Fixed(value) => value,
        RestitutionSpec::Uniform { lower, upper } => lower + (upper - lower) * u,
    };
    let p = spec.stokes_percent * 1e-2;
    let mut stokes = StokesFactors::default();
    for (slot, present) in stokes.factors.iter_mut().zip(stokes_terms_present) {
        let u: f64 = rng.random();
        if spec.varies_stokes() && present {
            *slot = Some(1.0 + p * (2.0 * u - 1.0));
        }
    }
    let start = match spec.start {
        StartSpec::State {
            position_m,
            velocity_m_s,
            position_sigma_m,
            velocity_sigma_mm_s,
        } => {
            let position_m = position_m.map(|x| x + position_sigma_m * normal(&mut rng));
            let velocity_sigma_m_s = velocity_sigma_mm_s * 1e-3;
            let velocity_m_s = velocity_m_s.map(|v| v + velocity_sigma_m_s * normal(&mut rng));
            DrawnStart::State {
                position_m,
                velocity_m_s,
            }
        }
        StartSpec::Landing {
            condition,
            speed_sigma_cm_s,
            impact_angle_sigma_deg,
            azimuth_sigma_deg,
        } => {
            let speed_m_s = truncated(
                &mut rng,
                condition.speed_m_s,
                speed_sigma_cm_s * 1e-2,
                |v| v > 0.0,
                "landing speed",
                sample_index,
            )?;
            let impact_angle_deg = truncated(
                &mut rng,
                condition.impact_angle_deg,
                impact_angle_sigma_deg,
                |a| (0.0..90.0).contains(&a),
                "impact angle",
                sample_index,
            )?;
            let azimuth_deg = condition.azimuth_deg + azimuth_sigma_deg * normal(&mut rng);
            DrawnStart::Landing(LandingCondition {
                speed_m_s,
                impact_angle_deg,
                azimuth_deg,
                ..condition
            })
        }
    };
    Ok(SampleParameters {
        restitution,
        stokes,
        start,
    })
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// `mean + sigma · N(0, 1)`, redrawn until `keep` accepts it.
fn truncated(
    rng: &mut ChaCha8Rng,
    mean: f64,
    sigma: f64,
    keep: impl Fn(f64) -> bool,
    parameter: &'static str,
    sample_index: u64,
) -> Result<f64, MonteCarloError> {
    for _ in 0..MAX_TRUNCATION_DRAWS {
        let value = mean + sigma * normal(rng);
        if keep(value) {
            return Ok(value);
        }
    }
    Err(MonteCarloError::Truncation {
        sample_index,
        parameter,
    })
}
