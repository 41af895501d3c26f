//! Shards of a campaign: a deterministic partition of its work items
//! (samples, cells, sites) into `N` contiguous blocks, so that `N` jobs on
//! a cluster compute together exactly the work of one run, and the record
//! (`shard.json`) each shard writes beside its results so that a merge can
//! check that every shard is there once, finished, and of the same run.
//!
//! Shard `K` of `N` over `T` items holds the items `⌊K·T/N⌋ .. ⌊(K+1)·T/N⌋`:
//! contiguous blocks whose sizes differ by at most one, in item order, so
//! that concatenating the shards' rows in shard order gives the single
//! run's rows.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Name of the record a shard writes in its output directory.
pub const SHARD_FILE: &str = "shard.json";

/// Value of the `format` key of `shard.json`.
pub const SHARD_FORMAT: &str = "ground shard, version 1";

/// The most shards a campaign may be split into.
pub const MAX_SHARDS: u32 = 100_000;

/// Shard `index` of `count` (`--shard K/N`, 0 ≤ K < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, from 0.
    pub index: u32,
    /// N.
    pub count: u32,
}

impl Shard {
    /// The whole run as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// The items of this shard among `total`: `⌊K·T/N⌋ .. ⌊(K+1)·T/N⌋`.
    #[must_use]
    pub fn range(&self, total: u64) -> Range<u64> {
        let bound = |k: u32| -> u64 {
            let value = u128::from(k) * u128::from(total) / u128::from(self.count.max(1));
            u64::try_from(value).unwrap_or(total)
        };
        bound(self.index)..bound(self.index + 1)
    }

    /// [`Self::range`] as `usize` indices into a list of `total` items.
    #[must_use]
    pub fn range_usize(&self, total: usize) -> Range<usize> {
        let range = self.range(total as u64);
        let to_usize = |v: u64| usize::try_from(v).unwrap_or(total);
        to_usize(range.start)..to_usize(range.end)
    }

    /// Whether this is the whole run (`0/1`).
    #[must_use]
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// Parses `K/N` with 0 ≤ K < N ≤ [`MAX_SHARDS`]; the message says what
    /// was expected.
    fn from_str(text: &str) -> Result<Shard, String> {
        let expected = format!(
            "expected K/N: shard K (from 0) of N shards, 0 <= K < N <= {MAX_SHARDS}, e.g. 0/4"
        );
        let Some((k, n)) = text.split_once('/') else {
            return Err(format!("`{text}`: {expected}"));
        };
        let (Ok(index), Ok(count)) = (k.trim().parse::<u32>(), n.trim().parse::<u32>()) else {
            return Err(format!("`{text}`: {expected}"));
        };
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(format!("`{text}`: {expected}"));
        }
        Ok(Shard { index, count })
    }
}

/// What a shard writes in `shard.json`: which shard of which run it is,
/// the items it holds, and whether it finished them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardRecord {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// The command that wrote it (`monte-carlo`, `gamma-map`, …).
    pub command: String,
    /// The command-line arguments that define the run (those of the
    /// command after its name, without the ones that only say how or
    /// where it runs: `--shard`, `--out`, `--threads`, `--resume`,
    /// `--quiet`): every shard of one run has the same.
    pub arguments: Vec<String>,
    /// Which shard.
    pub shard: Shard,
    /// Work items of the whole run.
    pub total_items: u64,
    /// The items of this shard, `[start, end)`.
    pub items: [u64; 2],
    /// What an item is (`samples`, `cells`, …), for messages.
    pub item_name: String,
    /// Whether the shard finished all its items.
    pub complete: bool,
}

impl ShardRecord {
    /// The record of `shard` of a run of `command` with `arguments` over
    /// `total_items` items, not yet complete.
    #[must_use]
    pub fn new(
        command: &str,
        arguments: Vec<String>,
        shard: Shard,
        total_items: u64,
        item_name: &str,
    ) -> ShardRecord {
        let range = shard.range(total_items);
        ShardRecord {
            format: SHARD_FORMAT.to_string(),
            command: command.to_string(),
            arguments,
            shard,
            total_items,
            items: [range.start, range.end],
            item_name: item_name.to_string(),
            complete: false,
        }
    }

    /// Writes the record as `shard.json` in `directory` (atomically).
    pub fn write(&self, directory: &Path) -> Result<(), ShardError> {
        let path = directory.join(SHARD_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| ShardError::Record {
            path: path.clone(),
            message: e.to_string(),
        })? + "\n";
        crate::results_file::write_atomically(&path, &text)
            .map_err(|(path, source)| ShardError::Io { path, source })
    }

    /// Reads `shard.json` in `directory`, checking its format and that its
    /// item range is the one its shard number gives.
    pub fn read(directory: &Path) -> Result<ShardRecord, ShardError> {
        let path = directory.join(SHARD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::NotFound {
                ShardError::Record {
                    path: path.clone(),
                    message: "missing: not a shard directory, or a shard that never started (run it with --shard K/N --out into that directory)".into(),
                }
            } else {
                ShardError::Io {
                    path: path.clone(),
                    source,
                }
            }
        })?;
        let record: ShardRecord = serde_json::from_str(&text).map_err(|e| ShardError::Record {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if record.format != SHARD_FORMAT {
            return Err(ShardError::Record {
                path,
                message: format!("format `{}`, expected `{SHARD_FORMAT}`", record.format),
            });
        }
        let valid = record.shard.count >= 1
            && record.shard.count <= MAX_SHARDS
            && record.shard.index < record.shard.count;
        let range = record.shard.range(record.total_items);
        if !valid || record.items != [range.start, range.end] {
            return Err(ShardError::Record {
                path,
                message: format!(
                    "shard {} over {} {} holds items {:?}, expected [{}, {}]",
                    record.shard,
                    record.total_items,
                    record.item_name,
                    record.items,
                    range.start,
                    range.end
                ),
            });
        }
        Ok(record)
    }

    /// The items of this shard.
    #[must_use]
    pub fn range(&self) -> Range<u64> {
        self.items[0]..self.items[1]
    }
}

/// The command-line arguments of a run without those that only say how or
/// where it runs (`--shard`, `--out`, `--threads` with their values;
/// `--resume`, `--quiet`), in either `--flag value` or `--flag=value`
/// form: what every shard of one run has in common.
#[must_use]
pub fn defining_arguments(arguments: &[String]) -> Vec<String> {
    const WITH_VALUE: [&str; 3] = ["--shard", "--out", "--threads"];
    const WITHOUT_VALUE: [&str; 3] = ["--resume", "--quiet", "--work-items"];
    // `--check` changes only the exit status of a SIL run; it stays, as a
    // defining argument, so that the merge gives the same verdict.
    let mut kept = Vec::new();
    let mut iter = arguments.iter();
    while let Some(argument) = iter.next() {
        let name = argument.split('=').next().unwrap_or(argument);
        if WITH_VALUE.contains(&name) {
            if !argument.contains('=') {
                iter.next();
            }
        } else if !WITHOUT_VALUE.contains(&argument.as_str()) {
            kept.push(argument.clone());
        }
    }
    kept
}

/// A set of shard directories of one run, checked: the same command and
/// arguments, the same shard count, every shard present exactly once and
/// complete, every finished shard's files as its manifest lists them (a
/// shard's directory is a result directory: one that was killed has no
/// directory yet, its rows in `<dir>.partial/`). `arguments_differ` says
/// how two shards' recorded arguments differ, if they do
/// ([`textual_difference`], or [`parsed_difference`] with the command's
/// parser, which takes reordered arguments and explicit defaults for
/// what they are). Returned in shard order.
pub fn check_shards(
    directories: &[PathBuf],
    arguments_differ: &dyn Fn(&ShardRecord, &ShardRecord) -> Option<String>,
) -> Result<Vec<(PathBuf, ShardRecord)>, ShardError> {
    let mut shards = Vec::with_capacity(directories.len());
    for directory in directories {
        let mut partial = directory.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        if !directory.exists() && partial.join(SHARD_FILE).is_file() {
            // Killed: its record (unfinished) is in its staging directory.
            let mut record = ShardRecord::read(&partial)?;
            record.complete = false;
            shards.push((directory.clone(), record));
            continue;
        }
        let record = ShardRecord::read(directory)?;
        if record.complete {
            crate::result_dir::verify(directory).map_err(|e| ShardError::Altered {
                directory: directory.clone(),
                message: e.to_string(),
            })?;
        }
        shards.push((directory.clone(), record));
    }
    let Some((first_directory, first)) = shards.first().cloned() else {
        return Err(ShardError::NoShards);
    };
    for (directory, record) in &shards {
        let differs = if record.command != first.command {
            Some(format!(
                "command `{}`, not `{}`",
                record.command, first.command
            ))
        } else if let Some(difference) = arguments_differ(record, &first) {
            Some(difference)
        } else if record.shard.count != first.shard.count {
            Some(format!(
                "{} shards, not {}",
                record.shard.count, first.shard.count
            ))
        } else if record.total_items != first.total_items {
            Some(format!(
                "{} {}, not {}",
                record.total_items, record.item_name, first.total_items
            ))
        } else {
            None
        };
        if let Some(difference) = differs {
            return Err(ShardError::OtherRun {
                directory: directory.clone(),
                first: first_directory,
                difference,
            });
        }
    }
    shards.sort_by_key(|(_, record)| record.shard.index);
    for pair in shards.windows(2) {
        if let [(a, ra), (b, rb)] = pair
            && ra.shard.index == rb.shard.index
        {
            return Err(ShardError::Duplicate {
                shard: ra.shard,
                first: a.clone(),
                second: b.clone(),
            });
        }
    }
    let count = first.shard.count;
    let present: Vec<u32> = shards.iter().map(|(_, r)| r.shard.index).collect();
    let missing: Vec<u32> = (0..count).filter(|k| !present.contains(k)).collect();
    if !missing.is_empty() {
        return Err(ShardError::Missing {
            missing,
            count,
            command: first.command.clone(),
        });
    }
    let incomplete: Vec<(u32, PathBuf)> = shards
        .iter()
        .filter(|(_, r)| !r.complete)
        .map(|(d, r)| (r.shard.index, d.clone()))
        .collect();
    if !incomplete.is_empty() {
        return Err(ShardError::Incomplete { incomplete, count });
    }
    Ok(shards)
}

/// Two shards' arguments compared as text (any difference in order or
/// spelling counts).
pub fn textual_difference(record: &ShardRecord, first: &ShardRecord) -> Option<String> {
    (record.arguments != first.arguments).then(|| {
        format!(
            "arguments `{}`, not `{}`",
            record.arguments.join(" "),
            first.arguments.join(" ")
        )
    })
}

/// Arguments that never define a run (how or where it runs).
#[cfg(feature = "cli")]
const NOT_DEFINING: [&str; 7] = [
    "shard",
    "out",
    "threads",
    "resume",
    "quiet",
    "work_items",
    "force",
];

/// A run's arguments as `command` (the program's parser) parses
/// `words` (the command's words, then its arguments), defaults included:
/// argument id → values, numbers normalised (`12` and `12.0` are one
/// value).
#[cfg(feature = "cli")]
pub fn parsed_arguments(
    command: clap::Command,
    words: &[String],
) -> Result<std::collections::BTreeMap<String, Vec<String>>, String> {
    let command = command.no_binary_name(true);
    let matches = command
        .clone()
        .try_get_matches_from(words)
        .map_err(|e| e.render().to_string().trim().to_string())?;
    let (mut leaf, mut definition) = (&matches, &command);
    while let Some((name, sub)) = leaf.subcommand() {
        leaf = sub;
        definition = definition
            .find_subcommand(name)
            .ok_or_else(|| format!("no subcommand {name}"))?;
    }
    // Arguments only (a flattened struct is also a group of its own).
    let arguments: Vec<String> = definition
        .get_arguments()
        .map(|a| a.get_id().as_str().to_string())
        .collect();
    let mut parsed = std::collections::BTreeMap::new();
    for id in &arguments {
        let id = id.as_str();
        if NOT_DEFINING.contains(&id) {
            continue;
        }
        let Ok(Some(raw)) = leaf.try_get_raw(id) else {
            continue;
        };
        let values = raw
            .map(|v| {
                let text = v.to_string_lossy().into_owned();
                match text.trim().parse::<f64>() {
                    Ok(x) if !text.trim().is_empty() => format!("{x:?}"),
                    _ => text,
                }
            })
            .collect();
        parsed.insert(id.to_string(), values);
    }
    Ok(parsed)
}

/// How two shards' arguments differ as `command` parses them (see
/// [`parsed_arguments`]): the first argument whose value differs, by its
/// flag and both values; `None` when they define the same run.
#[cfg(feature = "cli")]
pub fn parsed_difference(
    command: &clap::Command,
    record: &ShardRecord,
    first: &ShardRecord,
) -> Option<String> {
    // The recorded command may start with the program's name
    // (`hil-sim sil`) or not (`design validate`).
    let program = command.get_name().to_string();
    let words = |r: &ShardRecord| -> Vec<String> {
        r.command
            .split_whitespace()
            .skip_while(|w| *w == program)
            .map(ToString::to_string)
            .chain(r.arguments.iter().cloned())
            .collect()
    };
    let (a, b) = match (
        parsed_arguments(command.clone(), &words(record)),
        parsed_arguments(command.clone(), &words(first)),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return textual_difference(record, first),
    };
    let shown = |v: Option<&Vec<String>>| match v {
        None => "not given".to_string(),
        Some(v) => v.join(","),
    };
    a.keys()
        .chain(b.keys())
        .find(|id| a.get(*id) != b.get(*id))
        .map(|id| {
            format!(
                "--{} is {} there and {} in the first shard",
                id.replace('_', "-"),
                shown(a.get(id)),
                shown(b.get(id))
            )
        })
}

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// No shard directory was given.
    #[error("no shard directories given")]
    NoShards,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// A `shard.json` is not a valid record.
    #[error("{path}: {message}")]
    Record {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A finished shard whose files changed after it finished.
    #[error("shard {directory}: {message}", directory = .directory.display())]
    Altered {
        /// The shard.
        directory: PathBuf,
        /// What differs.
        message: String,
    },
    /// A shard of another run.
    #[error("{directory} is a shard of another run than {first}: {difference}")]
    OtherRun {
        /// The odd shard.
        directory: PathBuf,
        /// The first shard given.
        first: PathBuf,
        /// What differs.
        difference: String,
    },
    /// The same shard twice.
    #[error("shard {shard} is given twice: {first} and {second}")]
    Duplicate {
        /// The shard.
        shard: Shard,
        /// One directory.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Shards not given.
    #[error("{command}: shard(s) {} of {count} missing (shards are numbered 0 to {}); run them with --shard K/{count}", list(missing), count - 1)]
    Missing {
        /// The missing shard numbers.
        missing: Vec<u32>,
        /// N.
        count: u32,
        /// The run's command.
        command: String,
    },
    /// Shards that did not finish (a killed job).
    #[error("shard(s) not finished (killed or still running): {}; re-run each with --shard K/{count} --resume into its directory", incomplete.iter().map(|(k, d)| format!("{k}/{count} in {}", d.display())).collect::<Vec<_>>().join(", "))]
    Incomplete {
        /// Shard number and directory of each.
        incomplete: Vec<(u32, PathBuf)>,
        /// N.
        count: u32,
    },
}

fn list(values: &[u32]) -> String {
    values
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!("2/7".parse::<Shard>(), Ok(Shard { index: 2, count: 7 }));
        for bad in ["", "3", "7/7", "-1/3", "1/0", "a/b", "1/2/3", "0/100001"] {
            let error = bad.parse::<Shard>().unwrap_err();
            assert!(error.contains("expected K/N"), "{bad}: {error}");
        }
    }

    proptest! {
        /// The shards of any run cover its items exactly once, in order,
        /// with sizes differing by at most one.
        #[test]
        fn shards_partition_the_items(total in 0u64..10_000, count in 1u32..64) {
            let mut next = 0;
            let mut sizes = Vec::new();
            for index in 0..count {
                let range = Shard { index, count }.range(total);
                prop_assert_eq!(range.start, next);
                next = range.end;
                sizes.push(range.end - range.start);
            }
            prop_assert_eq!(next, total);
            let (min, max) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            prop_assert!(max - min <= 1);
        }
    }

    #[test]
    fn run_flags_are_left_out_of_the_defining_arguments() {
        let arguments: Vec<String> = [
            "--samples",
            "8",
            "--shard",
            "1/3",
            "--out=x",
            "--threads",
            "2",
            "--quiet",
            "--resume",
            "--seed",
            "4",
        ]
        .iter()
        .map(ToString::to_string)
        .collect();
        assert_eq!(
            defining_arguments(&arguments),
            ["--samples", "8", "--seed", "4"]
        );
    }
}
