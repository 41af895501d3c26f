//! A command's result directory as a transaction: the one way every
//! command writes its `--out` directory, and the one way a consumer checks
//! what it reads back.
//!
//! - **Staged.** A run writes into `<out>.partial/` beside `--out` and, when
//!   it has finished, [`ResultDir::commit`] writes `manifest.json` (the
//!   SHA-256 of every file) and swaps the directory into place in one
//!   `rename` (an atomic exchange where the file system has one). So
//!   `<out>/` only ever holds a finished run: a run that fails or is killed
//!   leaves the earlier result as it was.
//! - **Locked.** `<out>.lock` beside it, locked with `flock` for the run's
//!   life and holding the holder's pid and command line: a second run into
//!   the same directory is refused naming the first; the lock of a process
//!   that died is free (the kernel released it) and is taken over with a
//!   note naming the dead holder.
//! - **Never overwritten by accident.** A campaign ([`Kind::Campaign`]:
//!   resumable runs and merges) refuses a non-empty `--out` without
//!   `--force`; a one-shot command ([`Kind::Replaceable`]) replaces a
//!   finished result of its own command once it has finished, and refuses
//!   anything else without `--force`. An interrupted campaign's rows stay
//!   in `<out>.partial/` for `--resume`; a fresh run over them needs
//!   `--force`.
//! - **Verified when read.** [`verify`] checks a directory's files against
//!   its manifest and names the first that differs; [`verify_file`] does it
//!   for one file of a result directory.
//!
//! The manifest is deterministic (file names, sizes and digests, sorted;
//! no times, no thread counts), so two runs with the same results have the
//! same manifest byte for byte; `run.json` (how a run was carried out:
//! threads, wall time) is not listed.

use std::fs::File;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The manifest of a finished result directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// How a run was carried out (threads, wall time): never a result, never
/// listed in the manifest.
pub const RUN_FACTS_FILE: &str = "run.json";
/// The format tag of [`Manifest::format`].
pub const MANIFEST_FORMAT: &str = "ground-result/1";

/// What a run may do to an existing `--out`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Computed in one go: replaces a finished result of the same command
    /// once it has itself finished; anything else only with `--force`.
    Replaceable,
    /// A campaign (resumable rows) or a merge: refuses any non-empty
    /// `--out` without `--force` (or `--resume`, for a campaign).
    Campaign,
}

/// How a run asks for its directory.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The command, as users type it (`ground gamma-map`): recorded in the
    /// manifest and the lock, and compared to tell "ours" from "foreign".
    pub command: &'a str,
    /// What the run may replace.
    pub kind: Kind,
    /// Continue an interrupted (or extend a finished) campaign.
    pub resume: bool,
    /// Replace whatever `--out` holds once this run has finished, and
    /// discard an interrupted run's rows.
    pub force: bool,
    /// The files a resumed campaign carries over from a finished (or
    /// older, unfinished) `--out` into its staging directory: its rows and
    /// spec, the rows file first. Nothing else is carried, so no summary or
    /// figure of the earlier run survives beside the new rows. A campaign
    /// that stops before its rows file has any byte leaves no staging
    /// directory.
    pub carried: &'a [&'a str],
}

impl<'a> Request<'a> {
    /// A one-shot command's request.
    pub fn replaceable(command: &'a str, force: bool) -> Request<'a> {
        Request {
            command,
            kind: Kind::Replaceable,
            resume: false,
            force,
            carried: &[],
        }
    }

    /// A campaign's (or merge's) request.
    pub fn campaign(command: &'a str, resume: bool, force: bool, carried: &'a [&'a str]) -> Self {
        Request {
            command,
            kind: Kind::Campaign,
            resume,
            force,
            carried,
        }
    }
}

/// One file of a manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileEntry {
    /// Path relative to the directory, `/`-separated.
    pub name: String,
    /// Size in bytes.
    pub bytes: u64,
    /// SHA-256 of the bytes, lower-case hexadecimal.
    pub sha256: String,
}

/// `manifest.json`: what a finished run wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The command that wrote the directory.
    pub command: String,
    /// Every file but the manifest and `run.json`, sorted by name.
    pub files: Vec<FileEntry>,
    /// What the command adds (the table list of `ground tables build`);
    /// `null` when nothing.
    #[serde(default)]
    pub contents: serde_json::Value,
}

impl Manifest {
    /// The entry of `name`, if listed.
    pub fn file(&self, name: &str) -> Option<&FileEntry> {
        self.files.iter().find(|f| f.name == name)
    }
}

/// A failure of the result directory's transaction or of a check.
#[derive(Debug, thiserror::Error)]
pub enum ResultDirError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: io::Error,
    },
    /// Another run holds the directory.
    #[error(
        "{path}: in use by {holder}; wait for it to end or stop it (its lock is {lock})",
        path = .path.display(),
        lock = .lock.display()
    )]
    Locked {
        /// The directory.
        path: PathBuf,
        /// Who holds it (pid and command line).
        holder: String,
        /// The lock file.
        lock: PathBuf,
    },
    /// `--out` holds something this run may not replace.
    #[error("{path}: {what}; {advice}", path = .path.display())]
    Occupied {
        /// The directory.
        path: PathBuf,
        /// What it holds.
        what: String,
        /// What the user can do.
        advice: String,
    },
    /// `--out` is not a directory.
    #[error("{}: not a directory", .0.display())]
    NotADirectory(PathBuf),
    /// A directory read back has no manifest: not a finished result.
    #[error(
        "{}: no {MANIFEST_FILE}: not the directory of a finished run (an interrupted run keeps its rows in {}.partial)",
        .0.display(), .0.display()
    )]
    Unfinished(PathBuf),
    /// A manifest could not be parsed.
    #[error("{path}: not a result manifest: {message}", path = .path.display())]
    BadManifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file differs from its manifest entry.
    #[error(
        "{path}: does not match {manifest} (SHA-256 {found}, the manifest says {expected}); the file changed after its run finished",
        path = .path.display(),
        manifest = .manifest.display(),
        found = short(.found),
        expected = short(.expected)
    )]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// Its manifest.
        manifest: PathBuf,
        /// The manifest's digest.
        expected: String,
        /// The file's.
        found: String,
    },
    /// A file the manifest lists is missing, or a file is not listed.
    #[error("{path}: {message}", path = .path.display())]
    Listing {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

fn short(digest: &str) -> &str {
    digest.get(..16).unwrap_or(digest)
}

fn io_error(path: &Path) -> impl Fn(io::Error) -> ResultDirError + '_ {
    move |source| ResultDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Lower-case hexadecimal SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file, streamed.
pub fn file_sha256(path: &Path) -> Result<(u64, String), ResultDirError> {
    let mut file = File::open(path).map_err(io_error(path))?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    let mut total = 0u64;
    loop {
        let n = file.read(&mut buffer).map_err(io_error(path))?;
        if n == 0 {
            break;
        }
        total += n as u64;
        hasher.update(buffer.get(..n).unwrap_or(&[]));
    }
    Ok((total, hex(&hasher.finalize())))
}

/// The lock file of a directory: `<out>.lock` beside it.
fn sibling(parent: &Path, name: &str, suffix: &str) -> PathBuf {
    parent.join(format!("{name}{suffix}"))
}

/// An exclusive (or shared) lock on a lock file, released when dropped
/// (and the file removed, if this holder was the last exclusive one).
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
    file: File,
    exclusive: bool,
    /// A note on a stale lock taken over, for the user.
    pub took_over: Option<String>,
}

impl DirLock {
    /// Locks `path` (created if missing) for `what` (the directory it
    /// guards, for messages): exclusively, or shared with other shared
    /// holders. Never waits: a held lock is an error naming its holder.
    pub fn acquire(path: &Path, what: &Path, exclusive: bool) -> Result<DirLock, ResultDirError> {
        use std::os::unix::fs::MetadataExt;
        for _ in 0..16 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .map_err(io_error(path))?;
            let locked = if exclusive {
                file.try_lock()
            } else {
                file.try_lock_shared()
            };
            match locked {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = file.read_to_string(&mut text);
                    return Err(ResultDirError::Locked {
                        path: what.to_path_buf(),
                        holder: describe_holder(&text),
                        lock: path.to_path_buf(),
                    });
                }
                Err(std::fs::TryLockError::Error(source)) => {
                    return Err(ResultDirError::Io {
                        path: path.to_path_buf(),
                        source,
                    });
                }
            }
            // The file may have been removed by the holder that released
            // it between our open and our lock: then lock the new one.
            let ours = file.metadata().map_err(io_error(path))?;
            match std::fs::metadata(path) {
                Ok(now) if now.ino() == ours.ino() && now.dev() == ours.dev() => {}
                _ => continue,
            }
            let mut earlier = String::new();
            let _ = file.read_to_string(&mut earlier);
            let took_over = if exclusive && !earlier.trim().is_empty() {
                Some(format!(
                    "{}: taking over the lock of {}, which is no longer running",
                    what.display(),
                    describe_holder(&earlier)
                ))
            } else {
                None
            };
            if exclusive {
                let record = serde_json::json!({
                    "pid": std::process::id(),
                    "command_line": std::env::args().collect::<Vec<_>>(),
                });
                file.set_len(0).map_err(io_error(path))?;
                use std::io::Seek;
                file.seek(io::SeekFrom::Start(0)).map_err(io_error(path))?;
                file.write_all(format!("{record}\n").as_bytes())
                    .map_err(io_error(path))?;
                file.flush().map_err(io_error(path))?;
            }
            return Ok(DirLock {
                path: path.to_path_buf(),
                file,
                exclusive,
                took_over,
            });
        }
        Err(ResultDirError::Locked {
            path: what.to_path_buf(),
            holder: "runs that keep replacing its lock file".into(),
            lock: path.to_path_buf(),
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        if self.exclusive {
            // Still holding the lock: nobody else can have it, so the file
            // can go (a waiter that opened it re-checks the inode).
            let _ = std::fs::remove_file(&self.path);
        }
        let _ = self.file.unlock();
    }
}

fn describe_holder(text: &str) -> String {
    let record: serde_json::Value = serde_json::from_str(text.trim()).unwrap_or_default();
    let pid = record["pid"].as_u64();
    let line: Vec<&str> = record["command_line"]
        .as_array()
        .map(|a| a.iter().filter_map(|v| v.as_str()).collect())
        .unwrap_or_default();
    match pid {
        Some(pid) if line.is_empty() => format!("process {pid}"),
        Some(pid) => format!("process {pid} (`{}`)", line.join(" ")),
        None => "another process".into(),
    }
}

/// What a run found in `--out` and its staging directory when it began.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Start {
    /// Nothing to continue.
    Fresh,
    /// An interrupted run's staging directory, continued in place.
    Interrupted,
    /// A finished (or older, unfinished) `--out` whose carried files were
    /// copied into a new staging directory.
    Extended,
}

/// A run's result directory, from [`ResultDir::begin`] to
/// [`ResultDir::commit`].
#[derive(Debug)]
pub struct ResultDir {
    target: PathBuf,
    staging: PathBuf,
    previous: PathBuf,
    command: String,
    kind: Kind,
    carried: Vec<String>,
    start: Start,
    committed: bool,
    notes: Vec<String>,
    _lock: DirLock,
}

/// What `--out` holds.
enum Holding {
    Nothing,
    Finished(Manifest),
    Other(String),
}

fn holding(dir: &Path) -> Result<Holding, ResultDirError> {
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Holding::Nothing),
        Err(e) => return Err(io_error(dir)(e)),
    };
    if !meta.is_dir() && !dir.is_dir() {
        return Err(ResultDirError::NotADirectory(dir.to_path_buf()));
    }
    let mut entries = std::fs::read_dir(dir).map_err(io_error(dir))?;
    if entries.next().is_none() {
        return Ok(Holding::Nothing);
    }
    match read_manifest(dir) {
        Ok(manifest) => Ok(Holding::Finished(manifest)),
        Err(ResultDirError::Unfinished(_)) => Ok(Holding::Other(
            "holds files but no manifest.json (not a finished result of any command)".into(),
        )),
        Err(ResultDirError::BadManifest { message, .. }) => Ok(Holding::Other(format!(
            "holds a manifest.json that is not a result manifest ({message})"
        ))),
        Err(e) => Err(e),
    }
}

/// `--out` split into its (canonical, created) parent and its name.
fn resolve(out: &Path) -> Result<(PathBuf, String), ResultDirError> {
    let absolute = if out.exists() {
        out.canonicalize().map_err(io_error(out))?
    } else {
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io_error(&parent))?;
        let parent = parent.canonicalize().map_err(io_error(&parent))?;
        match out.file_name() {
            Some(name) if out.file_name().is_some_and(|n| n != "..") => parent.join(name),
            _ => {
                return Err(ResultDirError::NotADirectory(out.to_path_buf()));
            }
        }
    };
    match (absolute.parent(), absolute.file_name()) {
        (Some(parent), Some(name)) => {
            Ok((parent.to_path_buf(), name.to_string_lossy().into_owned()))
        }
        _ => Err(ResultDirError::Occupied {
            path: out.to_path_buf(),
            what: "is the root of the file system".into(),
            advice: "give a directory of its own as --out".into(),
        }),
    }
}

impl ResultDir {
    /// Begins a run whose result goes to `out`: takes the lock, puts an
    /// interrupted swap right, decides from `request` whether the run may
    /// go ahead, and prepares the staging directory the run writes into
    /// ([`ResultDir::path`]).
    pub fn begin(out: &Path, request: Request<'_>) -> Result<ResultDir, ResultDirError> {
        let (parent, name) = resolve(out)?;
        let target = parent.join(&name);
        let lock = DirLock::acquire(&sibling(&parent, &name, ".lock"), &target, true)?;
        let mut notes: Vec<String> = lock.took_over.iter().cloned().collect();
        let staging = sibling(&parent, &name, ".partial");
        let previous = sibling(&parent, &name, ".previous");
        // A swap cut short between its two renames (file systems without
        // an atomic exchange): the earlier result is put back, or dropped
        // if the new one made it into place.
        if previous.exists() {
            if target.exists() {
                std::fs::remove_dir_all(&previous).map_err(io_error(&previous))?;
            } else {
                std::fs::rename(&previous, &target).map_err(io_error(&previous))?;
                notes.push(format!(
                    "{}: restored the earlier result after an interrupted replacement",
                    target.display()
                ));
            }
        }
        let found = holding(&target)?;
        let interrupted = staging.is_dir();
        let mut start = Start::Fresh;
        let ours = |m: &Manifest| m.command == request.command;
        let advice_campaign = if request.kind == Kind::Campaign && !request.carried.is_empty() {
            "give --resume to continue it, --force to replace it once this run has finished, or another --out"
        } else {
            "give --force to replace it once this run has finished, or another --out"
        };
        if request.resume && request.kind == Kind::Campaign {
            if interrupted {
                start = Start::Interrupted;
            } else {
                match &found {
                    Holding::Nothing => {}
                    Holding::Finished(m) if !ours(m) && !request.force => {
                        return Err(ResultDirError::Occupied {
                            path: target,
                            what: format!(
                                "holds a finished run of `{}`, not of `{}`",
                                m.command, request.command
                            ),
                            advice: "choose another --out".into(),
                        });
                    }
                    _ => start = Start::Extended,
                }
            }
        } else {
            if interrupted {
                if request.kind == Kind::Campaign && !request.force && !request.carried.is_empty() {
                    return Err(ResultDirError::Occupied {
                        path: target.clone(),
                        what: format!("an interrupted run's rows are in {}", staging.display()),
                        advice:
                            "give --resume to continue it, --force to discard it, or another --out"
                                .into(),
                    });
                }
                std::fs::remove_dir_all(&staging).map_err(io_error(&staging))?;
                notes.push(format!(
                    "{}: discarded the files of an interrupted run",
                    staging.display()
                ));
            }
            if !request.force {
                match &found {
                    Holding::Nothing => {}
                    Holding::Finished(m) if ours(m) && request.kind == Kind::Replaceable => {}
                    Holding::Finished(m) => {
                        return Err(ResultDirError::Occupied {
                            path: target,
                            what: format!("holds a finished run of `{}`", m.command),
                            advice: advice_campaign.into(),
                        });
                    }
                    Holding::Other(what) => {
                        return Err(ResultDirError::Occupied {
                            path: target,
                            what: what.clone(),
                            advice: "give --force to replace it once this run has finished, or another --out".into(),
                        });
                    }
                }
            }
        }
        match start {
            Start::Interrupted => {}
            Start::Fresh => {
                std::fs::create_dir(&staging).map_err(io_error(&staging))?;
            }
            Start::Extended => {
                std::fs::create_dir(&staging).map_err(io_error(&staging))?;
                let mut carried_any = false;
                for name in request.carried {
                    let from = target.join(name);
                    if from.is_file() {
                        let to = staging.join(name);
                        std::fs::copy(&from, &to).map_err(io_error(&from))?;
                        carried_any = true;
                    }
                }
                if !carried_any {
                    start = Start::Fresh;
                }
            }
        }
        Ok(ResultDir {
            target,
            staging,
            previous,
            command: request.command.to_string(),
            kind: request.kind,
            carried: request.carried.iter().map(ToString::to_string).collect(),
            start,
            committed: false,
            notes,
            _lock: lock,
        })
    }

    /// Where the run writes: the staging directory.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the result will be once committed (`--out`, absolute).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// What the run found when it began.
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// Notes for the user (a stale lock taken over, an interrupted run's
    /// files discarded, a result restored).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Finishes the run: writes the manifest of every file in the staging
    /// directory (with `contents`, the command's own index) and swaps the
    /// staging directory into `--out`. Returns the manifest.
    pub fn commit(mut self, contents: serde_json::Value) -> Result<Manifest, ResultDirError> {
        let manifest = write_manifest(&self.staging, &self.command, contents)?;
        swap_into_place(&self.staging, &self.target, &self.previous)?;
        self.committed = true;
        Ok(manifest)
    }
}

impl Drop for ResultDir {
    fn drop(&mut self) {
        // A one-shot run that did not finish leaves nothing; a campaign
        // keeps its rows for --resume, if it has any.
        if self.committed {
            return;
        }
        let has_rows = self.kind == Kind::Campaign
            && self.carried.first().is_some_and(|rows| {
                std::fs::metadata(self.staging.join(rows)).is_ok_and(|m| m.len() > 0)
            });
        if !has_rows {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Every regular file under `dir` (relative names, `/`-separated,
/// sorted), but the manifest and `run.json` at the top.
fn listed_files(dir: &Path) -> Result<Vec<String>, ResultDirError> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) -> Result<(), ResultDirError> {
        for entry in std::fs::read_dir(dir).map_err(io_error(dir))? {
            let entry = entry.map_err(io_error(dir))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            let kind = entry.file_type().map_err(io_error(&path))?;
            if kind.is_dir() {
                walk(&path, &format!("{prefix}{name}/"), out)?;
            } else if prefix.is_empty() && (name == MANIFEST_FILE || name == RUN_FACTS_FILE) {
                continue;
            } else {
                out.push(format!("{prefix}{name}"));
            }
        }
        Ok(())
    }
    let mut files = Vec::new();
    walk(dir, "", &mut files)?;
    files.sort();
    Ok(files)
}

/// The manifest text of `manifest` (keys sorted, pretty, final newline).
pub fn manifest_text(manifest: &Manifest) -> String {
    let value = serde_json::to_value(manifest).unwrap_or_default();
    serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
}

fn write_manifest(
    dir: &Path,
    command: &str,
    contents: serde_json::Value,
) -> Result<Manifest, ResultDirError> {
    let mut files = Vec::new();
    for name in listed_files(dir)? {
        let path = dir.join(&name);
        // On disk before the manifest names it.
        File::open(&path)
            .and_then(|f| f.sync_all())
            .map_err(io_error(&path))?;
        let (bytes, sha256) = file_sha256(&path)?;
        files.push(FileEntry {
            name,
            bytes,
            sha256,
        });
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        command: command.into(),
        files,
        contents,
    };
    let path = dir.join(MANIFEST_FILE);
    let mut file = File::create(&path).map_err(io_error(&path))?;
    file.write_all(manifest_text(&manifest).as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(io_error(&path))?;
    sync_directory(dir)?;
    Ok(manifest)
}

fn sync_directory(dir: &Path) -> Result<(), ResultDirError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_error(dir))
}

/// Puts `staging` at `target`: a rename if `target` is absent, else an
/// atomic exchange (then the old result, now at `staging`, is removed);
/// where the file system has no exchange, two renames through `previous`
/// (which [`ResultDir::begin`] puts right after a crash between them).
fn swap_into_place(staging: &Path, target: &Path, previous: &Path) -> Result<(), ResultDirError> {
    let parent = target.parent().unwrap_or(Path::new("."));
    if !target.exists() {
        std::fs::rename(staging, target).map_err(io_error(target))?;
        return sync_directory(parent);
    }
    match rustix::fs::renameat_with(
        rustix::fs::CWD,
        staging,
        rustix::fs::CWD,
        target,
        rustix::fs::RenameFlags::EXCHANGE,
    ) {
        Ok(()) => {
            sync_directory(parent)?;
            std::fs::remove_dir_all(staging).map_err(io_error(staging))?;
        }
        Err(_) => {
            std::fs::rename(target, previous).map_err(io_error(target))?;
            std::fs::rename(staging, target).map_err(io_error(target))?;
            sync_directory(parent)?;
            std::fs::remove_dir_all(previous).map_err(io_error(previous))?;
        }
    }
    sync_directory(parent)
}

/// The manifest of `dir`, parsed (not verified).
pub fn read_manifest(dir: &Path) -> Result<Manifest, ResultDirError> {
    let path = dir.join(MANIFEST_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(ResultDirError::Unfinished(dir.to_path_buf()));
        }
        Err(e) => return Err(io_error(&path)(e)),
    };
    let manifest: Manifest =
        serde_json::from_str(&text).map_err(|e| ResultDirError::BadManifest {
            path: path.clone(),
            message: e.to_string(),
        })?;
    if manifest.format != MANIFEST_FORMAT {
        return Err(ResultDirError::BadManifest {
            path,
            message: format!("format `{}`, expected `{MANIFEST_FORMAT}`", manifest.format),
        });
    }
    Ok(manifest)
}

/// Checks every file of the finished result directory `dir` against its
/// manifest (each listed file present with its size and SHA-256, no
/// unlisted file beside them) and returns the manifest.
pub fn verify(dir: &Path) -> Result<Manifest, ResultDirError> {
    let manifest = read_manifest(dir)?;
    let manifest_path = dir.join(MANIFEST_FILE);
    for entry in &manifest.files {
        check_entry(dir, &manifest_path, entry)?;
    }
    let present = listed_files(dir)?;
    if let Some(extra) = present.iter().find(|name| manifest.file(name).is_none()) {
        return Err(ResultDirError::Listing {
            path: dir.join(extra),
            message: format!(
                "not listed in {} (a file added after its run finished)",
                manifest_path.display()
            ),
        });
    }
    Ok(manifest)
}

/// Checks the files `names` of `dir` against its manifest (listed, same
/// size and SHA-256), for a consumer that reads only those.
pub fn verify_files(dir: &Path, names: &[&str]) -> Result<Manifest, ResultDirError> {
    let manifest = read_manifest(dir)?;
    let manifest_path = dir.join(MANIFEST_FILE);
    for name in names {
        let entry = manifest.file(name).ok_or_else(|| ResultDirError::Listing {
            path: dir.join(name),
            message: format!("not listed in {}", manifest_path.display()),
        })?;
        check_entry(dir, &manifest_path, entry)?;
    }
    Ok(manifest)
}

fn check_entry(dir: &Path, manifest_path: &Path, entry: &FileEntry) -> Result<(), ResultDirError> {
    let path = dir.join(&entry.name);
    if !path.is_file() {
        return Err(ResultDirError::Listing {
            path,
            message: format!("listed in {} but missing", manifest_path.display()),
        });
    }
    let (bytes, sha256) = file_sha256(&path)?;
    if bytes != entry.bytes || sha256 != entry.sha256 {
        return Err(ResultDirError::Mismatch {
            path,
            manifest: manifest_path.to_path_buf(),
            expected: entry.sha256.clone(),
            found: sha256,
        });
    }
    Ok(())
}

/// For a single file read from a result directory (a design file): if the
/// directory beside it has a manifest, the file must be listed there with
/// its digest; a file without a manifest beside it (written by hand) is
/// read as it is. Returns the manifest when there is one.
pub fn verify_file(path: &Path) -> Result<Option<Manifest>, ResultDirError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.join(MANIFEST_FILE).exists() {
        return Ok(None);
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    verify_files(dir, &[name.as_str()]).map(Some)
}

#[cfg(test)]
mod tests;
