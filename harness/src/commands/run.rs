//! `vkgate run`: the run's options from its arguments, and the run.

use super::{check_selection, parse_injections, split_args, CliResult, CommandError, MAX_REPEAT};
use super::{ProfileArgs, SelectArgs};
use crate::gate::inputs::Inputs;
use crate::gate::runner::{RunOptions, Runner};
use crate::gate::suite::Shard;
use clap::Args;
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Validation};
use vkgate_schema::exit;

/// What a flake (a failure a rerun did not reproduce) counts as.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlakyResult {
    Pass,
    Fail,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub select: SelectArgs,
    /// Results folder (default: results/run-<date>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Timed frames per case; their pictures must be identical.
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// Root of the per-device expectations folders (default
    /// ci/expectations; the device's folder is its canonical driver name).
    #[arg(long)]
    pub expectations: Option<PathBuf>,
    /// deqp-runner's baseline: `test,Status` lines of expected failures
    /// (a previous run's failures.csv), added to the device's fails.csv.
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// deqp-runner's known flakes: one case name or regex a line, added to
    /// the device's flakes.txt.
    #[arg(long, value_name = "FILE")]
    pub flakes: Option<PathBuf>,
    /// deqp-runner's skips: one case name or regex a line, not run; added
    /// to the device's skips.txt.
    #[arg(long, value_name = "FILE")]
    pub skips: Option<PathBuf>,
    /// The reference pictures' folder (default: reference-images/ beside
    /// the suite's fixtures/ folder).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Worker processes running cases at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Per-case timeout, overriding the manifest (e.g. 30s, 2m).
    #[arg(long)]
    pub timeout: Option<String>,
    /// Reruns of an unexpected failure, to tell flakes from regressions.
    #[arg(long, default_value_t = 1)]
    pub reruns: u32,
    /// `fail` makes a flake a regression.
    #[arg(long, value_enum, default_value_t = FlakyResult::Pass)]
    pub flaky_result: FlakyResult,
    /// Run without the validation layers.
    #[arg(long)]
    pub no_validation: bool,
    /// Run cases in this process instead of worker processes.
    #[arg(long)]
    pub no_isolation: bool,
    /// Fail cases whose timing bound is exceeded beyond noise (for dedicated
    /// hardware); by default bounds are only reported.
    #[arg(long)]
    pub gate_timing: bool,
    /// Replace an earlier run in --out (a folder that is not a run folder
    /// is never written into).
    #[arg(long)]
    pub force: bool,
    /// Inject a fault into every case (repeatable): slow-gpu=P%,
    /// drop-secondary, viewport-shift=PX, lod-bias=L, nearest, v-flip,
    /// drop-draw, clear-off=N, block, swap-rb (README, "Injected faults").
    #[arg(long, value_name = "KIND")]
    pub inject: Vec<String>,
}

impl RunArgs {
    pub(crate) fn default_args() -> RunArgs {
        RunArgs {
            select: SelectArgs {
                args: vec![],
                exact: false,
                skip: vec![],
                shard: None,
                device: None,
                allow_empty: false,
                profile: ProfileArgs::default(),
            },
            out: None,
            repeat: 1,
            expectations: None,
            baseline: None,
            flakes: None,
            skips: None,
            references: None,
            jobs: 1,
            timeout: None,
            reruns: 1,
            flaky_result: FlakyResult::Pass,
            no_validation: false,
            no_isolation: false,
            gate_timing: false,
            inject: vec![],
            force: false,
        }
    }
}

pub fn run_options(a: &RunArgs, inputs: &Inputs) -> Result<RunOptions, CommandError> {
    let (suite, filters) = split_args(&a.select.args);
    let root = crate::gate::suite::root_of(&suite);
    let exe = std::env::current_exe()?;
    let mut o = RunOptions::new(&root, exe);
    o.inputs = inputs.clone();
    o.suite = suite;
    o.filters = filters;
    o.skips = a.select.skip.clone();
    o.exact = a.select.exact;
    o.shard = a
        .select
        .shard
        .as_deref()
        .map(str::parse::<Shard>)
        .transpose()?;
    o.device = a
        .select
        .device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    if let Some(out) = &a.out {
        o.out = out.clone();
    }
    if a.repeat > MAX_REPEAT {
        return Err(CommandError::usage(format!(
            "--repeat {}: at most {MAX_REPEAT} timed frames per case (each keeps its picture)",
            a.repeat
        )));
    }
    o.repeat = a.repeat.max(1);
    if let Some(e) = &a.expectations {
        o.expectations = e.clone();
    }
    o.deqp_files = [a.baseline.clone(), a.flakes.clone(), a.skips.clone()];
    o.profile = a.select.profile.load()?;
    if let Some(r) = &a.references {
        o.references = r.clone();
    }
    o.jobs = a.jobs.max(1);
    o.timeout = a
        .timeout
        .as_deref()
        .map(|t| {
            crate::gate::suite::parse_duration(t)
                .map_err(|e| CommandError::usage(format!("--timeout {t}: {e}")))
        })
        .transpose()?;
    o.reruns = a.reruns;
    o.flaky_is_failure = a.flaky_result == FlakyResult::Fail;
    if a.no_validation {
        o.validation = Validation::Off;
    }
    o.isolation = !a.no_isolation;
    o.gate_timing = a.gate_timing;
    o.inject = parse_injections(&a.inject)?;
    o.force = a.force;
    Ok(o)
}

pub(crate) fn run(a: RunArgs, inputs: &Inputs) -> CliResult {
    let opts = run_options(&a, inputs)?;
    let runner = Runner::prepare(opts)?;
    check_selection(
        runner.selected().len(),
        &runner.opts.suite,
        &runner.opts.filters,
        runner.opts.shard,
        a.select.allow_empty,
    )?;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    crate::signals::install(runner.interrupt_flag(), std::sync::Arc::clone(&done));
    let total = runner.selected().len();
    crate::errln!(
        "vkgate: {} on {} ({} {}), validation {}, into {}",
        crate::count(total, "case"),
        runner.device.name,
        runner.device.driver,
        runner.device.driver_version,
        runner
            .validation_layer
            .as_deref()
            .filter(|_| runner.opts.validation != Validation::Off)
            .unwrap_or("off"),
        runner.opts.out.display()
    );
    if let Some(p) = &runner.opts.profile {
        crate::errln!("vkgate: as target {} ({})", p.name, p.file.display());
        for path in crate::gate::profile::intersect::paths(p) {
            crate::errln!("vkgate:   {path}");
        }
    }
    if !runner.expectations.is_present() {
        crate::errln!(
            "vkgate: no expectations for device {} (running against none)",
            runner.device.driver
        );
    }
    let mut progress = crate::writers::progress::Progress::new(total);
    let held = runner.claim_out()?;
    let results = runner.run_all(&held, &mut |r, n, total| progress.case(r, n, total));
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    let results = results?;
    crate::writers::run_folder::write_run(&runner.opts.out, &results)?;
    drop(held);
    progress.finish();
    let counts = results.counts();
    let harness = results.harness_percent().unwrap_or(0.0);
    crate::errln!(
        "vkgate: {} in {:.1} s (harness {:.1} % of the workers' time): {}",
        crate::count(counts.total, "case"),
        results.wall_ms / 1e3,
        harness,
        vkgate_schema::VERDICTS
            .iter()
            .map(|v| (v, counts.verdict(*v)))
            .filter(|(_, n)| *n > 0)
            .map(|(v, n)| format!("{n} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Against every case of the suite, whatever this run selected: a stale
    // line is said in every run, filtered, sharded or interrupted.
    let all = runner.suite.cases();
    for entry in runner
        .expectations
        .entries_matching_none(all.iter().map(|c| c.name.as_str()))
    {
        crate::errln!(
            "vkgate: warning: expectation matches no case of {}: {entry}",
            runner.opts.suite.display()
        );
    }
    let failed = crate::writers::progress::failed_list(&results);
    if !failed.is_empty() {
        crate::errln!("{}", failed.trim_end());
    }
    crate::errln!("vkgate: results in {}", runner.opts.out.display());
    if results.partial {
        for case in &results.interrupted {
            crate::errln!("vkgate: interrupted, not recorded: {case}");
        }
        return Ok(crate::signals::received().map_or(exit::INTERRUPTED, crate::signals::exit_code));
    }
    Ok(
        crate::gate::judge::RunVerdict::of_with(&results, runner.opts.flaky_is_failure, None)
            .exit_code(),
    )
}
