//! vkgate: a conformance and regression gate for Vulkan drivers.
//!
//! The library does the work; `main.rs` only parses the command line.

pub mod compare;
pub mod exit;
pub mod expectations;
pub mod outcome;
pub mod report;
pub mod results;
pub mod stats;
pub mod suite;
