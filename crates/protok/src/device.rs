//! The device: worker threads, and the draw call that runs a pass of geometry through every
//! stage of the pipeline.
//!
//! Stage: orchestration. A draw is input assembly, then the vertex stage (parallel over
//! vertices), then the front end (clip, setup, binning; parallel over chunks of primitives,
//! each chunk's bins kept in submission order), then the back end (raster, fragment, merge;
//! parallel over screen tiles). Large draws run as consecutive batches of primitives so the
//! setup data stays small. Every stage's result is independent of the thread count.
use crate::clip::{ClipPlanes, ClipVertex};
use crate::error::{Error, Result};
use crate::input::{assemble, main_vertices, Draw};
use crate::pipeline::{Pipeline, PrimitiveKind, Viewport, MAX_CLIP_DISTANCES, MAX_COLOR_TARGETS};
use crate::raster::{
    rasterize, tile_origin, BackEnd, DepthCtx, RasterStats, TargetCtx, TileTargets,
};
use crate::resources::target::{ColorTarget, DepthStencilTarget, TileGrid, TILE_PIXELS};
use crate::setup::{bin, RasterPrim, SetupState, WindowVertex};
use crate::shader::{FragmentShader, VertexShader};
use glam::Vec4;
use rayon::prelude::*;

/// Primitives per front-end work item.
const CHUNK_PRIMS: usize = 2048;
/// Primitives set up before the back end runs (bounds setup memory).
const BATCH_PRIMS: usize = 64 * 1024;
/// Shaded vertices kept at once (instances are shaded in groups below this).
const VERTEX_BUDGET: usize = 1 << 20;

/// The colour targets and depth-stencil buffer a draw writes (a framebuffer).
///
/// ```
/// use protok::{ColorTarget, ColorFormat, DepthStencilTarget, DepthFormat, RenderTargets};
/// let mut c = ColorTarget::new(64, 64, ColorFormat::Rgba8Unorm).unwrap();
/// let mut d = DepthStencilTarget::new(64, 64, DepthFormat::D32Float).unwrap();
/// let targets = RenderTargets::new().color(&mut c).depth(&mut d);
/// assert_eq!(targets.size(), Some((64, 64)));
/// ```
#[derive(Default)]
pub struct RenderTargets<'a> {
    colors: Vec<&'a mut ColorTarget>,
    depth: Option<&'a mut DepthStencilTarget>,
}

impl<'a> RenderTargets<'a> {
    /// No targets.
    pub fn new() -> Self {
        RenderTargets::default()
    }
    /// Adds the next colour target (MRT slot 0, 1, ...).
    pub fn color(mut self, t: &'a mut ColorTarget) -> Self {
        self.colors.push(t);
        self
    }
    /// Sets the depth-stencil buffer.
    pub fn depth(mut self, d: &'a mut DepthStencilTarget) -> Self {
        self.depth = Some(d);
        self
    }
    /// The common size of the targets (`None` when nothing is bound).
    pub fn size(&self) -> Option<(u32, u32)> {
        self.colors
            .first()
            .map(|c| (c.width(), c.height()))
            .or_else(|| self.depth.as_ref().map(|d| (d.width(), d.height())))
    }
    /// Colour target `i`.
    pub fn color_target(&self, i: usize) -> Option<&ColorTarget> {
        self.colors.get(i).map(|c| &**c)
    }
    /// Clears every colour target to `color`.
    pub fn clear_color(&mut self, color: Vec4) {
        for c in self.colors.iter_mut() {
            c.clear(color);
        }
    }
    /// Clears depth (and stencil, if present).
    pub fn clear_depth_stencil(&mut self, depth: f32, stencil: u8) {
        if let Some(d) = self.depth.as_mut() {
            d.clear_depth(depth);
            d.clear_stencil(stencil);
        }
    }

    fn grid(&self) -> Result<TileGrid> {
        let first = self
            .colors
            .first()
            .map(|c| c.grid)
            .or_else(|| self.depth.as_ref().map(|d| d.grid))
            .ok_or_else(|| Error::InvalidState("no render target is bound".into()))?;
        for (i, c) in self.colors.iter().enumerate() {
            if c.grid != first {
                return Err(Error::MismatchedTargets {
                    what: format!("colour target {i}"),
                    width: c.width(),
                    height: c.height(),
                    expected_width: first.width,
                    expected_height: first.height,
                });
            }
        }
        if let Some(d) = &self.depth {
            if d.grid != first {
                return Err(Error::MismatchedTargets {
                    what: "depth-stencil target".into(),
                    width: d.width(),
                    height: d.height(),
                    expected_width: first.width,
                    expected_height: first.height,
                });
            }
        }
        if self.colors.len() > MAX_COLOR_TARGETS {
            return Err(Error::InvalidState(format!(
                "{} colour targets bound, at most {MAX_COLOR_TARGETS} are supported",
                self.colors.len()
            )));
        }
        Ok(first)
    }
}

/// What one draw call did, stage by stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DrawStats {
    /// Vertex shader invocations.
    pub vertices_shaded: u64,
    /// Primitives assembled (all instances).
    pub primitives_in: u64,
    /// Triangles (lines and points count 2 each) handed to the rasterizer after clipping and
    /// culling.
    pub primitives_rasterized: u64,
    /// Back-end counters.
    pub raster: RasterStats,
}

impl DrawStats {
    /// Adds another draw's counters.
    pub fn add(&mut self, o: &DrawStats) {
        self.vertices_shaded += o.vertices_shaded;
        self.primitives_in += o.primitives_in;
        self.primitives_rasterized += o.primitives_rasterized;
        self.raster.add(&o.raster);
    }
}

/// The software GPU: a pool of worker threads that runs draw calls.
///
/// ```
/// use protok::Device;
/// let one = Device::new(1).unwrap();
/// assert_eq!(one.threads(), 1);
/// let all = Device::new(0).unwrap(); // 0 = one worker per core
/// assert!(all.threads() >= 1);
/// ```
pub struct Device {
    pool: rayon::ThreadPool,
}

impl Device {
    /// A device with `threads` workers (0 = the number of cores).
    pub fn new(threads: usize) -> Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("protok-worker-{i}"))
            .build()
            .map_err(|e| Error::ThreadPool {
                threads,
                message: e.to_string(),
            })?;
        Ok(Device { pool })
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Runs `f` on the device's workers (parallel helpers inside use this pool).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// One draw call: a pass of `draw`'s geometry through the pipeline configured by
    /// `pipeline`, with programs `vs` and `fs`, into `targets`.
    ///
    /// Errors (nothing is drawn): no or mismatched targets, an invalid viewport or scissor,
    /// an index or range outside its buffer.
    /// Robust behaviour (documented, no error): primitives with a non-finite position are
    /// dropped; degenerate triangles draw nothing; vertices that do not complete a primitive
    /// are ignored; shader outputs beyond the bound targets are ignored, and targets beyond
    /// the shader's outputs are left unchanged.
    pub fn draw<VS, FS>(
        &self,
        targets: &mut RenderTargets,
        pipeline: &Pipeline,
        vs: &VS,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        FS: FragmentShader<Varyings = VS::Varyings>,
    {
        let grid = targets.grid()?;
        let vp = pipeline
            .viewport
            .unwrap_or(Viewport::full(grid.width, grid.height));
        validate_viewport(&vp)?;
        let rect = drawable_rect(&vp, pipeline, &grid)?;
        let asm = assemble(draw, pipeline.topology, pipeline.primitive_restart)?;
        let mut stats = DrawStats::default();
        let nprims = asm.len();
        if nprims == 0 || draw.instance_count == 0 {
            return Ok(stats);
        }
        let span = (asm.max_id - asm.min_id) as usize + 1;
        let used = if draw.indices.is_some() {
            let mut u = vec![false; span];
            for &id in &asm.ids {
                u[(id - asm.min_id) as usize] = true;
            }
            Some(u)
        } else {
            None
        };

        let raster = &pipeline.raster;
        let planes = ClipPlanes::new(raster, &vp);
        let depth_format = targets.depth.as_ref().map(|d| d.format);
        let setup =
            SetupState::new(&vp, rect, raster, depth_format).with_framebuffer_height(grid.height);
        let be = back_end::<FS>(targets, pipeline, &vp);
        // Shaded vertices carry clip distances only when the draw uses them (smaller
        // vertices for the common case: less memory traffic in the front end).
        if raster.clip_distances > 0 {
            self.run_instances::<VS, FS, MAX_CLIP_DISTANCES>(
                targets,
                pipeline,
                vs,
                fs,
                draw,
                &asm,
                used.as_deref(),
                span,
                &planes,
                &setup,
                &be,
                &grid,
                &mut stats,
            );
        } else {
            self.run_instances::<VS, FS, 0>(
                targets,
                pipeline,
                vs,
                fs,
                draw,
                &asm,
                used.as_deref(),
                span,
                &planes,
                &setup,
                &be,
                &grid,
                &mut stats,
            );
        }
        Ok(stats)
    }

    /// The vertex stage and the batches of every instance group of a draw; `D` is the number
    /// of clip distances the shaded vertices keep.
    #[allow(clippy::too_many_arguments)]
    fn run_instances<VS, FS, const D: usize>(
        &self,
        targets: &mut RenderTargets,
        pipeline: &Pipeline,
        vs: &VS,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
        asm: &crate::input::Assembled,
        used: Option<&[bool]>,
        span: usize,
        planes: &ClipPlanes,
        setup: &SetupState,
        be: &BackEnd,
        grid: &TileGrid,
        stats: &mut DrawStats,
    ) where
        VS: VertexShader,
        FS: FragmentShader<Varyings = VS::Varyings>,
    {
        let nprims = asm.len();
        let group = (VERTEX_BUDGET / span).max(1) as u32;
        let mut shaded: Vec<ClipVertex<VS::Varyings, D>> = Vec::new();
        let mut inst = 0u32;
        while inst < draw.instance_count {
            let n_inst = group.min(draw.instance_count - inst);
            stats.vertices_shaded += self.pool.install(|| {
                crate::vertex::shade_vertices(
                    vs,
                    draw.vertices,
                    asm.min_id,
                    span,
                    used,
                    draw.first_instance.wrapping_add(inst),
                    n_inst,
                    planes,
                    &mut shaded,
                )
            });
            let total = nprims * n_inst as usize;
            stats.primitives_in += total as u64;
            if !pipeline.rasterizer_discard {
                let mut start = 0;
                while start < total {
                    let end = (start + BATCH_PRIMS).min(total);
                    let (n, rs) = self.run_batch::<FS, D>(
                        targets,
                        grid,
                        be,
                        setup,
                        planes,
                        pipeline,
                        fs,
                        asm,
                        &shaded,
                        span,
                        start..end,
                    );
                    stats.primitives_rasterized += n;
                    stats.raster.add(&rs);
                    start = end;
                }
            }
            inst += n_inst;
        }
    }

    /// Front end then back end for primitives `range` of the current instance group.
    #[allow(clippy::too_many_arguments)]
    fn run_batch<FS: FragmentShader, const D: usize>(
        &self,
        targets: &mut RenderTargets,
        grid: &TileGrid,
        be: &BackEnd,
        setup: &SetupState,
        planes: &ClipPlanes,
        pipeline: &Pipeline,
        fs: &FS,
        asm: &crate::input::Assembled,
        shaded: &[ClipVertex<FS::Varyings, D>],
        span: usize,
        range: std::ops::Range<usize>,
    ) -> (u64, RasterStats) {
        let nprims = asm.len();
        let ntiles = grid.tile_count();
        let topology = pipeline.topology;
        let kind = topology.primitive();
        let mains = main_vertices(topology);
        let chunk_starts: Vec<usize> = range.clone().step_by(CHUNK_PRIMS).collect();
        let chunks: Vec<Chunk<FS::Varyings>> = self.pool.install(|| {
            chunk_starts
                .par_iter()
                .map(|&s| {
                    let e = (s + CHUNK_PRIMS).min(range.end);
                    let mut prims: Vec<RasterPrim<FS::Varyings>> =
                        Vec::with_capacity((e - s) + (e - s) / 4);
                    let mut poly: Vec<ClipVertex<FS::Varyings, D>> = Vec::new();
                    let mut win: Vec<WindowVertex<FS::Varyings>> = Vec::new();
                    for p in s..e {
                        let inst = p / nprims;
                        let k = p % nprims;
                        let ids = &asm.ids[k * asm.stride..(k + 1) * asm.stride];
                        let v =
                            |j: usize| &shaded[inst * span + (ids[mains[j]] - asm.min_id) as usize];
                        let prim_id = k as u32;
                        match kind {
                            PrimitiveKind::Triangle => {
                                let (a, b, c) = (v(0), v(1), v(2));
                                win.clear();
                                if a.outcode | b.outcode | c.outcode == 0 {
                                    // Trivially inside every plane: no copy, no clipping.
                                    win.extend([a, b, c].into_iter().map(|c| setup.to_window(c)));
                                } else {
                                    planes.clip_triangle([a, b, c], &mut poly);
                                    win.extend(poly.iter().map(|c| setup.to_window(c)));
                                }
                                if win.len() >= 3 {
                                    setup.polygon(&win, prim_id, &mut prims);
                                }
                            }
                            PrimitiveKind::Line => {
                                if let Some((a, b)) = planes.clip_line(v(0), v(1)) {
                                    let (wa, wb) = (setup.to_window(&a), setup.to_window(&b));
                                    setup.line(&wa, &wb, true, prim_id, &mut prims);
                                }
                            }
                            PrimitiveKind::Point => {
                                if planes.keeps_point(v(0)) {
                                    let w = setup.to_window(v(0));
                                    setup.point(&w, true, prim_id, &mut prims);
                                }
                            }
                        }
                    }
                    Chunk::new(prims, grid, ntiles)
                })
                .collect()
        });
        let rasterized: u64 = chunks.iter().map(|c| c.prims.len() as u64).sum();
        if rasterized == 0 {
            return (0, RasterStats::default());
        }
        let tiles = split_tiles(targets, grid);
        // The merge specialisation this draw runs (see `raster::merge_kind`).
        use crate::raster::merge_kind::{BLEND_RGBA8, DEPTH, FAST_RGBA8, STENCIL};
        // One RGBA8 target, written in full by the shader: the inline colour paths apply.
        let single_rgba8 = be.targets.len() == 1
            && <FS::Output as crate::shader::FragmentOutput>::TARGETS >= 1
            && be.targets[0].format == crate::ColorFormat::Rgba8Unorm
            && be.targets[0].mask == 15;
        let fast = single_rgba8 && be.targets[0].blend.is_none();
        let blend_rgba8 = single_rgba8 && be.targets[0].blend.is_some();
        let kind = if be.depth.is_some() { DEPTH } else { 0 }
            | if be.stencil.is_some() { STENCIL } else { 0 }
            | if fast { FAST_RGBA8 } else { 0 }
            | if blend_rgba8 { BLEND_RGBA8 } else { 0 };
        let stats = self.pool.install(|| match kind {
            0 => raster_tiles::<FS, 0>(fs, be, &chunks, tiles),
            1 => raster_tiles::<FS, 1>(fs, be, &chunks, tiles),
            2 => raster_tiles::<FS, 2>(fs, be, &chunks, tiles),
            3 => raster_tiles::<FS, 3>(fs, be, &chunks, tiles),
            4 => raster_tiles::<FS, 4>(fs, be, &chunks, tiles),
            5 => raster_tiles::<FS, 5>(fs, be, &chunks, tiles),
            6 => raster_tiles::<FS, 6>(fs, be, &chunks, tiles),
            7 => raster_tiles::<FS, 7>(fs, be, &chunks, tiles),
            8 => raster_tiles::<FS, 8>(fs, be, &chunks, tiles),
            9 => raster_tiles::<FS, 9>(fs, be, &chunks, tiles),
            10 => raster_tiles::<FS, 10>(fs, be, &chunks, tiles),
            _ => raster_tiles::<FS, 11>(fs, be, &chunks, tiles),
        });
        (rasterized, stats)
    }
}

/// The back end: every tile, in parallel, runs its bins of every chunk in order.
fn raster_tiles<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    chunks: &[Chunk<FS::Varyings>],
    tiles: Vec<TileTargets>,
) -> RasterStats {
    tiles
        .into_par_iter()
        .enumerate()
        .map(|(t, mut tile)| {
            let mut st = RasterStats::default();
            for c in chunks {
                for &pi in c.bin(t) {
                    rasterize::<FS, M>(fs, be, &c.prims[pi as usize], &mut tile, &mut st);
                }
            }
            st
        })
        .reduce(RasterStats::default, |mut a, b| {
            a.add(&b);
            a
        })
}

/// Set-up primitives of one front-end chunk and their tile bins (counting-sorted by tile,
/// submission order kept inside each tile).
struct Chunk<V> {
    prims: Vec<RasterPrim<V>>,
    offsets: Vec<u32>,
    entries: Vec<u32>,
}

impl<V> Chunk<V> {
    fn new(prims: Vec<RasterPrim<V>>, grid: &TileGrid, ntiles: usize) -> Self {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(prims.len());
        for (i, p) in prims.iter().enumerate() {
            bin(p, i as u32, grid, &mut pairs);
        }
        let mut offsets = vec![0u32; ntiles + 1];
        for &(t, _) in &pairs {
            offsets[t as usize + 1] += 1;
        }
        for i in 0..ntiles {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut entries = vec![0u32; pairs.len()];
        for &(t, p) in &pairs {
            entries[cursor[t as usize] as usize] = p;
            cursor[t as usize] += 1;
        }
        Chunk {
            prims,
            offsets,
            entries,
        }
    }

    fn bin(&self, tile: usize) -> &[u32] {
        &self.entries[self.offsets[tile] as usize..self.offsets[tile + 1] as usize]
    }
}

fn validate_viewport(vp: &Viewport) -> Result<()> {
    let ok = vp.width.is_finite()
        && vp.height.is_finite()
        && vp.width > 0.0
        && vp.height > 0.0
        && vp.width <= 32768.0
        && vp.height <= 32768.0
        && vp.x.abs() <= 32768.0
        && vp.y.abs() <= 32768.0
        && (0.0..=1.0).contains(&vp.min_depth)
        && (0.0..=1.0).contains(&vp.max_depth);
    if ok {
        Ok(())
    } else {
        Err(Error::InvalidState(format!(
            "viewport {vp:?} is invalid: width and height must be in (0, 32768], x and y in [-32768, 32768], depths in [0, 1]"
        )))
    }
}

/// Viewport ∩ scissor ∩ target, in pixels.
fn drawable_rect(vp: &Viewport, p: &Pipeline, grid: &TileGrid) -> Result<[i32; 4]> {
    let mut r = [
        vp.x.floor().max(0.0) as i32,
        vp.y.floor().max(0.0) as i32,
        ((vp.x + vp.width).ceil() as i32).min(grid.width as i32),
        ((vp.y + vp.height).ceil() as i32).min(grid.height as i32),
    ];
    if let Some(s) = p.scissor {
        let sx1 = s.x.saturating_add(s.width).min(grid.width) as i32;
        let sy1 = s.y.saturating_add(s.height).min(grid.height) as i32;
        r = [
            r[0].max(s.x.min(grid.width) as i32),
            r[1].max(s.y.min(grid.height) as i32),
            r[2].min(sx1),
            r[3].min(sy1),
        ];
    }
    Ok(r)
}

fn back_end<FS: FragmentShader>(targets: &RenderTargets, p: &Pipeline, vp: &Viewport) -> BackEnd {
    let ds = &p.depth_stencil;
    let depth = targets.depth.as_ref().and_then(|d| {
        if ds.depth_compare == crate::CompareFunction::Always && !ds.depth_write {
            None
        } else {
            Some(DepthCtx {
                format: d.format,
                compare: ds.depth_compare,
                write: ds.depth_write,
            })
        }
    });
    let stencil = match (&targets.depth, ds.stencil) {
        (Some(d), Some(s)) if d.format.has_stencil() => Some(s),
        _ => None,
    };
    let targets_ctx = targets
        .colors
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut k = p.blend_constant;
            if c.format.is_normalized() {
                k = k.clamp(Vec4::ZERO, Vec4::ONE);
            }
            TargetCtx {
                format: c.format,
                blend: p.targets[i].blend,
                mask: p.targets[i].write_mask.0 & 15,
                constant: k,
            }
        })
        .collect();
    // Stencil fail / depth-fail side effects of a discarded fragment must not happen, so
    // testing before shading needs a shader that never discards, or ops without effect.
    let side_effect_free = stencil
        .map(|s| {
            [s.front, s.back].iter().all(|f| {
                f.fail_op == crate::StencilOp::Keep && f.depth_fail_op == crate::StencilOp::Keep
            })
        })
        .unwrap_or(true);
    BackEnd {
        depth,
        stencil,
        targets: targets_ctx,
        zmin: vp.min_depth.min(vp.max_depth),
        zmax: vp.min_depth.max(vp.max_depth),
        early: !FS::WRITES_DEPTH && (!FS::MAY_DISCARD || side_effect_free),
        lower_left: p.raster.fill_rule == crate::FillRule::BottomLeft,
        fb_height: targets.grid().map(|g| g.height as i32).unwrap_or(0),
    }
}

/// Splits every bound target into per-tile slices.
fn split_tiles<'a>(targets: &'a mut RenderTargets, grid: &TileGrid) -> Vec<TileTargets<'a>> {
    let n = grid.tile_count();
    let mut color_iters: Vec<_> = targets
        .colors
        .iter_mut()
        .map(|c| {
            let bpp = c.format.bytes_per_pixel();
            c.data.chunks_mut(TILE_PIXELS * bpp)
        })
        .collect();
    let (mut depth_iter, mut stencil_iter) = match targets.depth.as_deref_mut() {
        Some(d) => (
            Some(d.depth.chunks_mut(TILE_PIXELS)),
            if d.stencil.is_empty() {
                None
            } else {
                Some(d.stencil.chunks_mut(TILE_PIXELS))
            },
        ),
        None => (None, None),
    };
    (0..n)
        .map(|t| {
            let (x0, y0) = tile_origin(t, grid.tiles_x);
            TileTargets {
                x0,
                y0,
                colors: color_iters.iter_mut().filter_map(|it| it.next()).collect(),
                depth: depth_iter.as_mut().and_then(|it| it.next()),
                stencil: stencil_iter.as_mut().and_then(|it| it.next()),
            }
        })
        .collect()
}
