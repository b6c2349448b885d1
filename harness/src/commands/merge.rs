//! `vkgate merge --out DIR SHARD…`: shards into one run folder.

use super::CliResult;
use clap::Args;
use std::path::PathBuf;

/// Merges shard results into one run folder.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The shards' run folders (each written by `run --shard I/N`).
    pub dirs: Vec<PathBuf>,
    /// The merged run folder (created; images and artifacts are copied in).
    #[arg(long)]
    pub out: PathBuf,
    /// Merge shards that disagree on suite, build, filters or faults,
    /// with a warning. Shards of different devices are never merged.
    #[arg(long)]
    pub allow_mismatch: bool,
}

pub(crate) fn merge(a: &MergeArgs) -> CliResult {
    Ok(crate::writers::run_folder::merge(
        &a.dirs,
        &a.out,
        a.allow_mismatch,
    )?)
}
