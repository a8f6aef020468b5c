//! Caps on what one input may make protok allocate or do: the guard rails for untrusted
//! files and draws from buggy code.
//!
//! Stage: set-up. A [`Device`](crate::Device) checks every draw against its limits (vertex,
//! index and instance counts); the loaders (images, and in protok-scene glTF and OBJ, in
//! protok-fx effect files, in the CLI traces) check sizes against them *before* they allocate,
//! and charge what they do allocate to an [`Allocation`] budget. Exceeding a cap is
//! [`Error::LimitExceeded`], whose message names the cap, the value and the limit.
//!
//! The defaults keep one hostile file from exhausting the memory of a small server (a few
//! GiB at most) while leaving room for every real asset protok renders:
//!
//! ```
//! use protok::Limits;
//! let limits = Limits::default();
//! assert_eq!(limits.max_texture_dimension, 16_384);
//! assert!(limits.check_target("render target", 1920, 1080).is_ok());
//! let err = limits.check_target("render target", 16_384, 16_384).unwrap_err();
//! assert!(err.to_string().contains("max_target_pixels"), "{err}");
//!
//! // A stricter budget for thumbnails of uploaded files.
//! let strict = Limits { max_texture_dimension: 2048, ..Limits::default() };
//! assert!(strict.check_texture("image", 4096, 4096, 1).is_err());
//! ```
use crate::error::{Error, Result};

/// Configurable caps (see the [module](self) documentation). Every field is a maximum; a
/// value equal to it is allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest width, height or depth of a texture, or of an image decoded into one.
    pub max_texture_dimension: u32,
    /// Most texels of one texture's top level (width x height x depth or layers).
    pub max_texture_texels: u64,
    /// Largest width or height of a render target.
    pub max_target_dimension: u32,
    /// Most pixels of one render target (width x height, supersampling included).
    pub max_target_pixels: u64,
    /// Most vertices of one vertex buffer (a draw's, a mesh's).
    pub max_vertices: u64,
    /// Most indices of one index buffer (a draw's, a mesh's).
    pub max_indices: u64,
    /// Most instances of one draw.
    pub max_instances: u64,
    /// Most vertex-program invocations of one draw (vertices or indices drawn x instances).
    pub max_vertex_invocations: u64,
    /// Most bytes one loaded file may make protok allocate in all: its contents, its
    /// buffers, its decoded images and meshes.
    pub max_allocation: u64,
}

impl Limits {
    /// The defaults: textures and targets up to 16384 on a side, 2^26 texels and pixels
    /// (a 8192x8192 target), 2^24 vertices and 2^26 indices per buffer, 2^20 instances and
    /// 2^30 vertex invocations per draw, 2 GiB allocated per loaded file.
    pub const DEFAULT: Limits = Limits {
        max_texture_dimension: 16_384,
        max_texture_texels: 1 << 26,
        max_target_dimension: 16_384,
        max_target_pixels: 1 << 26,
        max_vertices: 1 << 24,
        max_indices: 1 << 26,
        max_instances: 1 << 20,
        max_vertex_invocations: 1 << 30,
        max_allocation: 2 << 30,
    };

    /// No caps beyond the hardware-like maxima that texture and target creation always
    /// enforce (for trusted input only).
    pub const UNLIMITED: Limits = Limits {
        max_texture_dimension: u32::MAX,
        max_texture_texels: u64::MAX,
        max_target_dimension: u32::MAX,
        max_target_pixels: u64::MAX,
        max_vertices: u64::MAX,
        max_indices: u64::MAX,
        max_instances: u64::MAX,
        max_vertex_invocations: u64::MAX,
        max_allocation: u64::MAX,
    };

    /// `Ok` when `value <= limit`, else the error naming `what`, the cap and both numbers.
    pub fn check(what: &str, cap: &'static str, value: u64, limit: u64) -> Result<()> {
        if value > limit {
            return Err(Error::LimitExceeded {
                what: what.to_string(),
                cap,
                value,
                limit,
            });
        }
        Ok(())
    }

    /// The size in bytes of the file at `path`, checked before anything reads it: it must be
    /// a regular file (a device such as `/dev/zero`, a pipe or a folder named where a file is
    /// expected is refused, since reading it may never end) and no larger than
    /// `max_allocation`. Every protok loader calls this first.
    ///
    /// ```
    /// use protok::Limits;
    /// let err = Limits::DEFAULT.check_file(std::path::Path::new("/dev/zero")).unwrap_err();
    /// assert!(err.to_string().contains("not a regular file"), "{err}");
    /// ```
    pub fn check_file(&self, path: &std::path::Path) -> Result<u64> {
        let io = |message: String| Error::Io {
            path: path.display().to_string(),
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| io(format!("cannot read: {e}")))?;
        if !meta.is_file() {
            return Err(io("not a regular file".into()));
        }
        Limits::check(
            "file size (bytes)",
            "max_allocation",
            meta.len(),
            self.max_allocation,
        )
        .map_err(|e| io(e.to_string()))?;
        Ok(meta.len())
    }

    /// A texture (or an image to decode into one) of `width` x `height` x `depth` (depth or
    /// layers; 1 for 2D) against `max_texture_dimension` and `max_texture_texels`.
    pub fn check_texture(&self, what: &str, width: u32, height: u32, depth: u32) -> Result<()> {
        let side = width.max(height).max(depth);
        Self::check(
            &format!("{what}: the largest side of {width}x{height}x{depth}"),
            "max_texture_dimension",
            side as u64,
            self.max_texture_dimension as u64,
        )?;
        Self::check(
            &format!("{what}: the texels of {width}x{height}x{depth}"),
            "max_texture_texels",
            width as u64 * height as u64 * depth as u64,
            self.max_texture_texels,
        )
    }

    /// A render target of `width` x `height` against `max_target_dimension` and
    /// `max_target_pixels`.
    pub fn check_target(&self, what: &str, width: u32, height: u32) -> Result<()> {
        Self::check(
            &format!("{what}: the largest side of {width}x{height}"),
            "max_target_dimension",
            width.max(height) as u64,
            self.max_target_dimension as u64,
        )?;
        Self::check(
            &format!("{what}: the pixels of {width}x{height}"),
            "max_target_pixels",
            width as u64 * height as u64,
            self.max_target_pixels,
        )
    }

    /// A buffer of `n` vertices against `max_vertices`.
    pub fn check_vertices(&self, what: &str, n: u64) -> Result<()> {
        Self::check(
            &format!("{what}: vertices"),
            "max_vertices",
            n,
            self.max_vertices,
        )
    }

    /// A buffer of `n` indices against `max_indices`.
    pub fn check_indices(&self, what: &str, n: u64) -> Result<()> {
        Self::check(
            &format!("{what}: indices"),
            "max_indices",
            n,
            self.max_indices,
        )
    }

    /// A draw of `elements` vertices or indices and `instances` instances against
    /// `max_instances` and `max_vertex_invocations`.
    pub fn check_draw(&self, elements: u64, instances: u64) -> Result<()> {
        Self::check(
            "draw: instances",
            "max_instances",
            instances,
            self.max_instances,
        )?;
        Self::check(
            &format!("draw: vertex invocations ({elements} x {instances} instances)"),
            "max_vertex_invocations",
            elements.saturating_mul(instances),
            self.max_vertex_invocations,
        )
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// What one load has allocated so far, against [`Limits::max_allocation`].
///
/// ```
/// use protok::{Allocation, Limits};
/// let limits = Limits { max_allocation: 1000, ..Limits::default() };
/// let mut budget = Allocation::new(&limits);
/// budget.charge("scene.gltf: buffer 0", 600).unwrap();
/// let err = budget.charge("scene.gltf: image 1", 600).unwrap_err();
/// assert!(err.to_string().contains("max_allocation"), "{err}");
/// assert_eq!(budget.used(), 600); // a refused charge is not counted
/// ```
#[derive(Clone, Debug)]
pub struct Allocation {
    limit: u64,
    used: u64,
}

impl Allocation {
    /// An empty budget of `limits.max_allocation` bytes.
    pub fn new(limits: &Limits) -> Allocation {
        Allocation {
            limit: limits.max_allocation,
            used: 0,
        }
    }

    /// Counts `bytes` more, or fails (counting nothing) when the total would pass the cap.
    pub fn charge(&mut self, what: &str, bytes: u64) -> Result<()> {
        let total = self.used.saturating_add(bytes);
        Limits::check(
            &format!("{what} ({bytes} bytes): the load's total allocation"),
            "max_allocation",
            total,
            self.limit,
        )?;
        self.used = total;
        Ok(())
    }

    /// Bytes counted so far.
    pub fn used(&self) -> u64 {
        self.used
    }
}
