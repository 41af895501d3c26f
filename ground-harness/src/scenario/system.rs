//! The models a scenario describes, in dimensionless CR3BP units.

use super::Scenario;
use super::error::ScenarioError;
use super::parameters::{CoefficientSource, GravityKind, GravitySpec};
use crate::dynamics::{Cr3bp, PrimarySpin};
use crate::gravity::{GravityError, GravityModel, ellipsoid_reference_radius};
use crate::units::{Units, degrees_to_radians};

/// The physics of a scenario in dimensionless units: the unit system, the
/// CR3BP with both gravity models and Didymos' spin, and the bodies' shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemModel {
    /// The scenario's CR3BP units (`L` = separation, time unit `1/n`).
    pub units: Units,
    /// Equations of motion: mass ratio `μ`, the unit-GM gravity models of
    /// Didymos (primary) and Dimorphos (secondary) with lengths in units of
    /// `L`, and Didymos' rotation relative to the synodic frame.
    pub dynamics: Cr3bp,
    /// Didymos' semi-axes `[a, b, c]` (units of `L`) in its body frame, for
    /// crash detection.
    pub didymos_semi_axes: [f64; 3],
    /// Dimorphos' semi-axes `[a, b, c]` (units of `L`) along the synodic
    /// axes: the contact surface.
    pub dimorphos_semi_axes: [f64; 3],
}

impl SystemModel {
    /// Dimensionless mass ratio `μ`.
    #[must_use]
    pub fn mu(&self) -> f64 {
        self.dynamics.mu()
    }

    /// Didymos' unit-GM gravity model (lengths in units of `L`).
    #[must_use]
    pub fn didymos_gravity(&self) -> &GravityModel {
        self.dynamics.primary_gravity()
    }

    /// Dimorphos' unit-GM gravity model (lengths in units of `L`).
    #[must_use]
    pub fn dimorphos_gravity(&self) -> &GravityModel {
        self.dynamics.secondary_gravity()
    }

    /// Didymos' rotation relative to the synodic frame: rate
    /// `2π/P_rot − n` in units of `n` (zero when frozen) and initial phase (rad).
    #[must_use]
    pub fn didymos_spin(&self) -> PrimarySpin {
        self.dynamics.primary_spin()
    }
}

/// A body's gravity model from its specification and semi-axes (units of `L`).
pub(super) fn gravity_model(
    spec: &GravitySpec,
    semi_axes: [f64; 3],
    units: &Units,
) -> Result<GravityModel, GravityError> {
    let [a, b, c] = semi_axes;
    match (spec.model, spec.coefficient_source()) {
        (GravityKind::PointMass, _) => Ok(GravityModel::PointMass),
        (GravityKind::Ellipsoid, _) => GravityModel::ellipsoid(a, b, c),
        (GravityKind::SphericalHarmonics, CoefficientSource::Balmino) => {
            GravityModel::spherical_harmonics_from_ellipsoid(a, b, c, spec.balmino_degree())
        }
        (GravityKind::SphericalHarmonics, CoefficientSource::Explicit) => {
            let radius = spec.reference_radius_m.map_or_else(
                || ellipsoid_reference_radius(a, b, c),
                |r| units.length_from_m(r),
            );
            let cosine = spec.cosine.clone().unwrap_or_default();
            let sine = spec
                .sine
                .clone()
                .unwrap_or_else(|| cosine.iter().map(|row| vec![0.0; row.len()]).collect());
            GravityModel::spherical_harmonics_from_rows(radius, &cosine, &sine)
        }
    }
}

/// Semi-axes (m) from full axes (m); `[0; 3]` if not three values (only
/// reached for unvalidated input).
pub(super) fn semi_axes_m(extents_m: &[f64]) -> [f64; 3] {
    match extents_m {
        &[a, b, c] => [0.5 * a, 0.5 * b, 0.5 * c],
        _ => [0.0; 3],
    }
}

impl Scenario {
    /// The scenario's CR3BP unit system.
    pub fn units(&self) -> Result<Units, ScenarioError> {
        Units::new(self.system.separation_m.value, self.system.period_h.value).map_err(|source| {
            ScenarioError::Units {
                scenario: self.source.name.clone(),
                source,
            }
        })
    }

    /// The derived models in dimensionless units, after validating every
    /// field: `μ`, both gravity models (lengths in `L`), Didymos' spin
    /// `2π/P_rot − n` (units of `n`; zero if `spinning = false`) with its
    /// initial phase, and both bodies' semi-axes.
    pub fn system(&self) -> Result<SystemModel, ScenarioError> {
        self.validate()?;
        let units = self.units()?;
        let scenario = || self.source.name.clone();
        let to_length =
            |extents: &[f64]| semi_axes_m(extents).map(|axis| units.length_from_m(axis));
        let didymos = &self.bodies.didymos;
        let dimorphos = &self.bodies.dimorphos;
        let didymos_semi_axes = to_length(&didymos.extents_m.value);
        let dimorphos_semi_axes = to_length(&dimorphos.extents_m.value);
        let didymos_gravity =
            gravity_model(&didymos.gravity, didymos_semi_axes, &units).map_err(|source| {
                ScenarioError::Gravity {
                    scenario: scenario(),
                    body: "didymos",
                    source,
                }
            })?;
        let dimorphos_gravity = gravity_model(&dimorphos.gravity, dimorphos_semi_axes, &units)
            .map_err(|source| ScenarioError::Gravity {
                scenario: scenario(),
                body: "dimorphos",
                source,
            })?;
        let rate = if didymos.spinning {
            units.angular_rate_from_period_h(didymos.rotation_period_h.value) - 1.0
        } else {
            0.0
        };
        let spin = PrimarySpin {
            rate,
            initial_phase_rad: degrees_to_radians(didymos.initial_phase_deg),
        };
        let dynamics = Cr3bp::new(
            self.system.mass_ratio.value,
            didymos_gravity,
            dimorphos_gravity,
            spin,
        )
        .map_err(|source| ScenarioError::Dynamics {
            scenario: scenario(),
            source,
        })?;
        Ok(SystemModel {
            units,
            dynamics,
            didymos_semi_axes,
            dimorphos_semi_axes,
        })
    }
}
