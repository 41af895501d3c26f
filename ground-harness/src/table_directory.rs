//! A directory of flight tables (`ground tables build`) read back, checked
//! before anything uses it: the one reader of the SIL, the uplink and
//! `ground tables show`.
//!
//! The checks, in order: the directory is a finished result whose every
//! file matches its manifest ([`crate::result_dir::verify`]); the
//! manifest's `contents.tables` lists each image with its kind and slot id;
//! each image decodes and validates; its header's kind and id are the
//! manifest's and the file's name is the one of that slot (a deployment
//! surrogate copied over `surrogate_braking.bin` is refused); its
//! provenance record (`<name>.prov.json`, the one naming of every table
//! image) hashes to the header's digest.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use tables::{DecisionPoint, SurfaceModel, TableKind};

use crate::analyses::gamma_map::surface_name;
use crate::result_dir::{self, Manifest, ResultDirError};

/// The provenance record of an image: `x.bin` → `x.prov.json`.
pub fn provenance_path(image: &Path) -> PathBuf {
    image.with_extension("prov.json")
}

/// The name of a decision point in file names.
pub fn point_file_name(point: DecisionPoint) -> &'static str {
    match point {
        DecisionPoint::Deployment => "deployment",
        DecisionPoint::Braking => "braking",
    }
}

/// The file name of the image in slot `id` of `kind`
/// (`surrogate_deployment.bin`, `settle_boundary_flat-rocks.bin`, …), or
/// `None` for an id that has no slot.
pub fn image_file_name(kind: TableKind, id: u16) -> Option<String> {
    match kind {
        TableKind::Surrogate => {
            DecisionPoint::from_id(id).map(|p| format!("surrogate_{}.bin", point_file_name(p)))
        }
        TableKind::Limits => {
            DecisionPoint::from_id(id).map(|p| format!("limits_{}.bin", point_file_name(p)))
        }
        TableKind::SettleBoundary => {
            SurfaceModel::from_id(id).map(|s| format!("settle_boundary_{}.bin", surface_name(s)))
        }
    }
}

/// The name of a table kind in the manifest (`Surrogate`, `Limits`,
/// `SettleBoundary`).
pub fn kind_name(kind: TableKind) -> &'static str {
    match kind {
        TableKind::Surrogate => "Surrogate",
        TableKind::Limits => "Limits",
        TableKind::SettleBoundary => "SettleBoundary",
    }
}

/// Why a table directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TableDirectoryError {
    /// Not a finished result, or a file changed after it finished.
    #[error(transparent)]
    ResultDir(#[from] ResultDirError),
    /// The manifest's table list is missing or malformed.
    #[error("{path}: {message}", path = .path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An image does not decode, or is not the table its entry says.
    #[error("{path}: {message}", path = .path.display())]
    Image {
        /// The image.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {source}", path = .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
}

/// One image of the directory, checked.
#[derive(Debug, Clone)]
pub struct TableFile {
    /// File name in the directory.
    pub name: String,
    /// Its kind (from its header, equal to the manifest's).
    pub kind: TableKind,
    /// Its slot id (likewise).
    pub id: u16,
    /// The image bytes.
    pub image: Vec<u8>,
    /// The provenance record, parsed.
    pub provenance: serde_json::Value,
}

/// A table directory, every image checked.
#[derive(Debug, Clone)]
pub struct TableDirectory {
    /// Where it was read from.
    pub directory: PathBuf,
    /// The images in manifest order.
    pub files: Vec<TableFile>,
    /// The directory's manifest.
    pub manifest: Manifest,
}

fn kind_from_name(name: &str) -> Option<TableKind> {
    [
        TableKind::Surrogate,
        TableKind::Limits,
        TableKind::SettleBoundary,
    ]
    .into_iter()
    .find(|k| kind_name(*k) == name)
}

/// Checks `image` (read from `path`) in full: header, CRC, payload.
fn validate(path: &Path, image: &[u8]) -> Result<tables::TableHeader, TableDirectoryError> {
    let invalid = |e: tables::TableError| TableDirectoryError::Image {
        path: path.to_path_buf(),
        message: format!("not a valid table image: {e}"),
    };
    let header = tables::decode_header(image).map_err(invalid)?;
    match header.kind {
        TableKind::Surrogate => tables::decode::<tables::SurrogateTable<f32>>(image)
            .map(|_| ())
            .map_err(invalid)?,
        TableKind::Limits => tables::decode::<tables::LimitsTable>(image)
            .map(|_| ())
            .map_err(invalid)?,
        TableKind::SettleBoundary => tables::decode::<tables::SettleBoundaryTable>(image)
            .map(|_| ())
            .map_err(invalid)?,
    }
    Ok(header)
}

/// Checks that the provenance record `record_path` hashes to the header
/// digest of the image at `image_path`; returns the record's bytes.
pub fn check_provenance(
    image_path: &Path,
    header: &tables::TableHeader,
    record_path: &Path,
) -> Result<Vec<u8>, TableDirectoryError> {
    let bytes = std::fs::read(record_path).map_err(|source| TableDirectoryError::Io {
        path: record_path.to_path_buf(),
        source,
    })?;
    let digest: [u8; 32] = Sha256::digest(&bytes).into();
    if digest != header.meta.provenance_digest {
        return Err(TableDirectoryError::Image {
            path: image_path.to_path_buf(),
            message: format!(
                "its provenance record {} does not match the digest in its header",
                record_path.display()
            ),
        });
    }
    Ok(bytes)
}

impl TableDirectory {
    /// Reads and checks `directory` (see the module documentation).
    pub fn read(directory: &Path) -> Result<TableDirectory, TableDirectoryError> {
        let manifest = result_dir::verify(directory)?;
        let manifest_path = directory.join(result_dir::MANIFEST_FILE);
        let bad = |message: String| TableDirectoryError::Manifest {
            path: manifest_path.clone(),
            message,
        };
        if manifest.command != "ground tables build" {
            return Err(bad(format!(
                "a result of `{}`, not of `ground tables build`",
                manifest.command
            )));
        }
        let entries = manifest.contents["tables"]
            .as_array()
            .ok_or_else(|| bad("no table list (contents.tables)".into()))?;
        let mut files: Vec<TableFile> = Vec::with_capacity(entries.len());
        for (n, entry) in entries.iter().enumerate() {
            let field = |name: &str| {
                entry
                    .get(name)
                    .ok_or_else(|| bad(format!("table {n}: no `{name}`")))
            };
            let name = field("file")?
                .as_str()
                .ok_or_else(|| bad(format!("table {n}: `file` is not a string")))?
                .to_string();
            let kind = field("kind")?
                .as_str()
                .and_then(kind_from_name)
                .ok_or_else(|| {
                    bad(format!(
                        "table {n} ({name}): `kind` is not Surrogate, Limits or SettleBoundary"
                    ))
                })?;
            let id = field("id")?
                .as_u64()
                .and_then(|v| u16::try_from(v).ok())
                .ok_or_else(|| bad(format!("table {n} ({name}): `id` is not a slot id")))?;
            let path = directory.join(&name);
            let expected_name = image_file_name(kind, id).ok_or_else(|| {
                bad(format!(
                    "table {n} ({name}): {} id {id} has no slot",
                    kind_name(kind)
                ))
            })?;
            if name != expected_name {
                return Err(bad(format!(
                    "table {n}: the {} of slot {id} must be {expected_name}, not {name}",
                    kind_name(kind)
                )));
            }
            if files.iter().any(|f| f.kind == kind && f.id == id) {
                return Err(bad(format!(
                    "table {n} ({name}): {} id {id} listed twice",
                    kind_name(kind)
                )));
            }
            let image = std::fs::read(&path).map_err(|source| TableDirectoryError::Io {
                path: path.clone(),
                source,
            })?;
            let header = validate(&path, &image)?;
            if header.kind != kind || header.meta.table_id != id {
                return Err(TableDirectoryError::Image {
                    path,
                    message: format!(
                        "its header says {} id {}, its name and the manifest {} id {id}",
                        kind_name(header.kind),
                        header.meta.table_id,
                        kind_name(kind)
                    ),
                });
            }
            let record = check_provenance(&path, &header, &provenance_path(&path))?;
            let provenance =
                serde_json::from_slice(&record).map_err(|e| TableDirectoryError::Image {
                    path: provenance_path(&path),
                    message: format!("not a provenance record: {e}"),
                })?;
            files.push(TableFile {
                name,
                kind,
                id,
                image,
                provenance,
            });
        }
        Ok(TableDirectory {
            directory: directory.to_path_buf(),
            files,
            manifest,
        })
    }

    /// The image of slot `id` of `kind`, if the directory has it.
    pub fn get(&self, kind: TableKind, id: u16) -> Option<&TableFile> {
        self.files.iter().find(|f| f.kind == kind && f.id == id)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_slot_has_one_file_name_and_no_other_id_has_one() {
        assert_eq!(
            image_file_name(TableKind::Surrogate, 1).unwrap(),
            "surrogate_braking.bin"
        );
        assert_eq!(
            image_file_name(TableKind::SettleBoundary, 2).unwrap(),
            "settle_boundary_flat-rocks.bin"
        );
        assert!(image_file_name(TableKind::Limits, 2).is_none());
        assert!(image_file_name(TableKind::SettleBoundary, 3).is_none());
        assert_eq!(
            provenance_path(Path::new("d/limits_braking.bin")),
            Path::new("d/limits_braking.prov.json")
        );
    }
}
