//! Texel formats of render targets and textures, and their encode/decode rules.
//!
//! Stage: resources. Every format converts to and from linear `Vec4` here, in one place:
//! unorm is `round(clamp(x, 0, 1) * 255)` (Vulkan's float-to-unorm rule), sRGB follows the
//! sRGB transfer function (IEC 61966-2-1) so that blending happens in linear space, and half
//! floats round to nearest even.
use glam::Vec4;
use std::sync::OnceLock;

/// Formats of colour render targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// One 8-bit unorm channel.
    R8Unorm,
    /// Two 8-bit unorm channels.
    Rg8Unorm,
    /// Three 8-bit unorm channels (alpha reads as 1).
    Rgb8Unorm,
    /// Three 8-bit sRGB-encoded channels (alpha reads as 1).
    Rgb8Srgb,
    /// Four 8-bit unorm channels.
    Rgba8Unorm,
    /// Four 8-bit channels, RGB sRGB-encoded, alpha linear. Blending happens in linear space.
    Rgba8Srgb,
    /// One half-float channel.
    R16Float,
    /// Two half-float channels.
    Rg16Float,
    /// Four half-float channels (HDR).
    Rgba16Float,
    /// One 32-bit float channel.
    R32Float,
    /// Four 32-bit float channels.
    Rgba32Float,
}

impl ColorFormat {
    /// Bytes per pixel.
    pub const fn bytes_per_pixel(self) -> usize {
        match self {
            ColorFormat::R8Unorm => 1,
            ColorFormat::Rg8Unorm | ColorFormat::R16Float => 2,
            ColorFormat::Rgb8Unorm | ColorFormat::Rgb8Srgb => 3,
            ColorFormat::Rgba8Unorm
            | ColorFormat::Rgba8Srgb
            | ColorFormat::R32Float
            | ColorFormat::Rg16Float => 4,
            ColorFormat::Rgba16Float => 8,
            ColorFormat::Rgba32Float => 16,
        }
    }

    /// Number of channels stored.
    pub const fn channels(self) -> usize {
        match self {
            ColorFormat::R8Unorm | ColorFormat::R16Float | ColorFormat::R32Float => 1,
            ColorFormat::Rg8Unorm | ColorFormat::Rg16Float => 2,
            ColorFormat::Rgb8Unorm | ColorFormat::Rgb8Srgb => 3,
            _ => 4,
        }
    }

    /// Whether values are clamped to [0, 1] (fixed-point formats).
    pub const fn is_normalized(self) -> bool {
        matches!(
            self,
            ColorFormat::R8Unorm
                | ColorFormat::Rg8Unorm
                | ColorFormat::Rgb8Unorm
                | ColorFormat::Rgb8Srgb
                | ColorFormat::Rgba8Unorm
                | ColorFormat::Rgba8Srgb
        )
    }

    /// Whether RGB is stored sRGB-encoded.
    pub const fn is_srgb(self) -> bool {
        matches!(self, ColorFormat::Rgb8Srgb | ColorFormat::Rgba8Srgb)
    }

    /// Decodes one stored pixel to linear RGBA (missing channels read as 0, alpha as 1).
    #[inline(always)]
    pub fn decode(self, px: &[u8]) -> Vec4 {
        match self {
            ColorFormat::R8Unorm => Vec4::new(unorm8_to_f32(px[0]), 0.0, 0.0, 1.0),
            ColorFormat::Rg8Unorm => {
                Vec4::new(unorm8_to_f32(px[0]), unorm8_to_f32(px[1]), 0.0, 1.0)
            }
            ColorFormat::Rgb8Unorm => Vec4::new(
                unorm8_to_f32(px[0]),
                unorm8_to_f32(px[1]),
                unorm8_to_f32(px[2]),
                1.0,
            ),
            ColorFormat::Rgb8Srgb => {
                let lut = srgb_decode_lut();
                Vec4::new(
                    lut[px[0] as usize],
                    lut[px[1] as usize],
                    lut[px[2] as usize],
                    1.0,
                )
            }
            ColorFormat::Rgba8Unorm => Vec4::new(
                unorm8_to_f32(px[0]),
                unorm8_to_f32(px[1]),
                unorm8_to_f32(px[2]),
                unorm8_to_f32(px[3]),
            ),
            ColorFormat::Rgba8Srgb => {
                let lut = srgb_decode_lut();
                Vec4::new(
                    lut[px[0] as usize],
                    lut[px[1] as usize],
                    lut[px[2] as usize],
                    unorm8_to_f32(px[3]),
                )
            }
            ColorFormat::R16Float => Vec4::new(half_at(px, 0), 0.0, 0.0, 1.0),
            ColorFormat::Rg16Float => Vec4::new(half_at(px, 0), half_at(px, 1), 0.0, 1.0),
            ColorFormat::Rgba16Float => Vec4::new(
                half_at(px, 0),
                half_at(px, 1),
                half_at(px, 2),
                half_at(px, 3),
            ),
            ColorFormat::R32Float => Vec4::new(f32_at(px, 0), 0.0, 0.0, 1.0),
            ColorFormat::Rgba32Float => {
                Vec4::new(f32_at(px, 0), f32_at(px, 1), f32_at(px, 2), f32_at(px, 3))
            }
        }
    }

    /// Encodes linear RGBA into one stored pixel (`px.len() == bytes_per_pixel`).
    #[inline(always)]
    pub fn encode(self, c: Vec4, px: &mut [u8]) {
        match self {
            ColorFormat::R8Unorm => px[0] = f32_to_unorm8(c.x),
            ColorFormat::Rg8Unorm => {
                px[0] = f32_to_unorm8(c.x);
                px[1] = f32_to_unorm8(c.y);
            }
            ColorFormat::Rgb8Unorm => {
                px[0] = f32_to_unorm8(c.x);
                px[1] = f32_to_unorm8(c.y);
                px[2] = f32_to_unorm8(c.z);
            }
            ColorFormat::Rgb8Srgb => {
                px[0] = f32_to_unorm8(linear_to_srgb(c.x));
                px[1] = f32_to_unorm8(linear_to_srgb(c.y));
                px[2] = f32_to_unorm8(linear_to_srgb(c.z));
            }
            ColorFormat::Rgba8Unorm => px[..4].copy_from_slice(&unorm8x4(c)),
            ColorFormat::Rgba8Srgb => {
                px[0] = f32_to_unorm8(linear_to_srgb(c.x));
                px[1] = f32_to_unorm8(linear_to_srgb(c.y));
                px[2] = f32_to_unorm8(linear_to_srgb(c.z));
                px[3] = f32_to_unorm8(c.w);
            }
            ColorFormat::R16Float => put_half(px, 0, c.x),
            ColorFormat::Rg16Float => {
                put_half(px, 0, c.x);
                put_half(px, 1, c.y);
            }
            ColorFormat::Rgba16Float => {
                for (i, v) in c.to_array().into_iter().enumerate() {
                    put_half(px, i, v);
                }
            }
            ColorFormat::R32Float => px[..4].copy_from_slice(&c.x.to_le_bytes()),
            ColorFormat::Rgba32Float => {
                for (i, v) in c.to_array().into_iter().enumerate() {
                    px[i * 4..i * 4 + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
}

/// Formats of depth-stencil buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DepthFormat {
    /// 32-bit float depth, no stencil.
    D32Float,
    /// 24-bit unorm depth with an 8-bit stencil.
    D24UnormS8Uint,
    /// 32-bit float depth with an 8-bit stencil.
    D32FloatS8Uint,
}

impl DepthFormat {
    /// Whether the format has a stencil aspect.
    pub const fn has_stencil(self) -> bool {
        !matches!(self, DepthFormat::D32Float)
    }

    /// The minimum resolvable depth difference `r` of the depth bias formula (Vulkan
    /// `depthBiasConstantFactor * r`) for a primitive whose largest depth is `max_z`.
    pub fn bias_unit(self, max_z: f32) -> f32 {
        match self {
            DepthFormat::D24UnormS8Uint => 1.0 / 16_777_216.0,
            _ => {
                // Float: 2^(e - 23), e = exponent of the largest |z| of the primitive.
                let e = if max_z > 0.0 {
                    max_z.log2().floor()
                } else {
                    -126.0
                };
                (e - 23.0).exp2()
            }
        }
    }

    /// Quantizes a window depth in [0, 1] to the stored 32-bit key. Keys of one format compare
    /// in the same order as the depths they hold (float bits of non-negative values are ordered).
    #[inline(always)]
    pub fn quantize(self, z: f32) -> u32 {
        let z = if z > 0.0 { z.min(1.0) } else { 0.0 };
        match self {
            // Round to nearest even by the 2^52 trick: adding 2^52 leaves the rounded integer
            // in the low mantissa bits (no saturating cast, no libm call on the hot path).
            DepthFormat::D24UnormS8Uint => {
                ((z as f64 * 16_777_215.0 + 4_503_599_627_370_496.0).to_bits() & 0xFF_FFFF) as u32
            }
            _ => z.to_bits(),
        }
    }

    /// [`quantize`](Self::quantize) of `N` depths, the format matched once outside the loop:
    /// the same keys. D24 keys are converted four at a time (SSE2) where `N` allows; left to
    /// the compiler, the clamp of each lane became two branches and the conversion stayed
    /// scalar (the fill profile: `quantize` at 7% of the tile work).
    #[inline(always)]
    pub fn quantize_many<const N: usize>(self, z: &[f32; N]) -> [u32; N] {
        let mut keys = [0u32; N];
        match self {
            DepthFormat::D24UnormS8Uint => {
                #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
                if N.is_multiple_of(4) {
                    for (k, z) in keys.chunks_exact_mut(4).zip(z.chunks_exact(4)) {
                        k.copy_from_slice(&d24_keys4([z[0], z[1], z[2], z[3]]));
                    }
                    return keys;
                }
                for (k, &z) in keys.iter_mut().zip(z) {
                    *k = DepthFormat::D24UnormS8Uint.quantize(z);
                }
            }
            f => {
                for (k, &z) in keys.iter_mut().zip(z) {
                    *k = f.quantize(z);
                }
            }
        }
        keys
    }

    /// The depth value a stored key represents: `key / (2^24 - 1)` correctly rounded for
    /// D24 keys (below 2^24).
    #[inline]
    pub fn dequantize(self, key: u32) -> f32 {
        match self {
            // The f32 division, without the division: in f64 the product with the reciprocal
            // lies far closer to the exact quotient than any f32 rounding boundary, so it
            // rounds to the same f32 (checked for every key by
            // `d24_dequantize_equals_the_f32_division`). Shadow lookups do this per tap.
            DepthFormat::D24UnormS8Uint => (key as f64 * (1.0 / 16_777_215.0)) as f32,
            _ => f32::from_bits(key),
        }
    }

    /// [`dequantize`](Self::dequantize) of four keys: the same values. D24 keys are converted
    /// together (SSE2: two doubles per operation) where every key is below 2^31, as every key
    /// the pipeline stores is; shadow lookups convert sixteen keys per quad.
    #[inline(always)]
    pub fn dequantize4(self, keys: [u32; 4]) -> [f32; 4] {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        if self == DepthFormat::D24UnormS8Uint {
            if let Some(d) = d24_dequantize4(keys) {
                return d;
            }
        }
        let [k0, k1, k2, k3] = keys;
        [
            self.dequantize(k0),
            self.dequantize(k1),
            self.dequantize(k2),
            self.dequantize(k3),
        ]
    }
}

/// [`DepthFormat::dequantize`] of four D24 keys with SSE2, the same operations lane by lane:
/// the key as a double, times the double reciprocal of 2^24 - 1, rounded to f32. `None` where a
/// key has its top bit set (the signed conversion would misread it).
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
fn d24_dequantize4(keys: [u32; 4]) -> Option<[f32; 4]> {
    // SAFETY: SSE2 is enabled (the cfg above); `[u32; 4]`, `__m128i`, `__m128` and `[f32; 4]`
    // have the same size, and every bit pattern is valid for each.
    unsafe {
        use std::arch::x86_64::*;
        let k = std::mem::transmute::<[u32; 4], __m128i>(keys);
        if _mm_movemask_ps(_mm_castsi128_ps(k)) != 0 {
            return None;
        }
        // Keys below 2^31 read the same as i32, and every i32 is exact in a double.
        let scale = _mm_set1_pd(1.0 / 16_777_215.0);
        let lo = _mm_cvtpd_ps(_mm_mul_pd(_mm_cvtepi32_pd(k), scale));
        let hi = _mm_cvtpd_ps(_mm_mul_pd(_mm_cvtepi32_pd(_mm_unpackhi_epi64(k, k)), scale));
        Some(std::mem::transmute::<__m128, [f32; 4]>(_mm_movelh_ps(
            lo, hi,
        )))
    }
}

/// [`DepthFormat::quantize`] of four depths to D24 keys with SSE2, lane by lane the same
/// operations: the clamp (NaN and non-positive to 0, at most 1), then `z * (2^24 - 1) + 2^52`
/// in double precision, whose low 24 bits are the key rounded to nearest even.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
fn d24_keys4(z: [f32; 4]) -> [u32; 4] {
    // SAFETY: SSE2 is enabled (the cfg above); `__m128i` and `[u32; 4]` have the same size,
    // and every bit pattern is valid for each.
    unsafe {
        use std::arch::x86_64::*;
        let v = _mm_setr_ps(z[0], z[1], z[2], z[3]);
        // `z > 0` is false for NaN, so NaN clamps to 0 as in `quantize`.
        let positive = _mm_cmpgt_ps(v, _mm_setzero_ps());
        let c = _mm_and_ps(positive, _mm_min_ps(v, _mm_set1_ps(1.0)));
        let scale = _mm_set1_pd(16_777_215.0);
        let magic = _mm_set1_pd(4_503_599_627_370_496.0);
        let lo = _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(c), scale), magic);
        let hi = _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(c, c)), scale), magic);
        // The low halves of the four doubles.
        let low = _mm_shuffle_ps::<0b10_00_10_00>(_mm_castpd_ps(lo), _mm_castpd_ps(hi));
        let keys = _mm_and_si128(_mm_castps_si128(low), _mm_set1_epi32(0xFF_FFFF));
        std::mem::transmute::<__m128i, [u32; 4]>(keys)
    }
}

/// `x / 255`.
#[inline(always)]
pub fn unorm8_to_f32(x: u8) -> f32 {
    x as f32 * (1.0 / 255.0)
}

/// Float to 8-bit unorm: clamp to [0, 1], scale by 255, round to nearest even (NaN becomes 0).
#[inline(always)]
pub fn f32_to_unorm8(x: f32) -> u8 {
    // The comparison maps NaN to 0; adding 2^23 leaves round(x * 255) in the low mantissa
    // bits, cheaper than a saturating float-to-int cast.
    let x = if x > 0.0 { x.min(1.0) } else { 0.0 };
    ((x * 255.0 + 8_388_608.0).to_bits() & 0xFF) as u8
}

/// [`f32_to_unorm8`] on four channels at once (SIMD through glam): the same bytes.
#[inline(always)]
pub fn unorm8x4(c: Vec4) -> [u8; 4] {
    // NaN and negatives compare false: 0, as in the scalar rule.
    let x = Vec4::select(c.cmpgt(Vec4::ZERO), c.min(Vec4::ONE), Vec4::ZERO);
    let bits: [u32; 4] = bytemuck::cast(x * 255.0 + Vec4::splat(8_388_608.0));
    // Packed as one word: compiles to a shuffle instead of four extractions.
    let word = (bits[0] & 0xFF) | (bits[1] & 0xFF) << 8 | (bits[2] & 0xFF) << 16 | bits[3] << 24;
    word.to_le_bytes()
}

/// [`unorm8x4`] of a 2x2 quad's four colours at once, each packed as a little-endian RGBA
/// word (lane 0 first): the same bytes. On x86-64 the four conversions share one
/// round-to-nearest-even conversion per colour and two saturating packs (SSE2, always
/// present there), instead of moving each channel out of the vector register.
#[inline(always)]
pub fn unorm8x4_quad(c: [Vec4; 4]) -> [u32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvtps_epi32, _mm_packs_epi32, _mm_packus_epi16};
        // Clamped to [0, 255] (NaN to 0) before the conversion, so the packs never saturate;
        // the conversion rounds to nearest even like the 2^23 addition of `unorm8x4`.
        let x = crate::map4(c, |v| {
            Vec4::select(v.cmpgt(Vec4::ZERO), v.min(Vec4::ONE), Vec4::ZERO) * 255.0
        });
        // SAFETY: SSE2 is part of the x86-64 baseline, so these instructions always exist.
        let packed = unsafe {
            let [a, b, c, d] = crate::map4(x, |v| _mm_cvtps_epi32(v.into()));
            _mm_packus_epi16(_mm_packs_epi32(a, b), _mm_packs_epi32(c, d))
        };
        bytemuck::cast(packed)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        c.map(|v| u32::from_le_bytes(unorm8x4(v)))
    }
}

/// Four RGBA8 unorm pixels (little-endian words, lane 0 first) decoded to floats, each
/// channel `x / 255` as [`unorm8_to_f32`] computes it.
#[inline(always)]
pub fn rgba8_quad_to_f32(px: [u32; 4]) -> [Vec4; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            __m128i, _mm_cvtepi32_ps, _mm_setzero_si128, _mm_unpackhi_epi16, _mm_unpackhi_epi8,
            _mm_unpacklo_epi16, _mm_unpacklo_epi8,
        };
        let v: __m128i = bytemuck::cast(px);
        // SAFETY: SSE2 is part of the x86-64 baseline, so these instructions always exist.
        let lanes = unsafe {
            let z = _mm_setzero_si128();
            let (lo, hi) = (_mm_unpacklo_epi8(v, z), _mm_unpackhi_epi8(v, z));
            let words = [
                _mm_unpacklo_epi16(lo, z),
                _mm_unpackhi_epi16(lo, z),
                _mm_unpacklo_epi16(hi, z),
                _mm_unpackhi_epi16(hi, z),
            ];
            crate::map4(words, |w| _mm_cvtepi32_ps(w))
        };
        crate::map4(lanes, |w| Vec4::from(w) * (1.0 / 255.0))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        px.map(|w| {
            let b = w.to_le_bytes();
            Vec4::new(b[0] as f32, b[1] as f32, b[2] as f32, b[3] as f32) * (1.0 / 255.0)
        })
    }
}

/// `src` blended over the RGBA8 pixels `dst` of a quad with [`BlendState::ALPHA`]
/// (`SrcAlpha` / `OneMinusSrcAlpha` / `Add`, colour and alpha alike) and encoded, lane by
/// lane the same operations as the general path: the source clamped to [0, 1] (`Vec4::clamp`,
/// NaN to 0), the destination decoded by [`unorm8_to_f32`], `src * a + dst * (1 - a)` and
/// [`unorm8x4_quad`]'s encoding. Written over the sixteen channels as plain arrays, so that
/// where 256-bit vectors are enabled it compiles to two vector operations a step, not four.
///
/// [`BlendState::ALPHA`]: crate::BlendState::ALPHA
///
/// ```
/// # use protok::glam::Vec4;
/// use protok::resources::format::blend_over_rgba8_quad;
/// // Half-transparent red over opaque blue, and fully transparent white over grey.
/// let src = [Vec4::new(1.0, 0.0, 0.0, 0.5), Vec4::new(1.0, 1.0, 1.0, 0.0), Vec4::ZERO, Vec4::ONE];
/// let dst = [u32::from_le_bytes([0, 0, 255, 255]), u32::from_le_bytes([128; 4]), 0, 0];
/// let out = blend_over_rgba8_quad(src, dst).map(u32::to_le_bytes);
/// assert_eq!(out[0], [128, 0, 128, 191]);
/// assert_eq!(out[1], [128; 4]);
/// assert_eq!(out[3], [255; 4]);
/// ```
#[inline(always)]
pub fn blend_over_rgba8_quad(src: [Vec4; 4], dst: [u32; 4]) -> [u32; 4] {
    // `_mm_max_ps(x, 0)` and `_mm_min_ps(x, 1)`, which `Vec4::clamp` is on x86-64: the
    // second operand unless the first compares greater (less), so NaN gives 0.
    let clamp01 = |x: f32| {
        let m = if x > 0.0 { x } else { 0.0 };
        if m < 1.0 {
            m
        } else {
            1.0
        }
    };
    let s: [f32; 16] = bytemuck::cast(src);
    let d: [u8; 16] = bytemuck::cast(dst);
    let mut alpha = [0.0f32; 16];
    for (i, a) in alpha.iter_mut().enumerate() {
        *a = clamp01(s[i | 3]);
    }
    let mut out = [0u8; 16];
    for i in 0..16 {
        let v = clamp01(s[i]) * alpha[i] + unorm8_to_f32(d[i]) * (1.0 - alpha[i]);
        // unorm8x4_quad: NaN and non-positive to 0, at most 1, times 255, rounded to nearest
        // even (adding 2^23 leaves the rounded value in the low mantissa bits).
        let c = if v > 0.0 {
            if v < 1.0 {
                v
            } else {
                1.0
            }
        } else {
            0.0
        };
        out[i] = (c * 255.0 + 8_388_608.0).to_bits() as u8;
    }
    bytemuck::cast(out)
}

/// The sRGB electro-optical transfer function: encoded [0, 1] to linear.
#[inline]
pub fn srgb_to_linear(s: f32) -> f32 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// The inverse: linear [0, 1] to sRGB-encoded.
#[inline]
pub fn linear_to_srgb(l: f32) -> f32 {
    if l.is_nan() || l <= 0.0 {
        0.0
    } else if l <= 0.003_130_8 {
        l * 12.92
    } else if l >= 1.0 {
        1.0
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear values of the 256 sRGB-encoded bytes.
pub fn srgb_decode_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))
}

#[inline]
fn half_at(px: &[u8], i: usize) -> f32 {
    half::f16::from_le_bytes([px[i * 2], px[i * 2 + 1]]).to_f32()
}

#[inline]
fn put_half(px: &mut [u8], i: usize, v: f32) {
    px[i * 2..i * 2 + 2].copy_from_slice(&half::f16::from_f32(v).to_le_bytes());
}

#[inline]
fn f32_at(px: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([px[i * 4], px[i * 4 + 1], px[i * 4 + 2], px[i * 4 + 3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d24_dequantize_equals_the_f32_division() {
        // Every D24 key: the reciprocal product in f64 rounds to the correctly rounded
        // f32 quotient.
        let f = DepthFormat::D24UnormS8Uint;
        let wrong = (0u32..1 << 24)
            .filter(|&k| f.dequantize(k).to_bits() != (k as f32 / 16_777_215.0).to_bits())
            .count();
        assert_eq!(wrong, 0);
        assert_eq!(f.dequantize(0), 0.0);
        assert_eq!(f.dequantize(0xFF_FFFF), 1.0);
        // Keys round-trip through quantize.
        for k in [1u32, 2, 255, 1 << 12, 0x80_0000, 0xFF_FFFE] {
            assert_eq!(f.quantize(f.dequantize(k)), k);
        }
    }

    #[test]
    fn four_keys_dequantize_as_each_key_does() {
        // Every D24 key in groups of four (the vector path), then keys with high bits set
        // (the per-key path) and float keys.
        for f in [DepthFormat::D24UnormS8Uint, DepthFormat::D32Float] {
            for base in (0u32..1 << 24).step_by(4) {
                let keys = [base, base + 1, base + 2, base + 3];
                let want = keys.map(|k| f.dequantize(k).to_bits());
                assert_eq!(f.dequantize4(keys).map(f32::to_bits), want);
            }
            for keys in [
                [0x8000_0000, 1, 2, 3],
                [5, u32::MAX, 0x7FFF_FFFF, 0x0100_0000],
                [0x3F80_0000, 0x7FC0_0000, 0xFF80_0000, 0x8000_0000],
            ] {
                let want = keys.map(|k| f.dequantize(k).to_bits());
                assert_eq!(
                    f.dequantize4(keys).map(f32::to_bits),
                    want,
                    "{f:?} {keys:x?}"
                );
            }
        }
    }

    #[test]
    fn srgb_round_trip_is_exact_for_every_byte() {
        for b in 0..=255u8 {
            let lin = srgb_decode_lut()[b as usize];
            assert_eq!(f32_to_unorm8(linear_to_srgb(lin)), b, "byte {b}");
        }
    }

    #[test]
    fn four_channel_unorm_equals_the_scalar_rule() {
        let vals = [
            -1.0,
            0.0,
            0.001,
            0.5,
            127.5 / 255.0,
            0.999,
            1.0,
            3.0,
            f32::NAN,
            f32::INFINITY,
        ];
        for &a in &vals {
            for &b in &vals {
                let c = Vec4::new(a, b, 1.0 - a, 0.25);
                let s = [
                    f32_to_unorm8(c.x),
                    f32_to_unorm8(c.y),
                    f32_to_unorm8(c.z),
                    f32_to_unorm8(c.w),
                ];
                assert_eq!(unorm8x4(c), s, "{c}");
            }
        }
    }

    /// Values outside the unorm range, signed zero, NaN, infinities and a denormal-sized
    /// positive, for the conversion and blend tests.
    const OUT_OF_RANGE: [f32; 7] = [
        -1.0,
        -0.0,
        1.5,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1e-9,
    ];

    #[test]
    fn quad_unorm_and_decode_equal_the_per_lane_rules() {
        // Every byte's exact value and the midpoints between bytes (ties round to even),
        // out-of-range values, NaN and infinities, in every lane and channel position.
        let mut vals: Vec<f32> = (0..=255).map(|b| b as f32 / 255.0).collect();
        vals.extend((0..255).map(|b| (b as f32 + 0.5) / 255.0));
        vals.extend(OUT_OF_RANGE);
        for (i, w) in vals.windows(7).enumerate() {
            let c = [
                Vec4::new(w[0], w[1], w[2], w[3]),
                Vec4::new(w[4], w[5], w[6], w[0]),
                Vec4::new(w[3], w[6], w[1], w[4]),
                Vec4::new(w[2], w[0], w[5], w[6]),
            ];
            let q = unorm8x4_quad(c);
            for l in 0..4 {
                assert_eq!(q[l].to_le_bytes(), unorm8x4(c[l]), "window {i}, lane {l}");
            }
        }
        for b in 0..=255u32 {
            let px = [
                b | (255 - b) << 8,
                b << 16 | 7 << 24,
                b << 24,
                b.wrapping_mul(0x0101_0101),
            ];
            let d = rgba8_quad_to_f32(px);
            for l in 0..4 {
                let e = px[l].to_le_bytes().map(unorm8_to_f32);
                assert_eq!(d[l].to_array(), e, "byte {b}, lane {l}");
            }
        }
    }

    #[test]
    fn quad_alpha_blend_is_the_general_blend() {
        use crate::merge::blend;
        use crate::BlendState;
        let mut vals: Vec<f32> = (0..=255).map(|b| b as f32 / 255.0).collect();
        vals.extend((0..64).map(|b| (b as f32 * 4.0 + 0.5) / 255.0));
        vals.extend(OUT_OF_RANGE);
        let mut seed = 0x9E37_79B9u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        for (i, w) in vals.windows(5).enumerate() {
            let src = [
                Vec4::new(w[0], w[1], w[2], w[3]),
                Vec4::new(w[4], w[3], w[2], w[1]),
                Vec4::new(w[2], w[0], w[4], w[0]),
                Vec4::new(w[1], w[4], w[0], w[2]),
            ];
            let dst = [next(), next(), next(), next()];
            let got = blend_over_rgba8_quad(src, dst);
            for l in 0..4 {
                let s = src[l].clamp(Vec4::ZERO, Vec4::ONE);
                let d = ColorFormat::Rgba8Unorm.decode(&dst[l].to_le_bytes());
                let want = unorm8x4(blend(&BlendState::ALPHA, s, d, Vec4::ZERO));
                assert_eq!(got[l].to_le_bytes(), want, "window {i}, lane {l}");
            }
        }
    }

    #[test]
    fn unorm_rounds_to_nearest_and_clamps() {
        assert_eq!(f32_to_unorm8(0.5), 128);
        assert_eq!(f32_to_unorm8(127.4 / 255.0), 127);
        assert_eq!(f32_to_unorm8(-3.0), 0);
        assert_eq!(f32_to_unorm8(7.0), 255);
        assert_eq!(f32_to_unorm8(f32::NAN), 0);
    }

    #[test]
    fn every_format_round_trips_representable_values() {
        let c = Vec4::new(0.25, 0.5, 0.75, 1.0);
        for f in [
            ColorFormat::Rgba8Unorm,
            ColorFormat::Rgba16Float,
            ColorFormat::Rgba32Float,
        ] {
            let mut px = vec![0u8; f.bytes_per_pixel()];
            f.encode(c, &mut px);
            let d = f.decode(&px);
            assert!(
                (d - c).abs().max_element() <= 0.5 / 255.0 + 1e-6,
                "{f:?}: {d}"
            );
        }
        let mut px = [0u8; 1];
        ColorFormat::R8Unorm.encode(c, &mut px);
        assert_eq!(
            ColorFormat::R8Unorm.decode(&px),
            Vec4::new(64.0 / 255.0, 0.0, 0.0, 1.0)
        );
    }

    #[test]
    fn depth_keys_preserve_order() {
        for f in [DepthFormat::D32Float, DepthFormat::D24UnormS8Uint] {
            let zs = [0.0f32, 1e-7, 0.25, 0.5, 0.999_999, 1.0];
            for w in zs.windows(2) {
                assert!(f.quantize(w[0]) <= f.quantize(w[1]));
            }
            assert_eq!(f.quantize(-1.0), f.quantize(0.0));
            assert_eq!(f.quantize(2.0), f.quantize(1.0));
        }
        assert_eq!(DepthFormat::D24UnormS8Uint.quantize(1.0), 16_777_215);
    }

    #[test]
    fn depth_keys_of_many_lanes_equal_the_single_keys() {
        // Exact D24 steps and the midpoints between them (ties to even), out-of-range
        // values, NaN and infinities.
        let mut zs: Vec<f32> = (0..40).map(|k| k as f32 / 16_777_215.0).collect();
        zs.extend((0..40).map(|k| (k as f32 + 0.5) / 16_777_215.0));
        zs.extend([
            -1.0,
            -0.0,
            0.5,
            1.0,
            1.5,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ]);
        for f in [DepthFormat::D32Float, DepthFormat::D24UnormS8Uint] {
            for w in zs.chunks_exact(8) {
                let z: [f32; 8] = w.try_into().unwrap();
                let keys = f.quantize_many(&z);
                for (k, &z) in keys.iter().zip(&z) {
                    assert_eq!(*k, f.quantize(z), "{f:?} {z}");
                }
            }
        }
    }
}
