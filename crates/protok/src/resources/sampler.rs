//! Samplers: filtering, wrapping and level-of-detail selection.
//!
//! Stage: called by shader programs (fragment, vertex). The rules are those of OpenGL 4.5
//! §8.14-8.17 and Vulkan's "Texel Filtering": LOD `λ = log2(ρ) + bias` with
//! `ρ = max(|∂(u,v)/∂x|, |∂(u,v)/∂y|)` in texels, clamped to [min_lod, max_lod]; nearest picks
//! the texel containing the sample point; linear is two lerps (along u, then v) of the 2x2
//! texels around it; trilinear lerps the two neighbouring levels by the fraction of λ.
use crate::pipeline::CompareFunction;
use crate::resources::lanes;
use crate::resources::texture::TexelSource;
use glam::{Vec2, Vec3, Vec4};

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
    /// Every wrap mode, in declaration order.
    ///
    /// ```
    /// assert_eq!(protok::Wrap::ALL.len(), 5);
    /// ```
    pub const ALL: [Wrap; 5] = [
        Wrap::Repeat,
        Wrap::MirroredRepeat,
        Wrap::ClampToEdge,
        Wrap::ClampToBorder,
        Wrap::MirrorClampToEdge,
    ];

    /// Maps integer texel coordinate `i` of a level of `size` texels; `None` = border.
    #[inline(always)]
    pub fn texel(self, i: i32, size: u32) -> Option<u32> {
        // Inside the level every mode is the identity (the common case, no division).
        if (i as u32) < size {
            return Some(i as u32);
        }
        let n = size as i32;
        match self {
            Wrap::Repeat if size.is_power_of_two() => Some((i & (n - 1)) as u32),
            Wrap::Repeat => Some(i.rem_euclid(n) as u32),
            Wrap::MirroredRepeat => {
                let t = if size.is_power_of_two() {
                    i & (2 * n - 1)
                } else {
                    i.rem_euclid(2 * n)
                };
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

    /// The tap columns (or rows) `i0` and `i0 + 1` of four bilinear footprints through
    /// [`texel`](Self::texel), lane by lane: `None` when a tap of some lane reads the border.
    /// The common cases (every tap inside, power-of-two repeat, clamp to edge) run without a
    /// branch per lane.
    #[inline(always)]
    fn taps4(self, i0: [i32; 4], size: u32) -> Option<[[u32; 4]; 2]> {
        // In u32 lanes (`lanes`): `i as u32`, and `i + 1` wrapping, of each lane.
        let u0 = lanes::bits(i0);
        let u1 = lanes::add_n(u0, 1);
        if lanes::all_below([u0], size - 1) {
            return Some([u0, u1]);
        }
        let n = size as i32;
        match self {
            // `i & (n - 1)` has the same bits in i32 and u32.
            Wrap::Repeat if size.is_power_of_two() => {
                Some([lanes::and_n(u0, size - 1), lanes::and_n(u1, size - 1)])
            }
            Wrap::ClampToEdge => Some([lanes::clamp_i32(u0, n - 1), lanes::clamp_i32(u1, n - 1)]),
            _ => {
                let i1 = crate::map4(i0, |i| i.wrapping_add(1));
                let mut taps = [[0u32; 4]; 2];
                for (c, col) in [i0, i1].iter().zip(&mut taps) {
                    for (&i, t) in c.iter().zip(col.iter_mut()) {
                        *t = self.texel(i, size)?;
                    }
                }
                Some(taps)
            }
        }
    }
}

/// How λ's log2 is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LodLog2 {
    /// `log2` itself (the GL/Vulkan formula).
    #[default]
    Exact,
    /// Opt-in approximation: `log2(x) ≈ e + (m - 1)` for `x = m * 2^e`, `m` in [1, 2):
    /// exact at powers of two, linear in between (at most 0.086 above `log2`, 0.043 in
    /// λ since λ = log2(ρ²)/2). What llvmpipe computes for implicit-derivative sampling
    /// (`lp_build_fast_log2` in `lp_build_lod_selector`), for matching its images.
    PiecewiseLinear,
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
    /// Wrap along w (3D textures).
    pub wrap_w: Wrap,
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
    /// Largest anisotropy ratio (1 = isotropic; up to 16).
    pub max_anisotropy: f32,
    /// How the fragment stage's implicit LOD is computed.
    pub lod_rule: LodRule,
    /// Evaluation of log2 in λ (exact unless opted out).
    pub lod_log2: LodLog2,
}

/// The rule for the level of detail of implicit-LOD sampling (both rules of the mission).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LodRule {
    /// From the derivatives of (u, v) along screen x and y: `ρ = max(|∂uv/∂x|, |∂uv/∂y|)`
    /// in texels (OpenGL 4.5 eq. 8.7, Vulkan's default).
    #[default]
    Derivatives,
    /// From the longest side of the pixel footprint on the texture: the quadrilateral of the
    /// quad's four sample points, all four sides measured (equal to `Derivatives` for an
    /// affine mapping, larger where the perspective changes within the quad).
    Footprint,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            min_filter: Filter::Linear,
            mag_filter: Filter::Linear,
            mip_filter: MipFilter::None,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            wrap_w: Wrap::Repeat,
            border: Vec4::ZERO,
            lod_bias: 0.0,
            min_lod: 0.0,
            max_lod: 1000.0,
            compare: None,
            max_anisotropy: 1.0,
            lod_rule: LodRule::Derivatives,
            lod_log2: LodLog2::Exact,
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
        wrap_w: Wrap::Repeat,
        border: Vec4::ZERO,
        lod_bias: 0.0,
        min_lod: 0.0,
        max_lod: 1000.0,
        compare: None,
        max_anisotropy: 1.0,
        lod_rule: LodRule::Derivatives,
        lod_log2: LodLog2::Exact,
    };

    /// Nearest filtering, no mipmaps, repeat.
    pub const NEAREST: Sampler = Sampler {
        min_filter: Filter::Nearest,
        mag_filter: Filter::Nearest,
        mip_filter: MipFilter::None,
        ..Sampler::TRILINEAR
    };

    /// Bilinear filtering, no mipmaps, repeat.
    pub const BILINEAR: Sampler = Sampler {
        mip_filter: MipFilter::None,
        ..Sampler::TRILINEAR
    };

    /// λ for the derivatives of (u, v) along screen x and y, in a level-0 texture of
    /// `size` texels (bias and clamps applied).
    #[inline(always)]
    pub fn lod(&self, size: (u32, u32), ddx: Vec2, ddy: Vec2) -> f32 {
        self.lod_of_rho2(rho2(size, ddx, ddy))
    }

    /// λ as sampling uses it: [`lod`](Self::lod), except that where λ is known to be at
    /// most 0 without its log2, it is 0. That is where ρ² ≤ 1 (so log2(ρ²) ≤ 0, in either
    /// [`LodLog2`] rule) and neither the bias nor the minimum LOD is positive. λ ≤ 0 selects
    /// magnification of level 0 whatever its value, so the texels and weights are those of
    /// the exact λ; a texture seen at about its own size or larger skips the log2 call.
    /// Every sampling path with (u, v) derivatives (2D, array, cube) takes λ from here.
    #[inline(always)]
    pub(crate) fn lod_to_sample(&self, size: (u32, u32), ddx: Vec2, ddy: Vec2) -> f32 {
        let rho2 = rho2(size, ddx, ddy);
        if rho2 <= 1.0 && self.lod_bias <= 0.0 && self.min_lod <= 0.0 {
            0.0
        } else {
            self.lod_of_rho2(rho2)
        }
    }

    /// λ for ρ² (the squared longest derivative in texels): bias and clamps applied.
    #[inline(always)]
    fn lod_of_rho2(&self, rho2: f32) -> f32 {
        // log2(sqrt(x)) = 0.5 log2(x)
        let log2 = match self.lod_log2 {
            LodLog2::PiecewiseLinear if rho2.is_normal() => {
                let bits = rho2.to_bits();
                let e = ((bits >> 23) & 0xff) as i32 - 128; // floor(log2(x)) - 1
                let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000); // in [1, 2)
                e as f32 + m
            }
            _ => rho2.log2(),
        };
        let lambda = 0.5 * log2 + self.lod_bias;
        lambda.clamp(self.min_lod, self.max_lod)
    }

    /// λ from the longest side of the footprint quadrilateral whose sides (in texture
    /// coordinates) are `sides` ([`LodRule::Footprint`]).
    #[inline]
    pub fn lod_footprint(&self, size: (u32, u32), sides: [Vec2; 4]) -> f32 {
        let s = Vec2::new(size.0 as f32, size.1 as f32);
        let rho2 = sides
            .iter()
            .map(|d| (*d * s).length_squared())
            .fold(0.0f32, f32::max);
        (0.5 * rho2.log2() + self.lod_bias).clamp(self.min_lod, self.max_lod)
    }

    /// Samples with explicit derivatives (`textureGrad`; what `texture()` does in a fragment
    /// shader with the quad's derivatives). With `max_anisotropy > 1` the footprint's long
    /// axis is covered by up to that many probes at the LOD of its short axis
    /// (EXT_texture_filter_anisotropic: N = min(ceil(Pmax / Pmin), max), λ = log2(Pmax / N)).
    // Inlined into the fragment stage (the common, isotropic path); the anisotropic probes
    // are a call of their own.
    #[inline(always)]
    pub fn sample_grad(&self, tex: &impl TexelSource, uv: Vec2, ddx: Vec2, ddy: Vec2) -> Vec4 {
        if self.max_anisotropy > 1.0 {
            if let Some(c) = self.sample_anisotropic(tex, uv, ddx, ddy) {
                return c;
            }
        }
        let lambda = self.lod_to_sample(tex.level_size(0), ddx, ddy);
        self.sample_level(tex, uv, lambda)
    }

    /// The anisotropic probes of [`sample_grad`](Self::sample_grad), `None` where the
    /// footprint needs one probe only.
    #[inline(never)]
    fn sample_anisotropic(
        &self,
        tex: &impl TexelSource,
        uv: Vec2,
        ddx: Vec2,
        ddy: Vec2,
    ) -> Option<Vec4> {
        let size = tex.level_size(0);
        let s = Vec2::new(size.0 as f32, size.1 as f32);
        let (px, py) = ((ddx * s).length(), (ddy * s).length());
        let (pmax, pmin, axis) = if px >= py {
            (px, py, ddx)
        } else {
            (py, px, ddy)
        };
        if pmax > pmin && pmax.is_finite() {
            // A degenerate footprint (pmin = 0) has an infinite ratio: the most probes.
            let ratio = if pmin > 0.0 {
                pmax / pmin
            } else {
                f32::INFINITY
            };
            let n = ratio.min(self.max_anisotropy.min(16.0));
            let n = n as u32 + (n.fract() > 0.0) as u32; // ceil
            if n > 1 {
                let lambda =
                    ((pmax / n as f32).log2() + self.lod_bias).clamp(self.min_lod, self.max_lod);
                let mut acc = Vec4::ZERO;
                for i in 0..n {
                    let t = (i as f32 + 0.5) / n as f32 - 0.5;
                    acc += self.sample_level(tex, uv + axis * t, lambda);
                }
                return Some(acc / n as f32);
            }
        }
        None
    }

    /// Samples layer `layer` (rounded to the nearest, clamped) of a 2D array.
    #[inline]
    pub fn sample_array_grad(
        &self,
        tex: &impl TexelSource,
        uv: Vec2,
        layer: f32,
        ddx: Vec2,
        ddy: Vec2,
    ) -> Vec4 {
        let n = tex.layers(0) as i32;
        let l = floor_i32(layer + 0.5).clamp(0, n - 1) as u32;
        let lambda = self.lod_to_sample(tex.level_size(0), ddx, ddy);
        self.with_levels(lambda, tex, |level, f| self.filter_2d(tex, level, uv, l, f))
    }

    /// Samples a 3D texture: linear filtering blends the two nearest slices too (8 texels),
    /// and the mip chain halves the depth as well.
    #[inline]
    pub fn sample_3d_grad(&self, tex: &impl TexelSource, uvw: Vec3, ddx: Vec3, ddy: Vec3) -> Vec4 {
        let (w, h) = tex.level_size(0);
        let s = Vec3::new(w as f32, h as f32, tex.layers(0) as f32);
        let rho2 = (ddx * s).length_squared().max((ddy * s).length_squared());
        let lambda = (0.5 * rho2.log2() + self.lod_bias).clamp(self.min_lod, self.max_lod);
        self.with_levels(lambda, tex, |level, f| self.filter_3d(tex, level, uvw, f))
    }

    /// Samples a cube map in direction `dir` (need not be normalised); `ddx`/`ddy` are the
    /// direction's screen derivatives. The face is chosen by [`cube_face`]; bilinear taps that
    /// fall off the face's edge read the adjacent face (seamless filtering).
    #[inline]
    pub fn sample_cube_grad(
        &self,
        tex: &impl TexelSource,
        dir: Vec3,
        ddx: Vec3,
        ddy: Vec3,
    ) -> Vec4 {
        let (face, uv) = cube_face(dir);
        let (w, h) = tex.level_size(0);
        let du = cube_face_uv(face, dir + ddx) - uv;
        let dv = cube_face_uv(face, dir + ddy) - uv;
        let lambda = self.lod_to_sample((w, h), du, dv);
        self.with_levels(lambda, tex, |level, f| {
            self.filter_cube(tex, level, face, uv, f)
        })
    }

    /// Projective sampling (`textureProj`): `(s, t) / q`.
    #[inline]
    pub fn sample_proj_level(&self, tex: &impl TexelSource, stq: Vec3, lambda: f32) -> Vec4 {
        self.sample_level(tex, Vec2::new(stq.x, stq.y) / stq.z, lambda)
    }

    /// Runs `filter(level, min-or-mag filter)` for the level(s) λ selects and blends them.
    #[inline(always)]
    fn with_levels(
        &self,
        lambda: f32,
        tex: &impl TexelSource,
        filter: impl Fn(u32, Filter) -> Vec4,
    ) -> Vec4 {
        let (level, f, next) = self.pick_levels(lambda, tex);
        let a = filter(level, f);
        match next {
            Some((d, t)) => a + (filter(d, f) - a) * t,
            None => a,
        }
    }

    /// The level and filter λ selects, and for linear mipmapping between two levels the
    /// second level and its weight.
    #[inline(always)]
    fn pick_levels(
        &self,
        lambda: f32,
        tex: &impl TexelSource,
    ) -> (u32, Filter, Option<(u32, f32)>) {
        let lambda = if lambda.is_nan() { 0.0 } else { lambda };
        if lambda <= 0.0 {
            return (0, self.mag_filter, None);
        }
        let q = tex.levels() - 1;
        match self.mip_filter {
            MipFilter::None => (0, self.min_filter, None),
            MipFilter::Nearest => {
                let d = if lambda <= 0.5 {
                    0
                } else {
                    let x = lambda + 0.5;
                    let c = x as u32 + (fract(x) > 0.0) as u32;
                    (c - 1).min(q)
                };
                (d, self.min_filter, None)
            }
            MipFilter::Linear => {
                if lambda >= q as f32 {
                    return (q, self.min_filter, None);
                }
                let d1 = lambda as u32;
                (d1, self.min_filter, Some((d1 + 1, lambda - d1 as f32)))
            }
        }
    }

    /// Samples at an explicit λ (`textureLod`): λ <= 0 magnifies, otherwise the mip filter
    /// picks level `ceil(λ + 1/2) - 1` (nearest) or blends levels `floor(λ)` and
    /// `floor(λ) + 1` by `fract(λ)` (linear).
    #[inline(always)]
    pub fn sample_level(&self, tex: &impl TexelSource, uv: Vec2, lambda: f32) -> Vec4 {
        // Not through `with_levels`: two direct calls, so both levels' filtering is inlined.
        let (level, f, next) = self.pick_levels(lambda, tex);
        let a = self.filter_2d(tex, level, uv, 0, f);
        match next {
            Some((d, t)) => a + (self.filter_2d(tex, d, uv, 0, f) - a) * t,
            None => a,
        }
    }

    /// [`sample_level`](Self::sample_level) at four points with one λ (a quad's coarse λ):
    /// the level(s) are picked once, and each point is filtered as `sample_level` filters it,
    /// so the colours are the same bit for bit.
    ///
    /// ```
    /// # use protok::*; use protok::glam::Vec2;
    /// let texels = (0..8 * 8 * 4).map(|i| (i * 29 % 253) as u8).collect();
    /// let mut tex = Texture::new(8, 8, ColorFormat::Rgba8Unorm, texels).unwrap();
    /// tex.generate_mipmaps();
    /// // Inside the texture and past its edges (the wrap mode's taps).
    /// let at = [-0.2, 0.35, 0.6, 1.3].map(|u| Vec2::new(u, 1.0 - u * 0.7));
    /// for lambda in [-1.0, 0.0, 0.4, 1.5, 2.0, 9.0] {
    ///     let quad = Sampler::TRILINEAR.sample_level_quad(&tex, at, lambda);
    ///     for l in 0..4 {
    ///         assert_eq!(quad[l], Sampler::TRILINEAR.sample_level(&tex, at[l], lambda));
    ///     }
    /// }
    /// ```
    #[inline(always)]
    pub fn sample_level_quad(
        &self,
        tex: &impl TexelSource,
        at: [Vec2; 4],
        lambda: f32,
    ) -> [Vec4; 4] {
        let (level, f, next) = self.pick_levels(lambda, tex);
        // The coordinates by component, once for both levels: with the points array passed
        // down, its 32-byte copy waited on the two 16-byte stores that built it (a failed
        // store forward, 3% of phong_tex's samples).
        let uv = (
            [at[0].x, at[1].x, at[2].x, at[3].x],
            [at[0].y, at[1].y, at[2].y, at[3].y],
        );
        // Loops, not `array::map` closures, so that the filtering inlines into the caller.
        // The four colours stay one array of sixteen channels (lane l's at 4l..4l + 4) until
        // the end: each step is then the same operation on every channel, which vectorises.
        let mut out = self.filter_quad(tex, level, uv, f);
        if let Some((d, t)) = next {
            let second = self.filter_quad(tex, d, uv, f);
            for (a, s) in out.iter_mut().zip(second) {
                *a = *a + (s - *a) * t;
            }
        }
        let lane = |l: usize| Vec4::from_slice(&out[4 * l..4 * l + 4]);
        [lane(0), lane(1), lane(2), lane(3)]
    }

    /// Nearest or bilinear filtering within level `level`, layer 0.
    #[inline]
    pub fn filter_level(&self, tex: &impl TexelSource, level: u32, uv: Vec2, f: Filter) -> Vec4 {
        self.filter_2d(tex, level, uv, 0, f)
    }

    /// Nearest: the texel containing the sample point. Linear: two lerps along u (rows j0
    /// and j0 + 1), then one along v, of the 2x2 texels around it.
    #[inline(always)]
    fn filter_2d(
        &self,
        tex: &impl TexelSource,
        level: u32,
        uv: Vec2,
        layer: u32,
        f: Filter,
    ) -> Vec4 {
        let (w, h) = tex.level_size(level);
        let u = uv.x * w as f32;
        let v = uv.y * h as f32;
        match f {
            Filter::Nearest => self.texel(tex, level, floor_i32(u), floor_i32(v), layer, (w, h)),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (i0, j0) = (floor_i32(u), floor_i32(v));
                let (a, b) = (fract(u), fract(v));
                bilinear_mix(self.bilinear_taps(tex, level, i0, j0, layer), a, b)
            }
        }
    }

    /// The 2x2 texels from (i0, j0) to (i0 + 1, j0 + 1) of a level: one footprint fetch
    /// where every tap is a texel, the border colour for taps outside.
    #[inline(always)]
    fn bilinear_taps(
        &self,
        tex: &impl TexelSource,
        level: u32,
        i0: i32,
        j0: i32,
        layer: u32,
    ) -> [Vec4; 4] {
        let (w, h) = tex.level_size(level);
        // Wrapping: i32::MAX (a huge coordinate) steps to i32::MIN, outside as it should be.
        let (i1, j1) = (i0.wrapping_add(1), j0.wrapping_add(1));
        match (
            self.wrap_u.texel(i0, w),
            self.wrap_u.texel(i1, w),
            self.wrap_v.texel(j0, h),
            self.wrap_v.texel(j1, h),
        ) {
            (Some(x0), Some(x1), Some(y0), Some(y1)) => {
                tex.fetch_footprint(level, [x0, x1], [y0, y1], layer)
            }
            // Some tap reads the border.
            _ => [
                self.texel(tex, level, i0, j0, layer, (w, h)),
                self.texel(tex, level, i1, j0, layer, (w, h)),
                self.texel(tex, level, i0, j1, layer, (w, h)),
                self.texel(tex, level, i1, j1, layer, (w, h)),
            ],
        }
    }

    /// [`filter_2d`](Self::filter_2d) of layer 0 at four points, lane l's colour in
    /// channels 4l..4l + 4: for bilinear filtering the coordinate arithmetic (scale,
    /// half-texel offset, floor, fraction) runs lane-wise over the four points, where it
    /// vectorises, then each point's taps are fetched and mixed (RGBA8 taps decoded and
    /// mixed sixteen channels at a time). The same operations per point as `filter_2d`.
    #[inline(always)]
    fn filter_quad(
        &self,
        tex: &impl TexelSource,
        level: u32,
        (us, vs): ([f32; 4], [f32; 4]),
        f: Filter,
    ) -> [f32; 16] {
        let mut out = [Vec4::ZERO; 4];
        if f != Filter::Linear {
            for (l, o) in out.iter_mut().enumerate() {
                *o = self.filter_2d(tex, level, Vec2::new(us[l], vs[l]), 0, f);
            }
            return channels(out);
        }
        let (w, h) = tex.level_size(level);
        let (wf, hf) = (w as f32, h as f32);
        let (i0, a) = floor_fract4(crate::map4(us, |u| u * wf - 0.5));
        let (j0, b) = floor_fract4(crate::map4(vs, |v| v * hf - 0.5));
        match (self.wrap_u.taps4(i0, w), self.wrap_v.taps4(j0, h)) {
            (Some(xs), Some(ys)) => {
                if let Some(taps) = tex.fetch_footprints_rgba8(level, xs, ys) {
                    return bilinear_mix_rgba8_quad(taps, a, b);
                }
                let taps = tex.fetch_footprints(level, xs, ys);
                for (l, o) in out.iter_mut().enumerate() {
                    *o = bilinear_mix(taps[l], a[l], b[l]);
                }
            }
            // Some tap reads the border.
            _ => {
                for (l, o) in out.iter_mut().enumerate() {
                    *o = bilinear_mix(self.bilinear_taps(tex, level, i0[l], j0[l], 0), a[l], b[l]);
                }
            }
        }
        channels(out)
    }

    /// 3D filtering within one level: nearest slice, or the lerp of the two nearest slices.
    #[inline(always)]
    fn filter_3d(&self, tex: &impl TexelSource, level: u32, uvw: Vec3, f: Filter) -> Vec4 {
        let d = tex.layers(level);
        let z = uvw.z * d as f32;
        let uv = Vec2::new(uvw.x, uvw.y);
        let slice = |k: i32| self.wrap_w.texel(k, d);
        match f {
            Filter::Nearest => match slice(floor_i32(z)) {
                Some(k) => self.filter_2d(tex, level, uv, k, f),
                None => self.border,
            },
            Filter::Linear => {
                let z = z - 0.5;
                let k0 = floor_i32(z);
                let c = fract(z);
                let s0 = slice(k0).map_or(self.border, |k| self.filter_2d(tex, level, uv, k, f));
                let s1 =
                    slice(k0 + 1).map_or(self.border, |k| self.filter_2d(tex, level, uv, k, f));
                s0 + (s1 - s0) * c
            }
        }
    }

    /// Cube filtering within one level, reading across face edges.
    #[inline(always)]
    fn filter_cube(
        &self,
        tex: &impl TexelSource,
        level: u32,
        face: u32,
        uv: Vec2,
        f: Filter,
    ) -> Vec4 {
        let (w, h) = tex.level_size(level);
        let texel = |i: i32, j: i32| -> Vec4 {
            if i >= 0 && j >= 0 && (i as u32) < w && (j as u32) < h {
                return tex.fetch_layer(level, i as u32, j as u32, face);
            }
            // Off the face: the texel centre's direction, looked up on its own face.
            let s = (i as f32 + 0.5) / w as f32 * 2.0 - 1.0;
            let t = (j as f32 + 0.5) / h as f32 * 2.0 - 1.0;
            let (f2, uv2) = cube_face(cube_direction(face, s, t));
            let x = floor_i32(uv2.x * w as f32).clamp(0, w as i32 - 1) as u32;
            let y = floor_i32(uv2.y * h as f32).clamp(0, h as i32 - 1) as u32;
            tex.fetch_layer(level, x, y, f2)
        };
        let u = uv.x * w as f32;
        let v = uv.y * h as f32;
        match f {
            Filter::Nearest => texel(
                floor_i32(u).clamp(0, w as i32 - 1),
                floor_i32(v).clamp(0, h as i32 - 1),
            ),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (i0, j0) = (floor_i32(u), floor_i32(v));
                let (a, b) = (fract(u), fract(v));
                let top = texel(i0, j0) + (texel(i0 + 1, j0) - texel(i0, j0)) * a;
                let bottom = texel(i0, j0 + 1) + (texel(i0 + 1, j0 + 1) - texel(i0, j0 + 1)) * a;
                top + (bottom - top) * b
            }
        }
    }

    /// The texel (i, j) of a layer of a level of size `(w, h)` through the wrap modes: the
    /// border colour where they leave the level.
    #[inline(always)]
    fn texel(
        &self,
        tex: &impl TexelSource,
        level: u32,
        i: i32,
        j: i32,
        layer: u32,
        (w, h): (u32, u32),
    ) -> Vec4 {
        match (self.wrap_u.texel(i, w), self.wrap_v.texel(j, h)) {
            (Some(x), Some(y)) => tex.fetch_layer(level, x, y, layer),
            _ => self.border,
        }
    }

    /// Depth-compare sampling (`texture(sampler2DShadow, ...)`): the fraction of texels for
    /// which `z_ref OP stored` holds, weighted bilinearly with `Filter::Linear` (the hardware
    /// 2x2 PCF) or from the single nearest texel. Level 0 only. Without a compare function the
    /// comparison is `LessEqual`.
    #[inline(always)]
    pub fn sample_compare(&self, tex: &impl TexelSource, uv: Vec2, z_ref: f32) -> f32 {
        let op = self.compare.unwrap_or(CompareFunction::LessEqual);
        let (w, h) = tex.level_size(0);
        let z = z_ref.clamp(0.0, 1.0);
        let pass = |d: f32| if op.test(z, d) { 1.0 } else { 0.0 };
        let u = uv.x * w as f32;
        let v = uv.y * h as f32;
        match self.mag_filter {
            Filter::Nearest => pass(self.texel(tex, 0, floor_i32(u), floor_i32(v), 0, (w, h)).x),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (i0, j0) = (floor_i32(u), floor_i32(v));
                let (a, b) = (fract(u), fract(v));
                // The 2x2 stored depths (one footprint fetch where every tap is a texel).
                let d = crate::map4(self.bilinear_taps(tex, 0, i0, j0, 0), |t| t.x);
                pcf1(op, d, z, a, b)
            }
        }
    }

    /// [`sample_compare`](Self::sample_compare) at four points (a quad's lanes), each
    /// compared with its own reference: the coordinate arithmetic and the wrap of the
    /// footprints run lane-wise, then each lane weighs its four compare results as
    /// `sample_compare` does, so the results are the same bit for bit.
    ///
    /// ```
    /// # use protok::*; use protok::glam::Vec2;
    /// let mut map = DepthStencilTarget::new(16, 16, DepthFormat::D32Float).unwrap();
    /// map.clear_depth(0.5);
    /// let s = Sampler { compare: Some(CompareFunction::LessEqual), ..Sampler::default() };
    /// let at = [0.1, 0.5, 0.93, 1.2].map(|u| Vec2::new(u, 0.4));
    /// let z = [0.2, 0.5, 0.7, 0.4];
    /// let quad = s.sample_compare_quad(&map, at, z);
    /// assert_eq!(quad, [1.0, 1.0, 0.0, 1.0]);
    /// for l in 0..4 {
    ///     assert_eq!(quad[l], s.sample_compare(&map, at[l], z[l]));
    /// }
    /// ```
    #[inline(always)]
    pub fn sample_compare_quad(
        &self,
        tex: &impl TexelSource,
        uv: [Vec2; 4],
        z_ref: [f32; 4],
    ) -> [f32; 4] {
        if self.mag_filter != Filter::Linear {
            return [0, 1, 2, 3].map(|l| self.sample_compare(tex, uv[l], z_ref[l]));
        }
        let op = self.compare.unwrap_or(CompareFunction::LessEqual);
        let (w, h) = tex.level_size(0);
        let (wf, hf) = (w as f32, h as f32);
        let (i0, a) = floor_fract4(crate::map4(uv, |p| p.x * wf - 0.5));
        let (j0, b) = floor_fract4(crate::map4(uv, |p| p.y * hf - 0.5));
        // The stored values by tap (`d[k][l]`: tap k of lane l).
        let d = match (self.wrap_u.taps4(i0, w), self.wrap_v.taps4(j0, h)) {
            (Some(xs), Some(ys)) => tex.fetch_footprints_red(0, xs, ys),
            // Some tap reads the border.
            _ => {
                let t = [0, 1, 2, 3].map(|l| self.bilinear_taps(tex, 0, i0[l], j0[l], 0));
                let tap = |k: usize| [t[0][k].x, t[1][k].x, t[2][k].x, t[3][k].x];
                [tap(0), tap(1), tap(2), tap(3)]
            }
        };
        let z = crate::map4(z_ref, |z| z.clamp(0.0, 1.0));
        pcf4(op, d, z, a, b)
    }
}

/// The 2x2 compare weighting of four lanes, as [`Sampler::sample_compare`] weighs one: each
/// tap passes (1) or fails (0) `z OP d`, and the results are weighed by the lane's fractions
/// `a`, `b` (`d[k][l]` is tap k of lane l). SSE2 runs the four lanes side by side, with the
/// same IEEE operations in the same order and the comparisons' NaN rules of `PartialOrd`.
#[inline(always)]
fn pcf4(op: CompareFunction, d: [[f32; 4]; 4], z: [f32; 4], a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above); `[f32; 4]` and `__m128` have the same size and
    // every bit pattern is valid for both.
    unsafe {
        use std::arch::x86_64::*;
        let v = |x: [f32; 4]| std::mem::transmute::<[f32; 4], __m128>(x);
        let (z, a, b) = (v(z), v(a), v(b));
        let one = _mm_set1_ps(1.0);
        let pass = |d: [f32; 4]| {
            let d = v(d);
            let m = match op {
                CompareFunction::Never => _mm_setzero_ps(),
                CompareFunction::Less => _mm_cmplt_ps(z, d),
                CompareFunction::Equal => _mm_cmpeq_ps(z, d),
                CompareFunction::LessEqual => _mm_cmple_ps(z, d),
                CompareFunction::Greater => _mm_cmpgt_ps(z, d),
                // Unordered compares are not equal, as `!=` says.
                CompareFunction::NotEqual => _mm_cmpneq_ps(z, d),
                CompareFunction::GreaterEqual => _mm_cmpge_ps(z, d),
                CompareFunction::Always => _mm_cmpeq_ps(one, one),
            };
            _mm_and_ps(m, one)
        };
        let (na, nb) = (_mm_sub_ps(one, a), _mm_sub_ps(one, b));
        let top = _mm_add_ps(_mm_mul_ps(pass(d[0]), na), _mm_mul_ps(pass(d[1]), a));
        let bottom = _mm_add_ps(_mm_mul_ps(pass(d[2]), na), _mm_mul_ps(pass(d[3]), a));
        let out = _mm_add_ps(_mm_mul_ps(top, nb), _mm_mul_ps(bottom, b));
        std::mem::transmute::<__m128, [f32; 4]>(out)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        let mut out = [0.0; 4];
        for (l, o) in out.iter_mut().enumerate() {
            *o = pcf1(op, [d[0][l], d[1][l], d[2][l], d[3][l]], z[l], a[l], b[l]);
        }
        out
    }
}

/// The 2x2 compare weighting of one lane: each tap `d[k]` (in
/// [`TexelSource::fetch_footprint`]'s order) passes (1) or fails (0) `z OP d[k]`, and the
/// results are weighed bilinearly by the fractions `a` (along u) and `b` (along v).
#[inline(always)]
fn pcf1(op: CompareFunction, d: [f32; 4], z: f32, a: f32, b: f32) -> f32 {
    let pass = |k: usize| if op.test(z, d[k]) { 1.0 } else { 0.0 };
    let top = pass(0) * (1.0 - a) + pass(1) * a;
    let bottom = pass(2) * (1.0 - a) + pass(3) * a;
    top * (1.0 - b) + bottom * b
}

/// The cube face and its (u, v) in [0, 1] for a direction, by the seed's rule: the
/// component largest in magnitude and its sign choose the face (+X, -X, +Y, -Y, +Z, -Z = 0..5);
/// the other two, divided by it, give u and v as in OpenGL's and Vulkan's table. Ties go to
/// x before y before z.
///
/// ```
/// use protok::{cube_face, glam::{Vec2, Vec3}};
/// assert_eq!(cube_face(Vec3::new(0.0, 0.0, -2.0)), (5, Vec2::new(0.5, 0.5)));
/// assert_eq!(cube_face(Vec3::new(1.0, 1.0, 0.0)).0, 0); // tie: x wins
/// ```
#[inline]
pub fn cube_face(dir: Vec3) -> (u32, Vec2) {
    let a = dir.abs();
    let face = if a.x >= a.y && a.x >= a.z {
        if dir.x >= 0.0 {
            0
        } else {
            1
        }
    } else if a.y >= a.z {
        if dir.y >= 0.0 {
            2
        } else {
            3
        }
    } else if dir.z >= 0.0 {
        4
    } else {
        5
    };
    (face, cube_face_uv(face, dir))
}

/// (u, v) of a direction projected on a given face (it may fall outside [0, 1]).
#[inline]
pub fn cube_face_uv(face: u32, d: Vec3) -> Vec2 {
    // (sc, tc, ma) per face: OpenGL 4.5 table 8.19.
    let (sc, tc, ma) = match face {
        0 => (-d.z, -d.y, d.x),
        1 => (d.z, -d.y, -d.x),
        2 => (d.x, d.z, d.y),
        3 => (d.x, -d.z, -d.y),
        4 => (d.x, -d.y, d.z),
        _ => (-d.x, -d.y, -d.z),
    };
    let m = ma.abs().max(f32::MIN_POSITIVE);
    Vec2::new(0.5 * (sc / m + 1.0), 0.5 * (tc / m + 1.0))
}

/// The direction through face coordinates (s, t) in [-1, 1] of a face (inverse of the table).
#[inline]
pub fn cube_direction(face: u32, s: f32, t: f32) -> Vec3 {
    match face {
        0 => Vec3::new(1.0, -t, -s),
        1 => Vec3::new(-1.0, -t, s),
        2 => Vec3::new(s, 1.0, t),
        3 => Vec3::new(s, -1.0, -t),
        4 => Vec3::new(s, -t, 1.0),
        _ => Vec3::new(-s, -t, -1.0),
    }
}

/// ρ² of the derivatives of (u, v) along screen x and y in a level-0 texture of `size`
/// texels: the larger squared length, in texels.
#[inline(always)]
fn rho2(size: (u32, u32), ddx: Vec2, ddy: Vec2) -> f32 {
    let s = Vec2::new(size.0 as f32, size.1 as f32);
    (ddx * s).length_squared().max((ddy * s).length_squared())
}

/// Two lerps along u (rows j0 and j0 + 1) by `a`, then one along v by `b`, of the taps
/// (i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1).
#[inline(always)]
fn bilinear_mix([t00, t10, t01, t11]: [Vec4; 4], a: f32, b: f32) -> Vec4 {
    let top = t00 + (t10 - t00) * a;
    let bottom = t01 + (t11 - t01) * a;
    top + (bottom - top) * b
}

/// Four colours as one array of sixteen channels, colour l at 4l..4l + 4.
#[inline(always)]
fn channels(c: [Vec4; 4]) -> [f32; 16] {
    let mut out = [0.0; 16];
    for (o, c) in out.chunks_exact_mut(4).zip(c) {
        o.copy_from_slice(&c.to_array());
    }
    out
}

/// [`bilinear_mix`] of four footprints of RGBA8 texels (from
/// [`TexelSource::fetch_footprints_rgba8`]: `taps[k]` holds tap k of footprints 0..4, four
/// bytes each) with footprint l's fractions `a[l]`, `b[l]`: footprint l's colour in channels
/// 4l..4l + 4. Each channel is decoded (`byte / 255`, as a fetch decodes it) and mixed by the
/// same operations in the same order as `bilinear_mix`, so the colours are the same bits;
/// written over the sixteen channels of a tap at once, the steps compile to vector
/// operations on all four footprints (two 256-bit operations a step with AVX2) instead of
/// one 128-bit operation per footprint, and the decode to a byte widening per eight channels.
///
/// ```
/// # use protok::*; use protok::glam::Vec2;
/// // Trilinear sampling of an RGBA8 texture, four points at once, is each point's own.
/// let texels = (0..16 * 16 * 4).map(|i| (i * 37 % 251) as u8).collect();
/// let mut tex = Texture::new(16, 16, ColorFormat::Rgba8Unorm, texels).unwrap();
/// tex.generate_mipmaps();
/// let at = [0.13, 0.4, 0.77, 0.52].map(|u| Vec2::new(u, 0.9 - u));
/// let quad = Sampler::TRILINEAR.sample_level_quad(&tex, at, 1.3);
/// for l in 0..4 {
///     assert_eq!(quad[l], Sampler::TRILINEAR.sample_level(&tex, at[l], 1.3));
/// }
/// ```
#[inline(always)]
fn bilinear_mix_rgba8_quad(taps: [[u8; 16]; 4], a: [f32; 4], b: [f32; 4]) -> [f32; 16] {
    let decode = |k: usize| {
        let mut t = [0.0f32; 16];
        for (t, &byte) in t.iter_mut().zip(&taps[k]) {
            *t = byte as f32 * (1.0 / 255.0);
        }
        t
    };
    let (t00, t10, t01, t11) = (decode(0), decode(1), decode(2), decode(3));
    let mut out = [0.0f32; 16];
    for i in 0..16 {
        let (a, b) = (a[i / 4], b[i / 4]);
        let top = t00[i] + (t10[i] - t00[i]) * a;
        let bottom = t01[i] + (t11[i] - t01[i]) * a;
        out[i] = top + (bottom - top) * b;
    }
    out
}

/// `floor` to i32: the conversion saturates (NaN maps to 0), and the step down below
/// `i32::MIN` wraps, so no input panics. Written out because `f32::floor` is a libm call on
/// baseline x86-64.
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i.wrapping_sub(1)
    } else {
        i
    }
}

/// [`floor_i32`] and [`fract`] of four values, lane by lane, bit for bit: SSE2 (part of
/// x86-64's baseline) where it is available, where the scalar conversion's saturation costs
/// two compares and two moves a lane.
#[inline(always)]
fn floor_fract4(x: [f32; 4]) -> ([i32; 4], [f32; 4]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above); `__m128i` and `[i32; 4]`, and `__m128` and
    // `[f32; 4]`, have the same size, and every bit pattern is valid for each.
    unsafe {
        use std::arch::x86_64::*;
        let v = _mm_setr_ps(x[0], x[1], x[2], x[3]);
        // The truncation gives 0x8000_0000 for NaN and outside i32's range; `as i32` gives
        // 0 for NaN and i32::MAX from 2^31 up (0x8000_0000 ^ !0), as here.
        let t = _mm_cvttps_epi32(v);
        let big = _mm_castps_si128(_mm_cmpge_ps(v, _mm_set1_ps(2_147_483_648.0)));
        let nan = _mm_castps_si128(_mm_cmpunord_ps(v, v));
        let t = _mm_andnot_si128(nan, _mm_xor_si128(t, big));
        // One down (wrapping) where the truncation lies above x.
        let above = _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), v));
        let i = _mm_add_epi32(t, above);
        let f = _mm_sub_ps(v, _mm_cvtepi32_ps(i));
        (
            std::mem::transmute::<__m128i, [i32; 4]>(i),
            std::mem::transmute::<__m128, [f32; 4]>(f),
        )
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        let i = x.map(floor_i32);
        (i, [0, 1, 2, 3].map(|l| x[l] - i[l] as f32))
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

    /// Values where the floor's saturation, NaN rule and step below zero matter.
    const AWKWARD: [f32; 16] = [
        0.0,
        -0.0,
        0.5,
        -0.5,
        -1.0,
        3.999_999_8,
        -7.25,
        1e9,
        -1e9,
        2_147_483_648.0,
        -2_147_483_648.0,
        3e9,
        -3e9,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
    ];

    #[test]
    fn lane_wise_floor_is_the_scalar_floor() {
        for x in AWKWARD.chunks_exact(4) {
            let x: [f32; 4] = x.try_into().unwrap();
            let (i, f) = floor_fract4(x);
            for l in 0..4 {
                assert_eq!(i[l], floor_i32(x[l]), "floor of {}", x[l]);
                assert_eq!(f[l].to_bits(), fract(x[l]).to_bits(), "fract of {}", x[l]);
            }
        }
        assert_eq!(floor_i32(-0.5), -1);
        assert_eq!(floor_i32(f32::NAN), 0);
        assert_eq!(floor_i32(3e9), i32::MAX);
    }

    #[test]
    fn lane_wise_taps_are_the_wrapped_texels() {
        let i0s = [
            [0, 1, 2, 3],
            [0, 2, 4, 6],
            [-1, 0, 3, 6],
            [-9, 13, 7, 8],
            [i32::MAX, i32::MIN, -1, 5],
        ];
        for mode in Wrap::ALL {
            for size in [1, 2, 5, 8] {
                for i0 in i0s {
                    let expect: Option<Vec<_>> = [0, 1]
                        .iter()
                        .flat_map(|&k| i0.map(|i| mode.texel(i.wrapping_add(k), size)))
                        .collect();
                    let got = mode.taps4(i0, size).map(|t| t.concat());
                    assert_eq!(got, expect, "{mode:?} size {size} at {i0:?}");
                }
            }
        }
    }

    /// The quad paths (lane-wise coordinates and wraps) give what the one-point paths give,
    /// bit for bit, for every wrap mode, a non-power-of-two texture and points inside,
    /// across the edges, far outside and NaN.
    #[test]
    fn quad_sampling_is_point_sampling_for_every_wrap() {
        let texels = (0..6 * 5 * 4).map(|i| (i * 41 % 253) as u8).collect();
        let tex = Texture::new(6, 5, ColorFormat::Rgba8Unorm, texels).unwrap();
        let depths = (0..6 * 5).map(|i| (i * 7 % 11) as f32 / 10.0);
        let bytes = depths.flat_map(|d: f32| d.to_le_bytes()).collect();
        let depth_tex = Texture::new(6, 5, ColorFormat::R32Float, bytes).unwrap();
        let quads = [
            [(0.1, 0.2), (0.3, 0.25), (0.5, 0.6), (0.7, 0.8)],
            [(-0.05, 0.02), (0.97, 0.99), (1.01, -0.01), (0.5, 1.0)],
            [(-3.3, 7.1), (12.6, -0.4), (2.5, 2.5), (-1e10, 1e10)],
            [(f32::NAN, 0.5), (0.5, f32::NAN), (0.4, 0.4), (0.6, 0.6)],
        ];
        for (wrap_u, wrap_v) in Wrap::ALL.iter().flat_map(|&u| Wrap::ALL.map(|v| (u, v))) {
            for filter in [Filter::Nearest, Filter::Linear] {
                let s = Sampler {
                    wrap_u,
                    wrap_v,
                    mag_filter: filter,
                    min_filter: filter,
                    border: Vec4::new(0.25, 0.5, 0.75, 1.0),
                    ..Sampler::default()
                };
                for q in quads {
                    let at = q.map(|(u, v)| Vec2::new(u, v));
                    let quad = s.sample_level_quad(&tex, at, 0.0);
                    let z = [0.05, 0.35, 0.6, 0.95];
                    let cmp = s.sample_compare_quad(&depth_tex, at, z);
                    for l in 0..4 {
                        let one = s.sample_level(&tex, at[l], 0.0);
                        let why = format!("{wrap_u:?}/{wrap_v:?} {filter:?} at {:?}", at[l]);
                        assert_eq!(
                            quad[l].to_array().map(f32::to_bits),
                            one.to_array().map(f32::to_bits),
                            "{why}"
                        );
                        let one = s.sample_compare(&depth_tex, at[l], z[l]);
                        assert_eq!(cmp[l].to_bits(), one.to_bits(), "compare {why}");
                    }
                }
            }
        }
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

    /// `lod_to_sample` may return 0 in place of λ only where λ ≤ 0, so sampling picks the
    /// same levels, filter and weights as with the exact λ: checked over derivatives around
    /// ρ = 1 (both sides, and exactly 1) and with a NaN component, for biases and minimum
    /// LODs of either sign and both log2 rules, with `sample_grad` compared bit for bit.
    #[test]
    fn lod_to_sample_selects_what_the_exact_lod_selects() {
        let texels = (0..16 * 16 * 4).map(|i| (i * 37 % 251) as u8).collect();
        let mut tex = Texture::new(16, 16, ColorFormat::Rgba8Unorm, texels).unwrap();
        tex.generate_mipmaps();
        let mut s = 0x2545_f491u32;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32
        };
        let mut shortcut = 0;
        for k in 0..20_000 {
            // ρ from 0 to 2 texels a pixel (every tenth case exactly 1 along x).
            let r = if k % 10 == 0 { 1.0 } else { 2.0 * rnd() };
            let ddx = Vec2::new(r / 16.0, 0.0);
            let ddy = if k % 7 == 0 {
                Vec2::new(f32::NAN, 0.0)
            } else {
                Vec2::new(0.0, rnd() * r / 16.0)
            };
            let sampler = Sampler {
                lod_bias: [0.0, -0.5, 0.25][k % 3],
                min_lod: [0.0, -1.0, 0.5, -1000.0][k % 4],
                lod_log2: [LodLog2::Exact, LodLog2::PiecewiseLinear][k % 2],
                ..Sampler::TRILINEAR
            };
            let exact = sampler.lod((16, 16), ddx, ddy);
            let fast = sampler.lod_to_sample((16, 16), ddx, ddy);
            if fast.to_bits() != exact.to_bits() {
                shortcut += 1;
                assert!(fast == 0.0 && exact <= 0.0, "λ {exact} taken for {fast}");
            }
            assert_eq!(
                sampler.pick_levels(fast, &tex),
                sampler.pick_levels(exact, &tex)
            );
            let uv = Vec2::new(rnd(), rnd());
            let a = sampler.sample_grad(&tex, uv, ddx, ddy);
            let b = sampler.sample_level(&tex, uv, exact);
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
        // The shortcut was taken, and not everywhere.
        assert!(shortcut > 1000 && shortcut < 19_000, "{shortcut}");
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
