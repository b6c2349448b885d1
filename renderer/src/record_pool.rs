//! A persistent pool of recording threads: the alternative to spawning
//! scoped threads every frame. Each pool thread lives as long as the
//! renderer and runs one job per frame: recording its worker's secondary.
//! The workers (and their command pools) stay owned by the renderer and are
//! lent to exactly one thread per frame, as with scoped threads.

use crate::error::{RenderError, Result};
use crate::record::{record_range, DrawContext, ThreadSpan, Worker};
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Instant;

type Job = Box<dyn FnOnce() + Send + 'static>;

struct PoolThread {
    jobs: Option<mpsc::Sender<Job>>,
    handle: Option<JoinHandle<()>>,
}

#[derive(Default)]
pub(crate) struct RecordPool {
    threads: Vec<PoolThread>,
}

impl RecordPool {
    /// Records every worker's secondary for `slot`, one worker per pool thread.
    pub fn record(
        &mut self,
        dev: &ash::Device,
        workers: &mut [Worker],
        slot: usize,
        ranges: &[Range<usize>],
        ctx: &DrawContext<'_>,
        epoch: Instant,
    ) -> Result<Vec<ThreadSpan>> {
        while self.threads.len() < workers.len() {
            let (tx, rx) = mpsc::channel::<Job>();
            let handle = std::thread::Builder::new()
                .name(format!("vkgate-record-{}", self.threads.len()))
                .spawn(move || {
                    for job in rx {
                        job();
                    }
                })
                .map_err(|e| {
                    RenderError::Internal(format!("cannot start a recording thread: {e}"))
                })?;
            self.threads.push(PoolThread {
                jobs: Some(tx),
                handle: Some(handle),
            });
        }
        let (done_tx, done_rx) = mpsc::channel::<(usize, Result<ThreadSpan>)>();
        let mut sent = 0;
        for (i, (worker, range)) in workers.iter_mut().zip(ranges.iter().cloned()).enumerate() {
            let done = done_tx.clone();
            let job: Box<dyn FnOnce() + Send + '_> = Box::new(move || {
                let r = catch_unwind(AssertUnwindSafe(|| {
                    record_range(dev, worker, slot, range, ctx, epoch)
                }))
                .unwrap_or_else(|_| {
                    Err(RenderError::Internal("a recording thread panicked".into()))
                });
                let _ = done.send((i, r));
            });
            // SAFETY: the job borrows `dev`, `worker` and `ctx`, which outlive
            // this call, and this call does not return before every job it
            // sent has finished: each job sends exactly one message (panics
            // are caught), and a job dropped unrun drops its sender, so the
            // wait below ends either way. Only the lifetime is erased.
            let job: Job =
                unsafe { std::mem::transmute::<Box<dyn FnOnce() + Send + '_>, Job>(job) };
            if let Some(tx) = &self.threads[i].jobs {
                if tx.send(job).is_ok() {
                    sent += 1;
                }
            }
        }
        drop(done_tx);
        let mut spans: Vec<Option<Result<ThreadSpan>>> = (0..workers.len()).map(|_| None).collect();
        for _ in 0..sent {
            match done_rx.recv() {
                Ok((i, r)) => spans[i] = Some(r),
                Err(_) => break,
            }
        }
        spans
            .into_iter()
            .map(|s| {
                s.unwrap_or_else(|| Err(RenderError::Internal("a recording thread is gone".into())))
            })
            .collect()
    }
}

impl Drop for RecordPool {
    fn drop(&mut self) {
        for t in &mut self.threads {
            t.jobs.take(); // closes the channel: the thread's loop ends
            if let Some(h) = t.handle.take() {
                let _ = h.join();
            }
        }
    }
}
