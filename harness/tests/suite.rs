//! The default suite as ordinary tests, on the default device, through the
//! same runner as `vkgate run`: worker processes, timeouts, reruns and the
//! device's expectations. `cargo test mask`, `cargo test -- --list` and
//! `--skip` behave as usual. Skips (capabilities the device lacks, skips.txt)
//! are known while listing: they are marked ignored, the reasons go to stderr.

use libtest_mimic::{Arguments, Failed, Trial};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use vkgate::outcome::Verdict;
use vkgate::runner::{RunOptions, Runner};

fn main() {
    let args = Arguments::from_args();
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let mut opts = RunOptions::new(&root, PathBuf::from(env!("CARGO_BIN_EXE_vkgate")));
    opts.out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("suite-run");
    if let Ok(suite) = std::env::var("VKGATE_SUITE") {
        opts.suite = suite.into();
    }
    let _ = std::fs::create_dir_all(&opts.out);
    opts.force = true; // the same folder every `cargo test`
    let runner = match Runner::prepare(opts) {
        Ok(r) => Arc::new(r),
        Err(e) => {
            // No device or a broken suite fails the binary with the reason.
            eprintln!("vkgate suite: {e}");
            std::process::exit(101);
        }
    };
    let mut ignored: BTreeMap<String, usize> = BTreeMap::new();
    let trials: Vec<Trial> = runner
        .selected()
        .into_iter()
        .map(|case| {
            let skip = runner.skip_reason(case);
            if let Some(why) = &skip {
                *ignored.entry(why.clone()).or_default() += 1;
            }
            let name = case.name.clone();
            let runner = Arc::clone(&runner);
            Trial::test(case.name.clone(), move || run(&runner, &name))
                .with_ignored_flag(skip.is_some())
        })
        .collect();
    if !args.list {
        for (why, n) in &ignored {
            eprintln!("vkgate suite: {n} case(s) ignored: {why}");
        }
    }
    libtest_mimic::run(&args, trials).exit();
}

fn run(runner: &Runner, name: &str) -> Result<(), Failed> {
    let case = runner
        .suite
        .case(name)
        .ok_or_else(|| Failed::from(format!("no case {name}")))?;
    let mut caller = vkgate::runner::Caller::default();
    let r = runner.run_case(case, &mut caller, None);
    runner.release(caller);
    match r.verdict {
        Verdict::Regression | Verdict::UnexpectedPass => Err(format!(
            "{} ({}, expected {}): {}",
            r.verdict,
            r.outcome,
            r.expected.map_or("pass".into(), |o| o.to_string()),
            r.message
        )
        .into()),
        Verdict::Flake if runner.opts.flaky_is_failure => {
            Err(format!("flake: {}", r.message).into())
        }
        _ => Ok(()),
    }
}
