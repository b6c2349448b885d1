//! Image comparison methods, chosen per fixture in the suite manifest.
//!
//! (The comparison functions are being written; the configuration types below
//! are shared with the manifest parser.)

mod method;

pub use method::{FlipParams, Method, SsimParams, ThresholdParams};
