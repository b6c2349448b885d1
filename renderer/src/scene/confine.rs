//! Files a mesh refers to (glTF buffers and images, OBJ `mtllib` and
//! `map_Kd`) must lie inside the mesh's own folder tree: a fixtures
//! repository that takes pull requests must not let an asset read any file
//! the CI user can read and put it into a picture and a report. Absolute
//! paths and `..` that leave the folder (also through a symlink) are
//! refused, naming the reference, unless the process allows them
//! (`--allow-outside-paths`).

use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

static ALLOW_OUTSIDE: AtomicBool = AtomicBool::new(false);

/// Lets meshes refer to files anywhere (`--allow-outside-paths`).
pub fn allow_outside_paths(allow: bool) {
    ALLOW_OUTSIDE.store(allow, Ordering::SeqCst);
}

/// Whether meshes may read files outside their folder.
pub fn outside_allowed() -> bool {
    ALLOW_OUTSIDE.load(Ordering::SeqCst)
}

/// `.` and `..` resolved without the file system (`..` past the start kept).
fn lexical(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.components().next_back() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                // Nothing lies above the root.
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(".."),
            },
            other => out.push(other),
        }
    }
    out
}

/// `base.join(reference)`, if it lies inside `root` (the mesh's folder).
pub(crate) fn resolve(root: &Path, base: &Path, reference: &str) -> Result<PathBuf, String> {
    let file = base.join(reference);
    if outside_allowed() {
        return Ok(file);
    }
    let refuse = |why: &str| {
        Err(format!(
            "`{reference}` {why}: a mesh may read only files in its own folder ({}); --allow-outside-paths lifts this",
            root.display()
        ))
    };
    if Path::new(reference).is_absolute() {
        return refuse("is an absolute path");
    }
    if !lexical(&file).starts_with(lexical(root)) {
        return refuse("leaves the mesh's folder");
    }
    // A symlink inside the folder may still point outside it.
    if let (Ok(real), Ok(real_root)) = (std::fs::canonicalize(&file), std::fs::canonicalize(root)) {
        if !real.starts_with(&real_root) {
            return refuse("is a symlink that leaves the mesh's folder");
        }
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_inside_the_folder_resolve_and_others_are_refused() {
        let root = Path::new("fixtures/mask");
        assert_eq!(
            resolve(root, root, "tex/a.jpg").unwrap(),
            Path::new("fixtures/mask/tex/a.jpg")
        );
        assert!(resolve(root, &root.join("sub"), "../b.png").is_ok());
        for bad in ["../../../../etc/passwd", "/etc/passwd", "sub/../../x.bin"] {
            let e = resolve(root, root, bad).unwrap_err();
            assert!(
                e.contains(bad) && e.contains("--allow-outside-paths"),
                "{e}"
            );
        }
    }
}
