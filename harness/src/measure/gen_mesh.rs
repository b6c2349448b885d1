//! `vkgate gen-mesh --vertices N --out DIR`: the seed-scale fixture, made on
//! the machine that needs it instead of committed (4M vertices is about
//! 900 MB of OBJ). Deterministic: the same N gives the same bytes.
//!
//! A photogrammetry-like surface: a height field of a few broad folds plus
//! fine relief, sampled on a grid, written as an OBJ with positions,
//! texture coordinates and normals (`v`/`vt`/`vn`, faces `a/a/a`), an MTL
//! naming one `map_Kd`, and that texture: a JPEG of stone-like noise with a
//! painted grid, so that minification and magnification both show. Written
//! through a buffered writer, line by line: memory stays flat whatever N.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Fewest and most vertices: below, there is no surface; above, the file
/// (about 225 bytes a vertex) would not fit a test machine's disk or any
/// mesh-size limit vkgate sets.
pub const MIN_VERTICES: u64 = 4;
pub const MAX_VERTICES: u64 = 50_000_000;

/// Output file names inside DIR.
pub const OBJ: &str = "seed.obj";
pub const MTL: &str = "seed.mtl";
pub const TEXTURE: &str = "seed.jpg";

#[derive(Clone, Copy, Debug)]
pub struct GenOptions {
    pub vertices: u64,
    /// Side of the square texture, in texels.
    pub texture_size: u32,
}

/// What was written.
#[derive(Debug)]
pub struct Generated {
    pub obj: PathBuf,
    pub vertices: u64,
    pub triangles: u64,
    pub obj_bytes: u64,
}

/// The grid's side for at least `n` vertices.
fn side(n: u64) -> u64 {
    (n as f64).sqrt().ceil().max(2.0) as u64
}

/// The surface's height at (u, v) in [0, 1]²: broad folds and fine relief.
fn height(u: f64, v: f64) -> f64 {
    use std::f64::consts::TAU;
    0.12 * (TAU * 1.3 * u).sin() * (TAU * 0.8 * v).cos()
        + 0.05 * (TAU * (3.1 * u + 2.3 * v)).sin()
        + 0.012 * (TAU * 17.0 * u).sin() * (TAU * 19.0 * v).sin()
        + 0.004 * (TAU * 61.0 * (u + 0.3 * v)).cos()
}

fn normal(u: f64, v: f64, step: f64) -> [f64; 3] {
    let dx = (height(u + step, v) - height(u - step, v)) / (2.0 * step);
    let dy = (height(u, v + step) - height(u, v - step)) / (2.0 * step);
    let n = [-dx, -dy, 1.0];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / len, n[1] / len, n[2] / len]
}

pub fn check(o: &GenOptions) -> Result<(), crate::measure::error::MeasureError> {
    if !(MIN_VERTICES..=MAX_VERTICES).contains(&o.vertices) {
        return Err(format!(
            "--vertices {}: between {MIN_VERTICES} and {MAX_VERTICES} (about {} GB of OBJ at the most)",
            o.vertices,
            MAX_VERTICES * 225 / 1_000_000_000
        ).into());
    }
    if !(16..=16384).contains(&o.texture_size) {
        return Err(format!(
            "--texture-size {}: between 16 and 16384 texels",
            o.texture_size
        )
        .into());
    }
    Ok(())
}

pub fn generate(
    dir: &Path,
    o: &GenOptions,
) -> Result<Generated, crate::measure::error::MeasureError> {
    check(o)?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let io = |path: &Path| {
        let p = path.to_owned();
        move |e: std::io::Error| format!("{}: {e}", p.display())
    };
    let mtl = dir.join(MTL);
    std::fs::write(
        &mtl,
        format!(
            "# vkgate gen-mesh: the seed-scale surface's material\nnewmtl stone\nKd 1 1 1\nmap_Kd {TEXTURE}\n"
        ),
    )
    .map_err(io(&mtl))?;
    write_texture(&dir.join(TEXTURE), o.texture_size)?;
    let obj = dir.join(OBJ);
    let file = std::fs::File::create(&obj).map_err(io(&obj))?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let n = side(o.vertices);
    let step = 1.0 / (n - 1) as f64;
    let mut write = || -> std::io::Result<()> {
        writeln!(
            w,
            "# vkgate gen-mesh --vertices {}: {n}x{n} grid, deterministic\nmtllib {MTL}\no surface",
            o.vertices
        )?;
        for j in 0..n {
            for i in 0..n {
                let (u, v) = (i as f64 * step, j as f64 * step);
                writeln!(
                    w,
                    "v {:.6} {:.6} {:.6}",
                    u * 2.0 - 1.0,
                    v * 2.0 - 1.0,
                    height(u, v)
                )?;
            }
        }
        for j in 0..n {
            for i in 0..n {
                writeln!(w, "vt {:.6} {:.6}", i as f64 * step, j as f64 * step)?;
            }
        }
        for j in 0..n {
            for i in 0..n {
                let nn = normal(i as f64 * step, j as f64 * step, step.max(1e-4));
                writeln!(w, "vn {:.5} {:.5} {:.5}", nn[0], nn[1], nn[2])?;
            }
        }
        writeln!(w, "usemtl stone")?;
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let a = j * n + i + 1;
                let (b, c, d) = (a + 1, a + n, a + n + 1);
                writeln!(w, "f {a}/{a}/{a} {b}/{b}/{b} {d}/{d}/{d}")?;
                writeln!(w, "f {a}/{a}/{a} {d}/{d}/{d} {c}/{c}/{c}")?;
            }
        }
        w.flush()
    };
    write().map_err(io(&obj))?;
    let obj_bytes = std::fs::metadata(&obj).map_err(io(&obj))?.len();
    Ok(Generated {
        obj,
        vertices: n * n,
        triangles: 2 * (n - 1) * (n - 1),
        obj_bytes,
    })
}

/// Stone-like value noise with a painted grid: every level of detail has
/// something to show.
fn write_texture(path: &Path, size: u32) -> Result<(), String> {
    let mut rng = crate::stats::SplitMix64::new(0x5eed);
    let cells = 64usize;
    let lattice: Vec<f32> = (0..(cells + 1) * (cells + 1))
        .map(|_| (rng.next_u64() % 1000) as f32 / 1000.0)
        .collect();
    let img = image::RgbImage::from_fn(size, size, |x, y| {
        let fx = x as f32 / size as f32 * cells as f32;
        let fy = y as f32 / size as f32 * cells as f32;
        let (ix, iy) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - ix as f32, fy - iy as f32);
        let at = |i: usize, j: usize| lattice[j.min(cells) * (cells + 1) + i.min(cells)];
        let top = at(ix, iy) * (1.0 - tx) + at(ix + 1, iy) * tx;
        let bottom = at(ix, iy + 1) * (1.0 - tx) + at(ix + 1, iy + 1) * tx;
        let noise = top * (1.0 - ty) + bottom * ty;
        let grain = ((x.wrapping_mul(2654435761) ^ y.wrapping_mul(40503)) % 23) as f32 / 23.0;
        let line = x % (size / 16).max(1) < 2 || y % (size / 16).max(1) < 2;
        let base = 90.0 + 110.0 * noise + 25.0 * grain;
        if line {
            image::Rgb([200, 60, 40])
        } else {
            image::Rgb([base as u8, (base * 0.92) as u8, (base * 0.8) as u8])
        }
    });
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(BufWriter::new(file), 90);
    enc.encode_image(&img)
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_mesh_is_deterministic_and_loads() {
        let dir = std::env::temp_dir().join(format!("vkgate-gen-{}", std::process::id()));
        let o = GenOptions {
            vertices: 1000,
            texture_size: 64,
        };
        let a = generate(&dir.join("a"), &o).unwrap();
        let b = generate(&dir.join("b"), &o).unwrap();
        assert_eq!(
            std::fs::read(&a.obj).unwrap(),
            std::fs::read(&b.obj).unwrap()
        );
        assert_eq!(a.vertices, 32 * 32);
        assert_eq!(a.triangles, 2 * 31 * 31);
        let scene = vkgate_renderer::scene::Scene::load(&a.obj).unwrap();
        assert_eq!(scene.triangle_count(), a.triangles as usize);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn absurd_sizes_are_one_line_reasons() {
        for v in [0, 3, MAX_VERTICES + 1, u64::MAX] {
            let e = check(&GenOptions {
                vertices: v,
                texture_size: 1024,
            })
            .unwrap_err()
            .to_string();
            assert!(
                e.starts_with(&format!("--vertices {v}: between 4 and 50000000")),
                "{e}"
            );
            assert!(!e.contains('\n'));
        }
    }
}
