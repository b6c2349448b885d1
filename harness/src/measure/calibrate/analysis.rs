//! What a calibration's records say: per method, false alarms and caught
//! faults with their margins and ROC curve; per fixture, the envelope's
//! margins on both sides, the fault kinds it cannot separate from legal
//! variation, and the tolerance that would balance its margins.
//!
//! Pure functions over [`Record`]s, shared by `calibration.md`, the
//! report's calibration section and the exit code of `vkgate calibrate`.

use super::Record;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// `calibration.json`: the device, the suite's envelope tolerance per
/// fixture as calibrated, and one record per picture and method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub device: String,
    pub vkgate_commit: String,
    /// Per fixture: the envelope tolerance it was calibrated at.
    pub tolerances: BTreeMap<String, crate::gate::compare::envelope::EnvelopeParams>,
    pub records: Vec<Record>,
}

/// Reads `calibration.json`; the error names the file and the problem.
pub fn load(path: &Path) -> Result<Calibration, CalibrationFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| CalibrationFileError::Read {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| CalibrationFileError::Parse {
        path: path.to_owned(),
        source,
    })
}

/// Why a `calibration.json` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationFileError {
    #[error("{}: {source}", path.display())]
    Read {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a calibration file: {source}", path.display())]
    Parse {
        path: std::path::PathBuf,
        #[source]
        source: serde_json::Error,
    },
}

/// One method's figures over all its records.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodSummary {
    pub method: String,
    pub legal: usize,
    pub false_alarms: usize,
    pub worst_legal: f64,
    pub visible_faults: usize,
    pub caught: usize,
    pub weakest_fault: f64,
    pub invisible: usize,
    /// Area under the ROC curve (1 separates perfectly).
    pub auc: f64,
}

/// The methods in the order first seen.
fn method_names(records: &[Record]) -> Vec<String> {
    let mut names: Vec<String> = vec![];
    for r in records {
        if !names.contains(&r.method) {
            names.push(r.method.clone());
        }
    }
    names
}

pub fn method_summaries(records: &[Record]) -> Vec<MethodSummary> {
    method_names(records)
        .into_iter()
        .map(|m| {
            let of = |k: &str| {
                records
                    .iter()
                    .filter(|r| r.method == m && r.kind == k)
                    .collect::<Vec<_>>()
            };
            let legal = of("legal");
            let faults = of("fault");
            let visible: Vec<_> = faults.iter().filter(|r| !r.invisible).collect();
            MethodSummary {
                legal: legal.len(),
                false_alarms: legal.iter().filter(|r| r.detected).count(),
                worst_legal: legal.iter().map(|r| r.score).fold(0.0, f64::max),
                visible_faults: visible.len(),
                caught: visible.iter().filter(|r| r.detected).count(),
                weakest_fault: visible
                    .iter()
                    .map(|r| r.score)
                    .fold(f64::INFINITY, f64::min),
                invisible: faults.len() - visible.len(),
                auc: auc(&roc(records, &m)),
                method: m,
            }
        })
        .collect()
}

/// The ROC curve of a method as its tolerance sweeps over every score:
/// (false-alarm rate on legal pictures, detection rate of visible faults),
/// from (0, 0) (nothing fails) to (1, 1) (everything fails).
pub fn roc(records: &[Record], method: &str) -> Vec<(f64, f64)> {
    let legal: Vec<f64> = records
        .iter()
        .filter(|r| r.method == method && r.kind == "legal")
        .map(|r| r.score)
        .collect();
    let faults: Vec<f64> = records
        .iter()
        .filter(|r| r.method == method && r.kind == "fault" && !r.invisible)
        .map(|r| r.score)
        .collect();
    if legal.is_empty() || faults.is_empty() {
        return vec![];
    }
    let mut thresholds: Vec<f64> = legal.iter().chain(&faults).copied().collect();
    thresholds.push(f64::NEG_INFINITY);
    thresholds.sort_by(|a, b| b.total_cmp(a));
    thresholds.dedup();
    let rate = |xs: &[f64], t: f64| xs.iter().filter(|&&x| x > t).count() as f64 / xs.len() as f64;
    let mut curve = vec![(0.0, 0.0)];
    for t in thresholds {
        curve.push((rate(&legal, t), rate(&faults, t)));
    }
    curve.dedup();
    curve
}

/// The area under a ROC curve (trapezoids).
pub fn auc(curve: &[(f64, f64)]) -> f64 {
    curve
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) * (w[1].1 + w[0].1) / 2.0)
        .sum()
}

/// The envelope's margins of one fixture, and the tolerance that would
/// balance them.
#[derive(Clone, Debug, PartialEq)]
pub struct FixtureMargins {
    pub fixture: String,
    /// The highest envelope score of a legal picture (1 is the limit).
    pub worst_legal: f64,
    /// The lowest score of a visible fault, and which.
    pub weakest_fault: f64,
    pub weakest_kind: String,
    /// limit / worst legal, and weakest fault / limit.
    pub legal_margin: Option<f64>,
    pub fault_margin: f64,
    /// The factor on every count limit that would make both margins equal
    /// (√(worst legal × weakest fault)), and that margin.
    pub balanced_scale: f64,
    pub balanced_margin: Option<f64>,
}

pub fn fixture_margins(records: &[Record]) -> Vec<FixtureMargins> {
    let mut by: BTreeMap<&str, Vec<&Record>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.method == "envelope") {
        by.entry(r.fixture.as_str()).or_default().push(r);
    }
    by.into_iter()
        .filter_map(|(fixture, rs)| {
            let worst_legal = rs
                .iter()
                .filter(|r| r.kind == "legal")
                .map(|r| r.score)
                .fold(0.0, f64::max);
            let weakest = rs
                .iter()
                .filter(|r| r.kind == "fault" && !r.invisible)
                .min_by(|a, b| a.score.total_cmp(&b.score))?;
            // A fixture whose legal pictures score 0 is balanced at half its
            // weakest fault's score (a 2x margin on the fault side).
            let balanced_scale = if worst_legal > 0.0 {
                (worst_legal * weakest.score).sqrt()
            } else {
                weakest.score / 2.0
            };
            Some(FixtureMargins {
                fixture: fixture.to_string(),
                worst_legal,
                weakest_fault: weakest.score,
                weakest_kind: weakest.variation.clone(),
                legal_margin: (worst_legal > 0.0).then(|| 1.0 / worst_legal),
                fault_margin: weakest.score,
                balanced_scale,
                balanced_margin: (worst_legal > 0.0).then(|| (weakest.score / worst_legal).sqrt()),
            })
        })
        .collect()
}

/// A fault kind the envelope of a fixture cannot separate from legal
/// variation at 2x margins on both sides, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Inseparable {
    pub fixture: String,
    pub fault: String,
    pub reason: String,
}

pub fn inseparable(records: &[Record]) -> Vec<Inseparable> {
    let mut out = vec![];
    for m in fixture_margins(records) {
        let mut kinds: BTreeMap<&str, f64> = BTreeMap::new();
        for r in records.iter().filter(|r| {
            r.method == "envelope" && r.fixture == m.fixture && r.kind == "fault" && !r.invisible
        }) {
            let e = kinds.entry(r.variation.as_str()).or_insert(f64::INFINITY);
            *e = e.min(r.score);
        }
        for (fault, weakest) in kinds {
            let reason = if weakest <= m.worst_legal {
                format!(
                    "not separable: a legal picture scores {:.3}, as much as this fault's weakest {weakest:.3}",
                    m.worst_legal
                )
            } else if m.worst_legal > 0.0 && weakest / m.worst_legal < 4.0 {
                format!(
                    "separable, but not at 2x on both sides: the worst legal score {:.3} and this fault's weakest {weakest:.3} are {:.2}x apart (4x needed)",
                    m.worst_legal,
                    weakest / m.worst_legal
                )
            } else {
                continue;
            };
            out.push(Inseparable {
                fixture: m.fixture.clone(),
                fault: fault.to_string(),
                reason,
            });
        }
    }
    out
}

/// Whether the default method (envelope) failed a legal picture or missed
/// a visible fault: what makes `calibrate` exit 1.
pub fn defects(records: &[Record]) -> Vec<String> {
    records
        .iter()
        .filter(|r| r.method == "envelope")
        .filter(|r| match r.kind.as_str() {
            "legal" => r.detected,
            "fault" => !r.invisible && !r.detected,
            _ => !r.detected, // known-fail that passed
        })
        .map(|r| {
            format!(
                "{}: {} {} (score {:.3})",
                r.case,
                match r.kind.as_str() {
                    "legal" => "legal variation failed:",
                    "fault" => "fault undetected:",
                    _ => "listed in the device's fails.csv but passed (remove its line):",
                },
                r.variation,
                r.score
            )
        })
        .collect()
}

/// The envelope tolerance proposed for a fixture: every count limit of the
/// calibrated one scaled by the balanced factor (the slack stays: it is the
/// rounding of filters and resolves, not a count; so do the limits of
/// derived levels, which calibrate does not score).
pub fn proposal(
    current: &crate::gate::compare::envelope::EnvelopeParams,
    m: &FixtureMargins,
    device: &str,
) -> crate::gate::compare::envelope::EnvelopeParams {
    let s = m.balanced_scale;
    let mut p = current.clone();
    p.max_failing_pixels = ((current.max_failing_pixels as f64) * s).round() as u64;
    p.max_excess = ((f64::from(current.max_excess) * s).round()).clamp(1.0, 255.0) as u8;
    p.max_shifted_fraction = ((current.max_shifted_fraction * s).min(1.0) * 1e4).round() / 1e4;
    // min_intermediate_fraction and max_clear_edge_fraction judge derived
    // levels only, which calibrate does not score (they have no picture):
    // what it measured says nothing about them, so they stay as they are.
    p.source = Some(format!(
        "vkgate calibrate on {device}: worst legal score {:.3}, weakest fault {:.3} ({}), balanced at {:.2}x the calibrated limits",
        m.worst_legal, m.weakest_fault, m.weakest_kind, s
    ));
    p
}

/// A margin as `2.50x`, or `unbounded`.
pub(crate) fn ratio(x: Option<f64>) -> String {
    x.map_or("unbounded".into(), |v| format!("{v:.2}x"))
}

/// `calibration.md`.
pub fn summary(cal: &Calibration) -> String {
    let records = &cal.records;
    let mut out = format!("# Calibration on {}\n\n", cal.device);
    let _ = writeln!(
        out,
        "| method | legal pictures | false alarms | worst legal score | visible faults | caught | weakest fault score | invisible | ROC AUC |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for m in method_summaries(records) {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {} | {} | {:.3} | {} | {:.3} |",
            m.method,
            m.legal,
            m.false_alarms,
            m.worst_legal,
            m.visible_faults,
            m.caught,
            m.weakest_fault,
            m.invisible,
            m.auc
        );
    }
    let _ = writeln!(
        out,
        "\nScores: envelope = the largest of its counts over their limits (above 1 fails); threshold = failing pixels (limit 16); exact = differing pixels; ssim = 1 - SSIM (limit 0.01); flip = mean FLIP (limit 0.01). A margin is limit / score for a legal picture and score / limit for a fault; 2x on both sides is the goal."
    );
    let _ = writeln!(out, "\n## Envelope margins per fixture\n");
    let _ = writeln!(
        out,
        "| fixture | worst legal score | legal margin | weakest fault | fault margin | balanced scale | balanced margin |"
    );
    let _ = writeln!(out, "|---|---:|---:|---|---:|---:|---:|");
    let margins = fixture_margins(records);
    for m in &margins {
        let _ = writeln!(
            out,
            "| {} | {:.3} | {} | {} {:.3} | {:.2}x | {:.2} | {} |",
            m.fixture,
            m.worst_legal,
            ratio(m.legal_margin),
            m.weakest_kind,
            m.weakest_fault,
            m.fault_margin,
            m.balanced_scale,
            ratio(m.balanced_margin)
        );
    }
    let gaps = inseparable(records);
    let _ = writeln!(out, "\n## Not separable at 2x margins\n");
    if gaps.is_empty() {
        let _ = writeln!(out, "None: every visible fault kind scores at least 4x the worst legal picture of its fixture.");
    }
    for g in &gaps {
        let _ = writeln!(out, "- {} in {}: {}", g.fault, g.fixture, g.reason);
    }
    let _ = writeln!(out, "\n## Proposed tolerances\n");
    let _ = writeln!(
        out,
        "Per fixture, the calibrated envelope with every count limit scaled to balance the two margins (paste into the fixture's `compare`; `source` says where it came from):\n"
    );
    for m in &margins {
        if let Some(current) = cal.tolerances.get(&m.fixture) {
            let p = proposal(current, m, &cal.device);
            let toml = toml::to_string(&p).unwrap_or_default();
            let inline = toml.lines().collect::<Vec<_>>().join(", ");
            let _ = writeln!(
                out,
                "- `{}`: `compare = {{ method = \"envelope\", {inline} }}`",
                m.fixture
            );
        }
    }
    let known: Vec<&Record> = records
        .iter()
        .filter(|r| r.kind == "known-fail" && r.method == "envelope")
        .collect();
    if !known.is_empty() {
        let _ = writeln!(
            out,
            "\nKnown failures of this device (its `fails.csv`), not counted as legal pictures: {}.",
            known
                .iter()
                .map(|r| format!(
                    "{} ({}, score {:.3})",
                    r.case,
                    if r.detected { "fails" } else { "PASSES" },
                    r.score
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    let mut invisible: Vec<String> = records
        .iter()
        .filter(|r| r.invisible && r.method == "envelope")
        .map(|r| {
            let msaa = r
                .case
                .split('/')
                .find(|p| p.starts_with("msaa-"))
                .unwrap_or("");
            format!("{} in {} {msaa}", r.variation, r.fixture)
        })
        .collect();
    invisible.sort();
    invisible.dedup();
    if !invisible.is_empty() {
        let _ = writeln!(
            out,
            "\nInvisible in this fixture (the fault changes no pixel of its picture): {}.",
            invisible.join("; ")
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(kind: &str, variation: &str, score: f64, invisible: bool) -> Record {
        Record {
            case: format!("f/{variation}"),
            fixture: "f".into(),
            kind: kind.into(),
            variation: variation.into(),
            method: "envelope".into(),
            detected: score > 1.0,
            score,
            limit: 1.0,
            margin: super::super::margin(kind, score, 1.0, invisible),
            invisible,
        }
    }

    #[test]
    fn a_perfect_separation_has_auc_one_and_balanced_margins() {
        let r = vec![
            rec("legal", "a", 0.25, false),
            rec("legal", "b", 0.5, false),
            rec("fault", "x", 4.0, false),
            rec("fault", "y", 8.0, false),
            rec("fault", "z", 0.0, true),
        ];
        let c = roc(&r, "envelope");
        assert_eq!(c.first(), Some(&(0.0, 0.0)));
        assert_eq!(c.last(), Some(&(1.0, 1.0)));
        assert!((auc(&c) - 1.0).abs() < 1e-12, "{c:?}");
        let m = &fixture_margins(&r)[0];
        assert_eq!(m.legal_margin, Some(2.0));
        assert_eq!(m.fault_margin, 4.0);
        assert_eq!(m.weakest_kind, "x");
        // sqrt(0.5 * 4) = sqrt(2): both margins become 2.83x.
        assert!((m.balanced_scale - 2f64.sqrt()).abs() < 1e-12);
        assert!((m.balanced_margin.unwrap() - 8f64.sqrt()).abs() < 1e-12);
        assert!(inseparable(&r).is_empty());
        assert!(defects(&r).is_empty());
    }

    #[test]
    fn overlapping_scores_are_reported_not_separable() {
        let r = vec![
            rec("legal", "a", 1.5, false),
            rec("fault", "x", 1.2, false),
            rec("fault", "y", 3.0, false),
            rec("fault", "w", 20.0, false),
        ];
        let gaps = inseparable(&r);
        assert_eq!(gaps.len(), 2, "{gaps:?}");
        assert!(gaps[0].fault == "x" && gaps[0].reason.starts_with("not separable"));
        assert!(gaps[1].fault == "y" && gaps[1].reason.contains("2.00x apart"));
        assert!(auc(&roc(&r, "envelope")) < 1.0);
        // The legal picture failed (1.5 > 1), and x slipped... no: 1.2 > 1
        // fails too; only the legal one is a defect.
        assert_eq!(defects(&r).len(), 1);
    }

    #[test]
    fn margins_are_unbounded_where_nothing_differs() {
        assert_eq!(super::super::margin("legal", 0.0, 1.0, false), None);
        assert_eq!(super::super::margin("fault", 3.0, 0.0, false), None);
        assert_eq!(super::super::margin("fault", 3.0, 1.0, true), None);
        assert_eq!(super::super::margin("fault", 3.0, 1.5, false), Some(2.0));
    }

    #[test]
    fn a_calibration_file_that_does_not_parse_names_the_file() {
        let dir = std::env::temp_dir().join(format!("vkgate-cal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("calibration.json");
        std::fs::write(&p, "{\"device\": 3}").unwrap();
        let e = load(&p).unwrap_err().to_string();
        assert!(e.starts_with(&p.display().to_string()), "{e}");
        assert!(e.contains("not a calibration file"), "{e}");
    }
}
