//! Scene loading, apart from Vulkan so that it can be tested without a device.
//!
//! A [`Scene`] is what the renderer needs of a mesh file and nothing more:
//! positions and UVs (lighting is baked into the textures), one base-colour
//! texture per material with its sampler, and the triangles grouped by
//! material. Node transforms are baked into the positions at load time.

pub mod confine;
pub mod detail;
mod error;
mod gltf_loader;
mod gltf_refs;
mod mip;
mod obj_loader;
mod obj_parse;
pub use obj_loader::TOBJ_OPTIONS;
/// Bumped whenever a loader may build a different [`Scene`] from the same
/// files (part of the mesh cache's key). 2: vkgate's own OBJ parser; 3: a
/// material's MTL folder by its index, not its name.
pub const LOADER_REVISION: u32 = 3;
mod texture;

mod panic_guard;

pub use error::{SceneError, SceneErrorKind};
pub use mip::{build_mip_chain, mip_level_count};
pub use texture::{decode_texture, load_texture_file, max_mesh_bytes, TextureError, TextureLimits};

use std::path::{Path, PathBuf};

/// One vertex as the vertex shader reads it: position and texture coordinate.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub uv: [f32; 2],
}

/// Texture filter, as glTF and Vulkan name them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Filter {
    Nearest,
    Linear,
}

/// How mip levels are chosen; `None` samples level 0 only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MipmapMode {
    None,
    Nearest,
    Linear,
}

/// Texture wrap mode, as glTF and Vulkan name them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// A sampler as the file asks for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct SamplerDesc {
    pub mag: Filter,
    pub min: Filter,
    pub mipmap: MipmapMode,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl SamplerDesc {
    /// The stated default for OBJ files (which name no sampler) and for glTF
    /// textures without one: linear, mipmapped, repeat.
    pub const DEFAULT: SamplerDesc = SamplerDesc {
        mag: Filter::Linear,
        min: Filter::Linear,
        mipmap: MipmapMode::Linear,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
    };
}

/// An RGBA8 texture in sRGB encoding with its full mip chain, built on the
/// CPU so that every device samples the same texels.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Where it came from (file path, or `<file>#image<N>` for embedded images).
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Level 0 first; each level is `max(1, w >> l) * max(1, h >> l) * 4` bytes.
    pub mips: Vec<Vec<u8>>,
}

/// A material: one base-colour texture and its sampler.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Index into [`Scene::textures`].
    pub texture: usize,
    pub sampler: SamplerDesc,
    /// No texture in the file: a solid colour, drawn with a headlight so
    /// that its faces show (textured meshes keep their baked lighting).
    pub untextured: bool,
}

/// The triangles of one material.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DrawGroup {
    /// Index into [`Scene::materials`].
    pub material: usize,
    pub vertices: Vec<Vertex>,
    /// Triangle list; every index is `< vertices.len()`.
    pub indices: Vec<u32>,
}

/// Axis-aligned bounds of a scene's positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// A loaded mesh file.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub source: PathBuf,
    pub groups: Vec<DrawGroup>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub bounds: Aabb,
    /// Every file the load read besides the mesh itself (material
    /// libraries, glTF buffers and images), absolute with symbolic links
    /// resolved, sorted: what a cached copy of this scene serves, which
    /// the mesh cache checks against the current load's confinement.
    pub assets: Vec<PathBuf>,
}

/// What a load may read: one value from the command line down to the
/// loaders (no setting of the process), so that two loads in one process
/// can differ and a test states what it loads under.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// Limits on decoding each texture.
    pub textures: TextureLimits,
    /// The largest mesh file read, in bytes (`--max-mesh-bytes`); `None`:
    /// a quarter of this machine's memory ([`max_mesh_bytes`]).
    pub max_mesh_bytes: Option<u64>,
    /// Where the mesh's assets may lie (`--allow-outside-paths`).
    pub confinement: confine::Confinement,
}

impl Scene {
    /// Loads an OBJ (+MTL), glTF or GLB file, chosen by extension.
    ///
    /// Per format (details in the loader modules): OBJ faces are fan
    /// triangulated, V is flipped (`v' = 1 - v`), one group per material
    /// used, sampler [`SamplerDesc::DEFAULT`]; glTF takes the default scene
    /// with node transforms baked in, UVs as stored, samplers as the file
    /// says. Every format is then checked the same way: indices in range,
    /// positions and UVs finite, at least one triangle.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// As [`Scene::load`], with the limits and the confinement `opts` gives.
    ///
    /// Never panics on bad input: the loaders check what they read, and as a
    /// last resort a panic inside a parser (the gltf crate indexes without
    /// checking in places) is caught and returned as
    /// [`SceneErrorKind::Panicked`], with the default panic message
    /// suppressed for this thread. (With `panic = "abort"` nothing can be
    /// caught; vkgate does not build that way.)
    pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let (parser, load): (&'static str, fn(&Path, &LoadOptions) -> _) = match ext.as_deref() {
            Some("obj") => ("obj", obj_loader::load),
            Some("gltf") | Some("glb") => ("gltf", gltf_loader::load),
            _ => return Err(SceneError::new(path, SceneErrorKind::UnknownFormat)),
        };
        panic_guard::contain(|| load(path, opts)).unwrap_or_else(
            |panic_guard::Panicked(message)| {
                Err(SceneError::new(
                    path,
                    SceneErrorKind::Panicked { parser, message },
                ))
            },
        )
    }

    pub fn triangle_count(&self) -> usize {
        self.groups.iter().map(|g| g.indices.len() / 3).sum()
    }

    /// Checks what a loader produced and computes the bounds: every index in
    /// range, every position and UV finite, every material and texture
    /// reference valid, at least one triangle. Empty groups are dropped.
    /// Shared by all formats so that they reject the same things.
    pub(crate) fn validated(
        source: &Path,
        mut groups: Vec<DrawGroup>,
        materials: Vec<Material>,
        textures: Vec<Texture>,
    ) -> Result<Scene, SceneError> {
        groups.retain(|g| !g.indices.is_empty());
        if groups.is_empty() {
            return Err(SceneError::new(source, SceneErrorKind::NoTriangles));
        }
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for g in &groups {
            if g.indices.len() % 3 != 0 {
                return Err(SceneError::invalid(
                    source,
                    "index count is not a multiple of 3",
                ));
            }
            if let Some(&i) = g.indices.iter().find(|&&i| i as usize >= g.vertices.len()) {
                return Err(SceneError::invalid(
                    source,
                    format!(
                        "vertex index {i} out of range ({} vertices)",
                        g.vertices.len()
                    ),
                ));
            }
            for (n, v) in g.vertices.iter().enumerate() {
                if !v.pos.iter().all(|c| c.is_finite()) {
                    return Err(SceneError::invalid(
                        source,
                        format!("vertex {n} has a non-finite position {:?}", v.pos),
                    ));
                }
                if !v.uv.iter().all(|c| c.is_finite()) {
                    return Err(SceneError::invalid(
                        source,
                        format!("vertex {n} has a non-finite texture coordinate {:?}", v.uv),
                    ));
                }
            }
            // Bounds of the vertices that triangles use, not of stray ones.
            for &i in &g.indices {
                let p = g.vertices[i as usize].pos;
                for c in 0..3 {
                    min[c] = min[c].min(p[c]);
                    max[c] = max[c].max(p[c]);
                }
            }
            let m = materials.get(g.material).ok_or_else(|| {
                SceneError::invalid(source, format!("material {} does not exist", g.material))
            })?;
            let t = textures.get(m.texture).ok_or_else(|| {
                SceneError::invalid(source, format!("texture {} does not exist", m.texture))
            })?;
            let expected = mip_level_count(t.width, t.height) as usize;
            if t.mips.len() != expected {
                return Err(SceneError::invalid(
                    source,
                    format!("texture {} has an incomplete mip chain", t.name),
                ));
            }
        }
        Ok(Scene {
            source: source.to_path_buf(),
            groups,
            materials,
            textures,
            bounds: Aabb { min, max },
            assets: vec![],
        })
    }
}
