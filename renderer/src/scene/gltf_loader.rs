//! glTF 2.0 (.gltf with external or data-URI buffers) and GLB through the
//! `gltf` crate.
//!
//! What the renderer gets from a glTF file:
//! - the meshes of the default scene (else the first scene, else every root
//!   node), each node's full transform (matrix or TRS, composed down the
//!   hierarchy) baked into the positions; a mesh used by two nodes is drawn
//!   twice;
//! - triangle lists, strips and fans (as lists); points and lines are skipped
//!   without error, but a file with no triangle at all is an error;
//! - UVs as stored (glTF's top-left origin is Vulkan's) from the set the
//!   base-colour texture names (`texCoord`, normally TEXCOORD_0); zeros if
//!   the primitive has none;
//! - one [`Material`] per glTF material used (and a default white one for
//!   primitives without), with the base-colour texture and its sampler.
//!   `baseColorFactor` is honoured: without a texture it becomes a 1x1
//!   texture; with one, a factor other than [1,1,1,1] is multiplied into the
//!   texels (in linear light) before the mip chain is built. Other maps and
//!   KHR_texture_transform are ignored (the renderer is unlit);
//! - samplers mapped exactly (see [`sampler`]); unset fields take the values
//!   of [`SamplerDesc::DEFAULT`].
//!
//! Every reference is checked (see `gltf_refs`) before the crate's wrappers
//! are used, since they index without checking.

use super::confine::Confinement;
use super::gltf_refs::{check_document, element_size};
use super::texture::{
    apply_factor, decode_texture, read_mesh_file, read_regular_file, solid_texture,
};
use super::*;
use gltf::json::validation::Checked;
use gltf::mesh::Mode;
use gltf::texture::{MagFilter, MinFilter, WrappingMode};
use std::collections::HashMap;

/// Extensions that may be required because ignoring them is correct for an
/// unlit base-colour renderer.
const SUPPORTED_REQUIRED: &[&str] = &["KHR_materials_unlit"];

/// Bound on vertices after instancing: a small file can name one big mesh
/// from many nodes, and running out of memory aborts rather than unwinds.
const MAX_VERTICES: usize = 1 << 26;

pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let bytes = read_mesh_file(path, opts.max_mesh_bytes)?;
    if bytes.is_empty() {
        return Err(SceneError::invalid(path, "file is empty"));
    }
    // gltf 1.4's `Glb::from_slice` subtracts the 12-byte header from the
    // declared total length unchecked: an overflow panic in builds with
    // overflow checks (found by fuzzing). The crate sniffs GLB by its magic
    // whatever the extension, so this holds for .gltf too.
    if let Some(len) = bytes
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .map(|l| u32::from_le_bytes([l[0], l[1], l[2], l[3]]))
    {
        if len < 12 {
            return Err(SceneError::invalid(
                path,
                format!("glb header declares a total length of {len} bytes, less than the 12-byte header"),
            ));
        }
    }
    let parse_error = |e: gltf::Error| SceneError::invalid(path, format!("gltf parse error: {e}"));
    // Our reference checks run before the crate's validation, which itself
    // indexes unchecked (a dangling POSITION accessor panics inside it).
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(&bytes).map_err(parse_error)?;
    check_document(document.as_json()).map_err(|p| SceneError::invalid(path, p))?;
    let document = gltf::Document::from_json(document.into_json()).map_err(parse_error)?;
    let root = document.as_json();
    if let Some(ext) = root
        .extensions_required
        .iter()
        .find(|e| !SUPPORTED_REQUIRED.contains(&e.as_str()))
    {
        return Err(SceneError::invalid(
            path,
            format!("requires extension {ext}, which vkgate does not support"),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut assets = vec![];
    let buffers = load_buffers(path, dir, root, blob, opts.confinement, &mut assets)?;

    let mut b = Builder {
        path,
        dir,
        root,
        buffers: &buffers,
        limits: &opts.textures,
        confinement: opts.confinement,
        groups: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        total_vertices: 0,
        by_material: HashMap::new(),
        by_texture: HashMap::new(),
        assets,
    };
    let nodes: Vec<gltf::Node> = document.nodes().collect();
    for (node, world) in scene_nodes(path, &document, root)? {
        let Some(mesh) = nodes.get(node).and_then(|n| n.mesh()) else {
            continue;
        };
        for prim in mesh.primitives() {
            b.primitive(&prim, &world)?;
        }
    }
    let assets = super::confine::asset_list(b.assets.iter().map(PathBuf::as_path));
    let mut scene = Scene::validated(path, b.groups, b.materials, b.textures)?;
    scene.assets = assets;
    Ok(scene)
}

/// The nodes to draw with their world matrices, walked without recursion
/// (a hostile hierarchy could be deep) and refusing cycles.
fn scene_nodes(
    path: &Path,
    document: &gltf::Document,
    root: &gltf::json::Root,
) -> Result<Vec<(usize, glam::Mat4)>, SceneError> {
    let roots: Vec<usize> = match root.scene.map(|s| s.value()).or(if root.scenes.is_empty() {
        None
    } else {
        Some(0)
    }) {
        Some(s) => root.scenes[s].nodes.iter().map(|n| n.value()).collect(),
        None => {
            let mut is_child = vec![false; root.nodes.len()];
            for c in root.nodes.iter().flat_map(|n| n.children.iter().flatten()) {
                is_child[c.value()] = true;
            }
            (0..root.nodes.len()).filter(|&i| !is_child[i]).collect()
        }
    };
    let locals: Vec<glam::Mat4> = document
        .nodes()
        .map(|n| glam::Mat4::from_cols_array_2d(&n.transform().matrix()))
        .collect();
    let mut visited = vec![false; root.nodes.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, glam::Mat4)> = roots
        .iter()
        .rev()
        .map(|&r| (r, glam::Mat4::IDENTITY))
        .collect();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut visited[node], true) {
            return Err(SceneError::invalid(
                path,
                format!("node {node} is reached twice (the node hierarchy is not a tree)"),
            ));
        }
        let world = parent * locals[node];
        out.push((node, world));
        for c in root.nodes[node].children.iter().flatten().rev() {
            stack.push((c.value(), world));
        }
    }
    Ok(out)
}

/// Loads every buffer's bytes: the GLB BIN chunk, a data URI or a file.
fn load_buffers(
    path: &Path,
    dir: &Path,
    root: &gltf::json::Root,
    mut blob: Option<Vec<u8>>,
    confinement: Confinement,
    assets: &mut Vec<PathBuf>,
) -> Result<Vec<Vec<u8>>, SceneError> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let what = format!("buffer {i}");
        let data = match &buffer.uri {
            None => blob.take().ok_or_else(|| {
                SceneError::invalid(path, format!("{what} refers to a missing GLB BIN chunk"))
            })?,
            Some(uri) => read_uri(dir, uri, confinement, assets).map_err(|e| {
                SceneError::new(
                    path,
                    SceneErrorKind::Io {
                        what: format!("{what} ({})", short_uri(uri)),
                        error: e,
                    },
                )
            })?,
        };
        if (data.len() as u64) < buffer.byte_length.0 {
            return Err(SceneError::invalid(
                path,
                format!(
                    "{what} holds {} bytes, fewer than its declared byteLength {}",
                    data.len(),
                    buffer.byte_length.0
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// A URI as shown in messages (data URIs can be megabytes long).
fn short_uri(uri: &str) -> String {
    if uri.starts_with("data:") {
        "data uri".into()
    } else {
        uri.into()
    }
}

/// Reads a data URI (base64 only) or a relative/`file:` path, adding a
/// file read to `assets`.
fn read_uri(
    dir: &Path,
    uri: &str,
    confinement: Confinement,
    assets: &mut Vec<PathBuf>,
) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or("only base64 data uris are supported")?;
        return base64_decode(data);
    }
    let rel = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    if rel.contains(':') && !uri.starts_with("file:") {
        return Err(format!("unsupported uri scheme in '{uri}'"));
    }
    if uri.starts_with("file:") && !confinement.allows_outside() {
        return Err(format!(
            "`{uri}`: file: URIs are refused: a mesh may read only files in its own folder ({}); --allow-outside-paths lifts this",
            super::confine::canonical_folder(dir).display()
        ));
    }
    let file = confinement
        .resolve(dir, dir, &percent_decode(rel)?)
        .map_err(|e| e.to_string())?;
    let bytes = read_regular_file(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    assets.push(file);
    Ok(bytes)
}

fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape in '{s}'"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("uri '{s}' is not utf-8 once decoded"))
}

/// Standard base64 (padding optional), as glTF data URIs use.
fn base64_decode(s: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes().take_while(|&c| c != b'=') {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return Err("invalid base64 in data uri".into()),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

/// Maps a glTF sampler exactly; unset fields are [`SamplerDesc::DEFAULT`]'s.
pub(crate) fn sampler(s: &gltf::texture::Sampler) -> SamplerDesc {
    let d = SamplerDesc::DEFAULT;
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        Some(MagFilter::Linear) => Filter::Linear,
        None => d.mag,
    };
    let (min, mipmap) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, MipmapMode::None),
        Some(MinFilter::Linear) => (Filter::Linear, MipmapMode::None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, MipmapMode::Nearest),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, MipmapMode::Nearest),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, MipmapMode::Linear),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, MipmapMode::Linear),
        None => (d.min, d.mipmap),
    };
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    // The crate reports an unset wrap mode as REPEAT, which is also DEFAULT's.
    SamplerDesc {
        mag,
        min,
        mipmap,
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
    }
}

struct Builder<'a> {
    path: &'a Path,
    dir: &'a Path,
    root: &'a gltf::json::Root,
    buffers: &'a [Vec<u8>],
    limits: &'a TextureLimits,
    /// Where image files may lie.
    confinement: Confinement,
    groups: Vec<DrawGroup>,
    materials: Vec<Material>,
    textures: Vec<Texture>,
    total_vertices: usize,
    /// glTF material index (None = default) → scene material (= group) index
    /// and the UV set its texture reads.
    by_material: HashMap<Option<usize>, (usize, u32)>,
    /// (image index, factor bits) → scene texture index.
    by_texture: HashMap<(usize, [u32; 4]), usize>,
    /// The files read so far (buffers, then images), for [`Scene::assets`].
    assets: Vec<PathBuf>,
}

impl Builder<'_> {
    fn invalid(&self, problem: String) -> SceneError {
        SceneError::invalid(self.path, problem)
    }

    fn primitive(&mut self, prim: &gltf::Primitive, world: &glam::Mat4) -> Result<(), SceneError> {
        let what = format!("primitive {}", prim.index());
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            return Ok(()); // points and lines: nothing to draw
        }
        let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
            return Ok(()); // the spec says to skip such primitives
        };
        self.expect_type(
            &what,
            "POSITION",
            pos_acc.index(),
            &[gltf::json::accessor::ComponentType::F32],
            3,
        )?;
        let (group, set) = self.material(prim)?;
        if let Some(uv) = prim.get(&gltf::Semantic::TexCoords(set)) {
            use gltf::json::accessor::ComponentType::*;
            self.expect_type(&what, "TEXCOORD", uv.index(), &[F32, U8, U16], 2)?;
        }
        if let Some(ind) = prim.indices() {
            use gltf::json::accessor::ComponentType::*;
            self.expect_type(&what, "indices", ind.index(), &[U8, U16, U32], 1)?;
        }
        let buffers = self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let Some(positions) = reader.read_positions() else {
            return Ok(());
        };
        let positions: Vec<[f32; 3]> = positions.collect();
        if let Some(v) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(self.invalid(format!(
                "{what}: vertex {v} has a non-finite position {:?}",
                positions[v]
            )));
        }
        let uvs: Vec<[f32; 2]> = match reader.read_tex_coords(set) {
            Some(t) => t.into_f32().collect(),
            None => vec![[0.0; 2]; positions.len()],
        };
        if uvs.len() != positions.len() {
            return Err(self.invalid(format!(
                "{what}: {} texture coordinates for {} positions",
                uvs.len(),
                positions.len()
            )));
        }
        let n = positions.len();
        let raw: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..u32::try_from(n)
                .map_err(|_| self.invalid(format!("{what}: too many vertices")))?)
                .collect(),
        };
        if let Some(&i) = raw.iter().find(|&&i| i as usize >= n) {
            return Err(self.invalid(format!(
                "{what}: vertex index {i} out of range ({n} vertices)"
            )));
        }
        let tris = to_triangle_list(mode, &raw);
        self.total_vertices += n;
        if self.total_vertices > MAX_VERTICES {
            return Err(self.invalid(format!(
                "more than {MAX_VERTICES} vertices once node instances are expanded"
            )));
        }
        let g = &mut self.groups[group];
        let base = u32::try_from(g.vertices.len() + n)
            .map_err(|_| SceneError::invalid(self.path, format!("{what}: too many vertices")))?
            - n as u32;
        g.vertices
            .extend(positions.iter().zip(&uvs).map(|(p, uv)| Vertex {
                pos: world.transform_point3(glam::Vec3::from(*p)).to_array(),
                uv: *uv,
            }));
        g.indices.extend(tris.iter().map(|&i| base + i));
        Ok(())
    }

    /// Rejects an accessor whose type the crate's typed readers would misread.
    fn expect_type(
        &self,
        what: &str,
        role: &str,
        accessor: usize,
        components: &[gltf::json::accessor::ComponentType],
        dims: usize,
    ) -> Result<(), SceneError> {
        let a = &self.root.accessors[accessor];
        let ok = matches!(&a.component_type, Checked::Valid(c) if components.contains(&c.0))
            && matches!(&a.type_, Checked::Valid(t) if t.multiplicity() == dims)
            && element_size(a).is_some();
        if ok {
            Ok(())
        } else {
            Err(self.invalid(format!(
                "{what}: {role} accessor {accessor} has the wrong type"
            )))
        }
    }

    /// The group (and UV set) of a primitive's material, created on first use.
    fn material(&mut self, prim: &gltf::Primitive) -> Result<(usize, u32), SceneError> {
        let m = prim.material();
        if let Some(&found) = self.by_material.get(&m.index()) {
            return Ok(found);
        }
        let name = match (m.index(), m.name()) {
            (None, _) => "default".to_owned(),
            (Some(i), Some(n)) => format!("material '{n}' (#{i})"),
            (Some(i), None) => format!("material #{i}"),
        };
        let pbr = m.pbr_metallic_roughness();
        let factor = pbr.base_color_factor();
        let untextured = pbr.base_color_texture().is_none();
        let (texture, sampler_desc, set) = match pbr.base_color_texture() {
            None => {
                let tex = solid_texture(
                    format!("{name} baseColorFactor {factor:?}"),
                    [factor[0], factor[1], factor[2]],
                    factor[3],
                );
                self.textures.push(tex);
                (self.textures.len() - 1, SamplerDesc::DEFAULT, 0)
            }
            Some(info) => {
                let t = info.texture();
                let image = t.source().index();
                (
                    self.texture(image, factor, &name)?,
                    sampler(&t.sampler()),
                    info.tex_coord(),
                )
            }
        };
        let index = self.materials.len();
        self.materials.push(Material {
            name,
            texture,
            sampler: sampler_desc,
            untextured,
        });
        self.groups.push(DrawGroup {
            material: index,
            ..Default::default()
        });
        self.by_material.insert(m.index(), (index, set));
        Ok((index, set))
    }

    /// Decodes an image (once per image and factor) into a scene texture.
    fn texture(
        &mut self,
        image: usize,
        factor: [f32; 4],
        used_by: &str,
    ) -> Result<usize, SceneError> {
        let key = (image, factor.map(f32::to_bits));
        if let Some(&t) = self.by_texture.get(&key) {
            return Ok(t);
        }
        let json = &self.root.images[image];
        let (name, bytes) = match (&json.uri, json.buffer_view) {
            (Some(uri), _) if !uri.starts_with("data:") => {
                let rel = percent_decode(uri).unwrap_or_else(|_| uri.clone());
                (
                    self.dir.join(rel).display().to_string(),
                    read_uri(self.dir, uri, self.confinement, &mut self.assets),
                )
            }
            (Some(uri), _) => (
                format!("{}#image{image}", self.path.display()),
                read_uri(self.dir, uri, self.confinement, &mut self.assets),
            ),
            (None, Some(view)) => {
                let v = &self.root.buffer_views[view.value()];
                let start = v.byte_offset.map_or(0, |o| o.0) as usize;
                let end = start + v.byte_length.0 as usize; // checked by gltf_refs
                let data = self.buffers[v.buffer.value()]
                    .get(start..end)
                    .map(<[u8]>::to_vec);
                (
                    format!("{}#image{image}", self.path.display()),
                    data.ok_or_else(|| "bufferView outside its buffer".to_owned()),
                )
            }
            (None, None) => (
                format!("{}#image{image}", self.path.display()),
                Err("image has neither uri nor bufferView".to_owned()),
            ),
        };
        let tex_error = |problem: String| {
            SceneError::new(
                self.path,
                SceneErrorKind::Texture {
                    texture: name.clone(),
                    used_by: used_by.to_owned(),
                    problem,
                },
            )
        };
        let bytes = bytes.map_err(|e| tex_error(format!("cannot read: {e}")))?;
        let mut tex =
            decode_texture(&bytes, &name, self.limits).map_err(|e| tex_error(e.to_string()))?;
        if factor != [1.0; 4] {
            tex = apply_factor(&tex, factor);
        }
        self.textures.push(tex);
        self.by_texture.insert(key, self.textures.len() - 1);
        Ok(self.textures.len() - 1)
    }
}

/// Strips and fans to lists; lists pass through (a trailing partial
/// triangle is dropped).
fn to_triangle_list(mode: Mode, idx: &[u32]) -> Vec<u32> {
    let n = idx.len();
    match mode {
        Mode::TriangleStrip if n >= 3 => (0..n - 2)
            .flat_map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i + 1], idx[i], idx[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan if n >= 3 => (1..n - 1)
            .flat_map(|i| [idx[0], idx[i], idx[i + 1]])
            .collect(),
        Mode::Triangles => idx[..n - n % 3].to_vec(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trip() {
        assert_eq!(base64_decode("aGVsbG8="), Ok(b"hello".to_vec()));
        assert_eq!(base64_decode("aGVsbG8"), Ok(b"hello".to_vec()));
        assert!(base64_decode("a*b").is_err());
    }

    #[test]
    fn percent_escapes() {
        assert_eq!(percent_decode("a%20b.png"), Ok("a b.png".into()));
        assert!(percent_decode("%FF").is_err());
        assert!(percent_decode("%2").is_err());
    }

    #[test]
    fn strips_and_fans() {
        assert_eq!(
            to_triangle_list(Mode::TriangleStrip, &[0, 1, 2, 3]),
            [0, 1, 2, 2, 1, 3]
        );
        assert_eq!(
            to_triangle_list(Mode::TriangleFan, &[0, 1, 2, 3]),
            [0, 1, 2, 0, 2, 3]
        );
        assert_eq!(to_triangle_list(Mode::Triangles, &[0, 1, 2, 3]), [0, 1, 2]);
    }
}
