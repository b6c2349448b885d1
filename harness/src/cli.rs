//! The command line (README, "Commands"): the clap definitions and the
//! dispatch. Each subcommand's body is in `crate::commands`.

use crate::commands::accuracy::AccuracyArgs;
use crate::commands::bench::BenchArgs;
use crate::commands::bless::BlessArgs;
use crate::commands::calibrate::{CalibrateArgs, CalibrateTimingArgs};
use crate::commands::devices::DevicesArgs;
use crate::commands::envelope::EnvelopeArgs;
use crate::commands::gen_mesh::GenMeshArgs;
use crate::commands::load_bench::LoadBenchArgs;
use crate::commands::merge::MergeArgs;
use crate::commands::render::RenderArgs;
use crate::commands::report::ReportArgs;
use crate::commands::run::RunArgs;
use crate::commands::worker::WorkerArgs;
use crate::commands::{self, SelectArgs};
use crate::gate::inputs::Inputs;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use vkgate_renderer::scene::confine::Confinement;
use vkgate_renderer::scene::LoadOptions;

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
    Devices(DevicesArgs),
    /// The cases a run with the same arguments would execute.
    List(SelectArgs),
    /// Runs a suite (default: fixtures/default.toml on the best device).
    Run(RunArgs),
    /// Renders one case, or any mesh file, to a PNG for a person to look at.
    Render(RenderArgs),
    /// Turns a run's actual images into references, case by case.
    Bless(BlessArgs),
    /// Rebuilds a run's summary (and report); with base runs, compares
    /// outcomes (newly failing, fixed, new, removed) and timings.
    Report(ReportArgs),
    /// Merges shard results into one run folder.
    Merge(MergeArgs),
    /// Reproduces Table 2 of the paper vkgate started from (render time per recording thread count) on the draw-heavy fixture (threads
    /// capped at the machine's cores), validation off, one case at a time.
    Bench(BenchArgs),
    /// Speed against accuracy: each fixture's error against a ground truth
    /// (4x resolution, highest MSAA) over MSAA × render scale × texture
    /// filtering, with GPU time; writes results and report.html.
    Accuracy(AccuracyArgs),
    /// How often the timing gate is wrong: interleaved rounds of a plain
    /// run (A), another plain run (B) and a run with an injected slowdown
    /// (S); each B and S run is compared with all A runs, as
    /// `report NEW BASE…` would. Prints false-alarm and detection rates.
    CalibrateTiming(CalibrateTimingArgs),
    /// Builds the envelope (per-pixel bounds under every legal variation:
    /// sub-pixel position, sub-texel coordinate, level of detail) beside
    /// each reference, on the device that blessed the references.
    Envelope(EnvelopeArgs),
    /// How each comparison method separates legal differences from faults
    /// on this device: held-out legal variations and every picture fault,
    /// scored by every method; writes calibration.json and calibration.md,
    /// exits 1 if the suite's envelope fails a legal picture or misses a
    /// visible fault.
    Calibrate(CalibrateArgs),
    /// Writes the seed-scale fixture: a deterministic, textured,
    /// photogrammetry-like OBJ (v/vt/vn) with its MTL and JPEG texture;
    /// about 225 bytes of OBJ a vertex (4M vertices: about 900 MB).
    GenMesh(GenMeshArgs),
    /// Loads a large mesh side by side with tobj parsing the same file
    /// alone, each phase in a process of its own (time and peak resident
    /// memory): tobj, vkgate's load, the cached load, and load + upload +
    /// first frame at 1920x1080.
    LoadBench(LoadBenchArgs),
    #[command(name = "__worker", hide = true)]
    Worker(WorkerArgs),
}

impl Command {
    /// The commands that may exit with an environment or device failure's
    /// own status (SPEC, "Commands"); the others keep 0, 1 and 2.
    fn is_single_shot(&self) -> bool {
        matches!(
            self,
            Command::Render(_)
                | Command::Bless(_)
                | Command::Merge(_)
                | Command::Report(_)
                | Command::Envelope(_)
                | Command::Calibrate(_)
        )
    }
}

impl Cli {
    /// What the commands may read, from the global flags: built once here
    /// and handed down (no setting of the process).
    pub fn inputs(&self) -> Inputs {
        Inputs {
            scene: LoadOptions {
                // 0, as before there was a default: a quarter of memory.
                max_mesh_bytes: self.max_mesh_bytes.filter(|&n| n > 0),
                confinement: if self.allow_outside_paths {
                    Confinement::Anywhere
                } else {
                    Confinement::MeshFolder
                },
                ..LoadOptions::default()
            },
            max_cases: self.max_cases,
            mesh_cache: if self.no_cache {
                None
            } else {
                self.cache
                    .clone()
                    .or_else(crate::gate::mesh_cache::default_dir)
            },
        }
    }
}

/// Runs the command `cli` names; returns the exit status.
pub fn main_with(cli: Cli) -> i32 {
    let inputs = cli.inputs();
    let command = cli.command.unwrap_or(Command::Run(RunArgs::default_args()));
    let single_shot = command.is_single_shot();
    let result = match command {
        Command::Devices(a) => commands::devices::devices(&a),
        Command::List(a) => commands::list::list(&a, &inputs),
        Command::Run(a) => commands::run::run(a, &inputs),
        Command::Render(a) => commands::render::render(&a, &inputs),
        Command::Bless(a) => commands::bless::bless(&a, &inputs),
        Command::Report(a) => commands::report::report(&a),
        Command::Merge(a) => commands::merge::merge(&a),
        Command::Bench(a) => commands::bench::bench(a, &inputs),
        Command::Accuracy(a) => commands::accuracy::accuracy(a, &inputs),
        Command::CalibrateTiming(a) => commands::calibrate::calibrate_timing(a, &inputs),
        Command::Envelope(a) => commands::envelope::envelope(a, &inputs),
        Command::Calibrate(a) => commands::calibrate::calibrate(a, &inputs),
        Command::GenMesh(a) => commands::gen_mesh::gen_mesh(&a),
        Command::LoadBench(a) => commands::load_bench::load_bench(&a, &inputs),
        Command::Worker(a) => Ok(commands::worker::worker(a, &inputs)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            crate::errln!("vkgate: {e}");
            e.exit_code(single_shot)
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
