//! `vkgate __worker`: a worker process of `vkgate run`.

use crate::gate::inputs::Inputs;
use crate::gate::runner::{self};
use clap::Args;
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Validation};

#[derive(Args, Debug)]
pub struct WorkerArgs {
    #[arg(long)]
    pub suite: PathBuf,
    #[arg(long)]
    pub device: String,
    #[arg(long)]
    pub validation: String,
    #[arg(long)]
    pub references: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// `--timeout` of the run, in milliseconds: the frame wait's limit.
    #[arg(long)]
    pub timeout_ms: Option<u64>,
    /// The target profile has no timelineSemaphore: fences and binary semaphores.
    #[arg(long)]
    pub no_timeline_semaphore: bool,
    /// The target profile has no D32_SFLOAT depth attachment: D16_UNORM.
    #[arg(long)]
    pub depth_d16: bool,
    /// The target profile has no timestamps: CPU-side timings only.
    #[arg(long)]
    pub no_timestamps: bool,
    /// This worker's share of the host's cores (when several workers run
    /// at once).
    #[arg(long)]
    pub cores: Option<usize>,
    #[arg(long)]
    pub inject: Vec<String>,
}

pub(crate) fn worker(a: WorkerArgs, inputs: &Inputs) -> i32 {
    // The parent parsed these already; a worker never drops one it cannot
    // read (it would run without the fault the run header names).
    let inject = match super::parse_injections(&a.inject) {
        Ok(i) => i,
        Err(e) => return runner::worker::fatal(&e.to_string()),
    };
    let validation = match a.validation.as_str() {
        "off" => Validation::Off,
        "on" => Validation::On,
        _ => Validation::OnWithSync,
    };
    runner::worker::worker_main(runner::worker::WorkerArgs {
        suite: a.suite,
        device: DeviceChoice::parse(&a.device),
        validation,
        device_options: vkgate_renderer::DeviceOptions {
            timeline_semaphore: !a.no_timeline_semaphore,
            depth_d16: a.depth_d16,
            timestamps: !a.no_timestamps,
            cores: a.cores,
        },
        exec: runner::execute::ExecOptions {
            references: a.references,
            out: a.out,
            repeat: a.repeat,
            timeout: a.timeout_ms.map(std::time::Duration::from_millis),
            inject,
            inputs: inputs.clone(),
        },
    })
}
