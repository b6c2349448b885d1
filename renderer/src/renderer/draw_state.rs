//! What a configuration asks of the mesh's draw: the pass a pipeline
//! targets and the sub-pixel jitter (the faults' share is `faults`).

use super::*;

/// Where the mesh (and `dont-care`'s background) draws in a plan.
pub(super) fn main_target(plan: Plan, set: &PassSet) -> PipelineTarget {
    match plan.kind {
        PassKind::Dynamic => PipelineTarget::Dynamic {
            colour: COLOUR_FORMAT,
            depth: conv::depth_format(plan.depth_format),
        },
        _ => PipelineTarget::RenderPass {
            pass: set.objects.main,
            subpass: 0,
        },
    }
}

/// The clip-space translation that shifts the picture by
/// `cfg.variation.subpixel_jitter` pixels (identity when there is none).
pub(super) fn jitter(cfg: &RenderConfig) -> Mat4 {
    let [x, y] = cfg.variation.subpixel_jitter;
    if x == 0.0 && y == 0.0 {
        return Mat4::IDENTITY;
    }
    Mat4::from_translation(glam::Vec3::new(
        2.0 * x / cfg.width as f32,
        2.0 * y / cfg.height as f32,
        0.0,
    ))
}
