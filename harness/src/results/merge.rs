//! `vkgate merge`: the results of shards of one run, made one.

use std::collections::HashMap;
use thiserror::Error;
use vkgate_schema::{Results, RunHeader};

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
    merge_checked(runs, false).map(|(merged, _)| merged)
}

/// The fields shards of one run share: a shard of another suite, build,
/// selection or fault set is another run. `(field, value)`.
fn run_identity(h: &RunHeader) -> [(&'static str, String); 9] {
    [
        ("device uuid", h.device.uuid.clone()),
        ("driver version", h.device.driver_version.clone()),
        ("validation", h.validation.describe()),
        ("suite", h.suite.clone()),
        ("suite content", h.suite_digest.clone().unwrap_or_default()),
        (
            "vkgate build",
            format!(
                "{} {}",
                h.vkgate_version,
                h.vkgate_commit.as_deref().unwrap_or("")
            ),
        ),
        ("filters", h.filters.join(" ")),
        ("injected faults", h.injected.join(" ")),
        (
            "shard count",
            h.shard.map(|(_, n)| n.to_string()).unwrap_or_default(),
        ),
    ]
}

/// What a merge found wrong but could go on with.
pub fn missing_shards(runs: &[&RunHeader]) -> Option<String> {
    let n = runs.iter().find_map(|h| h.shard.map(|(_, n)| n))?;
    let have: std::collections::BTreeSet<u32> = runs
        .iter()
        .filter_map(|h| h.shard.map(|(i, _)| i))
        .collect();
    let missing: Vec<String> = (1..=n)
        .filter(|i| !have.contains(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    (!missing.is_empty()).then(|| {
        format!(
            "{} of {n} shards given; missing shard{} {}: the merged run is incomplete",
            have.len(),
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        )
    })
}

/// [`merge_labelled`], with `allow_mismatch` turning a disagreement on
/// anything but the device into a warning (returned beside the merge).
pub fn merge_checked(
    runs: Vec<(String, Results)>,
    allow_mismatch: bool,
) -> Result<(Results, Vec<String>), MergeError> {
    let mut warnings = vec![];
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
        for ((field, a), (_, b)) in run_identity(&first_header)
            .into_iter()
            .zip(run_identity(&r.header))
        {
            if a == b {
                continue;
            }
            // Pictures from two devices are never one run's.
            let device = matches!(field, "device uuid" | "driver version");
            if allow_mismatch && !device {
                warnings.push(format!(
                    "{first_label} and {label} disagree on {field} (`{a}` against `{b}`): merged anyway (--allow-mismatch)"
                ));
                continue;
            }
            return Err(MergeError::Mismatch {
                field,
                first_run: first_label,
                first: a,
                other_run: label,
                other: b,
            });
        }
        if let (Some(a), Some(b)) = (header.planned_cases, r.header.planned_cases) {
            header.planned_cases = Some(a + b);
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
    Ok((merged, warnings))
}
