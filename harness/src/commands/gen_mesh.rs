//! `vkgate gen-mesh`: the seed-scale fixture.

use super::CliResult;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;
use vkgate_schema::exit;

/// Writes the seed-scale fixture: a deterministic, textured,
/// photogrammetry-like OBJ (v/vt/vn) with its MTL and JPEG texture;
/// about 225 bytes of OBJ a vertex (4M vertices: about 900 MB).
#[derive(Args, Debug, Clone)]
pub struct GenMeshArgs {
    /// Vertices at least (the grid's side is rounded up).
    #[arg(long)]
    pub vertices: u64,
    /// The folder for seed.obj, seed.mtl and seed.jpg.
    #[arg(long)]
    pub out: PathBuf,
    /// Side of the square texture, in texels.
    #[arg(long, default_value_t = 4096)]
    pub texture_size: u32,
}

pub(crate) fn gen_mesh(a: &GenMeshArgs) -> CliResult {
    let (vertices, out, texture_size) = (a.vertices, a.out.as_path(), a.texture_size);
    let start = Instant::now();
    let g = crate::measure::gen_mesh::generate(
        out,
        &crate::measure::gen_mesh::GenOptions {
            vertices,
            texture_size,
        },
    )?;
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
