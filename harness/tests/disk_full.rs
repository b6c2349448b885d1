//! A run whose disk fills: the journal keeps only whole lines, the run
//! stops with the OS's reason, and once space is back `report` rebuilds the
//! cases that finished, marked incomplete.
//!
//! Two real write errors, from the kernel: a small tmpfs that fills up
//! (ENOSPC; needs the right to mount, which root on CI has), and, always, a
//! file-size limit (`RLIMIT_FSIZE`, EFBIG) that makes the journal's append
//! fail part-way, as a full disk does.
//!
//! Where no tmpfs can be mounted the two tests that need one show as
//! ignored, with the reason on stderr (the file-size test makes the same
//! partial write happen), never as passed: libtest-mimic decides at run
//! time, which `#[ignore]` cannot.

#[cfg(target_os = "linux")]
mod common;

#[cfg(not(target_os = "linux"))]
fn main() {}

#[cfg(target_os = "linux")]
fn main() {
    use libtest_mimic::{Arguments, Trial};
    let args = Arguments::from_args();
    let mount = cannot_mount_a_tmpfs();
    let needs_mount =
        |name: &str, test: fn()| common::trial_needing(&args, name, mount.clone(), None, test);
    let trials = vec![
        Trial::test(
            "a_file_size_limit_stops_the_run_naming_efbig_and_keeps_whole_lines",
            || {
                linux::a_file_size_limit_stops_the_run_naming_efbig_and_keeps_whole_lines();
                Ok(())
            },
        ),
        Trial::test(
            "a_single_shot_command_out_of_room_exits_with_the_environment_status",
            || {
                linux::a_single_shot_command_out_of_room_exits_with_the_environment_status();
                Ok(())
            },
        ),
        needs_mount(
            "a_full_tmpfs_stops_the_run_naming_enospc_and_keeps_whole_lines",
            linux::a_full_tmpfs_stops_the_run_naming_enospc_and_keeps_whole_lines,
        ),
        needs_mount(
            "a_read_only_folder_is_refused_naming_erofs_not_a_missing_file",
            linux::a_read_only_folder_is_refused_naming_erofs_not_a_missing_file,
        ),
    ];
    libtest_mimic::run(&args, trials).exit();
}

/// Why no tmpfs can be mounted here, found by mounting (and unmounting) a
/// small one; `None` when one can.
#[cfg(target_os = "linux")]
fn cannot_mount_a_tmpfs() -> Option<String> {
    use std::process::Command;
    let probe = common::scratch("mount-probe");
    let _ = Command::new("umount").arg(&probe).output();
    if let Err(e) = std::fs::create_dir_all(&probe) {
        return Some(format!("cannot make {}: {e}", probe.display()));
    }
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=4k", "tmpfs"])
        .arg(&probe)
        .output();
    match mounted {
        Ok(o) if o.status.success() => {
            let _ = Command::new("umount").arg(&probe).status();
            None
        }
        Ok(o) => Some(format!(
            "cannot mount a tmpfs here (needs root with CAP_SYS_ADMIN): {}; \
             the RLIMIT_FSIZE test covers the partial write",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Some(format!("cannot run mount: {e}")),
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use super::common::{scratch, Env};
    use std::os::unix::process::CommandExt;
    use std::path::{Path, PathBuf};
    use std::process::{Command, Output};
    use vkgate_schema::JournalLine;

    const CASES: &str = "box/front/256x256/threads-1";
    const PLANNED: usize = 28;

    /// vkgate with `XDG_RUNTIME_DIR` set: `report`'s stderr must hold no warning.
    fn vkgate() -> Command {
        Env::QUIET_LOADER.command()
    }

    fn run_into(out: &Path, file_size_limit: Option<u64>) -> Output {
        let mut c = vkgate();
        c.args(["run", CASES, "--jobs", "1", "--no-validation", "--out"])
            .arg(out);
        if let Some(limit) = file_size_limit {
            limit_file_size(&mut c, limit);
        }
        c.output().expect("start vkgate")
    }

    /// Makes `c` run with files limited to `limit` bytes (`RLIMIT_FSIZE`).
    fn limit_file_size(c: &mut Command, limit: u64) {
        // SAFETY: between fork and exec only async-signal-safe calls are
        // made (setrlimit, signal), and nothing is allocated.
        unsafe {
            c.pre_exec(move || {
                let lim = libc::rlimit {
                    rlim_cur: limit,
                    rlim_max: limit,
                };
                if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // A write past the limit then fails with EFBIG instead of
                // killing the process with SIGXFSZ (the ignored disposition
                // survives exec, into the workers too).
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                Ok(())
            });
        }
    }

    /// `report` of `out` under a file-size limit its files exceed.
    fn report_with_limit(out: &Path, limit: u64) -> Output {
        let mut c = vkgate();
        c.arg("report").arg(out);
        limit_file_size(&mut c, limit);
        c.output().expect("start vkgate")
    }

    /// The machine's failure is not a usage error: a single-shot command
    /// that cannot write for lack of room exits 5 and says it was the
    /// environment, while `run` under the same limit keeps SPEC's 2.
    pub fn a_single_shot_command_out_of_room_exits_with_the_environment_status() {
        let out = super::common::tmp_path("report-fsize");
        let run = run_into(&out, None);
        assert_eq!(
            run.status.code(),
            Some(0),
            "{}",
            super::common::stderr(&run)
        );
        let report = report_with_limit(&out, 2048);
        let stderr = String::from_utf8_lossy(&report.stderr);
        assert_eq!(
            report.status.code(),
            Some(vkgate_schema::exit::ENVIRONMENT),
            "{stderr}"
        );
        assert!(
            stderr.starts_with("vkgate: environment failure: ")
                && stderr.contains("File too large (os error 27)")
                && stderr.lines().count() == 1,
            "{stderr}"
        );
        // With room, the same command rebuilds the folder.
        let again = vkgate().arg("report").arg(&out).output().unwrap();
        assert_eq!(
            again.status.code(),
            Some(0),
            "{}",
            super::common::stderr(&again)
        );
    }

    /// Every line of the journal is whole (ends with a newline) and parses as
    /// a journal line.
    fn assert_whole_lines(journal: &Path) -> usize {
        let bytes = std::fs::read(journal).expect("journal");
        assert!(
            bytes.ends_with(b"\n"),
            "journal ends in a torn line: {:?}",
            String::from_utf8_lossy(&bytes[bytes.len().saturating_sub(80)..])
        );
        let text = String::from_utf8(bytes).expect("utf-8");
        for (i, line) in text.lines().enumerate() {
            JournalLine::parse(line)
                .unwrap_or_else(|e| panic!("line {} does not parse: {e}", i + 1));
        }
        text.lines().count()
    }

    /// `report` of the stopped run, with space back: the finished cases, marked
    /// incomplete, and no warning about a torn record.
    fn assert_report_rebuilds(out: &Path, lines: usize) {
        let report = vkgate().arg("report").arg(out).output().unwrap();
        let stderr = String::from_utf8_lossy(&report.stderr);
        assert!(!stderr.contains("warning"), "{stderr}");
        let summary = std::fs::read_to_string(out.join("summary.md")).expect("summary.md");
        let cases = lines - 1; // the header
        assert!(
            summary.starts_with(&format!(
                "# vkgate: incomplete: {cases} cases of {PLANNED} planned"
            )),
            "{summary}"
        );
        assert_eq!(
            report.status.code(),
            Some(1),
            "an incomplete run never passes"
        );
    }

    pub fn a_file_size_limit_stops_the_run_naming_efbig_and_keeps_whole_lines() {
        let out = super::common::tmp_path("fsize");
        // Past the header and several cases, short of the 28: the journal's
        // append fails part-way. (Pictures above it are not kept, with a note.)
        const LIMIT: u64 = 12 * 1024;
        let run = run_into(&out, Some(LIMIT));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("the run stopped: failed to append to")
                && stderr.contains("File too large (os error 27)"),
            "{stderr}"
        );
        let journal = out.join("results.jsonl");
        assert!(std::fs::metadata(&journal).unwrap().len() <= LIMIT);
        let lines = assert_whole_lines(&journal);
        assert!((3..=PLANNED).contains(&lines), "{lines} lines");
        assert_report_rebuilds(&out, lines);
    }

    /// Unmounts on drop, so that a failed assertion leaves no mount behind.
    struct Tmpfs(PathBuf);

    impl Drop for Tmpfs {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }

    /// Mounts a tmpfs of `size` at `mount` (`main` found that one can be), to
    /// be unmounted when the result drops.
    fn mount_tmpfs(mount: &Path, size: &str) -> Tmpfs {
        let _ = Command::new("umount").arg(mount).output();
        std::fs::create_dir_all(mount).unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(mount)
            .output()
            .expect("run mount");
        assert!(
            o.status.success(),
            "mount a tmpfs at {}: {}",
            mount.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        Tmpfs(mount.to_path_buf())
    }

    pub fn a_full_tmpfs_stops_the_run_naming_enospc_and_keeps_whole_lines() {
        let mount = scratch("tmpfs");
        let _unmount = mount_tmpfs(&mount, "120k");
        let out = mount.join("run");
        let run = run_into(&out, None);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("No space left on device (os error 28)"),
            "{stderr}"
        );
        let lines = assert_whole_lines(&out.join("results.jsonl"));
        assert!((1..=PLANNED).contains(&lines), "{lines} lines");
        // Still full: `report` cannot write its files, and says that the
        // machine, not the input, failed (exit 5).
        let full = vkgate().arg("report").arg(&out).output().unwrap();
        let said = String::from_utf8_lossy(&full.stderr);
        assert_eq!(
            full.status.code(),
            Some(vkgate_schema::exit::ENVIRONMENT),
            "{said}"
        );
        assert!(
            said.contains("vkgate: environment failure: ")
                && said.contains("No space left on device (os error 28)"),
            "{said}"
        );
        // Space back: the pictures were what filled it.
        std::fs::remove_dir_all(out.join("pictures")).unwrap();
        let _ = std::fs::remove_dir_all(out.join("actual"));
        assert_report_rebuilds(&out, lines);
    }

    pub fn a_read_only_folder_is_refused_naming_erofs_not_a_missing_file() {
        let mount = scratch("read-only");
        let _unmount = mount_tmpfs(&mount, "64k");
        let ok = |c: &mut Command| c.output().is_ok_and(|o| o.status.success());
        std::fs::create_dir(mount.join("run")).unwrap();
        assert!(ok(Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&mount)));
        for out in [mount.join("run"), mount.join("new")] {
            let run = run_into(&out, None);
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert_eq!(run.status.code(), Some(2), "{stderr}");
            assert!(
                stderr.contains("cannot ")
                    && stderr.contains("the run folder: Read-only file system (os error 30)")
                    && !stderr.contains("remove"),
                "{stderr}"
            );
        }
    }
}
