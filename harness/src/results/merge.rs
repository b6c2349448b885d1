//! `vkgate merge`: the results of shards of one run, made one.

use super::schema::{Results, RunHeader};
use std::collections::HashMap;
use thiserror::Error;

/// Why shards could not be merged.
#[derive(Debug, Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum MergeError {
    #[error("no runs to merge")]
    NoRuns,
    #[error("runs disagree on {field}: {first_run} has `{first}`, {other_run} has `{other}`")]
    Mismatch {
        field: &'static str,
        first_run: String,
        first: String,
        other_run: String,
        other: String,
    },
    #[error("case `{case}` is in both {first_run} and {other_run}")]
    DuplicateCase {
        case: String,
        first_run: String,
        other_run: String,
    },
}

fn describe_run(index: usize, header: &RunHeader) -> String {
    match header.shard {
        Some((i, n)) => format!("run {} (shard {i}/{n})", index + 1),
        None => format!("run {}", index + 1),
    }
}

/// Merges shards, naming runs by position (`run 2 (shard 2/4)`) in errors.
pub fn merge(runs: Vec<Results>) -> Result<Results, MergeError> {
    let labelled = runs
        .into_iter()
        .enumerate()
        .map(|(i, r)| (describe_run(i, &r.header), r))
        .collect();
    merge_labelled(labelled)
}

/// Merges shards, naming each run in errors by its label (e.g. its folder).
///
/// The runs must agree on device UUID, driver version and validation; a case
/// may be in one run only. The merged run has the first run's header without
/// a shard and with the earliest start; its cases are sorted by name; its
/// wall time is the longest shard's, and its harness time that shard's.
/// It is partial when any shard was.
pub fn merge_labelled(runs: Vec<(String, Results)>) -> Result<Results, MergeError> {
    let mut runs = runs.into_iter();
    let (first_label, first) = runs.next().ok_or(MergeError::NoRuns)?;
    let mut header = first.header.clone();
    header.shard = None;
    let mut wall_ms = first.wall_ms;
    let mut harness_ms = first.harness_ms;
    let mut partial = first.partial;
    let mut owner: HashMap<String, String> = HashMap::new();
    let mut cases = Vec::new();

    let mut take = |label: &str, r: Results| -> Result<(), MergeError> {
        for c in r.cases {
            if let Some(prev) = owner.get(&c.name) {
                return Err(MergeError::DuplicateCase {
                    case: c.name,
                    first_run: prev.clone(),
                    other_run: label.to_owned(),
                });
            }
            owner.insert(c.name.clone(), label.to_owned());
            cases.push(c);
        }
        Ok(())
    };
    let first_header = first.header.clone();
    take(&first_label, first)?;

    for (label, r) in runs {
        let checks: [(&'static str, String, String); 3] = [
            (
                "device uuid",
                first_header.device.uuid.clone(),
                r.header.device.uuid.clone(),
            ),
            (
                "driver version",
                first_header.device.driver_version.clone(),
                r.header.device.driver_version.clone(),
            ),
            (
                "validation",
                first_header.validation.describe(),
                r.header.validation.describe(),
            ),
        ];
        for (field, a, b) in checks {
            if a != b {
                return Err(MergeError::Mismatch {
                    field,
                    first_run: first_label,
                    first: a,
                    other_run: label,
                    other: b,
                });
            }
        }
        if r.header.started_at < header.started_at {
            header.started_at = r.header.started_at.clone();
        }
        if r.wall_ms > wall_ms {
            wall_ms = r.wall_ms;
            harness_ms = r.harness_ms;
        }
        partial |= r.partial;
        take(&label, r)?;
    }
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    let mut merged = Results::new(header, cases, wall_ms);
    merged.harness_ms = harness_ms;
    merged.partial = partial;
    Ok(merged)
}
