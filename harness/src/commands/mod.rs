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

/// Why a command could not do its work: printed as one line (with the
/// chain of causes the error carries), with the exit status it names.
#[derive(Debug)]
pub struct CommandError {
    message: String,
    code: i32,
}

impl CommandError {
    /// A usage or input error: exit status 2.
    pub fn usage(message: impl Into<String>) -> CommandError {
        CommandError {
            message: message.into(),
            code: exit::USAGE,
        }
    }

    /// The exit status the error ends the command with.
    pub fn exit_code(&self) -> i32 {
        self.code
    }
}

impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Any error: its message, then each cause it names that the message does
/// not already hold ("caused by: …"), as input errors are (exit status 2).
impl<E: std::error::Error> From<E> for CommandError {
    fn from(e: E) -> Self {
        CommandError::usage(crate::error_text::with_causes(&e))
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
        assert_eq!(e.exit_code(), exit::USAGE);
        let text = e.to_string();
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
}
