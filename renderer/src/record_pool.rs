//! A persistent pool of recording threads that balance the load.
//!
//! What the H100 measured with the earlier pool (a channel per thread, one
//! contiguous range each): at 16 threads equal ranges finished 0.9–2.3 ms
//! apart, so the slowest range set the frame, and every frame paid a
//! channel send and a wake-up per thread. Here:
//!
//! - the threads live as long as the renderer and wait for a frame by
//!   watching one atomic word (the frame's generation and how many threads
//!   it wants): on a GPU they spin for a short while after a frame, so
//!   back-to-back frames find them awake, then park, and threads that
//!   leave cores to spare spin through the GPU's part of the frame
//!   ([`RecordPool::set_spin_threads`]); on a CPU device such as lavapipe
//!   they park at once, leaving the cores to its rasteriser;
//! - a frame is cut into pieces (`chunk::pieces`, contiguous and in draw
//!   order, the largest first), which the frame's threads claim from a
//!   shared counter in order, each recording what it claims into its own
//!   pool, so a thread that starts late or runs slowly leaves its share to
//!   the others;
//! - the calling thread is thread 0: it publishes the frame and claims
//!   pieces like the others. A frame of N threads wakes N - 1 pool threads,
//!   and a frame of one wakes none;
//! - once every piece is claimed the caller closes the frame: it waits
//!   (spinning while a core is spare, then parked) for the threads that
//!   entered it, and a thread that comes later leaves it alone. Nothing
//!   waits for a thread that has not started: on the H200 the 16th of 16
//!   threads started 0.7-1.5 ms late, and with a piece reserved for each
//!   thread every frame waited for it. A frame may so be recorded by fewer
//!   threads than it was given (all of it by the caller, if the others
//!   wake after it is done); the picture is the same.
//!
//! The workers (and their command pools) stay owned by the renderer and
//! are lent each frame to exactly one thread (worker `t` to thread `t`);
//! the secondaries come back in piece order, which the primary executes.
//! Once the frame's wait returns, the threads can reset the pools for the
//! slot in parallel, each claiming workers from a counter
//! ([`RecordPool::reset`]; the renderer does so for large pools), so that
//! the next recording starts from empty pools instead of paying the reset
//! on its critical path.

use crate::error::{RenderError, Result};
use crate::record::{DrawContext, Recorded, Recording, Worker};
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle thread spins before parking, and how long the caller
/// spins for the last thread: long enough to cover the gap between two
/// frames recorded back to back, short enough that a frame's GPU wait is
/// not spent burning cores a CPU rasteriser needs.
const SPIN: Duration = Duration::from_micros(200);

/// How long a thread that recorded the last frame spins for the next one
/// where the pool may keep it busy ([`RecordPool::set_spin_threads`]):
/// longer than a GPU frame's wait and readback, so that frames recorded
/// back to back find their threads awake. Spinning 30 ms between frames on
/// the H200 took 8 threads' recording of the seed mesh 1.5x faster; 16
/// threads on its 16 cores starved the caller and ran 12x slower, hence
/// the limit on the threads. 50 ms covers the seed mesh's 1080p MSAA 4
/// frames (18 ms on the H200) with room; a thread whose last wait was
/// longer does not spin long for the next.
const LONG_SPIN: Duration = Duration::from_millis(50);

/// The word the threads watch: generation in the high bits, the frame's
/// thread count in the low 16 (read together, so a thread never pairs one
/// frame's generation with another's count). [`STOP`] ends the threads.
const COUNT_BITS: u32 = 16;
const STOP: u64 = u64::MAX;

/// The frame's entry word (`Shared::entry`): the generation's low 47 bits
/// above [`CLOSED`], and below it how many pool threads are inside (fewer
/// than 2^16, as the frame word's count). 47 bits do not wrap in any run,
/// so a thread that stalled between seeing a frame and entering it cannot
/// enter a later frame of another thread count.
const CLOSED: u64 = 1 << COUNT_BITS;
const INSIDE: u64 = CLOSED - 1;

fn entry_generation(generation: u64) -> u64 {
    (generation & ((1 << 47) - 1)) << (COUNT_BITS + 1)
}

/// What one frame asks of the pool. Lives on the caller's stack for the
/// frame; a pool thread reaches it through `Shared::job` only between
/// entering the frame and leaving it (`Shared::entry`).
struct Job<'a> {
    dev: &'a ash::Device,
    /// `workers[t]` is lent to thread `t` alone.
    workers: *mut Worker,
    slot: usize,
    task: Task<'a>,
}

enum Task<'a> {
    /// Record the frame's pieces.
    Record(RecordTask<'a>),
    /// Reset the slot's pool of every worker, claimed from `next`.
    Reset {
        next: &'a AtomicUsize,
        out: &'a [OnceLock<Result<()>>],
    },
}

struct RecordTask<'a> {
    pieces: &'a [Range<usize>],
    ctx: &'a DrawContext<'a>,
    epoch: Instant,
    /// The next piece to claim.
    next: &'a AtomicUsize,
    /// Per piece, its secondary (or error).
    out: &'a [OnceLock<Result<Recorded>>],
}

#[derive(Default)]
struct Shared {
    /// See [`COUNT_BITS`].
    frame: AtomicU64,
    /// The current job, type-erased (`*const Job`), valid for a thread
    /// inside the frame.
    job: AtomicUsize,
    /// The frame's generation, whether it is closed and the pool threads
    /// inside it (see [`CLOSED`]): a thread enters only an open frame of
    /// the generation it saw, and the caller returns only once the frame
    /// is closed and empty.
    entry: AtomicU64,
    /// Parking for idle threads (frame published) and for the caller (last
    /// thread out).
    idle: Mutex<()>,
    wake: Condvar,
    finished: Mutex<()>,
    done: Condvar,
    /// Frames of at most this many threads leave them spinning for
    /// [`LONG_SPIN`] (see [`RecordPool::set_spin_threads`]).
    spin_threads: AtomicUsize,
    /// Whether idle threads spin for [`SPIN`] before they park: not on a
    /// CPU device (see [`RecordPool::set_idle_spin`]).
    no_idle_spin: AtomicBool,
    /// Bumped by [`RecordPool::quiet`]: spinning threads park at once.
    quiet: AtomicU64,
    /// Nanoseconds the idle threads have spun, in all (for the frame's CPU
    /// usage, which should count work, not waiting).
    spun_ns: AtomicU64,
}

pub(crate) struct RecordPool {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    generation: u64,
    /// The host's cores: the caller spins for the last thread only while
    /// it leaves one to the recording threads (fewer threads than cores).
    cores: usize,
}

impl Default for RecordPool {
    fn default() -> Self {
        RecordPool {
            shared: Default::default(),
            threads: vec![],
            generation: 0,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

impl RecordPool {
    /// After a frame of at most `threads` threads, they spin for the next
    /// frame for [`LONG_SPIN`] rather than [`SPIN`]: for as many threads as
    /// there are cores to spare (0: never).
    pub fn set_spin_threads(&mut self, threads: usize) {
        self.shared.spin_threads.store(threads, Ordering::Relaxed);
    }

    pub fn spin_threads(&self) -> usize {
        self.shared.spin_threads.load(Ordering::Relaxed)
    }

    /// The cores the caller counts on: it spins for the last thread only
    /// with fewer threads than these (a worker's share under `--jobs`).
    pub fn set_cores(&mut self, cores: usize) {
        self.cores = cores.max(1);
    }

    /// Makes spinning threads park now: before threads other than the
    /// pool's record (the scoped recorder, the floor), so that those do not
    /// share the cores with spinners.
    pub fn quiet(&self) {
        self.shared.quiet.fetch_add(1, Ordering::Relaxed);
    }

    /// Nanoseconds the idle threads have spun so far.
    pub fn spun_ns(&self) -> u64 {
        self.shared.spun_ns.load(Ordering::Relaxed)
    }

    /// Whether idle threads spin for [`SPIN`] before they park. Off on a
    /// CPU device: its rasteriser runs between frames, on every core, and
    /// the spin only took cycles from it (1.7 % of the default suite's
    /// samples on 2 vCPUs).
    pub fn set_idle_spin(&mut self, on: bool) {
        self.shared.no_idle_spin.store(!on, Ordering::Relaxed);
    }

    /// Records `pieces` of the frame on up to one thread per worker (the
    /// caller and pool threads, see [`RecordPool::run`]); returns the
    /// secondaries in piece order.
    pub fn record(
        &mut self,
        dev: &ash::Device,
        workers: &mut [Worker],
        slot: usize,
        pieces: &[Range<usize>],
        ctx: &DrawContext<'_>,
        epoch: Instant,
    ) -> Result<Vec<Recorded>> {
        let threads = workers.len();
        if threads == 0 || threads >= 1 << COUNT_BITS || pieces.len() < threads {
            return Err(RenderError::Internal(format!(
                "{} pieces for {threads} recording threads",
                pieces.len()
            )));
        }
        let next = AtomicUsize::new(0);
        let out: Vec<OnceLock<Result<Recorded>>> =
            (0..pieces.len()).map(|_| OnceLock::new()).collect();
        let task = Task::Record(RecordTask {
            pieces,
            ctx,
            epoch,
            next: &next,
            out: &out,
        });
        self.run(dev, workers, slot, task)?;
        out.into_iter()
            .map(|o| {
                o.into_inner().unwrap_or_else(|| {
                    Err(RenderError::Internal("a piece was not recorded".into()))
                })
            })
            .collect()
    }

    /// Resets `slot`'s pool of every worker, in parallel on the caller and
    /// the pool's threads. The caller guarantees that the GPU is done with
    /// the slot (its frame's wait returned).
    pub fn reset(&mut self, dev: &ash::Device, workers: &mut [Worker], slot: usize) -> Result<()> {
        if workers.is_empty() {
            return Ok(());
        }
        let next = AtomicUsize::new(0);
        let out: Vec<OnceLock<Result<()>>> = (0..workers.len()).map(|_| OnceLock::new()).collect();
        self.run(
            dev,
            workers,
            slot,
            Task::Reset {
                next: &next,
                out: &out,
            },
        )?;
        out.into_iter().try_for_each(|o| {
            o.into_inner()
                .unwrap_or_else(|| Err(RenderError::Internal("a pool was not reset".into())))
        })
    }

    /// Runs `task` on as many threads as there are workers: the calling
    /// thread (thread 0) and pool threads 1.. (started here if not yet
    /// running), each taking part from when it enters until nothing is
    /// left to claim; returns once every thread that entered has left.
    fn run(
        &mut self,
        dev: &ash::Device,
        workers: &mut [Worker],
        slot: usize,
        task: Task<'_>,
    ) -> Result<()> {
        let threads = workers.len();
        let job = Job {
            dev,
            workers: workers.as_mut_ptr(),
            slot,
            task,
        };
        while self.threads.len() + 1 < threads {
            let index = self.threads.len() + 1;
            let shared = Arc::clone(&self.shared);
            let handle = std::thread::Builder::new()
                .name(format!("vkgate-record-{index}"))
                .spawn(move || thread_loop(&shared, index))
                .map_err(|e| {
                    RenderError::Internal(format!("cannot start a recording thread: {e}"))
                })?;
            self.threads.push(handle);
        }
        if threads == 1 {
            // No other thread to wake: record on this one, and let threads
            // spinning after an earlier frame park.
            self.quiet();
            take_part(&job, 0);
            return Ok(());
        }
        self.generation += 1;
        let s = &*self.shared;
        s.job.store(&job as *const Job as usize, Ordering::Relaxed);
        s.entry
            .store(entry_generation(self.generation), Ordering::Relaxed);
        {
            // Under the lock: a thread about to park checks the word while
            // holding it, so it cannot miss this frame.
            let _g = s.idle.lock().unwrap_or_else(|e| e.into_inner());
            s.frame.store(
                self.generation << COUNT_BITS | threads as u64,
                Ordering::Release,
            );
            s.wake.notify_all();
        }
        // The caller is already on a core: taking part here saves a
        // wake-up and leaves one core fewer to find for the pool.
        take_part(&job, 0);
        // Everything is claimed: a thread that has not entered yet would
        // find nothing to do, so it is not waited for.
        let inside = s.entry.fetch_or(CLOSED, Ordering::AcqRel) & INSIDE;
        // SAFETY (of the lent `job`): a pool thread touches it only between
        // entering this open frame and leaving it (panics in recording are
        // caught, so every thread that enters leaves), and this call does
        // not return before the closed frame is empty. Spinning while
        // every core records would take one from them.
        if inside > 0 {
            wait_until_empty(
                s,
                if threads < self.cores {
                    SPIN
                } else {
                    Duration::ZERO
                },
            );
        }
        s.job.store(0, Ordering::Relaxed);
        Ok(())
    }
}

/// Thread `index`'s part of the job: claims from the job's counter until
/// nothing is left.
fn take_part(job: &Job<'_>, index: usize) {
    catching(|| match &job.task {
        Task::Record(task) => {
            // SAFETY: `index < workers.len()`, and `workers[index]` is lent
            // to thread `index` alone for the frame.
            let worker = unsafe { &mut *job.workers.add(index) };
            record_share(job.dev, job.slot, task, worker);
        }
        Task::Reset { next, out } => loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(done) = out.get(i) else { break };
            // SAFETY: `i < out.len() = workers.len()`, and the counter
            // hands worker `i` to this thread alone.
            let worker = unsafe { &mut *job.workers.add(i) };
            let _ = done.set(worker.reset(job.dev, job.slot).map(|_| ()));
        },
    });
}

/// Runs `f`, catching a panic. Its payload is leaked, not dropped: a
/// payload whose drop panicked would unwind out of the guard, past the
/// caller's wait or a thread's `leave`, with threads still inside.
fn catching<T>(f: impl FnOnce() -> T) -> Option<T> {
    catch_unwind(AssertUnwindSafe(f))
        .map_err(std::mem::forget)
        .ok()
}

/// Enters the frame of `generation` if it is still open.
fn enter(s: &Shared, generation: u64) -> bool {
    let mut e = s.entry.load(Ordering::Acquire);
    loop {
        if e & !(CLOSED | INSIDE) != entry_generation(generation) || e & CLOSED != 0 {
            return false;
        }
        match s
            .entry
            .compare_exchange_weak(e, e + 1, Ordering::AcqRel, Ordering::Acquire)
        {
            Ok(_) => return true,
            Err(now) => e = now,
        }
    }
}

/// Leaves the frame; the last thread out of a closed frame wakes the
/// caller.
fn leave(s: &Shared) {
    let before = s.entry.fetch_sub(1, Ordering::AcqRel);
    if before & CLOSED != 0 && before & INSIDE == 1 {
        let _g = s.finished.lock().unwrap_or_else(|e| e.into_inner());
        s.done.notify_one();
    }
}

/// Spins for `spin` (or until `give_up` says so) until `ready` gives a
/// value, then waits on `cv` (whose notifier changes what `ready` reads
/// while holding `lock`, so no wake-up is missed). Returns the value and
/// how long it spun.
fn spin_then_park<T>(
    lock: &Mutex<()>,
    cv: &Condvar,
    spin: Duration,
    give_up: impl Fn() -> bool,
    ready: impl Fn() -> Option<T>,
) -> (T, Duration) {
    let start = Instant::now();
    let spin_until = start + spin;
    loop {
        let now = Instant::now();
        if now > spin_until || give_up() {
            break;
        }
        if let Some(v) = ready() {
            return (v, now - start);
        }
        std::hint::spin_loop();
    }
    let spun = start.elapsed().min(spin);
    let mut g = lock.lock().unwrap_or_else(|e| e.into_inner());
    loop {
        if let Some(v) = ready() {
            return (v, spun);
        }
        g = cv.wait(g).unwrap_or_else(|e| e.into_inner());
    }
}

fn wait_until_empty(s: &Shared, spin: Duration) {
    spin_then_park(
        &s.finished,
        &s.done,
        spin,
        || false,
        || (s.entry.load(Ordering::Acquire) & INSIDE == 0).then_some(()),
    );
}

/// Pool thread `index` (1..; the caller is thread 0): wait for a frame
/// that includes it, record, repeat.
fn thread_loop(s: &Shared, index: usize) {
    let mut seen = 0u64;
    // The thread count of the last frame this thread saw, if it took part.
    let mut took_part: Option<usize> = None;
    // How long the last wait for a frame took, from the end of this
    // thread's previous frame: frames further apart than LONG_SPIN are not
    // worth spinning for.
    let mut last_gap = Duration::ZERO;
    loop {
        // Long only after a frame this thread recorded, of few enough
        // threads to leave cores for the caller and the driver, when the
        // frames come close enough together.
        let spin = match took_part {
            Some(last)
                if last <= s.spin_threads.load(Ordering::Relaxed) && last_gap <= LONG_SPIN =>
            {
                LONG_SPIN
            }
            _ if s.no_idle_spin.load(Ordering::Relaxed) => Duration::ZERO,
            _ => SPIN,
        };
        let waited = Instant::now();
        let (word, spun) = wait_for_frame(s, seen, spin);
        s.spun_ns
            .fetch_add(spun.as_nanos() as u64, Ordering::Relaxed);
        if word == STOP {
            return;
        }
        if took_part.is_some() {
            last_gap = waited.elapsed();
        }
        seen = word;
        took_part = None;
        let threads = (word & ((1 << COUNT_BITS) - 1)) as usize;
        // A frame of fewer threads, or one done before this thread came.
        if index >= threads || !enter(s, word >> COUNT_BITS) {
            continue;
        }
        // SAFETY: inside the open frame the job is alive (the caller
        // published it before the entry word and the frame word), and
        // `index < threads = workers.len()`.
        take_part(
            unsafe { &*(s.job.load(Ordering::Relaxed) as *const Job) },
            index,
        );
        leave(s);
        took_part = Some(threads);
    }
}

/// A thread's share of a frame: the pieces it claims, in order, recorded
/// into its own worker's pool. A failed piece is recorded as its error; the
/// others go on.
fn record_share(dev: &ash::Device, slot: usize, task: &RecordTask<'_>, worker: &mut Worker) {
    let RecordTask {
        pieces,
        ctx,
        epoch,
        next,
        out,
    } = task;
    let claim = || next.fetch_add(1, Ordering::Relaxed);
    let mut piece = claim();
    if piece >= pieces.len() {
        return; // came after everything was claimed
    }
    let mut rec = Recording::new(worker, slot);
    while let Some(range) = pieces.get(piece) {
        let r = catching(|| rec.piece(dev, range.clone(), ctx, *epoch))
            .unwrap_or_else(|| Err(RenderError::Internal("a recording thread panicked".into())));
        let _ = out[piece].set(r);
        piece = claim();
    }
}

/// Waits until the word differs from `seen` and returns it.
fn wait_for_frame(s: &Shared, seen: u64, spin: Duration) -> (u64, Duration) {
    let quiet = s.quiet.load(Ordering::Relaxed);
    spin_then_park(
        &s.idle,
        &s.wake,
        spin,
        || s.quiet.load(Ordering::Relaxed) != quiet,
        || {
            let word = s.frame.load(Ordering::Acquire);
            (word != seen).then_some(word)
        },
    )
}

impl Drop for RecordPool {
    fn drop(&mut self) {
        {
            let _g = self.shared.idle.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.frame.store(STOP, Ordering::Release);
            self.shared.wake.notify_all();
        }
        for h in self.threads.drain(..) {
            let _ = h.join();
        }
    }
}
