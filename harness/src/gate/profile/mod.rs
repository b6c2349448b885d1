//! Target profiles: a device vkgate has never seen, described by a file in
//! the Khronos Vulkan Profiles JSON schema (`$schema` naming
//! `schema.khronos.org/vulkan/profiles-…`), so that a run behaves as far as
//! the host can as that target would.
//!
//! A profile names capability blocks; its capabilities are the union of
//! the blocks it lists (of a list of alternatives, the first). vkgate
//! consults exactly these, and nothing else of a profile:
//!
//! | capability | from | absent means |
//! |---|---|---|
//! | API version | `api-version` | (required) |
//! | sample counts | `limits.framebufferColorSampleCounts` ∩ `framebufferDepthSampleCounts` | the spec minimum, 1 and 4 |
//! | `maxPushConstantsSize` | limits | the spec minimum, 128 |
//! | `maxColorAttachments` | limits | the spec minimum, 4 |
//! | `maxImageDimension2D`, `maxFramebufferWidth`/`Height` | limits | the spec minimum, 4096 |
//! | `D32_SFLOAT` as depth attachment | `formats` optimal-tiling features | absent (D16_UNORM, which the spec requires, is used) |
//! | `timelineSemaphore` | Vulkan 1.2 or `TimelineSemaphoreFeatures` | absent |
//! | `dynamicRendering` | Vulkan 1.3 or `DynamicRenderingFeatures` | absent |
//! | timestamps | `limits.timestampComputeAndGraphics` | absent |
//! | portability subset | `VK_KHR_portability_subset` / `PortabilitySubsetFeaturesKHR` (`samplerMipLodBias`, `imageViewFormatSwizzle`, `multisampleArrayImage`) | not a portability device |
//! | precision | `limits.subPixelPrecisionBits`, `subTexelPrecisionBits` | the spec minimum, 4 |
//!
//! Every other feature and property structure, extension and format is
//! listed as ignored ([`TargetProfile::ignored`]), so that `vkgate devices
//! --profile` can say what was not consulted.

pub mod intersect;

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A profile file could not be used; names the file (and the line where
/// the JSON parser gives one). `vkgate` exits 2 on it.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {problem}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ProfileError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub problem: String,
}

/// The portability-subset features vkgate's paths depend on.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PortabilitySubset {
    pub sampler_mip_lod_bias: bool,
    pub image_view_format_swizzle: bool,
    pub multisample_array_image: bool,
}

/// What a target offers, of what vkgate consults.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TargetProfile {
    /// The profile's name (`VP_ANDROID_baseline_2022`).
    pub name: String,
    pub file: PathBuf,
    /// `major.minor.patch`.
    pub api_version: String,
    pub sample_counts: Vec<u32>,
    pub max_push_constants_size: u32,
    pub max_color_attachments: u32,
    pub max_image_dimension_2d: u32,
    pub max_framebuffer_width: u32,
    pub max_framebuffer_height: u32,
    pub d32_depth_attachment: bool,
    pub timeline_semaphore: bool,
    pub dynamic_rendering: bool,
    pub timestamps: bool,
    pub portability_subset: Option<PortabilitySubset>,
    pub sub_pixel_precision_bits: u32,
    pub sub_texel_precision_bits: u32,
    /// What the profile holds that vkgate does not consult: structure,
    /// extension and format names, sorted.
    pub ignored: Vec<String>,
}

/// The largest profile file read: real ones are under 1 MB.
const MAX_FILE_BYTES: u64 = 64 << 20;

/// Reads `path` and picks its profile: `name`, or the only one it holds.
pub fn load(path: &Path, name: Option<&str>) -> Result<TargetProfile, ProfileError> {
    let err = |line: Option<usize>, problem: String| ProfileError {
        path: path.to_owned(),
        line,
        problem,
    };
    let meta = std::fs::metadata(path).map_err(|e| err(None, format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(err(None, "not a regular file".into()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(err(
            None,
            format!("{} bytes: too large for a profile", meta.len()),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| err(None, format!("cannot read: {e}")))?;
    parse(&text, path, name)
}

/// [`load`] of text already read.
pub fn parse(text: &str, path: &Path, name: Option<&str>) -> Result<TargetProfile, ProfileError> {
    let err = |line: Option<usize>, problem: String| ProfileError {
        path: path.to_owned(),
        line,
        problem,
    };
    let doc: Value =
        serde_json::from_str(text).map_err(|e| err(Some(e.line()), format!("not JSON: {e}")))?;
    let schema = doc.get("$schema").and_then(Value::as_str).unwrap_or("");
    if !schema.contains("schema.khronos.org/vulkan/profiles") {
        return Err(err(
            None,
            format!(
                "not a Khronos Vulkan profile: `$schema` is {} (expected https://schema.khronos.org/vulkan/profiles-…json#)",
                if schema.is_empty() { "missing".to_string() } else { format!("`{schema}`") }
            ),
        ));
    }
    let profiles = doc
        .get("profiles")
        .and_then(Value::as_object)
        .ok_or_else(|| err(None, "no `profiles` object".into()))?;
    let names: Vec<&String> = profiles.keys().collect();
    let (pname, profile) = match name {
        Some(n) => profiles.get_key_value(n).ok_or_else(|| {
            err(
                None,
                format!(
                    "no profile `{n}` (it holds {})",
                    names
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })?,
        None if profiles.len() == 1 => profiles.iter().next().expect("one profile"),
        None => {
            return Err(err(
                None,
                format!(
                    "holds {} profiles ({}): choose one with --profile-name",
                    names.len(),
                    names
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    };
    let api_version = profile
        .get("api-version")
        .and_then(Value::as_str)
        .ok_or_else(|| err(None, format!("profile `{pname}` has no `api-version`")))?;
    let parts: Vec<&str> = api_version.split('.').collect();
    if !(parts.len() == 3 && parts.iter().all(|p| p.parse::<u32>().is_ok())) {
        return Err(err(
            None,
            format!("profile `{pname}`: api-version `{api_version}` is not major.minor.patch"),
        ));
    }
    let blocks_doc = doc.get("capabilities").and_then(Value::as_object);
    let mut blocks = vec![];
    for entry in profile
        .get("capabilities")
        .and_then(Value::as_array)
        .ok_or_else(|| err(None, format!("profile `{pname}` lists no `capabilities`")))?
    {
        // A list is a set of alternatives: the first is the one described.
        let block_name = match entry {
            Value::String(s) => s.as_str(),
            Value::Array(alts) => alts.first().and_then(Value::as_str).unwrap_or(""),
            _ => "",
        };
        let block = blocks_doc
            .and_then(|b| b.get(block_name))
            .ok_or_else(|| {
                err(
                    None,
                    format!("profile `{pname}` names capability block `{block_name}`, which the file does not define"),
                )
            })?;
        blocks.push(block);
    }
    Ok(read_capabilities(pname, path, api_version, &blocks))
}

/// A value in any block, the last block that sets it winning.
fn find<'a>(
    blocks: &[&'a Value],
    section: &str,
    structure: &str,
    field: &str,
) -> Option<&'a Value> {
    blocks
        .iter()
        .rev()
        .find_map(|b| b.get(section)?.get(structure)?.get(field))
}

fn limit<'a>(blocks: &[&'a Value], field: &str) -> Option<&'a Value> {
    blocks.iter().rev().find_map(|b| {
        b.get("properties")?
            .get("VkPhysicalDeviceProperties")?
            .get("limits")?
            .get(field)
    })
}

fn limit_u32(blocks: &[&Value], field: &str, minimum: u32) -> u32 {
    limit(blocks, field)
        .and_then(Value::as_u64)
        .map_or(minimum, |v| v.min(u64::from(u32::MAX)) as u32)
}

fn feature(blocks: &[&Value], structures: &[&str], field: &str) -> bool {
    structures
        .iter()
        .any(|s| find(blocks, "features", s, field).and_then(Value::as_bool) == Some(true))
}

fn sample_bits(v: Option<&Value>) -> Option<BTreeSet<u32>> {
    let list = v?.as_array()?;
    Some(
        list.iter()
            .filter_map(Value::as_str)
            .filter_map(|s| {
                s.strip_prefix("VK_SAMPLE_COUNT_")?
                    .strip_suffix("_BIT")?
                    .parse()
                    .ok()
            })
            .collect(),
    )
}

/// Structures, extensions and formats vkgate reads; the rest is ignored.
const CONSULTED_STRUCTURES: [&str; 8] = [
    "VkPhysicalDeviceProperties",
    "VkPhysicalDeviceVulkan12Features",
    "VkPhysicalDeviceVulkan13Features",
    "VkPhysicalDeviceTimelineSemaphoreFeatures",
    "VkPhysicalDeviceTimelineSemaphoreFeaturesKHR",
    "VkPhysicalDeviceDynamicRenderingFeatures",
    "VkPhysicalDeviceDynamicRenderingFeaturesKHR",
    "VkPhysicalDevicePortabilitySubsetFeaturesKHR",
];
const CONSULTED_EXTENSIONS: [&str; 3] = [
    "VK_KHR_portability_subset",
    "VK_KHR_dynamic_rendering",
    "VK_KHR_timeline_semaphore",
];
const CONSULTED_FORMATS: [&str; 2] = ["VK_FORMAT_D32_SFLOAT", "VK_FORMAT_D16_UNORM"];

fn read_capabilities(
    name: &str,
    path: &Path,
    api_version: &str,
    blocks: &[&Value],
) -> TargetProfile {
    let colour = sample_bits(limit(blocks, "framebufferColorSampleCounts"));
    let depth = sample_bits(limit(blocks, "framebufferDepthSampleCounts"));
    let spec_minimum: BTreeSet<u32> = [1, 4].into();
    let sample_counts = colour
        .unwrap_or_else(|| spec_minimum.clone())
        .intersection(&depth.unwrap_or(spec_minimum))
        .copied()
        .collect();
    let d32_depth_attachment = blocks
        .iter()
        .rev()
        .find_map(|b| b.get("formats")?.get("VK_FORMAT_D32_SFLOAT"))
        .is_some_and(|f| {
            [
                "VkFormatProperties",
                "VkFormatProperties3",
                "VkFormatProperties3KHR",
            ]
            .iter()
            .filter_map(|s| f.get(s)?.get("optimalTilingFeatures")?.as_array())
            .flatten()
            .filter_map(Value::as_str)
            .any(|bit| {
                bit == "VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT"
                    || bit == "VK_FORMAT_FEATURE_2_DEPTH_STENCIL_ATTACHMENT_BIT"
            })
        });
    let has_extension = |e: &str| {
        blocks
            .iter()
            .any(|b| b.get("extensions").and_then(|x| x.get(e)).is_some())
    };
    let portability = has_extension("VK_KHR_portability_subset")
        || blocks.iter().any(|b| {
            b.get("features")
                .and_then(|f| f.get("VkPhysicalDevicePortabilitySubsetFeaturesKHR"))
                .is_some()
        });
    let portability_subset = portability.then(|| {
        let f = |field| {
            feature(
                blocks,
                &["VkPhysicalDevicePortabilitySubsetFeaturesKHR"],
                field,
            )
        };
        PortabilitySubset {
            sampler_mip_lod_bias: f("samplerMipLodBias"),
            image_view_format_swizzle: f("imageViewFormatSwizzle"),
            multisample_array_image: f("multisampleArrayImage"),
        }
    });
    let mut ignored = BTreeSet::new();
    for b in blocks {
        for section in ["features", "properties"] {
            if let Some(m) = b.get(section).and_then(Value::as_object) {
                ignored.extend(
                    m.keys()
                        .filter(|k| !CONSULTED_STRUCTURES.contains(&k.as_str()))
                        .cloned(),
                );
            }
        }
        if let Some(m) = b.get("extensions").and_then(Value::as_object) {
            ignored.extend(
                m.keys()
                    .filter(|k| !CONSULTED_EXTENSIONS.contains(&k.as_str()))
                    .cloned(),
            );
        }
        if let Some(m) = b.get("formats").and_then(Value::as_object) {
            ignored.extend(
                m.keys()
                    .filter(|k| !CONSULTED_FORMATS.contains(&k.as_str()))
                    .cloned(),
            );
        }
        if let Some(m) = b.as_object() {
            ignored.extend(
                m.keys()
                    .filter(|k| {
                        !["features", "properties", "extensions", "formats"].contains(&k.as_str())
                    })
                    .cloned(),
            );
        }
    }
    TargetProfile {
        name: name.to_string(),
        file: path.to_owned(),
        api_version: api_version.to_string(),
        sample_counts,
        max_push_constants_size: limit_u32(blocks, "maxPushConstantsSize", 128),
        max_color_attachments: limit_u32(blocks, "maxColorAttachments", 4),
        max_image_dimension_2d: limit_u32(blocks, "maxImageDimension2D", 4096),
        max_framebuffer_width: limit_u32(blocks, "maxFramebufferWidth", 4096),
        max_framebuffer_height: limit_u32(blocks, "maxFramebufferHeight", 4096),
        d32_depth_attachment,
        timeline_semaphore: feature(
            blocks,
            &[
                "VkPhysicalDeviceVulkan12Features",
                "VkPhysicalDeviceTimelineSemaphoreFeatures",
                "VkPhysicalDeviceTimelineSemaphoreFeaturesKHR",
            ],
            "timelineSemaphore",
        ),
        dynamic_rendering: feature(
            blocks,
            &[
                "VkPhysicalDeviceVulkan13Features",
                "VkPhysicalDeviceDynamicRenderingFeatures",
                "VkPhysicalDeviceDynamicRenderingFeaturesKHR",
            ],
            "dynamicRendering",
        ),
        timestamps: limit(blocks, "timestampComputeAndGraphics").and_then(Value::as_bool)
            == Some(true),
        portability_subset,
        sub_pixel_precision_bits: limit_u32(blocks, "subPixelPrecisionBits", 4),
        sub_texel_precision_bits: limit_u32(blocks, "subTexelPrecisionBits", 4),
        ignored: ignored.into_iter().collect(),
    }
}

#[cfg(test)]
mod tests;
