//! `failures.csv`: `case,outcome` lines, ready to paste into
//! `ci/expectations/<device>/fails.csv` (deqp-runner's format).
//!
//! Every case whose outcome is fail, crash or timeout, sorted by name —
//! except flakes: a flake in `fails.csv` would turn into an unexpected pass
//! the next time it passes, so flakes are listed as comments for
//! `flakes.txt` instead.

use super::schema::Results;
use crate::outcome::Verdict;
use std::fmt::Write;

/// Renders `failures.csv`.
pub fn render(results: &Results) -> String {
    let h = &results.header;
    let device = if h.device.driver.is_empty() {
        "unknown-device"
    } else {
        h.device.driver.as_str()
    };
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "# vkgate failures on {}, run started {}; paste into ci/expectations/{device}/fails.csv",
        h.device.describe(),
        h.started_at
    );
    let mut failed: Vec<(&str, &str)> = Vec::new();
    let mut flaky: Vec<(&str, &str)> = Vec::new();
    for c in &results.cases {
        if !c.outcome.is_failure() {
            continue;
        }
        let target = match c.verdict {
            Verdict::Flake | Verdict::KnownFlake => &mut flaky,
            _ => &mut failed,
        };
        target.push((c.name.as_str(), c.outcome.name()));
    }
    failed.sort_unstable();
    flaky.sort_unstable();
    for (name, outcome) in failed {
        let _ = writeln!(out, "{name},{outcome}");
    }
    if !flaky.is_empty() {
        let _ = writeln!(out, "# flaky, for flakes.txt rather than here:");
        for (name, outcome) in flaky {
            let _ = writeln!(out, "# {name},{outcome}");
        }
    }
    out
}
