//! The validation messenger works: a deliberately invalid call comes back
//! from `take_validation_errors` with its VUID, and the log is empty again
//! afterwards. (Every other test asserts zero errors after its renders; this
//! one shows that "zero" is not a dead messenger.)
//!
//! No public path makes an invalid call any more: the one there was —
//! `Renderer::load` of a hand-built `Scene` whose mip chain is too long,
//! which went to vkCreateImage as is (VUID-VkImageCreateInfo-mipLevels-00958)
//! — is now refused with an input error, which this test also checks. So the
//! error is provoked through the hidden `Renderer::provoke_validation_error`
//! (vkCreateSampler with maxLod < minLod).

use crate::common::{assert_no_validation_errors, checker_scene, renderer};
use vkgate_renderer::scene::Texture;
use vkgate_renderer::{RenderConfig, RenderError};

#[test]
fn messenger_reports_a_deliberate_error_with_its_vuid() {
    let r = renderer();
    assert_no_validation_errors(&r, "a fresh renderer");
    r.provoke_validation_error();
    let errors = r.take_validation_errors();
    assert!(
        errors
            .iter()
            .any(|e| e.contains("VUID-VkSamplerCreateInfo-maxLod-01973")),
        "expected the maxLod VUID from the messenger, got {errors:#?}"
    );
    // Taken means taken.
    assert_no_validation_errors(&r, "after take_validation_errors");
}

#[test]
fn a_wrong_mip_chain_is_refused_before_vulkan_sees_it() {
    let mut r = renderer();
    let mut scene = checker_scene();
    // 4x4 has 3 levels; 5 were given, and a short level 0.
    for mips in [
        (0..5).map(|_| vec![128u8; 4 * 4 * 4]).collect::<Vec<_>>(),
        vec![vec![128u8; 4 * 4 * 4 - 4], vec![128; 16], vec![128; 4]],
    ] {
        scene.textures[0] = Texture {
            name: "bad chain".into(),
            width: 4,
            height: 4,
            mips,
        };
        match r.load(&scene) {
            Err(RenderError::Input(_)) => {}
            other => panic!("a wrong mip chain gave {:?}", other.map(|_| ())),
        }
        assert_no_validation_errors(&r, "load of a wrong mip chain");
    }
    // The renderer is still usable for a valid scene.
    let id = r.load(&checker_scene()).expect("upload a valid scene");
    r.render(id, &RenderConfig::new(32, 32)).expect("render");
    assert_no_validation_errors(&r, "valid scene after the invalid ones");
}
