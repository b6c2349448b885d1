//! The default suite as ordinary tests, on the default device, through the
//! same runner and the same judgement as `vkgate run`: worker processes,
//! timeouts, reruns, the device's expectations, and the checks that need
//! several cases. `cargo test mask`, `cargo test -- --list` and `--skip`
//! behave as usual.
//!
//! - Each case is a test, judged on its own (`vkgate::gate::judge`).
//! - Each equivalence group (the cases that must draw one picture: a
//!   fixture, view, size and MSAA level, plain or post-processed) is a test
//!   of its own, `…/msaa-N/equivalence` (or `equivalence-post`): it takes
//!   its members' results (running those no test has run yet), compares
//!   their pictures, evaluates the suite's timing bounds on them, judges
//!   them again, and fails for any member those checks fail. A group that
//!   a filter leaves partial is ignored, with the reason on stderr.
//! - Skips (capabilities the device lacks, skips.txt) are known while
//!   listing: they are marked ignored, the reasons go to stderr.
//!
//! `VKGATE_SUITE` names another suite, `VKGATE_INJECT` a fault to inject
//! into every case (as `--inject`), and `VKGATE_TIMING=gate` times the
//! cases (validation off, 5 frames each) and gates their bounds (as
//! `--no-validation --repeat 5 --gate-timing`), so that a check can be seen
//! failing (`harness/tests/data/suite-checks.toml`, run by `.ci/run`).

use libtest_mimic::{Arguments, Failed, Trial};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use vkgate::gate::judge::Attempts;
use vkgate::gate::runner::{verdict, RunOptions, Runner};
use vkgate_schema::CaseResult;

/// The runner, and each case's result once some test has run it.
struct Shared {
    runner: Runner,
    results: HashMap<String, OnceLock<(CaseResult, Attempts)>>,
}

impl Shared {
    /// `name`'s result, judged on its own, with its attempts: run by the
    /// first test that asks, waited for by any other.
    fn result(&self, name: &str) -> Result<&(CaseResult, Attempts), Failed> {
        let cell = self
            .results
            .get(name)
            .ok_or_else(|| Failed::from(format!("no case {name}")))?;
        let case = self
            .runner
            .suite
            .case(name)
            .ok_or_else(|| Failed::from(format!("no case {name}")))?;
        Ok(cell.get_or_init(|| {
            let mut caller = vkgate::gate::runner::Caller::default();
            let r = self.runner.run_case(case, &mut caller, None);
            self.runner.release(caller);
            r
        }))
    }

    /// Whether `r`'s verdict fails the gate.
    fn fails(&self, r: &CaseResult) -> bool {
        r.verdict.is_regression(self.runner.opts.flaky_is_failure)
    }
}

/// A selected case: its name, why it is skipped, its equivalence group.
type Selected = (String, Option<String>, Option<(String, bool)>);

fn describe(r: &CaseResult) -> String {
    format!(
        "{} ({}, expected {}): {}",
        r.verdict,
        r.outcome,
        r.expected.map_or("pass".into(), |o| o.to_string()),
        r.message
    )
}

fn main() {
    let args = Arguments::from_args();
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let mut opts = RunOptions::new(&root, PathBuf::from(env!("CARGO_BIN_EXE_vkgate")));
    opts.out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("suite-run");
    if let Ok(suite) = std::env::var("VKGATE_SUITE") {
        opts.suite = suite.into();
    }
    if let Ok(inject) = std::env::var("VKGATE_INJECT") {
        match inject.parse() {
            Ok(i) => opts.inject.push(i),
            Err(e) => {
                eprintln!("vkgate suite: VKGATE_INJECT: {e}");
                std::process::exit(101);
            }
        }
    }
    match std::env::var("VKGATE_TIMING").as_deref() {
        Ok("gate") => {
            opts.validation = vkgate_renderer::Validation::Off;
            opts.repeat = 5;
            opts.gate_timing = true;
        }
        Ok(other) => {
            eprintln!("vkgate suite: VKGATE_TIMING={other}: only `gate` is known");
            std::process::exit(101);
        }
        Err(_) => {}
    }
    let _ = std::fs::create_dir_all(&opts.out);
    opts.force = true; // the same folder every `cargo test`
    let runner = match Runner::prepare(opts) {
        Ok(r) => r,
        Err(e) => {
            // No device or a broken suite fails the binary with the reason.
            eprintln!("vkgate suite: {e}");
            std::process::exit(101);
        }
    };
    let selected: Vec<Selected> = runner
        .selected()
        .into_iter()
        .map(|c| {
            (
                c.name.clone(),
                runner.skip_reason(c),
                verdict::group_of_key(&c.key()),
            )
        })
        .collect();
    let shared = Arc::new(Shared {
        results: selected
            .iter()
            .map(|(n, _, _)| (n.clone(), OnceLock::new()))
            .collect(),
        runner,
    });
    let mut ignored: BTreeMap<String, usize> = BTreeMap::new();
    let mut groups: BTreeMap<(String, bool), Vec<String>> = BTreeMap::new();
    let skipped: std::collections::HashSet<&str> = selected
        .iter()
        .filter(|(_, skip, _)| skip.is_some())
        .map(|(n, _, _)| n.as_str())
        .collect();
    let mut trials: Vec<Trial> = vec![];
    let mut filtered_out: Vec<String> = vec![];
    for (name, skip, group) in &selected {
        if let Some(why) = skip {
            *ignored.entry(why.clone()).or_default() += 1;
        }
        if let Some(g) = group {
            groups.entry(g.clone()).or_default().push(name.clone());
        }
        let (shared, n) = (Arc::clone(&shared), name.clone());
        let trial = Trial::test(name.clone(), move || {
            let (r, _) = shared.result(&n)?;
            if shared.fails(r) {
                return Err(describe(r).into());
            }
            Ok(())
        })
        .with_ignored_flag(skip.is_some());
        if args.is_filtered_out(&trial) {
            filtered_out.push(name.clone());
        }
        trials.push(trial);
    }
    // After every case: a pool thread takes a group only once each case
    // has been taken, so a group waits only for cases already running.
    let mut partial = vec![];
    for ((picture, post), members) in groups {
        if members.len() < 2 {
            continue; // one member compares nothing
        }
        let name = format!("{picture}/equivalence{}", if post { "-post" } else { "" });
        let left_out = members.iter().filter(|m| filtered_out.contains(m)).count();
        let shared = Arc::clone(&shared);
        let (count, of) = (left_out, members.len());
        let members_for_test = members.clone();
        // A group the device cannot draw at all is skipped as its cases are.
        let all_skipped = members.iter().all(|m| skipped.contains(m.as_str()));
        let trial = Trial::test(name.clone(), move || {
            judge_group(&shared, &members_for_test)
        })
        .with_ignored_flag(left_out > 0 || all_skipped);
        if left_out > 0 && !args.is_filtered_out(&trial) {
            partial.push(format!(
                "{name}: not judged, the filter leaves out {count} of its {of} cases"
            ));
        }
        trials.push(trial);
    }
    if !args.list {
        for (why, n) in &ignored {
            eprintln!("vkgate suite: {n} case(s) ignored: {why}");
        }
        for p in &partial {
            eprintln!("vkgate suite: {p}");
        }
    }
    libtest_mimic::run(&args, trials).exit();
}

/// A group's members judged again with what the checks that need them
/// all found (equivalence, timing bounds), as `vkgate run` judges them;
/// fails for each member those checks fail.
fn judge_group(shared: &Shared, members: &[String]) -> Result<(), Failed> {
    let mut provisional = vec![];
    let mut attempts = vec![];
    for m in members {
        let (r, a) = shared.result(m)?;
        provisional.push(r.clone());
        attempts.push(a.clone());
    }
    let findings = shared.runner.run_checks(&provisional);
    let (judged, _) = verdict::judge_all(
        &attempts,
        &findings,
        &|name| shared.runner.expectations.of(name),
        &provisional,
    );
    let failed: Vec<String> = judged
        .iter()
        .zip(&provisional)
        .filter(|(j, p)| shared.fails(j) && !shared.fails(p))
        .map(|(j, _)| format!("{}: {}", j.name, describe(j)))
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(failed.join("\n").into())
    }
}
