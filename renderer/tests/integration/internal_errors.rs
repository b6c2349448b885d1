//! Errors that are vkgate's own fault are `RenderError::Internal`, distinct
//! from `Input` (the case's fault): the runner reports them differently.

use crate::common::{assert_no_validation_errors, checker_scene, renderer};
use vkgate_renderer::{RenderConfig, RenderError};

#[test]
fn rendering_an_unloaded_scene_is_an_internal_error() {
    let mut r = renderer();
    let id = r.load(&checker_scene()).expect("upload");
    r.unload(id);
    match r.render(id, &RenderConfig::new(32, 32)) {
        Err(e @ RenderError::Internal(_)) => {
            assert!(e.is_internal());
            assert!(e.to_string().contains("scene not loaded"), "{e}");
        }
        other => panic!("render of an unloaded scene gave {:?}", other.map(|_| ())),
    }
    assert_no_validation_errors(&r, "render of an unloaded scene");
}

#[test]
fn bad_configuration_stays_an_input_error() {
    let mut r = renderer();
    let id = r.load(&checker_scene()).expect("upload");
    let mut cfg = RenderConfig::new(32, 32);
    cfg.threads = 0;
    match r.render(id, &cfg) {
        Err(e @ RenderError::Input(_)) => assert!(!e.is_internal()),
        other => panic!("zero threads gave {:?}", other.map(|_| ())),
    }
    assert_no_validation_errors(&r, "zero threads");
}
