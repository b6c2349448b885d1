//! The command line (README, "Commands"). Parsing lives here; the work
//! lives in the library modules. Every error that reaches the user names the
//! file and the problem, and exits with status 2.

use crate::exit;
use crate::runner::{self, RunOptions, Runner};
use crate::suite::{Filter, LoadOptions, Resolution, Shard, Suite};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use vkgate_renderer::{DeviceChoice, Instance, PassKind, Validation};

#[derive(Parser, Debug)]
#[command(
    name = "vkgate",
    version,
    about = "Conformance and regression gate for Vulkan drivers"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Let meshes read files outside their own folder (glTF buffers and
    /// images, OBJ mtllib and map_Kd given as absolute paths, file: URIs or
    /// `..` that leaves the folder). Off: such a reference is an error
    /// naming it.
    #[arg(long, global = true)]
    pub allow_outside_paths: bool,
    /// The largest mesh file read, in bytes (default: a quarter of this
    /// machine's memory; an OBJ's first frame on lavapipe peaks at about
    /// 2.4 times its size).
    #[arg(long, global = true, value_name = "BYTES")]
    pub max_mesh_bytes: Option<u64>,
    /// The most cases a manifest may expand to (checked before expanding).
    #[arg(long, global = true, value_name = "N", default_value_t = crate::suite::MAX_CASES)]
    pub max_cases: usize,
    /// The mesh cache's folder (default $XDG_CACHE_HOME/vkgate/meshes, else
    /// ~/.cache/vkgate/meshes): loaded scenes with their decoded textures,
    /// keyed by the mesh's content and the size and mtime of the files beside it.
    #[arg(long, global = true, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Load every mesh from its file, neither reading nor writing the cache.
    #[arg(long, global = true, conflicts_with = "cache")]
    pub no_cache: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The Vulkan devices found, with what the suite needs of each.
    Devices {
        /// Print the devices as JSON (one object each), for scripts.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// The cases a run with the same arguments would execute.
    List(SelectArgs),
    /// Runs a suite (default: fixtures/default.toml on the best device).
    Run(RunArgs),
    /// Renders one case, or any mesh file, to a PNG for a person to look at.
    Render(RenderArgs),
    /// Turns a run's actual images into references, case by case.
    Bless {
        /// The run folder whose pictures become references.
        dir: PathBuf,
        /// The reference pictures' folder to write (default: the run's
        /// recorded references, when they lie in the current directory).
        #[arg(long)]
        references: Option<PathBuf>,
        /// Say what would change without writing.
        #[arg(long)]
        dry_run: bool,
        /// Bless into the run device's override folder
        /// (`reference-images/overrides/<driver>/`), giving the reason.
        #[arg(long, value_name = "REASON")]
        r#override: Option<String>,
        /// Bless from an interrupted run (whose missing cases keep their
        /// references).
        #[arg(long)]
        allow_partial: bool,
    },
    /// Rebuilds a run's summary (and report); with base runs, compares
    /// outcomes (newly failing, fixed, new, removed) and timings.
    Report {
        /// The run folder to rebuild (from results.json, else its journal).
        dir: PathBuf,
        /// Base run folders to compare with (3 or more to gate timings).
        bases: Vec<PathBuf>,
        /// Compare runs whose device, driver or validation differ.
        #[arg(long)]
        allow_mismatch: bool,
        /// A `calibration.json` (from `vkgate calibrate`) to add as the
        /// report's calibration section.
        #[arg(long)]
        calibration: Option<PathBuf>,
    },
    /// Merges shard results into one run folder.
    Merge {
        /// The shards' run folders (each written by `run --shard I/N`).
        dirs: Vec<PathBuf>,
        /// The merged run folder (created; images and artifacts are copied in).
        #[arg(long)]
        out: PathBuf,
        /// Merge shards that disagree on suite, build, filters or faults,
        /// with a warning. Shards of different devices are never merged.
        #[arg(long)]
        allow_mismatch: bool,
    },
    /// Reproduces Table 2 of the paper vkgate started from (render time per recording thread count) on the draw-heavy fixture (threads
    /// capped at the machine's cores), validation off, one case at a time.
    Bench {
        /// The bench suite (default fixtures/bench.toml).
        suite: Option<PathBuf>,
        /// Timed frames per case.
        #[arg(long, default_value_t = 20)]
        repeat: u32,
        /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
        #[arg(long)]
        device: Option<String>,
        /// Results folder (default: results/run-<date>-<time>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        profile: ProfileArgs,
        #[command(flatten)]
        extra: BenchExtras,
    },
    /// Speed against accuracy: each fixture's error against a ground truth
    /// (4x resolution, highest MSAA) over MSAA × render scale × texture
    /// filtering, with GPU time; writes results and report.html.
    Accuracy {
        /// A suite (default fixtures/default.toml) and/or filters.
        args: Vec<String>,
        /// Timed frames per point.
        #[arg(long, default_value_t = 5)]
        repeat: u32,
        /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
        #[arg(long)]
        device: Option<String>,
        /// Results folder (default: results/accuracy-<date>-<time>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// How often the timing gate is wrong: interleaved rounds of a plain
    /// run (A), another plain run (B) and a run with an injected slowdown
    /// (S); each B and S run is compared with all A runs, as
    /// `report NEW BASE…` would. Prints false-alarm and detection rates.
    CalibrateTiming {
        /// A suite (default fixtures/default.toml) and/or filters.
        args: Vec<String>,
        /// Rounds of A, B, S (at least 3: the gate needs 3 base runs).
        #[arg(long, default_value_t = 5)]
        runs: u32,
        /// Timed frames per case in every run.
        #[arg(long, default_value_t = 5)]
        repeat: u32,
        /// The slowdown the S runs inject.
        #[arg(long, default_value = "slow-gpu=25%")]
        inject: String,
        /// Device: index, canonical driver name or name substring.
        #[arg(long)]
        device: Option<String>,
        /// Folder for the runs and `timing-gate.md`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Builds the envelope (per-pixel bounds under every legal variation:
    /// sub-pixel position, sub-texel coordinate, level of detail) beside
    /// each reference, on the device that blessed the references.
    Envelope {
        /// A suite (default fixtures/default.toml) and/or filters.
        args: Vec<String>,
        /// Where the references are (default: the suite's reference-images/).
        #[arg(long)]
        references: Option<PathBuf>,
        /// Device: index, canonical driver name or name substring.
        #[arg(long)]
        device: Option<String>,
        /// Say what would be written without writing.
        #[arg(long)]
        dry_run: bool,
        /// MSAA levels to derive, without pictures, from the levels the
        /// device has (default: the suite's levels the device lacks).
        #[arg(long, value_delimiter = ',')]
        derive: Vec<u32>,
        /// The levels derived ones come from (default: the suite's levels
        /// the device has).
        #[arg(long, value_delimiter = ',')]
        from: Vec<u32>,
        /// Build nothing: check every envelope in the references folder as
        /// a run loads it (digests, containment, width against the stated
        /// limits) and print the measured widths; exit 1 if any is refused.
        /// Needs no device.
        #[arg(long, conflicts_with_all = ["device", "dry_run", "derive", "from"])]
        check: bool,
    },
    /// How each comparison method separates legal differences from faults
    /// on this device: held-out legal variations and every picture fault,
    /// scored by every method; writes calibration.json and calibration.md,
    /// exits 1 if the suite's envelope fails a legal picture or misses a
    /// visible fault.
    Calibrate {
        /// A suite (default fixtures/default.toml) and/or filters.
        args: Vec<String>,
        /// Device: index, canonical driver name or name substring.
        #[arg(long)]
        device: Option<String>,
        /// Where the references are (default: the suite's reference-images/).
        #[arg(long)]
        references: Option<PathBuf>,
        /// Folder for calibration.json and calibration.md.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Writes the seed-scale fixture: a deterministic, textured,
    /// photogrammetry-like OBJ (v/vt/vn) with its MTL and JPEG texture;
    /// about 225 bytes of OBJ a vertex (4M vertices: about 900 MB).
    GenMesh {
        /// Vertices at least (the grid's side is rounded up).
        #[arg(long)]
        vertices: u64,
        /// The folder for seed.obj, seed.mtl and seed.jpg.
        #[arg(long)]
        out: PathBuf,
        /// Side of the square texture, in texels.
        #[arg(long, default_value_t = 4096)]
        texture_size: u32,
    },
    /// Loads a large mesh side by side with tobj parsing the same file
    /// alone, each phase in a process of its own (time and peak resident
    /// memory): tobj, vkgate's load, the cached load, and load + upload +
    /// first frame at 1920x1080.
    LoadBench {
        /// The mesh (an OBJ, for the tobj phase).
        mesh: PathBuf,
        /// Rounds of every phase, interleaved.
        #[arg(long, default_value_t = 2)]
        rounds: u32,
        /// Device of the first-frame phase.
        #[arg(long)]
        device: Option<String>,
        /// Run one phase in this process and print its report (used by the
        /// benchmark for its children).
        #[arg(long, hide = true)]
        phase: Option<String>,
    },
    #[command(name = "__worker", hide = true)]
    Worker(WorkerArgs),
}

#[derive(Args, Debug, Clone)]
pub struct SelectArgs {
    /// A suite manifest (`*.toml`) and/or name filters (substrings; `re:` for a regex).
    pub args: Vec<String>,
    /// Filters must match whole case names.
    #[arg(long)]
    pub exact: bool,
    /// Leave out cases containing this (repeatable).
    #[arg(long)]
    pub skip: Vec<String>,
    /// Run only shard I of N (`I/N`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Device: index, canonical driver name (lavapipe, nvidia, …) or name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// Accept a selection that matches no case (by default an error, so
    /// that a mistyped filter cannot pass a gate by running nothing).
    #[arg(long)]
    pub allow_empty: bool,
    #[command(flatten)]
    pub profile: ProfileArgs,
}

/// A target device described by a Khronos Vulkan profile (README, "Target
/// profiles").
#[derive(Args, Debug, Clone, Default)]
pub struct ProfileArgs {
    /// Run as this target would, as far as the host can: a profile in the
    /// Khronos Vulkan Profiles JSON schema (e.g. ci/profiles/VP_ANDROID_baseline_2022.json).
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
    /// Which profile of the file, when it holds several.
    #[arg(long, value_name = "NAME", requires = "profile")]
    pub profile_name: Option<String>,
}

impl ProfileArgs {
    pub fn load(&self) -> Result<Option<crate::profile::TargetProfile>, CommandError> {
        self.profile
            .as_deref()
            .map(|p| crate::profile::load(p, self.profile_name.as_deref()))
            .transpose()
            .map_err(|e| CommandError::usage(e.to_string()))
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub select: SelectArgs,
    /// Results folder (default: results/run-<date>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Timed frames per case; their pictures must be identical.
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// Root of the per-device expectations folders (default
    /// ci/expectations; the device's folder is its canonical driver name).
    #[arg(long)]
    pub expectations: Option<PathBuf>,
    /// deqp-runner's baseline: `test,Status` lines of expected failures
    /// (a previous run's failures.csv), added to the device's fails.csv.
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// deqp-runner's known flakes: one case name or regex a line, added to
    /// the device's flakes.txt.
    #[arg(long, value_name = "FILE")]
    pub flakes: Option<PathBuf>,
    /// deqp-runner's skips: one case name or regex a line, not run; added
    /// to the device's skips.txt.
    #[arg(long, value_name = "FILE")]
    pub skips: Option<PathBuf>,
    /// The reference pictures' folder (default: reference-images/ beside
    /// the suite's fixtures/ folder).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Worker processes running cases at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Per-case timeout, overriding the manifest (e.g. 30s, 2m).
    #[arg(long)]
    pub timeout: Option<String>,
    /// Reruns of an unexpected failure, to tell flakes from regressions.
    #[arg(long, default_value_t = 1)]
    pub reruns: u32,
    /// `fail` makes a flake a regression.
    #[arg(long, default_value = "pass")]
    pub flaky_result: String,
    /// Run without the validation layers.
    #[arg(long)]
    pub no_validation: bool,
    /// Run cases in this process instead of worker processes.
    #[arg(long)]
    pub no_isolation: bool,
    /// Fail cases whose timing bound is exceeded beyond noise (for dedicated
    /// hardware); by default bounds are only reported.
    #[arg(long)]
    pub gate_timing: bool,
    /// Replace an earlier run in --out (a folder that is not a run folder
    /// is never written into).
    #[arg(long)]
    pub force: bool,
    /// Inject a fault into every case (repeatable): slow-gpu=P%,
    /// drop-secondary, viewport-shift=PX, lod-bias=L, nearest, v-flip,
    /// drop-draw, clear-off=N, block, swap-rb (README, "Injected faults").
    #[arg(long, value_name = "KIND")]
    pub inject: Vec<String>,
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
    pub pass: Option<String>,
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

/// What `vkgate bench` measures beside Table 2.
#[derive(Args, Debug, Default)]
pub struct BenchExtras {
    /// Also measure the floor of a draw's cost: the suite's one-thread case
    /// recorded from calls planned beforehand (the same push constants and
    /// draws, nothing else timed), interleaved with vkgate's recorders;
    /// Table 2 gains ns per draw beside it. Then the floor beside vkgate's
    /// pool at every thread count of that configuration.
    #[arg(long)]
    pub floor: bool,
    /// Also measure the device's raster ceiling: the same number of
    /// triangles as the suite's mesh in one indexed draw of a screen-filling
    /// grid (shared vertices, the same vertex format, depth test and MSAA
    /// levels), at the suite's picture size.
    #[arg(long)]
    pub ceiling: bool,
    /// The ceiling's triangle count (default: the suite's mesh's);
    /// repeatable, for one ceiling per count.
    #[arg(long, value_name = "N")]
    pub ceiling_triangles: Vec<u64>,
    /// Leave out the interleaved speedup (each configuration's thread counts
    /// measured again in one process, in rounds), which renders as many
    /// frames again as Table 2.
    #[arg(long)]
    pub no_interleaved: bool,
}

#[derive(Args, Debug)]
pub struct WorkerArgs {
    #[arg(long)]
    pub suite: PathBuf,
    #[arg(long)]
    pub device: String,
    #[arg(long)]
    pub validation: String,
    #[arg(long)]
    pub references: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// `--timeout` of the run, in milliseconds: the frame wait's limit.
    #[arg(long)]
    pub timeout_ms: Option<u64>,
    /// The target profile has no timelineSemaphore: fences and binary semaphores.
    #[arg(long)]
    pub no_timeline_semaphore: bool,
    /// The target profile has no D32_SFLOAT depth attachment: D16_UNORM.
    #[arg(long)]
    pub depth_d16: bool,
    /// The target profile has no timestamps: CPU-side timings only.
    #[arg(long)]
    pub no_timestamps: bool,
    /// This worker's share of the host's cores (when several workers run
    /// at once).
    #[arg(long)]
    pub cores: Option<usize>,
    #[arg(long)]
    pub inject: Vec<String>,
}

/// Timed frames per case at most: every frame's picture is kept to check
/// that repeats agree, so memory grows with it.
const MAX_REPEAT: u32 = 1000;

/// Why a command could not do its work: printed as one line (with the
/// chain of causes the error carries), with the exit status it names.
#[derive(Debug)]
pub struct CommandError {
    message: String,
    code: i32,
}

impl CommandError {
    /// A usage or input error: exit status 2.
    pub fn usage(message: impl Into<String>) -> CommandError {
        CommandError {
            message: message.into(),
            code: exit::USAGE,
        }
    }

    /// The exit status the error ends the command with.
    pub fn exit_code(&self) -> i32 {
        self.code
    }
}

impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Any error: its message, then each cause it names that the message does
/// not already hold ("caused by: …"), as input errors are (exit status 2).
impl<E: std::error::Error> From<E> for CommandError {
    fn from(e: E) -> Self {
        CommandError::usage(crate::error_text::with_causes(&e))
    }
}

pub(crate) type CliResult = Result<i32, CommandError>;

pub fn main_with(cli: Cli) -> i32 {
    vkgate_renderer::scene::confine::allow_outside_paths(cli.allow_outside_paths);
    vkgate_renderer::scene::set_max_mesh_bytes(cli.max_mesh_bytes.unwrap_or(0));
    crate::suite::set_max_cases(cli.max_cases);
    crate::mesh_cache::configure(if cli.no_cache {
        None
    } else {
        cli.cache.clone().or_else(crate::mesh_cache::default_dir)
    });
    let result = match cli.command.unwrap_or(Command::Run(RunArgs::default_args())) {
        Command::Devices { json, profile } => devices(json, &profile),
        Command::List(a) => list(&a),
        Command::Run(a) => run(a),
        Command::Render(a) => render(&a),
        Command::Bless {
            dir,
            references,
            dry_run,
            r#override,
            allow_partial,
        } => crate::bless::bless(
            &dir,
            references.as_deref(),
            crate::bless::BlessOptions {
                dry_run,
                override_reason: r#override.as_deref(),
                allow_partial,
            },
        )
        .map_err(CommandError::usage),
        Command::Report {
            dir,
            bases,
            allow_mismatch,
            calibration,
        } => crate::run_folder::report(&dir, &bases, allow_mismatch, calibration.as_deref())
            .map_err(CommandError::usage),
        Command::Merge {
            dirs,
            out,
            allow_mismatch,
        } => crate::run_folder::merge(&dirs, &out, allow_mismatch).map_err(CommandError::usage),
        Command::Bench {
            suite,
            repeat,
            device,
            out,
            profile,
            extra,
        } => bench(suite, repeat, device, out, profile, extra),
        Command::Accuracy {
            args,
            repeat,
            device,
            out,
            profile,
        } => accuracy(&args, repeat, device, out, &profile),
        Command::CalibrateTiming {
            args,
            runs,
            repeat,
            inject,
            device,
            out,
        } => calibrate_timing(args, runs, repeat, &inject, device, out),
        Command::Envelope {
            args,
            references,
            check: true,
            ..
        } => envelope_check(&args, references),
        Command::Envelope {
            args,
            references,
            device,
            dry_run,
            derive,
            from,
            check: false,
        } => envelope(&args, references, device, dry_run, &derive, &from),
        Command::Calibrate {
            args,
            device,
            references,
            out,
            profile,
        } => calibrate(&args, device, references, out, &profile),
        Command::GenMesh {
            vertices,
            out,
            texture_size,
        } => gen_mesh(vertices, &out, texture_size),
        Command::LoadBench {
            mesh,
            rounds,
            device,
            phase,
        } => match phase {
            Some(p) => crate::load_bench::run_phase(&mesh, &p, device.as_deref()),
            None => crate::load_bench::run(&mesh, rounds, device.as_deref()),
        },
        Command::Worker(a) => Ok(worker(a)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            crate::errln!("vkgate: {e}");
            e.exit_code()
        }
    }
}

impl RunArgs {
    fn default_args() -> RunArgs {
        RunArgs {
            select: SelectArgs {
                args: vec![],
                exact: false,
                skip: vec![],
                shard: None,
                device: None,
                allow_empty: false,
                profile: ProfileArgs::default(),
            },
            out: None,
            repeat: 1,
            expectations: None,
            baseline: None,
            flakes: None,
            skips: None,
            references: None,
            jobs: 1,
            timeout: None,
            reruns: 1,
            flaky_result: "pass".into(),
            no_validation: false,
            no_isolation: false,
            gate_timing: false,
            inject: vec![],
            force: false,
        }
    }
}

/// An empty selection is an error unless asked for: a gate that runs
/// nothing must not pass. An empty shard is not an error (shards of a small
/// suite can be empty), but it is said.
fn check_selection(
    selected: usize,
    suite: &Path,
    filters: &[String],
    shard: Option<Shard>,
    allow_empty: bool,
) -> Result<(), CommandError> {
    if selected > 0 {
        return Ok(());
    }
    if let Some(s) = shard {
        crate::errln!(
            "vkgate: shard {s} of {} holds no case{}",
            suite.display(),
            if filters.is_empty() {
                String::new()
            } else {
                format!(" matching {}", filters.join(" "))
            }
        );
        return Ok(());
    }
    if allow_empty {
        return Ok(());
    }
    let what = if filters.is_empty() {
        "the suite has no case".to_string()
    } else {
        format!("no case matches {}", filters.join(" "))
    };
    Err(CommandError::usage(format!(
        "{}: {what} (--allow-empty accepts an empty selection)",
        suite.display()
    )))
}

fn parse_injections(given: &[String]) -> Result<Vec<runner::inject::Injection>, CommandError> {
    given
        .iter()
        .map(|i| {
            i.parse()
                .map_err(|e: runner::inject::InjectionError| CommandError::usage(e.to_string()))
        })
        .collect()
}

/// Splits positionals into the suite (a `.toml` path) and filters.
fn split_args(args: &[String]) -> (PathBuf, Vec<String>) {
    let mut suite = None;
    let mut filters = vec![];
    for a in args {
        if a.ends_with(".toml") && suite.is_none() {
            suite = Some(PathBuf::from(a));
        } else {
            filters.push(a.clone());
        }
    }
    (
        suite.unwrap_or_else(|| PathBuf::from(crate::suite::DEFAULT_SUITE)),
        filters,
    )
}

fn devices(json: bool, profile: &ProfileArgs) -> CliResult {
    let target = profile.load()?;
    let instance = Instance::new(Validation::Off)?;
    let list: Vec<_> = instance.devices().cloned().collect();
    if let Some(t) = &target {
        // What the profile removes from each device, what each lacks of
        // it, and what of the profile vkgate does not consult.
        for d in &list {
            crate::outln!("{}", crate::profile::intersect::describe(t, d).trim_end());
        }
        return Ok(exit::SUCCESS);
    }
    if json {
        crate::outln!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(exit::SUCCESS);
    }
    if list.is_empty() {
        crate::outln!("no Vulkan devices found (install mesa-vulkan-drivers for lavapipe)");
    }
    let default = instance.choose(&DeviceChoice::Default).ok();
    for d in &list {
        let mark = if Some(d.index) == default {
            " (default)"
        } else {
            ""
        };
        crate::outln!("{}: {}{mark}", d.index, d.name);
        crate::outln!(
            "   driver       {} {} ({}; {})",
            d.driver,
            d.driver_version,
            d.driver_id,
            d.driver_info
        );
        crate::outln!(
            "   api          {}  type {}  uuid {}",
            d.api_version,
            d.device_type,
            d.uuid
        );
        crate::outln!("   msaa         {:?}", d.sample_counts);
        crate::outln!("   lazy memory  {}", yes(d.lazily_allocated_memory));
        crate::outln!(
            "   timestamps   {} (validBits {}, period {} ns)",
            yes(d.timestamp_valid_bits > 0),
            d.timestamp_valid_bits,
            d.timestamp_period_ns
        );
        crate::outln!(
            "   dynamic rendering {}  portability subset {}",
            yes(d.dynamic_rendering),
            yes(d.portability_subset)
        );
    }
    Ok(exit::SUCCESS)
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn list(a: &SelectArgs) -> CliResult {
    let (suite_path, filters) = split_args(&a.args);
    let suite = Suite::load_with(&suite_path, LoadOptions { check_meshes: true })?;
    let filter = Filter::new(&filters, &a.skip, a.exact)?;
    let shard = a.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    let cases = suite.select(&filter, shard);
    check_selection(cases.len(), &suite_path, &filters, shard, a.allow_empty)?;
    let target = a.profile.load()?;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for case in cases {
        // Under a profile, what the target itself cannot run is said on the
        // case's line (the host's limits are known only when it runs).
        let skip = target.as_ref().and_then(|t| {
            crate::profile::intersect::target_skip(
                t,
                case.msaa,
                case.pass == vkgate_renderer::PassKind::Dynamic,
                (case.width, case.height),
            )
        });
        let line = match skip {
            Some(why) => format!("{}\tskip: {why}", case.name),
            None => case.name.clone(),
        };
        // A closed pipe (`vkgate list | head`) ends the listing quietly.
        if writeln!(out, "{line}").is_err() {
            break;
        }
    }
    Ok(exit::SUCCESS)
}

pub fn run_options(a: &RunArgs) -> Result<RunOptions, CommandError> {
    let (suite, filters) = split_args(&a.select.args);
    let root = crate::suite::root_of(&suite);
    let exe = std::env::current_exe()?;
    let mut o = RunOptions::new(&root, exe);
    o.suite = suite;
    o.filters = filters;
    o.skips = a.select.skip.clone();
    o.exact = a.select.exact;
    o.shard = a
        .select
        .shard
        .as_deref()
        .map(str::parse::<Shard>)
        .transpose()?;
    o.device = a
        .select
        .device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    if let Some(out) = &a.out {
        o.out = out.clone();
    }
    if a.repeat > MAX_REPEAT {
        return Err(CommandError::usage(format!(
            "--repeat {}: at most {MAX_REPEAT} timed frames per case (each keeps its picture)",
            a.repeat
        )));
    }
    o.repeat = a.repeat.max(1);
    if let Some(e) = &a.expectations {
        o.expectations = e.clone();
    }
    o.deqp_files = [a.baseline.clone(), a.flakes.clone(), a.skips.clone()];
    o.profile = a.select.profile.load()?;
    if let Some(r) = &a.references {
        o.references = r.clone();
    }
    o.jobs = a.jobs.max(1);
    o.timeout = a
        .timeout
        .as_deref()
        .map(|t| {
            crate::suite::parse_duration(t)
                .map_err(|e| CommandError::usage(format!("--timeout {t}: {e}")))
        })
        .transpose()?;
    o.reruns = a.reruns;
    o.flaky_is_failure = match a.flaky_result.as_str() {
        "pass" => false,
        "fail" => true,
        other => {
            return Err(CommandError::usage(format!(
                "--flaky-result {other}: expected pass or fail"
            )))
        }
    };
    if a.no_validation {
        o.validation = Validation::Off;
    }
    o.isolation = !a.no_isolation;
    o.gate_timing = a.gate_timing;
    o.inject = parse_injections(&a.inject)?;
    o.force = a.force;
    Ok(o)
}

fn run(a: RunArgs) -> CliResult {
    let opts = run_options(&a)?;
    let runner = Runner::prepare(opts)?;
    check_selection(
        runner.selected().len(),
        &runner.opts.suite,
        &runner.opts.filters,
        runner.opts.shard,
        a.select.allow_empty,
    )?;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    crate::signals::install(runner.interrupt_flag(), std::sync::Arc::clone(&done));
    let total = runner.selected().len();
    crate::errln!(
        "vkgate: {} on {} ({} {}), validation {}, into {}",
        crate::count(total, "case"),
        runner.device.name,
        runner.device.driver,
        runner.device.driver_version,
        runner
            .validation_layer
            .as_deref()
            .filter(|_| runner.opts.validation != Validation::Off)
            .unwrap_or("off"),
        runner.opts.out.display()
    );
    if let Some(p) = &runner.opts.profile {
        crate::errln!("vkgate: as target {} ({})", p.name, p.file.display());
        for path in crate::profile::intersect::paths(p) {
            crate::errln!("vkgate:   {path}");
        }
    }
    if !runner.expectations.is_present() {
        crate::errln!(
            "vkgate: no expectations for device {} (running against none)",
            runner.device.driver
        );
    }
    let mut progress = crate::progress::Progress::new(total);
    let results = runner.run_all(&mut |r, n, total| progress.case(r, n, total));
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    let results = results?;
    progress.finish();
    let counts = results.counts();
    let harness = results.harness_percent().unwrap_or(0.0);
    crate::errln!(
        "vkgate: {} in {:.1} s (harness {:.1} % of the workers' time): {}",
        crate::count(counts.total, "case"),
        results.wall_ms / 1e3,
        harness,
        crate::results::VERDICTS
            .iter()
            .map(|v| (v, counts.verdict(*v)))
            .filter(|(_, n)| *n > 0)
            .map(|(v, n)| format!("{n} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Against every case of the suite, whatever this run selected: a stale
    // line is said in every run, filtered, sharded or interrupted.
    let all = runner.suite.cases();
    for entry in runner
        .expectations
        .entries_matching_none(all.iter().map(|c| c.name.as_str()))
    {
        crate::errln!(
            "vkgate: warning: expectation matches no case of {}: {entry}",
            runner.opts.suite.display()
        );
    }
    let failed = crate::progress::failed_list(&results);
    if !failed.is_empty() {
        crate::errln!("{}", failed.trim_end());
    }
    crate::errln!("vkgate: results in {}", runner.opts.out.display());
    if results.partial {
        for case in &results.interrupted {
            crate::errln!("vkgate: interrupted, not recorded: {case}");
        }
        return Ok(crate::signals::received().map_or(exit::INTERRUPTED, crate::signals::exit_code));
    }
    Ok(results.exit_code(runner.opts.flaky_is_failure))
}

fn worker(a: WorkerArgs) -> i32 {
    let validation = match a.validation.as_str() {
        "off" => Validation::Off,
        "on" => Validation::On,
        _ => Validation::OnWithSync,
    };
    runner::worker::worker_main(runner::worker::WorkerArgs {
        suite: a.suite,
        device: DeviceChoice::parse(&a.device),
        validation,
        device_options: vkgate_renderer::DeviceOptions {
            timeline_semaphore: !a.no_timeline_semaphore,
            depth_d16: a.depth_d16,
            timestamps: !a.no_timestamps,
            cores: a.cores,
        },
        exec: runner::execute::ExecOptions {
            references: a.references,
            out: a.out,
            repeat: a.repeat,
            timeout: a.timeout_ms.map(std::time::Duration::from_millis),
            inject: a.inject.iter().filter_map(|i| i.parse().ok()).collect(),
        },
    })
}

fn gen_mesh(vertices: u64, out: &Path, texture_size: u32) -> CliResult {
    let start = Instant::now();
    let g = crate::gen_mesh::generate(
        out,
        &crate::gen_mesh::GenOptions {
            vertices,
            texture_size,
        },
    )
    .map_err(CommandError::usage)?;
    crate::outln!(
        "wrote {} ({} vertices, {} triangles, {:.1} MB) in {:.1} s",
        g.obj.display(),
        g.vertices,
        g.triangles,
        g.obj_bytes as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    Ok(exit::SUCCESS)
}

/// `scene` at `detail` for the picture `cfg` draws, saying what was done.
fn with_detail(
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

fn render(a: &RenderArgs) -> CliResult {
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
        Case(Box<crate::suite::Case>, runner::render_config::SceneSpec),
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
                .unwrap_or_else(|| PathBuf::from(crate::suite::DEFAULT_SUITE));
            let suite = Suite::load(&suite_path)?;
            let case = suite.case(name).ok_or_else(|| {
                CommandError::usage(format!("{}: no case named {name}", suite_path.display()))
            })?;
            if case.fixture.source.fault() == Some(crate::suite::FaultKind::Crash) {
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
            cfg.samples = a.msaa.unwrap_or(1);
            cfg.pass = a.pass.as_deref().unwrap_or("tiled").parse::<PassKind>()?;
            cfg.frames = frames;
            cfg.warmup = u32::from(frames > 1);
            if ![1, 2, 4, 8].contains(&cfg.samples) {
                return Err(CommandError::usage(format!(
                    "--msaa {}: expected 1, 2, 4 or 8",
                    cfg.samples
                )));
            }
            let max = crate::suite::MAX_THREADS as usize;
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
            let scene = spec.load().map_err(CommandError::usage)?;
            let per = spec.per_chunk(&scene);
            (scene, per)
        }
        What::Mesh(_) => {
            let (scene, cached) = crate::mesh_cache::load(Path::new(&mesh_label))?;
            crate::mesh_cache::say(&cached);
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
    if let What::Case(case, _) = &what {
        if let Some(f) = runner::render_config::injected_fault(case) {
            renderer.inject(f);
        }
    }
    let mut frame = renderer.render(id, &cfg)?;
    for i in &injections {
        for p in &mut frame.pictures {
            i.after_readback(p);
        }
    }
    let errors = renderer.take_validation_errors();
    crate::compare::save_png(&a.out, frame.picture())?;
    let clear = image::Rgba(cfg.clear);
    if frame.picture().pixels().all(|p| *p == clear) {
        // A camera that misses the mesh, a mesh of no triangles: say so
        // rather than hand over an empty picture as if it were one.
        crate::errln!(
            "vkgate: warning: nothing was drawn: every pixel of {} is the clear colour",
            a.out.display()
        );
    }
    let t = crate::render_timings::median_timings(&frame.timings);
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
        crate::render_timings::format(load_ms, renderer.upload_ms, &t, frame.timings.len())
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

fn bench(
    suite: Option<PathBuf>,
    repeat: u32,
    device: Option<String>,
    out: Option<PathBuf>,
    profile: ProfileArgs,
    extra: BenchExtras,
) -> CliResult {
    let mut a = RunArgs::default_args();
    a.select.profile = profile;
    a.select.args = vec![suite
        .unwrap_or_else(|| PathBuf::from("fixtures/bench.toml"))
        .display()
        .to_string()];
    a.select.device = device;
    a.out = out;
    a.repeat = repeat.max(3);
    a.reruns = 0;
    a.no_validation = true; // timed cases run with validation off
    let mut opts = run_options(&a)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let suite = Suite::load(&opts.suite)?;
    let over: Vec<String> = suite
        .cases()
        .iter()
        .filter(|c| c.threads as usize > cores)
        .map(|c| c.name.clone())
        .collect();
    if !over.is_empty() {
        crate::errln!(
            "vkgate: {} case(s) need more threads than the {cores} cores here: left out",
            over.len()
        );
    }
    opts.skips = over;
    opts.exact = true;
    let runner = Runner::prepare(opts)?;
    let mut progress = crate::progress::Progress::new(runner.selected().len());
    let results = runner.run_all(&mut |r, n, total| progress.case(r, n, total))?;
    progress.finish();
    let mut table = crate::bench::table(&crate::bench::table_rows(&results), cores);
    let mut code = results.exit_code(false);
    // Interleaved: the cases the run drew (a skipped case, say an MSAA level
    // the device lacks, would only fail again here).
    let drawn: std::collections::HashSet<&str> = results
        .cases
        .iter()
        .filter(|r| r.timings.is_some())
        .map(|r| r.name.as_str())
        .collect();
    let measurable: Vec<&crate::suite::Case> = suite
        .cases()
        .iter()
        .filter(|c| drawn.contains(c.name.as_str()))
        .collect();
    let interleaved = if extra.no_interleaved {
        vec![]
    } else {
        crate::scaling::groups(&measurable)
    };
    if !interleaved.is_empty() || extra.floor || extra.ceiling {
        let mut renderer = vkgate_renderer::Renderer::with_options(
            &DeviceChoice::Index(runner.device.index),
            Validation::Off,
            runner.device_options(),
        )?;
        let mut scenes = crate::runner::render_config::SceneCache::default();
        for cases in &interleaved {
            let group = crate::scaling::group_name(cases[0]);
            crate::errln!(
                "vkgate: measuring {group} interleaved over {} thread counts",
                cases.len()
            );
            match crate::scaling::measure(&mut renderer, &mut scenes, cases, runner.opts.repeat) {
                Ok(scaling) => table += &crate::scaling::table(&scaling),
                Err(e) => {
                    // These cases drew in the run: failing now (another
                    // picture at some thread count, a lost device) fails
                    // the bench, with Table 2 still written.
                    crate::errln!("vkgate: {group}: interleaved speedup not measured: {e}");
                    table += &format!("\n## Speedup, interleaved: {group}\n\nNot measured: {e}\n");
                    code = code.max(crate::exit::REGRESSION);
                }
            }
        }
        if extra.floor {
            let case = suite
                .cases()
                .iter()
                .find(|c| c.threads == 1)
                .ok_or_else(|| {
                    CommandError::usage(format!(
                        "--floor: {} has no one-thread case",
                        runner.opts.suite.display()
                    ))
                })?;
            crate::errln!("vkgate: measuring the floor of a draw on {}", case.name);
            let cost =
                crate::draw_cost::measure(&mut renderer, &mut scenes, case, runner.opts.repeat)
                    .map_err(CommandError::usage)?;
            table += &crate::draw_cost::table(&cost);
            // The same at every thread count of that configuration: whether
            // the driver's own calls slow down as more threads issue them.
            let all: Vec<&crate::suite::Case> = suite.cases().iter().collect();
            let group = crate::scaling::groups(&all)
                .into_iter()
                .find(|g| g[0].name == case.name);
            if let Some(cases) = group {
                crate::errln!(
                    "vkgate: measuring the floor at {} thread counts",
                    cases.len()
                );
                let by = crate::draw_cost::measure_threads(
                    &mut renderer,
                    &mut scenes,
                    &cases,
                    runner.opts.repeat,
                )
                .map_err(CommandError::usage)?;
                table += &crate::draw_cost::threads_table(&by);
            }
        }
        if extra.ceiling {
            let counts: Vec<Option<u64>> = if extra.ceiling_triangles.is_empty() {
                vec![None]
            } else {
                extra.ceiling_triangles.iter().copied().map(Some).collect()
            };
            for triangles in counts {
                table += &crate::ceiling::bench(
                    &mut renderer,
                    &suite,
                    &results,
                    triangles,
                    runner.opts.repeat,
                )
                .map_err(CommandError::usage)?;
            }
        }
    }
    crate::results::write_atomic(&runner.opts.out.join("table2.md"), table.as_bytes())?;
    crate::outln!(
        "{} on {} ({} {}), {} timed frames per case, results in {}",
        runner.opts.suite.display(),
        runner.device.name,
        runner.device.driver,
        runner.device.driver_version,
        runner.opts.repeat,
        runner.opts.out.display()
    );
    crate::outln!("{table}");
    Ok(code)
}

/// `vkgate envelope --check`: the envelopes of the suite's references
/// folder (or `--references`), checked as a run loads them.
fn envelope_check(args: &[String], references: Option<PathBuf>) -> CliResult {
    let (suite_path, _) = split_args(args);
    let references =
        references.unwrap_or_else(|| crate::suite::root_of(&suite_path).join("reference-images"));
    let rows = crate::envelope_audit::audit(&references).map_err(CommandError::usage)?;
    crate::outln!("{}", crate::envelope_audit::table(&rows));
    let refused = rows.iter().filter(|r| r.refused.is_some()).count();
    crate::outln!(
        "{} checked in {}, {refused} refused",
        crate::count(rows.len(), "envelope"),
        references.display()
    );
    Ok(if refused > 0 {
        exit::REGRESSION
    } else {
        exit::SUCCESS
    })
}

fn envelope(
    args: &[String],
    references: Option<PathBuf>,
    device: Option<String>,
    dry_run: bool,
    derive: &[u32],
    from: &[u32],
) -> CliResult {
    let (suite_path, filters) = split_args(args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases = suite.select(&filter, None);
    check_selection(cases.len(), &suite_path, &filters, None, false)?;
    let references =
        references.unwrap_or_else(|| crate::suite::root_of(&suite_path).join("reference-images"));
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    let mut renderer = vkgate_renderer::Renderer::new(&device, Validation::On)?;
    let mut built = if derive.is_empty() {
        crate::envelope_build::build(&mut renderer, &suite, &cases, &references, dry_run)
            .map_err(CommandError::usage)?
    } else {
        Default::default()
    };
    // Levels the device lacks are derived from those it has.
    let levels: std::collections::BTreeSet<u32> = cases.iter().map(|c| c.msaa).collect();
    let has = |m: &u32| renderer.info().supports_samples(*m);
    let targets: Vec<u32> = if derive.is_empty() {
        levels.iter().copied().filter(|m| !has(m)).collect()
    } else {
        derive.to_vec()
    };
    let sources: Vec<u32> = if from.is_empty() {
        levels
            .iter()
            .copied()
            .filter(|m| has(m) && !targets.contains(m))
            .collect()
    } else {
        from.to_vec()
    };
    if !targets.is_empty() && !sources.is_empty() {
        built.extend(
            crate::envelope_build::derive(
                &mut renderer,
                &suite,
                &cases,
                &references,
                &targets,
                &sources,
                dry_run,
            )
            .map_err(CommandError::usage)?,
        );
    }
    let mut refused = 0;
    for (rel, b) in &built {
        match b {
            crate::envelope_build::Built::Written { widened_pixels } => crate::outln!(
                "{}: envelope of {} variations, {} widened",
                rel.display(),
                crate::envelope_build::variations().len(),
                crate::count(*widened_pixels as usize, "pixel")
            ),
            crate::envelope_build::Built::Derived { silhouette_pixels } => crate::outln!(
                "{}: derived envelope, {} on silhouettes",
                rel.display(),
                crate::count(*silhouette_pixels as usize, "pixel")
            ),
            crate::envelope_build::Built::Refused(why) => {
                refused += 1;
                crate::errln!("vkgate: envelope refused: {why}");
            }
        }
    }
    crate::outln!(
        "{}{} in {} on {} ({} {})",
        if dry_run { "dry run: " } else { "" },
        crate::count(built.len() - refused, "envelope"),
        references.display(),
        renderer.info().name,
        renderer.info().driver,
        renderer.info().driver_version
    );
    Ok(if refused > 0 {
        exit::REGRESSION
    } else {
        exit::SUCCESS
    })
}

fn calibrate(
    args: &[String],
    device: Option<String>,
    references: Option<PathBuf>,
    out: Option<PathBuf>,
    profile: &ProfileArgs,
) -> CliResult {
    let target = profile.load()?;
    let (suite_path, filters) = split_args(args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases = crate::profile::intersect::runnable(target.as_ref(), suite.select(&filter, None));
    check_selection(cases.len(), &suite_path, &filters, None, false)?;
    let root = crate::suite::root_of(&suite_path);
    let references = references.unwrap_or_else(|| root.join("reference-images"));
    let out = out.unwrap_or_else(|| {
        root.join("results")
            .join(format!("calibration-{}", runner::default_run_name()))
    });
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    let mut renderer = vkgate_renderer::Renderer::with_options(
        &device,
        Validation::On,
        crate::profile::intersect::device_options(target.as_ref()),
    )?;
    let expectations = crate::expectations::Expectations::load(
        &root.join("ci").join("expectations"),
        &renderer.info().driver,
    )
    .map_err(|e| CommandError::usage(e.to_string()))?
    .for_driver_version(&renderer.info().driver_version);
    let records =
        crate::calibrate::calibrate(&mut renderer, &suite, &cases, &references, &expectations)
            .map_err(CommandError::usage)?;
    if records.is_empty() {
        return Err(CommandError::usage(format!(
            "{}: no canonical case with a reference picture to calibrate on this device",
            suite_path.display()
        )));
    }
    std::fs::create_dir_all(&out)?;
    let info = renderer.info();
    let tolerances = cases
        .iter()
        .filter_map(|c| match &*c.compare {
            crate::compare::Method::Envelope(p) => Some((c.fixture.name.clone(), p.clone())),
            _ => None,
        })
        .collect();
    let cal = crate::calibrate::analysis::Calibration {
        device: format!("{} ({} {})", info.name, info.driver, info.driver_version),
        vkgate_commit: crate::runner::header::COMMIT.to_string(),
        tolerances,
        records,
    };
    crate::results::write_atomic(
        &out.join("calibration.json"),
        (serde_json::to_string_pretty(&cal)? + "\n").as_bytes(),
    )?;
    let md = crate::calibrate::analysis::summary(&cal);
    crate::results::write_atomic(&out.join("calibration.md"), md.as_bytes())?;
    crate::results::write_atomic(
        &out.join("calibration.html"),
        crate::html::calibration::page(&cal).as_bytes(),
    )?;
    crate::outln!("{md}");
    let defects = crate::calibrate::analysis::defects(&cal.records);
    for d in &defects {
        crate::errln!("vkgate: calibration: {d}");
    }
    crate::outln!("calibration in {}", out.display());
    Ok(if defects.is_empty() {
        exit::SUCCESS
    } else {
        exit::REGRESSION
    })
}

fn calibrate_timing(
    args: Vec<String>,
    runs: u32,
    repeat: u32,
    inject: &str,
    device: Option<String>,
    out: Option<PathBuf>,
) -> CliResult {
    if runs < crate::timing_compare::MIN_BASE_RUNS as u32 {
        return Err(CommandError::usage(format!(
            "--runs {runs}: the gate needs at least {} base runs",
            crate::timing_compare::MIN_BASE_RUNS
        )));
    }
    let injection: runner::inject::Injection = inject.parse()?;
    let root_out = out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("timing-gate-{}", runner::default_run_name()))
    });
    let (mut a_runs, mut b_runs, mut s_runs) = (vec![], vec![], vec![]);
    let mut device_line = String::new();
    for round in 1..=runs {
        for (label, slowed) in [("A", false), ("B", false), ("S", true)] {
            let mut a = RunArgs::default_args();
            a.select.args = args.clone();
            a.select.device = device.clone();
            a.out = Some(root_out.join(format!("{label}{round}")));
            a.repeat = repeat.max(crate::stats::MIN_SAMPLES as u32);
            a.reruns = 0;
            a.no_validation = true; // timings mean something only without the layers
            a.force = true; // its own rounds, replaced when it runs again
            let mut opts = run_options(&a)?;
            if slowed {
                opts.inject = vec![injection];
            }
            let runner = Runner::prepare(opts)?;
            check_selection(
                runner.selected().len(),
                &runner.opts.suite,
                &runner.opts.filters,
                None,
                false,
            )?;
            device_line = format!(
                "{} ({} {})",
                runner.device.name, runner.device.driver, runner.device.driver_version
            );
            crate::errln!(
                "vkgate: round {round}/{runs}: {label} ({} cases)",
                runner.selected().len()
            );
            let results = runner.run_all(&mut |_, _, _| {})?;
            match label {
                "A" => a_runs.push(results),
                "B" => b_runs.push(results),
                _ => s_runs.push(results),
            }
        }
    }
    let opts = crate::timing_compare::CompareOptions::default();
    let cal = crate::timing_gate::calibrate(&a_runs, &b_runs, &s_runs, &opts)
        .map_err(CommandError::usage)?;
    let table = crate::timing_gate::table(&cal, &injection.to_string(), opts.max_slowdown);
    let text = format!(
        "# Timing gate calibration on {device_line}\n\nvkgate {} ({}), `--repeat {repeat}`, validation off, {} cores.\n\n{table}",
        env!("CARGO_PKG_VERSION"),
        runner::header::COMMIT,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    );
    crate::results::write_atomic(&root_out.join("timing-gate.md"), text.as_bytes())?;
    crate::outln!("{text}");
    crate::outln!("runs in {}", root_out.display());
    Ok(exit::SUCCESS)
}

fn accuracy(
    args: &[String],
    repeat: u32,
    device: Option<String>,
    out: Option<PathBuf>,
    profile: &ProfileArgs,
) -> CliResult {
    let start = Instant::now();
    let target = profile.load()?;
    let (suite_path, filters) = split_args(args);
    let suite = Suite::load(&suite_path)?;
    let filter = Filter::new(&filters, &[] as &[String], false)?;
    let cases = crate::profile::intersect::runnable(target.as_ref(), suite.select(&filter, None));
    let device = device
        .as_deref()
        .map_or(DeviceChoice::Default, DeviceChoice::parse);
    // Timing: validation off.
    let mut renderer = vkgate_renderer::Renderer::with_options(
        &device,
        Validation::Off,
        crate::profile::intersect::device_options(target.as_ref()),
    )?;
    let out = out.unwrap_or_else(|| {
        crate::suite::root_of(&suite_path)
            .join("results")
            .join(format!("accuracy-{}", crate::runner::default_run_name()))
    });
    std::fs::create_dir_all(&out)?;
    let samples = target.as_ref().map(|t| t.sample_counts.clone());
    let measured =
        crate::accuracy::measure(&mut renderer, &suite, &cases, repeat, samples.as_deref());
    // Checked, not assumed: nothing the target's portability subset lacks
    // was created.
    let no_bias = target
        .as_ref()
        .and_then(|t| t.portability_subset.as_ref())
        .is_some_and(|p| !p.sampler_mip_lod_bias);
    let biases = renderer.created_objects().lod_biases;
    if no_bias && !biases.is_empty() {
        return Err(CommandError::usage(format!(
            "a sampler used a LOD bias ({biases:?}), which the target lacks (samplerMipLodBias)"
        )));
    }
    let (cases, points) = measured.map_err(CommandError::usage)?;
    let header = crate::accuracy::header(&renderer, &suite);
    let results = crate::accuracy::results(header, cases, start.elapsed().as_secs_f64() * 1e3);
    crate::results::write_all(&out, &results)?;
    crate::run_folder::write_report(&out, &results, &[], false, None)
        .map_err(CommandError::usage)?;
    let table = crate::accuracy::table(&points);
    crate::results::write_atomic(&out.join("accuracy.md"), table.as_bytes())?;
    crate::outln!("speed against accuracy on {} ({} {}), ground truth: 4x resolution, MSAA {}, trilinear with LOD bias +2, box-downsampled in linear light; error: mean FLIP", renderer.info().name, renderer.info().driver, renderer.info().driver_version, renderer.info().sample_counts.iter().filter(|&&s| s <= 8).max().unwrap_or(&1));
    crate::outln!("{table}");
    crate::outln!("results in {}", out.display());
    Ok(exit::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("failed to write /out/results.json.tmp")]
    struct Outer(#[source] std::io::Error);

    #[derive(Debug, thiserror::Error)]
    #[error("cannot finish the run: {0}")]
    struct Wrapping(#[source] Outer);

    #[test]
    fn a_command_error_names_its_causes_once() {
        let full = std::io::Error::from_raw_os_error(28); // ENOSPC
        let e = CommandError::from(Wrapping(Outer(full)));
        assert_eq!(e.exit_code(), exit::USAGE);
        let text = e.to_string();
        // The outer message already holds the middle one; the OS error is new.
        assert_eq!(
            text.matches("failed to write /out/results.json.tmp")
                .count(),
            1,
            "{text}"
        );
        assert!(
            text.ends_with(": caused by: No space left on device (os error 28)"),
            "{text}"
        );
        assert_eq!(CommandError::usage("plain").to_string(), "plain");
    }
}

#[cfg(test)]
mod help_tests {
    use clap::CommandFactory;

    /// Every option and argument of every subcommand says what it is.
    #[test]
    fn every_option_has_help_text() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if a.is_hide_set() || id == "help" || id == "version" {
                    continue;
                }
                if a.get_help().is_none() && a.get_long_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                if sub.is_hide_set() {
                    continue;
                }
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = vec![];
        walk(&super::Cli::command(), "vkgate", &mut missing);
        assert!(missing.is_empty(), "options without help: {missing:#?}");
    }
}
