//! Commands on finished run folders: `vkgate report` (rebuild the files,
//! compare with base runs) and `vkgate merge` (shards into one folder), and
//! the writer of report.html that `run` and `accuracy` share.

use crate::measure::timing_compare::{self, CompareOptions};
use crate::results;
use crate::writers::html::{self, ReportOptions};
use crate::writers::{deqp_csv, failures, junit, summary, Compared, WriteOptions};
use std::fs;
use std::path::{Path, PathBuf};
use vkgate_schema::Results;

/// Why a run folder's files could not be rebuilt, merged or written.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error(transparent)]
    Results(#[from] results::ResultsError),
    /// The runs compared differ in device, driver or validation.
    #[error(transparent)]
    Mismatch(#[from] timing_compare::HeaderMismatch),
    #[error(transparent)]
    Calibration(#[from] crate::measure::calibrate::analysis::CalibrationFileError),
    #[error("{error}{}", if *.allowed { "" } else { "; --allow-mismatch merges anyway (never across devices)" })]
    Merge {
        #[source]
        error: results::MergeError,
        /// Whether `--allow-mismatch` was given (then it is not suggested).
        allowed: bool,
    },
    /// A folder or picture could not be read, created or copied.
    #[error("{what} `{}`: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> FolderError + 'a {
    move |source| FolderError::Io {
        what,
        path: path.to_owned(),
        source,
    }
}

/// Writes `DIR/report.html`; with bases, compares outcomes and timings,
/// and writes the run's files again with what that found, so that every
/// file states the one verdict (`crate::gate::judge::RunVerdict`). Returns its
/// exit status: 1 when a case regressed, newly fails, or a timing
/// regressed beyond its margin, or an error (exit 2) when the runs'
/// headers differ and mismatches are not allowed.
pub fn write_report(
    dir: &Path,
    run: &Results,
    bases: &[Results],
    allow_mismatch: bool,
    calibration: Option<&crate::measure::calibrate::analysis::Calibration>,
) -> Result<i32, FolderError> {
    let compare = CompareOptions {
        allow_mismatch,
        ..CompareOptions::default()
    };
    let mut against = None;
    let mut compared = None;
    if !bases.is_empty() {
        let diffs = Compared::of(run, bases, &compare)?;
        let md = diffs.markdown();
        crate::outln!("{md}");
        let found = against_bases(&diffs.outcomes, &diffs.timings);
        compared = Some(diffs);
        let options = WriteOptions {
            against: Some(found.clone()),
            ..WriteOptions::for_results(run)
        };
        write_all_with(dir, run, &options)?;
        let summary = dir.join(results::SUMMARY_FILE);
        let mut text = std::fs::read_to_string(&summary).unwrap_or_default();
        text.push('\n');
        text.push_str(&md);
        results::write_atomic(&summary, text.as_bytes())?;
        against = Some(found);
    }
    let opts = ReportOptions {
        compare,
        calibration: calibration.cloned(),
        against: against.clone(),
        compared,
        ..ReportOptions::default()
    };
    let html = html::render_html(run, bases, &opts);
    results::write_atomic(&dir.join("report.html"), html.as_bytes())?;
    Ok(crate::gate::judge::RunVerdict::of(run, against.as_ref()).exit_code())
}

/// Every file of a run just finished, in its folder `dir`: results.json,
/// junit.xml, summary.md, the CSVs and report.html. The commands that run
/// suites call it while they hold the folder's claim.
pub fn write_run(dir: &Path, results: &Results) -> Result<(), FolderError> {
    write_all(dir, results)?;
    write_report(dir, results, &[], false, None).map(|_| ())
}

/// Writes `results.json`, `junit.xml`, `summary.md` and `failures.csv` into
/// `dir`, each atomically, with the options the run recorded.
pub fn write_all(dir: &Path, results: &Results) -> Result<(), results::ResultsError> {
    write_all_with(dir, results, &WriteOptions::for_results(results))
}

/// [`write_all`] with explicit options.
pub fn write_all_with(
    dir: &Path,
    results: &Results,
    options: &WriteOptions,
) -> Result<(), results::ResultsError> {
    fs::create_dir_all(dir).map_err(|e| results::ResultsError::io("create folder", dir, e))?;
    results::write_results(dir, results)?;
    let junit_path = dir.join(results::JUNIT_FILE);
    let options = &WriteOptions {
        run_folder: Some(options.run_folder.clone().unwrap_or_else(|| dir.to_owned())),
        ..options.clone()
    };
    let xml = junit::render(results, options).map_err(|source| results::ResultsError::Junit {
        path: junit_path.clone(),
        source,
    })?;
    results::write_atomic(&junit_path, xml.as_bytes())?;
    results::write_atomic(
        &dir.join(results::SUMMARY_FILE),
        summary::render(results, options).as_bytes(),
    )?;
    results::write_atomic(
        &dir.join(results::FAILURES_FILE),
        failures::render(results).as_bytes(),
    )?;
    results::write_atomic(
        &dir.join(results::RESULTS_CSV_FILE),
        deqp_csv::render(results).as_bytes(),
    )?;
    Ok(())
}

/// What a comparison with base runs found that fails it.
fn against_bases(
    outcomes: &crate::writers::outcome_diff::OutcomeDiff,
    cmp: &timing_compare::Comparison,
) -> crate::gate::judge::AgainstBases {
    crate::gate::judge::AgainstBases {
        bases: cmp.bases,
        newly_failing: outcomes
            .newly_failing
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        timing_regressions: cmp
            .regressions(cmp.options.max_slowdown)
            .into_iter()
            .map(|d| crate::gate::judge::TimingRegression {
                case: d.name.clone(),
                what: format!(
                    "{} {:.3} → {:.3} ms ({:.2}x [{:.2}, {:.2}])",
                    d.metric, d.base_ms, d.run_ms, d.ratio, d.lo, d.hi
                ),
            })
            .collect(),
    }
}

/// Rebuilds a run's summary, JUnit and failures files (from the journal
/// when results.json is missing); with base runs, compares timings.
pub fn report(
    dir: &Path,
    bases: &[PathBuf],
    allow_mismatch: bool,
    calibration: Option<&Path>,
) -> Result<i32, FolderError> {
    // Read before anything is written: a bad file changes nothing.
    let calibration = calibration
        .map(crate::measure::calibrate::analysis::load)
        .transpose()?;
    let (results, warnings) = results::load_results_with_warnings(dir)?;
    for w in &warnings.warnings {
        crate::errln!("vkgate: warning: {w}");
    }
    let mut base_runs = vec![];
    for b in bases {
        base_runs.push(results::load_results(b)?);
    }
    // With bases, `write_report` writes the files with what they found.
    if base_runs.is_empty() {
        write_all(dir, &results)?;
    }
    let code = write_report(
        dir,
        &results,
        &base_runs,
        allow_mismatch,
        calibration.as_ref(),
    )?;
    crate::outln!(
        "rebuilt {} ({}{})",
        dir.display(),
        crate::count(results.cases.len(), "case"),
        if results.partial {
            ", from the journal"
        } else {
            ""
        }
    );
    // One verdict: the run's cases and what the bases found.
    Ok(code)
}

/// The folders of a run folder that hold pictures: every case's picture,
/// the canonical pictures bless takes, and failure artifacts.
const IMAGE_DIRS: [&str; 3] = ["pictures", "actual", "artifacts"];

/// Merges shard folders into one: their results, their pictures, and the
/// equivalence groups that span shards, checked again on the merged cases.
pub fn merge(dirs: &[PathBuf], out: &Path, allow_mismatch: bool) -> Result<i32, FolderError> {
    let mut runs = vec![];
    for d in dirs {
        runs.push((d.display().to_string(), results::load_results(d)?));
    }
    let missing =
        results::merge::missing_shards(&runs.iter().map(|(_, r)| &r.header).collect::<Vec<_>>());
    let (mut merged, warnings) =
        results::merge::merge_checked(runs, allow_mismatch).map_err(|error| {
            FolderError::Merge {
                error,
                allowed: allow_mismatch,
            }
        })?;
    for w in &warnings {
        crate::errln!("vkgate: warning: {w}");
    }
    if let Some(m) = &missing {
        crate::errln!("vkgate: warning: {m}");
        // Cases of the missing shards are missing: never a whole run.
        merged.partial = true;
    }
    std::fs::create_dir_all(out).map_err(io("cannot create", out))?;
    for d in dirs {
        for sub in IMAGE_DIRS {
            copy_tree(&d.join(sub), &out.join(sub))?;
        }
    }
    // Each shard compared only its own members; a group split between
    // shards is compared here.
    // Every case judged again from what its shard recorded (which judges
    // to itself), with what the merged groups found.
    let findings = crate::gate::runner::verdict::check_equivalence(&merged.cases, out);
    let recorded: Vec<_> = merged
        .cases
        .iter()
        .map(crate::gate::judge::Attempts::recorded)
        .collect();
    merged.cases = recorded
        .iter()
        .zip(&findings)
        .map(|((attempts, expected), f)| crate::gate::judge::judge(attempts, f, expected))
        .collect();
    write_all(out, &merged)?;
    write_report(out, &merged, &[], false, None)?;
    crate::outln!(
        "merged {} ({}) into {}",
        crate::count(dirs.len(), "run"),
        crate::count(merged.cases.len(), "case"),
        out.display()
    );
    Ok(crate::gate::judge::RunVerdict::of(&merged, None).exit_code())
}

/// Copies the regular files under `from` into `to` (a missing `from` is
/// nothing to copy); symbolic links and other special files are left out.
fn copy_tree(from: &Path, to: &Path) -> Result<(), FolderError> {
    let entries = match std::fs::read_dir(from) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io("cannot read", from)(e)),
    };
    std::fs::create_dir_all(to).map_err(io("cannot create", to))?;
    for entry in entries {
        let entry = entry.map_err(io("cannot read", from))?;
        let kind = entry
            .file_type()
            .map_err(io("cannot read", &entry.path()))?;
        let dest = to.join(entry.file_name());
        if kind.is_dir() {
            copy_tree(&entry.path(), &dest)?;
        } else if kind.is_file() {
            std::fs::copy(entry.path(), &dest).map_err(io("cannot copy a picture to", &dest))?;
        }
    }
    Ok(())
}
