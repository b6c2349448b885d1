//! `vkgate bench --ceiling`: how fast this device can rasterise the
//! suite's triangle count at all, so that a case's frame time can be read
//! against it.
//!
//! The ceiling draws the same number of triangles in one indexed draw: a
//! grid with shared vertices that fills the screen, in the suite's vertex
//! format (position and UV), with the mesh pipeline's depth test at each
//! MSAA level, sampling a 1×1 white texture (the cheapest fragment work
//! the mesh pipeline has). No recording cost to speak of (one draw) and no
//! overdraw beyond one layer: what is left is vertex and raster throughput.

use crate::gate::suite::Suite;
use crate::stats;
use std::path::PathBuf;
use vkgate_renderer::scene::{Aabb, DrawGroup, Scene, Vertex};
use vkgate_renderer::{Camera, PassKind, RenderConfig, Renderer, SampleCount};
use vkgate_schema::Results;

/// The camera sees ±tan(30°) = ±0.577 of the plane vertically at distance
/// 1; the grid reaches ±0.6, so it covers every pixel with a thin margin.
const HALF_HEIGHT: f32 = 0.6;
const FOV_DEG: f32 = 60.0;

/// A screen-filling grid of about `triangles` triangles (two per cell) for
/// a picture of `width`×`height`: cells as square as the aspect allows.
pub fn grid_scene(triangles: u64, width: u32, height: u32) -> Scene {
    let aspect = width.max(1) as f64 / height.max(1) as f64;
    let cells = (triangles / 2).max(1) as f64;
    let ny = (cells / aspect).sqrt().round().max(1.0) as u32;
    let nx = (cells / f64::from(ny)).round().max(1.0) as u32;
    let (hw, hh) = (HALF_HEIGHT * aspect as f32, HALF_HEIGHT);
    let mut vertices = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            let (u, v) = (i as f32 / nx as f32, j as f32 / ny as f32);
            vertices.push(Vertex {
                pos: [-hw + 2.0 * hw * u, -hh + 2.0 * hh * v, 0.0],
                uv: [u, v],
            });
        }
    }
    let mut indices = Vec::with_capacity(nx as usize * ny as usize * 6);
    let at = |i: u32, j: u32| j * (nx + 1) + i;
    for j in 0..ny {
        for i in 0..nx {
            // Counter-clockwise seen from +z, where the camera is.
            indices.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            indices.extend([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    let (materials, textures) = crate::gate::runner::render_config::flat_white();
    Scene {
        source: PathBuf::from("<ceiling grid>"),
        assets: vec![],
        groups: vec![DrawGroup {
            material: 0,
            vertices,
            indices,
        }],
        materials,
        textures,
        bounds: Aabb {
            min: [-hw, -hh, 0.0],
            max: [hw, hh, 0.0],
        },
    }
}

/// One MSAA level's ceiling.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub msaa: u32,
    /// GPU time per frame (timestamps), else the whole frame's, in ms.
    pub ms: Vec<f64>,
    pub gpu_timed: bool,
}

/// The ceiling at `width`×`height` for `triangles` triangles at each MSAA
/// level of `levels` the device supports, `frames` timed frames each.
pub fn measure(
    renderer: &mut Renderer,
    triangles: u64,
    width: u32,
    height: u32,
    levels: &[u32],
    frames: u32,
) -> Result<(u64, Vec<Level>), crate::measure::error::MeasureError> {
    let scene = grid_scene(triangles, width, height);
    let drawn = scene.triangle_count() as u64;
    let id = renderer
        .load_chunked(&scene, usize::MAX)
        .map_err(|e| format!("the ceiling grid: {e}"))?;
    drop(scene);
    let mut out = vec![];
    for &msaa in levels {
        if !renderer.info().supports_samples(msaa) {
            continue;
        }
        let mut cfg = RenderConfig::new(width, height);
        cfg.samples = SampleCount::try_from(msaa).map_err(|e| e.to_string())?;
        cfg.threads = 1;
        cfg.pass = PassKind::Tiled;
        cfg.camera = Camera::LookAt {
            eye: [0.0, 0.0, 1.0].into(),
            target: [0.0, 0.0, 0.0].into(),
            up: [0.0, 1.0, 0.0].into(),
            fov_deg: FOV_DEG,
        };
        cfg.frames = frames.max(1);
        cfg.warmup = 1;
        let frame = renderer
            .render(id, &cfg)
            .map_err(|e| format!("the ceiling at MSAA {msaa}: {e}"))?;
        let clear = image::Rgba(cfg.clear);
        let uncovered = frame.picture().pixels().filter(|p| **p == clear).count();
        if uncovered > 0 {
            return Err(format!(
                "the ceiling grid left {uncovered} pixels uncovered at MSAA {msaa}: it must fill the screen"
            ).into());
        }
        let gpu: Vec<f64> = frame.timings.iter().filter_map(|t| t.gpu_ms).collect();
        let gpu_timed = gpu.len() == frame.timings.len() && !gpu.is_empty();
        out.push(Level {
            msaa,
            ms: if gpu_timed {
                gpu
            } else {
                frame.timings.iter().map(|t| t.frame_ms).collect()
            },
            gpu_timed,
        });
    }
    // Several --ceiling-triangles in one run: each grid goes once measured.
    renderer.unload(id);
    Ok((drawn, out))
}

/// `bench --ceiling` for `suite`: its first case's picture size, its MSAA
/// levels and 1, 4 and 8, and its mesh's triangle count unless `triangles`
/// is given. Returns the markdown section.
pub fn bench(
    renderer: &mut Renderer,
    suite: &Suite,
    results: &Results,
    triangles: Option<u64>,
    frames: u32,
    inputs: &crate::gate::inputs::Inputs,
) -> Result<String, crate::measure::error::MeasureError> {
    let first = suite
        .cases()
        .first()
        .ok_or("--ceiling: the suite has no cases")?;
    let triangles = match triangles {
        Some(t) => t,
        None => suite_triangles(first, inputs)?,
    };
    if !(2..=200_000_000).contains(&triangles) {
        return Err(format!("--ceiling-triangles {triangles}: expected 2 to 200,000,000").into());
    }
    let mut levels: Vec<u32> = suite.cases().iter().map(|c| c.msaa).collect();
    levels.extend([1, 4, 8]);
    levels.sort_unstable();
    levels.dedup();
    crate::errln!(
        "vkgate: measuring the raster ceiling: {triangles} triangles at {}x{}",
        first.width,
        first.height
    );
    let (drawn, measured) = measure(
        renderer,
        triangles,
        first.width,
        first.height,
        &levels,
        frames,
    )?;
    let mut s = table(drawn, first.width, first.height, &measured);
    s += &against(results, &measured);
    Ok(s)
}

/// Each case's GPU and frame time (medians) against the ceiling at its
/// MSAA level: Table 1's frame times read against what the device can do.
pub fn against(results: &Results, levels: &[Level]) -> String {
    let mut s = String::from(
        "\n| case | GPU ms | frame ms | ceiling ms | GPU / ceiling | frame / ceiling |\n|---|---:|---:|---:|---:|---:|\n",
    );
    let mut rows = 0;
    for c in &results.cases {
        let (Some(key), Some(t)) = (&c.key, &c.timings) else {
            continue;
        };
        let Some(level) = levels.iter().find(|l| l.msaa == key.msaa) else {
            continue;
        };
        let ceiling = stats::median(&level.ms).unwrap_or(f64::NAN);
        let samples = t.samples.as_ref();
        let gpu = samples.and_then(|s| stats::median(&s.gpu_ms)).or(t.gpu_ms);
        let frame = samples.and_then(|s| stats::median(&s.frame_ms));
        let cell = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
        let ratio =
            |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{:.2}×", v / ceiling));
        s += &format!(
            "| {} | {} | {} | {ceiling:.3} | {} | {} |\n",
            c.name,
            cell(gpu),
            cell(frame),
            ratio(gpu),
            ratio(frame)
        );
        rows += 1;
    }
    if rows == 0 {
        return String::new();
    }
    s
}

/// Triangles a case draws: its mesh's, times a grid fixture's instances.
fn suite_triangles(
    case: &crate::gate::suite::Case,
    inputs: &crate::gate::inputs::Inputs,
) -> Result<u64, crate::measure::error::MeasureError> {
    let spec = crate::gate::runner::render_config::SceneSpec::of(case);
    let scene = spec.load(inputs)?;
    let instances = match &case.fixture.source {
        crate::gate::suite::FixtureSource::Grid(g) => g.instances(),
        _ => 1,
    };
    Ok(scene.triangle_count() as u64 * instances)
}

pub fn table(triangles: u64, width: u32, height: u32, levels: &[Level]) -> String {
    let mut s = format!(
        "\n## The raster ceiling: {triangles} triangles in one draw at {width}x{height}\n\n| MSAA | ms (median) | p95 ms | million triangles / s | timed by |\n|---:|---:|---:|---:|---|\n"
    );
    for l in levels {
        let med = stats::median(&l.ms).unwrap_or(f64::NAN);
        let p95 = stats::p95(&l.ms).unwrap_or(f64::NAN);
        s += &format!(
            "| {} | {med:.3} | {p95:.3} | {:.0} | {} |\n",
            l.msaa,
            triangles as f64 / med / 1e3,
            if l.gpu_timed {
                "GPU timestamps"
            } else {
                "frame wall time"
            }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_has_the_asked_triangles_and_shares_its_vertices() {
        for (t, w, h) in [(4_000_000u64, 1920, 1080), (180_000, 512, 512), (2, 64, 48)] {
            let s = grid_scene(t, w, h);
            let got = s.triangle_count() as u64;
            assert!(
                got.abs_diff(t) as f64 <= 0.01 * t as f64 + 2.0,
                "{t} asked, {got} built"
            );
            let g = &s.groups[0];
            // Shared vertices: about half as many vertices as triangles.
            assert!(g.vertices.len() as u64 <= got / 2 + 2 * (got as f64).sqrt() as u64 + 4);
            assert!(g.indices.iter().all(|&i| (i as usize) < g.vertices.len()));
        }
    }

    #[test]
    fn the_table_gives_throughput() {
        let levels = [Level {
            msaa: 4,
            ms: vec![20.0, 19.0, 21.0],
            gpu_timed: true,
        }];
        insta::assert_snapshot!(table(4_000_000, 1920, 1080, &levels));
    }
}
