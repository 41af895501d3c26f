//! The design file (`design.json` of `ground design point|robust`) read
//! back: the one reader of every command that takes a design (`design
//! robust --point`, `design validate --designs`, `tables build --design`,
//! `hil-sim sil --design`). Every value is checked when the file is read,
//! and an error names the file and the field (`decision.braking_time_h`),
//! never a flag the reading command does not have.

use std::path::{Path, PathBuf};

use super::robust::{LandingStatistics, UncertaintyModel};
use super::{DecisionVector, DesignError, DesignProblem};
use crate::scenario::Scenario;
use crate::valid_range::{ValidRange, format_number, inputs as range};

/// `format` of a design file.
pub const DESIGN_FILE_FORMAT: &str = "ground-design";
/// The design-file version this ground writes and reads.
pub const DESIGN_FILE_VERSION: u32 = 1;

/// A manoeuvre's Δv magnitude in a design file: up to 1 m/s (ten times the
/// system's escape speed at the deployment distance).
pub const MANOEUVRE_CM_S: ValidRange = ValidRange::closed(0.0, 100.0, "cm/s");
/// A manoeuvre's elevation from the synodic x–y plane.
pub const ELEVATION_DEG: ValidRange = ValidRange::closed(-90.0, 90.0, "deg");
/// A 3σ pointing error per tilt axis.
pub const POINTING_3SIGMA_DEG: ValidRange = ValidRange::closed_open(0.0, 90.0, "deg");

/// Why a design file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DesignFileError {
    /// The file could not be read.
    #[error("{path}: {source}", path = .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// Not a design file of this version, or not JSON.
    #[error("{path}: {message}", path = .path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A value is missing or out of its range.
    #[error("{path}: {field} = {value}: {expected}", path = .path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, as a dotted path (`decision.deployment.magnitude_cm_s`).
        field: String,
        /// Its value as found.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// The design file is in a result directory and differs from its
    /// manifest.
    #[error(transparent)]
    ResultDir(#[from] crate::result_dir::ResultDirError),
}

/// A design file, read and checked.
#[derive(Debug, Clone)]
pub struct DesignFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// `point` or `robust`.
    pub kind: String,
    /// The decision vector.
    pub decision: DecisionVector,
    /// Target latitude (deg).
    pub latitude_deg: f64,
    /// Target longitude (deg).
    pub longitude_deg: f64,
    /// Deployment distance from the barycentre (m).
    pub deployment_distance_m: f64,
    /// The design's window (h).
    pub window_h: f64,
    /// The uncertainty it was designed for (the defaults when it has none).
    pub uncertainty: UncertaintyModel,
    /// The scenario it was designed in (as written).
    pub scenario: serde_json::Value,
    /// The statistics its design predicted (robust designs).
    pub predicted: Option<LandingStatistics>,
    /// The whole document.
    pub document: serde_json::Value,
    /// Its bytes.
    pub bytes: Vec<u8>,
}

/// The design-file field a `DesignProblem::new` parameter comes from.
fn field_of_parameter(name: &str) -> &str {
    match name {
        "--latitude-deg" => "target.latitude_deg",
        "--longitude-deg" => "target.longitude_deg",
        "--hours" => "window_h",
        "--deployment-distance-m" => "deployment.distance_m",
        other => other,
    }
}

impl DesignFile {
    /// Reads `path`: checks it against its directory's manifest when it is
    /// in a result directory, then its format, version and every value.
    pub fn read(path: &Path) -> Result<DesignFile, DesignFileError> {
        crate::result_dir::verify_file(path)?;
        let bytes = std::fs::read(path).map_err(|source| DesignFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let format = |message: String| DesignFileError::Format {
            path: path.to_path_buf(),
            message,
        };
        let document: serde_json::Value =
            serde_json::from_slice(&bytes).map_err(|e| format(format!("not JSON: {e}")))?;
        if document["format"] != DESIGN_FILE_FORMAT {
            return Err(format(format!(
                "not a design file (its \"format\" is not \"{DESIGN_FILE_FORMAT}\")"
            )));
        }
        if document["version"] != DESIGN_FILE_VERSION {
            return Err(format(format!(
                "design file version {} (this ground reads {DESIGN_FILE_VERSION})",
                document["version"]
            )));
        }
        let field = |name: &str, value: String, expected: String| DesignFileError::Field {
            path: path.to_path_buf(),
            field: name.to_string(),
            value,
            expected,
        };
        let number = |name: &str, valid: ValidRange| -> Result<f64, DesignFileError> {
            let pointer = format!("/{}", name.replace('.', "/"));
            match document.pointer(&pointer) {
                None | Some(serde_json::Value::Null) => Err(field(
                    name,
                    "missing".into(),
                    format!("expected a number in {valid}"),
                )),
                Some(value) => {
                    let x = value.as_f64().ok_or_else(|| {
                        field(
                            name,
                            value.to_string(),
                            format!("expected a number in {valid}"),
                        )
                    })?;
                    valid
                        .check(x)
                        .map_err(|expected| field(name, format_number(x), expected))
                }
            }
        };
        let window_h = match document.get("window_h") {
            None | Some(serde_json::Value::Null) => 12.0,
            Some(_) => number("window_h", range::DURATION_H)?,
        };
        let manoeuvre = |prefix: &str| -> Result<super::Manoeuvre, DesignFileError> {
            Ok(super::Manoeuvre {
                magnitude_cm_s: number(&format!("{prefix}.magnitude_cm_s"), MANOEUVRE_CM_S)?,
                azimuth_deg: number(&format!("{prefix}.azimuth_deg"), range::ANGLE_DEG)?,
                elevation_deg: number(&format!("{prefix}.elevation_deg"), ELEVATION_DEG)?,
            })
        };
        let decision = DecisionVector {
            deployment: manoeuvre("decision.deployment")?,
            braking: manoeuvre("decision.braking")?,
            braking_time_h: number(
                "decision.braking_time_h",
                ValidRange::open(0.0, window_h, "h (inside the design's window, window_h)"),
            )?,
        };
        let uncertainty = match document.get("uncertainty") {
            None | Some(serde_json::Value::Null) => UncertaintyModel::default(),
            Some(_) => UncertaintyModel {
                position_3sigma_m: number(
                    "uncertainty.position_3sigma_m",
                    range::POSITION_SIGMA_M,
                )?,
                magnitude_3sigma_percent: number(
                    "uncertainty.magnitude_3sigma_percent",
                    range::STOKES_PERCENT,
                )?,
                pointing_3sigma_deg: number(
                    "uncertainty.pointing_3sigma_deg",
                    POINTING_3SIGMA_DEG,
                )?,
            },
        };
        // The limits a design carries (read by `tables build`), checked if
        // present.
        for (name, valid) in [
            ("config.max_miss_m", range::LIMIT_DISTANCE_M),
            ("config.max_mean_speed_cm_s", range::TOUCHDOWN_SPEED_CM_S),
            ("config.max_speed_cm_s", range::TOUCHDOWN_SPEED_CM_S),
            ("config.max_mean_impact_angle_deg", range::LIMIT_ANGLE_DEG),
            ("config.max_impact_angle_deg", range::LIMIT_ANGLE_DEG),
        ] {
            let pointer = format!("/{}", name.replace('.', "/"));
            if document.pointer(&pointer).is_some_and(|v| !v.is_null()) {
                number(name, valid)?;
            }
        }
        Ok(DesignFile {
            path: path.to_path_buf(),
            kind: document["kind"].as_str().unwrap_or("?").to_string(),
            decision,
            latitude_deg: number("target.latitude_deg", range::LATITUDE_DEG)?,
            longitude_deg: number("target.longitude_deg", range::ANGLE_DEG)?,
            deployment_distance_m: number("deployment.distance_m", range::DEPLOYMENT_DISTANCE_M)?,
            window_h,
            uncertainty,
            scenario: document["scenario"].clone(),
            predicted: serde_json::from_value(document["predicted"]["statistics"].clone()).ok(),
            bytes,
            document,
        })
    }

    /// The design's problem in `scenario`, which must be the one it was
    /// designed in; a value the problem refuses (a deployment point inside
    /// Dimorphos) is named by its field.
    pub fn problem(&self, scenario: &Scenario) -> Result<DesignProblem, DesignFileError> {
        if serde_json::to_value(scenario).ok().as_ref() != Some(&self.scenario) {
            return Err(DesignFileError::Format {
                path: self.path.clone(),
                message: "designed in another scenario than the one in use (compare its \"scenario\" with `ground scenario show`, or give --scenario)".into(),
            });
        }
        DesignProblem::new(
            scenario,
            Some(self.deployment_distance_m),
            self.latitude_deg,
            self.longitude_deg,
            self.window_h,
        )
        .map_err(|e| match e {
            DesignError::Parameter {
                name,
                value,
                expected,
            } => DesignFileError::Field {
                path: self.path.clone(),
                field: field_of_parameter(name).to_string(),
                value,
                expected,
            },
            other => DesignFileError::Format {
                path: self.path.clone(),
                message: other.to_string(),
            },
        })
    }
}
