//! The bodies of the subcommands, one file each; `crate::cli` holds only
//! their clap definitions and the dispatch. Every error that reaches the
//! user names the file and the problem, and exits with the status it
//! carries (2 for usage and input errors).

pub mod accuracy;
pub mod bench;
pub mod bless;
pub mod calibrate;
pub mod devices;
pub mod envelope;
pub mod gen_mesh;
pub mod list;
pub mod load_bench;
pub mod merge;
pub mod render;
pub mod report;
pub mod run;
pub mod worker;

use crate::gate::runner;
use crate::gate::suite::Shard;
use clap::Args;
use std::path::{Path, PathBuf};
use vkgate_schema::exit;

#[derive(Args, Debug, Clone)]
pub struct SelectArgs {
    /// A suite manifest (`*.toml`) and/or name filters (substrings; `re:` for a regex).
    pub args: Vec<String>,
    /// Filters must match whole case names.
    #[arg(long)]
    pub exact: bool,
    /// Leave out cases containing this (repeatable).
    #[arg(long)]
    pub skip: Vec<String>,
    /// Run only shard I of N (`I/N`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Accept a selection that matches no case (by default an error, so
    /// that a mistyped filter cannot pass a gate by running nothing).
    #[arg(long)]
    pub allow_empty: bool,
    #[command(flatten)]
    pub profile: ProfileArgs,
}

/// A target device described by a Khronos Vulkan profile (README, "Target
/// profiles").
#[derive(Args, Debug, Clone, Default)]
pub struct ProfileArgs {
    /// Run as this target would, as far as the host can: a profile in the
    /// Khronos Vulkan Profiles JSON schema (e.g. ci/profiles/VP_ANDROID_baseline_2022.json).
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
    /// Which profile of the file, when it holds several.
    #[arg(long, value_name = "NAME", requires = "profile")]
    pub profile_name: Option<String>,
}

impl ProfileArgs {
    pub fn load(&self) -> Result<Option<crate::gate::profile::TargetProfile>, CommandError> {
        self.profile
            .as_deref()
            .map(|p| crate::gate::profile::load(p, self.profile_name.as_deref()))
            .transpose()
            .map_err(|e| CommandError::usage(e.to_string()))
    }
}

/// Timed frames per case at most: every frame's picture is kept to check
/// that repeats agree, so memory grows with it.
pub(crate) const MAX_REPEAT: u32 = 1000;

/// What kind of failure ended a command: it decides the exit status, and
/// the message says which it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// Bad arguments or input: a file's content, a missing file, an
    /// unsupported configuration. Exit status 2.
    Usage,
    /// The machine failed the command: out of space, a read-only folder, a
    /// file-size or quota limit, an I/O error.
    Environment,
    /// The Vulkan device was lost or stopped answering.
    Device,
}

/// OS errors that are the machine's state, not the input's: ENOSPC,
/// EROFS, EDQUOT, EFBIG, EIO.
const ENVIRONMENT_ERRNOS: [i32; 5] = [28, 30, 122, 27, 5];

impl Failure {
    /// The failure an error's chain of causes shows: the first I/O error of
    /// the machine's or device failure found, else a usage error.
    pub fn of(e: &(dyn std::error::Error + 'static)) -> Failure {
        let mut cause = Some(e);
        while let Some(c) = cause {
            if let Some(io) = c.downcast_ref::<std::io::Error>() {
                if io
                    .raw_os_error()
                    .is_some_and(|n| ENVIRONMENT_ERRNOS.contains(&n))
                {
                    return Failure::Environment;
                }
            }
            if let Some(r) = c.downcast_ref::<vkgate_renderer::RenderError>() {
                if matches!(
                    r,
                    vkgate_renderer::RenderError::DeviceLost(_)
                        | vkgate_renderer::RenderError::Timeout(_)
                ) {
                    return Failure::Device;
                }
            }
            cause = c.source();
        }
        Failure::Usage
    }

    /// The exit status: single-shot commands tell the machine's and the
    /// device's failures apart (README, "Exit status"); `run` and the
    /// commands that run suites keep SPEC's 2.
    pub fn exit_code(self, single_shot: bool) -> i32 {
        match (self, single_shot) {
            (Failure::Environment, true) => exit::ENVIRONMENT,
            (Failure::Device, true) => exit::DEVICE_FAILED,
            _ => exit::USAGE,
        }
    }
}

/// Why a command could not do its work: printed as one line (with the
/// chain of causes the error carries), with the exit status its failure
/// gives.
#[derive(Debug)]
pub struct CommandError {
    message: String,
    failure: Failure,
}

impl CommandError {
    /// A usage or input error: exit status 2.
    pub fn usage(message: impl Into<String>) -> CommandError {
        CommandError {
            message: message.into(),
            failure: Failure::Usage,
        }
    }

    pub fn failure(&self) -> Failure {
        self.failure
    }

    /// The exit status the error ends a command with.
    pub fn exit_code(&self, single_shot: bool) -> i32 {
        self.failure.exit_code(single_shot)
    }
}

/// The message, after what kind of failure it was when that is not the
/// input's: "environment failure: …", "device failure: …".
impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.failure {
            Failure::Usage => f.write_str(&self.message),
            Failure::Environment => write!(f, "environment failure: {}", self.message),
            Failure::Device => write!(f, "device failure: {}", self.message),
        }
    }
}

/// Any error: its message, then each cause it names that the message does
/// not already hold ("caused by: …"), with the failure its causes show.
impl<E: std::error::Error + 'static> From<E> for CommandError {
    fn from(e: E) -> Self {
        CommandError {
            message: crate::error_text::with_causes(&e),
            failure: Failure::of(&e),
        }
    }
}

pub(crate) type CliResult = Result<i32, CommandError>;

/// An empty selection is an error unless asked for: a gate that runs
/// nothing must not pass. An empty shard is not an error (shards of a small
/// suite can be empty), but it is said.
pub(crate) fn check_selection(
    selected: usize,
    suite: &Path,
    filters: &[String],
    shard: Option<Shard>,
    allow_empty: bool,
) -> Result<(), CommandError> {
    if selected > 0 {
        return Ok(());
    }
    if let Some(s) = shard {
        crate::errln!(
            "vkgate: shard {s} of {} holds no case{}",
            suite.display(),
            if filters.is_empty() {
                String::new()
            } else {
                format!(" matching {}", filters.join(" "))
            }
        );
        return Ok(());
    }
    if allow_empty {
        return Ok(());
    }
    let what = if filters.is_empty() {
        "the suite has no case".to_string()
    } else {
        format!("no case matches {}", filters.join(" "))
    };
    Err(CommandError::usage(format!(
        "{}: {what} (--allow-empty accepts an empty selection)",
        suite.display()
    )))
}

pub(crate) fn parse_injections(
    given: &[String],
) -> Result<Vec<runner::inject::Injection>, CommandError> {
    given
        .iter()
        .map(|i| {
            i.parse()
                .map_err(|e: runner::inject::InjectionError| CommandError::usage(e.to_string()))
        })
        .collect()
}

/// Splits positionals into the suite (a `.toml` path) and filters.
pub(crate) fn split_args(args: &[String]) -> (PathBuf, Vec<String>) {
    let mut suite = None;
    let mut filters = vec![];
    for a in args {
        if a.ends_with(".toml") && suite.is_none() {
            suite = Some(PathBuf::from(a));
        } else {
            filters.push(a.clone());
        }
    }
    (
        suite.unwrap_or_else(|| PathBuf::from(crate::gate::suite::DEFAULT_SUITE)),
        filters,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("failed to write /out/results.json.tmp")]
    struct Outer(#[source] std::io::Error);

    #[derive(Debug, thiserror::Error)]
    #[error("cannot finish the run: {0}")]
    struct Wrapping(#[source] Outer);

    #[test]
    fn a_command_error_names_its_causes_once() {
        let full = std::io::Error::from_raw_os_error(28); // ENOSPC
        let e = CommandError::from(Wrapping(Outer(full)));
        // Out of space is the machine's failure: its own status for a
        // single-shot command, SPEC's 2 for `run`.
        assert_eq!(e.failure(), Failure::Environment);
        assert_eq!(e.exit_code(true), exit::ENVIRONMENT);
        assert_eq!(e.exit_code(false), exit::USAGE);
        let text = e.to_string();
        assert!(text.starts_with("environment failure: "), "{text}");
        // The outer message already holds the middle one; the OS error is new.
        assert_eq!(
            text.matches("failed to write /out/results.json.tmp")
                .count(),
            1,
            "{text}"
        );
        assert!(
            text.ends_with(": caused by: No space left on device (os error 28)"),
            "{text}"
        );
        assert_eq!(CommandError::usage("plain").to_string(), "plain");
    }

    #[test]
    fn failures_are_told_by_their_causes() {
        let io = |n| std::io::Error::from_raw_os_error(n);
        for (errno, failure) in [
            (28, Failure::Environment), // ENOSPC
            (30, Failure::Environment), // EROFS
            (27, Failure::Environment), // EFBIG
            (2, Failure::Usage),        // ENOENT: a path the user gave
            (13, Failure::Usage),       // EACCES
        ] {
            assert_eq!(Failure::of(&Outer(io(errno))), failure, "errno {errno}");
        }
        let lost = vkgate_renderer::RenderError::DeviceLost("vkQueueSubmit");
        assert_eq!(Failure::of(&lost), Failure::Device);
        assert_eq!(
            CommandError::from(lost).exit_code(true),
            exit::DEVICE_FAILED
        );
        let unsupported = vkgate_renderer::RenderError::NotSupported("msaa 16".into());
        assert_eq!(Failure::of(&unsupported), Failure::Usage);
    }
}
