//! The lines of `results.jsonl`, the journal a run appends to as it goes:
//! one header, then each case as it finishes, then the verdicts the
//! parent's checks (equivalence, timing bounds) gave after them. A reader
//! folds them in order: a `verdict` line replaces what its case's line
//! judged (`VerdictRecord::apply`).

use crate::records::{CaseResult, RunHeader, VerdictRecord};
use serde::{Deserialize, Serialize};

/// One line of the journal, as read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JournalLine {
    Header(RunHeader),
    Case(CaseResult),
    Verdict(VerdictRecord),
}

/// The borrowed form, so that a writer appends a case without cloning it.
/// Serialises exactly as [`JournalLine`].
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum JournalLineRef<'a> {
    Header(&'a RunHeader),
    Case(&'a CaseResult),
    Verdict(&'a VerdictRecord),
}

impl JournalLine {
    /// Parses one line (without its newline).
    pub fn parse(line: &str) -> Result<JournalLine, serde_json::Error> {
        serde_json::from_str(line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Outcome, Verdict};

    #[test]
    fn borrowed_and_owned_lines_read_alike() {
        let case = CaseResult::new(
            "box/front/64x64/threads-1/msaa-1/pass-tiled",
            Outcome::Pass,
            Verdict::Pass,
        );
        let written = serde_json::to_string(&JournalLineRef::Case(&case)).unwrap();
        assert!(written.starts_with(r#"{"case":"#), "{written}");
        assert_eq!(
            JournalLine::parse(&written).unwrap(),
            JournalLine::Case(case)
        );
    }
}
