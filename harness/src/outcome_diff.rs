//! What changed between a run and its base runs, case by case, as piglit's
//! summary and deqp-runner's baseline say it: cases that newly fail, cases
//! fixed, cases new to this run and cases it no longer has.
//!
//! "Fails" means the case's verdict fails the gate (a regression, an
//! unexpected pass, a flake under `--flaky-result=fail`). With several
//! bases, a case newly fails only when it passed in every base that ran it
//! (a case failing in one of them is an old failure), and is fixed only
//! when it failed in every base that ran it.

use crate::outcome::Verdict;
use crate::results::schema::{CaseResult, Results};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One case whose outcome changed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Change {
    pub name: String,
    /// The base's outcome word (`pass`, `fail`, …) or verdict where it
    /// says more; `None` for a case new to this run.
    pub before: Option<String>,
    pub after: Option<String>,
}

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutcomeDiff {
    pub newly_failing: Vec<Change>,
    pub fixed: Vec<Change>,
    pub new_cases: Vec<Change>,
    pub removed_cases: Vec<Change>,
}

impl OutcomeDiff {
    /// The gate's reading: anything newly failing fails the comparison.
    pub fn is_regression(&self) -> bool {
        !self.newly_failing.is_empty()
    }
}

fn fails(c: &CaseResult, flaky_is_failure: bool) -> bool {
    c.verdict.is_regression(flaky_is_failure)
}

/// `fail`, `crash (regression)`, `skip`: what a person reads in a list.
fn describe(c: &CaseResult) -> String {
    match c.verdict {
        Verdict::Pass | Verdict::Skip | Verdict::Regression => c.outcome.name().to_string(),
        v => format!("{} ({})", c.outcome.name(), v.name()),
    }
}

pub fn diff(run: &Results, bases: &[Results]) -> OutcomeDiff {
    let flaky = run.header.flaky_is_failure;
    let mut in_bases: BTreeMap<&str, Vec<&CaseResult>> = BTreeMap::new();
    for b in bases {
        for c in &b.cases {
            in_bases.entry(c.name.as_str()).or_default().push(c);
        }
    }
    let mut d = OutcomeDiff::default();
    let mut seen = std::collections::BTreeSet::new();
    let mut cases: Vec<&CaseResult> = run.cases.iter().collect();
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    for c in cases {
        seen.insert(c.name.as_str());
        let Some(before) = in_bases.get(c.name.as_str()) else {
            d.new_cases.push(Change {
                name: c.name.clone(),
                before: None,
                after: Some(describe(c)),
            });
            continue;
        };
        // Skips say nothing about passing or failing.
        let judged: Vec<&&CaseResult> = before
            .iter()
            .filter(|b| b.verdict != Verdict::Skip)
            .collect();
        if judged.is_empty() || c.verdict == Verdict::Skip {
            continue;
        }
        let change = |b: &CaseResult| Change {
            name: c.name.clone(),
            before: Some(describe(b)),
            after: Some(describe(c)),
        };
        let now = fails(c, flaky);
        if now && judged.iter().all(|b| !fails(b, flaky)) {
            d.newly_failing.push(change(judged[0]));
        } else if !now && judged.iter().all(|b| fails(b, flaky)) {
            d.fixed.push(change(judged[0]));
        }
    }
    for (name, before) in in_bases {
        if !seen.contains(name) {
            d.removed_cases.push(Change {
                name: name.to_string(),
                before: Some(describe(before[0])),
                after: None,
            });
        }
    }
    d
}

/// Most cases listed per kind; the rest are counted.
const LISTED: usize = 50;

/// The `## Outcomes against base runs` section of the summary and of
/// `report NEW BASE`'s output.
pub fn markdown(d: &OutcomeDiff, bases: usize) -> String {
    let mut out = String::new();
    let _ = write_markdown(&mut out, d, bases);
    out
}

fn write_markdown(out: &mut String, d: &OutcomeDiff, bases: usize) -> std::fmt::Result {
    writeln!(out, "## Outcomes against base runs")?;
    writeln!(out)?;
    writeln!(
        out,
        "{} against {bases} base run{}: {} newly failing, {} fixed, {} new, {} removed.",
        if d.is_regression() {
            "**NEW FAILURES**"
        } else {
            "**OK**"
        },
        if bases == 1 { "" } else { "s" },
        d.newly_failing.len(),
        d.fixed.len(),
        d.new_cases.len(),
        d.removed_cases.len()
    )?;
    for (title, list) in [
        ("Newly failing", &d.newly_failing),
        ("Fixed", &d.fixed),
        ("New cases", &d.new_cases),
        ("Removed cases", &d.removed_cases),
    ] {
        if list.is_empty() {
            continue;
        }
        writeln!(out)?;
        writeln!(out, "{title} ({}):", list.len())?;
        writeln!(out)?;
        for c in list.iter().take(LISTED) {
            writeln!(
                out,
                "- `{}`: {} → {}",
                c.name,
                c.before.as_deref().unwrap_or("(absent)"),
                c.after.as_deref().unwrap_or("(absent)")
            )?;
        }
        if list.len() > LISTED {
            writeln!(out, "- … and {} more", list.len() - LISTED)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcome::Outcome;
    use crate::results::schema::RunHeader;

    fn run(cases: &[(&str, Outcome, Verdict)]) -> Results {
        Results::new(
            RunHeader::new(),
            cases
                .iter()
                .map(|(n, o, v)| CaseResult::new(*n, *o, *v))
                .collect(),
            1.0,
        )
    }

    const P: (Outcome, Verdict) = (Outcome::Pass, Verdict::Pass);
    const F: (Outcome, Verdict) = (Outcome::Fail, Verdict::Regression);
    const X: (Outcome, Verdict) = (Outcome::Fail, Verdict::ExpectedFail);
    const S: (Outcome, Verdict) = (Outcome::Skip, Verdict::Skip);

    fn with(name: &str, s: (Outcome, Verdict)) -> (&str, Outcome, Verdict) {
        (name, s.0, s.1)
    }

    #[test]
    fn newly_failing_fixed_new_and_removed() {
        let base = run(&[
            with("a", P),
            with("b", F),
            with("c", P),
            with("gone", P),
            with("skipped", S),
            with("known", X),
        ]);
        let new = run(&[
            with("a", F),
            with("b", P),
            with("c", P),
            with("fresh", F),
            with("skipped", F),
            with("known", X),
        ]);
        let d = diff(&new, &[base]);
        let names = |l: &[Change]| l.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(&d.newly_failing), ["a"]);
        assert_eq!(names(&d.fixed), ["b"]);
        assert_eq!(names(&d.new_cases), ["fresh"]);
        assert_eq!(names(&d.removed_cases), ["gone"]);
        assert!(d.is_regression());
        let md = markdown(&d, 1);
        assert!(md.contains(
            "**NEW FAILURES** against 1 base run: 1 newly failing, 1 fixed, 1 new, 1 removed."
        ));
        assert!(md.contains("- `a`: pass → fail"));
        assert!(md.contains("- `gone`: pass → (absent)"));
    }

    #[test]
    fn a_case_failing_in_one_base_is_an_old_failure() {
        let b1 = run(&[with("a", P)]);
        let b2 = run(&[with("a", F)]);
        let new = run(&[with("a", F)]);
        let d = diff(&new, &[b1, b2]);
        assert!(d.newly_failing.is_empty() && d.fixed.is_empty());
        assert!(!d.is_regression());
    }
}
