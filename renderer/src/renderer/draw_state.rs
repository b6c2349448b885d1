//! What a configuration asks of the mesh's draw: the fragment shader's
//! fault flags, the `slow-gpu` redraws' state, the pass a pipeline targets
//! and the sub-pixel jitter.

use super::*;

/// The mesh fragment shader's flags of a config (its injected faults).
pub(super) fn mesh_fragment_flags(cfg: &RenderConfig) -> u32 {
    use crate::pipeline::mesh_flags::{DOUBLE_SRGB, FLIP_V, SKIP_SRGB};
    let flip = if cfg.flip_v { FLIP_V } else { 0 };
    let srgb = match cfg.srgb_fault {
        None => 0,
        Some(SrgbFault::SkipEncode) => SKIP_SRGB,
        Some(SrgbFault::EncodeTwice) => DOUBLE_SRGB,
    };
    flip | srgb
}

/// The `slow-gpu` redraws' pipeline state: the case's, with LESS_OR_EQUAL.
pub(super) fn redraw_state(cfg: &RenderConfig) -> MeshState {
    MeshState {
        depth: DepthTest::LessOrEqual,
        ..cfg.mesh_state
    }
}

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
/// `cfg.subpixel_jitter` pixels (identity when there is none).
pub(super) fn jitter(cfg: &RenderConfig) -> Mat4 {
    let [x, y] = cfg.subpixel_jitter;
    if x == 0.0 && y == 0.0 {
        return Mat4::IDENTITY;
    }
    Mat4::from_translation(glam::Vec3::new(
        2.0 * x / cfg.width as f32,
        2.0 * y / cfg.height as f32,
        0.0,
    ))
}
