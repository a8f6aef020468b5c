//! Textures: images with mip chains that shader stages sample.
//!
//! Stage: resources, read by the sampler (see [`sampler`](super::sampler)). Texels are stored
//! in their format (so an RGBA8 texture costs 4 bytes a texel) and decoded to linear `Vec4` on
//! fetch; sRGB textures decode before filtering. Anything with texels implements
//! [`TexelSource`]: textures, and render targets themselves, so a pass can sample what the
//! previous pass rendered without a copy (depth targets too, as shadow maps).
use crate::error::{Error, Result};
use crate::resources::format::ColorFormat;
use crate::resources::target::{ColorTarget, DepthStencilTarget};
use glam::Vec4;

/// The largest texture dimension accepted (as most GPUs).
pub const MAX_TEXTURE_DIMENSION: u32 = 16_384;

/// Anything a sampler can read texels from.
pub trait TexelSource: Sync {
    /// Number of mip levels (at least 1).
    fn levels(&self) -> u32;
    /// Width and height of a level.
    fn level_size(&self, level: u32) -> (u32, u32);
    /// The texel at integer coordinates inside the level, decoded to linear RGBA.
    fn fetch(&self, level: u32, x: u32, y: u32) -> Vec4;
}

/// One mip level.
#[derive(Clone, Debug)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, row 0 first (texture coordinate v = 0).
    pub data: Vec<u8>,
}

/// A 2D texture with an optional mip chain.
#[derive(Clone, Debug)]
pub struct Texture {
    format: ColorFormat,
    levels: Vec<MipLevel>,
}

fn check_dims(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_TEXTURE_DIMENSION || height > MAX_TEXTURE_DIMENSION
    {
        return Err(Error::InvalidSize {
            what: "texture",
            width,
            height,
            why: format!("each dimension must be in 1..={MAX_TEXTURE_DIMENSION}"),
        });
    }
    Ok(())
}

impl Texture {
    /// A texture of one level from texels in `format` (row-major, row 0 at v = 0).
    ///
    /// ```
    /// use protok::{ColorFormat, resources::texture::{Texture, TexelSource}};
    /// let t = Texture::new(2, 1, ColorFormat::Rgba8Unorm, vec![255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
    /// assert_eq!(t.fetch(0, 1, 0).z, 1.0);
    /// ```
    pub fn new(width: u32, height: u32, format: ColorFormat, data: Vec<u8>) -> Result<Self> {
        Self::from_levels(
            format,
            vec![MipLevel {
                width,
                height,
                data,
            }],
        )
    }

    /// A texture from explicit levels (each half the previous, rounded down, at least 1).
    pub fn from_levels(format: ColorFormat, levels: Vec<MipLevel>) -> Result<Self> {
        let Some(first) = levels.first() else {
            return Err(Error::Texture("a texture needs at least one level".into()));
        };
        check_dims(first.width, first.height)?;
        let bpp = format.bytes_per_pixel();
        for (i, l) in levels.iter().enumerate() {
            let w = (first.width >> i).max(1);
            let h = (first.height >> i).max(1);
            if l.width != w || l.height != h {
                return Err(Error::Texture(format!(
                    "level {i} is {}x{}, expected {w}x{h}",
                    l.width, l.height
                )));
            }
            let need = (w as usize) * (h as usize) * bpp;
            if l.data.len() != need {
                return Err(Error::Texture(format!(
                    "level {i} ({w}x{h} {format:?}) has {} bytes, expected {need}",
                    l.data.len()
                )));
            }
        }
        Ok(Texture { format, levels })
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
    /// The levels.
    pub fn mip_levels(&self) -> &[MipLevel] {
        &self.levels
    }
    /// Bytes of texel storage over all levels (a full chain costs about 1/3 more than level 0).
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|l| l.data.len()).sum()
    }

    /// Number of levels of a full chain for a `width` x `height` image.
    pub fn full_chain_levels(width: u32, height: u32) -> u32 {
        32 - width.max(height).max(1).leading_zeros()
    }

    /// Replaces levels 1.. with a full chain down to 1x1, each texel the box-filtered average
    /// of its footprint in the previous level, computed in linear space (sRGB decoded first).
    /// For even sizes that is the 2x2 average; odd sizes weight the partly covered texels by
    /// their coverage, so nothing is dropped or shifted.
    pub fn generate_mipmaps(&mut self) {
        self.levels.truncate(1);
        let n = Self::full_chain_levels(self.width(), self.height());
        let bpp = self.format.bytes_per_pixel();
        for _ in 1..n {
            let src = self.levels.last().expect("level 0 exists");
            let (sw, sh) = (src.width, src.height);
            let (dw, dh) = ((sw / 2).max(1), (sh / 2).max(1));
            let decoded: Vec<Vec4> = src
                .data
                .chunks_exact(bpp)
                .map(|p| self.format.decode(p))
                .collect();
            let wx = footprints(sw, dw);
            let wy = footprints(sh, dh);
            let mut data = vec![0u8; (dw * dh) as usize * bpp];
            for (y, row) in wy.iter().enumerate() {
                for (x, col) in wx.iter().enumerate() {
                    let mut acc = Vec4::ZERO;
                    for &(sy, fy) in row {
                        for &(sx, fx) in col {
                            acc += decoded[sy * sw as usize + sx] * (fx * fy);
                        }
                    }
                    let i = (y * dw as usize + x) * bpp;
                    self.format.encode(acc, &mut data[i..i + bpp]);
                }
            }
            self.levels.push(MipLevel {
                width: dw,
                height: dh,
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
    fn levels(&self) -> u32 {
        self.levels.len() as u32
    }
    fn level_size(&self, level: u32) -> (u32, u32) {
        let l = &self.levels[level as usize];
        (l.width, l.height)
    }
    #[inline]
    fn fetch(&self, level: u32, x: u32, y: u32) -> Vec4 {
        let l = &self.levels[level as usize];
        let bpp = self.format.bytes_per_pixel();
        let i = (y as usize * l.width as usize + x as usize) * bpp;
        self.format.decode(&l.data[i..i + bpp])
    }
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
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn bad_levels_are_errors() {
        assert!(Texture::new(0, 4, ColorFormat::R8Unorm, vec![]).is_err());
        assert!(Texture::new(2, 2, ColorFormat::R8Unorm, vec![0; 3]).is_err());
    }
}
