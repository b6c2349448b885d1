//! The two layers of status (as deqp-runner keeps them): the raw outcome of
//! running a case, and the verdict of that outcome against expectations.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// What happened when the case ran, before any expectation is consulted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    Pass,
    /// Image or timing out of bounds, a validation error, or bad case input.
    Fail,
    /// The device lacks what the case needs; the message names the capability.
    Skip,
    /// The worker died (signal, abort) or the device was lost.
    Crash,
    Timeout,
}

impl Outcome {
    pub const ALL: [Outcome; 5] = [
        Outcome::Pass,
        Outcome::Fail,
        Outcome::Skip,
        Outcome::Crash,
        Outcome::Timeout,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Pass => "pass",
            Outcome::Fail => "fail",
            Outcome::Skip => "skip",
            Outcome::Crash => "crash",
            Outcome::Timeout => "timeout",
        }
    }

    /// Fail, crash and timeout: outcomes that expectations may list.
    pub fn is_failure(self) -> bool {
        matches!(self, Outcome::Fail | Outcome::Crash | Outcome::Timeout)
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Outcome {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Outcome::ALL
            .into_iter()
            .find(|o| o.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                format!("unknown outcome `{s}` (known: pass, fail, skip, crash, timeout)")
            })
    }
}

/// The outcome judged against the device's expectations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Passed and was expected to.
    Pass,
    /// Skipped (capability missing, or listed in skips.txt).
    Skip,
    /// Failed exactly as `fails.csv` says it does.
    ExpectedFail,
    /// Listed in `flakes.txt`: any outcome is reported, none is a regression.
    KnownFlake,
    /// A failure that a rerun did not reproduce.
    Flake,
    /// Listed in `fails.csv` but passed: the expectation is stale.
    UnexpectedPass,
    /// Failed with no expectation, or with another outcome than expected.
    Regression,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Skip => "skip",
            Verdict::ExpectedFail => "expected-fail",
            Verdict::KnownFlake => "known-flake",
            Verdict::Flake => "flake",
            Verdict::UnexpectedPass => "unexpected-pass",
            Verdict::Regression => "regression",
        }
    }

    /// Whether this verdict makes `vkgate run` exit 1. Flakes do not by
    /// default (`--flaky-result=fail` makes them).
    pub fn is_regression(self, flaky_is_failure: bool) -> bool {
        match self {
            Verdict::Regression | Verdict::UnexpectedPass => true,
            Verdict::Flake => flaky_is_failure,
            _ => false,
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
