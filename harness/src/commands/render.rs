//! `vkgate render`: one case, or any mesh file, to a PNG.

use super::{parse_injections, CliResult, CommandError, MAX_REPEAT};
use crate::gate::inputs::Inputs;
use crate::gate::runner::{self};
use crate::gate::suite::{Resolution, Suite};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vkgate_renderer::{DeviceChoice, PassKind, SampleCount, Validation};
use vkgate_schema::exit;

/// A render-pass configuration on the command line: its names are the
/// renderer's (`PassKind::ALL`), listed in `--help` and in the one-line
/// error for any other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassArg(pub PassKind);

impl clap::ValueEnum for PassArg {
    fn value_variants<'a>() -> &'a [Self] {
        // Every configuration the renderer has, in its order.
        const ALL: [PassArg; PassKind::ALL.len()] = {
            let mut all = [PassArg(PassKind::ALL[0]); PassKind::ALL.len()];
            let mut i = 0;
            while i < all.len() {
                all[i] = PassArg(PassKind::ALL[i]);
                i += 1;
            }
            all
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A case name of the suite (draws it as the run would).
    pub case: Option<String>,
    /// The suite manifest the case is from (default fixtures/default.toml).
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Any mesh file (OBJ, glTF, GLB) instead of a case, framed from its bounds.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// How much of the mesh to draw: `full`, `auto` (at most about one
    /// triangle per sample the mesh's bounding box covers at this size and
    /// MSAA) or a fraction of the triangles in (0, 1], simplified with
    /// meshoptimizer.
    #[arg(long, default_value = "full")]
    pub detail: String,
    /// Recording threads, each with its own command pool (1 to 64; default 1).
    /// With --mesh only: a case's name fixes its threads.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Samples per pixel: 1, 2, 4 or 8, as the device offers (default 1).
    /// With --mesh only.
    #[arg(long)]
    pub msaa: Option<u32>,
    /// Render-pass configuration: baseline, load, tiled, dont-care,
    /// two-pass, subpass or dynamic (default tiled; README, "Render-pass
    /// configurations"). With --mesh only.
    #[arg(long)]
    pub pass: Option<PassArg>,
    /// Picture size, WIDTHxHEIGHT (default 512x512). With --mesh only.
    #[arg(long)]
    pub size: Option<String>,
    /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// The PNG to write (an existing regular file is replaced; anything else is refused).
    #[arg(long)]
    pub out: PathBuf,
    /// Draw without the Vulkan validation layers (they are on by default).
    #[arg(long)]
    pub no_validation: bool,
    /// Timed frames (timings are the median).
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// Recording threads: `pool` (persistent) or `scoped` (spawned per frame).
    #[arg(long, default_value = "pool")]
    pub recorder: String,
    /// Inject a fault (repeatable), as `run --inject`.
    #[arg(long, value_name = "KIND")]
    pub inject: Vec<String>,
}

/// `scene` at `detail` for the picture `cfg` draws, saying what was done.
pub(crate) fn with_detail(
    scene: vkgate_renderer::scene::Scene,
    detail: vkgate_renderer::scene::detail::Detail,
    cfg: &vkgate_renderer::RenderConfig,
) -> vkgate_renderer::scene::Scene {
    use vkgate_renderer::scene::detail;
    let triangles = scene.triangle_count();
    let covered = detail::covered_samples(&scene, &cfg.camera, cfg.width, cfg.height, cfg.samples);
    let Some(target) = detail::budget(detail, triangles, covered) else {
        return scene;
    };
    let t = Instant::now();
    let s = detail::simplify(scene, target);
    crate::errln!(
        "note: detail {detail}: {triangles} triangles simplified to {} (budget {target}, about {covered:.0} covered samples; error {:.5} of the mesh's extent) in {:.0} ms",
        s.scene.triangle_count(),
        s.error,
        t.elapsed().as_secs_f64() * 1e3
    );
    s.scene
}

pub(crate) fn render(a: &RenderArgs, inputs: &Inputs) -> CliResult {
    let validation = if a.no_validation {
        Validation::Off
    } else {
        Validation::On
    };
    let device = a
        .device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    let frames = a.repeat.max(1);
    let recorder = match a.recorder.as_str() {
        "pool" => vkgate_renderer::Recorder::Pool,
        "scoped" => vkgate_renderer::Recorder::Scoped,
        other => {
            return Err(CommandError::usage(format!(
                "--recorder {other}: expected pool or scoped"
            )))
        }
    };
    let injections = parse_injections(&a.inject)?;
    let detail: vkgate_renderer::scene::detail::Detail = a
        .detail
        .parse()
        .map_err(|e| CommandError::usage(format!("--detail: {e}")))?;
    // Only a new file or a regular one is replaced: never a device node, a
    // FIFO, a directory or what a symlink points at.
    if let Ok(meta) = std::fs::symlink_metadata(&a.out) {
        if !meta.file_type().is_file() {
            return Err(CommandError::usage(format!(
                "--out {}: exists and is not a regular file; refusing to replace it",
                a.out.display()
            )));
        }
    }
    // What to draw: a suite case exactly as the run draws it, or any mesh.
    enum What {
        Case(
            Box<crate::gate::suite::Case>,
            runner::render_config::SceneSpec,
        ),
        Mesh(vkgate_renderer::RenderConfig),
    }
    let (mesh_label, what) = match (&a.case, &a.mesh) {
        (Some(name), None) => {
            // A case's name says its threads, MSAA, pass and size; a flag
            // that would be ignored is refused instead.
            let given: Vec<&str> = [
                ("--threads", a.threads.is_some()),
                ("--msaa", a.msaa.is_some()),
                ("--pass", a.pass.is_some()),
                ("--size", a.size.is_some()),
            ]
            .into_iter()
            .filter_map(|(f, on)| on.then_some(f))
            .collect();
            if !given.is_empty() {
                return Err(CommandError::usage(format!(
                    "{}: a case's name fixes its threads, MSAA, pass and size ({name}); use them with --mesh, or name another case",
                    given.join(", ")
                )));
            }
            let suite_path = a
                .suite
                .clone()
                .unwrap_or_else(|| PathBuf::from(crate::gate::suite::DEFAULT_SUITE));
            let suite = Suite::load(&suite_path)?;
            let case = suite.case(name).ok_or_else(|| {
                CommandError::usage(format!("{}: no case named {name}", suite_path.display()))
            })?;
            if case.fixture.source.fault() == Some(crate::gate::suite::FaultKind::Crash) {
                return Err(CommandError::usage(format!(
                    "{name}: this fault case aborts its process on purpose and draws no picture"
                )));
            }
            let spec = runner::render_config::SceneSpec::of(case);
            let label = spec.mesh.as_ref().map_or_else(
                || "<built-in triangle>".to_string(),
                |p| p.display().to_string(),
            );
            (label, What::Case(Box::new(case.clone()), spec))
        }
        (None, Some(mesh)) => {
            let size_text = a.size.as_deref().unwrap_or("512x512");
            let size: Resolution = size_text
                .parse()
                .map_err(|e| CommandError::usage(format!("--size {size_text}: {e}")))?;
            let mut cfg = vkgate_renderer::RenderConfig::new(size.width, size.height);
            cfg.threads = a.threads.unwrap_or(1);
            cfg.pass = a.pass.map_or(PassKind::Tiled, |p| p.0);
            cfg.frames = frames;
            cfg.warmup = u32::from(frames > 1);
            let msaa = a.msaa.unwrap_or(1);
            cfg.samples = SampleCount::try_from(msaa).map_err(|_| {
                CommandError::usage(format!("--msaa {msaa}: expected 1, 2, 4 or 8"))
            })?;
            let max = crate::gate::suite::MAX_THREADS as usize;
            if cfg.threads == 0 || cfg.threads > max {
                return Err(CommandError::usage(format!(
                    "--threads {}: between 1 and {max} recording threads, as in manifests",
                    cfg.threads
                )));
            }
            if a.repeat > MAX_REPEAT {
                return Err(CommandError::usage(format!(
                    "--repeat {}: at most {MAX_REPEAT} timed frames",
                    a.repeat
                )));
            }
            (mesh.display().to_string(), What::Mesh(cfg))
        }
        _ => {
            return Err(CommandError::usage(
                "render needs a CASE name or --mesh FILE (not both)",
            ))
        }
    };
    let t0 = Instant::now();
    let (scene, per_chunk) = match &what {
        What::Case(_, spec) => {
            let scene = spec.load(inputs)?;
            let per = spec.per_chunk(&scene);
            (scene, per)
        }
        What::Mesh(_) => {
            let (scene, cached) = inputs.load_scene(Path::new(&mesh_label))?;
            crate::gate::mesh_cache::say(&cached);
            (scene, vkgate_renderer::chunk::CHUNK_TRIANGLES)
        }
    };
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut renderer = vkgate_renderer::Renderer::new(&device, validation)?;
    let mut cfg = match &what {
        What::Case(case, _) => {
            runner::render_config::render_config(case, &scene.bounds, frames, case.timeout)
        }
        What::Mesh(cfg) => cfg.clone(),
    };
    let scene = with_detail(scene, detail, &cfg);
    cfg.recorder = recorder;
    for i in &injections {
        i.apply(&mut cfg);
    }
    renderer.check_supported(&cfg)?;
    let id = renderer.load_chunked(&scene, per_chunk)?;
    let mut frame = renderer.render(id, &cfg)?;
    for i in &injections {
        for p in &mut frame.pictures {
            i.after_readback(p);
        }
    }
    let errors = renderer.take_validation_errors();
    crate::gate::compare::save_png(&a.out, frame.picture())?;
    let clear = image::Rgba(cfg.clear);
    if frame.picture().pixels().all(|p| *p == clear) {
        // A camera that misses the mesh, a mesh of no triangles: say so
        // rather than hand over an empty picture as if it were one.
        crate::errln!(
            "vkgate: warning: nothing was drawn: every pixel of {} is the clear colour",
            a.out.display()
        );
    }
    let t = crate::measure::render_timings::median_timings(&frame.timings);
    crate::outln!(
        "{mesh_label} ({} triangles, {} draws) on {} ({} {})",
        scene.triangle_count(),
        renderer.chunk_count(id),
        renderer.info().name,
        renderer.info().driver,
        renderer.info().driver_version
    );
    crate::outln!(
        "{}",
        crate::measure::render_timings::format(
            load_ms,
            renderer.upload_ms,
            &t,
            frame.timings.len()
        )
    );
    for note in &frame.notes {
        crate::outln!("note: {note}");
    }
    crate::outln!("wrote {}", a.out.display());
    if !errors.is_empty() {
        for e in &errors {
            crate::errln!("validation: {e}");
        }
        return Ok(exit::REGRESSION);
    }
    Ok(exit::SUCCESS)
}
