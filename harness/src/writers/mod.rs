//! What people read, each a pure function of the run's records (and the
//! options below) to a string: `vkgate report` rebuilds every file from a
//! run folder, and tests snapshot them. `run_folder::write_all` puts them in
//! the folder.

pub mod deqp_csv;
pub mod failures;
pub mod html;
pub mod junit;
pub mod outcome_diff;
pub mod progress;
pub mod rerun;
pub mod run_folder;
pub mod summary;

use std::path::PathBuf;
use vkgate_schema::Results;

/// Options of the writers.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct WriteOptions {
    /// Flakes fail the run (`--flaky-result=fail`).
    pub flaky_is_failure: bool,
    /// How `junit.xml` groups cases into test suites.
    pub junit_grouping: junit::Grouping,
    /// The run folder as the run named it: junit.xml's
    /// `[[ATTACHMENT|path]]` lines start from it, so that GitLab and
    /// Jenkins, which resolve them from the job's folder, find the images.
    pub run_folder: Option<PathBuf>,
    /// What a comparison with base runs found (`report NEW BASE…`): part
    /// of the verdict every file states.
    pub against: Option<crate::gate::judge::AgainstBases>,
}

impl WriteOptions {
    /// The options the run itself used, as its header records them.
    pub fn for_results(results: &Results) -> Self {
        WriteOptions {
            flaky_is_failure: results.header.flaky_is_failure,
            junit_grouping: junit::Grouping::default(),
            run_folder: None,
            against: None,
        }
    }
}

#[cfg(test)]
mod tests;
