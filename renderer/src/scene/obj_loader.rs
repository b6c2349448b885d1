//! (being written)
use super::*;
pub fn load(path: &Path, _l: &TextureLimits) -> Result<Scene, SceneError> {
    Err(SceneError::new(path, SceneErrorKind::UnknownFormat))
}
