//! `Fault::GpuHang`: the render's submission waits on the GPU for a
//! timeline value that nothing signals, so the queue really is blocked (not
//! just the host, as with `WaitForever`). The host's frame wait times out,
//! the renderer is wedged, and dropping it neither hangs nor destroys what
//! the blocked queue still holds (which validation would report).
//!
//! Alone in its own test binary: the blocked queue stays blocked until the
//! process exits.

mod common;

use common::{assert_no_validation_errors, checker_scene, renderer};
use std::time::{Duration, Instant};
use vkgate_renderer::{Fault, RenderConfig, RenderError, Renderer};

/// Drops `r` on another thread and fails (rather than hangs) if that takes
/// longer than `limit`.
fn drop_within(r: Renderer, limit: Duration) {
    let (tx, rx) = std::sync::mpsc::channel();
    let start = Instant::now();
    std::thread::spawn(move || {
        drop(r);
        let _ = tx.send(());
    });
    if rx.recv_timeout(limit).is_err() {
        panic!("dropping the renderer did not return within {limit:?}");
    }
    eprintln!("drop took {:?}", start.elapsed());
}

#[test]
fn gpu_hang_times_out_wedges_and_drops_promptly_without_destroying_in_use_objects() {
    let mut r = renderer();
    let id = r.load(&checker_scene()).expect("upload");
    let mut cfg = RenderConfig::new(32, 32);
    cfg.frame_timeout = Duration::from_secs(2);
    // The renderer works, and is not wedged, before the fault.
    r.render(id, &cfg).expect("render before the fault");
    assert!(!r.is_wedged());
    assert_no_validation_errors(&r, "render before the fault");

    let mut hung = cfg.clone();
    hung.faults.push(Fault::GpuHang);
    let start = Instant::now();
    match r.render(id, &hung) {
        Err(RenderError::Timeout(what)) => {
            assert!(what.contains("readback"), "timed out waiting for {what}")
        }
        other => panic!("a GPU hang gave {:?}", other.map(|_| ())),
    }
    let waited = start.elapsed();
    assert!(
        waited >= Duration::from_millis(1900) && waited < Duration::from_secs(10),
        "the render returned after {waited:?}, not after its 2 s frame timeout"
    );
    assert!(r.is_wedged(), "a timed-out frame must wedge the renderer");
    // The GPU really is blocked: the render's value was never reached.
    let (reached, submitted) = r.timeline_progress().expect("timeline value");
    assert!(
        reached < submitted,
        "timeline reached {reached} of {submitted}: the queue is not blocked"
    );
    assert_no_validation_errors(&r, "the hung render");

    // A wedged renderer refuses new work at once instead of queueing it
    // behind the hang.
    let start = Instant::now();
    assert!(matches!(r.render(id, &cfg), Err(RenderError::Timeout(_))));
    assert!(matches!(
        r.load(&checker_scene()),
        Err(RenderError::Timeout(_))
    ));
    assert!(start.elapsed() < Duration::from_secs(1));

    // Teardown: prompt, and it destroys nothing the pending submission uses
    // (destroying its wait semaphore, its command buffers or the images
    // would be validation errors), so the log stays empty.
    let log = r.validation_log();
    drop_within(r, Duration::from_secs(10));
    let errors = log.take();
    assert!(
        errors.is_empty(),
        "teardown of a wedged renderer: {} validation error(s):\n{}",
        errors.len(),
        errors.join("\n")
    );
}

#[test]
fn an_intact_renderer_tears_down_cleanly() {
    let mut r = renderer();
    let id = r.load(&checker_scene()).expect("upload");
    r.render(id, &RenderConfig::new(32, 32)).expect("render");
    assert!(!r.is_wedged());
    let log = r.validation_log();
    drop_within(r, Duration::from_secs(10));
    let errors = log.take();
    assert!(errors.is_empty(), "teardown: {errors:#?}");
}
