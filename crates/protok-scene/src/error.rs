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

/// The size of a regular file within `limits.max_allocation` ([`protok::Limits::check_file`]);
/// devices, pipes and folders are refused (a reference to `/dev/zero` in a scene file must
/// not be read to its end). The message gives the reason only: the caller names the file.
pub(crate) fn file_len(limits: &protok::Limits, path: &std::path::Path) -> Result<u64, String> {
    limits.check_file(path).map_err(protok::Error::without_path)
}

/// [`file_len`] of a file a scene refers to, its message naming that file.
pub(crate) fn referenced_file_len(
    limits: &protok::Limits,
    path: &std::path::Path,
) -> Result<u64, String> {
    file_len(limits, path).map_err(|m| format!("{}: {m}", path.display()))
}
