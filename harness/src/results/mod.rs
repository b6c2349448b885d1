//! Results of a run: the schema ([`schema`]), the crash-safe journal
//! ([`journal`], `results.jsonl`), the final `results.json`, the writers of
//! `junit.xml`, `summary.md` and `failures.csv`, and the merge of shards.
//!
//! Files in a run folder (README, "A run folder"):
//!
//! | file | written | by |
//! |---|---|---|
//! | `results.jsonl` | a line per case as it finishes, synced | [`Journal`] |
//! | `results.json` | atomically, at the end | [`write_results`] |
//! | `junit.xml`, `summary.md`, `failures.csv`, `results.csv` | atomically, at the end | [`write_all`] |
//!
//! Every writer is a pure function of [`Results`] (plus options) to a
//! string, so that `vkgate report` rebuilds the same files from a run folder
//! and tests snapshot them.

pub mod journal;
pub mod merge;

#[cfg(test)]
pub(crate) mod tests;

pub use journal::{read_journal, Journal, JournalWarning, JournalWarnings};
pub use merge::{merge, merge_labelled, MergeError};
use vkgate_schema::{CaseKey, CaseResult, Results};

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// `DIR/results.jsonl`: the journal.
pub const JOURNAL_FILE: &str = "results.jsonl";
/// `DIR/results.json`: the whole run, written at the end.
pub const RESULTS_FILE: &str = "results.json";
pub const JUNIT_FILE: &str = "junit.xml";
pub const SUMMARY_FILE: &str = "summary.md";
pub const FAILURES_FILE: &str = "failures.csv";
/// `DIR/results.csv`: every case in deqp-runner's `test,status,duration`.
pub const RESULTS_CSV_FILE: &str = "results.csv";

/// An error reading or writing a results file; always names the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ResultsError {
    #[error("failed to {action} `{}`", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("failed to parse `{}` line {line}", path.display())]
    Parse {
        path: PathBuf,
        /// 1-based; 1 for a whole-file JSON document.
        line: usize,
        #[source]
        source: serde_json::Error,
    },
    #[error("`{}` line {line} is not valid UTF-8", path.display())]
    Utf8 { path: PathBuf, line: usize },
    #[error("`{}` does not start with a run header{}", path.display(), detail_suffix(.detail))]
    MissingHeader { path: PathBuf, detail: String },
    #[error("`{}` line {line} is a second run header", path.display())]
    SecondHeader { path: PathBuf, line: usize },
    #[error("no results in `{}`: neither {RESULTS_FILE} nor {JOURNAL_FILE} exists", dir.display())]
    NoResults { dir: PathBuf },
    #[error("failed to serialize results for `{}`", path.display())]
    Serialize {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("failed to render `{}`", path.display())]
    Junit {
        path: PathBuf,
        #[source]
        source: quick_junit::SerializeError,
    },
}

fn detail_suffix(detail: &str) -> String {
    if detail.is_empty() {
        String::new()
    } else {
        format!(" ({detail})")
    }
}

impl ResultsError {
    pub(crate) fn io(action: &'static str, path: &Path, source: io::Error) -> Self {
        ResultsError::Io {
            action,
            path: path.to_owned(),
            source,
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ResultsError::Io { path, .. }
            | ResultsError::Parse { path, .. }
            | ResultsError::Utf8 { path, .. }
            | ResultsError::MissingHeader { path, .. }
            | ResultsError::SecondHeader { path, .. }
            | ResultsError::Serialize { path, .. }
            | ResultsError::Junit { path, .. } => path,
            ResultsError::NoResults { dir } => dir,
        }
    }
}

/// Writes `path` so that readers see the old file or the whole new one, never
/// a part: a temporary file in the same folder, synced, then renamed over.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), ResultsError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".to_owned());
    let tmp = dir.join(format!(
        ".{file_name}.tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = File::options()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| ResultsError::io("create", &tmp, e))?;
        f.write_all(contents)
            .map_err(|e| ResultsError::io("write", &tmp, e))?;
        f.sync_all()
            .map_err(|e| ResultsError::io("sync", &tmp, e))?;
        drop(f);
        fs::rename(&tmp, path).map_err(|e| ResultsError::io("replace", path, e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    } else {
        sync_dir(dir);
    }
    result
}

/// Makes a rename or a creation in `dir` durable, where the platform can
/// (opening a folder fails on Windows; the rename is then as durable as the
/// file system makes it).
pub(crate) fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Writes `DIR/results.json` atomically.
pub fn write_results(dir: &Path, results: &Results) -> Result<(), ResultsError> {
    let path = dir.join(RESULTS_FILE);
    let mut json =
        serde_json::to_vec_pretty(results).map_err(|source| ResultsError::Serialize {
            path: path.clone(),
            source,
        })?;
    json.push(b'\n');
    write_atomic(&path, &json)
}

/// Reads a run folder: `results.json`, or, where the run did not get to
/// write it, the cases its journal kept (then [`Results::partial`] is set).
pub fn load_results(dir: &Path) -> Result<Results, ResultsError> {
    load_results_with_warnings(dir).map(|(r, _)| r)
}

/// [`load_results`], also returning what was dropped from the journal.
pub fn load_results_with_warnings(dir: &Path) -> Result<(Results, JournalWarnings), ResultsError> {
    let path = dir.join(RESULTS_FILE);
    match fs::read(&path) {
        Ok(bytes) => {
            let mut results: Results =
                serde_json::from_slice(&bytes).map_err(|source| ResultsError::Parse {
                    line: source.line().max(1),
                    path,
                    source,
                })?;
            upgrade_legacy_keys(&mut results.cases);
            Ok((results, JournalWarnings::default()))
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let journal = dir.join(JOURNAL_FILE);
            if !journal.exists() {
                return Err(ResultsError::NoResults {
                    dir: dir.to_owned(),
                });
            }
            let (header, mut cases, warnings) = read_journal(&journal)?;
            upgrade_legacy_keys(&mut cases);
            let mut results = Results::new(header, cases, 0.0);
            results.partial = true;
            Ok((results, warnings))
        }
        Err(e) => Err(ResultsError::io("read", &path, e)),
    }
}

/// Schema-1 results carry no [`CaseKey`]: recover it from the case names.
fn upgrade_legacy_keys(cases: &mut [CaseResult]) {
    for c in cases.iter_mut().filter(|c| c.key.is_none()) {
        c.key = CaseKey::from_legacy_name(&c.name);
    }
}
