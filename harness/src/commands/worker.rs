//! `vkgate __worker`: a worker process of `vkgate run`.

use crate::cli::*;
use crate::runner::{self};
use vkgate_renderer::{DeviceChoice, Validation};

pub(crate) fn worker(a: WorkerArgs) -> i32 {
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
            inject: a.inject.iter().filter_map(|i| i.parse().ok()).collect(),
        },
    })
}
