//! Regression inputs found by the cargo-fuzz targets (fuzz/README.md).
//!
//! Each case is a folder under fixtures/malformed/fuzz/ holding the files
//! the fuzz target wrote for the input (`case.obj` + `m.mtl`, `case.gltf` +
//! `b.bin`, `case.glb`, and `t.png`), see fixtures/malformed/fuzz/README.md.
//! Every mesh file there must load, or be rejected with an error naming it;
//! never a panic, and never one that the loader's own guard had to contain
//! (the fuzz targets count that as a finding too).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use vkgate_renderer::scene::confine::Confinement;
use vkgate_renderer::scene::{LoadOptions, Scene, SceneErrorKind, TextureLimits};

/// The fuzz targets' limits (fuzz/src/lib.rs).
const LIMITS: LoadOptions = LoadOptions {
    textures: TextureLimits {
        max_width: 1024,
        max_height: 1024,
        max_decoded_bytes: 16 << 20,
    },
    max_mesh_bytes: None,
    confinement: Confinement::MeshFolder,
};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/malformed/fuzz")
}

/// Mesh files under `dir`, sorted; none if `dir` does not exist.
fn meshes(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            meshes(&p, out);
        } else if matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("obj" | "gltf" | "glb")
        ) {
            out.push(p);
        }
    }
}

fn check(path: &Path) -> String {
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(|| Scene::load_with(path, &LIMITS));
    let elapsed = start.elapsed();
    let Ok(result) = outcome else {
        panic!("{} panicked", path.display());
    };
    assert!(
        elapsed < Duration::from_secs(5),
        "{} took {elapsed:?}",
        path.display()
    );
    match result {
        Ok(scene) => {
            assert!(scene.triangle_count() > 0);
            format!(
                "ok   {}: {} triangles",
                path.display(),
                scene.triangle_count()
            )
        }
        Err(e) => {
            assert!(
                !matches!(e.kind, SceneErrorKind::Panicked { .. }),
                "the loader's panic guard was needed: {e}"
            );
            assert_eq!(e.path, path);
            let msg = e.to_string();
            assert!(
                msg.starts_with(&path.display().to_string()),
                "message does not name {}: {msg}",
                path.display()
            );
            format!("err  {msg}")
        }
    }
}

#[test]
fn every_fuzz_regression_loads_or_names_itself() {
    let mut files = Vec::new();
    meshes(&fuzz_dir(), &mut files);
    let report: Vec<String> = files.iter().map(|f| check(f)).collect();
    // `cargo test -- --nocapture` shows what each file did.
    println!("{} fuzz regressions\n{}", files.len(), report.join("\n"));
}
