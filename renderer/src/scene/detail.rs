//! Detail as a knob (`--detail full|auto|RATIO`): a mesh simplified to a
//! triangle budget with meshoptimizer, so that a scene is drawn with no
//! more triangles than its picture can show.
//!
//! `auto` is at most about one triangle per covered sample: the samples of
//! the part of the picture the mesh's bounding box covers (an upper bound
//! of its real coverage) at the target size and MSAA level.

use super::{DrawGroup, Scene, Vertex};
use crate::camera::Camera;
use crate::sample_count::SampleCount;
use glam::Vec4Swizzles;

/// How much of a mesh is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Detail {
    /// Every triangle of the file (suites' default).
    #[default]
    Full,
    /// At most about one triangle per covered sample.
    Auto,
    /// This fraction of the triangles, in (0, 1].
    Ratio(f64),
}

impl std::str::FromStr for Detail {
    type Err = String;
    fn from_str(s: &str) -> Result<Detail, String> {
        match s {
            "full" => Ok(Detail::Full),
            "auto" => Ok(Detail::Auto),
            r => match r.parse::<f64>() {
                Ok(v) if v > 0.0 && v <= 1.0 => Ok(Detail::Ratio(v)),
                _ => Err(format!(
                    "detail {s:?}: expected full, auto or a fraction of the triangles in (0, 1]"
                )),
            },
        }
    }
}

impl std::fmt::Display for Detail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Detail::Full => f.write_str("full"),
            Detail::Auto => f.write_str("auto"),
            Detail::Ratio(r) => write!(f, "{r}"),
        }
    }
}

/// The share of a `width`×`height` picture that `scene`'s bounding box
/// covers through `camera` (its projected corners' rectangle, clipped to
/// the screen; the whole screen if a corner is behind the eye).
pub fn covered_fraction(scene: &Scene, camera: &Camera, width: u32, height: u32) -> f64 {
    let vp = camera.view_projection(&scene.bounds, width, height);
    let (lo, hi) = (scene.bounds.min, scene.bounds.max);
    let (mut min, mut max) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for i in 0..8 {
        let corner = glam::Vec4::new(
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
            1.0,
        );
        let clip = vp * corner;
        if clip.w <= 1e-6 {
            return 1.0;
        }
        let ndc = clip.xy() / clip.w;
        for a in 0..2 {
            min[a] = min[a].min(ndc[a].clamp(-1.0, 1.0));
            max[a] = max[a].max(ndc[a].clamp(-1.0, 1.0));
        }
    }
    f64::from((max[0] - min[0]) * (max[1] - min[1]) / 4.0).clamp(0.0, 1.0)
}

/// The samples of a `width`×`height` picture at `samples` per pixel that
/// `scene`'s bounding box covers through `camera`: what `auto` budgets.
pub fn covered_samples(
    scene: &Scene,
    camera: &Camera,
    width: u32,
    height: u32,
    samples: SampleCount,
) -> f64 {
    covered_fraction(scene, camera, width, height)
        * f64::from(width)
        * f64::from(height)
        * f64::from(samples.get())
}

/// The triangle budget `detail` gives a mesh of `triangles` triangles
/// covering `covered_samples` samples; `None` is every triangle.
pub fn budget(detail: Detail, triangles: usize, covered_samples: f64) -> Option<usize> {
    let target = match detail {
        Detail::Full => return None,
        Detail::Auto => covered_samples.max(1.0) as usize,
        Detail::Ratio(r) => (triangles as f64 * r).ceil() as usize,
    };
    (target < triangles).then_some(target.max(1))
}

/// A simplified scene and what simplifying cost.
pub struct Simplified {
    pub scene: Scene,
    /// meshoptimizer's error, relative to the mesh's extent (the largest
    /// over the groups).
    pub error: f32,
}

struct Position<'a>(&'a Vertex);

impl meshopt::DecodePosition for Position<'_> {
    fn decode_position(&self) -> [f32; 3] {
        self.0.pos
    }
}

/// `scene` with about `target` triangles, each draw group keeping its
/// share; vertices no triangle uses any more are dropped. Materials,
/// textures and bounds stay as they are.
pub fn simplify(mut scene: Scene, target: usize) -> Simplified {
    let total = scene.triangle_count().max(1);
    let mut error = 0.0f32;
    let groups = std::mem::take(&mut scene.groups)
        .into_iter()
        .map(|g| {
            let tris = g.indices.len() / 3;
            let keep = ((tris as f64 * target as f64 / total as f64).ceil() as usize).max(1);
            if keep >= tris {
                return g;
            }
            let positions: Vec<Position> = g.vertices.iter().map(Position).collect();
            let mut e = 0.0f32;
            let indices = meshopt::simplify_decoder(
                &g.indices,
                &positions,
                keep * 3,
                1.0, // relative error: no bound, the budget decides
                meshopt::SimplifyOptions::empty(),
                Some(&mut e),
            );
            error = error.max(e);
            compact(g.material, &g.vertices, &indices)
        })
        .collect();
    scene.groups = groups;
    Simplified { scene, error }
}

/// The group of `indices` over only the vertices they use, in first-use
/// order.
fn compact(material: usize, vertices: &[Vertex], indices: &[u32]) -> DrawGroup {
    let mut remap = vec![u32::MAX; vertices.len()];
    let mut out = DrawGroup {
        material,
        ..DrawGroup::default()
    };
    for &i in indices {
        let slot = &mut remap[i as usize];
        if *slot == u32::MAX {
            *slot = out.vertices.len() as u32;
            out.vertices.push(vertices[i as usize]);
        }
        out.indices.push(*slot);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Aabb, Scene};

    /// A flat-ish height field of n×n cells.
    fn grid(n: u32) -> Scene {
        let mut vertices = vec![];
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                vertices.push(Vertex {
                    pos: [x, y, 0.05 * (x * 7.0).sin() * (y * 5.0).cos()],
                    uv: [x, y],
                });
            }
        }
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let mut indices = vec![];
        for j in 0..n {
            for i in 0..n {
                indices.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                indices.extend([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        Scene {
            source: "grid".into(),
            assets: vec![],
            groups: vec![DrawGroup {
                material: 0,
                vertices,
                indices,
            }],
            materials: vec![],
            textures: vec![],
            bounds: Aabb {
                min: [0.0, 0.0, -0.05],
                max: [1.0, 1.0, 0.05],
            },
        }
    }

    #[test]
    fn detail_parses_and_refuses_nonsense() {
        assert_eq!("full".parse(), Ok(Detail::Full));
        assert_eq!("auto".parse(), Ok(Detail::Auto));
        assert_eq!("0.25".parse(), Ok(Detail::Ratio(0.25)));
        for bad in ["0", "1.5", "-0.1", "half", "NaN", ""] {
            assert!(bad.parse::<Detail>().is_err(), "{bad}");
        }
    }

    #[test]
    fn budgets() {
        assert_eq!(budget(Detail::Full, 100, 10.0), None);
        assert_eq!(budget(Detail::Ratio(0.25), 100, 0.0), Some(25));
        assert_eq!(budget(Detail::Ratio(1.0), 100, 0.0), None);
        assert_eq!(
            budget(Detail::Auto, 8_000_000, 2_073_600.0),
            Some(2_073_600)
        );
        assert_eq!(budget(Detail::Auto, 1000, 2_073_600.0), None);
    }

    #[test]
    fn simplifying_meets_the_budget_and_keeps_valid_indices() {
        let scene = grid(64); // 8192 triangles
        for target in [4096, 1000, 100] {
            let s = simplify(scene.clone(), target);
            let got = s.scene.triangle_count();
            assert!(got <= target && got * 2 >= target, "{target}: {got}");
            let g = &s.scene.groups[0];
            assert!(g.indices.iter().all(|&i| (i as usize) < g.vertices.len()));
            assert!(g.vertices.len() < scene.groups[0].vertices.len());
            assert!(s.error > 0.0 && s.error < 0.1, "{}", s.error);
        }
    }
}
