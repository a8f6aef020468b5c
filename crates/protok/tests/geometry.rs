//! The geometry stage and stream output: primitives deleted and multiplied in order,
//! adjacency built from meshes, silhouettes, captured contents against CPU references,
//! overflow, rasterizer discard, draw-auto and the GPGPU loop.
mod common;

use common::*;
use protok::glam::{Mat4, Vec3, Vec4};
use protok::*;
use std::collections::BTreeSet;

/// Emits its input triangle unchanged.
struct PassThrough;
impl GeometryShader for PassThrough {
    type In = Vec4;
    type Out = Vec4;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 3;
    fn shade(&self, p: &GeometryInput<Vec4>, out: &mut GeometryEmitter<Vec4>) {
        for i in 0..3 {
            out.emit(*p.vertex(i));
        }
    }
}

/// Emits nothing.
struct Delete;
impl GeometryShader for Delete {
    type In = Vec4;
    type Out = Vec4;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 3;
    fn shade(&self, _: &GeometryInput<Vec4>, _: &mut GeometryEmitter<Vec4>) {}
}

/// Emits `K` copies of its triangle, copy j shifted by j/8 in x and tagged (prim id, j).
struct Copies<const K: usize>;
impl<const K: usize> GeometryShader for Copies<K> {
    type In = Vec4;
    type Out = Vec4;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 3 * K;
    fn shade(&self, p: &GeometryInput<Vec4>, out: &mut GeometryEmitter<Vec4>) {
        for j in 0..K {
            for i in 0..3 {
                let v = p.vertex(i);
                let pos = v.position + Vec4::new(j as f32 / 8.0, 0.0, 0.0, 0.0);
                let tag = Vec4::new(p.primitive_id as f32, j as f32, i as f32, 0.0);
                out.emit(VertexOutput::new(pos, tag));
            }
            out.end_primitive();
        }
    }
}

fn rgba(w: u32, h: u32) -> ColorTarget {
    let mut t = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    t.clear(Vec4::new(0.0, 0.0, 0.0, 1.0));
    t
}

/// A band of random triangles in clip space.
fn random_tris(n: usize, seed: u64) -> Vec<Vert> {
    let mut r = Rng::new(seed);
    (0..3 * n)
        .map(|_| Vert {
            pos: Vec4::new(
                r.range(-1.0, 1.0),
                r.range(-1.0, 1.0),
                r.range(0.0, 1.0),
                1.0,
            ),
            attr: Vec4::new(r.f32(), r.f32(), r.f32(), 1.0),
        })
        .collect()
}

#[test]
fn pass_through_geometry_draws_the_same_image_and_empty_geometry_draws_nothing() {
    let d = device();
    let tris = random_tris(200, 1);
    let mut plain = rgba(96, 64);
    let s0 = d
        .draw(
            &mut RenderTargets::new().color(&mut plain),
            &Pipeline::default(),
            &Pass,
            &Interp,
            &Draw::new(&tris),
        )
        .unwrap();
    let mut gs = rgba(96, 64);
    let s1 = d
        .draw_geometry(
            &mut RenderTargets::new().color(&mut gs),
            &Pipeline::default(),
            &Pass,
            &PassThrough,
            &Interp,
            &Draw::new(&tris),
        )
        .unwrap();
    assert_eq!(plain.read_rgba8(), gs.read_rgba8());
    assert_eq!(s1.geometry_invocations, 200);
    assert_eq!(s1.geometry_primitives, 200);
    assert_eq!(s0.raster, s1.raster);

    let mut none = rgba(96, 64);
    let before = none.read_rgba8();
    let s2 = d
        .draw_geometry(
            &mut RenderTargets::new().color(&mut none),
            &Pipeline::default(),
            &Pass,
            &Delete,
            &Interp,
            &Draw::new(&tris),
        )
        .unwrap();
    assert_eq!((s2.geometry_invocations, s2.geometry_primitives), (200, 0));
    assert_eq!(
        (s2.primitives_rasterized, s2.raster.fragments_written),
        (0, 0)
    );
    assert_eq!(none.read_rgba8(), before);
}

#[test]
fn k_copies_per_primitive_come_out_k_times_as_many_in_order() {
    let d = device();
    let tris = random_tris(500, 2);
    let mut buf = StreamBuffer::new(3 * 4 * 500).unwrap();
    let mut so = StreamOutput::new().buffer(&mut buf, |v: &VertexOutput<Vec4>| v.varyings);
    let mut target = rgba(64, 64);
    let st = d
        .draw_geometry_stream(
            &mut RenderTargets::new().color(&mut target),
            &Pipeline::default(),
            &Pass,
            &Copies::<4>,
            &Interp,
            &Draw::new(&tris),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(st.geometry_primitives, 2000);
    assert_eq!(st.stream.primitives_written, 2000);
    assert!(st.raster.fragments_written > 0);
    // Input primitive order, then emission order, then vertex order.
    let expected: Vec<Vec4> = (0..500)
        .flat_map(|p| {
            (0..4).flat_map(move |j| {
                (0..3).map(move |i| Vec4::new(p as f32, j as f32, i as f32, 0.0))
            })
        })
        .collect();
    assert_eq!(buf.vertices(), &expected[..]);
}

#[test]
fn geometry_output_is_identical_for_any_thread_count() {
    let mut tris = random_tris(3000, 3);
    for v in tris.iter_mut() {
        v.attr.w = 0.5;
    }
    let run = |d: Device| {
        let mut t = rgba(128, 96);
        let mut buf = StreamBuffer::new(3 * 3 * 3000).unwrap();
        let mut so =
            StreamOutput::new().buffer(&mut buf, |v: &VertexOutput<Vec4>| (v.position, v.varyings));
        d.draw_geometry_stream(
            &mut RenderTargets::new().color(&mut t),
            &blend_pipeline(),
            &Pass,
            &Copies::<3>,
            &Interp,
            &Draw::new(&tris),
            &mut so,
        )
        .unwrap();
        drop(so);
        (t.read_rgba8(), buf.vertices().to_vec())
    };
    // The stages in turn, then overlapped (the default: the calling thread and the idle
    // workers share the front-end chunks, which land in chunk order) at 1, 2 and 3 threads.
    let base = run(Device::new(1).unwrap().with_overlap(false));
    for threads in [1, 2, 3] {
        let d = Device::new(threads).unwrap();
        assert!(d.overlap());
        assert!(run(d) == base, "{threads} threads");
    }
}

/// A pipeline whose result depends on the order of overlapping primitives.
fn blend_pipeline() -> Pipeline {
    let mut p = Pipeline::default();
    p.targets[0].blend = Some(BlendState::ALPHA);
    p
}

// ---------------------------------------------------------------------------------------
// Adjacency

/// A cube of half-size 1: 4 vertices per face (split for normals), 2 triangles per face,
/// counter-clockwise seen from outside.
fn cube() -> (Vec<Vec3>, Vec<u32>) {
    let mut p = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let u = Vec3::from_array(std::array::from_fn(|k| (k == (axis + 1) % 3) as i32 as f32));
            let v = n.cross(u);
            let b = p.len() as u32;
            for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                p.push(n + s * u + t * v);
            }
            idx.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
        }
    }
    (p, idx)
}

/// A UV sphere with duplicated seam and pole vertices (welded only by position).
fn sphere(rings: u32, segs: u32) -> (Vec<Vec3>, Vec<u32>) {
    let mut p = Vec::new();
    for r in 0..=rings {
        for s in 0..=segs {
            let th = std::f32::consts::PI * r as f32 / rings as f32;
            let ph = std::f32::consts::TAU * (s % segs) as f32 / segs as f32;
            p.push(if r == 0 {
                Vec3::Y
            } else if r == rings {
                -Vec3::Y
            } else {
                Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin())
            });
        }
    }
    let mut idx = Vec::new();
    let at = |r: u32, s: u32| r * (segs + 1) + s;
    for r in 0..rings {
        for s in 0..segs {
            let (a, b, c, d) = (at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1));
            if r != 0 {
                idx.extend_from_slice(&[a, b, d]);
            }
            if r != rings - 1 {
                idx.extend_from_slice(&[d, b, c]);
            }
        }
    }
    (p, idx)
}

fn key(p: Vec3) -> [i64; 3] {
    p.to_array().map(|x| (x as f64 * 1e5).round() as i64)
}

/// Checks that every adjacent vertex is the third vertex of the one other triangle sharing
/// the edge, on a closed mesh. Returns, per (triangle, edge), the neighbour triangle.
fn check_closed_adjacency(p: &[Vec3], idx: &[u32], adj: &[u32]) -> Vec<usize> {
    assert_eq!(adj.len(), 2 * idx.len());
    let tris: Vec<[[i64; 3]; 3]> = idx
        .chunks(3)
        .map(|t| {
            [
                key(p[t[0] as usize]),
                key(p[t[1] as usize]),
                key(p[t[2] as usize]),
            ]
        })
        .collect();
    let mut neighbours = Vec::new();
    for (t, tri) in tris.iter().enumerate() {
        // Main vertices come back unchanged, in order.
        for i in 0..3 {
            assert_eq!(adj[6 * t + 2 * i], idx[3 * t + i]);
        }
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let sharing: Vec<usize> = tris
                .iter()
                .enumerate()
                .filter(|(u, o)| *u != t && o.contains(&a) && o.contains(&b))
                .map(|(u, _)| u)
                .collect();
            assert_eq!(
                sharing.len(),
                1,
                "triangle {t} edge {e}: a closed 2-manifold edge"
            );
            let u = sharing[0];
            let third = *tris[u].iter().find(|&&q| q != a && q != b).unwrap();
            assert_eq!(
                key(p[adj[6 * t + 2 * e + 1] as usize]),
                third,
                "triangle {t} edge {e}"
            );
            neighbours.push(u);
        }
    }
    neighbours
}

#[test]
fn cube_adjacency_finds_the_diagonal_and_the_neighbouring_faces() {
    let (p, idx) = cube();
    let adj = triangle_adjacency(&p, &idx).unwrap();
    let n = check_closed_adjacency(&p, &idx, &adj);
    // Triangles 2f and 2f+1 make face f: each triangle has its face partner across the
    // diagonal exactly once, and two triangles of other faces.
    for t in 0..12 {
        let same_face = (0..3).filter(|&e| n[3 * t + e] / 2 == t / 2).count();
        assert_eq!(same_face, 1, "triangle {t}");
    }
}

#[test]
fn sphere_adjacency_is_closed_through_seam_and_poles() {
    let (p, idx) = sphere(8, 12);
    let adj = triangle_adjacency(&p, &idx).unwrap();
    check_closed_adjacency(&p, &idx, &adj);
    // Euler: V - E + F = 2 with the welded vertices.
    let v: BTreeSet<[i64; 3]> = p.iter().map(|&q| key(q)).collect();
    let f = idx.len() / 3;
    assert_eq!(v.len() as i64 - (3 * f / 2) as i64 + f as i64, 2);
}

#[test]
fn open_edges_and_bad_indices() {
    // One triangle: every edge is a boundary and gets the triangle's own opposite vertex.
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    assert_eq!(
        triangle_adjacency(&p, &[0, 1, 2]).unwrap(),
        vec![0, 2, 1, 0, 2, 1]
    );
    let e = triangle_adjacency(&p, &[0, 1, 7]).unwrap_err().to_string();
    assert!(e.contains("index 7") && e.contains("3 vertices"), "{e}");
    // A closed loop of 5 segments: each segment's adjacent vertices are its neighbours'
    // far ends.
    let ring: Vec<Vec3> = (0..5)
        .map(|i| Vec3::new(i as f32, (i * i) as f32, 0.0))
        .collect();
    let lines: Vec<u32> = (0..5).flat_map(|i| [i, (i + 1) % 5]).collect();
    let la = line_adjacency(&ring, &lines).unwrap();
    for s in 0..5u32 {
        assert_eq!(
            &la[4 * s as usize..4 * s as usize + 4],
            &[(s + 4) % 5, s, (s + 1) % 5, (s + 2) % 5]
        );
    }
}

/// Emits the silhouette edges of a closed mesh as lines: the edges whose own triangle faces
/// the eye and whose adjacent triangle faces away. Varyings: world position.
struct Silhouette {
    eye: Vec3,
}
struct World(Mat4);
impl VertexShader for World {
    type Vertex = Vec3;
    type Varyings = Vec3;
    fn shade(&self, p: &Vec3, _: VertexIds) -> VertexOutput<Vec3> {
        VertexOutput::new(self.0 * p.extend(1.0), *p)
    }
}
impl GeometryShader for Silhouette {
    type In = Vec3;
    type Out = Vec3;
    const OUTPUT: GeometryOutput = GeometryOutput::LineStrip;
    const MAX_VERTICES: usize = 6;
    fn shade(&self, t: &GeometryInput<Vec3>, out: &mut GeometryEmitter<Vec3>) {
        let faces = |a: Vec3, b: Vec3, c: Vec3| (b - a).cross(c - a).dot(self.eye - a) > 0.0;
        let v = |i: usize| t.vertex(i).varyings;
        if !faces(v(0), v(1), v(2)) {
            return;
        }
        for i in 0..3 {
            let (a, b) = (t.vertex(i), t.vertex((i + 1) % 3));
            let o = t.adjacent(i).expect("adjacency").varyings;
            if !faces(b.varyings, a.varyings, o) {
                out.emit(*a);
                out.emit(*b);
                out.end_primitive();
            }
        }
    }
}

#[test]
fn silhouette_edges_of_a_cube_are_the_expected_six() {
    let (p, idx) = cube();
    let adj = triangle_adjacency(&p, &idx).unwrap();
    let eye = Vec3::new(3.0, 2.0, 4.0);
    let view_proj =
        Mat4::perspective_rh(1.0, 1.0, 0.1, 20.0) * Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
    let pipeline = Pipeline {
        topology: Topology::TriangleListWithAdjacency,
        ..Pipeline::default()
    };
    let mut buf = StreamBuffer::new(64).unwrap();
    let mut so = StreamOutput::new().buffer(&mut buf, |v: &VertexOutput<Vec3>| key(v.varyings));
    let st = device()
        .stream_out_geometry(
            &pipeline,
            &World(view_proj),
            &Silhouette { eye },
            &Draw::new(&p).indexed(Indices::U32(&adj)),
            &mut so,
        )
        .unwrap();
    drop(so);
    let got: BTreeSet<[[i64; 3]; 2]> = buf
        .vertices()
        .chunks(2)
        .map(|e| {
            if e[0] < e[1] {
                [e[0], e[1]]
            } else {
                [e[1], e[0]]
            }
        })
        .collect();
    assert_eq!(
        got.len() as u64,
        st.stream.primitives_written,
        "each edge once"
    );
    // The cube's 12 edges, analytically: an edge along axis k at (ci, cj) on the other
    // axes separates faces +-e_i and +-e_j; face sign*e_i sees the eye when eye_i*sign > 1.
    let mut expected = BTreeSet::new();
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        for ci in [-1.0f32, 1.0] {
            for cj in [-1.0f32, 1.0] {
                let sees = |axis: usize, c: f32| eye[axis] * c > 1.0;
                if sees(i, ci) != sees(j, cj) {
                    let mut a = Vec3::ZERO;
                    a[i] = ci;
                    a[j] = cj;
                    let mut b = a;
                    a[k] = -1.0;
                    b[k] = 1.0;
                    let (ka, kb) = (key(a), key(b));
                    expected.insert(if ka < kb { [ka, kb] } else { [kb, ka] });
                }
            }
        }
    }
    assert_eq!(expected.len(), 6);
    assert_eq!(got, expected);
}

// ---------------------------------------------------------------------------------------
// Stream output

/// Transforms clip positions and tags the varyings with the instance.
struct Xform(Mat4);
impl VertexShader for Xform {
    type Vertex = Vert;
    type Varyings = Vec4;
    fn shade(&self, v: &Vert, ids: VertexIds) -> VertexOutput<Vec4> {
        VertexOutput::new(
            self.0 * v.pos,
            v.attr * 2.0 + Vec4::new(ids.instance as f32, 0.0, 0.0, 0.0),
        )
    }
}

fn strip() -> (Vec<Vert>, Xform) {
    let mut r = Rng::new(9);
    let v = (0..10)
        .map(|i| Vert {
            pos: Vec4::new(
                i as f32 / 5.0 - 0.9,
                if i % 2 == 0 { -0.5 } else { 0.5 },
                0.5,
                1.0,
            ),
            attr: Vec4::new(r.f32(), r.f32(), r.f32(), 1.0),
        })
        .collect();
    (
        v,
        Xform(Mat4::from_rotation_z(0.3) * Mat4::from_scale(Vec3::splat(0.9))),
    )
}

/// What the strip's 3 instances must capture: the Vulkan decomposition of a triangle strip,
/// triangle i = (i, i + 1 + i % 2, i + 2 - i % 2), every vertex through the same program.
fn strip_reference(v: &[Vert], vs: &Xform) -> Vec<(Vec4, Vec4)> {
    let mut out = Vec::new();
    for inst in 0..3 {
        for i in 0..v.len() - 2 {
            for k in [i, i + 1 + i % 2, i + 2 - i % 2] {
                let o = vs.shade(
                    &v[k],
                    VertexIds {
                        vertex: k as u32,
                        instance: inst,
                    },
                );
                out.push((o.position, o.varyings));
            }
        }
    }
    out
}

fn strip_pipeline() -> Pipeline {
    Pipeline {
        topology: Topology::TriangleStrip,
        ..Pipeline::default()
    }
}

#[test]
fn stream_output_equals_the_cpu_reference() {
    let (v, vs) = strip();
    let reference = strip_reference(&v, &vs);
    let mut buf = StreamBuffer::new(reference.len()).unwrap();
    let mut target = rgba(32, 32);
    let mut so =
        StreamOutput::new().buffer(&mut buf, |o: &VertexOutput<Vec4>| (o.position, o.varyings));
    let st = device()
        .draw_stream(
            &mut RenderTargets::new().color(&mut target),
            &strip_pipeline(),
            &vs,
            &Interp,
            &Draw::new(&v).instances(3),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(
        st.stream,
        StreamStats {
            primitives_written: 24,
            primitives_needed: 24
        }
    );
    assert!(!st.stream.overflowed());
    assert_eq!(buf.vertices(), &reference[..]);
    assert!(st.raster.fragments_written > 0, "captured and rasterized");
}

#[test]
fn overflow_stops_every_buffer_at_a_whole_primitive_and_writes_nothing_past_it() {
    let (v, vs) = strip();
    let reference = strip_reference(&v, &vs);
    let mut small = StreamBuffer::new(3 * 5 + 2).unwrap();
    let mut big = StreamBuffer::new(1000).unwrap();
    let mut so = StreamOutput::new()
        .buffer(&mut small, |o: &VertexOutput<Vec4>| o.position)
        .buffer(&mut big, |o: &VertexOutput<Vec4>| o.varyings);
    let d = device();
    let p = Pipeline {
        rasterizer_discard: true,
        ..strip_pipeline()
    };
    let st = d
        .stream_out(&p, &vs, &Draw::new(&v).instances(3), &mut so)
        .unwrap();
    assert_eq!(
        st.stream,
        StreamStats {
            primitives_written: 5,
            primitives_needed: 24
        }
    );
    assert!(st.stream.overflowed());
    // Appending: the 2 records of room left cannot hold a triangle.
    let again = d.stream_out(&p, &vs, &Draw::new(&v), &mut so).unwrap();
    assert_eq!(
        again.stream,
        StreamStats {
            primitives_written: 0,
            primitives_needed: 8
        }
    );
    drop(so);
    assert_eq!((small.len(), small.capacity()), (15, 17));
    assert_eq!(big.len(), 15, "one buffer's overflow stops them all");
    let pos: Vec<Vec4> = reference[..15].iter().map(|r| r.0).collect();
    let var: Vec<Vec4> = reference[..15].iter().map(|r| r.1).collect();
    assert_eq!(small.vertices(), &pos[..]);
    assert_eq!(big.vertices(), &var[..]);
    // Rewinding starts again from the beginning.
    small.clear();
    let mut so = StreamOutput::new().buffer(&mut small, |o: &VertexOutput<Vec4>| o.position);
    let st = d.stream_out(&p, &vs, &Draw::new(&v), &mut so).unwrap();
    assert_eq!(st.stream.primitives_written, 5);
}

#[test]
fn rasterizer_discard_captures_without_drawing_and_draw_auto_replays_the_capture() {
    let (v, vs) = strip();
    let d = device();
    let mut target = rgba(48, 48);
    let before = target.read_rgba8();
    let mut buf = StreamBuffer::new(100).unwrap();
    let mut so = StreamOutput::new().buffer(&mut buf, |o: &VertexOutput<Vec4>| Vert {
        pos: o.position,
        attr: o.varyings,
    });
    let p = Pipeline {
        rasterizer_discard: true,
        ..strip_pipeline()
    };
    let st = d
        .draw_stream(
            &mut RenderTargets::new().color(&mut target),
            &p,
            &vs,
            &Interp,
            &Draw::new(&v),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(
        (st.primitives_rasterized, st.stream.primitives_written),
        (0, 8)
    );
    assert_eq!(target.read_rgba8(), before);
    // Draw-auto: the captured triangle list, drawn as vertices, equals the original strip
    // drawn through the program.
    let mut direct = rgba(48, 48);
    d.draw(
        &mut RenderTargets::new().color(&mut direct),
        &strip_pipeline(),
        &vs,
        &Interp,
        &Draw::new(&v),
    )
    .unwrap();
    let st = d
        .draw(
            &mut RenderTargets::new().color(&mut target),
            &Pipeline::default(),
            &Pass,
            &Interp,
            &buf.draw(),
        )
        .unwrap();
    assert_eq!(st.primitives_in, 8);
    assert_eq!(target.read_rgba8(), direct.read_rgba8());
}

/// A particle: position and velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Particle {
    p: Vec3,
    v: Vec3,
}

/// One explicit Euler step under gravity, bouncing (with loss) off the floor y = 0.
fn step(q: &Particle) -> Particle {
    let dt = 1.0 / 60.0;
    let mut v = q.v + Vec3::new(0.0, -9.81, 0.0) * dt;
    let mut p = q.p + v * dt;
    if p.y < 0.0 {
        p.y = -p.y;
        v.y *= -0.8;
    }
    Particle { p, v }
}

struct Update;
impl VertexShader for Update {
    type Vertex = Particle;
    type Varyings = Vec3;
    fn shade(&self, q: &Particle, _: VertexIds) -> VertexOutput<Vec3> {
        let n = step(q);
        VertexOutput::new(n.p.extend(1.0), n.v)
    }
}

#[test]
fn n_captured_particle_passes_equal_n_cpu_steps() {
    let mut r = Rng::new(5);
    let start: Vec<Particle> = (0..3000)
        .map(|_| Particle {
            p: Vec3::new(r.range(-1.0, 1.0), r.range(0.0, 2.0), r.range(-1.0, 1.0)),
            v: Vec3::new(r.range(-2.0, 2.0), r.range(0.0, 5.0), r.range(-2.0, 2.0)),
        })
        .collect();
    let d = device();
    let pipeline = Pipeline {
        topology: Topology::PointList,
        ..Pipeline::default()
    };
    let mut a = StreamBuffer::with_contents(&start, start.len()).unwrap();
    let mut b = StreamBuffer::new(start.len()).unwrap();
    let passes = 40;
    for _ in 0..passes {
        b.clear();
        let mut so = StreamOutput::new().buffer(&mut b, |o: &VertexOutput<Vec3>| Particle {
            p: o.position.truncate(),
            v: o.varyings,
        });
        let st = d
            .stream_out(&pipeline, &Update, &a.draw(), &mut so)
            .unwrap();
        assert_eq!(st.stream.primitives_written, 3000);
        drop(so);
        std::mem::swap(&mut a, &mut b);
    }
    let mut cpu = start.clone();
    for _ in 0..passes {
        cpu = cpu.iter().map(step).collect();
    }
    assert_eq!(a.vertices(), &cpu[..]);
    assert!(
        cpu.iter().zip(&start).all(|(x, y)| x != y),
        "the particles moved"
    );
}

/// One point per invocation, tagged (primitive, invocation); emits 5 vertices where only 2
/// are allowed in the second half of the test.
struct Invocations<const MAX: usize>;
impl<const MAX: usize> GeometryShader for Invocations<MAX> {
    type In = Vec4;
    type Out = Vec4;
    const OUTPUT: GeometryOutput = GeometryOutput::Points;
    const MAX_VERTICES: usize = MAX;
    const INVOCATIONS: u32 = 3;
    fn shade(&self, p: &GeometryInput<Vec4>, out: &mut GeometryEmitter<Vec4>) {
        for k in 0..5 {
            let tag = Vec4::new(
                p.primitive_id as f32,
                p.invocation as f32,
                k as f32,
                p.instance as f32,
            );
            out.emit(VertexOutput::new(p.vertex(0).position, tag));
        }
    }
}

#[test]
fn geometry_instancing_orders_by_invocation_and_the_maximum_is_enforced() {
    let tris = random_tris(4, 7);
    let mut buf = StreamBuffer::new(1000).unwrap();
    let mut so = StreamOutput::new().buffer(&mut buf, |o: &VertexOutput<Vec4>| o.varyings);
    let st = device()
        .stream_out_geometry(
            &Pipeline::default(),
            &Pass,
            &Invocations::<2>,
            &Draw::new(&tris).instances(2),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(st.geometry_invocations, 4 * 3 * 2);
    assert_eq!(st.geometry_vertices_dropped, 4 * 3 * 2 * 3);
    let expected: Vec<Vec4> = (0..2)
        .flat_map(|inst| {
            (0..4).flat_map(move |p| {
                (0..3).flat_map(move |i| {
                    (0..2).map(move |k| Vec4::new(p as f32, i as f32, k as f32, inst as f32))
                })
            })
        })
        .collect();
    assert_eq!(buf.vertices(), &expected[..]);
}
