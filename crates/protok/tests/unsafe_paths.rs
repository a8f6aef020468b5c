//! The `unsafe` in protok: the tile loop calls its pixel back end compiled for AVX2/FMA/BMI
//! when the CPU reports those features at run time, and the back end uses SSE2 instructions
//! (the x86-64 baseline) to pack and decode RGBA8 quads and for the block depth test. These
//! tests drive that back end through the paths of the tile loop (fully covered 8x8 blocks,
//! partial blocks, partial tiles, depth test, blending, one and two workers) on targets small
//! enough for Miri:
//!
//! ```text
//! MIRIFLAGS="-Zmiri-tree-borrows -Zmiri-ignore-leaks" \
//! RUSTFLAGS="-C target-feature=+avx2,+fma,+bmi1,+bmi2,+popcnt,+lzcnt" \
//!     cargo +nightly miri test -p protok --test unsafe_paths
//! ```
//!
//! With the features enabled at compile time the run-time detection reports them under Miri,
//! so the wide back end runs; without them Miri checks the portable path. Tree Borrows: the
//! worker pool's crossbeam-epoch is written for it and fails Stacked Borrows; the leaks are
//! crossbeam-epoch's per-thread records. Outside Miri these are ordinary tests of the same
//! properties.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::Vec4;
use protok::*;

/// Wider than one 64-pixel tile and not a multiple of it: a full tile and a partial one.
const W: u32 = 72;
const H: u32 = 20;

#[test]
fn a_rectangle_across_two_tiles_is_hit_exactly_once_inside_it() {
    // [3, 69) x [2, 18): fully covered blocks inside, partial blocks on every side.
    let rect = px_rect(3.0, 2.0, 69.0, 18.0);
    let counts = hit_counts(W, H, &rect, &Pipeline::default());
    for y in 0..H {
        for x in 0..W {
            let inside = (3..69).contains(&x) && (2..18).contains(&y);
            assert_eq!(
                counts[(y * W + x) as usize],
                inside as u8,
                "pixel ({x}, {y})"
            );
        }
    }
}

/// Two overlapping rectangles at different depths, the nearer half transparent, into RGBA8
/// and D32F with the depth test: the same bits for 1 and 2 workers, and the blend formula
/// where they overlap.
#[test]
fn depth_and_blending_give_the_formula_and_the_same_bits_for_any_worker_count() {
    let far = Vec4::new(0.0, 0.0, 1.0, 1.0);
    let near = Vec4::new(1.0, 0.0, 0.0, 0.5);
    let mut pipeline = Pipeline::default();
    pipeline.depth_stencil.depth_compare = CompareFunction::Less;
    pipeline.depth_stencil.depth_write = true;
    pipeline.targets[0].blend = Some(BlendState::ALPHA);
    let frame = |workers: usize| {
        let device = Device::new(workers).expect("device");
        let mut color = ColorTarget::new(W, H, ColorFormat::Rgba8Unorm).unwrap();
        let mut depth = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
        color.clear(Vec4::ZERO);
        depth.clear_depth(1.0);
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        for (rect, z, c) in [
            (px_rect(1.0, 1.0, 50.0, 19.0), 0.75, far),
            (px_rect(20.0, 3.0, 71.0, 15.0), 0.25, near),
        ] {
            let verts: Vec<Vert> = rect
                .iter()
                .flat_map(|t| t.iter().map(|p| px_vert(p[0], p[1], z, W, H, c)))
                .collect();
            device
                .draw(
                    &mut targets,
                    &pipeline,
                    &Pass,
                    &Solid(c),
                    &Draw::new(&verts),
                )
                .expect("draw");
        }
        drop(targets);
        (color, depth)
    };
    let (c1, d1) = frame(1);
    let (c2, d2) = frame(2);
    for y in 0..H {
        for x in 0..W {
            assert_eq!(
                c1.pixel_bytes(x, y),
                c2.pixel_bytes(x, y),
                "colour ({x}, {y})"
            );
            assert_eq!(
                d1.depth(x, y).to_bits(),
                d2.depth(x, y).to_bits(),
                "depth ({x}, {y})"
            );
        }
    }
    // Over the blue far rectangle, half red: (0.5, 0, 0.5) in colour, 0.5 + 0.5 x 0.5 alpha
    // = 0.75 (the ALPHA state blends alpha like colour).
    assert_eq!(c1.pixel_bytes(30, 8), &[128, 0, 128, 191]);
    assert_eq!(d1.depth(30, 8), 0.25);
    // Only the near one, over the cleared (0, 0, 0, 0) background: alpha 0.5 x 0.5.
    assert_eq!(c1.pixel_bytes(60, 8), &[128, 0, 0, 64]);
    // Only the far one; and a pixel neither covers.
    assert_eq!(c1.pixel_bytes(5, 8), &[0, 0, 255, 255]);
    assert_eq!(c1.pixel_bytes(60, 18), &[0, 0, 0, 0]);
}
