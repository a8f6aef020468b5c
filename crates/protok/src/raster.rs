//! Rasterization, per screen tile: coverage of 8x8 blocks and 2x2 quads, interpolation, the
//! fragment stage, and the merge stage.
//!
//! Stage: the back end. One worker owns one tile of every bound target at a time and runs the
//! tile's primitives in submission order, so the result equals a serial run bit for bit.
//! Inside a tile, 8x8 blocks are first classified by their corners against the three edge
//! functions: blocks outside any edge are skipped, blocks inside all three skip per-pixel
//! coverage. Fragments are then shaded in 2x2 quads (helper lanes interpolated for
//! derivatives), with the early depth test whenever the shader cannot change its outcome.
use crate::merge::{apply_write_mask, blend, depth_test, stencil_test, stencil_write};
use crate::pipeline::{BlendState, CompareFunction, StencilState, MAX_COLOR_TARGETS};
use crate::resources::format::{
    blend_over_rgba8_quad, rgba8_quad_to_f32, unorm8x4_quad, ColorFormat, DepthFormat,
};
use crate::resources::target::{ClearPixel, TILE_SHIFT, TILE_SIZE};
use crate::setup::{block_inside, block_outside, RasterPrim, SUBPIXEL};
use crate::shader::{FragmentOutput, FragmentShader, Quad, QuadSource};
use crate::varyings::{Varyings, Weights};
use glam::Vec4;

/// Side of the blocks classified before per-pixel work.
const BLOCK: i32 = 8;

/// Merge specialisation bits, fixed per draw and compiled into the raster loop (a const
/// generic), so the per-fragment code has no branches for state the draw does not use.
pub(crate) mod merge_kind {
    /// A depth test or depth write is enabled and a depth buffer is bound.
    pub const DEPTH: u8 = 1;
    /// A stencil test is enabled and the depth buffer has a stencil aspect.
    pub const STENCIL: u8 = 2;
    /// One RGBA8 unorm target written without blending or masking: a direct 4-byte store.
    pub const FAST_RGBA8: u8 = 4;
    /// One RGBA8 unorm target, blended, all channels written: decode and encode inline.
    pub const BLEND_RGBA8: u8 = 8;
}
use merge_kind::{BLEND_RGBA8, DEPTH, FAST_RGBA8, STENCIL};

/// Depth test state of a draw with a bound depth buffer.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DepthCtx {
    pub format: DepthFormat,
    pub compare: CompareFunction,
    pub write: bool,
}

/// Merge state of one colour target.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TargetCtx {
    pub format: ColorFormat,
    pub blend: Option<BlendState>,
    pub mask: u8,
    pub constant: Vec4,
}

/// Everything the back end needs about a draw besides the primitives.
#[derive(Clone, Debug)]
pub(crate) struct BackEnd {
    pub depth: Option<DepthCtx>,
    pub stencil: Option<StencilState>,
    pub targets: Vec<TargetCtx>,
    pub zmin: f32,
    pub zmax: f32,
    /// Early tests allowed (the shader can't change their outcome or side effects).
    pub early: bool,
    /// The first target blends with [`BlendState::ALPHA`] (the inline RGBA8 blend then
    /// skips the factor lookups).
    pub alpha_over: bool,
    /// The framebuffer origin is the lower-left corner (`FillRule::BottomLeft`).
    pub lower_left: bool,
    /// Framebuffer height in pixels (window y = height - 1 - row with `lower_left`).
    pub fb_height: i32,
}

/// The slices of every bound target that belong to one tile.
pub(crate) struct TileTargets<'a> {
    pub x0: i32,
    pub y0: i32,
    pub colors: Vec<&'a mut [u8]>,
    pub depth: Option<&'a mut [u32]>,
    pub stencil: Option<&'a mut [u8]>,
}

/// The deferred clears of a draw's targets, which every tile writes before its first
/// primitive: per colour target (in binding order) its clear pixel, and the depth key and
/// stencil value.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct TileClear {
    pub colors: [Option<ClearPixel>; MAX_COLOR_TARGETS],
    pub depth: Option<u32>,
    pub stencil: Option<u8>,
}

impl TileClear {
    /// Writes the clears into one tile's slices.
    pub fn apply(&self, tile: &mut TileTargets) {
        for (c, px) in tile.colors.iter_mut().zip(&self.colors) {
            if let Some(px) = px {
                px.fill(c);
            }
        }
        if let (Some(d), Some(k)) = (tile.depth.as_deref_mut(), self.depth) {
            d.fill(k);
        }
        if let (Some(s), Some(v)) = (tile.stencil.as_deref_mut(), self.stencil) {
            s.fill(v);
        }
    }
}

/// Counters of the back end (summed over tiles; the sum is independent of scheduling).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RasterStats {
    /// 2x2 quads with at least one covered lane.
    pub quads: u64,
    /// Covered fragments (before any test).
    pub fragments_covered: u64,
    /// Fragments the fragment shader ran on.
    pub fragments_shaded: u64,
    /// Fragments discarded by the shader.
    pub fragments_discarded: u64,
    /// Fragments that failed the stencil test.
    pub stencil_failed: u64,
    /// Fragments that failed the depth test.
    pub depth_failed: u64,
    /// Fragments that reached the colour targets.
    pub fragments_written: u64,
}

impl RasterStats {
    pub(crate) fn add(&mut self, o: &RasterStats) {
        self.quads += o.quads;
        self.fragments_covered += o.fragments_covered;
        self.fragments_shaded += o.fragments_shaded;
        self.fragments_discarded += o.fragments_discarded;
        self.stencil_failed += o.stencil_failed;
        self.depth_failed += o.depth_failed;
        self.fragments_written += o.fragments_written;
    }
}

/// Rasterizes one primitive into one tile.
#[inline(always)]
pub(crate) fn rasterize<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    prim: &RasterPrim<FS::Varyings>,
    tile: &mut TileTargets,
    stats: &mut RasterStats,
) {
    let x0 = prim.bbox[0].max(tile.x0);
    let y0 = prim.bbox[1].max(tile.y0);
    let x1 = prim.bbox[2].min(tile.x0 + TILE_SIZE as i32);
    let y1 = prim.bbox[3].min(tile.y0 + TILE_SIZE as i32);
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let e = &prim.edges;
    // Small primitives (most of a dense mesh) skip the block classification.
    if x1 - x0 <= BLOCK && y1 - y0 <= BLOCK {
        quads::<FS, M>(
            fs,
            be,
            prim,
            tile,
            [x0, y0, x1, y1],
            [x0, y0, x1, y1],
            false,
            stats,
        );
        return;
    }
    let mut by = y0 & !(BLOCK - 1);
    while by < y1 {
        let mut bx = x0 & !(BLOCK - 1);
        while bx < x1 {
            if !block_outside(e, bx, by, BLOCK) {
                let full = block_inside(e, bx, by, BLOCK);
                if full && bx >= x0 && by >= y0 && bx + BLOCK <= x1 && by + BLOCK <= y1 {
                    shade_block::<FS, M>(fs, be, prim, tile, bx, by, stats);
                    bx += BLOCK;
                    continue;
                }
                let area = [
                    bx.max(x0),
                    by.max(y0),
                    (bx + BLOCK).min(x1),
                    (by + BLOCK).min(y1),
                ];
                quads::<FS, M>(fs, be, prim, tile, area, [x0, y0, x1, y1], full, stats);
            }
            bx += BLOCK;
        }
        by += BLOCK;
    }
}

/// Coverage of the 2x2 quads over `area` (pixels `[x0, y0, x1, y1)`), restricted to `rect`;
/// `full` when the area is known to be inside all three edges.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn quads<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    prim: &RasterPrim<FS::Varyings>,
    tile: &mut TileTargets,
    area: [i32; 4],
    rect: [i32; 4],
    full: bool,
    stats: &mut RasterStats,
) {
    let e = &prim.edges;
    let [x0, y0, x1, y1] = rect;
    let step_x: [i64; 3] = std::array::from_fn(|i| e[i].a * SUBPIXEL);
    let step_y: [i64; 3] = std::array::from_fn(|i| e[i].b * SUBPIXEL);
    // What each lane adds to the quad's edge value, less the edge's smallest inside value:
    // lane l is inside edge i where `ev[i] + off[i][l] >= 0` (`min` is 0 or 1 and edge values
    // stay far inside i64, so nothing overflows). The sign bits of the three sums, or-ed,
    // test all three edges at once, without a branch (4-lane adds, ors and one sign-bit
    // mask under AVX2).
    let off: [[i64; 4]; 3] = std::array::from_fn(|i| {
        let (sx, sy) = (step_x[i], step_y[i]);
        [0, sx, sy, sx + sy].map(|o| o - e[i].min)
    });
    let qx_start = area[0] & !1;
    // The pixel columns inside `rect`, bit k for column `qx_start + k`: the area is at most a
    // block wide (plus the column `qx_start` adds), so 2 * BLOCK bits hold every column the
    // loop visits.
    debug_assert!(area[2] - qx_start <= 2 * BLOCK);
    let column_bits = |n: i32| (1u32 << n.clamp(0, 2 * BLOCK)) - 1;
    let columns = column_bits(x1 - qx_start) & !column_bits(x0 - qx_start);
    let mut qy = area[1] & !1;
    while qy < area[3] {
        let mut ev: [i64; 3] = std::array::from_fn(|i| e[i].at_pixel(qx_start, qy));
        // A quad's lanes inside `rect` are its columns' two bits times `rows`: 1 puts them
        // at lanes 0-1 (row qy), 4 at lanes 2-3 (row qy + 1), 5 at both.
        let rows = ((qy >= y0) & (qy < y1)) as u32 | (((qy + 1 >= y0) & (qy + 1 < y1)) as u32) << 2;
        let mut cols = columns;
        let mut qx = qx_start;
        while qx < area[2] {
            let in_rect = ((cols & 3) * rows) as u8;
            let mask = if full {
                in_rect
            } else {
                !outside_lanes(&ev, &off) & in_rect
            };
            if mask != 0 {
                shade_quad::<FS, M>(fs, be, prim, tile, qx, qy, mask, ev[0], ev[2], stats);
            }
            for i in 0..3 {
                ev[i] += 2 * step_x[i];
            }
            cols >>= 2;
            qx += 2;
        }
        qy += 2;
    }
}

/// The lanes of a quad outside some edge, bit l for lane l: lane l is outside edge i where
/// `ev[i] + off[i][l] < 0` (see `quads`). On x86-64 two SSE2 halves of two lanes each (adds,
/// ors and the sign bits), where the scalar form compiled to about 29 instructions.
#[inline(always)]
fn outside_lanes(ev: &[i64; 3], off: &[[i64; 4]; 3]) -> u8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above); each load reads two i64 inside `off[i]`
    // (offsets 0 and 2 of four), unaligned loads allowed.
    unsafe {
        use std::arch::x86_64::*;
        let sum = |i: usize, h: usize| {
            let o = _mm_loadu_si128(off[i].as_ptr().add(2 * h).cast());
            _mm_add_epi64(_mm_set1_epi64x(ev[i]), o)
        };
        let half = |h: usize| _mm_or_si128(_mm_or_si128(sum(0, h), sum(1, h)), sum(2, h));
        let lo = _mm_movemask_pd(_mm_castsi128_pd(half(0)));
        let hi = _mm_movemask_pd(_mm_castsi128_pd(half(1)));
        (lo | hi << 2) as u8
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        let mut outside = 0u8;
        for l in 0..4 {
            let v = (ev[0] + off[0][l]) | (ev[1] + off[1][l]) | (ev[2] + off[2][l]);
            outside |= ((v < 0) as u8) << l;
        }
        outside
    }
}

/// Screen-space barycentrics, window depths and depth keys of the four lanes of a quad.
#[derive(Clone, Copy)]
struct QuadPrep {
    lin: [(f32, f32); 4],
    depth: [f32; 4],
    keys: [u32; 4],
}

/// The lanes' barycentrics from the exact edge functions at lane 0 (`e_ab0`, `e_ca0`),
/// stepped to the other lanes by the per-pixel increments of the same functions; their
/// depths, and the depth keys quantized once for the test and the write.
#[inline(always)]
fn prepare<V, const M: u8>(be: &BackEnd, prim: &RasterPrim<V>, e_ab0: i64, e_ca0: i64) -> QuadPrep {
    let mut lin = [(0.0f32, 0.0f32); 4];
    let mut depth = [0.0f32; 4];
    let (lb0, lc0) = lane0(prim, e_ab0, e_ca0);
    let (sb, sc) = lane_steps(prim);
    for l in 0..4 {
        let (lb, lc) = (lb0 + sb[l], lc0 + sc[l]);
        lin[l] = (lb, lc);
        depth[l] = window_depth(be, prim, lb, lc);
    }
    let mut keys = [0u32; 4];
    if let (true, Some(dc)) = (M & DEPTH != 0, &be.depth) {
        keys = dc.format.quantize_many(&depth);
    }
    QuadPrep { lin, depth, keys }
}

/// Barycentrics (b, c) of a quad's lane 0 from the exact edge functions there.
#[inline(always)]
fn lane0<V>(prim: &RasterPrim<V>, e_ab0: i64, e_ca0: i64) -> (f32, f32) {
    (e_ca0 as f32 * prim.inv_area, e_ab0 as f32 * prim.inv_area)
}

/// What lanes 0..4 of a quad add to lane 0's barycentrics b and c.
#[inline(always)]
fn lane_steps<V>(prim: &RasterPrim<V>) -> ([f32; 4], [f32; 4]) {
    let [bx, by] = prim.lb_step;
    let [cx, cy] = prim.lc_step;
    ([0.0, bx, by, bx + by], [0.0, cx, cy, cx + cy])
}

/// Window depth at barycentrics (b, c), clamped to the viewport's depth range.
#[inline(always)]
fn window_depth<V>(be: &BackEnd, prim: &RasterPrim<V>, lb: f32, lc: f32) -> f32 {
    let [za, zb, zc] = prim.z;
    clamp(za + lb * (zb - za) + lc * (zc - za), be.zmin, be.zmax)
}

/// Index in the tile of lane `l` of the quad at `(qx, qy)`.
#[inline(always)]
fn lane_index(tile: &TileTargets, qx: i32, qy: i32, l: usize) -> usize {
    let base = ((qy - tile.y0) as usize) * TILE_SIZE as usize + (qx - tile.x0) as usize;
    base + lane_offset(l)
}

/// What lane `l` of a quad adds to the tile index of its lane 0.
#[inline(always)]
fn lane_offset(l: usize) -> usize {
    (l >> 1) * TILE_SIZE as usize + (l & 1)
}

/// The early stencil and depth tests of the lanes in `coverage`: the lanes that stay live.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn early_tests<const M: u8>(
    be: &BackEnd,
    front: bool,
    tile: &mut TileTargets,
    qx: i32,
    qy: i32,
    coverage: u8,
    keys: &[u32; 4],
    stats: &mut RasterStats,
) -> u8 {
    if M & STENCIL == 0 {
        // Depth only: the quad's four stored keys tested together.
        let base = lane_index(tile, qx, qy, 0);
        let (true, Some(dc), Some(d)) = (M & DEPTH != 0, &be.depth, tile.depth.as_deref()) else {
            return coverage;
        };
        let stored = crate::map4([0, 1, 2, 3], |l| d[base + lane_offset(l)]);
        let live = coverage & depth_quad(dc.compare, keys, &stored);
        stats.depth_failed += (coverage & !live).count_ones() as u64;
        return live;
    }
    let mut live = coverage;
    for (l, &key) in keys.iter().enumerate() {
        if live & (1 << l) != 0
            && !test_lane::<M>(be, front, tile, lane_index(tile, qx, qy, l), key, stats)
        {
            live &= !(1 << l);
        }
    }
    live
}

/// Interpolates, tests, shades and merges one 2x2 quad.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade_quad<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    prim: &RasterPrim<FS::Varyings>,
    tile: &mut TileTargets,
    qx: i32,
    qy: i32,
    coverage: u8,
    e_ab: i64,
    e_ca: i64,
    stats: &mut RasterStats,
) {
    stats.quads += 1;
    stats.fragments_covered += coverage.count_ones() as u64;
    let prep = prepare::<_, M>(be, prim, e_ab, e_ca);
    // Early tests, before any interpolation: decide which lanes are shaded.
    let mut live = coverage;
    if be.early && M & (DEPTH | STENCIL) != 0 {
        live = early_tests::<M>(be, prim.front, tile, qx, qy, coverage, &prep.keys, stats);
        if live == 0 {
            return;
        }
    }
    shade_lanes::<FS, M>(
        fs, be, prim, tile, qx, qy, coverage, live, &prep, false, stats,
    );
}

/// `x.clamp(lo, hi)` without the `lo <= hi` assertion (checked once per draw), so that a
/// block's lanes vectorise; the same value for every input, NaN included.
#[inline(always)]
fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}

/// Pixels of a block.
const BLOCK_PIXELS: usize = (BLOCK * BLOCK) as usize;

/// A fully covered 8x8 block at `(bx, by)` inside the tile: the barycentrics, depths, depth
/// keys and early depth tests of its 64 pixels in one pass over the block (quad-major
/// arrays, so the loops vectorise and each quad's lanes are one contiguous group), then the
/// quads with live lanes are shaded. Every value is
/// computed by the same operations as in [`shade_quad`] (lane 0 of each quad from the exact
/// edge functions, the other lanes by the same steps), so the pixels are the same bits.
#[inline(always)]
fn shade_block<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    prim: &RasterPrim<FS::Varyings>,
    tile: &mut TileTargets,
    bx: i32,
    by: i32,
    stats_out: &mut RasterStats,
) {
    // The block's counters in a local copy (kept in registers), added once at the end.
    let mut local = RasterStats::default();
    let stats = &mut local;
    const W: usize = BLOCK as usize;
    const ROW: usize = W / 2;
    let e = &prim.edges;
    let ab = e[0].at_pixel(bx, by);
    let ca = e[2].at_pixel(bx, by);
    // Lane 0 of every quad: the barycentrics from the exact edge functions. In f64 (which
    // vectorises) when every value is an integer below 2^53, so exact, and rounded once to
    // f32 like the i64 conversion; in i64 otherwise.
    let mut lb0 = [0.0f32; BLOCK_PIXELS / 4];
    let mut lc0 = [0.0f32; BLOCK_PIXELS / 4];
    let reach = |v: i64, e: &crate::setup::Edge| {
        let span = e.a.unsigned_abs().saturating_add(e.b.unsigned_abs());
        v.unsigned_abs()
            .saturating_add((BLOCK as u64 * SUBPIXEL as u64).saturating_mul(span))
    };
    if reach(ca, &e[2]).max(reach(ab, &e[0])) < 1 << 52 {
        let (ca_f, ab_f) = (ca as f64, ab as f64);
        let step = |v: i64| (2 * SUBPIXEL * v) as f64;
        let (bxs, bys, cxs, cys) = (step(e[2].a), step(e[2].b), step(e[0].a), step(e[0].b));
        for q in 0..BLOCK_PIXELS / 4 {
            let (i, j) = ((q % ROW) as f64, (q / ROW) as f64);
            lb0[q] = (ca_f + i * bxs + j * bys) as f32 * prim.inv_area;
            lc0[q] = (ab_f + i * cxs + j * cys) as f32 * prim.inv_area;
        }
    } else {
        for q in 0..BLOCK_PIXELS / 4 {
            let dx = 2 * (q % ROW) as i64 * SUBPIXEL;
            let dy = 2 * (q / ROW) as i64 * SUBPIXEL;
            let e_ab0 = ab + dx * e[0].a + dy * e[0].b;
            (lb0[q], lc0[q]) = lane0(prim, e_ab0, ca + dx * e[2].a + dy * e[2].b);
        }
    }
    // Every pixel, quad-major (lane l of quad q at 4q + l, so that a quad's lanes are
    // contiguous): lane 0 of its quad plus its lane's step.
    let (sb, sc) = lane_steps(prim);
    let mut lb = [0.0f32; BLOCK_PIXELS];
    let mut lc = [0.0f32; BLOCK_PIXELS];
    let mut depth = [0.0f32; BLOCK_PIXELS];
    let mut keys = [0u32; BLOCK_PIXELS];
    let [za, zb, zc] = prim.z;
    if za.is_finite() && za != 0.0 && zb.to_bits() == za.to_bits() && zc.to_bits() == za.to_bits() {
        // A primitive of constant depth (a screen-aligned quad, a full-screen pass): with
        // finite barycentrics, `za + lb * 0 + lc * 0` is `za` exactly (a nonzero `za` plus
        // a zero of either sign), so every pixel has the depth and key of lane 0.
        for q in 0..BLOCK_PIXELS / 4 {
            for l in 0..4 {
                let p = 4 * q + l;
                lb[p] = lb0[q] + sb[l];
                lc[p] = lc0[q] + sc[l];
            }
        }
        let z = clamp(za, be.zmin, be.zmax);
        depth = [z; BLOCK_PIXELS];
        if let (true, Some(dc)) = (M & DEPTH != 0, &be.depth) {
            keys = [dc.format.quantize(z); BLOCK_PIXELS];
        }
    } else {
        for q in 0..BLOCK_PIXELS / 4 {
            for l in 0..4 {
                let p = 4 * q + l;
                lb[p] = lb0[q] + sb[l];
                lc[p] = lc0[q] + sc[l];
                depth[p] = window_depth(be, prim, lb[p], lc[p]);
            }
        }
        if let (true, Some(dc)) = (M & DEPTH != 0, &be.depth) {
            keys = dc.format.quantize_many(&depth);
        }
    }
    stats.quads += BLOCK_PIXELS as u64 / 4;
    stats.fragments_covered += BLOCK_PIXELS as u64;
    let t = TILE_SIZE as usize;
    let origin = ((by - tile.y0) as usize) * t + (bx - tile.x0) as usize;
    let quad_at = |q: usize| (bx + 2 * (q % ROW) as i32, by + 2 * (q / ROW) as i32);
    // Live pixels, bit 4q + l = lane l of quad q.
    let mut live = u64::MAX;
    let mut depth_written = false;
    if be.early && M & (DEPTH | STENCIL) != 0 {
        if let (true, Some(dc), Some(d)) = (M & STENCIL == 0, &be.depth, tile.depth.as_deref_mut())
        {
            // Depth only: one comparison per pixel, the function chosen once per block; a
            // shader that cannot discard also gets its depth written here.
            let write = dc.write && !FS::MAY_DISCARD;
            live = depth_block(dc.compare, d, origin, &keys, write);
            depth_written = write;
            stats.depth_failed += (BLOCK_PIXELS as u32 - live.count_ones()) as u64;
        } else {
            live = 0;
            for q in 0..BLOCK_PIXELS / 4 {
                let (qx, qy) = quad_at(q);
                let k = lanes(&keys, q);
                let m = early_tests::<M>(be, prim.front, tile, qx, qy, 0xF, &k, stats);
                live |= (m as u64) << (4 * q);
            }
        }
    }
    let prep_of = |q: usize| quad_prep(&lb, &lc, &depth, &keys, q);
    if tested_merge::<FS, M>(be) && M & FAST_RGBA8 != 0 {
        // The quads are shaded and their colours packed first; the merge then runs once for
        // the block.
        let mut packed = [[0u32; 4]; BLOCK_PIXELS / 4];
        let mut kept = 0u64;
        for (q, px) in packed.iter_mut().enumerate() {
            let m = ((live >> (4 * q)) & 0xF) as u8;
            if m != 0 {
                let (qx, qy) = quad_at(q);
                let quad = build_quad::<FS>(be, prim, qx, qy, 0xF, &prep_of(q));
                let outs = fs.shade_quad(&quad, m);
                let mut k = 0u8;
                let mut colors = [Vec4::ZERO; 4];
                for (l, o) in outs.iter().enumerate() {
                    if let Some(o) = o {
                        colors[l] = o.color(0);
                        k |= 1 << l;
                    }
                }
                *px = unorm8x4_quad(colors);
                kept |= ((k & m) as u64) << (4 * q);
            }
        }
        merge_block_rgba8::<M>(
            be,
            tile,
            origin,
            live,
            kept,
            &packed,
            &keys,
            depth_written,
            stats,
        );
        stats_out.add(stats);
        return;
    }
    for q in 0..BLOCK_PIXELS / 4 {
        let m = ((live >> (4 * q)) & 0xF) as u8;
        if m != 0 {
            let (qx, qy) = quad_at(q);
            let prep = prep_of(q);
            shade_lanes::<FS, M>(
                fs,
                be,
                prim,
                tile,
                qx,
                qy,
                0xF,
                m,
                &prep,
                depth_written,
                stats,
            );
        }
    }
    stats_out.add(stats);
}

/// Quad `q`'s barycentrics, depths and keys from a block's quad-major arrays (always
/// inlined: with this body written in `shade_block`'s `prep_of` closure, one build left the
/// closure out of line).
#[inline(always)]
fn quad_prep(
    lb: &[f32; BLOCK_PIXELS],
    lc: &[f32; BLOCK_PIXELS],
    depth: &[f32; BLOCK_PIXELS],
    keys: &[u32; BLOCK_PIXELS],
    q: usize,
) -> QuadPrep {
    let (l_b, l_c) = (lanes(lb, q), lanes(lc, q));
    QuadPrep {
        lin: std::array::from_fn(|l| (l_b[l], l_c[l])),
        depth: lanes(depth, q),
        keys: lanes(keys, q),
    }
}

/// The four lanes of quad `q` from a block's quad-major array.
#[inline(always)]
fn lanes<T: Copy>(a: &[T; BLOCK_PIXELS], q: usize) -> [T; 4] {
    a[4 * q..4 * q + 4].try_into().expect("a quad's four lanes")
}

/// The depth test of a block's pixels (quad-major `keys`: lane l of quad q at 4q + l) against
/// the tile's stored keys `d` (row-major, the block's first pixel at `origin`); with `write`,
/// the passing keys are stored. Returns the passing pixels, bit 4q + l.
#[inline(always)]
fn depth_block(
    f: CompareFunction,
    d: &mut [u32],
    origin: usize,
    keys: &[u32; BLOCK_PIXELS],
    write: bool,
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        use keys4::{all, eq, gt_unsigned, lt_unsigned, not};
        match f {
            CompareFunction::Never => 0,
            CompareFunction::Less => keys4::block(d, origin, keys, write, lt_unsigned),
            CompareFunction::LessEqual => {
                keys4::block(d, origin, keys, write, |n, s| not(gt_unsigned(n, s)))
            }
            CompareFunction::Greater => keys4::block(d, origin, keys, write, gt_unsigned),
            CompareFunction::GreaterEqual => {
                keys4::block(d, origin, keys, write, |n, s| not(lt_unsigned(n, s)))
            }
            CompareFunction::Equal => keys4::block(d, origin, keys, write, eq),
            CompareFunction::NotEqual => keys4::block(d, origin, keys, write, |n, s| not(eq(n, s))),
            CompareFunction::Always => keys4::block(d, origin, keys, write, |_, _| all()),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        const ROW: usize = BLOCK as usize / 2;
        let t = TILE_SIZE as usize;
        let mut live = 0u64;
        for (p, &n) in keys.iter().enumerate() {
            let (q, l) = (p / 4, p % 4);
            let (x, y) = (2 * (q % ROW) + (l & 1), 2 * (q / ROW) + (l >> 1));
            let stored = &mut d[origin + y * t + x];
            if f.test(n, *stored) {
                live |= 1 << p;
                if write {
                    *stored = n;
                }
            }
        }
        live
    }
}

/// The depth test of a quad's four keys against the stored ones (both in lane order):
/// the passing lanes.
#[inline(always)]
fn depth_quad(f: CompareFunction, keys: &[u32; 4], stored: &[u32; 4]) -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        use keys4::{eq, gt_unsigned, lt_unsigned, mask, not};
        let n = bytemuck::cast::<[u32; 4], std::arch::x86_64::__m128i>(*keys);
        let s = bytemuck::cast::<[u32; 4], std::arch::x86_64::__m128i>(*stored);
        match f {
            CompareFunction::Never => 0,
            CompareFunction::Less => mask(lt_unsigned(n, s)),
            CompareFunction::LessEqual => mask(not(gt_unsigned(n, s))),
            CompareFunction::Greater => mask(gt_unsigned(n, s)),
            CompareFunction::GreaterEqual => mask(not(lt_unsigned(n, s))),
            CompareFunction::Equal => mask(eq(n, s)),
            CompareFunction::NotEqual => mask(not(eq(n, s))),
            CompareFunction::Always => 0xF,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut pass = 0u8;
        for (l, (&n, &s)) in keys.iter().zip(stored).enumerate() {
            pass |= (f.test(n, s) as u8) << l;
        }
        pass
    }
}

/// The block depth test four keys at a time in SSE2 registers (part of the x86-64 baseline):
/// one comparison, one select and one mask extraction per four pixels.
#[cfg(target_arch = "x86_64")]
mod keys4 {
    use super::{BLOCK, BLOCK_PIXELS};
    use crate::resources::target::TILE_SIZE;
    use std::arch::x86_64::{
        __m128i, _mm_and_si128, _mm_andnot_si128, _mm_castsi128_ps, _mm_cmpeq_epi32,
        _mm_cmpgt_epi32, _mm_cmplt_epi32, _mm_movemask_ps, _mm_or_si128, _mm_set1_epi32,
        _mm_unpackhi_epi64, _mm_unpacklo_epi64, _mm_xor_si128,
    };

    // SAFETY (every `unsafe` below): SSE2 is part of the x86-64 baseline, so these
    // instructions always exist; none of them touches memory.

    /// Every lane passes.
    #[inline(always)]
    pub fn all() -> __m128i {
        unsafe { _mm_set1_epi32(-1) }
    }

    /// Lanes where `n == s`.
    #[inline(always)]
    pub fn eq(n: __m128i, s: __m128i) -> __m128i {
        unsafe { _mm_cmpeq_epi32(n, s) }
    }

    /// The lanes of a mask as bits 0..4.
    #[inline(always)]
    pub fn mask(m: __m128i) -> u8 {
        unsafe { _mm_movemask_ps(_mm_castsi128_ps(m)) as u8 }
    }

    /// The complement of a lane mask.
    #[inline(always)]
    pub fn not(m: __m128i) -> __m128i {
        unsafe { _mm_xor_si128(m, _mm_set1_epi32(-1)) }
    }

    /// Unsigned order through the signed comparison: both sides with the sign bit flipped.
    #[inline(always)]
    fn flip(v: __m128i) -> __m128i {
        unsafe { _mm_xor_si128(v, _mm_set1_epi32(i32::MIN)) }
    }

    /// Lanes where `n < s` as unsigned integers.
    #[inline(always)]
    pub fn lt_unsigned(n: __m128i, s: __m128i) -> __m128i {
        unsafe { _mm_cmplt_epi32(flip(n), flip(s)) }
    }

    /// Lanes where `n > s` as unsigned integers.
    #[inline(always)]
    pub fn gt_unsigned(n: __m128i, s: __m128i) -> __m128i {
        unsafe { _mm_cmpgt_epi32(flip(n), flip(s)) }
    }

    /// [`super::depth_block`] with `pass(new, stored)` giving the passing lanes. Each pair of
    /// block rows holds four quads: their stored keys are regrouped quad by quad (two rows'
    /// halves interleaved 64 bits at a time), tested, and the results put back the same way.
    #[inline(always)]
    pub fn block(
        d: &mut [u32],
        origin: usize,
        keys: &[u32; BLOCK_PIXELS],
        write: bool,
        pass: impl Fn(__m128i, __m128i) -> __m128i,
    ) -> u64 {
        const W: usize = BLOCK as usize;
        let t = TILE_SIZE as usize;
        let load = |a: &[u32]| -> __m128i {
            bytemuck::cast::<[u32; 4], __m128i>(a.try_into().expect("4 keys"))
        };
        let mut live = 0u64;
        for r in 0..W / 2 {
            let top = origin + 2 * r * t;
            let bottom = top + t;
            // Rows 2r and 2r+1 of the block, halves 0..4 and 4..8 of each: (a, b), (c, e).
            let (a, b) = (load(&d[top..top + 4]), load(&d[top + 4..top + 8]));
            let (c, e) = (
                load(&d[bottom..bottom + 4]),
                load(&d[bottom + 4..bottom + 8]),
            );
            // Quads 4r..4r+4: lanes 0, 1 from the upper row, lanes 2, 3 from the lower one.
            let stored = [lo64(a, c), hi64(a, c), lo64(b, e), hi64(b, e)];
            let mut out = stored;
            for (k, (s, o)) in stored.into_iter().zip(out.iter_mut()).enumerate() {
                let q = 4 * r + k;
                let n = load(&keys[4 * q..4 * q + 4]);
                let m = pass(n, s);
                live |= (mask(m) as u64) << (4 * q);
                *o = unsafe { _mm_or_si128(_mm_and_si128(m, n), _mm_andnot_si128(m, s)) };
            }
            if write {
                let store = |d: &mut [u32], at: usize, v: __m128i| {
                    d[at..at + 4].copy_from_slice(&bytemuck::cast::<__m128i, [u32; 4]>(v));
                };
                store(d, top, lo64(out[0], out[1]));
                store(d, top + 4, lo64(out[2], out[3]));
                store(d, bottom, hi64(out[0], out[1]));
                store(d, bottom + 4, hi64(out[2], out[3]));
            }
        }
        live
    }

    /// The low 64 bits of `a` then the low 64 bits of `b`.
    #[inline(always)]
    fn lo64(a: __m128i, b: __m128i) -> __m128i {
        unsafe { _mm_unpacklo_epi64(a, b) }
    }

    /// The high 64 bits of `a` then the high 64 bits of `b`.
    #[inline(always)]
    fn hi64(a: __m128i, b: __m128i) -> __m128i {
        unsafe { _mm_unpackhi_epi64(a, b) }
    }
}

/// The quad at `(qx, qy)` as the fragment stage sees it: the lanes' 1/w and varyings,
/// interpolated from their barycentrics in `prep` (helper lanes included).
#[inline(always)]
fn build_quad<'p, FS: FragmentShader>(
    be: &BackEnd,
    prim: &'p RasterPrim<FS::Varyings>,
    qx: i32,
    qy: i32,
    coverage: u8,
    prep: &QuadPrep,
) -> Quad<'p, FS::Varyings> {
    let QuadPrep { lin, depth, .. } = *prep;

    // The lanes' 1/w and varyings are computed first and the quad built from them in one
    // go: filling a default quad and then overwriting its varyings made the copy of the
    // quad read back data just stored in smaller pieces (a store-forwarding stall).
    let [iwa, iwb, iwc] = prim.inv_w;
    let mut varyings = [FS::Varyings::default(); 4];
    let mut inv_w = [iwa; 4];
    // The lanes' perspective weights of b and c, or their window coordinates for a planar
    // primitive (`QuadSource::at`).
    let mut at = [[0.0f32; 4]; 2];
    if prim.planar {
        let [a0, dadx, dady] = &prim.var;
        // Equal 1/w at the vertices: the plane equations at the pixel, in window
        // coordinates of its corner (the centre offset is in a0), y up with a lower-left
        // origin.
        for (l, v) in varyings.iter_mut().enumerate() {
            let px = (qx + (l as i32 & 1)) as f32;
            let row = qy + (l as i32 >> 1);
            let py = if be.lower_left {
                be.fb_height - 1 - row
            } else {
                row
            } as f32;
            (at[0][l], at[1][l]) = (px, py);
            *v = FS::Varyings::plane(a0, dadx, dady, px, py);
        }
    } else {
        let [va, vb, vc] = &prim.var;
        for (l, &(lb, lc)) in lin.iter().enumerate() {
            // Perspective correction: interpolate 1/w linearly, then divide.
            let iw = (1.0 - lb - lc) * iwa + lb * iwb + lc * iwc;
            inv_w[l] = iw;
            if FS::Varyings::LANES > 0 {
                let r = 1.0 / iw;
                let perspective = (lb * iwb * r, lc * iwc * r);
                (at[0][l], at[1][l]) = perspective;
                varyings[l] = FS::Varyings::interpolate(
                    va,
                    vb,
                    vc,
                    &Weights {
                        perspective,
                        linear: (lb, lc),
                    },
                );
            }
        }
    }
    Quad {
        varyings,
        depth,
        inv_w,
        linear: lin,
        vertex_inv_w: prim.inv_w,
        x: qx as u32,
        y: qy as u32,
        coverage,
        lower_left: be.lower_left,
        front_facing: prim.front,
        primitive_id: prim.prim_id,
        source: if FS::QUAD_SOURCE {
            Some(QuadSource {
                corners: &prim.var,
                planar: prim.planar,
                at,
            })
        } else {
            None
        },
    }
}

/// Interpolates the varyings of a quad, shades its `live` lanes and merges what survives
/// (`depth_written`: the early test has already stored the lanes' depths).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade_lanes<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    prim: &RasterPrim<FS::Varyings>,
    tile: &mut TileTargets,
    qx: i32,
    qy: i32,
    coverage: u8,
    live: u8,
    prep: &QuadPrep,
    depth_written: bool,
    stats: &mut RasterStats,
) {
    let keys = prep.keys;
    let quad = build_quad::<FS>(be, prim, qx, qy, coverage, prep);
    stats.fragments_shaded += live.count_ones() as u64;
    let outs = fs.shade_quad(&quad, live);
    let quad_idx = lane_index(tile, qx, qy, 0);
    if tested_merge::<FS, M>(be) {
        merge_quad_tested::<FS, M>(be, tile, quad_idx, live, &outs, &keys, depth_written, stats);
        return;
    }
    let (mut discarded, mut written) = (0u64, 0u64);
    // The inline RGBA8 paths merge the quad's four pixels together after the lane loop:
    // the lanes that reach the target, and their colours (blended for BLEND_RGBA8).
    let rgba8 = M & (FAST_RGBA8 | BLEND_RGBA8) != 0;
    let mut colors = [Vec4::ZERO; 4];
    let mut reached = 0u8;
    let dst = if M & BLEND_RGBA8 != 0 {
        rgba8_quad_to_f32(load_rgba8_quad(tile.colors[0], quad_idx))
    } else {
        [Vec4::ZERO; 4]
    };
    for (l, &lane_key) in keys.iter().enumerate() {
        if live & (1 << l) == 0 {
            continue;
        }
        let Some(out) = outs[l] else {
            discarded += 1;
            continue;
        };
        let idx = lane_index(tile, qx, qy, l);
        let key = match out.depth() {
            Some(d) if FS::WRITES_DEPTH => {
                let z = if d.is_nan() {
                    be.zmin
                } else {
                    d.clamp(be.zmin, be.zmax)
                };
                be.depth.as_ref().map_or(0, |dc| dc.format.quantize(z))
            }
            _ => lane_key,
        };
        if !be.early
            && M & (DEPTH | STENCIL) != 0
            && !test_lane::<M>(be, prim.front, tile, idx, key, stats)
        {
            continue;
        }
        // Passed: stencil pass op and depth write.
        if M & STENCIL != 0 {
            if let (Some(st), Some(s)) = (&be.stencil, tile.stencil.as_deref_mut()) {
                let face = if prim.front { &st.front } else { &st.back };
                s[idx] = stencil_write(st, face.pass_op, s[idx]);
            }
        }
        if M & DEPTH != 0 && !depth_written {
            if let (Some(dc), Some(d)) = (&be.depth, tile.depth.as_deref_mut()) {
                if dc.write {
                    d[idx] = key;
                }
            }
        }
        written += 1;
        if M & FAST_RGBA8 != 0 {
            colors[l] = out.color(0);
            reached |= 1 << l;
            continue;
        }
        if M & BLEND_RGBA8 != 0 {
            let tc = &be.targets[0];
            if let Some(b) = &tc.blend {
                colors[l] = blend_rgba8(be, b, tc, out.color(0), dst[l]);
                reached |= 1 << l;
            }
            continue;
        }
        write_targets::<FS>(be, tile, idx, &out);
    }
    if rgba8 && reached != 0 {
        store_rgba8_quad(tile.colors[0], quad_idx, unorm8x4_quad(colors), reached);
    }
    stats.fragments_discarded += discarded;
    stats.fragments_written += written;
}

/// Whether the merge of a draw's fragments has no test left to run: no stencil, a shader
/// that writes no depth, and the depth test (if any) run early. Every live lane the shader
/// keeps then reaches the targets ([`merge_quad_tested`], [`merge_block_rgba8`]).
#[inline(always)]
fn tested_merge<FS: FragmentShader, const M: u8>(be: &BackEnd) -> bool {
    M & STENCIL == 0 && !FS::WRITES_DEPTH && (be.early || M & DEPTH == 0)
}

/// [`merge_quad_tested`] for every quad of a fully covered block on the direct RGBA8 path
/// (`FAST_RGBA8`), once the block's quads are shaded: `live` are the shaded lanes and `kept`
/// those the shader kept, bit 4q + l; `packed` holds each quad's encoded pixels and `keys`
/// the depth keys (quad-major), the block's first pixel at tile index `origin`. The same
/// writes as the quads' merges one by one.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn merge_block_rgba8<const M: u8>(
    be: &BackEnd,
    tile: &mut TileTargets,
    origin: usize,
    live: u64,
    kept: u64,
    packed: &[[u32; 4]; BLOCK_PIXELS / 4],
    keys: &[u32; BLOCK_PIXELS],
    depth_written: bool,
    stats: &mut RasterStats,
) {
    const ROW: usize = BLOCK as usize / 2;
    stats.fragments_shaded += live.count_ones() as u64;
    stats.fragments_discarded += (live & !kept).count_ones() as u64;
    stats.fragments_written += kept.count_ones() as u64;
    let quad_idx = |q: usize| origin + 2 * (q / ROW) * TILE_SIZE as usize + 2 * (q % ROW);
    if M & DEPTH != 0 && !depth_written {
        if let (Some(dc), Some(d)) = (&be.depth, tile.depth.as_deref_mut()) {
            if dc.write {
                let mut rest = kept;
                while rest != 0 {
                    let p = rest.trailing_zeros() as usize;
                    d[quad_idx(p / 4) + lane_offset(p % 4)] = keys[p];
                    rest &= rest - 1;
                }
            }
        }
    }
    let color = &mut *tile.colors[0];
    for r in 0..BLOCK as usize / 2 {
        let row_quads: &[[u32; 4]; ROW] = packed[ROW * r..ROW * r + ROW]
            .try_into()
            .expect("a block row of quads");
        if (kept >> (4 * ROW * r)) & 0xFFFF == 0xFFFF {
            // Every lane of the row's four quads: its two pixel rows, 32 bytes each.
            let at = quad_idx(ROW * r) * 4;
            for (half, lanes) in [[0, 1], [2, 3]].into_iter().enumerate() {
                let mut bytes = [0u8; 4 * BLOCK as usize];
                for (k, px) in row_quads.iter().enumerate() {
                    for (i, &l) in lanes.iter().enumerate() {
                        bytes[8 * k + 4 * i..8 * k + 4 * i + 4]
                            .copy_from_slice(&px[l].to_le_bytes());
                    }
                }
                let start = at + half * TILE_SIZE as usize * 4;
                color[start..start + bytes.len()].copy_from_slice(&bytes);
            }
            continue;
        }
        for (k, &px) in row_quads.iter().enumerate() {
            let q = ROW * r + k;
            let m = ((kept >> (4 * q)) & 0xF) as u8;
            if m != 0 {
                store_rgba8_quad(color, quad_idx(q), px, m);
            }
        }
    }
}

/// The merge of a quad whose stencil and depth tests are already done (early tests, or no
/// depth-stencil state) and whose shader writes no depth: every live lane the shader kept
/// reaches the targets. The same writes as the lane loop of [`shade_lanes`], done for the
/// quad at once: the depth keys of the kept lanes (unless the block test stored them), then
/// the colours.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn merge_quad_tested<FS: FragmentShader, const M: u8>(
    be: &BackEnd,
    tile: &mut TileTargets,
    quad_idx: usize,
    live: u8,
    outs: &[Option<FS::Output>; 4],
    keys: &[u32; 4],
    depth_written: bool,
    stats: &mut RasterStats,
) {
    let mut kept = 0u8;
    for (l, o) in outs.iter().enumerate() {
        kept |= (o.is_some() as u8) << l;
    }
    let kept = kept & live;
    stats.fragments_discarded += (live & !kept).count_ones() as u64;
    stats.fragments_written += kept.count_ones() as u64;
    if kept == 0 {
        return;
    }
    let at = |l: usize| quad_idx + lane_offset(l);
    if M & DEPTH != 0 && !depth_written {
        if let (Some(dc), Some(d)) = (&be.depth, tile.depth.as_deref_mut()) {
            if dc.write {
                for (l, &key) in keys.iter().enumerate() {
                    if kept & (1 << l) != 0 {
                        d[at(l)] = key;
                    }
                }
            }
        }
    }
    let color = |l: usize| outs[l].map_or(Vec4::ZERO, |o| o.color(0));
    if M & FAST_RGBA8 != 0 {
        let colors = crate::map4([0, 1, 2, 3], color);
        store_rgba8_quad(tile.colors[0], quad_idx, unorm8x4_quad(colors), kept);
    } else if M & BLEND_RGBA8 != 0 {
        let tc = &be.targets[0];
        if be.alpha_over {
            let colors = crate::map4([0, 1, 2, 3], color);
            let dst = load_rgba8_quad(tile.colors[0], quad_idx);
            store_rgba8_quad(
                tile.colors[0],
                quad_idx,
                blend_over_rgba8_quad(colors, dst),
                kept,
            );
        } else if let Some(b) = &tc.blend {
            let dst = rgba8_quad_to_f32(load_rgba8_quad(tile.colors[0], quad_idx));
            let mut colors = [Vec4::ZERO; 4];
            for (l, c) in colors.iter_mut().enumerate() {
                *c = blend_rgba8(be, b, tc, color(l), dst[l]);
            }
            store_rgba8_quad(tile.colors[0], quad_idx, unorm8x4_quad(colors), kept);
        }
    } else {
        for (l, o) in outs.iter().enumerate() {
            if let (true, Some(out)) = (kept & (1 << l) != 0, o) {
                write_targets::<FS>(be, tile, at(l), out);
            }
        }
    }
}

/// The inline RGBA8 blend of `src` over the decoded destination `dst`: [`blend`], without
/// its factor lookups for [`BlendState::ALPHA`].
#[inline(always)]
fn blend_rgba8(be: &BackEnd, b: &BlendState, tc: &TargetCtx, src: Vec4, dst: Vec4) -> Vec4 {
    let src = src.clamp(Vec4::ZERO, Vec4::ONE);
    if be.alpha_over {
        // blend() with SrcAlpha / OneMinusSrcAlpha / Add on both: the same operations,
        // without the lookups.
        src * Vec4::splat(src.w) + dst * Vec4::splat(1.0 - src.w)
    } else {
        blend(b, src, dst, tc.constant)
    }
}

/// Blends (where enabled), masks and encodes one fragment's colours into every bound
/// target at pixel `idx` of the tile.
#[inline(always)]
fn write_targets<FS: FragmentShader>(
    be: &BackEnd,
    tile: &mut TileTargets,
    idx: usize,
    out: &FS::Output,
) {
    let n = FS::Output::TARGETS.min(be.targets.len());
    for t in 0..n {
        let tc = &be.targets[t];
        if tc.mask == 0 {
            continue;
        }
        let bpp = tc.format.bytes_per_pixel();
        let px = &mut tile.colors[t][idx * bpp..idx * bpp + bpp];
        let mut src = out.color(t);
        if tc.format.is_normalized() {
            src = src.clamp(Vec4::ZERO, Vec4::ONE);
        }
        let result = match &tc.blend {
            None if tc.mask == 15 => src,
            None => apply_write_mask(tc.mask, src, tc.format.decode(px)),
            Some(b) => {
                let dst = tc.format.decode(px);
                let r = blend(b, src, dst, tc.constant);
                if tc.mask == 15 {
                    r
                } else {
                    apply_write_mask(tc.mask, r, dst)
                }
            }
        };
        tc.format.encode(result, px);
    }
}

/// Byte offsets in a tile's RGBA8 colour slice of a quad's two pixel pairs (lanes 0-1 and
/// lanes 2-3), the quad's lane 0 at pixel `idx`. Every quad of a tile lies inside it.
#[inline(always)]
fn rgba8_quad_rows(idx: usize) -> [usize; 2] {
    [idx * 4, (idx + TILE_SIZE as usize) * 4]
}

/// The four RGBA8 pixels of a quad (lane order), as little-endian words.
#[inline(always)]
fn load_rgba8_quad(color: &[u8], idx: usize) -> [u32; 4] {
    let mut px = [0u32; 4];
    for (pair, at) in rgba8_quad_rows(idx).into_iter().enumerate() {
        let b: [u8; 8] = color[at..at + 8]
            .try_into()
            .expect("a quad lies inside its tile");
        let w = u64::from_le_bytes(b);
        px[2 * pair] = w as u32;
        px[2 * pair + 1] = (w >> 32) as u32;
    }
    px
}

/// Stores the lanes in `mask` of a quad's packed RGBA8 pixels; a pair of lanes both in the
/// mask is one 8-byte store.
#[inline(always)]
fn store_rgba8_quad(color: &mut [u8], idx: usize, px: [u32; 4], mask: u8) {
    if mask == 0xF {
        for (pair, at) in rgba8_quad_rows(idx).into_iter().enumerate() {
            let w = px[2 * pair] as u64 | (px[2 * pair + 1] as u64) << 32;
            color[at..at + 8].copy_from_slice(&w.to_le_bytes());
        }
        return;
    }
    for (pair, at) in rgba8_quad_rows(idx).into_iter().enumerate() {
        let m = (mask >> (2 * pair)) & 3;
        let (a, b) = (px[2 * pair], px[2 * pair + 1]);
        let row: &mut [u8; 8] = (&mut color[at..at + 8])
            .try_into()
            .expect("a quad lies inside its tile");
        match m {
            3 => *row = (a as u64 | (b as u64) << 32).to_le_bytes(),
            1 => row[..4].copy_from_slice(&a.to_le_bytes()),
            2 => row[4..].copy_from_slice(&b.to_le_bytes()),
            _ => {}
        }
    }
}

/// Stencil and depth tests of one lane (`key` is the quantized depth). Failing ops (stencil fail, depth fail) are applied
/// here; the pass op and depth write are applied by the caller once the fragment survives.
#[inline(always)]
fn test_lane<const M: u8>(
    be: &BackEnd,
    front: bool,
    tile: &mut TileTargets,
    idx: usize,
    key: u32,
    stats: &mut RasterStats,
) -> bool {
    if let (true, Some(st), Some(s)) = (M & STENCIL != 0, &be.stencil, tile.stencil.as_deref_mut())
    {
        let face = if front { &st.front } else { &st.back };
        let stored = s[idx];
        if !stencil_test(st, face, stored) {
            s[idx] = stencil_write(st, face.fail_op, stored);
            stats.stencil_failed += 1;
            return false;
        }
        if let (Some(dc), Some(d)) = (&be.depth, tile.depth.as_deref()) {
            if !depth_test(dc.compare, key, d[idx]) {
                s[idx] = stencil_write(st, face.depth_fail_op, stored);
                stats.depth_failed += 1;
                return false;
            }
        }
        return true;
    }
    if let (true, Some(dc), Some(d)) = (M & DEPTH != 0, &be.depth, tile.depth.as_deref()) {
        if !depth_test(dc.compare, key, d[idx]) {
            stats.depth_failed += 1;
            return false;
        }
    }
    true
}

/// The tile (x, y) origin in pixels of tile index `t`.
pub(crate) fn tile_origin(t: usize, tiles_x: u32) -> (i32, i32) {
    let tx = (t as u32 % tiles_x) << TILE_SHIFT;
    let ty = (t as u32 / tiles_x) << TILE_SHIFT;
    (tx as i32, ty as i32)
}
