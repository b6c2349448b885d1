//! The renderer's teardown: a bounded wait for the last submission, then
//! every child destroyed in reverse creation order, or everything leaked
//! when the GPU may still use it.

use super::*;

impl Drop for Renderer {
    fn drop(&mut self) {
        // A bounded wait for the last submission, never an unbounded
        // vkDeviceWaitIdle: if it times out (or the renderer is wedged
        // already) the GPU may still use any of the objects below, so they
        // are leaked, and so is the Device (its Drop sees the mark).
        if !self.is_wedged()
            && self
                .wait_value(self.value, TEARDOWN_TIMEOUT, "teardown")
                .is_err()
        {
            self.dev.mark_wedged(Wedged::TimedOut);
        }
        if self.is_wedged() {
            return;
        }
        // Every submission has finished (the last timeline value, which each
        // submission's chain of waits leads to, is reached): destroy the
        // children in reverse creation order; the recording pool's threads
        // are joined and the Device goes last (field drop, in declaration
        // order).
        for s in self.scenes.iter_mut().flatten() {
            s.destroy(&self.dev);
        }
        for set in self.passes.values() {
            set.destroy(&self.dev);
        }
        for w in &self.workers {
            w.destroy(&self.dev.raw);
        }
        // SAFETY: every submission finished (above); null handles are ignored.
        unsafe {
            for s in &self.slots {
                self.dev.raw.destroy_command_pool(s.pool, None);
            }
            self.dev.raw.destroy_query_pool(self.queries, None);
            self.dev.raw.destroy_semaphore(self.hang, None);
        }
        self.sync.destroy(&self.dev);
        self.layouts.destroy(&self.dev);
    }
}
