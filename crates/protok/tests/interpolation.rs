//! Interpolation: affine attributes, perspective-correct and screen-linear varyings, flat
//! varyings from the provoking vertex, and quad derivatives.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::{Vec2, Vec4};
use protok::*;

const W: u32 = 64;
const H: u32 = 64;
const UNWRITTEN: f32 = -1000.0;

/// Screen-space barycentrics (of vertices b and c) of point (x, y), in f64.
fn screen_bary(p: [(f64, f64); 3], x: f64, y: f64) -> (f64, f64) {
    let (a, b, c) = (p[0], p[1], p[2]);
    let det = (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
    let wb = ((x - a.0) * (c.1 - a.1) - (c.0 - a.0) * (y - a.1)) / det;
    let wc = ((b.0 - a.0) * (y - a.1) - (x - a.0) * (b.1 - a.1)) / det;
    (wb, wc)
}

fn covered(t: [[f32; 2]; 3], x: u32, y: u32) -> bool {
    reference_covers([snap(t[0]), snap(t[1]), snap(t[2])], x as i64, y as i64)
}

/// With w = 1 (or any constant w) an attribute is an affine function of the pixel position:
/// compare against the plane through the three vertices, at every pixel centre.
#[test]
fn affine_attributes_match_the_plane_equation() {
    let tris: [[[f32; 2]; 3]; 3] = [
        [[3.0, 2.0], [60.0, 10.0], [20.0, 61.0]],
        [[62.0, 62.0], [1.0, 40.5], [33.25, 0.75]],
        [[0.0, 0.0], [64.0, 0.0], [0.0, 64.0]],
    ];
    let attrs = [
        Vec4::new(0.0, 1.0, 0.25, -2.0),
        Vec4::new(1.0, 0.0, 0.75, 3.0),
        Vec4::new(0.5, 0.5, -1.0, 0.5),
    ];
    for t in tris {
        for clip_w in [1.0f32, 2.5] {
            let verts: Vec<Vert> = (0..3)
                .map(|i| {
                    let v = px_vert(t[i][0], t[i][1], 0.5, W, H, attrs[i]);
                    Vert {
                        pos: v.pos * clip_w,
                        attr: v.attr,
                    }
                })
                .collect();
            let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
            ct.clear(Vec4::splat(UNWRITTEN));
            device()
                .draw(
                    &mut RenderTargets::new().color(&mut ct),
                    &Pipeline::default(),
                    &Pass,
                    &Interp,
                    &Draw::new(&verts),
                )
                .unwrap();
            let p = t.map(|q| (q[0] as f64, q[1] as f64));
            for y in 0..H {
                for x in 0..W {
                    let got = ct.pixel(x, y);
                    if !covered(t, x, y) {
                        assert_eq!(got, Vec4::splat(UNWRITTEN), "({x}, {y}) outside");
                        continue;
                    }
                    let (wb, wc) = screen_bary(p, x as f64 + 0.5, y as f64 + 0.5);
                    for k in 0..4 {
                        let (a, b, c) =
                            (attrs[0][k] as f64, attrs[1][k] as f64, attrs[2][k] as f64);
                        let want = a + wb * (b - a) + wc * (c - a);
                        assert!(
                            (got[k] as f64 - want).abs() < 1e-5,
                            "{t:?} w={clip_w} pixel ({x}, {y}) channel {k}: {} vs {want}",
                            got[k]
                        );
                    }
                }
            }
        }
    }
}

#[derive(Clone, Copy, Default, Varyings)]
struct Both {
    persp: Vec2,
    #[noperspective]
    linear: Vec2,
}

/// Vertex: clip position and a 2D attribute given to both varyings.
struct BothVs;
impl VertexShader for BothVs {
    type Vertex = (Vec4, Vec2);
    type Varyings = Both;
    fn shade(&self, v: &(Vec4, Vec2), _: VertexIds) -> VertexOutput<Both> {
        VertexOutput::new(
            v.0,
            Both {
                persp: v.1,
                linear: v.1,
            },
        )
    }
}
struct BothFs;
impl FragmentShader for BothFs {
    type Varyings = Both;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Both>) -> Option<Vec4> {
        let v = f.varyings();
        Some(Vec4::new(v.persp.x, v.persp.y, v.linear.x, v.linear.y))
    }
}

/// Solves `P0 + s (P1 - P0) + t (P2 - P0) = lambda d` for (s, t): where the eye ray `d` meets
/// the plane of the triangle, in barycentrics.
fn ray_bary(p: [[f64; 3]; 3], d: [f64; 3]) -> (f64, f64) {
    let e1: [f64; 3] = std::array::from_fn(|k| p[1][k] - p[0][k]);
    let e2: [f64; 3] = std::array::from_fn(|k| p[2][k] - p[0][k]);
    let nd = [-d[0], -d[1], -d[2]];
    let r = [-p[0][0], -p[0][1], -p[0][2]];
    let det3 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
            + c[0] * (a[1] * b[2] - a[2] * b[1])
    };
    let det = det3(e1, e2, nd);
    (det3(r, e2, nd) / det, det3(e1, r, nd) / det)
}

/// A triangle on a plane receding from the viewer (w from 1 to 6): the perspective-correct
/// varying equals the value where the pixel's eye ray meets the plane, the
/// `#[noperspective]` one is linear in screen space, and window depth is linear in screen
/// space.
#[test]
fn perspective_correct_and_noperspective_interpolation() {
    let screen: [[f32; 2]; 3] = [[2.0, 60.0], [62.0, 58.0], [30.0, 3.0]];
    let ws = [1.0f32, 1.5, 6.0];
    let zs = [0.1f32, 0.4, 0.9];
    let uv = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 1.0),
    ];
    for order in [[0usize, 1, 2], [2, 1, 0], [1, 0, 2]] {
        let verts: Vec<(Vec4, Vec2)> = order
            .iter()
            .map(|&i| {
                let n = px_to_ndc(screen[i][0], screen[i][1], W, H);
                let w = ws[i];
                (Vec4::new(n.x * w, n.y * w, zs[i] * w, w), uv[i])
            })
            .collect();
        let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
        ct.clear(Vec4::splat(UNWRITTEN));
        let mut ds = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
        let mut p = Pipeline::default();
        p.depth_stencil.depth_write = true;
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                &p,
                &BothVs,
                &BothFs,
                &Draw::new(&verts),
            )
            .unwrap();

        // Eye-space vertices: the ray through NDC (nx, ny) is (nx, ny, 1).
        let eye: [[f64; 3]; 3] = std::array::from_fn(|i| {
            let n = px_to_ndc(screen[i][0], screen[i][1], W, H);
            let w = ws[i] as f64;
            [n.x as f64 * w, n.y as f64 * w, w]
        });
        let scr = screen.map(|q| (q[0] as f64, q[1] as f64));
        let mut max_gap = 0.0f64;
        let mut n = 0;
        for y in 0..H {
            for x in 0..W {
                let got = ct.pixel(x, y);
                if !covered(screen, x, y) {
                    assert_eq!(got, Vec4::splat(UNWRITTEN), "({x}, {y}) outside");
                    continue;
                }
                n += 1;
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let nx = cx / W as f64 * 2.0 - 1.0;
                let ny = 1.0 - cy / H as f64 * 2.0;
                let (s, t) = ray_bary(eye, [nx, ny, 1.0]);
                let (lb, lc) = screen_bary(scr, cx, cy);
                let want_p = (s, t); // uv of vertices 1 and 2 are (1,0) and (0,1)
                let want_l = (lb, lc);
                let tol = 2e-5;
                assert!(
                    (got.x as f64 - want_p.0).abs() < tol,
                    "({x},{y}) persp u {} vs {}",
                    got.x,
                    want_p.0
                );
                assert!(
                    (got.y as f64 - want_p.1).abs() < tol,
                    "({x},{y}) persp v {} vs {}",
                    got.y,
                    want_p.1
                );
                assert!(
                    (got.z as f64 - want_l.0).abs() < tol,
                    "({x},{y}) linear u {} vs {}",
                    got.z,
                    want_l.0
                );
                assert!(
                    (got.w as f64 - want_l.1).abs() < tol,
                    "({x},{y}) linear v {} vs {}",
                    got.w,
                    want_l.1
                );
                let want_z =
                    zs[0] as f64 + lb * (zs[1] - zs[0]) as f64 + lc * (zs[2] - zs[0]) as f64;
                let z = ds.depth(x, y) as f64;
                assert!((z - want_z).abs() < 1e-5, "({x},{y}) depth {z} vs {want_z}");
                max_gap = max_gap.max((want_p.0 - want_l.0).abs());
            }
        }
        assert!(n > 1000, "{n} pixels");
        assert!(max_gap > 0.1, "the test needs real perspective ({max_gap})");
    }
}

/// A `#[noperspective]` varying stays linear in screen space over the whole projected
/// triangle when the triangle is clipped by the near plane (vertices with w > 0 but z < 0).
/// Vulkan: "the value of t used to obtain the output value ... will be adjusted to produce
/// results that vary linearly in framebuffer space".
#[test]
fn noperspective_survives_near_plane_clipping() {
    let screen: [[f32; 2]; 3] = [[4.0, 60.0], [60.0, 56.0], [30.0, 4.0]];
    let ws = [0.5f32, 2.0, 4.0];
    // Vertex 0 is in front of the eye but before the near plane (z < 0).
    let zs = [-0.6f32, 0.5, 0.5];
    let uv = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 1.0),
    ];
    let verts: Vec<(Vec4, Vec2)> = (0..3)
        .map(|i| {
            let n = px_to_ndc(screen[i][0], screen[i][1], W, H);
            let w = ws[i];
            (Vec4::new(n.x * w, n.y * w, zs[i] * w, w), uv[i])
        })
        .collect();
    let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    ct.clear(Vec4::splat(UNWRITTEN));
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &BothVs,
            &BothFs,
            &Draw::new(&verts),
        )
        .unwrap();
    let scr = screen.map(|q| (q[0] as f64, q[1] as f64));
    let mut n = 0;
    let mut worst = 0.0f64;
    for y in 0..H {
        for x in 0..W {
            let got = ct.pixel(x, y);
            if got.x == UNWRITTEN {
                continue;
            }
            n += 1;
            let (lb, lc) = screen_bary(scr, x as f64 + 0.5, y as f64 + 0.5);
            worst = worst
                .max((got.z as f64 - lb).abs())
                .max((got.w as f64 - lc).abs());
        }
    }
    assert!(n > 200, "part of the triangle is visible ({n} pixels)");
    assert!(worst < 1e-4, "noperspective values off by up to {worst}");
}

#[derive(Clone, Copy, Default, Varyings)]
struct FlatV {
    #[flat]
    id: Vec4,
    smooth: f32,
}
struct FlatVs;
impl VertexShader for FlatVs {
    type Vertex = (Vec4, f32);
    type Varyings = FlatV;
    fn shade(&self, v: &(Vec4, f32), _: VertexIds) -> VertexOutput<FlatV> {
        VertexOutput::new(
            v.0,
            FlatV {
                id: Vec4::splat(v.1),
                smooth: v.1,
            },
        )
    }
}
struct FlatFs;
impl FragmentShader for FlatFs {
    type Varyings = FlatV;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<FlatV>) -> Option<Vec4> {
        let v = f.varyings();
        Some(Vec4::new(v.id.x, v.id.w, v.smooth, 1.0))
    }
}

fn draw_flat(verts: &[(Vec4, f32)], pipeline: &Pipeline) -> ColorTarget {
    let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    ct.clear(Vec4::splat(UNWRITTEN));
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            pipeline,
            &FlatVs,
            &FlatFs,
            &Draw::new(verts),
        )
        .unwrap();
    ct
}

fn pv(x: f32, y: f32, value: f32) -> (Vec4, f32) {
    let n = px_to_ndc(x, y, W, H);
    (Vec4::new(n.x, n.y, 0.5, 1.0), value)
}

/// `#[flat]` takes the provoking (first) vertex's value in lists, for either winding and
/// after clipping; smooth varyings of the same struct still interpolate.
#[test]
fn flat_varyings_take_the_provoking_vertex() {
    let verts = vec![
        // CCW on screen.
        pv(2.0, 2.0, 10.0),
        pv(2.0, 30.0, 11.0),
        pv(30.0, 2.0, 12.0),
        // CW on screen (the rasterizer reorders b and c internally).
        pv(62.0, 34.0, 20.0),
        pv(34.0, 34.0, 21.0),
        pv(62.0, 62.0, 22.0),
        // Provoking vertex last in screen order.
        pv(60.0, 30.0, 30.0),
        pv(34.0, 2.0, 31.0),
        pv(60.0, 2.0, 32.0),
    ];
    let ct = draw_flat(&verts, &Pipeline::default());
    let mut seen = [0usize; 3];
    for y in 0..H {
        for x in 0..W {
            let c = ct.pixel(x, y);
            if c.x == UNWRITTEN {
                continue;
            }
            let k = ((c.x - 10.0) / 10.0).round() as usize;
            assert!(k < 3, "({x},{y}) {c}");
            assert_eq!(c.x, 10.0 * (k + 1) as f32, "({x},{y})");
            assert_eq!(c.y, c.x, "all lanes of the flat vector");
            seen[k] += 1;
            // The smooth varying interpolates between the triangle's values.
            assert!(
                c.z >= c.x - 1e-4 && c.z <= c.x + 2.0 + 1e-4,
                "({x},{y}) smooth {}",
                c.z
            );
        }
    }
    assert!(seen.iter().all(|&n| n > 50), "{seen:?}");

    // Clipped: vertex 0 lies behind the near plane, so the polygon that is rasterized does
    // not contain it; its flat value must still be used.
    let mut verts = vec![
        pv(10.0, 10.0, 5.0),
        pv(60.0, 10.0, 6.0),
        pv(10.0, 60.0, 7.0),
    ];
    verts[0].0.z = -0.5;
    let ct = draw_flat(&verts, &Pipeline::default());
    let drawn: Vec<Vec4> = ct
        .read_linear()
        .into_iter()
        .filter(|c| c.x != UNWRITTEN)
        .collect();
    assert!(drawn.len() > 100);
    assert!(
        drawn.iter().all(|c| c.x == 5.0 && c.y == 5.0),
        "clipped flat"
    );

    // Lines: the first vertex of each segment.
    let mut p = Pipeline::default();
    p.topology = Topology::LineStrip;
    let verts = vec![pv(4.5, 8.5, 1.0), pv(50.5, 8.5, 2.0), pv(50.5, 50.5, 3.0)];
    let ct = draw_flat(&verts, &p);
    assert_eq!(ct.pixel(20, 8).x, 1.0);
    assert_eq!(ct.pixel(50, 30).x, 2.0);

    // Fans: triangle i is (i + 1, i + 2, 0), provoking vertex i + 1 (Vulkan).
    let mut p = Pipeline::default();
    p.topology = Topology::TriangleFan;
    let verts = vec![
        pv(32.0, 32.0, 0.0),
        pv(62.0, 32.0, 1.0),
        pv(32.0, 2.0, 2.0),
        pv(2.0, 32.0, 3.0),
    ];
    let ct = draw_flat(&verts, &p);
    assert_eq!(ct.pixel(40, 24).x, 1.0, "fan triangle 0");
    assert_eq!(ct.pixel(24, 24).x, 2.0, "fan triangle 1");
}

/// Triangle strips: triangle i of a strip is made of vertices i, i+1, i+2 and its provoking
/// vertex is vertex i (Vulkan `VK_PROVOKING_VERTEX_MODE_FIRST_VERTEX`, OpenGL's first-vertex
/// convention), which input.rs claims to follow.
#[test]
fn flat_in_triangle_strips_takes_vertex_i() {
    let mut p = Pipeline::default();
    p.topology = Topology::TriangleStrip;
    let verts = vec![
        pv(4.0, 4.0, 0.0),
        pv(4.0, 60.0, 1.0),
        pv(60.0, 4.0, 2.0),
        pv(60.0, 60.0, 3.0),
    ];
    let ct = draw_flat(&verts, &p);
    assert_eq!(ct.pixel(10, 10).x, 0.0, "strip triangle 0 (0, 1, 2)");
    assert_eq!(ct.pixel(54, 54).x, 1.0, "strip triangle 1 (1, 2, 3)");
}

/// Derivatives across the 2x2 quad of a varying `u = x / 8`, `v = y / 4`: ddx u = 1/8,
/// ddy u = 0, ddx v = 0, ddy v = 1/4 everywhere, including partly covered quads.
#[test]
fn derivatives_of_screen_linear_varyings() {
    struct Deriv {
        mode: u8,
    }
    impl FragmentShader for Deriv {
        type Varyings = Vec4;
        type Output = Vec4;
        fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
            let (dx, dy) = match self.mode {
                0 => (f.ddx(), f.ddy()),
                1 => f.derivatives_of(|g| *g.varyings()),
                _ => f.derivatives_coarse_of(|g| *g.varyings()),
            };
            Some(Vec4::new(dx.x, dy.x, dx.y, dy.y))
        }
    }
    let t: [[f32; 2]; 3] = [[3.0, 5.0], [61.0, 17.0], [13.0, 58.0]];
    let verts: Vec<Vert> = t
        .iter()
        .map(|p| {
            px_vert(
                p[0],
                p[1],
                0.5,
                W,
                H,
                Vec4::new(p[0] / 8.0, p[1] / 4.0, 0.0, 0.0),
            )
        })
        .collect();
    for mode in 0..3 {
        let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
        ct.clear(Vec4::splat(UNWRITTEN));
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &Pipeline::default(),
                &Pass,
                &Deriv { mode },
                &Draw::new(&verts),
            )
            .unwrap();
        let mut n = 0;
        for y in 0..H {
            for x in 0..W {
                let c = ct.pixel(x, y);
                if !covered(t, x, y) {
                    assert_eq!(c.x, UNWRITTEN);
                    continue;
                }
                n += 1;
                let want = Vec4::new(0.125, 0.0, 0.0, 0.25);
                assert!(
                    (c - want).abs().max_element() < 1e-5,
                    "mode {mode} ({x},{y}): {c}"
                );
            }
        }
        assert!(n > 1000);
    }
}

/// `Fragment::position()` is the pixel centre and window depth; the barycentrics sum to 1
/// and reproduce the interpolated varying.
#[test]
fn fragment_position_and_barycentrics() {
    struct Pos;
    impl FragmentShader for Pos {
        type Varyings = Vec4;
        type Output = [Vec4; 2];
        fn shade(&self, f: &Fragment<Vec4>) -> Option<[Vec4; 2]> {
            let p = f.position();
            let b = f.barycentric();
            let (px, py) = f.pixel();
            Some([
                Vec4::new(p.x - px as f32, p.y - py as f32, p.z, p.w),
                Vec4::new(b.x + b.y + b.z, f.varyings().x, b.y, b.z),
            ])
        }
    }
    let t: [[f32; 2]; 3] = [[1.0, 1.0], [63.0, 9.0], [20.0, 63.0]];
    let zs = [0.2f32, 0.6, 0.8];
    let verts: Vec<Vert> = (0..3)
        .map(|i| {
            px_vert(
                t[i][0],
                t[i][1],
                zs[i],
                W,
                H,
                Vec4::new(i as f32, 0.0, 0.0, 0.0),
            )
        })
        .collect();
    let mut c0 = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    let mut c1 = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    c0.clear(Vec4::splat(UNWRITTEN));
    device()
        .draw(
            &mut RenderTargets::new().color(&mut c0).color(&mut c1),
            &Pipeline::default(),
            &Pass,
            &Pos,
            &Draw::new(&verts),
        )
        .unwrap();
    let scr = t.map(|q| (q[0] as f64, q[1] as f64));
    for y in 0..H {
        for x in 0..W {
            let a = c0.pixel(x, y);
            if a.x == UNWRITTEN {
                continue;
            }
            let b = c1.pixel(x, y);
            assert_eq!((a.x, a.y), (0.5, 0.5), "pixel centre");
            assert!((a.w - 1.0).abs() < 1e-6, "1/w {}", a.w);
            let (lb, lc) = screen_bary(scr, x as f64 + 0.5, y as f64 + 0.5);
            let want_z = zs[0] as f64 + lb * (zs[1] - zs[0]) as f64 + lc * (zs[2] - zs[0]) as f64;
            assert!((a.z as f64 - want_z).abs() < 1e-5, "({x},{y}) z");
            assert!((b.x - 1.0).abs() < 1e-5, "barycentrics sum");
            assert!((b.z as f64 - lb).abs() < 1e-5 && (b.w as f64 - lc).abs() < 1e-5);
            assert!(
                (b.y - (b.z + 2.0 * b.w)).abs() < 1e-5,
                "varying = bary . values"
            );
        }
    }
}

/// Checks every quad it shades: `Quad::lanes` of a field gives the lanes of the quad's
/// varyings bit for bit.
struct LanesCheck {
    quads: std::sync::atomic::AtomicU64,
    planar: std::sync::atomic::AtomicU64,
    mismatches: std::sync::atomic::AtomicU64,
}

impl FragmentShader for LanesCheck {
    type Varyings = Vec4;
    type Output = Vec4;
    const QUAD_SOURCE: bool = true;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(*f.varyings())
    }
    fn shade_quad(&self, quad: &Quad<Vec4>, live: u8) -> [Option<Vec4>; 4] {
        use std::sync::atomic::Ordering::Relaxed;
        let v = quad.varyings;
        let bits = |x: f32| x.to_bits();
        let mut same = true;
        let all = quad.lanes(|v| *v);
        let xy = quad.lanes(|v| v.truncate().truncate());
        let w = quad.lanes(|v| v.w);
        for l in 0..4 {
            for k in 0..4 {
                same &= bits(all[k][l]) == bits(v[l][k]);
            }
            same &= bits(xy[0][l]) == bits(v[l].x) && bits(xy[1][l]) == bits(v[l].y);
            same &= bits(w[l]) == bits(v[l].w);
        }
        self.quads.fetch_add(1, Relaxed);
        match quad.source {
            Some(s) if s.planar => _ = self.planar.fetch_add(1, Relaxed),
            Some(_) => {}
            None => same = false,
        }
        if !same {
            self.mismatches.fetch_add(1, Relaxed);
        }
        let mut out = [None; 4];
        for (l, o) in out.iter_mut().enumerate() {
            if live & (1 << l) != 0 {
                *o = Some(v[l]);
            }
        }
        out
    }
}

/// The rasterizer's quads carry what their varyings were interpolated from: for triangles
/// with and without perspective (equal 1/w at the vertices takes the plane equations), for
/// both origins, `Quad::lanes` agrees with the per-lane varyings bit for bit.
#[test]
fn quad_lanes_match_the_lanes_varyings() {
    let tris: [[[f32; 2]; 3]; 3] = [
        [[3.0, 2.0], [60.0, 10.0], [20.0, 61.0]],
        [[62.0, 62.0], [1.0, 40.5], [33.25, 0.75]],
        [[10.0, 30.0], [12.0, 31.5], [11.0, 33.0]],
    ];
    let attrs = [
        Vec4::new(0.0, 1.0, 0.25, -2.0),
        Vec4::new(3.0, -0.5, 0.75, 3.0),
        Vec4::new(0.5, 2.5, -1.0, 0.5),
    ];
    for fill_rule in [FillRule::TopLeft, FillRule::BottomLeft] {
        for ws in [[1.0f32; 3], [1.0, 2.5, 0.4]] {
            let verts: Vec<Vert> = tris
                .iter()
                .flat_map(|t| {
                    (0..3).map(move |i| {
                        let v = px_vert(t[i][0], t[i][1], 0.5, W, H, attrs[i]);
                        Vert {
                            pos: v.pos * ws[i],
                            attr: v.attr,
                        }
                    })
                })
                .collect();
            let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
            let mut p = Pipeline::default();
            p.raster.fill_rule = fill_rule;
            let fs = LanesCheck {
                quads: Default::default(),
                planar: Default::default(),
                mismatches: Default::default(),
            };
            device()
                .draw(
                    &mut RenderTargets::new().color(&mut ct),
                    &p,
                    &Pass,
                    &fs,
                    &Draw::new(&verts),
                )
                .unwrap();
            let (quads, bad) = (fs.quads.into_inner(), fs.mismatches.into_inner());
            assert!(quads > 500, "{fill_rule:?} w {ws:?}: {quads} quads");
            // Equal 1/w: every quad from plane equations; else from the vertices.
            let planar = fs.planar.into_inner();
            let want = if ws == [1.0; 3] { quads } else { 0 };
            assert_eq!(planar, want, "{fill_rule:?} w {ws:?}: planar quads");
            assert_eq!(
                bad, 0,
                "{fill_rule:?} w {ws:?}: {bad} of {quads} quads differ"
            );
        }
    }
}
