//! The MSAA sample count a picture is drawn with, as one type from the
//! harness's cases down to the attachments: a bare `u32` let any number
//! through to `vk::SampleCountFlags::from_raw`, where 3 or 16 became an
//! invalid or unintended flag instead of an error at the edge.

use std::fmt;
use std::str::FromStr;

/// Samples per pixel: 1, 2, 4 or 8 (the counts the suite sweeps; every
/// Vulkan device offers 1 and 4 for colour and depth, most 2 and 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SampleCount {
    #[default]
    X1 = 1,
    X2 = 2,
    X4 = 4,
    X8 = 8,
}

impl SampleCount {
    pub const ALL: [SampleCount; 4] = [
        SampleCount::X1,
        SampleCount::X2,
        SampleCount::X4,
        SampleCount::X8,
    ];

    /// The count as a number (what results and file names record).
    pub const fn get(self) -> u32 {
        self as u32
    }

    /// The count `n`, if it is one of 1, 2, 4 and 8.
    pub fn new(n: u32) -> Option<SampleCount> {
        SampleCount::ALL.into_iter().find(|s| s.get() == n)
    }

    /// Whether there is a multisampled image to resolve (more than one sample).
    pub fn is_multisampled(self) -> bool {
        self != SampleCount::X1
    }
}

/// A number that is not a sample count the renderer draws with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("MSAA sample count must be 1, 2, 4 or 8, got {0}")]
pub struct InvalidSampleCount(pub u32);

impl TryFrom<u32> for SampleCount {
    type Error = InvalidSampleCount;
    fn try_from(n: u32) -> Result<Self, Self::Error> {
        SampleCount::new(n).ok_or(InvalidSampleCount(n))
    }
}

impl From<SampleCount> for u32 {
    fn from(s: SampleCount) -> u32 {
        s.get()
    }
}

/// The bare number, as messages and file names (`msaa-4`) spell it.
impl fmt::Display for SampleCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.get().fmt(f)
    }
}

impl FromStr for SampleCount {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let n: u32 = s
            .trim()
            .parse()
            .map_err(|_| format!("MSAA sample count must be 1, 2, 4 or 8, got `{s}`"))?;
        SampleCount::try_from(n).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_1_2_4_8_are_sample_counts() {
        let valid: Vec<u32> = (0..=64)
            .filter(|&n| SampleCount::new(n).is_some())
            .collect();
        assert_eq!(valid, [1, 2, 4, 8]);
        for s in SampleCount::ALL {
            assert_eq!(SampleCount::try_from(s.get()), Ok(s));
            assert_eq!(s.to_string().parse::<SampleCount>(), Ok(s));
        }
        assert_eq!(
            SampleCount::try_from(16).unwrap_err().to_string(),
            "MSAA sample count must be 1, 2, 4 or 8, got 16"
        );
        assert!(" 4 ".parse::<SampleCount>().is_ok());
        assert!("x".parse::<SampleCount>().is_err());
        assert!(!SampleCount::X1.is_multisampled() && SampleCount::X2.is_multisampled());
    }
}
