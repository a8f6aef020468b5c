//! Render targets and depth-stencil buffers, stored in screen tiles.
//!
//! Stage: targets (written by the merge stage). Pixels are kept tile by tile
//! ([`TILE_SIZE`]² pixels per tile, row-major inside a tile) so that each worker thread owns
//! whole tiles of every bound target as disjoint slices: the back end runs tiles in parallel
//! without locks and without `unsafe`. Read back converts to ordinary row-major images.
use crate::error::{Error, Result};
use crate::resources::format::{f32_to_unorm8, linear_to_srgb, ColorFormat, DepthFormat};
use crate::resources::lanes;
use glam::Vec4;
use std::path::Path;

/// Side of a screen tile in pixels. 64x64 RGBA8 colour plus 32-bit depth is 32 KiB: a tile's
/// working set stays in L2.
pub const TILE_SIZE: u32 = 64;
/// `log2(TILE_SIZE)`.
pub const TILE_SHIFT: u32 = 6;
/// Pixels per tile.
pub const TILE_PIXELS: usize = (TILE_SIZE * TILE_SIZE) as usize;

/// The largest width or height of a target (as Vulkan's `maxFramebufferWidth` of most GPUs).
pub const MAX_TARGET_DIMENSION: u32 = 16_384;

/// Tiled layout shared by colour and depth-stencil targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileGrid {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Tiles per row.
    pub tiles_x: u32,
    /// Tile rows.
    pub tiles_y: u32,
}

impl TileGrid {
    pub(crate) fn new(what: &'static str, width: u32, height: u32) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidSize {
                what,
                width,
                height,
                why: "width and height must be at least 1".into(),
            });
        }
        if width > MAX_TARGET_DIMENSION || height > MAX_TARGET_DIMENSION {
            return Err(Error::InvalidSize {
                what,
                width,
                height,
                why: format!("the largest supported dimension is {MAX_TARGET_DIMENSION}"),
            });
        }
        Ok(TileGrid {
            width,
            height,
            tiles_x: width.div_ceil(TILE_SIZE),
            tiles_y: height.div_ceil(TILE_SIZE),
        })
    }

    /// Number of tiles.
    pub fn tile_count(&self) -> usize {
        (self.tiles_x * self.tiles_y) as usize
    }

    /// The runs of a row that are contiguous in storage: `(first x, pixels)` per tile column.
    pub fn row_spans(&self) -> impl Iterator<Item = (u32, usize)> + '_ {
        (0..self.tiles_x).map(move |t| {
            let x0 = t * TILE_SIZE;
            (x0, (self.width - x0).min(TILE_SIZE) as usize)
        })
    }

    /// Index of pixel (x, y) in tiled storage: [`row_offset`](Self::row_offset)`(y)` plus
    /// [`col_offset`](Self::col_offset)`(x)`.
    ///
    /// ```
    /// # use protok::*;
    /// let t = ColorTarget::new(100, 70, ColorFormat::Rgba8Unorm).unwrap();
    /// let g = t.grid();
    /// // Pixel (65, 1) is the second row of the second tile (64x64 tiles).
    /// assert_eq!(g.index(65, 1), 64 * 64 + 64 + 1);
    /// assert_eq!(g.index(65, 1), g.row_offset(1) + g.col_offset(65));
    /// ```
    #[inline(always)]
    pub fn index(&self, x: u32, y: u32) -> usize {
        self.row_offset(y) + self.col_offset(x)
    }

    /// The part of [`index`](Self::index) that depends on the row: the start of the row's
    /// tile row, plus the row within its tile.
    #[inline(always)]
    pub fn row_offset(&self, y: u32) -> usize {
        (y >> TILE_SHIFT) as usize * self.tiles_x as usize * TILE_PIXELS
            + ((y & (TILE_SIZE - 1)) * TILE_SIZE) as usize
    }

    /// The part of [`index`](Self::index) that depends on the column: the start of the
    /// column's tile within a tile row, plus the column within its tile.
    #[inline(always)]
    pub fn col_offset(&self, x: u32) -> usize {
        (x >> TILE_SHIFT) as usize * TILE_PIXELS + (x & (TILE_SIZE - 1)) as usize
    }
}

/// One encoded pixel of a colour format: the value a deferred clear gives every pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ClearPixel {
    bytes: [u8; 16],
    bpp: usize,
}

impl ClearPixel {
    /// `color` encoded by `format`.
    fn new(format: ColorFormat, color: Vec4) -> Self {
        let bpp = format.bytes_per_pixel();
        let mut bytes = [0u8; 16];
        format.encode(color, &mut bytes[..bpp]);
        ClearPixel { bytes, bpp }
    }

    /// The stored bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.bytes[..self.bpp]
    }

    /// Writes the pixel over all of `dst` (whole pixels): a run of pixels built once, then
    /// copied in runs, rather than one small copy per pixel.
    pub(crate) fn fill(&self, dst: &mut [u8]) {
        // 192 bytes: a multiple of every pixel size (1, 2, 3, 4, 8, 16).
        const RUN: usize = 192;
        let mut run = [0u8; RUN];
        for px in run.chunks_exact_mut(self.bpp) {
            px.copy_from_slice(self.bytes());
        }
        let mut chunks = dst.chunks_exact_mut(RUN);
        for c in &mut chunks {
            c.copy_from_slice(&run);
        }
        // The rest is whole pixels, so a prefix of the run.
        let rest = chunks.into_remainder();
        let n = rest.len();
        rest.copy_from_slice(&run[..n]);
    }
}

/// A colour render target (also readable as a texture by a later pass).
///
/// A clear is deferred, as a GPU's fast clear is: [`clear`](Self::clear) records the value,
/// every read sees it, and the next draw into the target writes it tile by tile, each tile
/// just before its primitives (while it is in cache), instead of a separate pass over the
/// whole target.
#[derive(Clone, Debug)]
pub struct ColorTarget {
    pub(crate) grid: TileGrid,
    pub(crate) format: ColorFormat,
    /// Tiled pixels; stale while `pending` is set.
    data: Vec<u8>,
    /// A clear not yet written into `data`: every pixel holds this value.
    pending: Option<ClearPixel>,
}

impl ColorTarget {
    /// Allocates a target cleared to transparent black.
    ///
    /// ```
    /// use protok::{ColorTarget, ColorFormat};
    /// let t = ColorTarget::new(320, 240, ColorFormat::Rgba8Unorm).unwrap();
    /// assert_eq!((t.width(), t.height()), (320, 240));
    /// assert!(ColorTarget::new(0, 10, ColorFormat::Rgba8Unorm).is_err());
    /// ```
    pub fn new(width: u32, height: u32, format: ColorFormat) -> Result<Self> {
        let grid = TileGrid::new("colour target", width, height)?;
        let bytes = grid.tile_count() * TILE_PIXELS * format.bytes_per_pixel();
        Ok(ColorTarget {
            grid,
            format,
            data: vec![0; bytes],
            pending: None,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.grid.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.grid.height
    }
    /// The pixel format.
    pub fn format(&self) -> ColorFormat {
        self.format
    }
    /// The tile layout.
    pub fn grid(&self) -> TileGrid {
        self.grid
    }

    /// Fills every pixel with `color` (linear; encoded by the format). Deferred: the value is
    /// recorded now, and reads see it at once; the next draw writes it into each tile just
    /// before the tile's primitives.
    ///
    /// ```
    /// use protok::{ColorFormat, ColorTarget};
    /// use protok::glam::Vec4;
    /// let mut t = ColorTarget::new(70, 70, ColorFormat::Rgba8Unorm).unwrap();
    /// t.clear(Vec4::new(1.0, 0.5, 0.0, 1.0));
    /// assert_eq!(t.pixel_bytes(69, 3), [255, 128, 0, 255]);
    /// assert_eq!(t.pixel(0, 0), Vec4::new(1.0, 128.0 / 255.0, 0.0, 1.0));
    /// ```
    pub fn clear(&mut self, color: Vec4) {
        self.pending = Some(ClearPixel::new(self.format, color));
    }

    /// Writes a pending clear into the pixels.
    fn settle(&mut self) {
        if let Some(px) = self.pending.take() {
            px.fill(&mut self.data);
        }
    }

    /// The tiled pixels for a draw to write, and the clear (if any) that each tile must
    /// receive before its primitives: the draw takes over the pending clear.
    pub(crate) fn tiles_for_draw(&mut self) -> (&mut [u8], Option<ClearPixel>) {
        (&mut self.data, self.pending.take())
    }

    /// Uploads an image of stored-format pixels, row-major from the top row
    /// (`width * height * bytes_per_pixel` bytes).
    pub fn write_pixels(&mut self, bytes: &[u8]) -> Result<()> {
        let bpp = self.format.bytes_per_pixel();
        let need = (self.width() * self.height()) as usize * bpp;
        if bytes.len() != need {
            return Err(Error::InvalidState(format!(
                "colour target upload: {} bytes for a {}x{} {:?} target, expected {need}",
                bytes.len(),
                self.width(),
                self.height(),
                self.format
            )));
        }
        // Settled first: the pixels of partial tiles outside the image keep the clear.
        self.settle();
        let row = self.width() as usize * bpp;
        for (y, src) in bytes.chunks_exact(row).enumerate() {
            for (x0, n) in self.grid.row_spans() {
                let i = self.grid.index(x0, y as u32) * bpp;
                let j = x0 as usize * bpp;
                self.data[i..i + n * bpp].copy_from_slice(&src[j..j + n * bpp]);
            }
        }
        Ok(())
    }

    /// Copies row `y`'s stored bytes, left to right, into `out` (`width * bytes_per_pixel`
    /// bytes): the row-major read of one row, a tile's run of pixels at a time.
    ///
    /// ```
    /// use protok::{ColorFormat, ColorTarget};
    /// use protok::glam::Vec4;
    /// let mut t = ColorTarget::new(100, 3, ColorFormat::Rgba8Unorm).unwrap();
    /// t.clear(Vec4::new(1.0, 0.0, 0.0, 1.0));
    /// let mut row = vec![0; 400];
    /// t.read_row(2, &mut row).unwrap();
    /// assert!(row.chunks(4).all(|p| p == [255, 0, 0, 255]));
    /// ```
    pub fn read_row(&self, y: u32, out: &mut [u8]) -> Result<()> {
        let bpp = self.format.bytes_per_pixel();
        let need = self.width() as usize * bpp;
        if y >= self.height() || out.len() != need {
            return Err(Error::InvalidState(format!(
                "row read: row {y} into {} bytes of a {}x{} target, expected row < {} and {need} bytes",
                out.len(),
                self.width(),
                self.height(),
                self.height()
            )));
        }
        if let Some(px) = &self.pending {
            px.fill(out);
            return Ok(());
        }
        for (x0, n) in self.grid.row_spans() {
            let i = self.grid.index(x0, y) * bpp;
            let j = x0 as usize * bpp;
            out[j..j + n * bpp].copy_from_slice(&self.data[i..i + n * bpp]);
        }
        Ok(())
    }

    /// The stored bytes of pixel (x, y) (row 0 is the top of the image).
    pub fn pixel_bytes(&self, x: u32, y: u32) -> &[u8] {
        let bpp = self.format.bytes_per_pixel();
        let i = self.grid.index(x, y) * bpp;
        let px = &self.data[i..i + bpp];
        match &self.pending {
            Some(c) => c.bytes(),
            None => px,
        }
    }

    /// Pixel (x, y) decoded to linear RGBA. Panics if (x, y) is outside the target.
    pub fn pixel(&self, x: u32, y: u32) -> Vec4 {
        assert!(
            x < self.width() && y < self.height(),
            "pixel ({x}, {y}) outside the target"
        );
        self.format.decode(self.pixel_bytes(x, y))
    }

    /// Pixel (x, y) decoded, with out-of-range coordinates clamped to the edge.
    #[inline]
    pub fn texel_clamped(&self, x: i32, y: i32) -> Vec4 {
        let x = x.clamp(0, self.width() as i32 - 1) as u32;
        let y = y.clamp(0, self.height() as i32 - 1) as u32;
        self.format.decode(self.pixel_bytes(x, y))
    }

    /// All pixels decoded to linear RGBA, row-major from the top row.
    pub fn read_linear(&self) -> Vec<Vec4> {
        let mut out = Vec::with_capacity((self.width() * self.height()) as usize);
        for y in 0..self.height() {
            for x in 0..self.width() {
                out.push(self.format.decode(self.pixel_bytes(x, y)));
            }
        }
        out
    }

    /// The image as 8-bit RGBA, row-major from the top row. 8-bit formats give their stored
    /// bytes (sRGB stays sRGB-encoded); float formats are clamped to [0, 1] and sRGB-encoded,
    /// the display convention for linear HDR values.
    pub fn read_rgba8(&self) -> Vec<u8> {
        if matches!(
            self.format,
            ColorFormat::Rgba8Unorm | ColorFormat::Rgba8Srgb
        ) {
            let row = self.width() as usize * 4;
            let mut out = vec![0; row * self.height() as usize];
            for (y, r) in out.chunks_exact_mut(row).enumerate() {
                // Cannot fail: the row is inside and the buffer its size.
                let _ = self.read_row(y as u32, r);
            }
            return out;
        }
        let mut out = Vec::with_capacity((self.width() * self.height() * 4) as usize);
        for y in 0..self.height() {
            for x in 0..self.width() {
                let b = self.pixel_bytes(x, y);
                match self.format {
                    ColorFormat::Rgba8Unorm | ColorFormat::Rgba8Srgb => out.extend_from_slice(b),
                    ColorFormat::R8Unorm => out.extend_from_slice(&[b[0], 0, 0, 255]),
                    ColorFormat::Rg8Unorm => out.extend_from_slice(&[b[0], b[1], 0, 255]),
                    ColorFormat::Rgb8Unorm | ColorFormat::Rgb8Srgb => {
                        out.extend_from_slice(&[b[0], b[1], b[2], 255])
                    }
                    _ => {
                        let c = self.format.decode(b);
                        out.extend_from_slice(&[
                            f32_to_unorm8(linear_to_srgb(c.x)),
                            f32_to_unorm8(linear_to_srgb(c.y)),
                            f32_to_unorm8(linear_to_srgb(c.z)),
                            f32_to_unorm8(c.w),
                        ]);
                    }
                }
            }
        }
        out
    }

    /// Saves as an 8-bit RGBA PNG (see [`ColorTarget::read_rgba8`] for the conversion).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        save_png_rgba8(
            path.as_ref(),
            self.width(),
            self.height(),
            &self.read_rgba8(),
        )
    }

    /// Saves as a linear 32-bit float RGBA OpenEXR file. Fixed-point formats are decoded first
    /// (sRGB to linear).
    pub fn save_exr(&self, path: impl AsRef<Path>) -> Result<()> {
        save_exr_linear(
            path.as_ref(),
            self.width(),
            self.height(),
            &self.read_linear(),
        )
    }
}

/// Writes row-major RGBA8 pixels to a PNG file.
pub fn save_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    image::save_buffer(path, rgba, width, height, image::ColorType::Rgba8).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: format!("cannot write PNG: {e}"),
    })
}

/// Writes row-major linear RGBA pixels to an OpenEXR file (32-bit float channels).
pub fn save_exr_linear(path: &Path, width: u32, height: u32, px: &[Vec4]) -> Result<()> {
    let w = width as usize;
    exr::prelude::write_rgba_file(path, w, height as usize, |x, y| {
        let c = px[y * w + x];
        (c.x, c.y, c.z, c.w)
    })
    .map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: format!("cannot write EXR: {e}"),
    })
}

/// A depth buffer with an optional stencil aspect (also usable as a shadow map).
///
/// Clears are deferred as a [`ColorTarget`]'s are: reads see them at once, and the next draw
/// writes them tile by tile.
#[derive(Clone, Debug)]
pub struct DepthStencilTarget {
    pub(crate) grid: TileGrid,
    pub(crate) format: DepthFormat,
    /// Depth keys ([`DepthFormat::quantize`]), tiled; stale while `pending_depth` is set.
    depth: Vec<u32>,
    /// Stencil values, tiled (empty without a stencil aspect); stale while
    /// `pending_stencil` is set.
    stencil: Vec<u8>,
    /// A depth clear not yet written: every key is this one.
    pending_depth: Option<u32>,
    /// A stencil clear not yet written: every value is this one.
    pending_stencil: Option<u8>,
}

/// What a draw writes into a depth-stencil target's tiles: the keys, the stencil values
/// (empty without a stencil aspect) and the clears each tile receives first.
pub(crate) struct DepthTiles<'a> {
    pub depth: &'a mut [u32],
    pub stencil: &'a mut [u8],
    pub clear_depth: Option<u32>,
    pub clear_stencil: Option<u8>,
}

impl DepthStencilTarget {
    /// Allocates a buffer with depth 1.0 and stencil 0.
    ///
    /// ```
    /// use protok::{DepthStencilTarget, DepthFormat};
    /// let d = DepthStencilTarget::new(64, 64, DepthFormat::D24UnormS8Uint).unwrap();
    /// assert_eq!(d.depth(3, 4), 1.0);
    /// assert_eq!(d.stencil(3, 4), 0);
    /// ```
    pub fn new(width: u32, height: u32, format: DepthFormat) -> Result<Self> {
        let grid = TileGrid::new("depth-stencil target", width, height)?;
        let n = grid.tile_count() * TILE_PIXELS;
        Ok(DepthStencilTarget {
            grid,
            format,
            depth: vec![format.quantize(1.0); n],
            stencil: if format.has_stencil() {
                vec![0; n]
            } else {
                Vec::new()
            },
            pending_depth: None,
            pending_stencil: None,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.grid.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.grid.height
    }
    /// The format.
    pub fn format(&self) -> DepthFormat {
        self.format
    }
    /// The tile layout.
    pub fn grid(&self) -> TileGrid {
        self.grid
    }

    /// Sets every depth value (clamped to [0, 1]). Deferred like [`ColorTarget::clear`].
    ///
    /// ```
    /// use protok::{DepthFormat, DepthStencilTarget};
    /// let mut d = DepthStencilTarget::new(70, 70, DepthFormat::D32Float).unwrap();
    /// d.clear_depth(0.25);
    /// assert_eq!(d.depth(69, 69), 0.25);
    /// assert_eq!(d.depth_clamped(-5, 80), 0.25);
    /// ```
    pub fn clear_depth(&mut self, z: f32) {
        self.pending_depth = Some(self.format.quantize(z));
    }

    /// Sets every stencil value (no effect without a stencil aspect). Deferred like
    /// [`ColorTarget::clear`].
    pub fn clear_stencil(&mut self, s: u8) {
        if !self.stencil.is_empty() {
            self.pending_stencil = Some(s);
        }
    }

    /// The tiled keys and stencil values for a draw to write, with the clears each tile must
    /// receive before its primitives: the draw takes over the pending clears.
    pub(crate) fn tiles_for_draw(&mut self) -> DepthTiles<'_> {
        DepthTiles {
            depth: &mut self.depth,
            stencil: &mut self.stencil,
            clear_depth: self.pending_depth.take(),
            clear_stencil: self.pending_stencil.take(),
        }
    }

    /// The stored key at tiled index `i` (a pending clear's key while there is one).
    #[inline(always)]
    fn key(&self, i: usize) -> u32 {
        let k = self.depth[i];
        self.pending_depth.unwrap_or(k)
    }

    /// Depth at pixel (x, y). Panics if outside the target.
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        assert!(
            x < self.width() && y < self.height(),
            "pixel ({x}, {y}) outside the target"
        );
        self.format.dequantize(self.key(self.grid.index(x, y)))
    }

    /// Stored depth at an integer texel, coordinates clamped to the edge (shadow-map fetch).
    #[inline]
    pub fn depth_clamped(&self, x: i32, y: i32) -> f32 {
        let x = x.clamp(0, self.width() as i32 - 1) as u32;
        let y = y.clamp(0, self.height() as i32 - 1) as u32;
        self.format.dequantize(self.key(self.grid.index(x, y)))
    }

    /// The stored depths at (xs[0], ys[0]), (xs[1], ys[0]), (xs[0], ys[1]), (xs[1], ys[1]),
    /// coordinates clamped to the edge: [`depth_clamped`](Self::depth_clamped) of each, with
    /// the four keys dequantized together.
    #[inline(always)]
    pub fn depth_footprint(&self, xs: [u32; 2], ys: [u32; 2]) -> [f32; 4] {
        let keys = match self.pending_depth {
            Some(k) => [k; 4],
            None => self.footprint_keys(xs, ys),
        };
        self.format.dequantize4(keys)
    }

    /// [`depth_footprint`](Self::depth_footprint) of four footprints, by tap: `out[k][l]` is
    /// tap k (in `depth_footprint`'s order) of footprint l, whose columns are `xs[0][l]`,
    /// `xs[1][l]` and rows `ys[0][l]`, `ys[1][l]`. The pending clear is checked once, and the
    /// keys are dequantized four at a time.
    #[inline(always)]
    pub fn depth_footprints(&self, xs: [[u32; 4]; 2], ys: [[u32; 4]; 2]) -> [[f32; 4]; 4] {
        let keys = if let Some(k) = self.pending_depth {
            [[k; 4]; 4]
        } else if let Some(keys) = self.footprints_keys_u32(xs, ys) {
            keys
        } else {
            let mut keys = [[0u32; 4]; 4];
            for l in 0..4 {
                let f = self.footprint_keys([xs[0][l], xs[1][l]], [ys[0][l], ys[1][l]]);
                for (tap, key) in keys.iter_mut().zip(f) {
                    tap[l] = key;
                }
            }
            keys
        };
        let f = self.format;
        [
            f.dequantize4(keys[0]),
            f.dequantize4(keys[1]),
            f.dequantize4(keys[2]),
            f.dequantize4(keys[3]),
        ]
    }

    /// [`footprint_keys`](Self::footprint_keys) of four footprints, by tap (`out[k][l]`: tap
    /// k of footprint l), with the addresses computed in `u32` lanes, each step one operation
    /// on the four footprints (a vector operation in the AVX2 copy of the back end, where the
    /// scalar form took about 20 instructions a footprint), and one bounds check for the
    /// sixteen loads instead of one a load. `None` where the depth plane has more than
    /// `u32::MAX` entries (a `u32` address could wrap), which the scalar form serves.
    #[inline(always)]
    fn footprints_keys_u32(&self, xs: [[u32; 4]; 2], ys: [[u32; 4]; 2]) -> Option<[[u32; 4]; 4]> {
        let len = self.depth.len();
        if len > u32::MAX as usize {
            return None;
        }
        let (w, h) = (self.width(), self.height());
        // TileGrid::col_offset and row_offset of the clamped coordinates: each is below
        // the plane's length (the tiles cover every pixel), so neither wraps in u32.
        let stride = self.grid.tiles_x.wrapping_mul(TILE_PIXELS as u32);
        // In u32 lanes (`lanes`, a few SSE2 operations a step).
        const S: i32 = TILE_SHIFT as i32;
        let col = |x: [u32; 4]| {
            let x = lanes::min_n(x, w - 1);
            lanes::or(
                lanes::shl::<{ 2 * S }>(lanes::shr::<S>(x)),
                lanes::and_n(x, TILE_SIZE - 1),
            )
        };
        let row = |y: [u32; 4]| {
            let y = lanes::min_n(y, h - 1);
            lanes::add(
                lanes::mul_n(lanes::shr::<S>(y), stride),
                lanes::shl::<S>(lanes::and_n(y, TILE_SIZE - 1)),
            )
        };
        let (c0, c1) = (col(xs[0]), col(xs[1]));
        let (r0, r1) = (row(ys[0]), row(ys[1]));
        let idx = [
            lanes::add(r0, c0),
            lanes::add(r0, c1),
            lanes::add(r1, c0),
            lanes::add(r1, c1),
        ];
        // One bounds check for the sixteen loads (`len` fits in u32, checked above).
        if !lanes::all_below(idx, len as u32) {
            // Not reached: the clamped coordinates address the plane.
            return None;
        }
        let load = |tap: [u32; 4]| {
            // SAFETY: every index is below `self.depth.len()` (checked above).
            crate::map4(tap, |i| unsafe { *self.depth.get_unchecked(i as usize) })
        };
        Some([load(idx[0]), load(idx[1]), load(idx[2]), load(idx[3])])
    }

    /// The stored keys of a footprint (in [`depth_footprint`](Self::depth_footprint)'s
    /// order), coordinates clamped to the edge, without the pending clear. The tiled address
    /// is `row_offset(y) + col_offset(x)`, so the footprint computes two of each.
    #[inline(always)]
    fn footprint_keys(&self, xs: [u32; 2], ys: [u32; 2]) -> [u32; 4] {
        let (w, h) = (self.width(), self.height());
        let col = |x: u32| self.grid.col_offset(x.min(w - 1));
        let row = |y: u32| self.grid.row_offset(y.min(h - 1));
        let (c0, c1) = (col(xs[0]), col(xs[1]));
        let (r0, r1) = (row(ys[0]), row(ys[1]));
        [
            self.depth[r0 + c0],
            self.depth[r0 + c1],
            self.depth[r1 + c0],
            self.depth[r1 + c1],
        ]
    }

    /// Stencil at pixel (x, y) (0 without a stencil aspect).
    pub fn stencil(&self, x: u32, y: u32) -> u8 {
        assert!(
            x < self.width() && y < self.height(),
            "pixel ({x}, {y}) outside the target"
        );
        if self.stencil.is_empty() {
            0
        } else {
            let s = self.stencil[self.grid.index(x, y)];
            self.pending_stencil.unwrap_or(s)
        }
    }

    /// All depth values, row-major from the top row.
    pub fn read_depth(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity((self.width() * self.height()) as usize);
        for y in 0..self.height() {
            for x in 0..self.width() {
                out.push(self.format.dequantize(self.key(self.grid.index(x, y))));
            }
        }
        out
    }

    /// All stencil values, row-major from the top row (zeros without a stencil aspect).
    pub fn read_stencil(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity((self.width() * self.height()) as usize);
        for y in 0..self.height() {
            for x in 0..self.width() {
                out.push(self.stencil(x, y));
            }
        }
        out
    }

    /// Saves depth as a linear single-value EXR (R = G = B = depth).
    pub fn save_depth_exr(&self, path: impl AsRef<Path>) -> Result<()> {
        let px: Vec<Vec4> = self
            .read_depth()
            .into_iter()
            .map(|d| Vec4::new(d, d, d, 1.0))
            .collect();
        save_exr_linear(path.as_ref(), self.width(), self.height(), &px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CompareFunction, Filter, Sampler, TexelSource, Texture, Wrap};
    use glam::Vec2;

    /// A 70x40 D24 target (two tile columns) with a depth ramp with steps and noise.
    fn ramp_target() -> DepthStencilTarget {
        let mut t = DepthStencilTarget::new(70, 40, DepthFormat::D24UnormS8Uint).unwrap();
        for y in 0..40u32 {
            for x in 0..70u32 {
                let z = ((x * 7 + y * 13) % 50) as f32 / 50.0 + ((x * y) % 3) as f32 * 0.001;
                let i = t.grid.index(x, y);
                t.depth[i] = t.format.quantize(z);
            }
        }
        t
    }

    #[test]
    fn depth_footprints_are_the_clamped_depths() {
        let t = ramp_target();
        for (xs, ys) in [([0, 1], [0, 1]), ([63, 64], [31, 32]), ([68, 69], [38, 39])] {
            let f = t.depth_footprint(xs, ys);
            let expect = [(0, 0), (1, 0), (0, 1), (1, 1)]
                .map(|(i, j)| t.depth_clamped(xs[i] as i32, ys[j] as i32));
            assert_eq!(f, expect);
        }
        // Past the edge: clamped, like depth_clamped.
        let f = t.depth_footprint([69, 900], [39, 40]);
        assert_eq!(f, [t.depth(69, 39); 4]);
    }

    #[test]
    fn four_footprints_are_four_single_footprints() {
        let mut t = ramp_target();
        // Across tile edges (63/64), at and past the target's edges (69, 39), far outside.
        let xs = [[0, 63, 68, 900], [1, 64, 69, 901]];
        let ys = [[0, 31, 38, 63], [1, 32, 39, u32::MAX]];
        for pass in 0..2 {
            let by_tap = t.depth_footprints(xs, ys);
            for l in 0..4 {
                let one = t.depth_footprint([xs[0][l], xs[1][l]], [ys[0][l], ys[1][l]]);
                for k in 0..4 {
                    assert_eq!(by_tap[k][l].to_bits(), one[k].to_bits(), "tap {k} lane {l}");
                }
            }
            // Then the same under a pending clear.
            if pass == 0 {
                t.clear_depth(0.25);
                assert_eq!(t.depth_footprints(xs, ys), [[t.depth(5, 5); 4]; 4]);
            }
        }
    }

    #[test]
    fn quad_compares_are_point_compares_for_every_function() {
        let t = ramp_target();
        let stored = t.depth(3, 2);
        // References at, below and above stored depths, out of [0, 1], and NaN.
        let refs = [stored, 0.0, 1.0, -0.5, 1.5, f32::NAN, 0.37, t.depth(4, 2)];
        for op in CompareFunction::ALL {
            for wrap in [Wrap::ClampToEdge, Wrap::ClampToBorder, Wrap::Repeat] {
                let s = Sampler {
                    wrap_u: wrap,
                    wrap_v: wrap,
                    compare: Some(op),
                    ..Sampler::default()
                };
                for k in 0..400 {
                    let uv = |j: usize| {
                        let k = (k * 4 + j) as f32;
                        Vec2::new((k % 97.0) / 90.0 - 0.03, (k % 89.0) / 84.0 - 0.03)
                    };
                    let at = [uv(0), uv(1), uv(2), uv(3)];
                    let z = [0, 1, 2, 3].map(|j| refs[(k + 3 * j) % refs.len()]);
                    let quad = s.sample_compare_quad(&t, at, z);
                    for l in 0..4 {
                        let one = s.sample_compare(&t, at[l], z[l]);
                        assert_eq!(quad[l].to_bits(), one.to_bits(), "{op:?} {wrap:?} {l}");
                    }
                }
            }
        }
    }

    #[test]
    fn shadow_lookups_equal_those_of_a_float_texture_of_the_same_depths() {
        let t = ramp_target();
        let depths = t.read_depth();
        let bytes = depths.iter().flat_map(|d| d.to_le_bytes()).collect();
        let tex = Texture::new(70, 40, ColorFormat::R32Float, bytes).unwrap();
        assert_eq!(tex.fetch(0, 5, 7).x, t.depth(5, 7));
        for wrap in [Wrap::ClampToEdge, Wrap::ClampToBorder, Wrap::Repeat] {
            for filter in [Filter::Nearest, Filter::Linear] {
                let s = Sampler {
                    mag_filter: filter,
                    min_filter: filter,
                    wrap_u: wrap,
                    wrap_v: wrap,
                    compare: Some(CompareFunction::LessEqual),
                    ..Sampler::default()
                };
                let (mut some, mut all) = (0, 0);
                for k in 0..3000 {
                    let uv =
                        Vec2::new((k % 97) as f32 / 90.0 - 0.03, (k % 89) as f32 / 84.0 - 0.03);
                    let z = (k % 101) as f32 / 100.0;
                    let a = s.sample_compare(&t, uv, z);
                    assert_eq!(
                        a,
                        s.sample_compare(&tex, uv, z),
                        "{wrap:?} {filter:?} {uv} {z}"
                    );
                    some += (a > 0.0) as u32;
                    all += (a == 1.0) as u32;
                }
                assert!(some > 100 && all < 2900, "{some} {all}");
            }
        }
    }

    #[test]
    fn tiled_index_is_a_bijection() {
        let g = TileGrid::new("t", 130, 70).unwrap();
        let mut seen = vec![false; g.tile_count() * TILE_PIXELS];
        for y in 0..g.height {
            for x in 0..g.width {
                let i = g.index(x, y);
                assert!(!seen[i]);
                seen[i] = true;
            }
        }
    }

    #[test]
    fn absurd_sizes_are_errors() {
        assert!(ColorTarget::new(0, 1, ColorFormat::R8Unorm).is_err());
        let e = ColorTarget::new(100_000, 2, ColorFormat::R8Unorm).unwrap_err();
        assert!(e.to_string().contains("100000x2"), "{e}");
    }

    #[test]
    fn clear_and_read_back() {
        let mut t = ColorTarget::new(70, 3, ColorFormat::Rgba8Unorm).unwrap();
        t.clear(Vec4::new(1.0, 0.5, 0.0, 1.0));
        let px = t.read_rgba8();
        assert_eq!(px.len(), 70 * 3 * 4);
        assert!(px.chunks(4).all(|p| p == [255, 128, 0, 255]));
    }
}
