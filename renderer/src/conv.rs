//! Every mapping between the renderer's own vocabulary and ash's enums, in
//! one place: the modules that build Vulkan structures call these instead
//! of each matching on the crate's enums (or passing numbers through
//! `from_raw`), so that a value has one Vulkan meaning wherever it is used
//! and a new variant fails to compile here rather than somewhere in a
//! create info.
//!
//! This module depends only on the plain types it maps (none of which
//! depend on it), so it stays a leaf of the module graph.

use crate::attachment::{DepthFormat, LoadOp, StoreOp};
use crate::chunk::IndexWidth;
use crate::mesh_state::{Culling, DepthTest};
use crate::sample_count::SampleCount;
use crate::scene::{Filter, MipmapMode, Wrap};
use ash::vk;

/// The colour attachments' format: RGBA8 stored sRGB-encoded, as the
/// reference pictures are.
pub(crate) const COLOUR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// The textures' format: the decoded RGBA8 texels, sRGB-encoded as files
/// store them (the sampler decodes to linear).
pub(crate) const TEXTURE_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// The vertex attributes, as `scene::Vertex` lays them out: position
/// (three f32) and texture coordinate (two f32).
pub(crate) const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32_SFLOAT;
pub(crate) const UV_FORMAT: vk::Format = vk::Format::R32G32_SFLOAT;

pub(crate) fn depth_format(f: DepthFormat) -> vk::Format {
    match f {
        DepthFormat::D32Sfloat => vk::Format::D32_SFLOAT,
        DepthFormat::D16Unorm => vk::Format::D16_UNORM,
    }
}

pub(crate) fn load_op(op: LoadOp) -> vk::AttachmentLoadOp {
    match op {
        LoadOp::Load => vk::AttachmentLoadOp::LOAD,
        LoadOp::Clear => vk::AttachmentLoadOp::CLEAR,
        LoadOp::DontCare => vk::AttachmentLoadOp::DONT_CARE,
    }
}

pub(crate) fn store_op(op: StoreOp) -> vk::AttachmentStoreOp {
    match op {
        StoreOp::Store => vk::AttachmentStoreOp::STORE,
        StoreOp::DontCare => vk::AttachmentStoreOp::DONT_CARE,
    }
}

/// The depth compare of a depth test. `Off` keeps LESS: the test is
/// disabled in the pipeline, and the compare op is then ignored.
pub(crate) fn compare_op(depth: DepthTest) -> vk::CompareOp {
    match depth {
        DepthTest::Less | DepthTest::Off => vk::CompareOp::LESS,
        DepthTest::LessOrEqual => vk::CompareOp::LESS_OR_EQUAL,
        DepthTest::Reversed => vk::CompareOp::GREATER,
    }
}

/// The cull mode and front face of a culling choice.
pub(crate) fn cull(culling: Culling) -> (vk::CullModeFlags, vk::FrontFace) {
    match culling {
        Culling::None => (vk::CullModeFlags::NONE, vk::FrontFace::COUNTER_CLOCKWISE),
        Culling::BackWrongFrontFace => (vk::CullModeFlags::BACK, vk::FrontFace::CLOCKWISE),
    }
}

pub(crate) fn filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

pub(crate) fn address_mode(w: Wrap) -> vk::SamplerAddressMode {
    match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    }
}

/// The mipmap mode of a file's mip choice. `None` (level 0 only) is
/// NEAREST with a `maxLod` of 0, which the sampler's caller sets.
pub(crate) fn mipmap_mode(m: MipmapMode) -> vk::SamplerMipmapMode {
    match m {
        MipmapMode::None | MipmapMode::Nearest => vk::SamplerMipmapMode::NEAREST,
        MipmapMode::Linear => vk::SamplerMipmapMode::LINEAR,
    }
}

pub(crate) fn index_type(width: IndexWidth) -> vk::IndexType {
    match width {
        IndexWidth::U16 => vk::IndexType::UINT16,
        IndexWidth::U32 => vk::IndexType::UINT32,
    }
}

/// A device type's name in reports, and its rank for the default choice:
/// discrete > integrated > virtual > CPU.
pub(crate) fn device_type(t: vk::PhysicalDeviceType) -> (&'static str, u32) {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => ("discrete", 4),
        vk::PhysicalDeviceType::INTEGRATED_GPU => ("integrated", 3),
        vk::PhysicalDeviceType::VIRTUAL_GPU => ("virtual", 2),
        vk::PhysicalDeviceType::CPU => ("cpu", 1),
        _ => ("other", 0),
    }
}

/// The fixed canonical name of each `VkDriverId` vkgate knows (the
/// expectations folder); `None` for the others, which `caps` names by a
/// slug of their own `driverName`.
pub(crate) fn known_driver_name(id: vk::DriverId) -> Option<&'static str> {
    Some(match id {
        vk::DriverId::MESA_LLVMPIPE => "lavapipe",
        vk::DriverId::NVIDIA_PROPRIETARY => "nvidia",
        vk::DriverId::MESA_RADV => "radv",
        vk::DriverId::AMD_PROPRIETARY => "amd-proprietary",
        vk::DriverId::AMD_OPEN_SOURCE => "amdvlk",
        vk::DriverId::INTEL_OPEN_SOURCE_MESA => "anv",
        vk::DriverId::INTEL_PROPRIETARY_WINDOWS => "intel-windows",
        vk::DriverId::MESA_TURNIP => "turnip",
        vk::DriverId::QUALCOMM_PROPRIETARY => "qualcomm",
        vk::DriverId::ARM_PROPRIETARY => "mali",
        vk::DriverId::MOLTENVK => "moltenvk",
        vk::DriverId::MESA_PANVK => "panvk",
        vk::DriverId::MESA_V3DV => "v3dv",
        vk::DriverId::MESA_VENUS => "venus",
        vk::DriverId::MESA_DOZEN => "dozen",
        vk::DriverId::MESA_NVK => "nvk",
        vk::DriverId::IMAGINATION_PROPRIETARY => "powervr",
        vk::DriverId::IMAGINATION_OPEN_SOURCE_MESA => "powervr-mesa",
        vk::DriverId::SAMSUNG_PROPRIETARY => "xclipse",
        vk::DriverId::BROADCOM_PROPRIETARY => "broadcom",
        vk::DriverId::GOOGLE_SWIFTSHADER => "swiftshader",
        vk::DriverId::GGP_PROPRIETARY => "ggp",
        vk::DriverId::VERISILICON_PROPRIETARY => "verisilicon",
        vk::DriverId::JUICE_PROPRIETARY => "juice",
        vk::DriverId::COREAVI_PROPRIETARY => "coreavi",
        _ => return None,
    })
}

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

    /// The traffic model counts a depth format's bytes from the crate's
    /// own value; they are the Vulkan format's.
    #[test]
    fn depth_formats_and_their_bytes() {
        assert_eq!(depth_format(DepthFormat::D32Sfloat), vk::Format::D32_SFLOAT);
        assert_eq!(depth_format(DepthFormat::D16Unorm), vk::Format::D16_UNORM);
        assert_eq!(DepthFormat::default(), DepthFormat::D32Sfloat);
        assert_eq!(
            (
                DepthFormat::D32Sfloat.bytes(),
                DepthFormat::D16Unorm.bytes()
            ),
            (4, 2)
        );
    }
}
