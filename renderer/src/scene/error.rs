//! Scene loading errors: which file, and what is wrong with it.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct SceneError {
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
}

#[derive(Debug, thiserror::Error)]
pub enum SceneErrorKind {
    #[error("unknown mesh format (expected .obj, .gltf or .glb)")]
    UnknownFormat,
    #[error("{0}")]
    Invalid(String),
}
