//! What the fuzz targets share: the per-process scratch folder, the input
//! split, and the check of what `Scene::load_with` returned.
//!
//! The contract under test (renderer/src/scene/mod.rs): on any input the
//! loader returns, without panicking, hanging or aborting, either a scene
//! with at least one triangle or a `SceneError` naming the file. A panic
//! that the loader's own guard contained (`SceneErrorKind::Panicked`) is
//! reported as a finding too: the guard is documented as a last resort, so
//! every contained panic is a missing check.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use vkgate_renderer::scene::confine::Confinement;
use vkgate_renderer::scene::{LoadOptions, Scene, SceneErrorKind, TextureLimits};

/// Splits a multi-file input: the mesh file before the first such byte, the
/// companion file (.mtl, .bin) after it.
pub const SEPARATOR: u8 = 0;
/// The name the companion files are written under (seed.sh rewrites the
/// seeds' `mtllib` / buffer `uri` / texture names to these).
pub const MTL_NAME: &str = "m.mtl";
pub const BIN_NAME: &str = "b.bin";
pub const PNG_NAME: &str = "t.png";
/// A valid 2x2 PNG, always present as `t.png`, so `map_Kd t.png` and image
/// `"uri": "t.png"` resolve and the texture path runs to the end.
pub const TINY_PNG: &[u8] = include_bytes!("../../fixtures/malformed/vkgate/tiny-ok.png");

/// Small limits, so the fuzzer does not spend its time on huge decodes.
pub const LIMITS: LoadOptions = LoadOptions {
    textures: TextureLimits {
        max_width: 1024,
        max_height: 1024,
        max_decoded_bytes: 16 << 20,
    },
    max_mesh_bytes: None,
    confinement: Confinement::MeshFolder,
};

/// `(mesh, companion)`: the companion is `None` without a separator.
pub fn split(data: &[u8]) -> (&[u8], Option<&[u8]>) {
    match data.iter().position(|&b| b == SEPARATOR) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    }
}

/// The scratch folder: `$VKGATE_FUZZ_DIR` if set (to keep the files of one
/// input, e.g. to turn an artifact into a regression fixture), else
/// `<temp>/vkgate-fuzz-<pid>`. Created once, with `t.png` in it.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::var_os("VKGATE_FUZZ_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                std::env::temp_dir().join(format!("vkgate-fuzz-{}", std::process::id()))
            });
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        write(&dir.join(PNG_NAME), TINY_PNG);
        dir
    })
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// Writes `mesh` as `case.<ext>` and each companion under its name (removing
/// it when `None`, so no file survives from an earlier input), then loads
/// the mesh and checks the contract.
pub fn run(ext: &str, mesh: &[u8], companions: &[(&str, Option<&[u8]>)]) {
    let dir = scratch();
    for (name, bytes) in companions {
        let path = dir.join(name);
        match bytes {
            Some(b) => write(&path, b),
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    let path = dir.join(format!("case.{ext}"));
    write(&path, mesh);
    match Scene::load_with(&path, &LIMITS) {
        Ok(scene) => assert!(
            scene.triangle_count() > 0,
            "loaded a scene with no triangle"
        ),
        Err(e) => {
            if let SceneErrorKind::Panicked { .. } = e.kind {
                panic!("the loader's panic guard caught: {e}");
            }
            assert_eq!(e.path, path, "error names another file: {e}");
            let msg = e.to_string();
            assert!(
                msg.starts_with(&path.display().to_string()),
                "message does not start with the file: {msg}"
            );
        }
    }
}
