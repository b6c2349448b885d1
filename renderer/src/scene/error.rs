//! Scene loading errors: which file, and what is wrong with it.
//!
//! Display is `"<file>: <problem>"` with the problem a lowercase fragment, so
//! that the harness can print it as is (CONTRIBUTING, "Errors are data": name
//! the file and what is wrong with it).

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct SceneError {
    /// The mesh file that was being loaded.
    pub path: PathBuf,
    pub kind: SceneErrorKind,
}

impl SceneError {
    pub fn new(path: &Path, kind: SceneErrorKind) -> Self {
        SceneError {
            path: path.to_path_buf(),
            kind,
        }
    }

    /// Shorthand for [`SceneErrorKind::Invalid`].
    pub fn invalid(path: &Path, problem: impl Into<String>) -> Self {
        Self::new(path, SceneErrorKind::Invalid(problem.into()))
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneErrorKind {
    #[error("unknown mesh format (expected .obj, .gltf or .glb)")]
    UnknownFormat,
    /// The mesh file itself (or a buffer / material library it names) could
    /// not be read.
    #[error("cannot read {what}: {error}")]
    Io { what: String, error: String },
    /// The file parsed but holds nothing to draw.
    #[error("contains no triangles")]
    NoTriangles,
    /// A texture could not be found or decoded.
    #[error("texture {texture} (used by {used_by}): {problem}")]
    Texture {
        /// The texture file (or `<file>#image<N>` for an embedded image).
        texture: String,
        /// The material, and MTL file for OBJ, that referenced it.
        used_by: String,
        problem: String,
    },
    /// A parser panicked; the panic was contained (see `Scene::load_with`).
    #[error("malformed file (the {parser} parser panicked: {message})")]
    Panicked {
        parser: &'static str,
        message: String,
    },
    #[error("{0}")]
    Invalid(String),
}
