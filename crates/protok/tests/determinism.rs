//! Determinism: the same scene rendered with 1, 2, 4 and 8 worker threads is bit-identical
//! (colour, depth, stencil and the draw statistics).
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::{Vec2, Vec4};
use protok::*;

struct Frame {
    rgba: Vec<u8>,
    float: Vec<Vec4>,
    depth: Vec<u32>,
    stencil: Vec<u8>,
    stats: DrawStats,
}

/// Random overlapping triangles: large and small, random depths, random translucent colours,
/// some with w != 1 (perspective), both windings.
fn scene(seed: u64, n: usize) -> Vec<Vert> {
    let mut rng = Rng::new(seed);
    let mut verts = Vec::with_capacity(n * 3);
    for i in 0..n {
        let size = if i % 10 == 0 {
            1.5
        } else {
            rng.range(0.02, 0.3)
        };
        let c = Vec2::new(rng.range(-1.1, 1.1), rng.range(-1.1, 1.1));
        let color = Vec4::new(rng.f32(), rng.f32(), rng.f32(), rng.range(0.2, 0.9));
        for _ in 0..3 {
            let p = c + Vec2::new(rng.range(-size, size), rng.range(-size, size));
            let clip_w = if i % 3 == 0 { rng.range(0.5, 3.0) } else { 1.0 };
            let z = rng.range(0.0, 1.0);
            let attr = color * Vec4::new(rng.range(0.5, 1.0), rng.range(0.5, 1.0), 1.0, 1.0);
            verts.push(Vert {
                pos: Vec4::new(p.x * clip_w, p.y * clip_w, z * clip_w, clip_w),
                attr,
            });
        }
    }
    verts
}

fn render(threads: usize, verts: &[Vert], w: u32, h: u32, instances: u32) -> Frame {
    let device = Device::new(threads).unwrap();
    assert_eq!(device.threads(), threads);
    render_on(&device, verts, None, w, h, instances)
}

/// [`render`] on `device`, indexed by `indices` where given.
fn render_on(
    device: &Device,
    verts: &[Vert],
    indices: Option<&[u32]>,
    w: u32,
    h: u32,
    instances: u32,
) -> Frame {
    /// Offsets each instance a little, so instances overlap.
    struct Inst;
    impl VertexShader for Inst {
        type Vertex = Vert;
        type Varyings = Vec4;
        fn shade(&self, v: &Vert, ids: VertexIds) -> VertexOutput<Vec4> {
            let d = ids.instance as f32 * 0.01;
            VertexOutput::new(v.pos + Vec4::new(d, -d, 0.0, 0.0) * v.pos.w, v.attr)
        }
    }
    let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    let mut hdr = ColorTarget::new(w, h, ColorFormat::Rgba16Float).unwrap();
    let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
    ct.clear(Vec4::new(0.1, 0.1, 0.1, 1.0));
    let mut p = Pipeline::default();
    p.depth_stencil.depth_compare = CompareFunction::LessEqual;
    p.depth_stencil.depth_write = true;
    let face = StencilFace {
        compare: CompareFunction::Always,
        fail_op: StencilOp::Keep,
        depth_fail_op: StencilOp::DecrementWrap,
        pass_op: StencilOp::IncrementWrap,
    };
    p.depth_stencil.stencil = Some(StencilState {
        front: face,
        back: face,
        ..Default::default()
    });
    p.targets[0].blend = Some(BlendState::ALPHA);
    p.targets[1].blend = Some(BlendState::ADDITIVE);
    let stats = device
        .draw(
            &mut RenderTargets::new()
                .color(&mut ct)
                .color(&mut hdr)
                .depth(&mut ds),
            &p,
            &Inst,
            &Interp2,
            &match indices {
                Some(ix) => Draw::new(verts).indexed(Indices::U32(ix)),
                None => Draw::new(verts),
            }
            .instances(instances),
        )
        .unwrap();
    let depth = ds.read_depth().iter().map(|d| d.to_bits()).collect();
    Frame {
        rgba: ct.read_rgba8(),
        float: hdr.read_linear(),
        depth,
        stencil: ds.read_stencil(),
        stats,
    }
}

/// Writes the attribute to two targets.
struct Interp2;
impl FragmentShader for Interp2 {
    type Varyings = Vec4;
    type Output = [Vec4; 2];
    fn shade(&self, f: &Fragment<Vec4>) -> Option<[Vec4; 2]> {
        let c = *f.varyings();
        Some([c, c * 0.25])
    }
}

/// The two frames are the same bits, counters included.
fn assert_same_frame(f: &Frame, base: &Frame, what: &str) {
    assert_eq!(f.stats, base.stats, "{what}: stats");
    assert!(f.rgba == base.rgba, "{what}: colour differs");
    assert!(
        f.float
            .iter()
            .zip(&base.float)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)),
        "{what}: float target differs"
    );
    assert!(f.depth == base.depth, "{what}: depth differs");
    assert!(f.stencil == base.stencil, "{what}: stencil differs");
}

fn check_same(verts: &[Vert], w: u32, h: u32, instances: u32) {
    let base = render(1, verts, w, h, instances);
    // The scene must exercise the pipeline: most pixels written, depth and blending at work.
    assert!(
        base.stats.raster.fragments_written > (w * h) as u64 * 4,
        "{:?}",
        base.stats
    );
    assert!(base.stats.raster.depth_failed > 1000, "{:?}", base.stats);
    assert!(base.stencil.iter().any(|&s| s > 2));
    for threads in [2, 4, 8] {
        let f = render(threads, verts, w, h, instances);
        assert_same_frame(&f, &base, &format!("{threads} threads"));
    }
}

/// A device keeps its working buffers from draw to draw (shaded vertices, set-up primitives,
/// vertex ids): whatever a larger or different earlier draw left in them never reaches a
/// frame. Each draw of a sequence on one device equals the same draw on a new device.
#[test]
fn buffers_kept_from_earlier_draws_do_not_change_a_frame() {
    /// Vertices, indices where indexed, instances.
    type DrawCase<'a> = (&'a [Vert], Option<&'a [u32]>, u32);
    let (w, h) = (160, 96);
    // 25,000 triangles: several front-end chunks, and enough ids for the parallel assembly
    // of indexed lists; reversed indices draw them in another order.
    let big = scene(11, 25_000);
    let small = scene(12, 300);
    let reversed: Vec<u32> = (0..big.len() as u32).rev().collect();
    let small_reversed: Vec<u32> = (0..small.len() as u32).rev().collect();
    let draws: [DrawCase; 5] = [
        (&big, Some(&reversed), 1),
        (&small, None, 1),
        (&big, None, 3),
        (&big, Some(&reversed), 1),
        (&small, Some(&small_reversed), 2),
    ];
    for threads in [1, 2] {
        let device = Device::new(threads).unwrap();
        for (k, &(verts, ix, inst)) in draws.iter().enumerate() {
            let f = render_on(&device, verts, ix, w, h, inst);
            assert!(device.kept_buffer_bytes() > 0);
            let fresh = render_on(&Device::new(threads).unwrap(), verts, ix, w, h, inst);
            assert_same_frame(&f, &fresh, &format!("{threads} threads, draw {k}"));
        }
    }
}

/// A few thousand overlapping triangles (more than one front-end chunk of primitives) over
/// several screen tiles.
#[test]
fn thread_count_does_not_change_the_image() {
    let (w, h) = (256, 192);
    let verts = scene(42, 5000);
    check_same(&verts, w, h, 1);
}

/// Enough instanced primitives to be processed in several batches.
#[test]
fn thread_count_does_not_change_instanced_batched_draws() {
    let (w, h) = (160, 96);
    let verts = small_scene(7, 7000);
    check_same(&verts, w, h, 10);
}

/// [`scene`] with each triangle shrunk about its centre: mostly small triangles.
fn small_scene(seed: u64, n: usize) -> Vec<Vert> {
    let mut verts = scene(seed, n);
    for t in verts.chunks_mut(3) {
        let c = (t[0].pos + t[1].pos + t[2].pos) / 3.0;
        for v in t.iter_mut() {
            v.pos = c + (v.pos - c) * 0.2;
        }
    }
    verts
}

/// A draw of several batches with its stages overlapped (the default: the back end of one
/// batch beside the front end of the next, on the calling thread and the idle workers)
/// equals the same draw run stage after stage, at every thread count.
#[test]
fn overlapped_batches_give_the_frame_of_stages_in_turn() {
    let (w, h) = (160, 96);
    let verts = small_scene(9, 7000);
    // 20 instances: 140,000 input primitives, three batches of up to 65,536.
    let in_turn = Device::new(1).unwrap().with_overlap(false);
    let base = render_on(&in_turn, &verts, None, w, h, 20);
    assert!(
        base.stats.primitives_in > 2 * 65_536 && base.stats.primitives_rasterized > 65_536,
        "{:?}",
        base.stats
    );
    assert!(base.stats.raster.depth_failed > 1000, "{:?}", base.stats);
    for threads in [1, 2, 4] {
        let device = Device::new(threads).unwrap();
        assert!(device.overlap());
        let f = render_on(&device, &verts, None, w, h, 20);
        assert_same_frame(&f, &base, &format!("{threads} threads, overlapped"));
    }
}
