//! Running one case inside a worker: load (cached) scene, render, check
//! validation and determinism, compare with the reference and with the
//! configurations that must draw the same picture, write artifacts.

use crate::compare::{self, Comparison};
use crate::outcome::{Outcome, Verdict};
use crate::results::schema::{
    AttachmentBytes, CaseResult, CaseTimings, Equivalence, Samples, ThreadSpan,
};
use crate::suite::{Camera as SuiteCamera, Case, FaultKind, FixtureSource, Suite};
use image::RgbaImage;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vkgate_renderer::scene::{Aabb, DrawGroup, Material, SamplerDesc, Scene, Texture, Vertex};
use vkgate_renderer::{Camera, InjectedFault, RenderConfig, RenderError, Renderer, SceneId};

/// Where a worker reads references and writes artifacts, and how it renders.
#[derive(Clone, Debug)]
pub struct ExecOptions {
    pub references: PathBuf,
    pub out: PathBuf,
    /// Timed frames per case (`--repeat K`); pictures must agree.
    pub repeat: u32,
}

/// A worker's state across cases: the renderer, loaded scenes, and the
/// pictures that later configurations of the same group must equal.
pub struct Executor {
    pub renderer: Renderer,
    scenes: HashMap<(PathBuf, u32), Result<(SceneId, Aabb), String>>,
    anchors: HashMap<String, (String, RgbaImage)>,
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
            anchors: HashMap::new(),
            opts,
        }
    }

    pub fn run(&mut self, suite: &Suite, case: &Case, attempt: u32) -> (CaseResult, After) {
        let start = Instant::now();
        let mut result = CaseResult::new(&case.name, Outcome::Pass, Verdict::Pass);
        let after = match self.run_inner(suite, case, attempt, &mut result) {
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
                "validation: {} error(s): {}",
                errors.len(),
                shown.join(" | ")
            );
        }
        result.attempts = vec![result.outcome];
        result.duration_ms = ms(start);
        (result, after)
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
                eprintln!("vkgate: fault/crash: aborting the worker on purpose");
                std::process::abort();
            }
            Some(FaultKind::Flaky) if attempt == 0 => {
                return Err(Failure::fail(
                    "fault/flaky: injected failure on the first attempt",
                ));
            }
            _ => {}
        }
        let (scene, bounds) = self.scene(&case.fixture.source)?;
        // Injected at the ash call boundary once the scene is on the GPU, so
        // that the frame's own submit and wait meet the fault.
        match fault {
            Some(FaultKind::Hang) => self.renderer.inject(InjectedFault::WaitForever),
            Some(FaultKind::DeviceLost) => self.renderer.inject(InjectedFault::DeviceLostOnSubmit),
            _ => {}
        }
        let mut cfg = RenderConfig::new(case.width, case.height);
        cfg.threads = case.threads as usize;
        cfg.samples = case.msaa;
        cfg.pass = case.pass;
        cfg.camera = camera(&case.view.camera);
        if fault == Some(FaultKind::WrongImage) {
            // A deliberately wrong picture: the camera turned by 30 degrees.
            if let Camera::Framed { yaw_deg, .. } = &mut cfg.camera {
                *yaw_deg += 30.0;
            }
        }
        if let FixtureSource::Grid(grid) = &case.fixture.source {
            cfg.instances = grid_instances(grid, &bounds);
            cfg.bounds = Some(grid_bounds(&cfg.instances, &bounds));
        }
        cfg.frames = self.opts.repeat.max(1);
        cfg.warmup = u32::from(cfg.frames > 1);
        cfg.frame_timeout = case.timeout;
        let t0 = Instant::now();
        let frame = self.renderer.render(scene, &cfg).map_err(render_failure)?;
        let render_ms = ms(t0);
        result.notes = frame.notes.clone();
        if frame.timings.iter().all(|t| t.gpu_ms.is_none()) {
            result
                .notes
                .push("GPU time not measured: the graphics queue's timestampValidBits is 0".into());
        }
        let traffic = vkgate_renderer::traffic::attachment_traffic(
            case.pass,
            case.width,
            case.height,
            case.msaa,
            4,
            4,
        );
        result.attachment_bytes = Some(AttachmentBytes::new(traffic.loaded(), traffic.stored()));
        result.timings = Some(timings(&frame, self.renderer.upload_ms));
        result.metrics.insert("render_ms".into(), render_ms);

        let picture = frame.picture().clone();
        result.picture_digest = Some(digest(&picture));
        let unstable = frame
            .pictures
            .iter()
            .map(|p| compare::differing_pixels(p, &frame.pictures[0]))
            .max()
            .unwrap_or(0);
        if unstable > 0 {
            self.write_artifacts(case, result, &picture, None, None);
            return Err(Failure::fail(format!(
                "unstable: {unstable} pixels differ between repeats"
            )));
        }

        let t1 = Instant::now();
        let outcome = self.check(suite, case, &picture, result);
        if let Some(t) = result.timings.as_mut() {
            t.compare_ms = ms(t1);
        }
        if case.is_canonical() && fault.is_none() {
            // Bless takes each reference from its canonical case.
            let path = self.opts.out.join("actual").join(case.reference_path());
            if let Some(dir) = path.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            if compare::save_png(&path, &picture).is_ok() && result.images.actual.is_none() {
                result.images.actual = Some(rel(&self.opts.out, &path));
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
        let reference = match compare::load_reference(&reference_path, case.width, case.height) {
            Ok(r) => r,
            Err(compare::ImageFileError::Missing { .. }) => {
                self.write_artifacts(case, result, picture, None, None);
                return Err(Failure::fail(format!(
                    "no reference image {}: check the actual image, then `vkgate bless {}`",
                    reference_path.display(),
                    self.opts.out.display()
                )));
            }
            Err(e) => {
                self.write_artifacts(case, result, picture, None, None);
                return Err(Failure::fail(format!("bad reference: {e}")));
            }
        };
        let cmp: Comparison = compare::compare(&case.compare, picture, &reference);
        for (k, v) in &cmp.metrics {
            result.metrics.insert(k.clone(), *v);
        }
        if !cmp.passed {
            self.write_artifacts(case, result, picture, Some(&reference), Some(&cmp.diff));
            return Err(Failure::fail(cmp.message));
        }
        result.message = cmp.message;

        // Configurations that must draw the same picture, bit for bit.
        let key = equivalence_key(case);
        match self.anchors.get(&key) {
            None => {
                self.anchors
                    .insert(key, (case.name.clone(), picture.clone()));
            }
            Some((against, anchor)) => {
                let differing = compare::differing_pixels(picture, anchor);
                result.equivalence =
                    Some(Equivalence::new(against.clone(), differing, differing == 0));
                if differing > 0 {
                    let diff = compare::diff_heatmap(picture, anchor);
                    let anchor = anchor.clone();
                    let against = against.clone();
                    self.write_artifacts(case, result, picture, Some(&anchor), Some(&diff));
                    return Err(Failure::fail(format!(
                        "equivalence: {differing} pixels differ from {against}, which must draw the same picture"
                    )));
                }
            }
        }
        Ok(())
    }

    fn write_artifacts(
        &self,
        case: &Case,
        result: &mut CaseResult,
        actual: &RgbaImage,
        reference: Option<&RgbaImage>,
        diff: Option<&RgbaImage>,
    ) {
        let dir = self.opts.out.join("artifacts").join(&case.name);
        if std::fs::create_dir_all(&dir).is_err() {
            return;
        }
        let save = |name: &str, img: &RgbaImage| {
            let path = dir.join(name);
            compare::save_png(&path, img)
                .ok()
                .map(|()| rel(&self.opts.out, &path))
        };
        result.images.actual = save("actual.png", actual);
        result.images.reference = reference.and_then(|r| save("reference.png", r));
        result.images.diff = diff.and_then(|d| save("diff.png", d));
    }

    fn scene(&mut self, source: &FixtureSource) -> Result<(SceneId, Aabb), Failure> {
        let (path, per_chunk) = match source {
            FixtureSource::Mesh(p) => (p.clone(), vkgate_renderer::chunk::CHUNK_TRIANGLES as u32),
            FixtureSource::Grid(g) => (g.mesh.clone(), 0),
            FixtureSource::Fault { mesh, .. } => (
                mesh.clone().unwrap_or_default(),
                vkgate_renderer::chunk::CHUNK_TRIANGLES as u32,
            ),
        };
        let draws = match source {
            FixtureSource::Grid(g) => g.draws_per_instance.max(1),
            _ => 0,
        };
        let key = (path.clone(), draws);
        if !self.scenes.contains_key(&key) {
            let loaded = if path.as_os_str().is_empty() {
                Ok(builtin_scene())
            } else {
                Scene::load(&path).map_err(|e| e.to_string())
            };
            let uploaded = loaded.and_then(|scene| {
                let per = if draws > 0 {
                    scene.triangle_count().div_ceil(draws as usize).max(1)
                } else {
                    per_chunk as usize
                };
                self.renderer
                    .load_chunked(&scene, per)
                    .map(|id| (id, scene.bounds))
                    .map_err(|e| e.to_string())
            });
            self.scenes.insert(key.clone(), uploaded);
        }
        self.scenes[&key].clone().map_err(Failure::fail)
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
        _ => Failure {
            outcome: Outcome::Fail,
            message,
            exit: false,
        },
    }
}

/// Cases whose pictures must be identical: same everything but the pass,
/// within the plain or the post-processed family.
pub fn equivalence_key(case: &Case) -> String {
    let family = if case.pass.is_post() { "post" } else { "plain" };
    let stem = case
        .name
        .rsplit_once("/pass-")
        .map_or(case.name.as_str(), |(s, _)| s);
    format!("{stem}#{family}")
}

/// The reference a case compares with. A fault fixture that draws a mesh
/// (`fault/wrong-image`, `fault/flaky`) compares with the reference of an
/// ordinary fixture that draws the same mesh, so that a wrong picture is
/// caught by a real comparison and a right one passes.
pub fn reference_path(suite: &Suite, case: &Case) -> PathBuf {
    if case.fixture.source.fault().is_some() {
        let mesh = case.fixture.source.mesh();
        if let Some(f) = suite
            .fixtures
            .iter()
            .find(|f| matches!(&f.source, FixtureSource::Mesh(p) if Some(p.as_path()) == mesh))
        {
            let own = case.reference_path();
            let fault_parts = case.fixture.name.split('/').count();
            let mut p = PathBuf::new();
            for seg in f.name.split('/') {
                p.push(seg);
            }
            for seg in own.iter().skip(fault_parts) {
                p.push(seg);
            }
            return p;
        }
    }
    case.reference_path()
}

/// Where a device family's override references live, relative to the
/// reference root.
pub fn override_dir(driver: &str) -> PathBuf {
    Path::new("overrides").join(driver)
}

pub(crate) fn camera(c: &SuiteCamera) -> Camera {
    match *c {
        SuiteCamera::Framed { yaw, pitch, fov } => Camera::Framed {
            yaw_deg: yaw,
            pitch_deg: pitch,
            fov_deg: fov,
        },
        SuiteCamera::LookAt {
            eye,
            target,
            up,
            fov,
        } => Camera::LookAt {
            eye: eye.into(),
            target: target.into(),
            up: up.into(),
            fov_deg: fov,
        },
    }
}

/// Model matrices of a grid fixture: rows × columns in the XZ plane around
/// the mesh's own position, `spacing` × its largest extent apart.
pub fn grid_instances(grid: &crate::suite::Grid, bounds: &Aabb) -> Vec<glam::Mat4> {
    let ext = (0..3)
        .map(|i| bounds.max[i] - bounds.min[i])
        .fold(0.0f32, f32::max)
        .max(1e-6);
    let step = ext * grid.spacing;
    let (cols, rows) = (grid.columns as f32, grid.rows as f32);
    let mut out = Vec::with_capacity(grid.instances() as usize);
    for r in 0..grid.rows {
        for c in 0..grid.columns {
            let x = (c as f32 - (cols - 1.0) * 0.5) * step;
            let z = (r as f32 - (rows - 1.0) * 0.5) * step;
            out.push(glam::Mat4::from_translation(glam::Vec3::new(x, 0.0, z)));
        }
    }
    out
}

/// The bounds of all instances (translations of the mesh's bounds).
fn grid_bounds(instances: &[glam::Mat4], mesh: &Aabb) -> Aabb {
    let mut out = *mesh;
    for m in instances {
        let t = m.w_axis;
        for i in 0..3 {
            out.min[i] = out.min[i].min(mesh.min[i] + t[i]);
            out.max[i] = out.max[i].max(mesh.max[i] + t[i]);
        }
    }
    out
}

fn timings(frame: &vkgate_renderer::Frame, upload_ms: f64) -> CaseTimings {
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

/// FNV-1a of the pixels: lets bless see whether cases sharing a reference
/// drew the same picture without keeping every picture.
pub fn digest(img: &RgbaImage) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in img.as_raw() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:016x}-{}x{}", h, img.width(), img.height())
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

/// A one-triangle scene for fault fixtures that name no mesh.
fn builtin_scene() -> Scene {
    let v = |x: f32, y: f32| Vertex {
        pos: [x, y, 0.0],
        uv: [x * 0.5 + 0.5, y * 0.5 + 0.5],
    };
    Scene {
        source: PathBuf::from("<built-in triangle>"),
        groups: vec![DrawGroup {
            material: 0,
            vertices: vec![v(-1.0, -1.0), v(1.0, -1.0), v(0.0, 1.0)],
            indices: vec![0, 1, 2],
        }],
        materials: vec![Material {
            name: "white".into(),
            texture: 0,
            sampler: SamplerDesc::DEFAULT,
        }],
        textures: vec![Texture {
            name: "white".into(),
            width: 1,
            height: 1,
            mips: vec![vec![255; 4]],
        }],
        bounds: Aabb {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 0.0],
        },
    }
}
