//! Negative self-tests of synchronisation validation: for each hazard class
//! the installed layers can see (render-pass dependencies within a command
//! buffer), leave the one dependency that guards it out on purpose and
//! expect a SYNC-HAZARD error. The same configurations without the fault
//! are error-free (tests/passes.rs), so each error is the fault's.

use vkgate_renderer::{Fault, PassKind, RenderConfig, SampleCount, SyncFault};

#[test]
fn synchronisation_validation_sees_each_dependency_left_out() {
    let mut r = crate::common::renderer();
    let scene = r.load(&crate::common::checker_scene()).expect("upload");
    let faults = [
        (PassKind::Load, SyncFault::LoadAfterClear),
        (PassKind::TwoPass, SyncFault::PostReadAfterResolve),
        (PassKind::Subpass, SyncFault::InputAfterResolve),
    ];
    for samples in [SampleCount::X1, SampleCount::X4] {
        for (pass, fault) in faults {
            let mut cfg = RenderConfig::new(64, 48);
            cfg.samples = samples;
            cfg.pass = pass;
            cfg.faults = vec![Fault::MissingDependency(fault)];
            let _ = r.render(scene, &cfg);
            let errors = r.take_validation_errors();
            assert!(
                errors.iter().any(|e| e.contains("SYNC-HAZARD")),
                "{pass} x{samples} without its {fault:?} dependency raised no hazard: {errors:#?}"
            );
            // And the intact configuration stays clean.
            cfg.faults.clear();
            r.render(scene, &cfg).expect("render");
            let errors = r.take_validation_errors();
            assert!(errors.is_empty(), "{pass} x{samples}: {errors:#?}");
        }
    }
}
