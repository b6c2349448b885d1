//! The worker process (`vkgate __worker`): creates the device once, then runs
//! the cases the parent sends, one at a time, caching scenes between them.
//! If the driver crashes or hangs, only this process dies.

use super::execute::{After, ExecOptions, Executor};
use super::protocol::{encode, Reply, Request, PREFIX};
use crate::suite::{LoadOptions, Suite};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Renderer, Validation};

pub struct WorkerArgs {
    pub suite: PathBuf,
    pub device: DeviceChoice,
    pub validation: Validation,
    pub exec: ExecOptions,
}

/// Runs the worker loop on stdin/stdout; returns the process exit code.
pub fn worker_main(args: WorkerArgs) -> i32 {
    let mut out = std::io::stdout().lock();
    let mut send = |reply: &Reply| {
        let _ = writeln!(out, "{PREFIX}{}", encode(reply));
        let _ = out.flush();
    };
    let suite = match Suite::load_with(
        &args.suite,
        LoadOptions {
            check_meshes: false,
        },
    ) {
        Ok(s) => s,
        Err(e) => {
            send(&Reply::Fatal(e.to_string()));
            return 2;
        }
    };
    let renderer = match Renderer::new(&args.device, args.validation) {
        Ok(r) => r,
        Err(e) => {
            send(&Reply::Fatal(format!("cannot create the device: {e}")));
            return 2;
        }
    };
    send(&Reply::Ready {
        device: renderer.info().name.clone(),
        validation: renderer.validation().map(str::to_string),
        sync_validation: renderer.sync_validation(),
    });
    let mut exec = Executor::new(renderer, args.exec);
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let req: Request = match serde_json::from_str(&line) {
            Ok(r) => r,
            Err(e) => {
                send(&Reply::Fatal(format!("bad request {line:?}: {e}")));
                return 2;
            }
        };
        let Some(case) = suite.case(&req.case) else {
            send(&Reply::Fatal(format!("no case named {}", req.case)));
            return 2;
        };
        let (result, after) = exec.run(&suite, case, req.attempt);
        send(&Reply::Result(Box::new(result)));
        if let After::Exit = after {
            return 3;
        }
    }
    0
}
