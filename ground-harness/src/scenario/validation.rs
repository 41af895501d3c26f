//! Range checks of every scenario field, each failure reported on its own
//! with the field's dotted path, the value found and what was expected.
//! Labels, units and ranges come from the field table ([`super::fields`]).

use super::Scenario;
use super::error::FieldError;
use super::fields::{FieldSpec, field};
use super::measured::Measured;
use super::parameters::{CoefficientSource, GravityKind, GravitySpec};
use crate::valid_range::ValidRange;
pub(super) use crate::valid_range::format_number;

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

    /// `value` (reported under `path`) inside the range of the table's
    /// field `spec`; returns whether it is.
    fn in_range(&mut self, path: &str, spec: &FieldSpec, value: f64) -> bool {
        let ok = spec.range.is_none_or(|range| range.contains(value));
        if !ok {
            self.push(path, format_number(value), spec.expected());
        }
        ok
    }

    /// The table's field at `path` inside its range; returns whether it is.
    fn number(&mut self, path: &str, value: f64) -> bool {
        self.in_range(path, &field(path), value)
    }

    /// A 1σ uncertainty of the field `spec`, at `path`: from zero to the
    /// field's largest value.
    fn sigma(&mut self, path: &str, spec: &FieldSpec, sigma: f64) {
        let upper = spec.range.map_or(f64::MAX, |range| range.ends().1);
        let range = ValidRange::closed(0.0, upper, spec.unit);
        if !range.contains(sigma) {
            self.push(
                path,
                format_number(sigma),
                format!("expected a 1σ uncertainty in {range}"),
            );
        }
    }

    /// Full axes of an ellipsoid (m), longest first; returns the semi-axes
    /// (m) if valid.
    fn extents(&mut self, path: &str, extents: &Measured<Vec<f64>>) -> Option<[f64; 3]> {
        let spec = field(path);
        let values = &extents.value;
        let axes = match values.as_slice() {
            &[a, b, c] => {
                let mut ok = true;
                for (index, &axis) in values.iter().enumerate() {
                    ok &= self.in_range(&format!("{path}[{index}]"), &spec, axis);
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
                    self.sigma(&format!("{sigma_path}[{index}]"), &spec, value);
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
            } else {
                self.number(&path, degree as f64);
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
            self.number(&format!("{path}.reference_radius_m"), radius);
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
        if rows.len() > crate::gravity::MAX_DEGREE + 1 {
            self.push(
                path,
                format!("{} rows", rows.len()),
                format!(
                    "expected at most {} rows (degree at most {})",
                    crate::gravity::MAX_DEGREE + 1,
                    crate::gravity::MAX_DEGREE
                ),
            );
            return;
        }
        let spec = field(path.split('[').next().unwrap_or(path));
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
                if cosine && n == 0 && value != 1.0 {
                    self.push(entry, format_number(value), "expected 1 (C00 = 1: unit GM)");
                } else if !cosine && m == 0 && value != 0.0 {
                    self.push(
                        entry,
                        format_number(value),
                        "expected 0 (S_n0 multiplies sin 0)",
                    );
                } else if !(n == 0 && cosine
                    || spec.range.is_none_or(|range| range.contains(value)))
                {
                    self.push(entry, format_number(value), spec.expected());
                }
            }
        }
    }
}

fn format_rows(rows: &[Vec<f64>]) -> String {
    let items: Vec<String> = rows.iter().map(|row| format_numbers(row)).collect();
    format!("[{}]", items.join(", "))
}

/// The table's scalar fields — a number, or a measured value with its σ —
/// checked from the scenario's own serialisation, in table order, so that
/// a new scalar field needs only its table entry. Returns the paths found
/// invalid. Structured fields (the extents, the restitution range, the
/// gravity models, names and switches) are checked by [`field_errors`]
/// itself; the gravity group is left to it too, since which of its fields
/// apply depends on the model.
fn table_scalars(check: &mut Checker, scenario: &Scenario) -> Vec<&'static str> {
    let document = serde_json::to_value(scenario).unwrap_or_default();
    // JSON has no NaN or infinity: serde_json writes them as null, so a
    // null where a number belongs is a value that is not finite.
    let number = |value: &serde_json::Value| match value {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Null => Some(f64::NAN),
        _ => None,
    };
    let mut invalid = Vec::new();
    for spec in super::fields::all() {
        if spec.range.is_none() || spec.path.contains(".gravity.") {
            continue;
        }
        let pointer = format!("/{}", spec.path.replace('.', "/"));
        let Some(value) = document.pointer(&pointer) else {
            continue;
        };
        let ok = match value {
            serde_json::Value::Object(table) => match table.get("value").and_then(number) {
                Some(x) => {
                    let ok = check.in_range(spec.path, spec, x);
                    if let Some(sigma) = table.get("sigma").and_then(number) {
                        check.sigma(&format!("{}.sigma", spec.path), spec, sigma);
                    }
                    ok
                }
                None => true,
            },
            other => number(other).is_none_or(|x| check.in_range(spec.path, spec, x)),
        };
        if !ok {
            invalid.push(spec.path);
        }
    }
    invalid
}

/// Every invalid value of `scenario`: the table's scalars (in table
/// order), then the structured fields and the checks across fields; empty
/// if all are valid.
pub(super) fn field_errors(scenario: &Scenario) -> Vec<FieldError> {
    let mut check = Checker::default();
    let invalid = table_scalars(&mut check, scenario);
    let valid = |path: &str| !invalid.contains(&path);

    let system = &scenario.system;
    let separation = valid("system.separation_m").then_some(system.separation_m.value);

    let didymos = &scenario.bodies.didymos;
    let didymos_axes = check.extents("bodies.didymos.extents_m", &didymos.extents_m);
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
                ok &= check.in_range(
                    &format!("surface.restitution[{index}]"),
                    &field("surface.restitution"),
                    value,
                );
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
    if valid("surface.restitution_nominal")
        && let Some((lower, upper)) = range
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
    let outcome = &scenario.outcome;
    if valid("outcome.escape_radius_m")
        && valid("outcome.deployment_distance_m")
        && outcome.escape_radius_m <= outcome.deployment_distance_m
    {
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
