//! `vkgate bench`: Table 2 (recording per thread count) and its floor, ceiling and interleaved speedups.

use super::run::run_options;
use super::run::RunArgs;
use super::ProfileArgs;
use super::{CliResult, CommandError};
use crate::gate::inputs::Inputs;
use crate::gate::runner::Runner;
use crate::gate::suite::Suite;
use clap::Args;
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Validation};

/// Reproduces Table 2 of the paper vkgate started from (render time per recording thread count) on the draw-heavy fixture (threads
/// capped at the machine's cores), validation off, one case at a time.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// The bench suite (default fixtures/bench.toml).
    pub suite: Option<PathBuf>,
    /// Timed frames per case.
    #[arg(long, default_value_t = 20)]
    pub repeat: u32,
    /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Results folder (default: results/run-<date>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub profile: ProfileArgs,
    #[command(flatten)]
    pub extra: BenchExtras,
}

/// What `vkgate bench` measures beside Table 2.
#[derive(Args, Debug, Default, Clone)]
pub struct BenchExtras {
    /// Also measure the floor of a draw's cost: the suite's one-thread case
    /// recorded from calls planned beforehand (the same push constants and
    /// draws, nothing else timed), interleaved with vkgate's recorders;
    /// Table 2 gains ns per draw beside it. Then the floor beside vkgate's
    /// pool at every thread count of that configuration.
    #[arg(long)]
    pub floor: bool,
    /// Also measure the device's raster ceiling: the same number of
    /// triangles as the suite's mesh in one indexed draw of a screen-filling
    /// grid (shared vertices, the same vertex format, depth test and MSAA
    /// levels), at the suite's picture size.
    #[arg(long)]
    pub ceiling: bool,
    /// The ceiling's triangle count (default: the suite's mesh's);
    /// repeatable, for one ceiling per count.
    #[arg(long, value_name = "N")]
    pub ceiling_triangles: Vec<u64>,
    /// Leave out the interleaved speedup (each configuration's thread counts
    /// measured again in one process, in rounds), which renders as many
    /// frames again as Table 2.
    #[arg(long)]
    pub no_interleaved: bool,
}

pub(crate) fn bench(a: BenchArgs, inputs: &Inputs) -> CliResult {
    let BenchArgs {
        suite,
        repeat,
        device,
        out,
        profile,
        extra,
    } = a;
    let mut a = RunArgs::default_args();
    a.select.profile = profile;
    a.select.args = vec![suite
        .unwrap_or_else(|| PathBuf::from("fixtures/bench.toml"))
        .display()
        .to_string()];
    a.select.device = device;
    a.out = out;
    a.repeat = repeat.max(3);
    a.reruns = 0;
    a.no_validation = true; // timed cases run with validation off
    let mut opts = run_options(&a, inputs)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let suite = Suite::load(&opts.suite)?;
    let over: Vec<String> = suite
        .cases()
        .iter()
        .filter(|c| c.threads as usize > cores)
        .map(|c| c.name.clone())
        .collect();
    if !over.is_empty() {
        crate::errln!(
            "vkgate: {} case(s) need more threads than the {cores} cores here: left out",
            over.len()
        );
    }
    opts.skips = over;
    opts.exact = true;
    let runner = Runner::prepare(opts)?;
    let mut progress = crate::writers::progress::Progress::new(runner.selected().len());
    let held = runner.claim_out()?;
    let results = runner.run_all(&held, &mut |r, n, total| progress.case(r, n, total))?;
    crate::writers::run_folder::write_run(&runner.opts.out, &results)?;
    drop(held);
    progress.finish();
    let mut table =
        crate::measure::bench::table(&crate::measure::bench::table_rows(&results), cores);
    let mut code = crate::gate::judge::RunVerdict::of_with(&results, false, None).exit_code();
    // Interleaved: the cases the run drew (a skipped case, say an MSAA level
    // the device lacks, would only fail again here).
    let drawn: std::collections::HashSet<&str> = results
        .cases
        .iter()
        .filter(|r| r.timings.is_some())
        .map(|r| r.name.as_str())
        .collect();
    let measurable: Vec<&crate::gate::suite::Case> = suite
        .cases()
        .iter()
        .filter(|c| drawn.contains(c.name.as_str()))
        .collect();
    let interleaved = if extra.no_interleaved {
        vec![]
    } else {
        crate::measure::scaling::groups(&measurable)
    };
    if !interleaved.is_empty() || extra.floor || extra.ceiling {
        let mut renderer = vkgate_renderer::Renderer::with_options(
            &DeviceChoice::Index(runner.device.index),
            Validation::Off,
            runner.device_options(),
        )?;
        let mut scenes = crate::gate::runner::render_config::SceneCache::new(inputs);
        for cases in &interleaved {
            let group = crate::measure::scaling::group_name(cases[0]);
            crate::errln!(
                "vkgate: measuring {group} interleaved over {} thread counts",
                cases.len()
            );
            match crate::measure::scaling::measure(
                &mut renderer,
                &mut scenes,
                cases,
                runner.opts.repeat,
            ) {
                Ok(scaling) => table += &crate::measure::scaling::table(&scaling),
                Err(e) => {
                    // These cases drew in the run: failing now (another
                    // picture at some thread count, a lost device) fails
                    // the bench, with Table 2 still written.
                    crate::errln!("vkgate: {group}: interleaved speedup not measured: {e}");
                    table += &format!("\n## Speedup, interleaved: {group}\n\nNot measured: {e}\n");
                    code = code.max(vkgate_schema::exit::REGRESSION);
                }
            }
        }
        if extra.floor {
            let case = suite
                .cases()
                .iter()
                .find(|c| c.threads == 1)
                .ok_or_else(|| {
                    CommandError::usage(format!(
                        "--floor: {} has no one-thread case",
                        runner.opts.suite.display()
                    ))
                })?;
            crate::errln!("vkgate: measuring the floor of a draw on {}", case.name);
            let cost = crate::measure::draw_cost::measure(
                &mut renderer,
                &mut scenes,
                case,
                runner.opts.repeat,
            )?;
            table += &crate::measure::draw_cost::table(&cost);
            // The same at every thread count of that configuration: whether
            // the driver's own calls slow down as more threads issue them.
            let all: Vec<&crate::gate::suite::Case> = suite.cases().iter().collect();
            let group = crate::measure::scaling::groups(&all)
                .into_iter()
                .find(|g| g[0].name == case.name);
            if let Some(cases) = group {
                crate::errln!(
                    "vkgate: measuring the floor at {} thread counts",
                    cases.len()
                );
                let by = crate::measure::draw_cost::measure_threads(
                    &mut renderer,
                    &mut scenes,
                    &cases,
                    runner.opts.repeat,
                )?;
                table += &crate::measure::draw_cost::threads_table(&by);
            }
        }
        if extra.ceiling {
            let counts: Vec<Option<u64>> = if extra.ceiling_triangles.is_empty() {
                vec![None]
            } else {
                extra.ceiling_triangles.iter().copied().map(Some).collect()
            };
            for triangles in counts {
                table += &crate::measure::ceiling::bench(
                    &mut renderer,
                    &suite,
                    &results,
                    triangles,
                    runner.opts.repeat,
                    inputs,
                )?;
            }
        }
    }
    crate::results::write_atomic(&runner.opts.out.join("table2.md"), table.as_bytes())?;
    crate::outln!(
        "{} on {} ({} {}), {} timed frames per case, results in {}",
        runner.opts.suite.display(),
        runner.device.name,
        runner.device.driver,
        runner.device.driver_version,
        runner.opts.repeat,
        runner.opts.out.display()
    );
    crate::outln!("{table}");
    Ok(code)
}
