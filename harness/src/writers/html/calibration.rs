//! The calibration section of a report (`vkgate report --calibration
//! FILE`), and `calibration.html`, the page `vkgate calibrate` writes: per
//! method the false alarms, the faults caught, the ROC curve and the score
//! distributions of legal pictures against faults; per fault kind the
//! detections; per fixture the envelope's margins, the pairs it cannot
//! separate, and the tolerance that would balance its margins.

use super::charts::{line_chart, strips, Line, Strip};
use super::{esc, CSS};
use crate::measure::calibrate::analysis::{self, ratio, Calibration};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A whole page around [`section`].
pub fn page(cal: &Calibration) -> String {
    format!(
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\" />\n<title>vkgate calibration</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>vkgate calibration</h1>\n{}</body>\n</html>\n",
        section(cal)
    )
}

/// The section, an `<h2 id="calibration">` and what follows it.
pub fn section(cal: &Calibration) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_section(&mut out, cal);
    out
}

fn write_section(out: &mut String, cal: &Calibration) -> std::fmt::Result {
    let records = &cal.records;
    writeln!(out, "<h2 id=\"calibration\">Calibration</h2>")?;
    writeln!(
        out,
        "<p>On {} (vkgate {}): every canonical case rendered as the run draws it, under held-out legal variations (on the blessing device) and under every picture fault of the catalogue, scored by every method. A margin is limit / score for a legal picture and score / limit for a fault: 2x on both sides is the goal.</p>",
        esc(&cal.device),
        esc(&cal.vkgate_commit)
    )?;
    let summaries = analysis::method_summaries(records);
    writeln!(out, "<table><tr><th>method</th><th>legal pictures</th><th>false alarms</th><th>worst legal score</th><th>visible faults</th><th>caught</th><th>weakest fault score</th><th>invisible</th><th>ROC AUC</th></tr>")?;
    for m in &summaries {
        let alarm = if m.false_alarms > 0 {
            " class=\"n bad\""
        } else {
            " class=\"n\""
        };
        let missed = if m.caught < m.visible_faults {
            " class=\"n bad\""
        } else {
            " class=\"n\""
        };
        writeln!(
            out,
            "<tr><td>{}</td><td class=\"n\">{}</td><td{alarm}>{}</td><td class=\"n\">{:.3}</td><td class=\"n\">{}</td><td{missed}>{}</td><td class=\"n\">{:.3}</td><td class=\"n\">{}</td><td class=\"n\">{:.3}</td></tr>",
            esc(&m.method), m.legal, m.false_alarms, m.worst_legal, m.visible_faults, m.caught, m.weakest_fault, m.invisible, m.auc
        )?;
    }
    writeln!(out, "</table>")?;
    let lines: Vec<Line> = summaries
        .iter()
        .map(|m| Line {
            label: format!("{} (AUC {:.3})", m.method, m.auc),
            points: analysis::roc(records, &m.method),
        })
        .filter(|l| !l.points.is_empty())
        .collect();
    writeln!(
        out,
        "{}",
        line_chart(
            "ROC: each method's tolerance swept over every score",
            "false-alarm rate (legal pictures failed)",
            "detection rate (visible faults failed)",
            &lines,
            None
        )
    )?;
    let rows: Vec<Strip> = summaries
        .iter()
        .filter_map(|m| {
            let limit = records.iter().find(|r| r.method == m.method)?.limit;
            (limit > 0.0).then(|| Strip {
                label: m.method.clone(),
                legal: records
                    .iter()
                    .filter(|r| r.method == m.method && r.kind == "legal")
                    .map(|r| r.score / limit)
                    .collect(),
                faults: records
                    .iter()
                    .filter(|r| r.method == m.method && r.kind == "fault" && !r.invisible)
                    .map(|r| r.score / limit)
                    .collect(),
            })
        })
        .collect();
    writeln!(
        out,
        "{}",
        strips(
            "Scores of legal pictures (green) against faults (red)",
            &rows
        )
    )?;
    writeln!(
        out,
        "<p class=\"muted\">The exact method has no limit above 0 and no row here.</p>"
    )?;

    // Detection per fault kind and method.
    let methods: Vec<String> = summaries.iter().map(|m| m.method.clone()).collect();
    let mut kinds: BTreeMap<&str, BTreeMap<&str, (usize, usize)>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.kind == "fault" && !r.invisible) {
        let e = kinds
            .entry(r.variation.as_str())
            .or_default()
            .entry(r.method.as_str())
            .or_default();
        e.1 += 1;
        if r.detected {
            e.0 += 1;
        }
    }
    writeln!(out, "<h3>Detection per fault kind</h3>")?;
    write!(out, "<table><tr><th>fault</th>")?;
    for m in &methods {
        write!(out, "<th>{}</th>", esc(m))?;
    }
    writeln!(out, "</tr>")?;
    for (kind, per) in &kinds {
        write!(out, "<tr><td>{}</td>", esc(kind))?;
        for m in &methods {
            let (d, n) = per.get(m.as_str()).copied().unwrap_or((0, 0));
            let class = if d < n { "n bad" } else { "n" };
            write!(out, "<td class=\"{class}\">{d}/{n}</td>")?;
        }
        writeln!(out, "</tr>")?;
    }
    writeln!(out, "</table>")?;

    writeln!(out, "<h3>Envelope margins per fixture</h3>")?;
    writeln!(out, "<table><tr><th>fixture</th><th>worst legal score</th><th>legal margin</th><th>weakest fault</th><th>fault margin</th><th>balanced margin</th><th>proposed tolerance</th></tr>")?;
    for m in analysis::fixture_margins(records) {
        let short = |x: Option<f64>| x.is_some_and(|v| v < 2.0);
        let proposed = cal
            .tolerances
            .get(&m.fixture)
            .map(|t| analysis::proposal(t, &m, &cal.device))
            .map(|p| {
                format!(
                    "slack {}, max_failing_pixels {}, max_excess {}, max_shifted_fraction {:.4}, min_intermediate_fraction {:.2}, max_clear_edge_fraction {:.2}",
                    p.slack, p.max_failing_pixels, p.max_excess, p.max_shifted_fraction, p.min_intermediate_fraction, p.max_clear_edge_fraction
                )
            })
            .unwrap_or_default();
        writeln!(
            out,
            "<tr><td>{}</td><td class=\"n\">{:.3}</td><td class=\"n{}\">{}</td><td>{} {:.3}</td><td class=\"n{}\">{:.2}x</td><td class=\"n\">{}</td><td><code>{}</code></td></tr>",
            esc(&m.fixture),
            m.worst_legal,
            if short(m.legal_margin) { " bad" } else { "" },
            ratio(m.legal_margin),
            esc(&m.weakest_kind),
            m.weakest_fault,
            if m.fault_margin < 2.0 { " bad" } else { "" },
            m.fault_margin,
            ratio(m.balanced_margin),
            esc(&proposed)
        )?;
    }
    writeln!(out, "</table>")?;
    let gaps = analysis::inseparable(records);
    writeln!(out, "<h3>Not separable at 2x margins</h3>")?;
    if gaps.is_empty() {
        writeln!(out, "<p class=\"good\">None: every visible fault kind scores at least 4x the worst legal picture of its fixture.</p>")?;
    } else {
        writeln!(out, "<ul>")?;
        for g in gaps {
            writeln!(
                out,
                "<li>{} in {}: {}</li>",
                esc(&g.fault),
                esc(&g.fixture),
                esc(&g.reason)
            )?;
        }
        writeln!(out, "</ul>")?;
    }
    Ok(())
}
