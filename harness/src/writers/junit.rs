//! `junit.xml`, for CI systems that show test reports.
//!
//! | verdict | JUnit |
//! |---|---|
//! | pass | passing testcase |
//! | regression (fail) | `<failure>` with the message |
//! | regression (crash, timeout) | `<error>` with the message |
//! | unexpected-pass | `<failure>`: the expectation is stale |
//! | expected-fail | passing, with a `system-out` note |
//! | known-flake | passing, with a `system-out` note of what happened |
//! | flake | passing with `<flakyFailure>`/`<flakyError>` per failed attempt; with `--flaky-result=fail`, a `<failure>` with `<rerun…>` entries |
//! | skip | `<skipped>` with the reason |
//!
//! Reruns of a regression are `<rerunFailure>`/`<rerunError>` entries.

use super::WriteOptions;
use quick_junit::{
    NonSuccessKind, Property, Report, SerializeError, TestCase, TestCaseStatus, TestRerun,
    TestSuite,
};
use std::collections::BTreeMap;
use std::time::Duration;
use vkgate_schema::{CaseResult, Results};
use vkgate_schema::{Outcome, Verdict};

/// How cases are grouped into `<testsuite>`s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Grouping {
    /// One test suite per fixture (the first component of the name).
    #[default]
    PerFixture,
    /// One test suite for the whole run, named after the suite manifest.
    PerRun,
}

fn kind_of(outcome: Outcome) -> NonSuccessKind {
    match outcome {
        Outcome::Crash | Outcome::Timeout => NonSuccessKind::Error,
        _ => NonSuccessKind::Failure,
    }
}

fn ms(duration_ms: f64) -> Duration {
    if duration_ms.is_finite() && duration_ms > 0.0 {
        Duration::from_secs_f64(duration_ms / 1000.0)
    } else {
        Duration::ZERO
    }
}

/// One `<rerun…>`/`<flaky…>` entry per failed attempt after the first
/// (`skip_first`) or including it.
fn failed_attempts(case: &CaseResult, skip_first: bool) -> Vec<TestRerun> {
    case.attempts
        .iter()
        .enumerate()
        .skip(usize::from(skip_first))
        .filter(|(_, o)| o.is_failure())
        .map(|(i, o)| {
            let mut r = TestRerun::new(kind_of(*o));
            r.set_type(o.name());
            // Only the first attempt's message is kept.
            let message = if i == 0 && !case.message.is_empty() {
                format!("attempt 1: {o}: {}", case.message)
            } else {
                format!("attempt {}: {o}", i + 1)
            };
            // Surefire's schema requires a <stackTrace> in every
            // <rerun…>/<flaky…>; a GPU case has none, so it holds the message.
            r.set_stack_trace(message.clone());
            r.set_message(message);
            r
        })
        .collect()
}

fn with_message(mut status: TestCaseStatus, case: &CaseResult, prefix: &str) -> TestCaseStatus {
    let message = match (prefix.is_empty(), case.message.is_empty()) {
        (true, _) => case.message.clone(),
        (false, true) => prefix.to_owned(),
        (false, false) => format!("{prefix}: {}", case.message),
    };
    if !message.is_empty() {
        status.set_message(message);
    }
    status
}

fn test_case(
    case: &CaseResult,
    flaky_is_failure: bool,
    header: &vkgate_schema::RunHeader,
    run_folder: Option<&std::path::Path>,
) -> TestCase {
    let mut note: Option<String> = None;
    let status = match case.verdict {
        Verdict::Pass => TestCaseStatus::success(),
        Verdict::Skip => with_message(TestCaseStatus::skipped(), case, ""),
        Verdict::Regression => {
            let mut s = TestCaseStatus::non_success(kind_of(case.outcome));
            s.set_type(case.outcome.name());
            s.add_reruns(failed_attempts(case, true));
            // The type attribute names the outcome; say it again only when
            // there is nothing else to say or it differs from fails.csv.
            let prefix = match case.expected {
                Some(e) if e != case.outcome => format!("{} (expected {e})", case.outcome),
                _ if case.message.is_empty() => case.outcome.to_string(),
                _ => String::new(),
            };
            with_message(s, case, &prefix)
        }
        Verdict::UnexpectedPass => {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_type("unexpected-pass");
            s.set_message(format!(
                "unexpected pass: expected {}; remove it from fails.csv",
                case.expected_name()
            ));
            s
        }
        Verdict::Flake if flaky_is_failure => {
            let mut s = TestCaseStatus::non_success(kind_of(case.outcome));
            s.set_type("flake");
            s.add_reruns(failed_attempts(case, true));
            with_message(s, case, &format!("flaky {}", case.outcome))
        }
        Verdict::Flake => {
            let mut s = TestCaseStatus::success();
            s.add_reruns(failed_attempts(case, false));
            note = Some(format!(
                "flake: {}{}",
                attempts_text(case),
                colon_message(case)
            ));
            s
        }
        Verdict::ExpectedFail => {
            note = Some(format!("expected {}{}", case.outcome, colon_message(case)));
            TestCaseStatus::success()
        }
        Verdict::KnownFlake => {
            note = Some(format!(
                "known flake: {}{}",
                attempts_text(case),
                colon_message(case)
            ));
            TestCaseStatus::success()
        }
    };
    let mut status = status;
    if let TestCaseStatus::NonSuccess { .. } = status {
        status.set_description(failure_body(case, header));
        let attachments = attachments(case, run_folder);
        if !attachments.is_empty() {
            note = Some(match note {
                Some(n) => format!("{n}\n{attachments}"),
                None => attachments,
            });
        }
    }
    let mut tc = TestCase::new(case.name.as_str(), status);
    tc.set_classname(case.fixture());
    tc.set_time(ms(case.duration_ms));
    if let Some(note) = note {
        tc.set_system_out(note);
    }
    tc
}

/// The text of a `<failure>`/`<error>`: the message, where its pictures
/// are, and the command that draws the case again.
fn failure_body(case: &CaseResult, header: &vkgate_schema::RunHeader) -> String {
    let mut lines = vec![];
    if !case.message.is_empty() {
        lines.push(case.message.clone());
    }
    let images: Vec<&str> = [
        &case.images.actual,
        &case.images.reference,
        &case.images.diff,
    ]
    .into_iter()
    .flatten()
    .map(String::as_str)
    .collect();
    if !images.is_empty() {
        lines.push(format!("images (in the run folder): {}", images.join(", ")));
    }
    if let Some(r) = &case.reference_file {
        lines.push(format!("reference: {r}"));
    }
    lines.push(format!(
        "rerun: {}",
        super::rerun::rerun_command(header, &case.name)
    ));
    lines.join("\n")
}

/// `[[ATTACHMENT|path]]` per image of a failed case, one a line: the form
/// GitLab's and Jenkins' JUnit readers take from `<system-out>`.
fn attachments(case: &CaseResult, run_folder: Option<&std::path::Path>) -> String {
    [
        &case.images.actual,
        &case.images.reference,
        &case.images.diff,
    ]
    .into_iter()
    .flatten()
    .map(|p| {
        let path = run_folder.map_or_else(|| p.clone(), |d| d.join(p).display().to_string());
        format!("[[ATTACHMENT|{path}]]")
    })
    .collect::<Vec<_>>()
    .join("\n")
}

fn colon_message(case: &CaseResult) -> String {
    if case.message.is_empty() {
        String::new()
    } else {
        format!(": {}", case.message)
    }
}

/// `fail, pass`: the outcome of every attempt.
pub(crate) fn attempts_text(case: &CaseResult) -> String {
    if case.attempts.is_empty() {
        return case.outcome.to_string();
    }
    let words: Vec<&str> = case.attempts.iter().map(|o| o.name()).collect();
    words.join(", ")
}

fn properties(results: &Results) -> Vec<Property> {
    let h = &results.header;
    let mut props = vec![
        Property::new("device", h.device.name.as_str()),
        Property::new("driver", h.device.driver.as_str()),
        Property::new("driver-version", h.device.driver_version.as_str()),
        Property::new("api-version", h.device.api_version.as_str()),
        Property::new("validation", h.validation.describe()),
        Property::new("vkgate-version", h.vkgate_version.as_str()),
    ];
    if let Some(c) = &h.vkgate_commit {
        props.push(Property::new("vkgate-commit", c.as_str()));
    }
    props
}

/// Renders `junit.xml`.
pub fn render(results: &Results, options: &WriteOptions) -> Result<String, SerializeError> {
    let mut groups: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
    for case in &results.cases {
        let key = match options.junit_grouping {
            Grouping::PerFixture => case.fixture().to_owned(),
            Grouping::PerRun => run_name(results),
        };
        groups.entry(key).or_default().push(case);
    }
    let mut report = Report::new("vkgate");
    report.set_time(ms(results.wall_ms));
    let props = properties(results);
    for (name, cases) in groups {
        let mut suite = TestSuite::new(name.as_str());
        suite.add_properties(props.iter().cloned());
        // Most consumers read `skipped` (quick-junit writes `disabled`).
        let skipped = cases.iter().filter(|c| c.verdict == Verdict::Skip).count();
        suite
            .extra
            .insert("skipped".into(), skipped.to_string().into());
        if !results.header.started_at.is_empty() {
            suite.extra.insert(
                "timestamp".into(),
                results.header.started_at.as_str().into(),
            );
        }
        if !results.header.host.hostname.is_empty() {
            suite.extra.insert(
                "hostname".into(),
                results.header.host.hostname.as_str().into(),
            );
        }
        suite.set_time(ms(cases.iter().map(|c| c.duration_ms).sum()));
        let mut cases = cases;
        cases.sort_by(|a, b| a.name.cmp(&b.name));
        suite.add_test_cases(cases.into_iter().map(|c| {
            let mut tc = test_case(
                c,
                options.flaky_is_failure,
                &results.header,
                options.run_folder.as_deref(),
            );
            if let Some(a) = &options.against {
                timing_failure(&mut tc, c, a);
            }
            tc
        }));
        report.add_test_suite(suite);
    }
    report.to_string()
}

/// A case whose timing regressed against the base runs fails its test
/// case (as the report's exit status says), unless it failed already.
fn timing_failure(tc: &mut TestCase, case: &CaseResult, a: &crate::gate::judge::AgainstBases) {
    let moved: Vec<&str> = a
        .timing_regressions
        .iter()
        .filter(|t| t.case == case.name)
        .map(|t| t.what.as_str())
        .collect();
    if moved.is_empty() || !matches!(tc.status, TestCaseStatus::Success { .. }) {
        return;
    }
    let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
    s.set_type("timing");
    s.set_message(format!(
        "timing regressed against {} base run{}: {}",
        a.bases,
        if a.bases == 1 { "" } else { "s" },
        moved.join("; ")
    ));
    tc.status = s;
}

fn run_name(results: &Results) -> String {
    if results.header.suite.is_empty() {
        "vkgate".to_owned()
    } else {
        results.header.suite.clone()
    }
}
