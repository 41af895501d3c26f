//! Why a scenario could not be loaded, validated or turned into models.

use std::fmt;
use std::path::PathBuf;

use crate::dynamics::DynamicsError;
use crate::gravity::GravityError;
use crate::units::UnitsError;

/// One invalid field value: its dotted path, the value found and what was
/// expected. Displayed as `path = value: expected`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field, with array indices (`bodies.dimorphos.extents_m[1]`).
    pub path: String,
    /// The offending value as written (`-4`, `[0.9, 0.5]`, `missing`).
    pub value: String,
    /// What was expected, with the unit.
    pub expected: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.path, self.value, self.expected)
    }
}

/// Everything that can go wrong with a scenario. Each variant names the
/// scenario (or file) concerned.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Neither an embedded scenario nor an existing file.
    #[error(
        "unknown scenario `{name}`: not an embedded scenario (one of: {known}) and not a path to a scenario file"
    )]
    Unknown {
        /// The name asked for.
        name: String,
        /// The embedded names, comma-separated.
        known: String,
    },
    /// A scenario file could not be read.
    #[error("cannot read scenario file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error (the message carries the line and column).
    #[error("{origin}: {source}")]
    Syntax {
        /// The scenario or file with the error.
        origin: String,
        /// The parser's error.
        source: toml::de::Error,
    },
    /// `base` is not a string naming a scenario.
    #[error(
        "{origin}: base = {value}: expected the name of an embedded scenario or a path to a scenario file"
    )]
    InvalidBase {
        /// The scenario or file that names the base.
        origin: String,
        /// The value of `base` as written.
        value: String,
    },
    /// The chain of bases returns to a scenario already in it, or is too long.
    #[error("{origin}: the chain of bases {chain} {problem}")]
    BaseChain {
        /// The scenario or file where the chain started.
        origin: String,
        /// The chain, `a -> b -> …`.
        chain: String,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// The resolved parameters do not fit the schema: an unknown field, a
    /// missing one, or a value of the wrong type (the message names the
    /// field's dotted path).
    #[error("scenario {scenario}: {source}")]
    Schema {
        /// The scenario.
        scenario: String,
        /// The deserialiser's error.
        source: toml::de::Error,
    },
    /// One or more field values are out of range; one message per field.
    #[error("scenario {scenario}: {} invalid value(s):\n{}", errors.len(), list(errors))]
    Invalid {
        /// The scenario.
        scenario: String,
        /// Every invalid value found.
        errors: Vec<FieldError>,
    },
    /// A body's gravity model could not be built.
    #[error("scenario {scenario}: gravity model of {body}: {source}")]
    Gravity {
        /// The scenario.
        scenario: String,
        /// `didymos` or `dimorphos`.
        body: &'static str,
        /// The gravity module's error.
        source: GravityError,
    },
    /// The unit system could not be built.
    #[error("scenario {scenario}: {source}")]
    Units {
        /// The scenario.
        scenario: String,
        /// The units module's error.
        source: UnitsError,
    },
    /// The dynamics model could not be built.
    #[error("scenario {scenario}: {source}")]
    Dynamics {
        /// The scenario.
        scenario: String,
        /// The dynamics module's error.
        source: DynamicsError,
    },
    /// The resolved scenario could not be written as TOML.
    #[error("scenario {scenario}: cannot write as TOML: {source}")]
    Serialize {
        /// The scenario.
        scenario: String,
        /// The serialiser's error.
        source: toml::ser::Error,
    },
}

impl ScenarioError {
    /// The invalid field values, if this is a validation error.
    #[must_use]
    pub fn field_errors(&self) -> &[FieldError] {
        match self {
            Self::Invalid { errors, .. } => errors,
            _ => &[],
        }
    }
}

fn list(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(|error| format!("  - {error}"))
        .collect::<Vec<_>>()
        .join("\n")
}
