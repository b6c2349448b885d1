//! The gate: a suite's cases run, compared with their references and
//! judged against the device's expectations. It uses the records layer
//! (`crate::results`) and the leaves below it, never the measuring
//! commands, the writers or the command line (ARCHITECTURE.md, "Crates
//! and layers").

pub mod bless;
pub mod compare;
pub mod envelope_audit;
pub mod envelope_build;
pub mod error;
pub mod expectations;
pub mod inputs;
pub mod judge;
pub mod mesh_cache;
pub mod profile;
pub mod references;
pub mod runner;
pub mod suite;
