//! `vkgate bless`: turns a finished run's canonical pictures into references.

use crate::compare;
use crate::results::{self, schema::Results};
use crate::runner::execute::reference_path;
use crate::suite::{LoadOptions, Suite};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A case sharing a reference file: name, picture digest, canonical.
type Sharer<'a> = (&'a str, Option<&'a str>, bool);

/// Turns a run's canonical pictures into references. Refuses when the cases
/// that share a reference drew different pictures (the gate would then be
/// blessing one of two answers), and says what changed and by how much.
pub fn bless(
    dir: &Path,
    references: Option<&Path>,
    dry_run: bool,
    override_reason: Option<&str>,
) -> Result<i32, String> {
    let results = results::load_results(dir).map_err(|e| e.to_string())?;
    let suite_path = PathBuf::from(&results.header.suite);
    let suite = Suite::load_with(
        &suite_path,
        LoadOptions {
            check_meshes: false,
        },
    )
    .map_err(|e| e.to_string())?;
    let root = crate::suite::root_of(&suite_path);
    let mut references =
        references.map_or_else(|| root.join("reference-images"), Path::to_path_buf);
    if let Some(reason) = override_reason {
        // The run's device family gets its own references, with the reason.
        references = references.join(crate::runner::execute::override_dir(
            &results.header.device.driver,
        ));
        if reason.trim().is_empty() {
            return Err(
                "--override needs a reason: why this device family legitimately differs".into(),
            );
        }
        if !dry_run {
            std::fs::create_dir_all(&references)
                .map_err(|e| format!("{}: {e}", references.display()))?;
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
                results::format_rfc3339(std::time::SystemTime::now()),
                results.header.device.name,
                results.header.device.driver_version,
                results.header.started_at,
                reason.trim()
            ));
            results::write_atomic(&note, text.as_bytes()).map_err(|e| e.to_string())?;
        }
    }

    // Every reference file with the digests of the cases that share it.
    let mut files: BTreeMap<PathBuf, Vec<Sharer>> = BTreeMap::new();
    let mut unsupported = 0;
    for r in &results.cases {
        let Some(case) = suite.case(&r.name) else {
            continue;
        };
        if case.fixture.source.fault().is_some() {
            continue; // fault fixtures draw no reference of their own
        }
        if r.outcome == crate::outcome::Outcome::Skip {
            // The device cannot render it: neither blessed nor a disagreement.
            unsupported += usize::from(case.is_canonical());
            continue;
        }
        files
            .entry(reference_path(&suite, case))
            .or_default()
            .push((
                r.name.as_str(),
                r.picture_digest.as_deref(),
                case.is_canonical(),
            ));
    }
    let mut refused = vec![];
    let mut plan = vec![];
    for (rel, cases) in &files {
        let Some((canonical, digest, _)) = cases.iter().find(|c| c.2) else {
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
            .filter(|c| c.1.is_some_and(|d| d != *digest))
            .map(|c| c.0)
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
        plan.push((rel.clone(), canonical.to_string()));
    }
    if !refused.is_empty() {
        for r in &refused {
            crate::errln!("vkgate: bless refused: {r}");
        }
        return Err(format!(
            "{} cannot be blessed; nothing written",
            crate::count(refused.len(), "reference file")
        ));
    }
    let (mut new, mut changed, mut same) = (0, 0, 0);
    for (rel, canonical) in plan {
        let actual_path = dir.join("actual").join(&rel);
        let actual = compare::load_png(&actual_path).map_err(|e| e.to_string())?;
        let dest = references.join(&rel);
        let status = match compare::load_png(&dest) {
            Ok(old) if old == actual => {
                same += 1;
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
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        compare::save_png(&dest, &actual).map_err(|e| e.to_string())?;
        if compare::envelope::sidecar_path(&dest).is_file() {
            // Its bounds were drawn around the old picture: runs now fail
            // the cases that share it as "stale envelope" until rebuilt.
            crate::outln!(
                "{}: its envelope is now stale: rebuild it with `vkgate envelope`",
                rel.display()
            );
        }
        let sidecar = provenance(&results, &canonical);
        results::write_atomic(&dest.with_extension("png.json"), sidecar.as_bytes())
            .map_err(|e| e.to_string())?;
    }
    crate::outln!(
        "{}{new} new, {changed} changed, {same} unchanged reference(s) in {}; {unsupported} skipped on this device",
        if dry_run { "dry run: " } else { "" },
        references.display()
    );
    Ok(crate::exit::SUCCESS)
}

/// Where a reference came from: device, driver, vkgate commit, date.
fn provenance(results: &Results, case: &str) -> String {
    let h = &results.header;
    let v = serde_json::json!({
        "case": case,
        "device": h.device.name,
        "driver": h.device.driver,
        "driver_version": h.device.driver_version,
        "api_version": h.device.api_version,
        "vkgate_commit": h.vkgate_commit,
        "run_started_at": h.started_at,
        "blessed_at": results::format_rfc3339(std::time::SystemTime::now()),
        "validation": h.validation.layer_version,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}
