//! `vkgate load-bench MESH`: loading a large mesh beside tobj's parse
//! (`crate::measure::load_bench`).

use super::CliResult;
use crate::gate::inputs::Inputs;
use clap::Args;
use std::path::PathBuf;

/// Loads a large mesh side by side with tobj parsing the same file
/// alone, each phase in a process of its own (time and peak resident
/// memory): tobj, vkgate's load, the cached load, and load + upload +
/// first frame at 1920x1080.
#[derive(Args, Debug, Clone)]
pub struct LoadBenchArgs {
    /// The mesh (an OBJ, for the tobj phase).
    pub mesh: PathBuf,
    /// Rounds of every phase, interleaved.
    #[arg(long, default_value_t = 2)]
    pub rounds: u32,
    /// Device of the first-frame phase.
    #[arg(long)]
    pub device: Option<String>,
    /// Run one phase in this process and print its report (used by the
    /// benchmark for its children).
    #[arg(long, hide = true)]
    pub phase: Option<String>,
}

pub(crate) fn load_bench(a: &LoadBenchArgs, inputs: &Inputs) -> CliResult {
    let device = a.device.as_deref();
    let measured = match &a.phase {
        Some(p) => crate::measure::load_bench::run_phase(&a.mesh, p, device, inputs),
        // Each phase runs in a child given its cache explicitly.
        None => crate::measure::load_bench::run(&a.mesh, a.rounds, device),
    };
    Ok(measured?)
}
