//! Robustness and fixed-function features: errors for invalid draws, topology edge cases,
//! lines and points, scissor, viewport, instancing, vertex shading counts, user clip
//! distances, culling and polygon modes.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::Vec4;
use protok::*;
use std::sync::atomic::{AtomicU64, Ordering};

const W: u32 = 64;
const H: u32 = 64;

fn drawn_set(ct: &ColorTarget) -> Vec<(u32, u32)> {
    let mut v = Vec::new();
    for y in 0..ct.height() {
        for x in 0..ct.width() {
            if ct.pixel_bytes(x, y)[0] != 0 {
                v.push((x, y));
            }
        }
    }
    v
}

fn target() -> ColorTarget {
    ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap()
}

fn tri_verts() -> Vec<Vert> {
    px_tris(&[[[4.0, 4.0], [4.0, 40.0], [40.0, 4.0]]], W, H, Vec4::ONE)
}

#[test]
fn out_of_range_indices_are_errors_naming_the_index() {
    let verts = tri_verts();
    let device = device();
    let mut ct = target();
    let idx = [0u32, 1, 7];
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts).indexed(Indices::U32(&idx)),
        )
        .unwrap_err();
    assert!(e.to_string().contains("index 7"), "{e}");
    let idx16 = [0u16, 1, 2, 0, 1, 300];
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts).indexed(Indices::U16(&idx16)),
        )
        .unwrap_err();
    assert!(e.to_string().contains("index 300"), "{e}");
    // In range by itself, out of range with the base vertex.
    let idx = [0u32, 1, 2];
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts).indexed(Indices::U32(&idx)).base_vertex(1),
        )
        .unwrap_err();
    assert!(e.to_string().contains("index 2"), "{e}");
    // Vertex and index ranges past their buffers.
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts).range(2, 5),
        )
        .unwrap_err();
    assert!(e.to_string().contains("2..7"), "{e}");
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts).indexed(Indices::U32(&idx)).range(1, 3),
        )
        .unwrap_err();
    assert!(e.to_string().contains("1..4"), "{e}");
    // Nothing was drawn by the failed draws, even the valid first triangle.
    assert!(drawn_set(&ct).is_empty());
}

#[test]
fn invalid_targets_are_errors() {
    let device = device();
    let verts = tri_verts();
    let draw = Draw::new(&verts);
    let mut c64 = ColorTarget::new(64, 64, ColorFormat::Rgba8Unorm).unwrap();
    let mut c32 = ColorTarget::new(32, 64, ColorFormat::Rgba8Unorm).unwrap();
    let mut d32 = DepthStencilTarget::new(64, 32, DepthFormat::D32Float).unwrap();
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut c64).color(&mut c32),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &draw,
        )
        .unwrap_err();
    assert!(e.to_string().contains("32x64"), "{e}");
    let e = device
        .draw(
            &mut RenderTargets::new().color(&mut c64).depth(&mut d32),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &draw,
        )
        .unwrap_err();
    assert!(e.to_string().contains("64x32"), "{e}");
    assert!(c64.read_rgba8().iter().all(|&b| b == 0), "nothing drawn");
    // No target at all.
    assert!(device
        .draw(
            &mut RenderTargets::new(),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &draw
        )
        .is_err());
    // Zero-size targets cannot be created.
    for (w, h) in [(0, 64), (64, 0), (0, 0)] {
        let e = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap_err();
        assert!(e.to_string().contains(&format!("{w}x{h}")), "{e}");
        assert!(DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).is_err());
    }
    // More than MAX_COLOR_TARGETS colour targets.
    let mut many: Vec<ColorTarget> = (0..MAX_COLOR_TARGETS + 1)
        .map(|_| ColorTarget::new(8, 8, ColorFormat::R8Unorm).unwrap())
        .collect();
    let mut rt = RenderTargets::new();
    for t in many.iter_mut() {
        rt = rt.color(t);
    }
    assert!(device
        .draw(
            &mut rt,
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::ONE),
            &draw
        )
        .is_err());
    // An invalid viewport is an error.
    let mut p = Pipeline::default();
    p.viewport = Some(Viewport {
        width: 0.0,
        ..Viewport::full(64, 64)
    });
    assert!(device
        .draw(
            &mut RenderTargets::new().color(&mut c64),
            &p,
            &Pass,
            &Solid(Vec4::ONE),
            &draw
        )
        .is_err());
}

/// Counts vertex shader invocations independently of `DrawStats`.
struct Counting<'a>(&'a AtomicU64);
impl VertexShader for Counting<'_> {
    type Vertex = Vert;
    type Varyings = Vec4;
    fn shade(&self, v: &Vert, _: VertexIds) -> VertexOutput<Vec4> {
        self.0.fetch_add(1, Ordering::Relaxed);
        VertexOutput::new(v.pos, v.attr)
    }
}

fn draw_counting(p: &Pipeline, draw: &Draw<Vert>) -> (DrawStats, u64) {
    let (st, calls, _) = draw_counting_on(&device(), p, draw);
    (st, calls)
}

/// [`draw_counting`] on `dev`, with the target drawn.
fn draw_counting_on(
    dev: &Device,
    p: &Pipeline,
    draw: &Draw<Vert>,
) -> (DrawStats, u64, ColorTarget) {
    let n = AtomicU64::new(0);
    let mut ct = target();
    let st = dev
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            p,
            &Counting(&n),
            &Solid(Vec4::ONE),
            draw,
        )
        .unwrap();
    (st, n.load(Ordering::Relaxed), ct)
}

/// Vertices that do not complete a primitive are ignored (not assembled, not shaded).
#[test]
fn incomplete_primitives_are_ignored() {
    let mut verts = px_tris(
        &[
            [[4.0, 4.0], [4.0, 20.0], [20.0, 4.0]],
            [[30.0, 30.0], [30.0, 50.0], [50.0, 30.0]],
        ],
        W,
        H,
        Vec4::ONE,
    );
    // A trailing vertex that would be garbage if used.
    verts.push(Vert {
        pos: Vec4::new(f32::NAN, 0.0, 0.0, 1.0),
        attr: Vec4::ONE,
    });
    let cases = [
        (Topology::TriangleList, 7, 2, 6),
        (Topology::TriangleList, 5, 1, 3),
        (Topology::TriangleList, 2, 0, 0),
        (Topology::LineList, 7, 3, 6),
        (Topology::LineStrip, 1, 0, 0),
        (Topology::PointList, 7, 7, 7),
        (Topology::TriangleStrip, 2, 0, 0),
        (Topology::TriangleStrip, 4, 2, 4),
        (Topology::TriangleFan, 2, 0, 0),
        (Topology::LineListWithAdjacency, 7, 1, 4),
        (Topology::TriangleListWithAdjacency, 7, 1, 6),
    ];
    for (topo, count, prims, shaded) in cases {
        let mut p = Pipeline::default();
        p.topology = topo;
        let (st, calls) = draw_counting(&p, &Draw::new(&verts).range(0, count));
        assert_eq!(st.primitives_in, prims, "{topo:?} count {count}");
        assert_eq!(st.vertices_shaded, shaded, "{topo:?} count {count}");
        assert_eq!(calls, shaded, "{topo:?} count {count}: shader calls");
    }
    // The same through an index buffer: 8 indices of a triangle list make 2 triangles.
    let idx = [0u32, 1, 2, 3, 4, 5, 6, 6];
    let (st, _) = draw_counting(
        &Pipeline::default(),
        &Draw::new(&verts).indexed(Indices::U32(&idx)),
    );
    assert_eq!(st.primitives_in, 2);
    assert_eq!(st.vertices_shaded, 6);
}

#[test]
fn empty_draws_are_ok_and_draw_nothing() {
    let verts = tri_verts();
    let none: [Vert; 0] = [];
    let no_idx: [u32; 0] = [];
    let device = device();
    let draws = [
        Draw::new(&none),
        Draw::new(&verts).range(1, 0),
        Draw::new(&verts).indexed(Indices::U32(&no_idx)),
        Draw::new(&verts).instances(0),
        Draw::new(&none).indexed(Indices::U16(&[])),
    ];
    for d in draws {
        let mut ct = target();
        let st = device
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &Pipeline::default(),
                &Pass,
                &Solid(Vec4::ONE),
                &d,
            )
            .unwrap();
        assert_eq!(st.raster.fragments_written, 0);
        assert_eq!(st.primitives_rasterized, 0);
        assert!(drawn_set(&ct).is_empty());
    }
}

fn draw_prims(p: &Pipeline, verts: &[Vert]) -> (ColorTarget, DrawStats) {
    let mut ct = target();
    let st = device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            p,
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(verts),
        )
        .unwrap();
    (ct, st)
}

fn pv(x: f32, y: f32) -> Vert {
    px_vert(x, y, 0.5, W, H, Vec4::ONE)
}

#[test]
fn lines_cover_the_expected_pixels() {
    let mut p = Pipeline::default();
    p.topology = Topology::LineList;
    // Horizontal, through pixel centres: row 10, columns 2..20 (end pixel excluded).
    let (ct, _) = draw_prims(&p, &[pv(2.5, 10.5), pv(20.5, 10.5)]);
    let want: Vec<_> = (2..20).map(|x| (x, 10)).collect();
    assert_eq!(drawn_set(&ct), want);
    // Reversed direction: the same row.
    let (ct, _) = draw_prims(&p, &[pv(20.5, 10.5), pv(2.5, 10.5)]);
    assert_eq!(drawn_set(&ct).len(), 18);
    assert!(drawn_set(&ct).iter().all(|&(_, y)| y == 10));
    // Vertical: column 7, rows 3..30.
    let (ct, _) = draw_prims(&p, &[pv(7.5, 3.5), pv(7.5, 30.5)]);
    let want: Vec<_> = (3..30).map(|y| (7, y)).collect();
    assert_eq!(drawn_set(&ct), want);
    // An x-major diagonal: exactly one pixel per column, next to the ideal line.
    let (a, b) = ((3.5f32, 5.25f32), (60.5f32, 40.75f32));
    let (ct, _) = draw_prims(&p, &[pv(a.0, a.1), pv(b.0, b.1)]);
    let set = drawn_set(&ct);
    for x in 3..60u32 {
        let col: Vec<_> = set.iter().filter(|&&(px, _)| px == x).collect();
        assert_eq!(col.len(), 1, "column {x}: {col:?}");
        let ideal = a.1 + (x as f32 + 0.5 - a.0) * (b.1 - a.1) / (b.0 - a.0);
        assert!((col[0].1 as f32 + 0.5 - ideal).abs() <= 0.5, "column {x}");
    }
    assert_eq!(set.len(), 57);
    // Width 3: three rows.
    p.raster.line_width = 3.0;
    let (ct, _) = draw_prims(&p, &[pv(2.5, 10.5), pv(20.5, 10.5)]);
    let want: Vec<_> = (9..12).flat_map(|y| (2..20).map(move |x| (x, y))).collect();
    let mut got = drawn_set(&ct);
    got.sort_by_key(|&(x, y)| (y, x));
    assert_eq!(got, want);
}

#[test]
fn points_cover_square_blocks() {
    let mut p = Pipeline::default();
    p.topology = Topology::PointList;
    p.raster.point_size = 4.0;
    // Centred on a pixel corner: pixels 8..12.
    let (ct, st) = draw_prims(&p, &[pv(10.0, 10.0)]);
    let want: Vec<_> = (8..12).flat_map(|y| (8..12).map(move |x| (x, y))).collect();
    assert_eq!(drawn_set(&ct), want);
    assert_eq!(st.raster.fragments_written, 16);
    // Centred on a pixel centre: the square [18.5, 22.5) covers pixels 18..22.
    let (ct, _) = draw_prims(&p, &[pv(20.5, 30.5)]);
    let want: Vec<_> = (28..32)
        .flat_map(|y| (18..22).map(move |x| (x, y)))
        .collect();
    assert_eq!(drawn_set(&ct), want);
    // Size 1 on a pixel centre: that pixel.
    p.raster.point_size = 1.0;
    let (ct, _) = draw_prims(&p, &[pv(5.5, 6.5), pv(40.5, 41.5)]);
    assert_eq!(drawn_set(&ct), vec![(5, 6), (40, 41)]);
    // A point whose centre is outside the view volume is dropped whole.
    p.raster.point_size = 8.0;
    let (ct, _) = draw_prims(&p, &[pv(-1.0, 10.0)]);
    assert!(drawn_set(&ct).is_empty());
}

#[test]
fn scissor_restricts_writes() {
    let verts = fullscreen(0.5, Vec4::ONE);
    for rect in [
        Rect {
            x: 10,
            y: 20,
            width: 15,
            height: 5,
        },
        Rect {
            x: 50,
            y: 60,
            width: 100,
            height: 100,
        },
        Rect {
            x: 0,
            y: 0,
            width: 1,
            height: 1,
        },
        Rect {
            x: 3,
            y: 3,
            width: 0,
            height: 10,
        },
        Rect {
            x: 70,
            y: 0,
            width: 10,
            height: 10,
        },
    ] {
        let mut p = Pipeline::default();
        p.scissor = Some(rect);
        let mut ds = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
        p.depth_stencil.depth_write = true;
        let mut ct = target();
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                &p,
                &Pass,
                &Solid(Vec4::ONE),
                &Draw::new(&verts),
            )
            .unwrap();
        for y in 0..H {
            for x in 0..W {
                let inside = x >= rect.x
                    && x < rect.x + rect.width
                    && y >= rect.y
                    && y < rect.y + rect.height;
                assert_eq!(ct.pixel_bytes(x, y)[0] != 0, inside, "{rect:?} ({x},{y})");
                assert_eq!(ds.depth(x, y) == 0.5, inside, "{rect:?} depth ({x},{y})");
            }
        }
    }
}

#[test]
fn viewport_maps_ndc_and_depth_range() {
    let mut p = Pipeline::default();
    p.viewport = Some(Viewport {
        x: 8.0,
        y: 4.0,
        width: 16.0,
        height: 8.0,
        min_depth: 0.25,
        max_depth: 0.75,
    });
    p.depth_stencil.depth_write = true;
    let mut ct = target();
    let mut ds = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
    // A full-screen quad at z = 0 maps to the viewport's rectangle and min depth.
    let verts = fullscreen(0.0, Vec4::ONE);
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
            &p,
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&verts),
        )
        .unwrap();
    for y in 0..H {
        for x in 0..W {
            let inside = (8..24).contains(&x) && (4..12).contains(&y);
            assert_eq!(ct.pixel_bytes(x, y)[0] != 0, inside, "({x},{y})");
            if inside {
                assert_eq!(ds.depth(x, y), 0.25);
            }
        }
    }
}

/// Each instance receives its instance id (from `first_instance`) and offsets a quad by it.
#[test]
fn instancing_passes_instance_ids() {
    struct Offset;
    impl VertexShader for Offset {
        type Vertex = Vert;
        type Varyings = Vec4;
        fn shade(&self, v: &Vert, ids: VertexIds) -> VertexOutput<Vec4> {
            // 16 pixels per instance (NDC 0.5 on a 64-pixel target), and the vertex id.
            let dx = ids.instance as f32 * 0.5;
            VertexOutput::new(
                v.pos + Vec4::new(dx, 0.0, 0.0, 0.0),
                Vec4::new(ids.instance as f32, ids.vertex as f32, 0.0, 1.0),
            )
        }
    }
    let quad = px_tris(&px_rect(0.0, 8.0, 8.0, 16.0), W, H, Vec4::ONE);
    let idx = [0u32, 1, 2, 3, 4, 5];
    let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    ct.clear(Vec4::splat(-1.0));
    let st = device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Offset,
            &Interp,
            &Draw::new(&quad)
                .indexed(Indices::U32(&idx))
                .instances(3)
                .first_instance(1),
        )
        .unwrap();
    assert_eq!(st.primitives_in, 6);
    assert_eq!(st.vertices_shaded, 18);
    for y in 0..H {
        for x in 0..W {
            let c = ct.pixel(x, y);
            let slot = x / 16;
            let want_inst = (1..4).contains(&slot) && x % 16 < 8 && (8..16).contains(&y);
            if want_inst {
                assert_eq!(c.x, slot as f32, "({x},{y}) instance id");
            } else {
                assert_eq!(c.x, -1.0, "({x},{y}) untouched");
            }
        }
    }
    // The vertex id is the index plus the base vertex (read from the provoking vertex).
    #[derive(Clone, Copy, Default, Varyings)]
    struct Id {
        #[flat]
        id: f32,
    }
    struct VertexId;
    impl VertexShader for VertexId {
        type Vertex = Vert;
        type Varyings = Id;
        fn shade(&self, v: &Vert, ids: VertexIds) -> VertexOutput<Id> {
            VertexOutput::new(
                v.pos,
                Id {
                    id: ids.vertex as f32,
                },
            )
        }
    }
    struct WriteId;
    impl FragmentShader for WriteId {
        type Varyings = Id;
        type Output = Vec4;
        fn shade(&self, f: &Fragment<Id>) -> Option<Vec4> {
            Some(Vec4::splat(f.varyings().id))
        }
    }
    let mut buf = vec![Vert::default(); 5];
    buf.extend(px_tris(
        &[[[0.0, 0.0], [0.0, 64.0], [64.0, 0.0]]],
        W,
        H,
        Vec4::ONE,
    ));
    let mut ct = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &VertexId,
            &WriteId,
            &Draw::new(&buf)
                .indexed(Indices::U16(&[1, 0, 2]))
                .base_vertex(5),
        )
        .unwrap();
    assert_eq!(ct.pixel(4, 4).x, 6.0, "index 1 + base vertex 5");
}

/// Indexed draws shade each referenced vertex once per instance, however often it is used;
/// unreferenced vertices are not shaded.
#[test]
fn indexed_draws_shade_each_unique_vertex_once() {
    let quad = [pv(4.0, 4.0), pv(4.0, 30.0), pv(30.0, 30.0), pv(30.0, 4.0)];
    let idx = [0u16, 1, 2, 0, 2, 3];
    let (st, calls) = draw_counting(
        &Pipeline::default(),
        &Draw::new(&quad).indexed(Indices::U16(&idx)),
    );
    assert_eq!((st.vertices_shaded, calls), (4, 4));
    let (st, calls) = draw_counting(
        &Pipeline::default(),
        &Draw::new(&quad).indexed(Indices::U16(&idx)).instances(3),
    );
    assert_eq!((st.vertices_shaded, calls), (12, 12));
    // A fan of 64 triangles over 66 vertices, each inner vertex used by 2-3 triangles.
    let mut ring = vec![pv(32.0, 32.0)];
    for k in 0..65 {
        let a = k as f32 / 64.0 * std::f32::consts::TAU;
        ring.push(pv(32.0 + 20.0 * a.cos(), 32.0 + 20.0 * a.sin()));
    }
    let idx: Vec<u32> = (0..64).flat_map(|k| [0, k + 1, k + 2]).collect();
    let (st, calls) = draw_counting(
        &Pipeline::default(),
        &Draw::new(&ring).indexed(Indices::U32(&idx)),
    );
    assert_eq!((st.vertices_shaded, calls), (66, 66));
    // Sparse references: 3 of 10 vertices.
    let mut sparse = vec![
        Vert {
            pos: Vec4::new(f32::NAN, 0.0, 0.0, 1.0),
            attr: Vec4::ONE
        };
        10
    ];
    sparse[0] = pv(4.0, 4.0);
    sparse[5] = pv(4.0, 30.0);
    sparse[9] = pv(30.0, 4.0);
    let idx = [9u32, 0, 5, 5, 0, 9];
    let (st, calls) = draw_counting(
        &Pipeline::default(),
        &Draw::new(&sparse).indexed(Indices::U32(&idx)),
    );
    assert_eq!((st.vertices_shaded, calls), (3, 3));
    assert_eq!(st.primitives_rasterized, 2);
}

/// A large indexed draw (its ids marked in several chunks, on both workers) shades exactly
/// the vertices its indices reference, at one thread and at two, and draws the same pixels.
#[test]
fn large_sparse_draws_shade_only_referenced_vertices() {
    // 300,000 ids: a fan, triangle t references vertices 0, 3t + 3 and 3t + 6 of 310,000,
    // so the multiples of 3 up to 300,003 are referenced (100,002 vertices); every other
    // vertex is a NaN that would poison a pixel if shaded and used.
    let tris = 100_000u32;
    let mut verts = vec![
        Vert {
            pos: Vec4::new(f32::NAN, 0.0, 0.0, 1.0),
            attr: Vec4::ONE
        };
        310_000
    ];
    for (k, v) in verts.iter_mut().enumerate().step_by(3) {
        let a = (k / 3) as f32 * 0.001;
        *v = pv(32.0 + 30.0 * a.cos(), 32.0 + 30.0 * a.sin());
    }
    verts[0] = pv(32.0, 32.0);
    let idx: Vec<u32> = (0..tris).flat_map(|t| [0, 3 * t + 3, 3 * t + 6]).collect();
    let draw = Draw::new(&verts).indexed(Indices::U32(&idx));
    let mut images = Vec::new();
    for threads in [1, 2] {
        let dev = Device::new(threads).unwrap();
        let (st, calls, ct) = draw_counting_on(&dev, &Pipeline::default(), &draw);
        assert_eq!(st.vertices_shaded, 100_002, "{threads} threads");
        assert_eq!(calls, 100_002, "{threads} threads");
        assert!(st.raster.fragments_written > 0, "{threads} threads");
        images.push(drawn_set(&ct));
    }
    assert_eq!(images[0], images[1]);
}

/// User clip distances: primitives are clipped where an interpolated distance is negative.
#[test]
fn user_clip_distances_clip() {
    struct Clipper {
        planes: u8,
    }
    impl VertexShader for Clipper {
        type Vertex = Vert;
        type Varyings = Vec4;
        fn shade(&self, v: &Vert, _: VertexIds) -> VertexOutput<Vec4> {
            let mut o = VertexOutput::new(v.pos, v.attr);
            // Plane 0 keeps x >= 0 (NDC), plane 1 keeps y <= 0.5 (NDC).
            o.clip_distances[0] = v.pos.x;
            o.clip_distances[1] = 0.5 * v.pos.w - v.pos.y;
            if self.planes == 0 {
                o.clip_distances[0] = -1.0;
            }
            o
        }
    }
    let verts = fullscreen(0.5, Vec4::ONE);
    for planes in 0..=2u8 {
        let mut p = Pipeline::default();
        p.raster.clip_distances = planes;
        let mut ct = target();
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &p,
                &Clipper { planes },
                &Solid(Vec4::ONE),
                &Draw::new(&verts),
            )
            .unwrap();
        for y in 0..H {
            for x in 0..W {
                let keep_x = planes < 1 || x >= 32;
                // NDC y <= 0.5 is rows 16 and below.
                let keep_y = planes < 2 || y >= 16;
                assert_eq!(
                    ct.pixel_bytes(x, y)[0] != 0,
                    keep_x && keep_y,
                    "{planes} planes ({x},{y})"
                );
            }
        }
    }
    // Lines are clipped too.
    let mut p = Pipeline::default();
    p.topology = Topology::LineList;
    p.raster.clip_distances = 1;
    let mut ct = target();
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &p,
            &Clipper { planes: 1 },
            &Solid(Vec4::ONE),
            &Draw::new(&[pv(2.5, 10.5), pv(60.5, 10.5)]),
        )
        .unwrap();
    let want: Vec<_> = (32..60).map(|x| (x, 10)).collect();
    assert_eq!(drawn_set(&ct), want);
}

#[test]
fn cull_modes_and_front_face() {
    // Left: CCW on screen; right: CW on screen.
    let ccw = [[2.0, 2.0], [2.0, 30.0], [30.0, 2.0]];
    let cw = [[34.0, 2.0], [62.0, 2.0], [34.0, 30.0]];
    let verts = px_tris(&[ccw, cw], W, H, Vec4::ONE);
    for front_face in [FrontFace::Ccw, FrontFace::Cw] {
        for cull in [
            CullMode::None,
            CullMode::Front,
            CullMode::Back,
            CullMode::FrontAndBack,
        ] {
            let mut p = Pipeline::default();
            p.raster.cull = cull;
            p.raster.front_face = front_face;
            let (ct, st) = draw_prims(&p, &verts);
            let ccw_front = front_face == FrontFace::Ccw;
            let keep = |front: bool| match cull {
                CullMode::None => true,
                CullMode::Front => !front,
                CullMode::Back => front,
                CullMode::FrontAndBack => false,
            };
            let left = ct.pixel_bytes(8, 8)[0] != 0;
            let right = ct.pixel_bytes(40, 8)[0] != 0;
            assert_eq!(
                left,
                keep(ccw_front),
                "{cull:?} {front_face:?} CCW triangle"
            );
            assert_eq!(
                right,
                keep(!ccw_front),
                "{cull:?} {front_face:?} CW triangle"
            );
            assert_eq!(
                st.primitives_rasterized,
                keep(ccw_front) as u64 + keep(!ccw_front) as u64
            );
        }
    }
    // Strips keep their winding: every triangle of a CCW strip is front-facing.
    let strip = [
        pv(2.0, 2.0),
        pv(2.0, 30.0),
        pv(30.0, 2.0),
        pv(30.0, 30.0),
        pv(58.0, 2.0),
        pv(58.0, 30.0),
    ];
    let mut p = Pipeline::default();
    p.topology = Topology::TriangleStrip;
    p.raster.cull = CullMode::Back;
    let (_, st) = draw_prims(&p, &strip);
    assert_eq!(
        st.primitives_rasterized, 4,
        "all strip triangles are front-facing"
    );
    p.raster.cull = CullMode::Front;
    let (_, st) = draw_prims(&p, &strip);
    assert_eq!(st.primitives_rasterized, 0);
    // Culling does not apply to lines.
    let mut p = Pipeline::default();
    p.raster.cull = CullMode::FrontAndBack;
    p.topology = Topology::LineList;
    let (ct, _) = draw_prims(&p, &[pv(2.5, 10.5), pv(20.5, 10.5)]);
    assert_eq!(drawn_set(&ct).len(), 18);

    // Front-facing as the fragment shader sees it.
    struct Facing;
    impl FragmentShader for Facing {
        type Varyings = Vec4;
        type Output = Vec4;
        fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
            Some(if f.front_facing() {
                Vec4::ONE
            } else {
                Vec4::new(0.5, 0.0, 0.0, 1.0)
            })
        }
    }
    let mut ct = target();
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Facing,
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(ct.pixel_bytes(8, 8)[0], 255);
    assert_eq!(ct.pixel_bytes(40, 8)[0], 128);
}

/// Wireframe draws only pixels along the edges; point mode only the vertices.
#[test]
fn polygon_mode_line_draws_only_edges() {
    let t = [[10.5f32, 10.5], [10.5, 50.5], [50.5, 10.5]];
    let verts = px_tris(&[t], W, H, Vec4::ONE);
    let (filled, _) = draw_prims(&Pipeline::default(), &verts);
    let mut p = Pipeline::default();
    p.raster.polygon_mode = PolygonMode::Line;
    let (wire, _) = draw_prims(&p, &verts);
    let set = drawn_set(&wire);
    // Distance from a pixel centre to the nearest edge.
    let seg = |p: (f32, f32), a: [f32; 2], b: [f32; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let t = (((p.0 - a[0]) * dx + (p.1 - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        ((p.0 - a[0] - t * dx).powi(2) + (p.1 - a[1] - t * dy).powi(2)).sqrt()
    };
    for &(x, y) in &set {
        let c = (x as f32 + 0.5, y as f32 + 0.5);
        let d = seg(c, t[0], t[1])
            .min(seg(c, t[1], t[2]))
            .min(seg(c, t[2], t[0]));
        assert!(d <= 1.0, "({x},{y}) is {d} px from every edge");
    }
    // The straight edges are complete: row 10 and column 10.
    for k in 11..50 {
        assert!(set.contains(&(k, 10)), "top edge pixel ({k}, 10)");
        assert!(set.contains(&(10, k)), "left edge pixel (10, {k})");
    }
    // The interior is empty.
    for &(x, y) in &[(15u32, 15u32), (20, 20), (25, 15), (15, 30)] {
        assert_eq!(wire.pixel_bytes(x, y)[0], 0, "interior ({x},{y})");
        assert_ne!(filled.pixel_bytes(x, y)[0], 0, "filled interior ({x},{y})");
    }
    assert!(set.len() < drawn_set(&filled).len() / 4);
    assert!(set.len() > 100);

    p.raster.polygon_mode = PolygonMode::Point;
    let (pts, _) = draw_prims(&p, &verts);
    assert_eq!(drawn_set(&pts), vec![(10, 10), (50, 10), (10, 50)]);
}

#[test]
fn rasterizer_discard_and_primitive_restart() {
    let verts = tri_verts();
    let mut p = Pipeline::default();
    p.rasterizer_discard = true;
    let (ct, st) = draw_prims(&p, &verts);
    assert_eq!(st.vertices_shaded, 3);
    assert_eq!(st.primitives_rasterized, 0);
    assert!(drawn_set(&ct).is_empty());

    // Restart splits a strip: without restart 0xFFFF would be an out-of-range index.
    let quad = [
        pv(2.0, 2.0),
        pv(2.0, 20.0),
        pv(20.0, 2.0),
        pv(40.0, 40.0),
        pv(40.0, 60.0),
        pv(60.0, 40.0),
    ];
    let idx = [0u16, 1, 2, 0xFFFF, 3, 4, 5];
    let mut p = Pipeline::default();
    p.topology = Topology::TriangleStrip;
    p.primitive_restart = true;
    let mut ct = target();
    let st = device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &p,
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&quad).indexed(Indices::U16(&idx)),
        )
        .unwrap();
    assert_eq!(st.primitives_in, 2);
    assert_ne!(ct.pixel_bytes(5, 5)[0], 0);
    assert_ne!(ct.pixel_bytes(45, 45)[0], 0);
    assert_eq!(ct.pixel_bytes(30, 30)[0], 0);
    p.primitive_restart = false;
    let mut ct = target();
    assert!(device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &p,
            &Pass,
            &Solid(Vec4::ONE),
            &Draw::new(&quad).indexed(Indices::U16(&idx))
        )
        .is_err());
}

/// Wireframe and point-mode primitives keep the facing of their polygon: a back-facing
/// triangle drawn as lines is back-facing in the fragment shader (Vulkan `FrontFacing`: "zero
/// if the fragment is considered to be part of a back-facing polygon primitive") and uses
/// the back stencil state.
#[test]
fn polygon_mode_line_keeps_the_polygon_facing() {
    struct Facing;
    impl FragmentShader for Facing {
        type Varyings = Vec4;
        type Output = Vec4;
        fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
            Some(if f.front_facing() {
                Vec4::ONE
            } else {
                Vec4::new(0.5, 0.0, 0.0, 1.0)
            })
        }
    }
    // CW on screen: back-facing with the default front face.
    let verts = px_tris(
        &[[[10.5, 10.5], [50.5, 10.5], [10.5, 50.5]]],
        W,
        H,
        Vec4::ONE,
    );
    let mut p = Pipeline::default();
    p.raster.polygon_mode = PolygonMode::Line;
    let mut ct = target();
    let mut ds = DepthStencilTarget::new(W, H, DepthFormat::D24UnormS8Uint).unwrap();
    p.depth_stencil.stencil = Some(StencilState {
        front: StencilFace {
            pass_op: StencilOp::Replace,
            ..Default::default()
        },
        back: StencilFace {
            pass_op: StencilOp::Invert,
            ..Default::default()
        },
        reference: 1,
        ..Default::default()
    });
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
            &p,
            &Pass,
            &Facing,
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(
        ct.pixel_bytes(20, 10)[0],
        128,
        "edge pixel of a back-facing triangle"
    );
    assert_eq!(ds.stencil(20, 10), 255, "back stencil op (invert of 0)");
}

/// Absurd point sizes and line widths must not crash the rasterizer (Vulkan clamps them to
/// the implementation's range).
#[test]
fn huge_point_sizes_and_line_widths_do_not_panic() {
    for size in [1.0e8f32, 1.0e12, f32::INFINITY] {
        let mut p = Pipeline::default();
        p.topology = Topology::PointList;
        p.raster.point_size = size;
        let (_, st) = draw_prims(&p, &[pv(32.0, 32.0)]);
        assert!(st.raster.fragments_written <= (W * H) as u64);
        let mut p = Pipeline::default();
        p.topology = Topology::LineList;
        p.raster.line_width = size;
        let (_, st) = draw_prims(&p, &[pv(2.0, 32.0), pv(60.0, 32.0)]);
        assert!(st.raster.fragments_written <= (W * H) as u64);
    }
}

/// Instance ids past u32::MAX: the draw returns (Ok or an error) instead of panicking.
#[test]
fn instance_id_overflow_does_not_panic() {
    let verts = tri_verts();
    let mut ct = target();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &Pipeline::default(),
                &Pass,
                &Solid(Vec4::ONE),
                &Draw::new(&verts).first_instance(u32::MAX).instances(2),
            )
            .map(|_| ())
    }));
    assert!(r.is_ok(), "draw panicked");
}

/// Adjacency topologies rasterize their main vertices only.
#[test]
fn adjacency_topologies_draw_the_main_vertices() {
    let far = pv(-500.0, -500.0);
    let tri = [pv(4.0, 4.0), pv(4.0, 40.0), pv(40.0, 4.0)];
    // Triangles with adjacency: 0, 2, 4 form the triangle.
    let mut p = Pipeline::default();
    p.topology = Topology::TriangleListWithAdjacency;
    let (adj, _) = draw_prims(&p, &[tri[0], far, tri[1], far, tri[2], far]);
    let (plain, _) = draw_prims(&Pipeline::default(), &tri);
    assert_eq!(drawn_set(&adj), drawn_set(&plain));
    assert!(!drawn_set(&plain).is_empty());
    // Lines with adjacency: 1-2 is the line.
    let mut p = Pipeline::default();
    p.topology = Topology::LineListWithAdjacency;
    let (adj, _) = draw_prims(&p, &[far, pv(2.5, 10.5), pv(20.5, 10.5), far]);
    let want: Vec<_> = (2..20).map(|x| (x, 10)).collect();
    assert_eq!(drawn_set(&adj), want);
}
