//! Pieces shared by the analyses whose results are files written as they
//! are computed and resumed later (`monte-carlo` samples, `gamma-map`
//! cells): shortest round-trip numbers in CSV, atomic writes, staged fresh
//! runs, and reading the complete rows of a file cut short.

use std::io;
use std::path::{Path, PathBuf};

/// How a resumable run treats the results file of an earlier run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WriteMode {
    /// Start over: replace the spec and the results file.
    Fresh,
    /// Keep the finished results of an existing file (after checking its
    /// header and that the spec describes the same run) and compute only
    /// the others; with no results file yet, start over.
    Resume,
}

/// `f64` fields as their shortest round-trip text (`{:?}`): a row read back
/// is bit for bit the value written.
pub mod shortest {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    /// Writes the shortest round-trip text.
    pub fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(&format_args!("{value:?}"))
    }

    /// Parses a number.
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse::<f64>()
            .map_err(|_| D::Error::custom(format!("`{text}`: expected a number")))
    }
}

/// `Option<f64>` fields: the number as in [`shortest`], or empty.
pub mod shortest_optional {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    /// Writes the number or nothing.
    pub fn serialize<S: Serializer>(value: &Option<f64>, serializer: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(value) => serializer.collect_str(&format_args!("{value:?}")),
            None => serializer.serialize_str(""),
        }
    }

    /// Parses a number or nothing.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<f64>, D::Error> {
        let text = String::deserialize(deserializer)?;
        if text.is_empty() {
            return Ok(None);
        }
        text.parse::<f64>()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("`{text}`: expected a number or nothing")))
    }
}

/// Writes `text` to `path` through a temporary file renamed over it, so a
/// reader never sees half a file.
pub fn write_atomically(path: &Path, text: &str) -> Result<(), (PathBuf, io::Error)> {
    write_bytes_atomically(path, text.as_bytes())
}

/// [`write_atomically`] for bytes: the temporary file (`<path>.<pid>.tmp`,
/// so two writers never share one) is synced before the rename.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), (PathBuf, io::Error)> {
    use std::io::Write;
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(format!(".{}.tmp", std::process::id()));
    let temporary = PathBuf::from(temporary);
    let written = std::fs::File::create(&temporary).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err((temporary, e));
    }
    std::fs::rename(&temporary, path).map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        (path.to_path_buf(), e)
    })
}

/// The files of a fresh run before its first result exists: each written
/// as `<name>.new` beside the earlier run's and moved into place when the
/// first result is, so a run that fails before that leaves the earlier
/// files as they were.
#[derive(Debug)]
pub struct StagedFiles {
    pairs: Vec<(PathBuf, PathBuf)>,
}

impl StagedFiles {
    /// Staged paths for the files `names` of `directory`, in that order.
    pub fn new(directory: &Path, names: &[&str]) -> StagedFiles {
        StagedFiles {
            pairs: names
                .iter()
                .map(|name| (directory.join(format!("{name}.new")), directory.join(name)))
                .collect(),
        }
    }

    /// The staged path of file number `index`.
    pub fn staged(&self, index: usize) -> &Path {
        self.pairs.get(index).map_or(Path::new(""), |(s, _)| s)
    }

    /// Replaces the run's files by the staged ones, in reverse order (the
    /// data file, given first, last). An open file keeps being written
    /// under its new name.
    pub fn move_into_place(self) -> Result<(), (PathBuf, io::Error)> {
        for (staged, target) in self.pairs.iter().rev() {
            std::fs::rename(staged, target).map_err(|e| (target.clone(), e))?;
        }
        Ok(())
    }

    /// Removes the staged files.
    pub fn discard(self) {
        for (staged, _) in &self.pairs {
            let _ = std::fs::remove_file(staged);
        }
    }
}

/// A CSV reader of rows without a header of their own (the caller checks
/// the header line), tolerant of rows of the wrong length so they can be
/// reported by line.
pub fn rows_reader(bytes: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes)
}

/// Complete records with their line numbers, and the valid length in
/// bytes.
pub type Records = (Vec<(usize, csv::StringRecord)>, u64);

/// The complete records of `bytes` after the header line `header` (with
/// its newline), each with its line number (from 2), and the length of the
/// valid part (header and complete records). A last record whose newline
/// is missing (a write cut short) is left out. An empty file, or one cut
/// inside its header, has no records and a valid length of 0; a different
/// header is an error at line 1.
pub fn complete_records(bytes: &[u8], header: &str) -> Result<Records, (usize, String)> {
    if !bytes.starts_with(header.as_bytes()) {
        if header.as_bytes().starts_with(bytes) {
            return Ok((Vec::new(), 0));
        }
        return Err((
            1,
            format!("the header is not the expected `{}`", header.trim_end()),
        ));
    }
    let body = bytes.get(header.len()..).unwrap_or(&[]);
    let mut rows = rows_reader(body);
    let mut record = csv::StringRecord::new();
    let mut records = Vec::new();
    let mut valid = header.len();
    loop {
        let line = records.len() + 2;
        let more = rows
            .read_record(&mut record)
            .map_err(|e| (line, e.to_string()))?;
        if !more {
            break;
        }
        let end = usize::try_from(rows.position().byte()).unwrap_or(usize::MAX);
        if end == 0 || body.get(end - 1) != Some(&b'\n') {
            break;
        }
        records.push((line, record.clone()));
        valid = header.len() + end;
    }
    Ok((records, valid as u64))
}

/// A csv deserialisation error as a message naming the column of
/// `columns`.
pub fn describe_csv_error(error: &csv::Error, columns: &[&str]) -> String {
    match error.kind() {
        csv::ErrorKind::Deserialize { err, .. } => {
            let column = err
                .field()
                .and_then(|index| columns.get(index as usize))
                .copied()
                .unwrap_or("?");
            format!("{column}: {}", err.kind())
        }
        _ => error.to_string(),
    }
}
