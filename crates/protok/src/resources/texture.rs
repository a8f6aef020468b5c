//! Textures: images with mip chains that shader stages sample.
//!
//! Stage: resources, read by the sampler (see [`sampler`](super::sampler)). A texture is 2D,
//! a 2D array, 3D (a flipbook: w = time) or a cube map (6 faces), with a mip chain. Texels are
//! stored in their format (an RGBA8 texture costs 4 bytes a texel) and decoded to linear
//! `Vec4` on fetch; sRGB textures decode before filtering. Anything with texels implements
//! [`TexelSource`]: textures, and render targets themselves, so a pass can sample what the
//! previous pass rendered without a copy (depth targets too, as shadow maps).
use crate::error::{Error, Result};
use crate::resources::format::ColorFormat;
use crate::resources::target::{ColorTarget, DepthStencilTarget};
use glam::Vec4;

/// The largest texture width, height or depth accepted (as most GPUs).
pub const MAX_TEXTURE_DIMENSION: u32 = 16_384;
/// The largest number of array layers.
pub const MAX_TEXTURE_LAYERS: u32 = 2048;
/// The largest number of texels of one texture (level 0), 2^28 (1 GiB of RGBA8).
pub const MAX_TEXTURE_TEXELS: u64 = 1 << 28;

/// What a texture is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextureKind {
    /// One image per level.
    D2,
    /// `layers` images per level, sampled by layer index.
    D2Array,
    /// A volume; its depth halves with each level like width and height.
    D3,
    /// Six square faces, in the order +X, -X, +Y, -Y, +Z, -Z.
    Cube,
}

/// Anything a sampler can read texels from.
pub trait TexelSource: Sync {
    /// Number of mip levels (at least 1).
    fn levels(&self) -> u32;
    /// Width and height of a level.
    fn level_size(&self, level: u32) -> (u32, u32);
    /// The texel at integer coordinates inside level `level`, layer (or slice, or face) 0,
    /// decoded to linear RGBA.
    fn fetch(&self, level: u32, x: u32, y: u32) -> Vec4;
    /// Layers (arrays), slices (3D: the level's depth) or faces (cube: 6) of a level.
    fn layers(&self, _level: u32) -> u32 {
        1
    }
    /// The texel at (x, y) of a layer, slice or face.
    fn fetch_layer(&self, level: u32, x: u32, y: u32, _layer: u32) -> Vec4 {
        self.fetch(level, x, y)
    }
    /// The four texels (xs[0], ys[0]), (xs[1], ys[0]), (xs[0], ys[1]), (xs[1], ys[1]) of a
    /// bilinear footprint (one level and format lookup for all four where it pays).
    #[inline(always)]
    fn fetch_footprint(&self, level: u32, xs: [u32; 2], ys: [u32; 2], layer: u32) -> [Vec4; 4] {
        [
            self.fetch_layer(level, xs[0], ys[0], layer),
            self.fetch_layer(level, xs[1], ys[0], layer),
            self.fetch_layer(level, xs[0], ys[1], layer),
            self.fetch_layer(level, xs[1], ys[1], layer),
        ]
    }
    /// Four footprints of layer 0, as [`fetch_footprint`](Self::fetch_footprint) fetches
    /// each: footprint `l` has columns `xs[0][l]`, `xs[1][l]` and rows `ys[0][l]`, `ys[1][l]`
    /// (one level and format lookup for all sixteen texels where it pays).
    #[inline(always)]
    fn fetch_footprints(&self, level: u32, xs: [[u32; 4]; 2], ys: [[u32; 4]; 2]) -> [[Vec4; 4]; 4] {
        // Written out: `array::from_fn` here stayed an out-of-line closure call per
        // footprint (callgrind: 15% of phong_tex's instructions).
        let at =
            |l: usize| self.fetch_footprint(level, [xs[0][l], xs[1][l]], [ys[0][l], ys[1][l]], 0);
        [at(0), at(1), at(2), at(3)]
    }
    /// The stored bytes of four footprints' texels, by tap, where the source holds RGBA8
    /// UNORM texels: `out[k]` is tap k (in [`fetch_footprint`](Self::fetch_footprint)'s
    /// order) of footprints 0..4 side by side, four bytes (R, G, B, A) each; the footprints
    /// are as in [`fetch_footprints`](Self::fetch_footprints). Each byte decodes to
    /// `byte / 255`, as [`fetch`](Self::fetch) decodes it, which lets the sampler decode and
    /// filter the sixteen channels of a tap together. `None` (the default) for every other
    /// format.
    #[inline(always)]
    fn fetch_footprints_rgba8(
        &self,
        _level: u32,
        _xs: [[u32; 4]; 2],
        _ys: [[u32; 4]; 2],
    ) -> Option<[[u8; 16]; 4]> {
        None
    }
    /// The first channel (red, or depth) of the texels of four footprints, by tap: `out[k][l]`
    /// is texel k (in [`fetch_footprint`](Self::fetch_footprint)'s order) of footprint l,
    /// with footprints as in [`fetch_footprints`](Self::fetch_footprints). Depth comparisons
    /// read this, one channel for four lanes side by side.
    #[inline(always)]
    fn fetch_footprints_red(
        &self,
        level: u32,
        xs: [[u32; 4]; 2],
        ys: [[u32; 4]; 2],
    ) -> [[f32; 4]; 4] {
        let f = self.fetch_footprints(level, xs, ys);
        let tap = |k: usize| [f[0][k].x, f[1][k].x, f[2][k].x, f[3][k].x];
        [tap(0), tap(1), tap(2), tap(3)]
    }
}

/// One mip level.
#[derive(Clone, Debug)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Layers (arrays, cube faces) or depth (3D).
    pub depth: u32,
    /// Texels: layer-major, then row-major with row 0 first (texture coordinate v = 0).
    pub data: Vec<u8>,
}

impl MipLevel {
    /// A 2D level.
    pub fn new(width: u32, height: u32, data: Vec<u8>) -> Self {
        MipLevel {
            width,
            height,
            depth: 1,
            data,
        }
    }
}

/// A texture with a mip chain.
#[derive(Clone, Debug)]
pub struct Texture {
    kind: TextureKind,
    format: ColorFormat,
    levels: Vec<MipLevel>,
}

fn check_dims(kind: TextureKind, width: u32, height: u32, depth: u32) -> Result<()> {
    let bad = |why: String| Error::InvalidSize {
        what: "texture",
        width,
        height,
        why,
    };
    if width == 0 || height == 0 || depth == 0 {
        return Err(bad(format!(
            "every dimension must be at least 1 (depth or layers {depth})"
        )));
    }
    if width > MAX_TEXTURE_DIMENSION || height > MAX_TEXTURE_DIMENSION {
        return Err(bad(format!(
            "each side must be at most {MAX_TEXTURE_DIMENSION}"
        )));
    }
    match kind {
        TextureKind::D3 if depth > MAX_TEXTURE_DIMENSION => {
            return Err(bad(format!(
                "depth {depth} exceeds {MAX_TEXTURE_DIMENSION}"
            )))
        }
        TextureKind::D2Array if depth > MAX_TEXTURE_LAYERS => {
            return Err(bad(format!("{depth} layers exceed {MAX_TEXTURE_LAYERS}")))
        }
        TextureKind::Cube if width != height || depth != 6 => {
            return Err(bad(format!(
                "a cube map needs 6 square faces, got {depth} of {width}x{height}"
            )))
        }
        TextureKind::D2 if depth != 1 => return Err(bad("a 2D texture has one layer".into())),
        _ => {}
    }
    let texels = width as u64 * height as u64 * depth as u64;
    if texels > MAX_TEXTURE_TEXELS {
        return Err(Error::LimitExceeded {
            what: format!("texture {width}x{height}x{depth}: texels"),
            cap: "MAX_TEXTURE_TEXELS",
            value: texels,
            limit: MAX_TEXTURE_TEXELS,
        });
    }
    Ok(())
}

impl Texture {
    /// A 2D texture of one level from texels in `format` (row-major, row 0 at v = 0).
    ///
    /// ```
    /// use protok::{ColorFormat, Texture, TexelSource};
    /// let t = Texture::new(2, 1, ColorFormat::Rgba8Unorm, vec![255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
    /// assert_eq!(t.fetch(0, 1, 0).z, 1.0);
    /// ```
    pub fn new(width: u32, height: u32, format: ColorFormat, data: Vec<u8>) -> Result<Self> {
        Self::from_levels(format, vec![MipLevel::new(width, height, data)])
    }

    /// A 2D texture from explicit levels (each half the previous, rounded down, at least 1).
    pub fn from_levels(format: ColorFormat, levels: Vec<MipLevel>) -> Result<Self> {
        Self::with_kind(TextureKind::D2, format, levels)
    }

    /// A 2D array of `layers` images (`data` layer after layer).
    pub fn new_array(
        width: u32,
        height: u32,
        layers: u32,
        format: ColorFormat,
        data: Vec<u8>,
    ) -> Result<Self> {
        Self::with_kind(
            TextureKind::D2Array,
            format,
            vec![MipLevel {
                width,
                height,
                depth: layers,
                data,
            }],
        )
    }

    /// A 3D texture (`data` slice after slice; slice w = (k + 0.5) / depth).
    pub fn new_3d(
        width: u32,
        height: u32,
        depth: u32,
        format: ColorFormat,
        data: Vec<u8>,
    ) -> Result<Self> {
        Self::with_kind(
            TextureKind::D3,
            format,
            vec![MipLevel {
                width,
                height,
                depth,
                data,
            }],
        )
    }

    /// A cube map from six square faces in the order +X, -X, +Y, -Y, +Z, -Z, each
    /// oriented as OpenGL and Vulkan define (see [`cube_face`](super::sampler::cube_face)).
    pub fn new_cube(size: u32, format: ColorFormat, faces: [Vec<u8>; 6]) -> Result<Self> {
        let data = faces.concat();
        Self::with_kind(
            TextureKind::Cube,
            format,
            vec![MipLevel {
                width: size,
                height: size,
                depth: 6,
                data,
            }],
        )
    }

    /// A texture of any kind from explicit levels, validated.
    pub fn with_kind(
        kind: TextureKind,
        format: ColorFormat,
        levels: Vec<MipLevel>,
    ) -> Result<Self> {
        let Some(first) = levels.first() else {
            return Err(Error::Texture("a texture needs at least one level".into()));
        };
        check_dims(kind, first.width, first.height, first.depth)?;
        let full =
            Self::full_chain_levels(first.width, first.height).max(if kind == TextureKind::D3 {
                Self::full_chain_levels(first.depth, 1)
            } else {
                1
            });
        if levels.len() as u32 > full {
            return Err(Error::Texture(format!(
                "{} levels given, a {}x{} texture has at most {full}",
                levels.len(),
                first.width,
                first.height
            )));
        }
        let bpp = format.bytes_per_pixel();
        for (i, l) in levels.iter().enumerate() {
            let w = (first.width >> i).max(1);
            let h = (first.height >> i).max(1);
            let d = if kind == TextureKind::D3 {
                (first.depth >> i).max(1)
            } else {
                first.depth
            };
            if l.width != w || l.height != h || l.depth != d {
                return Err(Error::Texture(format!(
                    "level {i} is {}x{}x{}, expected {w}x{h}x{d}",
                    l.width, l.height, l.depth
                )));
            }
            let need = w as usize * h as usize * d as usize * bpp;
            if l.data.len() != need {
                return Err(Error::Texture(format!(
                    "level {i} ({w}x{h}x{d} {format:?}) has {} bytes, expected {need}",
                    l.data.len()
                )));
            }
        }
        Ok(Texture {
            kind,
            format,
            levels,
        })
    }

    /// What the texture is.
    pub fn kind(&self) -> TextureKind {
        self.kind
    }
    /// The texel format.
    pub fn format(&self) -> ColorFormat {
        self.format
    }
    /// Width of level 0.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }
    /// Height of level 0.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }
    /// Depth (3D) or layers (arrays, cube: 6) of level 0.
    pub fn depth(&self) -> u32 {
        self.levels[0].depth
    }
    /// The levels.
    pub fn mip_levels(&self) -> &[MipLevel] {
        &self.levels
    }
    /// Bytes of texel storage over all levels (a full 2D chain costs about 1/3 more than
    /// level 0; a 3D chain about 1/7).
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|l| l.data.len()).sum()
    }

    /// Number of levels of a full chain for a `width` x `height` image.
    pub fn full_chain_levels(width: u32, height: u32) -> u32 {
        32 - width.max(height).max(1).leading_zeros()
    }

    /// The texel at integer coordinates, or transparent black outside the level, layer or
    /// level range (`texelFetch` with Vulkan's robust image access).
    pub fn texel_fetch(&self, level: i32, x: i32, y: i32, layer: i32) -> Vec4 {
        let Some(l) = usize::try_from(level).ok().and_then(|i| self.levels.get(i)) else {
            return Vec4::ZERO;
        };
        let inside = |v: i32, n: u32| v >= 0 && (v as u32) < n;
        if !(inside(x, l.width) && inside(y, l.height) && inside(layer, l.depth)) {
            return Vec4::ZERO;
        }
        self.fetch_layer(level as u32, x as u32, y as u32, layer as u32)
    }

    /// Replaces levels 1.. with a full chain down to 1x1(x1), each texel the box-filtered
    /// average of its footprint in the previous level, computed in linear space (sRGB decoded
    /// first). For even sizes that is the 2x2 (2x2x2 in 3D) average; odd sizes weight the
    /// partly covered texels by their coverage, so nothing is dropped or shifted. Arrays and
    /// cube maps filter each layer on its own.
    pub fn generate_mipmaps(&mut self) {
        self.levels.truncate(1);
        let is3d = self.kind == TextureKind::D3;
        let mut n = Self::full_chain_levels(self.width(), self.height());
        if is3d {
            n = n.max(Self::full_chain_levels(self.depth(), 1));
        }
        let bpp = self.format.bytes_per_pixel();
        for _ in 1..n {
            let src = self.levels.last().expect("level 0 exists");
            let (sw, sh, sd) = (src.width, src.height, src.depth);
            let (dw, dh) = ((sw / 2).max(1), (sh / 2).max(1));
            let dd = if is3d { (sd / 2).max(1) } else { sd };
            let decoded: Vec<Vec4> = src
                .data
                .chunks_exact(bpp)
                .map(|p| self.format.decode(p))
                .collect();
            let wx = footprints(sw, dw);
            let wy = footprints(sh, dh);
            // Layers of arrays and cubes map one to one.
            let wz = if is3d {
                footprints(sd, dd)
            } else {
                (0..sd as usize).map(|z| vec![(z, 1.0)]).collect()
            };
            let mut data = vec![0u8; (dw * dh * dd) as usize * bpp];
            let (sw, sh) = (sw as usize, sh as usize);
            for (z, slab) in wz.iter().enumerate() {
                for (y, row) in wy.iter().enumerate() {
                    for (x, col) in wx.iter().enumerate() {
                        let mut acc = Vec4::ZERO;
                        for &(sz, fz) in slab {
                            for &(sy, fy) in row {
                                for &(sx, fx) in col {
                                    acc += decoded[(sz * sh + sy) * sw + sx] * (fx * fy * fz);
                                }
                            }
                        }
                        let i = ((z * dh as usize + y) * dw as usize + x) * bpp;
                        self.format.encode(acc, &mut data[i..i + bpp]);
                    }
                }
            }
            self.levels.push(MipLevel {
                width: dw,
                height: dh,
                depth: dd,
                data,
            });
        }
    }
}

/// For each destination texel, the source texels its footprint covers and their weights
/// (summing to 1).
fn footprints(src: u32, dst: u32) -> Vec<Vec<(usize, f32)>> {
    let scale = src as f64 / dst as f64;
    (0..dst)
        .map(|i| {
            let (a, b) = (i as f64 * scale, (i + 1) as f64 * scale);
            let mut v = Vec::new();
            let mut s = a.floor() as u32;
            while (s as f64) < b && s < src {
                let lo = a.max(s as f64);
                let hi = b.min(s as f64 + 1.0);
                if hi > lo {
                    v.push((s as usize, ((hi - lo) / scale) as f32));
                }
                s += 1;
            }
            v
        })
        .collect()
}

impl TexelSource for Texture {
    #[inline(always)]
    fn levels(&self) -> u32 {
        self.levels.len() as u32
    }
    #[inline(always)]
    fn level_size(&self, level: u32) -> (u32, u32) {
        let l = &self.levels[level as usize];
        (l.width, l.height)
    }
    #[inline(always)]
    fn fetch(&self, level: u32, x: u32, y: u32) -> Vec4 {
        self.fetch_layer(level, x, y, 0)
    }
    #[inline(always)]
    fn layers(&self, level: u32) -> u32 {
        self.levels[level as usize].depth
    }
    #[inline(always)]
    fn fetch_layer(&self, level: u32, x: u32, y: u32, layer: u32) -> Vec4 {
        let l = &self.levels[level as usize];
        let bpp = self.format.bytes_per_pixel();
        let i = ((layer as usize * l.height as usize + y as usize) * l.width as usize + x as usize)
            * bpp;
        self.format.decode(&l.data[i..i + bpp])
    }
    #[inline(always)]
    fn fetch_footprint(&self, level: u32, xs: [u32; 2], ys: [u32; 2], layer: u32) -> [Vec4; 4] {
        let l = &self.levels[level as usize];
        let w = l.width as usize;
        let row = |y: u32| (layer as usize * l.height as usize + y as usize) * w;
        let (r0, r1) = (row(ys[0]), row(ys[1]));
        let idx = [
            r0 + xs[0] as usize,
            r0 + xs[1] as usize,
            r1 + xs[0] as usize,
            r1 + xs[1] as usize,
        ];
        if self.format == ColorFormat::Rgba8Unorm {
            // The common case without a format dispatch per texel, and the level read as
            // whole texels: one bounds check per texel instead of a range's two and its
            // overflow check.
            let (texels, _) = l.data.as_chunks::<4>();
            return crate::map4(idx, |i| rgba8_texel(texels, i));
        }
        let bpp = self.format.bytes_per_pixel();
        crate::map4(idx, |i| self.format.decode(&l.data[i * bpp..i * bpp + bpp]))
    }
    #[inline(always)]
    fn fetch_footprints(&self, level: u32, xs: [[u32; 4]; 2], ys: [[u32; 4]; 2]) -> [[Vec4; 4]; 4] {
        let Some(raw) = self.fetch_footprints_rgba8(level, xs, ys) else {
            let at = |k: usize| {
                self.fetch_footprint(level, [xs[0][k], xs[1][k]], [ys[0][k], ys[1][k]], 0)
            };
            return [at(0), at(1), at(2), at(3)];
        };
        // Footprint k's four taps, decoded from the bytes of each tap.
        let texel = |tap: usize, k: usize| rgba8_texel(raw[tap].as_chunks::<4>().0, k);
        let at = |k: usize| [texel(0, k), texel(1, k), texel(2, k), texel(3, k)];
        [at(0), at(1), at(2), at(3)]
    }
    #[inline(always)]
    fn fetch_footprints_rgba8(
        &self,
        level: u32,
        xs: [[u32; 4]; 2],
        ys: [[u32; 4]; 2],
    ) -> Option<[[u8; 16]; 4]> {
        if self.format != ColorFormat::Rgba8Unorm {
            return None;
        }
        // The level, its width and the format looked up once for the four footprints
        // instead of per footprint (~12 of each footprint's ~40 instructions in phong_tex's
        // profile, when footprints were fetched one by one).
        let l = &self.levels[level as usize];
        let (texels, _) = l.data.as_chunks::<4>();
        let mut out = [[0u8; 16]; 4];
        if let Some(idx) = footprint_indices_u32(l.width, l.height, texels.len(), xs, ys) {
            for (tap, idx) in out.iter_mut().zip(idx) {
                for (f, i) in idx.into_iter().enumerate() {
                    // SAFETY: `footprint_indices_u32` returns indices below `texels.len()`.
                    let t = unsafe { texels.get_unchecked(i as usize) };
                    tap[4 * f..4 * f + 4].copy_from_slice(t);
                }
            }
            return Some(out);
        }
        let w = l.width as usize;
        for f in 0..4 {
            let (r0, r1) = (ys[0][f] as usize * w, ys[1][f] as usize * w);
            let (x0, x1) = (xs[0][f] as usize, xs[1][f] as usize);
            for (tap, i) in out.iter_mut().zip([r0 + x0, r0 + x1, r1 + x0, r1 + x1]) {
                tap[4 * f..4 * f + 4].copy_from_slice(&texels[i]);
            }
        }
        Some(out)
    }
}

/// The texel indices `y * width + x` of four footprints in a `width` x `height` level of
/// `len` texels, by tap (`out[k][l]`: tap k, in [`TexelSource::fetch_footprint`]'s order, of
/// footprint l, whose columns are `xs[0][l]`, `xs[1][l]` and rows `ys[0][l]`, `ys[1][l]`),
/// computed in `u32` lanes (one vector operation a step in the AVX2 copy of the back end,
/// where the `usize` form took a multiplication and a bounds check per tap). `None` unless
/// every coordinate is inside the level and every index below `len`: the caller then serves
/// the footprints one by one, with their bounds checks.
#[inline(always)]
fn footprint_indices_u32(
    width: u32,
    height: u32,
    len: usize,
    xs: [[u32; 4]; 2],
    ys: [[u32; 4]; 2],
) -> Option<[[u32; 4]; 4]> {
    // With x < width and y < height, y * width + x < width * height, which fits in u32 when
    // the level does.
    let fits = width as u64 * height as u64 <= len.min(u32::MAX as usize) as u64;
    // Written out lane by lane: as an iterator fold (`c.iter().flatten().fold(..)`) LLVM
    // kept it out of line, without AVX2, in one release build (0.5% of phong_tex).
    // Left lane-wise rather than on SSE2 registers (`lanes`): the sixteen indices feed
    // sixteen loads, and from a register each had to be extracted first (phong_tex single
    // 3-5% slower in swapped-order rounds, with 5% fewer instructions).
    let inside = |c: [[u32; 4]; 2], n: u32| {
        let lane = |l: usize| (c[0][l] < n) & (c[1][l] < n);
        lane(0) & lane(1) & lane(2) & lane(3)
    };
    if !(fits && inside(xs, width) && inside(ys, height)) {
        return None;
    }
    let row = |y: [u32; 4]| crate::map4(y, |y| y * width);
    let (r0, r1) = (row(ys[0]), row(ys[1]));
    let add = |r: [u32; 4], x: [u32; 4]| [r[0] + x[0], r[1] + x[1], r[2] + x[2], r[3] + x[3]];
    Some([
        add(r0, xs[0]),
        add(r0, xs[1]),
        add(r1, xs[0]),
        add(r1, xs[1]),
    ])
}

/// Texel `i` of an RGBA8 level's texels, decoded (`x / 255` a channel).
#[inline(always)]
fn rgba8_texel(texels: &[[u8; 4]], i: usize) -> Vec4 {
    let p = texels[i];
    Vec4::new(p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32) * (1.0 / 255.0)
}

/// A render target read as a one-level texture (render to texture, no copy).
impl TexelSource for ColorTarget {
    fn levels(&self) -> u32 {
        1
    }
    fn level_size(&self, _: u32) -> (u32, u32) {
        (self.width(), self.height())
    }
    #[inline]
    fn fetch(&self, _: u32, x: u32, y: u32) -> Vec4 {
        self.format.decode(self.pixel_bytes(x, y))
    }
}

/// A depth buffer read as a one-level texture: depth in every channel, as a depth texture
/// reads in a shader (shadow maps).
impl TexelSource for DepthStencilTarget {
    fn levels(&self) -> u32 {
        1
    }
    fn level_size(&self, _: u32) -> (u32, u32) {
        (self.width(), self.height())
    }
    #[inline]
    fn fetch(&self, _: u32, x: u32, y: u32) -> Vec4 {
        Vec4::splat(self.depth_clamped(x as i32, y as i32))
    }
    /// The four depths of a footprint: coordinates clamped once per row and column, the
    /// four keys dequantized together.
    #[inline(always)]
    fn fetch_footprint(&self, _: u32, xs: [u32; 2], ys: [u32; 2], _: u32) -> [Vec4; 4] {
        let d = self.depth_footprint(xs, ys);
        crate::map4(d, Vec4::splat)
    }
    #[inline(always)]
    fn fetch_footprints_red(&self, _: u32, xs: [[u32; 4]; 2], ys: [[u32; 4]; 2]) -> [[f32; 4]; 4] {
        self.depth_footprints(xs, ys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprint_indices_are_row_major_inside_the_level_only() {
        let (xs, ys) = ([[0, 3, 6, 2], [1, 4, 6, 3]], [[0, 2, 4, 1], [1, 3, 4, 2]]);
        let idx = footprint_indices_u32(7, 5, 35, xs, ys).unwrap();
        for l in 0..4 {
            let at = |x: u32, y: u32| y * 7 + x;
            let want = [
                at(xs[0][l], ys[0][l]),
                at(xs[1][l], ys[0][l]),
                at(xs[0][l], ys[1][l]),
                at(xs[1][l], ys[1][l]),
            ];
            assert_eq!(
                [idx[0][l], idx[1][l], idx[2][l], idx[3][l]],
                want,
                "footprint {l}"
            );
        }
        // A column or row at the level's size, a level shorter than its size says, and a
        // level whose indices do not fit in u32: the caller's checked path serves them.
        assert!(footprint_indices_u32(7, 5, 35, [[0, 7, 0, 0], [1; 4]], ys).is_none());
        assert!(footprint_indices_u32(7, 5, 35, xs, [[0; 4], [1, 1, 5, 1]]).is_none());
        assert!(footprint_indices_u32(7, 5, 34, xs, ys).is_none());
        assert!(footprint_indices_u32(1 << 16, 1 << 16, usize::MAX, xs, ys).is_none());
    }

    #[test]
    fn chain_sizes_for_odd_and_non_square_sizes() {
        let mut t = Texture::new(7, 3, ColorFormat::R8Unorm, vec![100; 21]).unwrap();
        t.generate_mipmaps();
        let sizes: Vec<(u32, u32)> = t.mip_levels().iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(7, 3), (3, 1), (1, 1)]);
        // A constant image stays constant through the box filter.
        assert!(t
            .mip_levels()
            .iter()
            .all(|l| l.data.iter().all(|&b| b == 100)));
    }

    #[test]
    fn odd_levels_weight_partial_texels() {
        // 3 texels 0, 90, 180 -> one texel: each covers 1/3 of the footprint: 90.
        let mut t = Texture::new(3, 1, ColorFormat::R8Unorm, vec![0, 90, 180]).unwrap();
        t.generate_mipmaps();
        assert_eq!(t.mip_levels()[1].data, vec![90]);
    }

    #[test]
    fn full_chain_costs_about_a_third_more() {
        let mut t =
            Texture::new(256, 256, ColorFormat::Rgba8Unorm, vec![0; 256 * 256 * 4]).unwrap();
        let base = t.memory_bytes();
        t.generate_mipmaps();
        assert_eq!(t.mip_levels().len(), 9);
        let ratio = t.memory_bytes() as f64 / base as f64;
        assert!((ratio - 4.0 / 3.0).abs() < 0.01, "{ratio}");
    }

    #[test]
    fn even_levels_are_2x2_averages_in_linear_space() {
        // sRGB: black and white average to linear 0.5, not to byte 128.
        let data = vec![0, 0, 0, 255, 255, 255, 255, 255];
        let mut t = Texture::new(2, 1, ColorFormat::Rgba8Srgb, data).unwrap();
        t.generate_mipmaps();
        let avg = t.fetch(1, 0, 0);
        assert!((avg.x - 0.5).abs() < 0.01, "{avg}");
    }

    #[test]
    fn three_d_chains_halve_depth_and_arrays_keep_layers() {
        let mut v = Texture::new_3d(4, 4, 8, ColorFormat::R8Unorm, vec![7; 128]).unwrap();
        v.generate_mipmaps();
        let d: Vec<u32> = v.mip_levels().iter().map(|l| l.depth).collect();
        assert_eq!(d, vec![8, 4, 2, 1]);
        let mut a = Texture::new_array(4, 4, 3, ColorFormat::R8Unorm, vec![7; 48]).unwrap();
        a.generate_mipmaps();
        assert!(a.mip_levels().iter().all(|l| l.depth == 3));
    }

    #[test]
    fn bad_sizes_and_levels_are_errors() {
        assert!(Texture::new(0, 4, ColorFormat::R8Unorm, vec![]).is_err());
        assert!(Texture::new(2, 2, ColorFormat::R8Unorm, vec![0; 3]).is_err());
        let e = Texture::new(20_000, 1, ColorFormat::R8Unorm, vec![]).unwrap_err();
        assert!(e.to_string().contains("20000x1"), "{e}");
        let faces: [Vec<u8>; 6] = std::array::from_fn(|_| vec![0u8; 4 * 2]);
        assert!(Texture::new_cube(2, ColorFormat::R8Unorm, faces).is_err());
        let e = Texture::new_3d(16_384, 16_384, 16, ColorFormat::R8Unorm, vec![]).unwrap_err();
        assert!(e.to_string().contains("MAX_TEXTURE_TEXELS"), "{e}");
    }

    #[test]
    fn texel_fetch_is_robust() {
        let t = Texture::new(2, 2, ColorFormat::R8Unorm, vec![10, 20, 30, 40]).unwrap();
        assert_eq!(t.texel_fetch(0, 1, 1, 0).x, 40.0 / 255.0);
        assert_eq!(t.texel_fetch(0, 2, 0, 0), Vec4::ZERO);
        assert_eq!(t.texel_fetch(0, -1, 0, 0), Vec4::ZERO);
        assert_eq!(t.texel_fetch(1, 0, 0, 0), Vec4::ZERO);
        assert_eq!(t.texel_fetch(0, 0, 0, 1), Vec4::ZERO);
    }

    #[test]
    fn four_footprints_are_the_texels_one_by_one() {
        for format in [ColorFormat::Rgba8Unorm, ColorFormat::R8Unorm] {
            let n = 16 * 8 * format.bytes_per_pixel();
            let texels = (0..n).map(|i| (i * 37 % 251) as u8).collect();
            let mut t = Texture::new(16, 8, format, texels).unwrap();
            t.generate_mipmaps();
            for level in 0..t.levels() {
                let (w, h) = t.level_size(level);
                let col = |k: u32| (k * 5 + level) % w;
                let row = |k: u32| (k * 3 + 1) % h;
                let xs = [
                    [0, 1, 2, 3].map(col),
                    [0, 1, 2, 3].map(|k| (col(k) + 1) % w),
                ];
                let ys = [[0, 1, 2, 3].map(row), [3, 2, 1, 0].map(row)];
                let got = t.fetch_footprints(level, xs, ys);
                for k in 0..4 {
                    let at = |x: u32, y: u32| t.fetch(level, x, y);
                    let (x0, x1, y0, y1) = (xs[0][k], xs[1][k], ys[0][k], ys[1][k]);
                    let want = [at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)];
                    assert_eq!(got[k], want, "{format:?}, level {level}, footprint {k}");
                }
                // The raw bytes: RGBA8 only, decoding to the same texels.
                let raw = t.fetch_footprints_rgba8(level, xs, ys);
                let Some(raw) = raw else {
                    assert_ne!(format, ColorFormat::Rgba8Unorm);
                    continue;
                };
                assert_eq!(format, ColorFormat::Rgba8Unorm);
                for (tap, bytes) in raw.iter().enumerate() {
                    for k in 0..4 {
                        let b = &bytes[4 * k..4 * k + 4];
                        let decoded = Vec4::new(b[0] as f32, b[1] as f32, b[2] as f32, b[3] as f32)
                            * (1.0 / 255.0);
                        assert_eq!(
                            decoded, got[k][tap],
                            "level {level}, footprint {k}, tap {tap}"
                        );
                    }
                }
            }
        }
    }
}
