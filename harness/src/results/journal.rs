//! `DIR/results.jsonl`: the run as it happens, one JSON object a line.
//!
//! ```text
//! {"header":{"schema_version":1,...}}
//! {"case":{"name":"mask/front/...","outcome":"pass",...}}
//! {"case":{...}}
//! {"verdict":{"name":"mask/front/...","outcome":"fail",...}}
//! ```
//!
//! A `case` record is an attempt as its worker answered; a `verdict` record,
//! written once every case has finished, is what the parent's checks
//! (equivalence groups, timing bounds, the expectations) made of it.
//! Replaying both gives results.json.
//!
//! Each line is written whole with one write, then flushed and
//! `sync_data()`'d before [`Journal::append`] returns, so a run that is
//! interrupted — even by SIGKILL or a power cut — keeps every case that
//! finished. A write that fails part-way (a full disk) is cut back to the
//! last whole line before the error is returned, so the next record never
//! glues onto a torn one. [`read_journal`] drops a line that does not parse
//! with a warning naming its line and byte offset, and keeps the records
//! after it.

use super::{
    sync_dir, ResultsError, FAILURES_FILE, JOURNAL_FILE, JUNIT_FILE, RESULTS_CSV_FILE,
    RESULTS_FILE, SUMMARY_FILE,
};
use std::collections::HashMap;
use std::fmt;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use vkgate_schema::{CaseResult, JournalLine, JournalLineRef, RunHeader, VerdictRecord};

/// What a run writes at its end, made stale by a new journal.
const FINAL_FILES: [&str; 6] = [
    RESULTS_FILE,
    JUNIT_FILE,
    SUMMARY_FILE,
    FAILURES_FILE,
    RESULTS_CSV_FILE,
    "report.html",
];

/// An open journal. `append` takes `&self`, so worker threads may share one.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    /// The file, and how many bytes of it are whole lines.
    file: Mutex<(File, u64)>,
}

impl Journal {
    /// Creates (or truncates) `dir/results.jsonl` and writes the header line.
    ///
    /// Removes the final files of an earlier run in `dir` first
    /// (`results.json`, `junit.xml`, `summary.md`, `failures.csv`,
    /// `report.html`): were this run interrupted, they would otherwise stand
    /// for it, and [`load_results`](super::load_results) would prefer the
    /// old `results.json` to this run's journal.
    pub fn create(dir: &Path, header: &RunHeader) -> Result<Journal, ResultsError> {
        fs::create_dir_all(dir).map_err(|e| ResultsError::io("create folder", dir, e))?;
        for name in FINAL_FILES {
            let stale = dir.join(name);
            // Only a file that is there is removed (and can fail to be): on
            // a read-only file system unlink() fails with EROFS even for a
            // name that does not exist, and "failed to remove" would then
            // speak of a file that never was.
            if fs::symlink_metadata(&stale).is_err() {
                continue;
            }
            match fs::remove_file(&stale) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(ResultsError::io("remove the last run's", &stale, e)),
            }
        }
        let path = dir.join(JOURNAL_FILE);
        let file = File::create(&path).map_err(|e| ResultsError::io("create", &path, e))?;
        let journal = Journal {
            path,
            file: Mutex::new((file, 0)),
        };
        journal.write_line(&JournalLineRef::Header(header))?;
        sync_dir(dir);
        Ok(journal)
    }

    /// A journal over an open file (tests: a file that fails to write).
    #[cfg(test)]
    pub(crate) fn over_file_for_tests(path: &Path, file: File) -> Journal {
        Journal {
            path: path.to_owned(),
            file: Mutex::new((file, 0)),
        }
    }

    /// Appends a finished case; it is on disk when this returns.
    pub fn append(&self, case: &CaseResult) -> Result<(), ResultsError> {
        self.write_line(&JournalLineRef::Case(case))
    }

    /// Appends the parent's judgements of cases appended earlier, in one
    /// write and one sync (the run's final checks may change hundreds).
    pub fn append_verdicts(&self, verdicts: &[VerdictRecord]) -> Result<(), ResultsError> {
        if verdicts.is_empty() {
            return Ok(());
        }
        let lines: Vec<JournalLineRef> = verdicts.iter().map(JournalLineRef::Verdict).collect();
        self.write_lines(&lines)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_line(&self, line: &JournalLineRef<'_>) -> Result<(), ResultsError> {
        self.write_lines(std::slice::from_ref(line))
    }

    /// Writes `lines` and syncs once; a failure cuts the file back to its
    /// last whole line, so none of them is half there.
    fn write_lines(&self, lines: &[JournalLineRef<'_>]) -> Result<(), ResultsError> {
        let mut bytes = vec![];
        for line in lines {
            serde_json::to_writer(&mut bytes, line).map_err(|source| ResultsError::Serialize {
                path: self.path.clone(),
                source,
            })?;
            bytes.push(b'\n');
        }
        // A poisoned lock only means another thread panicked mid-append; the
        // file itself is still fine to write to.
        let mut guard = self.file.lock().unwrap_or_else(|p| p.into_inner());
        let (file, whole) = &mut *guard;
        let written = file
            .write_all(&bytes)
            .and_then(|()| file.flush())
            .map_err(|e| ResultsError::io("append to", &self.path, e))
            .and_then(|()| {
                file.sync_data()
                    .map_err(|e| ResultsError::io("sync", &self.path, e))
            });
        match written {
            Ok(()) => {
                *whole += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                // Cut a torn line back, so that the next record starts on
                // a line of its own.
                use std::io::{Seek, SeekFrom};
                let _ = file.set_len(*whole);
                let _ = file.seek(SeekFrom::Start(*whole));
                Err(e)
            }
        }
    }
}

/// Something [`read_journal`] recovered from.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum JournalWarning {
    /// The last line did not parse (the run was cut off while writing it)
    /// and was dropped.
    TruncatedLastLine {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// A line before the last did not parse (torn by a failed write, or
    /// damaged) and was dropped; the lines after it were kept.
    TornLine {
        path: PathBuf,
        line: usize,
        offset: usize,
        reason: String,
    },
    /// A case was written more than once (a rerun appended); the last
    /// line won.
    DuplicateCase { name: String, lines: Vec<usize> },
}

impl fmt::Display for JournalWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JournalWarning::TruncatedLastLine { path, line, reason } => write!(
                f,
                "dropped line {line} of `{}`, the last, cut short: {reason}",
                path.display()
            ),
            JournalWarning::TornLine {
                path,
                line,
                offset,
                reason,
            } => write!(
                f,
                "dropped line {line} of `{}` (byte {offset}), which does not parse: {reason}; the lines after it are kept",
                path.display()
            ),
            JournalWarning::DuplicateCase { name, lines } => {
                let lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                write!(
                    f,
                    "case `{name}` appears on lines {}; the last one is kept",
                    lines.join(", ")
                )
            }
        }
    }
}

/// What [`read_journal`] recovered from, for the caller to print.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct JournalWarnings {
    pub warnings: Vec<JournalWarning>,
}

impl JournalWarnings {
    pub fn is_empty(&self) -> bool {
        self.warnings.is_empty()
    }

    /// Whether the last line was dropped.
    pub fn truncated(&self) -> bool {
        self.warnings
            .iter()
            .any(|w| matches!(w, JournalWarning::TruncatedLastLine { .. }))
    }
}

/// Reads a journal: the header, then the cases in the order they first
/// finished (a case written twice keeps its first place and its last
/// value). A last line that does not parse is dropped with a warning; a bad
/// line anywhere else, or a missing header, is an error.
pub fn read_journal(
    path: &Path,
) -> Result<(RunHeader, Vec<CaseResult>, JournalWarnings), ResultsError> {
    let bytes = fs::read(path).map_err(|e| ResultsError::io("read", path, e))?;
    parse_journal(path, &bytes)
}

fn parse_journal(
    path: &Path,
    bytes: &[u8],
) -> Result<(RunHeader, Vec<CaseResult>, JournalWarnings), ResultsError> {
    let mut warnings = JournalWarnings::default();
    // (1-based line number, byte offset, text) of every non-blank line.
    let mut offset = 0;
    let lines: Vec<(usize, usize, &[u8])> = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(i, l)| {
            let at = offset;
            offset += l.len() + 1;
            (i + 1, at, l)
        })
        .filter(|(_, _, l)| !l.iter().all(u8::is_ascii_whitespace))
        .collect();
    let last = lines.last().map(|&(n, _, _)| n);

    let mut header: Option<RunHeader> = None;
    let mut cases: Vec<CaseResult> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut seen_on: HashMap<String, Vec<usize>> = HashMap::new();

    for &(n, at, raw) in &lines {
        let parsed = std::str::from_utf8(raw)
            .map_err(|_| ResultsError::Utf8 {
                path: path.to_owned(),
                line: n,
            })
            .and_then(|text| {
                JournalLine::parse(text).map_err(|source| ResultsError::Parse {
                    path: path.to_owned(),
                    line: n,
                    source,
                })
            });
        let line = match parsed {
            Ok(line) => line,
            // A record kind from a newer vkgate (an object keyed by neither
            // `header` nor `case`): skip it, as unknown fields are skipped.
            Err(_) if is_unknown_record(raw) => continue,
            Err(e) if Some(n) == last => {
                if header.is_none() {
                    return Err(ResultsError::MissingHeader {
                        path: path.to_owned(),
                        detail: format!("line {n}, the only line, is cut short"),
                    });
                }
                let reason = match &e {
                    ResultsError::Parse { source, .. } => source.to_string(),
                    _ => "not valid UTF-8".to_owned(),
                };
                warnings.warnings.push(JournalWarning::TruncatedLastLine {
                    path: path.to_owned(),
                    line: n,
                    reason,
                });
                break;
            }
            // The header must parse; a later record that does not is torn.
            Err(e) if header.is_some() => {
                let reason = match &e {
                    ResultsError::Parse { source, .. } => source.to_string(),
                    _ => "not valid UTF-8".to_owned(),
                };
                warnings.warnings.push(JournalWarning::TornLine {
                    path: path.to_owned(),
                    line: n,
                    offset: at,
                    reason,
                });
                continue;
            }
            Err(e) => return Err(e),
        };
        match (line, &header) {
            (JournalLine::Header(h), None) => header = Some(h),
            (JournalLine::Header(_), Some(_)) => {
                return Err(ResultsError::SecondHeader {
                    path: path.to_owned(),
                    line: n,
                })
            }
            (JournalLine::Case(_) | JournalLine::Verdict(_), None) => {
                return Err(ResultsError::MissingHeader {
                    path: path.to_owned(),
                    detail: format!("line {n} is a case"),
                })
            }
            (JournalLine::Verdict(v), Some(_)) => {
                // The parent's judgement of a case journaled earlier.
                if let Some(&i) = index.get(&v.name) {
                    v.apply(&mut cases[i]);
                }
            }
            (JournalLine::Case(case), Some(_)) => {
                seen_on.entry(case.name.clone()).or_default().push(n);
                match index.get(&case.name) {
                    Some(&i) => cases[i] = case,
                    None => {
                        index.insert(case.name.clone(), cases.len());
                        cases.push(case);
                    }
                }
            }
        }
    }

    let header = header.ok_or_else(|| ResultsError::MissingHeader {
        path: path.to_owned(),
        detail: "the file is empty".to_owned(),
    })?;
    for case in &cases {
        if let Some(lines) = seen_on.remove(&case.name) {
            if lines.len() > 1 {
                warnings.warnings.push(JournalWarning::DuplicateCase {
                    name: case.name.clone(),
                    lines,
                });
            }
        }
    }
    Ok((header, cases, warnings))
}

/// Whether `raw` is a whole JSON object that is neither a header nor a case.
fn is_unknown_record(raw: &[u8]) -> bool {
    match serde_json::from_slice::<serde_json::Map<String, serde_json::Value>>(raw) {
        Ok(map) => {
            !map.contains_key("header") && !map.contains_key("case") && !map.contains_key("verdict")
        }
        Err(_) => false,
    }
}
