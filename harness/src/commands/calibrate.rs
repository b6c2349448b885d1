//! `vkgate calibrate` and `vkgate calibrate-timing`: how the comparisons and the timing gate separate legal pictures and timings from faults.

use super::run::run_options;
use super::run::RunArgs;
use super::ProfileArgs;
use super::{check_selection, split_args, CliResult, CommandError};
use crate::gate::inputs::Inputs;
use crate::gate::runner::{self, Runner};
use crate::gate::suite::{Filter, Suite};
use clap::Args;
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Validation};
use vkgate_schema::exit;

/// How often the timing gate is wrong: interleaved rounds of a plain
/// run (A), another plain run (B) and a run with an injected slowdown
/// (S); each B and S run is compared with all A runs, as
/// `report NEW BASE…` would. Prints false-alarm and detection rates.
#[derive(Args, Debug, Clone)]
pub struct CalibrateTimingArgs {
    /// A suite (default fixtures/default.toml) and/or filters.
    pub args: Vec<String>,
    /// Rounds of A, B, S (at least 3: the gate needs 3 base runs).
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// Timed frames per case in every run.
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// The slowdown the S runs inject.
    #[arg(long, default_value = "slow-gpu=25%")]
    pub inject: String,
    /// Device: index, canonical driver name or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Folder for the runs and `timing-gate.md`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// How each comparison method separates legal differences from faults
/// on this device: held-out legal variations and every picture fault,
/// scored by every method; writes calibration.json and calibration.md,
/// exits 1 if the suite's envelope fails a legal picture or misses a
/// visible fault.
#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// A suite (default fixtures/default.toml) and/or filters.
    pub args: Vec<String>,
    /// Device: index, canonical driver name or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Where the references are (default: the suite's reference-images/).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Folder for calibration.json and calibration.md.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub profile: ProfileArgs,
}

pub(crate) fn calibrate(a: CalibrateArgs, inputs: &Inputs) -> CliResult {
    let CalibrateArgs {
        args,
        device,
        references,
        out,
        profile,
    } = a;
    let target = profile.load()?;
    let (suite_path, filters) = split_args(&args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases =
        crate::gate::profile::intersect::runnable(target.as_ref(), suite.select(&filter, None));
    check_selection(cases.len(), &suite_path, &filters, None, false)?;
    let root = crate::gate::suite::root_of(&suite_path);
    let references = references.unwrap_or_else(|| root.join("reference-images"));
    let out = out.unwrap_or_else(|| {
        root.join("results")
            .join(format!("calibration-{}", runner::default_run_name()))
    });
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    let mut renderer = vkgate_renderer::Renderer::with_options(
        &device,
        Validation::On,
        crate::gate::profile::intersect::device_options(target.as_ref()),
    )?;
    let expectations = crate::gate::expectations::Expectations::load(
        &root.join("ci").join("expectations"),
        &renderer.info().driver,
    )
    .map_err(|e| CommandError::usage(e.to_string()))?
    .for_driver_version(&renderer.info().driver_version);
    let records = crate::measure::calibrate::calibrate(
        &mut renderer,
        &suite,
        &cases,
        &references,
        &expectations,
        inputs,
    )?;
    if records.is_empty() {
        return Err(CommandError::usage(format!(
            "{}: no canonical case with a reference picture to calibrate on this device",
            suite_path.display()
        )));
    }
    std::fs::create_dir_all(&out)?;
    let info = renderer.info();
    let tolerances = cases
        .iter()
        .filter_map(|c| match &*c.compare {
            crate::gate::compare::Method::Envelope(p) => Some((c.fixture.name.clone(), p.clone())),
            _ => None,
        })
        .collect();
    let cal = crate::measure::calibrate::analysis::Calibration {
        device: format!("{} ({} {})", info.name, info.driver, info.driver_version),
        vkgate_commit: crate::gate::runner::header::COMMIT.to_string(),
        tolerances,
        records,
    };
    crate::results::write_atomic(
        &out.join("calibration.json"),
        (serde_json::to_string_pretty(&cal)? + "\n").as_bytes(),
    )?;
    let md = crate::measure::calibrate::analysis::summary(&cal);
    crate::results::write_atomic(&out.join("calibration.md"), md.as_bytes())?;
    crate::results::write_atomic(
        &out.join("calibration.html"),
        crate::writers::html::calibration::page(&cal).as_bytes(),
    )?;
    crate::outln!("{md}");
    let defects = crate::measure::calibrate::analysis::defects(&cal.records);
    for d in &defects {
        crate::errln!("vkgate: calibration: {d}");
    }
    crate::outln!("calibration in {}", out.display());
    Ok(if defects.is_empty() {
        exit::SUCCESS
    } else {
        exit::REGRESSION
    })
}

pub(crate) fn calibrate_timing(a: CalibrateTimingArgs, inputs: &Inputs) -> CliResult {
    let CalibrateTimingArgs {
        args,
        runs,
        repeat,
        inject,
        device,
        out,
    } = a;
    if runs < crate::measure::timing_compare::MIN_BASE_RUNS as u32 {
        return Err(CommandError::usage(format!(
            "--runs {runs}: the gate needs at least {} base runs",
            crate::measure::timing_compare::MIN_BASE_RUNS
        )));
    }
    let injection: runner::inject::Injection = inject.parse()?;
    let root_out = out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("timing-gate-{}", runner::default_run_name()))
    });
    let (mut a_runs, mut b_runs, mut s_runs) = (vec![], vec![], vec![]);
    let mut device_line = String::new();
    for round in 1..=runs {
        for (label, slowed) in [("A", false), ("B", false), ("S", true)] {
            let mut a = RunArgs::default_args();
            a.select.args = args.clone();
            a.select.device = device.clone();
            a.out = Some(root_out.join(format!("{label}{round}")));
            a.repeat = repeat.max(crate::stats::MIN_SAMPLES as u32);
            a.reruns = 0;
            a.no_validation = true; // timings mean something only without the layers
            a.force = true; // its own rounds, replaced when it runs again
            let mut opts = run_options(&a, inputs)?;
            if slowed {
                opts.inject = vec![injection];
            }
            let runner = Runner::prepare(opts)?;
            check_selection(
                runner.selected().len(),
                &runner.opts.suite,
                &runner.opts.filters,
                None,
                false,
            )?;
            device_line = format!(
                "{} ({} {})",
                runner.device.name, runner.device.driver, runner.device.driver_version
            );
            crate::errln!(
                "vkgate: round {round}/{runs}: {label} ({} cases)",
                runner.selected().len()
            );
            let held = runner.claim_out()?;
            let results = runner.run_all(&held, &mut |_, _, _| {})?;
            crate::writers::run_folder::write_run(&runner.opts.out, &results)?;
            drop(held);
            match label {
                "A" => a_runs.push(results),
                "B" => b_runs.push(results),
                _ => s_runs.push(results),
            }
        }
    }
    let opts = crate::measure::timing_compare::CompareOptions::default();
    let cal = crate::measure::timing_gate::calibrate(&a_runs, &b_runs, &s_runs, &opts)?;
    let table = crate::measure::timing_gate::table(&cal, &injection.to_string(), opts.max_slowdown);
    let text = format!(
        "# Timing gate calibration on {device_line}\n\nvkgate {} ({}), `--repeat {repeat}`, validation off, {} cores.\n\n{table}",
        env!("CARGO_PKG_VERSION"),
        runner::header::COMMIT,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    );
    crate::results::write_atomic(&root_out.join("timing-gate.md"), text.as_bytes())?;
    crate::outln!("{text}");
    crate::outln!("runs in {}", root_out.display());
    Ok(exit::SUCCESS)
}
