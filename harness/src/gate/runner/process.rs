//! The parent's side of a worker process: spawn, send cases (the next one
//! while the last runs), wait for each result within its case's timeout,
//! and tell a crash (the process died) from a timeout (no answer in time;
//! the process is killed).

use super::protocol::{encode, Reply, Request, PREFIX};
use crate::gate::judge::Attempt;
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
    /// The result, and whether the worker exits after it.
    Done(Box<Attempt>, bool),
    /// The worker died; the string says how (signal, exit code, stderr tail).
    Died(String),
    TimedOut,
}

const STDERR_TAIL: usize = 2048;

/// Starts `command` from the launcher: one thread that lives as long as
/// this process. `PR_SET_PDEATHSIG` fires when the *thread* that started a
/// child ends, not the process, so a worker started from a job thread or a
/// test harness's thread would be killed when that thread finished, even
/// Why a worker could not be started: said as the reason of the case
/// that needed it, or of the run when none can start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("cannot start {}: {source}", exe.display())]
    Launch {
        exe: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("worker pipes unavailable")]
    Pipes,
    /// The worker's own reason (its suite or device could not be loaded).
    #[error("{0}")]
    Fatal(String),
    #[error("unexpected first message from a worker: {0}")]
    Unexpected(String),
    #[error("a worker did not start within {0:?}")]
    Timeout(Duration),
    #[error("a worker died while starting: {0}")]
    Died(String),
}

/// while another thread used it.
fn launch(command: Command) -> std::io::Result<Child> {
    type Request = (Command, mpsc::Sender<std::io::Result<Child>>);
    static LAUNCHER: Mutex<Option<mpsc::Sender<Request>>> = Mutex::new(None);
    let (reply, answer) = mpsc::channel();
    {
        let mut launcher = LAUNCHER.lock().unwrap_or_else(|e| e.into_inner());
        let requests = launcher.get_or_insert_with(|| {
            let (requests, queue) = mpsc::channel::<Request>();
            std::thread::spawn(move || {
                for (mut command, reply) in queue {
                    let _ = reply.send(command.spawn());
                }
            });
            requests
        });
        requests
            .send((command, reply))
            .map_err(|_| std::io::Error::other("the worker launcher is gone"))?;
    }
    answer
        .recv()
        .map_err(|_| std::io::Error::other("the worker launcher is gone"))?
}

pub struct WorkerProcess {
    child: Child,
    stdin: ChildStdin,
    lines: Receiver<String>,
    stderr: Arc<Mutex<VecDeque<u8>>>,
    /// Cases sent and not answered yet, in the order sent.
    sent: VecDeque<(String, u32)>,
    /// The device's index and UUID, once the worker is ready.
    device: Option<(usize, String)>,
}

impl WorkerProcess {
    /// Starts a worker and waits (up to `startup`) until its device is ready.
    pub fn spawn(cmd: &WorkerCommand, startup: Duration) -> Result<WorkerProcess, StartError> {
        WorkerProcess::start(cmd)?.ready(startup)
    }

    /// Starts a worker without waiting for it: several start side by side,
    /// and each is then waited for with [`WorkerProcess::ready`].
    pub fn start(cmd: &WorkerCommand) -> Result<WorkerProcess, StartError> {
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
        let mut child = launch(command).map_err(|source| StartError::Launch {
            exe: cmd.exe.clone(),
            source,
        })?;
        crate::signals::register_worker(child.id());
        let (Some(stdin), Some(stdout), Some(mut stderr_pipe)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            return Err(StartError::Pipes);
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
        Ok(WorkerProcess {
            child,
            stdin,
            lines,
            stderr,
            sent: VecDeque::new(),
            device: None,
        })
    }

    /// Waits (up to `startup`) until a started worker's device is ready.
    pub fn ready(mut self, startup: Duration) -> Result<WorkerProcess, StartError> {
        match self.lines.recv_timeout(startup) {
            Ok(line) => match serde_json::from_str::<Reply>(&line) {
                Ok(Reply::Ready { index, uuid, .. }) => {
                    self.device = Some((index, uuid));
                    Ok(self)
                }
                Ok(Reply::Fatal(why)) => {
                    self.kill();
                    Err(StartError::Fatal(why))
                }
                _ => {
                    self.kill();
                    Err(StartError::Unexpected(line))
                }
            },
            Err(RecvTimeoutError::Timeout) => {
                self.kill();
                Err(StartError::Timeout(startup))
            }
            Err(RecvTimeoutError::Disconnected) => {
                let how = self.reap();
                Err(StartError::Died(how))
            }
        }
    }

    /// The index and UUID of the device the worker created (`None` until
    /// it is ready).
    pub fn device(&self) -> Option<(usize, &str)> {
        self.device.as_ref().map(|(i, u)| (*i, u.as_str()))
    }

    /// Queues a case. The worker runs the cases it is sent one after the
    /// other, in the order sent, so a case sent while another runs starts
    /// the moment that one's result is written: the worker does not wait
    /// for the parent between the two. A closed pipe (the worker is gone)
    /// is left for [`WorkerProcess::answer`] to report.
    pub fn send(&mut self, case: &str, attempt: u32) {
        let req = encode(&Request {
            case: case.to_string(),
            attempt,
        });
        let _ = writeln!(self.stdin, "{req}").and_then(|()| self.stdin.flush());
        self.sent.push_back((case.to_string(), attempt));
    }

    /// The cases sent and not answered yet, oldest (the one running) first.
    pub fn sent(&self) -> impl Iterator<Item = (&str, u32)> {
        self.sent.iter().map(|(c, a)| (c.as_str(), *a))
    }

    /// Whether `case`'s `attempt` was sent and is not answered yet.
    pub fn has_sent(&self, case: &str, attempt: u32) -> bool {
        self.sent.iter().any(|(c, a)| c == case && *a == attempt)
    }

    /// Waits up to `timeout` for the result of the oldest case sent, the
    /// one the worker is running: a death or a hang is that case's. A
    /// worker that died or was killed has run none of the cases queued
    /// behind it.
    pub fn answer(&mut self, timeout: Duration) -> Answer {
        let Some((case, attempt)) = self.sent.pop_front() else {
            return Answer::Died(
                "internal error: waited for a worker that was sent nothing".into(),
            );
        };
        match self.lines.recv_timeout(timeout) {
            Ok(line) => match serde_json::from_str::<Reply>(&line) {
                Ok(Reply::Result { result, exits }) if result.name() == case => {
                    Answer::Done(result, exits)
                }
                Ok(Reply::Result { result: r, .. }) => {
                    self.kill();
                    Answer::Died(format!(
                        "the worker answered for {} while {case} (attempt {attempt}) was running",
                        r.name()
                    ))
                }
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

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use vkgate_schema::Outcome;

    fn line(reply: &Reply) -> String {
        format!("{PREFIX}{}", encode(reply))
    }

    fn result(case: &str) -> String {
        line(&Reply::Result {
            result: Box::new(Attempt::new(case, Outcome::Pass)),
            exits: false,
        })
    }

    /// A worker played by the shell: ready at once, then for each request
    /// the reply `answers` gives in turn (`die` exits instead).
    fn worker(answers: &[&str]) -> WorkerProcess {
        let ready = line(&Reply::Ready {
            device: "script".into(),
            index: 0,
            uuid: "0".into(),
            validation: None,
            sync_validation: false,
        });
        let mut script = format!("echo '{ready}'\n");
        for a in answers {
            script.push_str("read -r request || exit 0\n");
            match *a {
                "die" => script.push_str("exit 9\n"),
                case => script.push_str(&format!("echo '{}'\n", result(case))),
            }
        }
        script.push_str("sleep 5\n");
        let cmd = WorkerCommand {
            exe: "sh".into(),
            args: vec!["-c".into(), script.into()],
        };
        WorkerProcess::spawn(&cmd, Duration::from_secs(10)).expect("the script starts")
    }

    fn name(a: Answer) -> String {
        match a {
            Answer::Done(r, _) => r.name().to_owned(),
            Answer::Died(how) => format!("died: {how}"),
            Answer::TimedOut => "timed out".into(),
        }
    }

    #[test]
    fn cases_sent_ahead_are_answered_in_the_order_sent() {
        let mut w = worker(&["a", "b", "c"]);
        w.send("a", 0);
        w.send("b", 0);
        assert_eq!(w.sent().collect::<Vec<_>>(), [("a", 0), ("b", 0)]);
        assert_eq!(name(w.answer(Duration::from_secs(5))), "a");
        w.send("c", 1);
        assert_eq!(name(w.answer(Duration::from_secs(5))), "b");
        assert_eq!(name(w.answer(Duration::from_secs(5))), "c");
        assert_eq!(w.sent().count(), 0);
    }

    #[test]
    fn a_death_is_the_running_case_s_and_leaves_the_queued_one_unanswered() {
        let mut w = worker(&["a", "die"]);
        w.send("a", 0);
        w.send("b", 0);
        w.send("c", 0);
        assert_eq!(name(w.answer(Duration::from_secs(5))), "a");
        let b = name(w.answer(Duration::from_secs(5)));
        assert!(b.starts_with("died: worker exited with status 9"), "{b}");
        // c never ran: the caller sends it again, to a fresh worker.
        assert_eq!(w.sent().collect::<Vec<_>>(), [("c", 0)]);
    }

    #[test]
    fn an_answer_for_another_case_is_not_taken_for_the_running_one() {
        let mut w = worker(&["b"]);
        w.send("a", 0);
        let a = name(w.answer(Duration::from_secs(5)));
        assert!(
            a.contains("answered for b while a (attempt 0) was running"),
            "{a}"
        );
    }

    #[test]
    fn a_hang_is_the_running_case_s() {
        let mut w = worker(&["a"]);
        w.send("a", 0);
        w.send("b", 0);
        assert_eq!(name(w.answer(Duration::from_secs(5))), "a");
        assert_eq!(name(w.answer(Duration::from_millis(300))), "timed out");
    }
}
