//! Helpers shared by the renderer's integration tests: the renderer with
//! validation, fixture paths, a CPU model of which triangle covers which
//! pixel, and picture comparisons that explain themselves.

#![allow(dead_code)] // each test binary uses a different subset

use glam::{Vec2, Vec4};
use image::RgbaImage;
use std::path::PathBuf;
use vkgate_renderer::scene::{Aabb, DrawGroup, Material, SamplerDesc, Scene, Texture, Vertex};
use vkgate_renderer::{Camera, DeviceChoice, Renderer, Validation};

/// A fixture path, relative to `fixtures/`.
pub fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures")).join(rel)
}

pub fn load_scene(rel: &str) -> Scene {
    let path = fixture(rel);
    Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The default device with validation (synchronisation included), which the
/// tests insist on: a gate that silently ran without the layers would pass
/// every "no validation errors" check.
pub fn renderer() -> Renderer {
    let r = Renderer::new(&DeviceChoice::Default, Validation::OnWithSync)
        .unwrap_or_else(|e| panic!("no Vulkan device: {e}"));
    assert!(
        r.validation().is_some(),
        "tests need the validation layers installed"
    );
    r
}

/// Fails the test if the validation layers reported anything since the last
/// call.
pub fn assert_no_validation_errors(r: &Renderer, what: &str) {
    let errors = r.take_validation_errors();
    assert!(
        errors.is_empty(),
        "{what}: {} validation error(s):\n{}",
        errors.len(),
        errors.join("\n")
    );
}

/// Largest per-channel difference of two pixels.
pub fn channel_diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> u8 {
    a.0.iter()
        .zip(b.0)
        .map(|(x, y)| x.abs_diff(y))
        .max()
        .unwrap_or(0)
}

/// Pixels (of those selected) whose largest channel difference exceeds a
/// tolerance, with a few examples for the failure message.
#[derive(Debug, Default)]
pub struct Diff {
    /// Pixels selected.
    pub selected: usize,
    /// Selected pixels that differ by more than the tolerance.
    pub count: usize,
    /// Largest channel difference over the selected pixels.
    pub max: u8,
    /// Up to eight examples: (x, y, a, b).
    pub examples: Vec<(u32, u32, [u8; 4], [u8; 4])>,
}

impl std::fmt::Display for Diff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} selected pixels differ (largest channel difference {})",
            self.count, self.selected, self.max
        )?;
        for (x, y, a, b) in &self.examples {
            write!(f, "\n  ({x}, {y}): {a:?} vs {b:?}")?;
        }
        Ok(())
    }
}

/// Compares `a` and `b` on the pixels `select` accepts, counting those whose
/// largest channel difference exceeds `tol`.
pub fn diff(a: &RgbaImage, b: &RgbaImage, tol: u8, select: impl Fn(u32, u32) -> bool) -> Diff {
    assert_eq!(a.dimensions(), b.dimensions(), "picture sizes differ");
    let mut d = Diff::default();
    for (x, y, pa) in a.enumerate_pixels() {
        if !select(x, y) {
            continue;
        }
        d.selected += 1;
        let pb = b.get_pixel(x, y);
        let c = channel_diff(pa, pb);
        d.max = d.max.max(c);
        if c > tol {
            d.count += 1;
            if d.examples.len() < 8 {
                d.examples.push((x, y, pa.0, pb.0));
            }
        }
    }
    d
}

/// Which triangle a CPU model of the rasteriser puts at a pixel centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub group: usize,
    /// Triangle index within the group.
    pub triangle: usize,
    /// Perspective-correct texture coordinate at the pixel centre.
    pub uv: [f32; 2],
    pub depth: f32,
}

/// A CPU model of the picture's geometry: the nearest triangle at each pixel
/// centre, and the pixels near any projected triangle edge (where coverage,
/// and so MSAA, filtering across faces and the last bit of rasterisation
/// rules, decide the colour and no exact prediction is attempted).
pub struct Coverage {
    pub width: u32,
    pub height: u32,
    pub hits: Vec<Option<Hit>>,
    pub near_edge: Vec<bool>,
}

impl Coverage {
    pub fn hit(&self, x: u32, y: u32) -> Option<Hit> {
        self.hits[(y * self.width + x) as usize]
    }
    pub fn near_edge(&self, x: u32, y: u32) -> bool {
        self.near_edge[(y * self.width + x) as usize]
    }
}

/// Rasterises `scene` on the CPU with the renderer's own view-projection
/// (`Camera::view_projection`), marking pixels whose centre lies within
/// `edge_px` pixels of any projected triangle edge. Triangles with a vertex
/// behind the eye are not modelled (the fixtures' framed cameras have none).
pub fn coverage(scene: &Scene, camera: Camera, width: u32, height: u32, edge_px: f32) -> Coverage {
    let vp = camera.view_projection(&scene.bounds, width, height);
    let (w, h) = (width as f32, height as f32);
    let n = (width * height) as usize;
    let mut cov = Coverage {
        width,
        height,
        hits: vec![None; n],
        near_edge: vec![false; n],
    };
    for (gi, g) in scene.groups.iter().enumerate() {
        for (ti, tri) in g.indices.chunks_exact(3).enumerate() {
            let vs = [0, 1, 2].map(|k| g.vertices[tri[k] as usize]);
            let clip = vs.map(|v| vp * Vec4::new(v.pos[0], v.pos[1], v.pos[2], 1.0));
            assert!(
                clip.iter().all(|c| c.w > 1e-6),
                "triangle {ti} of group {gi} crosses the eye plane; not modelled"
            );
            // Viewport transform: NDC (-1, -1) is the top-left corner.
            let s =
                clip.map(|c| Vec2::new((c.x / c.w + 1.0) * 0.5 * w, (c.y / c.w + 1.0) * 0.5 * h));
            let z = clip.map(|c| c.z / c.w);
            for k in 0..3 {
                mark_segment(&mut cov, s[k], s[(k + 1) % 3], edge_px);
            }
            let area = cross(s[1] - s[0], s[2] - s[0]);
            if area.abs() < 1e-12 {
                continue;
            }
            let lo = s[0].min(s[1]).min(s[2]);
            let hi = s[0].max(s[1]).max(s[2]);
            let x0 = (lo.x.floor().max(0.0)) as u32;
            let y0 = (lo.y.floor().max(0.0)) as u32;
            let x1 = (hi.x.ceil().min(w - 1.0)).max(0.0) as u32;
            let y1 = (hi.y.ceil().min(h - 1.0)).max(0.0) as u32;
            for py in y0..=y1 {
                for px in x0..=x1 {
                    let p = Vec2::new(px as f32 + 0.5, py as f32 + 0.5);
                    // Screen-space barycentrics.
                    let b0 = cross(s[2] - s[1], p - s[1]) / area;
                    let b1 = cross(s[0] - s[2], p - s[2]) / area;
                    let b2 = 1.0 - b0 - b1;
                    if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                        continue;
                    }
                    let depth = b0 * z[0] + b1 * z[1] + b2 * z[2];
                    if !(0.0..=1.0).contains(&depth) {
                        continue;
                    }
                    let i = (py * width + px) as usize;
                    if cov.hits[i].is_some_and(|hit| hit.depth <= depth) {
                        continue;
                    }
                    // Perspective-correct attributes: weights b_k / w_k.
                    let q = [b0 / clip[0].w, b1 / clip[1].w, b2 / clip[2].w];
                    let sum = q[0] + q[1] + q[2];
                    let uv = [0, 1].map(|c| {
                        (q[0] * vs[0].uv[c] + q[1] * vs[1].uv[c] + q[2] * vs[2].uv[c]) / sum
                    });
                    cov.hits[i] = Some(Hit {
                        group: gi,
                        triangle: ti,
                        uv,
                        depth,
                    });
                }
            }
        }
    }
    cov
}

fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

fn mark_segment(cov: &mut Coverage, a: Vec2, b: Vec2, r: f32) {
    let lo = a.min(b) - Vec2::splat(r + 1.0);
    let hi = a.max(b) + Vec2::splat(r + 1.0);
    let (w, h) = (cov.width as f32, cov.height as f32);
    let x0 = lo.x.max(0.0).floor() as u32;
    let y0 = lo.y.max(0.0).floor() as u32;
    let x1 = hi.x.min(w - 1.0).max(0.0) as u32;
    let y1 = hi.y.min(h - 1.0).max(0.0) as u32;
    let ab = b - a;
    let len2 = ab.length_squared().max(1e-12);
    for py in y0..=y1 {
        for px in x0..=x1 {
            let p = Vec2::new(px as f32 + 0.5, py as f32 + 0.5);
            let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
            if (a + ab * t - p).length() <= r {
                cov.near_edge[(py * cov.width + px) as usize] = true;
            }
        }
    }
}

/// Pixels within one pixel (8-neighbourhood) of a change between `mask`
/// values: the band either side of a silhouette.
pub fn boundary_band(width: u32, height: u32, mask: &[bool]) -> Vec<bool> {
    let at = |x: i64, y: i64| -> Option<bool> {
        (x >= 0 && y >= 0 && x < width as i64 && y < height as i64)
            .then(|| mask[(y * width as i64 + x) as usize])
    };
    let mut band = vec![false; mask.len()];
    for y in 0..height as i64 {
        for x in 0..width as i64 {
            let me = mask[(y * width as i64 + x) as usize];
            let edge = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .any(|(dx, dy)| at(x + dx, y + dy).is_some_and(|v| v != me));
            band[(y * width as i64 + x) as usize] = edge;
        }
    }
    band
}

/// Two overlapping textured triangles with a checker texture: edges for MSAA,
/// overlap for the depth test, texels for the sampler.
pub fn checker_scene() -> Scene {
    let n = 16u32;
    let mut texels = vec![];
    for y in 0..n {
        for x in 0..n {
            let on = (x + y) % 2 == 0;
            texels.extend_from_slice(&if on {
                [230, 200, 40, 255]
            } else {
                [30, 90, 200, 255]
            });
        }
    }
    let mips = vec![texels];
    let v = |x: f32, y: f32, z: f32, u: f32, w: f32| Vertex {
        pos: [x, y, z],
        uv: [u, w],
    };
    Scene {
        source: "checker".into(),
        assets: vec![],
        groups: vec![DrawGroup {
            material: 0,
            vertices: vec![
                v(-1.0, -1.0, 0.0, 0.0, 1.0),
                v(1.0, -0.8, 0.0, 1.0, 1.0),
                v(0.0, 1.0, 0.0, 0.5, 0.0),
                v(-0.9, 0.7, 0.3, 0.0, 0.0),
                v(0.9, 0.6, -0.3, 1.0, 0.0),
                v(0.1, -0.9, 0.1, 0.5, 1.0),
            ],
            indices: vec![0, 1, 2, 3, 4, 5],
        }],
        materials: vec![Material {
            name: "checker".into(),
            texture: 0,
            sampler: SamplerDesc::DEFAULT,
            untextured: false,
        }],
        textures: vec![Texture {
            name: "checker".into(),
            width: n,
            height: n,
            mips,
        }],
        bounds: Aabb {
            min: [-1.0, -1.0, -0.3],
            max: [1.0, 1.0, 0.3],
        },
    }
}
