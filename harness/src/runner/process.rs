//! The parent's side of a worker process: spawn, send a case, wait for its
//! result within the case's timeout, and tell a crash (the process died) from
//! a timeout (no answer in time; the process is killed).

use super::protocol::{encode, Reply, Request, PREFIX};
use crate::results::schema::CaseResult;
use std::collections::VecDeque;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How to start a worker: the vkgate binary and its `__worker` arguments.
#[derive(Clone, Debug)]
pub struct WorkerCommand {
    pub exe: PathBuf,
    pub args: Vec<OsString>,
}

/// What became of a case sent to a worker.
pub enum Answer {
    Done(Box<CaseResult>),
    /// The worker died; the string says how (signal, exit code, stderr tail).
    Died(String),
    TimedOut,
}

const STDERR_TAIL: usize = 2048;

pub struct WorkerProcess {
    child: Child,
    stdin: ChildStdin,
    lines: Receiver<String>,
    stderr: Arc<Mutex<VecDeque<u8>>>,
}

impl WorkerProcess {
    /// Starts a worker and waits (up to `startup`) until its device is ready.
    pub fn spawn(cmd: &WorkerCommand, startup: Duration) -> Result<WorkerProcess, String> {
        let mut command = Command::new(&cmd.exe);
        command
            .args(&cmd.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        #[cfg(unix)]
        {
            // Own process group: a Ctrl-C at the terminal reaches the parent,
            // which stops cleanly, rather than killing workers mid-case.
            use std::os::unix::process::CommandExt;
            command.process_group(0);
            // Die with the parent, whatever kills it (Linux; elsewhere the
            // worker leaves when its stdin ends).
            #[cfg(target_os = "linux")]
            // SAFETY: prctl is async-signal-safe and touches no memory of
            // the parent; the closure runs between fork and exec.
            unsafe {
                command.pre_exec(|| {
                    if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        let mut child = command
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", cmd.exe.display()))?;
        crate::signals::register_worker(child.id());
        let (Some(stdin), Some(stdout), Some(mut stderr_pipe)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            return Err("worker pipes unavailable".into());
        };
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if let Some(msg) = line.strip_prefix(PREFIX) {
                    if tx.send(msg.to_string()).is_err() {
                        break;
                    }
                }
            }
        });
        let stderr = Arc::new(Mutex::new(VecDeque::with_capacity(STDERR_TAIL)));
        let tail = Arc::clone(&stderr);
        std::thread::spawn(move || {
            let mut buf = [0u8; 1024];
            while let Ok(n) = stderr_pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                let mut t = tail.lock().unwrap_or_else(|e| e.into_inner());
                t.extend(&buf[..n]);
                while t.len() > STDERR_TAIL {
                    t.pop_front();
                }
            }
        });
        let mut worker = WorkerProcess {
            child,
            stdin,
            lines,
            stderr,
        };
        match worker.lines.recv_timeout(startup) {
            Ok(line) => match serde_json::from_str::<Reply>(&line) {
                Ok(Reply::Ready { .. }) => Ok(worker),
                Ok(Reply::Fatal(why)) => {
                    worker.kill();
                    Err(why)
                }
                _ => {
                    worker.kill();
                    Err(format!("unexpected first message from a worker: {line}"))
                }
            },
            Err(RecvTimeoutError::Timeout) => {
                worker.kill();
                Err(format!("a worker did not start within {startup:?}"))
            }
            Err(RecvTimeoutError::Disconnected) => {
                let how = worker.reap();
                Err(format!("a worker died while starting: {how}"))
            }
        }
    }

    /// Sends one case and waits for its result.
    pub fn run(&mut self, case: &str, attempt: u32, timeout: Duration) -> Answer {
        let req = encode(&Request {
            case: case.to_string(),
            attempt,
        });
        if writeln!(self.stdin, "{req}")
            .and_then(|()| self.stdin.flush())
            .is_err()
        {
            return Answer::Died(self.reap());
        }
        match self.lines.recv_timeout(timeout) {
            Ok(line) => match serde_json::from_str::<Reply>(&line) {
                Ok(Reply::Result(r)) => Answer::Done(r),
                Ok(Reply::Fatal(why)) => {
                    self.kill();
                    Answer::Died(format!("worker gave up: {why}"))
                }
                Ok(Reply::Ready { .. }) | Err(_) => {
                    self.kill();
                    Answer::Died(format!("unreadable worker message: {line}"))
                }
            },
            Err(RecvTimeoutError::Timeout) => {
                self.kill();
                Answer::TimedOut
            }
            Err(RecvTimeoutError::Disconnected) => Answer::Died(self.reap()),
        }
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        crate::signals::unregister_worker(self.child.id());
    }

    /// Waits for a dead worker and describes how it ended.
    fn reap(&mut self) -> String {
        let status = self.child.wait();
        crate::signals::unregister_worker(self.child.id());
        // Give the stderr reader a moment to drain the pipe.
        std::thread::sleep(Duration::from_millis(20));
        let tail = {
            let t = self.stderr.lock().unwrap_or_else(|e| e.into_inner());
            String::from_utf8_lossy(&t.iter().copied().collect::<Vec<u8>>())
                .trim()
                .to_string()
        };
        let how = match status {
            Ok(s) => describe_exit(s),
            Err(e) => format!("cannot wait for the worker: {e}"),
        };
        let last = tail
            .lines()
            .rev()
            .take(3)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join(" / ");
        if last.is_empty() {
            how
        } else {
            format!("{how}; stderr: {last}")
        }
    }
}

impl Drop for WorkerProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

fn describe_exit(s: ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = s.signal() {
            let name = crate::signals::signal_name(sig)
                .map(|n| format!(" ({n})"))
                .unwrap_or_default();
            return format!("worker killed by signal {sig}{name}");
        }
    }
    match s.code() {
        Some(3) => "worker exited after losing the device".to_string(),
        Some(c) => format!("worker exited with status {c}"),
        None => "worker ended".to_string(),
    }
}
