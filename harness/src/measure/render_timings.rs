//! The timing split that `vkgate render` prints: load, upload, record (per
//! thread and total), GPU, readback.

use vkgate_renderer::FrameTimings;

/// Per-field medians over timed frames (threads from the median frame).
pub fn median_timings(frames: &[FrameTimings]) -> FrameTimings {
    let med = |f: &dyn Fn(&FrameTimings) -> f64| {
        crate::stats::median(&frames.iter().map(f).collect::<Vec<_>>()).unwrap_or(0.0)
    };
    let mut sorted: Vec<&FrameTimings> = frames.iter().collect();
    sorted.sort_by(|a, b| a.frame_ms.total_cmp(&b.frame_ms));
    let mut t = sorted
        .get(sorted.len() / 2)
        .map(|t| (*t).clone())
        .unwrap_or_default();
    t.record_ms = med(&|f| f.record_ms);
    t.primary_ms = med(&|f| f.primary_ms);
    t.submit_ms = med(&|f| f.submit_ms);
    t.wait_ms = med(&|f| f.wait_ms);
    t.reset_ms = med(&|f| f.reset_ms);
    t.readback_ms = med(&|f| f.readback_ms);
    t.frame_ms = med(&|f| f.frame_ms);
    let gpu: Vec<f64> = frames.iter().filter_map(|f| f.gpu_ms).collect();
    t.gpu_ms = crate::stats::median(&gpu);
    t
}

pub fn format(load_ms: f64, upload_ms: f64, t: &FrameTimings, frames: usize) -> String {
    let mut s = format!("load {load_ms:.1} ms, upload {upload_ms:.1} ms");
    let threads: std::collections::HashSet<&str> =
        t.threads.iter().map(|p| p.thread.as_str()).collect();
    s += &format!(
        "\nrecord {:.2} ms wall ({} threads, {} pieces), primary {:.3} ms, submit {:.3} ms, wait {:.2} ms, pool reset {:.3} ms, readback {:.2} ms, frame {:.2} ms",
        t.record_ms,
        threads.len(),
        t.threads.len(),
        t.primary_ms,
        t.submit_ms,
        t.wait_ms,
        t.reset_ms,
        t.readback_ms,
        t.frame_ms
    );
    match t.gpu_ms {
        Some(g) => s += &format!("\ngpu {g:.3} ms"),
        None => s += "\ngpu n/a (no timestamps on this queue)",
    }
    for (name, ms) in &t.gpu_segments {
        s += &format!(", {name} {ms:.3}");
    }
    for span in &t.threads {
        s += &format!(
            "\n  thread {} pool {:#x}: draws {}..{} in {:.3} ms (reset {:.3})",
            span.thread,
            span.pool,
            span.first_draw,
            span.first_draw + span.draws,
            span.end_ms - span.start_ms,
            span.reset_ms
        );
    }
    if frames > 1 {
        s += &format!("\n(medians of {frames} timed frames)");
    }
    s
}
