//! The error type of scene loading and rendering.
use thiserror::Error;

/// What can go wrong loading or rendering a scene.
#[derive(Debug, Error)]
pub enum Error {
    /// A pipeline call failed.
    #[error(transparent)]
    Pipeline(#[from] protok::Error),
    /// A file could not be loaded.
    #[error("{path}: {message}")]
    Load {
        /// The file.
        path: String,
        /// What is wrong, naming the object (mesh, material, node) at fault.
        message: String,
    },
    /// An unknown name (built-in scene, camera) was asked for.
    #[error("{0}")]
    Unknown(String),
}
