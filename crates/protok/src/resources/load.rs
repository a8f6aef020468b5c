//! Loading textures from image files: PNG, JPEG, Radiance HDR (through the `image` crate) and
//! OpenEXR (through the `exr` crate).
//!
//! Stage: set-up. 8-bit images become RGB8/RGBA8 textures, sRGB or linear as asked;
//! high-dynamic-range images (HDR, EXR, 16-bit PNG) become linear RGBA32F. Sizes are checked
//! against the texture limits before any pixel is decoded, so a hostile file cannot make the
//! loader allocate without bound.
use crate::error::{Error, Result};
use crate::limits::Limits;
use crate::resources::format::{srgb_to_linear, ColorFormat};
use crate::resources::texture::{Texture, MAX_TEXTURE_DIMENSION, MAX_TEXTURE_TEXELS};
use std::path::Path;

/// How 8-bit channels of an image are to be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// sRGB-encoded colour (photographs, albedo maps): decoded to linear when sampled.
    Srgb,
    /// Linear data (normal maps, height maps, masks).
    Linear,
}

fn io_err(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

fn check_size(path: &Path, w: u64, h: u64, limits: &Limits) -> Result<()> {
    if w == 0 || h == 0 || w > MAX_TEXTURE_DIMENSION as u64 || h > MAX_TEXTURE_DIMENSION as u64 {
        return Err(io_err(
            path,
            format!("image is {w}x{h}; textures must be 1..={MAX_TEXTURE_DIMENSION} on each side"),
        ));
    }
    if w * h > MAX_TEXTURE_TEXELS {
        return Err(io_err(
            path,
            format!("image is {w}x{h}, more than {MAX_TEXTURE_TEXELS} texels"),
        ));
    }
    limits
        .check_texture("image", w as u32, h as u32, 1)
        .map_err(|e| io_err(path, e))
}

impl Texture {
    /// Loads a 2D texture (one level; call [`Texture::generate_mipmaps`] for a chain).
    ///
    /// ```no_run
    /// use protok::{Texture, ColorSpace};
    /// let mut albedo = Texture::load("bricks.png", ColorSpace::Srgb)?;
    /// albedo.generate_mipmaps();
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn load(path: impl AsRef<Path>, space: ColorSpace) -> Result<Texture> {
        Texture::load_with_limits(path, space, &Limits::DEFAULT)
    }

    /// [`Texture::load`] with caps other than [`Limits::DEFAULT`]: the file's size is
    /// checked against `max_allocation` before it is read, the image's size against
    /// `max_texture_dimension` and `max_texture_texels` before it is decoded.
    ///
    /// ```no_run
    /// use protok::{ColorSpace, Limits, Texture};
    /// let thumbnails = Limits { max_texture_dimension: 4096, ..Limits::DEFAULT };
    /// let t = Texture::load_with_limits("upload.png", ColorSpace::Srgb, &thumbnails)?;
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn load_with_limits(
        path: impl AsRef<Path>,
        space: ColorSpace,
        limits: &Limits,
    ) -> Result<Texture> {
        let path = path.as_ref();
        limits.check_file(path)?;
        let is_exr = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        if is_exr {
            return load_exr(path, limits);
        }
        let bytes = std::fs::read(path).map_err(|e| io_err(path, format!("cannot read: {e}")))?;
        Texture::decode_with_limits(&bytes, space, limits).map_err(|e| match e {
            Error::Io { message, .. } => io_err(path, message),
            other => other,
        })
    }

    /// Decodes an image file held in memory (PNG, JPEG or Radiance HDR, by content).
    pub fn decode(bytes: &[u8], space: ColorSpace) -> Result<Texture> {
        Texture::decode_with_limits(bytes, space, &Limits::DEFAULT)
    }

    /// [`Texture::decode`] with caps other than [`Limits::DEFAULT`] (the image's size is
    /// checked from its header, before any pixel is decoded).
    pub fn decode_with_limits(bytes: &[u8], space: ColorSpace, limits: &Limits) -> Result<Texture> {
        let here = Path::new("<memory>");
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| io_err(here, format!("cannot read: {e}")))?;
        // A JPEG cut short in its entropy-coded data still decodes (the decoder fills the
        // missing blocks): require the end-of-image marker near the end of the file.
        if reader.format() == Some(image::ImageFormat::Jpeg) {
            let tail = &bytes[bytes.len().saturating_sub(4096)..];
            if !tail.windows(2).any(|w| w == [0xFF, 0xD9]) {
                return Err(io_err(here, "truncated JPEG: no end-of-image marker"));
            }
        }
        if reader.format().is_none() {
            return Err(io_err(
                here,
                "unsupported or unrecognised image format (PNG, JPEG, HDR, EXR are supported)",
            ));
        }
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| io_err(here, format!("cannot read the image header: {e}")))?;
        check_size(here, w as u64, h as u64, limits)?;
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| io_err(here, format!("cannot read: {e}")))?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_DIMENSION);
        limits.max_image_height = Some(MAX_TEXTURE_DIMENSION);
        limits.max_alloc = Some(MAX_TEXTURE_TEXELS * 16);
        reader.limits(limits);
        let img = reader
            .decode()
            .map_err(|e| io_err(here, format!("cannot decode: {e}")))?;
        use image::DynamicImage as D;
        match img {
            D::ImageRgb8(rgb) => {
                let f = match space {
                    ColorSpace::Srgb => ColorFormat::Rgb8Srgb,
                    ColorSpace::Linear => ColorFormat::Rgb8Unorm,
                };
                Texture::new(w, h, f, rgb.into_raw())
            }
            D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgba8(_) => {
                let f = match space {
                    ColorSpace::Srgb => ColorFormat::Rgba8Srgb,
                    ColorSpace::Linear => ColorFormat::Rgba8Unorm,
                };
                Texture::new(w, h, f, img.to_rgba8().into_raw())
            }
            other => {
                // 16-bit and float images: linear RGBA32F (16-bit integer data follows `space`).
                let is_float = matches!(other, D::ImageRgb32F(_) | D::ImageRgba32F(_));
                let px = other.to_rgba32f().into_raw();
                let data: Vec<u8> = px
                    .chunks_exact(4)
                    .flat_map(|c| {
                        let lin = |v: f32| {
                            if is_float || space == ColorSpace::Linear {
                                v
                            } else {
                                srgb_to_linear(v)
                            }
                        };
                        [lin(c[0]), lin(c[1]), lin(c[2]), c[3]]
                    })
                    .flat_map(f32::to_le_bytes)
                    .collect();
                Texture::new(w, h, ColorFormat::Rgba32Float, data)
            }
        }
    }
}

fn load_exr(path: &Path, limits: &Limits) -> Result<Texture> {
    use exr::prelude::*;
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| io_err(path, format!("cannot read the EXR header: {e}")))?;
    let header = meta
        .headers
        .first()
        .ok_or_else(|| io_err(path, "EXR file has no layer"))?;
    let size = header.layer_size;
    check_size(path, size.width() as u64, size.height() as u64, limits)?;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| (vec![0f32; res.width() * res.height() * 4], res.width()),
        |(px, w), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let i = (pos.y() * *w + pos.x()) * 4;
            px[i..i + 4].copy_from_slice(&[r, g, b, a]);
        },
    )
    .map_err(|e| io_err(path, format!("cannot decode EXR: {e}")))?;
    let (px, w) = image.layer_data.channel_data.pixels;
    let h = px.len() / 4 / w.max(1);
    let data: Vec<u8> = px.into_iter().flat_map(f32::to_le_bytes).collect();
    Texture::new(w as u32, h as u32, ColorFormat::Rgba32Float, data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resources::texture::TexelSource;

    #[test]
    fn png_round_trip_srgb_and_linear() {
        let dir = std::env::temp_dir().join(format!("protok-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.png");
        image::save_buffer(
            &p,
            &[188, 0, 255, 255, 0, 0, 0, 128],
            2,
            1,
            image::ColorType::Rgba8,
        )
        .unwrap();
        let s = Texture::load(&p, ColorSpace::Srgb).unwrap();
        assert_eq!(s.format(), ColorFormat::Rgba8Srgb);
        assert!((s.fetch(0, 0, 0).x - 0.5).abs() < 0.01);
        let l = Texture::load(&p, ColorSpace::Linear).unwrap();
        assert!((l.fetch(0, 0, 0).x - 188.0 / 255.0).abs() < 1e-6);
        assert!((l.fetch(0, 1, 0).w - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn unreadable_files_are_clear_errors() {
        let e = Texture::load("/nonexistent/x.png", ColorSpace::Srgb).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/x.png"), "{e}");
        let e = Texture::decode(b"not an image", ColorSpace::Srgb).unwrap_err();
        assert!(e.to_string().contains("unsupported"), "{e}");
        // A PNG header claiming 100000 x 100000 pixels is refused before decoding.
        let mut png = Vec::new();
        png.extend_from_slice(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]);
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(b"IHDR");
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
        png.extend_from_slice(&13u32.to_be_bytes());
        png.extend_from_slice(&ihdr);
        png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
        let idat = [
            b'I', b'D', b'A', b'T', 0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01,
        ];
        png.extend_from_slice(&8u32.to_be_bytes());
        png.extend_from_slice(&idat);
        png.extend_from_slice(&crc32(&idat).to_be_bytes());
        png.extend_from_slice(&0u32.to_be_bytes());
        png.extend_from_slice(b"IEND");
        png.extend_from_slice(&crc32(b"IEND").to_be_bytes());
        let e = Texture::decode(&png, ColorSpace::Srgb).unwrap_err();
        assert!(e.to_string().contains("100000x100000"), "{e}");
    }

    #[test]
    fn images_past_the_caps_are_refused_naming_the_cap() {
        let dir = std::env::temp_dir().join(format!("protok-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("wide.png");
        image::save_buffer(&p, &[0u8; 64 * 4 * 4], 64, 4, image::ColorType::Rgba8).unwrap();
        let len = std::fs::metadata(&p).unwrap().len();
        assert!(Texture::load(&p, ColorSpace::Srgb).is_ok());
        let side = Limits {
            max_texture_dimension: 63,
            ..Limits::DEFAULT
        };
        let e = Texture::load_with_limits(&p, ColorSpace::Srgb, &side).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("wide.png") && m.contains("max_texture_dimension = 63"),
            "{m}"
        );
        assert!(m.contains("64x4"), "{m}");
        let texels = Limits {
            max_texture_texels: 255,
            ..Limits::DEFAULT
        };
        let m = Texture::load_with_limits(&p, ColorSpace::Srgb, &texels)
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("max_texture_texels = 255") && m.contains(": 256 "),
            "{m}"
        );
        let bytes = Limits {
            max_allocation: len - 1,
            ..Limits::DEFAULT
        };
        let m = Texture::load_with_limits(&p, ColorSpace::Srgb, &bytes)
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("max_allocation") && m.contains(&len.to_string()),
            "{m}"
        );
        // Exactly at the caps is allowed.
        let exact = Limits {
            max_texture_dimension: 64,
            max_texture_texels: 256,
            max_allocation: len,
            ..Limits::DEFAULT
        };
        assert!(Texture::load_with_limits(&p, ColorSpace::Srgb, &exact).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn devices_and_folders_are_refused_before_they_are_read() {
        // A folder where an image is expected.
        let dir = std::env::temp_dir();
        let m = Texture::load(&dir, ColorSpace::Srgb)
            .unwrap_err()
            .to_string();
        assert!(m.contains("not a regular file"), "{m}");
        // /dev/zero reports a size of 0 and never ends: read to its end it would exhaust
        // memory. Through a link named like an image, for both decoders.
        #[cfg(unix)]
        for name in ["zero.png", "zero.exr"] {
            let link = dir.join(format!("protok-dev-{}-{name}", std::process::id()));
            std::fs::remove_file(&link).ok();
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            let m = Texture::load(&link, ColorSpace::Srgb)
                .unwrap_err()
                .to_string();
            std::fs::remove_file(&link).ok();
            assert!(m.contains("not a regular file") && m.contains(name), "{m}");
        }
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
}
