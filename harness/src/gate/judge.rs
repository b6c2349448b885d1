//! The one place a case gets its outcome and verdict.
//!
//! A worker (or the parent, when a worker dies or hangs) produces an
//! [`Attempt`]: what happened, with no verdict. The checks that need every
//! case (equivalence groups, timing bounds) produce [`Findings`]. The
//! device's expectations say what is [`Expected`]. [`judge`] is a pure
//! function of the three, as deqp-runner's `RunnerStatus::with_baseline` is
//! of a raw status and a baseline: `run` (once when a case finishes, again
//! after the checks), `merge`, and `cargo test`'s suite all call it, and
//! nothing else writes a verdict.

use serde::{Deserialize, Serialize};
use vkgate_schema::{CaseImages, CaseKey, CaseResult, Equivalence};
use vkgate_schema::{Outcome, Verdict};

/// One run of a case: the worker's answer, or the parent's word that the
/// worker died, hung or could not start. It holds no verdict.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Attempt(CaseResult);

impl Attempt {
    /// An attempt of `name` that ended as `outcome`, with nothing else
    /// known yet (the worker fills the rest in).
    pub fn new(name: &str, outcome: Outcome) -> Attempt {
        // The verdict field is never read before `judge` writes it.
        Attempt(CaseResult::new(name, outcome, Verdict::Regression))
    }

    /// An attempt that ended without a picture: a crash, a timeout, a
    /// skip, a worker that could not start; `message` says why.
    pub fn ended(name: &str, outcome: Outcome, message: String) -> Attempt {
        let mut a = Attempt::new(name, outcome);
        a.0.message = message;
        a
    }

    pub fn outcome(&self) -> Outcome {
        self.0.outcome
    }

    pub fn name(&self) -> &str {
        &self.0.name
    }

    /// What the attempt recorded, to be filled in (the worker) or read
    /// (the checks). Its verdict means nothing until judged.
    pub fn data(&self) -> &CaseResult {
        &self.0
    }

    pub fn data_mut(&mut self) -> &mut CaseResult {
        &mut self.0
    }
}

/// A case's attempts: the first with everything it recorded, then the
/// reruns' outcomes, and the time they took together.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempts {
    pub first: Attempt,
    pub reruns: Vec<Outcome>,
    pub duration_ms: f64,
    pub key: Option<CaseKey>,
}

impl Attempts {
    pub fn one(first: Attempt) -> Attempts {
        let duration_ms = first.0.duration_ms;
        let key = first.0.key.clone();
        Attempts {
            first,
            reruns: vec![],
            duration_ms,
            key,
        }
    }

    /// The attempts a judged result recorded (a shard's, for `merge`):
    /// its data as the first attempt, its outcomes after the first as the
    /// reruns, and what it was judged against as [`Expected::recorded`].
    pub fn recorded(c: &CaseResult) -> (Attempts, Expected) {
        let mut first = c.clone();
        if let Some(&o) = c.attempts.first() {
            first.outcome = o;
        }
        if let Some(stem) = strip_rerun_note(&first.message) {
            first.message = stem.to_owned();
        }
        let attempts = Attempts {
            first: Attempt(first),
            reruns: c.attempts.iter().skip(1).copied().collect(),
            duration_ms: c.duration_ms,
            key: c.key.clone(),
        };
        (attempts, Expected::recorded(c))
    }

    /// Every attempt's outcome, the first first.
    pub fn outcomes(&self) -> Vec<Outcome> {
        std::iter::once(self.first.outcome())
            .chain(self.reruns.iter().copied())
            .collect()
    }
}

/// `message` without the ` (attempt N passed)` that [`judge`] appends.
fn strip_rerun_note(message: &str) -> Option<&str> {
    let rest = message.strip_suffix(" passed)")?;
    let (stem, n) = rest.rsplit_once(" (attempt ")?;
    n.parse::<u32>().ok().map(|_| stem)
}

/// What the device's expectations say of one case.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Expected {
    /// Listed in `skips.txt`.
    pub skipped: bool,
    /// Listed in `flakes.txt`.
    pub known_flake: bool,
    /// The outcome `fails.csv` expects.
    pub failure: Option<Outcome>,
}

impl Expected {
    /// What a judged result was judged against, as far as it recorded it:
    /// a skip or a known flake by its verdict, the expected failure as
    /// recorded. Judging its attempts against this gives its verdict again.
    pub fn recorded(c: &CaseResult) -> Expected {
        Expected {
            skipped: c.verdict == Verdict::Skip,
            known_flake: c.verdict == Verdict::KnownFlake,
            failure: c.expected,
        }
    }
}

/// What the checks that need every case found against one case. What they
/// observed is kept whatever the verdict (the equivalence record, notes,
/// the artifacts of a mismatch); a failure fails a case that passed on its
/// own, and leaves a case that failed for its own reason as it was.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Findings {
    pub equivalence: Option<Equivalence>,
    pub notes: Vec<String>,
    /// Why the case fails a check (`equivalence: …`, `timing: …`), first
    /// found first.
    pub failures: Vec<String>,
    /// The pictures written for a failure found here (actual, reference,
    /// difference), replacing the attempt's.
    pub images: Option<CaseImages>,
}

/// The verdict of a case's attempts against what is expected of it:
/// deqp-runner's two layers. Skips win, then known flakes; a failure that
/// a rerun did not reproduce is a flake; otherwise the first attempt is
/// judged against `fails.csv`.
pub fn verdict_of(attempts: &[Outcome], expected: &Expected) -> Verdict {
    let Some(&first) = attempts.first() else {
        return Verdict::Skip;
    };
    if expected.skipped || attempts.contains(&Outcome::Skip) {
        return Verdict::Skip;
    }
    if expected.known_flake {
        return Verdict::KnownFlake;
    }
    let passed = attempts.contains(&Outcome::Pass);
    let failed = attempts.iter().any(|o| o.is_failure());
    if passed && failed {
        return Verdict::Flake;
    }
    match (expected.failure, first) {
        (Some(_), Outcome::Pass) => Verdict::UnexpectedPass,
        (Some(e), o) if e == o => Verdict::ExpectedFail,
        (Some(_), _) => Verdict::Regression,
        (None, Outcome::Pass) => Verdict::Pass,
        (None, _) => Verdict::Regression,
    }
}

/// A case's result: its attempts, what the run's checks found, and what is
/// expected of it. The only function that writes a verdict.
pub fn judge(attempts: &Attempts, findings: &Findings, expected: &Expected) -> CaseResult {
    let mut r = attempts.first.0.clone();
    let mut outcomes = attempts.outcomes();
    if let Some(i) = attempts.reruns.iter().position(|o| *o == Outcome::Pass) {
        if r.outcome.is_failure() {
            r.message = format!("{} (attempt {} passed)", r.message, i + 2);
        }
    }
    if findings.equivalence.is_some() {
        r.equivalence = findings.equivalence.clone();
    }
    r.notes.extend(findings.notes.iter().cloned());
    // A check fails only a case that passed every attempt: a failure of
    // its own is the better reason.
    if let Some(why) = findings.failures.first() {
        if outcomes.iter().all(|o| *o == Outcome::Pass) {
            r.outcome = Outcome::Fail;
            outcomes = vec![Outcome::Fail];
            r.message = why.clone();
            if let Some(images) = &findings.images {
                r.images = images.clone();
            }
        }
    }
    r.verdict = verdict_of(&outcomes, expected);
    r.expected = expected.failure;
    r.attempts = outcomes;
    r.duration_ms = attempts.duration_ms;
    if attempts.key.is_some() {
        r.key = attempts.key.clone();
    }
    r
}

/// What a comparison with base runs found that fails it (`vkgate report
/// NEW BASE…`): the cases that newly fail, and each timing that regressed
/// beyond noise and the margin, as `case: metric base → run ms`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AgainstBases {
    pub bases: usize,
    pub newly_failing: Vec<String>,
    pub timing_regressions: Vec<TimingRegression>,
}

/// One timing that regressed against the base runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TimingRegression {
    pub case: String,
    /// What moved and by how much: `gpu 7.36 → 9.10 ms (1.24x [1.20, 1.28])`.
    pub what: String,
}

/// A run's verdict as a whole, from its judged cases and, for a report
/// against base runs, what that comparison found. The exit status, the
/// summary's title, report.html's banner and junit.xml all read this one
/// value, so they cannot disagree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunVerdict {
    /// The run was cut short: the cases that did not run passed nothing.
    pub incomplete: Option<String>,
    /// Why its cases fail it, each a phrase: `2 regressions`, `1 flake`;
    /// empty when none does.
    pub failing: Vec<String>,
    /// Why the comparison with base runs fails it: `1 case newly failing
    /// against 3 base runs`, `2 timings regressed against 3 base runs`.
    pub against: Vec<String>,
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl RunVerdict {
    /// The verdict, with flakes failing as the run's header says.
    pub fn of(results: &vkgate_schema::Results, against: Option<&AgainstBases>) -> RunVerdict {
        RunVerdict::of_with(results, results.header.flaky_is_failure, against)
    }

    /// The verdict, with flakes failing if `flaky` (`--flaky-result=fail`).
    pub fn of_with(
        results: &vkgate_schema::Results,
        flaky: bool,
        against: Option<&AgainstBases>,
    ) -> RunVerdict {
        let counts = results.counts();
        let mut failing = vec![];
        for (v, one, many) in [
            (Verdict::Regression, "regression", "regressions"),
            (
                Verdict::UnexpectedPass,
                "unexpected pass",
                "unexpected passes",
            ),
            (Verdict::Flake, "flake", "flakes"),
        ] {
            let n = counts.verdict(v);
            if n > 0 && v.is_regression(flaky) {
                failing.push(plural(n, one, many));
            }
        }
        let mut reasons = vec![];
        if let Some(a) = against {
            let bases = plural(a.bases, "base run", "base runs");
            if !a.newly_failing.is_empty() {
                reasons.push(format!(
                    "{} against {bases}",
                    plural(
                        a.newly_failing.len(),
                        "case newly failing",
                        "cases newly failing"
                    )
                ));
            }
            if !a.timing_regressions.is_empty() {
                reasons.push(format!(
                    "{} against {bases}",
                    plural(
                        a.timing_regressions.len(),
                        "timing regressed",
                        "timings regressed"
                    )
                ));
            }
        }
        let incomplete = results.partial.then(|| {
            let planned = results
                .header
                .planned_cases
                .map_or(String::new(), |n| format!(" of {n} planned"));
            format!("{}{planned}", plural(results.cases.len(), "case", "cases"))
        });
        RunVerdict {
            incomplete,
            failing,
            against: reasons,
        }
    }

    pub fn passed(&self) -> bool {
        self.incomplete.is_none() && self.failing.is_empty() && self.against.is_empty()
    }

    /// 0 when it passed, 1 otherwise (SPEC: a cut-short run passed nothing).
    pub fn exit_code(&self) -> i32 {
        if self.passed() {
            vkgate_schema::exit::SUCCESS
        } else {
            vkgate_schema::exit::REGRESSION
        }
    }

    /// `passed`, `failed: 2 regressions, …`, `incomplete: 7 cases of 12
    /// planned, …`: the summary's title and the banner's word after it.
    pub fn title(&self) -> String {
        let reasons = [&self.failing[..], &self.against[..]].concat().join(", ");
        match (&self.incomplete, reasons.is_empty()) {
            (Some(i), true) => format!("incomplete: {i}"),
            (Some(i), false) => format!("incomplete: {i}, {reasons}"),
            (None, true) => "passed".to_owned(),
            (None, false) => format!("failed: {reasons}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Outcome::{Crash, Fail, Pass, Skip, Timeout};

    fn attempts(first: Outcome, reruns: &[Outcome]) -> Attempts {
        let mut a = Attempts::one(Attempt::ended("c", first, format!("{first}ed")));
        a.reruns = reruns.to_vec();
        a
    }

    const NONE: Expected = Expected {
        skipped: false,
        known_flake: false,
        failure: None,
    };

    fn fails(o: Outcome) -> Expected {
        Expected {
            failure: Some(o),
            ..NONE
        }
    }

    fn failing(why: &str) -> Findings {
        Findings {
            failures: vec![why.to_owned()],
            ..Findings::default()
        }
    }

    /// (attempts, findings, expected) → (outcome, verdict, attempts
    /// recorded, message), as deqp-runner tests `with_baseline`.
    type Row<'a> = (
        Attempts,
        &'a Findings,
        Expected,
        Outcome,
        Verdict,
        Vec<Outcome>,
        &'a str,
    );

    #[test]
    fn verdict_table() {
        let skipped = Expected {
            skipped: true,
            ..NONE
        };
        let flaky = Expected {
            known_flake: true,
            ..NONE
        };
        let none = Findings::default();
        let eq = failing("equivalence: 3 pixels differ");
        let table: Vec<Row> = vec![
            (
                attempts(Pass, &[]),
                &none,
                NONE,
                Pass,
                Verdict::Pass,
                vec![Pass],
                "passed",
            ),
            (
                attempts(Fail, &[]),
                &none,
                NONE,
                Fail,
                Verdict::Regression,
                vec![Fail],
                "failed",
            ),
            (
                attempts(Fail, &[Fail]),
                &none,
                NONE,
                Fail,
                Verdict::Regression,
                vec![Fail, Fail],
                "failed",
            ),
            (
                attempts(Fail, &[Pass]),
                &none,
                NONE,
                Fail,
                Verdict::Flake,
                vec![Fail, Pass],
                "failed (attempt 2 passed)",
            ),
            (
                attempts(Crash, &[Crash, Pass]),
                &none,
                NONE,
                Crash,
                Verdict::Flake,
                vec![Crash, Crash, Pass],
                "crashed (attempt 3 passed)",
            ),
            (
                attempts(Fail, &[]),
                &none,
                fails(Fail),
                Fail,
                Verdict::ExpectedFail,
                vec![Fail],
                "failed",
            ),
            (
                attempts(Crash, &[]),
                &none,
                fails(Fail),
                Crash,
                Verdict::Regression,
                vec![Crash],
                "crashed",
            ),
            (
                attempts(Pass, &[]),
                &none,
                fails(Fail),
                Pass,
                Verdict::UnexpectedPass,
                vec![Pass],
                "passed",
            ),
            (
                attempts(Timeout, &[]),
                &none,
                fails(Timeout),
                Timeout,
                Verdict::ExpectedFail,
                vec![Timeout],
                "timeouted",
            ),
            (
                attempts(Skip, &[]),
                &none,
                NONE,
                Skip,
                Verdict::Skip,
                vec![Skip],
                "skiped",
            ),
            (
                attempts(Fail, &[]),
                &none,
                skipped,
                Fail,
                Verdict::Skip,
                vec![Fail],
                "failed",
            ),
            (
                attempts(Fail, &[]),
                &none,
                flaky,
                Fail,
                Verdict::KnownFlake,
                vec![Fail],
                "failed",
            ),
            // A check's failure fails a case that passed, and only such a case.
            (
                attempts(Pass, &[]),
                &eq,
                NONE,
                Fail,
                Verdict::Regression,
                vec![Fail],
                "equivalence: 3 pixels differ",
            ),
            (
                attempts(Pass, &[]),
                &eq,
                fails(Fail),
                Fail,
                Verdict::ExpectedFail,
                vec![Fail],
                "equivalence: 3 pixels differ",
            ),
            (
                attempts(Pass, &[]),
                &eq,
                flaky,
                Fail,
                Verdict::KnownFlake,
                vec![Fail],
                "equivalence: 3 pixels differ",
            ),
            (
                attempts(Crash, &[]),
                &eq,
                NONE,
                Crash,
                Verdict::Regression,
                vec![Crash],
                "crashed",
            ),
            (
                attempts(Fail, &[Pass]),
                &eq,
                NONE,
                Fail,
                Verdict::Flake,
                vec![Fail, Pass],
                "failed (attempt 2 passed)",
            ),
            (
                attempts(Skip, &[]),
                &eq,
                NONE,
                Skip,
                Verdict::Skip,
                vec![Skip],
                "skiped",
            ),
        ];
        for (i, (a, f, e, outcome, verdict, recorded, message)) in table.into_iter().enumerate() {
            let r = judge(&a, f, &e);
            assert_eq!(
                (r.outcome, r.verdict, &r.attempts, r.message.as_str()),
                (outcome, verdict, &recorded, message),
                "row {i}"
            );
            assert_eq!(r.expected, e.failure, "row {i}");
        }
    }

    #[test]
    fn findings_keep_their_observations_whatever_the_verdict() {
        let f = Findings {
            equivalence: Some(Equivalence::new("anchor", 3, false)),
            notes: vec!["timing bound within: …".into()],
            failures: vec!["equivalence: 3 pixels differ from anchor".into()],
            images: Some(CaseImages {
                actual: Some("artifacts/c/actual.png".into()),
                ..CaseImages::default()
            }),
        };
        let crashed = judge(&attempts(Crash, &[]), &f, &NONE);
        assert_eq!(crashed.equivalence, f.equivalence);
        assert_eq!(crashed.notes, f.notes);
        assert_eq!(
            crashed.images,
            CaseImages::default(),
            "its own failure's pictures"
        );
        let passed = judge(&attempts(Pass, &[]), &f, &NONE);
        assert_eq!(
            passed.images.actual.as_deref(),
            Some("artifacts/c/actual.png")
        );
    }

    /// A judged result judged again from what it recorded gives itself:
    /// `merge` re-judges every shard's case this way.
    #[test]
    fn a_recorded_result_judges_to_itself() {
        let rows = [
            (attempts(Fail, &[Pass]), NONE),
            (attempts(Fail, &[Fail]), fails(Fail)),
            (attempts(Pass, &[]), fails(Crash)),
            (
                attempts(Crash, &[]),
                Expected {
                    known_flake: true,
                    ..NONE
                },
            ),
            (
                attempts(Fail, &[]),
                Expected {
                    skipped: true,
                    ..NONE
                },
            ),
            (attempts(Skip, &[]), NONE),
        ];
        for (a, e) in rows {
            let once = judge(&a, &Findings::default(), &e);
            let (again, recorded) = Attempts::recorded(&once);
            assert_eq!(judge(&again, &Findings::default(), &recorded), once);
        }
        let checked = judge(
            &attempts(Pass, &[]),
            &failing("equivalence: 1 pixels differ"),
            &NONE,
        );
        let (again, recorded) = Attempts::recorded(&checked);
        assert_eq!(judge(&again, &Findings::default(), &recorded), checked);
    }
    #[test]
    fn exit_code_table() {
        use vkgate_schema::{Results, RunHeader};
        use Verdict::*;
        // (verdict, exit with flakes passing, exit with --flaky-result=fail)
        let table = [
            (Pass, 0, 0),
            (Skip, 0, 0),
            (ExpectedFail, 0, 0),
            (KnownFlake, 0, 0),
            (Flake, 0, 1),
            (UnexpectedPass, 1, 1),
            (Regression, 1, 1),
        ];
        for (v, lenient, strict) in table {
            let r = Results::new(
                RunHeader::new(),
                vec![
                    CaseResult::new("a", Outcome::Pass, Pass),
                    CaseResult::new("b", Outcome::Pass, v),
                ],
                1.0,
            );
            assert_eq!(
                RunVerdict::of_with(&r, false, None).exit_code(),
                lenient,
                "{v} lenient"
            );
            assert_eq!(
                RunVerdict::of_with(&r, true, None).exit_code(),
                strict,
                "{v} strict"
            );
            assert_eq!(r.regressions(true).len(), strict as usize, "{v}");
        }
        let empty = Results::new(RunHeader::new(), vec![], 0.0);
        assert_eq!(
            RunVerdict::of_with(&empty, true, None).exit_code(),
            vkgate_schema::exit::SUCCESS
        );
    }

    #[test]
    fn a_cut_short_run_or_a_regression_against_bases_fails_with_its_reasons() {
        use vkgate_schema::{Results, RunHeader};
        let mut r = Results::new(
            RunHeader::new(),
            vec![CaseResult::new("a", Outcome::Pass, Verdict::Pass)],
            1.0,
        );
        assert_eq!(RunVerdict::of(&r, None).title(), "passed");
        let against = AgainstBases {
            bases: 3,
            newly_failing: vec![],
            timing_regressions: vec![TimingRegression {
                case: "a".into(),
                what: "gpu 1.000 → 2.000 ms (2.00x [1.90, 2.10])".into(),
            }],
        };
        let v = RunVerdict::of(&r, Some(&against));
        assert_eq!(
            (v.title().as_str(), v.exit_code()),
            ("failed: 1 timing regressed against 3 base runs", 1)
        );
        r.partial = true;
        r.header.planned_cases = Some(4);
        assert_eq!(
            RunVerdict::of(&r, None).title(),
            "incomplete: 1 case of 4 planned"
        );
        assert_eq!(RunVerdict::of(&r, None).exit_code(), 1);
    }
}
