//! The renderer's integration tests as one binary: one link instead of
//! one per file, which is most of their build on a 2-core CI machine. Each
//! file is a module of it. `gpu_hang.rs` stays a binary of its own: the
//! queue it blocks stays blocked until the process exits.

#[path = "../common/mod.rs"]
mod common;

mod fuzz_regressions;
mod internal_errors;
mod mask_forms;
mod msaa;
mod passes;
mod portability;
mod pseudo_files;
mod samplers;
mod scene_fuzz;
mod scene_loading;
mod shaders;
mod slow_gpu;
mod sync_faults;
mod threads;
mod timestamps;
mod validation;
