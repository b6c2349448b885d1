//! vkgate: a conformance and regression gate for Vulkan drivers.
//!
//! The library does the work; `main.rs` only parses the command line.

/// `println!` that a closed pipe cannot turn into a panic: `vkgate … | head`
/// ends quietly, with the run's results complete.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `eprintln!` that a closed pipe cannot turn into a panic.
#[macro_export]
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `n` and the noun, singular or plural as `n` asks: `1 case`, `3 cases`.
pub fn count(n: usize, singular: &str) -> String {
    if n == 1 {
        format!("1 {singular}")
    } else {
        format!("{n} {singular}s")
    }
}

/// The gate: the suite, the runner and its workers, the comparison, the
/// expectations and the one judge; the references it compares with (bless,
/// envelopes).
pub mod gate;
/// Measuring commands: benches, floors, ceilings, scaling, the timing gate
/// and its statistics, the load bench, accuracy and calibration.
pub mod measure;
/// The run's records on disk: the journal, results.json, merge.
pub mod results;
/// Writers of what people read: report.html, summary.md, junit.xml, the CSVs,
/// the outcome diff and the rerun command.
pub mod writers;

/// The command line: clap definitions and the dispatch, then one file per
/// subcommand.
pub mod cli;
pub mod commands;
pub mod error_text;
pub mod shell;
pub mod signals;
pub mod stats;
