//! Exit statuses of `vkgate`, defined in one place (README, "Outcomes, verdicts and exit status").

/// Every case passed or matched its expectation.
pub const SUCCESS: i32 = 0;
/// Something regressed: a changed outcome, an unexpected pass, a timing bound.
pub const REGRESSION: i32 = 1;
/// A usage or input error (bad manifest, bad mesh, unsupported configuration).
pub const USAGE: i32 = 2;
/// The run was interrupted by SIGINT: results of the finished cases
/// written, marked partial. SIGTERM gives 143 and SIGHUP 129 (128 + the
/// signal, `signals::exit_code`).
pub const INTERRUPTED: i32 = 130;
/// A worker whose stdin ended: its parent is gone (or done with it). It
/// leaves at once, whatever case it was in.
pub const WORKER_ORPHANED: i32 = 4;
/// A worker that cannot go on: its device was lost or a frame wait timed
/// out, so the GPU may still use what it holds. It reports the case first,
/// then exits with this status, and the parent starts a fresh one.
pub const WORKER_DEVICE_GONE: i32 = 3;
/// A worker that could not start (suite, device) or got a bad request.
pub const WORKER_FATAL: i32 = USAGE;
/// A single-shot command (`render`, `bless`, `merge`, `report`,
/// `envelope`, `calibrate`) failed because of the machine, not its input:
/// out of space, a read-only folder, a file-size or quota limit, an I/O
/// error. `run` exits 2 for these, as SPEC says.
pub const ENVIRONMENT: i32 = 5;
/// A single-shot command lost its Vulkan device (or the device stopped
/// answering: a wait timed out). In `run` this is a case's `crash`.
pub const DEVICE_FAILED: i32 = 6;
