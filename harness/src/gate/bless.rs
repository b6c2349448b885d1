//! `vkgate bless`: turns a finished run's canonical pictures into references.

use crate::gate::compare;
use crate::gate::references::reference_path;
use crate::gate::suite::{LoadOptions, Suite};
use crate::results;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vkgate_schema::Results;

/// Why a run could not be blessed. Refusals (`Refused`) are the run's or
/// the references' state; the others keep the error they came from, so
/// that a full disk tells itself from a bad run folder.
#[derive(Debug, thiserror::Error)]
pub enum BlessError {
    #[error(transparent)]
    Results(#[from] results::ResultsError),
    #[error("{0} (bless from the directory the run was started in)")]
    Suite(#[source] crate::gate::suite::ManifestError),
    #[error(transparent)]
    Picture(#[from] compare::ImageFileError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Refused(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BlessError + '_ {
    move |source| BlessError::Io {
        path: path.to_owned(),
        source,
    }
}

/// A case sharing a reference file.
struct Sharer<'a> {
    name: &'a str,
    digest: Option<&'a str>,
    canonical: bool,
    /// The size the case draws.
    size: (u32, u32),
}

/// How `bless` may write.
#[derive(Clone, Copy, Debug, Default)]
pub struct BlessOptions<'a> {
    pub dry_run: bool,
    /// Bless into the run device's override folder, for this reason.
    pub override_reason: Option<&'a str>,
    /// Bless from an interrupted run.
    pub allow_partial: bool,
    /// The case cap the run's suite loads under (`--max-cases`).
    pub max_cases: usize,
}

/// Where a run's references go when `--references` is not given: the
/// folder the run compared with (or its suite's `reference-images/`), and
/// only when that lies inside the repository the current directory is in
/// (the nearest folder above it with `.git`, or with both `fixtures/` and
/// `reference-images/`). A run folder from another checkout, or a crafted
/// results.json, cannot choose where bless writes; from outside any
/// repository (`/tmp`, `$HOME`), `--references` is always needed.
fn default_references(results: &Results, suite_root: &Path) -> Result<PathBuf, BlessError> {
    let recorded = results
        .header
        .references
        .as_ref()
        .map(PathBuf::from)
        .unwrap_or_else(|| suite_root.join("reference-images"));
    let here = std::env::current_dir()
        .and_then(std::fs::canonicalize)
        .map_err(io(Path::new("the current directory")))?;
    let Some(repo) = repository_of(&here) else {
        return Err(BlessError::Refused(format!(
            "{} is in no vkgate repository (no .git, fixtures/ or reference-images/ above it): give --references DIR to say where to bless",
            here.display()
        )));
    };
    let inside = std::fs::canonicalize(&recorded)
        .or_else(|_| std::fs::canonicalize(suite_root).map(|r| r.join("reference-images")))
        .is_ok_and(|p| p.starts_with(&repo));
    if !inside {
        return Err(BlessError::Refused(format!(
            "the run's references {} lie outside this repository ({}): give --references DIR to say where to bless",
            recorded.display(),
            repo.display()
        )));
    }
    Ok(recorded)
}

/// The repository `dir` is in: the nearest folder at or above it that holds
/// `.git`, or both `fixtures/` and `reference-images/`.
fn repository_of(dir: &Path) -> Option<PathBuf> {
    dir.ancestors()
        .find(|d| {
            d.join(".git").exists()
                || (d.join("fixtures").is_dir() && d.join("reference-images").is_dir())
        })
        .map(Path::to_path_buf)
}

/// Why a canonical case's picture may not become a reference, if it may
/// not: a run that crashed, timed out, raised validation errors or drew
/// different pictures on its repeats drew nothing trustworthy; a picture
/// of one colour drew nothing.
fn unfit(r: &vkgate_schema::CaseResult) -> Option<String> {
    use vkgate_schema::Outcome;
    match r.outcome {
        Outcome::Crash => Some(format!("{} crashed: {}", r.name, r.message)),
        Outcome::Timeout => Some(format!("{} timed out", r.name)),
        _ if r.message.starts_with("validation:") => Some(format!(
            "{} raised validation errors: {}",
            r.name, r.message
        )),
        _ if r.message.starts_with("unstable:") => Some(format!(
            "{} drew different pictures on its repeats: {}",
            r.name, r.message
        )),
        _ => None,
    }
}

/// Reads a canonical picture from the run folder, refusing anything but a
/// regular file that is the picture the run recorded (its digest and size).
fn verified_picture(
    path: &Path,
    digest: &str,
    (width, height): (u32, u32),
) -> Result<image::RgbaImage, String> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !meta.file_type().is_file() {
        return Err(format!(
            "{}: not a regular file (a symlink, FIFO or device is never blessed)",
            path.display()
        ));
    }
    let picture = compare::load_png(path).map_err(|e| e.to_string())?;
    if picture.dimensions() != (width, height) {
        return Err(format!(
            "{}: {}x{}, but the case draws {width}x{height}",
            path.display(),
            picture.width(),
            picture.height()
        ));
    }
    if !compare::is_picture_digest_of(digest, &picture) {
        return Err(format!(
            "{}: not the picture the run recorded (its digest differs): a stale or replaced file",
            path.display()
        ));
    }
    let first = picture.get_pixel(0, 0);
    if picture.pixels().all(|p| p == first) {
        return Err(format!(
            "{}: one colour everywhere: nothing was drawn",
            path.display()
        ));
    }
    Ok(picture)
}

/// Turns a run's canonical pictures into references. Refuses when the cases
/// that share a reference drew different pictures (the gate would then be
/// blessing one of two answers), when a picture is not the one the run
/// recorded, when the run crashed, timed out or failed validation there,
/// or drew nothing, when the run is partial (without `allow_partial`), and
/// when the references were blessed on another driver (without an
/// override). Says what changed and by how much.
pub fn bless(
    dir: &Path,
    references: Option<&Path>,
    opts: BlessOptions<'_>,
) -> Result<i32, BlessError> {
    let BlessOptions {
        dry_run,
        override_reason,
        allow_partial,
        max_cases,
    } = opts;
    let results = results::load_results(dir)?;
    // A run with injected faults drew what the faults made of it (the
    // gate's own tests use them): never a reference.
    if !results.header.injected.is_empty() {
        return Err(BlessError::Refused(format!(
            "{} ran with injected faults ({}): its pictures are never blessed",
            dir.display(),
            results.header.injected.join(", ")
        )));
    }
    if results.partial && !allow_partial {
        return Err(BlessError::Refused(format!(
            "{} is an incomplete run ({} of {} cases): bless it only with --allow-partial",
            dir.display(),
            results.cases.len(),
            results
                .header
                .planned_cases
                .map_or("?".into(), |n| n.to_string())
        )));
    }
    let suite_path = PathBuf::from(&results.header.suite);
    let root = crate::gate::suite::root_of(&suite_path);
    let mut references = match references {
        Some(r) => r.to_path_buf(),
        None => default_references(&results, &root)?,
    };
    let suite = Suite::load_with(
        &suite_path,
        LoadOptions {
            check_meshes: false,
            max_cases,
        },
    )
    .map_err(BlessError::Suite)?;
    if let Some(reason) = override_reason {
        // The run's device family gets its own references, with the reason.
        references = references.join(crate::gate::references::override_dir(
            &results.header.device.driver,
        ));
        if reason.trim().is_empty() {
            return Err(BlessError::Refused(
                "--override needs a reason: why this device family legitimately differs".into(),
            ));
        }
        if !dry_run {
            std::fs::create_dir_all(&references).map_err(io(&references))?;
            let note = references.join("REASON.md");
            let mut text = std::fs::read_to_string(&note).unwrap_or_else(|_| {
                format!(
                    "# Reference overrides for {}

Why this device family's legitimate differences exceed the tolerance:
",
                    results.header.device.driver
                )
            });
            text.push_str(&format!(
                "\n- {} ({} {}, {}): {}\n",
                vkgate_schema::format_rfc3339(std::time::SystemTime::now()),
                results.header.device.name,
                results.header.device.driver_version,
                results.header.started_at,
                reason.trim()
            ));
            results::write_atomic(&note, text.as_bytes())?;
        }
    }

    // Every reference file with the digests of the cases that share it.
    let mut files: BTreeMap<PathBuf, Vec<Sharer>> = BTreeMap::new();
    let mut unsupported = 0;
    let mut unfit_cases = vec![];
    for r in &results.cases {
        let Some(case) = suite.case(&r.name) else {
            continue;
        };
        if case.fixture.source.fault().is_some() {
            continue; // fault fixtures draw no reference of their own
        }
        if r.outcome == vkgate_schema::Outcome::Skip {
            // The device cannot render it: neither blessed nor a disagreement.
            unsupported += usize::from(case.is_canonical());
            continue;
        }
        if case.is_canonical() {
            if let Some(why) = unfit(r) {
                unfit_cases.push(why);
                continue;
            }
        }
        files
            .entry(reference_path(&suite, case))
            .or_default()
            .push(Sharer {
                name: r.name.as_str(),
                digest: r.picture_digest.as_deref(),
                canonical: case.is_canonical(),
                size: (case.width, case.height),
            });
    }
    let mut refused = unfit_cases;
    let mut plan = vec![];
    for (rel, cases) in &files {
        let Some(&Sharer {
            name: canonical,
            digest,
            size,
            ..
        }) = cases.iter().find(|c| c.canonical)
        else {
            continue; // no canonical case ran for this file
        };
        let Some(digest) = digest else {
            refused.push(format!(
                "{}: the canonical case {canonical} produced no picture",
                rel.display()
            ));
            continue;
        };
        let disagree: Vec<&str> = cases
            .iter()
            .filter(|c| c.digest.is_some_and(|d| d != digest))
            .map(|c| c.name)
            .collect();
        if !disagree.is_empty() {
            refused.push(format!(
                "{}: {} drew a different picture than {canonical}: {}",
                rel.display(),
                crate::count(disagree.len(), "case"),
                disagree
                    .iter()
                    .take(3)
                    .copied()
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            continue;
        }
        let dest = references.join(rel);
        if override_reason.is_none() {
            if let Some(compare::Provenance { driver, .. }) = compare::provenance(&dest) {
                if driver != results.header.device.driver {
                    refused.push(format!(
                        "{}: blessed on {driver}, the canonical device; this run is {}: bless it from {driver}, or give --override REASON",
                        dest.display(),
                        results.header.device.driver
                    ));
                    continue;
                }
            }
        }
        let actual_path = dir.join("actual").join(rel);
        match verified_picture(&actual_path, digest, size) {
            Ok(picture) => plan.push((
                rel.clone(),
                canonical.to_string(),
                picture,
                digest.to_string(),
            )),
            Err(why) => refused.push(why),
        }
    }
    if !refused.is_empty() {
        for r in &refused {
            crate::errln!("vkgate: bless refused: {r}");
        }
        return Err(BlessError::Refused(format!(
            "{} cannot be blessed; nothing written",
            crate::count(refused.len(), "reference file")
        )));
    }
    let (mut new, mut changed, mut same) = (0, 0, 0);
    for (rel, canonical, actual, _) in plan {
        // Sidecars record the reference's own digest (`compare::digest`).
        let digest = compare::digest(&actual);
        let dest = references.join(&rel);
        let status = match compare::load_png(&dest) {
            Ok(old) if old == actual => {
                same += 1;
                // Repair a sidecar that disagrees with its picture.
                let recorded = compare::provenance(&dest).and_then(|p| p.picture_digest);
                if !dry_run && recorded.as_deref() != Some(digest.as_str()) {
                    let sidecar = provenance(&results, &canonical, &digest, dir);
                    results::write_atomic(&dest.with_extension("png.json"), sidecar.as_bytes())?;
                    crate::outln!("{}: unchanged; its sidecar rewritten", rel.display());
                }
                continue;
            }
            Ok(old) if old.dimensions() == actual.dimensions() => {
                changed += 1;
                let n = compare::differing_pixels(&old, &actual);
                let max = old
                    .as_raw()
                    .iter()
                    .zip(actual.as_raw())
                    .map(|(a, b)| a.abs_diff(*b))
                    .max()
                    .unwrap_or(0);
                format!("changed: {n} pixels, max channel delta {max}")
            }
            Ok(old) => {
                changed += 1;
                format!(
                    "changed size: {}x{} -> {}x{}",
                    old.width(),
                    old.height(),
                    actual.width(),
                    actual.height()
                )
            }
            Err(_) => {
                new += 1;
                "new".to_string()
            }
        };
        crate::outln!("{}: {status} (from {canonical})", rel.display());
        if dry_run {
            continue;
        }
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        compare::save_png(&dest, &actual)?;
        if compare::envelope::sidecar_path(&dest).is_file() {
            // Its bounds were drawn around the old picture: runs now fail
            // the cases that share it as "stale envelope" until rebuilt.
            crate::outln!(
                "{}: its envelope is now stale: rebuild it with `vkgate envelope`",
                rel.display()
            );
        }
        let sidecar = provenance(&results, &canonical, &digest, dir);
        results::write_atomic(&dest.with_extension("png.json"), sidecar.as_bytes())?;
    }
    crate::outln!(
        "{}{new} new, {changed} changed, {same} unchanged reference(s) in {}; {unsupported} skipped on this device",
        if dry_run { "dry run: " } else { "" },
        references.display()
    );
    Ok(vkgate_schema::exit::SUCCESS)
}

/// Where a reference came from: the run, its case and picture digest, the
/// device, driver, vkgate version and commit, the host's CPU, the date.
fn provenance(results: &Results, case: &str, digest: &str, run: &Path) -> String {
    let h = &results.header;
    let v = serde_json::json!({
        "case": case,
        "picture_digest": digest,
        "run": std::path::absolute(run).unwrap_or_else(|_| run.to_path_buf()),
        "vkgate_version": h.vkgate_version,
        "device": h.device.name,
        "driver": h.device.driver,
        "driver_version": h.device.driver_version,
        "api_version": h.device.api_version,
        "vkgate_commit": h.vkgate_commit,
        "run_started_at": h.started_at,
        "blessed_at": vkgate_schema::format_rfc3339(std::time::SystemTime::now()),
        "validation": h.validation.layer_version,
        // A CPU implementation's pictures can follow the host's vector
        // instructions (lavapipe's differ by one step between hosts).
        "host_cpu": h.host.cpu,
        "host_cpu_features": h.host.cpu_features,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::CaseResult;
    use vkgate_schema::{Outcome, Verdict};

    #[test]
    fn unfit_cases_are_refused_with_their_reason() {
        let case = |outcome, message: &str| {
            let mut r = CaseResult::new("c", outcome, Verdict::Regression);
            r.message = message.into();
            r
        };
        let said = |r: &CaseResult| unfit(r).unwrap_or_default();
        assert!(said(&case(Outcome::Crash, "boom")).contains("crashed: boom"));
        assert!(said(&case(Outcome::Timeout, "")).contains("timed out"));
        assert!(said(&case(Outcome::Fail, "validation: 1 error: x")).contains("validation"));
        assert!(said(&case(
            Outcome::Fail,
            "unstable: 7 pixels differ between repeats"
        ))
        .contains("different pictures on its repeats"));
        // A case that failed its comparison drew a picture worth blessing.
        assert_eq!(
            unfit(&case(Outcome::Fail, "envelope: 9 pixels outside")),
            None
        );
    }
}
