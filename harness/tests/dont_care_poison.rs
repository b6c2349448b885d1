//! Proof that the checks bite: `dont-care` without its background draw, over
//! an attachment poisoned by an earlier pass, must be caught by the reference
//! comparison and by the equivalence check against `tiled`. Vulkan leaves
//! DONT_CARE contents undefined, so detection is asserted whenever the
//! undefined contents differ from the expected picture; when a driver happens
//! to produce the right pixels the test says so.

mod common;

use vkgate::gate::compare;
use vkgate::gate::suite::{Camera as SuiteCamera, Suite};
use vkgate_renderer::scene::Scene;
use vkgate_renderer::{
    Camera, DeviceChoice, Fault, PassKind, RenderConfig, Renderer, SampleCount, Validation,
};

const POISON: [u8; 4] = [255, 0, 255, 255];

#[test]
fn poisoned_dont_care_without_background_is_caught() {
    let root = common::root();
    let suite = Suite::load(&root.join("fixtures/default.toml")).expect("default suite");
    let mut renderer =
        Renderer::new(&DeviceChoice::Default, Validation::OnWithSync).expect("device");
    let mut scene_id = None;
    let mut checked = 0;
    for samples in [SampleCount::X1, SampleCount::X4] {
        let name = format!("mask/front/256x256/threads-1/msaa-{samples}/pass-dont-care");
        let case = suite.case(&name).expect("case in the default suite");
        if !renderer.info().supports_samples(samples.get()) {
            continue;
        }
        let id = *scene_id.get_or_insert_with(|| {
            let scene = Scene::load(case.fixture.source.mesh().unwrap()).expect("mask");
            renderer.load(&scene).expect("upload")
        });
        let mut cfg = RenderConfig::new(case.width, case.height);
        cfg.samples = samples;
        cfg.camera = match case.view.camera {
            SuiteCamera::Framed { yaw, pitch, fov } => Camera::Framed {
                yaw_deg: yaw,
                pitch_deg: pitch,
                fov_deg: fov,
            },
            _ => unreachable!("the mask's view is framed"),
        };
        cfg.pass = PassKind::Tiled;
        let good = renderer.render(id, &cfg).expect("tiled").pictures.remove(0);
        cfg.pass = PassKind::DontCare;
        let honest = renderer
            .render(id, &cfg)
            .expect("dont-care")
            .pictures
            .remove(0);
        cfg.faults = vec![Fault::DontCarePoison(POISON)];
        let poisoned = renderer
            .render(id, &cfg)
            .expect("poisoned dont-care")
            .pictures
            .remove(0);
        let errors = renderer.take_validation_errors();
        assert!(errors.is_empty(), "msaa-{samples}: {errors:#?}");

        // The honest variant is equivalent; the poisoned one must not be.
        assert_eq!(
            compare::differing_pixels(&honest, &good),
            0,
            "msaa-{samples}: dont-care differs from tiled"
        );
        let differing = compare::differing_pixels(&poisoned, &good);
        let reference = compare::load_reference(
            &root.join("reference-images").join(case.reference_path()),
            case.width,
            case.height,
        )
        .expect("reference");
        let against_reference = compare::compare(&case.compare, &poisoned, &reference);
        if differing == 0 {
            eprintln!("msaa-{samples}: this driver happened to produce the right pixels under DONT_CARE; nothing to catch");
            assert!(against_reference.passed);
            continue;
        }
        assert!(
            !against_reference.passed,
            "msaa-{samples}: {differing} pixels wrong, yet the reference comparison passed: {}",
            against_reference.message
        );
        checked += 1;
        let magenta = poisoned.pixels().filter(|p| p.0 == POISON).count();
        eprintln!("msaa-{samples}: caught: {differing} pixels differ from tiled ({magenta} show the poison); {}", against_reference.message);
    }
    // On lavapipe the poison survives the DONT_CARE load: it must be caught.
    if renderer.info().driver == "lavapipe" {
        assert!(
            checked > 0,
            "lavapipe kept no poison: the variant proved nothing"
        );
    }
}
