//! vkgate: a conformance and regression gate for Vulkan drivers.
//!
//! The library does the work; `main.rs` only parses the command line.

pub mod accuracy;
pub mod bench;
pub mod bless;
pub mod cli;
pub mod compare;
pub mod exit;
pub mod expectations;
pub mod outcome;
pub mod progress;
pub mod render_report;
pub mod report;
pub mod report_cmd;
pub mod results;
pub mod runner;
pub mod stats;
pub mod suite;
