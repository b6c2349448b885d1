//! The portability paths a target profile asks for, on the host's device:
//! without a timeline semaphore (fences and binary semaphores order the
//! queue work) the picture is bit for bit the timeline path's; D16_UNORM
//! depth draws the same picture at MSAA 1 and 4 but where depth precision
//! decides (compared here only for validation and coverage; the suite
//! judges it by the envelope). No validation error on either path.

use crate::common::{assert_no_validation_errors, load_scene, renderer};
use vkgate_renderer::{
    Camera, DeviceChoice, DeviceOptions, PassKind, RenderConfig, Renderer, SampleCount, Validation,
};

const CORNELL: &str = "cornell/cornell_box.obj";

fn picture(r: &mut Renderer, samples: SampleCount, pass: PassKind) -> image::RgbaImage {
    let id = r.load(&load_scene(CORNELL)).unwrap();
    let mut cfg = RenderConfig::new(128, 128);
    cfg.samples = samples;
    cfg.threads = 2;
    cfg.pass = pass;
    // Two frames: both frame slots, so fences and semaphores are reused.
    cfg.frames = 3;
    cfg.camera = Camera::Framed {
        yaw_deg: 180.0,
        pitch_deg: 10.0,
        fov_deg: 40.0,
    };
    let frame = r.render(id, &cfg).unwrap();
    frame.picture().clone()
}

fn with(options: DeviceOptions) -> Renderer {
    let r = Renderer::with_options(&DeviceChoice::Default, Validation::OnWithSync, options)
        .unwrap_or_else(|e| panic!("no Vulkan device: {e}"));
    assert!(r.validation().is_some(), "tests need the validation layers");
    r
}

#[test]
fn the_fence_path_draws_the_timeline_paths_picture() {
    let mut timeline = renderer();
    let mut fences = with(DeviceOptions {
        timeline_semaphore: false,
        depth_d16: false,
        timestamps: false,
        cores: None,
    });
    for (samples, pass) in [
        (SampleCount::X1, PassKind::Tiled),
        (SampleCount::X4, PassKind::TwoPass),
        (SampleCount::X4, PassKind::Load),
    ] {
        let a = picture(&mut timeline, samples, pass);
        let b = picture(&mut fences, samples, pass);
        assert_no_validation_errors(&fences, &format!("fences, x{samples} {pass:?}"));
        assert!(
            a == b,
            "x{samples} {pass:?}: the fence path drew another picture"
        );
        let (reached, submitted) = fences.timeline_progress().unwrap();
        assert_eq!(reached, submitted, "every submission waited for");
    }
    assert_no_validation_errors(&timeline, "timeline");
    // Without timestamps (as the target): CPU-side timings only.
    let id = fences.load(&load_scene(CORNELL)).unwrap();
    let frame = fences.render(id, &RenderConfig::new(64, 64)).unwrap();
    assert!(frame
        .timings
        .iter()
        .all(|t| t.gpu_ms.is_none() && t.frame_ms > 0.0));
}

#[test]
fn d16_depth_draws_the_scene_without_validation_errors() {
    let mut d32 = renderer();
    let mut d16 = with(DeviceOptions {
        timeline_semaphore: false,
        depth_d16: true,
        timestamps: true,
        cores: None,
    });
    for samples in [SampleCount::X1, SampleCount::X4] {
        let a = picture(&mut d32, samples, PassKind::Tiled);
        let b = picture(&mut d16, samples, PassKind::Tiled);
        assert_no_validation_errors(&d16, &format!("D16, x{samples}"));
        let differing = a
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 3))
            .count();
        // The same scene: at most a few pixels where 16 bits of depth
        // resolve a crease differently (0.5 % of the picture).
        assert!(
            differing * 200 <= (a.width() * a.height()) as usize,
            "x{samples}: {differing} pixels differ with D16 depth"
        );
    }
    // The traffic a frame reports is that of the plan it drew with: a
    // stored depth attachment moves 2 bytes a sample under D16, 4 under D32.
    let depth_stored = |r: &mut Renderer| {
        let id = r.load(&load_scene(CORNELL)).unwrap();
        let mut cfg = RenderConfig::new(64, 64);
        cfg.pass = PassKind::Baseline;
        let frame = r.render(id, &cfg).unwrap();
        frame
            .traffic
            .attachments
            .iter()
            .filter(|a| a.name == "depth")
            .map(|a| a.stored)
            .sum::<u64>()
    };
    assert_eq!(depth_stored(&mut d32), 64 * 64 * 4);
    assert_eq!(depth_stored(&mut d16), 64 * 64 * 2);
}

/// What a MoltenVK target without `samplerMipLodBias` (the M1, the Radeon
/// Pro 560, the UHD 630) forbids is never created: every sampler and image
/// view of the default suite's configurations, on the textured meshes,
/// records a zero LOD bias and the identity swizzle.
#[test]
fn no_sampler_uses_a_lod_bias_and_no_view_a_swizzle() {
    let mut r = renderer();
    for mesh in ["mask/mask.gltf", "box/glTF/BoxTextured.gltf", CORNELL] {
        let id = r.load(&load_scene(mesh)).unwrap();
        for samples in [SampleCount::X1, SampleCount::X4] {
            for pass in PassKind::ALL {
                if pass == PassKind::Dynamic && !r.info().dynamic_rendering {
                    continue;
                }
                let mut cfg = RenderConfig::new(64, 64);
                cfg.samples = samples;
                cfg.pass = pass;
                r.render(id, &cfg).unwrap();
            }
        }
    }
    assert_no_validation_errors(&r, "every configuration");
    let created = r.created_objects();
    assert!(
        created.samplers > 0 && created.image_views > 0,
        "{created:?}"
    );
    assert!(
        created.lod_biases.is_empty(),
        "LOD biases used: {:?}",
        created.lod_biases
    );
    assert_eq!(created.swizzled_views, 0);
}
