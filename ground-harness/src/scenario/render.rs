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
    /// The table fields rendered so far (by [`Section::field`] or named by
    /// [`Section::covers`]): the others are rendered at the end from the
    /// table alone, so that a new field shows without code here.
    rendered: Vec<&'static str>,
}

impl Section<'_, '_> {
    /// `label` in its column and `value` after it; a label as wide as the
    /// column or wider keeps two spaces before its value.
    fn line(&mut self, label: &str, value: impl fmt::Display) -> fmt::Result {
        let width = LABEL_WIDTH.max(label.chars().count() + 2);
        writeln!(self.f, "  {label:<width$}{value}")
    }

    /// The field at `path`, under its label from the field table.
    fn field(&mut self, path: &'static str, value: impl fmt::Display) -> fmt::Result {
        self.rendered.push(path);
        self.line(field(path).label, value)
    }

    /// Fields a line written by hand shows (under a label of its own).
    fn covers(&mut self, paths: &[&'static str]) {
        self.rendered.extend_from_slice(paths);
    }

    /// Every scalar field of the table not rendered above, under its label
    /// with its unit, from the scenario's serialisation.
    fn remaining_fields(&mut self, scenario: &Scenario) -> fmt::Result {
        let document = serde_json::to_value(scenario).unwrap_or_default();
        let unit = |spec: &super::fields::FieldSpec| {
            if spec.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", spec.unit)
            }
        };
        let mut heading = false;
        for spec in super::fields::all() {
            if self.rendered.contains(&spec.path) || spec.path.contains(".gravity.") {
                continue;
            }
            let pointer = format!("/{}", spec.path.replace('.', "/"));
            let text = match document.pointer(&pointer) {
                Some(serde_json::Value::Number(n)) => n
                    .as_f64()
                    .map(|x| format!("{}{}", format_number(x), unit(spec))),
                Some(serde_json::Value::Object(table)) => table
                    .get("value")
                    .and_then(serde_json::Value::as_f64)
                    .map(
                        |x| match table.get("sigma").and_then(serde_json::Value::as_f64) {
                            Some(sigma) => format!(
                                "{}{u} ± {}{u} (1σ)",
                                format_number(x),
                                format_number(sigma),
                                u = unit(spec)
                            ),
                            None => format!("{}{}", format_number(x), unit(spec)),
                        },
                    ),
                Some(serde_json::Value::String(text)) => Some(text.clone()),
                Some(serde_json::Value::Bool(b)) => Some(b.to_string()),
                _ => None,
            };
            let Some(text) = text else {
                continue;
            };
            if !heading {
                writeln!(self.f, "\nother fields")?;
                heading = true;
            }
            self.line(spec.label, text)?;
        }
        Ok(())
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
        let mut s = Section {
            f,
            rendered: vec!["description", "base"],
        };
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
        s.covers(&["bodies.didymos.initial_phase_deg"]);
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
        s.covers(&["surface.restitution_nominal"]);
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
        s.covers(&[
            "surface.rock_tilt.nominal.alpha",
            "surface.rock_tilt.nominal.beta",
            "surface.rock_tilt.flat.alpha",
            "surface.rock_tilt.flat.beta",
        ]);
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
        s.covers(&[
            "surface.settle_criterion",
            "surface.settle_speed_mm_s",
            "surface.max_bounces",
        ]);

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
        )?;
        s.remaining_fields(self)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The table's fallback: with nothing rendered by hand, every scalar
    /// field shows under its label, with its unit and σ.
    #[test]
    fn fields_not_rendered_by_hand_are_rendered_from_the_table() {
        struct Fallback<'s>(&'s Scenario);
        impl fmt::Display for Fallback<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                Section {
                    f,
                    rendered: Vec::new(),
                }
                .remaining_fields(self.0)
            }
        }
        let scenario = Scenario::load(None).unwrap();
        let text = Fallback(&scenario).to_string();
        assert!(text.starts_with("\nother fields\n"), "{text}");
        assert!(
            text.contains("  orbital period P                  11.372 h ± 0.0055 h (1σ)\n"),
            "{text}"
        );
        assert!(
            text.contains("integrator relative tolerance") || text.contains("rtol"),
            "{text}"
        );
    }
}
