//! Human-readable rendering of a resolved scenario, with units and the
//! derived dimensionless quantities.

use std::fmt;

use super::fields::field;
use super::measured::Measured;
use super::parameters::{BetaParameters, CoefficientSource, GravityKind, GravitySpec, RockModel};
use super::system::{gravity_model, semi_axes_m};
use super::validation::{format_number, format_numbers};
use super::{Scenario, ScenarioOrigin};
use crate::gravity::{GravityModel, StokesCoefficients};
use crate::units::{GRAVITATIONAL_CONSTANT_M3_KG_S2, Units};

/// Width of the label column.
const LABEL_WIDTH: usize = 34;

/// `value unit ± sigma unit (1σ)`, or `value unit` without a sigma; the
/// unit is the field's (at `path` in the field table).
fn measured(quantity: &Measured<f64>, path: &str) -> String {
    let unit = field(path).unit;
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    match quantity.sigma {
        Some(sigma) => format!(
            "{}{unit} ± {}{unit} (1σ)",
            format_number(quantity.value),
            format_number(sigma)
        ),
        None => format!(
            "{}{unit} (no uncertainty given)",
            format_number(quantity.value)
        ),
    }
}

fn extents(quantity: &Measured<Vec<f64>>) -> String {
    let axes: Vec<String> = quantity.value.iter().map(|&x| format_number(x)).collect();
    let nominal = format!("{} m", axes.join(" × "));
    match &quantity.sigma {
        Some(sigma) => format!("{nominal} ± {} m (1σ)", format_numbers(sigma)),
        None => format!("{nominal} (no uncertainty given)"),
    }
}

fn beta(parameters: BetaParameters) -> String {
    format!(
        "Beta(α = {}, β = {})",
        format_number(parameters.alpha),
        format_number(parameters.beta)
    )
}

/// Non-zero coefficients through degree 4 as `C20 = …, C22 = …`.
fn coefficient_summary(set: &StokesCoefficients) -> String {
    let mut terms = Vec::new();
    for n in 1..=set.degree().min(4) {
        for m in 0..=n.min(set.order()) {
            let (c, s) = (set.cosine(n, m), set.sine(n, m));
            if c != 0.0 {
                terms.push(format!("C{n}{m} = {c:.6e}"));
            }
            if s != 0.0 {
                terms.push(format!("S{n}{m} = {s:.6e}"));
            }
        }
    }
    if terms.is_empty() {
        terms.push("all terms above C00 zero".to_string());
    }
    if set.degree() > 4 {
        terms.push(format!("… through degree {}", set.degree()));
    }
    terms.join(", ")
}

struct Section<'a, 'b> {
    f: &'a mut fmt::Formatter<'b>,
}

impl Section<'_, '_> {
    /// `label` in its column and `value` after it; a label as wide as the
    /// column or wider keeps two spaces before its value.
    fn line(&mut self, label: &str, value: impl fmt::Display) -> fmt::Result {
        let width = LABEL_WIDTH.max(label.chars().count() + 2);
        writeln!(self.f, "  {label:<width$}{value}")
    }

    /// The field at `path`, under its label from the field table.
    fn field(&mut self, path: &str, value: impl fmt::Display) -> fmt::Result {
        self.line(field(path).label, value)
    }
}

fn gravity_lines(
    section: &mut Section<'_, '_>,
    spec: &GravitySpec,
    extents_m: &[f64],
    units: Option<&Units>,
) -> fmt::Result {
    let description = match (spec.model, spec.coefficient_source()) {
        (GravityKind::PointMass, _) => "point mass".to_string(),
        (GravityKind::Ellipsoid, _) => {
            "exact homogeneous ellipsoid of the extents (MacMillan, Carlson R_F/R_D)".to_string()
        }
        (GravityKind::SphericalHarmonics, CoefficientSource::Balmino) => format!(
            "spherical harmonics, degree {}, coefficients from the extents (Balmino 1994)",
            spec.balmino_degree()
        ),
        (GravityKind::SphericalHarmonics, CoefficientSource::Explicit) => format!(
            "spherical harmonics, degree {}, explicit coefficients",
            spec.cosine
                .as_ref()
                .map_or(0, |rows| rows.len().saturating_sub(1))
        ),
    };
    section.line("gravity", description)?;
    let Some(units) = units else {
        return Ok(());
    };
    let semi_axes = semi_axes_m(extents_m).map(|axis| units.length_from_m(axis));
    match gravity_model(spec, semi_axes, units) {
        Ok(GravityModel::SphericalHarmonics(field)) => {
            let set = field.coefficients();
            section.line(
                "  reference radius R",
                format!(
                    "{:.3} m ({:.6} L)",
                    units.length_to_m(set.reference_radius()),
                    set.reference_radius()
                ),
            )?;
            section.line("  coefficients (unnormalised)", coefficient_summary(set))
        }
        Ok(GravityModel::Ellipsoid(body)) => {
            let [a, b, c] = body.semi_axes();
            section.line("  semi-axes", format!("{a:.6} × {b:.6} × {c:.6} L"))
        }
        Ok(GravityModel::PointMass) => Ok(()),
        Err(error) => section.line("  (cannot be built)", error),
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let origin = match &self.source.origin {
            ScenarioOrigin::Embedded => "embedded".to_string(),
            ScenarioOrigin::File(path) => format!("file {}", path.display()),
            ScenarioOrigin::Text => "text".to_string(),
        };
        writeln!(f, "scenario {} ({origin})", self.source.name)?;
        if let Some(description) = &self.description {
            writeln!(f, "  {description}")?;
        }
        if !self.source.bases.is_empty() {
            writeln!(f, "  based on {}", self.source.bases.join(" <- "))?;
        }
        let units = self.units().ok();
        let system = &self.system;
        let mu = system.mass_ratio.value;
        let separation_m = system.separation_m.value;

        writeln!(
            f,
            "\nsystem (the CR3BP takes its units from L and P; n²L³, not G·M, scales dimensional quantities)"
        )?;
        let mut s = Section { f };
        for (path, quantity) in [
            ("system.mass_kg", &system.mass_kg),
            ("system.mass_ratio", &system.mass_ratio),
            ("system.separation_m", &system.separation_m),
            ("system.period_h", &system.period_h),
        ] {
            s.field(path, measured(quantity, path))?;
        }
        if let Some(units) = &units {
            s.line(
                "mean motion n = 2π/P",
                format!("{:.6e} rad/s", units.mean_motion_rad_s()),
            )?;
            s.line(
                "time unit 1/n",
                format!(
                    "{:.2} s = {:.5} h",
                    units.time_unit_s(),
                    units.time_to_h(1.0)
                ),
            )?;
            s.line(
                "velocity unit L·n",
                format!(
                    "{:.6} m/s (1 cm/s = {:.6} L·n)",
                    units.velocity_unit_m_s(),
                    units.speed_from_cm_s(1.0)
                ),
            )?;
            let gm_catalogue = GRAVITATIONAL_CONSTANT_M3_KG_S2 * system.mass_kg.value;
            s.line(
                "effective GM = n²L³ (dynamics)",
                format!(
                    "{:.6} m³/s² (G·M from the mass: {:.6} m³/s², ratio n²L³/GM = {:.4})",
                    units.effective_gm_m3_s2(),
                    gm_catalogue,
                    units.effective_gm_m3_s2() / gm_catalogue
                ),
            )?;
        }

        let didymos = &self.bodies.didymos;
        writeln!(
            s.f,
            "\nDidymos (primary, centre at x = −μL = {:.3} m)",
            -mu * separation_m
        )?;
        s.field("bodies.didymos.extents_m", extents(&didymos.extents_m))?;
        s.field(
            "bodies.didymos.rotation_period_h",
            measured(
                &didymos.rotation_period_h,
                "bodies.didymos.rotation_period_h",
            ),
        )?;
        s.field(
            "bodies.didymos.spinning",
            if didymos.spinning {
                format!(
                    "spinning, body x axis at {}° from synodic x at t = 0",
                    format_number(didymos.initial_phase_deg)
                )
            } else {
                format!(
                    "frozen in the synodic frame at {}°",
                    format_number(didymos.initial_phase_deg)
                )
            },
        )?;
        if let Some(units) = &units
            && didymos.spinning
        {
            let sidereal = units.angular_rate_from_period_h(didymos.rotation_period_h.value);
            s.line(
                "spin relative to synodic frame",
                format!(
                    "2π/P_rot − n = {:.6} n = {:.6e} rad/s",
                    sidereal - 1.0,
                    units.angular_rate_to_rad_s(sidereal - 1.0)
                ),
            )?;
        }
        gravity_lines(
            &mut s,
            &didymos.gravity,
            &didymos.extents_m.value,
            units.as_ref(),
        )?;

        let dimorphos = &self.bodies.dimorphos;
        writeln!(
            s.f,
            "\nDimorphos (secondary, tidally locked, centre at x = (1 − μ)L = {:.3} m)",
            (1.0 - mu) * separation_m
        )?;
        s.field("bodies.dimorphos.extents_m", extents(&dimorphos.extents_m))?;
        gravity_lines(
            &mut s,
            &dimorphos.gravity,
            &dimorphos.extents_m.value,
            units.as_ref(),
        )?;

        let surface = &self.surface;
        writeln!(s.f, "\nsurface")?;
        s.field(
            "surface.restitution",
            format!(
                "range {}, nominal {}",
                format_numbers(&surface.restitution),
                format_number(surface.restitution_nominal)
            ),
        )?;
        let rocks = match surface.rocks {
            RockModel::Off => "off (smooth surface)",
            RockModel::Nominal => "nominal rocks (b/a = 0.7, c/a = 0.44)",
            RockModel::Flat => "flat rocks (b/a = 0.9, c/a = 0.2)",
        };
        s.field("surface.rocks", rocks)?;
        s.line(
            "  tilt θ_p/90°, nominal rocks",
            beta(surface.rock_tilt.nominal),
        )?;
        s.line("  tilt θ_p/90°, flat rocks", beta(surface.rock_tilt.flat))?;
        s.field(
            "surface.friction_coefficient",
            if surface.friction_coefficient == 0.0 {
                "0 (tangential velocity kept: the literature's bounce law)".to_string()
            } else {
                format!(
                    "{} (tangential speed − μ (1 + ε) × normal speed, at most to 0)",
                    format_number(surface.friction_coefficient)
                )
            },
        )?;
        let criterion = match surface.settle_criterion {
            crate::contact::SettleCriterion::FullSpeed => "speed (normal and tangential)",
            crate::contact::SettleCriterion::NormalSpeed => {
                "normal speed (literature criterion: a sliding lander may settle)"
            }
        };
        let settle = match &units {
            Some(units) => format!(
                "post-impact {criterion} below {} mm/s ({:.6e} L·n); still hopping after {} bounces",
                format_number(surface.settle_speed_mm_s),
                units.speed_from_mm_s(surface.settle_speed_mm_s),
                surface.max_bounces
            ),
            None => format!(
                "post-impact {criterion} below {} mm/s; still hopping after {} bounces",
                format_number(surface.settle_speed_mm_s),
                surface.max_bounces
            ),
        };
        s.line("settled when", settle)?;

        writeln!(s.f, "\nintegrator (DOP853, dimensionless state)")?;
        s.field("integrator.rtol", format_number(self.integrator.rtol))?;
        s.field("integrator.atol", format_number(self.integrator.atol))?;

        let outcome = &self.outcome;
        writeln!(s.f, "\noutcomes")?;
        let length = |metres: f64| match &units {
            Some(units) => format!(
                "{} m ({:.6} L) from the barycentre",
                format_number(metres),
                units.length_from_m(metres)
            ),
            None => format!("{} m from the barycentre", format_number(metres)),
        };
        s.field("outcome.escape_radius_m", length(outcome.escape_radius_m))?;
        s.field(
            "outcome.deployment_distance_m",
            length(outcome.deployment_distance_m),
        )?;
        let final_time = match &units {
            Some(units) => format!(
                "{} h ({:.6} time units) after first touchdown or deployment",
                format_number(outcome.final_time_h),
                units.time_from_h(outcome.final_time_h)
            ),
            None => format!(
                "{} h after first touchdown or deployment",
                format_number(outcome.final_time_h)
            ),
        };
        s.field("outcome.final_time_h", final_time)?;
        writeln!(s.f, "\nnavigation (knowledge error at the decision points)")?;
        s.field(
            "navigation.position_3sigma_m",
            format!(
                "{} m (3σ per axis)",
                format_number(self.navigation.position_3sigma_m)
            ),
        )?;
        s.field(
            "navigation.velocity_3sigma_mm_s",
            format!(
                "{} mm/s (3σ per axis)",
                format_number(self.navigation.velocity_3sigma_mm_s)
            ),
        )
    }
}
