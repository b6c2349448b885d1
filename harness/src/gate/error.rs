//! The gate's error for the commands that drive a renderer directly
//! (`envelope`, `calibrate`, and the measuring commands above them): it
//! keeps what it came from, so that the command tells a full disk or a
//! lost device (`commands::Failure`) from bad input, and says which case.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum GateError {
    /// A case could not be drawn: its name, what was drawn, the renderer's
    /// error.
    #[error("{case}: {what}{source}")]
    Render {
        case: String,
        /// `"coverage pass: "`, or empty for the case's own frame.
        what: &'static str,
        #[source]
        source: vkgate_renderer::RenderError,
    },
    #[error(transparent)]
    Device(#[from] vkgate_renderer::RenderError),
    #[error(transparent)]
    Picture(#[from] crate::gate::compare::ImageFileError),
    #[error(transparent)]
    Results(#[from] crate::results::ResultsError),
    #[error(transparent)]
    Scene(#[from] vkgate_renderer::scene::SceneError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The input is not what the command needs; the message says what.
    #[error("{0}")]
    Input(String),
}

impl GateError {
    /// `renderer.render(..).map_err(GateError::drawing(&case.name, ""))`.
    pub fn drawing<'a>(
        case: &'a str,
        what: &'static str,
    ) -> impl FnOnce(vkgate_renderer::RenderError) -> GateError + 'a {
        move |source| GateError::Render {
            case: case.to_owned(),
            what,
            source,
        }
    }
}

/// A message of the gate's own (a check that failed): `?` on a `String`.
impl From<String> for GateError {
    fn from(message: String) -> Self {
        GateError::Input(message)
    }
}
