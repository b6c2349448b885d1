//! Progress of a run: a bar on a terminal (indicatif) with the counts so
//! far and an ETA, plain lines otherwise (CI logs), where every case that
//! did not pass is printed as it finishes; and, at the end, the list of
//! failed cases, nextest style.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use vkgate_schema::Verdict;
use vkgate_schema::{CaseResult, Results};

pub struct Progress {
    bar: Option<ProgressBar>,
    pass: usize,
    fail: usize,
    skip: usize,
}

impl Progress {
    pub fn new(total: usize) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total as u64);
            if let Ok(style) = ProgressStyle::with_template(
                "{bar:30} {pos}/{len} {elapsed} (ETA {eta}) {wide_msg}",
            ) {
                bar.set_style(style);
            }
            bar
        });
        Progress {
            bar,
            pass: 0,
            fail: 0,
            skip: 0,
        }
    }

    /// `12 pass · 2 fail · 40 skip`: what the bar says beside the case.
    fn counts(&self) -> String {
        format!(
            "{} pass · {} fail · {} skip",
            self.pass, self.fail, self.skip
        )
    }

    pub fn case(&mut self, r: &CaseResult, done: usize, total: usize) {
        match r.verdict {
            Verdict::Pass | Verdict::ExpectedFail | Verdict::KnownFlake | Verdict::Flake => {
                self.pass += 1;
            }
            Verdict::Skip => self.skip += 1,
            Verdict::Regression | Verdict::UnexpectedPass => self.fail += 1,
        }
        let notable = !matches!(r.verdict, Verdict::Pass | Verdict::Skip);
        let line = format!("[{done}/{total}] {} {}: {}", r.verdict, r.name, r.message);
        match &self.bar {
            Some(bar) => {
                if notable {
                    bar.println(line);
                }
                bar.inc(1);
                bar.set_message(format!("{} · {}", self.counts(), r.name));
            }
            None => {
                if notable || done.is_multiple_of(50) || done == total {
                    crate::errln!("{line}");
                }
            }
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Most failed cases listed at the end; report.html has them all.
const LISTED: usize = 30;

/// The failed cases at the end of a run, one a line with its reference,
/// then the command that reruns the first: empty when nothing failed.
pub fn failed_list(results: &Results) -> String {
    let flaky = results.header.flaky_is_failure;
    let mut failed: Vec<&CaseResult> = results
        .cases
        .iter()
        .filter(|c| c.verdict.is_regression(flaky))
        .collect();
    if failed.is_empty() {
        return String::new();
    }
    failed.sort_by(|a, b| a.name.cmp(&b.name));
    let mut out = format!("vkgate: {} failed:\n", crate::count(failed.len(), "case"));
    for c in failed.iter().take(LISTED) {
        let what = match c.verdict {
            Verdict::Regression => c.outcome.name().to_ascii_uppercase(),
            v => v.name().to_ascii_uppercase(),
        };
        out.push_str(&format!("    {what:>15} {}", c.name));
        if let Some(r) = &c.reference_file {
            out.push_str(&format!("  [{r}]"));
        }
        out.push('\n');
    }
    if failed.len() > LISTED {
        out.push_str(&format!(
            "    … and {} more (report.html groups them by cause)\n",
            failed.len() - LISTED
        ));
    }
    out.push_str(&format!(
        "vkgate: rerun the first: {}\n",
        crate::writers::rerun::rerun_command(&results.header, &failed[0].name)
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::Outcome;
    use vkgate_schema::RunHeader;

    #[test]
    fn failed_cases_are_listed_with_their_reference_and_a_rerun() {
        let mut h = RunHeader::new();
        h.suite = "fixtures/default.toml".into();
        h.device.driver = "lavapipe".into();
        h.validation.enabled = true;
        let mut crash = CaseResult::new("b/crash", Outcome::Crash, Verdict::Regression);
        crash.reference_file = Some("reference-images/b/msaa-1.png".into());
        let cases = vec![
            CaseResult::new("a/pass", Outcome::Pass, Verdict::Pass),
            crash,
            CaseResult::new("c/unexpected", Outcome::Pass, Verdict::UnexpectedPass),
            CaseResult::new("d/known", Outcome::Fail, Verdict::ExpectedFail),
        ];
        let text = failed_list(&Results::new(h.clone(), cases, 1.0));
        assert_eq!(
            text,
            "vkgate: 2 cases failed:\n\
             \x20             CRASH b/crash  [reference-images/b/msaa-1.png]\n\
             \x20   UNEXPECTED-PASS c/unexpected\n\
             vkgate: rerun the first: vkgate run fixtures/default.toml --exact b/crash --device lavapipe --out rerun\n"
        );
        let passing = vec![CaseResult::new("a", Outcome::Pass, Verdict::Pass)];
        assert_eq!(failed_list(&Results::new(h, passing, 1.0)), "");
    }
}
