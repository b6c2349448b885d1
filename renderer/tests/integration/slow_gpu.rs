//! The `slow-gpu` fault redraws a fraction of the draws with a
//! LESS_OR_EQUAL mesh pipeline: more GPU work, the same picture bit for bit
//! (the same fragments win, with equal depth and the same colour), at any
//! sample count, pass configuration and thread count.

use crate::common::{assert_no_validation_errors, diff, load_scene, renderer};
use vkgate_renderer::{Camera, Fault, PassKind, RenderConfig, RenderError, SampleCount};

/// Triangles per draw, so that even the 12-triangle box has several draws
/// for the fraction to pick from.
const PER_CHUNK: usize = 2;

#[test]
fn slow_gpu_leaves_the_picture_bit_identical() {
    let mut r = renderer();
    let fixtures = [
        ("box", "box/glTF-Binary/BoxTextured.glb"),
        ("mask", "mask/mask.gltf"),
    ];
    for (name, path) in fixtures {
        let id = r
            .load_chunked(&load_scene(path), PER_CHUNK)
            .expect("upload");
        let draws = r.chunk_count(id);
        assert!(draws >= 6, "{name}: only {draws} draws");
        for pass in [PassKind::Tiled, PassKind::TwoPass, PassKind::Dynamic] {
            for samples in [SampleCount::X1, SampleCount::X4] {
                for threads in [1, 3] {
                    let what = format!("{name} {pass} x{samples} threads {threads}");
                    let mut cfg = RenderConfig::new(96, 96);
                    cfg.pass = pass;
                    cfg.samples = samples;
                    cfg.threads = threads;
                    cfg.camera = Camera::Framed {
                        yaw_deg: 30.0,
                        pitch_deg: 20.0,
                        fov_deg: 40.0,
                    };
                    let plain = r.render(id, &cfg).unwrap_or_else(|e| panic!("{what}: {e}"));
                    assert_no_validation_errors(&r, &what);
                    cfg.faults = vec![Fault::SlowGpu(0.5)];
                    let slow = r
                        .render(id, &cfg)
                        .unwrap_or_else(|e| panic!("{what} slow-gpu: {e}"));
                    assert_no_validation_errors(&r, &format!("{what} slow-gpu"));
                    let expected = format!("{} of {draws} draws redrawn", draws / 2);
                    assert!(
                        slow.notes.iter().any(|n| n.contains(&expected)),
                        "{what}: notes {:?}, expected {expected:?}",
                        slow.notes
                    );
                    let d = diff(plain.picture(), slow.picture(), 0, |_, _| true);
                    assert_eq!(d.count, 0, "{what}: slow-gpu 0.5 changed the picture: {d}");
                    // The picture is not just the clear colour.
                    let distinct: std::collections::HashSet<_> = plain.picture().pixels().collect();
                    assert!(distinct.len() > 3, "{what}: picture looks empty");
                }
            }
        }
    }
}

#[test]
fn slow_gpu_fraction_outside_0_1_is_an_input_error() {
    let mut r = renderer();
    let id = r.load(&crate::common::checker_scene()).expect("upload");
    for p in [0.0, -0.5, 1.5, f32::NAN] {
        let mut cfg = RenderConfig::new(16, 16);
        cfg.faults = vec![Fault::SlowGpu(p)];
        match r.render(id, &cfg) {
            Err(RenderError::Input(m)) => assert!(m.contains("slow-gpu"), "{m}"),
            other => panic!("slow-gpu {p} gave {:?}", other.map(|_| ())),
        }
    }
    // P = 1 redraws everything and is accepted.
    let mut cfg = RenderConfig::new(16, 16);
    cfg.faults = vec![Fault::SlowGpu(1.0)];
    r.render(id, &cfg).expect("slow-gpu 1.0");
    assert_no_validation_errors(&r, "slow-gpu 1.0");
}
