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

/// The size of a regular file; devices, pipes and folders are refused (a reference to
/// `/dev/zero` in a scene file must not be read to its end).
pub(crate) fn regular_file_len(path: &std::path::Path) -> Result<u64, String> {
    let m = std::fs::metadata(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    if !m.is_file() {
        return Err(format!("{}: not a regular file", path.display()));
    }
    Ok(m.len())
}
