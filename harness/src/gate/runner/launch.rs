//! Starting workers: the `__worker` command line a run's options give,
//! and the device options each worker creates its device with.

use super::process::WorkerCommand;
use super::RunOptions;
use std::ffi::OsString;
use vkgate_renderer::{DeviceChoice, Validation};

/// The worker command for `opts`, on `device`: the index the parent chose,
/// or, for a worker started while the parent is still choosing, the user's
/// own choice (the worker resolves it the same way; the parent checks the
/// device it reports against its own choice before giving it a case).
pub fn worker_command(opts: &RunOptions, device: &DeviceChoice) -> WorkerCommand {
    let v = match opts.validation {
        Validation::Off => "off",
        Validation::On => "on",
        Validation::OnWithSync => "sync",
    };
    let mut args: Vec<OsString> = vec![
        "__worker".into(),
        "--suite".into(),
        opts.suite.clone().into(),
        "--device".into(),
        device_arg(device).into(),
        "--validation".into(),
        v.into(),
        "--references".into(),
        opts.references.clone().into(),
        "--out".into(),
        opts.out.clone().into(),
        "--repeat".into(),
        opts.repeat.to_string().into(),
    ];
    let d = device_options(opts);
    if !d.timeline_semaphore {
        args.push("--no-timeline-semaphore".into());
    }
    if d.depth_d16 {
        args.push("--depth-d16".into());
    }
    if !d.timestamps {
        args.push("--no-timestamps".into());
    }
    if let Some(n) = d.cores {
        args.extend(["--cores".into(), n.to_string().into()]);
    }
    for i in &opts.inject {
        args.extend(["--inject".into(), i.to_string().into()]);
    }
    args.extend(opts.inputs.worker_args());
    if let Some(t) = opts.timeout {
        // The worker's own frame wait must give up before the parent's
        // kill timer, so that a hang is reported rather than killed.
        args.extend(["--timeout-ms".into(), t.as_millis().to_string().into()]);
    }
    WorkerCommand {
        exe: opts.worker_exe.clone(),
        args,
    }
}

/// `device` as `--device` takes it.
fn device_arg(device: &DeviceChoice) -> String {
    match device {
        DeviceChoice::Default => "default".into(),
        DeviceChoice::Index(i) => i.to_string(),
        DeviceChoice::Name(n) => n.clone(),
    }
}

/// The paths the target profile needs: no timeline semaphore, D16
/// depth; the host's own without a profile.
pub fn device_options(opts: &RunOptions) -> vkgate_renderer::DeviceOptions {
    let mut d = crate::gate::profile::intersect::device_options(opts.profile.as_ref());
    if opts.jobs > 1 {
        // Each worker counts on its share of the cores only (its
        // recording threads spin on half of it at most).
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        d.cores = Some((cores / opts.jobs).max(1));
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_choice_survives_the_command_line() {
        for choice in [
            DeviceChoice::Default,
            DeviceChoice::Index(3),
            DeviceChoice::Name("llvmpipe".into()),
        ] {
            assert_eq!(DeviceChoice::parse(&device_arg(&choice)), choice);
        }
    }
}
