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

pub mod accuracy;
pub mod bench;
pub mod bless;
pub mod calibrate;
pub mod ceiling;
pub mod cli;
pub mod commands;
pub mod compare;
pub mod draw_cost;
pub mod envelope_audit;
pub mod envelope_build;
pub mod error_text;
pub mod expectations;
pub mod gen_mesh;
pub mod html;
pub mod judge;
pub mod load_bench;
pub mod mesh_cache;
pub mod outcome_diff;
pub mod profile;
pub mod progress;
pub mod references;
pub mod render_timings;
pub mod results;
pub mod run_folder;
pub mod runner;
pub mod scaling;
pub mod signals;
pub mod stats;
pub mod suite;
pub mod timing_compare;
pub mod timing_gate;
