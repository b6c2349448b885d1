//! `vkgate run`: select cases, decide skips, run the rest in worker
//! processes (batches per device, so instance creation and scene loads are not
//! paid per case), rerun failures to find flakes, judge outcomes against the
//! device's expectations, and journal every finished case as it finishes.

pub mod bounds;
pub mod caller;
pub mod claim;
pub mod execute;
pub mod header;
pub mod inject;
pub mod launch;
pub mod process;
pub mod protocol;
pub mod render_config;
pub mod saver;
pub mod verdict;
pub mod worker;

use crate::gate::expectations::Expectations;
use crate::gate::judge::{Attempts, Findings};
use crate::gate::suite::{Case, Filter, Shard, Suite};
use crate::results::journal::Journal;
pub use caller::Caller;
use process::{StartError, WorkerCommand, WorkerProcess};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use vkgate_renderer::{DeviceChoice, DeviceInfo, Instance, PassKind, Validation};
use vkgate_schema::Outcome;
use vkgate_schema::{CaseResult, Results, RunHeader};

/// Everything `vkgate run` (and the `cargo test` harness) can be told.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub suite: PathBuf,
    pub filters: Vec<String>,
    pub skips: Vec<String>,
    pub exact: bool,
    pub shard: Option<Shard>,
    pub device: DeviceChoice,
    pub out: PathBuf,
    pub repeat: u32,
    /// Root of `<device>/{fails.csv,flakes.txt,skips.txt}`.
    pub expectations: PathBuf,
    /// deqp-runner's `--baseline`, `--flakes`, `--skips` files, in that order.
    pub deqp_files: [Option<PathBuf>; 3],
    /// The target the run behaves as (`--profile`), over the host device.
    pub profile: Option<crate::gate::profile::TargetProfile>,
    pub references: PathBuf,
    pub jobs: usize,
    /// Overrides every case's manifest timeout.
    pub timeout: Option<Duration>,
    /// Reruns of a failure that its expectation does not explain.
    pub reruns: u32,
    pub flaky_is_failure: bool,
    pub validation: Validation,
    /// Run cases in worker processes (the default); off runs them in this
    /// process, to measure what isolation costs.
    pub isolation: bool,
    /// The vkgate binary to start workers from.
    pub worker_exe: PathBuf,
    /// Fail cases whose timing bound is exceeded (dedicated hardware);
    /// otherwise bounds are reported only (shared CI machines).
    pub gate_timing: bool,
    /// Faults injected into every case (`--inject`).
    pub inject: Vec<inject::Injection>,
    /// Replace an earlier run in `out` (`--force`); a foreign folder is
    /// never replaced.
    pub force: bool,
    /// What the run may read: limits, confinement, the mesh cache.
    pub inputs: crate::gate::inputs::Inputs,
}

impl RunOptions {
    /// Defaults relative to a repository root (`fixtures/`, `ci/`, …).
    pub fn new(root: &Path, worker_exe: PathBuf) -> RunOptions {
        RunOptions {
            suite: root.join(crate::gate::suite::DEFAULT_SUITE),
            filters: vec![],
            skips: vec![],
            exact: false,
            shard: None,
            device: DeviceChoice::Default,
            out: root.join("results").join(default_run_name()),
            repeat: 1,
            expectations: root.join("ci").join("expectations"),
            deqp_files: [None, None, None],
            profile: None,
            references: root.join("reference-images"),
            jobs: 1,
            timeout: None,
            reruns: 1,
            flaky_is_failure: false,
            validation: Validation::OnWithSync,
            isolation: true,
            worker_exe,
            gate_timing: false,
            inject: vec![],
            force: false,
            inputs: crate::gate::inputs::Inputs::default(),
        }
    }
}

/// `run-YYYYMMDD-HHMMSS` in UTC.
pub fn default_run_name() -> String {
    let stamp = vkgate_schema::format_rfc3339(std::time::SystemTime::now());
    let digits: String = stamp
        .chars()
        .filter(|c| c.is_ascii_digit())
        .take(14)
        .collect();
    format!(
        "run-{}-{}",
        &digits[..8.min(digits.len())],
        &digits[8.min(digits.len())..]
    )
}

/// Errors that stop a run before it starts (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Manifest(#[from] crate::gate::suite::ManifestError),
    #[error("{0}")]
    Filter(String),
    #[error("{0}")]
    Expectations(#[from] crate::gate::expectations::ExpectationsError),
    #[error("{0}")]
    Device(String),
    #[error("{0}")]
    Results(#[from] crate::results::ResultsError),
    #[error("{0}")]
    Worker(String),
}

/// A prepared run: suite, device, expectations, and idle workers.
pub struct Runner {
    pub opts: RunOptions,
    pub suite: Suite,
    pub device: DeviceInfo,
    pub validation_layer: Option<String>,
    pub expectations: Expectations,
    /// The device family's absolute timing bounds (expectations folder).
    pub device_bounds: Vec<crate::gate::suite::Bound>,
    filter: Filter,
    idle: Mutex<Vec<WorkerProcess>>,
    /// Workers started while this process chose the device, on the user's
    /// choice, not yet known to be ready (see [`Runner::prepare`]).
    starting: Mutex<Vec<WorkerProcess>>,
    interrupted: Arc<AtomicBool>,
}

impl Runner {
    pub fn prepare(opts: RunOptions) -> Result<Runner, RunError> {
        let suite = Suite::load_with(&opts.suite, opts.inputs.suite())?;
        let filter = Filter::new(&opts.filters, &opts.skips, opts.exact)
            .map_err(|e| RunError::Filter(e.to_string()))?;
        // The workers start now, on the user's device choice, while this
        // process creates its own instance to choose the device: the two
        // start-ups, each mostly the driver's, overlap. A worker is given
        // a case only once the device it reports is the one chosen here.
        // None starts for a run whose folder will be refused: it would only
        // disturb the run that holds it.
        let starting = if opts.isolation && !claim::would_refuse(&opts.out, opts.force) {
            let cases = suite.select(&filter, opts.shard).len();
            let command = launch::worker_command(&opts, &opts.device);
            (0..opts.jobs.max(1).min(cases))
                .filter_map(|_| WorkerProcess::start(&command).ok())
                .collect()
        } else {
            vec![]
        };
        // Enumerating devices needs no validation; the workers enable it.
        let instance = Instance::new(if opts.validation == Validation::Off {
            Validation::Off
        } else {
            Validation::On
        })
        .map_err(|e| RunError::Device(e.to_string()))?;
        let index = instance
            .choose(&opts.device)
            .map_err(|e| RunError::Device(e.to_string()))?;
        let device = instance
            .devices()
            .find(|d| d.index == index)
            .cloned()
            .ok_or_else(|| RunError::Device("device vanished".into()))?;
        let validation_layer = instance.validation.clone();
        if let Some(p) = &opts.profile {
            // The one capability vkgate has no path without: the transform
            // is a 64-byte push constant (every conformant device has 128).
            if p.max_push_constants_size < 64 {
                return Err(RunError::Device(format!(
                    "--profile {}: vkgate needs 64 bytes of push constants (the transform), {} offers {}",
                    p.file.display(),
                    p.name,
                    p.max_push_constants_size
                )));
            }
            let lod_bias = opts
                .inject
                .iter()
                .any(|i| matches!(i, inject::Injection::LodBias { .. }));
            let no_bias = p
                .portability_subset
                .as_ref()
                .is_some_and(|s| !s.sampler_mip_lod_bias);
            if lod_bias && no_bias {
                return Err(RunError::Device(format!(
                    "--inject lod-bias needs samplerMipLodBias, which {} lacks",
                    p.name
                )));
            }
        }
        let mut expectations = Expectations::load(&opts.expectations, &device.driver)?
            .for_driver_version(&device.driver_version);
        let [baseline, flakes, skips] = &opts.deqp_files;
        expectations.add_files(baseline.as_deref(), flakes.as_deref(), skips.as_deref())?;
        let bounds_file = crate::gate::expectations::device_dir(&opts.expectations, &device.driver)
            .join("bounds.toml");
        let device_bounds = match std::fs::read_to_string(&bounds_file) {
            Ok(src) => suite.device_bounds(&src, &bounds_file)?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => vec![],
            Err(e) => return Err(RunError::Device(format!("{}: {e}", bounds_file.display()))),
        };
        Ok(Runner {
            opts,
            suite,
            device,
            validation_layer,
            expectations,
            device_bounds,
            filter,
            idle: Mutex::new(vec![]),
            starting: Mutex::new(starting),
            interrupted: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The cases this run executes, in suite order.
    pub fn selected(&self) -> Vec<&Case> {
        self.suite.select(&self.filter, self.opts.shard)
    }

    /// Set from a signal handler: stop after the cases in flight.
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.interrupted)
    }

    /// Why a case is skipped before it runs: a capability the device lacks,
    /// or an entry in skips.txt. Known at listing time.
    pub fn skip_reason(&self, case: &Case) -> Option<String> {
        if let Some(why) = crate::gate::profile::intersect::skip_reason(
            self.opts.profile.as_ref(),
            &self.device,
            case.msaa,
            case.pass == PassKind::Dynamic,
            (case.width, case.height),
        ) {
            return Some(why);
        }
        if self.expectations.is_skipped(&case.name) {
            return Some(format!("listed in {}/skips.txt", self.device.driver));
        }
        None
    }

    /// The paths the target profile needs: no timeline semaphore, D16
    /// depth; the host's own without a profile.
    pub fn device_options(&self) -> vkgate_renderer::DeviceOptions {
        launch::device_options(&self.opts)
    }

    fn timeout(&self, case: &Case) -> Duration {
        self.opts.timeout.unwrap_or(case.timeout)
    }

    /// The parent's kill timer: the case's timeout plus a grace, so that a
    /// worker whose own frame wait gives up first reports the timeout (and
    /// the GPU state) itself; the kill is for a worker that cannot.
    fn kill_after(&self, case: &Case) -> Duration {
        let t = self.timeout(case);
        t + (t / 4).clamp(Duration::from_secs(1), Duration::from_secs(5))
    }

    fn worker_command(&self) -> WorkerCommand {
        launch::worker_command(&self.opts, &DeviceChoice::Index(self.device.index))
    }

    fn start_slot(&self) -> Result<Slot, SlotError> {
        if !self.opts.isolation {
            let renderer = vkgate_renderer::Renderer::with_options(
                &DeviceChoice::Index(self.device.index),
                self.opts.validation,
                self.device_options(),
            )?;
            return Ok(Slot::InProcess(Box::new(execute::Executor::new(
                renderer,
                self.exec_options(),
            ))));
        }
        if let Some(w) = self.idle.lock().unwrap_or_else(|e| e.into_inner()).pop() {
            return Ok(Slot::Process(w));
        }
        if let Some(w) = self.started_worker() {
            return Ok(Slot::Process(w));
        }
        Ok(Slot::Process(self.spawn_worker()?))
    }

    /// A worker started early, once ready, if its device is the one chosen
    /// (one that is not, or did not start, is let go: a worker started for
    /// the case reports why).
    fn started_worker(&self) -> Option<WorkerProcess> {
        loop {
            let w = self
                .starting
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .pop()?;
            let Ok(w) = w.ready(WORKER_STARTUP) else {
                continue;
            };
            if w.device() == Some((self.device.index, self.device.uuid.as_str())) {
                return Some(w);
            }
        }
    }

    /// A fresh worker process, ready for cases.
    fn spawn_worker(&self) -> Result<WorkerProcess, StartError> {
        WorkerProcess::spawn(&self.worker_command(), WORKER_STARTUP)
    }

    pub fn exec_options(&self) -> execute::ExecOptions {
        execute::ExecOptions {
            references: self.opts.references.clone(),
            out: self.opts.out.clone(),
            repeat: self.opts.repeat,
            timeout: self.opts.timeout,
            inject: self.opts.inject.clone(),
            inputs: self.opts.inputs.clone(),
        }
    }

    /// Returns a caller's worker to the pool for the next caller; one that
    /// still has cases to answer is let go.
    pub fn release(&self, caller: Caller) {
        if let Some(Slot::Process(w)) = caller.slot {
            if w.sent().next().is_none() {
                self.idle.lock().unwrap_or_else(|e| e.into_inner()).push(w);
            }
        }
    }

    pub fn header(&self) -> RunHeader {
        header::run_header(self)
    }

    /// Runs every selected case, journaling each as it finishes, and writes
    /// the final files. `on_case` sees each result (progress display).
    /// The checks that need every case, on the cases as judged alone:
    /// equivalence groups (pictures compared across members, whatever
    /// worker drew them) and timing bounds (evaluated only where the run
    /// timed its cases: one at a time, no validation layers). What they
    /// found of each case, indexed as `cases`, for `crate::gate::judge`.
    pub fn run_checks(&self, cases: &[CaseResult]) -> Vec<Findings> {
        let mut findings = verdict::check_equivalence(cases, &self.opts.out);
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
        let (device_type, gate) = (&self.device.device_type, self.opts.gate_timing);
        let untimed = if self.opts.validation != Validation::Off && self.validation_layer.is_some()
        {
            Some("the validation layers were on (time with --no-validation)")
        } else if self.opts.jobs > 1 {
            Some("cases ran concurrently (time with --jobs 1)")
        } else {
            None
        };
        for bounds in [&self.suite.bounds, &self.device_bounds] {
            match untimed {
                None => bounds::evaluate(
                    &self.suite,
                    bounds,
                    cases,
                    &mut findings,
                    cores,
                    device_type,
                    gate,
                ),
                Some(why) => bounds::not_evaluated(&self.suite, bounds, cases, &mut findings, why),
            }
        }
        findings
    }

    /// Runs every selected case and judges them: the journal holds each as
    /// it finishes, and the caller writes the run's files from what this
    /// returns. `held` is the folder's claim ([`Runner::claim_out`]): the
    /// caller keeps it until those files are written, so that a second run
    /// into the folder is refused, naming this one's PID, until then.
    pub fn claim_out(&self) -> Result<claim::Claim, RunError> {
        claim::claim(&self.opts.out, self.opts.force).map_err(|e| RunError::Worker(e.to_string()))
    }

    pub fn run_all(
        &self,
        _held: &claim::Claim,
        on_case: &mut dyn FnMut(&CaseResult, usize, usize),
    ) -> Result<Results, RunError> {
        let start = Instant::now();
        let cases = self.selected();
        let jobs = if self.opts.isolation {
            self.opts.jobs.max(1).min(cases.len().max(1))
        } else {
            1
        };
        // The workers (started by `prepare`, or here if it could not) get
        // ready while the header's digests are computed and the journal is
        // created: their start-up, mostly the driver's, is the largest part
        // of the harness's own time. They start side by side. One that
        // fails to start is started again, with its error reported, when a
        // case needs it.
        let (header, journal) = std::thread::scope(|s| {
            let digests = s.spawn(|| {
                let mut header = self.header();
                header::record_inputs(self, &cases, &mut header);
                let journal = Journal::create(&self.opts.out, &header);
                (header, journal)
            });
            if self.opts.isolation {
                let mut ready: Vec<_> = std::iter::from_fn(|| self.started_worker()).collect();
                let command = self.worker_command();
                let more: Vec<_> = (ready.len()..jobs)
                    .filter_map(|_| WorkerProcess::start(&command).ok())
                    .collect();
                ready.extend(
                    more.into_iter()
                        .filter_map(|w| w.ready(WORKER_STARTUP).ok()),
                );
                self.idle
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .extend(ready);
            }
            digests.join()
        })
        .map_err(|_| RunError::Worker("computing the run header panicked".into()))?;
        let journal = journal?;
        let total = cases.len();
        // Dispatch the passes of one picture together so that a worker
        // loads their scene once.
        let mut groups: Vec<Vec<&Case>> = vec![];
        let mut keys: Vec<String> = vec![];
        for c in &cases {
            let key = execute::dispatch_key(c);
            match keys.iter().position(|k| *k == key) {
                Some(i) => groups[i].push(c),
                None => {
                    keys.push(key);
                    groups.push(vec![c]);
                }
            }
        }
        let queue = Mutex::new(groups.into_iter().collect::<VecDeque<_>>());
        let (tx, rx) = mpsc::channel::<(CaseResult, Attempts)>();
        let in_flight_at_stop = Mutex::new(Vec::<String>::new());
        let mut journal_failed: Option<String> = None;
        let mut finished = vec![];
        let mut work_ms = 0.0;
        std::thread::scope(|s| {
            for _ in 0..jobs {
                let tx = tx.clone();
                let queue = &queue;
                let in_flight_at_stop = &in_flight_at_stop;
                s.spawn(move || {
                    let mut caller = Caller::default();
                    // This caller's cases, in order, and whether each needs
                    // the worker (a skip does not). Groups are taken until
                    // one case beyond the current one needs the worker: that
                    // case is sent ahead.
                    let mut mine: VecDeque<(&Case, bool)> = VecDeque::new();
                    loop {
                        let stopped = self.interrupted.load(Ordering::SeqCst);
                        while !stopped && mine.iter().skip(1).all(|(_, w)| !w) {
                            let Some(group) =
                                queue.lock().unwrap_or_else(|e| e.into_inner()).pop_front()
                            else {
                                break;
                            };
                            mine.extend(
                                group
                                    .into_iter()
                                    .map(|c| (c, self.skip_reason(c).is_none())),
                            );
                        }
                        let Some((case, _)) = mine.pop_front() else {
                            break;
                        };
                        // A stopped run finishes only what its worker has
                        // (a skip may come before it), and starts nothing.
                        if stopped && !caller.holds(case) {
                            if mine.iter().any(|(c, _)| caller.holds(c)) {
                                continue;
                            }
                            break;
                        }
                        let next = mine.iter().find(|(_, w)| *w).map(|(c, _)| *c);
                        let r = self.run_case(case, &mut caller, next.filter(|_| !stopped));
                        if self.interrupted.load(Ordering::SeqCst) && r.0.outcome != Outcome::Pass {
                            // Killed by the stop, not a result.
                            in_flight_at_stop
                                .lock()
                                .unwrap_or_else(|e| e.into_inner())
                                .push(r.0.name);
                            continue; // the case sent ahead is in flight too
                        }
                        if tx.send(r).is_err() {
                            return;
                        }
                    }
                    drop(caller);
                });
            }
            drop(tx);
            for (r, attempts) in rx {
                if let Err(e) = journal.append(&r) {
                    // A result that cannot be kept must not be reported as
                    // if it were: stop taking cases, and fail the run.
                    if journal_failed.is_none() {
                        let cause = std::error::Error::source(&e)
                            .map(|s| format!(": {s}"))
                            .unwrap_or_default();
                        journal_failed = Some(format!("{e}{cause}"));
                        self.interrupted.store(true, Ordering::SeqCst);
                    }
                    continue;
                }
                work_ms += case_work_ms(&r);
                on_case(&r, finished.len() + 1, total);
                finished.push((r, attempts));
            }
        });
        if let Some(why) = journal_failed {
            return Err(RunError::Worker(format!(
                "the run stopped: {why}; the cases journaled before it are in {}",
                journal.path().display()
            )));
        }
        // Suite order, whatever order the workers finished in.
        let order: std::collections::HashMap<&str, usize> = cases
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.as_str(), i))
            .collect();
        finished.sort_by_key(|(r, _)| order.get(r.name.as_str()).copied().unwrap_or(usize::MAX));
        // Judged again with what the checks that need every case found,
        // through the expectations; the cases that changed are journaled
        // after the attempts they judge.
        let (provisional, attempts): (Vec<CaseResult>, Vec<Attempts>) =
            finished.into_iter().unzip();
        let findings = self.run_checks(&provisional);
        let (finished, changed) = verdict::judge_all(
            &attempts,
            &findings,
            &|name| self.expectations.of(name),
            &provisional,
        );
        let verdicts: Vec<_> = changed
            .iter()
            .map(|&i| verdict::VerdictRecord::of(&finished[i]))
            .collect();
        if let Err(e) = journal.append_verdicts(&verdicts) {
            // results.json (written next) still holds them; a report
            // rebuilt from the journal alone would not.
            let names: Vec<&str> = changed.iter().map(|&i| finished[i].name.as_str()).collect();
            crate::errln!(
                "vkgate: cannot journal the final verdicts of {} ({}{}): {e}; results.json holds them, the journal does not",
                crate::count(names.len(), "case"),
                names[..names.len().min(3)].join(", "),
                if names.len() > 3 { ", …" } else { "" }
            );
        }
        let wall_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut results = Results::new(header, finished, wall_ms);
        results.harness_ms = Some((results.workers_ms() - work_ms).max(0.0));
        results.partial = self.interrupted.load(Ordering::SeqCst);
        results.interrupted = in_flight_at_stop
            .into_inner()
            .unwrap_or_else(|e| e.into_inner());
        results.interrupted.sort();
        Ok(results)
    }
}

/// How long a worker may take to create its device.
const WORKER_STARTUP: Duration = Duration::from_secs(120);

/// Why a caller got no worker: the case's `crash` says it.
#[derive(Debug, thiserror::Error)]
pub enum SlotError {
    /// The in-process renderer (`--no-isolation`) could not be created.
    #[error(transparent)]
    Device(#[from] vkgate_renderer::RenderError),
    #[error(transparent)]
    Start(#[from] StartError),
}

/// A caller's worker: a process (isolated) or an executor in this process.
pub enum Slot {
    Process(WorkerProcess),
    InProcess(Box<execute::Executor>),
}

/// Time a case spent rendering, reading back and comparing: the work, as
/// opposed to the harness's own share of the wall time.
fn case_work_ms(r: &CaseResult) -> f64 {
    let render = r.metrics.get("render_ms").copied().unwrap_or(0.0);
    let compare = r.timings.as_ref().map_or(0.0, |t| t.compare_ms);
    render + compare
}
