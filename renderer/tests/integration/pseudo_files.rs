//! Files that claim to be regular but read without end (Linux pseudo-files)
//! must not hang or exhaust memory when a mesh names them.

#[cfg(target_os = "linux")]
#[test]
fn a_mesh_naming_a_pseudo_file_neither_hangs_nor_reads_it_whole() {
    use std::time::{Duration, Instant};
    use vkgate_renderer::scene::Scene;
    let dir = std::env::temp_dir().join(format!("vkgate-pseudo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = dir.join("pagemap.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"/proc/self/pagemap","byteLength":36}],
           "bufferViews":[{"buffer":0,"byteLength":36}],
           "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
           "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
           "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#,
    )
    .unwrap();
    let obj = dir.join("pagemap.obj");
    std::fs::write(
        &obj,
        "mtllib /proc/self/pagemap\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    for path in [&gltf, &obj] {
        let start = Instant::now();
        let result = Scene::load(path);
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{} took {:?}",
            path.display(),
            start.elapsed()
        );
        // An empty read is all the loader sees: the glTF buffer is too short
        // (an error naming it); the OBJ's material library is empty (the
        // faces get the default material). Either way: quick, no hang.
        if let Err(e) = result {
            assert!(e.to_string().contains("pagemap"), "{e}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
