//! The command line (README, "Commands"): the clap definitions and the
//! dispatch. Each subcommand's body is in `crate::commands`.

use crate::commands::bench::BenchExtras;
use crate::commands::render::RenderArgs;
use crate::commands::run::RunArgs;
use crate::commands::worker::WorkerArgs;
use crate::commands::{self, CommandError, ProfileArgs, SelectArgs};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
    #[arg(long, global = true, value_name = "N", default_value_t = crate::gate::suite::MAX_CASES)]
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

/// Runs the command `cli` names; returns the exit status.
pub fn main_with(cli: Cli) -> i32 {
    vkgate_renderer::scene::confine::allow_outside_paths(cli.allow_outside_paths);
    vkgate_renderer::scene::set_max_mesh_bytes(cli.max_mesh_bytes.unwrap_or(0));
    crate::gate::suite::set_max_cases(cli.max_cases);
    crate::gate::mesh_cache::configure(if cli.no_cache {
        None
    } else {
        cli.cache
            .clone()
            .or_else(crate::gate::mesh_cache::default_dir)
    });
    let result = match cli.command.unwrap_or(Command::Run(RunArgs::default_args())) {
        Command::Devices { json, profile } => commands::devices::devices(json, &profile),
        Command::List(a) => commands::list::list(&a),
        Command::Run(a) => commands::run::run(a),
        Command::Render(a) => commands::render::render(&a),
        Command::Bless {
            dir,
            references,
            dry_run,
            r#override,
            allow_partial,
        } => crate::gate::bless::bless(
            &dir,
            references.as_deref(),
            crate::gate::bless::BlessOptions {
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
        } => {
            crate::writers::run_folder::report(&dir, &bases, allow_mismatch, calibration.as_deref())
                .map_err(CommandError::usage)
        }
        Command::Merge {
            dirs,
            out,
            allow_mismatch,
        } => crate::writers::run_folder::merge(&dirs, &out, allow_mismatch)
            .map_err(CommandError::usage),
        Command::Bench {
            suite,
            repeat,
            device,
            out,
            profile,
            extra,
        } => commands::bench::bench(suite, repeat, device, out, profile, extra),
        Command::Accuracy {
            args,
            repeat,
            device,
            out,
            profile,
        } => commands::accuracy::accuracy(&args, repeat, device, out, &profile),
        Command::CalibrateTiming {
            args,
            runs,
            repeat,
            inject,
            device,
            out,
        } => commands::calibrate::calibrate_timing(args, runs, repeat, &inject, device, out),
        Command::Envelope {
            args,
            references,
            check: true,
            ..
        } => commands::envelope::envelope_check(&args, references),
        Command::Envelope {
            args,
            references,
            device,
            dry_run,
            derive,
            from,
            check: false,
        } => commands::envelope::envelope(&args, references, device, dry_run, &derive, &from),
        Command::Calibrate {
            args,
            device,
            references,
            out,
            profile,
        } => commands::calibrate::calibrate(&args, device, references, out, &profile),
        Command::GenMesh {
            vertices,
            out,
            texture_size,
        } => commands::gen_mesh::gen_mesh(vertices, &out, texture_size),
        Command::LoadBench {
            mesh,
            rounds,
            device,
            phase,
        } => match phase {
            Some(p) => crate::measure::load_bench::run_phase(&mesh, &p, device.as_deref())
                .map_err(Into::into),
            None => crate::measure::load_bench::run(&mesh, rounds, device.as_deref())
                .map_err(Into::into),
        },
        Command::Worker(a) => Ok(commands::worker::worker(a)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            crate::errln!("vkgate: {e}");
            e.exit_code()
        }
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
