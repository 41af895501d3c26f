//! A finished map's directory read back for the analyses downstream of it
//! (the design's limits and figures, the flight tables): `spec.json` (the
//! grid and the site), `cells.csv` (γ̃ per cell) and `settle_boundary.csv`
//! (v_max per angle and the fitted boundary), with the boundary images
//! beside them.

use std::path::{Path, PathBuf};

use tables::SurfaceModel;

use super::cells_file::{parse_cell, read_records};
use super::{CELLS_FILE, CellResult, GammaMapError, SPEC_FILE, surface_from_name, surface_name};

/// The settle-boundary file of a map.
pub const BOUNDARY_FILE: &str = "settle_boundary.csv";

/// The part of `spec.json` the downstream analyses read.
#[derive(Debug, serde::Deserialize)]
struct SpecConfig {
    latitude_deg: f64,
    longitude_deg: f64,
    azimuth_deg: f64,
    speeds_cm_s: Vec<f64>,
    impact_angles_deg: Vec<f64>,
    surfaces: Vec<SurfaceModel>,
    window_h: f64,
}

#[derive(Debug, serde::Deserialize)]
struct SpecFile {
    config: SpecConfig,
}

/// One row of `settle_boundary.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    /// The surface model.
    pub surface: SurfaceModel,
    /// Impact angle of the grid (deg).
    pub impact_angle_deg: f64,
    /// The largest grid speed that settles at this angle (cm/s), if any.
    pub v_max_cm_s: Option<f64>,
    /// The fitted boundary at this angle (cm/s), inside its range.
    pub fitted_v_max_cm_s: Option<f64>,
}

/// A map's directory, read.
#[derive(Debug, Clone)]
pub struct MapDirectory {
    /// Where it was read from.
    pub directory: PathBuf,
    /// The mapped site and the tangential direction (deg).
    pub latitude_deg: f64,
    /// Longitude of the site (deg).
    pub longitude_deg: f64,
    /// Azimuth of the tangential velocity (deg).
    pub azimuth_deg: f64,
    /// Grid speeds (cm/s).
    pub speeds_cm_s: Vec<f64>,
    /// Grid impact angles (deg).
    pub impact_angles_deg: Vec<f64>,
    /// Mapped surface models.
    pub surfaces: Vec<SurfaceModel>,
    /// Window after touchdown (h).
    pub window_h: f64,
    /// Every cell.
    pub cells: Vec<CellResult>,
    /// v_max per surface and angle.
    pub boundary: Vec<BoundaryPoint>,
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> GammaMapError + use<> {
    let path = path.to_path_buf();
    move |source| GammaMapError::Io {
        path: path.clone(),
        source,
    }
}

fn file_error(path: &Path, line: usize, message: String) -> GammaMapError {
    GammaMapError::ResultsFile {
        path: path.to_path_buf(),
        line,
        message,
    }
}

fn optional_number(field: Option<&str>) -> Result<Option<f64>, String> {
    match field {
        None | Some("") => Ok(None),
        Some(text) => text
            .parse::<f64>()
            .map(Some)
            .map_err(|_| format!("'{text}' is not a number")),
    }
}

impl MapDirectory {
    /// Reads the map in `directory`, a finished run whose files match its
    /// manifest; every file error names the file and the line.
    pub fn read(directory: &Path) -> Result<MapDirectory, GammaMapError> {
        crate::result_dir::verify(directory)?;
        let spec_path = directory.join(SPEC_FILE);
        let text = std::fs::read_to_string(&spec_path).map_err(io_error(&spec_path))?;
        let spec: SpecFile = serde_json::from_str(&text).map_err(|e| {
            file_error(
                &spec_path,
                e.line(),
                format!("not the spec of a γ̃ map: {e}"),
            )
        })?;
        let cells_path = directory.join(CELLS_FILE);
        let spec_sha256 = crate::result_dir::sha256_hex(text.as_bytes());
        let mut cells = Vec::new();
        for (line, record) in read_records(&cells_path)? {
            cells.push(
                parse_cell(&record, &spec_sha256).map_err(|m| file_error(&cells_path, line, m))?,
            );
        }
        let expected = spec.config.speeds_cm_s.len()
            * spec.config.impact_angles_deg.len()
            * spec.config.surfaces.len();
        if cells.len() != expected {
            return Err(file_error(
                &cells_path,
                cells.len() + 1,
                format!(
                    "{} cells where the map has {expected}: an unfinished run (finish it with --resume)",
                    cells.len()
                ),
            ));
        }
        let boundary_path = directory.join(BOUNDARY_FILE);
        let bytes = std::fs::read(&boundary_path).map_err(io_error(&boundary_path))?;
        let mut reader = csv::ReaderBuilder::new().from_reader(bytes.as_slice());
        let mut boundary = Vec::new();
        for (index, record) in reader.records().enumerate() {
            let line = index + 2;
            let record = record.map_err(|e| file_error(&boundary_path, line, e.to_string()))?;
            let surface = record
                .get(0)
                .and_then(surface_from_name)
                .ok_or_else(|| file_error(&boundary_path, line, "unknown surface".into()))?;
            let impact_angle_deg = optional_number(record.get(1))
                .ok()
                .flatten()
                .ok_or_else(|| file_error(&boundary_path, line, "no impact angle".into()))?;
            let v_max_cm_s =
                optional_number(record.get(2)).map_err(|m| file_error(&boundary_path, line, m))?;
            let fitted_v_max_cm_s =
                optional_number(record.get(3)).map_err(|m| file_error(&boundary_path, line, m))?;
            boundary.push(BoundaryPoint {
                surface,
                impact_angle_deg,
                v_max_cm_s,
                fitted_v_max_cm_s,
            });
        }
        Ok(MapDirectory {
            directory: directory.to_path_buf(),
            latitude_deg: spec.config.latitude_deg,
            longitude_deg: spec.config.longitude_deg,
            azimuth_deg: spec.config.azimuth_deg,
            speeds_cm_s: spec.config.speeds_cm_s,
            impact_angles_deg: spec.config.impact_angles_deg,
            surfaces: spec.config.surfaces,
            window_h: spec.config.window_h,
            cells,
            boundary,
        })
    }

    /// The settle-boundary image of `surface` (it exists when the boundary
    /// could be fitted).
    pub fn boundary_image(&self, surface: SurfaceModel) -> PathBuf {
        self.directory
            .join(format!("settle_boundary_{}.bin", surface_name(surface)))
    }

    /// The mean-speed limit the map implies for touchdowns at angles up to
    /// `max_impact_angle_deg`: the smallest v_max over every mapped surface
    /// and every grid angle in [0, max_impact_angle_deg] (cm/s). `None`
    /// when some such angle has no settling speed on some surface.
    pub fn speed_limit_cm_s(&self, max_impact_angle_deg: f64) -> Option<f64> {
        let mut limit = f64::INFINITY;
        let mut any = false;
        for point in self
            .boundary
            .iter()
            .filter(|p| p.impact_angle_deg <= max_impact_angle_deg)
        {
            limit = limit.min(point.v_max_cm_s?);
            any = true;
        }
        any.then_some(limit)
    }

    /// γ̃ (full state, end of the window) of `surface` as rows over speeds
    /// and columns over angles (a heat map's layout).
    pub fn gamma_grid(&self, surface: SurfaceModel) -> Vec<Vec<Option<f64>>> {
        self.speeds_cm_s
            .iter()
            .map(|speed| {
                self.impact_angles_deg
                    .iter()
                    .map(|angle| {
                        self.cells
                            .iter()
                            .find(|c| {
                                c.surface == surface
                                    && c.speed_cm_s == *speed
                                    && c.impact_angle_deg == *angle
                            })
                            .map(|c| c.gamma.full)
                    })
                    .collect()
            })
            .collect()
    }
}
