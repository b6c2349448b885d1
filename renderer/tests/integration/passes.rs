//! Every render-pass configuration on the default device, with validation
//! (synchronisation validation included) on: zero errors, and the
//! configurations that must agree do so bit for bit.

use crate::common::checker_scene;
use vkgate_renderer::{DeviceChoice, PassKind, RenderConfig, Renderer, SampleCount, Validation};

#[test]
fn every_configuration_renders_without_validation_errors_and_agrees() {
    let mut r = match Renderer::new(&DeviceChoice::Default, Validation::OnWithSync) {
        Ok(r) => r,
        Err(e) => panic!("no Vulkan device: {e}"),
    };
    assert!(
        r.validation().is_some(),
        "tests need the validation layers installed"
    );
    let scene = r.load(&checker_scene()).expect("upload");
    for samples in [SampleCount::X1, SampleCount::X4] {
        let mut plain = vec![];
        let mut post = vec![];
        for pass in PassKind::ALL {
            let mut cfg = RenderConfig::new(64, 48);
            cfg.samples = samples;
            cfg.pass = pass;
            cfg.threads = 2;
            cfg.frames = 2;
            let frame = r
                .render(scene, &cfg)
                .unwrap_or_else(|e| panic!("{pass} x{samples}: {e}"));
            let errors = r.take_validation_errors();
            assert!(errors.is_empty(), "{pass} x{samples}: {errors:#?}");
            assert_eq!(
                frame.pictures[0], frame.pictures[1],
                "{pass} x{samples} unstable"
            );
            if pass.is_post() {
                &mut post
            } else {
                &mut plain
            }
            .push((pass, frame.pictures[0].clone()));
        }
        for list in [&plain, &post] {
            for (pass, pic) in &list[1..] {
                let (p0, first) = &list[0];
                let diff = pic
                    .pixels()
                    .zip(first.pixels())
                    .filter(|(a, b)| a != b)
                    .count();
                assert_eq!(
                    diff, 0,
                    "{pass} differs from {p0} at x{samples} in {diff} pixels"
                );
            }
        }
        // The picture is not just the clear colour.
        let pic = &plain[0].1;
        let distinct: std::collections::HashSet<_> = pic.pixels().collect();
        assert!(distinct.len() > 3, "picture looks empty");
        pic.save(format!(
            "{}/first-light-x{samples}.png",
            env!("CARGO_TARGET_TMPDIR")
        ))
        .ok();
    }
}
