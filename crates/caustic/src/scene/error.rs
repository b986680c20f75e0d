//! Scene errors: every message names the file, the line and the element, and what was expected.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A problem at a known place in a scene file.
    #[error("{file}:{line}: <{element}>: {message}")]
    At { file: PathBuf, line: u32, element: String, message: String },
    /// A file that could not be read or parsed as a whole.
    #[error("{file}: {message}")]
    File { file: PathBuf, message: String },
    /// A parameter given outside a scene file (`-P name=value`, a Python keyword).
    #[error("{origin}: {message}")]
    Param { origin: String, message: String },
    /// A scene that is inconsistent as a whole.
    #[error("invalid scene: {0}")]
    Invalid(String),
}

impl SceneError {
    pub fn invalid(msg: impl Into<String>) -> SceneError {
        SceneError::Invalid(msg.into())
    }
}
