//! Running one case inside a worker: load (cached) scene, render, check
//! validation and determinism, compare with the reference and with the
//! configurations that must draw the same picture, write artifacts.

use super::render_config::{self, SceneSpec};
use crate::gate::compare::{self, Comparison};
use crate::gate::judge::Attempt;
use crate::gate::references::{override_dir, reference_path};
use crate::gate::suite::{Case, FaultKind, Suite};
use image::RgbaImage;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkgate_renderer::scene::Aabb;
use vkgate_renderer::{RenderError, Renderer, SceneId};
use vkgate_schema::Outcome;
use vkgate_schema::{AttachmentBytes, CaseResult, CaseTimings, Samples, ThreadSpan};

/// Where a worker reads references and writes artifacts, and how it renders.
#[derive(Clone, Debug)]
pub struct ExecOptions {
    pub references: PathBuf,
    pub out: PathBuf,
    /// Timed frames per case (`--repeat K`); pictures must agree.
    pub repeat: u32,
    /// `--timeout`: the host's wait for a frame, overriding the manifest.
    pub timeout: Option<Duration>,
    /// Faults injected into every case (`--inject`).
    pub inject: Vec<super::inject::Injection>,
    /// What cases may read: limits, confinement, the mesh cache.
    pub inputs: crate::gate::inputs::Inputs,
}

/// A worker's state across cases: the renderer, loaded scenes, and the
/// pictures that later configurations of the same group must equal.
pub struct Executor {
    pub renderer: Renderer,
    scenes: HashMap<SceneSpec, Result<(SceneId, Aabb), String>>,
    /// Envelopes read so far, by reference path.
    envelopes: HashMap<PathBuf, Result<Rc<compare::envelope::Envelope>, String>>,
    /// The notes each reference's provenance gives (see `provenance_notes`).
    provenance_notes: HashMap<PathBuf, Vec<String>>,
    saver: super::saver::Saver,
    opts: ExecOptions,
}

/// What the caller must do after a case.
pub enum After {
    Continue,
    /// The device is lost: report, then exit so a fresh worker takes over.
    Exit,
}

impl Executor {
    pub fn new(renderer: Renderer, opts: ExecOptions) -> Executor {
        Executor {
            renderer,
            scenes: HashMap::new(),
            envelopes: HashMap::new(),
            provenance_notes: HashMap::new(),
            saver: Default::default(),
            opts,
        }
    }

    /// One attempt of `case`: what happened, with no verdict (the parent
    /// judges it, `crate::gate::judge`).
    pub fn run(&mut self, suite: &Suite, case: &Case, attempt: u32) -> (Attempt, After) {
        let start = Instant::now();
        let mut attempt_of = Attempt::new(&case.name, Outcome::Pass);
        let result = attempt_of.data_mut();
        let after = match self.run_inner(suite, case, attempt, result) {
            Ok(()) => After::Continue,
            Err(Failure {
                outcome,
                message,
                exit,
            }) => {
                result.outcome = outcome;
                result.message = message;
                if exit {
                    After::Exit
                } else {
                    After::Continue
                }
            }
        };
        // Errors the layers raised anywhere in this case fail it.
        let errors = self.renderer.take_validation_errors();
        if !errors.is_empty() && result.outcome != Outcome::Crash {
            result.outcome = Outcome::Fail;
            let shown: Vec<_> = errors.iter().take(3).cloned().collect();
            result.message = format!(
                "validation: {}: {}",
                crate::count(errors.len(), "error"),
                shown.join(" | ")
            );
        }
        result.attempts = vec![result.outcome];
        result.duration_ms = ms(start);
        (attempt_of, after)
    }

    fn run_inner(
        &mut self,
        suite: &Suite,
        case: &Case,
        attempt: u32,
        result: &mut CaseResult,
    ) -> Result<(), Failure> {
        let fault = case.fixture.source.fault();
        match fault {
            Some(FaultKind::Crash) => {
                crate::errln!("vkgate: fault/crash: aborting the worker on purpose");
                std::process::abort();
            }
            Some(FaultKind::Flaky) if attempt == 0 => {
                return Err(Failure::fail(
                    "fault/flaky: injected failure on the first attempt",
                ));
            }
            _ => {}
        }
        let (scene, bounds, fresh) = self.scene(case)?;
        let timeout = self.opts.timeout.unwrap_or(case.timeout);
        let mut cfg = render_config::render_config(case, &bounds, self.opts.repeat, timeout);
        for i in &self.opts.inject {
            i.apply(&mut cfg);
        }
        let t0 = Instant::now();
        let frame = self.renderer.render(scene, &cfg).map_err(render_failure)?;
        let render_ms = ms(t0);
        let mut frame = frame;
        for i in &self.opts.inject {
            for p in &mut frame.pictures {
                i.after_readback(p);
            }
        }
        result.notes = frame.notes.clone();
        if frame.timings.iter().all(|t| t.gpu_ms.is_none()) {
            result
                .notes
                .push("GPU time not measured: the graphics queue's timestampValidBits is 0".into());
        }
        // The plan the renderer drew with (its depth format: D16 under a
        // target without D32), not an assumed one.
        let traffic = &frame.traffic;
        result.attachment_bytes = Some(AttachmentBytes::new(traffic.loaded(), traffic.stored()));
        // The upload belongs to this case only when its scene was loaded for it;
        // a cached scene's upload time is another case's.
        let upload_ms = fresh.then_some(self.renderer.upload_ms);
        result.timings = Some(timings(&frame, upload_ms));
        result.metrics.insert("render_ms".into(), render_ms);

        let picture = Arc::new(frame.picture().clone());
        // Every picture is kept for the parent's equivalence check, and a
        // canonical case's once more for bless. The PNGs are written while
        // the picture is compared (the two were most of the harness's own
        // time per case), by the worker's writer (`saver`); the result is
        // reported after both.
        let kept = self
            .opts
            .out
            .join("pictures")
            .join(format!("{}.png", case.name));
        let for_bless = (case.is_canonical() && fault.is_none())
            .then(|| self.opts.out.join("actual").join(case.reference_path()));
        let unstable = frame
            .pictures
            .get(1..)
            .unwrap_or_default()
            .iter()
            .map(|p| compare::differing_pixels(p, &frame.pictures[0]))
            .max()
            .unwrap_or(0);
        // An unstable picture is kept for the report, never for bless.
        let for_bless = for_bless.filter(|_| unstable == 0);
        let saving = self
            .saver
            .keep(Arc::clone(&picture), kept.clone(), for_bless.clone());
        let outcome = if unstable > 0 {
            write_artifacts(&self.opts.out, result, &picture, None, None);
            Err(Failure::fail(format!(
                "unstable: {unstable} pixels differ between repeats"
            )))
        } else {
            let t1 = Instant::now();
            let outcome = self.check(suite, case, &picture, result);
            if let Some(t) = result.timings.as_mut() {
                t.compare_ms = ms(t1);
            }
            outcome
        };
        let saved = saving.wait();
        let panicked = |path: &PathBuf| compare::ImageFileError::Write {
            path: path.clone(),
            source: std::io::Error::other("the writing thread panicked"),
        };
        let (kept_saved, bless_saved) = match saved {
            Some(k) => {
                result.picture_digest = Some(k.digest);
                (k.saved, k.linked)
            }
            None => (
                Err(panicked(&kept)),
                for_bless.as_ref().map(|p| Err(panicked(p))),
            ),
        };
        match kept_saved {
            Ok(()) => result.images.picture = Some(rel(&self.opts.out, &kept)),
            // The verdict does not need the file (the digest travels in the
            // result), but a report without it must say why.
            Err(e) => result.notes.push(format!(
                "picture not kept: {}",
                crate::error_text::with_causes(&e)
            )),
        }
        if let (Some(path), Some(saved)) = (&for_bless, bless_saved) {
            match saved {
                // Bless takes each reference from its canonical case.
                Ok(()) if result.images.actual.is_none() => {
                    result.images.actual = Some(rel(&self.opts.out, path));
                }
                Ok(()) => {}
                Err(e) => result.notes.push(format!(
                    "picture for bless not kept: {}",
                    crate::error_text::with_causes(&e)
                )),
            }
        }
        outcome
    }

    /// Reference comparison, then the equivalence check.
    fn check(
        &mut self,
        suite: &Suite,
        case: &Case,
        picture: &RgbaImage,
        result: &mut CaseResult,
    ) -> Result<(), Failure> {
        let reference_rel = reference_path(suite, case);
        // A device family whose legitimate differences exceed the tolerance
        // has its own reference under overrides/<driver>/ (with REASON.md).
        let override_path = self
            .opts
            .references
            .join(override_dir(&self.renderer.info().driver))
            .join(&reference_rel);
        let reference_path = if override_path.is_file() {
            result.notes.push(format!(
                "reference override for {}: see {}",
                self.renderer.info().driver,
                self.opts
                    .references
                    .join(override_dir(&self.renderer.info().driver))
                    .join("REASON.md")
                    .display()
            ));
            override_path
        } else {
            self.opts.references.join(&reference_rel)
        };
        result.reference_file = Some(reference_path.display().to_string());
        let envelope_method = matches!(&*case.compare, compare::Method::Envelope(_));
        let reference = match compare::load_reference(&reference_path, case.width, case.height) {
            Ok(r) => Some(r),
            // An MSAA level the blessing device lacks: no picture, only
            // bounds derived from the levels it has.
            Err(compare::ImageFileError::Missing { .. })
                if envelope_method
                    && compare::envelope::sidecar_path(&reference_path).is_file() =>
            {
                None
            }
            Err(compare::ImageFileError::Missing { .. }) => {
                write_artifacts(&self.opts.out, result, picture, None, None);
                return Err(Failure::fail(format!(
                    "no reference image {}: check the actual image, then `vkgate bless {} --references {}`",
                    reference_path.display(),
                    crate::shell::quote(&self.opts.out.display().to_string()),
                    crate::shell::quote(&self.opts.references.display().to_string())
                )));
            }
            Err(e) => {
                write_artifacts(&self.opts.out, result, picture, None, None);
                return Err(Failure::fail(format!("bad reference: {e}")));
            }
        };
        match &reference {
            Some(r) => {
                // Once per reference and worker: every case sharing the
                // reference gets the same notes.
                let notes = self
                    .provenance_notes
                    .entry(reference_path.clone())
                    .or_insert_with(|| provenance_notes(&reference_path, r, self.renderer.info()));
                result.notes.extend(notes.iter().cloned());
            }
            None => result.notes.push(format!(
                "derived envelope: {} (no reference picture at this MSAA level)",
                compare::envelope::sidecar_path(&reference_path).display()
            )),
        }
        let cmp: Comparison = match (&*case.compare, &reference) {
            (compare::Method::Envelope(params), reference) => {
                // A missing or broken envelope fails the case, naming the
                // file, as a missing reference does: never a silent pass.
                match self.envelope(&reference_path, reference.as_ref(), case) {
                    Ok(env) => compare::envelope::compare(params, picture, &env, case.msaa),
                    Err(e) => {
                        let diff = reference
                            .as_ref()
                            .map(|r| compare::diff_heatmap(picture, r));
                        write_artifacts(
                            &self.opts.out,
                            result,
                            picture,
                            reference.as_ref(),
                            diff.as_ref(),
                        );
                        return Err(Failure::fail(e));
                    }
                }
            }
            (method, Some(reference)) => compare::compare(method, picture, reference),
            (_, None) => unreachable!("only the envelope method reads a derived level"),
        };
        for (k, v) in &cmp.metrics {
            result.metrics.insert(k.clone(), *v);
        }
        if !cmp.passed {
            write_artifacts(
                &self.opts.out,
                result,
                picture,
                reference.as_ref(),
                Some(&cmp.diff),
            );
            return Err(Failure::fail(cmp.message));
        }
        result.message = cmp.message;

        // Configurations that must draw the same picture are compared in the
        // parent, across workers and shards (`verdict::check_equivalence`).
        Ok(())
    }

    /// The envelope of a reference (derived when there is no reference
    /// picture), read once per worker: every thread count and configuration
    /// of a picture shares it.
    fn envelope(
        &mut self,
        reference_path: &Path,
        reference: Option<&RgbaImage>,
        case: &Case,
    ) -> Result<Rc<compare::envelope::Envelope>, String> {
        if let Some(cached) = self.envelopes.get(reference_path) {
            return cached.clone();
        }
        let (w, h) = (case.width, case.height);
        let loaded = match reference {
            Some(r) => compare::envelope::Envelope::load(reference_path, r, w, h),
            None => compare::envelope::Envelope::load_derived(reference_path, w, h),
        };
        let loaded = loaded.map(Rc::new).map_err(|e| e.to_string());
        self.envelopes
            .insert(reference_path.to_owned(), loaded.clone());
        loaded
    }

    /// The case's scene, uploaded once per worker; `true` when it was
    /// loaded for this call rather than taken from the cache.
    fn scene(&mut self, case: &Case) -> Result<(SceneId, Aabb, bool), Failure> {
        let spec = SceneSpec::of(case);
        let fresh = !self.scenes.contains_key(&spec);
        if fresh {
            // The case's message: what the load or the upload said.
            let uploaded = spec
                .load(&self.opts.inputs)
                .map_err(|e| e.to_string())
                .and_then(|scene| {
                    self.renderer
                        .load_chunked(&scene, spec.per_chunk(&scene))
                        .map(|id| (id, scene.bounds))
                        .map_err(|e| e.to_string())
                });
            self.scenes.insert(spec.clone(), uploaded);
        }
        let (id, bounds) = self.scenes[&spec].clone().map_err(Failure::fail)?;
        Ok((id, bounds, fresh))
    }
}

struct Failure {
    outcome: Outcome,
    message: String,
    exit: bool,
}

impl Failure {
    fn fail(message: impl Into<String>) -> Failure {
        Failure {
            outcome: Outcome::Fail,
            message: message.into(),
            exit: false,
        }
    }
}

fn render_failure(e: RenderError) -> Failure {
    let message = e.to_string();
    match e {
        RenderError::NotSupported(_) => Failure {
            outcome: Outcome::Skip,
            message,
            exit: false,
        },
        RenderError::DeviceLost(_) => Failure {
            outcome: Outcome::Crash,
            message,
            exit: true,
        },
        RenderError::Timeout(_) => Failure {
            outcome: Outcome::Timeout,
            message,
            exit: true,
        },
        // vkgate's own fault (a recording thread panicked, a readback of the
        // wrong size): a crash of the gate, never an ordinary fail that could
        // be pasted into fails.csv.
        RenderError::Internal(_) => Failure {
            outcome: Outcome::Crash,
            // The renderer's message already starts with "internal error".
            message,
            exit: false,
        },
        _ => Failure {
            outcome: Outcome::Fail,
            message,
            exit: false,
        },
    }
}

/// What a reference's provenance says about a case that compares with it:
/// that this device is of the family that blessed it but runs another
/// driver version (the references are pinned to the blessing version, and
/// a difference there is the first suspect of a failure), and that the
/// picture is not the one its sidecar records (it was changed by hand; the
/// next bless rewrites the sidecar), and, for a CPU implementation, that
/// this host's vector instructions are not the blessing host's (its
/// pictures can differ by a step where they differ).
fn provenance_notes(
    reference: &Path,
    picture: &RgbaImage,
    device: &vkgate_renderer::DeviceInfo,
) -> Vec<String> {
    let Some(p) = compare::provenance(reference) else {
        return vec![];
    };
    let mut notes = vec![];
    if p.driver == device.driver && p.driver_version != device.driver_version {
        notes.push(format!(
            "the references were blessed on {} {}; this is {} {}",
            p.driver, p.driver_version, p.driver, device.driver_version
        ));
    }
    if device.device_type == "cpu" && p.driver == device.driver {
        let here = &host().cpu_features;
        if let Some(there) = p.host_cpu_features.filter(|there| there != here) {
            notes.push(format!(
                "the references were blessed on a host whose CPU offers [{there}]; this one offers [{here}]: {}'s pictures follow the host's vector instructions and can differ by a step",
                device.driver
            ));
        }
    }
    if p.picture_digest
        .is_some_and(|d| d != compare::digest(picture))
    {
        notes.push(format!(
            "{} is not the picture its sidecar records: it was changed outside `vkgate bless`",
            reference.display()
        ));
    }
    notes
}

/// This host, read once.
fn host() -> &'static vkgate_schema::HostInfo {
    static HOST: std::sync::OnceLock<vkgate_schema::HostInfo> = std::sync::OnceLock::new();
    HOST.get_or_init(super::header::host_info)
}

/// Cases dispatched together to one worker, so that it loads their scene
/// once: same everything but the pass, within the plain or the
/// post-processed family.
pub fn dispatch_key(case: &Case) -> String {
    let family = if case.pass.is_post() { "post" } else { "plain" };
    format!(
        "{}/threads-{}#{family}",
        case.key().picture_group(),
        case.threads
    )
}

/// How many threads recorded a frame: the distinct threads of its spans.
fn recording_threads(spans: &[vkgate_renderer::ThreadSpan]) -> usize {
    let threads: std::collections::HashSet<&str> =
        spans.iter().map(|s| s.thread.as_str()).collect();
    threads.len()
}

fn timings(frame: &vkgate_renderer::Frame, upload_ms: Option<f64>) -> CaseTimings {
    let last = frame.timings.last().cloned().unwrap_or_default();
    let threads = last
        .threads
        .iter()
        .map(|s| ThreadSpan {
            thread: s.thread.clone(),
            pool: format!("{:#x}", s.pool),
            first_chunk: s.first_draw as u32,
            chunks: s.draws as u32,
            start_ms: s.start_ms,
            end_ms: s.end_ms,
        })
        .collect();
    let mut t = CaseTimings {
        upload_ms,
        record_ms: last.record_ms,
        primary_record_ms: last.primary_ms,
        threads,
        submit_ms: last.submit_ms,
        wait_ms: last.wait_ms,
        // The median frame's, like the record and frame times beside it.
        pool_reset_ms: crate::stats::median(
            &frame.timings.iter().map(|f| f.reset_ms).collect::<Vec<_>>(),
        )
        .unwrap_or(last.reset_ms),
        readback_ms: last.readback_ms,
        gpu_ms: last.gpu_ms,
        gpu_segments: last.gpu_segments.iter().cloned().collect(),
        cpu_utilisation: last.cpu_utilisation,
        ..CaseTimings::default()
    };
    if frame.timings.len() > 1 {
        let s = Samples {
            gpu_ms: frame.timings.iter().filter_map(|f| f.gpu_ms).collect(),
            frame_ms: frame.timings.iter().map(|f| f.frame_ms).collect(),
            record_ms: frame.timings.iter().map(|f| f.record_ms).collect(),
            recording_threads: frame
                .timings
                .iter()
                .map(|f| recording_threads(&f.threads) as f64)
                .collect(),
        };
        for (name, xs) in [
            ("gpu_ms", &s.gpu_ms),
            ("frame_ms", &s.frame_ms),
            ("record_ms", &s.record_ms),
        ] {
            if let Some(sum) = crate::stats::Summary::of(xs) {
                t.stats.insert(format!("{name}.median"), sum.median);
                t.stats.insert(format!("{name}.p95"), sum.p95);
                t.stats.insert(format!("{name}.min"), sum.min);
                if let Some(cv) = sum.cv {
                    t.stats.insert(format!("{name}.cv"), cv);
                }
            }
        }
        t.samples = Some(s);
    }
    t
}

/// Writes a failed case's `actual.png`, `reference.png` and `diff.png`
/// under `out/artifacts/<case>/` and records their paths in the result.
pub(crate) fn write_artifacts(
    out: &Path,
    result: &mut CaseResult,
    actual: &RgbaImage,
    reference: Option<&RgbaImage>,
    diff: Option<&RgbaImage>,
) {
    write_artifacts_of(
        out,
        &result.name,
        &mut result.images,
        actual,
        reference,
        diff,
    );
}

/// [`write_artifacts`] for the case `name`, recording the paths in `images`.
pub(crate) fn write_artifacts_of(
    out: &Path,
    name: &str,
    images: &mut vkgate_schema::CaseImages,
    actual: &RgbaImage,
    reference: Option<&RgbaImage>,
    diff: Option<&RgbaImage>,
) {
    let dir = out.join("artifacts").join(name);
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let save = |name: &str, img: &RgbaImage| {
        let path = dir.join(name);
        compare::save_png(&path, img).ok().map(|()| rel(out, &path))
    };
    images.actual = save("actual.png", actual);
    images.reference = reference.and_then(|r| save("reference.png", r));
    images.diff = diff.and_then(|d| save("diff.png", d));
}

fn rel(base: &Path, path: &Path) -> String {
    path.strip_prefix(base)
        .unwrap_or(path)
        .to_string_lossy()
        .replace('\\', "/")
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
