//! Texturing: wrap modes, nearest/bilinear/trilinear filtering, level of detail (both rules,
//! directly and through draws), cube maps and seamless filtering, 3D textures and arrays, mip
//! generation, sRGB decoding before filtering, anisotropic filtering, comparison sampling,
//! robust texel fetches, projective sampling and loading image files.
//!
//! Every expectation is computed here from the rule's definition (in f64 where it matters),
//! not by calling the sampler's own helpers.
// Pipeline and sampler state is built the way the crate documents it: a default, then field
// by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::{device, px_vert, Pass, Rng, Vert};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;
use std::path::{Path, PathBuf};

const ALL_WRAPS: [Wrap; 5] = Wrap::ALL;

// ---------------------------------------------------------------------------------------
// Reference model (f64), written from the OpenGL 4.5 / Vulkan definitions.
// ---------------------------------------------------------------------------------------

type C4 = [f64; 4];

fn c4(v: Vec4) -> C4 {
    [v.x as f64, v.y as f64, v.z as f64, v.w as f64]
}

fn lerp4(a: C4, b: C4, t: f64) -> C4 {
    std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
}

fn assert_close(got: Vec4, want: C4, tol: f64, what: &str) {
    let g = c4(got);
    for k in 0..4 {
        assert!(
            (g[k] - want[k]).abs() <= tol,
            "{what}: channel {k}: got {got}, want {want:?}"
        );
    }
}

/// `mirror(a)` of OpenGL 4.5 eq. 8.10.
fn mirror(a: i64) -> i64 {
    if a >= 0 {
        a
    } else {
        -(1 + a)
    }
}

/// Integer texel coordinate `i` of a level of `n` texels after wrapping (OpenGL 4.5 table
/// 8.20); `None` selects the border colour.
fn ref_wrap(wrap: Wrap, i: i64, n: i64) -> Option<i64> {
    match wrap {
        Wrap::Repeat => Some(((i % n) + n) % n),
        Wrap::MirroredRepeat => Some((n - 1) - mirror((i.rem_euclid(2 * n)) - n)),
        Wrap::ClampToEdge => Some(i.max(0).min(n - 1)),
        Wrap::ClampToBorder => (i >= 0 && i < n).then_some(i),
        Wrap::MirrorClampToEdge => Some(mirror(i).min(n - 1)),
    }
}

/// The texel that nearest filtering picks, from the continuous coordinate `u` in [0, 1]
/// units (a different route from [`ref_wrap`]: the coordinate is folded first).
fn ref_nearest_index(wrap: Wrap, u: f64, n: i64) -> Option<i64> {
    let nf = n as f64;
    let idx = |t: f64| ((t * nf).floor() as i64).clamp(0, n - 1);
    match wrap {
        Wrap::Repeat => Some(idx(u - u.floor())),
        Wrap::MirroredRepeat => {
            let t = u.rem_euclid(2.0);
            Some(idx(if t >= 1.0 { 2.0 - t } else { t }))
        }
        Wrap::ClampToEdge => Some(idx(u.clamp(0.0, 1.0))),
        Wrap::ClampToBorder => (0.0..1.0).contains(&u).then(|| idx(u)),
        Wrap::MirrorClampToEdge => Some(idx(u.abs().min(1.0))),
    }
}

/// Distance of `x` to the nearest integer.
fn dist_to_int(x: f64) -> f64 {
    (x - x.round()).abs()
}

/// One reference image: `w` x `h` texels of exact f64 colours, row 0 at v = 0.
#[derive(Clone, Debug)]
struct RefImage {
    w: i64,
    h: i64,
    px: Vec<C4>,
}

impl RefImage {
    fn random(w: i64, h: i64, rng: &mut Rng) -> RefImage {
        let px = (0..w * h)
            .map(|_| std::array::from_fn(|_| rng.f32() as f64))
            .collect();
        RefImage { w, h, px }
    }

    fn constant(w: i64, h: i64, c: C4) -> RefImage {
        RefImage {
            w,
            h,
            px: vec![c; (w * h) as usize],
        }
    }

    fn at(&self, x: i64, y: i64) -> C4 {
        self.px[(y * self.w + x) as usize]
    }

    fn texel(&self, s: &Sampler, i: i64, j: i64) -> C4 {
        match (ref_wrap(s.wrap_u, i, self.w), ref_wrap(s.wrap_v, j, self.h)) {
            (Some(x), Some(y)) => self.at(x, y),
            _ => c4(s.border),
        }
    }

    fn nearest(&self, s: &Sampler, u: f64, v: f64) -> C4 {
        match (
            ref_nearest_index(s.wrap_u, u, self.w),
            ref_nearest_index(s.wrap_v, v, self.h),
        ) {
            (Some(x), Some(y)) => self.at(x, y),
            _ => c4(s.border),
        }
    }

    /// Two lerps along u (rows j0 and j0 + 1), then one along v.
    fn bilinear(&self, s: &Sampler, u: f64, v: f64) -> C4 {
        let x = u * self.w as f64 - 0.5;
        let y = v * self.h as f64 - 0.5;
        let (i0, j0) = (x.floor() as i64, y.floor() as i64);
        let (a, b) = (x - x.floor(), y - y.floor());
        let top = lerp4(self.texel(s, i0, j0), self.texel(s, i0 + 1, j0), a);
        let bottom = lerp4(self.texel(s, i0, j0 + 1), self.texel(s, i0 + 1, j0 + 1), a);
        lerp4(top, bottom, b)
    }

    fn filter(&self, s: &Sampler, f: Filter, u: f64, v: f64) -> C4 {
        match f {
            Filter::Nearest => self.nearest(s, u, v),
            Filter::Linear => self.bilinear(s, u, v),
        }
    }

    fn bytes(&self) -> Vec<u8> {
        self.px
            .iter()
            .flat_map(|c| c.map(|v| v as f32))
            .flat_map(f32::to_le_bytes)
            .collect()
    }

    fn mip_level(&self) -> MipLevel {
        MipLevel::new(self.w as u32, self.h as u32, self.bytes())
    }
}

/// Rgba32Float texture holding exactly the reference levels.
fn texture_of(levels: &[RefImage]) -> Texture {
    Texture::from_levels(
        ColorFormat::Rgba32Float,
        levels.iter().map(RefImage::mip_level).collect(),
    )
    .unwrap()
}

/// Random levels of a full chain of a `w` x `h` texture.
fn random_chain(w: i64, h: i64, rng: &mut Rng) -> Vec<RefImage> {
    let n = 64 - (w.max(h) as u64).leading_zeros() as i64;
    (0..n)
        .map(|i| RefImage::random((w >> i).max(1), (h >> i).max(1), rng))
        .collect()
}

/// Sampling at an explicit λ by the rules: λ <= 0 magnifies (level 0); the nearest mip
/// filter picks level ceil(λ + 1/2) - 1, the linear one lerps levels floor(λ) and
/// floor(λ) + 1 by fract(λ); levels past the last clamp to it.
fn ref_sample_level(levels: &[RefImage], s: &Sampler, u: f64, v: f64, lambda: f64) -> C4 {
    let q = levels.len() as i64 - 1;
    if lambda <= 0.0 {
        return levels[0].filter(s, s.mag_filter, u, v);
    }
    let f = s.min_filter;
    match s.mip_filter {
        MipFilter::None => levels[0].filter(s, f, u, v),
        MipFilter::Nearest => {
            let d = ((lambda + 0.5).ceil() as i64 - 1).clamp(0, q);
            levels[d as usize].filter(s, f, u, v)
        }
        MipFilter::Linear => {
            let d1 = lambda.floor() as i64;
            if d1 >= q {
                return levels[q as usize].filter(s, f, u, v);
            }
            let a = levels[d1 as usize].filter(s, f, u, v);
            let b = levels[d1 as usize + 1].filter(s, f, u, v);
            lerp4(a, b, lambda - lambda.floor())
        }
    }
}

/// The sRGB EOTF (IEC 61966-2-1), in f64.
fn srgb_eotf(s: f64) -> f64 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

// ---------------------------------------------------------------------------------------
// Drawing helpers.
// ---------------------------------------------------------------------------------------

/// A fragment shader from a closure over the fragment (varyings: one `Vec4`).
struct Shade<F>(F);

impl<F: Fn(&Fragment<Vec4>) -> Vec4 + Sync> FragmentShader for Shade<F> {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some((self.0)(f))
    }
}

const UNWRITTEN: f32 = -1000.0;

/// Renders `verts` (clip space) into a fresh `w` x `h` Rgba32Float target.
fn render<F: Fn(&Fragment<Vec4>) -> Vec4 + Sync>(
    w: u32,
    h: u32,
    verts: &[Vert],
    shade: F,
) -> ColorTarget {
    let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba32Float).unwrap();
    ct.clear(Vec4::splat(UNWRITTEN));
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Shade(shade),
            &Draw::new(verts),
        )
        .unwrap();
    ct
}

/// A quad covering the whole `w` x `h` target whose attribute at pixel position (x, y)
/// (pixel units, y down) is `attr(x, y)`; with an affine `attr` every pixel centre gets
/// exactly `attr(x + 0.5, y + 0.5)`.
fn screen_quad(w: u32, h: u32, attr: impl Fn(f32, f32) -> Vec4) -> Vec<Vert> {
    let (fw, fh) = (w as f32, h as f32);
    let v = |x: f32, y: f32| px_vert(x, y, 0.5, w, h, attr(x, y));
    vec![
        v(0.0, 0.0),
        v(0.0, fh),
        v(fw, fh),
        v(0.0, 0.0),
        v(fw, fh),
        v(fw, 0.0),
    ]
}

fn uv_of(v: &Vec4) -> Vec2 {
    Vec2::new(v.x, v.y)
}

// ---------------------------------------------------------------------------------------
// Nearest and wrap modes.
// ---------------------------------------------------------------------------------------

/// Texture whose texel (x, y) holds (x, y, x + 10 y, 1).
fn index_image(w: i64, h: i64) -> RefImage {
    let px = (0..h)
        .flat_map(|y| (0..w).map(move |x| [x as f64, y as f64, (x + 10 * y) as f64, 1.0]))
        .collect();
    RefImage { w, h, px }
}

#[test]
fn wrap_modes_match_the_hand_written_table() {
    // 4 texels; integer texel coordinates -6..=9.
    let table: [(Wrap, [i64; 16]); 4] = [
        (
            Wrap::Repeat,
            [2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1],
        ),
        (
            Wrap::MirroredRepeat,
            [2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1],
        ),
        (
            Wrap::ClampToEdge,
            [0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3, 3],
        ),
        (
            Wrap::MirrorClampToEdge,
            [3, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3, 3],
        ),
    ];
    let img = index_image(4, 1);
    let tex = texture_of(std::slice::from_ref(&img));
    for (wrap, want) in table {
        let s = Sampler {
            wrap_u: wrap,
            ..Sampler::NEAREST
        };
        for (k, i) in (-6i64..=9).enumerate() {
            assert_eq!(
                wrap.texel(i as i32, 4),
                Some(want[k] as u32),
                "{wrap:?} {i}"
            );
            assert_eq!(
                ref_wrap(wrap, i, 4),
                Some(want[k]),
                "reference {wrap:?} {i}"
            );
            // Sampling at the texel centre picks the same texel.
            let u = (i as f32 + 0.5) / 4.0;
            let got = s.sample_level(&tex, Vec2::new(u, 0.5), 0.0);
            assert_eq!(got.x, want[k] as f32, "{wrap:?} sample at texel {i}");
        }
    }
    // Clamp to border: outside the texels reads the border colour.
    let border = Vec4::new(-1.0, -2.0, -3.0, -4.0);
    let s = Sampler {
        wrap_u: Wrap::ClampToBorder,
        border,
        ..Sampler::NEAREST
    };
    for i in -6i32..=9 {
        let want = (0..4).contains(&i).then_some(i as u32);
        assert_eq!(Wrap::ClampToBorder.texel(i, 4), want, "border {i}");
        let got = s.sample_level(&tex, Vec2::new((i as f32 + 0.5) / 4.0, 0.5), 0.0);
        let want_c = want.map_or(border, |x| Vec4::new(x as f32, 0.0, x as f32, 1.0));
        assert_eq!(got, want_c, "border sample at texel {i}");
    }
}

#[test]
fn nearest_picks_the_texel_containing_the_point_for_every_wrap_mode() {
    // Odd, non-square: mirrored modes have no symmetric shortcut.
    let img = index_image(5, 3);
    let tex = texture_of(std::slice::from_ref(&img));
    let border = Vec4::new(-1.0, -2.0, -3.0, -4.0);
    let mut rng = Rng::new(11);
    for wu in ALL_WRAPS {
        for wv in ALL_WRAPS {
            let s = Sampler {
                wrap_u: wu,
                wrap_v: wv,
                border,
                ..Sampler::NEAREST
            };
            let mut checked = 0;
            while checked < 400 {
                let uv = Vec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
                let (u, v) = (uv.x as f64, uv.y as f64);
                // Skip points within 1/1000 texel of a texel boundary.
                if dist_to_int(u * 5.0) < 1e-3 || dist_to_int(v * 3.0) < 1e-3 {
                    continue;
                }
                checked += 1;
                let want = img.nearest(&s, u, v);
                for lambda in [0.0, -2.0, 3.0] {
                    let got = s.sample_level(&tex, uv, lambda);
                    assert_close(got, want, 0.0, &format!("{wu:?}/{wv:?} at {uv} λ={lambda}"));
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bilinear and trilinear.
// ---------------------------------------------------------------------------------------

#[test]
fn bilinear_is_two_lerps_of_the_2x2_texels_for_every_wrap_mode() {
    let mut rng = Rng::new(12);
    let img = RefImage::random(5, 4, &mut rng);
    let tex = texture_of(std::slice::from_ref(&img));
    let border = Vec4::new(0.25, -0.5, 2.0, 0.75);
    for wu in ALL_WRAPS {
        for wv in ALL_WRAPS {
            let s = Sampler {
                wrap_u: wu,
                wrap_v: wv,
                border,
                ..Sampler::BILINEAR
            };
            for _ in 0..300 {
                let uv = Vec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
                let want = img.bilinear(&s, uv.x as f64, uv.y as f64);
                let got = s.sample_level(&tex, uv, 0.0);
                assert_close(got, want, 2e-5, &format!("{wu:?}/{wv:?} at {uv}"));
            }
        }
    }
}

#[test]
fn bilinear_on_a_single_channel_float_texture() {
    let mut rng = Rng::new(13);
    let vals: Vec<f32> = (0..6 * 3).map(|_| rng.range(-4.0, 4.0)).collect();
    let data = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
    let tex = Texture::new(6, 3, ColorFormat::R32Float, data).unwrap();
    let img = RefImage {
        w: 6,
        h: 3,
        px: vals.iter().map(|&v| [v as f64, 0.0, 0.0, 1.0]).collect(),
    };
    for wrap in ALL_WRAPS {
        let s = Sampler {
            wrap_u: wrap,
            wrap_v: wrap,
            // R32Float reads (r, 0, 0, 1); a border of the same shape keeps it comparable.
            border: Vec4::new(3.0, 0.0, 0.0, 1.0),
            ..Sampler::BILINEAR
        };
        for _ in 0..300 {
            let uv = Vec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
            let want = img.bilinear(&s, uv.x as f64, uv.y as f64);
            let got = s.sample_level(&tex, uv, 0.0);
            assert_close(got, want, 1e-4, &format!("{wrap:?} at {uv}"));
        }
    }
}

#[test]
fn trilinear_lerps_the_bilinear_results_of_the_two_levels() {
    let mut rng = Rng::new(14);
    let levels = random_chain(16, 8, &mut rng);
    assert_eq!(levels.len(), 5);
    let tex = texture_of(&levels);
    for mip in [MipFilter::Linear, MipFilter::Nearest, MipFilter::None] {
        for wrap in ALL_WRAPS {
            // Magnification nearest, minification linear: λ <= 0 must use the mag filter.
            let s = Sampler {
                mag_filter: Filter::Nearest,
                min_filter: Filter::Linear,
                mip_filter: mip,
                wrap_u: wrap,
                wrap_v: wrap,
                border: Vec4::new(2.0, -1.0, 0.5, 0.0),
                ..Sampler::default()
            };
            let mut checked = 0;
            while checked < 400 {
                let uv = Vec2::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
                let lambda = rng.range(-1.5, 6.5);
                let l = lambda as f64;
                // Stay off the decision boundaries: λ = 0, the half-integers of the nearest
                // mip filter, and (for nearest magnification) texel edges.
                if l.abs() < 1e-4
                    || (mip == MipFilter::Nearest && dist_to_int(l + 0.5) < 1e-4)
                    || (l <= 0.0
                        && (dist_to_int(uv.x as f64 * 16.0) < 1e-3
                            || dist_to_int(uv.y as f64 * 8.0) < 1e-3))
                {
                    continue;
                }
                checked += 1;
                let want = ref_sample_level(&levels, &s, uv.x as f64, uv.y as f64, l);
                let got = s.sample_level(&tex, uv, lambda);
                assert_close(
                    got,
                    want,
                    2e-5,
                    &format!("{mip:?} {wrap:?} at {uv} λ={lambda}"),
                );
            }
        }
    }
}

#[test]
fn mip_filter_nearest_picks_level_ceil_lambda_plus_half_minus_one() {
    // Level i constant i: the sampled value is the level index.
    let levels: Vec<RefImage> = (0..6)
        .map(|i| RefImage::constant(32 >> i, 32 >> i, [i as f64, 0.0, 0.0, 1.0]))
        .collect();
    let tex = texture_of(&levels);
    let s = Sampler {
        mip_filter: MipFilter::Nearest,
        ..Sampler::default()
    };
    let cases = [
        (0.3, 0.0),
        (0.5, 0.0),
        (0.51, 1.0),
        (1.0, 1.0),
        (1.49, 1.0),
        (1.5, 1.0),
        (1.500_01, 2.0),
        (2.2, 2.0),
        (4.6, 5.0),
        (9.0, 5.0),
    ];
    for (lambda, level) in cases {
        let want = ((lambda as f64 + 0.5).ceil() - 1.0).min(5.0);
        assert_eq!(want, level, "table entry λ={lambda}");
        let got = s.sample_level(&tex, Vec2::new(0.3, 0.7), lambda);
        assert_eq!(got.x as f64, level, "λ={lambda}");
    }
    // And linear: fract(λ) between the two levels.
    let s = Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    };
    for lambda in [0.25f32, 1.0, 1.75, 3.5, 4.99, 5.0, 7.0] {
        let want = (lambda as f64).min(5.0);
        let got = s.sample_level(&tex, Vec2::new(0.3, 0.7), lambda).x as f64;
        assert!((got - want).abs() < 1e-5, "λ={lambda}: {got} vs {want}");
    }
}

#[test]
fn lod_clamps_bias_and_magnification_through_sample_grad() {
    let mut rng = Rng::new(15);
    let levels = random_chain(16, 16, &mut rng);
    let tex = texture_of(&levels);
    let base = Sampler {
        mag_filter: Filter::Nearest,
        min_filter: Filter::Linear,
        mip_filter: MipFilter::Linear,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        ..Sampler::default()
    };
    // (ρ in texels per pixel, bias, min_lod, max_lod)
    let cases = [
        (4.0f64, 0.0f32, 0.0f32, 1000.0f32),
        (5.3, 0.0, 0.0, 1000.0),
        (5.3, 1.25, 0.0, 1000.0),
        (5.3, -1.0, 0.0, 1000.0),
        (5.3, 0.0, 3.0, 1000.0),
        (5.3, 0.0, 0.0, 1.5),
        (5.3, 2.0, 0.0, 2.5),
        (0.5, 0.0, 0.0, 1000.0),   // magnified: mag filter
        (0.5, 2.5, 0.0, 1000.0),   // the bias makes it minified
        (0.5, 0.0, 1.75, 1000.0),  // min_lod makes it minified
        (100.0, 0.0, 0.0, 1000.0), // past the last level
        (3.0, -5.0, -2.0, 1000.0), // negative λ after bias, clamped to -2: magnified
    ];
    for (rho, bias, min_lod, max_lod) in cases {
        let s = Sampler {
            lod_bias: bias,
            min_lod,
            max_lod,
            ..base
        };
        let expect_lambda = (rho.log2() + bias as f64).clamp(min_lod as f64, max_lod as f64);
        for rotate in [false, true] {
            // ρ along x (or rotated 30°), half of it along y.
            let (c, sn) = if rotate {
                (30f64.to_radians().cos(), 30f64.to_radians().sin())
            } else {
                (1.0, 0.0)
            };
            let ddx = Vec2::new((rho * c / 16.0) as f32, (rho * sn / 16.0) as f32);
            let ddy = Vec2::new(
                (-0.5 * rho * sn / 16.0) as f32,
                (0.5 * rho * c / 16.0) as f32,
            );
            let lambda = s.lod((16, 16), ddx, ddy) as f64;
            assert!(
                (lambda - expect_lambda).abs() < 1e-5,
                "ρ={rho} bias={bias} [{min_lod}, {max_lod}]: λ {lambda} vs {expect_lambda}"
            );
            for _ in 0..50 {
                let uv = Vec2::new(rng.range(-1.0, 2.0), rng.range(-1.0, 2.0));
                if expect_lambda <= 0.0
                    && (dist_to_int(uv.x as f64 * 16.0) < 1e-3
                        || dist_to_int(uv.y as f64 * 16.0) < 1e-3)
                {
                    continue;
                }
                let want = ref_sample_level(&levels, &s, uv.x as f64, uv.y as f64, expect_lambda);
                let got = s.sample_grad(&tex, uv, ddx, ddy);
                assert_close(
                    got,
                    want,
                    5e-5,
                    &format!("ρ={rho} bias={bias} [{min_lod}, {max_lod}] at {uv}"),
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Level of detail.
// ---------------------------------------------------------------------------------------

#[test]
fn lod_by_both_rules_for_known_derivatives() {
    let s = Sampler::TRILINEAR;
    let mut rng = Rng::new(16);
    for size in [(64u32, 64u32), (256, 32), (8, 128)] {
        let sz = (size.0 as f64, size.1 as f64);
        let len = |d: Vec2| ((d.x as f64 * sz.0).powi(2) + (d.y as f64 * sz.1).powi(2)).sqrt();
        for _ in 0..200 {
            let ddx = Vec2::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            let ddy = Vec2::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            let want = len(ddx).max(len(ddy)).log2();
            let got = s.lod(size, ddx, ddy) as f64;
            assert!(
                (got - want).abs() < 1e-4,
                "{size:?} {ddx} {ddy}: {got} vs {want}"
            );
            let sides: [Vec2; 4] =
                std::array::from_fn(|_| Vec2::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)));
            let want = sides.iter().map(|&d| len(d)).fold(0.0, f64::max).log2();
            let got = s.lod_footprint(size, sides) as f64;
            assert!(
                (got - want).abs() < 1e-4,
                "{size:?} {sides:?}: {got} vs {want}"
            );
        }
    }
    // Exact cases: one texel per pixel is λ 0, 4 texels along y is λ 2, 3 texels along x
    // and 4 along y (a 3-4-5 triangle) is log2(5).
    let t = 1.0 / 64.0;
    assert_eq!(s.lod((64, 64), Vec2::new(t, 0.0), Vec2::new(0.0, t)), 0.0);
    assert!((s.lod((64, 64), Vec2::new(t, 0.0), Vec2::new(0.0, 4.0 * t)) - 2.0).abs() < 1e-6);
    let l = s.lod((64, 64), Vec2::new(3.0 * t, 4.0 * t), Vec2::ZERO) as f64;
    assert!((l - 5f64.log2()).abs() < 1e-6, "{l}");
    // On a non-square texture each axis is scaled by its own size: 1/256 of u in a 256x32
    // texture is one texel, 1/32 of v too.
    let l = s.lod(
        (256, 32),
        Vec2::new(1.0 / 256.0, 0.0),
        Vec2::new(0.0, 2.0 / 32.0),
    );
    assert!((l - 1.0).abs() < 1e-6, "{l}");
    // The footprint rule takes the longest of the four sides, whichever it is.
    for k in 0..4 {
        let mut sides = [Vec2::new(t, 0.0); 4];
        sides[k] = Vec2::new(0.0, 8.0 * t);
        let l = s.lod_footprint((64, 64), sides);
        assert!((l - 3.0).abs() < 1e-6, "side {k}: {l}");
    }
    // Bias and clamps apply to both.
    let b = Sampler {
        lod_bias: 0.5,
        max_lod: 2.25,
        ..s
    };
    assert!((b.lod((64, 64), Vec2::new(2.0 * t, 0.0), Vec2::ZERO) - 1.5).abs() < 1e-6);
    assert_eq!(b.lod((64, 64), Vec2::new(64.0 * t, 0.0), Vec2::ZERO), 2.25);
    assert!((b.lod_footprint((64, 64), [Vec2::new(2.0 * t, 0.0); 4]) - 1.5).abs() < 1e-6);
    let m = Sampler { min_lod: 1.0, ..s };
    assert_eq!(m.lod((64, 64), Vec2::ZERO, Vec2::ZERO), 1.0);
    assert_eq!(m.lod_footprint((64, 64), [Vec2::ZERO; 4]), 1.0);
}

/// 256x256 R32Float whose level i is the constant i/10 (9 levels): with the linear mip
/// filter a sample reads λ/10 directly.
fn lod_probe_texture() -> Texture {
    let levels = (0..9)
        .map(|i| {
            let n = 256u32 >> i;
            let v = (i as f32 / 10.0).to_le_bytes();
            MipLevel::new(n, n, v.repeat((n * n) as usize))
        })
        .collect();
    Texture::from_levels(ColorFormat::R32Float, levels).unwrap()
}

/// Renders a 32x32 screen-aligned quad with uv = M (x, y) / 256 + offset (M in texels per
/// pixel), sampling `tex` with `sampler`; returns the red channel per pixel.
fn render_lod(tex: &Texture, sampler: Sampler, m: [[f32; 2]; 2]) -> Vec<f32> {
    let verts = screen_quad(32, 32, |x, y| {
        Vec4::new(
            (m[0][0] * x + m[0][1] * y) / 256.0 + 0.1,
            (m[1][0] * x + m[1][1] * y) / 256.0 + 0.3,
            0.0,
            0.0,
        )
    });
    let ct = render(32, 32, &verts, |f| f.texture(&sampler, tex, uv_of));
    ct.read_linear().iter().map(|c| c.x).collect()
}

#[test]
fn draw_lod_is_log2_of_texels_per_pixel_for_both_rules() {
    let tex = lod_probe_texture();
    for rule in [LodRule::Derivatives, LodRule::Footprint] {
        for k in [1.0f32, 2.0, 3.0, 4.0, 8.0, 2.5, 16.0, 0.5] {
            for (name, m) in [
                ("aligned", [[k, 0.0], [0.0, k]]),
                // Rotated by 30 degrees: still k texels per pixel along both axes.
                (
                    "rotated",
                    [[k * 0.866_025_4, -k * 0.5], [k * 0.5, k * 0.866_025_4]],
                ),
                // Anisotropic: k along x, k/2 along y: the longer axis decides.
                ("aniso", [[k, 0.0], [0.0, k / 2.0]]),
                ("aniso-y", [[k / 4.0, 0.0], [0.0, k]]),
            ] {
                let want_lambda = (k as f64).log2().max(0.0);
                let linear = Sampler {
                    mip_filter: MipFilter::Linear,
                    lod_rule: rule,
                    ..Sampler::default()
                };
                let got = render_lod(&tex, linear, m);
                for (i, &g) in got.iter().enumerate() {
                    assert!(
                        (g as f64 - want_lambda / 10.0).abs() < 2e-5,
                        "{rule:?} {name} k={k} pixel {i}: read {g}, want λ = {want_lambda}"
                    );
                }
                let nearest = Sampler {
                    mip_filter: MipFilter::Nearest,
                    ..linear
                };
                let l = (k as f64).log2();
                let level = if l <= 0.5 {
                    0.0
                } else {
                    (l + 0.5).ceil() - 1.0
                };
                let got = render_lod(&tex, nearest, m);
                for (i, &g) in got.iter().enumerate() {
                    assert!(
                        (g as f64 - level / 10.0).abs() < 1e-6,
                        "{rule:?} {name} k={k} pixel {i}: read {g}, want level {level}"
                    );
                }
            }
        }
    }
}

#[test]
fn lod_bias_and_clamps_apply_in_draws() {
    let tex = lod_probe_texture();
    let k = 4.0; // λ = 2
    let m = [[k, 0.0], [0.0, k]];
    for rule in [LodRule::Derivatives, LodRule::Footprint] {
        for (bias, min_lod, max_lod, want) in [
            (1.5f32, 0.0f32, 1000.0f32, 3.5f64),
            (-1.25, 0.0, 1000.0, 0.75),
            (0.0, 2.75, 1000.0, 2.75),
            (0.0, 0.0, 1.25, 1.25),
            (3.0, 0.0, 4.5, 4.5),
            (-3.0, 0.0, 1000.0, 0.0),
        ] {
            let s = Sampler {
                mip_filter: MipFilter::Linear,
                lod_rule: rule,
                lod_bias: bias,
                min_lod,
                max_lod,
                ..Sampler::default()
            };
            let got = render_lod(&tex, s, m);
            assert!(
                got.iter().all(|&g| (g as f64 - want / 10.0).abs() < 2e-5),
                "{rule:?} bias {bias} [{min_lod}, {max_lod}]: {:?}, want λ {want}",
                &got[..4]
            );
        }
    }
}

#[test]
fn footprint_rule_is_never_below_the_derivative_rule_under_perspective() {
    // A plane seen in perspective: the mapping is projective, so within a quad the footprint
    // changes and the longest of its four sides is at least the first row's and column's.
    let tex = lod_probe_texture();
    let proj = Mat4::perspective_rh(60f32.to_radians(), 1.0, 0.1, 100.0);
    let view = Mat4::look_at_rh(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, -4.0), Vec3::Y);
    let mvp = proj * view;
    let corner = |x: f32, z: f32| Vert {
        pos: mvp * Vec4::new(x, 0.0, z, 1.0),
        attr: Vec4::new(x * 0.5, z * 0.5, 0.0, 0.0),
    };
    let (a, b, c, d) = (
        corner(-6.0, -0.5),
        corner(6.0, -0.5),
        corner(6.0, -40.0),
        corner(-6.0, -40.0),
    );
    let verts = [a, b, c, a, c, d];
    let lambdas = |rule| {
        let s = Sampler {
            mip_filter: MipFilter::Linear,
            lod_rule: rule,
            ..Sampler::default()
        };
        render(64, 64, &verts, |f| f.texture(&s, &tex, uv_of)).read_linear()
    };
    let (der, foot) = (lambdas(LodRule::Derivatives), lambdas(LodRule::Footprint));
    let (mut drawn, mut larger) = (0, 0);
    for (p, (d, f)) in der.iter().zip(&foot).enumerate() {
        assert_eq!(
            d.x == UNWRITTEN,
            f.x == UNWRITTEN,
            "pixel {p}: same coverage"
        );
        if d.x == UNWRITTEN {
            continue;
        }
        drawn += 1;
        assert!(
            f.x >= d.x - 1e-6,
            "pixel {p}: footprint λ {} < derivative λ {}",
            f.x,
            d.x
        );
        if f.x > d.x + 1e-4 {
            larger += 1;
        }
    }
    assert!(drawn > 1000, "{drawn}");
    assert!(
        larger > 0,
        "the footprint rule should exceed the derivative rule somewhere"
    );
    // Both rules take one λ per 2x2 quad (coarse derivatives; the footprint of the quad), so
    // the four pixels of every fully covered quad read the same value although λ changes
    // from quad to quad. (Quads straddling the plane's diagonal are shaded once per triangle:
    // the two triangles interpolate the same plane with different rounding, hence 2e-4.)
    for img in [&der, &foot] {
        let mut distinct = std::collections::BTreeSet::new();
        for qy in (0..64).step_by(2) {
            for qx in (0..64).step_by(2) {
                let lanes = [(qx, qy), (qx + 1, qy), (qx, qy + 1), (qx + 1, qy + 1)]
                    .map(|(x, y)| img[y * 64 + x].x);
                if lanes.contains(&UNWRITTEN) {
                    continue;
                }
                assert!(
                    lanes.iter().all(|&l| (l - lanes[0]).abs() < 2e-5),
                    "quad ({qx}, {qy}): {lanes:?}"
                );
                distinct.insert((lanes[0] * 1000.0).round() as i32);
            }
        }
        assert!(distinct.len() > 20, "λ should vary over the plane");
    }
}

// ---------------------------------------------------------------------------------------
// Cube maps.
// ---------------------------------------------------------------------------------------

/// Face and (u, v) by OpenGL 4.5 table 8.19, in f64, ties x before y before z.
fn ref_cube_face(d: [f64; 3]) -> (u32, f64, f64) {
    let [x, y, z] = d;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if x >= 0.0 {
            (0, -z, -y, ax)
        } else {
            (1, z, -y, ax)
        }
    } else if ay >= az {
        if y >= 0.0 {
            (2, x, z, ay)
        } else {
            (3, x, -z, ay)
        }
    } else if z >= 0.0 {
        (4, x, -y, az)
    } else {
        (5, -x, -y, az)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

#[test]
fn cube_face_for_axes_near_centres_edges_and_ties() {
    let cases: [(Vec3, u32, (f32, f32)); 20] = [
        // The six major axes, at the face centres.
        (Vec3::X, 0, (0.5, 0.5)),
        (Vec3::NEG_X, 1, (0.5, 0.5)),
        (Vec3::Y, 2, (0.5, 0.5)),
        (Vec3::NEG_Y, 3, (0.5, 0.5)),
        (Vec3::Z, 4, (0.5, 0.5)),
        (Vec3::new(0.0, 0.0, -2.0), 5, (0.5, 0.5)),
        // Off-centre, one per face (by hand from the table).
        (Vec3::new(2.0, 0.5, -1.0), 0, (0.75, 0.375)),
        (Vec3::new(-2.0, 0.5, -1.0), 1, (0.25, 0.375)),
        (Vec3::new(0.5, 2.0, -1.0), 2, (0.625, 0.25)),
        (Vec3::new(0.5, -2.0, -1.0), 3, (0.625, 0.75)),
        (Vec3::new(0.5, -1.0, 2.0), 4, (0.625, 0.75)),
        (Vec3::new(0.5, -1.0, -2.0), 5, (0.375, 0.75)),
        // Near edges: the larger component wins.
        (Vec3::new(1.0, 0.999, 0.0), 0, (0.5, 0.0005)),
        (Vec3::new(0.999, 1.0, 0.0), 2, (0.9995, 0.5)),
        (Vec3::new(0.0, -0.999, -1.0), 5, (0.5, 0.9995)),
        // Ties: x before y before z.
        (Vec3::new(1.0, 1.0, 0.0), 0, (0.5, 0.0)),
        (Vec3::new(-1.0, -1.0, 0.0), 1, (0.5, 1.0)),
        (Vec3::new(0.0, 1.0, 1.0), 2, (0.5, 1.0)),
        (Vec3::new(0.0, -1.0, -1.0), 3, (0.5, 1.0)),
        (Vec3::new(1.0, -1.0, 1.0), 0, (0.0, 1.0)),
    ];
    for (dir, face, (u, v)) in cases {
        let (f, uv) = cube_face(dir);
        assert_eq!(f, face, "face of {dir}");
        assert!(
            (uv.x - u).abs() < 1e-6 && (uv.y - v).abs() < 1e-6,
            "uv of {dir}: {uv} vs ({u}, {v})"
        );
        // The reference agrees with the hand-written table.
        let (rf, ru, rv) = ref_cube_face([dir.x as f64, dir.y as f64, dir.z as f64]);
        assert_eq!(rf, face, "reference face for {dir}");
        assert!(
            (ru - u as f64).abs() < 1e-6 && (rv - v as f64).abs() < 1e-6,
            "reference uv for {dir}: ({ru}, {rv})"
        );
    }
    // More ties: three equal components go to x; y beats z.
    assert_eq!(cube_face(Vec3::new(-1.0, 1.0, 1.0)).0, 1);
    assert_eq!(cube_face(Vec3::new(1.0, 1.0, 1.0)).0, 0);
    assert_eq!(cube_face(Vec3::new(0.0, 1.0, -1.0)).0, 2);
    assert_eq!(cube_face(Vec3::new(0.0, -1.0, 1.0)).0, 3);
    assert_eq!(cube_face(Vec3::new(1.0, 0.0, -1.0)).0, 0);
    assert_eq!(cube_face(Vec3::new(-1.0, 0.0, 1.0)).0, 1);
    // The length does not matter.
    assert_eq!(
        cube_face(Vec3::new(3.0, 1.5, -3.0)),
        cube_face(Vec3::new(1.0, 0.5, -1.0))
    );
}

#[test]
fn cube_face_matches_the_table_for_random_directions() {
    let mut rng = Rng::new(21);
    for _ in 0..5000 {
        let d = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let (rf, ru, rv) = ref_cube_face([d.x as f64, d.y as f64, d.z as f64]);
        let (f, uv) = cube_face(d);
        assert_eq!(f, rf, "face of {d}");
        assert!(
            (uv.x as f64 - ru).abs() < 1e-5 && (uv.y as f64 - rv).abs() < 1e-5,
            "{d}: {uv} vs ({ru}, {rv})"
        );
    }
}

#[test]
fn cube_direction_inverts_cube_face_uv() {
    let mut rng = Rng::new(22);
    for face in 0..6u32 {
        for _ in 0..500 {
            let (s, t) = (rng.range(-0.999, 0.999), rng.range(-0.999, 0.999));
            let d = cube_direction(face, s, t);
            // The face's own axis is the major one, with the face's sign, at length 1.
            let axis = (face / 2) as usize;
            let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
            assert_eq!(d[axis], sign, "face {face} ({s}, {t}): {d}");
            let want = Vec2::new((s + 1.0) / 2.0, (t + 1.0) / 2.0);
            let (f, uv) = cube_face(d);
            assert_eq!(f, face, "face {face} ({s}, {t}): {d}");
            assert!((uv - want).abs().max_element() < 1e-6, "{uv} vs {want}");
            // cube_face_uv is the inverse on the face's plane, even outside [-1, 1].
            let (s2, t2) = (rng.range(-1.5, 1.5), rng.range(-1.5, 1.5));
            let uv2 = cube_face_uv(face, cube_direction(face, s2, t2));
            let want2 = Vec2::new((s2 + 1.0) / 2.0, (t2 + 1.0) / 2.0);
            assert!((uv2 - want2).abs().max_element() < 1e-6, "{uv2} vs {want2}");
        }
    }
}

/// Face f of the cube reads red 2^f (constant faces).
fn face_value(f: u32) -> f32 {
    (1u32 << f) as f32
}

fn constant_cube(size: u32) -> Texture {
    let faces: [Vec<u8>; 6] = std::array::from_fn(|f| {
        let c = [face_value(f as u32), f as f32, 0.5, 1.0];
        let px: Vec<u8> = c.iter().flat_map(|v| v.to_le_bytes()).collect();
        px.repeat((size * size) as usize)
    });
    Texture::new_cube(size, ColorFormat::Rgba32Float, faces).unwrap()
}

#[test]
fn cube_sampling_returns_the_face_colour() {
    let tex = constant_cube(4);
    let mut rng = Rng::new(23);
    for filter in [Filter::Nearest, Filter::Linear] {
        let s = Sampler {
            min_filter: filter,
            mag_filter: filter,
            border: Vec4::splat(-7.0),
            ..Sampler::default()
        };
        let mut checked = 0;
        while checked < 600 {
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let (face, u, v) = ref_cube_face([d.x as f64, d.y as f64, d.z as f64]);
            // Linear filtering near an edge reads the neighbour: keep half a texel inside.
            let inside = |x: f64| x > 0.125 + 1e-3 && x < 0.875 - 1e-3;
            if filter == Filter::Linear && !(inside(u) && inside(v)) {
                continue;
            }
            checked += 1;
            let got = s.sample_cube_grad(&tex, d, Vec3::ZERO, Vec3::ZERO);
            let want = [face_value(face) as f64, face as f64, 0.5, 1.0];
            assert_close(got, want, 0.0, &format!("{filter:?} {d}"));
        }
    }
}

#[test]
fn cube_nearest_picks_the_texel_of_the_table() {
    // Texel (x, y) of face f reads (f, x, y, 1).
    let n = 4u32;
    let faces: [Vec<u8>; 6] = std::array::from_fn(|f| {
        (0..n * n)
            .flat_map(|i| [f as f32, (i % n) as f32, (i / n) as f32, 1.0])
            .flat_map(f32::to_le_bytes)
            .collect()
    });
    let tex = Texture::new_cube(n, ColorFormat::Rgba32Float, faces).unwrap();
    let s = Sampler::NEAREST;
    let mut rng = Rng::new(24);
    let mut checked = 0;
    while checked < 3000 {
        let d = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let (face, u, v) = ref_cube_face([d.x as f64, d.y as f64, d.z as f64]);
        let a = d.abs();
        let mut m = [a.x, a.y, a.z];
        m.sort_by(f32::total_cmp);
        if m[2] - m[1] < 1e-3 || dist_to_int(u * 4.0) < 1e-3 || dist_to_int(v * 4.0) < 1e-3 {
            continue;
        }
        checked += 1;
        let want = [
            face as f64,
            (u * 4.0).floor().min(3.0),
            (v * 4.0).floor().min(3.0),
            1.0,
        ];
        assert_close(
            s.sample_cube_grad(&tex, d, Vec3::ZERO, Vec3::ZERO),
            want,
            0.0,
            &format!("{d}"),
        );
    }
}

#[test]
fn seamless_cube_filtering_blends_the_two_faces_at_an_edge() {
    let tex = constant_cube(4);
    let s = Sampler {
        border: Vec4::splat(-7.0),
        ..Sampler::BILINEAR
    };
    // The 12 edge midpoints: two components ±1, one 0. The tie gives face A (earlier axis);
    // the neighbour across the edge is face B. Halfway across: half of each.
    let mut edges = 0;
    for a in 0..3usize {
        for b in a + 1..3 {
            for (sa, sb) in [(1.0f32, 1.0f32), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut d = Vec3::ZERO;
                d[a] = sa;
                d[b] = sb;
                let fa = 2 * a as u32 + (sa < 0.0) as u32;
                let fb = 2 * b as u32 + (sb < 0.0) as u32;
                assert_eq!(cube_face(d).0, fa, "tie at {d}");
                let got = s.sample_cube_grad(&tex, d, Vec3::ZERO, Vec3::ZERO);
                let want = [
                    0.5 * (face_value(fa) + face_value(fb)) as f64,
                    0.5 * (fa + fb) as f64,
                    0.5,
                    1.0,
                ];
                assert_close(
                    got,
                    want,
                    1e-6,
                    &format!("edge {d} between faces {fa} and {fb}"),
                );
                edges += 1;
            }
        }
    }
    assert_eq!(edges, 12);
    // Slightly inside +X near its edge with +Z: u = 0.05 on a 4-texel face, so the taps are
    // 0.3 texel onto +Z (weight 0.3) and the first texel of +X (weight 0.7).
    let d = Vec3::new(1.0, 0.0, 0.9);
    let (face, uv) = cube_face(d);
    assert_eq!(face, 0);
    let wa = 0.5 + uv.x as f64 * 4.0;
    assert!((wa - 0.7).abs() < 1e-5, "{wa}");
    let got = s.sample_cube_grad(&tex, d, Vec3::ZERO, Vec3::ZERO);
    let want = wa * face_value(0) as f64 + (1.0 - wa) * face_value(4) as f64;
    assert!((got.x as f64 - want).abs() < 1e-5, "{got} vs {want}");
}

#[test]
fn texture_cube_in_a_draw_reads_the_face_of_the_direction() {
    let tex = constant_cube(8);
    let s = Sampler::TRILINEAR;
    for (dir, face) in [
        (Vec3::new(0.9, 0.1, -0.2), 0u32),
        (Vec3::new(0.1, -0.9, 0.3), 3),
        (Vec3::new(-0.2, 0.3, -0.95), 5),
    ] {
        let verts = screen_quad(8, 8, |_, _| dir.extend(0.0));
        let ct = render(8, 8, &verts, |f| {
            f.texture_cube(&s, &tex, |v: &Vec4| v.truncate())
        });
        for c in ct.read_linear() {
            assert_eq!(c.x, face_value(face), "{dir}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// 3D textures and arrays.
// ---------------------------------------------------------------------------------------

#[test]
fn flipbook_3d_texture_nearest_and_linear_between_slices() {
    let (w, h, depth) = (2u32, 2u32, 5u32);
    let frame = |k: i64| {
        [
            (k as f64 + 1.0) / 8.0,
            k as f64,
            1.0 - k as f64 * 0.125,
            1.0,
        ]
    };
    let data: Vec<u8> = (0..depth as i64)
        .flat_map(|k| {
            let c = frame(k).map(|v| v as f32);
            std::iter::repeat_n(c, (w * h) as usize)
        })
        .flatten()
        .flat_map(f32::to_le_bytes)
        .collect();
    let tex = Texture::new_3d(w, h, depth, ColorFormat::Rgba32Float, data).unwrap();
    assert_eq!((tex.kind(), tex.depth()), (TextureKind::D3, 5));
    let border = Vec4::new(-1.0, -1.0, -1.0, -1.0);
    // Nearest: w = (k + 0.5) / depth is frame k.
    for k in 0..depth as i64 {
        let s = Sampler {
            border,
            ..Sampler::NEAREST
        };
        let uvw = Vec3::new(0.3, 0.6, (k as f32 + 0.5) / depth as f32);
        let got = s.sample_3d_grad(&tex, uvw, Vec3::ZERO, Vec3::ZERO);
        assert_close(got, frame(k), 0.0, &format!("frame {k}"));
    }
    // Linear: z = w depth - 1/2, frames floor(z) and floor(z) + 1 by fract(z), wrapped by
    // wrap_w.
    let mut rng = Rng::new(31);
    for wrap in ALL_WRAPS {
        let s = Sampler {
            wrap_w: wrap,
            border,
            ..Sampler::BILINEAR
        };
        let nearest = Sampler {
            min_filter: Filter::Nearest,
            mag_filter: Filter::Nearest,
            ..s
        };
        let slice = |k: i64| ref_wrap(wrap, k, depth as i64).map_or(c4(border), frame);
        for _ in 0..300 {
            let wc = rng.range(-1.0, 2.0);
            let z = wc as f64 * depth as f64 - 0.5;
            let k0 = z.floor() as i64;
            let want = lerp4(slice(k0), slice(k0 + 1), z - z.floor());
            let uvw = Vec3::new(rng.f32(), rng.f32(), wc);
            let got = s.sample_3d_grad(&tex, uvw, Vec3::ZERO, Vec3::ZERO);
            assert_close(got, want, 1e-5, &format!("{wrap:?} w={wc}"));
            // Nearest along w too (u, v inside: slices are constant).
            let zn = wc as f64 * depth as f64;
            if dist_to_int(zn) > 1e-3 {
                let want =
                    ref_nearest_index(wrap, wc as f64, depth as i64).map_or(c4(border), frame);
                let got = nearest.sample_3d_grad(&tex, uvw, Vec3::ZERO, Vec3::ZERO);
                assert_close(got, want, 0.0, &format!("nearest {wrap:?} w={wc}"));
            }
        }
    }
    // In a draw (texture_3d), w from a varying: frame 3.
    let verts = screen_quad(4, 4, |_, _| Vec4::new(0.5, 0.5, 3.5 / 5.0, 0.0));
    let s = Sampler::NEAREST;
    let ct = render(4, 4, &verts, |f| {
        f.texture_3d(&s, &tex, |v: &Vec4| v.truncate())
    });
    for c in ct.read_linear() {
        assert_close(c, frame(3), 0.0, "texture_3d in a draw");
    }
}

#[test]
fn three_d_mips_average_slices_and_lod_counts_depth() {
    let vals: Vec<f32> = (0..8).map(|k| (k * k) as f32).collect();
    let data = vals
        .iter()
        .flat_map(|&v| std::iter::repeat_n(v, 16))
        .flat_map(f32::to_le_bytes)
        .collect();
    let mut t = Texture::new_3d(4, 4, 8, ColorFormat::R32Float, data).unwrap();
    t.generate_mipmaps();
    let dims: Vec<(u32, u32, u32)> = t
        .mip_levels()
        .iter()
        .map(|l| (l.width, l.height, l.depth))
        .collect();
    assert_eq!(dims, vec![(4, 4, 8), (2, 2, 4), (1, 1, 2), (1, 1, 1)]);
    // Expected slices per level: pairwise averages (2x2x2 box).
    let mut want: Vec<Vec<f64>> = vec![vals.iter().map(|&v| v as f64).collect()];
    for _ in 1..4 {
        let prev = want.last().unwrap();
        want.push(prev.chunks(2).map(|p| (p[0] + p[1]) / 2.0).collect());
    }
    for (i, slices) in want.iter().enumerate() {
        let (w, h) = t.level_size(i as u32);
        for (k, &v) in slices.iter().enumerate() {
            for y in 0..h {
                for x in 0..w {
                    let got = t.fetch_layer(i as u32, x, y, k as u32).x as f64;
                    assert!((got - v).abs() < 1e-4, "level {i} slice {k}: {got} vs {v}");
                }
            }
        }
    }
    // λ from the derivatives scaled by (width, height, depth): 2 texels per pixel along any
    // axis is λ = 1, level 1, whose slice j is at w = (j + 0.5) / 4.
    let s = Sampler {
        mip_filter: MipFilter::Nearest,
        ..Sampler::NEAREST
    };
    for d in [
        Vec3::new(2.0 / 4.0, 0.0, 0.0),
        Vec3::new(0.0, 2.0 / 4.0, 0.0),
        Vec3::new(0.0, 0.0, 2.0 / 8.0),
    ] {
        for (j, &v) in want[1].iter().enumerate() {
            let uvw = Vec3::new(0.4, 0.6, (j as f32 + 0.5) / 4.0);
            let got = s.sample_3d_grad(&t, uvw, d, Vec3::ZERO).x as f64;
            assert!((got - v).abs() < 1e-4, "d={d} slice {j}: {got} vs {v}");
        }
    }
    // 8 texels per pixel along w: λ = 3, the last level.
    let got = s.sample_3d_grad(&t, Vec3::splat(0.5), Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO);
    assert!((got.x as f64 - want[3][0]).abs() < 1e-4, "{got}");
}

#[test]
fn array_layer_is_rounded_and_clamped() {
    let layers = 4u32;
    let data: Vec<u8> = (0..layers)
        .flat_map(|l| std::iter::repeat_n(10.0 + l as f32, 9))
        .flat_map(f32::to_le_bytes)
        .collect();
    let tex = Texture::new_array(3, 3, layers, ColorFormat::R32Float, data).unwrap();
    assert_eq!((tex.kind(), tex.depth()), (TextureKind::D2Array, 4));
    for s in [Sampler::NEAREST, Sampler::BILINEAR, Sampler::TRILINEAR] {
        for (layer, want) in [
            (0.0f32, 0u32),
            (0.49, 0),
            (0.5, 1),
            (1.4, 1),
            (1.6, 2),
            (2.5, 3),
            (3.0, 3),
            (3.7, 3),
            (50.0, 3),
            (-0.4, 0),
            (-0.6, 0),
            (-3.0, 0),
        ] {
            // Reference: max(0, min(layers - 1, floor(layer + 0.5))).
            let r = ((layer as f64 + 0.5).floor()).clamp(0.0, layers as f64 - 1.0);
            assert_eq!(r, want as f64, "table {layer}");
            let got = s.sample_array_grad(&tex, Vec2::new(0.4, 0.6), layer, Vec2::ZERO, Vec2::ZERO);
            assert_eq!(got.x, 10.0 + want as f32, "{s:?} layer {layer}");
        }
    }
    // Through a draw (texture_array).
    let verts = screen_quad(4, 4, |x, y| Vec4::new(x / 4.0, y / 4.0, 0.0, 0.0));
    let s = Sampler::BILINEAR;
    let ct = render(4, 4, &verts, |f| f.texture_array(&s, &tex, uv_of, 2.2));
    for c in ct.read_linear() {
        assert_eq!(c.x, 12.0);
    }
}

// ---------------------------------------------------------------------------------------
// Mip generation.
// ---------------------------------------------------------------------------------------

#[test]
fn generated_chains_have_the_right_sizes_down_to_1x1() {
    for (w, h) in [
        (7u32, 3u32),
        (1, 9),
        (16, 4),
        (5, 5),
        (6, 10),
        (1, 1),
        (33, 2),
        (2, 1),
        (100, 37),
    ] {
        let mut want = vec![(w, h)];
        let (mut cw, mut ch) = (w, h);
        while cw > 1 || ch > 1 {
            cw = (cw / 2).max(1);
            ch = (ch / 2).max(1);
            want.push((cw, ch));
        }
        // floor(log2(max)) + 1 levels.
        assert_eq!(
            want.len() as f64,
            (w.max(h) as f64).log2().floor() + 1.0,
            "{w}x{h}"
        );
        assert_eq!(Texture::full_chain_levels(w, h), want.len() as u32);
        let mut t =
            Texture::new(w, h, ColorFormat::Rgba8Unorm, vec![9; (w * h * 4) as usize]).unwrap();
        t.generate_mipmaps();
        let got: Vec<(u32, u32)> = t.mip_levels().iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(got, want, "{w}x{h}");
        assert_eq!(t.levels() as usize, want.len());
        for l in t.mip_levels() {
            assert_eq!(l.data.len(), (l.width * l.height * 4) as usize);
            assert!(
                l.data.iter().all(|&b| b == 9),
                "constant images stay constant"
            );
        }
        // Generating again gives the same chain (levels are replaced, not appended).
        let before = t.mip_levels().len();
        t.generate_mipmaps();
        assert_eq!(t.mip_levels().len(), before);
    }
}

#[test]
fn a_full_chain_costs_a_third_more_memory() {
    for (w, h, f) in [
        (256u32, 256u32, ColorFormat::Rgba8Unorm),
        (128, 128, ColorFormat::R32Float),
        (512, 512, ColorFormat::R8Unorm),
    ] {
        let bpp = f.bytes_per_pixel();
        let mut t = Texture::new(w, h, f, vec![0; w as usize * h as usize * bpp]).unwrap();
        let base = t.memory_bytes();
        assert_eq!(base, w as usize * h as usize * bpp);
        t.generate_mipmaps();
        let exact: usize = (0..t.levels())
            .map(|i| ((w >> i).max(1) * (h >> i).max(1)) as usize * bpp)
            .sum();
        assert_eq!(t.memory_bytes(), exact);
        let extra = (t.memory_bytes() - base) as f64 / base as f64;
        assert!((extra - 1.0 / 3.0).abs() < 0.005, "{w}x{h}: extra {extra}");
    }
}

/// Box filter from the definition: each destination texel averages the source over its
/// footprint [i s, (i + 1) s), s = src / dst, weighting partly covered texels by coverage.
fn box_weights(src: i64, dst: i64) -> Vec<Vec<(i64, f64)>> {
    let s = src as f64 / dst as f64;
    (0..dst)
        .map(|i| {
            let (a, b) = (i as f64 * s, (i + 1) as f64 * s);
            (0..src)
                .filter_map(|k| {
                    let overlap = (b.min(k as f64 + 1.0) - a.max(k as f64)).max(0.0);
                    (overlap > 0.0).then_some((k, overlap / s))
                })
                .collect()
        })
        .collect()
}

#[test]
fn generated_levels_are_box_filtered_averages() {
    let mut rng = Rng::new(41);
    for (w, h) in [(6i64, 5i64), (8, 8), (7, 3), (5, 1)] {
        let img = RefImage::random(w, h, &mut rng);
        let mut t = texture_of(std::slice::from_ref(&img));
        t.generate_mipmaps();
        // Each level from the previous stored one.
        for i in 1..t.levels() {
            let (sw, sh) = t.level_size(i - 1);
            let (dw, dh) = t.level_size(i);
            let (wx, wy) = (
                box_weights(sw as i64, dw as i64),
                box_weights(sh as i64, dh as i64),
            );
            for y in 0..dh {
                for x in 0..dw {
                    let mut want = [0.0; 4];
                    for &(sy, fy) in &wy[y as usize] {
                        for &(sx, fx) in &wx[x as usize] {
                            let c = c4(t.fetch(i - 1, sx as u32, sy as u32));
                            for k in 0..4 {
                                want[k] += c[k] * fx * fy;
                            }
                        }
                    }
                    assert_close(
                        t.fetch(i, x, y),
                        want,
                        1e-5,
                        &format!("{w}x{h} level {i} texel ({x}, {y})"),
                    );
                }
            }
        }
    }
    // Odd by hand: 5 texels to 2, each destination covers 2.5 source texels.
    let vals = [0.0f32, 10.0, 20.0, 30.0, 40.0];
    let data = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut t = Texture::new(5, 1, ColorFormat::R32Float, data).unwrap();
    t.generate_mipmaps();
    let l1 = [t.fetch(1, 0, 0).x, t.fetch(1, 1, 0).x];
    assert!(
        (l1[0] - (0.0 + 10.0 + 0.5 * 20.0) / 2.5).abs() < 1e-4,
        "{l1:?}"
    );
    assert!(
        (l1[1] - (0.5 * 20.0 + 30.0 + 40.0) / 2.5).abs() < 1e-4,
        "{l1:?}"
    );
    assert!((t.fetch(2, 0, 0).x - (l1[0] + l1[1]) / 2.0).abs() < 1e-4);
}

#[test]
fn srgb_mips_average_in_linear_space() {
    // Black and white: the linear average is 0.5 (sRGB byte 188), not byte 128.
    let b = [0u8, 0, 0, 255];
    let wh = [255u8, 255, 255, 0];
    let data = [b, wh, wh, b].concat();
    let mut t = Texture::new(2, 2, ColorFormat::Rgba8Srgb, data).unwrap();
    t.generate_mipmaps();
    let avg = t.fetch(1, 0, 0);
    for k in 0..3 {
        assert!((avg[k] - 0.5).abs() < 0.003, "{avg}");
    }
    // Alpha is linear in every format: the plain average.
    assert!((avg.w - 0.5).abs() <= 0.5 / 255.0 + 1e-6, "{avg}");
    let stored = &t.mip_levels()[1].data;
    let want_byte = ((1.055 * 0.5f64.powf(1.0 / 2.4) - 0.055) * 255.0).round() as u8;
    assert_eq!(want_byte, 188);
    assert_eq!(&stored[..3], &[want_byte; 3]);
    // The same in RGB8 sRGB.
    let data = [[0u8, 0, 0], [255, 255, 255]].concat();
    let mut t = Texture::new(2, 1, ColorFormat::Rgb8Srgb, data).unwrap();
    t.generate_mipmaps();
    assert_eq!(t.mip_levels()[1].data, vec![188, 188, 188]);
    // A unorm texture averages the stored values directly.
    let data = [[0u8, 0, 0, 0], [255, 255, 255, 255]].concat();
    let mut t = Texture::new(2, 1, ColorFormat::Rgba8Unorm, data).unwrap();
    t.generate_mipmaps();
    assert!((t.fetch(1, 0, 0).x - 0.5).abs() <= 0.5 / 255.0 + 1e-6);
}

#[test]
fn srgb_is_decoded_before_filtering() {
    // Bytes 0 and 255; u = 1/2 is halfway between the texel centres.
    let data = vec![0, 0, 0, 255, 255, 255, 255, 255];
    let t = Texture::new(2, 1, ColorFormat::Rgba8Srgb, data).unwrap();
    let s = Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::BILINEAR
    };
    let got = s.sample_level(&t, Vec2::new(0.5, 0.5), 0.0);
    for k in 0..3 {
        assert!((got[k] - 0.5).abs() < 1e-6, "{got}");
    }
    // Filtering the encoded values first would give srgb_to_linear(0.5) ≈ 0.214.
    assert!((srgb_eotf(0.5) - 0.214).abs() < 1e-3);
    // At a quarter: 0.25 linear, and so on along the ramp.
    for a in [0.1f64, 0.25, 0.6, 0.9] {
        let u = (0.5 + a) / 2.0;
        let got = s.sample_level(&t, Vec2::new(u as f32, 0.5), 0.0).x as f64;
        assert!((got - a).abs() < 1e-5, "a={a}: {got}");
    }
    // Rgb8Srgb too, with other bytes: the lerp of the decoded values.
    let t = Texture::new(2, 1, ColorFormat::Rgb8Srgb, vec![40, 40, 40, 200, 200, 200]).unwrap();
    let got = s.sample_level(&t, Vec2::new(0.5, 0.5), 0.0).x as f64;
    let want = 0.5 * (srgb_eotf(40.0 / 255.0) + srgb_eotf(200.0 / 255.0));
    assert!((got - want).abs() < 1e-5, "{got} vs {want}");
}

// ---------------------------------------------------------------------------------------
// Anisotropic filtering.
// ---------------------------------------------------------------------------------------

/// A 64x64 checkerboard of 8x8-texel black and white squares with a full mip chain.
fn checkerboard() -> Texture {
    let n = 64u32;
    let data = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            if (x / 8 + y / 8) % 2 == 0 {
                255u8
            } else {
                0
            }
        })
        .collect();
    let mut t = Texture::new(n, n, ColorFormat::R8Unorm, data).unwrap();
    t.generate_mipmaps();
    t
}

/// Renders the checkerboard on the plane y = 0 seen at a grazing angle (eye height 0.3).
fn grazing_plane(sampler: Sampler) -> Vec<f32> {
    let tex = checkerboard();
    let proj = Mat4::perspective_rh(60f32.to_radians(), 1.0, 0.05, 200.0);
    let view = Mat4::look_at_rh(Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.0, 0.0, -6.0), Vec3::Y);
    let mvp = proj * view;
    let corner = |x: f32, z: f32| Vert {
        pos: mvp * Vec4::new(x, 0.0, z, 1.0),
        attr: Vec4::new(x * 0.5, z * 0.5, 0.0, 0.0),
    };
    let (a, b, c, d) = (
        corner(-40.0, -0.1),
        corner(40.0, -0.1),
        corner(40.0, -60.0),
        corner(-40.0, -60.0),
    );
    let ct = render(256, 256, &[a, b, c, a, c, d], |f| {
        f.texture(&sampler, &tex, uv_of)
    });
    ct.read_linear().iter().map(|c| c.x).collect()
}

/// Standard deviation of the drawn pixels in rows `rows`.
fn band_std(img: &[f32], rows: std::ops::Range<usize>) -> (f64, usize) {
    let px: Vec<f64> = rows
        .flat_map(|y| (0..256).map(move |x| y * 256 + x))
        .map(|i| img[i] as f64)
        .filter(|&v| v != UNWRITTEN as f64)
        .collect();
    let n = px.len() as f64;
    let mean = px.iter().sum::<f64>() / n;
    let var = px.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (var.sqrt(), px.len())
}

#[test]
fn anisotropic_filtering_is_sharper_than_trilinear_at_a_grazing_angle() {
    let tri = Sampler::TRILINEAR;
    let aniso = Sampler {
        max_anisotropy: 16.0,
        ..Sampler::TRILINEAR
    };
    let (img_t, img_a) = (grazing_plane(tri), grazing_plane(aniso));
    // The plane's far edge is a row or so below the horizon. Right below it both filters
    // are grey (many checks per pixel along both axes, correctly); the far region compared
    // is the band below that, where a pixel covers up to about one check along the view
    // direction but a small fraction of one across it: trilinear, which filters the long
    // axis isotropically, greys it out, anisotropic filtering keeps the checks.
    let first = (0..256)
        .find(|&y| img_t[y * 256 + 128] != UNWRITTEN)
        .expect("plane visible");
    let band = first + 6..first + 17;
    let (std_t, n_t) = band_std(&img_t, band.clone());
    let (std_a, n_a) = band_std(&img_a, band.clone());
    assert_eq!(n_t, n_a);
    assert!(n_t > 2000, "{n_t} pixels in {band:?}");
    assert!(
        std_a > 2.0 * std_t && std_a > 0.1,
        "far band {band:?}: anisotropic std {std_a:.4} vs trilinear {std_t:.4}"
    );
    // Near the camera the footprint is isotropic enough that both agree on the mean.
    let near = 230..256;
    let mean = |img: &[f32]| {
        let v: Vec<f64> = near
            .clone()
            .flat_map(|y| (0..256).map(move |x| img[y * 256 + x] as f64))
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!((mean(&img_t) - mean(&img_a)).abs() < 0.05);
}

#[test]
fn anisotropic_sampling_of_an_isotropic_footprint_equals_isotropic() {
    let mut rng = Rng::new(51);
    let levels = random_chain(32, 32, &mut rng);
    let tex = texture_of(&levels);
    let iso = Sampler::TRILINEAR;
    for max_aniso in [2.0f32, 4.0, 16.0] {
        let an = Sampler {
            max_anisotropy: max_aniso,
            ..iso
        };
        for _ in 0..300 {
            let uv = Vec2::new(rng.range(-1.0, 2.0), rng.range(-1.0, 2.0));
            let len = rng.range(0.002, 0.5);
            let ang = rng.range(0.0, std::f32::consts::TAU);
            let (a, b) = (len * ang.cos(), len * ang.sin());
            // Perpendicular derivatives of equal length (computed the same way).
            let ddx = Vec2::new(a, b);
            let ddy = Vec2::new(-b, a);
            assert_eq!(
                an.sample_grad(&tex, uv, ddx, ddy),
                iso.sample_grad(&tex, uv, ddx, ddy),
                "max {max_aniso} at {uv}, {ddx} {ddy}"
            );
        }
    }
}

#[test]
fn anisotropic_probes_follow_the_extension_formula() {
    // EXT_texture_filter_anisotropic: N = min(ceil(Pmax / Pmin), max), λ = log2(Pmax / N),
    // N probes spread along the major axis of the footprint, averaged.
    let mut rng = Rng::new(52);
    let levels = random_chain(16, 8, &mut rng);
    let tex = texture_of(&levels);
    for (pmax, pmin, max_aniso) in [
        (4.0f64, 1.0f64, 16.0f32),
        (4.0, 1.0, 2.0),
        (6.0, 2.0, 16.0),
        (7.0, 2.0, 16.0),
        (24.0, 1.5, 16.0),
        (8.0, 1.0, 4.0),
    ] {
        let s = Sampler {
            max_anisotropy: max_aniso,
            ..Sampler::TRILINEAR
        };
        let n = (pmax / pmin).ceil().min(max_aniso as f64);
        let lambda = (pmax / n).log2();
        for along_x in [true, false] {
            // Major axis along x (16 texels wide) or y (8 texels high).
            let (ddx, ddy) = if along_x {
                (
                    Vec2::new((pmax / 16.0) as f32, 0.0),
                    Vec2::new(0.0, (pmin / 8.0) as f32),
                )
            } else {
                (
                    Vec2::new((pmin / 16.0) as f32, 0.0),
                    Vec2::new(0.0, (pmax / 8.0) as f32),
                )
            };
            let axis = if along_x { ddx } else { ddy };
            for _ in 0..40 {
                let uv = Vec2::new(rng.range(-1.0, 2.0), rng.range(-1.0, 2.0));
                let mut want = [0.0; 4];
                for i in 0..n as usize {
                    let t = (i as f64 + 0.5) / n - 0.5;
                    let p = (
                        uv.x as f64 + axis.x as f64 * t,
                        uv.y as f64 + axis.y as f64 * t,
                    );
                    let c = ref_sample_level(&levels, &s, p.0, p.1, lambda);
                    for k in 0..4 {
                        want[k] += c[k] / n;
                    }
                }
                let got = s.sample_grad(&tex, uv, ddx, ddy);
                assert_close(
                    got,
                    want,
                    5e-5,
                    &format!("Pmax {pmax} Pmin {pmin} max {max_aniso} x={along_x} at {uv}"),
                );
            }
        }
    }
}

#[test]
fn anisotropic_filtering_of_a_degenerate_footprint_uses_the_most_probes() {
    let mut rng = Rng::new(53);
    let levels = random_chain(16, 16, &mut rng);
    let tex = texture_of(&levels);
    let s = Sampler {
        max_anisotropy: 16.0,
        ..Sampler::TRILINEAR
    };
    // 8 texels per pixel along x, nothing along y (a line footprint): N = 16, λ = -1.
    let ddx = Vec2::new(8.0 / 16.0, 0.0);
    let (n, lambda) = (16.0f64, (8.0f64 / 16.0).log2());
    for _ in 0..20 {
        let uv = Vec2::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0));
        let mut want = [0.0; 4];
        for i in 0..16 {
            let t = (i as f64 + 0.5) / n - 0.5;
            let c = ref_sample_level(
                &levels,
                &s,
                uv.x as f64 + ddx.x as f64 * t,
                uv.y as f64,
                lambda,
            );
            for k in 0..4 {
                want[k] += c[k] / n;
            }
        }
        assert_close(
            s.sample_grad(&tex, uv, ddx, Vec2::ZERO),
            want,
            5e-5,
            &format!("{uv}"),
        );
    }
}

// ---------------------------------------------------------------------------------------
// Comparison sampling and render to texture.
// ---------------------------------------------------------------------------------------

#[test]
fn compare_sampling_nearest_and_bilinear_pcf() {
    let mut rng = Rng::new(61);
    let n = 4i64;
    let depths: Vec<f32> = (0..n * n).map(|_| rng.f32()).collect();
    let data = depths.iter().flat_map(|v| v.to_le_bytes()).collect();
    let tex = Texture::new(4, 4, ColorFormat::R32Float, data).unwrap();
    let d = |i: i64, j: i64| depths[(j.clamp(0, n - 1) * n + i.clamp(0, n - 1)) as usize];
    let cmp = |z: f32, i: i64, j: i64| if z <= d(i, j) { 1.0 } else { 0.0 };
    let base = Sampler {
        compare: Some(CompareFunction::LessEqual),
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    };
    let nearest = Sampler {
        mag_filter: Filter::Nearest,
        min_filter: Filter::Nearest,
        ..base
    };
    for _ in 0..500 {
        let uv = Vec2::new(rng.f32(), rng.f32());
        let z = rng.f32();
        let (i, j) = ((uv.x * 4.0).floor() as i64, (uv.y * 4.0).floor() as i64);
        // Exactly on a stored depth, LessEqual passes.
        assert_eq!(
            nearest.sample_compare(&tex, uv, d(i, j)),
            1.0,
            "equal at {uv}"
        );
        let got = nearest.sample_compare(&tex, uv, z);
        assert_eq!(got as f64, cmp(z, i, j), "nearest at {uv} z={z}");
    }
    // Linear: a point (a, b) of the way between texel centres (i, j) and (i + 1, j + 1).
    for _ in 0..500 {
        let (i, j) = (rng.below(3) as i64, rng.below(3) as i64);
        let (a, b) = (rng.f32() as f64, rng.f32() as f64);
        let uv = Vec2::new(
            ((i as f64 + 0.5 + a) / 4.0) as f32,
            ((j as f64 + 0.5 + b) / 4.0) as f32,
        );
        let z = rng.f32();
        let want = (1.0 - a) * (1.0 - b) * cmp(z, i, j)
            + a * (1.0 - b) * cmp(z, i + 1, j)
            + (1.0 - a) * b * cmp(z, i, j + 1)
            + a * b * cmp(z, i + 1, j + 1);
        let got = base.sample_compare(&tex, uv, z) as f64;
        assert!(
            (got - want).abs() < 1e-5,
            "linear at {uv} z={z}: {got} vs {want}"
        );
    }
    // Reference depths outside [0, 1] are clamped first: 1.5 compares as 1.
    let all_one = Texture::new(1, 1, ColorFormat::R32Float, 1.0f32.to_le_bytes().to_vec()).unwrap();
    assert_eq!(nearest.sample_compare(&all_one, Vec2::splat(0.5), 1.5), 1.0);
    // Other comparisons.
    let g = Sampler {
        compare: Some(CompareFunction::Greater),
        ..nearest
    };
    let uv = Vec2::new(0.1, 0.1);
    assert_eq!(g.sample_compare(&tex, uv, d(0, 0) + 0.01), 1.0);
    assert_eq!(g.sample_compare(&tex, uv, d(0, 0)), 0.0);
}

#[test]
fn a_depth_target_is_sampled_directly_after_a_draw() {
    let (w, h) = (16u32, 16u32);
    let mut depth = DepthStencilTarget::new(w, h, DepthFormat::D32Float).unwrap();
    depth.clear_depth(1.0);
    let mut p = Pipeline::default();
    p.depth_stencil = DepthStencilState::LESS_WRITE;
    // A rectangle over pixels [4, 12) x [2, 6) at depth 0.25 (rows near the top).
    let verts = common::px_tris(&common::px_rect(4.0, 2.0, 12.0, 6.0), w, h, Vec4::ZERO)
        .into_iter()
        .map(|v| Vert {
            pos: Vec4::new(v.pos.x, v.pos.y, 0.25, 1.0),
            ..v
        })
        .collect::<Vec<_>>();
    device()
        .draw(
            &mut RenderTargets::new().depth(&mut depth),
            &p,
            &Pass,
            &DepthOnly::<Vec4>::default(),
            &Draw::new(&verts),
        )
        .unwrap();
    let inside = |x: u32, y: u32| (4..12).contains(&x) && (2..6).contains(&y);
    let shadow = Sampler {
        compare: Some(CompareFunction::LessEqual),
        mag_filter: Filter::Nearest,
        min_filter: Filter::Nearest,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    };
    for y in 0..h {
        for x in 0..w {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let stored = if inside(x, y) { 0.25 } else { 1.0 };
            assert_eq!(depth.depth(x, y), stored, "({x}, {y})");
            // Texture row y is pixel row y (row 0 at v ≈ 0 is the top of the image).
            let want = if inside(x, y) { 0.0 } else { 1.0 };
            assert_eq!(shadow.sample_compare(&depth, uv, 0.5), want, "({x}, {y})");
            let plain = Sampler::NEAREST.sample_level(&depth, uv, 0.0);
            assert_eq!(plain, Vec4::splat(stored), "({x}, {y})");
        }
    }
    // Bilinear PCF on the rectangle's left edge (between texels 3 and 4): half in shadow.
    let pcf = Sampler {
        mag_filter: Filter::Linear,
        ..shadow
    };
    let got = pcf.sample_compare(&depth, Vec2::new(4.0 / 16.0, 4.5 / 16.0), 0.5);
    assert!((got - 0.5).abs() < 1e-6, "{got}");
    let got = pcf.sample_compare(&depth, Vec2::new(4.25 / 16.0, 2.0 / 16.0), 0.5);
    // a = 0.75 along u (texels 3 | 4), b = 0.5 along v (rows 1 | 2): lit only at (3, 1),
    // (4, 1) and (3, 2).
    let want = 1.0 - 0.75 * 0.5;
    assert!((got as f64 - want).abs() < 1e-6, "{got} vs {want}");
}

#[test]
fn a_colour_target_is_sampled_directly_after_a_draw() {
    let (w, h) = (8u32, 8u32);
    let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    ct.clear(Vec4::new(0.0, 0.0, 1.0, 1.0));
    common::draw_px(
        &device(),
        &mut RenderTargets::new().color(&mut ct),
        &Pipeline::default(),
        &common::px_rect(0.0, 0.0, 4.0, 2.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
    );
    let s = Sampler::NEAREST;
    assert_eq!(
        s.sample_level(&ct, Vec2::new(0.1, 0.1), 0.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(
        s.sample_level(&ct, Vec2::new(0.9, 0.1), 0.0),
        Vec4::new(0.0, 0.0, 1.0, 1.0)
    );
    assert_eq!(
        s.sample_level(&ct, Vec2::new(0.1, 0.9), 0.0),
        Vec4::new(0.0, 0.0, 1.0, 1.0)
    );
    // Bilinear across the rectangle's right edge (x = 4): half red, half blue.
    let b = Sampler::BILINEAR.sample_level(&ct, Vec2::new(0.5, 0.5 / 8.0), 0.0);
    assert!(
        (b - Vec4::new(0.5, 0.0, 0.5, 1.0)).abs().max_element() < 1e-6,
        "{b}"
    );
}

// ---------------------------------------------------------------------------------------
// texel_fetch and projective sampling.
// ---------------------------------------------------------------------------------------

#[test]
fn texel_fetch_out_of_range_is_zero() {
    let mut rng = Rng::new(71);
    let levels = random_chain(4, 2, &mut rng);
    let t = texture_of(&levels);
    for (lvl, img) in levels.iter().enumerate() {
        for y in -2..img.h + 2 {
            for x in -2..img.w + 2 {
                let got = t.texel_fetch(lvl as i32, x as i32, y as i32, 0);
                if x >= 0 && y >= 0 && x < img.w && y < img.h {
                    assert_close(got, img.at(x, y), 0.0, &format!("level {lvl} ({x}, {y})"));
                } else {
                    assert_eq!(got, Vec4::ZERO, "level {lvl} ({x}, {y})");
                }
            }
        }
    }
    for (level, layer) in [(-1, 0), (3, 0), (100, 0), (i32::MIN, 0), (0, 1), (0, -1)] {
        assert_eq!(
            t.texel_fetch(level, 0, 0, layer),
            Vec4::ZERO,
            "{level} {layer}"
        );
    }
    assert_eq!(t.texel_fetch(0, i32::MAX, 0, 0), Vec4::ZERO);
    assert_eq!(t.texel_fetch(0, 0, i32::MIN, 0), Vec4::ZERO);
    // Layers of arrays, slices of 3D textures, faces of cubes.
    let arr = Texture::new_array(2, 2, 3, ColorFormat::R8Unorm, (0..12).collect()).unwrap();
    assert!((arr.texel_fetch(0, 1, 1, 2).x - 11.0 / 255.0).abs() < 1e-6);
    assert_eq!(arr.texel_fetch(0, 1, 1, 3), Vec4::ZERO);
    let vol = Texture::new_3d(2, 2, 2, ColorFormat::R8Unorm, (1..9).collect()).unwrap();
    assert!((vol.texel_fetch(0, 0, 1, 1).x - 7.0 / 255.0).abs() < 1e-6);
    assert_eq!(vol.texel_fetch(0, 0, 0, 2), Vec4::ZERO);
    let cube = constant_cube(2);
    assert_eq!(cube.texel_fetch(0, 1, 1, 5).x, face_value(5));
    assert_eq!(cube.texel_fetch(0, 1, 1, 6), Vec4::ZERO);
    assert_eq!(cube.texel_fetch(0, 2, 0, 0), Vec4::ZERO);
}

#[test]
fn projective_sampling_equals_sampling_at_st_over_q() {
    let mut rng = Rng::new(81);
    let img = RefImage::random(8, 8, &mut rng);
    let tex = texture_of(std::slice::from_ref(&img));
    let s = Sampler::BILINEAR;
    for _ in 0..500 {
        let stq = Vec3::new(
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(0.3, 3.0),
        );
        let (u, v) = (stq.x as f64 / stq.z as f64, stq.y as f64 / stq.z as f64);
        let want = img.bilinear(&s, u, v);
        assert_close(
            s.sample_proj_level(&tex, stq, 0.0),
            want,
            2e-5,
            &format!("{stq}"),
        );
    }
    // In a draw: stq affine over the screen, q from 1 to 3; nearest, so every pixel reads
    // the texel containing (s/q, t/q) at its centre.
    let (w, h) = (16u32, 16u32);
    let stq_at = |x: f64, y: f64| {
        let q = 1.0 + x / 16.0 + y / 16.0;
        (x / 16.0 * 1.3 + 0.1 * y / 16.0, 0.2 + y / 16.0 * 0.9, q)
    };
    let verts = screen_quad(w, h, |x, y| {
        let (a, b, q) = stq_at(x as f64, y as f64);
        Vec4::new(a as f32, b as f32, q as f32, 0.0)
    });
    let ns = Sampler::NEAREST;
    let ct = render(w, h, &verts, |f| {
        f.texture_proj(&ns, &tex, |v: &Vec4| v.truncate())
    });
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let (a, b, q) = stq_at(x as f64 + 0.5, y as f64 + 0.5);
            let (u, v) = (a / q, b / q);
            if dist_to_int(u * 8.0) < 1e-3 || dist_to_int(v * 8.0) < 1e-3 {
                continue;
            }
            checked += 1;
            assert_close(
                ct.pixel(x, y),
                img.nearest(&ns, u, v),
                0.0,
                &format!("({x}, {y})"),
            );
        }
    }
    assert!(checked > 200);
}

// ---------------------------------------------------------------------------------------
// Loading image files.
// ---------------------------------------------------------------------------------------

/// A fresh temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("protok-textures-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn load(p: &Path, space: ColorSpace) -> Texture {
    Texture::load(p, space).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn load_png_8_bit_rgb_rgba_and_grey() {
    let dir = TempDir::new("png8");
    let (w, h) = (3u32, 2u32);
    let rgb: Vec<u8> = vec![
        10, 128, 250, 0, 255, 64, 188, 1, 33, //
        77, 200, 140, 255, 255, 255, 0, 0, 0,
    ];
    let p = dir.path("rgb.png");
    image::save_buffer(&p, &rgb, w, h, image::ColorType::Rgb8).unwrap();
    for (space, format) in [
        (ColorSpace::Srgb, ColorFormat::Rgb8Srgb),
        (ColorSpace::Linear, ColorFormat::Rgb8Unorm),
    ] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height(), t.format()), (w, h, format));
        assert_eq!((t.kind(), t.levels()), (TextureKind::D2, 1));
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                let c: C4 = std::array::from_fn(|k| {
                    if k == 3 {
                        1.0
                    } else {
                        let b = rgb[i + k] as f64 / 255.0;
                        if space == ColorSpace::Srgb {
                            srgb_eotf(b)
                        } else {
                            b
                        }
                    }
                });
                assert_close(t.fetch(0, x, y), c, 1e-5, &format!("{space:?} ({x}, {y})"));
            }
        }
    }
    let rgba: Vec<u8> = vec![
        188, 0, 255, 255, 0, 0, 0, 128, 1, 2, 3, 0, //
        50, 100, 150, 200, 255, 255, 255, 7, 128, 64, 32, 16,
    ];
    let p = dir.path("rgba.png");
    image::save_buffer(&p, &rgba, w, h, image::ColorType::Rgba8).unwrap();
    for (space, format) in [
        (ColorSpace::Srgb, ColorFormat::Rgba8Srgb),
        (ColorSpace::Linear, ColorFormat::Rgba8Unorm),
    ] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height(), t.format()), (w, h, format));
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let c: C4 = std::array::from_fn(|k| {
                    let b = rgba[i + k] as f64 / 255.0;
                    // Alpha is never sRGB-encoded.
                    if space == ColorSpace::Srgb && k < 3 {
                        srgb_eotf(b)
                    } else {
                        b
                    }
                });
                assert_close(t.fetch(0, x, y), c, 1e-5, &format!("{space:?} ({x}, {y})"));
            }
        }
    }
    // Grey: expanded to RGBA with r = g = b.
    let grey = vec![0u8, 60, 255, 128, 3, 200];
    let p = dir.path("grey.png");
    image::save_buffer(&p, &grey, w, h, image::ColorType::L8).unwrap();
    let t = load(&p, ColorSpace::Linear);
    assert_eq!(t.format(), ColorFormat::Rgba8Unorm);
    for (i, &g) in grey.iter().enumerate() {
        let v = g as f64 / 255.0;
        let got = t.fetch(0, i as u32 % w, i as u32 / w);
        assert_close(got, [v, v, v, 1.0], 1e-6, &format!("grey {i}"));
    }
}

#[test]
fn load_png_16_bit() {
    let dir = TempDir::new("png16");
    let (w, h) = (2u32, 2u32);
    let px: Vec<u16> = vec![
        0, 1000, 65535, 32768, 12345, 54321, 2, 65535, //
        40000, 20000, 10000, 5000, 65535, 65535, 65535, 0,
    ];
    let img = image::ImageBuffer::<image::Rgba<u16>, Vec<u16>>::from_raw(w, h, px.clone()).unwrap();
    let p = dir.path("rgba16.png");
    img.save(&p).unwrap();
    for space in [ColorSpace::Srgb, ColorSpace::Linear] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height()), (w, h));
        assert_eq!(
            t.format(),
            ColorFormat::Rgba32Float,
            "16-bit is kept at full precision"
        );
        for i in 0..4usize {
            let c: C4 = std::array::from_fn(|k| {
                let v = px[i * 4 + k] as f64 / 65535.0;
                if space == ColorSpace::Srgb && k < 3 {
                    srgb_eotf(v)
                } else {
                    v
                }
            });
            let got = t.fetch(0, i as u32 % w, i as u32 / w);
            assert_close(got, c, 1e-5, &format!("{space:?} texel {i}"));
        }
    }
    // 16-bit RGB: alpha 1.
    let rgb: Vec<u16> = vec![100, 200, 300, 65535, 0, 30000, 7, 8, 9, 60000, 50000, 40000];
    let img = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_raw(w, h, rgb.clone()).unwrap();
    let p = dir.path("rgb16.png");
    img.save(&p).unwrap();
    let t = load(&p, ColorSpace::Linear);
    assert_eq!(t.format(), ColorFormat::Rgba32Float);
    for i in 0..4usize {
        let c: C4 = std::array::from_fn(|k| {
            if k == 3 {
                1.0
            } else {
                rgb[i * 3 + k] as f64 / 65535.0
            }
        });
        assert_close(
            t.fetch(0, i as u32 % w, i as u32 / w),
            c,
            1e-6,
            &format!("rgb16 {i}"),
        );
    }
}

#[test]
fn load_jpeg_approximately() {
    let dir = TempDir::new("jpeg");
    // Two flat 8x8 blocks side by side (flat blocks survive the DCT almost exactly).
    let (w, h) = (16u32, 8u32);
    let colour = |x: u32| {
        if x < 8 {
            [200u8, 100, 50]
        } else {
            [30, 160, 220]
        }
    };
    let rgb: Vec<u8> = (0..w * h).flat_map(|i| colour(i % w)).collect();
    let p = dir.path("img.jpg");
    let f = std::fs::File::create(&p).unwrap();
    image::codecs::jpeg::JpegEncoder::new_with_quality(f, 95)
        .encode(&rgb, w, h, image::ExtendedColorType::Rgb8)
        .unwrap();
    for (space, format) in [
        (ColorSpace::Srgb, ColorFormat::Rgb8Srgb),
        (ColorSpace::Linear, ColorFormat::Rgb8Unorm),
    ] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height(), t.format()), (w, h, format));
        let stored = &t.mip_levels()[0].data;
        for y in 0..h {
            // Away from the block boundary (chroma is subsampled).
            for x in (0..3).chain(13..16) {
                let want = colour(x);
                let i = ((y * w + x) * 3) as usize;
                for k in 0..3 {
                    let got = stored[i + k];
                    assert!(
                        (got as i32 - want[k] as i32).abs() <= 6,
                        "{space:?} ({x}, {y}) channel {k}: {got} vs {}",
                        want[k]
                    );
                    let b = got as f64 / 255.0;
                    let lin = if space == ColorSpace::Srgb {
                        srgb_eotf(b)
                    } else {
                        b
                    };
                    assert!((t.fetch(0, x, y)[k] as f64 - lin).abs() < 1e-5);
                }
            }
        }
    }
}

#[test]
fn load_radiance_hdr() {
    let dir = TempDir::new("hdr");
    let (w, h) = (3usize, 2usize);
    let px: Vec<[f32; 3]> = vec![
        [0.5, 0.25, 0.125],
        [4.5, 1.0, 0.01],
        [100.0, 50.0, 25.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.003, 0.002, 0.001],
    ];
    let p = dir.path("img.hdr");
    let f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    let rgb: Vec<image::Rgb<f32>> = px.iter().map(|&c| image::Rgb(c)).collect();
    image::codecs::hdr::HdrEncoder::new(f)
        .encode(&rgb, w, h)
        .unwrap();
    for space in [ColorSpace::Srgb, ColorSpace::Linear] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height()), (w as u32, h as u32));
        assert_eq!(t.format(), ColorFormat::Rgba32Float);
        for (i, c) in px.iter().enumerate() {
            let got = t.fetch(0, (i % w) as u32, (i / w) as u32);
            // RGBE: an 8-bit mantissa shared by the three channels.
            let tol = c.iter().fold(0.0f32, |a, &b| a.max(b)) as f64 / 64.0 + 1e-9;
            assert_close(
                got,
                [c[0] as f64, c[1] as f64, c[2] as f64, 1.0],
                tol,
                &format!("{space:?} texel {i} (floats are linear in both spaces)"),
            );
        }
    }
}

#[test]
fn load_openexr() {
    let dir = TempDir::new("exr");
    let (w, h) = (3usize, 2usize);
    let colour = |x: usize, y: usize| {
        (
            x as f32 * 0.25 + 0.5,
            y as f32 * 2.75,
            -(x as f32) - 10.0 * y as f32,
            0.125 * (x + y) as f32,
        )
    };
    let p = dir.path("rgba.exr");
    exr::prelude::write_rgba_file(&p, w, h, colour).unwrap();
    for space in [ColorSpace::Srgb, ColorSpace::Linear] {
        let t = load(&p, space);
        assert_eq!((t.width(), t.height()), (w as u32, h as u32));
        assert_eq!(t.format(), ColorFormat::Rgba32Float);
        for y in 0..h {
            for x in 0..w {
                let (r, g, b, a) = colour(x, y);
                let want = Vec4::new(r, g, b, a);
                assert_eq!(t.fetch(0, x as u32, y as u32), want, "{space:?} ({x}, {y})");
            }
        }
    }
    // RGB only (alpha reads 1), half floats, upper-case extension.
    let p = dir.path("rgb_half.EXR");
    let half = |v: f32| half::f16::from_f32(v);
    exr::prelude::write_rgb_file(&p, w, h, |x, y| {
        (half(x as f32 * 0.5), half(y as f32 + 0.25), half(3.0))
    })
    .unwrap();
    let t = load(&p, ColorSpace::Linear);
    assert_eq!(t.format(), ColorFormat::Rgba32Float);
    for y in 0..h {
        for x in 0..w {
            let want = Vec4::new(x as f32 * 0.5, y as f32 + 0.25, 3.0, 1.0);
            assert_eq!(t.fetch(0, x as u32, y as u32), want, "rgb half ({x}, {y})");
        }
    }
}

/// The error of loading `p`, which must name the path.
fn load_error(p: &Path) -> String {
    let e = match Texture::load(p, ColorSpace::Srgb) {
        Ok(t) => panic!(
            "{} loaded as a {}x{} {:?} texture, expected an error",
            p.display(),
            t.width(),
            t.height(),
            t.format()
        ),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains(&p.display().to_string()),
        "message without the path: {e}"
    );
    e
}

/// Writes one file of each kind (noise, so the payload is not tiny) into `dir`.
fn write_noise_files(dir: &TempDir) -> Vec<PathBuf> {
    let mut rng = Rng::new(91);
    let (w, h) = (32u32, 32u32);
    let rgba: Vec<u8> = (0..w * h * 4).map(|_| rng.below(256) as u8).collect();
    let rgb: Vec<u8> = (0..w * h * 3).map(|_| rng.below(256) as u8).collect();
    let png = dir.path("noise.png");
    image::save_buffer(&png, &rgba, w, h, image::ColorType::Rgba8).unwrap();
    let jpg = dir.path("noise.jpg");
    image::save_buffer(&jpg, &rgb, w, h, image::ColorType::Rgb8).unwrap();
    let hdr = dir.path("noise.hdr");
    let px: Vec<image::Rgb<f32>> = rgb
        .chunks(3)
        .map(|c| image::Rgb([c[0] as f32 / 10.0, c[1] as f32 / 10.0, c[2] as f32 / 10.0]))
        .collect();
    image::codecs::hdr::HdrEncoder::new(std::fs::File::create(&hdr).unwrap())
        .encode(&px, w as usize, h as usize)
        .unwrap();
    let exr = dir.path("noise.exr");
    exr::prelude::write_rgba_file(&exr, w as usize, h as usize, |x, y| {
        let i = (y * w as usize + x) * 4;
        (
            rgba[i] as f32,
            rgba[i + 1] as f32,
            rgba[i + 2] as f32,
            rgba[i + 3] as f32,
        )
    })
    .unwrap();
    vec![png, jpg, hdr, exr]
}

#[test]
fn unreadable_and_wrong_format_files_are_errors_naming_the_path() {
    let dir = TempDir::new("errors");
    let e = load_error(&dir.path("does-not-exist.png"));
    assert!(e.contains("cannot read"), "{e}");
    load_error(&dir.path("does-not-exist.exr"));
    // A directory.
    std::fs::create_dir_all(dir.path("a-directory.png")).unwrap();
    load_error(&dir.path("a-directory.png"));
    // Text under image names.
    for name in ["text.png", "text.jpg", "text.hdr", "text.exr", "text.txt"] {
        let p = dir.path(name);
        std::fs::write(&p, b"this is not an image, just some text\n").unwrap();
        load_error(&p);
    }
    // An empty file.
    let p = dir.path("empty.png");
    std::fs::write(&p, b"").unwrap();
    load_error(&p);
    // Valid files under the wrong name: a PNG named .exr cannot be read as EXR.
    let files = write_noise_files(&dir);
    let p = dir.path("png-named.exr");
    std::fs::copy(&files[0], &p).unwrap();
    load_error(&p);
    // The originals load (so the errors above are about the content, not the helper).
    for f in &files {
        load(f, ColorSpace::Srgb);
    }
}

#[test]
fn truncated_png_hdr_and_exr_files_are_errors_naming_the_path() {
    let dir = TempDir::new("truncated");
    let files = write_noise_files(&dir);
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e != "jpg"))
    {
        let bytes = std::fs::read(f).unwrap();
        for frac in [0.5, 0.9] {
            let cut = (bytes.len() as f64 * frac) as usize;
            let name = format!(
                "cut{}-{}",
                (frac * 100.0) as u32,
                f.file_name().unwrap().to_str().unwrap()
            );
            let p = dir.path(&name);
            std::fs::write(&p, &bytes[..cut]).unwrap();
            load_error(&p);
        }
    }
}

#[test]
fn jpeg_truncated_in_its_headers_is_an_error_naming_the_path() {
    let dir = TempDir::new("truncated-jpeg-header");
    let files = write_noise_files(&dir);
    let bytes = std::fs::read(&files[1]).unwrap();
    for cut in [2usize, 20, 100, 300] {
        let p = dir.path(&format!("cut{cut}.jpg"));
        std::fs::write(&p, &bytes[..cut]).unwrap();
        load_error(&p);
    }
}

#[test]
fn truncated_jpeg_files_are_errors_naming_the_path() {
    let dir = TempDir::new("truncated-jpeg");
    let files = write_noise_files(&dir);
    let bytes = std::fs::read(&files[1]).unwrap();
    for frac in [0.5, 0.9] {
        let cut = (bytes.len() as f64 * frac) as usize;
        let p = dir.path(&format!("cut{}.jpg", (frac * 100.0) as u32));
        std::fs::write(&p, &bytes[..cut]).unwrap();
        load_error(&p);
    }
}
