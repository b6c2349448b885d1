//! `failures.csv`: `case,outcome` lines, ready to paste into
//! `ci/expectations/<device>/fails.csv` (deqp-runner's format).
//!
//! Every case whose outcome is fail, crash or timeout, sorted by name —
//! except flakes: a flake in `fails.csv` would turn into an unexpected pass
//! the next time it passes, so flakes are listed as comments for
//! `flakes.txt` instead.

use std::fmt::Write;
use vkgate_schema::Results;
use vkgate_schema::Verdict;

/// How the message of a case that hit an internal error of vkgate starts.
pub const INTERNAL_ERROR: &str = "internal error";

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
    let mut internal: Vec<&str> = Vec::new();
    for c in &results.cases {
        if !c.outcome.is_failure() {
            continue;
        }
        if c.message.starts_with(INTERNAL_ERROR) {
            // vkgate's own bug, not the driver's: never an expectation.
            internal.push(c.name.as_str());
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
    for name in &internal {
        let _ = writeln!(
            out,
            "# {name}: an internal error of vkgate, not the driver's; report it, do not list it"
        );
    }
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

#[cfg(test)]
mod internal_tests {
    use super::*;
    use vkgate_schema::Outcome;
    use vkgate_schema::{CaseResult, RunHeader};

    #[test]
    fn an_internal_error_is_never_suggested_for_fails_csv() {
        let mut internal = CaseResult::new(
            "a/v/1x1/threads-1/msaa-1/pass-tiled",
            Outcome::Crash,
            Verdict::Regression,
        );
        internal.message = format!("{INTERNAL_ERROR}: a recording thread panicked");
        let crash = CaseResult::new(
            "b/v/1x1/threads-1/msaa-1/pass-tiled",
            Outcome::Crash,
            Verdict::Regression,
        );
        let csv = render(&Results::new(
            RunHeader::default(),
            vec![internal, crash],
            1.0,
        ));
        let lines: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(
            lines,
            ["b/v/1x1/threads-1/msaa-1/pass-tiled,crash"],
            "{csv}"
        );
        assert!(csv.contains("# a/v/1x1/threads-1/msaa-1/pass-tiled: an internal error"));
    }
}
