//! Samplers: filtering, wrapping and level-of-detail selection.
//!
//! Stage: called by shader programs (fragment, vertex). The rules are those of OpenGL 4.5
//! §8.14-8.17 and Vulkan's "Texel Filtering": LOD `λ = log2(ρ) + bias` with
//! `ρ = max(|∂(u,v)/∂x|, |∂(u,v)/∂y|)` in texels, clamped to [min_lod, max_lod]; nearest picks
//! the texel containing the sample point; linear is two lerps (along u, then v) of the 2x2
//! texels around it; trilinear lerps the two neighbouring levels by the fraction of λ.
use crate::pipeline::CompareFunction;
use crate::resources::texture::TexelSource;
use glam::{Vec2, Vec4};

/// Texel filter within a level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// The texel containing the sample point.
    Nearest,
    /// Bilinear: the 2x2 texels around it.
    #[default]
    Linear,
}

/// Filter between mip levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MipFilter {
    /// Level 0 only.
    #[default]
    None,
    /// The nearest level.
    Nearest,
    /// Lerp of the two nearest levels (trilinear with `Filter::Linear`).
    Linear,
}

/// How coordinates outside [0, 1] map to texels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Tile.
    #[default]
    Repeat,
    /// Tile, every other copy mirrored.
    MirroredRepeat,
    /// Clamp to the edge texel.
    ClampToEdge,
    /// Outside texels read the border colour.
    ClampToBorder,
    /// Mirror once around 0, then clamp to the edge.
    MirrorClampToEdge,
}

impl Wrap {
    /// Maps integer texel coordinate `i` of a level of `size` texels; `None` = border.
    #[inline(always)]
    pub fn texel(self, i: i32, size: u32) -> Option<u32> {
        let n = size as i32;
        match self {
            Wrap::Repeat => Some(i.rem_euclid(n) as u32),
            Wrap::MirroredRepeat => {
                let t = i.rem_euclid(2 * n);
                Some(if t >= n { 2 * n - 1 - t } else { t } as u32)
            }
            Wrap::ClampToEdge => Some(i.clamp(0, n - 1) as u32),
            Wrap::ClampToBorder => (0..n).contains(&i).then_some(i as u32),
            Wrap::MirrorClampToEdge => {
                let m = if i >= 0 { i } else { -1 - i };
                Some(m.min(n - 1) as u32)
            }
        }
    }
}

/// Sampler state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// Filter when minifying (λ > 0).
    pub min_filter: Filter,
    /// Filter when magnifying (λ <= 0).
    pub mag_filter: Filter,
    /// Filter between levels.
    pub mip_filter: MipFilter,
    /// Wrap along u.
    pub wrap_u: Wrap,
    /// Wrap along v.
    pub wrap_v: Wrap,
    /// Colour of `Wrap::ClampToBorder`.
    pub border: Vec4,
    /// Added to λ.
    pub lod_bias: f32,
    /// Smallest λ.
    pub min_lod: f32,
    /// Largest λ.
    pub max_lod: f32,
    /// Comparison of depth-compare sampling (`None` = ordinary sampling).
    pub compare: Option<CompareFunction>,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            min_filter: Filter::Linear,
            mag_filter: Filter::Linear,
            mip_filter: MipFilter::None,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            border: Vec4::ZERO,
            lod_bias: 0.0,
            min_lod: 0.0,
            max_lod: 1000.0,
            compare: None,
        }
    }
}

impl Sampler {
    /// Trilinear filtering with repeat.
    pub const TRILINEAR: Sampler = Sampler {
        min_filter: Filter::Linear,
        mag_filter: Filter::Linear,
        mip_filter: MipFilter::Linear,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        border: Vec4::ZERO,
        lod_bias: 0.0,
        min_lod: 0.0,
        max_lod: 1000.0,
        compare: None,
    };

    /// λ for the derivatives of (u, v) along screen x and y, in a level-0 texture of
    /// `size` texels (bias and clamps applied).
    #[inline]
    pub fn lod(&self, size: (u32, u32), ddx: Vec2, ddy: Vec2) -> f32 {
        let s = Vec2::new(size.0 as f32, size.1 as f32);
        let rho2 = (ddx * s).length_squared().max((ddy * s).length_squared());
        // log2(sqrt(x)) = 0.5 log2(x)
        let lambda = 0.5 * rho2.log2() + self.lod_bias;
        lambda.clamp(self.min_lod, self.max_lod)
    }

    /// Samples with implicit derivatives (what `texture()` does in a fragment shader).
    #[inline]
    pub fn sample_grad(&self, tex: &impl TexelSource, uv: Vec2, ddx: Vec2, ddy: Vec2) -> Vec4 {
        let lambda = self.lod(tex.level_size(0), ddx, ddy);
        self.sample_level(tex, uv, lambda)
    }

    /// Samples at an explicit λ (`textureLod`).
    #[inline]
    pub fn sample_level(&self, tex: &impl TexelSource, uv: Vec2, lambda: f32) -> Vec4 {
        let lambda = if lambda.is_nan() { 0.0 } else { lambda };
        if lambda <= 0.0 {
            return self.filter_level(tex, 0, uv, self.mag_filter);
        }
        let q = tex.levels() - 1;
        match self.mip_filter {
            MipFilter::None => self.filter_level(tex, 0, uv, self.min_filter),
            MipFilter::Nearest => {
                // OpenGL 4.5 eq. 8.6: d = ceil(λ + 1/2) - 1, for λ > 1/2.
                let d = if lambda <= 0.5 {
                    0
                } else {
                    let x = lambda + 0.5;
                    let c = x as u32 + (fract(x) > 0.0) as u32; // ceil, x > 0
                    (c - 1).min(q)
                };
                self.filter_level(tex, d, uv, self.min_filter)
            }
            MipFilter::Linear => {
                if lambda >= q as f32 {
                    return self.filter_level(tex, q, uv, self.min_filter);
                }
                let d1 = lambda as u32; // λ > 0: truncation is floor
                let f = lambda - d1 as f32;
                let a = self.filter_level(tex, d1, uv, self.min_filter);
                let b = self.filter_level(tex, d1 + 1, uv, self.min_filter);
                a + (b - a) * f
            }
        }
    }

    /// Nearest or bilinear filtering within one level.
    #[inline]
    pub fn filter_level(&self, tex: &impl TexelSource, level: u32, uv: Vec2, f: Filter) -> Vec4 {
        let (w, h) = tex.level_size(level);
        let u = uv.x * w as f32;
        let v = uv.y * h as f32;
        match f {
            Filter::Nearest => self.texel(tex, level, floor_i32(u), floor_i32(v), w, h),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (i0, j0) = (floor_i32(u), floor_i32(v));
                let (a, b) = (fract(u), fract(v));
                let t00 = self.texel(tex, level, i0, j0, w, h);
                let t10 = self.texel(tex, level, i0 + 1, j0, w, h);
                let t01 = self.texel(tex, level, i0, j0 + 1, w, h);
                let t11 = self.texel(tex, level, i0 + 1, j0 + 1, w, h);
                // Two lerps along u, then one along v.
                let top = t00 + (t10 - t00) * a;
                let bottom = t01 + (t11 - t01) * a;
                top + (bottom - top) * b
            }
        }
    }

    #[inline(always)]
    fn texel(&self, tex: &impl TexelSource, level: u32, i: i32, j: i32, w: u32, h: u32) -> Vec4 {
        match (self.wrap_u.texel(i, w), self.wrap_v.texel(j, h)) {
            (Some(x), Some(y)) => tex.fetch(level, x, y),
            _ => self.border,
        }
    }

    /// Depth-compare sampling (`texture(sampler2DShadow, ...)`): the fraction of texels for
    /// which `z_ref OP stored` holds, weighted bilinearly with `Filter::Linear` (the hardware
    /// 2x2 PCF) or from the single nearest texel. Level 0 only. Without a compare function the
    /// comparison is `LessEqual`.
    #[inline]
    pub fn sample_compare(&self, tex: &impl TexelSource, uv: Vec2, z_ref: f32) -> f32 {
        let op = self.compare.unwrap_or(CompareFunction::LessEqual);
        let (w, h) = tex.level_size(0);
        let cmp = |i: i32, j: i32| -> f32 {
            let d = self.texel(tex, 0, i, j, w, h).x;
            if op.test(z_ref.clamp(0.0, 1.0), d) {
                1.0
            } else {
                0.0
            }
        };
        let u = uv.x * w as f32;
        let v = uv.y * h as f32;
        match self.mag_filter {
            Filter::Nearest => cmp(floor_i32(u), floor_i32(v)),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (i0, j0) = (floor_i32(u), floor_i32(v));
                let (a, b) = (fract(u), fract(v));
                let top = cmp(i0, j0) * (1.0 - a) + cmp(i0 + 1, j0) * a;
                let bottom = cmp(i0, j0 + 1) * (1.0 - a) + cmp(i0 + 1, j0 + 1) * a;
                top * (1.0 - b) + bottom * b
            }
        }
    }
}

/// `floor` to i32, saturating (NaN maps to 0). Written out because `f32::floor` is a libm
/// call on baseline x86-64.
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i - 1
    } else {
        i
    }
}

/// The fractional part `x - floor(x)`.
#[inline(always)]
fn fract(x: f32) -> f32 {
    x - floor_i32(x) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resources::format::ColorFormat;
    use crate::resources::texture::Texture;

    fn ramp() -> Texture {
        // 4x1 texels with red = 0, 1/3, 2/3, 1 (R32F, exact).
        let vals = [0.0f32, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        let data = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        Texture::new(4, 1, ColorFormat::R32Float, data).unwrap()
    }

    #[test]
    fn wrap_table() {
        let size = 4;
        let expect_repeat = [1, 2, 3, 0, 1, 2, 3, 0, 1];
        let expect_mirror = [2, 3, 3, 2, 1, 0, 0, 1, 2];
        for (k, i) in (-7..=1).enumerate() {
            assert_eq!(
                Wrap::Repeat.texel(i, size),
                Some(expect_repeat[k]),
                "repeat {i}"
            );
        }
        for (k, i) in (-6..=2).enumerate() {
            assert_eq!(
                Wrap::MirroredRepeat.texel(i, size),
                Some(expect_mirror[k]),
                "mirror {i}"
            );
        }
        assert_eq!(Wrap::ClampToEdge.texel(-3, size), Some(0));
        assert_eq!(Wrap::ClampToEdge.texel(9, size), Some(3));
        assert_eq!(Wrap::ClampToBorder.texel(4, size), None);
        assert_eq!(Wrap::MirrorClampToEdge.texel(-2, size), Some(1));
        assert_eq!(Wrap::MirrorClampToEdge.texel(-9, size), Some(3));
    }

    #[test]
    fn bilinear_is_lerp_between_texel_centres() {
        let t = ramp();
        let s = Sampler {
            wrap_u: Wrap::ClampToEdge,
            ..Sampler::default()
        };
        // u at the centre of texel 1 and halfway between texel 1 and 2.
        let c1 = s.sample_level(&t, Vec2::new(1.5 / 4.0, 0.5), 0.0).x;
        let mid = s.sample_level(&t, Vec2::new(2.0 / 4.0, 0.5), 0.0).x;
        assert!((c1 - 1.0 / 3.0).abs() < 1e-6);
        assert!((mid - 0.5).abs() < 1e-6);
    }

    #[test]
    fn lod_from_derivatives() {
        let s = Sampler::TRILINEAR;
        // One texel per pixel: λ = 0; four texels per pixel along y: λ = 2.
        assert_eq!(s.lod((64, 64), Vec2::new(1.0 / 64.0, 0.0), Vec2::ZERO), 0.0);
        let l = s.lod(
            (64, 64),
            Vec2::new(1.0 / 64.0, 0.0),
            Vec2::new(0.0, 4.0 / 64.0),
        );
        assert!((l - 2.0).abs() < 1e-6);
    }
}
