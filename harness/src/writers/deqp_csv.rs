//! `results.csv` in deqp-runner's form, `test,status,duration` with no
//! header, for tools written for Mesa CI: one line per case, sorted by
//! name; statuses in deqp-runner's words (`Pass`, `Fail`, `Crash`,
//! `Timeout`, `Skip`, `Flake`, `KnownFlake`, `ExpectedFail`,
//! `UnexpectedPass`); the duration in seconds.

use vkgate_schema::{CaseResult, Results};
use vkgate_schema::{Outcome, Verdict};

fn status(c: &CaseResult) -> &'static str {
    match c.verdict {
        Verdict::Pass => "Pass",
        Verdict::Skip => "Skip",
        Verdict::Flake => "Flake",
        Verdict::KnownFlake => "KnownFlake",
        Verdict::ExpectedFail => "ExpectedFail",
        Verdict::UnexpectedPass => "UnexpectedPass",
        Verdict::Regression => match c.outcome {
            Outcome::Crash => "Crash",
            Outcome::Timeout => "Timeout",
            _ => "Fail",
        },
    }
}

pub fn render(results: &Results) -> String {
    let mut cases: Vec<&CaseResult> = results.cases.iter().collect();
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    cases
        .into_iter()
        .map(|c| {
            let secs = if c.duration_ms.is_finite() && c.duration_ms > 0.0 {
                c.duration_ms / 1000.0
            } else {
                0.0
            };
            format!("{},{},{secs:.4}\n", c.name, status(c))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::RunHeader;

    #[test]
    fn deqp_runner_statuses_and_seconds() {
        let mut cases = vec![
            CaseResult::new("b", Outcome::Crash, Verdict::Regression),
            CaseResult::new("a", Outcome::Pass, Verdict::Pass),
            CaseResult::new("c", Outcome::Fail, Verdict::ExpectedFail),
            CaseResult::new("d", Outcome::Timeout, Verdict::Regression),
            CaseResult::new("e", Outcome::Skip, Verdict::Skip),
        ];
        cases[1].duration_ms = 12.5;
        let csv = render(&Results::new(RunHeader::new(), cases, 1.0));
        assert_eq!(
            csv,
            "a,Pass,0.0125\nb,Crash,0.0000\nc,ExpectedFail,0.0000\nd,Timeout,0.0000\ne,Skip,0.0000\n"
        );
    }
}
