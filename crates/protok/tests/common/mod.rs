//! Shared helpers of the behaviour tests: pass-through programs, pixel-space geometry,
//! read-back helpers and a small deterministic random number generator.
#![allow(dead_code)]

use protok::glam::{Vec2, Vec4};
use protok::*;

/// A vertex given directly in clip space, with one attribute interpolated as `Vec4`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vert {
    pub pos: Vec4,
    pub attr: Vec4,
}

/// Vertex shader: clip position and attribute straight through (perspective-correct `Vec4`).
pub struct Pass;

impl VertexShader for Pass {
    type Vertex = Vert;
    type Varyings = Vec4;
    fn shade(&self, v: &Vert, _: VertexIds) -> VertexOutput<Vec4> {
        VertexOutput::new(v.pos, v.attr)
    }
}

/// Fragment shader: writes the interpolated attribute.
pub struct Interp;

impl FragmentShader for Interp {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(*f.varyings())
    }
}

/// Fragment shader: writes a constant colour.
pub struct Solid(pub Vec4);

impl FragmentShader for Solid {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, _: &Fragment<Vec4>) -> Option<Vec4> {
        Some(self.0)
    }
}

/// Fragment shader: writes a constant colour and declares it never discards (lets the merge
/// stage run stencil/depth tests, side effects included, before shading).
pub struct SolidNoDiscard(pub Vec4);

impl FragmentShader for SolidNoDiscard {
    type Varyings = Vec4;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, _: &Fragment<Vec4>) -> Option<Vec4> {
        Some(self.0)
    }
}

/// Fragment shader that discards everything.
pub struct DiscardAll;

impl FragmentShader for DiscardAll {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, _: &Fragment<Vec4>) -> Option<Vec4> {
        None
    }
}

/// A device with a small fixed number of workers (the test machine is small).
pub fn device() -> Device {
    Device::new(2).expect("device")
}

/// Pixel coordinates (x right, y down, in pixels of a `w` x `h` target) to NDC.
pub fn px_to_ndc(x: f32, y: f32, w: u32, h: u32) -> Vec2 {
    Vec2::new(x / w as f32 * 2.0 - 1.0, 1.0 - y / h as f32 * 2.0)
}

/// A vertex at pixel position (x, y), depth `z`, w = 1.
pub fn px_vert(x: f32, y: f32, z: f32, w: u32, h: u32, attr: Vec4) -> Vert {
    let n = px_to_ndc(x, y, w, h);
    Vert {
        pos: Vec4::new(n.x, n.y, z, 1.0),
        attr,
    }
}

/// Vertices of triangles given in pixel coordinates (depth 0.5, w = 1).
pub fn px_tris(tris: &[[[f32; 2]; 3]], w: u32, h: u32, attr: Vec4) -> Vec<Vert> {
    tris.iter()
        .flat_map(|t| t.iter().map(move |p| px_vert(p[0], p[1], 0.5, w, h, attr)))
        .collect()
}

/// The two triangles of an axis-aligned rectangle `[x0, x1) x [y0, y1)` in pixels (CCW on
/// screen).
pub fn px_rect(x0: f32, y0: f32, x1: f32, y1: f32) -> [[[f32; 2]; 3]; 2] {
    [
        [[x0, y0], [x0, y1], [x1, y1]],
        [[x0, y0], [x1, y1], [x1, y0]],
    ]
}

/// A full-screen quad (two triangles) at window depth `z`, attribute `attr`.
pub fn fullscreen(z: f32, attr: Vec4) -> Vec<Vert> {
    let c = |x: f32, y: f32| Vert {
        pos: Vec4::new(x, y, z, 1.0),
        attr,
    };
    vec![
        c(-1.0, -1.0),
        c(1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, 1.0),
    ]
}

/// Draws triangles given in pixel coordinates with a constant colour.
pub fn draw_px(
    device: &Device,
    targets: &mut RenderTargets,
    pipeline: &Pipeline,
    tris: &[[[f32; 2]; 3]],
    color: Vec4,
) -> DrawStats {
    let (w, h) = targets.size().expect("a bound target");
    let verts = px_tris(tris, w, h, color);
    device
        .draw(targets, pipeline, &Pass, &Solid(color), &Draw::new(&verts))
        .expect("draw")
}

/// The pipeline that adds 1/255 per fragment into an 8-bit target (a hit counter).
pub fn counting_pipeline() -> Pipeline {
    let mut p = Pipeline::default();
    p.targets[0].blend = Some(BlendState::ADDITIVE);
    p
}

/// The colour that adds one unit of an 8-bit unorm channel.
pub const ONE_UNIT: Vec4 = Vec4::new(1.0 / 255.0, 1.0 / 255.0, 1.0 / 255.0, 1.0 / 255.0);

/// Draws triangles (pixel coordinates) into a fresh R8 target with additive 1/255 blending:
/// each byte of the result counts the fragments written to the pixel.
pub fn hit_counts(w: u32, h: u32, tris: &[[[f32; 2]; 3]], pipeline: &Pipeline) -> Vec<u8> {
    let mut ct = ColorTarget::new(w, h, ColorFormat::R8Unorm).unwrap();
    let mut p = *pipeline;
    p.targets[0].blend = Some(BlendState::ADDITIVE);
    draw_px(
        &device(),
        &mut RenderTargets::new().color(&mut ct),
        &p,
        tris,
        ONE_UNIT,
    );
    r8(&ct)
}

/// The first channel's bytes of every pixel, row-major from the top row.
pub fn r8(t: &ColorTarget) -> Vec<u8> {
    let mut out = Vec::with_capacity((t.width() * t.height()) as usize);
    for y in 0..t.height() {
        for x in 0..t.width() {
            out.push(t.pixel_bytes(x, y)[0]);
        }
    }
    out
}

/// Renders a coverage mask as text (for assertion messages).
pub fn mask_to_string(w: u32, h: u32, f: impl Fn(u32, u32) -> char) -> String {
    let mut s = String::new();
    for y in 0..h {
        for x in 0..w {
            s.push(f(x, y));
        }
        s.push('\n');
    }
    s
}

/// xorshift64*: a tiny deterministic generator (tests must not depend on external crates).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: u32) -> u32 {
        (self.next_u64() % n as u64) as u32
    }
}

/// Reference coverage with the top-left rule, on the rasterizer's 1/256-pixel grid, written
/// from the rule's definition: a pixel centre is covered when it is strictly inside, or on a
/// top edge (horizontal, the triangle below it) or on a left edge (the triangle to its
/// right). `p` are vertex positions in 1/256 pixel units.
pub fn reference_covers(p: [(i64, i64); 3], px: i64, py: i64) -> bool {
    reference_covers_with(p, px, py, FillRule::TopLeft)
}

/// [`reference_covers`] for either fill rule: with `FillRule::BottomLeft` a horizontal edge
/// is owned when the triangle lies above it (smaller y) instead of below.
pub fn reference_covers_with(p: [(i64, i64); 3], px: i64, py: i64, rule: FillRule) -> bool {
    let cx = px * 256 + 128;
    let cy = py * 256 + 128;
    let cross = |a: (i64, i64), b: (i64, i64), c: (i64, i64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let area = cross(p[0], p[1], p[2]);
    if area == 0 {
        return false;
    }
    for i in 0..3 {
        let a = p[i];
        let b = p[(i + 1) % 3];
        let r = p[(i + 2) % 3];
        // Same sign as the third vertex: inside; zero: on the edge's line.
        let s = cross(a, b, (cx, cy)) * area.signum();
        if s < 0 {
            return false;
        }
        if s == 0 {
            let owned = if a.1 == b.1 {
                // Horizontal: a top edge when the triangle lies below it (greater y), or
                // for the bottom-left rule a bottom edge (the triangle above it).
                match rule {
                    FillRule::TopLeft => r.1 > a.1,
                    FillRule::BottomLeft => r.1 < a.1,
                }
            } else {
                // A left edge when the triangle's interior lies to its right: the third
                // vertex is right of the edge's line at the third vertex's height.
                let (dx, dy) = ((b.0 - a.0) as i128, (b.1 - a.1) as i128);
                // x of the line at y = r.y, compared with r.x (scaled by dy to stay exact).
                let lhs = (r.0 - a.0) as i128 * dy;
                let rhs = dx * (r.1 - a.1) as i128;
                if dy > 0 {
                    lhs > rhs
                } else {
                    lhs < rhs
                }
            };
            if !owned {
                return false;
            }
        }
    }
    true
}

/// Snaps pixel coordinates to the rasterizer's 1/256 grid.
pub fn snap(p: [f32; 2]) -> (i64, i64) {
    (
        (p[0] as f64 * 256.0).round() as i64,
        (p[1] as f64 * 256.0).round() as i64,
    )
}
