//! Writes report.html and, with base runs, the timing comparison that
//! `vkgate report DIR BASE…` prints and appends to summary.md.

use crate::report::{self, CompareOptions, ReportOptions};
use crate::results::{self, schema::Results};
use std::path::Path;

/// Writes `DIR/report.html`; with bases, compares timings. Returns 1 when a
/// timing regressed beyond its margin, or an error (exit 2) when the runs'
/// headers differ and mismatches are not allowed.
pub fn write_report(
    dir: &Path,
    run: &Results,
    bases: &[Results],
    allow_mismatch: bool,
) -> Result<i32, String> {
    let compare = CompareOptions {
        allow_mismatch,
        ..CompareOptions::default()
    };
    let mut code = crate::exit::SUCCESS;
    if !bases.is_empty() {
        let cmp = report::compare_with_bases(run, bases, &compare).map_err(|e| e.to_string())?;
        let md = report::comparison_markdown(&cmp);
        println!("{md}");
        let summary = dir.join(results::SUMMARY_FILE);
        let mut text = std::fs::read_to_string(&summary).unwrap_or_default();
        text.push('\n');
        text.push_str(&md);
        results::write_atomic(&summary, text.as_bytes()).map_err(|e| e.to_string())?;
        if cmp.is_regression() {
            code = crate::exit::REGRESSION;
        }
    }
    let opts = ReportOptions {
        compare,
        ..ReportOptions::default()
    };
    let html = report::render_html(run, bases, &opts);
    results::write_atomic(&dir.join("report.html"), html.as_bytes()).map_err(|e| e.to_string())?;
    Ok(code)
}
