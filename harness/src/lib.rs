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
pub mod html;
pub mod outcome;
pub mod progress;
pub mod render_timings;
pub mod results;
pub mod run_folder;
pub mod runner;
pub mod stats;
pub mod suite;
pub mod timing_compare;
