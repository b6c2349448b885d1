//! Owning a run folder for the length of a run: an OS advisory lock on the
//! folder, with a marker file (`.vkgate-run`, the owner's PID) that makes it
//! a run folder, so that two runs into one `--out` cannot
//! destroy each other, and a refusal to write into a folder that is not a
//! run folder, so that `--out` never deletes a user's files.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The marker that makes a folder a vkgate run folder; it holds the PID of
/// the run that last owned it.
pub const MARKER: &str = ".vkgate-run";

/// Why a run may not write into a folder.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ClaimError {
    #[error("{}: not a vkgate run folder (no {MARKER}) and not empty: refusing to write into it; choose another --out", .0.display())]
    Foreign(PathBuf),
    #[error("{}: holds an earlier run; --force replaces it", .0.display())]
    Earlier(PathBuf),
    #[error("{}: in use by another vkgate run (pid {pid})", .dir.display())]
    InUse { dir: PathBuf, pid: String },
    #[error("{}: cannot {action} the run folder: {why}", .dir.display())]
    Io {
        dir: PathBuf,
        action: &'static str,
        why: String,
    },
}

/// A claimed run folder; the lock is held until this is dropped.
#[derive(Debug)]
pub struct Claim {
    _file: File,
    /// The folder, open: its lock is the claim.
    _folder: File,
}

/// Claims `dir` for this run: creates it if missing; refuses a non-empty
/// folder without the marker, an earlier run's folder unless `force`, and a
/// folder another run holds.
///
/// The lock is taken on the folder itself, first, before anything is
/// looked at: two runs started at once then never both pass the checks,
/// and the loser always learns that the folder is in use (a lock on the
/// marker alone left windows where the loser saw a half-made marker as a
/// foreign file or an earlier run).
pub fn claim(dir: &Path, force: bool) -> Result<Claim, ClaimError> {
    let io = |action: &'static str| {
        move |e: std::io::Error| ClaimError::Io {
            dir: dir.to_owned(),
            action,
            why: e.to_string(),
        }
    };
    std::fs::create_dir_all(dir).map_err(io("create"))?;
    let folder = File::open(dir).map_err(io("open"))?;
    let marker = dir.join(MARKER);
    if !try_lock(&folder) {
        return Err(ClaimError::InUse {
            dir: dir.to_owned(),
            pid: holder_pid(&marker),
        });
    }
    let existed = marker.is_file();
    if !existed {
        let empty = std::fs::read_dir(dir).map_err(io("read"))?.next().is_none();
        if !empty {
            return Err(ClaimError::Foreign(dir.to_owned()));
        }
    }
    if existed && !force {
        return Err(ClaimError::Earlier(dir.to_owned()));
    }
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&marker)
        .map_err(io("mark"))?;
    file.set_len(0).map_err(io("mark"))?;
    file.rewind().map_err(io("mark"))?;
    writeln!(file, "{}", std::process::id()).map_err(io("mark"))?;
    file.sync_all().map_err(io("mark"))?;
    Ok(Claim {
        _file: file,
        _folder: folder,
    })
}

/// Whether [`claim`] would refuse `dir` now, creating and marking nothing:
/// the workers a refused run starts early would only disturb the run that
/// holds the folder. A look, not a claim: the answer may change before
/// [`claim`] is called, which decides.
pub fn would_refuse(dir: &Path, force: bool) -> bool {
    let Ok(folder) = File::open(dir) else {
        return false; // absent: `claim` creates it
    };
    // The probe's lock is released when `folder` closes, at the return.
    if !try_lock(&folder) {
        return true;
    }
    if dir.join(MARKER).is_file() {
        return !force;
    }
    std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some())
}

/// The PID in the holder's marker. The holder writes it right after taking
/// the lock: a loser that looks in between waits a moment for it.
fn holder_pid(marker: &Path) -> String {
    for _ in 0..50 {
        let mut pid = String::new();
        if let Ok(mut f) = File::open(marker) {
            let _ = f.read_to_string(&mut pid);
        }
        let pid = pid.trim();
        if !pid.is_empty() {
            return pid.to_string();
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    "unknown".to_string()
}

/// An exclusive, non-blocking advisory lock, released when the file closes
/// (or the process dies).
fn try_lock(file: &File) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd;
        // SAFETY: flock on a file descriptor this process owns and keeps open.
        unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) == 0 }
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vkgate-claim-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_new_folder_is_claimed_an_earlier_run_needs_force() {
        let d = dir("new");
        drop(claim(&d, false).unwrap());
        assert_eq!(
            claim(&d, false).unwrap_err(),
            ClaimError::Earlier(d.clone())
        );
        drop(claim(&d, true).unwrap());
    }

    #[test]
    fn a_foreign_folder_is_refused_and_left_alone() {
        let d = dir("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("summary.md"), "mine").unwrap();
        assert_eq!(claim(&d, true).unwrap_err(), ClaimError::Foreign(d.clone()));
        assert_eq!(
            std::fs::read_to_string(d.join("summary.md")).unwrap(),
            "mine"
        );
    }

    #[test]
    fn would_refuse_says_what_claim_would_and_leaves_the_folder_alone() {
        let d = dir("would");
        assert!(!would_refuse(&d, false), "absent");
        assert!(!d.exists(), "a look creates nothing");
        std::fs::create_dir_all(&d).unwrap();
        assert!(!would_refuse(&d, false), "empty");
        let held = claim(&d, false).unwrap();
        assert!(would_refuse(&d, true), "held");
        drop(held);
        assert!(would_refuse(&d, false), "an earlier run without --force");
        assert!(!would_refuse(&d, true), "an earlier run with --force");
        drop(claim(&d, true).unwrap());
        let f = dir("would-foreign");
        std::fs::create_dir_all(&f).unwrap();
        std::fs::write(f.join("notes.txt"), "mine").unwrap();
        assert!(would_refuse(&f, true), "foreign");
    }

    #[test]
    fn a_held_folder_names_its_holder() {
        let d = dir("held");
        let held = claim(&d, false).unwrap();
        match claim(&d, true) {
            Err(ClaimError::InUse { pid, .. }) => assert_eq!(pid, std::process::id().to_string()),
            other => panic!("{other:?}"),
        }
        drop(held);
        drop(claim(&d, true).unwrap());
    }
}
