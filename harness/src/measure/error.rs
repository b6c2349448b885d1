//! The measuring commands' error: what the gate below them gave (kept, so
//! that the command tells a full disk or a lost device from bad input),
//! or a measurement that cannot be made with what it was given.

use crate::gate::error::GateError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    #[error(transparent)]
    Gate(#[from] GateError),
    #[error(transparent)]
    Device(#[from] vkgate_renderer::RenderError),
    #[error(transparent)]
    Picture(#[from] crate::gate::compare::ImageFileError),
    #[error(transparent)]
    Results(#[from] crate::results::ResultsError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// What was asked cannot be measured; the message says why.
    #[error("{0}")]
    Input(String),
}

/// A message of the measurement's own: `?` on a `String` or `&str`.
impl From<String> for MeasureError {
    fn from(message: String) -> Self {
        MeasureError::Input(message)
    }
}

impl From<&str> for MeasureError {
    fn from(message: &str) -> Self {
        MeasureError::Input(message.to_owned())
    }
}
