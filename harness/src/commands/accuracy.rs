//! `vkgate accuracy`: speed against accuracy.

use super::ProfileArgs;
use super::{split_args, CliResult, CommandError};
use crate::gate::inputs::Inputs;
use crate::gate::suite::{Filter, Suite};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;
use vkgate_renderer::{DeviceChoice, Validation};
use vkgate_schema::exit;

/// Speed against accuracy: each fixture's error against a ground truth
/// (4x resolution, highest MSAA) over MSAA × render scale × texture
/// filtering, with GPU time; writes results and report.html.
#[derive(Args, Debug, Clone)]
pub struct AccuracyArgs {
    /// A suite (default fixtures/default.toml) and/or filters.
    pub args: Vec<String>,
    /// Timed frames per point.
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Results folder (default: results/accuracy-<date>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub profile: ProfileArgs,
}

pub(crate) fn accuracy(a: AccuracyArgs, inputs: &Inputs) -> CliResult {
    let AccuracyArgs {
        args,
        repeat,
        device,
        out,
        profile,
    } = a;
    let start = Instant::now();
    let target = profile.load()?;
    let (suite_path, filters) = split_args(&args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases =
        crate::gate::profile::intersect::runnable(target.as_ref(), suite.select(&filter, None));
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    // Timing: validation off.
    let mut renderer = vkgate_renderer::Renderer::with_options(
        &device,
        Validation::Off,
        crate::gate::profile::intersect::device_options(target.as_ref()),
    )?;
    let out = out.unwrap_or_else(|| {
        crate::gate::suite::root_of(&suite_path)
            .join("results")
            .join(format!(
                "accuracy-{}",
                crate::gate::runner::default_run_name()
            ))
    });
    std::fs::create_dir_all(&out)?;
    let samples = target.as_ref().map(|t| t.sample_counts.clone());
    let measured = crate::measure::accuracy::measure(
        &mut renderer,
        &suite,
        &cases,
        repeat,
        samples.as_deref(),
        inputs,
    );
    // Checked, not assumed: nothing the target's portability subset lacks
    // was created.
    let no_bias = target
        .as_ref()
        .and_then(|t| t.portability_subset.as_ref())
        .is_some_and(|p| !p.sampler_mip_lod_bias);
    let biases = renderer.created_objects().lod_biases;
    if no_bias && !biases.is_empty() {
        return Err(CommandError::usage(format!(
            "a sampler used a LOD bias ({biases:?}), which the target lacks (samplerMipLodBias)"
        )));
    }
    let (cases, points) = measured?;
    let header = crate::measure::accuracy::header(&renderer, &suite);
    let results =
        crate::measure::accuracy::results(header, cases, start.elapsed().as_secs_f64() * 1e3);
    crate::writers::run_folder::write_all(&out, &results)?;
    crate::writers::run_folder::write_report(&out, &results, &[], false, None)?;
    let table = crate::measure::accuracy::table(&points);
    crate::results::write_atomic(&out.join("accuracy.md"), table.as_bytes())?;
    crate::outln!("speed against accuracy on {} ({} {}), ground truth: 4x resolution, MSAA {}, trilinear with LOD bias +2, box-downsampled in linear light; error: mean FLIP", renderer.info().name, renderer.info().driver, renderer.info().driver_version, renderer.info().sample_counts.iter().filter(|&&s| s <= 8).max().unwrap_or(&1));
    crate::outln!("{table}");
    crate::outln!("results in {}", out.display());
    Ok(exit::SUCCESS)
}
