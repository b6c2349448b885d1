//! Wavefront OBJ + MTL: the OBJ through vkgate's streaming parser
//! ([`super::obj_parse`], which reads as tobj does), the MTL through tobj.
//!
//! What the renderer gets from an OBJ:
//! - faces triangulated (polygons as fans), one index per corner; points
//!   and lines are ignored;
//! - UVs with V flipped (`v' = 1 - v`): OBJ's texture origin is bottom-left,
//!   Vulkan's (and glTF's) top-left; missing UVs are (0, 0);
//! - one [`DrawGroup`] per material actually used (tobj's models, which it
//!   splits at every `usemtl`, are merged by material), materials that no
//!   face uses are dropped (their textures may be decoded ahead, while the
//!   faces parse, but are not kept);
//! - a material's texture is its `map_Kd`, with `\` read as `/` (so
//!   `.\SpiderTex.jpg` works on Linux) and resolved relative to the MTL file's
//!   folder; without `map_Kd`, a 1x1 texture of `Kd` (taken as linear,
//!   sRGB-encoded; white when absent). With `map_Kd`, `Kd` is ignored (many
//!   exporters write `Kd 0.8` beside a texture). `d`/`Tr` are ignored;
//! - faces with no material get a default white material; a `usemtl`
//!   naming no material of a library read before it is an error;
//! - the sampler is always [`SamplerDesc::DEFAULT`] (linear, mipmapped,
//!   repeat), as OBJ names none, except `-clamp on` which gives clamp-to-edge.
//!
//! A `mtllib` that cannot be read or parsed is an error, not a silent white
//! mesh: a gate must not bless a picture of the wrong material.

use super::confine::Confinement;
use super::obj_parse::ObjModel;
use super::texture::{load_texture_file, open_mesh_file, read_regular_file, solid_texture};
use super::*;
use std::collections::HashMap;
use std::io::Read as _;

/// How tobj parses as vkgate reads: what [`super::obj_parse`] reproduces,
/// and how its oracle tests and `vkgate load-bench`'s tobj phase call tobj. Every field named: tobj's
/// `merging`/`reordering` features, off here, would add fields and make
/// this fail to compile, which is wanted.
pub const TOBJ_OPTIONS: tobj::LoadOptions = tobj::LoadOptions {
    triangulate: true,
    single_index: true,
    ignore_points: true,
    ignore_lines: true,
};

/// Loads an OBJ file and the MTL files and textures it names.
pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let (limits, confinement) = (&opts.textures, opts.confinement);
    // Streamed: the file is never in memory whole (see `obj_parse`).
    let (file, len) = open_mesh_file(path, opts.max_mesh_bytes)?;
    let reader = std::io::BufReader::with_capacity(1 << 20, file.take(len));
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    // Which MTL each material came from, by its index in the parser's list
    // (for texture paths and messages; a name two libraries define is the
    // later one's, as the parser resolves it), and the first material
    // library that failed.
    let mut origins: Vec<PathBuf> = vec![];
    let mut mtl_failure: Option<SceneErrorKind> = None;
    // Textures start decoding as soon as their library is read (the
    // `mtllib` line comes first), on threads of their own, while the
    // faces are still being parsed.
    let mut prefetch = Prefetch::default();
    let parsed = super::obj_parse::parse(reader, |mtl| {
        let written = normalise(&mtl.to_string_lossy());
        let mtl_path = dir.join(&written);
        let what = format!("material library {}", mtl_path.display());
        let mut fail = |error: String, e: tobj::LoadError| {
            mtl_failure.get_or_insert(SceneErrorKind::Io {
                what: what.clone(),
                error,
            });
            Err(e)
        };
        if let Err(e) = confinement.resolve(&dir, &dir, &written) {
            return fail(e.to_string(), tobj::LoadError::OpenFileFailed);
        }
        let text = match read_regular_file(&mtl_path) {
            Ok(bytes) => text_of(&bytes),
            Err(e) => Err(e.to_string()),
        };
        let text = match text {
            Ok(t) => t,
            Err(e) => return fail(e, tobj::LoadError::OpenFileFailed),
        };
        if let Err(e) = check_mtl_colours(&text) {
            return fail(e, tobj::LoadError::MaterialParseError);
        }
        match tobj::load_mtl_buf(&mut text.as_bytes()) {
            Ok((mats, ids)) => {
                for m in &mats {
                    origins.push(mtl_path.clone());
                    prefetch.start(path, Some(&mtl_path), m, limits, confinement);
                }
                Ok((mats, ids))
            }
            Err(e) => fail(format!("mtl parse error: {e}"), e),
        }
    });
    // A library that failed is named first: the faces' errors may follow
    // from it.
    if let Some(kind) = mtl_failure {
        return Err(SceneError::new(path, kind));
    }
    let parsed = parsed.map_err(|e| SceneError::invalid(path, e.to_string()))?;
    // A `usemtl` naming a material that no library read before it defines
    // would draw its faces in the default white: refused.
    if let Some(u) = parsed.usemtl.iter().find(|u| u.material_id.is_none()) {
        let later = parsed.materials.iter().any(|m| m.name == u.name);
        let why = if later {
            "its material library is named only after it"
        } else {
            "no material library defines it"
        };
        return Err(SceneError::invalid(
            path,
            format!("line {}: usemtl {}: {why}", u.line, u.name),
        ));
    }

    let mut builder = Builder {
        prefetch,
        confinement,
        ..Builder::default()
    };
    for model in parsed.models {
        let group =
            builder.group_for(path, model.material_id, &parsed.materials, &origins, limits)?;
        append_model(path, model, &mut builder.groups[group])?;
    }
    let assets = super::confine::asset_list(
        origins
            .iter()
            .chain(builder.by_texture.keys())
            .map(PathBuf::as_path),
    );
    let mut scene = Scene::validated(path, builder.groups, builder.materials, builder.textures)?;
    scene.assets = assets;
    Ok(scene)
}

/// Appends one model (triangulated, single-indexed) to a group: the first
/// model of a group is moved in, not copied.
fn append_model(path: &Path, model: ObjModel, group: &mut DrawGroup) -> Result<(), SceneError> {
    let ObjModel {
        name,
        mut vertices,
        has_texcoords,
        uv_missing,
        indices,
        ..
    } = model;
    if has_texcoords && !uv_missing.is_empty() && uv_missing.len() < vertices.len() {
        return Err(SceneError::invalid(
            path,
            format!("object '{name}': some corners have texture coordinates and some do not"),
        ));
    }
    // UVs only where every corner named one (else all are (0, 0), as
    // when no corner did), with V flipped: OBJ's texture origin is
    // bottom-left, Vulkan's top-left.
    if has_texcoords && uv_missing.is_empty() {
        for v in &mut vertices {
            v.uv[1] = 1.0 - v.uv[1];
        }
    }
    let count = vertices.len();
    let base = u32::try_from(group.vertices.len() + count)
        .map(|end| end - count as u32)
        .map_err(|_| {
            SceneError::invalid(
                path,
                format!("object '{name}': more vertices than 32-bit indices can address"),
            )
        })?;
    // The parser's indices are its model's own, all below `count`.
    if group.vertices.is_empty() && group.indices.is_empty() {
        group.vertices = vertices;
        group.indices = indices;
    } else {
        group.vertices.extend(vertices);
        group.indices.extend(indices.iter().map(|&i| base + i));
    }
    Ok(())
}

/// Accumulates groups, materials and textures, each created on first use.
#[derive(Default)]
struct Builder {
    groups: Vec<DrawGroup>,
    materials: Vec<Material>,
    textures: Vec<Texture>,
    /// tobj material id (None = default white) → index in `groups`; groups
    /// and materials are created together, so it is also the material index.
    by_material: HashMap<Option<usize>, usize>,
    /// Resolved texture path (and sampler-neutral) → index in `textures`.
    by_texture: HashMap<PathBuf, usize>,
    /// Where texture files may lie.
    confinement: Confinement,
    prefetch: Prefetch,
}

type Decoded = Result<Texture, super::texture::TextureError>;

/// Textures being decoded ahead, by resolved path. Each is the very call
/// [`Builder::material`] would make, so its result (or error) is the same;
/// one that no face's material uses is decoded for nothing and dropped.
#[derive(Default)]
struct Prefetch(HashMap<PathBuf, std::thread::JoinHandle<Decoded>>);

impl Prefetch {
    fn start(
        &mut self,
        path: &Path,
        mtl: Option<&Path>,
        m: &tobj::Material,
        limits: &TextureLimits,
        confinement: Confinement,
    ) {
        let Some(map_kd) = &m.diffuse_texture else {
            return;
        };
        let Ok(file) = parse_texture_map(map_kd)
            .map_err(|p| (map_kd.clone(), p))
            .and_then(|map| texture_path(path, mtl, &map, confinement))
        else {
            return; // `material` reports it
        };
        if self.0.contains_key(&file) {
            return;
        }
        let (f, limits) = (file.clone(), *limits);
        let spawned = std::thread::Builder::new()
            .name("vkgate-texture".into())
            .spawn(move || load_texture_file(&f, &f.display().to_string(), &limits));
        if let Ok(handle) = spawned {
            self.0.insert(file, handle);
        }
    }

    /// The texture at `file`: the prefetched result, else decoded now.
    fn take(&mut self, file: &Path, limits: &TextureLimits) -> Decoded {
        match self.0.remove(file).map(|h| h.join()) {
            Some(Ok(decoded)) => decoded,
            // Not prefetched, or its thread panicked: decode here (a panic
            // in the decoder then shows where it belongs).
            _ => load_texture_file(file, &file.display().to_string(), limits),
        }
    }
}

/// Where a `map_Kd` statement's file is: resolved against the MTL's folder
/// (else the mesh's), confined to the mesh's folder. The error names the
/// file and the problem.
fn texture_path(
    path: &Path,
    mtl: Option<&Path>,
    map: &TextureMap,
    confinement: Confinement,
) -> Result<PathBuf, (String, String)> {
    let base = mtl
        .and_then(|p| p.parent())
        .or_else(|| path.parent())
        .unwrap_or(Path::new(""));
    let root = path.parent().unwrap_or(Path::new(""));
    confinement
        .resolve(root, base, &normalise(&map.file))
        .map_err(|p| (map.file.clone(), p.to_string()))
}

impl Builder {
    fn group_for(
        &mut self,
        path: &Path,
        id: Option<usize>,
        mats: &[tobj::Material],
        origins: &[PathBuf],
        limits: &TextureLimits,
    ) -> Result<usize, SceneError> {
        // An id tobj cannot resolve falls back to the default material.
        let id = id.filter(|&i| i < mats.len());
        if let Some(&g) = self.by_material.get(&id) {
            return Ok(g);
        }
        let material = match id.and_then(|i| mats.get(i)) {
            None => Material {
                name: "default".into(),
                texture: self.solid("default (white)".into(), [1.0; 3]),
                sampler: SamplerDesc::DEFAULT,
                untextured: true,
            },
            Some(m) => self.material(path, m, id.and_then(|i| origins.get(i)), limits)?,
        };
        let index = self.materials.len();
        self.materials.push(material);
        self.groups.push(DrawGroup {
            material: index,
            ..Default::default()
        });
        self.by_material.insert(id, index);
        Ok(index)
    }

    fn material(
        &mut self,
        path: &Path,
        m: &tobj::Material,
        mtl: Option<&PathBuf>,
        limits: &TextureLimits,
    ) -> Result<Material, SceneError> {
        let used_by = match mtl {
            Some(mtl) => format!("material '{}' in {}", m.name, mtl.display()),
            None => format!("material '{}'", m.name),
        };
        let Some(map_kd) = &m.diffuse_texture else {
            let kd = m.diffuse.unwrap_or([1.0; 3]);
            return Ok(Material {
                name: m.name.clone(),
                texture: self.solid(format!("{used_by} Kd {kd:?}"), kd),
                sampler: SamplerDesc::DEFAULT,
                untextured: true,
            });
        };
        let tex_error = |texture: String, problem: String| {
            SceneError::new(
                path,
                SceneErrorKind::Texture {
                    texture,
                    used_by: used_by.clone(),
                    problem,
                },
            )
        };
        let map = parse_texture_map(map_kd).map_err(|p| tex_error(map_kd.clone(), p))?;
        let file = texture_path(path, mtl.map(PathBuf::as_path), &map, self.confinement)
            .map_err(|(what, p)| tex_error(what, p))?;
        let texture = match self.by_texture.get(&file) {
            Some(&t) => t,
            None => {
                let name = file.display().to_string();
                let tex = self
                    .prefetch
                    .take(&file, limits)
                    .map_err(|e| tex_error(name, e.to_string()))?;
                self.textures.push(tex);
                self.by_texture.insert(file, self.textures.len() - 1);
                self.textures.len() - 1
            }
        };
        let mut sampler = SamplerDesc::DEFAULT;
        if map.clamp {
            sampler.wrap_u = Wrap::ClampToEdge;
            sampler.wrap_v = Wrap::ClampToEdge;
        }
        Ok(Material {
            name: m.name.clone(),
            texture,
            sampler,
            untextured: false,
        })
    }

    fn solid(&mut self, name: String, rgb: [f32; 3]) -> usize {
        self.textures.push(solid_texture(name, rgb, 1.0));
        self.textures.len() - 1
    }
}

/// OBJ and MTL text. UTF-16 (which some Windows tools write) is refused
/// clearly; other invalid UTF-8 (Latin-1 names, say) is replaced with U+FFFD
/// the same way in `newmtl` and `usemtl`, so names still match.
fn text_of(bytes: &[u8]) -> Result<String, String> {
    if bytes.starts_with(&[0xFE, 0xFF]) || bytes.starts_with(&[0xFF, 0xFE]) {
        return Err("utf-16 text is not supported (save as ascii or utf-8)".into());
    }
    Ok(String::from_utf8_lossy(bytes).into_owned())
}

/// Refuses `Ka`/`Kd`/`Ks`/`Ke` with fewer than three values: tobj 4.0
/// unwraps a short array there and panics (found by fuzzing). The one-value
/// form `Kd r` is refused too (vkgate has never read it).
fn check_mtl_colours(text: &str) -> Result<(), String> {
    // tobj reads the MTL with `BufRead::lines`, which splits as `str::lines`.
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
            if words.count() < 3 {
                return Err(format!(
                    "mtl parse error: line {}: {key} needs 3 values (r g b)",
                    n + 1
                ));
            }
        }
    }
    Ok(())
}

/// Texture path separators as written on Windows → `/`.
fn normalise(p: &str) -> String {
    p.replace('\\', "/")
}

/// A `map_Kd` statement's file and the options vkgate honours.
#[derive(Debug, PartialEq)]
struct TextureMap {
    file: String,
    clamp: bool,
}

/// Parses `map_Kd [options] file`. Options that do not change the base
/// colour (`-bm`, `-blendu`, `-blendv`, `-boost`, `-texres`, `-imfchan`,
/// `-type`, `-cc off`) are skipped; `-clamp on|off` sets the wrap mode;
/// `-o`/`-s`/`-t` and `-mm` are accepted only with their identity values,
/// since the renderer has no texture transform. Anything else is rejected
/// with a message, not guessed at. The file name is the rest of the line
/// (names may contain spaces).
fn parse_texture_map(statement: &str) -> Result<TextureMap, String> {
    let words: Vec<&str> = statement.split_whitespace().collect();
    let mut clamp = false;
    let mut i = 0;
    while let Some(&opt) = words.get(i).filter(|w| w.starts_with('-')) {
        let arg = |k: usize| {
            words
                .get(i + k)
                .copied()
                .ok_or_else(|| format!("texture option {opt} lacks its value"))
        };
        match opt {
            "-bm" | "-boost" | "-texres" | "-imfchan" | "-type" | "-blendu" | "-blendv" => {
                arg(1)?;
                i += 2;
            }
            "-cc" | "-clamp" => {
                let on = match arg(1)? {
                    "on" => true,
                    "off" => false,
                    v => return Err(format!("texture option {opt} {v}: expected on or off")),
                };
                if opt == "-cc" && on {
                    return Err("texture option -cc on is not supported".into());
                }
                clamp |= opt == "-clamp" && on;
                i += 2;
            }
            "-o" | "-s" | "-t" | "-mm" => {
                let identity = if opt == "-s" { 1.0 } else { 0.0 };
                let mut n = 0;
                while n < 3 {
                    let Some(v) = words.get(i + 1 + n).and_then(|w| w.parse::<f32>().ok()) else {
                        break;
                    };
                    // -mm is "base gain": identity is 0 1.
                    let want = if opt == "-mm" && n == 1 {
                        1.0
                    } else {
                        identity
                    };
                    if v != want {
                        return Err(format!("texture option {opt} is not supported"));
                    }
                    n += 1;
                }
                if n == 0 {
                    return Err(format!("texture option {opt} lacks its value"));
                }
                i += 1 + n;
            }
            _ => return Err(format!("unknown texture option {opt}")),
        }
    }
    if i >= words.len() {
        return Err("map_Kd names no file".into());
    }
    Ok(TextureMap {
        file: words[i..].join(" "),
        clamp,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_options() {
        let t = |s: &str| parse_texture_map(s);
        assert_eq!(t(".\\a b.jpg").map(|m| m.file), Ok(".\\a b.jpg".into()));
        assert_eq!(
            t("-bm 2 bump 01.png").map(|m| m.file),
            Ok("bump 01.png".into())
        );
        assert_eq!(t("-clamp on x.png").map(|m| m.clamp), Ok(true));
        assert_eq!(
            t("-s 1 1 1 -o 0 0 x.png").map(|m| m.file),
            Ok("x.png".into())
        );
        assert!(t("-s 2 2 x.png").is_err_and(|e| e.contains("-s")));
        assert!(t("-zz x.png").is_err_and(|e| e.contains("unknown texture option -zz")));
        assert!(t("-bm").is_err());
        assert!(t("-clamp on").is_err_and(|e| e.contains("no file")));
    }

    #[test]
    fn short_mtl_colours_are_refused() {
        assert!(check_mtl_colours("newmtl a\nKd 1 1 1\nKs 0 0 0 # x\n").is_ok());
        assert!(check_mtl_colours("newmtl a\r\n  Kd 0.1 0.2\r\n")
            .is_err_and(|e| e.contains("line 2: Kd needs 3 values")));
        assert!(check_mtl_colours("Ke").is_err());
    }

    #[test]
    fn backslashes_become_slashes() {
        assert_eq!(normalise(".\\tex\\a.jpg"), "./tex/a.jpg");
    }
}
