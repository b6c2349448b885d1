//! Files a mesh refers to (glTF buffers and images, OBJ `mtllib` and
//! `map_Kd`) must lie inside the mesh's own folder tree: a fixtures
//! repository that takes pull requests must not let an asset read any file
//! the CI user can read and put it into a picture and a report. Absolute
//! paths and `..` that leave the folder (also through a symlink) are
//! refused, naming the reference, unless the load allows them
//! ([`Confinement::Anywhere`], `--allow-outside-paths`).

use std::path::{Component, Path, PathBuf};

/// Where a mesh's assets may lie: part of every load's options, never a
/// setting of the process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Confinement {
    /// Inside the mesh's own folder tree.
    #[default]
    MeshFolder,
    /// Anywhere the user can read (`--allow-outside-paths`).
    Anywhere,
}

impl Confinement {
    /// Whether assets may lie outside the mesh's folder.
    pub fn allows_outside(self) -> bool {
        self == Confinement::Anywhere
    }

    /// `base.join(reference)`, if this confinement lets the mesh read it
    /// (see [`resolve_inside`]).
    pub(crate) fn resolve(
        self,
        root: &Path,
        base: &Path,
        reference: &str,
    ) -> Result<PathBuf, Refused> {
        match self {
            Confinement::Anywhere => Ok(base.join(reference)),
            Confinement::MeshFolder => resolve_inside(root, base, reference),
        }
    }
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

/// `folder` as an absolute path with `.`, `..` and symbolic links resolved:
/// the one form every confinement decision is made in, whatever form the
/// mesh's path took (a bare name, whose folder is `""`, `./`, relative,
/// absolute, or through a symlink). A folder that cannot be resolved
/// (gone) is made absolute lexically.
pub fn canonical_folder(folder: &Path) -> PathBuf {
    let folder = if folder.as_os_str().is_empty() {
        Path::new(".")
    } else {
        folder
    };
    std::fs::canonicalize(folder).unwrap_or_else(|_| {
        std::path::absolute(folder)
            .map(|a| lexical(&a))
            .unwrap_or_else(|_| folder.to_owned())
    })
}

/// Whether `file` (any form) lies inside `root` (a [`canonical_folder`])
/// once made absolute with its symbolic links resolved. A file that does
/// not exist is judged by its absolute lexical form.
pub fn lies_inside(root: &Path, file: &Path) -> bool {
    let real = std::fs::canonicalize(file).unwrap_or_else(|_| {
        std::path::absolute(file)
            .map(|a| lexical(&a))
            .unwrap_or_else(|_| file.to_owned())
    });
    real.starts_with(root)
}

/// The files a load read, as [`Scene::assets`](super::Scene::assets)
/// holds them: canonical, sorted, each once.
pub(crate) fn asset_list<'a>(files: impl IntoIterator<Item = &'a Path>) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = files
        .into_iter()
        .map(|f| std::fs::canonicalize(f).unwrap_or_else(|_| f.to_owned()))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// A reference a mesh may not follow: which, why, and the folder it must
/// stay in. The loaders put it into their `SceneError`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{reference}` {why}: a mesh may read only files in its own folder ({}); --allow-outside-paths lifts this", folder.display())]
pub struct Refused {
    pub reference: String,
    pub why: &'static str,
    pub folder: PathBuf,
}

/// `base.join(reference)`, if it lies inside `root` (the mesh's folder).
/// The decision is made on the canonical forms of `root` and `base`, so a
/// bare mesh name decides as its absolute path does; the path returned
/// keeps the caller's form (for messages and reading).
fn resolve_inside(root: &Path, base: &Path, reference: &str) -> Result<PathBuf, Refused> {
    let file = base.join(reference);
    let real_root = canonical_folder(root);
    let refuse = |why: &'static str| {
        Err(Refused {
            reference: reference.to_owned(),
            why,
            folder: real_root.clone(),
        })
    };
    if Path::new(reference).is_absolute() {
        return refuse("is an absolute path");
    }
    if !lexical(&canonical_folder(base).join(reference)).starts_with(&real_root) {
        return refuse("leaves the mesh's folder");
    }
    // A symlink inside the folder may still point outside it.
    if !lies_inside(&real_root, &file) {
        return refuse("is a symlink that leaves the mesh's folder");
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
            resolve_inside(root, root, "tex/a.jpg").unwrap(),
            Path::new("fixtures/mask/tex/a.jpg")
        );
        assert!(resolve_inside(root, &root.join("sub"), "../b.png").is_ok());
        for bad in ["../../../../etc/passwd", "/etc/passwd", "sub/../../x.bin"] {
            let e = resolve_inside(root, root, bad).unwrap_err().to_string();
            assert!(
                e.contains(bad) && e.contains("--allow-outside-paths"),
                "{e}"
            );
        }
    }

    /// A bare mesh name has the folder `""`: the decision is the same as
    /// for its absolute path, and the message names the resolved folder
    /// (it once read `()` and let `../x` through).
    #[test]
    fn a_bare_names_folder_decides_as_its_absolute_path() {
        let cwd = std::env::current_dir().unwrap();
        for bad in ["../secret.png", "a/../../secret.png"] {
            let e = resolve_inside(Path::new(""), Path::new(""), bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("leaves the mesh's folder"), "{e}");
            assert!(e.contains(&format!("({})", cwd.display())), "{e}");
        }
        assert!(resolve_inside(Path::new(""), Path::new(""), "/etc/passwd").is_err());
        assert_eq!(
            resolve_inside(Path::new(""), Path::new(""), "tex.png").unwrap(),
            Path::new("tex.png")
        );
        assert_eq!(canonical_folder(Path::new("")), cwd.canonicalize().unwrap());
    }

    #[test]
    fn a_symlink_out_of_the_folder_is_refused_in_every_form() {
        let dir = std::env::temp_dir().join(format!("vkgate-confine-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("mesh")).unwrap();
        std::fs::write(dir.join("secret.png"), b"x").unwrap();
        std::os::unix::fs::symlink(dir.join("secret.png"), dir.join("mesh/tex.png")).unwrap();
        std::os::unix::fs::symlink(dir.join("mesh"), dir.join("link")).unwrap();
        for root in [dir.join("mesh"), dir.join("link"), dir.join("mesh/./")] {
            let e = resolve_inside(&root, &root, "tex.png")
                .unwrap_err()
                .to_string();
            assert!(e.contains("symlink"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
