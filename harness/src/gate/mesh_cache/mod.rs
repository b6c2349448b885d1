//! A binary cache of loaded scenes (the draw groups, materials and decoded
//! texture mips), so that the second `render`/`run` of a large mesh skips
//! parsing it.
//!
//! An entry lives in the cache folder (`--cache DIR`, else
//! `$XDG_CACHE_HOME/vkgate/meshes`, else `~/.cache/vkgate/meshes`;
//! `--no-cache` turns it off). Its key is the loader version, whether
//! meshes may read outside their folder (`--allow-outside-paths`), the mesh
//! file's path, size and modification time, the path, size and
//! modification time of every file beside it (its material libraries,
//! buffers and textures, within two folder levels), and last the BLAKE3 of
//! the mesh's content: any change to any of them is another key. The entry
//! is named by the BLAKE3 of the key without the content hash, so that the
//! hash can be taken while the entry is read. The key stored in an entry
//! goes on to name every file the load read besides the mesh (resolved:
//! absolute, symbolic links followed) with its size and modification
//! time; an entry is served only while each of them is unchanged and lies
//! where the current load's confinement allows, so an entry made by one
//! form of a path is never served to a load that another would refuse.
//! An entry is
//!
//! ```text
//! "VKGMESH\0" | format u32 | key (u32 length + bytes) | payload length u64 | BLAKE3(payload) | payload
//! ```
//!
//! where the payload is the scene in postcard ([`encode`]), and is
//! trusted only when its key is the wanted one, its length is whole
//! and its checksum holds; otherwise the cache says why (a note) and the
//! mesh is loaded and the entry rebuilt. Entries are written to a temporary
//! file and renamed, so a killed writer leaves no half entry under the name.

use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vkgate_renderer::scene::{
    Aabb, DrawGroup, LoadOptions, Material, SamplerDesc, Scene, Texture, Vertex,
};

/// Bumped whenever the loaders or this format change what a scene holds.
/// 2: the stored key names the assets the entry serves. 3: the payload is
/// postcard ([`encode`]).
const FORMAT: u32 = 3;
const MAGIC: &[u8; 8] = b"VKGMESH\0";
/// The most bytes of asset lines an entry's key may hold.
const MAX_ASSET_LINES: usize = 1 << 20;

/// Says on stderr what the cache did, when there is something to say.
pub fn say(outcome: &Outcome) {
    match outcome {
        Outcome::Hit => crate::errln!("note: mesh loaded from the cache"),
        Outcome::Rebuilt(why) => {
            crate::errln!("note: mesh cache entry not trusted ({why}): rebuilt")
        }
        Outcome::NotStored(why) => crate::errln!("note: mesh cache entry not written: {why}"),
        Outcome::Off | Outcome::Stored => {}
    }
}

/// `$XDG_CACHE_HOME/vkgate/meshes`, else `~/.cache/vkgate/meshes`.
pub fn default_dir() -> Option<PathBuf> {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|c| c.join("vkgate").join("meshes"))
}

/// How a load went, for the caller to say.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// No cache configured.
    Off,
    Hit,
    /// Not cached yet: loaded and stored.
    Stored,
    /// An entry was there but not trusted (why): loaded and rebuilt.
    Rebuilt(String),
    /// Loaded, but the entry could not be written (why).
    NotStored(String),
}

/// Loads `path` under `opts`, through the cache in `cache` (`None`: no
/// cache).
pub fn load(
    path: &Path,
    opts: &LoadOptions,
    cache: Option<&Path>,
) -> Result<(Scene, Outcome), vkgate_renderer::scene::SceneError> {
    match cache {
        Some(dir) => load_in(dir, path, opts),
        None => Ok((Scene::load_with(path, opts)?, Outcome::Off)),
    }
}

/// Loads `path` through the cache in `dir`.
///
/// The entry's name comes from the key's stamps alone, so that reading it
/// need not wait for the mesh's content hash: the hash is taken on another
/// thread while the entry is read and checksummed, and the entry is served
/// only if the content hash it was made for is the one just taken. On the
/// seed's mesh (890 MB, a 551 MB entry) the two in a row were most of a
/// cached load.
fn load_in(
    dir: &Path,
    path: &Path,
    opts: &LoadOptions,
) -> Result<(Scene, Outcome), vkgate_renderer::scene::SceneError> {
    // The cache serves only what loading would accept: a mesh above the
    // size limit goes to the loader, which refuses it.
    let (max, _) = vkgate_renderer::scene::max_mesh_bytes(opts.max_mesh_bytes);
    if std::fs::metadata(path).is_ok_and(|m| m.len() > max) {
        return Ok((Scene::load_with(path, opts)?, Outcome::Off));
    }
    let Ok(stamps) = stamps_of(path, dir, opts) else {
        // The loader will say what is wrong with the file.
        return Ok((Scene::load_with(path, opts)?, Outcome::Off));
    };
    let entry = dir.join(format!("{}.bin", blake3::hash(stamps.as_bytes()).to_hex()));
    let (content, read) = std::thread::scope(|s| {
        // A thread that cannot be started leaves the hash to this one.
        let hashing = std::thread::Builder::new().spawn_scoped(s, || hash_file(path));
        let read = read_entry(&entry, &stamps);
        let content = match hashing {
            Ok(h) => h.join().ok().and_then(|r| r.ok()),
            Err(_) => hash_file(path).ok(),
        };
        (content, read)
    });
    let Some(content) = content else {
        return Ok((Scene::load_with(path, opts)?, Outcome::Off));
    };
    let key = full_key(&stamps, &content);
    let stale = match read {
        Ok(Some((mut scene, made_for))) if made_for.starts_with(&key) => {
            match served_assets(&made_for[key.len()..], path, opts) {
                Ok(assets) => {
                    scene.source = path.to_owned();
                    scene.assets = assets;
                    return Ok((scene, Outcome::Hit));
                }
                Err(why) => Some(format!("{}: {why}", entry.display())),
            }
        }
        Ok(Some(_)) => Some(format!("{}: made for other file contents", entry.display())),
        Ok(None) => None,
        Err(why) => Some(why),
    };
    let scene = Scene::load_with(path, opts)?;
    let outcome = match write_entry(dir, &entry, &(key + &asset_lines(&scene)), &scene) {
        Ok(()) => match stale {
            Some(why) => Outcome::Rebuilt(why),
            None => Outcome::Stored,
        },
        Err(e) => Outcome::NotStored(e),
    };
    Ok((scene, outcome))
}

/// The whole key: the stamps, then the mesh's content hash. An entry's
/// stored key goes on with [`asset_lines`].
fn full_key(stamps: &str, content: &blake3::Hash) -> String {
    format!("{stamps}content {}\n", content.to_hex())
}

/// The size and modification time of a file, as the key writes them.
fn stamp(meta: &std::fs::Metadata) -> String {
    let mtime = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    format!("{} {mtime}", meta.len())
}

/// The files the load read besides the mesh (its resolved paths, from
/// [`Scene::assets`]), one `asset <len> <mtime> <path>` line each: stored
/// after the key, so that an entry says what it serves.
fn asset_lines(scene: &Scene) -> String {
    let mut out = String::new();
    for a in &scene.assets {
        let s = std::fs::metadata(a).map_or_else(|_| "gone".to_owned(), |m| stamp(&m));
        out.push_str(&format!("asset {s} {}\n", a.display()));
    }
    out
}

/// The assets an entry's [`asset_lines`] name, if serving them is what
/// loading `mesh` now would do: each still lies inside the mesh's folder
/// (resolved as the loaders resolve it, whatever form `mesh` takes) unless
/// meshes may read outside it, and each is unchanged since. Else why not.
fn served_assets(lines: &str, mesh: &Path, opts: &LoadOptions) -> Result<Vec<PathBuf>, String> {
    let folder =
        vkgate_renderer::scene::confine::canonical_folder(mesh.parent().unwrap_or(Path::new("")));
    let outside = opts.confinement.allows_outside();
    let mut assets = vec![];
    for line in lines.lines() {
        let mut parts = line.splitn(4, ' ');
        let (Some("asset"), Some(len), Some(mtime), Some(file)) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err("a malformed asset line".into());
        };
        let file = PathBuf::from(file);
        if !outside && !vkgate_renderer::scene::confine::lies_inside(&folder, &file) {
            return Err(format!(
                "it serves {}, outside the mesh's folder ({})",
                file.display(),
                folder.display()
            ));
        }
        let now = std::fs::metadata(&file).map_or_else(|_| "gone".to_owned(), |m| stamp(&m));
        if now != format!("{len} {mtime}") {
            return Err(format!("{} changed since it was stored", file.display()));
        }
        assets.push(file);
    }
    Ok(assets)
}

/// The key's stamps: loader version and settings, the mesh with its size
/// and mtime, then every other file of its folder tree (two levels:
/// material libraries, buffers, textures) with its size and mtime. Only the
/// mesh is read (its content hash ends the key, [`full_key`]): a mesh in a
/// crowded folder (`/tmp`) must not read its neighbours, and a material
/// file cannot change without its mtime. The cache's own entries are left
/// out, should the cache folder `cache` lie beside the mesh (or be its
/// folder): each store would change the key.
fn stamps_of(path: &Path, cache: &Path, opts: &LoadOptions) -> std::io::Result<String> {
    let mesh = std::path::absolute(path)?;
    let folder = mesh.parent().unwrap_or(Path::new("/")).to_owned();
    let mut files = vec![];
    collect(&folder, 2, &mut files);
    let cache = real_path(&std::path::absolute(cache)?);
    files.retain(|f| f != &mesh && !is_entry_of(f, &cache));
    files.sort();
    // A scene loaded with --allow-outside-paths may hold files from outside
    // the mesh's folder: it is never served to a run without the flag.
    let mut key = format!(
        "vkgate-mesh-cache {FORMAT} loader {} revision {} outside-paths {}\n",
        env!("CARGO_PKG_VERSION"),
        vkgate_renderer::scene::LOADER_REVISION,
        opts.confinement.allows_outside()
    );
    key.push_str(&format!(
        "{} {}\n",
        mesh.display(),
        stamp(&std::fs::metadata(&mesh)?)
    ));
    for f in files {
        // A file that vanished since the listing is not part of the mesh.
        if let Ok(meta) = std::fs::metadata(&f) {
            key.push_str(&format!("{} {}\n", f.display(), stamp(&meta)));
        }
    }
    Ok(key)
}

/// Whether `file` is an entry of the cache in `cache` (a [`real_path`]),
/// or one being written: `<64 hex digits>.bin` or `.tmp.…` directly in
/// that folder, however the folder is spelt.
fn is_entry_of(file: &Path, cache: &Path) -> bool {
    let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let (stem, rest) = name.split_at(name.len().min(64));
    let named_so = stem.len() == 64
        && stem.bytes().all(|b| b.is_ascii_hexdigit())
        && (rest == ".bin" || rest.starts_with(".tmp."));
    named_so && file.parent().is_some_and(|dir| real_path(dir) == cache)
}

/// `p` with `..` and symbolic links resolved, where it exists.
fn real_path(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_owned())
}

/// The BLAKE3 of a file's content.
fn hash_file(path: &Path) -> std::io::Result<blake3::Hash> {
    let mut h = blake3::Hasher::new();
    h.update_reader(std::fs::File::open(path)?)?;
    Ok(h.finalize())
}

fn collect(dir: &Path, depth: u32, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let Ok(t) = e.file_type() else { continue };
        if t.is_file() {
            out.push(e.path());
        } else if t.is_dir() && depth > 1 {
            collect(&e.path(), depth - 1, out);
        }
    }
}

/// `Ok(None)`: no entry. `Err`: an entry that is not trusted, and why.
/// `Ok(Some)`: the scene and the whole key the entry was made for, whose
/// stamps are `stamps` (the caller compares its content hash).
///
/// The payload is decoded as it is read ([`decode`]), checksummed along
/// the way, and the scene is returned only once the checksum of the whole
/// payload matches.
fn read_entry(entry: &Path, stamps: &str) -> Result<Option<(Scene, String)>, String> {
    let file = match std::fs::File::open(entry) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", entry.display())),
    };
    let bad = |why: &str| format!("{}: {why}", entry.display());
    let file_len = file
        .metadata()
        .map_err(|e| format!("{}: {e}", entry.display()))?
        .len();
    // The header through a small buffer: the payload is read afresh below.
    let mut src = std::io::BufReader::new(file);
    let mut head = |n: usize| -> Result<Vec<u8>, String> {
        let mut b = vec![0; n];
        src.read_exact(&mut b)
            .map(|()| b)
            .map_err(|_| bad("truncated"))
    };
    if head(8).ok().as_deref() != Some(MAGIC.as_slice())
        || head(4).ok().as_deref() != Some(FORMAT.to_le_bytes().as_slice())
    {
        return Err(bad("not a cache entry of this vkgate"));
    }
    let key_len = u32::from_le_bytes(head(4)?.try_into().expect("4 bytes")) as usize;
    // A stamps line, a content line and the asset lines, no more: a length
    // beyond that is not a key of this mesh (and is not allocated).
    if key_len > stamps.len() + 128 + MAX_ASSET_LINES {
        return Err(bad("made for other file contents"));
    }
    let made_for = String::from_utf8(head(key_len)?).unwrap_or_default();
    if !made_for.starts_with(stamps) {
        return Err(bad("made for other file contents"));
    }
    let len = u64::from_le_bytes(head(8)?.try_into().expect("8 bytes"));
    let sum = head(32)?;
    let header = (8 + 4 + 4 + key_len + 8 + 32) as u64;
    let payload = file_len.saturating_sub(header);
    if payload < len {
        return Err(bad(&format!("truncated: {payload} of {len} payload bytes")));
    }
    if payload > len {
        return Err(bad(&format!(
            "{} bytes after its {len}-byte payload",
            payload - len
        )));
    }
    // The payload from the file itself, past the header that `src` read
    // (and buffered beyond), hashed in the pieces its buffer reads.
    let mut file = src.into_inner();
    file.seek(std::io::SeekFrom::Start(header))
        .map_err(|e| format!("{}: {e}", entry.display()))?;
    let mut payload = std::io::BufReader::with_capacity(
        1 << 20,
        Hashing {
            src: file.take(len),
            hash: blake3::Hasher::new(),
        },
    );
    let decoded = decode(&mut payload, len);
    // The rest of the payload, into the checksum: a payload that does not
    // decode is judged by its checksum first (a flipped byte is
    // corruption, whatever it made the decoder say).
    let rest = std::io::copy(&mut payload, &mut std::io::sink());
    let sum_ok = rest.is_ok() && payload.into_inner().hash.finalize().as_bytes()[..] == sum[..];
    match (decoded, rest) {
        _ if !sum_ok => Err(bad("its checksum does not match: corrupt")),
        (Ok(_), Ok(n)) if n > 0 => Err(bad(&format!("{n} bytes after the scene"))),
        (Ok(scene), _) => Ok(Some((scene, made_for))),
        (Err(e), _) => Err(bad(&e)),
    }
}

fn write_entry(dir: &Path, entry: &Path, key: &str, scene: &Scene) -> Result<(), String> {
    let payload = encode(scene).map_err(|e| format!("{}: {e}", entry.display()))?;
    write_payload(dir, entry, key, &payload)
}

/// Writes the entry of `payload` under `key`: its header, then it.
fn write_payload(dir: &Path, entry: &Path, key: &str, payload: &[u8]) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    // Unique per writer, threads of one process included: two writers of
    // one entry never share a temporary file (the rename is atomic).
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = entry.with_extension(format!("tmp.{}.{n}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        f.write_all(MAGIC)?;
        f.write_all(&FORMAT.to_le_bytes())?;
        f.write_all(&(key.len() as u32).to_le_bytes())?;
        f.write_all(key.as_bytes())?;
        f.write_all(&(payload.len() as u64).to_le_bytes())?;
        f.write_all(blake3::hash(payload).as_bytes())?;
        f.write_all(payload)?;
        f.into_inner()?.sync_all()?;
        std::fs::rename(&tmp, entry)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", entry.display())
    })
}

/// What postcard reads at once into its scratch buffer while it decodes a
/// payload from the entry's file: a bulk array's chunk, a name. A longer
/// length does not decode (and allocates nothing).
const CHUNK_BYTES: usize = 1 << 20;

/// The payload: the scene in postcard (serde; its wire format is specified
/// and stable since 1.0) through the remote derives below, which mirror the
/// renderer's types here rather than put the cache's format into the
/// renderer: a field added to one of them fails to compile here until the
/// payload says how it is kept. The bulk arrays (vertices, indices, mip
/// levels) are kept as byte strings ([`bulk`]), not item by item.
fn encode(s: &Scene) -> Result<Vec<u8>, String> {
    #[derive(Serialize)]
    struct Payload<'a>(#[serde(with = "SceneDef")] &'a Scene);
    postcard::to_allocvec(&Payload(s)).map_err(|e| format!("it does not encode: {e}"))
}

/// The scene of the `len`-byte payload read from `src`, checked
/// ([`check`]); what follows the scene in `src` is not read. postcard
/// reads `src` through a buffer of [`CHUNK_BYTES`] rather than a slice of
/// the whole payload (read whole first, the seed's arrays decoded 45%
/// slower: fresh pages, zeroed by the kernel, then copied again). A byte
/// length beyond that buffer does not decode, a sequence of
/// structures allocates as its items come (serde's `Vec` reserves at most
/// 1 MiB on its stated length), and a bulk array only as far as `len`
/// could hold it ([`RESERVABLE`]): a corrupt length allocates nothing
/// large.
fn decode(src: impl Read, len: u64) -> Result<Scene, String> {
    #[derive(Deserialize)]
    struct Payload(#[serde(with = "SceneDef")] Scene);
    let mut scratch = vec![0; CHUNK_BYTES];
    RESERVABLE.set(len);
    let decoded = postcard::from_io((src, &mut scratch[..]));
    RESERVABLE.set(0);
    let why = REFUSED.take();
    let (Payload(scene), _) = decoded.map_err(|e| match why {
        Some(why) => why.to_owned(),
        None => format!("it does not decode: {e}"),
    })?;
    check(&scene)?;
    Ok(scene)
}

thread_local! {
    /// While [`decode`] runs on this thread, the payload bytes that its
    /// bulk arrays may still allocate for: each is allocated whole on the
    /// length it states only while the payload could hold that many items
    /// (and a longer one does not decode), so a corrupt length allocates
    /// nothing beyond the entry's size.
    static RESERVABLE: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    /// Why [`bulk`] refused a payload: postcard keeps no message of a
    /// custom error (it is `no_std`), so [`decode`] takes it from here.
    static REFUSED: std::cell::Cell<Option<&'static str>> = const { std::cell::Cell::new(None) };
}

/// What every loader makes sure of and the renderer relies on: each
/// material's texture, each group's material and each index exists.
fn check(s: &Scene) -> Result<(), String> {
    if s.materials.iter().any(|m| m.texture >= s.textures.len()) {
        return Err("a material names a texture it does not hold".into());
    }
    for g in &s.groups {
        if g.material >= s.materials.len() {
            return Err("a group names a material it does not hold".into());
        }
        // `max` rather than `any`: it vectorises (24M indices on the seed).
        let top = g.indices.iter().copied().max();
        if top.is_some_and(|i| i as usize >= g.vertices.len()) {
            return Err("an index beyond its vertices".into());
        }
    }
    Ok(())
}

/// What the entry's file yields past its header: the payload, hashed as it
/// is read.
struct Hashing<R> {
    src: R,
    hash: blake3::Hasher,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.src.read(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "Scene")]
struct SceneDef {
    #[serde(with = "AabbDef")]
    bounds: Aabb,
    #[serde(with = "textures")]
    textures: Vec<Texture>,
    #[serde(with = "materials")]
    materials: Vec<Material>,
    #[serde(with = "groups")]
    groups: Vec<DrawGroup>,
    /// Not kept: the load that serves the entry sets them (the assets from
    /// the entry's key).
    #[serde(skip)]
    source: PathBuf,
    #[serde(skip)]
    assets: Vec<PathBuf>,
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "Aabb")]
struct AabbDef {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "Texture")]
struct TextureDef {
    name: String,
    width: u32,
    height: u32,
    #[serde(with = "mips")]
    mips: Vec<Vec<u8>>,
}

/// The sampler through the renderer's own derives (its enums as variant
/// numbers: postcard writes no names).
#[derive(Serialize, Deserialize)]
#[serde(remote = "Material")]
struct MaterialDef {
    name: String,
    texture: usize,
    sampler: SamplerDesc,
    untextured: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "DrawGroup")]
struct DrawGroupDef {
    material: usize,
    #[serde(with = "bulk")]
    vertices: Vec<Vertex>,
    #[serde(with = "bulk")]
    indices: Vec<u32>,
}

/// `#[serde(with)]` for a `Vec` of a type with a remote derive (`with`
/// takes the type itself only): a sequence of its `$def` form.
macro_rules! vec_of {
    ($module:ident, $t:ty, $def:tt) => {
        mod $module {
            use super::*;

            pub fn serialize<S: serde::Serializer>(v: &[$t], s: S) -> Result<S::Ok, S::Error> {
                #[derive(Serialize)]
                struct Item<'a>(#[serde(with = $def)] &'a $t);
                s.collect_seq(v.iter().map(Item))
            }

            pub fn deserialize<'de, D>(d: D) -> Result<Vec<$t>, D::Error>
            where
                D: serde::Deserializer<'de>,
            {
                #[derive(Deserialize)]
                struct Item(#[serde(with = $def)] $t);
                Ok(Vec::<Item>::deserialize(d)?
                    .into_iter()
                    .map(|i| i.0)
                    .collect())
            }
        }
    };
}

vec_of!(textures, Texture, "TextureDef");
vec_of!(materials, Material, "MaterialDef");
vec_of!(groups, DrawGroup, "DrawGroupDef");

/// A texture's levels: a sequence of [`bulk`] arrays of bytes.
mod mips {
    use super::*;

    pub fn serialize<S: serde::Serializer>(levels: &[Vec<u8>], s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Level<'a>(#[serde(with = "bulk")] &'a [u8]);
        s.collect_seq(levels.iter().map(|l| Level(l)))
    }

    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Vec<u8>>, D::Error> {
        #[derive(Deserialize)]
        struct Level(#[serde(with = "bulk")] Vec<u8>);
        Ok(Vec::<Level>::deserialize(d)?
            .into_iter()
            .map(|l| l.0)
            .collect())
    }
}

/// An item of a bulk array, kept as its little-endian bytes.
trait Le: Sized {
    const SIZE: usize;
    fn put(items: &[Self], out: &mut Vec<u8>);
    /// Appends the items of `bytes`, whose length is a multiple of `SIZE`.
    fn get(bytes: &[u8], out: &mut Vec<Self>);
}

impl Le for u8 {
    const SIZE: usize = 1;
    fn put(items: &[u8], out: &mut Vec<u8>) {
        out.extend_from_slice(items);
    }
    fn get(bytes: &[u8], out: &mut Vec<u8>) {
        out.extend_from_slice(bytes);
    }
}

impl Le for u32 {
    const SIZE: usize = 4;
    fn put(items: &[u32], out: &mut Vec<u8>) {
        for i in items {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    fn get(bytes: &[u8], out: &mut Vec<u32>) {
        let item = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
        out.extend(bytes.chunks_exact(4).map(item));
    }
}

/// Its position, then its texture coordinates.
impl Le for Vertex {
    const SIZE: usize = 20;
    fn put(items: &[Vertex], out: &mut Vec<u8>) {
        for v in items {
            for x in v.pos.iter().chain(&v.uv) {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    fn get(bytes: &[u8], out: &mut Vec<Vertex>) {
        out.extend(bytes.chunks_exact(20).map(|b| {
            let f = |i: usize| f32::from_le_bytes(b[i * 4..i * 4 + 4].try_into().expect("4 bytes"));
            Vertex {
                pos: [f(0), f(1), f(2)],
                uv: [f(3), f(4)],
            }
        }));
    }
}

/// `#[serde(with)]` for a bulk array: its length in items, then a
/// sequence of byte strings, each of whole items and at most
/// [`CHUNK_BYTES`] (postcard's scratch buffer holds one). postcard would
/// read a sequence of items one call per number, 4.5x slower on the
/// seed's 4M vertices and 24M indices; and the length, checked against
/// what the payload can hold ([`RESERVABLE`]), lets the array be allocated
/// once (grown chunk by chunk, the seed's cached load peaked 55% higher).
mod bulk {
    use super::{Le, CHUNK_BYTES, REFUSED, RESERVABLE};
    use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
    use serde::ser::{SerializeSeq, SerializeTuple};
    use std::fmt;

    pub fn serialize<T: Le, S: serde::Serializer>(items: &[T], s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(2)?;
        t.serialize_element(&(items.len() as u64))?;
        t.serialize_element(&Chunks(items))?;
        t.end()
    }

    pub fn deserialize<'de, T: Le, D>(d: D) -> Result<Vec<T>, D::Error>
    where
        D: serde::Deserializer<'de>,
    {
        d.deserialize_tuple(2, Array(std::marker::PhantomData))
    }

    /// A custom error that says `why` (through [`REFUSED`]).
    fn refuse<E: de::Error>(why: &'static str) -> E {
        REFUSED.set(Some(why));
        E::custom(why)
    }

    struct Chunks<'a, T>(&'a [T]);

    impl<T: Le> serde::Serialize for Chunks<'_, T> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            struct Bytes<'a>(&'a [u8]);
            impl serde::Serialize for Bytes<'_> {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    s.serialize_bytes(self.0)
                }
            }
            let per = CHUNK_BYTES / T::SIZE;
            let mut seq = s.serialize_seq(Some(self.0.len().div_ceil(per)))?;
            let mut buf = Vec::with_capacity(per * T::SIZE);
            for chunk in self.0.chunks(per) {
                buf.clear();
                T::put(chunk, &mut buf);
                seq.serialize_element(&Bytes(&buf))?;
            }
            seq.end()
        }
    }

    struct Array<T>(std::marker::PhantomData<T>);

    impl<'de, T: Le> Visitor<'de> for Array<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a bulk array")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let n: u64 = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(0, &self))?;
            let left = RESERVABLE.get();
            let bytes = n.checked_mul(T::SIZE as u64).filter(|&b| b <= left);
            let (Some(bytes), Ok(n)) = (bytes, usize::try_from(n)) else {
                return Err(refuse("a length beyond the entry"));
            };
            RESERVABLE.set(left - bytes);
            let mut out = Vec::with_capacity(n);
            seq.next_element_seed(Fill(&mut out, n))?
                .ok_or_else(|| de::Error::invalid_length(1, &self))?;
            if out.len() != n {
                return Err(refuse("a bulk array shorter than it says"));
            }
            Ok(out)
        }
    }

    /// The chunks, appended to the array (of at most `.1` items).
    struct Fill<'a, T>(&'a mut Vec<T>, usize);

    impl<'de, T: Le> DeserializeSeed<'de> for Fill<'_, T> {
        type Value = ();
        fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_seq(self)
        }
    }

    impl<'de, T: Le> Visitor<'de> for Fill<'_, T> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("the chunks of a bulk array")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            while seq
                .next_element_seed(Chunk(&mut *self.0, self.1))?
                .is_some()
            {}
            Ok(())
        }
    }

    /// One chunk, decoded onto the array from postcard's buffer.
    struct Chunk<'a, T>(&'a mut Vec<T>, usize);

    impl<'de, T: Le> DeserializeSeed<'de> for Chunk<'_, T> {
        type Value = ();
        fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_byte_buf(self)
        }
    }

    impl<'de, T: Le> Visitor<'de> for Chunk<'_, T> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a byte string of whole items")
        }
        fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<(), E> {
            if !bytes.len().is_multiple_of(T::SIZE) {
                return Err(refuse("a bulk array's chunk ends inside an item"));
            }
            if self.0.len() + bytes.len() / T::SIZE > self.1 {
                return Err(refuse("a bulk array longer than it says"));
            }
            T::get(bytes, self.0);
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests;
