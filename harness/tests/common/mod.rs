//! Helpers shared by the harness's integration tests (`mod common;` in
//! each): the checkout, scratch folders, the `vkgate` binary with the
//! environment a test chooses, a run folder's records read through
//! vkgate-schema, and tests that say why they cannot run here.
//!
//! Each test binary compiles this module on its own and uses a part of it.

#![allow(dead_code)] // each test binary uses a different subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use vkgate_schema::{CaseResult, Results};

/// The checkout: the folder vkgate runs in, where `fixtures/` and
/// `reference-images/` lie.
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// `target/tmp/<test binary>-<name>`, untouched: this binary's own path,
/// so that binaries run at once (nextest) never share a folder.
pub fn scratch(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{}-{name}", env!("CARGO_CRATE_NAME")))
}

/// [`scratch`]`(name)`, emptied and created.
pub fn tmp(name: &str) -> PathBuf {
    let d = scratch(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// [`scratch`]`(name)`, removed and not created: for a run that must make
/// its folder itself.
pub fn tmp_path(name: &str) -> PathBuf {
    let d = scratch(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A path in the system's temporary folder, outside the checkout (the
/// target folder is inside it), removed and not created; the process id
/// keeps runs apart.
pub fn tmp_outside_checkout(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkgate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Copies the files and folders under `from` into `to` (made if missing).
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let dest = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &dest);
        } else {
            std::fs::copy(entry.path(), dest).unwrap();
        }
    }
}

/// What a test sets in vkgate's environment; the rest is inherited.
#[derive(Clone, Copy, Debug, Default)]
pub struct Env {
    /// `VK_DRIVER_FILES`: the Vulkan implementation; `None` leaves the
    /// loader's choice (lavapipe on CI).
    pub icd: Option<&'static str>,
    /// `XDG_RUNTIME_DIR=/tmp`: the loader and Mesa warn on every instance
    /// without it, so a test that reads stderr for vkgate's own warnings
    /// sets it.
    pub runtime_dir: bool,
}

impl Env {
    /// Everything inherited.
    pub const INHERITED: Env = Env {
        icd: None,
        runtime_dir: false,
    };
    /// `XDG_RUNTIME_DIR=/tmp`, the loader's choice of implementation.
    pub const QUIET_LOADER: Env = Env {
        icd: None,
        runtime_dir: true,
    };

    /// On the Vulkan implementation of this ICD file.
    pub fn on(icd: &'static str) -> Env {
        Env {
            icd: Some(icd),
            ..Env::INHERITED
        }
    }

    /// The `vkgate` binary in the checkout, with this environment.
    pub fn command(self) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_vkgate"));
        c.current_dir(root());
        if let Some(icd) = self.icd {
            c.env("VK_DRIVER_FILES", icd);
        }
        if self.runtime_dir {
            c.env("XDG_RUNTIME_DIR", "/tmp");
        }
        c
    }

    /// `vkgate ARGS` to its end, with this environment.
    pub fn run(self, args: &[&str]) -> Output {
        self.command().args(args).output().expect("run vkgate")
    }
}

/// The `vkgate` binary in the checkout, its environment inherited.
pub fn command() -> Command {
    Env::INHERITED.command()
}

/// `vkgate ARGS` in the checkout to its end, its environment inherited.
pub fn vkgate(args: &[&str]) -> Output {
    Env::INHERITED.run(args)
}

/// What the command said on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A run folder's `results.json`, as vkgate-schema reads it.
pub fn results(dir: &Path) -> Results {
    let path = dir.join("results.json");
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_slice(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The cases of a run folder's `results.json`.
pub fn cases(dir: &Path) -> Vec<CaseResult> {
    results(dir).cases
}

/// The case of `r` named `name`.
pub fn case<'a>(r: &'a Results, name: &str) -> &'a CaseResult {
    r.case(name).unwrap_or_else(|| panic!("no case {name}"))
}

/// A case's notes as one text, to look for a phrase in.
pub fn notes(c: &CaseResult) -> String {
    c.notes.join("\n")
}

/// Sends `SIG<sig>` to `pid` with kill(1).
pub fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill -{sig} {pid}");
}

/// Whether the `CI` variable is set (.ci/run sets it): a test that needs a
/// tool CI installs fails there when the tool is missing.
pub fn on_ci() -> bool {
    std::env::var_os("CI").is_some()
}

/// A libtest-mimic test that needs what this machine may lack (a tool, the
/// right to mount). With `lacking` `None` it runs `test`. Otherwise it is
/// ignored, the reason on stderr (and its failure if `--ignored` runs it
/// anyway: never a pass); on CI, where `ci_failure` is given, it fails with
/// that instead.
pub fn trial_needing(
    args: &libtest_mimic::Arguments,
    name: &str,
    lacking: Option<String>,
    ci_failure: Option<&str>,
    test: impl FnOnce() + Send + 'static,
) -> libtest_mimic::Trial {
    use libtest_mimic::Trial;
    let Some(why) = lacking else {
        return Trial::test(name, move || {
            test();
            Ok(())
        });
    };
    if let Some(failure) = ci_failure.filter(|_| on_ci()) {
        let failure = failure.to_owned();
        return Trial::test(name, move || Err(failure.into()));
    }
    if !args.list {
        eprintln!("{}: {name} ignored: {why}", env!("CARGO_CRATE_NAME"));
    }
    Trial::test(name, move || Err(format!("cannot run here: {why}").into())).with_ignored_flag(true)
}
