//! The parameters of a scenario as written in its TOML file, section by
//! section. Units are in the field names; see the embedded
//! `didymos-post-impact.toml` for a commented example of every field.

use serde::{Deserialize, Serialize};

use super::measured::Measured;

/// Physical parameters of the binary (TOML section `[system]`).
///
/// The CR3BP takes its length and time units from `separation_m` and
/// `period_h`; `mass_kg` is reported beside the effective `GM = n²L³` but
/// does not enter the dynamics (see [`crate::units`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemParameters {
    /// Total mass of Didymos and Dimorphos (kg).
    pub mass_kg: Measured<f64>,
    /// Mass ratio `μ = m_Dimorphos / (m_Didymos + m_Dimorphos)`, in (0, 0.5].
    pub mass_ratio: Measured<f64>,
    /// Distance between the bodies' centres of mass (m): the length unit `L`.
    pub separation_m: Measured<f64>,
    /// Period of the circular mutual orbit (h): the time unit is `P/(2π)`.
    pub period_h: Measured<f64>,
}

/// The two bodies (TOML section `[bodies]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bodies {
    /// The primary, Didymos (`[bodies.didymos]`).
    pub didymos: PrimaryParameters,
    /// The secondary, Dimorphos (`[bodies.dimorphos]`).
    pub dimorphos: SecondaryParameters,
}

fn default_true() -> bool {
    true
}

/// Didymos: shape, spin and gravity model (`[bodies.didymos]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimaryParameters {
    /// Full axes `[2a, 2b, 2c]` of the ellipsoidal shape (m), longest first:
    /// along the body x, y, z axes, z the spin axis (the orbit normal).
    pub extents_m: Measured<Vec<f64>>,
    /// Sidereal rotation period (h), prograde about the orbit normal. The
    /// body frame turns relative to the synodic frame at `2π/P_rot − n`.
    pub rotation_period_h: Measured<f64>,
    /// Angle of the body x axis from the synodic x axis at `t = 0` (deg,
    /// positive about +z). Default 0.
    #[serde(default)]
    pub initial_phase_deg: f64,
    /// Whether Didymos spins; `false` freezes it in the synodic frame at
    /// `initial_phase_deg` (the source paper's simplification, model.md §6).
    /// Default `true`.
    #[serde(default = "default_true")]
    pub spinning: bool,
    /// Gravity model (`[bodies.didymos.gravity]`).
    pub gravity: GravitySpec,
}

/// Dimorphos: shape and gravity model (`[bodies.dimorphos]`). Tidally locked:
/// its body axes are the synodic axes, long axis along x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SecondaryParameters {
    /// Full axes `[2a, 2b, 2c]` of the ellipsoidal shape (m), longest first:
    /// along the synodic x, y, z axes. Also the contact surface.
    pub extents_m: Measured<Vec<f64>>,
    /// Gravity model (`[bodies.dimorphos.gravity]`).
    pub gravity: GravitySpec,
}

/// Which gravity model a body uses (`model = "…"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GravityKind {
    /// `"point-mass"`.
    PointMass,
    /// `"spherical-harmonics"`: a series of unnormalised Stokes coefficients.
    SphericalHarmonics,
    /// `"ellipsoid"`: the exact homogeneous ellipsoid of the body's extents.
    Ellipsoid,
}

/// Where spherical-harmonic coefficients come from (`coefficients = "…"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoefficientSource {
    /// `"balmino"`: derived from the body's extents as a homogeneous
    /// ellipsoid (Balmino 1994), reference radius `√(3/(1/a² + 1/b² + 1/c²))`.
    Balmino,
    /// `"explicit"`: given as rows `cosine` (and optionally `sine`).
    Explicit,
}

/// Default spherical-harmonic degree (model.md §2).
pub const DEFAULT_HARMONIC_DEGREE: usize = 4;

/// One body's gravity model (`[bodies.<body>.gravity]`).
///
/// - `model = "point-mass"`: no other field.
/// - `model = "ellipsoid"`: no other field (semi-axes from `extents_m`).
/// - `model = "spherical-harmonics"`, `coefficients = "balmino"` (default):
///   `degree` (default 4) of the series derived from `extents_m`.
/// - `model = "spherical-harmonics"`, `coefficients = "explicit"`:
///   `cosine` rows `[[C00], [C10, C11], [C20, C21, C22], …]` (row `n` has
///   `n + 1` unnormalised coefficients, `C00 = 1`), optional `sine` rows of
///   the same shape (default all zero; `S_n0 = 0`), optional
///   `reference_radius_m` (default: Balmino's radius of the extents). The
///   degree is the number of rows minus one.
///
/// An override file that sets `model` replaces the base's gravity table
/// whole; one that does not merges field by field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// The model.
    pub model: GravityKind,
    /// Coefficient source for spherical harmonics; `None` means Balmino.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<CoefficientSource>,
    /// Degree (and order) of a Balmino series; `None` means 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree: Option<usize>,
    /// Reference radius of explicit coefficients (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_radius_m: Option<f64>,
    /// Explicit `C_nm` rows (dimensionless, unnormalised).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cosine: Option<Vec<Vec<f64>>>,
    /// Explicit `S_nm` rows (dimensionless, unnormalised).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<Vec<Vec<f64>>>,
}

impl GravitySpec {
    /// The coefficient source in effect (Balmino unless set).
    #[must_use]
    pub fn coefficient_source(&self) -> CoefficientSource {
        self.coefficients.unwrap_or(CoefficientSource::Balmino)
    }

    /// The Balmino degree in effect (4 unless set).
    #[must_use]
    pub fn balmino_degree(&self) -> usize {
        self.degree.unwrap_or(DEFAULT_HARMONIC_DEGREE)
    }
}

/// Which rock model perturbs the surface normal at impacts (`rocks = "…"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RockModel {
    /// `"off"`: smooth surface, the bounce uses the ellipsoid's normal.
    Off,
    /// `"nominal"`: nominal rocks (b/a = 0.7, c/a = 0.44).
    Nominal,
    /// `"flat"`: flat rocks (b/a = 0.9, c/a = 0.2).
    Flat,
}

/// Parameters of the Beta distribution of the normal's tilt `θ_p / 90°`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BetaParameters {
    /// Shape parameter α (> 0).
    pub alpha: f64,
    /// Shape parameter β (> 0).
    pub beta: f64,
}

/// The fitted tilt distributions of both rock models
/// (`[surface.rock_tilt.nominal]`, `[surface.rock_tilt.flat]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RockTilts {
    /// Tilt distribution of the nominal rocks.
    pub nominal: BetaParameters,
    /// Tilt distribution of the flat rocks.
    pub flat: BetaParameters,
}

impl RockTilts {
    /// The tilt distribution of `model`, `None` for a smooth surface.
    #[must_use]
    pub fn for_model(&self, model: RockModel) -> Option<BetaParameters> {
        match model {
            RockModel::Off => None,
            RockModel::Nominal => Some(self.nominal),
            RockModel::Flat => Some(self.flat),
        }
    }
}

fn default_settle_speed_mm_s() -> f64 {
    1.0
}

/// Surface contact (`[surface]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceParameters {
    /// Range `[lower, upper]` of the coefficient of restitution ε (in [0, 1]),
    /// the uncertain interval of the analyses.
    pub restitution: Vec<f64>,
    /// Nominal coefficient of restitution, inside `restitution`.
    pub restitution_nominal: f64,
    /// Rock model in use.
    pub rocks: RockModel,
    /// Fitted tilt distributions of the rock models.
    pub rock_tilt: RockTilts,
    /// Coulomb friction coefficient μ of a bounce (dimensionless, ≥ 0);
    /// 0 keeps the tangential velocity (the literature's bounce law).
    pub friction_coefficient: f64,
    /// A trajectory settles when its post-impact speed falls below this
    /// (mm/s). Default 1. (`settle_normal_speed_mm_s`, its old name, is
    /// accepted.)
    #[serde(
        default = "default_settle_speed_mm_s",
        alias = "settle_normal_speed_mm_s"
    )]
    pub settle_speed_mm_s: f64,
    /// Which post-impact speed is compared with `settle_speed_mm_s`:
    /// "full-speed" (default) or "normal-speed" (the literature's).
    #[serde(default)]
    pub settle_criterion: crate::contact::SettleCriterion,
    /// A trajectory still bouncing at this many impacts ends as still
    /// hopping.
    pub max_bounces: u32,
}

/// Integrator tolerances (`[integrator]`), in dimensionless state units
/// (position in `L`, velocity in `L·n`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorParameters {
    /// Relative tolerance of every state component, in (2.2e-15, 1).
    pub rtol: f64,
    /// Absolute tolerance of every state component (> 0).
    pub atol: f64,
}

fn default_final_time_h() -> f64 {
    12.0
}

fn default_deployment_distance_m() -> f64 {
    2000.0
}

/// Outcome classification and propagation span (`[outcome]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutcomeParameters {
    /// A trajectory has escaped when its distance from the barycentre
    /// exceeds this (m); beyond `deployment_distance_m`.
    pub escape_radius_m: f64,
    /// Propagation span after the first touchdown or after deployment,
    /// depending on the analysis (h). Default 12.
    #[serde(default = "default_final_time_h")]
    pub final_time_h: f64,
    /// Distance of the deployment point from the barycentre (m). Default 2000.
    #[serde(default = "default_deployment_distance_m")]
    pub deployment_distance_m: f64,
}

fn default_navigation_position_3sigma_m() -> f64 {
    10.0
}

fn default_navigation_velocity_3sigma_mm_s() -> f64 {
    1.0
}

/// Navigation knowledge errors at the decision points (`[navigation]`):
/// the navigated estimate is the truth plus a Gaussian error, truncated at
/// 3σ, per synodic axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavigationParameters {
    /// Position knowledge error per axis, 3σ (m). Default 10.
    #[serde(default = "default_navigation_position_3sigma_m")]
    pub position_3sigma_m: f64,
    /// Velocity knowledge error per axis, 3σ (mm/s). Default 1.
    #[serde(default = "default_navigation_velocity_3sigma_mm_s")]
    pub velocity_3sigma_mm_s: f64,
}

impl Default for NavigationParameters {
    fn default() -> Self {
        NavigationParameters {
            position_3sigma_m: default_navigation_position_3sigma_m(),
            velocity_3sigma_mm_s: default_navigation_velocity_3sigma_mm_s(),
        }
    }
}
