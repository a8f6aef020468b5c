//! The merge stage: depth tests and writes, stencil tests and operations, blending, colour
//! write masks, sRGB targets and multiple render targets, each checked against the formula.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::Vec4;
use protok::*;

const S: u32 = 8;
const RED: Vec4 = Vec4::new(1.0, 0.0, 0.0, 1.0);

/// `new OP stored`, from the specification's table.
fn compare_ref<T: PartialOrd>(f: CompareFunction, new: T, stored: T) -> bool {
    match f {
        CompareFunction::Never => false,
        CompareFunction::Less => new < stored,
        CompareFunction::Equal => new == stored,
        CompareFunction::LessEqual => new <= stored,
        CompareFunction::Greater => new > stored,
        CompareFunction::NotEqual => new != stored,
        CompareFunction::GreaterEqual => new >= stored,
        CompareFunction::Always => true,
    }
}

fn draw_full(
    targets: &mut RenderTargets,
    p: &Pipeline,
    fs: &impl FragmentShader<Varyings = Vec4>,
    z: f32,
) -> DrawStats {
    let verts = fullscreen(z, Vec4::ONE);
    device()
        .draw(targets, p, &Pass, fs, &Draw::new(&verts))
        .unwrap()
}

#[test]
fn every_depth_compare_function_follows_its_formula() {
    let stored = 0.5f32;
    for f in CompareFunction::ALL {
        for incoming in [0.25f32, 0.5, 0.75] {
            for write in [true, false] {
                for via_draw in [false, true] {
                    let mut ct = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
                    let mut ds = DepthStencilTarget::new(S, S, DepthFormat::D32Float).unwrap();
                    if via_draw {
                        // Store the depth with a first draw (ALWAYS, write).
                        let mut p = Pipeline::default();
                        p.depth_stencil.depth_write = true;
                        draw_full(
                            &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                            &p,
                            &Solid(Vec4::ZERO),
                            stored,
                        );
                    } else {
                        ds.clear_depth(stored);
                    }
                    ct.clear(Vec4::ZERO);
                    let mut p = Pipeline::default();
                    p.depth_stencil.depth_compare = f;
                    p.depth_stencil.depth_write = write;
                    let stats = draw_full(
                        &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                        &p,
                        &Solid(RED),
                        incoming,
                    );
                    let pass = compare_ref(f, incoming, stored);
                    let n = (S * S) as u64;
                    assert_eq!(stats.raster.fragments_written, if pass { n } else { 0 });
                    assert_eq!(stats.raster.depth_failed, if pass { 0 } else { n });
                    let want_c = if pass { RED } else { Vec4::ZERO };
                    let want_z = if pass && write { incoming } else { stored };
                    for y in 0..S {
                        for x in 0..S {
                            assert_eq!(ct.pixel(x, y), want_c, "{f:?} {incoming} vs {stored}");
                            assert_eq!(ds.depth(x, y), want_z, "{f:?} {incoming} write={write}");
                        }
                    }
                }
            }
        }
    }
}

/// Depth varies across the primitive: LESS against a cleared 0.5 keeps exactly the pixels
/// whose interpolated depth is smaller; D24 quantizes both sides the same way.
#[test]
fn depth_test_per_pixel_and_quantized() {
    let w = 16u32;
    // z = 0 at the left edge, 1 at the right edge.
    let v = |x: f32, y: f32| Vert {
        pos: Vec4::new(x, y, (x + 1.0) * 0.5, 1.0),
        attr: Vec4::ONE,
    };
    let verts = [
        v(-1.0, -1.0),
        v(1.0, -1.0),
        v(1.0, 1.0),
        v(-1.0, -1.0),
        v(1.0, 1.0),
        v(-1.0, 1.0),
    ];
    for fmt in [
        DepthFormat::D32Float,
        DepthFormat::D24UnormS8Uint,
        DepthFormat::D32FloatS8Uint,
    ] {
        let mut ct = ColorTarget::new(w, w, ColorFormat::Rgba8Unorm).unwrap();
        let mut ds = DepthStencilTarget::new(w, w, fmt).unwrap();
        ds.clear_depth(0.5);
        let mut p = Pipeline::default();
        p.depth_stencil = DepthStencilState::LESS_WRITE;
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                &p,
                &Pass,
                &Solid(RED),
                &Draw::new(&verts),
            )
            .unwrap();
        for y in 0..w {
            for x in 0..w {
                let z = (x as f32 + 0.5) / w as f32;
                let pass = z < 0.5;
                assert_eq!(ct.pixel(x, y) == RED, pass, "{fmt:?} ({x},{y})");
                let want = if pass { z } else { 0.5 };
                assert!((ds.depth(x, y) - want).abs() < 1e-6, "{fmt:?} ({x},{y})");
            }
        }
    }

    // EQUAL against a cleared value passes for the same (quantized) depth, in every format.
    for fmt in [DepthFormat::D32Float, DepthFormat::D24UnormS8Uint] {
        let mut ct = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
        let mut ds = DepthStencilTarget::new(S, S, fmt).unwrap();
        ds.clear_depth(0.3);
        let mut p = Pipeline::default();
        p.depth_stencil.depth_compare = CompareFunction::Equal;
        let st = draw_full(
            &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
            &p,
            &Solid(RED),
            0.3,
        );
        assert_eq!(st.raster.fragments_written, (S * S) as u64, "{fmt:?}");
    }
}

/// A shader-written depth (WithDepth) replaces the interpolated one in the test and the write,
/// clamped to the viewport's depth range.
#[test]
fn shader_written_depth_is_tested_and_stored() {
    struct DepthOut(f32);
    impl FragmentShader for DepthOut {
        type Varyings = Vec4;
        type Output = WithDepth<Vec4>;
        const WRITES_DEPTH: bool = true;
        fn shade(&self, _: &Fragment<Vec4>) -> Option<WithDepth<Vec4>> {
            Some(WithDepth {
                colors: RED,
                depth: self.0,
            })
        }
    }
    for (shader_z, want_pass, want_stored) in
        [(0.3f32, true, 0.3f32), (0.7, false, 0.5), (-2.0, true, 0.0)]
    {
        let mut ct = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
        let mut ds = DepthStencilTarget::new(S, S, DepthFormat::D32Float).unwrap();
        ds.clear_depth(0.5);
        let mut p = Pipeline::default();
        p.depth_stencil = DepthStencilState::LESS_WRITE;
        // Geometry at 0.9 would fail LESS against 0.5; the shader's depth decides.
        draw_full(
            &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
            &p,
            &DepthOut(shader_z),
            0.9,
        );
        assert_eq!(ct.pixel(3, 3) == RED, want_pass, "shader z {shader_z}");
        assert_eq!(ds.depth(3, 3), want_stored, "shader z {shader_z}");
    }
}

const OPS: [StencilOp; 8] = [
    StencilOp::Keep,
    StencilOp::Zero,
    StencilOp::Replace,
    StencilOp::IncrementClamp,
    StencilOp::DecrementClamp,
    StencilOp::Invert,
    StencilOp::IncrementWrap,
    StencilOp::DecrementWrap,
];

/// The stencil op table, written out.
fn op_ref(op: StencilOp, s: u8, r: u8) -> u8 {
    match op {
        StencilOp::Keep => s,
        StencilOp::Zero => 0,
        StencilOp::Replace => r,
        StencilOp::IncrementClamp => {
            if s == 255 {
                255
            } else {
                s + 1
            }
        }
        StencilOp::DecrementClamp => {
            if s == 0 {
                0
            } else {
                s - 1
            }
        }
        StencilOp::Invert => 255 - s,
        StencilOp::IncrementWrap => ((s as u16 + 1) % 256) as u8,
        StencilOp::DecrementWrap => ((s as u16 + 255) % 256) as u8,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    StencilFail,
    DepthFail,
    Pass,
}

fn run_stencil(
    fs: &impl FragmentShader<Varyings = Vec4>,
    state: StencilState,
    depth_compare: CompareFunction,
    stored: u8,
) -> (u8, bool, DrawStats) {
    let mut ct = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
    let mut ds = DepthStencilTarget::new(S, S, DepthFormat::D24UnormS8Uint).unwrap();
    ds.clear_stencil(stored);
    ds.clear_depth(0.5);
    let mut p = Pipeline::default();
    p.depth_stencil.stencil = Some(state);
    p.depth_stencil.depth_compare = depth_compare;
    let st = draw_full(
        &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
        &p,
        fs,
        0.25,
    );
    let v = ds.stencil(0, 0);
    assert!(ds.read_stencil().iter().all(|&s| s == v), "uniform stencil");
    (v, ct.pixel(0, 0) == RED, st)
}

/// Every stencil op on every outcome (stencil fail, depth fail, pass), through write masks,
/// with shaders that may discard (late tests) and that never discard (early tests).
#[test]
fn every_stencil_op_on_every_outcome() {
    let reference = 0x33u8;
    let stored_values = [0u8, 1, 0x33, 0x7F, 0xFE, 0xFF];
    for late in [true, false] {
        for op in OPS {
            for outcome in [Outcome::StencilFail, Outcome::DepthFail, Outcome::Pass] {
                for write_mask in [0xFFu8, 0x0F, 0xA5] {
                    for &stored in &stored_values {
                        // The other two slots get an op with a visible effect, to catch a
                        // wrong slot being applied.
                        let other = if op == StencilOp::Invert {
                            StencilOp::Zero
                        } else {
                            StencilOp::Invert
                        };
                        let mut face = StencilFace {
                            compare: CompareFunction::Always,
                            fail_op: other,
                            depth_fail_op: other,
                            pass_op: other,
                        };
                        let mut depth_compare = CompareFunction::Always;
                        match outcome {
                            Outcome::StencilFail => {
                                face.compare = CompareFunction::Never;
                                face.fail_op = op;
                            }
                            Outcome::DepthFail => {
                                depth_compare = CompareFunction::Never;
                                face.depth_fail_op = op;
                            }
                            Outcome::Pass => face.pass_op = op,
                        }
                        let state = StencilState {
                            front: face,
                            back: face,
                            read_mask: 0xFF,
                            write_mask,
                            reference,
                        };
                        let (got, drawn, stats) = if late {
                            run_stencil(&Solid(RED), state, depth_compare, stored)
                        } else {
                            run_stencil(&SolidNoDiscard(RED), state, depth_compare, stored)
                        };
                        let new = op_ref(op, stored, reference);
                        let want = (stored & !write_mask) | (new & write_mask);
                        assert_eq!(
                            got, want,
                            "{op:?} on {outcome:?}, stored {stored:#x}, mask {write_mask:#x}, late {late}"
                        );
                        assert_eq!(drawn, outcome == Outcome::Pass, "{op:?} {outcome:?}");
                        let n = (S * S) as u64;
                        match outcome {
                            Outcome::StencilFail => assert_eq!(stats.raster.stencil_failed, n),
                            Outcome::DepthFail => assert_eq!(stats.raster.depth_failed, n),
                            Outcome::Pass => assert_eq!(stats.raster.fragments_written, n),
                        }
                    }
                }
            }
        }
    }
}

/// Every stencil compare function, `(reference & read_mask) OP (stored & read_mask)`.
#[test]
fn stencil_compare_functions_and_read_mask() {
    let pairs = [
        (0x10u8, 0x20u8),
        (0x20, 0x20),
        (0x30, 0x20),
        (0x1F, 0xAF),
        (0x21, 0x12),
        (0xFF, 0),
    ];
    for f in CompareFunction::ALL {
        for &(reference, stored) in &pairs {
            for read_mask in [0xFFu8, 0x0F, 0xF0] {
                let face = StencilFace {
                    compare: f,
                    fail_op: StencilOp::DecrementWrap,
                    depth_fail_op: StencilOp::Keep,
                    pass_op: StencilOp::IncrementWrap,
                };
                let state = StencilState {
                    front: face,
                    back: face,
                    read_mask,
                    write_mask: 0xFF,
                    reference,
                };
                let (got, drawn, _) =
                    run_stencil(&Solid(RED), state, CompareFunction::Always, stored);
                let pass = compare_ref(f, reference & read_mask, stored & read_mask);
                let want = if pass {
                    stored.wrapping_add(1)
                } else {
                    stored.wrapping_sub(1)
                };
                assert_eq!(
                    got, want,
                    "{f:?} ref {reference:#x} stored {stored:#x} mask {read_mask:#x}"
                );
                assert_eq!(drawn, pass);
            }
        }
    }
}

/// Front-facing and back-facing triangles use their own stencil state; lines use the front.
#[test]
fn stencil_front_and_back_faces_are_separate() {
    let (w, h) = (32u32, 16u32);
    // Left half CCW (front by default), right half CW.
    let left = [[0.0, 0.0], [0.0, 16.0], [16.0, 16.0]];
    let left2 = [[0.0, 0.0], [16.0, 16.0], [16.0, 0.0]];
    let right = [[16.0, 0.0], [32.0, 16.0], [16.0, 16.0]];
    let right2 = [[16.0, 0.0], [32.0, 0.0], [32.0, 16.0]];
    let tris = [left, left2, right, right2];
    for front_face in [FrontFace::Ccw, FrontFace::Cw] {
        for late in [false, true] {
            let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
            ds.clear_stencil(0x0F);
            let mut p = Pipeline::default();
            p.raster.front_face = front_face;
            p.depth_stencil.stencil = Some(StencilState {
                front: StencilFace {
                    compare: CompareFunction::Always,
                    pass_op: StencilOp::Replace,
                    ..Default::default()
                },
                back: StencilFace {
                    compare: CompareFunction::Never,
                    fail_op: StencilOp::IncrementClamp,
                    ..Default::default()
                },
                reference: 0x33,
                ..Default::default()
            });
            let verts = px_tris(&tris, w, h, Vec4::ONE);
            let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
            let mut rt = RenderTargets::new().color(&mut ct).depth(&mut ds);
            if late {
                device()
                    .draw(&mut rt, &p, &Pass, &Solid(RED), &Draw::new(&verts))
                    .unwrap();
            } else {
                device()
                    .draw(&mut rt, &p, &Pass, &SolidNoDiscard(RED), &Draw::new(&verts))
                    .unwrap();
            }
            let (front_x, back_x) = if front_face == FrontFace::Ccw {
                (4, 28)
            } else {
                (28, 4)
            };
            assert_eq!(ds.stencil(front_x, 8), 0x33, "front {front_face:?}");
            assert_eq!(ds.stencil(back_x, 8), 0x10, "back {front_face:?}");
            assert_eq!(ct.pixel(front_x, 8), RED);
            assert_eq!(ct.pixel(back_x, 8), Vec4::ZERO);
        }
    }

    // Lines (and points) are always front-facing.
    let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
    let mut p = Pipeline::default();
    p.topology = Topology::LineList;
    p.depth_stencil.stencil = Some(StencilState {
        front: StencilFace {
            pass_op: StencilOp::Replace,
            ..Default::default()
        },
        back: StencilFace {
            pass_op: StencilOp::Invert,
            ..Default::default()
        },
        reference: 7,
        ..Default::default()
    });
    let verts = [
        px_vert(2.5, 8.5, 0.5, w, h, Vec4::ONE),
        px_vert(30.5, 8.5, 0.5, w, h, Vec4::ONE),
    ];
    device()
        .draw(
            &mut RenderTargets::new().depth(&mut ds),
            &p,
            &Pass,
            &Solid(RED),
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(ds.stencil(10, 8), 7);
}

/// A discarded fragment has no stencil side effects (the tests happen after the shader).
#[test]
fn discarded_fragments_leave_stencil_alone() {
    let face = StencilFace {
        compare: CompareFunction::Never,
        fail_op: StencilOp::Replace,
        depth_fail_op: StencilOp::Replace,
        pass_op: StencilOp::Replace,
    };
    let state = StencilState {
        front: face,
        back: face,
        reference: 0x44,
        ..Default::default()
    };
    let (got, drawn, stats) = run_stencil(&DiscardAll, state, CompareFunction::Always, 0x12);
    assert_eq!(got, 0x12);
    assert!(!drawn);
    assert_eq!(stats.raster.fragments_discarded, (S * S) as u64);
}

const FACTORS: [BlendFactor; 15] = [
    BlendFactor::Zero,
    BlendFactor::One,
    BlendFactor::Src,
    BlendFactor::OneMinusSrc,
    BlendFactor::SrcAlpha,
    BlendFactor::OneMinusSrcAlpha,
    BlendFactor::Dst,
    BlendFactor::OneMinusDst,
    BlendFactor::DstAlpha,
    BlendFactor::OneMinusDstAlpha,
    BlendFactor::SrcAlphaSaturated,
    BlendFactor::Constant,
    BlendFactor::OneMinusConstant,
    BlendFactor::ConstantAlpha,
    BlendFactor::OneMinusConstantAlpha,
];
const BLEND_OPS: [BlendOp; 5] = [
    BlendOp::Add,
    BlendOp::Subtract,
    BlendOp::ReverseSubtract,
    BlendOp::Min,
    BlendOp::Max,
];

/// One channel's factor: `channel` 0..3 is RGB, 3 is alpha.
fn factor_ref(f: BlendFactor, s: Vec4, d: Vec4, k: Vec4, channel: usize) -> f32 {
    let alpha = channel == 3;
    match f {
        BlendFactor::Zero => 0.0,
        BlendFactor::One => 1.0,
        BlendFactor::Src => s[channel],
        BlendFactor::OneMinusSrc => 1.0 - s[channel],
        BlendFactor::SrcAlpha => s.w,
        BlendFactor::OneMinusSrcAlpha => 1.0 - s.w,
        BlendFactor::Dst => d[channel],
        BlendFactor::OneMinusDst => 1.0 - d[channel],
        BlendFactor::DstAlpha => d.w,
        BlendFactor::OneMinusDstAlpha => 1.0 - d.w,
        BlendFactor::SrcAlphaSaturated => {
            if alpha {
                1.0
            } else {
                s.w.min(1.0 - d.w)
            }
        }
        BlendFactor::Constant => k[channel],
        BlendFactor::OneMinusConstant => 1.0 - k[channel],
        BlendFactor::ConstantAlpha => k.w,
        BlendFactor::OneMinusConstantAlpha => 1.0 - k.w,
    }
}

fn equation_ref(c: BlendComponent, s: Vec4, d: Vec4, k: Vec4, ch: usize) -> f32 {
    let fs = factor_ref(c.src, s, d, k, ch);
    let fd = factor_ref(c.dst, s, d, k, ch);
    match c.op {
        BlendOp::Add => s[ch] * fs + d[ch] * fd,
        BlendOp::Subtract => s[ch] * fs - d[ch] * fd,
        BlendOp::ReverseSubtract => d[ch] * fd - s[ch] * fs,
        BlendOp::Min => s[ch].min(d[ch]),
        BlendOp::Max => s[ch].max(d[ch]),
    }
}

/// Every blend factor as source and destination factor, with every op, into a float target
/// (no quantisation); the alpha equation is independent of the colour equation.
#[test]
fn every_blend_factor_and_op_follows_the_formula() {
    let src = Vec4::new(0.9, 0.5, 0.3, 0.7);
    let dst = Vec4::new(0.2, 0.4, 0.6, 0.8);
    let k = Vec4::new(0.25, 0.5, 0.75, 0.6);
    let device = device();
    let verts = fullscreen(0.5, Vec4::ONE);
    let mut ct = ColorTarget::new(4, 4, ColorFormat::Rgba32Float).unwrap();
    for op in BLEND_OPS {
        for sf in FACTORS {
            for df in FACTORS {
                // The alpha equation uses other factors (and a different op).
                let color = BlendComponent {
                    src: sf,
                    dst: df,
                    op,
                };
                let alpha = BlendComponent {
                    src: df,
                    dst: sf,
                    op: BLEND_OPS[(BLEND_OPS.iter().position(|&o| o == op).unwrap() + 1) % 5],
                };
                let mut p = Pipeline::default();
                p.targets[0].blend = Some(BlendState { color, alpha });
                p.blend_constant = k;
                ct.clear(dst);
                device
                    .draw(
                        &mut RenderTargets::new().color(&mut ct),
                        &p,
                        &Pass,
                        &Solid(src),
                        &Draw::new(&verts),
                    )
                    .unwrap();
                let want = Vec4::new(
                    equation_ref(color, src, dst, k, 0),
                    equation_ref(color, src, dst, k, 1),
                    equation_ref(color, src, dst, k, 2),
                    equation_ref(alpha, src, dst, k, 3),
                );
                for c in ct.read_linear() {
                    assert!(
                        (c - want).abs().max_element() < 1e-6,
                        "colour {sf:?}/{df:?}/{op:?}, alpha {:?}/{:?}/{:?}: {c} vs {want}",
                        alpha.src,
                        alpha.dst,
                        alpha.op
                    );
                }
            }
        }
    }
}

/// Fixed-point targets clamp the source colour and the blend constant to [0, 1] before
/// blending (Vulkan), and the result after.
#[test]
fn unorm_targets_clamp_before_blending() {
    let mut ct = ColorTarget::new(4, 4, ColorFormat::Rgba8Unorm).unwrap();
    ct.clear(Vec4::new(0.2, 0.2, 0.2, 0.2));
    let mut p = Pipeline::default();
    let sub = BlendComponent {
        src: BlendFactor::One,
        dst: BlendFactor::One,
        op: BlendOp::Subtract,
    };
    p.targets[0].blend = Some(BlendState {
        color: sub,
        alpha: sub,
    });
    draw_full(
        &mut RenderTargets::new().color(&mut ct),
        &p,
        &Solid(Vec4::new(2.0, -1.0, 0.6, 1.0)),
        0.5,
    );
    // (clamp(2) - 0.2, clamp(-1) - 0.2 -> 0, 0.6 - 0.2, 1 - 0.2)
    assert_eq!(ct.pixel_bytes(1, 1), &[204, 0, 102, 204]);

    let mut ct = ColorTarget::new(4, 4, ColorFormat::Rgba8Unorm).unwrap();
    let c = BlendComponent {
        src: BlendFactor::Constant,
        dst: BlendFactor::Zero,
        op: BlendOp::Add,
    };
    p.targets[0].blend = Some(BlendState { color: c, alpha: c });
    p.blend_constant = Vec4::new(3.0, 0.5, -1.0, 1.0);
    draw_full(
        &mut RenderTargets::new().color(&mut ct),
        &p,
        &Solid(Vec4::splat(0.8)),
        0.5,
    );
    assert_eq!(ct.pixel_bytes(1, 1), &[204, 102, 0, 204]);
}

/// Each of the 16 colour write masks, with and without blending.
#[test]
fn color_write_masks() {
    let dst = Vec4::new(0.1, 0.2, 0.3, 0.4);
    let src = Vec4::new(0.5, 0.6, 0.7, 0.8);
    for blend in [None, Some(BlendState::ADDITIVE)] {
        for mask in 0..16u8 {
            let mut ct = ColorTarget::new(4, 4, ColorFormat::Rgba32Float).unwrap();
            ct.clear(dst);
            let mut p = Pipeline::default();
            p.targets[0].write_mask = ColorMask(mask);
            p.targets[0].blend = blend;
            draw_full(
                &mut RenderTargets::new().color(&mut ct),
                &p,
                &Solid(src),
                0.5,
            );
            let new = if blend.is_some() { src + dst } else { src };
            let want = Vec4::from_array(std::array::from_fn(|i| {
                if mask & (1 << i) != 0 {
                    new[i]
                } else {
                    dst[i]
                }
            }));
            for c in ct.read_linear() {
                assert!(
                    (c - want).abs().max_element() < 1e-6,
                    "mask {mask:#06b} blend {}: {c}",
                    blend.is_some()
                );
            }
        }
    }
    // The named masks are the bits R, G, B, A.
    assert_eq!(
        ColorMask::R.0 | ColorMask::G.0 | ColorMask::B.0 | ColorMask::A.0,
        ColorMask::ALL.0
    );
}

fn srgb_to_linear(s: f64) -> f64 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}
fn linear_to_srgb(l: f64) -> f64 {
    if l <= 0.0031308 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB targets store encoded bytes (linear 0.5 is byte 188) and blend in linear space.
#[test]
fn srgb_targets_encode_and_blend_in_linear_space() {
    let mut ct = ColorTarget::new(4, 4, ColorFormat::Rgba8Srgb).unwrap();
    draw_full(
        &mut RenderTargets::new().color(&mut ct),
        &Pipeline::default(),
        &Solid(Vec4::splat(0.5)),
        0.5,
    );
    // Alpha is linear: 0.5 -> 128.
    assert_eq!(ct.pixel_bytes(2, 2), &[188, 188, 188, 128]);
    assert_eq!(&ct.read_rgba8()[..4], &[188, 188, 188, 128]);
    // Decoding gives back (close to) the linear value.
    assert!((ct.pixel(2, 2).x - 0.5).abs() < 0.003);

    // Additive blending of linear 0.25 onto the stored 188.
    let mut p = Pipeline::default();
    p.targets[0].blend = Some(BlendState::ADDITIVE);
    draw_full(
        &mut RenderTargets::new().color(&mut ct),
        &p,
        &Solid(Vec4::splat(0.25)),
        0.5,
    );
    let lin = srgb_to_linear(188.0 / 255.0) + 0.25;
    let want_rgb = (linear_to_srgb(lin) * 255.0).round() as u8;
    let want_a = ((128.0 / 255.0 + 0.25) * 255.0f64).round() as u8;
    assert_eq!(want_rgb, 225, "reference value");
    let got = ct.pixel_bytes(2, 2);
    assert_eq!(got, &[want_rgb, want_rgb, want_rgb, want_a]);
    // Blending the encoded values instead would give 188 + 64 = 252.
    assert_ne!(got[0], 252);
}

/// A shader with `Output = [Vec4; 3]` writes three targets, each with its own format, blend
/// state and write mask; outputs beyond the bound targets are ignored and targets beyond the
/// outputs are left unchanged.
#[test]
fn multiple_render_targets() {
    struct Three;
    impl FragmentShader for Three {
        type Varyings = Vec4;
        type Output = [Vec4; 3];
        fn shade(&self, _: &Fragment<Vec4>) -> Option<[Vec4; 3]> {
            Some([
                Vec4::new(1.0, 0.0, 0.0, 1.0),
                Vec4::new(0.125, 0.25, 0.375, 0.5),
                Vec4::new(0.25, 0.0, 0.0, 1.0),
            ])
        }
    }
    let mut a = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
    let mut b = ColorTarget::new(S, S, ColorFormat::Rgba32Float).unwrap();
    let mut c = ColorTarget::new(S, S, ColorFormat::R8Unorm).unwrap();
    b.clear(Vec4::splat(2.0));
    c.clear(Vec4::new(0.5, 0.0, 0.0, 1.0));
    let mut p = Pipeline::default();
    p.targets[1].write_mask = ColorMask(ColorMask::R.0 | ColorMask::A.0);
    p.targets[2].blend = Some(BlendState::ADDITIVE);
    let verts = fullscreen(0.5, Vec4::ONE);
    device()
        .draw(
            &mut RenderTargets::new()
                .color(&mut a)
                .color(&mut b)
                .color(&mut c),
            &p,
            &Pass,
            &Three,
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(a.pixel_bytes(5, 5), &[255, 0, 0, 255]);
    assert_eq!(b.pixel(5, 5), Vec4::new(0.125, 2.0, 2.0, 0.5));
    // 128/255 + 0.25 -> 191.75 -> 192.
    assert_eq!(c.pixel_bytes(5, 5), &[192]);

    // Three outputs, one target: the extra outputs are ignored.
    let mut a = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
    device()
        .draw(
            &mut RenderTargets::new().color(&mut a),
            &Pipeline::default(),
            &Pass,
            &Three,
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(a.pixel_bytes(0, 0), &[255, 0, 0, 255]);

    // One output, three targets: targets 1 and 2 are unchanged.
    let mut a = ColorTarget::new(S, S, ColorFormat::Rgba8Unorm).unwrap();
    let mut b = ColorTarget::new(S, S, ColorFormat::Rgba32Float).unwrap();
    let mut c = ColorTarget::new(S, S, ColorFormat::R8Unorm).unwrap();
    b.clear(Vec4::splat(2.0));
    device()
        .draw(
            &mut RenderTargets::new()
                .color(&mut a)
                .color(&mut b)
                .color(&mut c),
            &Pipeline::default(),
            &Pass,
            &Solid(RED),
            &Draw::new(&verts),
        )
        .unwrap();
    assert_eq!(a.pixel(1, 1), RED);
    assert!(b.read_linear().iter().all(|&v| v == Vec4::splat(2.0)));
    assert!(r8(&c).iter().all(|&v| v == 0));
}

/// Depth bias: `constant * r + slope * max(|dz/dx|, |dz/dy|)`, clamped.
#[test]
fn depth_bias_constant_slope_and_clamp() {
    let w = 64u32;
    // z from 0.2 at the left edge to 0.6 at the right: dz/dx = 0.4 / 64 per pixel, dz/dy = 0.
    let v = |x: f32, y: f32| Vert {
        pos: Vec4::new(x, y, 0.4 + 0.2 * x, 1.0),
        attr: Vec4::ONE,
    };
    let verts = [
        v(-1.0, -1.0),
        v(1.0, -1.0),
        v(1.0, 1.0),
        v(-1.0, -1.0),
        v(1.0, 1.0),
        v(-1.0, 1.0),
    ];
    let draw = |bias: DepthBias, fmt: DepthFormat| {
        let mut ds = DepthStencilTarget::new(w, w, fmt).unwrap();
        let mut p = Pipeline::default();
        p.depth_stencil.depth_write = true;
        p.raster.depth_bias = bias;
        device()
            .draw(
                &mut RenderTargets::new().depth(&mut ds),
                &p,
                &Pass,
                &Solid(RED),
                &Draw::new(&verts),
            )
            .unwrap();
        ds.read_depth()
    };
    let base = draw(DepthBias::default(), DepthFormat::D32Float);
    let slope = draw(
        DepthBias {
            constant: 0.0,
            slope: 2.0,
            clamp: 0.0,
        },
        DepthFormat::D32Float,
    );
    let clamped = draw(
        DepthBias {
            constant: 0.0,
            slope: 2.0,
            clamp: 0.01,
        },
        DepthFormat::D32Float,
    );
    for i in 0..base.len() {
        assert!(
            (slope[i] - base[i] - 2.0 * 0.4 / 64.0).abs() < 1e-6,
            "slope bias at {i}"
        );
        assert!(
            (clamped[i] - base[i] - 0.01).abs() < 1e-6,
            "clamped bias at {i}"
        );
    }
    // D24: a constant of 10 moves every depth by 10 units of 2^-24 (within rounding).
    let base = draw(DepthBias::default(), DepthFormat::D24UnormS8Uint);
    let biased = draw(
        DepthBias {
            constant: 10.0,
            slope: 0.0,
            clamp: 0.0,
        },
        DepthFormat::D24UnormS8Uint,
    );
    for i in 0..base.len() {
        let units = (biased[i] as f64 - base[i] as f64) * 16_777_215.0;
        assert!(
            (units - 10.0).abs() <= 1.01,
            "constant bias at {i}: {units} units"
        );
    }
}

/// The interpolated attribute, declared never to discard (the back end then tests and
/// writes depth for a whole 8x8 block before shading).
struct InterpNoDiscard;
impl FragmentShader for InterpNoDiscard {
    type Varyings = Vec4;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(*f.varyings())
    }
}

/// The interpolated attribute, with a scattered fifth of the pixels discarded (blocks whose
/// quads keep one, two, three or four lanes).
struct InterpSomeDiscarded;
impl FragmentShader for InterpSomeDiscarded {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        let (x, y) = f.pixel();
        ((7 * x + 3 * y) % 5 != 0).then_some(*f.varyings())
    }
}

/// Which fragment shader [`render_blocks`] runs.
#[derive(Clone, Copy, Debug)]
enum BlockFs {
    /// [`Interp`]: may discard (as far as the back end knows), never does.
    MayDiscard,
    /// [`InterpNoDiscard`].
    NoDiscard,
    /// [`InterpSomeDiscarded`].
    Discards,
}

/// Large triangles at varying w (perspective) and depth, overlapping, half transparent: their
/// 8x8 blocks are mostly fully covered.
fn block_scene(rng: &mut Rng) -> Vec<Vert> {
    let mut v = Vec::new();
    for _ in 0..6 {
        for _ in 0..3 {
            let w = rng.range(0.5, 3.0);
            v.push(Vert {
                pos: Vec4::new(
                    rng.range(-1.6, 1.6) * w,
                    rng.range(-1.6, 1.6) * w,
                    rng.range(0.0, 1.0) * w,
                    w,
                ),
                attr: Vec4::new(rng.f32(), rng.f32(), rng.f32(), rng.range(0.2, 0.9)),
            });
        }
    }
    v
}

/// One draw of `verts` with the fragment program `fs` names.
fn draw_block_fs(
    dev: &Device,
    t: &mut RenderTargets,
    p: &Pipeline,
    fs: BlockFs,
    verts: &[Vert],
) -> DrawStats {
    let draw = Draw::new(verts);
    match fs {
        BlockFs::MayDiscard => dev.draw(t, p, &Pass, &Interp, &draw),
        BlockFs::NoDiscard => dev.draw(t, p, &Pass, &InterpNoDiscard, &draw),
        BlockFs::Discards => dev.draw(t, p, &Pass, &InterpSomeDiscarded, &draw),
    }
    .unwrap()
}

/// Renders the scene into fresh targets; with `strips`, as vertical scissor strips 3 pixels
/// wide, so that no 8x8 block is inside the rectangle a primitive is rasterized in and every
/// pixel goes through the per-quad path.
fn render_blocks(
    verts: &[Vert],
    p: &Pipeline,
    format: DepthFormat,
    fs: BlockFs,
    strips: bool,
) -> (Vec<u8>, Vec<f32>, u64) {
    let (w, h) = (160u32, 120u32);
    let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    let mut ds = DepthStencilTarget::new(w, h, format).unwrap();
    ct.clear(Vec4::new(0.1, 0.2, 0.3, 1.0));
    ds.clear_depth(1.0);
    let rects: Vec<Option<Rect>> = if strips {
        (0..w)
            .step_by(3)
            .map(|x| {
                Some(Rect {
                    x,
                    y: 0,
                    width: 3.min(w - x),
                    height: h,
                })
            })
            .collect()
    } else {
        vec![None]
    };
    let mut written = 0;
    for r in rects {
        let mut q = *p;
        q.scissor = r;
        let mut t = RenderTargets::new().color(&mut ct).depth(&mut ds);
        written += draw_block_fs(&device(), &mut t, &q, fs, verts)
            .raster
            .fragments_written;
    }
    (ct.read_rgba8(), ds.read_depth(), written)
}

#[test]
fn fully_covered_blocks_give_the_bits_of_the_per_quad_path() {
    let mut rng = Rng::new(7);
    for case in 0..4 {
        let verts = block_scene(&mut rng);
        for blend in [None, Some(BlendState::ALPHA), Some(BlendState::ADDITIVE)] {
            for format in [DepthFormat::D24UnormS8Uint, DepthFormat::D32Float] {
                for fs in [BlockFs::MayDiscard, BlockFs::NoDiscard, BlockFs::Discards] {
                    let mut p = Pipeline::default();
                    p.depth_stencil = DepthStencilState::LESS_WRITE;
                    p.targets[0].blend = blend;
                    let whole = render_blocks(&verts, &p, format, fs, false);
                    let strips = render_blocks(&verts, &p, format, fs, true);
                    assert!(
                        whole.2 > 2_000,
                        "case {case}: the scene covers much of the target"
                    );
                    assert_eq!(
                        whole.2, strips.2,
                        "case {case} {blend:?} {format:?}: fragments written"
                    );
                    assert!(
                        whole.0 == strips.0,
                        "case {case} {blend:?} {format:?} {fs:?}: colours"
                    );
                    let same_depth = whole
                        .1
                        .iter()
                        .zip(&strips.1)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(
                        same_depth,
                        "case {case} {blend:?} {format:?} {fs:?}: depths"
                    );
                }
            }
        }
    }
}

/// Large overlapping triangles, each at one depth (the same z and w at its three vertices,
/// as a screen-aligned quad has): the blocks' constant-depth path. One triangle lies at
/// window depth 0, which that path leaves to the general one.
fn constant_depth_scene(rng: &mut Rng) -> Vec<Vert> {
    let mut v = Vec::new();
    for t in 0..6 {
        let w = rng.range(0.5, 3.0);
        let z = if t == 5 { 0.0 } else { rng.range(0.0, 1.0) * w };
        for _ in 0..3 {
            v.push(Vert {
                pos: Vec4::new(rng.range(-1.6, 1.6) * w, rng.range(-1.6, 1.6) * w, z, w),
                attr: Vec4::new(rng.f32(), rng.f32(), rng.f32(), rng.range(0.2, 0.9)),
            });
        }
    }
    v
}

#[test]
fn constant_depth_blocks_give_the_bits_of_the_per_quad_path() {
    let mut rng = Rng::new(11);
    for case in 0..4 {
        let verts = constant_depth_scene(&mut rng);
        for compare in [CompareFunction::Less, CompareFunction::LessEqual] {
            for format in [DepthFormat::D24UnormS8Uint, DepthFormat::D32Float] {
                for fs in [BlockFs::MayDiscard, BlockFs::NoDiscard, BlockFs::Discards] {
                    let mut p = Pipeline::default();
                    p.depth_stencil = DepthStencilState::LESS_WRITE;
                    p.depth_stencil.depth_compare = compare;
                    let whole = render_blocks(&verts, &p, format, fs, false);
                    let strips = render_blocks(&verts, &p, format, fs, true);
                    let what = format!("case {case} {compare:?} {format:?} {fs:?}");
                    assert!(
                        whole.2 > 2_000,
                        "{what}: the scene covers much of the target"
                    );
                    assert_eq!(whole.2, strips.2, "{what}: fragments written");
                    assert!(whole.0 == strips.0, "{what}: colours");
                    let same_depth = whole
                        .1
                        .iter()
                        .zip(&strips.1)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same_depth, "{what}: depths");
                }
            }
        }
    }
}

#[test]
fn every_depth_function_gives_the_per_quad_bits_in_full_blocks() {
    use protok::CompareFunction as F;
    let mut rng = Rng::new(11);
    for case in 0..2 {
        let verts = block_scene(&mut rng);
        for compare in [
            F::Never,
            F::Less,
            F::Equal,
            F::LessEqual,
            F::Greater,
            F::NotEqual,
            F::GreaterEqual,
            F::Always,
        ] {
            for write in [true, false] {
                for fs in [BlockFs::MayDiscard, BlockFs::NoDiscard, BlockFs::Discards] {
                    let mut p = Pipeline::default();
                    p.depth_stencil = DepthStencilState {
                        depth_compare: compare,
                        depth_write: write,
                        stencil: None,
                    };
                    let f = DepthFormat::D24UnormS8Uint;
                    let whole = render_blocks(&verts, &p, f, fs, false);
                    let strips = render_blocks(&verts, &p, f, fs, true);
                    let what = format!("case {case} {compare:?} write {write} {fs:?}");
                    assert_eq!(whole.2, strips.2, "{what}: fragments written");
                    assert!(whole.0 == strips.0, "{what}: colours");
                    assert!(whole.1 == strips.1, "{what}: depths");
                }
            }
        }
    }
}

/// Every merge specialisation against the portable back end (the path of a CPU without
/// AVX2: the inline RGBA8 store, the inline RGBA8 blend, or the general merge for every
/// other state, each run here): the same colours, depths, stencil values and
/// counters, with early and late tests, discards, both depth formats, blending, masks and
/// stencil, drawn twice so that the second draw tests against the first.
#[test]
fn the_portable_back_end_gives_the_bits_of_every_specialisation() {
    let stencil = StencilState {
        front: StencilFace {
            compare: CompareFunction::NotEqual,
            fail_op: StencilOp::Invert,
            depth_fail_op: StencilOp::DecrementClamp,
            pass_op: StencilOp::IncrementClamp,
        },
        back: StencilFace {
            compare: CompareFunction::Always,
            fail_op: StencilOp::Keep,
            depth_fail_op: StencilOp::Zero,
            pass_op: StencilOp::Replace,
        },
        read_mask: 0x0F,
        write_mask: 0xFE,
        reference: 3,
    };
    let render = |verts: &[Vert], p: &Pipeline, format, fs: BlockFs, depth: bool, portable| {
        let (w, h) = (96u32, 80u32);
        let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
        let mut ds = DepthStencilTarget::new(w, h, format).unwrap();
        ct.clear(Vec4::new(0.1, 0.2, 0.3, 1.0));
        ds.clear_depth(0.75);
        ds.clear_stencil(1);
        let dev = Device::new(2).unwrap().with_portable_back_end(portable);
        assert_eq!(dev.portable_back_end(), portable);
        let mut stats = Vec::new();
        for _ in 0..2 {
            let mut t = RenderTargets::new().color(&mut ct);
            if depth {
                t = t.depth(&mut ds);
            }
            stats.push(draw_block_fs(&dev, &mut t, p, fs, verts).raster);
        }
        (ct.read_rgba8(), ds.read_depth(), ds.read_stencil(), stats)
    };
    let mut rng = Rng::new(23);
    let verts = block_scene(&mut rng);
    let mut checked = 0;
    for depth in [false, true] {
        for with_stencil in [false, true] {
            for blend in [None, Some(BlendState::ALPHA), Some(BlendState::ADDITIVE)] {
                for mask in [ColorMask::ALL, ColorMask(0b0111)] {
                    for fs in [BlockFs::MayDiscard, BlockFs::NoDiscard, BlockFs::Discards] {
                        for format in [DepthFormat::D24UnormS8Uint, DepthFormat::D32Float] {
                            if with_stencil && (!depth || format == DepthFormat::D32Float) {
                                continue;
                            }
                            let mut p = Pipeline::default();
                            p.depth_stencil = DepthStencilState::LESS_WRITE;
                            // The second draw passes where the first wrote its own depths.
                            p.depth_stencil.depth_compare = CompareFunction::LessEqual;
                            p.depth_stencil.stencil = with_stencil.then_some(stencil);
                            p.targets[0].blend = blend;
                            p.targets[0].write_mask = mask;
                            let wide = render(&verts, &p, format, fs, depth, false);
                            let portable = render(&verts, &p, format, fs, depth, true);
                            let what = format!(
                                "depth {depth} stencil {with_stencil} {blend:?} {mask:?} \
                                 {fs:?} {format:?}"
                            );
                            assert!(
                                wide.3.iter().all(|s| s.fragments_written > 1_000),
                                "{what}: the scene covers much of the target"
                            );
                            assert_eq!(wide.3, portable.3, "{what}: counters");
                            assert!(wide.0 == portable.0, "{what}: colours");
                            assert!(wide.1 == portable.1, "{what}: depths");
                            assert!(wide.2 == portable.2, "{what}: stencil");
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    // Blends x masks x shaders, times the (depth, stencil, format) combinations.
    assert_eq!(checked, 3 * 2 * 3 * (2 + 2 + 1));
}

/// Clears are deferred into the next draw's tiles. Whatever a target held before, after a
/// clear every read sees the cleared value at once; the next draw tests against it (depth
/// and stencil) and leaves it in every pixel it does not write: in tiles with no primitive,
/// in the partial tiles at the right and bottom edges, in every colour format. A target
/// bound beside it without a clear keeps its own contents.
#[test]
fn deferred_clears_reach_every_pixel_and_every_test() {
    let (w, h) = (150u32, 90u32);
    let inside = |x: u32, y: u32| (10..20).contains(&x) && (70..80).contains(&y);
    let formats = [
        ColorFormat::Rgba8Unorm,
        ColorFormat::R8Unorm,
        ColorFormat::Rgb8Unorm,
        ColorFormat::Rgba16Float,
        ColorFormat::Rgba32Float,
    ];
    let encode = |f: ColorFormat, c: Vec4| {
        let mut px = vec![0u8; f.bytes_per_pixel()];
        f.encode(c, &mut px);
        px
    };
    let (cleared, drawn) = (
        Vec4::new(0.5, 0.25, 1.0, 0.75),
        Vec4::new(1.0, 0.0, 0.5, 1.0),
    );
    let key = |z: f32| {
        let f = DepthFormat::D24UnormS8Uint;
        f.dequantize(f.quantize(z))
    };
    let mut rng = Rng::new(11);
    for f in formats {
        // Colour target 0 (format `f`) is drawn; target 1 is bound but not written.
        for clear in [[true, false], [false, true]] {
            let mut c = [
                ColorTarget::new(w, h, f).unwrap(),
                ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap(),
            ];
            // Stale contents everywhere: random colours, depth 0.2 and stencil 3.
            let mut stale = Vec::new();
            for t in c.iter_mut() {
                let bpp = t.format().bytes_per_pixel();
                let bytes: Vec<u8> = (0..w * h * bpp as u32)
                    .map(|_| (rng.next_u64() >> 56) as u8)
                    .collect();
                t.write_pixels(&bytes).unwrap();
                stale.push(bytes);
            }
            let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
            let mut p = Pipeline::default();
            p.depth_stencil.depth_compare = CompareFunction::Always;
            p.depth_stencil.depth_write = true;
            let mut replace = StencilState::default();
            replace.front.pass_op = StencilOp::Replace;
            replace.back.pass_op = StencilOp::Replace;
            replace.reference = 3;
            p.depth_stencil.stencil = Some(replace);
            draw_full(
                &mut RenderTargets::new().depth(&mut ds),
                &p,
                &Solid(drawn),
                0.2,
            );
            assert_eq!((ds.depth(5, 5), ds.stencil(5, 5)), (key(0.2), 3));
            // The clears.
            for (t, &cl) in c.iter_mut().zip(&clear) {
                if cl {
                    t.clear(cleared);
                }
            }
            ds.clear_depth(0.6);
            ds.clear_stencil(7);
            let fmts = [f, ColorFormat::Rgba8Unorm];
            let outside = |k: usize, x: u32, y: u32| -> Vec<u8> {
                if clear[k] {
                    encode(fmts[k], cleared)
                } else {
                    let bpp = fmts[k].bytes_per_pixel();
                    let i = (y * w + x) as usize * bpp;
                    stale[k][i..i + bpp].to_vec()
                }
            };
            for (x, y) in [(0, 0), (149, 89), (64, 64), (130, 5)] {
                for (k, t) in c.iter().enumerate() {
                    assert_eq!(
                        t.pixel_bytes(x, y),
                        outside(k, x, y),
                        "{f:?} before the draw"
                    );
                }
                assert_eq!((ds.depth(x, y), ds.stencil(x, y)), (key(0.6), 7));
            }
            // A rectangle at depth 0.5 that passes only against the cleared depth (0.6, not
            // 0.2) and the cleared stencil (7, not 3), then one at 0.7 behind the clear.
            let mut p = Pipeline::default();
            p.depth_stencil = DepthStencilState::LESS_WRITE;
            let mut equal7 = StencilState::default();
            equal7.front.compare = CompareFunction::Equal;
            equal7.back.compare = CompareFunction::Equal;
            equal7.front.pass_op = StencilOp::IncrementClamp;
            equal7.back.pass_op = StencilOp::IncrementClamp;
            equal7.reference = 7;
            p.depth_stencil.stencil = Some(equal7);
            for (z, r) in [
                (0.5, [10.0, 70.0, 20.0, 80.0]),
                (0.7, [100.0, 10.0, 140.0, 50.0]),
            ] {
                let mut verts = px_tris(&px_rect(r[0], r[1], r[2], r[3]), w, h, drawn);
                for v in verts.iter_mut() {
                    v.pos.z = z;
                }
                let (c0, c1) = c.split_at_mut(1);
                let mut t = RenderTargets::new()
                    .color(&mut c0[0])
                    .color(&mut c1[0])
                    .depth(&mut ds);
                device()
                    .draw(&mut t, &p, &Pass, &Solid(drawn), &Draw::new(&verts))
                    .unwrap();
            }
            for y in 0..h {
                for x in 0..w {
                    let (want0, z, s) = if inside(x, y) {
                        (encode(f, drawn), key(0.5), 8)
                    } else {
                        (outside(0, x, y), key(0.6), 7)
                    };
                    assert_eq!(c[0].pixel_bytes(x, y), want0, "{f:?} {clear:?} ({x}, {y})");
                    assert_eq!(
                        c[1].pixel_bytes(x, y),
                        outside(1, x, y),
                        "{clear:?} ({x}, {y})"
                    );
                    assert_eq!((ds.depth(x, y), ds.stencil(x, y)), (z, s), "({x}, {y})");
                }
            }
        }
    }
}

/// A clear that no draw consumes is what every read returns (rows, images, pixels, the
/// shadow-map fetch); an upload after a clear replaces it, and a clone keeps it.
#[test]
fn pending_clears_read_back_and_give_way_to_uploads() {
    let (w, h) = (70u32, 3u32);
    let mut t = ColorTarget::new(w, h, ColorFormat::Rgba8Unorm).unwrap();
    let image: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 % 251) as u8).collect();
    t.write_pixels(&image).unwrap();
    t.clear(Vec4::new(0.0, 1.0, 0.0, 1.0));
    let green: Vec<u8> = [0u8, 255, 0, 255].repeat((w * h) as usize);
    assert_eq!(t.read_rgba8(), green);
    assert_eq!(t.clone().read_rgba8(), green);
    let mut row = vec![0u8; w as usize * 4];
    t.read_row(2, &mut row).unwrap();
    assert_eq!(row, green[..row.len()]);
    assert!(t
        .read_linear()
        .iter()
        .all(|&c| c == Vec4::new(0.0, 1.0, 0.0, 1.0)));
    assert_eq!(t.fetch(0, 69, 2), Vec4::new(0.0, 1.0, 0.0, 1.0));
    t.write_pixels(&image).unwrap();
    assert_eq!(t.read_rgba8(), image);

    let mut d = DepthStencilTarget::new(w, h, DepthFormat::D32Float).unwrap();
    d.clear_depth(0.375);
    d.clear_stencil(9); // No stencil aspect: no effect.
    assert!(d.read_depth().iter().all(|&z| z == 0.375));
    assert!(d.read_stencil().iter().all(|&s| s == 0));
    assert_eq!(
        d.fetch_footprint(0, [3, 4], [1, 2], 0),
        [Vec4::splat(0.375); 4]
    );
    let shadow = Sampler {
        compare: Some(CompareFunction::LessEqual),
        ..Sampler::default()
    };
    assert_eq!(
        shadow.sample_compare(&d, protok::glam::Vec2::new(0.5, 0.5), 0.37),
        1.0
    );
    assert_eq!(
        shadow.sample_compare(&d, protok::glam::Vec2::new(0.5, 0.5), 0.38),
        0.0
    );
}
