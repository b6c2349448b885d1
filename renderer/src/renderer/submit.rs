//! How the renderer submits: the three kinds of submission, each a
//! timeline value that the next waits on, and what a render's submission
//! faults do to the one they strike.

use super::*;

/// What is submitted, which decides how: the name its `vkQueueSubmit`
/// has in errors, and whether a render's submission fault strikes it. The
/// fault travels in the one kind it can strike, so no other submission
/// can be given one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Submission {
    /// A scene's upload (`Uploader::run_once`): never faulted, the faults
    /// are the render's.
    Upload,
    /// A frame's primary: the render's pass, resolve and post effect. A
    /// device-lost or GPU-hang fault strikes it (a wait-forever fault
    /// strikes the host's wait instead).
    Render { fault: Option<SubmitFault> },
    /// A frame's copy of the picture to the host.
    Readback,
}

impl Submission {
    /// The call as errors name it.
    fn call(self) -> &'static str {
        match self {
            Submission::Render { .. } => "vkQueueSubmit (render)",
            // An upload is named as a readback, as it was when a string
            // chose the name (kept so that error texts do not change).
            Submission::Upload | Submission::Readback => "vkQueueSubmit (readback)",
        }
    }

    /// The submission fault that strikes this submission.
    fn fault(self) -> Option<SubmitFault> {
        match self {
            Submission::Render { fault } => fault,
            Submission::Upload | Submission::Readback => None,
        }
    }
}

impl Renderer {
    /// Submits `cb` waiting for timeline value `wait`; returns the value it
    /// signals.
    pub(super) fn submit(
        &mut self,
        cb: vk::CommandBuffer,
        wait: u64,
        kind: Submission,
    ) -> Result<u64> {
        let signal = self.value + 1;
        let mut extra = vec![];
        match kind.fault() {
            Some(SubmitFault::DeviceLost) => {
                return Err(RenderError::vk(
                    "vkQueueSubmit",
                    vk::Result::ERROR_DEVICE_LOST,
                ));
            }
            Some(SubmitFault::GpuHang) => {
                if !self.sync.is_timeline() {
                    return Err(RenderError::NotSupported(
                        "an injected GPU hang waits on a timeline semaphore, which this target lacks"
                            .into(),
                    ));
                }
                // The GPU waits, before any of the frame's commands, on
                // value 1 of a semaphore that nothing ever signals.
                extra.push((self.hang_semaphore()?, 1));
            }
            Some(SubmitFault::WaitForever) | None => {}
        }
        debug_assert_eq!(wait + 1, signal, "submissions are chained in order");
        let submitted = self.sync.submit(&self.dev, cb, signal, &extra, kind.call());
        if let Err(e) = &submitted {
            self.wedge_on(e);
        }
        submitted?;
        self.value = signal;
        Ok(signal)
    }

    /// The never-signalled semaphore of `Fault::GpuHang`.
    fn hang_semaphore(&mut self) -> Result<vk::Semaphore> {
        if self.hang == vk::Semaphore::null() {
            let mut type_info = vk::SemaphoreTypeCreateInfo::default()
                .semaphore_type(vk::SemaphoreType::TIMELINE)
                .initial_value(0);
            let info = vk::SemaphoreCreateInfo::default().push_next(&mut type_info);
            // SAFETY: valid create info; destroyed in Drop (leaked when wedged).
            self.hang = unsafe { self.dev.raw.create_semaphore(&info, None) }
                .map_err(vk_err("vkCreateSemaphore"))?;
        }
        Ok(self.hang)
    }
}
