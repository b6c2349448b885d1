//! The one translation of a suite case into what the renderer is asked to
//! do: which scene (file and draw split), which configuration (the
//! injected fault of a fault fixture among its faults). `vkgate run`'s workers, `vkgate render CASE` and `accuracy`
//! all go through here, so that rendering a case by hand
//! draws the run's picture bit for bit.

use crate::gate::error::GateError;
use crate::gate::suite::{Camera as SuiteCamera, Case, FaultKind, FixtureSource, Grid};
use std::path::PathBuf;
use std::time::Duration;
use vkgate_renderer::scene::{Aabb, DrawGroup, Material, SamplerDesc, Scene, Texture, Vertex};
use vkgate_renderer::{Camera, Fault, RenderConfig, SampleCount};

/// How a case's scene is loaded and cut into draws. Cases with equal specs
/// share one upload.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SceneSpec {
    /// The mesh file; `None` is the built-in triangle of mesh-less faults.
    pub mesh: Option<PathBuf>,
    /// A grid fixture's fixed draw count per instance; `None` cuts the mesh
    /// into chunks of [`vkgate_renderer::chunk::CHUNK_TRIANGLES`].
    pub draws_per_instance: Option<u32>,
    /// The fixture's `detail`, with what `auto`'s budget depends on.
    pub detail: SpecDetail,
}

/// A fixture's detail as a scene's key: `auto` depends on the picture (its
/// size, sample count and view), a ratio only on itself.
#[derive(Clone, Debug)]
pub enum SpecDetail {
    Full,
    Ratio(f64),
    Auto {
        width: u32,
        height: u32,
        msaa: SampleCount,
        view: std::sync::Arc<crate::gate::suite::View>,
    },
}

impl SpecDetail {
    /// What is compared and hashed: a ratio by its bits, a view by identity
    /// (the cases of one suite share their fixture's views).
    fn key(&self) -> (u8, u64, u32, u32, usize) {
        match self {
            SpecDetail::Full => (0, 0, 0, 0, 0),
            SpecDetail::Ratio(r) => (1, r.to_bits(), 0, 0, 0),
            SpecDetail::Auto {
                width,
                height,
                msaa,
                view,
            } => (
                2,
                u64::from(msaa.get()),
                *width,
                *height,
                std::sync::Arc::as_ptr(view) as usize,
            ),
        }
    }
}

impl PartialEq for SpecDetail {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl Eq for SpecDetail {}

impl std::hash::Hash for SpecDetail {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.key().hash(state);
    }
}

impl SceneSpec {
    pub fn of(case: &Case) -> SceneSpec {
        use vkgate_renderer::scene::detail::Detail;
        let detail = match case.fixture.detail {
            Detail::Full => SpecDetail::Full,
            Detail::Ratio(r) => SpecDetail::Ratio(r),
            Detail::Auto => SpecDetail::Auto {
                width: case.width,
                height: case.height,
                msaa: sample_count(case),
                view: case.view.clone(),
            },
        };
        match &case.fixture.source {
            FixtureSource::Mesh(p) => SceneSpec {
                mesh: Some(p.clone()),
                draws_per_instance: None,
                detail,
            },
            FixtureSource::Grid(g) => SceneSpec {
                mesh: Some(g.mesh.clone()),
                draws_per_instance: Some(g.draws_per_instance.max(1)),
                detail: SpecDetail::Full,
            },
            FixtureSource::Fault { mesh, .. } => SceneSpec {
                mesh: mesh.clone(),
                draws_per_instance: None,
                detail: SpecDetail::Full,
            },
        }
    }

    /// Loads the scene (no device involved), simplified to its detail.
    pub fn load(&self, inputs: &crate::gate::inputs::Inputs) -> Result<Scene, GateError> {
        use vkgate_renderer::scene::detail::{self, Detail};
        let scene = match &self.mesh {
            None => return Ok(builtin_scene()),
            Some(p) => inputs.load_scene(p).map(|(scene, _)| scene)?,
        };
        let triangles = scene.triangle_count();
        let budget = match &self.detail {
            SpecDetail::Full => None,
            SpecDetail::Ratio(r) => detail::budget(Detail::Ratio(*r), triangles, 0.0),
            SpecDetail::Auto {
                width,
                height,
                msaa,
                view,
            } => {
                let covered =
                    detail::covered_samples(&scene, &camera(&view.camera), *width, *height, *msaa);
                detail::budget(Detail::Auto, triangles, covered)
            }
        };
        Ok(match budget {
            Some(target) => detail::simplify(scene, target).scene,
            None => scene,
        })
    }

    /// Triangles per draw for `scene`.
    pub fn per_chunk(&self, scene: &Scene) -> usize {
        match self.draws_per_instance {
            Some(d) => scene.triangle_count().div_ceil(d as usize).max(1),
            None => vkgate_renderer::chunk::CHUNK_TRIANGLES,
        }
    }
}

/// Scenes uploaded to one renderer, once per [`SceneSpec`] (the commands
/// that drive a renderer directly: `envelope`, `calibrate`).
pub struct SceneCache {
    uploaded: std::collections::HashMap<SceneSpec, (vkgate_renderer::SceneId, Aabb)>,
    /// What the loads may read.
    inputs: crate::gate::inputs::Inputs,
}

impl SceneCache {
    pub fn new(inputs: &crate::gate::inputs::Inputs) -> SceneCache {
        SceneCache {
            uploaded: Default::default(),
            inputs: inputs.clone(),
        }
    }

    /// The scene of `spec` on `renderer`, loaded and uploaded the first time.
    pub fn upload(
        &mut self,
        renderer: &mut vkgate_renderer::Renderer,
        spec: &SceneSpec,
    ) -> Result<(vkgate_renderer::SceneId, Aabb), GateError> {
        if let Some(s) = self.uploaded.get(spec) {
            return Ok(*s);
        }
        let scene = spec.load(&self.inputs)?;
        let id = renderer.load_chunked(&scene, spec.per_chunk(&scene))?;
        self.uploaded.insert(spec.clone(), (id, scene.bounds));
        Ok((id, scene.bounds))
    }
}

/// The renderer configuration of `case`, given the bounds of its loaded
/// scene (a grid frames all its instances). `frames` timed frames, with a
/// warm-up frame when there are several; `frame_timeout` bounds the host's
/// wait for each frame.
pub fn render_config(
    case: &Case,
    scene_bounds: &Aabb,
    frames: u32,
    frame_timeout: Duration,
) -> RenderConfig {
    let mut cfg = RenderConfig::new(case.width, case.height);
    cfg.threads = case.threads as usize;
    cfg.samples = sample_count(case);
    cfg.pass = case.pass;
    cfg.camera = camera(&case.view.camera);
    if case.fixture.source.fault() == Some(FaultKind::WrongImage) {
        // A deliberately wrong picture: the camera turned by 30 degrees.
        if let Camera::Framed { yaw_deg, .. } = &mut cfg.camera {
            *yaw_deg += 30.0;
        }
    }
    if let FixtureSource::Grid(grid) = &case.fixture.source {
        cfg.instances = grid_instances(grid, scene_bounds);
        cfg.bounds = Some(grid_bounds(&cfg.instances, scene_bounds));
    }
    cfg.frames = frames.max(1);
    cfg.warmup = u32::from(cfg.frames > 1);
    cfg.frame_timeout = frame_timeout;
    cfg.faults.extend(injected_fault(case));
    cfg
}

/// The renderer's sample count of `case`. The suite model keeps the
/// manifest's number (names, file names and results spell it); it admits
/// only [`crate::gate::suite::MSAA_LEVELS`], each a [`SampleCount`] (a test below
/// holds the two lists together), so a case always has one.
pub fn sample_count(case: &Case) -> SampleCount {
    SampleCount::try_from(case.msaa).expect("the manifest admits only 1, 2, 4 and 8 samples")
}

/// The fault a fault fixture's case injects at the ash call boundary, so
/// that the frame's own submit and wait meet it (the scene's upload does
/// not: the fault is the render's).
pub fn injected_fault(case: &Case) -> Option<Fault> {
    match case.fixture.source.fault()? {
        FaultKind::Hang => Some(Fault::WaitForever),
        FaultKind::GpuHang => Some(Fault::GpuHang),
        FaultKind::DeviceLost => Some(Fault::DeviceLostOnSubmit),
        _ => None,
    }
}

pub(crate) fn camera(c: &SuiteCamera) -> Camera {
    match *c {
        SuiteCamera::Framed { yaw, pitch, fov } => Camera::Framed {
            yaw_deg: yaw,
            pitch_deg: pitch,
            fov_deg: fov,
        },
        SuiteCamera::LookAt {
            eye,
            target,
            up,
            fov,
        } => Camera::LookAt {
            eye: eye.into(),
            target: target.into(),
            up: up.into(),
            fov_deg: fov,
        },
    }
}

/// Model matrices of a grid fixture: rows × columns in the XZ plane around
/// the mesh's own position, `spacing` × its largest extent apart.
pub fn grid_instances(grid: &Grid, bounds: &Aabb) -> Vec<glam::Mat4> {
    let ext = (0..3)
        .map(|i| bounds.max[i] - bounds.min[i])
        .fold(0.0f32, f32::max)
        .max(1e-6);
    let step = ext * grid.spacing;
    let (cols, rows) = (grid.columns as f32, grid.rows as f32);
    let mut out = Vec::with_capacity(grid.instances() as usize);
    for r in 0..grid.rows {
        for c in 0..grid.columns {
            let x = (c as f32 - (cols - 1.0) * 0.5) * step;
            let z = (r as f32 - (rows - 1.0) * 0.5) * step;
            out.push(glam::Mat4::from_translation(glam::Vec3::new(x, 0.0, z)));
        }
    }
    out
}

/// The bounds of all instances (translations of the mesh's bounds).
fn grid_bounds(instances: &[glam::Mat4], mesh: &Aabb) -> Aabb {
    let mut out = *mesh;
    for m in instances {
        let t = m.w_axis;
        for i in 0..3 {
            out.min[i] = out.min[i].min(mesh.min[i] + t[i]);
            out.max[i] = out.max[i].max(mesh.max[i] + t[i]);
        }
    }
    out
}

/// A one-triangle scene for fault fixtures that name no mesh.
fn builtin_scene() -> Scene {
    let v = |x: f32, y: f32| Vertex {
        pos: [x, y, 0.0],
        uv: [x * 0.5 + 0.5, y * 0.5 + 0.5],
    };
    // Flat white on purpose: the runner's fault fixtures test the runner,
    // and their one picture must not depend on shading.
    let (materials, textures) = flat_white();
    Scene {
        source: PathBuf::from("<built-in triangle>"),
        assets: vec![],
        groups: vec![DrawGroup {
            material: 0,
            vertices: vec![v(-1.0, -1.0), v(1.0, -1.0), v(0.0, 1.0)],
            indices: vec![0, 1, 2],
        }],
        materials,
        textures,
        bounds: Aabb {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 0.0],
        },
    }
}

/// One textured material sampling a 1x1 white texture: flat white, and the
/// cheapest fragment work the mesh pipeline has (the built-in triangle,
/// the raster ceiling's grid).
pub fn flat_white() -> (Vec<Material>, Vec<Texture>) {
    let material = Material {
        name: "white".into(),
        texture: 0,
        sampler: SamplerDesc::DEFAULT,
        untextured: false,
    };
    let texture = Texture {
        name: "white".into(),
        width: 1,
        height: 1,
        mips: vec![vec![255; 4]],
    };
    (vec![material], vec![texture])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every count the manifest admits is one the renderer draws with, so
    /// that [`sample_count`] never fails on a loaded case.
    #[test]
    fn every_manifest_msaa_level_is_a_sample_count() {
        for m in crate::gate::suite::MSAA_LEVELS {
            assert_eq!(SampleCount::try_from(m).map(SampleCount::get), Ok(m));
        }
    }
}
