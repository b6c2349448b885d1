//! A run stopped by a signal, with real processes: SIGINT, SIGTERM and
//! SIGHUP stop it the same way (partial results, the hung case recorded as
//! interrupted and not rerun, exit 128 + the signal, within the grace), and
//! a worker never outlives its parent, even one killed with SIGKILL.
#![cfg(target_os = "linux")]

mod common;

use common::{command, results, signal, tmp_path};
use std::path::PathBuf;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// `vkgate run` of the faults suite's hanging case, with a timeout far
/// beyond the test's patience; returns once its worker is running.
#[allow(clippy::zombie_processes)] // the caller waits for it
fn start_hung_run(out: &PathBuf) -> (Child, u32) {
    let child = command()
        .args([
            "run",
            "fixtures/faults.toml",
            "--exact",
            "fault/hang/front/128x128/threads-1/msaa-1/pass-tiled",
            "--timeout",
            "120s",
            "--no-validation",
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start vkgate");
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(w) = children(child.id()).into_iter().next() {
            // Give the worker its case (the hang begins at once).
            std::thread::sleep(Duration::from_millis(1500));
            return (child, w);
        }
        assert!(Instant::now() < deadline, "no worker started");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The children of every thread of `pid` (workers are started from the
/// runner's job threads).
fn children(pid: u32) -> Vec<u32> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return vec![];
    };
    tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("children")).ok())
        .flat_map(|s| {
            s.split_whitespace()
                .filter_map(|p| p.parse().ok())
                .collect::<Vec<u32>>()
        })
        .collect()
}

/// Whether `pid` still runs (a zombie has ended).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, rest)| rest.trim_start().starts_with(|c| c != 'Z' && c != 'X'))
        })
        .unwrap_or(false)
}

fn wait_gone(pid: u32, within: Duration) -> bool {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        if !alive(pid) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    !alive(pid)
}

#[test]
fn every_stop_signal_ends_a_hung_run_with_partial_results() {
    for (sig, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let out = tmp_path(&sig.to_lowercase());
        let (mut run, worker) = start_hung_run(&out);
        let sent = Instant::now();
        signal(run.id(), sig);
        let status = loop {
            if let Some(s) = run.try_wait().unwrap() {
                break s;
            }
            assert!(
                sent.elapsed() < Duration::from_secs(10),
                "SIG{sig}: the run did not stop"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        // The grace is 1.5 s; the results are written after it.
        assert!(
            sent.elapsed() < Duration::from_secs(5),
            "SIG{sig}: {:?}",
            sent.elapsed()
        );
        assert_eq!(status.code(), Some(code), "SIG{sig}");
        assert!(
            wait_gone(worker, Duration::from_secs(2)),
            "SIG{sig}: worker left"
        );
        let r = results(&out);
        assert!(r.partial, "SIG{sig}");
        assert_eq!(
            r.interrupted.first().map(String::as_str),
            Some("fault/hang/front/128x128/threads-1/msaa-1/pass-tiled"),
            "SIG{sig}: {r:?}"
        );
        assert_eq!(r.cases.len(), 0, "not rerun, not a result");
    }
}

#[test]
fn a_worker_dies_with_its_parent_even_after_sigkill() {
    let out = tmp_path("kill");
    let (mut run, worker) = start_hung_run(&out);
    assert!(alive(worker));
    signal(run.id(), "KILL");
    let _ = run.wait();
    assert!(
        wait_gone(worker, Duration::from_secs(2)),
        "worker {worker} outlived its SIGKILLed parent by 2 s"
    );
}

/// The watchdog for every platform: a worker whose stdin ends (its parent
/// is gone, whatever ended it) leaves even in the middle of a hung case.
#[test]
fn a_worker_whose_stdin_ends_leaves_mid_case() {
    use std::io::{BufRead, BufReader, Write};
    let out = tmp_path("eof");
    std::fs::create_dir_all(&out).unwrap();
    let mut worker = command()
        .args([
            "__worker",
            "--suite",
            "fixtures/faults.toml",
            "--device",
            "0",
            "--validation",
            "off",
            "--references",
            "reference-images",
            "--repeat",
            "1",
            "--timeout-ms",
            "120000",
            "--out",
        ])
        .arg(&out)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start a worker");
    let mut lines = BufReader::new(worker.stdout.take().unwrap()).lines();
    let ready = lines.next().expect("a first line").unwrap();
    assert!(ready.contains("\"ready\""), "{ready}");
    let mut stdin = worker.stdin.take().unwrap();
    writeln!(
        stdin,
        "{{\"case\":\"fault/hang/front/128x128/threads-1/msaa-1/pass-tiled\",\"attempt\":0}}"
    )
    .unwrap();
    stdin.flush().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    assert!(worker.try_wait().unwrap().is_none(), "the case hangs");
    drop(stdin);
    let closed = Instant::now();
    let status = loop {
        if let Some(s) = worker.try_wait().unwrap() {
            break s;
        }
        assert!(
            closed.elapsed() < Duration::from_secs(2),
            "the worker outlived its stdin by 2 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(4), "WORKER_ORPHANED");
}

/// A stop while a rerun waits for the case sent ahead of it, with a skipped
/// case between the two: the case sent ahead is in flight (listed as
/// interrupted), not lost, and nothing is rerun or recorded.
#[test]
fn a_stop_behind_a_skip_keeps_the_case_sent_ahead() {
    let out = tmp_path("behind-skip");
    let mut run = command()
        .args([
            "run",
            "harness/tests/data/stop/behind-a-skip.toml",
            "--no-validation",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start vkgate");
    let deadline = Instant::now() + Duration::from_secs(60);
    while children(run.id()).is_empty() {
        assert!(Instant::now() < deadline, "no worker started");
        std::thread::sleep(Duration::from_millis(50));
    }
    // The flaky case fails at once; its rerun then waits for the hang.
    std::thread::sleep(Duration::from_millis(1500));
    signal(run.id(), "INT");
    let status = run.wait().expect("the run ends");
    assert_eq!(status.code(), Some(130));
    let r = results(&out);
    assert!(
        r.interrupted
            .iter()
            .any(|n| n == "fault/hang/front/128x128/threads-1/msaa-1/pass-tiled"),
        "{r:?}"
    );
    let recorded: Vec<&str> = r.cases.iter().map(|c| c.name.as_str()).collect();
    assert!(
        !recorded.iter().any(|n| n.starts_with("fault/hang/")),
        "a hung case recorded: {recorded:?}"
    );
}
