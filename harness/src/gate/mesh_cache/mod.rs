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
//! and is trusted only when its key is the wanted one, its length is whole
//! and its checksum holds; otherwise the cache says why (a note) and the
//! mesh is loaded and the entry rebuilt. Entries are written to a temporary
//! file and renamed, so a killed writer leaves no half entry under the name.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use vkgate_renderer::scene::{
    Aabb, DrawGroup, Filter, LoadOptions, Material, MipmapMode, SamplerDesc, Scene, Texture,
    Vertex, Wrap,
};

/// Bumped whenever the loaders or this format change what a scene holds.
/// 2: the stored key names the assets the entry serves.
const FORMAT: u32 = 2;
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
/// The payload is decoded as it is read, checksummed along the way, and
/// the scene is returned only once the checksum matches: no buffer of the
/// whole entry (551 MB for the seed's mesh), whose fresh pages the kernel
/// zeroes, took most of a cached load's time.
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
    let mut src = std::io::BufReader::with_capacity(1 << 20, file);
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
    let mut r = Reader::new(src, len);
    let decoded = decode(&mut r);
    // A payload that does not decode is judged by its checksum first: a
    // flipped byte is corruption, whatever it made the decoder say.
    let sum_ok = r
        .finish()
        .is_ok_and(|h| h.as_bytes().as_slice() == sum.as_slice());
    match decoded {
        _ if !sum_ok => Err(bad("its checksum does not match: corrupt")),
        Ok(scene) => Ok(Some((scene, made_for))),
        Err(e) => Err(bad(&e)),
    }
}

fn write_entry(dir: &Path, entry: &Path, key: &str, scene: &Scene) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let payload = encode(scene);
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
        f.write_all(blake3::hash(&payload).as_bytes())?;
        f.write_all(&payload)?;
        f.into_inner()?.sync_all()?;
        std::fs::rename(&tmp, entry)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", entry.display())
    })
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

/// The payload as it is read: what is left of it, and its checksum so far.
struct Reader<R> {
    src: R,
    left: u64,
    hash: blake3::Hasher,
}

impl<R: Read> Reader<R> {
    fn new(src: R, len: u64) -> Reader<R> {
        Reader {
            src,
            left: len,
            hash: blake3::Hasher::new(),
        }
    }
    fn fill(&mut self, buf: &mut [u8]) -> Result<(), String> {
        if buf.len() as u64 > self.left {
            return Err("truncated".into());
        }
        self.src
            .read_exact(buf)
            .map_err(|_| "truncated".to_string())?;
        self.hash.update(buf);
        self.left -= buf.len() as u64;
        Ok(())
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut b = [0; N];
        self.fill(&mut b)?;
        Ok(b)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.array::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_le_bytes(self.array()?))
    }
    /// A count of `size`-byte items that the rest of the payload can hold.
    fn count(&mut self, size: u64) -> Result<usize, String> {
        let n = self.u64()?;
        usize::try_from(n)
            .ok()
            .filter(|_| n.checked_mul(size).is_some_and(|b| b <= self.left))
            .ok_or_else(|| "a length beyond the entry".to_string())
    }
    fn len(&mut self) -> Result<usize, String> {
        self.count(1)
    }
    fn blob(&mut self) -> Result<Vec<u8>, String> {
        let mut b = vec![0; self.len()?];
        self.fill(&mut b)?;
        Ok(b)
    }
    fn string(&mut self) -> Result<String, String> {
        Ok(String::from_utf8_lossy(&self.blob()?).into_owned())
    }
    /// `n` items of `SIZE` bytes, read a piece at a time (the pieces stay
    /// in the cache) and converted by `item`.
    fn items<const SIZE: usize, T>(
        &mut self,
        n: usize,
        mut item: impl FnMut(&[u8; SIZE]) -> Result<T, String>,
    ) -> Result<Vec<T>, String> {
        let mut out = Vec::with_capacity(n);
        let mut piece = vec![0u8; SIZE * 4096];
        let mut left = n;
        while left > 0 {
            let k = left.min(4096);
            let bytes = &mut piece[..k * SIZE];
            self.fill(bytes)?;
            for c in bytes.chunks_exact(SIZE) {
                out.push(item(c.try_into().expect("SIZE bytes"))?);
            }
            left -= k;
        }
        Ok(out)
    }
    /// The rest read (into the checksum) and the checksum of the whole.
    fn finish(mut self) -> std::io::Result<blake3::Hash> {
        let mut rest = (&mut self.src).take(self.left);
        self.hash.update_reader(&mut rest)?;
        Ok(self.hash.finalize())
    }
}

fn filter_code(f: Filter) -> u8 {
    match f {
        Filter::Nearest => 0,
        Filter::Linear => 1,
    }
}

fn filter_of(c: u8) -> Result<Filter, String> {
    match c {
        0 => Ok(Filter::Nearest),
        1 => Ok(Filter::Linear),
        _ => Err("a bad filter code".into()),
    }
}

fn mipmap_code(m: MipmapMode) -> u8 {
    match m {
        MipmapMode::None => 0,
        MipmapMode::Nearest => 1,
        MipmapMode::Linear => 2,
    }
}

fn mipmap_of(c: u8) -> Result<MipmapMode, String> {
    match c {
        0 => Ok(MipmapMode::None),
        1 => Ok(MipmapMode::Nearest),
        2 => Ok(MipmapMode::Linear),
        _ => Err("a bad mipmap code".into()),
    }
}

fn wrap_code(w: Wrap) -> u8 {
    match w {
        Wrap::Repeat => 0,
        Wrap::MirroredRepeat => 1,
        Wrap::ClampToEdge => 2,
    }
}

fn wrap_of(c: u8) -> Result<Wrap, String> {
    match c {
        0 => Ok(Wrap::Repeat),
        1 => Ok(Wrap::MirroredRepeat),
        2 => Ok(Wrap::ClampToEdge),
        _ => Err("a bad wrap code".into()),
    }
}

fn encode(s: &Scene) -> Vec<u8> {
    let mut w = Writer(Vec::new());
    for v in s.bounds.min.iter().chain(&s.bounds.max) {
        w.f32(*v);
    }
    w.u64(s.textures.len() as u64);
    for t in &s.textures {
        w.bytes(t.name.as_bytes());
        w.u32(t.width);
        w.u32(t.height);
        w.u64(t.mips.len() as u64);
        for m in &t.mips {
            w.bytes(m);
        }
    }
    w.u64(s.materials.len() as u64);
    for m in &s.materials {
        w.bytes(m.name.as_bytes());
        w.u64(m.texture as u64);
        let d = &m.sampler;
        for c in [
            filter_code(d.mag),
            filter_code(d.min),
            mipmap_code(d.mipmap),
            wrap_code(d.wrap_u),
            wrap_code(d.wrap_v),
        ] {
            w.u8(c);
        }
        w.u8(u8::from(m.untextured));
    }
    w.u64(s.groups.len() as u64);
    for g in &s.groups {
        w.u64(g.material as u64);
        w.u64(g.vertices.len() as u64);
        for v in &g.vertices {
            for x in v.pos.iter().chain(&v.uv) {
                w.f32(*x);
            }
        }
        w.u64(g.indices.len() as u64);
        for i in &g.indices {
            w.u32(*i);
        }
    }
    w.0
}

fn decode(r: &mut Reader<impl Read>) -> Result<Scene, String> {
    let mut b = [0f32; 6];
    for v in &mut b {
        *v = r.f32()?;
    }
    let bounds = Aabb {
        min: [b[0], b[1], b[2]],
        max: [b[3], b[4], b[5]],
    };
    let mut textures = vec![];
    for _ in 0..r.len()? {
        let name = r.string()?;
        let (width, height) = (r.u32()?, r.u32()?);
        let mut mips = vec![];
        for _ in 0..r.len()? {
            mips.push(r.blob()?);
        }
        textures.push(Texture {
            name,
            width,
            height,
            mips,
        });
    }
    let mut materials = vec![];
    for _ in 0..r.len()? {
        let name = r.string()?;
        let texture = r.u64()? as usize;
        let sampler = SamplerDesc {
            mag: filter_of(r.u8()?)?,
            min: filter_of(r.u8()?)?,
            mipmap: mipmap_of(r.u8()?)?,
            wrap_u: wrap_of(r.u8()?)?,
            wrap_v: wrap_of(r.u8()?)?,
        };
        let untextured = r.u8()? != 0;
        if texture >= textures.len() {
            return Err("a material names a texture it does not hold".into());
        }
        materials.push(Material {
            name,
            texture,
            sampler,
            untextured,
        });
    }
    let mut groups = vec![];
    for _ in 0..r.len()? {
        let material = r.u64()? as usize;
        let n = r.count(20)?;
        let vertices = r.items::<20, _>(n, |b| {
            let f = |i: usize| f32::from_le_bytes(b[i * 4..i * 4 + 4].try_into().expect("4 bytes"));
            Ok(Vertex {
                pos: [f(0), f(1), f(2)],
                uv: [f(3), f(4)],
            })
        })?;
        let n = r.count(4)?;
        let count = vertices.len();
        let indices = r.items::<4, _>(n, |b| {
            let i = u32::from_le_bytes(*b);
            if i as usize >= count {
                return Err("an index beyond its vertices".into());
            }
            Ok(i)
        })?;
        if material >= materials.len() {
            return Err("a group names a material it does not hold".into());
        }
        groups.push(DrawGroup {
            material,
            vertices,
            indices,
        });
    }
    if r.left != 0 {
        return Err("bytes after the scene".into());
    }
    Ok(Scene {
        source: PathBuf::new(),
        assets: vec![],
        groups,
        materials,
        textures,
        bounds,
    })
}

#[cfg(test)]
mod tests;
