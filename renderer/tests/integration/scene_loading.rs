//! Scene loading against the real fixtures and the malformed corpora.
//! Only files inside the repository are used (CI clones nothing else).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use vkgate_renderer::scene::confine::Confinement;
use vkgate_renderer::scene::{
    load_texture_file, Filter, LoadOptions, MipmapMode, SamplerDesc, Scene, SceneError,
    TextureLimits, Vertex, Wrap,
};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(rel)
}

fn load(rel: &str) -> Scene {
    let path = fixture(rel);
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(rel: &str) -> String {
    match Scene::load(&fixture(rel)) {
        Ok(s) => panic!(
            "{rel} loaded ({} triangles) but should not",
            s.triangle_count()
        ),
        Err(e) => e.to_string(),
    }
}

/// Every triangle corner, in file order.
fn corners(s: &Scene) -> Vec<Vertex> {
    s.groups
        .iter()
        .flat_map(|g| g.indices.iter().map(|&i| g.vertices[i as usize]))
        .collect()
}

#[test]
fn mask_obj_and_gltf_agree() {
    let start = Instant::now();
    let obj = load("mask/mask.obj");
    let gltf = load("mask/mask.gltf");
    assert_eq!(obj.triangle_count(), 100_000);
    assert_eq!(gltf.triangle_count(), 100_000);
    assert_eq!((obj.groups.len(), gltf.groups.len()), (1, 1));
    assert_eq!(
        (obj.textures[0].width, gltf.textures[0].width),
        (1024, 1024)
    );
    assert_eq!(
        obj.textures[0].mips, gltf.textures[0].mips,
        "same texture, same chain"
    );
    assert_eq!(obj.materials[0].sampler, SamplerDesc::DEFAULT);
    let g = gltf.materials[0].sampler;
    assert_eq!(
        (g.mag, g.min, g.mipmap),
        (Filter::Linear, Filter::Linear, MipmapMode::Linear)
    );
    assert_eq!((g.wrap_u, g.wrap_v), (Wrap::ClampToEdge, Wrap::ClampToEdge));

    // The OBJ was written with 6 decimals, so positions agree to 5e-7 and
    // UVs likewise; tolerance: 1e-5 of the bounds' largest extent (positions)
    // and 1e-5 of the unit UV square.
    let extent = (0..3)
        .map(|c| gltf.bounds.max[c] - gltf.bounds.min[c])
        .fold(0.0f32, f32::max);
    let (pos_tol, uv_tol) = (1e-5 * extent, 1e-5);
    for c in 0..3 {
        assert!((obj.bounds.min[c] - gltf.bounds.min[c]).abs() <= pos_tol);
        assert!((obj.bounds.max[c] - gltf.bounds.max[c]).abs() <= pos_tol);
    }
    let (a, b) = (corners(&obj), corners(&gltf));
    assert_eq!(a.len(), b.len());
    for (n, (p, q)) in a.iter().zip(&b).enumerate() {
        let dp = (0..3)
            .map(|c| (p.pos[c] - q.pos[c]).abs())
            .fold(0.0, f32::max);
        let du = (0..2)
            .map(|c| (p.uv[c] - q.uv[c]).abs())
            .fold(0.0, f32::max);
        assert!(
            dp <= pos_tol && du <= uv_tol,
            "corner {n}: obj {p:?} gltf {q:?}"
        );
    }
    // Budget for the dev profile (deps optimised), generous for shared CI.
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn mask_4k_gltf_references_the_original_texture() {
    // Parse only (4096² decode is for large-scale work, not this suite): a
    // tight limit rejects the texture from its header, naming its size.
    let opts = LoadOptions {
        textures: TextureLimits {
            max_width: 1024,
            max_height: 1024,
            ..TextureLimits::default()
        },
        ..LoadOptions::default()
    };
    let e = Scene::load_with(&fixture("mask/mask-4k.gltf"), &opts)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("Image_0.jpg") && e.contains("4096x4096"), "{e}");
}

#[test]
fn box_textured_samplers() {
    let gltf = load("box/glTF/BoxTextured.gltf");
    let glb = load("box/glTF-Binary/BoxTextured.glb");
    for s in [&gltf, &glb] {
        assert_eq!(s.triangle_count(), 12);
        assert_eq!(s.textures.len(), 1);
        let max_u = corners(s).iter().map(|v| v.uv[0]).fold(0.0, f32::max);
        assert!((max_u - 6.0).abs() < 1e-4, "UVs reach 6, got {max_u}");
    }
    let s = gltf.materials[0].sampler;
    assert_eq!(
        (s.wrap_u, s.wrap_v),
        (Wrap::MirroredRepeat, Wrap::ClampToEdge)
    );
    let s = glb.materials[0].sampler;
    assert_eq!((s.wrap_u, s.wrap_v), (Wrap::Repeat, Wrap::Repeat));
    assert!(
        glb.textures[0].name.contains("#image0"),
        "{}",
        glb.textures[0].name
    );
    // Same PNG, embedded or not.
    assert_eq!(gltf.textures[0].mips, glb.textures[0].mips);
}

#[test]
fn spider_multimaterial_with_windows_paths() {
    let s = load("malformed/spider-multimaterial-obj/spider.obj");
    // 5 materials defined, 4 used (Brusttex is not): one group each.
    assert_eq!(s.groups.len(), 4);
    assert_eq!(s.materials.len(), 4);
    assert_eq!(s.textures.len(), 4);
    assert_eq!(s.triangle_count(), 1368);
    let mut names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    names.sort_unstable();
    assert_eq!(names, ["Augentex", "BeinTex", "HLeibTex", "Skin"]);
    for t in &s.textures {
        assert!(
            t.name.ends_with(".jpg") && !t.name.contains('\\'),
            "{}",
            t.name
        );
        assert!(t.width > 1);
    }
}

/// Every file of the corpora: loaded, or rejected with a message naming it;
/// never a panic (the loader contains its own, but a panic escaping it would
/// fail here with the file named).
#[test]
fn every_malformed_file_loads_or_names_itself() {
    let mut files = Vec::new();
    walk(&fixture("malformed"), &mut files);
    assert!(files.len() > 80, "corpus incomplete: {} files", files.len());
    let mut report = Vec::new();
    for f in &files {
        let name = f.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let outcome = std::panic::catch_unwind(|| {
            let start = Instant::now();
            let scene = Scene::load(f).map(|s| s.triangle_count());
            let image = matches!(f.extension().and_then(|e| e.to_str()), Some("png" | "jpg"))
                .then(|| load_texture_file(f, name, &TextureLimits::default()).map(|t| t.width));
            (scene, image, start.elapsed())
        });
        let Ok((scene, image, elapsed)) = outcome else {
            panic!("{} panicked", f.display());
        };
        assert!(
            elapsed < Duration::from_secs(5),
            "{} took {elapsed:?}",
            f.display()
        );
        match scene {
            Ok(n) => report.push(format!("ok   {name}: {n} triangles")),
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains(name), "message does not name {name}: {msg}");
                assert_eq!(e.path, *f);
                report.push(format!("err  {msg}"));
            }
        }
        if let Some(Err(e)) = image {
            report.push(format!("     texture {name}: {e}"));
        }
    }
    // `cargo test -- --nocapture` shows what each file did.
    println!("{}", report.join("\n"));
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn assert_rejected(rel: &str, fragments: &[&str]) {
    let msg = load_err(rel);
    for f in fragments {
        assert!(msg.contains(f), "{rel}: expected '{f}' in: {msg}");
    }
}

#[test]
fn own_malformed_files_give_specific_errors() {
    let v = "malformed/vkgate/";
    let start = Instant::now();
    assert_rejected(
        &format!("{v}huge-png.obj"),
        &[
            "huge-header.png",
            "100000x100000",
            "material 'm'",
            "huge-png.mtl",
        ],
    );
    assert_rejected(
        &format!("{v}huge-png.gltf"),
        &["huge-header.png", "100000x100000"],
    );
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "size check must not decode"
    );
    assert_rejected(
        &format!("{v}truncated-png.obj"),
        &["truncated.png", "cannot decode"],
    );
    assert_rejected(
        &format!("{v}truncated-png.gltf"),
        &["truncated.png", "cannot decode"],
    );
    assert_rejected(
        &format!("{v}missing-texture.obj"),
        &["does-not-exist.png", "cannot read"],
    );
    assert_rejected(
        &format!("{v}missing-texture.gltf"),
        &["does-not-exist.png", "cannot read"],
    );
    assert_rejected(&format!("{v}missing-mtl.obj"), &["nowhere.mtl"]);
    assert_rejected(
        &format!("{v}bad-texture-option.obj"),
        &["-s", "not supported"],
    );
    assert_rejected(
        &format!("{v}out-of-range-index.obj"),
        &["vertex 4 out of range (3 positions)"],
    );
    assert_rejected(
        &format!("{v}out-of-range-index.gltf"),
        &["index 7 out of range"],
    );
    assert_rejected(&format!("{v}nan-vertex.obj"), &["non-finite position"]);
    assert_rejected(&format!("{v}nan-vertex.gltf"), &["non-finite position"]);
    assert_rejected(
        &format!("{v}inf-uv.obj"),
        &["non-finite texture coordinate"],
    );
    assert_rejected(&format!("{v}lines-only.obj"), &["contains no triangles"]);
    assert_rejected(&format!("{v}points-only.gltf"), &["contains no triangles"]);
    assert_rejected(&format!("{v}empty.obj"), &["contains no triangles"]);
    assert_rejected(&format!("{v}empty.gltf"), &["empty"]);
    assert_rejected(&format!("{v}empty.glb"), &["empty"]);
    assert_rejected(&format!("{v}garbage.gltf"), &["gltf parse error"]);
    assert_rejected(&format!("{v}garbage.glb"), &["gltf parse error"]);
    assert_rejected(&format!("{v}bad-json.gltf"), &["gltf parse error"]);
    assert_rejected(
        &format!("{v}dangling-accessor.gltf"),
        &["TEXCOORD_0", "out of bounds"],
    );
    assert_rejected(&format!("{v}dangling-position.gltf"), &["out of bounds"]);
    assert_rejected(&format!("{v}dangling-indices.gltf"), &["out of bounds"]);
    assert_rejected(&format!("{v}accessor-overrun.gltf"), &["do not fit"]);
    assert_rejected(&format!("{v}node-cycle.gltf"), &["node"]);
    assert_rejected(&format!("{v}truncated-chunk.glb"), &["gltf parse error"]);
}

#[test]
fn own_valid_files_load() {
    let s = load("malformed/vkgate/tiny-texture.obj");
    assert_eq!((s.triangle_count(), s.textures[0].width), (1, 2));
    // OBJ V is flipped: vt (0,1) becomes uv (0,0).
    assert_eq!(s.groups[0].vertices[2].uv, [0.0, 0.0]);
    let s = load("malformed/vkgate/triangle-ok.gltf");
    assert_eq!(s.groups[0].vertices[2].uv, [0.0, 1.0], "glTF UVs as stored");
    assert_eq!(s.textures[0].mips.len(), 2);
    let s = load("malformed/vkgate/triangle-ok.glb");
    assert_eq!(s.triangle_count(), 1);
    assert_eq!(s.textures[0].mips[0], [255, 255, 255, 255], "default white");
}

#[test]
fn errors_display_file_then_problem() {
    let e: SceneError = Scene::load(Path::new("no/such/file.obj")).expect_err("missing file");
    assert_eq!(
        e.to_string(),
        "no/such/file.obj: cannot read file: No such file or directory (os error 2)"
    );
    let e = Scene::load(Path::new("mesh.fbx"))
        .err()
        .map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("mesh.fbx: unknown mesh format (expected .obj, .gltf or .glb)")
    );
}

/// A mesh reads only files in its own folder: absolute paths, `file:` URIs
/// and `..` that leave it are refused naming the reference (a fixtures
/// repository taking pull requests must not read /etc/passwd into a
/// picture).
#[test]
fn references_outside_the_mesh_folder_are_refused() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("confinement");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let box_gltf = std::fs::read_to_string(fixture("box/glTF/BoxTextured.gltf")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "abs.obj",
            format!("mtllib /etc/passwd\n{tri}"),
            "/etc/passwd",
        ),
        (
            "up.obj",
            format!("mtllib ../../../../etc/passwd\n{tri}"),
            "../../../../etc/passwd",
        ),
        (
            "uri.gltf",
            box_gltf.replace("\"BoxTextured0.bin\"", "\"file:///etc/passwd\""),
            "file:///etc/passwd",
        ),
        (
            "up.gltf",
            box_gltf.replace("\"BoxTextured0.bin\"", "\"../../../etc/passwd\""),
            "../../../etc/passwd",
        ),
    ];
    for (name, text, reference) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = Scene::load(&path).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(reference), "{name}: {e}");
        assert!(e.contains("--allow-outside-paths"), "{name}: {e}");
    }
}

/// Confinement and the mesh size limit are options of each load, not of the
/// process: in one process, one load refuses what the next one, asking for
/// it, reads, and the first's answer is unchanged after.
#[test]
fn each_load_states_its_own_confinement_and_size_limit() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("load-options");
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["mesh", "shared"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::write(dir.join("shared/m.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let obj = dir.join("mesh/tri.obj");
    std::fs::write(
        &obj,
        "mtllib ../shared/m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    let confined = || Scene::load(&obj).map(|_| ()).unwrap_err().to_string();
    assert!(
        confined().contains("leaves the mesh's folder"),
        "{}",
        confined()
    );
    let anywhere = LoadOptions {
        confinement: Confinement::Anywhere,
        ..LoadOptions::default()
    };
    let s = Scene::load_with(&obj, &anywhere).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 1);
    assert!(
        confined().contains("leaves the mesh's folder"),
        "the first load's answer holds"
    );
    let tiny = LoadOptions {
        max_mesh_bytes: Some(8),
        ..anywhere
    };
    let e = Scene::load_with(&obj, &tiny)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("above the 8 bytes") && e.contains("--max-mesh-bytes"),
        "{e}"
    );
    assert!(
        Scene::load_with(&obj, &anywhere).is_ok(),
        "no limit left behind"
    );
}

/// A material name that two libraries define is the later library's, with
/// its texture resolved against that library's folder; a `usemtl` before
/// the library that defines its name is refused (tobj, and so the parser,
/// leave such faces without a material: they would draw white).
#[test]
fn material_names_resolve_as_the_file_reads() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("material-order");
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["a", "b"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::write(dir.join("a/x.mtl"), "newmtl red\nmap_Kd t.png\n").unwrap();
    std::fs::write(dir.join("b/y.mtl"), "newmtl red\nmap_Kd t.png\n").unwrap();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([0, 255, 0, 255]))
        .save(dir.join("b/t.png"))
        .unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let obj = dir.join("later.obj");
    std::fs::write(
        &obj,
        format!("{tri}mtllib a/x.mtl\nmtllib b/y.mtl\nusemtl red\nf 1 2 3\n"),
    )
    .unwrap();
    let s = Scene::load(&obj).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.textures[s.materials[0].texture].width, 2, "b/t.png");
    let obj = dir.join("early.obj");
    std::fs::write(&obj, format!("{tri}usemtl red\nmtllib b/y.mtl\nf 1 2 3\n")).unwrap();
    let e = Scene::load(&obj).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("line 4: usemtl red: its material library is named only after it"),
        "{e}"
    );
}
