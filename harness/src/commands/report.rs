//! `vkgate report DIR [BASE…]`: a run's files rebuilt, and compared with
//! base runs.

use super::CliResult;
use clap::Args;
use std::path::PathBuf;

/// Rebuilds a run's summary (and report); with base runs, compares
/// outcomes (newly failing, fixed, new, removed) and timings.
#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// The run folder to rebuild (from results.json, else its journal).
    pub dir: PathBuf,
    /// Base run folders to compare with (3 or more to gate timings).
    pub bases: Vec<PathBuf>,
    /// Compare runs whose device, driver or validation differ.
    #[arg(long)]
    pub allow_mismatch: bool,
    /// A `calibration.json` (from `vkgate calibrate`) to add as the
    /// report's calibration section.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
}

pub(crate) fn report(a: &ReportArgs) -> CliResult {
    Ok(crate::writers::run_folder::report(
        &a.dir,
        &a.bases,
        a.allow_mismatch,
        a.calibration.as_deref(),
    )?)
}
