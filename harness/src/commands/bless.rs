//! `vkgate bless DIR`: a finished run's pictures become references.

use super::CliResult;
use crate::gate::inputs::Inputs;
use clap::Args;
use std::path::PathBuf;

/// Turns a run's actual images into references, case by case.
#[derive(Args, Debug, Clone)]
pub struct BlessArgs {
    /// The run folder whose pictures become references.
    pub dir: PathBuf,
    /// The reference pictures' folder to write (default: the run's
    /// recorded references, when they lie in the current directory).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Say what would change without writing.
    #[arg(long)]
    pub dry_run: bool,
    /// Bless into the run device's override folder
    /// (`reference-images/overrides/<driver>/`), giving the reason.
    #[arg(long, value_name = "REASON")]
    pub r#override: Option<String>,
    /// Bless from an interrupted run (whose missing cases keep their
    /// references).
    #[arg(long)]
    pub allow_partial: bool,
}

pub(crate) fn bless(a: &BlessArgs, inputs: &Inputs) -> CliResult {
    Ok(crate::gate::bless::bless(
        &a.dir,
        a.references.as_deref(),
        crate::gate::bless::BlessOptions {
            dry_run: a.dry_run,
            override_reason: a.r#override.as_deref(),
            allow_partial: a.allow_partial,
            max_cases: inputs.max_cases,
        },
    )?)
}
