//! The comparison configuration as a suite manifest states it, e.g.
//!
//! ```toml
//! compare = { method = "threshold", channel = 2, max_failing_pixels = 16 }
//! ```

use serde::{Deserialize, Serialize};

/// A comparison method with its tolerance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Method {
    /// Every byte equal.
    Exact,
    /// Per-channel absolute threshold with a 1-pixel position tolerance.
    Threshold(ThresholdParams),
    /// Structural similarity (image-compare).
    Ssim(SsimParams),
    /// NVIDIA FLIP (nv-flip): mean and percentile limits.
    Flip(FlipParams),
    /// Inside the per-pixel bounds of the blessing device's legal
    /// variations, widened by a constant (`compare::envelope`).
    Envelope(super::envelope::EnvelopeParams),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThresholdParams {
    /// Largest allowed absolute difference of any channel (0..=255).
    pub channel: u8,
    /// Pixels allowed to fail even after the 1-pixel shift.
    #[serde(default)]
    pub max_failing_pixels: u64,
    /// Whether a pixel may match a neighbour within a 1-pixel shift (CTS
    /// position-deviation compare). Default true.
    #[serde(default = "default_true")]
    pub allow_shift: bool,
    /// Largest fraction (0..=1) of all pixels that may match only through the
    /// shift; bounds a whole-image shift. Default 0.02.
    #[serde(default = "default_max_shifted_fraction")]
    pub max_shifted_fraction: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SsimParams {
    /// Smallest allowed mean SSIM (0..=1).
    pub min_score: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlipParams {
    /// Largest allowed mean FLIP error (0..=1).
    pub max_mean: f32,
    /// Largest allowed FLIP error at `percentile`.
    pub max_at_percentile: f32,
    /// The percentile (0..=1) that `max_at_percentile` bounds. Default 0.99.
    #[serde(default = "default_percentile")]
    pub percentile: f32,
}

fn default_true() -> bool {
    true
}

fn default_max_shifted_fraction() -> f64 {
    0.02
}

fn default_percentile() -> f32 {
    0.99
}
