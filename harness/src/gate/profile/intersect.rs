//! A target profile over the host device: a run may use what both offer,
//! and every skip says which side lacks the capability ("not in
//! VP_ANDROID_baseline_2022: msaa-8", "host lacks: msaa-2").

use super::TargetProfile;
use vkgate_renderer::DeviceInfo;

/// Why the target (when there is one) or the host cannot run a case with
/// these needs; `None` when both can. The target is asked first: a
/// capability it lacks is the answer whatever the host has. The host's
/// lack is "host lacks: …" under a profile, "not supported: …" without.
pub fn skip_reason(
    p: Option<&TargetProfile>,
    host: &DeviceInfo,
    msaa: u32,
    dynamic_rendering: bool,
    size: (u32, u32),
) -> Option<String> {
    if let Some(why) = p.and_then(|p| target_skip(p, msaa, dynamic_rendering, size)) {
        return Some(why);
    }
    let side = if p.is_some() {
        "host lacks"
    } else {
        "not supported"
    };
    if let Some(why) = host.samples_unsupported(msaa) {
        return Some(format!("{side}: {why}"));
    }
    if dynamic_rendering && !host.dynamic_rendering {
        return Some(format!(
            "{side}: dynamicRendering (Vulkan 1.3 core or VK_KHR_dynamic_rendering)"
        ));
    }
    None
}

/// Why the target cannot run a case, whatever the host: what `list
/// --profile` shows.
pub fn target_skip(
    p: &TargetProfile,
    msaa: u32,
    dynamic_rendering: bool,
    size: (u32, u32),
) -> Option<String> {
    if !p.sample_counts.contains(&msaa) {
        return Some(format!(
            "not in {}: msaa-{msaa} (it offers {:?})",
            p.name, p.sample_counts
        ));
    }
    if dynamic_rendering && !p.dynamic_rendering {
        return Some(format!("not in {}: dynamicRendering", p.name));
    }
    if size.0 > p.max_framebuffer_width || size.1 > p.max_framebuffer_height {
        return Some(format!(
            "not in {}: {}x{} is above its framebuffer limit {}x{}",
            p.name, size.0, size.1, p.max_framebuffer_width, p.max_framebuffer_height
        ));
    }
    None
}

/// The renderer's paths for a target (the host's own without one).
pub fn device_options(p: Option<&TargetProfile>) -> vkgate_renderer::DeviceOptions {
    match p {
        Some(p) => vkgate_renderer::DeviceOptions {
            timeline_semaphore: p.timeline_semaphore,
            depth_d16: !p.d32_depth_attachment,
            timestamps: p.timestamps,
            ..Default::default()
        },
        None => vkgate_renderer::DeviceOptions::default(),
    }
}

/// Keeps the cases the target itself can run (those it cannot would only
/// be skipped: tools without a skip list leave them out).
pub fn runnable<'a>(
    p: Option<&TargetProfile>,
    cases: Vec<&'a crate::gate::suite::Case>,
) -> Vec<&'a crate::gate::suite::Case> {
    let Some(p) = p else { return cases };
    cases
        .into_iter()
        .filter(|c| {
            target_skip(
                p,
                c.msaa,
                c.pass == vkgate_renderer::PassKind::Dynamic,
                (c.width, c.height),
            )
            .is_none()
        })
        .collect()
}

/// How a run under the profile differs from a plain run on the host: the
/// portability paths it takes, each a sentence for the run's notes.
pub fn paths(p: &TargetProfile) -> Vec<String> {
    let mut out = vec![];
    if !p.timeline_semaphore {
        out.push(format!(
            "{} has no timelineSemaphore: fences and binary semaphores order the queue work",
            p.name
        ));
    }
    if !p.d32_depth_attachment {
        out.push(format!(
            "{} has no D32_SFLOAT depth attachment: D16_UNORM depth, judged by the envelope",
            p.name
        ));
    }
    if !p.timestamps {
        out.push(format!(
            "{} does not require timestamps: CPU-side timings only",
            p.name
        ));
    }
    if let Some(s) = &p.portability_subset {
        if !s.sampler_mip_lod_bias {
            out.push(format!(
                "{} is a portability-subset device without samplerMipLodBias: no sampler uses a LOD bias",
                p.name
            ));
        }
    }
    out
}

/// One line of `vkgate devices --profile`: a capability, the target's and
/// the host's value, and which side limits a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Row {
    pub capability: String,
    pub target: String,
    pub host: String,
    /// "profile removes", "host lacks", or "" where they agree.
    pub verdict: &'static str,
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.to_string()
}

/// Capability by capability, the target against the host.
pub fn compare(p: &TargetProfile, host: &DeviceInfo) -> Vec<Row> {
    let mut rows = vec![];
    for m in [1u32, 2, 4, 8] {
        let (t, h) = (p.sample_counts.contains(&m), host.supports_samples(m));
        rows.push(Row {
            capability: format!("msaa-{m}"),
            target: yes(t),
            host: yes(h),
            verdict: side(t, h),
        });
    }
    for (name, t, h) in [
        (
            "dynamicRendering",
            p.dynamic_rendering,
            host.dynamic_rendering,
        ),
        (
            "timelineSemaphore",
            p.timeline_semaphore,
            host.timeline_semaphore,
        ),
        ("timestamps", p.timestamps, host.timestamp_valid_bits > 0),
    ] {
        rows.push(Row {
            capability: name.into(),
            target: yes(t),
            host: yes(h),
            verdict: side(t, h),
        });
    }
    // Being a portability-subset device is a restriction, not a capability:
    // what it removes is in the feature rows below.
    rows.push(Row {
        capability: "portability subset".into(),
        target: yes(p.portability_subset.is_some()),
        host: yes(host.portability_subset),
        verdict: "",
    });
    rows.push(Row {
        capability: "D32_SFLOAT depth attachment".into(),
        target: yes(p.d32_depth_attachment),
        host: "yes".into(),
        verdict: if p.d32_depth_attachment {
            ""
        } else {
            "profile removes"
        },
    });
    if let Some(s) = &p.portability_subset {
        for (name, v) in [
            ("samplerMipLodBias", s.sampler_mip_lod_bias),
            ("imageViewFormatSwizzle", s.image_view_format_swizzle),
            ("multisampleArrayImage", s.multisample_array_image),
        ] {
            rows.push(Row {
                capability: name.into(),
                target: yes(v),
                host: "yes".into(),
                verdict: if v { "" } else { "profile removes" },
            });
        }
    }
    for (name, v) in [
        ("API version", p.api_version.clone()),
        (
            "maxPushConstantsSize",
            p.max_push_constants_size.to_string(),
        ),
        ("maxColorAttachments", p.max_color_attachments.to_string()),
        ("maxImageDimension2D", p.max_image_dimension_2d.to_string()),
        (
            "maxFramebuffer",
            format!("{}x{}", p.max_framebuffer_width, p.max_framebuffer_height),
        ),
        (
            "sub-pixel / sub-texel bits",
            format!(
                "{} / {}",
                p.sub_pixel_precision_bits, p.sub_texel_precision_bits
            ),
        ),
    ] {
        let host_value = if name == "API version" {
            host.api_version.clone()
        } else {
            "(not compared)".into()
        };
        rows.push(Row {
            capability: name.into(),
            target: v,
            host: host_value,
            verdict: "",
        });
    }
    rows
}

fn side(target: bool, host: bool) -> &'static str {
    match (target, host) {
        (false, true) => "profile removes",
        (true, false) => "host lacks",
        (false, false) => "both lack",
        (true, true) => "",
    }
}

/// `vkgate devices --profile` as text.
pub fn describe(p: &TargetProfile, host: &DeviceInfo) -> String {
    let mut out = format!(
        "target {} ({}) on host {} ({} {})\n",
        p.name,
        p.file.display(),
        host.name,
        host.driver,
        host.driver_version
    );
    for r in compare(p, host) {
        out.push_str(&format!(
            "  {:<30} target {:<12} host {:<14} {}\n",
            r.capability, r.target, r.host, r.verdict
        ));
    }
    for path in paths(p) {
        out.push_str(&format!("  path: {path}\n"));
    }
    out.push_str(&format!(
        "  ignored ({}; vkgate does not consult them): {}\n",
        p.ignored.len(),
        p.ignored.join(", ")
    ));
    out
}
