//! Procedural textures: checkers, bricks, value noise, normal maps and a sky cube map.
//!
//! Everything is deterministic (a small integer hash stands in for a random generator) and
//! tiles seamlessly where it is a repeating pattern. Images are row-major with row 0 at
//! `v = 0`, as protok's textures. Square sizes must be between 1 and protok's
//! `MAX_TEXTURE_DIMENSION`; the functions panic otherwise.
//!
//! Tangent-space normal maps follow the tangent frames of
//! [`Mesh::compute_tangents`](crate::mesh::Mesh::compute_tangents): red along the tangent
//! (increasing `u`, to the right of the image), green along the bitangent (increasing `v`,
//! down the rows), blue along the normal.
use glam::{Vec3, Vec4};
use protok::{cube_direction, ColorFormat, Texture};

/// A 32-bit integer hash (a murmur3-style finaliser over a combined key).
fn hash(x: u32, y: u32, seed: u32) -> u32 {
    let mut h = x
        .wrapping_mul(0x8da6_b343)
        .wrapping_add(y.wrapping_mul(0xd816_3841))
        .wrapping_add(seed.wrapping_mul(0xcb1a_b31f))
        .wrapping_add(0x9e37_79b9);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

/// The hash as a float in [0, 1).
fn hash01(x: u32, y: u32, seed: u32) -> f32 {
    (hash(x, y, seed) >> 8) as f32 / (1u32 << 24) as f32
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A one-level-then-mipmapped 2D texture from linear colours.
fn texture_from(size: u32, format: ColorFormat, texels: impl Iterator<Item = Vec4>) -> Texture {
    let bpp = format.bytes_per_pixel();
    let mut data = vec![0u8; size as usize * size as usize * bpp];
    for (px, c) in data.chunks_exact_mut(bpp).zip(texels) {
        format.encode(c, px);
    }
    let mut t = Texture::new(size, size, format, data).expect("a valid texture size");
    t.generate_mipmaps();
    t
}

/// A `size` x `size` texture whose texel (x, y) is `f(x, y)` (row-major, row 0 at v = 0),
/// in `format`, with a full mip chain.
fn texture_at(size: u32, format: ColorFormat, f: impl Fn(u32, u32) -> Vec4) -> Texture {
    texture_from(
        size,
        format,
        (0..size * size).map(|i| f(i % size, i / size)),
    )
}

/// A `size` x `size` checkerboard of `cell`-texel squares (`cell` at least 1): texel (x, y)
/// is `c0` where `x / cell + y / cell` is even, `c1` where it is odd. The colours are sRGB
/// bytes; the texture is `Rgba8Srgb` with a full mip chain.
///
/// # Panics
/// When `size` is 0 or over protok's largest texture side.
pub fn checker(size: u32, cell: u32, c0: [u8; 4], c1: [u8; 4]) -> Texture {
    let cell = cell.max(1);
    let mut data = Vec::with_capacity(size as usize * size as usize * 4);
    for y in 0..size {
        for x in 0..size {
            let odd = (x / cell + y / cell) % 2 == 1;
            data.extend_from_slice(if odd { &c1 } else { &c0 });
        }
    }
    let mut t = Texture::new(size, size, ColorFormat::Rgba8Srgb, data).expect("a valid size");
    t.generate_mipmaps();
    t
}

/// Rows and bricks per row of [`bricks`].
const BRICK_ROWS: u32 = 8;
const BRICKS_PER_ROW: u32 = 4;

/// A tileable running-bond brick wall, `size` x `size`: 8 courses of 4 bricks, every other
/// course shifted by half a brick, in mortar joints about `size / 64` texels wide.
///
/// Returns the albedo (`Rgba8Srgb`, each brick's colour varied by a hash of its place, with
/// a fine grain), the height field (row-major, in [0, 1]: bricks around 0.85 to 1 with
/// rounded edges, mortar around 0.1) and the same heights as an `R8Unorm` texture. Both
/// textures have full mip chains; feed the heights to [`normal_map_from_height`] for a
/// normal map.
pub fn bricks(size: u32) -> (Texture, Vec<f32>, Texture) {
    let n = size as usize;
    let grain = value_noise(size, 4, 0x0b71_c4e5);
    let joint = (size as f32 / 128.0).max(0.5);
    let bevel = (size as f32 / 96.0).max(0.5);
    let mut heights = Vec::with_capacity(n * n);
    let mut albedo = Vec::with_capacity(n * n);
    let mortar_colour = Vec3::new(0.42, 0.40, 0.37);
    for y in 0..size {
        for x in 0..size {
            let fy = (y as f32 + 0.5) / size as f32 * BRICK_ROWS as f32;
            let row = (fy as u32).min(BRICK_ROWS - 1);
            let offset = if row % 2 == 1 { 0.5 } else { 0.0 };
            let fx = (x as f32 + 0.5) / size as f32 * BRICKS_PER_ROW as f32 + offset;
            let col = fx as u32 % BRICKS_PER_ROW;
            let (lx, ly) = (fx.fract(), fy.fract());
            // Distance to the brick's edge, in texels.
            let ex = lx.min(1.0 - lx) * size as f32 / BRICKS_PER_ROW as f32;
            let ey = ly.min(1.0 - ly) * size as f32 / BRICK_ROWS as f32;
            let edge = ex.min(ey);
            let g = grain[y as usize * n + x as usize];
            let brick = smoothstep(joint, joint + bevel, edge);
            let shade = hash01(row, col, 1);
            let brick_h = 0.85 + 0.1 * shade + 0.05 * g;
            let mortar_h = 0.05 + 0.1 * g;
            heights.push(mortar_h + (brick_h - mortar_h) * brick);
            // Per-brick colour: from dark red-brown to orange, some bricks darker.
            let tint = hash01(row, col, 2);
            let base = Vec3::new(0.38, 0.10, 0.05).lerp(Vec3::new(0.55, 0.22, 0.09), tint);
            let brick_colour = base * (0.7 + 0.45 * shade) * (0.85 + 0.3 * g);
            let c = (mortar_colour * (0.8 + 0.4 * g)).lerp(brick_colour, brick);
            albedo.push(c.extend(1.0));
        }
    }
    let albedo = texture_from(size, ColorFormat::Rgba8Srgb, albedo.into_iter());
    let height_tex = texture_from(
        size,
        ColorFormat::R8Unorm,
        heights.iter().map(|&h| Vec4::new(h, 0.0, 0.0, 1.0)),
    );
    (albedo, heights, height_tex)
}

/// A tangent-space normal map (`Rgba8Unorm`, full mip chain) from a `w` x `h` height field
/// (row-major), by central differences that wrap around the edges: per texel,
/// `n = normalize(-strength * dh/dx, -strength * dh/dy, 1)`, with `x` along the rows and
/// `y` down them, stored as `n * 0.5 + 0.5`. A flat field is `(128, 128, 255)`.
///
/// # Panics
/// When `heights.len() != w * h` or a side is out of protok's texture limits.
pub fn normal_map_from_height(heights: &[f32], w: u32, h: u32, strength: f32) -> Texture {
    assert_eq!(
        heights.len(),
        w as usize * h as usize,
        "{w}x{h} heights expected"
    );
    let (wu, hu) = (w as usize, h as usize);
    let at = |x: usize, y: usize| heights[y * wu + x];
    let mut data = Vec::with_capacity(wu * hu * 4);
    for y in 0..hu {
        for x in 0..wu {
            let dx = 0.5 * (at((x + 1) % wu, y) - at((x + wu - 1) % wu, y));
            let dy = 0.5 * (at(x, (y + 1) % hu) - at(x, (y + hu - 1) % hu));
            let n = Vec3::new(-strength * dx, -strength * dy, 1.0).normalize();
            let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
            data.extend_from_slice(&[enc(n.x), enc(n.y), enc(n.z), 255]);
        }
    }
    let mut t = Texture::new(w, h, ColorFormat::Rgba8Unorm, data).expect("a valid size");
    t.generate_mipmaps();
    t
}

/// The lattice cells across the image of noise octave 0.
const NOISE_BASE_CELLS: u32 = 4;

/// One tileable value-noise octave at image position (`x`, `y`) in [0, 1): a lattice of
/// `cells` x `cells` hashed values, wrapping, interpolated with a quintic fade.
fn noise_octave(x: f32, y: f32, cells: u32, seed: u32) -> f32 {
    let (fx, fy) = (x * cells as f32, y * cells as f32);
    let (ix, iy) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - ix, fy - iy);
    let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (sx, sy) = (fade(tx), fade(ty));
    let wrap = |i: f32| (i as i64).rem_euclid(cells as i64) as u32;
    let (x0, y0) = (wrap(ix), wrap(iy));
    let (x1, y1) = ((x0 + 1) % cells, (y0 + 1) % cells);
    let v = |a: u32, b: u32| hash01(a, b, seed);
    let top = v(x0, y0) + (v(x1, y0) - v(x0, y0)) * sx;
    let bottom = v(x0, y1) + (v(x1, y1) - v(x0, y1)) * sx;
    top + (bottom - top) * sy
}

/// Fractal value noise at image position (`x`, `y`) (wrapping with period 1).
fn fractal_noise(x: f32, y: f32, size: u32, octaves: u32, seed: u32) -> f32 {
    let (mut sum, mut norm, mut amp) = (0.0, 0.0, 1.0);
    for k in 0..octaves.max(1) {
        // Octaves finer than a texel only alias: stop doubling at the image size.
        let cells = (NOISE_BASE_CELLS << k.min(20)).min(size.max(1));
        let s = hash(seed, k, 0x51ed_270b);
        sum += amp * noise_octave(x, y, cells, s);
        norm += amp;
        amp *= 0.5;
    }
    sum / norm
}

/// `size` x `size` fractal value noise in [0, 1] (row-major): `octaves` (at least 1)
/// octaves of hashed lattice noise, the first with 4 cells across the image, each next one
/// twice as fine (down to one cell a texel) at half the amplitude. The lattices wrap, so the image tiles. The same
/// arguments always give the same values.
pub fn value_noise(size: u32, octaves: u32, seed: u32) -> Vec<f32> {
    let mut out = Vec::with_capacity(size as usize * size as usize);
    for y in 0..size {
        for x in 0..size {
            let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
            out.push(fractal_noise(u, v, size, octaves, seed));
        }
    }
    out
}

/// [`value_noise`] as an `R8Unorm` texture with a full mip chain.
pub fn noise_texture(size: u32, octaves: u32, seed: u32) -> Texture {
    let values = value_noise(size, octaves, seed);
    texture_from(
        size,
        ColorFormat::R8Unorm,
        values.into_iter().map(|v| Vec4::new(v, 0.0, 0.0, 1.0)),
    )
}

/// A `size` x `size` height map for [`terrain`](crate::procedural::terrain): six octaves of
/// value noise, stretched to span [0, 1] and shaped so that valleys are broad and peaks
/// sharper. It tiles.
pub fn height_map(size: u32, seed: u32) -> Vec<f32> {
    let mut h = value_noise(size, 6, seed);
    let (lo, hi) = h
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let range = (hi - lo).max(f32::EPSILON);
    for v in &mut h {
        let t = (*v - lo) / range;
        *v = t * t * (1.5 - 0.5 * t);
    }
    h
}

/// The direction towards the sun of [`sky_cube`] (unit length, 30 degrees above the
/// horizon, towards `-z` and a little `-x`).
pub fn sun_direction() -> Vec3 {
    Vec3::new(-0.45, 0.5, -0.74).normalize()
}

/// The sun's angular radius in [`sky_color`], in radians (some 4 times the real one, so it
/// shows on small cube maps).
pub const SUN_ANGULAR_RADIUS: f32 = 0.04;

/// The linear HDR radiance of [`sky_cube`]'s sky in a direction (any length): a gradient
/// from a pale horizon to a deep blue zenith, a bright sun disc (radiance about 40) with a
/// glow around it, and a darker ground below the horizon, blended over a narrow band.
pub fn sky_color(dir: Vec3) -> Vec3 {
    let d = dir.normalize_or(Vec3::Y);
    let e = d.y;
    let horizon = Vec3::new(0.62, 0.74, 0.88);
    let zenith = Vec3::new(0.12, 0.28, 0.66);
    let up = e.max(0.0);
    let sky = horizon.lerp(zenith, 1.0 - (1.0 - up) * (1.0 - up));
    let down = (-e).max(0.0);
    let ground = Vec3::new(0.30, 0.27, 0.23).lerp(Vec3::new(0.10, 0.09, 0.08), down.sqrt());
    let mut c = ground.lerp(sky, smoothstep(-0.04, 0.0, e));
    let cos_sun = d.dot(sun_direction());
    let glow = cos_sun.max(0.0);
    c += Vec3::new(1.0, 0.8, 0.55) * (0.12 * glow.powi(8) + 0.5 * glow.powi(256));
    let disc = smoothstep(
        (SUN_ANGULAR_RADIUS * 1.25).cos(),
        SUN_ANGULAR_RADIUS.cos(),
        cos_sun,
    );
    c + Vec3::new(1.0, 0.93, 0.82) * (40.0 * disc)
}

/// A sky cube map, `size` texels a face (`Rgba16Float`, HDR, full mip chain): each texel is
/// [`sky_color`] of the direction through its centre (`cube_direction` of the face
/// coordinates), so the six faces join without seams.
pub fn sky_cube(size: u32) -> Texture {
    let format = ColorFormat::Rgba16Float;
    let bpp = format.bytes_per_pixel();
    let faces: [Vec<u8>; 6] = std::array::from_fn(|face| {
        let mut data = vec![0u8; size as usize * size as usize * bpp];
        for y in 0..size {
            for x in 0..size {
                let s = 2.0 * (x as f32 + 0.5) / size as f32 - 1.0;
                let t = 2.0 * (y as f32 + 0.5) / size as f32 - 1.0;
                let c = sky_color(cube_direction(face as u32, s, t));
                let i = (y as usize * size as usize + x as usize) * bpp;
                format.encode(c.extend(1.0), &mut data[i..i + bpp]);
            }
        }
        data
    });
    let mut t = Texture::new_cube(size, format, faces).expect("a valid cube size");
    t.generate_mipmaps();
    t
}

/// A tree sprite for axial billboards: a trunk and three layers of foliage on transparent
/// texels (alpha 0 or 1, for alpha testing), `size` x `size`, `Rgba8Srgb` with mipmaps. The
/// trunk's foot is at the middle of the bottom row.
pub fn tree_sprite(size: u32, seed: u32) -> Texture {
    let s = size as f32;
    texture_at(size, ColorFormat::Rgba8Srgb, move |x, y| {
        let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
        let (u, v) = (x / s - 0.5, y / s); // u across from the centre, v down from the top
        let n = fractal_noise(x / s, y / s, size, 3, seed);
        if u.abs() < 0.045 && v > 0.72 {
            return (Vec3::new(0.25, 0.16, 0.08) * (0.8 + 0.4 * n)).extend(1.0);
        }
        // Three stacked triangles, wider toward the bottom, with ragged edges.
        for (top, bottom, width) in [(0.02, 0.38, 0.22), (0.2, 0.58, 0.32), (0.4, 0.8, 0.42)] {
            if v >= top && v <= bottom {
                let half = width * (v - top) / (bottom - top) * (0.85 + 0.3 * n);
                if u.abs() <= half {
                    let shade = 0.6 + 0.4 * (1.0 - u.abs() / half.max(1e-3)) * n + 0.2 * v;
                    return (Vec3::new(0.08, 0.32, 0.1) * shade).extend(1.0);
                }
            }
        }
        Vec4::ZERO
    })
}

/// A soft cloud sprite for world-oriented billboards: white, alpha a noisy blob fading to 0
/// at the edges, `size` x `size`, `Rgba8Unorm` with mipmaps.
pub fn cloud_sprite(size: u32, seed: u32) -> Texture {
    let s = size as f32;
    texture_at(size, ColorFormat::Rgba8Unorm, move |x, y| {
        let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
        let (u, v) = (x / s * 2.0 - 1.0, y / s * 2.0 - 1.0);
        let r = (u * u + v * v * 1.6).sqrt();
        let n = fractal_noise(x / s, y / s, size, 5, seed);
        let a = (smoothstep(1.0, 0.35, r) * (0.45 + 0.9 * n)).clamp(0.0, 1.0);
        let grey = 0.82 + 0.18 * (1.0 - v * 0.5) * n;
        Vec4::new(grey, grey, grey * 1.02, a)
    })
}

/// A flipbook of a spark burning out, for screen-aligned particles: `cols` x `rows` frames
/// of `cell` texels each, row by row from the top left; each frame a glowing star that
/// shrinks and cools from white-yellow to red. `Rgba8Unorm` with mipmaps.
pub fn spark_flipbook(cell: u32, cols: u32, rows: u32) -> Texture {
    let size = cell * cols.max(rows);
    let frames = (cols * rows).max(1) as f32;
    texture_at(size, ColorFormat::Rgba8Unorm, move |x, y| {
        let (cx, cy) = (x / cell, y / cell);
        if cx >= cols || cy >= rows {
            return Vec4::ZERO;
        }
        let t = (cy * cols + cx) as f32 / (frames - 1.0).max(1.0);
        let u = ((x % cell) as f32 + 0.5) / cell as f32 * 2.0 - 1.0;
        let v = ((y % cell) as f32 + 0.5) / cell as f32 * 2.0 - 1.0;
        let r = (u * u + v * v).sqrt();
        let ray = (1.0 - (u * v).abs().sqrt() * 3.0).max(0.0) * smoothstep(1.0, 0.0, r);
        let glow = smoothstep(0.9 - 0.5 * t, 0.0, r);
        let a = (glow + ray * 0.6).clamp(0.0, 1.0) * (1.0 - 0.7 * t);
        let hot = Vec4::new(1.0, 0.95, 0.7, 1.0);
        let cool = Vec4::new(1.0, 0.3, 0.08, 1.0);
        let c = hot.lerp(cool, t);
        Vec4::new(c.x, c.y, c.z, a)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use protok::{cube_face, TexelSource};

    fn level0(t: &Texture) -> &[u8] {
        &t.mip_levels()[0].data
    }

    #[test]
    fn checker_texels_follow_the_formula() {
        let (c0, c1) = ([200, 10, 20, 255], [5, 6, 7, 128]);
        let t = checker(64, 8, c0, c1);
        assert_eq!(t.format(), ColorFormat::Rgba8Srgb);
        assert_eq!(t.mip_levels().len(), 7);
        let d = level0(&t);
        for y in 0..64usize {
            for x in 0..64usize {
                let want = if (x / 8 + y / 8) % 2 == 0 { c0 } else { c1 };
                assert_eq!(&d[(y * 64 + x) * 4..][..4], &want, "({x}, {y})");
            }
        }
    }

    #[test]
    fn flat_heights_make_a_blue_normal_map() {
        let t = normal_map_from_height(&[0.3; 16 * 8], 16, 8, 5.0);
        assert_eq!(t.format(), ColorFormat::Rgba8Unorm);
        assert!(level0(&t)
            .chunks_exact(4)
            .all(|p| p == [128, 128, 255, 255]));
    }

    #[test]
    fn normal_map_tilts_away_from_slopes_and_wraps() {
        // Height rising along x (a ramp that wraps at the edge): normals lean to -x.
        let (w, h) = (8u32, 4u32);
        let heights: Vec<f32> = (0..w * h).map(|i| (i % w) as f32 * 0.1).collect();
        let t = normal_map_from_height(&heights, w, h, 1.0);
        let n = t.fetch(0, 3, 1);
        assert!(n.x < 0.5 && (n.y - 128.0 / 255.0).abs() < 1e-6, "{n}");
        // At x = 0 the wrapped neighbour is the ramp's top: the slope reverses there.
        assert!(t.fetch(0, 0, 1).x > 0.5);
    }

    #[test]
    fn noise_is_deterministic_in_range_and_tileable() {
        let a = value_noise(64, 5, 7);
        assert_eq!(a, value_noise(64, 5, 7));
        assert_ne!(a, value_noise(64, 5, 8));
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
        // Wrapping: position 1.0 is position 0.0 exactly.
        for k in 0..8 {
            let y = k as f32 / 8.0;
            assert_eq!(
                fractal_noise(1.0, y, 64, 5, 7),
                fractal_noise(0.0, y, 64, 5, 7)
            );
            assert_eq!(
                fractal_noise(y, 1.0, 64, 5, 7),
                fractal_noise(y, 0.0, 64, 5, 7)
            );
        }
        // And the steps across the image's edges are no larger than steps inside it.
        let at = |x: usize, y: usize| a[y * 64 + x];
        let mut inner = 0.0f32;
        let mut across = 0.0f32;
        for i in 0..64 {
            for j in 0..63 {
                inner = inner.max((at(j + 1, i) - at(j, i)).abs());
                inner = inner.max((at(i, j + 1) - at(i, j)).abs());
            }
            across = across.max((at(0, i) - at(63, i)).abs());
            across = across.max((at(i, 0) - at(i, 63)).abs());
        }
        assert!(across <= inner, "{across} > {inner}");
        let t = noise_texture(32, 3, 1);
        assert_eq!((t.width(), t.format()), (32, ColorFormat::R8Unorm));
    }

    #[test]
    fn height_map_spans_zero_to_one() {
        let h = height_map(32, 3);
        assert_eq!(h.len(), 32 * 32);
        let lo = h.iter().cloned().fold(f32::INFINITY, f32::min);
        let hi = h.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
        assert!(lo.abs() < 1e-6 && (hi - 1.0).abs() < 1e-6, "{lo} {hi}");
        assert_eq!(h, height_map(32, 3));
    }

    #[test]
    fn bricks_have_low_mortar_and_varied_bricks() {
        let size = 128usize;
        let (albedo, h, ht) = bricks(size as u32);
        assert_eq!(albedo.format(), ColorFormat::Rgba8Srgb);
        assert_eq!(ht.format(), ColorFormat::R8Unorm);
        assert_eq!(h.len(), size * size);
        let (bw, bh) = (size / BRICKS_PER_ROW as usize, size / BRICK_ROWS as usize);
        let mut centres = Vec::new();
        for row in 0..BRICK_ROWS as usize {
            let off = if row % 2 == 1 { bw / 2 } else { 0 };
            let y = row * bh;
            for col in 0..BRICKS_PER_ROW as usize {
                let cx = (col * bw + bw / 2 + size - off) % size;
                let cy = y + bh / 2;
                // The joint below the course, and the head joint at the brick's left.
                let joint_h = h[y * size + cx];
                let head = h[cy * size + (col * bw + size - off) % size];
                let centre = h[cy * size + cx];
                assert!(
                    joint_h < 0.3 && head < 0.3 && centre > 0.8,
                    "{joint_h} {head} {centre}"
                );
                centres.push(albedo.fetch(0, cx as u32, cy as u32));
            }
        }
        let distinct = centres
            .iter()
            .filter(|c| (**c - centres[0]).abs().max_element() > 0.01)
            .count();
        assert!(distinct > centres.len() / 2, "bricks all look alike");
        // The height texture stores the same heights.
        assert!((ht.fetch(0, 5, 9).x - h[9 * size + 5]).abs() < 1.0 / 255.0);
    }

    #[test]
    fn sky_cube_is_seamless_and_the_sun_is_where_it_should_be() {
        let n = 32u32;
        let sky = sky_cube(n);
        assert_eq!(sky.depth(), 6);
        let texel = |face: u32, x: u32, y: u32| sky.fetch_layer(0, x, y, face).truncate();
        let sun = sun_direction();
        let mut worst = 0.0f32;
        for face in 0..6u32 {
            for k in 0..n {
                let along = 2.0 * (k as f32 + 0.5) / n as f32 - 1.0;
                // Past each of the four edges, a little more than half a texel out.
                let out = 1.0 + 1.0 / n as f32;
                for (s, t, x, y) in [
                    (out, along, n - 1, k),
                    (-out, along, 0, k),
                    (along, out, k, n - 1),
                    (along, -out, k, 0),
                ] {
                    let d = cube_direction(face, s, t).normalize();
                    if d.dot(sun) > (SUN_ANGULAR_RADIUS * 4.0).cos() {
                        continue;
                    }
                    let (f2, uv) = cube_face(d);
                    assert_ne!(f2, face);
                    let (x2, y2) = (
                        ((uv.x * n as f32) as u32).min(n - 1),
                        ((uv.y * n as f32) as u32).min(n - 1),
                    );
                    let diff = (texel(face, x, y) - texel(f2, x2, y2)).abs().max_element();
                    worst = worst.max(diff);
                }
            }
        }
        assert!(worst < 0.06, "a step of {worst} across a cube edge");
        // The brightest texel looks at the sun.
        let (f, uv) = cube_face(sun);
        let (x, y) = ((uv.x * n as f32) as u32, (uv.y * n as f32) as u32);
        assert!(texel(f, x, y).x > 10.0, "{}", texel(f, x, y));
        // The zenith is blue, the ground darker than the sky.
        let top = texel(2, n / 2, n / 2);
        let bottom = texel(3, n / 2, n / 2);
        assert!(top.z > top.x && bottom.length() < top.length());
    }
}
