//! `vkgate envelope`: build the envelopes beside the references, or check them (`--check`).

use super::{check_selection, split_args, CliResult};
use crate::gate::inputs::Inputs;
use crate::gate::suite::{Filter, Suite};
use clap::Args;
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Validation};
use vkgate_schema::exit;

/// Builds the envelope (per-pixel bounds under every legal variation:
/// sub-pixel position, sub-texel coordinate, level of detail) beside
/// each reference, on the device that blessed the references.
#[derive(Args, Debug, Clone)]
pub struct EnvelopeArgs {
    /// A suite (default fixtures/default.toml) and/or filters.
    pub args: Vec<String>,
    /// Where the references are (default: the suite's reference-images/).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Device: index, canonical driver name or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Say what would be written without writing.
    #[arg(long)]
    pub dry_run: bool,
    /// MSAA levels to derive, without pictures, from the levels the
    /// device has (default: the suite's levels the device lacks).
    #[arg(long, value_delimiter = ',')]
    pub derive: Vec<u32>,
    /// The levels derived ones come from (default: the suite's levels
    /// the device has).
    #[arg(long, value_delimiter = ',')]
    pub from: Vec<u32>,
    /// Build nothing: check every envelope in the references folder as
    /// a run loads it (digests, containment, width against the stated
    /// limits) and print the measured widths; exit 1 if any is refused.
    /// Needs no device.
    #[arg(long, conflicts_with_all = ["device", "dry_run", "derive", "from"])]
    pub check: bool,
}

/// `vkgate envelope --check`: the envelopes of the suite's references
/// folder (or `--references`), checked as a run loads them.
pub(crate) fn envelope(a: EnvelopeArgs, inputs: &Inputs) -> CliResult {
    if a.check {
        envelope_check(&a.args, a.references)
    } else {
        envelope_build(a, inputs)
    }
}

fn envelope_check(args: &[String], references: Option<PathBuf>) -> CliResult {
    let (suite_path, _) = split_args(args);
    let references = references
        .unwrap_or_else(|| crate::gate::suite::root_of(&suite_path).join("reference-images"));
    let rows = crate::gate::envelope_audit::audit(&references)?;
    crate::outln!("{}", crate::gate::envelope_audit::table(&rows));
    let refused = rows.iter().filter(|r| r.refused.is_some()).count();
    crate::outln!(
        "{} checked in {}, {refused} refused",
        crate::count(rows.len(), "envelope"),
        references.display()
    );
    Ok(if refused > 0 {
        exit::REGRESSION
    } else {
        exit::SUCCESS
    })
}

fn envelope_build(a: EnvelopeArgs, inputs: &Inputs) -> CliResult {
    let EnvelopeArgs {
        args,
        references,
        device,
        dry_run,
        derive,
        from,
        check: _,
    } = a;
    let (suite_path, filters) = split_args(&args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases = suite.select(&filter, None);
    check_selection(cases.len(), &suite_path, &filters, None, false)?;
    let references = references
        .unwrap_or_else(|| crate::gate::suite::root_of(&suite_path).join("reference-images"));
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    let mut renderer = vkgate_renderer::Renderer::new(&device, Validation::On)?;
    let mut built = if derive.is_empty() {
        crate::gate::envelope_build::build(
            &mut renderer,
            &suite,
            &cases,
            &references,
            dry_run,
            inputs,
        )?
    } else {
        Default::default()
    };
    // Levels the device lacks are derived from those it has.
    let levels: std::collections::BTreeSet<u32> = cases.iter().map(|c| c.msaa).collect();
    let has = |m: &u32| renderer.info().supports_samples(*m);
    let targets: Vec<u32> = if derive.is_empty() {
        levels.iter().copied().filter(|m| !has(m)).collect()
    } else {
        derive.to_vec()
    };
    let sources: Vec<u32> = if from.is_empty() {
        levels
            .iter()
            .copied()
            .filter(|m| has(m) && !targets.contains(m))
            .collect()
    } else {
        from.to_vec()
    };
    if !targets.is_empty() && !sources.is_empty() {
        built.extend(crate::gate::envelope_build::derive(
            &mut renderer,
            &suite,
            &cases,
            &references,
            crate::gate::envelope_build::Levels {
                targets: &targets,
                sources: &sources,
            },
            dry_run,
            inputs,
        )?);
    }
    let mut refused = 0;
    for (rel, b) in &built {
        match b {
            crate::gate::envelope_build::Built::Written { widened_pixels } => crate::outln!(
                "{}: envelope of {} variations, {} widened",
                rel.display(),
                crate::gate::envelope_build::variations().len(),
                crate::count(*widened_pixels as usize, "pixel")
            ),
            crate::gate::envelope_build::Built::Derived { silhouette_pixels } => crate::outln!(
                "{}: derived envelope, {} on silhouettes",
                rel.display(),
                crate::count(*silhouette_pixels as usize, "pixel")
            ),
            crate::gate::envelope_build::Built::Refused(why) => {
                refused += 1;
                crate::errln!("vkgate: envelope refused: {why}");
            }
        }
    }
    crate::outln!(
        "{}{} in {} on {} ({} {})",
        if dry_run { "dry run: " } else { "" },
        crate::count(built.len() - refused, "envelope"),
        references.display(),
        renderer.info().name,
        renderer.info().driver,
        renderer.info().driver_version
    );
    Ok(if refused > 0 {
        exit::REGRESSION
    } else {
        exit::SUCCESS
    })
}
