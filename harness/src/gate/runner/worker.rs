//! The worker process (`vkgate __worker`): creates the device once, then runs
//! the cases the parent sends, one at a time, caching scenes between them.
//! If the driver crashes or hangs, only this process dies.

use super::execute::{After, ExecOptions, Executor};
use super::protocol::{encode, Reply, Request, PREFIX};
use crate::gate::suite::{LoadOptions, Suite};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use vkgate_renderer::{DeviceChoice, Renderer, Validation};

pub struct WorkerArgs {
    pub suite: PathBuf,
    pub device: DeviceChoice,
    pub validation: Validation,
    /// The target profile's paths (fences, D16 depth).
    pub device_options: vkgate_renderer::DeviceOptions,
    pub exec: ExecOptions,
}

/// Tells the parent the worker cannot go on (`why`), as the first line it
/// reads; returns the exit code to leave with.
pub fn fatal(why: &str) -> i32 {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{PREFIX}{}", encode(&Reply::Fatal(why.to_owned())));
    let _ = out.flush();
    vkgate_schema::exit::WORKER_FATAL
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
            max_cases: args.exec.inputs.max_cases,
        },
    ) {
        Ok(s) => s,
        Err(e) => {
            send(&Reply::Fatal(e.to_string()));
            return vkgate_schema::exit::WORKER_FATAL;
        }
    };
    let renderer = match Renderer::with_options(&args.device, args.validation, args.device_options)
    {
        Ok(r) => r,
        Err(e) => {
            send(&Reply::Fatal(format!("cannot create the device: {e}")));
            return vkgate_schema::exit::WORKER_FATAL;
        }
    };
    send(&Reply::Ready {
        device: renderer.info().name.clone(),
        index: renderer.info().index,
        uuid: renderer.info().uuid.clone(),
        validation: renderer.validation().map(str::to_string),
        sync_validation: renderer.sync_validation(),
    });
    let mut exec = Executor::new(renderer, args.exec);
    // Requests are read on their own thread, so that the end of stdin (the
    // parent died, however: SIGKILL included) ends this process even while
    // a case hangs in the driver.
    let (tx, requests) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                return;
            }
        }
        exit_now(vkgate_schema::exit::WORKER_ORPHANED);
    });
    for line in requests {
        let req: Request = match serde_json::from_str(&line) {
            Ok(r) => r,
            Err(e) => {
                send(&Reply::Fatal(format!("bad request {line:?}: {e}")));
                return vkgate_schema::exit::WORKER_FATAL;
            }
        };
        let Some(case) = suite.case(&req.case) else {
            send(&Reply::Fatal(format!("no case named {}", req.case)));
            return vkgate_schema::exit::WORKER_FATAL;
        };
        let (result, after) = exec.run(&suite, case, req.attempt);
        send(&Reply::Result {
            result: Box::new(result),
            exits: matches!(after, After::Exit),
        });
        if let After::Exit = after {
            // The device is lost or a frame wait timed out: the GPU may still
            // use what the renderer holds, so nothing is destroyed (no Drop,
            // no atexit handler of the driver): the reply is out, leave now.
            exit_now(vkgate_schema::exit::WORKER_DEVICE_GONE);
        }
    }
    0
}

/// Ends the process at once, without destructors or atexit handlers. Every
/// reply is flushed as it is sent; stdout is not touched here, as the main
/// thread holds its lock (the stdin watchdog calls this from its thread).
fn exit_now(code: i32) -> ! {
    #[cfg(unix)]
    // SAFETY: _exit takes any status and never returns; skipping every
    // destructor is the point (see the caller).
    unsafe {
        libc::_exit(code)
    }
    #[cfg(not(unix))]
    std::process::exit(code)
}
