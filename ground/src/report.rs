//! The one report writer of every command: CSV files (units in the column
//! names), JSON documents, figures and the Markdown summary, all in the
//! command's output directory, with the list of files written.
//!
//! A command builds a [`Report`] for its directory, writes its data through
//! it ([`Report::csv`], [`Report::json`], [`Report::figure`]), and ends with
//! [`Report::finish`], which writes `summary.md`, prints it and names the
//! directory. Markdown text is built with [`Markdown`], whose tables all
//! have the same layout (`| a | b |` rows under an alignment line).

use std::fmt::{Display, Write as _};
use std::path::{Path, PathBuf};

use crate::cli::CliError;
use crate::plots::PlotError;
use ground_harness::result_dir::{Request, ResultDir};

/// A command's output directory and the files written to it, in order.
///
/// The directory is a [`ResultDir`]: the run writes into its staging
/// directory ([`Report::root`]) and [`Report::finish`] (or
/// [`Report::commit`]) puts it in place with its manifest; a run that
/// fails before that leaves `--out` as it was.
#[derive(Debug)]
pub struct Report {
    dir: ResultDir,
    files: Vec<String>,
}

/// `dir`, or `out/<name>` when `None`.
pub fn out_dir(dir: Option<&Path>, name: &str) -> PathBuf {
    dir.map_or_else(|| Path::new("out").join(name), Path::to_path_buf)
}

impl Report {
    /// Begins the run of `request` in `dir` (or `out/<name>`): takes its
    /// lock and checks what it may replace (see [`ResultDir::begin`]);
    /// notes (a stale lock taken over) go to stderr.
    pub fn begin(dir: Option<&Path>, name: &str, request: Request<'_>) -> Result<Report, CliError> {
        let out = out_dir(dir, name);
        let dir = ResultDir::begin(&out, request)?;
        for note in dir.notes() {
            eprintln!("note: {note}");
        }
        Ok(Report {
            dir,
            files: Vec::new(),
        })
    }

    /// A one-shot command's report (it replaces an earlier result of the
    /// same command once it has finished; anything else needs `force`).
    pub fn new(
        dir: Option<&Path>,
        name: &str,
        command: &str,
        force: bool,
    ) -> Result<Report, CliError> {
        Report::begin(dir, name, Request::replaceable(command, force))
    }

    /// The directory the run writes into (the staging directory).
    pub fn root(&self) -> &Path {
        self.dir.path()
    }

    /// Where the result will be: `--out`.
    pub fn target(&self) -> &Path {
        self.dir.target()
    }

    /// The path of `name` inside the directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.root().join(name)
    }

    /// The files written (or registered) so far, in order.
    pub fn files(&self) -> &[String] {
        &self.files
    }

    /// Record `name` as one of the run's files: one written by the library
    /// (a campaign's `samples.csv`), or one about to be written whose name
    /// must already appear in the list (a JSON summary listing itself).
    pub fn register(&mut self, name: &str) {
        if !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
    }

    /// Write the CSV file `name`: the header (units in the column names),
    /// then one record per row.
    pub fn csv<H, R, F>(&mut self, name: &str, header: H, rows: R) -> Result<PathBuf, CliError>
    where
        H: IntoIterator,
        H::Item: AsRef<[u8]>,
        R: IntoIterator<Item = F>,
        F: IntoIterator,
        F::Item: AsRef<[u8]>,
    {
        let path = self.path(name);
        let error = |e: csv::Error| csv_error(&path, e);
        let mut writer = csv::Writer::from_path(&path).map_err(error)?;
        writer.write_record(header).map_err(error)?;
        for row in rows {
            writer.write_record(row).map_err(error)?;
        }
        writer.flush().map_err(|source| CliError::Io {
            path: path.clone(),
            source,
        })?;
        self.register(name);
        Ok(path)
    }

    /// Write `value` as pretty-printed JSON with its keys sorted (and a
    /// final newline) to `name`.
    pub fn json<T: serde::Serialize + ?Sized>(
        &mut self,
        name: &str,
        value: &T,
    ) -> Result<PathBuf, CliError> {
        let text = serde_json::to_value(value)
            .and_then(|sorted| serde_json::to_string_pretty(&sorted))
            .map_err(|e| CliError::Other(format!("{name}: {e}")))?;
        self.text(name, &(text + "\n"))
    }

    /// Write a whole text file.
    pub fn text(&mut self, name: &str, text: &str) -> Result<PathBuf, CliError> {
        let path = self.path(name);
        std::fs::write(&path, text).map_err(|source| CliError::Io {
            path: path.clone(),
            source,
        })?;
        self.register(name);
        Ok(path)
    }

    /// Draw the figure `name` with `draw`, which gets its path.
    pub fn figure(
        &mut self,
        name: &str,
        draw: impl FnOnce(&Path) -> Result<(), PlotError>,
    ) -> Result<PathBuf, CliError> {
        let path = self.path(name);
        draw(&path).map_err(|e| plot_error(&path, e))?;
        self.register(name);
        Ok(path)
    }

    /// The run's figures so far: the registered files ending in `.png`.
    pub fn figures(&self) -> Vec<String> {
        self.files
            .iter()
            .filter(|f| f.ends_with(".png"))
            .cloned()
            .collect()
    }

    /// Write `summary.md`, put the directory in place, print the summary,
    /// and say where the files are.
    pub fn finish(self, summary: &str) -> Result<(), CliError> {
        self.finish_with(summary, serde_json::Value::Null)
    }

    /// [`Report::finish`] with `contents` in the manifest (the command's
    /// own index of its files).
    pub fn finish_with(
        mut self,
        summary: &str,
        contents: serde_json::Value,
    ) -> Result<(), CliError> {
        self.text("summary.md", summary)?;
        let target = self.target().to_path_buf();
        self.dir.commit(contents)?;
        print!("{summary}");
        println!("files in {}", target.display());
        Ok(())
    }

    /// Put the directory in place without a summary (a shard's).
    pub fn commit(self) -> Result<(), CliError> {
        self.dir.commit(serde_json::Value::Null)?;
        Ok(())
    }
}

/// Map a CSV error on `path` to a CLI error.
pub fn csv_error(path: &Path, error: csv::Error) -> CliError {
    CliError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(error.to_string()),
    }
}

/// Map a plot error on `path` to a CLI error.
pub fn plot_error(path: &Path, error: impl Display) -> CliError {
    CliError::Plot {
        path: path.to_path_buf(),
        message: error.to_string(),
    }
}

/// Alignment of a Markdown table column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// `|---|`: text.
    Left,
    /// `|---:|`: numbers.
    Right,
}

/// Markdown text under construction: headings, bullets, paragraphs and
/// tables, each ending with a newline.
#[derive(Debug, Default, Clone)]
pub struct Markdown {
    text: String,
}

impl Markdown {
    /// An empty document.
    pub fn new() -> Markdown {
        Markdown::default()
    }

    /// `# title` and a blank line.
    pub fn title(&mut self, title: &str) -> &mut Self {
        let _ = writeln!(self.text, "# {title}\n");
        self
    }

    /// `## heading` preceded and followed by a blank line.
    pub fn heading(&mut self, heading: &str) -> &mut Self {
        let _ = writeln!(self.text, "\n## {heading}\n");
        self
    }

    /// `- item`.
    pub fn bullet(&mut self, item: impl Display) -> &mut Self {
        let _ = writeln!(self.text, "- {item}");
        self
    }

    /// A line of text as it is.
    pub fn line(&mut self, line: impl Display) -> &mut Self {
        let _ = writeln!(self.text, "{line}");
        self
    }

    /// A table: the header row and alignment line, then the rows, set off
    /// by blank lines (a table right after a paragraph line, or a line
    /// right after a table, would be read as one block).
    pub fn table(&mut self, table: &Table) -> &mut Self {
        if !self.text.is_empty() && !self.text.ends_with("\n\n") {
            self.text.push('\n');
        }
        self.text.push_str(&table.to_string());
        self.text.push('\n');
        self
    }

    /// The text.
    pub fn finish(&self) -> String {
        self.text.clone()
    }
}

impl std::fmt::Write for Markdown {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.text.push_str(s);
        Ok(())
    }
}

/// A Markdown table: `| a | b |` rows under `|---|---:|`.
#[derive(Debug, Clone)]
pub struct Table {
    header: String,
    rows: Vec<String>,
}

impl Table {
    /// A table with these column titles and alignments.
    pub fn new(columns: &[(&str, Align)]) -> Table {
        let titles: Vec<&str> = columns.iter().map(|(title, _)| *title).collect();
        let rule: String = columns
            .iter()
            .map(|(_, align)| match align {
                Align::Left => "---|",
                Align::Right => "---:|",
            })
            .collect();
        Table {
            header: format!("| {} |\n|{rule}", titles.join(" | ")),
            rows: Vec::new(),
        }
    }

    /// Append a row of cells.
    pub fn row<I>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator,
        I::Item: Display,
    {
        let cells: Vec<String> = cells.into_iter().map(|c| c.to_string()).collect();
        self.rows.push(format!("| {} |", cells.join(" | ")));
        self
    }
}

impl Display for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}", self.header)?;
        for row in &self.rows {
            writeln!(f, "{row}")?;
        }
        Ok(())
    }
}

/// `a, b, c`.
pub fn list<I>(items: I) -> String
where
    I: IntoIterator,
    I::Item: Display,
{
    items
        .into_iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_table_has_its_header_rule_and_rows() {
        let mut table = Table::new(&[("quantity", Align::Left), ("value (m)", Align::Right)]);
        table.row(["miss", "12.5"]).row(["footprint", "3.0"]);
        assert_eq!(
            table.to_string(),
            "| quantity | value (m) |\n|---|---:|\n| miss | 12.5 |\n| footprint | 3.0 |\n"
        );
    }

    #[test]
    fn files_are_listed_once_in_the_order_written() {
        let dir = std::env::temp_dir().join(format!("ground-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut report = Report::new(Some(&dir), "test", "ground test", false).unwrap();
        report
            .csv("a.csv", ["x_m", "y_m"], [["1", "2"], ["3", "4"]])
            .unwrap();
        report.json("b.json", &serde_json::json!({"k": 1})).unwrap();
        report.register("a.csv");
        assert_eq!(report.files(), ["a.csv", "b.json"]);
        report.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("a.csv")).unwrap(),
            "x_m,y_m\n1,2\n3,4\n"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("b.json")).unwrap(),
            "{\n  \"k\": 1\n}\n"
        );
        ground_harness::result_dir::verify(&dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}
