//! Range checks of every scenario field, each failure reported on its own
//! with the field's dotted path, the value found and what was expected.

use super::Scenario;
use super::error::FieldError;
use super::measured::Measured;
use super::parameters::{BetaParameters, CoefficientSource, GravityKind, GravitySpec};
use crate::gravity::MAX_DEGREE;

/// A number as a user would write it: plain for ordinary magnitudes
/// (`-4`, `0.0093`, `1144`), exponent form otherwise (`1e-10`, `5.28e11`).
pub(super) fn format_number(x: f64) -> String {
    let magnitude = x.abs();
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if x == 0.0 || (1e-4..1e6).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A list of numbers as `[a, b, c]`.
pub(super) fn format_numbers(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&x| format_number(x)).collect();
    format!("[{}]", items.join(", "))
}

/// Collects field errors.
#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    fn push(
        &mut self,
        path: impl Into<String>,
        value: impl Into<String>,
        expected: impl Into<String>,
    ) {
        self.errors.push(FieldError {
            path: path.into(),
            value: value.into(),
            expected: expected.into(),
        });
    }

    /// `value` finite and `> 0`; returns whether it is.
    fn positive(&mut self, path: &str, value: f64, expected: &str) -> bool {
        let ok = value.is_finite() && value > 0.0;
        if !ok {
            self.push(path, format_number(value), expected);
        }
        ok
    }

    /// `value` finite and `≥ 0`.
    fn non_negative(&mut self, path: &str, value: f64, expected: &str) -> bool {
        let ok = value.is_finite() && value >= 0.0;
        if !ok {
            self.push(path, format_number(value), expected);
        }
        ok
    }

    /// A positive measured scalar with a non-negative sigma; returns the
    /// value if it is valid.
    fn measured_positive(
        &mut self,
        path: &str,
        quantity: &Measured<f64>,
        unit: &str,
    ) -> Option<f64> {
        let ok = self.positive(path, quantity.value, &format!("expected a positive {unit}"));
        if let Some(sigma) = quantity.sigma {
            self.non_negative(
                &format!("{path}.sigma"),
                sigma,
                &format!("expected a non-negative 1σ uncertainty ({unit})"),
            );
        }
        ok.then_some(quantity.value)
    }

    /// Full axes of an ellipsoid (m), longest first; returns the semi-axes
    /// (m) if valid.
    fn extents(&mut self, path: &str, extents: &Measured<Vec<f64>>) -> Option<[f64; 3]> {
        let values = &extents.value;
        let axes = match values.as_slice() {
            &[a, b, c] => {
                let mut ok = true;
                for (index, &axis) in values.iter().enumerate() {
                    ok &= self.positive(
                        &format!("{path}[{index}]"),
                        axis,
                        "expected a positive length in metres",
                    );
                }
                if ok && !(a >= b && b >= c) {
                    self.push(
                        path,
                        format_numbers(values),
                        "expected full axes ordered longest first, 2a >= 2b >= 2c (long axis along x, short along z)",
                    );
                    ok = false;
                }
                ok.then_some([0.5 * a, 0.5 * b, 0.5 * c])
            }
            _ => {
                self.push(
                    path,
                    format_numbers(values),
                    "expected three full axes [2a, 2b, 2c] in metres",
                );
                None
            }
        };
        if let Some(sigma) = &extents.sigma {
            let sigma_path = format!("{path}.sigma");
            if sigma.len() == 3 {
                for (index, &value) in sigma.iter().enumerate() {
                    self.non_negative(
                        &format!("{sigma_path}[{index}]"),
                        value,
                        "expected a non-negative 1σ uncertainty in metres",
                    );
                }
            } else {
                self.push(
                    sigma_path,
                    format_numbers(sigma),
                    "expected three 1σ uncertainties in metres, one per axis",
                );
            }
        }
        axes
    }

    fn gravity(&mut self, path: &str, spec: &GravitySpec) {
        let harmonic = spec.model == GravityKind::SphericalHarmonics;
        let explicit = harmonic && spec.coefficient_source() == CoefficientSource::Explicit;
        let only_for_harmonics = "only used with model = \"spherical-harmonics\"";
        let only_for_explicit = "only used with coefficients = \"explicit\"";
        if let Some(source) = spec.coefficients
            && !harmonic
        {
            let name = match source {
                CoefficientSource::Balmino => "\"balmino\"",
                CoefficientSource::Explicit => "\"explicit\"",
            };
            self.push(format!("{path}.coefficients"), name, only_for_harmonics);
        }
        if let Some(degree) = spec.degree {
            let path = format!("{path}.degree");
            if !harmonic {
                self.push(path, degree.to_string(), only_for_harmonics);
            } else if explicit {
                self.push(
                    path,
                    degree.to_string(),
                    "only used with coefficients = \"balmino\" (explicit coefficients take their degree from the number of cosine rows)",
                );
            } else if degree > MAX_DEGREE {
                self.push(
                    path,
                    degree.to_string(),
                    format!("expected a degree from 0 to {MAX_DEGREE}"),
                );
            }
        }
        let unused = |checker: &mut Self, field: &str, value: String| {
            let expected = if harmonic {
                only_for_explicit
            } else {
                only_for_harmonics
            };
            checker.push(format!("{path}.{field}"), value, expected);
        };
        if !explicit {
            if let Some(radius) = spec.reference_radius_m {
                unused(self, "reference_radius_m", format_number(radius));
            }
            if let Some(rows) = &spec.cosine {
                unused(self, "cosine", format_rows(rows));
            }
            if let Some(rows) = &spec.sine {
                unused(self, "sine", format_rows(rows));
            }
            return;
        }
        if let Some(radius) = spec.reference_radius_m {
            self.positive(
                &format!("{path}.reference_radius_m"),
                radius,
                "expected a positive reference radius in metres",
            );
        }
        match &spec.cosine {
            None => self.push(
                format!("{path}.cosine"),
                "missing",
                "expected rows [[C00], [C10, C11], [C20, C21, C22], …] of unnormalised coefficients with coefficients = \"explicit\"",
            ),
            Some(rows) => self.coefficient_rows(&format!("{path}.cosine"), rows, true),
        }
        if let Some(rows) = &spec.sine {
            let sine_path = format!("{path}.sine");
            let cosine_rows = spec.cosine.as_ref().map_or(0, Vec::len);
            if spec.cosine.is_some() && rows.len() != cosine_rows {
                self.push(
                    sine_path.clone(),
                    format_rows(rows),
                    format!("expected as many rows as cosine ({cosine_rows})"),
                );
            }
            self.coefficient_rows(&sine_path, rows, false);
        }
    }

    /// Rows of a triangular coefficient table: row `n` has `n + 1` finite
    /// values; `C00 = 1` for cosine rows, `S_n0 = 0` for sine rows.
    fn coefficient_rows(&mut self, path: &str, rows: &[Vec<f64>], cosine: bool) {
        if rows.is_empty() {
            self.push(path, "[]", "expected at least the row [C00] = [1.0]");
            return;
        }
        if rows.len() > MAX_DEGREE + 1 {
            self.push(
                path,
                format!("{} rows", rows.len()),
                format!(
                    "expected at most {} rows (degree at most {MAX_DEGREE})",
                    MAX_DEGREE + 1
                ),
            );
            return;
        }
        for (n, row) in rows.iter().enumerate() {
            if row.len() != n + 1 {
                self.push(
                    format!("{path}[{n}]"),
                    format_numbers(row),
                    format!("expected {} values for degree {n} (orders 0 to {n})", n + 1),
                );
                continue;
            }
            for (m, &value) in row.iter().enumerate() {
                let entry = format!("{path}[{n}][{m}]");
                if !value.is_finite() {
                    self.push(entry, format_number(value), "expected a finite coefficient");
                } else if cosine && n == 0 && value != 1.0 {
                    self.push(entry, format_number(value), "expected 1 (C00 = 1: unit GM)");
                } else if !cosine && m == 0 && value != 0.0 {
                    self.push(
                        entry,
                        format_number(value),
                        "expected 0 (S_n0 multiplies sin 0)",
                    );
                }
            }
        }
    }

    fn beta(&mut self, path: &str, parameters: BetaParameters) {
        let expected = "expected a positive Beta shape parameter";
        self.positive(&format!("{path}.alpha"), parameters.alpha, expected);
        self.positive(&format!("{path}.beta"), parameters.beta, expected);
    }
}

fn format_rows(rows: &[Vec<f64>]) -> String {
    let items: Vec<String> = rows.iter().map(|row| format_numbers(row)).collect();
    format!("[{}]", items.join(", "))
}

/// Every invalid value of `scenario`, in file order; empty if all are valid.
pub(super) fn field_errors(scenario: &Scenario) -> Vec<FieldError> {
    let mut check = Checker::default();

    let system = &scenario.system;
    if let Some(sigma) = system.mass_kg.sigma {
        check.non_negative(
            "system.mass_kg.sigma",
            sigma,
            "expected a non-negative 1σ uncertainty (kg)",
        );
    }
    check.positive(
        "system.mass_kg",
        system.mass_kg.value,
        "expected a positive mass in kilograms",
    );
    let mu = system.mass_ratio.value;
    let mu_ok = mu > 0.0 && mu <= 0.5;
    if !mu_ok {
        check.push(
            "system.mass_ratio",
            format_number(mu),
            "expected a mass ratio m_Dimorphos/(m_Didymos + m_Dimorphos) in (0, 0.5]",
        );
    }
    if let Some(sigma) = system.mass_ratio.sigma {
        check.non_negative(
            "system.mass_ratio.sigma",
            sigma,
            "expected a non-negative 1σ uncertainty (dimensionless)",
        );
    }
    let separation = check.measured_positive(
        "system.separation_m",
        &system.separation_m,
        "length in metres",
    );
    check.measured_positive("system.period_h", &system.period_h, "duration in hours");

    let didymos = &scenario.bodies.didymos;
    let didymos_axes = check.extents("bodies.didymos.extents_m", &didymos.extents_m);
    check.measured_positive(
        "bodies.didymos.rotation_period_h",
        &didymos.rotation_period_h,
        "duration in hours",
    );
    if !didymos.initial_phase_deg.is_finite() {
        check.push(
            "bodies.didymos.initial_phase_deg",
            format_number(didymos.initial_phase_deg),
            "expected a finite angle in degrees",
        );
    }
    check.gravity("bodies.didymos.gravity", &didymos.gravity);

    let dimorphos = &scenario.bodies.dimorphos;
    let dimorphos_axes = check.extents("bodies.dimorphos.extents_m", &dimorphos.extents_m);
    check.gravity("bodies.dimorphos.gravity", &dimorphos.gravity);

    if let (Some(separation), Some([a1, ..]), Some([a2, ..])) =
        (separation, didymos_axes, dimorphos_axes)
        && a1 + a2 >= separation
    {
        check.push(
            "system.separation_m",
            format_number(separation),
            format!(
                "expected more than the sum of the bodies' longest semi-axes, {} m (the bodies would overlap)",
                format_number(a1 + a2)
            ),
        );
    }

    let surface = &scenario.surface;
    let range = match surface.restitution.as_slice() {
        &[lower, upper] => {
            let mut ok = true;
            for (index, &value) in surface.restitution.iter().enumerate() {
                if !(0.0..=1.0).contains(&value) {
                    check.push(
                        format!("surface.restitution[{index}]"),
                        format_number(value),
                        "expected a coefficient of restitution in [0, 1]",
                    );
                    ok = false;
                }
            }
            if ok && lower > upper {
                check.push(
                    "surface.restitution",
                    format_numbers(&surface.restitution),
                    "lower bound must not exceed upper bound",
                );
                ok = false;
            }
            ok.then_some((lower, upper))
        }
        _ => {
            check.push(
                "surface.restitution",
                format_numbers(&surface.restitution),
                "expected two values [lower, upper] of the coefficient of restitution",
            );
            None
        }
    };
    let nominal = surface.restitution_nominal;
    if !(0.0..=1.0).contains(&nominal) {
        check.push(
            "surface.restitution_nominal",
            format_number(nominal),
            "expected a coefficient of restitution in [0, 1]",
        );
    } else if let Some((lower, upper)) = range
        && !(lower..=upper).contains(&nominal)
    {
        check.push(
            "surface.restitution_nominal",
            format_number(nominal),
            format!(
                "expected a value within surface.restitution = {}",
                format_numbers(&surface.restitution)
            ),
        );
    }
    check.beta("surface.rock_tilt.nominal", surface.rock_tilt.nominal);
    check.beta("surface.rock_tilt.flat", surface.rock_tilt.flat);
    check.positive(
        "surface.settle_normal_speed_mm_s",
        surface.settle_normal_speed_mm_s,
        "expected a positive speed in mm/s",
    );
    if surface.max_bounces == 0 {
        check.push("surface.max_bounces", "0", "expected at least 1 bounce");
    }

    let integrator = &scenario.integrator;
    let min_rtol = 10.0 * f64::EPSILON;
    if !(integrator.rtol > min_rtol && integrator.rtol < 1.0) {
        check.push(
            "integrator.rtol",
            format_number(integrator.rtol),
            "expected a relative tolerance in (10ε ≈ 2.2e-15, 1)",
        );
    }
    check.positive(
        "integrator.atol",
        integrator.atol,
        "expected a positive absolute tolerance (dimensionless state units)",
    );

    let outcome = &scenario.outcome;
    let escape = check.positive(
        "outcome.escape_radius_m",
        outcome.escape_radius_m,
        "expected a positive radius in metres",
    );
    check.positive(
        "outcome.final_time_h",
        outcome.final_time_h,
        "expected a positive duration in hours",
    );
    let deployment = check.positive(
        "outcome.deployment_distance_m",
        outcome.deployment_distance_m,
        "expected a positive distance in metres",
    );
    if escape && deployment && outcome.escape_radius_m <= outcome.deployment_distance_m {
        check.push(
            "outcome.escape_radius_m",
            format_number(outcome.escape_radius_m),
            format!(
                "expected a radius beyond outcome.deployment_distance_m = {} m",
                format_number(outcome.deployment_distance_m)
            ),
        );
    }
    check.errors
}
