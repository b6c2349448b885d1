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
        let payload = encode(&scene).unwrap();
        let mut rest = &payload[..];
        let mut back = decode(&mut rest, payload.len() as u64).unwrap();
        assert!(rest.is_empty(), "{rel}: the payload is not read to its end");
        back.source = scene.source.clone();
        // The assets travel in the entry's key (asset_lines), not the payload.
        back.assets = scene.assets.clone();
        assert!(back == scene, "{rel}: the decoded scene differs");
    }
}

#[test]
fn truncated_corrupt_and_stale_entries_are_rebuilt_never_trusted() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshcache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mesh = fixture("cornell/cornell_box.obj");
    let key = stamps_of(&mesh, &dir, &LoadOptions::default()).unwrap();
    let entry = dir.join("entry.bin");
    let scene = Scene::load(&mesh).unwrap();
    let whole = full_key(&key, &hash_file(&mesh).unwrap());
    let stored = whole.clone() + &asset_lines(&scene);
    write_entry(&dir, &entry, &stored, &scene).unwrap();
    let (mut read, made_for) = read_entry(&entry, &key).unwrap().unwrap();
    assert_eq!(made_for, stored);
    read.source = scene.source.clone();
    read.assets = served_assets(&made_for[whole.len()..], &mesh, &LoadOptions::default()).unwrap();
    assert!(
        !read.assets.is_empty(),
        "the cornell box reads its material library"
    );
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
    // Another file's entry: other stamps of the same length (the prefix
    // check), and stamps too short to hold the stored key (the length cap).
    std::fs::write(&entry, &good).unwrap();
    let other = key.replacen("cornell_box", "cornell_bot", 1);
    assert_eq!(other.len(), key.len());
    assert!(read_entry(&entry, &other)
        .unwrap_err()
        .contains("other file contents"));
    assert!(read_entry(&entry, "another key")
        .unwrap_err()
        .contains("other file contents"));
    // Not an entry at all.
    std::fs::write(&entry, b"hello").unwrap();
    assert!(read_entry(&entry, &key).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A payload whose checksum holds is still checked before it is served:
/// an index, a group's material or a material's texture out of range, bytes
/// after the scene, and a length beyond the payload (never allocated for).
#[test]
fn a_payload_whose_checksum_holds_is_still_checked() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshcheck-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mesh = fixture("cornell/cornell_box.obj");
    let key = stamps_of(&mesh, &dir, &LoadOptions::default()).unwrap();
    let entry = dir.join("entry.bin");
    let scene = Scene::load(&mesh).unwrap();
    let refused = |s: &Scene, extra: &[u8]| {
        let mut payload = encode(s).unwrap();
        payload.extend_from_slice(extra);
        write_payload(&dir, &entry, &key, &payload).unwrap();
        read_entry(&entry, &key).unwrap_err()
    };
    let mut bad = scene.clone();
    bad.groups[0].indices[1] = bad.groups[0].vertices.len() as u32;
    assert!(refused(&bad, b"").contains("an index beyond its vertices"));
    let mut bad = scene.clone();
    bad.groups[0].material = bad.materials.len();
    assert!(refused(&bad, b"").contains("a group names a material it does not hold"));
    let mut bad = scene.clone();
    bad.materials[0].texture = bad.textures.len();
    assert!(refused(&bad, b"").contains("a material names a texture it does not hold"));
    let why = refused(&scene, b"x");
    assert!(why.ends_with("1 bytes after the scene"), "{why}");
    let payload = encode(&scene).unwrap();
    let why = decode(&payload[..], 64).unwrap_err();
    assert_eq!(why, "a length beyond the entry");
    assert!(decode(&payload[..payload.len() - 1], payload.len() as u64).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_stamps_change_with_a_file_beside_the_mesh_not_with_cache_entries() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshkey-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["cornell_box.obj", "cornell_box.mtl"] {
        std::fs::copy(fixture("cornell").join(f), dir.join(f)).unwrap();
    }
    let mesh = dir.join("cornell_box.obj");
    let k1 = stamps_of(&mesh, &dir.join("cache"), &LoadOptions::default()).unwrap();
    assert_eq!(
        stamps_of(&mesh, &dir.join("cache"), &LoadOptions::default()).unwrap(),
        k1
    );
    let mtl = std::fs::read_to_string(dir.join("cornell_box.mtl")).unwrap();
    std::fs::write(dir.join("cornell_box.mtl"), mtl.replacen("Kd", "Kd ", 1)).unwrap();
    let k2 = stamps_of(&mesh, &dir.join("cache"), &LoadOptions::default()).unwrap();
    assert_ne!(k2, k1);
    // The mesh's own folder as the cache: its entries are not part of the
    // key, its material libraries still are.
    let name = format!("{}.bin", "a".repeat(64));
    std::fs::write(dir.join(&name), b"entry").unwrap();
    std::fs::write(dir.join(format!("{}.tmp.1.0", "b".repeat(64))), b"x").unwrap();
    assert_eq!(stamps_of(&mesh, &dir, &LoadOptions::default()).unwrap(), k2);
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    assert_eq!(
        stamps_of(&mesh, &dir.join("sub").join(".."), &LoadOptions::default()).unwrap(),
        k2
    );
    std::fs::write(dir.join("cornell_box.mtl"), mtl.replacen("Kd", "Kd  ", 1)).unwrap();
    assert_ne!(stamps_of(&mesh, &dir, &LoadOptions::default()).unwrap(), k2);
    // Any other file beside the mesh is part of the key.
    std::fs::write(dir.join("notes.bin"), b"x").unwrap();
    assert!(stamps_of(&mesh, &dir, &LoadOptions::default())
        .unwrap()
        .contains("notes.bin"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The stamps name the entry, the content hash decides whether it is
/// served: a mesh edited in place with its size and mtime put back is
/// loaded afresh, not served from the old entry.
#[test]
fn a_mesh_changed_under_the_same_size_and_mtime_is_rebuilt() {
    let dir = std::env::temp_dir().join(format!("vkgate-meshsame-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cache = dir.join("cache");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["cornell_box.obj", "cornell_box.mtl", "cornell_box2.mtl"] {
        std::fs::copy(fixture("cornell").join(f), dir.join(f)).unwrap();
    }
    let mesh = dir.join("cornell_box.obj");
    // The cache lies in the mesh's folder: its entries are not the mesh's.
    let (first, outcome) = load_in(&cache, &mesh, &LoadOptions::default()).unwrap();
    assert_eq!(outcome, Outcome::Stored);
    let (again, outcome) = load_in(&cache, &mesh, &LoadOptions::default()).unwrap();
    assert_eq!(outcome, Outcome::Hit);
    assert!(again == first);
    // Same length: one vertex coordinate's digit changed.
    let text = std::fs::read_to_string(&mesh).unwrap();
    let at = text.find("\nv ").unwrap() + 3;
    let line = &text[at..at + text[at..].find('\n').unwrap()];
    let digit = line.find(|c: char| c.is_ascii_digit()).unwrap() + at;
    let mut edited = text.into_bytes();
    edited[digit] = if edited[digit] == b'9' {
        b'8'
    } else {
        edited[digit] + 1
    };
    let mtime = std::fs::metadata(&mesh).unwrap().modified().unwrap();
    std::fs::write(&mesh, &edited).unwrap();
    let f = std::fs::File::options().write(true).open(&mesh).unwrap();
    f.set_modified(mtime).unwrap();
    drop(f);
    let (changed, outcome) = load_in(&cache, &mesh, &LoadOptions::default()).unwrap();
    match &outcome {
        Outcome::Rebuilt(why) => assert!(why.contains("other file contents"), "{why}"),
        other => panic!("expected a rebuild, got {other:?}"),
    }
    assert!(changed != first, "the edited mesh loaded as before");
    assert_eq!(
        load_in(&cache, &mesh, &LoadOptions::default()).unwrap().1,
        Outcome::Hit
    );
    let _ = std::fs::remove_dir_all(&dir);
}
