//! Arbitrary bytes as .obj, .gltf and .glb never panic the loader.

use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use vkgate_renderer::scene::Scene;

static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A unique path under the system temp dir (no tempfile crate needed).
fn temp_path(ext: &str) -> PathBuf {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("vkgate-scene-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir.join(format!("case-{n}.{ext}"))
}

fn check(bytes: &[u8], ext: &str) {
    let path = temp_path(ext);
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let result = std::panic::catch_unwind(|| Scene::load(&path).map(|s| s.triangle_count()));
    let _ = std::fs::remove_file(&path);
    match result {
        Ok(Ok(_)) => {}
        Ok(Err(e)) => assert!(e.to_string().starts_with(&path.display().to_string())),
        Err(_) => panic!("loader panicked on {bytes:?} as .{ext}"),
    }
}

/// Bytes that look a little like the formats, so the parsers get past the
/// first line more often than pure noise would.
fn obj_like() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        prop::sample::select(vec![
            "v 0 0 0\n",
            "v 1 0 0\n",
            "v nan 1 2\n",
            "vt 0.5 1\n",
            "f 1 2 3\n",
            "f -1 -2 -3\n",
            "f 1/1 2/2 3/9\n",
            "f 0 0 0\n",
            "l 1 2\n",
            "usemtl x\n",
            "mtllib a.mtl\n",
            "o o\n",
            "g\n",
            "#\n",
            " ",
            "\\\n",
            "1e99999",
            "\0",
        ]),
        0..24,
    )
    .prop_map(|parts| parts.concat().into_bytes())
}

fn gltf_like() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        prop::sample::select(vec![
            "{",
            "}",
            "[",
            "]",
            ",",
            ":",
            "\"asset\"",
            "{\"version\":\"2.0\"}",
            "\"meshes\"",
            "\"primitives\"",
            "\"attributes\"",
            "{\"POSITION\":0}",
            "\"accessors\"",
            "\"nodes\"",
            "\"scenes\"",
            "\"buffers\"",
            "\"bufferViews\"",
            "0",
            "99",
            "-1",
            "1e40",
            "\"uri\"",
            "\"data:;base64,AAAA\"",
            "\"count\"",
            "\"componentType\"",
            "5126",
            "\"type\"",
            "\"VEC3\"",
        ]),
        0..48,
    )
    .prop_map(|parts| parts.concat().into_bytes())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        for ext in ["obj", "gltf", "glb"] {
            check(&bytes, ext);
        }
    }

    #[test]
    fn obj_like_text_never_panics(bytes in obj_like()) {
        check(&bytes, "obj");
    }

    #[test]
    fn gltf_like_text_never_panics(bytes in gltf_like()) {
        check(&bytes, "gltf");
    }

    #[test]
    fn glb_with_valid_header_never_panics(body in prop::collection::vec(any::<u8>(), 0..256)) {
        // "glTF", version 2, the real total length: gets past the magic check.
        let mut bytes = b"glTF".to_vec();
        bytes.extend(2u32.to_le_bytes());
        bytes.extend(((body.len() + 12) as u32).to_le_bytes());
        bytes.extend(&body);
        check(&bytes, "glb");
    }
}
