//! The one error type of the pipeline crate. Messages name the object and the value at fault.
use thiserror::Error;

/// Everything that can go wrong in a protok call.
#[derive(Debug, Error)]
pub enum Error {
    /// A size of zero or beyond a limit.
    #[error("{what}: size {width}x{height} is invalid ({why})")]
    InvalidSize {
        /// The object being created.
        what: &'static str,
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Which rule the size breaks.
        why: String,
    },
    /// An index of an indexed draw points past the vertex buffer.
    #[error("draw: index {index} (at position {position} of the index buffer, base vertex {base_vertex}) is out of range for a vertex buffer of {vertex_count} vertices")]
    IndexOutOfRange {
        /// The index value read.
        index: i64,
        /// Its position in the index buffer.
        position: usize,
        /// The draw's base vertex.
        base_vertex: i32,
        /// Number of vertices bound.
        vertex_count: usize,
    },
    /// The draw's vertex or index range does not fit the bound buffer.
    #[error("draw: {what} range {first}..{end} does not fit a buffer of {len}")]
    RangeOutOfBounds {
        /// "vertex" or "index".
        what: &'static str,
        /// First element.
        first: usize,
        /// One past the last element.
        end: usize,
        /// Buffer length.
        len: usize,
    },
    /// Render targets bound together differ in size.
    #[error("render targets: {what} is {width}x{height} but the first target is {expected_width}x{expected_height}")]
    MismatchedTargets {
        /// Which target.
        what: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The size of the first target.
        expected_width: u32,
        /// The size of the first target.
        expected_height: u32,
    },
    /// The pipeline state is inconsistent with itself or the bound targets.
    #[error("pipeline: {0}")]
    InvalidState(String),
    /// A cap of [`Limits`](crate::Limits) (or a fixed maximum of the device) was exceeded.
    #[error("limit exceeded: {what}: {value} exceeds the limit {cap} = {limit}")]
    LimitExceeded {
        /// What was counted, naming the object.
        what: String,
        /// The name of the cap (a field of `Limits`, or the fixed maximum).
        cap: &'static str,
        /// The requested value.
        value: u64,
        /// The cap.
        limit: u64,
    },
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// Invalid texture data or parameters.
    #[error("texture: {0}")]
    Texture(String),
    /// The thread pool could not be created.
    #[error("device: could not start {threads} worker threads: {message}")]
    ThreadPool {
        /// Requested threads.
        threads: usize,
        /// The cause.
        message: String,
    },
}

impl Error {
    /// The message without the file name an [`Error::Io`] starts with, for a caller that
    /// names the file itself (every other error as displayed).
    ///
    /// ```
    /// let e = protok::Limits::DEFAULT.check_file(std::path::Path::new("/")).unwrap_err();
    /// assert_eq!(e.to_string(), "/: not a regular file");
    /// assert_eq!(e.without_path(), "not a regular file");
    /// ```
    pub fn without_path(self) -> String {
        match self {
            Error::Io { message, .. } => message,
            other => other.to_string(),
        }
    }
}

/// `Result` with protok's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
