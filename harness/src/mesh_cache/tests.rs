//! The cache round-trips every fixture's scene exactly, and never trusts an
//! entry that is truncated, corrupt or made for other contents.

use super::*;

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures")).join(rel)
}

#[test]
fn every_fixture_round_trips_exactly() {
    for rel in [
        "mask/mask.gltf",
        "box/glTF/BoxTextured.gltf",
        "box/glTF-Binary/BoxTextured.glb",
        "cornell/cornell_box.obj",
    ] {
        let scene = Scene::load(&fixture(rel)).unwrap();
        let payload = encode(&scene);
        let mut back = decode(&mut Reader::new(&payload[..], payload.len() as u64)).unwrap();
        back.source = scene.source.clone();
        assert!(back == scene, "{rel}: the decoded scene differs");
    }
}

#[test]
fn truncated_corrupt_and_stale_entries_are_rebuilt_never_trusted() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshcache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mesh = fixture("cornell/cornell_box.obj");
    let key = key_of(&mesh).unwrap();
    let entry = dir.join("entry.bin");
    let scene = Scene::load(&mesh).unwrap();
    write_entry(&dir, &entry, &key, &scene).unwrap();
    let mut read = read_entry(&entry, &key).unwrap().unwrap();
    read.source = scene.source.clone();
    assert!(read == scene);
    let good = std::fs::read(&entry).unwrap();
    // Truncated.
    std::fs::write(&entry, &good[..good.len() - 10]).unwrap();
    assert!(read_entry(&entry, &key).unwrap_err().contains("truncated"));
    // One payload byte flipped.
    let mut bad = good.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0x40;
    std::fs::write(&entry, &bad).unwrap();
    assert!(read_entry(&entry, &key).unwrap_err().contains("corrupt"));
    // A byte flipped in the middle, where it still decodes (a vertex
    // coordinate): the checksum, taken while decoding, refuses it.
    let mut bad = good.clone();
    let middle = bad.len() / 2;
    bad[middle] ^= 0x01;
    std::fs::write(&entry, &bad).unwrap();
    assert!(read_entry(&entry, &key).unwrap_err().contains("corrupt"));
    // Bytes appended after the payload.
    let mut long = good.clone();
    long.extend_from_slice(b"extra");
    std::fs::write(&entry, &long).unwrap();
    let why = read_entry(&entry, &key).unwrap_err();
    assert!(
        why.contains("5 bytes after its ") && why.ends_with("-byte payload"),
        "{why}"
    );
    // Another file's entry.
    std::fs::write(&entry, &good).unwrap();
    assert!(read_entry(&entry, "another key")
        .unwrap_err()
        .contains("other file contents"));
    // Not an entry at all.
    std::fs::write(&entry, b"hello").unwrap();
    assert!(read_entry(&entry, &key).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_key_changes_with_the_mesh_or_a_file_beside_it() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshkey-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["cornell_box.obj", "cornell_box.mtl"] {
        std::fs::copy(fixture("cornell").join(f), dir.join(f)).unwrap();
    }
    let mesh = dir.join("cornell_box.obj");
    let k1 = key_of(&mesh).unwrap();
    assert_eq!(key_of(&mesh).unwrap(), k1);
    let mtl = std::fs::read_to_string(dir.join("cornell_box.mtl")).unwrap();
    std::fs::write(dir.join("cornell_box.mtl"), mtl.replacen("Kd", "Kd ", 1)).unwrap();
    assert_ne!(key_of(&mesh).unwrap(), k1);
    let _ = std::fs::remove_dir_all(&dir);
}
