//! The parser against tobj, its oracle: on every OBJ of the fixtures and
//! corpora, and on generated text full of the format's corners.

use super::*;
use proptest::prelude::*;
use std::path::PathBuf;

type Mtl<'a> = &'a dyn Fn(&Path) -> tobj::MTLLoadResult;

/// What tobj reads from `text`, as vkgate's loader has always fed it: invalid
/// UTF-8 replaced, polylines blanked (tobj reads `l a b c` as a face), and
/// the deliberate differences of [`Parser::statement`] applied to its input:
/// lines unindented, `mtllib`/`usemtl` names after any white space.
/// `None` where tobj panics (it overflows on some relative indices).
fn tobj_reads(text: &[u8], mtl: Mtl) -> Option<Result<Tobj, tobj::LoadError>> {
    // The loader has always refused UTF-16 before tobj (which reads it as
    // text with NULs between the letters).
    if text.starts_with(&[0xFE, 0xFF]) || text.starts_with(&[0xFF, 0xFE]) {
        return Some(Err(tobj::LoadError::ReadError));
    }
    let text = String::from_utf8_lossy(text);
    let mut fed = String::new();
    for line in text.split_inclusive('\n') {
        let body = line.trim_end_matches('\n').trim_end_matches('\r');
        let end = &line[body.len()..];
        let body = body.trim_start();
        let mut words = body.split_whitespace();
        match words.next() {
            Some("l") => {}
            Some(kw @ ("usemtl" | "mtllib")) => {
                fed += &format!("{kw} {}", body[kw.len()..].trim());
            }
            _ => fed += body,
        }
        fed += end;
    }
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut fed.as_bytes(), &crate::scene::TOBJ_OPTIONS, |p| mtl(p))
    }))
    .ok()?;
    Some(result.map(|(models, materials)| {
        Tobj {
            models: models
                .into_iter()
                .map(|m| {
                    assert!(m.mesh.face_arities.is_empty(), "tobj left a non-triangle");
                    TobjModel {
                        name: m.name,
                        material_id: m.mesh.material_id,
                        positions: m.mesh.positions,
                        texcoords: m.mesh.texcoords,
                        indices: m.mesh.indices,
                    }
                })
                .collect(),
            materials: materials.unwrap_or_default(),
        }
    }))
}

/// What tobj gives, as the comparison reads it.
struct Tobj {
    models: Vec<TobjModel>,
    materials: Vec<tobj::Material>,
}

/// A model in tobj's layout (compared as Debug text).
#[derive(Debug)]
#[allow(dead_code)]
struct TobjModel {
    name: String,
    material_id: Option<usize>,
    positions: Vec<f32>,
    texcoords: Vec<f32>,
    indices: Vec<u32>,
}

/// A parsed model's `positions` and `texcoords` as tobj lays them out
/// (texture coordinates only for the corners that named one).
fn tobj_layout(m: &ObjModel) -> (Vec<f32>, Vec<f32>) {
    let positions = m.vertices.iter().flat_map(|v| v.pos).collect();
    let texcoords = if m.has_texcoords {
        let missing: std::collections::HashSet<u32> = m.uv_missing.iter().copied().collect();
        (0..m.vertices.len() as u32)
            .filter(|i| !missing.contains(i))
            .flat_map(|i| m.vertices[i as usize].uv)
            .collect()
    } else {
        vec![]
    };
    (positions, texcoords)
}

/// A parsed model in tobj's layout.
fn tobj_model(m: &ObjModel) -> TobjModel {
    let (positions, texcoords) = tobj_layout(m);
    TobjModel {
        name: m.name.clone(),
        material_id: m.material_id,
        positions,
        texcoords,
        indices: m.indices.clone(),
    }
}

/// A material as the comparison sees it: its Debug text, with the
/// parameters vkgate does not read sorted (tobj keeps them in a HashMap,
/// whose order differs between maps).
fn material_text(m: &tobj::Material) -> String {
    let mut m = m.clone();
    let unknown: std::collections::BTreeMap<_, _> =
        std::mem::take(&mut m.unknown_param).into_iter().collect();
    format!("{m:?} {unknown:?}")
}

/// Parses `text` both ways; panics where they disagree. Returns ours.
fn agree(what: &str, text: &[u8], mtl: Mtl) -> Result<ParsedObj, ObjError> {
    let ours = parse(text, |p| mtl(p));
    let theirs = tobj_reads(text, mtl);
    let beyond_32_bits = |e: &ObjError| {
        let ObjError::Deviation {
            line,
            what: Deviation::IndexBeyond32Bits,
        } = e
        else {
            return false;
        };
        // The line must hold a relative index or one past 2^32 - 2.
        let text = String::from_utf8_lossy(text);
        let line = text.split('\n').nth(line - 1).unwrap_or_default();
        line.split(|c: char| c.is_whitespace() || c == '/')
            .filter_map(|w| w.parse::<i128>().ok())
            .any(|i| i < 0 || i > i128::from(u32::MAX) - 1)
    };
    match (&ours, theirs) {
        (Ok(a), Some(Ok(b))) => {
            // As Debug text: NaN equals NaN there, and -0 differs from 0.
            assert_eq!(
                format!("{:?}", a.models.iter().map(tobj_model).collect::<Vec<_>>()),
                format!("{:?}", b.models),
                "{what}: models differ"
            );
            let (ma, mb): (Vec<_>, Vec<_>) = (
                a.materials.iter().map(material_text).collect(),
                b.materials.iter().map(material_text).collect(),
            );
            assert_eq!(ma, mb, "{what}: materials differ");
        }
        (Err(_), Some(Err(_))) => {}
        // tobj panics only on an index overflow, which this parser refuses
        // as beyond 32 bits; and that is the one documented difference that
        // tobj may read without an error.
        (Err(e), None | Some(Ok(_))) if beyond_32_bits(e) => {}
        (ours, theirs) => panic!(
            "{what}: vkgate {:?}, tobj {:?}\n{}",
            ours.as_ref().map(|p| p.models.len()),
            theirs.map(|r| r.map(|p| p.models.len())),
            String::from_utf8_lossy(text)
        ),
    }
    ours
}

/// Material libraries from files beside the OBJ, read as the loader reads
/// them (tobj panics on short colours, which the loader refuses first).
fn mtl_beside(dir: PathBuf) -> impl Fn(&Path) -> tobj::MTLLoadResult {
    move |p| {
        let bytes = std::fs::read(dir.join(p)).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        let text = String::from_utf8_lossy(&bytes);
        let short = text.lines().any(|l| {
            let mut w = l.split_whitespace();
            matches!(w.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) && w.count() < 3
        });
        if short {
            return Err(tobj::LoadError::MaterialParseError);
        }
        tobj::load_mtl_buf(&mut text.as_bytes())
    }
}

fn objs(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            objs(&p, out);
        } else if p.extension().is_some_and(|e| e == "obj") {
            out.push(p);
        }
    }
}

#[test]
fn agrees_with_tobj_on_every_fixture_and_corpus_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    let mut files = vec![];
    objs(&root, &mut files);
    files.sort();
    // The seed-scale mesh is generated (and far too large for a unit test).
    files.retain(|f| std::fs::metadata(f).is_ok_and(|m| m.len() < 50 << 20));
    assert!(files.len() >= 50, "only {} OBJ files found", files.len());
    let (mut read, mut refused) = (0, 0);
    for f in &files {
        let text = std::fs::read(f).unwrap();
        let mtl = mtl_beside(f.parent().unwrap().to_owned());
        match agree(&f.display().to_string(), &text, &mtl) {
            Ok(_) => read += 1,
            Err(_) => refused += 1,
        }
    }
    // Most of the corpus reads; some of it must not.
    assert!(read > 30 && refused > 5, "{read} read, {refused} refused");
}

fn two_materials(p: &Path) -> tobj::MTLLoadResult {
    match p.to_str() {
        Some("m.mtl") => {
            tobj::load_mtl_buf(&mut "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n".as_bytes())
        }
        Some("n.mtl") => tobj::load_mtl_buf(&mut "newmtl b\nKd 0 0 1\n".as_bytes()),
        _ => Err(tobj::LoadError::OpenFileFailed),
    }
}

fn parsed(text: &str) -> ParsedObj {
    agree("text", text.as_bytes(), &two_materials).expect("parses")
}

fn refused(text: &str) -> String {
    agree("text", text.as_bytes(), &two_materials)
        .expect_err("refused")
        .to_string()
}

#[test]
fn quads_and_polygons_are_fans_and_corners_are_shared() {
    let p = parsed("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4\nf 1 3 5\n");
    let m = &p.models[0];
    assert_eq!(m.indices, [0, 1, 2, 0, 2, 3, 0, 2, 4]);
    assert_eq!(m.vertices.len(), 5);
    let p = parsed("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 1\nf 1/1 2/1 3/1\nf 1/2 2/1 3/1\n");
    // A UV seam: position 1 with a second texture coordinate is a new vertex.
    assert_eq!(p.models[0].indices, [0, 1, 2, 3, 1, 2]);
    assert_eq!(
        tobj_layout(&p.models[0]).1,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    );
}

#[test]
fn relative_and_forward_indices() {
    let p = parsed("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\n");
    assert_eq!(p.models[0].indices, [0, 1, 2]);
    // A face may name a vertex its object defines later.
    let p = parsed("f 1 2 3\nf 3 2 1\nv 0 0 0\nv 1 0 0\nv 1 1 0\n");
    assert_eq!(p.models[0].indices, [0, 1, 2, 2, 1, 0]);
    // But not one that comes after its object ended.
    assert!(
        refused("f 1 2 3\no next\nv 0 0 0\nv 1 0 0\nv 1 1 0\n").contains("vertex 1 out of range")
    );
}

#[test]
fn models_split_at_objects_and_materials() {
    let p = parsed(concat!(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\n",
        "o first\nusemtl a\nf 1 2 3\nusemtl b\nf 1 2 3\nusemtl b\nf 3 2 1\n",
        "g\nf 1 2 3\nusemtl zz\n",
    ));
    let names: Vec<_> = p
        .models
        .iter()
        .map(|m| (m.name.as_str(), m.material_id, m.indices.len()))
        .collect();
    assert_eq!(
        names,
        [
            ("first", Some(0), 3),
            ("first", Some(1), 6),
            ("unnamed_object", Some(1), 3),
            ("unnamed_object", None, 0),
        ]
    );
    let last = p.usemtl.last().unwrap();
    assert_eq!(
        (last.line, last.name.as_str(), last.material_id),
        (14, "zz", None)
    );
}

#[test]
fn a_later_library_overrides_a_name() {
    let p = parsed("mtllib m.mtl\nmtllib n.mtl\nv 0 0 0\nusemtl b\nf 1 1 1\n");
    assert_eq!(p.materials.len(), 3);
    assert_eq!(p.models[0].material_id, Some(2));
}

#[test]
fn w_divides_and_colours_are_counted() {
    let p = parsed("v 2 4 6 2\nv 0 0 0\nv 1 1 1\nf 1 2 3\n");
    assert_eq!(p.models[0].vertices[0].pos, [1.0, 2.0, 3.0]);
    parsed("v 2 4 6 1 1 1\nv 0 0 0 1 1 1\nv 1 1 1 0 0 0\nf 1 2 3\n");
    assert!(refused("v 1 2 3 0\n").contains("w is 0"));
    assert!(refused("v 1 2 3 4 5\n").contains("5 numbers"));
    // Vertex 1 has no colour while others have.
    assert!(refused("v 0 0 0\nv 0 0 0 1 1 1\nv 0 0 0 1 1 1\nf 1 2 3\n").contains("no colour"));
}

#[test]
fn bad_statements_name_their_line() {
    assert_eq!(
        refused("v 0 0 0\nv 1 x 0\n"),
        "line 2: position: 'x' is not a number"
    );
    assert_eq!(
        refused("\n\nvt 1\n"),
        "line 3: texture coordinate needs 2 numbers, found 1"
    );
    assert!(refused("v 0 0 0\nf 1/2/3/4 1 1\n").starts_with("line 2: face corner '1/2/3/4'"));
    assert!(refused("f\n").contains("face with no vertices"));
    assert!(refused("usemtl\n").contains("usemtl names no material"));
    assert!(
        refused("v 0 0 0\nvt 0 0\nf 1/5 1/1 1/1\n").contains("texture coordinate 5 out of range")
    );
}

#[test]
fn points_lines_and_polylines_are_dropped() {
    let p = parsed("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1\nf 1 2\nl 1 2 3\no x\n");
    assert_eq!(p.models.len(), 2, "the points made a (empty) model");
    assert!(p.models.iter().all(|m| m.indices.is_empty()));
}

#[test]
fn indented_and_tab_separated_names_read_as_meant() {
    let p = parsed("mtllib\tm.mtl\n  v 0 0 0\n  usemtl\tb\n\tf 1 1 1\n   g  two words \r\n");
    assert_eq!(p.models[0].material_id, Some(1));
    assert_eq!(p.models[1].name, "two words");
}

#[test]
fn utf16_long_lines_and_huge_indices_are_refused() {
    let utf16 = agree("utf-16", b"\xff\xfev\x000\x00", &two_materials);
    assert!(utf16.is_err_and(|e| matches!(e, ObjError::Utf16)));
    assert!(refused("v 0 0 0\nf 1/4294967296 1 1\n").contains("beyond 32 bits"));
    let long = format!("# {}\n", "x".repeat(MAX_LINE_BYTES));
    assert!(parse(long.as_bytes(), two_materials)
        .is_err_and(|e| e.to_string() == format!("line 1: longer than {MAX_LINE_BYTES} bytes")));
}

#[test]
fn invalid_utf8_and_unicode_spaces_take_the_slow_path_alike() {
    let p = parsed("v\u{a0}0 0 0\nv 1 0 0\nv 1 1 0\no caf\u{e9}\nf 1\u{2003}2 3\n");
    assert_eq!(p.models[0].indices, [0, 1, 2]);
    assert_eq!(p.models[0].name, "caf\u{e9}");
    let p = agree(
        "latin-1",
        b"o caf\xe9\r\r\nv 0 0 0\r\nf 1 1 1\r",
        &two_materials,
    )
    .unwrap();
    assert_eq!(p.models[0].name, "caf\u{fffd}");
}

/// Picks from `common`, or from `rare` once in `1 + 1/noise` (never
/// without noise).
fn mostly(
    common: &[&'static str],
    rare: &[&'static str],
    noise: u32,
) -> BoxedStrategy<&'static str> {
    if noise == 0 {
        return prop::sample::select(common.to_vec()).boxed();
    }
    prop_oneof![
        100 => prop::sample::select(common.to_vec()),
        noise => prop::sample::select(rare.to_vec()),
    ]
    .boxed()
}

/// One generated OBJ line: every statement, well formed, and badly so
/// with `noise` (in a hundred), with the separators, indents and numbers
/// that trip parsers.
fn line(noise: u32) -> impl Strategy<Value = String> {
    let mostly = |common, rare| mostly(common, rare, noise);
    let num = mostly(
        &[
            "0", "1", "-1", "0.5", "2.5e1", "+.5", "1.", "-0", "7", "1e-3",
        ],
        &["nan", "inf", "abc", "1e", "0x1", "--1"],
    );
    let idx = mostly(
        &["1", "2", "3", "-1", "-2", "-3", "+2", "02"],
        &["4", "5", "9", "-6", "-9", "0", "x", "", "1.5"],
    );
    let corner = (
        idx.clone(),
        prop::option::of(idx.clone()),
        prop::option::of(idx),
        mostly(&[""], &["/", "/7"]),
    )
        .prop_map(|(v, t, n, tail)| match (t, n) {
            (None, None) => format!("{v}{tail}"),
            (Some(t), None) => format!("{v}/{t}{tail}"),
            (t, Some(n)) => format!("{v}/{}/{n}{tail}", t.unwrap_or("")),
        });
    let nums = |n| prop::collection::vec(num.clone(), n);
    let words = |kw: &'static str, n| nums(n).prop_map(move |v| format!("{kw} {}", v.join(" ")));
    let faces =
        |n| prop::collection::vec(corner.clone(), n).prop_map(|c| format!("f {}", c.join(" ")));
    let mut statements: Vec<(u32, BoxedStrategy<String>)> = vec![
        (6, words("v", 3..4).boxed()),
        (1, words("v", 4..5).boxed()),
        (3, words("vt", 2..3).boxed()),
        (2, words("vn", 3..4).boxed()),
        (10, faces(3..6).boxed()),
        (1, faces(1..3).boxed()),
        (
            2,
            mostly(&["o", "g", "o a", "g b c"], &["o caf\u{e9}", "g\u{a0}x"])
                .prop_map(str::to_string)
                .boxed(),
        ),
        (
            3,
            mostly(
                &["usemtl a", "usemtl b", "usemtl zz"],
                &["usemtl", "usemtl\ta"],
            )
            .prop_map(str::to_string)
            .boxed(),
        ),
        (
            1,
            mostly(&["mtllib m.mtl", "mtllib n.mtl"], &["mtllib none.mtl"])
                .prop_map(str::to_string)
                .boxed(),
        ),
        (
            1,
            mostly(
                &["l 1 2 3", "# f 1 2 3", "s 1", ""],
                &["#", "vp 1", "f\u{2003}1 2 3"],
            )
            .prop_map(str::to_string)
            .boxed(),
        ),
    ];
    if noise > 0 {
        // Statements of the wrong length.
        statements.extend([
            (1, words("v", 2..8).boxed()),
            (1, words("vt", 1..4).boxed()),
            (1, words("vn", 1..4).boxed()),
            (1, faces(0..1).boxed()),
        ]);
    }
    let statement = prop::strategy::Union::new_weighted(statements);
    let indent = mostly(&[""], &[" ", "\t"]);
    let space = mostly(&[" "], &["  ", "\t", "\u{a0}", "\x0b"]);
    (indent, statement, space).prop_map(|(i, s, sp)| format!("{i}{}", s.replace(' ', sp)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn agrees_with_tobj_on_generated_text(
        lines in prop_oneof![
            prop::collection::vec(line(0), 0..40),
            prop::collection::vec(line(1), 0..40),
            prop::collection::vec(line(10), 0..20),
        ],
        preamble in 0..3usize,
        ends in prop::collection::vec(mostly(&["\n"], &["\r\n", "\r\r\n", "\r"], 20), 64),
        last_end in any::<bool>(),
        latin1 in any::<bool>(),
    ) {
        // Elements first, so that most faces have something to name: all
        // kinds, or positions and texture coordinates, or positions only
        // (where tobj ignores a corner's vt and vn).
        let v = ["v 0 0 0", "v 1 0 0", "v 1 1 0", "v 0 1 0"];
        let vt = ["vt 0 0", "vt 1 1", "vt 1 0", "vt 0 1"];
        let vn = ["vn 0 0 1", "vn 0 1 0", "vn 1 0 0"];
        let start: Vec<&str> = match preamble {
            0 => [&v[..], &vt, &vn].concat(),
            1 => [&v[..], &vt].concat(),
            _ => v.to_vec(),
        };
        let mut text = String::new();
        for (i, l) in start.iter().copied().chain(lines.iter().map(String::as_str)).enumerate() {
            text += l;
            text += ends[i % ends.len()];
        }
        if !last_end {
            text.truncate(text.trim_end_matches(['\r', '\n']).len());
        }
        let mut bytes = text.into_bytes();
        if latin1 {
            // é as Latin-1: invalid UTF-8.
            let e = "\u{e9}".as_bytes();
            while let Some(i) = bytes.windows(2).position(|w| w == e) {
                bytes.splice(i..i + 2, [0xe9]);
            }
        }
        agree("generated", &bytes, &two_materials).ok();
    }
}
