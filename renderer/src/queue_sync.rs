//! How the renderer orders its submissions and waits for them: a timeline
//! semaphore (the default), or, for targets without `timelineSemaphore`
//! (the Android baselines), a chain of binary semaphores with one fence per
//! submission.
//!
//! Both number submissions 1, 2, 3, … and offer the same two operations:
//! submit `cb` after everything submitted before it, and wait on the host
//! until submission `n` has finished. On one queue, a fence signals only
//! after every earlier submission has finished too (its first
//! synchronisation scope covers all commands earlier in submission order),
//! so waiting for fence `n` is waiting for value `n`.

use crate::context::Device;
use crate::error::{vk_err, RenderError, Result};
use ash::vk;
use std::collections::VecDeque;
use std::time::Duration;

/// A submission of the fence path not yet seen finished.
struct Pending {
    value: u64,
    fence: vk::Fence,
    /// The binary semaphore this submission waited on: free for reuse once
    /// the submission has finished.
    waited: Option<vk::Semaphore>,
}

#[derive(Default)]
pub(crate) struct FenceChain {
    pending: VecDeque<Pending>,
    /// Signalled by the last submission and waited on by none yet.
    last_signal: Option<vk::Semaphore>,
    free_fences: Vec<vk::Fence>,
    free_semaphores: Vec<vk::Semaphore>,
    reached: u64,
}

pub(crate) enum QueueSync {
    Timeline(vk::Semaphore),
    Fences(FenceChain),
}

impl QueueSync {
    pub(crate) fn new(dev: &Device) -> Result<QueueSync> {
        if !dev.timeline {
            return Ok(QueueSync::Fences(FenceChain::default()));
        }
        let mut type_info = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        let info = vk::SemaphoreCreateInfo::default().push_next(&mut type_info);
        // SAFETY: valid create info; destroyed in `destroy`.
        let sem = unsafe { dev.raw.create_semaphore(&info, None) }
            .map_err(vk_err("vkCreateSemaphore"))?;
        Ok(QueueSync::Timeline(sem))
    }

    /// Whether this is the timeline path (the fence path creates no
    /// timeline semaphore at all: the target lacks the feature).
    pub(crate) fn is_timeline(&self) -> bool {
        matches!(self, QueueSync::Timeline(_))
    }

    /// Submits `cb` to run after submission `value - 1` and signal `value`;
    /// `extra_waits` are further timeline semaphores and values the GPU
    /// waits on first (the injected GPU hang; timeline path only).
    pub(crate) fn submit(
        &mut self,
        dev: &Device,
        cb: vk::CommandBuffer,
        value: u64,
        extra_waits: &[(vk::Semaphore, u64)],
        what: &'static str,
    ) -> Result<()> {
        let cbs = [cb];
        let stage = vk::PipelineStageFlags::ALL_COMMANDS;
        match self {
            QueueSync::Timeline(sem) => {
                let mut wait_sems = vec![*sem];
                let mut waits = vec![value - 1];
                for &(s, v) in extra_waits {
                    wait_sems.push(s);
                    waits.push(v);
                }
                let stages = vec![stage; wait_sems.len()];
                let sems = [*sem];
                let signals = [value];
                let mut timeline = vk::TimelineSemaphoreSubmitInfo::default()
                    .wait_semaphore_values(&waits)
                    .signal_semaphore_values(&signals);
                let info = vk::SubmitInfo::default()
                    .wait_semaphores(&wait_sems)
                    .wait_dst_stage_mask(&stages)
                    .command_buffers(&cbs)
                    .signal_semaphores(&sems)
                    .push_next(&mut timeline);
                // SAFETY: the queue is used from the renderer's thread only;
                // `cb` is recorded; the semaphores are alive.
                unsafe { dev.raw.queue_submit(dev.queue, &[info], vk::Fence::null()) }
                    .map_err(|e| RenderError::vk(what, e))
            }
            QueueSync::Fences(chain) => {
                // The renderer refuses the injected GPU hang (a timeline
                // wait) before it gets here on this path.
                debug_assert!(extra_waits.is_empty(), "timeline waits on the fence path");
                let fence = match chain.free_fences.pop() {
                    Some(f) => f,
                    // SAFETY: plain create; destroyed in `destroy`.
                    None => unsafe { dev.raw.create_fence(&vk::FenceCreateInfo::default(), None) }
                        .map_err(vk_err("vkCreateFence"))?,
                };
                let signal = match chain.free_semaphores.pop() {
                    Some(s) => s,
                    // SAFETY: a binary semaphore; destroyed in `destroy`.
                    None => unsafe {
                        dev.raw
                            .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                    }
                    .map_err(vk_err("vkCreateSemaphore"))?,
                };
                let waited = chain.last_signal.take();
                let wait_sems: Vec<vk::Semaphore> = waited.into_iter().collect();
                let stages = vec![stage; wait_sems.len()];
                let sems = [signal];
                let info = vk::SubmitInfo::default()
                    .wait_semaphores(&wait_sems)
                    .wait_dst_stage_mask(&stages)
                    .command_buffers(&cbs)
                    .signal_semaphores(&sems);
                // SAFETY: as above; the fence is unsignalled (new or reset).
                let submitted = unsafe { dev.raw.queue_submit(dev.queue, &[info], fence) }
                    .map_err(|e| RenderError::vk(what, e));
                if let Err(e) = submitted {
                    // Nothing was queued: the wait semaphore is still
                    // pending, the new objects unused.
                    chain.last_signal = waited;
                    chain.free_fences.push(fence);
                    chain.free_semaphores.push(signal);
                    return Err(e);
                }
                chain.last_signal = Some(signal);
                chain.pending.push_back(Pending {
                    value,
                    fence,
                    waited,
                });
                Ok(())
            }
        }
    }

    /// Waits until submission `value` has finished, at most `timeout`.
    /// `u64::MAX` is a value nothing will reach (the injected host hang).
    pub(crate) fn wait(&mut self, dev: &Device, value: u64, timeout: Duration) -> Result<bool> {
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        match self {
            QueueSync::Timeline(sem) => {
                let sems = [*sem];
                let values = [value];
                let info = vk::SemaphoreWaitInfo::default()
                    .semaphores(&sems)
                    .values(&values);
                // SAFETY: the semaphore is alive.
                match unsafe { dev.raw.wait_semaphores(&info, nanos) } {
                    Ok(()) => Ok(true),
                    Err(vk::Result::TIMEOUT) => Ok(false),
                    Err(e) => Err(RenderError::vk("vkWaitSemaphores", e)),
                }
            }
            QueueSync::Fences(chain) => {
                if value <= chain.reached {
                    return Ok(true);
                }
                let submitted = chain.pending.back().map_or(chain.reached, |p| p.value);
                if value > submitted {
                    // A value nothing will signal: the wait runs out.
                    std::thread::sleep(timeout.min(Duration::from_secs(3600)));
                    return Ok(false);
                }
                let Some(target) = chain.pending.iter().find(|p| p.value >= value) else {
                    return Ok(true);
                };
                let fences = [target.fence];
                let reached = target.value;
                // SAFETY: the fence is alive and was submitted.
                match unsafe { dev.raw.wait_for_fences(&fences, true, nanos) } {
                    Ok(()) => {}
                    Err(vk::Result::TIMEOUT) => return Ok(false),
                    Err(e) => return Err(RenderError::vk("vkWaitForFences", e)),
                }
                chain.retire(dev, reached)?;
                Ok(value <= chain.reached)
            }
        }
    }

    /// The value reached so far.
    pub(crate) fn reached(&mut self, dev: &Device) -> Result<u64> {
        match self {
            // SAFETY: the semaphore is alive.
            QueueSync::Timeline(sem) => unsafe { dev.raw.get_semaphore_counter_value(*sem) }
                .map_err(vk_err("vkGetSemaphoreCounterValue")),
            QueueSync::Fences(chain) => {
                let mut done = chain.reached;
                for p in &chain.pending {
                    // SAFETY: the fence is alive.
                    match unsafe { dev.raw.get_fence_status(p.fence) } {
                        Ok(true) => done = p.value,
                        Ok(false) => break,
                        Err(e) => return Err(RenderError::vk("vkGetFenceStatus", e)),
                    }
                }
                chain.retire(dev, done)?;
                Ok(chain.reached)
            }
        }
    }

    /// Destroys what it created. Only once every submission has finished.
    pub(crate) fn destroy(&mut self, dev: &Device) {
        // SAFETY: the caller waited for every submission; null is ignored.
        unsafe {
            match self {
                QueueSync::Timeline(sem) => dev.raw.destroy_semaphore(*sem, None),
                QueueSync::Fences(chain) => {
                    for p in chain.pending.drain(..) {
                        dev.raw.destroy_fence(p.fence, None);
                        if let Some(s) = p.waited {
                            dev.raw.destroy_semaphore(s, None);
                        }
                    }
                    for f in chain.free_fences.drain(..) {
                        dev.raw.destroy_fence(f, None);
                    }
                    for s in chain
                        .free_semaphores
                        .drain(..)
                        .chain(chain.last_signal.take())
                    {
                        dev.raw.destroy_semaphore(s, None);
                    }
                }
            }
        }
    }
}

impl FenceChain {
    /// Submissions up to `value` have finished: their fences and the
    /// semaphores they waited on go back to the free lists.
    fn retire(&mut self, dev: &Device, value: u64) -> Result<()> {
        while self.pending.front().is_some_and(|p| p.value <= value) {
            let p = self.pending.pop_front().expect("checked");
            // SAFETY: the fence has signalled, so nothing uses it.
            unsafe { dev.raw.reset_fences(&[p.fence]) }.map_err(vk_err("vkResetFences"))?;
            self.free_fences.push(p.fence);
            self.free_semaphores.extend(p.waited);
        }
        self.reached = self.reached.max(value);
        Ok(())
    }
}
