//! What a render returns: the pictures of its timed frames and their
//! timings.

use crate::record::ThreadSpan;
use image::RgbaImage;
use serde::Serialize;
use std::time::Duration;

/// Timings of one frame, in milliseconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrameTimings {
    /// Wall time of the parallel recording, spawn to join.
    pub record_ms: f64,
    pub threads: Vec<ThreadSpan>,
    /// The serial part: recording the primary (and the background secondary).
    pub primary_ms: f64,
    pub submit_ms: f64,
    /// Host wait on the frame's last timeline value.
    pub wait_ms: f64,
    /// After the wait: resetting the recording threads' pools for the
    /// frame's slot, so that the next recording does not pay for it.
    pub reset_ms: f64,
    /// Copying the mapped readback buffer into the picture.
    pub readback_ms: f64,
    /// The whole frame on the CPU, recording to picture.
    pub frame_ms: f64,
    /// GPU time of the frame's work from timestamps, when the queue has them.
    pub gpu_ms: Option<f64>,
    /// The spans of the frame's timestamps that the configuration has, in
    /// this order: clear, pass, resolve, post (the renderer's `timestamps`
    /// table says what each measures).
    pub gpu_segments: Vec<(String, f64)>,
    /// Process CPU time over wall time during the frame (1.0 = one core
    /// busy), less the time idle recording threads spent spinning for the
    /// next frame: the "total CPU usage" of the paper's Table 1. `None`
    /// where not measurable.
    pub cpu_utilisation: Option<f64>,
}

/// CPU time of the whole process (all threads), for the utilisation figure.
pub(super) fn process_cpu_time() -> Option<Duration> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec into the valid pointer.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
        (rc == 0).then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// The result of a render: a picture per timed frame and their timings.
pub struct Frame {
    pub pictures: Vec<RgbaImage>,
    pub timings: Vec<FrameTimings>,
    /// Facts about how the configuration was realised on this device.
    pub notes: Vec<String>,
    /// Whether the transient attachments got lazily allocated memory.
    pub lazily_allocated: Option<bool>,
    /// The attachments' memory traffic per frame, from the plan drawn
    /// with (its depth format included: D16 where the target lacks D32).
    pub traffic: crate::traffic::Traffic,
}

impl Frame {
    pub fn picture(&self) -> &RgbaImage {
        self.pictures
            .last()
            .expect("a frame has at least one picture")
    }
}
