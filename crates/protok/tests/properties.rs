//! Property tests (proptest, bounded cases) of the invariants a hostile draw must not break:
//! no panic; writes stay inside the target and the scissor; a failed draw writes nothing; the
//! frame is bit-identical for any thread count; a primitive with a non-finite position is
//! dropped without touching a pixel, and NaN attributes change only the pixels their own
//! primitive covers; stream output never writes past its buffer; the device's caps hold.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use proptest::collection::vec;
use proptest::prelude::*;
use protok::glam::Vec4;
use protok::*;
use std::sync::LazyLock;

/// Devices of 1, 2 and 3 workers, made once (a thread pool per case would dominate).
static DEVICES: LazyLock<[Device; 3]> =
    LazyLock::new(|| [1, 2, 3].map(|t| Device::new(t).expect("device")));

const SENTINEL: Vec4 = Vec4::new(0.25, 0.5, 0.75, 1.0);

/// A coordinate: mostly on or near the screen, sometimes huge, NaN or infinite.
fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![
        12 => -1.5f32..1.5,
        2 => -1e30f32..1e30,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
    ]
}

/// A clip-space w: mostly positive, sometimes zero, negative (behind the eye) or non-finite.
fn clip_w() -> impl Strategy<Value = f32> {
    prop_oneof![
        10 => 0.25f32..3.0,
        1 => Just(0.0f32),
        1 => -2.0f32..0.0,
        1 => coord(),
    ]
}

fn hostile_vertex() -> impl Strategy<Value = Vert> {
    (
        coord(),
        coord(),
        -0.5f32..1.5,
        clip_w(),
        0.0f32..1.0,
        0.0f32..1.0,
    )
        .prop_map(|(x, y, z, w, r, g)| Vert {
            pos: Vec4::new(x * w.abs().max(1e-3), y * w.abs().max(1e-3), z * w, w),
            attr: Vec4::new(r, g, 1.0 - r, 0.6),
        })
}

/// A vertex with a finite, on-screen-ish position in front of the eye.
fn finite_vertex() -> impl Strategy<Value = Vert> {
    (
        -1.3f32..1.3,
        -1.3f32..1.3,
        0.0f32..1.0,
        0.5f32..2.0,
        0.0f32..1.0,
        0.0f32..1.0,
    )
        .prop_map(|(x, y, z, w, r, g)| Vert {
            pos: Vec4::new(x * w, y * w, z * w, w),
            attr: Vec4::new(r, g, 1.0 - r, 0.6),
        })
}

fn topology() -> impl Strategy<Value = Topology> {
    prop_oneof![
        4 => Just(Topology::TriangleList),
        1 => Just(Topology::TriangleStrip),
        1 => Just(Topology::TriangleFan),
        1 => Just(Topology::LineList),
        1 => Just(Topology::LineStrip),
        1 => Just(Topology::PointList),
    ]
}

fn cull() -> impl Strategy<Value = CullMode> {
    prop_oneof![
        Just(CullMode::None),
        Just(CullMode::Back),
        Just(CullMode::Front)
    ]
}

/// The state the property tests vary: topology, culling, scissor, depth test and blending.
#[derive(Clone, Debug)]
struct State {
    topology: Topology,
    cull: CullMode,
    scissor: Option<(u32, u32, u32, u32)>,
    depth: bool,
    blend: bool,
}

fn state() -> impl Strategy<Value = State> {
    (
        topology(),
        cull(),
        proptest::option::weighted(0.6, (0u32..90, 0u32..90, 0u32..90, 0u32..90)),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(topology, cull, scissor, depth, blend)| State {
            topology,
            cull,
            scissor,
            depth,
            blend,
        })
}

fn pipeline(s: &State) -> Pipeline {
    let mut p = Pipeline::default();
    p.topology = s.topology;
    p.raster.cull = s.cull;
    p.scissor = s.scissor.map(|(x, y, width, height)| Rect {
        x,
        y,
        width,
        height,
    });
    if s.depth {
        p.depth_stencil = DepthStencilState::LESS_WRITE;
    }
    if s.blend {
        p.targets[0].blend = Some(BlendState::ALPHA);
    }
    p
}

struct Frame {
    rgba: Vec<u8>,
    depth: Vec<f32>,
    result: std::result::Result<DrawStats, String>,
}

fn render(
    device: &Device,
    w: u32,
    h: u32,
    pipeline: &Pipeline,
    draws: &[(&[Vert], Option<&[u32]>)],
) -> Frame {
    let mut color = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    let mut depth = DepthStencilTarget::new(w, h, DepthFormat::D32Float).unwrap();
    color.clear(SENTINEL);
    depth.clear_depth(1.0);
    let mut result = Ok(DrawStats::default());
    for (verts, indices) in draws {
        let mut draw = Draw::new(verts);
        if let Some(ix) = indices {
            draw = draw.indexed(Indices::U32(ix));
        }
        let r = device.draw(
            &mut RenderTargets::new().color(&mut color).depth(&mut depth),
            pipeline,
            &Pass,
            &Interp,
            &draw,
        );
        if let Err(e) = r {
            result = Err(e.to_string());
            break;
        }
    }
    Frame {
        rgba: color.read_rgba8(),
        depth: depth.read_depth(),
        result,
    }
}

fn sentinel_rgba8() -> [u8; 4] {
    let mut t = ColorTarget::new(1, 1, ColorFormat::Rgba8Unorm).unwrap();
    t.clear(SENTINEL);
    t.read_rgba8().try_into().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Whatever the vertices (NaN, infinite, huge, behind the eye), indices (in or out of
    /// range), topology and scissor: no panic; pixels outside the scissor keep the clear
    /// colour and depth; a draw that fails writes nothing at all.
    #[test]
    fn hostile_draws_stay_inside_the_scissor(
        w in 1u32..72,
        h in 1u32..72,
        verts in vec(hostile_vertex(), 0..36),
        indices in proptest::option::weighted(0.4, vec(0u32..40, 0..48)),
        s in state(),
        t in 0usize..3,
    ) {
        let p = pipeline(&s);
        let f = render(&DEVICES[t], w, h, &p, &[(&verts, indices.as_deref())]);
        let clear = sentinel_rgba8();
        let inside = |x: u32, y: u32| match s.scissor {
            Some((sx, sy, sw, sh)) => {
                x >= sx && y >= sy && (x as u64) < sx as u64 + sw as u64 && (y as u64) < sy as u64 + sh as u64
            }
            None => true,
        };
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                let untouched = f.rgba[i * 4..i * 4 + 4] == clear && f.depth[i] == 1.0;
                if f.result.is_err() || !inside(x, y) {
                    prop_assert!(untouched, "pixel {x},{y} written ({:?}, scissor {:?})", f.result, s.scissor);
                }
            }
        }
        if let (Some(ix), Err(e)) = (&indices, &f.result) {
            // The only error a draw of this test can meet: an index past the buffer.
            prop_assert!(ix.iter().any(|&i| i as usize >= verts.len()), "unexpected error {e}");
        }
        if indices.as_ref().is_none_or(|ix| ix.iter().all(|&i| (i as usize) < verts.len())) {
            prop_assert!(f.result.is_ok(), "in-range draw failed: {:?}", f.result);
        }
    }

    /// The same hostile frame (several draws, depth test, blending) is bit-identical with
    /// 1, 2 and 3 workers, colour and depth and counters.
    #[test]
    fn frames_are_identical_for_any_thread_count(
        w in 1u32..130,
        h in 1u32..130,
        a in vec(hostile_vertex(), 0..60),
        b in vec(hostile_vertex(), 0..60),
        s in state(),
    ) {
        let p = pipeline(&s);
        let draws: [(&[Vert], Option<&[u32]>); 2] = [(&a, None), (&b, None)];
        let one = render(&DEVICES[0], w, h, &p, &draws);
        for d in &DEVICES[1..] {
            let other = render(d, w, h, &p, &draws);
            prop_assert_eq!(&one.rgba, &other.rgba, "{} threads", d.threads());
            prop_assert_eq!(
                one.depth.iter().map(|z| z.to_bits()).collect::<Vec<_>>(),
                other.depth.iter().map(|z| z.to_bits()).collect::<Vec<_>>()
            );
            prop_assert_eq!(&one.result.as_ref().ok(), &other.result.as_ref().ok());
        }
    }

    /// Triangles with a non-finite coordinate, put anywhere in a list of finite ones, are
    /// dropped: the frame is bit-identical to the frame without them.
    #[test]
    fn non_finite_positions_poison_no_pixel(
        base in vec(finite_vertex(), 0..10).prop_map(|v| {
            let n = v.len() / 3 * 3;
            v[..n].to_vec()
        }),
        bad in vec((finite_vertex(), 0usize..3, 0usize..4), 1..4),
        at in vec(any::<prop::sample::Index>(), 1..4),
        s in state(),
    ) {
        let mut s = s;
        s.topology = Topology::TriangleList;
        let p = pipeline(&s);
        let mut poisoned = base.clone();
        for ((v, corner, kind), at) in bad.iter().zip(at.iter().cycle()) {
            let mut tri = [*v; 3];
            for (k, t) in tri.iter_mut().enumerate() {
                t.pos.x += 0.3 * k as f32;
                t.pos.y += 0.2 * (k as f32 - 1.0).abs();
            }
            let poison = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN][*kind];
            match kind {
                0 => tri[*corner].pos.x = poison,
                1 => tri[*corner].pos.y = poison,
                2 => tri[*corner].pos.w = poison,
                _ => tri[*corner].pos.z = poison,
            }
            let slot = at.index(poisoned.len() / 3 + 1) * 3;
            poisoned.splice(slot..slot, tri);
        }
        let d = &DEVICES[1];
        let clean = render(d, 48, 40, &p, &[(&base, None)]);
        let dirty = render(d, 48, 40, &p, &[(&poisoned, None)]);
        prop_assert!(dirty.result.is_ok());
        prop_assert_eq!(clean.rgba, dirty.rgba);
        prop_assert_eq!(clean.depth, dirty.depth);
    }

    /// A triangle with finite positions but NaN attributes changes only pixels it covers
    /// (its coverage measured by drawing it again with a solid colour).
    #[test]
    fn nan_attributes_stay_inside_their_primitive(
        base in vec(finite_vertex(), 0..10).prop_map(|v| {
            let n = v.len() / 3 * 3;
            v[..n].to_vec()
        }),
        tri in [finite_vertex(), finite_vertex(), finite_vertex()],
        which in vec(0usize..12, 1..4),
    ) {
        let mut sick = tri;
        for k in which {
            sick[k / 4].attr[k % 4] = f32::NAN;
        }
        let mut p = Pipeline::default();
        p.targets[0].blend = Some(BlendState::ALPHA);
        let d = &DEVICES[1];
        let (w, h) = (40, 32);
        let before = render(d, w, h, &p, &[(&base, None)]);
        let after = render(d, w, h, &p, &[(&base, None), (&sick, None)]);
        prop_assert!(after.result.is_ok());
        // Coverage of the triangle alone: solid colour on the sentinel.
        let mut mask = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
        mask.clear(SENTINEL);
        d.draw(
            &mut RenderTargets::new().color(&mut mask),
            &Pipeline::default(),
            &Pass,
            &Solid(Vec4::new(1.0, 0.0, 0.0, 1.0)),
            &Draw::new(&tri),
        )
        .unwrap();
        let mask = mask.read_rgba8();
        let clear = sentinel_rgba8();
        for i in 0..(w * h) as usize {
            let px = i * 4..i * 4 + 4;
            if before.rgba[px.clone()] != after.rgba[px.clone()] {
                prop_assert!(mask[px] != clear, "pixel {} changed outside the NaN triangle", i);
            }
        }
    }

    /// Stream output into buffers of any capacity never writes past it; what is written is
    /// whole primitives, in order, and the counters say how many did not fit.
    #[test]
    fn stream_output_never_writes_past_its_buffer(
        verts in vec(hostile_vertex(), 0..40),
        capacity in 0usize..30,
        instances in 1u32..4,
        s in state(),
    ) {
        let mut p = pipeline(&s);
        p.rasterizer_discard = true;
        let per_prim = match s.topology {
            Topology::PointList => 1,
            Topology::LineList | Topology::LineStrip => 2,
            _ => 3,
        };
        let mut buf = StreamBuffer::<Vec4>::new(capacity).unwrap();
        let mut so = StreamOutput::new().buffer(&mut buf, |v: &VertexOutput<Vec4>| v.position);
        let st = DEVICES[1]
            .stream_out(&p, &Pass, &Draw::new(&verts).instances(instances), &mut so)
            .unwrap();
        drop(so);
        prop_assert!(buf.len() <= capacity);
        prop_assert_eq!(buf.len() % per_prim, 0);
        prop_assert_eq!(buf.len() as u64, st.stream.primitives_written * per_prim as u64);
        prop_assert!(st.stream.primitives_written <= st.stream.primitives_needed);
        if st.stream.overflowed() {
            prop_assert!(buf.room() < per_prim, "stopped with room left");
        }
    }
}

/// Every draw cap of the device is enforced with an error naming it, and exactly at the cap
/// the draw runs.
#[test]
fn the_device_caps_name_themselves() {
    let verts = vec![
        Vert {
            pos: Vec4::new(0.0, 0.0, 0.5, 1.0),
            attr: Vec4::ONE,
        };
        12
    ];
    let indices: Vec<u32> = (0..12).collect();
    let mut t = ColorTarget::new(8, 8, ColorFormat::Rgba8Unorm).unwrap();
    let cases: [(Limits, &str, u32); 4] = [
        (
            Limits {
                max_vertices: 11,
                ..Limits::DEFAULT
            },
            "max_vertices = 11",
            1,
        ),
        (
            Limits {
                max_indices: 11,
                ..Limits::DEFAULT
            },
            "max_indices = 11",
            1,
        ),
        (
            Limits {
                max_instances: 3,
                ..Limits::DEFAULT
            },
            "max_instances = 3",
            4,
        ),
        (
            Limits {
                max_vertex_invocations: 47,
                ..Limits::DEFAULT
            },
            "max_vertex_invocations = 47",
            4,
        ),
    ];
    for (limits, cap, instances) in cases {
        let d = Device::new(1).unwrap().with_limits(limits);
        let draw = Draw::new(&verts)
            .indexed(Indices::U32(&indices))
            .instances(instances);
        let e = d
            .draw(
                &mut RenderTargets::new().color(&mut t),
                &Pipeline::default(),
                &Pass,
                &Interp,
                &draw,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains(cap), "{cap}: {e}");
        let exact = Limits {
            max_vertices: 12,
            max_indices: 12,
            max_instances: 4,
            max_vertex_invocations: 48,
            ..Limits::DEFAULT
        };
        let d = Device::new(1).unwrap().with_limits(exact);
        let draw = Draw::new(&verts)
            .indexed(Indices::U32(&indices))
            .instances(4);
        d.draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            &Pass,
            &Interp,
            &draw,
        )
        .unwrap();
    }
    // The default caps stop an absurd instance count before any work is done.
    let draw = Draw::new(&verts).instances(u32::MAX);
    let e = Device::new(1)
        .unwrap()
        .draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            &Pass,
            &Interp,
            &draw,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_instances"), "{e}");
}
