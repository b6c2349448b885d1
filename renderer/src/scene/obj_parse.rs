//! A streaming Wavefront OBJ parser that reads as tobj 4.0 reads with
//! vkgate's options ([`super::TOBJ_OPTIONS`]: triangulated fans, one index
//! per corner, points and lines dropped).
//!
//! Why not tobj itself: it reads a `String` per line, keeps every face as a
//! 72-byte enum until its object ends and deduplicates corners through a
//! SipHash map. On the seed-scale mesh (890 MB, 4M vertices) that peaks at
//! 2.0× the file's size and parses at about 0.1 GB/s. This parser reads
//! bounded lines from a buffered reader, splits ASCII lines by bytes, keeps
//! a face only as its corners' indices and its output, and deduplicates
//! corners through one slot per position (a map only for UV seams).
//!
//! tobj stays the oracle: tests compare the two on every OBJ of the
//! fixtures and the malformed corpora and on generated text
//! (`obj_parse::tests`). The few places where this parser deliberately
//! differs are listed on [`Deviation`].

use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

/// A corner's missing texture coordinate or normal (tobj's `MISSING_INDEX`,
/// which index 0 and a relative index just before the first element also
/// give).
const MISSING: u32 = u32::MAX;

/// The longest line read (64 MiB): a file with longer lines is not an OBJ
/// anyone wrote, and reading it whole is what streaming must not do.
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// One tobj model: the faces between two `o`/`g`/`usemtl` boundaries, with
/// its own vertices and triangle indices. The vertices are the renderer's
/// (position and UV, the UV as the file writes it: V not yet flipped), so
/// that the loader takes them without a copy (the tests derive tobj's
/// arrays from them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjModel {
    pub name: String,
    /// Index into [`ParsedObj::materials`]; `None` for no (or an unknown)
    /// material.
    pub material_id: Option<usize>,
    pub vertices: Vec<super::Vertex>,
    /// Whether the file had texture coordinates when the model ended (else
    /// every UV is (0, 0), as tobj gives none).
    pub has_texcoords: bool,
    /// With texture coordinates: the vertices whose corner named none
    /// (their UV is (0, 0)). tobj leaves them out of its texcoords.
    pub uv_missing: Vec<u32>,
    pub indices: Vec<u32>,
}

/// What an OBJ file gives: its models in file order and the materials of
/// every library it named.
#[derive(Debug, Default)]
pub struct ParsedObj {
    pub models: Vec<ObjModel>,
    pub materials: Vec<tobj::Material>,
    /// Every `usemtl` statement with a name, in file order.
    pub usemtl: Vec<UseMaterial>,
}

/// A `usemtl` statement.
#[derive(Clone, Debug, PartialEq)]
pub struct UseMaterial {
    /// 1-based.
    pub line: usize,
    pub name: String,
    /// What the name resolved to when the line was read (the libraries
    /// named before it); `None`: no such material yet.
    pub material_id: Option<usize>,
}

/// Why an OBJ cannot be read.
#[derive(Debug)]
pub enum ObjError {
    Read(std::io::Error),
    Utf16,
    /// A statement that cannot be parsed.
    Line {
        line: usize,
        problem: String,
    },
    /// A face corner that names an element the file does not have, found
    /// when its object ends (an OBJ may name vertices before it defines
    /// them).
    Object {
        name: String,
        problem: String,
    },
    /// Where this parser refuses what tobj would accept.
    Deviation {
        line: usize,
        what: Deviation,
    },
}

/// The inputs this parser refuses although tobj reads them; each is a
/// malformed file that tobj reads into a picture the file does not mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Deviation {
    /// A face index past 2³² − 2, or a relative index more than one before
    /// the first element: tobj keeps it as a distinct corner and ignores it
    /// when the file has no texture coordinates (or normals).
    IndexBeyond32Bits,
    /// A line longer than [`MAX_LINE_BYTES`].
    LongLine,
}

impl std::fmt::Display for ObjError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            ObjError::Read(e) => write!(f, "cannot read: {e}"),
            ObjError::Utf16 => write!(f, "utf-16 text is not supported (save as ascii or utf-8)"),
            ObjError::Line { line, problem } => write!(f, "line {line}: {problem}"),
            ObjError::Object { name, problem } => write!(f, "object '{name}': {problem}"),
            ObjError::Deviation { line, what } => match what {
                Deviation::IndexBeyond32Bits => write!(
                    f,
                    "line {line}: face index out of range (beyond 32 bits, or before the first element)"
                ),
                Deviation::LongLine => {
                    write!(f, "line {line}: longer than {MAX_LINE_BYTES} bytes")
                }
            },
        }
    }
}

impl From<std::io::Error> for ObjError {
    fn from(e: std::io::Error) -> Self {
        ObjError::Read(e)
    }
}

/// Parses an OBJ from `reader`. `load_mtl` is called for each `mtllib`, in
/// file order, with the path as written; a library it fails to load is
/// skipped (as tobj does; the caller decides whether that is fatal).
pub fn parse(
    reader: impl BufRead,
    load_mtl: impl FnMut(&Path) -> tobj::MTLLoadResult,
) -> Result<ParsedObj, ObjError> {
    let mut parser = Parser {
        load_mtl,
        state: State {
            name: "unnamed_object".into(),
            ..State::default()
        },
    };
    parser.read(reader)?;
    parser.state.end_model()?;
    let s = parser.state;
    Ok(ParsedObj {
        models: s.models,
        materials: s.materials,
        usemtl: s.usemtl,
    })
}

struct Parser<M> {
    load_mtl: M,
    state: State,
}

impl<M: FnMut(&Path) -> tobj::MTLLoadResult> Parser<M> {
    fn read(&mut self, mut reader: impl BufRead) -> Result<(), ObjError> {
        let mut raw = Vec::with_capacity(256);
        let mut number = 0;
        loop {
            raw.clear();
            let limit = MAX_LINE_BYTES as u64 + 1;
            if std::io::Read::take(&mut reader, limit).read_until(b'\n', &mut raw)? == 0 {
                return Ok(());
            }
            number += 1;
            if raw.len() > MAX_LINE_BYTES {
                return Err(ObjError::Deviation {
                    line: number,
                    what: Deviation::LongLine,
                });
            }
            if number == 1 && (raw.starts_with(&[0xFE, 0xFF]) || raw.starts_with(&[0xFF, 0xFE])) {
                return Err(ObjError::Utf16);
            }
            // As `BufRead::lines` ends a line (which tobj reads with).
            if raw.last() == Some(&b'\n') {
                raw.pop();
                if raw.last() == Some(&b'\r') {
                    raw.pop();
                }
            }
            let line_error = |problem: Problem| match problem {
                Problem::Text(problem) => ObjError::Line {
                    line: number,
                    problem,
                },
                Problem::Deviation(what) => ObjError::Deviation { line: number, what },
                Problem::Object(e) => e,
            };
            if raw.is_ascii() {
                // ASCII is UTF-8, so this never fails.
                let text = std::str::from_utf8(&raw).unwrap_or_default();
                let words = Words::Ascii(text);
                self.statement(number, text, words).map_err(line_error)?;
            } else {
                // Invalid UTF-8 (a Latin-1 name, say) becomes U+FFFD the
                // same way in `newmtl` and `usemtl`, so names still match.
                let text = String::from_utf8_lossy(&raw);
                let words = Words::Unicode(text.split_whitespace());
                self.statement(number, &text, words).map_err(line_error)?;
            }
        }
    }

    /// One line (without its line end). The names of `o`, `g`, `mtllib`
    /// and `usemtl` are the rest of the line, trimmed. tobj differs in two
    /// ways, both misreadings: it keeps an indented line's indent (an
    /// indented `usemtl red` names "usemtl red", so the faces turn white),
    /// and it cuts `mtllib` and `usemtl` at their first space, not white
    /// space (`usemtl<TAB>red` is an error there).
    fn statement<'a>(
        &mut self,
        number: usize,
        line: &'a str,
        mut words: Words<'a>,
    ) -> Result<(), Problem> {
        let line = line.trim_start();
        let s = &mut self.state;
        match words.next() {
            None | Some("#") => Ok(()),
            Some("v") => s.position(words),
            Some("vt") => {
                let [u, v] = floats(&mut words, "texture coordinate")?;
                s.texcoords.extend([u, v]);
                Ok(())
            }
            Some("vn") => {
                floats::<3>(&mut words, "normal")?;
                s.normal_floats += 3;
                Ok(())
            }
            Some("f") => s.face(words),
            // Polylines are not drawn (tobj would read `l a b c` as a face).
            Some("l") => Ok(()),
            Some("o" | "g") => {
                if s.has_faces {
                    s.end_model().map_err(Problem::Object)?;
                }
                let name = line[1..].trim();
                s.name = if name.is_empty() {
                    "unnamed_object".into()
                } else {
                    name.into()
                };
                Ok(())
            }
            Some("mtllib") => {
                // The rest of the line: names may hold spaces.
                let file = line["mtllib".len()..].trim();
                if let Ok((mats, ids)) = (self.load_mtl)(Path::new(file)) {
                    let offset = s.materials.len();
                    s.materials.extend(mats);
                    s.material_ids
                        .extend(ids.into_iter().map(|(name, i)| (name, i + offset)));
                }
                Ok(())
            }
            Some("usemtl") => {
                let name = line["usemtl".len()..].trim();
                if name.is_empty() {
                    return Err(Problem::Text("usemtl names no material".into()));
                }
                let id = s.material_ids.get(name).copied();
                s.usemtl.push(UseMaterial {
                    line: number,
                    name: name.to_string(),
                    material_id: id,
                });
                // Each material's faces are a model of their own.
                if s.material_id != id && s.has_faces {
                    s.end_model().map_err(Problem::Object)?;
                }
                s.material_id = id;
                Ok(())
            }
            Some(_) => Ok(()),
        }
    }
}

/// Why a line failed.
enum Problem {
    Text(String),
    Deviation(Deviation),
    /// Ending the model before it (at `o`, `g` or `usemtl`) failed.
    Object(ObjError),
}

/// A line's words: split by bytes when the line is ASCII (the common case,
/// and much faster), else as `str::split_whitespace` splits (as tobj does).
enum Words<'a> {
    Ascii(&'a str),
    Unicode(std::str::SplitWhitespace<'a>),
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        match self {
            Words::Unicode(w) => w.next(),
            Words::Ascii(rest) => {
                // The ASCII characters that Unicode calls white space:
                // \t \n \v \f \r and space (not `u8::is_ascii_whitespace`,
                // which leaves out \v).
                let space = |b: &u8| matches!(b, b'\t'..=b'\r' | b' ');
                let bytes = rest.as_bytes();
                let start = bytes.iter().position(|b| !space(b))?;
                let len = bytes[start..]
                    .iter()
                    .position(space)
                    .unwrap_or(bytes.len() - start);
                let word = &rest[start..start + len];
                *rest = &rest[start + len..];
                Some(word)
            }
        }
    }
}

/// The next `N` words as floats (as `f32::from_str` reads them, as tobj
/// does); words after them are ignored.
fn floats<const N: usize>(words: &mut Words, what: &str) -> Result<[f32; N], Problem> {
    let mut out = [0.0; N];
    for (i, slot) in out.iter_mut().enumerate() {
        let word = words
            .next()
            .ok_or_else(|| Problem::Text(format!("{what} needs {N} numbers, found {i}")))?;
        *slot = word
            .parse()
            .map_err(|_| Problem::Text(format!("{what}: '{word}' is not a number")))?;
    }
    Ok(out)
}

#[derive(Default)]
struct State {
    /// Every `v`, `vt` (all the file has so far), and how many floats of
    /// normals and vertex colours (checked against, never used).
    positions: Vec<f32>,
    texcoords: Vec<f32>,
    normal_floats: usize,
    colour_floats: usize,
    materials: Vec<tobj::Material>,
    material_ids: HashMap<String, usize>,
    models: Vec<ObjModel>,
    usemtl: Vec<UseMaterial>,
    /// The model being read: its name and material (both carry over to the
    /// next model, as in tobj), whether it has faces (points and lines
    /// count), its distinct corners in first-use order and its indices.
    name: String,
    material_id: Option<usize>,
    has_faces: bool,
    corners: Vec<[u32; 3]>,
    indices: Vec<u32>,
    dedup: Dedup,
    /// The face being read (reused).
    face: Vec<[u32; 3]>,
}

impl State {
    /// `v x y z [w | r g b]`.
    fn position(&mut self, mut words: Words) -> Result<(), Problem> {
        let mut xyz: [f32; 3] = floats(&mut words, "position")?;
        let extra = [words.next(), words.next(), words.next(), words.next()];
        match extra {
            [None, ..] => {}
            [Some(w), None, ..] => {
                // A homogeneous w divides x, y and z.
                let w: f32 = w
                    .parse()
                    .map_err(|_| Problem::Text(format!("position w: '{w}' is not a number")))?;
                if w == 0.0 {
                    return Err(Problem::Text("position w is 0".into()));
                }
                xyz.iter_mut().for_each(|c| *c /= w);
            }
            [Some(_), Some(_), None, _] => {
                return Err(Problem::Text(
                    "position has 5 numbers (expected 3, 4 or 6)".into(),
                ))
            }
            [Some(_), Some(_), Some(_), Some(_)] => {
                return Err(Problem::Text(
                    "position has more than 6 numbers (expected 3, 4 or 6)".into(),
                ))
            }
            [Some(r), Some(g), Some(b), None] => {
                // tobj keeps the colours up to the first that is not a
                // number; only their count matters here.
                self.colour_floats += [r, g, b]
                    .iter()
                    .take_while(|c| c.parse::<f32>().is_ok())
                    .count();
            }
        }
        self.positions.extend(xyz);
        Ok(())
    }

    /// `f c c c ...`: triangulated as a fan, as tobj does; a face of one
    /// or two corners (a point or a line) is read and dropped.
    fn face(&mut self, words: Words) -> Result<(), Problem> {
        let counts = [
            self.positions.len() / 3,
            self.texcoords.len() / 2,
            self.normal_floats / 3,
        ];
        self.face.clear();
        for word in words {
            self.face.push(corner(word, counts)?);
        }
        self.has_faces = true;
        if self.face.is_empty() {
            return Err(Problem::Text("face with no vertices".into()));
        }
        for i in 2..self.face.len() {
            for c in [self.face[0], self.face[i - 1], self.face[i]] {
                let next = self.corners.len() as u32;
                let (index, new) = self.dedup.index_of(c, next, counts[0]);
                if new {
                    self.corners.push(c);
                }
                self.indices.push(index);
            }
        }
        Ok(())
    }

    /// Ends the model being read: its corners become vertices, each checked
    /// against what the file holds now.
    fn end_model(&mut self) -> Result<(), ObjError> {
        let corners = std::mem::take(&mut self.corners);
        let object = |problem: String| ObjError::Object {
            name: self.name.clone(),
            problem,
        };
        let with_uv = !self.texcoords.is_empty();
        let mut vertices = Vec::with_capacity(corners.len());
        let mut uv_missing = vec![];
        let written = |i: u32| match i {
            MISSING => "0".to_string(),
            i => (i as u64 + 1).to_string(),
        };
        for (i, &[v, vt, vn]) in corners.iter().enumerate() {
            let Some(&[x, y, z]) = element(&self.positions, v, 3) else {
                return Err(object(format!(
                    "vertex {} out of range ({} positions)",
                    written(v),
                    self.positions.len() / 3
                )));
            };
            let mut uv = [0.0; 2];
            if with_uv && vt == MISSING {
                uv_missing.push(i as u32);
            } else if with_uv {
                let Some(&[u, v]) = element(&self.texcoords, vt, 2) else {
                    return Err(object(format!(
                        "texture coordinate {} out of range ({} texture coordinates)",
                        written(vt),
                        self.texcoords.len() / 2
                    )));
                };
                uv = [u, v];
            }
            if self.normal_floats > 0 && vn != MISSING && !fits(self.normal_floats, vn, 3) {
                return Err(object(format!(
                    "normal {} out of range ({} normals)",
                    written(vn),
                    self.normal_floats / 3
                )));
            }
            if self.colour_floats > 0 && !fits(self.colour_floats, v, 3) {
                return Err(object(format!(
                    "vertex {} has no colour (the file gives some vertices colours)",
                    written(v)
                )));
            }
            vertices.push(super::Vertex { pos: [x, y, z], uv });
        }
        self.models.push(ObjModel {
            name: self.name.clone(),
            material_id: self.material_id,
            vertices,
            has_texcoords: with_uv,
            uv_missing,
            indices: std::mem::take(&mut self.indices),
        });
        self.has_faces = false;
        self.dedup.next_model();
        Ok(())
    }
}

/// Whether element `index` of `width` floats lies within `len` floats
/// (checked: an index near 2³² overflows a 32-bit `usize`).
fn fits(len: usize, index: u32, width: usize) -> bool {
    (index as usize)
        .checked_mul(width)
        .and_then(|start| start.checked_add(width))
        .is_some_and(|end| end <= len)
}

/// Element `index` of `width` floats, if `data` holds it.
fn element(data: &[f32], index: u32, width: usize) -> Option<&[f32]> {
    fits(data.len(), index, width).then(|| {
        let start = index as usize * width;
        &data[start..start + width]
    })
}

/// A face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, as tobj reads it:
/// 1-based, negative counts back from the elements so far, 0 (and a
/// relative index just before the first element) means missing.
fn corner(word: &str, counts: [usize; 3]) -> Result<[u32; 3], Problem> {
    let mut out = [MISSING; 3];
    for (i, part) in word.split('/').enumerate() {
        if part.is_empty() {
            continue;
        }
        let bad = || {
            Problem::Text(format!(
                "face corner '{word}' is not v, v/vt, v//vn or v/vt/vn"
            ))
        };
        if i >= 3 {
            return Err(bad());
        }
        let x: isize = part.parse().map_err(|_| bad())?;
        // tobj's arithmetic: wrapping to usize::MAX is "missing".
        let index = if x < 0 {
            (counts[i] as isize + x) as usize
        } else {
            (x - 1) as usize
        };
        out[i] = match index {
            usize::MAX => MISSING,
            i if i < MISSING as usize => i as u32,
            _ => return Err(Problem::Deviation(Deviation::IndexBeyond32Bits)),
        };
    }
    Ok(out)
}

/// Corner deduplication within a model (tobj's `(v, vt, vn)` map): one
/// slot per position holds the first corner that used it, a map holds the
/// rest (UV seams, and corners naming positions not yet read).
struct Dedup {
    /// The current model's number, from 1: slots of earlier models (and
    /// unused ones, 0) are free.
    model: u32,
    slots: Vec<Slot>,
    others: HashMap<[u32; 3], u32>,
}

impl Default for Dedup {
    fn default() -> Self {
        Dedup {
            model: 1,
            slots: vec![],
            others: HashMap::new(),
        }
    }
}

#[derive(Clone, Copy, Default)]
struct Slot {
    /// 0: never used (models count from 1).
    model: u32,
    vt: u32,
    vn: u32,
    index: u32,
}

impl Dedup {
    /// The vertex index of `corner` in this model: an earlier one's, or
    /// `next` (then `true`). `positions` is how many the file has so far.
    fn index_of(&mut self, corner: [u32; 3], next: u32, positions: usize) -> (u32, bool) {
        let v = corner[0] as usize;
        if v >= self.slots.len() && v < positions {
            self.slots.resize(positions, Slot::default());
        }
        if let Some(slot) = self.slots.get_mut(v) {
            if slot.model == self.model {
                if (slot.vt, slot.vn) == (corner[1], corner[2]) {
                    return (slot.index, false);
                }
            } else if self.others.is_empty() || !self.others.contains_key(&corner) {
                // (A corner met before its position was read lives in
                // `others`; it must keep its index.)
                *slot = Slot {
                    model: self.model,
                    vt: corner[1],
                    vn: corner[2],
                    index: next,
                };
                return (next, true);
            }
        }
        match self.others.entry(corner) {
            std::collections::hash_map::Entry::Occupied(e) => (*e.get(), false),
            std::collections::hash_map::Entry::Vacant(e) => (*e.insert(next), true),
        }
    }

    fn next_model(&mut self) {
        self.others.clear();
        self.model = match self.model.checked_add(1) {
            Some(m) => m,
            None => {
                self.slots.fill(Slot::default());
                1
            }
        };
    }
}

#[cfg(test)]
mod tests;
