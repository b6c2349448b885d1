//! GPU timestamps: where the queue family has `timestampValidBits` (lavapipe
//! does), every frame reports a positive GPU time and the segments its
//! configuration has: always "pass", "resolve" for the resolve-outside pass
//! kinds at MSAA, "clear" for `load`, "post" for the two-pass kind.

use crate::common::{assert_no_validation_errors, checker_scene, renderer};
use vkgate_renderer::{PassKind, RenderConfig};

#[test]
fn frames_report_gpu_time_and_segments() {
    let mut r = renderer();
    let valid_bits = r.info().timestamp_valid_bits;
    let driver = r.info().driver.clone();
    let id = r.load(&checker_scene()).expect("upload");
    for pass in [PassKind::Tiled, PassKind::Load] {
        let mut cfg = RenderConfig::new(64, 64);
        cfg.pass = pass;
        cfg.frames = 2;
        let frame = r.render(id, &cfg).unwrap_or_else(|e| panic!("{pass}: {e}"));
        assert_no_validation_errors(&r, &format!("{pass}"));
        for (i, t) in frame.timings.iter().enumerate() {
            if valid_bits == 0 {
                assert_eq!(
                    t.gpu_ms, None,
                    "{pass} frame {i}: no timestamps, yet a GPU time"
                );
                assert!(t.gpu_segments.is_empty());
                continue;
            }
            let gpu = t
                .gpu_ms
                .unwrap_or_else(|| panic!("{pass} frame {i}: no GPU time on {driver}"));
            assert!(
                gpu.is_finite() && gpu > 0.0 && gpu < 60_000.0,
                "{pass} frame {i}: GPU time {gpu} ms"
            );
            let names: Vec<&str> = t.gpu_segments.iter().map(|(n, _)| n.as_str()).collect();
            assert!(
                names.contains(&"pass"),
                "{pass} frame {i}: segments {names:?}"
            );
            if pass == PassKind::Load {
                assert!(
                    names.contains(&"clear"),
                    "{pass} frame {i}: segments {names:?}"
                );
            }
            for (name, ms) in &t.gpu_segments {
                assert!(
                    ms.is_finite() && *ms >= 0.0 && *ms <= gpu * 1.0001 + 1e-6,
                    "{pass} frame {i}: segment {name} {ms} ms of a {gpu} ms frame"
                );
            }
        }
    }
    // lavapipe has timestamps: the check above must not have been skipped.
    if driver == "lavapipe" {
        assert!(valid_bits > 0, "lavapipe reports no timestampValidBits");
    }
}
