//! What changed between a run and its base runs, case by case, as piglit's
//! summary and deqp-runner's baseline say it: cases that newly fail, cases
//! fixed, cases new to this run and cases it no longer has.
//!
//! "Fails" means the case's verdict fails the gate (a regression, an
//! unexpected pass, a flake under `--flaky-result=fail`). With several
//! bases, a case newly fails only when it passed in every base that ran it
//! (a case failing in one of them is an old failure), and is fixed only
//! when it failed in every base that ran it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use vkgate_schema::Verdict;
use vkgate_schema::{CaseResult, Results};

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
    /// References, envelopes and their sidecars whose bytes differ from a
    /// base run's (both headers record them): what a reviewer must look at
    /// beside the outcomes, since a changed envelope changes what passes.
    pub reference_changes: Vec<ReferenceChange>,
}

/// One file of the references that changed since a base run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReferenceChange {
    /// Relative to the references folder, as the headers record it.
    pub file: String,
    /// `changed`, `added` or `removed`.
    pub how: &'static str,
}

impl ReferenceChange {
    /// What the file is, in a reviewer's words: "the envelope (lower
    /// bound) of box/front/256x256 msaa-1".
    pub fn what(&self) -> String {
        let (folder, name) = self.file.rsplit_once('/').unwrap_or(("", &self.file));
        let (level, kind) = name.split_once('.').unwrap_or((name, ""));
        let (level, post) = match level.strip_suffix("-post") {
            Some(l) => (l, "post-processed "),
            None => (level, ""),
        };
        let what = match kind {
            "png" => "reference",
            "png.json" => "reference's provenance",
            "lo.png" => "envelope (lower bound)",
            "hi.png" => "envelope (upper bound)",
            "envelope.json" => "envelope's sidecar",
            "silhouette.png" => "envelope's silhouette",
            "background.png" => "envelope's background share",
            _ => return format!("`{}`", self.file),
        };
        format!("the {post}{what} of {folder} {level}")
    }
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
    d.reference_changes = reference_changes(run, bases);
    d
}

/// The reference files whose digest differs between the run and any base
/// that recorded them; a file added or removed counts only in a folder
/// both read (another selection reads other folders).
pub fn reference_changes(run: &Results, bases: &[Results]) -> Vec<ReferenceChange> {
    let folder = |f: &str| f.rsplit_once('/').map_or("", |(d, _)| d).to_owned();
    let now = &run.header.reference_files;
    let mut out = std::collections::BTreeMap::new();
    for b in bases
        .iter()
        .filter(|b| !b.header.reference_files.is_empty())
    {
        let then = &b.header.reference_files;
        let folders_now: std::collections::BTreeSet<String> =
            now.keys().map(|f| folder(f)).collect();
        let folders_then: std::collections::BTreeSet<String> =
            then.keys().map(|f| folder(f)).collect();
        for (file, digest) in now {
            match then.get(file) {
                Some(d) if d != digest => {
                    out.insert(file.clone(), "changed");
                }
                None if folders_then.contains(&folder(file)) => {
                    out.entry(file.clone()).or_insert("added");
                }
                _ => {}
            }
        }
        for file in then.keys() {
            if !now.contains_key(file) && folders_now.contains(&folder(file)) {
                out.entry(file.clone()).or_insert("removed");
            }
        }
    }
    out.into_iter()
        .map(|(file, how)| ReferenceChange { file, how })
        .collect()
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
    if !d.reference_changes.is_empty() {
        writeln!(out)?;
        writeln!(
            out,
            "References changed since the base runs ({}): what passes may have changed with them.",
            d.reference_changes.len()
        )?;
        writeln!(out)?;
        for c in d.reference_changes.iter().take(LISTED) {
            writeln!(out, "- {} {} (`{}`)", c.what(), c.how, c.file)?;
        }
        if d.reference_changes.len() > LISTED {
            writeln!(out, "- … and {} more", d.reference_changes.len() - LISTED)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::Outcome;
    use vkgate_schema::RunHeader;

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

    #[test]
    fn changed_references_and_envelopes_are_named_in_a_reviewers_words() {
        let files = |pairs: &[(&str, &str)]| {
            let mut r = run(&[with("a", P)]);
            r.header.reference_files = pairs
                .iter()
                .map(|(f, d)| (f.to_string(), d.to_string()))
                .collect();
            r
        };
        let base = files(&[
            ("box/front/256x256/msaa-1.png", "1"),
            ("box/front/256x256/msaa-1.lo.png", "2"),
            ("box/front/256x256/msaa-1.silhouette.png", "3"),
            ("mask/front/256x256/msaa-4.hi.png", "4"),
        ]);
        let new = files(&[
            ("box/front/256x256/msaa-1.png", "1"),
            ("box/front/256x256/msaa-1.lo.png", "2b"),
            ("box/front/256x256/msaa-4-post.envelope.json", "5"),
            ("cornell/front/256x256/msaa-1.png", "6"),
        ]);
        let d = diff(&new, &[base]);
        let got: Vec<(String, &str)> = d
            .reference_changes
            .iter()
            .map(|c| (c.what(), c.how))
            .collect();
        assert_eq!(
            got,
            [
                (
                    "the envelope (lower bound) of box/front/256x256 msaa-1".to_string(),
                    "changed"
                ),
                (
                    "the envelope's silhouette of box/front/256x256 msaa-1".to_string(),
                    "removed"
                ),
                (
                    "the post-processed envelope's sidecar of box/front/256x256 msaa-4".to_string(),
                    "added"
                ),
            ],
            "mask/ and cornell/ are folders only one run read"
        );
        assert!(
            !d.is_regression(),
            "a changed reference is shown, not failed"
        );
        let md = markdown(&d, 1);
        assert!(
            md.contains("- the envelope (lower bound) of box/front/256x256 msaa-1 changed (`box/front/256x256/msaa-1.lo.png`)"),
            "{md}"
        );
        // Runs that recorded no files (older ones) say nothing.
        assert!(diff(&new, &[run(&[with("a", P)])])
            .reference_changes
            .is_empty());
    }
}
