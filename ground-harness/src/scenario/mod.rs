//! Scenarios: every physical and numerical parameter of an analysis, as TOML
//! data, with embedded named parameter sets and file overrides.
//!
//! # Embedded scenarios
//!
//! | name | what |
//! |---|---|
//! | `didymos-post-impact` | default: the system after DART (model.md §1) |
//! | `didymos-pre-impact` | separation 1206 m, period 11.92148 h |
//! | `dimorphos-post-dart-shape` | Dimorphos' post-impact shape, 192 × 148 × 118 m |
//! | `paper-coefficients` | the source paper's explicit Stokes coefficients (model.md §6) |
//! | `literature` | degree-4 series on both bodies, Didymos fixed, no friction, normal-speed settling |
//! | `zero-friction` | the default without tangential dissipation |
//!
//! The files live in `ground-harness/scenarios/` and are compiled in; the
//! default one documents every field with its unit.
//!
//! # Units
//!
//! Field names carry their unit (`_m`, `_h`, `_kg`, `_deg`, `_mm_s`). The
//! CR3BP takes its length unit `L` from `system.separation_m` and its time
//! unit `1/n`, `n = 2π/P`, from `system.period_h`; the effective `GM = n²L³`
//! scales every dimensional quantity. The catalogued separation, period and
//! mass are not exactly Kepler-consistent (Didymos' oblateness shifts the
//! period), so `n²L³` differs slightly from `G·mass_kg`; the dynamics use
//! `n²L³` and `mass_kg` is only reported ([`crate::units`]).
//!
//! # Schema
//!
//! ```toml
//! description = "…"                 # optional, not inherited
//! base = "didymos-post-impact"      # optional: start from this scenario
//!
//! [system]            # mass_kg, mass_ratio, separation_m, period_h (each value or { value, sigma })
//! [bodies.didymos]    # extents_m, rotation_period_h, initial_phase_deg, spinning
//! [bodies.didymos.gravity]     # model, coefficients, degree, reference_radius_m, cosine, sine
//! [bodies.dimorphos]  # extents_m
//! [bodies.dimorphos.gravity]
//! [surface]           # restitution, restitution_nominal, rocks, friction_coefficient, settle_speed_mm_s, settle_criterion, max_bounces
//! [surface.rock_tilt.nominal]  # alpha, beta
//! [surface.rock_tilt.flat]     # alpha, beta
//! [integrator]        # rtol, atol
//! [outcome]           # escape_radius_m, final_time_h, deployment_distance_m
//! [navigation]        # position_3sigma_m, velocity_3sigma_mm_s (optional)
//! ```
//!
//! Measured quantities ([`Measured`]) are written as the plain value or as
//! `{ value = …, sigma = … }` with the 1σ uncertainty in the same unit.
//! Unknown fields are errors, as are missing required ones.
//!
//! # Overrides
//!
//! A file with `base = "<name or path>"` starts from that scenario (an
//! embedded name, or a file path relative to the overriding file's
//! directory) and changes only the fields it names. The two TOML documents
//! are merged before deserialising:
//!
//! - tables merge key by key, recursively;
//! - any other value (number, string, array, the plain form of a measured
//!   quantity) replaces the base's value whole;
//! - a table that sets `model` (a body's `gravity`) replaces the base's
//!   table whole, since the fields of one gravity model do not apply to
//!   another;
//! - `description` is not inherited.
//!
//! Bases may chain; a chain that loops is an error.
//!
//! # Validation
//!
//! [`Scenario::validate`] checks every field and reports each invalid value
//! on its own ([`FieldError`]: dotted path, value, what was expected).
//!
//! # Example
//!
//! ```
//! use ground_harness::integrator::{Dop853, Settings};
//! use ground_harness::scenario::Scenario;
//!
//! // The default scenario, with Dimorphos as the exact ellipsoid.
//! let scenario = Scenario::from_toml_str(
//!     "base = \"didymos-post-impact\"\n[bodies.dimorphos.gravity]\nmodel = \"ellipsoid\"\n",
//!     "exact-dimorphos",
//! )?;
//! let system = scenario.system()?;
//! let units = system.units;
//! // Released 2 km from the barycentre at 5 cm/s towards Dimorphos, for 1 h.
//! let x0 = units.length_from_m(2000.0);
//! let v0 = units.speed_from_cm_s(5.0);
//! let mut integrator = Dop853::new(Settings::new(scenario.integrator_tolerance()))?;
//! let run = integrator.integrate(
//!     &mut &system.dynamics,
//!     0.0,
//!     [x0, 0.0, 0.0, -v0, 0.0, 0.0],
//!     units.time_from_h(1.0),
//! )?;
//! assert!(run.stop_reason.is_success());
//! let position_m = units.position_to_m([run.y[0], run.y[1], run.y[2]]);
//! println!("after 1 h: {position_m:?} m from the barycentre (synodic frame)");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
pub mod fields;
mod measured;
mod parameters;
mod render;
mod system;
mod validation;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use error::{FieldError, ScenarioError};
pub use measured::Measured;
pub use parameters::{
    BetaParameters, Bodies, CoefficientSource, DEFAULT_HARMONIC_DEGREE, GravityKind, GravitySpec,
    IntegratorParameters, NavigationParameters, OutcomeParameters, PrimaryParameters, RockModel,
    RockTilts, SecondaryParameters, SurfaceParameters, SystemParameters,
};
pub use system::SystemModel;

use crate::integrator::Tolerance;

/// The embedded scenarios, `(name, TOML text)`.
const EMBEDDED: [(&str, &str); 6] = [
    (
        "didymos-post-impact",
        include_str!("../../scenarios/didymos-post-impact.toml"),
    ),
    (
        "didymos-pre-impact",
        include_str!("../../scenarios/didymos-pre-impact.toml"),
    ),
    (
        "dimorphos-post-dart-shape",
        include_str!("../../scenarios/dimorphos-post-dart-shape.toml"),
    ),
    (
        "paper-coefficients",
        include_str!("../../scenarios/paper-coefficients.toml"),
    ),
    (
        "literature",
        include_str!("../../scenarios/literature.toml"),
    ),
    (
        "zero-friction",
        include_str!("../../scenarios/zero-friction.toml"),
    ),
];

/// Names of the embedded scenarios, the default first.
const EMBEDDED_NAMES: [&str; 6] = [
    EMBEDDED[0].0,
    EMBEDDED[1].0,
    EMBEDDED[2].0,
    EMBEDDED[3].0,
    EMBEDDED[4].0,
    EMBEDDED[5].0,
];

/// Longest chain of `base` references followed.
const MAX_BASE_DEPTH: usize = 16;

/// Where a scenario came from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ScenarioOrigin {
    /// An embedded scenario.
    Embedded,
    /// A file.
    File(PathBuf),
    /// TOML text handed to [`Scenario::from_toml_str`].
    #[default]
    Text,
}

/// Identity of a loaded scenario.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ScenarioSource {
    /// Embedded name, file stem, or the name given with the text.
    pub name: String,
    /// Where it came from.
    pub origin: ScenarioOrigin,
    /// The chain of bases it was merged onto, nearest first.
    pub bases: Vec<String>,
}

impl ScenarioSource {
    /// How the scenario is named in messages: the embedded name, the file
    /// path, or the given name.
    #[must_use]
    pub fn label(&self) -> String {
        match &self.origin {
            ScenarioOrigin::File(path) => path.display().to_string(),
            ScenarioOrigin::Embedded | ScenarioOrigin::Text => self.name.clone(),
        }
    }
}

/// A resolved scenario: every parameter, after merging overrides onto their
/// bases. Fields are public data; [`Scenario::validate`] checks them and
/// [`Scenario::system`] turns them into dimensionless models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Where the scenario came from (not part of the TOML).
    #[serde(skip)]
    pub source: ScenarioSource,
    /// One-line description of the parameter set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Mass, mass ratio, separation and period.
    pub system: SystemParameters,
    /// Shapes, spin and gravity models of Didymos and Dimorphos.
    pub bodies: Bodies,
    /// Restitution, rocks and settling.
    pub surface: SurfaceParameters,
    /// Integrator tolerances.
    pub integrator: IntegratorParameters,
    /// Escape radius, propagation span, deployment distance.
    pub outcome: OutcomeParameters,
    /// Navigation knowledge errors at the decision points.
    #[serde(default)]
    pub navigation: NavigationParameters,
}

/// A scenario document to be read: embedded, a file, or given text.
enum Document {
    Embedded {
        name: &'static str,
        text: &'static str,
    },
    File(PathBuf),
    Text {
        name: String,
        text: String,
    },
}

impl Document {
    fn label(&self) -> String {
        match self {
            Self::Embedded { name, .. } => format!("embedded scenario {name}"),
            Self::File(path) => format!("scenario file {}", path.display()),
            Self::Text { name, .. } => format!("scenario {name}"),
        }
    }

    /// Key for loop detection and for the chain shown in messages.
    fn key(&self) -> String {
        match self {
            Self::Embedded { name, .. } => (*name).to_string(),
            Self::File(path) => std::fs::canonicalize(path)
                .unwrap_or_else(|_| path.clone())
                .display()
                .to_string(),
            Self::Text { name, .. } => name.clone(),
        }
    }

    fn text(&self) -> Result<String, ScenarioError> {
        match self {
            Self::Embedded { text, .. } => Ok((*text).to_string()),
            Self::File(path) => {
                std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
                    path: path.clone(),
                    source,
                })
            }
            Self::Text { text, .. } => Ok(text.clone()),
        }
    }

    /// The document named by `base = "<reference>"` inside this one: an
    /// embedded name, else a path relative to this file's directory (or to
    /// the working directory for text). Embedded scenarios base only on
    /// embedded ones.
    fn base(&self, reference: &str) -> Result<Self, ScenarioError> {
        if let Some(document) = embedded(reference) {
            return Ok(document);
        }
        match self {
            Self::Embedded { .. } => Err(ScenarioError::InvalidBase {
                origin: self.label(),
                value: format!("\"{reference}\""),
            }),
            Self::File(path) => {
                let directory = path.parent().unwrap_or_else(|| Path::new(""));
                Ok(Self::File(directory.join(reference)))
            }
            Self::Text { .. } => Ok(Self::File(PathBuf::from(reference))),
        }
    }
}

fn embedded(name: &str) -> Option<Document> {
    EMBEDDED
        .iter()
        .find(|(embedded_name, _)| *embedded_name == name)
        .map(|&(name, text)| Document::Embedded { name, text })
}

/// Merges `overrides` onto `base` by the rules in the module docs.
fn merge_tables(base: &mut toml::Table, overrides: toml::Table) {
    for (key, value) in overrides {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(base_table)), toml::Value::Table(override_table))
                if !override_table.contains_key("model") =>
            {
                merge_tables(base_table, override_table);
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Reads `document` and, recursively, its bases; returns the merged table.
/// `chain` collects the keys of the documents visited, outermost first.
fn resolve(document: &Document, chain: &mut Vec<String>) -> Result<toml::Table, ScenarioError> {
    let key = document.key();
    if chain.contains(&key) || chain.len() >= MAX_BASE_DEPTH {
        chain.push(key.clone());
        let problem = if chain.iter().filter(|visited| **visited == key).count() > 1 {
            "returns to a scenario already in it"
        } else {
            "is longer than 16 scenarios"
        };
        return Err(ScenarioError::BaseChain {
            origin: chain.first().cloned().unwrap_or_default(),
            chain: chain.join(" -> "),
            problem,
        });
    }
    chain.push(key);
    let text = document.text()?;
    let mut table: toml::Table = text.parse().map_err(|source| ScenarioError::Syntax {
        origin: document.label(),
        source,
    })?;
    match table.remove("base") {
        None => Ok(table),
        Some(toml::Value::String(reference)) => {
            let base_document = document.base(&reference)?;
            let mut merged = resolve(&base_document, chain)?;
            merged.remove("description");
            merge_tables(&mut merged, table);
            Ok(merged)
        }
        Some(other) => Err(ScenarioError::InvalidBase {
            origin: document.label(),
            value: other.to_string(),
        }),
    }
}

impl Scenario {
    /// Name of the default embedded scenario.
    pub const DEFAULT_NAME: &'static str = "didymos-post-impact";

    /// Names of the embedded scenarios, the default first.
    #[must_use]
    pub fn builtin_names() -> &'static [&'static str] {
        &EMBEDDED_NAMES
    }

    /// The scenario named `name_or_path`: an embedded scenario by name, else
    /// a TOML file at that path; `None` is the default scenario. The result
    /// is validated.
    pub fn load(name_or_path: Option<&str>) -> Result<Self, ScenarioError> {
        let Some(reference) = name_or_path else {
            return Self::builtin(Self::DEFAULT_NAME);
        };
        if embedded(reference).is_some() {
            return Self::builtin(reference);
        }
        let path = Path::new(reference);
        let looks_like_path = path.exists()
            || reference.ends_with(".toml")
            || reference.contains(std::path::MAIN_SEPARATOR)
            || reference.contains('/');
        if looks_like_path {
            Self::from_file(path)
        } else {
            Err(ScenarioError::Unknown {
                name: reference.to_string(),
                known: EMBEDDED_NAMES.join(", "),
            })
        }
    }

    /// The embedded scenario `name` ([`builtin_names`](Self::builtin_names)), validated.
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let document = embedded(name).ok_or_else(|| ScenarioError::Unknown {
            name: name.to_string(),
            known: EMBEDDED_NAMES.join(", "),
        })?;
        Self::from_document(&document, name.to_string(), ScenarioOrigin::Embedded)
    }

    /// The scenario in the TOML file at `path` (with its bases), validated.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.file_stem().map_or_else(
            || path.display().to_string(),
            |stem| stem.to_string_lossy().into_owned(),
        );
        Self::from_document(
            &Document::File(path.to_path_buf()),
            name,
            ScenarioOrigin::File(path.to_path_buf()),
        )
    }

    /// The scenario in TOML `text`, called `name` in messages, validated. A
    /// `base` is an embedded name or a path relative to the working directory.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Self, ScenarioError> {
        let document = Document::Text {
            name: name.to_string(),
            text: text.to_string(),
        };
        Self::from_document(&document, name.to_string(), ScenarioOrigin::Text)
    }

    fn from_document(
        document: &Document,
        name: String,
        origin: ScenarioOrigin,
    ) -> Result<Self, ScenarioError> {
        let mut chain = Vec::new();
        let table = resolve(document, &mut chain)?;
        let source = ScenarioSource {
            name,
            origin,
            bases: chain.into_iter().skip(1).collect(),
        };
        let mut scenario: Self = table.try_into().map_err(|error| ScenarioError::Schema {
            scenario: source.label(),
            source: error,
        })?;
        scenario.source = source;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Every invalid field value, each with its own message; empty when the
    /// scenario is valid.
    #[must_use]
    pub fn field_errors(&self) -> Vec<FieldError> {
        validation::field_errors(self)
    }

    /// Checks every field ([`ScenarioError::Invalid`] lists all failures).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let errors = self.field_errors();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError::Invalid {
                scenario: self.source.label(),
                errors,
            })
        }
    }

    /// The resolved scenario as a complete TOML document (no `base`), which
    /// loads back to the same parameters.
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|source| ScenarioError::Serialize {
            scenario: self.source.label(),
            source,
        })
    }

    /// The resolved scenario with units and derived quantities, as printed
    /// by `ground scenario show` (same as `Display`).
    #[must_use]
    pub fn render_resolved(&self) -> String {
        self.to_string()
    }

    /// The integrator tolerances for the six-component CR3BP state.
    #[must_use]
    pub fn integrator_tolerance(&self) -> Tolerance<6> {
        Tolerance::uniform(self.integrator.rtol, self.integrator.atol)
    }

    /// The tilt distribution of the rock model in use; `None` for a smooth surface.
    #[must_use]
    pub fn rock_tilt(&self) -> Option<BetaParameters> {
        self.surface.rock_tilt.for_model(self.surface.rocks)
    }
}
