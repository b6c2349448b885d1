//! Stopping a run on SIGINT, SIGTERM or SIGHUP, the same way for all three
//! (a terminal's Ctrl-C, CI cancellation and `timeout(1)`, a closed
//! terminal): the run stops taking cases, the cases in flight get a short
//! grace and are then killed, results.json is written marked partial, and
//! the exit status is 128 + the signal (130, 143, 129). A second signal
//! kills the workers at once.
//!
//! signal-hook's handler only records the signal (all a handler may safely
//! do); a watcher thread reads what it recorded and acts on it. Workers are registered here by process group
//! so that the watcher can kill them; they also die with their parent on
//! their own (`PR_SET_PDEATHSIG` on Linux, and end of stdin everywhere:
//! see `runner::process`).

use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The first signal received (0: none).
static FIRST: AtomicI32 = AtomicI32::new(0);
/// How many were received.
static COUNT: AtomicU32 = AtomicU32::new(0);
/// The process groups of the live workers.
static WORKERS: Mutex<Option<HashSet<u32>>> = Mutex::new(None);

/// How long the cases in flight may take to finish after the first signal.
pub const GRACE: Duration = Duration::from_millis(1500);

/// Records a signal received (the watcher thread acts on it).
fn record(sig: i32) {
    let _ = FIRST.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
    COUNT.fetch_add(1, Ordering::SeqCst);
}

/// Installs the handlers, and a watcher thread that sets `interrupted` on
/// the first signal and kills the workers after [`GRACE`] or on a second
/// signal, until `done` is set.
pub fn install(interrupted: Arc<AtomicBool>, done: Arc<AtomicBool>) {
    #[cfg(unix)]
    let mut signals = {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        match signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            Ok(s) => Some(s),
            Err(e) => {
                crate::errln!("vkgate: warning: cannot watch for signals: {e}");
                None
            }
        }
    };
    #[cfg(not(unix))]
    {
        let _ = ctrlc::set_handler(|| record(2));
    }
    std::thread::spawn(move || {
        let mut deadline: Option<Instant> = None;
        let mut second: Option<Instant> = None;
        while !done.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(20));
            #[cfg(unix)]
            for sig in signals.iter_mut().flat_map(|s| s.pending()) {
                record(sig);
            }
            let n = COUNT.load(Ordering::SeqCst);
            if n == 0 {
                continue;
            }
            if deadline.is_none() {
                crate::errln!(
                    "\nvkgate: {}: stopping; the cases in flight get {:.1} s, then results are written",
                    name(FIRST.load(Ordering::SeqCst)),
                    GRACE.as_secs_f64()
                );
                interrupted.store(true, Ordering::SeqCst);
                deadline = Some(Instant::now() + GRACE);
            }
            if n >= 2 || deadline.is_some_and(|d| Instant::now() >= d) {
                kill_workers();
            }
            // A case that runs in this process (--no-isolation) cannot be
            // killed: a second signal then ends the process a second later.
            if n >= 2 {
                let since = *second.get_or_insert_with(Instant::now);
                if since.elapsed() >= Duration::from_secs(1) {
                    let sig = FIRST.load(Ordering::SeqCst);
                    crate::errln!(
                        "vkgate: {}: exiting now; `vkgate report` rebuilds the results from the journal",
                        name(sig)
                    );
                    std::process::exit(exit_code(sig));
                }
            }
        }
    });
}

/// The signal that stopped the run, if one did.
pub fn received() -> Option<i32> {
    match FIRST.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The exit status of a run stopped by `sig`: 128 + its number.
pub fn exit_code(sig: i32) -> i32 {
    128 + sig
}

/// The name of a signal vkgate meets (stopping a run, or ending a worker).
pub fn signal_name(sig: i32) -> Option<&'static str> {
    Some(match sig {
        1 => "SIGHUP",
        2 => "SIGINT",
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        15 => "SIGTERM",
        _ => return None,
    })
}

fn name(sig: i32) -> &'static str {
    signal_name(sig).unwrap_or("a signal")
}

/// Records a live worker (the leader of its own process group).
pub fn register_worker(pid: u32) {
    let mut w = WORKERS.lock().unwrap_or_else(|e| e.into_inner());
    w.get_or_insert_with(HashSet::new).insert(pid);
}

pub fn unregister_worker(pid: u32) {
    let mut w = WORKERS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(set) = w.as_mut() {
        set.remove(&pid);
    }
}

/// Kills every registered worker's process group.
fn kill_workers() {
    let pids: Vec<u32> = WORKERS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .as_ref()
        .map(|s| s.iter().copied().collect())
        .unwrap_or_default();
    #[cfg(unix)]
    for pid in pids {
        if let Ok(pid) = libc::pid_t::try_from(pid) {
            // SAFETY: a plain kill(2) of a process group we started.
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
        }
    }
    #[cfg(not(unix))]
    let _ = pids;
}

#[cfg(test)]
mod tests {
    #[test]
    fn exit_codes_follow_the_shell_convention() {
        assert_eq!(super::exit_code(2), 130);
        assert_eq!(super::exit_code(15), 143);
        assert_eq!(super::exit_code(1), 129);
    }
}
