//! `vkgate gen-mesh`: the seed-scale fixture.

use super::{CliResult, CommandError};
use std::path::Path;
use std::time::Instant;
use vkgate_schema::exit;

pub(crate) fn gen_mesh(vertices: u64, out: &Path, texture_size: u32) -> CliResult {
    let start = Instant::now();
    let g = crate::measure::gen_mesh::generate(
        out,
        &crate::measure::gen_mesh::GenOptions {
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
