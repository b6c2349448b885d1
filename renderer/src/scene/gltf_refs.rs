//! Reference and range checks of a glTF document, done before the gltf
//! crate's wrappers and readers touch it.
//!
//! Why: gltf 1.4 validates most of the JSON but not everything its API
//! later indexes (an attribute naming a missing accessor panics with an
//! index out of bounds), and its readers slice buffers without checking
//! that an accessor fits its view. Everything the loader goes on to use is
//! checked here, so that `catch_unwind` stays a last resort.

use gltf::json::{self, validation::Checked};

type Problem = String;

/// Largest element count of a sparse accessor with no bufferView.
const MAX_UNBACKED_COUNT: u64 = 1 << 24;

fn check_index(what: &str, index: usize, len: usize) -> Result<(), Problem> {
    if index < len {
        Ok(())
    } else {
        Err(format!(
            "{what} refers to index {index}, but only {len} exist (index out of bounds)"
        ))
    }
}

/// Bytes of one element of an accessor, or None if its type is invalid.
pub(crate) fn element_size(a: &json::Accessor) -> Option<u64> {
    let (Checked::Valid(c), Checked::Valid(t)) = (&a.component_type, &a.type_) else {
        return None;
    };
    Some((c.0.size() * t.multiplicity()) as u64)
}

/// Checks that `count` elements of `size` bytes at `offset`, `stride` apart,
/// fit inside buffer view `view`, and that the view fits its buffer.
fn check_range(
    root: &json::Root,
    what: &str,
    view: usize,
    offset: u64,
    count: u64,
    size: u64,
    stride: Option<u64>,
) -> Result<(), Problem> {
    check_index(
        &format!("{what}'s bufferView"),
        view,
        root.buffer_views.len(),
    )?;
    let v = &root.buffer_views[view];
    let stride = stride
        .or(v.byte_stride.as_ref().map(|s| s.0 as u64))
        .unwrap_or(size);
    if count > 0 {
        let end = stride
            .checked_mul(count - 1)
            .and_then(|n| n.checked_add(offset))
            .and_then(|n| n.checked_add(size));
        if end.is_none_or(|end| end > v.byte_length.0) {
            return Err(format!(
                "{what}: {count} elements of {size} bytes at offset {offset} (stride {stride}) \
                 do not fit bufferView {view} of {} bytes",
                v.byte_length.0
            ));
        }
    }
    check_view(root, view)
}

/// Checks that a buffer view lies inside its buffer's declared length (the
/// loader separately checks the data is at least that long).
pub(crate) fn check_view(root: &json::Root, view: usize) -> Result<(), Problem> {
    let v = &root.buffer_views[view];
    let what = format!("bufferView {view}");
    check_index(
        &format!("{what}'s buffer"),
        v.buffer.value(),
        root.buffers.len(),
    )?;
    let buffer_len = root.buffers[v.buffer.value()].byte_length.0;
    let start = v.byte_offset.map_or(0, |o| o.0);
    match start.checked_add(v.byte_length.0) {
        Some(end) if end <= buffer_len => Ok(()),
        _ => Err(format!(
            "{what} (offset {start}, {} bytes) does not fit buffer {} of {buffer_len} bytes",
            v.byte_length.0,
            v.buffer.value()
        )),
    }
}

fn check_accessor(root: &json::Root, index: usize) -> Result<(), Problem> {
    let a = &root.accessors[index];
    let what = format!("accessor {index}");
    let size =
        element_size(a).ok_or_else(|| format!("{what} has an invalid component type or type"))?;
    if let Some(view) = a.buffer_view {
        let offset = a.byte_offset.map_or(0, |o| o.0);
        check_range(root, &what, view.value(), offset, a.count.0, size, None)?;
    } else if a.sparse.is_none() {
        return Err(format!("{what} has neither a bufferView nor sparse data"));
    } else if a.count.0 > MAX_UNBACKED_COUNT {
        // Without a bufferView nothing in the file bounds `count`, and the
        // reader would allocate all of it (an abort, not a catchable panic).
        return Err(format!(
            "{what}: {} elements without a bufferView (limit {MAX_UNBACKED_COUNT})",
            a.count.0
        ));
    }
    if let Some(s) = &a.sparse {
        if s.count.0 > a.count.0 {
            return Err(format!("{what}: more sparse elements than elements"));
        }
        let Checked::Valid(ic) = &s.indices.component_type else {
            return Err(format!("{what}: invalid sparse index type"));
        };
        let index_size = ic.0.size() as u64;
        let (iv, io) = (s.indices.buffer_view.value(), s.indices.byte_offset.0);
        let (vv, vo) = (s.values.buffer_view.value(), s.values.byte_offset.0);
        let sparse_what = format!("{what}'s sparse indices");
        check_range(
            root,
            &sparse_what,
            iv,
            io,
            s.count.0,
            index_size,
            Some(index_size),
        )?;
        let sparse_what = format!("{what}'s sparse values");
        check_range(root, &sparse_what, vv, vo, s.count.0, size, Some(size))?;
    }
    Ok(())
}

/// Checks every reference the loader follows, and every accessor's ranges.
pub(crate) fn check_document(root: &json::Root) -> Result<(), Problem> {
    for i in 0..root.accessors.len() {
        check_accessor(root, i)?;
    }
    for i in 0..root.buffer_views.len() {
        check_view(root, i)?;
    }
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let what = format!("mesh {mi} primitive {pi}");
            for (semantic, a) in &p.attributes {
                let Checked::Valid(semantic) = semantic else {
                    return Err(format!("{what} has an invalid attribute name"));
                };
                let role = format!("{what}'s attribute {}", semantic.to_string());
                check_index(&role, a.value(), root.accessors.len())?;
            }
            if let Some(a) = p.indices {
                check_index(
                    &format!("{what}'s indices"),
                    a.value(),
                    root.accessors.len(),
                )?;
            }
            if let Some(m) = p.material {
                check_index(
                    &format!("{what}'s material"),
                    m.value(),
                    root.materials.len(),
                )?;
            }
            for target in p.targets.iter().flatten() {
                for a in [target.positions, target.normals, target.tangents]
                    .into_iter()
                    .flatten()
                {
                    check_index(
                        &format!("{what}'s morph target"),
                        a.value(),
                        root.accessors.len(),
                    )?;
                }
            }
        }
    }
    for (i, m) in root.materials.iter().enumerate() {
        if let Some(info) = &m.pbr_metallic_roughness.base_color_texture {
            check_index(
                &format!("material {i}'s base colour texture"),
                info.index.value(),
                root.textures.len(),
            )?;
        }
    }
    for (i, t) in root.textures.iter().enumerate() {
        check_index(
            &format!("texture {i}'s source"),
            t.source.value(),
            root.images.len(),
        )?;
        if let Some(s) = t.sampler {
            check_index(
                &format!("texture {i}'s sampler"),
                s.value(),
                root.samplers.len(),
            )?;
        }
    }
    for (i, img) in root.images.iter().enumerate() {
        let what = format!("image {i}");
        match (&img.uri, img.buffer_view) {
            (Some(_), None) => {}
            (None, Some(v)) => {
                check_index(
                    &format!("{what}'s bufferView"),
                    v.value(),
                    root.buffer_views.len(),
                )?;
            }
            _ => {
                return Err(format!(
                    "{what} must have exactly one of uri and bufferView"
                ))
            }
        }
    }
    for (i, n) in root.nodes.iter().enumerate() {
        let what = format!("node {i}");
        if let Some(m) = n.mesh {
            check_index(&format!("{what}'s mesh"), m.value(), root.meshes.len())?;
        }
        for c in n.children.iter().flatten() {
            check_index(&format!("{what}'s child"), c.value(), root.nodes.len())?;
        }
    }
    for (i, s) in root.scenes.iter().enumerate() {
        for n in &s.nodes {
            check_index(&format!("scene {i}'s node"), n.value(), root.nodes.len())?;
        }
    }
    if let Some(s) = root.scene {
        check_index("the default scene", s.value(), root.scenes.len())?;
    }
    Ok(())
}
