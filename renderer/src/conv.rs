//! Every mapping between the renderer's own vocabulary and ash's enums, in
//! one place: the modules that build Vulkan structures call these instead
//! of each matching on the crate's enums (or passing numbers through
//! `from_raw`), so that a value has one Vulkan meaning wherever it is used
//! and a new variant fails to compile here rather than somewhere in a
//! create info.
//!
//! This module depends only on the plain types it maps (none of which
//! depend on it), so it stays a leaf of the module graph.

use crate::sample_count::SampleCount;
use ash::vk;

/// The flag of a sample count, for images, attachments, pipelines and
/// inheritance info alike.
pub(crate) fn sample_count_flags(samples: SampleCount) -> vk::SampleCountFlags {
    match samples {
        SampleCount::X1 => vk::SampleCountFlags::TYPE_1,
        SampleCount::X2 => vk::SampleCountFlags::TYPE_2,
        SampleCount::X4 => vk::SampleCountFlags::TYPE_4,
        SampleCount::X8 => vk::SampleCountFlags::TYPE_8,
    }
}

/// The counts a device's flags offer, as numbers: every count Vulkan
/// knows, past the 8 the renderer draws with (the device report lists them).
pub(crate) fn sample_counts(flags: vk::SampleCountFlags) -> Vec<u32> {
    [
        (1, vk::SampleCountFlags::TYPE_1),
        (2, vk::SampleCountFlags::TYPE_2),
        (4, vk::SampleCountFlags::TYPE_4),
        (8, vk::SampleCountFlags::TYPE_8),
        (16, vk::SampleCountFlags::TYPE_16),
        (32, vk::SampleCountFlags::TYPE_32),
        (64, vk::SampleCountFlags::TYPE_64),
    ]
    .into_iter()
    .filter(|&(_, f)| flags.contains(f))
    .map(|(n, _)| n)
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_are_their_flags() {
        for s in SampleCount::ALL {
            // The flag bits are the counts themselves.
            assert_eq!(sample_count_flags(s).as_raw(), s.get());
            assert_eq!(sample_counts(sample_count_flags(s)), vec![s.get()]);
        }
        assert_eq!(
            sample_counts(vk::SampleCountFlags::TYPE_1 | vk::SampleCountFlags::TYPE_4),
            vec![1, 4]
        );
        assert_eq!(sample_counts(vk::SampleCountFlags::TYPE_64), vec![64]);
    }
}
