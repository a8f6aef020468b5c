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
use crate::geometry::{strips_to_list, GeometryEmitter, GeometryInput, GeometryShader};
use crate::input::{assemble_reusing, main_vertices, Assembled, Draw};
use crate::limits::Limits;
use crate::pipeline::{Pipeline, PrimitiveKind, Viewport, MAX_CLIP_DISTANCES, MAX_COLOR_TARGETS};
use crate::raster::{
    rasterize, tile_origin, BackEnd, DepthCtx, RasterStats, TargetCtx, TileClear, TileTargets,
};
use crate::resources::target::{ColorTarget, DepthStencilTarget, TileGrid, TILE_PIXELS};
use crate::reuse::{capacity_bytes, BufferCache};
use crate::setup::{bin, triangle_area, RasterPrim, SetupState, WindowVertex};
use crate::shader::{FragmentShader, VertexOutput, VertexShader};
use crate::stream::{StreamOutput, StreamStats};
use crate::varyings::Varyings;
use glam::Vec4;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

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
    /// culling (of the geometry stage's output, when the draw has one).
    pub primitives_rasterized: u64,
    /// Geometry program invocations (input primitives times invocations).
    pub geometry_invocations: u64,
    /// Primitives the geometry stage emitted (strips counted as their primitives).
    pub geometry_primitives: u64,
    /// Vertices emitted past a geometry program's `MAX_VERTICES`, dropped.
    pub geometry_vertices_dropped: u64,
    /// Stream output counters (primitives written and needed).
    pub stream: StreamStats,
    /// Back-end counters.
    pub raster: RasterStats,
}

impl DrawStats {
    /// Adds another draw's counters.
    pub fn add(&mut self, o: &DrawStats) {
        self.vertices_shaded += o.vertices_shaded;
        self.primitives_in += o.primitives_in;
        self.primitives_rasterized += o.primitives_rasterized;
        self.geometry_invocations += o.geometry_invocations;
        self.geometry_primitives += o.geometry_primitives;
        self.geometry_vertices_dropped += o.geometry_vertices_dropped;
        self.stream.add(&o.stream);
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
    limits: Limits,
    portable: bool,
    overlap: bool,
    /// Working buffers of earlier draws, for the next ones (see [`crate::reuse`]).
    buffers: BufferCache,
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
        Ok(Device {
            pool,
            limits: Limits::DEFAULT,
            portable: false,
            overlap: true,
            buffers: BufferCache::default(),
        })
    }

    /// The same device, whose back end runs its portable path even on a CPU with AVX2: the
    /// path an x86-64 CPU without AVX2 runs, in baseline (SSE2) instructions and with three
    /// merge copies (the inline RGBA8 store, the inline RGBA8 blend, the general merge)
    /// instead of eight. Frames are the same bits either way; this is for checking that,
    /// and for comparing the two paths' speed. Other architectures have one back end, which
    /// this does not change.
    ///
    /// ```
    /// use protok::Device;
    /// let device = Device::new(1)?.with_portable_back_end(true);
    /// assert!(device.portable_back_end());
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn with_portable_back_end(mut self, on: bool) -> Self {
        self.portable = on;
        self
    }

    /// Whether the back end always runs its portable path (see
    /// [`with_portable_back_end`](Self::with_portable_back_end)).
    pub fn portable_back_end(&self) -> bool {
        self.portable
    }

    /// The same device, whose draws overlap their stages (`true`, the default) or run them
    /// one after another (`false`). A large draw runs in batches of primitives; with overlap,
    /// the workers run the back end of one batch while the thread that called the draw runs
    /// the front end (clipping, set-up, binning) of the next one, and whoever finishes first
    /// joins the other's work: workers take the front end's chunks, and the calling thread
    /// takes the back end's tiles (the last batch's too). This is how llvmpipe's calling
    /// thread bins while its rasterizer threads run, so a device of `n` workers keeps up to
    /// `n + 1` threads busy; without overlap it uses its `n` workers only. The batches' back
    /// ends still run in submission order, and each tile is independent of who runs it, so
    /// frames are the same bits either way.
    ///
    /// ```
    /// use protok::Device;
    /// let device = Device::new(1)?.with_overlap(false);
    /// assert!(!device.overlap());
    /// assert!(Device::new(1)?.overlap());
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn with_overlap(mut self, on: bool) -> Self {
        self.overlap = on;
        self
    }

    /// Whether draws overlap their stages (see [`with_overlap`](Self::with_overlap)).
    pub fn overlap(&self) -> bool {
        self.overlap
    }

    /// The same device with other caps on draws (vertex, index, instance counts): see
    /// [`Limits`]. The default is [`Limits::DEFAULT`].
    ///
    /// ```
    /// use protok::{Device, Limits};
    /// let device = Device::new(1)?.with_limits(Limits { max_instances: 16, ..Limits::DEFAULT });
    /// assert_eq!(device.limits().max_instances, 16);
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    /// The caps every draw is checked against.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Frees the working buffers the device keeps from earlier draws.
    ///
    /// A draw's large buffers (its vertex ids, shaded vertices and set-up primitives) are
    /// kept, emptied, for the next draw of the same vertex and varying types, so that a
    /// steady stream of draws allocates nothing and faults in no fresh pages. At most
    /// [`reuse::KEEP_BYTES`](crate::reuse::KEEP_BYTES) bytes in
    /// [`reuse::KEEP_SLOTS`](crate::reuse::KEEP_SLOTS) buffers are kept, the oldest freed
    /// first; this frees them now (a long-lived device after one huge draw, say). Frames
    /// are the same bits either way.
    ///
    /// ```
    /// use protok::*;
    /// use protok::glam::Vec4;
    ///
    /// #[derive(Clone, Copy, Default, Varyings)]
    /// struct Nothing {}
    /// struct Pass;
    /// impl VertexShader for Pass {
    ///     type Vertex = Vec4;
    ///     type Varyings = Nothing;
    ///     fn shade(&self, v: &Vec4, _: VertexIds) -> VertexOutput<Nothing> {
    ///         VertexOutput::new(*v, Nothing {})
    ///     }
    /// }
    /// struct White;
    /// impl FragmentShader for White {
    ///     type Varyings = Nothing;
    ///     type Output = Vec4;
    ///     fn shade(&self, _: &Fragment<Nothing>) -> Option<Vec4> { Some(Vec4::ONE) }
    /// }
    ///
    /// let device = Device::new(1)?;
    /// let mut image = ColorTarget::new(16, 16, ColorFormat::Rgba8Unorm)?;
    /// let tri = [Vec4::new(-1.0, -1.0, 0.0, 1.0), Vec4::new(3.0, -1.0, 0.0, 1.0), Vec4::new(-1.0, 3.0, 0.0, 1.0)];
    /// let draw = |image: &mut ColorTarget| {
    ///     let mut targets = RenderTargets::new().color(image);
    ///     device.draw(&mut targets, &Pipeline::default(), &Pass, &White, &Draw::new(&tri))
    /// };
    /// draw(&mut image)?;
    /// assert!(device.kept_buffer_bytes() > 0);
    /// device.release_buffers();
    /// assert_eq!(device.kept_buffer_bytes(), 0);
    /// draw(&mut image)?; // this draw allocates afresh, and draws the same pixels
    /// assert_eq!(image.pixel(8, 8), Vec4::ONE);
    /// # Ok::<(), protok::Error>(())
    /// ```
    pub fn release_buffers(&self) {
        self.buffers.clear();
    }

    /// Bytes of buffer capacity kept from earlier draws (see
    /// [`release_buffers`](Self::release_buffers)).
    pub fn kept_buffer_bytes(&self) -> usize {
        self.buffers.bytes()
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
    /// an index or range outside its buffer, a buffer or instance count past the device's
    /// [`Limits`] ([`Error::LimitExceeded`] names the cap).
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
        self.execute(Some(targets), pipeline, vs, &NoGeometry, fs, draw, None)
    }

    /// A draw call with a geometry stage: `gs` runs on every assembled primitive (with its
    /// adjacent vertices when the topology has adjacency) and its output primitives are
    /// clipped, rasterized and shaded by `fs`. Errors and robust behaviour as
    /// [`draw`](Self::draw); vertices a geometry program emits past its `MAX_VERTICES` are
    /// dropped (counted in [`DrawStats::geometry_vertices_dropped`]).
    pub fn draw_geometry<VS, GS, FS>(
        &self,
        targets: &mut RenderTargets,
        pipeline: &Pipeline,
        vs: &VS,
        gs: &GS,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        GS: GeometryShader<In = VS::Varyings>,
        FS: FragmentShader<Varyings = GS::Out>,
    {
        self.execute(
            Some(targets),
            pipeline,
            vs,
            &WithGeometry(gs),
            fs,
            draw,
            None,
        )
    }

    /// A draw call whose vertex-stage primitives are also captured by `stream` (and
    /// rasterized unless [`Pipeline::rasterizer_discard`] is set).
    pub fn draw_stream<VS, FS>(
        &self,
        targets: &mut RenderTargets,
        pipeline: &Pipeline,
        vs: &VS,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
        stream: &mut StreamOutput<VS::Varyings>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        FS: FragmentShader<Varyings = VS::Varyings>,
    {
        self.execute(
            Some(targets),
            pipeline,
            vs,
            &NoGeometry,
            fs,
            draw,
            Some(stream),
        )
    }

    /// A draw call with a geometry stage whose output is captured by `stream` as well as
    /// rasterized (unless [`Pipeline::rasterizer_discard`] is set).
    #[allow(clippy::too_many_arguments)]
    pub fn draw_geometry_stream<VS, GS, FS>(
        &self,
        targets: &mut RenderTargets,
        pipeline: &Pipeline,
        vs: &VS,
        gs: &GS,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
        stream: &mut StreamOutput<GS::Out>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        GS: GeometryShader<In = VS::Varyings>,
        FS: FragmentShader<Varyings = GS::Out>,
    {
        self.execute(
            Some(targets),
            pipeline,
            vs,
            &WithGeometry(gs),
            fs,
            draw,
            Some(stream),
        )
    }

    /// Stream output only (rasterizer discard, no targets): the vertex stage's primitives
    /// are written to `stream`'s buffers. The GPGPU pass of the pipeline.
    pub fn stream_out<VS: VertexShader>(
        &self,
        pipeline: &Pipeline,
        vs: &VS,
        draw: &Draw<VS::Vertex>,
        stream: &mut StreamOutput<VS::Varyings>,
    ) -> Result<DrawStats> {
        let fs = NoFragments(std::marker::PhantomData);
        self.execute(None, pipeline, vs, &NoGeometry, &fs, draw, Some(stream))
    }

    /// Stream output of a geometry stage only (rasterizer discard, no targets): e.g. one
    /// step of geometry grown by repeated passes.
    pub fn stream_out_geometry<VS, GS>(
        &self,
        pipeline: &Pipeline,
        vs: &VS,
        gs: &GS,
        draw: &Draw<VS::Vertex>,
        stream: &mut StreamOutput<GS::Out>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        GS: GeometryShader<In = VS::Varyings>,
    {
        let fs = NoFragments(std::marker::PhantomData);
        self.execute(
            None,
            pipeline,
            vs,
            &WithGeometry(gs),
            &fs,
            draw,
            Some(stream),
        )
    }

    /// The draw's buffers and work against the device's [`Limits`] (before anything is
    /// allocated for it).
    fn check_limits<V>(&self, draw: &Draw<V>) -> Result<()> {
        let l = &self.limits;
        l.check_vertices("draw: vertex buffer", draw.vertices.len() as u64)?;
        let len = match &draw.indices {
            Some(ix) => {
                l.check_indices("draw: index buffer", ix.len() as u64)?;
                ix.len()
            }
            None => draw.vertices.len(),
        };
        let elements = draw
            .count
            .map_or((len as u64).saturating_sub(draw.first as u64), u64::from);
        l.check_draw(elements, draw.instance_count as u64)
    }

    /// Every draw call: input assembly, vertex stage, then per instance group and batch the
    /// front end (geometry, stream output, clip, setup, binning) and the back end.
    #[allow(clippy::too_many_arguments)]
    fn execute<VS, G, FS>(
        &self,
        targets: Option<&mut RenderTargets>,
        pipeline: &Pipeline,
        vs: &VS,
        geometry: &G,
        fs: &FS,
        draw: &Draw<VS::Vertex>,
        stream: Option<&mut StreamOutput<G::Out>>,
    ) -> Result<DrawStats>
    where
        VS: VertexShader,
        G: Stage<VS::Varyings>,
        FS: FragmentShader<Varyings = G::Out>,
    {
        let mut raster_ctx = None;
        let mut vp = pipeline.viewport.unwrap_or(Viewport::full(1, 1));
        if let Some(t) = targets.as_deref() {
            let grid = t.grid()?;
            vp = pipeline
                .viewport
                .unwrap_or(Viewport::full(grid.width, grid.height));
            validate_viewport(&vp)?;
            let rect = drawable_rect(&vp, pipeline, &grid)?;
            if !pipeline.rasterizer_discard {
                let depth_format = t.depth.as_ref().map(|d| d.format);
                let setup = SetupState::new(&vp, rect, &pipeline.raster, depth_format)
                    .with_framebuffer_height(grid.height);
                raster_ctx = Some((grid, setup, back_end::<FS>(t, pipeline, &vp)));
            }
        }
        self.check_limits(draw)?;
        // On the device's pool: a large indexed list is assembled in parallel chunks.
        let ids = self.buffers.take();
        let asm = self.pool.install(|| {
            assemble_reusing(draw, pipeline.topology, pipeline.primitive_restart, ids)
        })?;
        let mut stats = DrawStats::default();
        if asm.is_empty() || draw.instance_count == 0 {
            self.buffers.put_vec(asm.ids);
            return Ok(stats);
        }
        let span = (asm.max_id - asm.min_id) as usize + 1;
        let used = draw.indices.is_some().then(|| self.referenced(&asm, span));
        let planes = ClipPlanes::new(&pipeline.raster, &vp);
        let mut run = Run {
            pipeline,
            fs,
            draw,
            asm: &asm,
            used: used.as_deref(),
            span,
            planes: &planes,
            raster: match (raster_ctx.as_ref(), targets) {
                (Some((grid, setup, be)), Some(t)) => Some((t, grid, setup, be)),
                _ => None,
            },
            stream,
            stream_stopped: false,
            prim_pool: self.buffers.take(),
            stats: &mut stats,
        };
        // Shaded vertices carry clip distances only when the draw uses them (smaller
        // vertices for the common case: less memory traffic in the front end).
        if pipeline.raster.clip_distances > 0 {
            self.run_instances::<VS, G, FS, MAX_CLIP_DISTANCES>(vs, geometry, &mut run);
        } else {
            self.run_instances::<VS, G, FS, 0>(vs, geometry, &mut run);
        }
        // The primitive buffers are emptied as each batch ends (`recycle`).
        let pool = std::mem::take(&mut run.prim_pool);
        let bytes = pool.iter().map(capacity_bytes).sum();
        self.buffers.put(pool, bytes);
        drop(run);
        self.buffers.put_vec(asm.ids);
        Ok(stats)
    }

    /// Which of the vertices `asm.min_id ..= asm.min_id + span - 1` the assembled primitives
    /// reference, marked on the workers in chunks of ids. Each flag only ever goes from false
    /// to true, so the result is the same for any thread count and order; a flag already
    /// set is not stored again (a mesh vertex is shared by about six triangles, and stores
    /// to a line another worker holds would bounce it between the cores). Marked on the
    /// calling thread, this was 1.4% of the `tris` workload at one thread, on the critical
    /// path with two.
    fn referenced(&self, asm: &Assembled, span: usize) -> Vec<AtomicBool> {
        const MARK_CHUNK: usize = 1 << 16;
        let used: Vec<AtomicBool> = (0..span).map(|_| AtomicBool::new(false)).collect();
        self.pool.install(|| {
            asm.ids.par_chunks(MARK_CHUNK).for_each(|ids| {
                for &id in ids {
                    let flag = &used[(id - asm.min_id) as usize];
                    if !flag.load(Ordering::Relaxed) {
                        flag.store(true, Ordering::Relaxed);
                    }
                }
            })
        });
        used
    }

    /// The vertex stage and the batches of every instance group of a draw; `D` is the number
    /// of clip distances the shaded vertices keep.
    fn run_instances<VS, G, FS, const D: usize>(
        &self,
        vs: &VS,
        geometry: &G,
        run: &mut Run<'_, '_, '_, VS::Vertex, G::Out, FS>,
    ) where
        VS: VertexShader,
        G: Stage<VS::Varyings>,
        FS: FragmentShader<Varyings = G::Out>,
    {
        let asm = run.asm;
        let nprims = asm.len();
        let group = (VERTEX_BUDGET / run.span).max(1) as u32;
        let mut shaded: Vec<ClipVertex<VS::Varyings, D>> = self.buffers.take();
        let mut inst = 0u32;
        let draw = run.draw;
        // Input primitives per batch and per front-end chunk, smaller when a geometry
        // program multiplies them.
        let grow = geometry.expansion().max(1);
        let batch = (BATCH_PRIMS / grow).max(256);
        let chunk = (CHUNK_PRIMS / grow).max(32);
        // Programs have no side effects: with nothing to rasterize or capture, the front end
        // has nothing to do.
        let busy = run.raster.is_some() || run.stream.is_some();
        while inst < draw.instance_count {
            let n_inst = group.min(draw.instance_count - inst);
            let first_instance = draw.first_instance.wrapping_add(inst);
            run.stats.vertices_shaded += self.pool.install(|| {
                crate::vertex::shade_vertices(
                    vs,
                    draw.vertices,
                    asm.min_id,
                    run.span,
                    run.used,
                    first_instance,
                    n_inst,
                    run.planes,
                    run.raster.as_ref().map(|r| r.2),
                    &mut shaded,
                )
            });
            let total = nprims * n_inst as usize;
            run.stats.primitives_in += total as u64;
            if busy {
                let src = geometry.source(SourceCtx {
                    asm,
                    shaded: &shaded,
                    span: run.span,
                    topology: run.pipeline.topology,
                    planes: run.planes,
                    setup: run.raster.as_ref().map(|r| r.2),
                    first_instance,
                });
                self.run_batches::<_, FS, D>(&src, run, total, batch, chunk);
            }
            inst += n_inst;
        }
        self.buffers.put_vec(shaded);
    }

    /// Input primitives `0..total` of the current instance group in batches of `batch`, each
    /// through the front end, stream output and the back end. With overlap (see
    /// [`Device::with_overlap`]) the back end of each batch runs beside the front end of the
    /// next one; the back ends still run one after another, in submission order.
    fn run_batches<S, FS, const D: usize>(
        &self,
        src: &S,
        run: &mut Run<'_, '_, '_, impl Copy, S::Out, FS>,
        total: usize,
        batch: usize,
        chunk: usize,
    ) where
        S: PrimSource<D>,
        FS: FragmentShader<Varyings = S::Out>,
    {
        // The set-up chunks of the previous batch, waiting for their back end.
        let mut pending: Option<Vec<Chunk<S::Out>>> = None;
        let mut start = 0;
        while start < total {
            let end = (start + batch).min(total);
            let work = take_work(&mut run.prim_pool, start..end, chunk);
            let outs = if self.overlap {
                self.front_beside_back(src, run, work, pending.take())
            } else {
                self.front_end(src, run, work)
            };
            pending = self.after_front(run, src.kind(), outs);
            if !self.overlap {
                if let Some(chunks) = pending.take() {
                    self.back_end(run, chunks);
                }
            }
            start = end;
        }
        if let Some(chunks) = pending {
            self.back_end(run, chunks);
        }
    }

    /// The front end of a batch's chunks (`work`: each chunk's input primitives and buffer),
    /// in parallel on the workers: the stages in turn, without overlap.
    fn front_end<S, FS, const D: usize>(
        &self,
        src: &S,
        run: &Run<'_, '_, '_, impl Copy, S::Out, FS>,
        work: Vec<Work<S::Out>>,
    ) -> Vec<FrontOut<S::Out>>
    where
        S: PrimSource<D>,
        FS: FragmentShader<Varyings = S::Out>,
    {
        let front = FrontCtx {
            src,
            setup: run.raster.as_ref().map(|r| (r.1, r.2)),
            planes: run.planes,
            capture: run.stream.is_some(),
        };
        self.pool.install(|| {
            work.into_par_iter()
                .map(|(range, prims)| front.chunk(range, prims))
                .collect()
        })
    }

    /// The front end of the batch in `work` on this thread, beside the back end of the
    /// previous batch's chunks `prev`, when there are some, on the workers. Each worker takes
    /// tiles while there are some, then the batch's remaining chunks; this thread takes
    /// chunks, then the remaining tiles. Each chunk's result lands in its own slot and each
    /// tile owns its slices, so who ran which does not matter.
    fn front_beside_back<S, FS, const D: usize>(
        &self,
        src: &S,
        run: &mut Run<'_, '_, '_, impl Copy, S::Out, FS>,
        work: Vec<Work<S::Out>>,
        prev: Option<Vec<Chunk<S::Out>>>,
    ) -> Vec<FrontOut<S::Out>>
    where
        S: PrimSource<D>,
        FS: FragmentShader<Varyings = S::Out>,
    {
        let (fs, planes, capture, portable) =
            (run.fs, run.planes, run.stream.is_some(), self.portable);
        // The previous batch's back end: the bound state, its chunks and the tiles.
        let mut back = None;
        let setup = match run.raster.as_mut() {
            Some((targets, grid, setup, be)) => {
                let (grid, setup, be): (&TileGrid, &SetupState, &BackEnd) = (grid, setup, be);
                if let Some(prev) = prev.as_deref() {
                    back = Some((be, prev, split_tiles(targets, grid)));
                }
                Some((grid, setup))
            }
            None => None,
        };
        let front = FrontCtx {
            src,
            setup,
            planes,
            capture,
        };
        let n = work.len();
        let items = Claims::new(work);
        let slots: Vec<OnceLock<FrontOut<S::Out>>> = (0..n).map(|_| OnceLock::new()).collect();
        let take_chunks = || {
            while let Some((i, (range, prims))) = items.take() {
                let out = front.chunk(range, prims);
                if slots[i].set(out).is_err() {
                    unreachable!("each chunk index is claimed once");
                }
            }
        };
        // One job per worker: each takes the previous batch's tiles while there are some,
        // then this batch's chunks; this thread takes chunks first, then tiles. The back
        // end's tiles and the front end's chunks are independent, so every thread stays busy
        // until both are done. Without a back end, no more jobs than the chunks this thread
        // leaves.
        let stats = Mutex::new(RasterStats::default());
        let tiles = || {
            if let Some((be, prev, queue)) = &back {
                let st = raster_batch(fs, be, prev, queue, portable);
                lock(&stats).add(&st);
            }
        };
        let workers = self.pool.current_num_threads();
        let jobs = if back.is_some() {
            workers
        } else {
            workers.min(n.saturating_sub(1))
        };
        let (take, tiles) = (&take_chunks, &tiles);
        self.pool.in_place_scope(|scope| {
            for _ in 0..jobs {
                scope.spawn(move |_| {
                    tiles();
                    take();
                });
            }
            take();
            tiles();
        });
        run.stats.raster.add(&into_inner(stats));
        if let Some(prev) = prev {
            recycle(&mut run.prim_pool, prev);
        }
        slots
            .into_iter()
            .map(|s| {
                s.into_inner()
                    .expect("every chunk ran before the scope ended")
            })
            .collect()
    }

    /// A batch's front-end results in order: the counters, stream output, and the chunks
    /// left for the back end (none when nothing is rasterized).
    fn after_front<V, FS>(
        &self,
        run: &mut Run<'_, '_, '_, impl Copy, V, FS>,
        kind: PrimitiveKind,
        outs: Vec<FrontOut<V>>,
    ) -> Option<Vec<Chunk<V>>>
    where
        V: Varyings,
        FS: FragmentShader<Varyings = V>,
    {
        for o in &outs {
            run.stats.geometry_invocations += o.counters.invocations;
            run.stats.geometry_primitives += o.counters.primitives;
            run.stats.geometry_vertices_dropped += o.counters.dropped;
        }
        if let Some(so) = run.stream.as_deref_mut() {
            let per = kind_vertices(kind);
            let mut st = StreamStats::default();
            for o in &outs {
                so.write_primitives(&o.captured, per, &mut run.stream_stopped, &mut st);
            }
            run.stats.stream.add(&st);
        }
        run.raster.as_ref()?;
        let chunks: Vec<Chunk<V>> = outs.into_iter().filter_map(|o| o.chunk).collect();
        let rasterized: u64 = chunks.iter().map(|c| c.prims.len() as u64).sum();
        run.stats.primitives_rasterized += rasterized;
        if rasterized == 0 {
            recycle(&mut run.prim_pool, chunks);
            return None;
        }
        Some(chunks)
    }

    /// The back end of a batch's chunks on the workers.
    fn back_end<V, FS>(&self, run: &mut Run<'_, '_, '_, impl Copy, V, FS>, chunks: Vec<Chunk<V>>)
    where
        V: Varyings,
        FS: FragmentShader<Varyings = V>,
    {
        let Some((targets, grid, _, be)) = run.raster.as_mut() else {
            return;
        };
        let queue = split_tiles(targets, grid);
        let (fs, be, portable): (&FS, &BackEnd, bool) = (run.fs, be, self.portable);
        // The tiles are taken by one job per worker and, with overlap, by this thread too
        // (without, the stages run on the workers only).
        let stats = Mutex::new(RasterStats::default());
        let work = || {
            let st = raster_batch(fs, be, &chunks, &queue, portable);
            lock(&stats).add(&st);
        };
        let work = &work;
        self.pool.in_place_scope(|scope| {
            for _ in 0..self.pool.current_num_threads() {
                scope.spawn(move |_| work());
            }
            if self.overlap {
                work();
            }
        });
        run.stats.raster.add(&into_inner(stats));
        recycle(&mut run.prim_pool, chunks);
    }
}

/// A front-end chunk waiting to run: its input primitives and the buffer its primitive
/// records go into.
type Work<V> = (std::ops::Range<usize>, Vec<RasterPrim<V>>);

/// The chunks of input primitives `range`, `chunk` primitives each (the last one fewer),
/// each with a primitive buffer of an earlier batch where the pool has one.
fn take_work<V>(
    pool: &mut Vec<Vec<RasterPrim<V>>>,
    range: std::ops::Range<usize>,
    chunk: usize,
) -> Vec<Work<V>> {
    let end = range.end;
    range
        .step_by(chunk)
        .map(|s| (s..(s + chunk).min(end), pool.pop().unwrap_or_default()))
        .collect()
}

/// What the front end of a chunk reads.
struct FrontCtx<'a, S> {
    src: &'a S,
    /// The tile grid and set-up state, when the draw rasterizes.
    setup: Option<(&'a TileGrid, &'a SetupState)>,
    planes: &'a ClipPlanes,
    /// The draw captures stream output.
    capture: bool,
}

impl<S> FrontCtx<'_, S> {
    /// Geometry, clipping, set-up and binning of input primitives `range` into `prims`.
    fn chunk<const D: usize>(
        &self,
        range: std::ops::Range<usize>,
        mut prims: Vec<RasterPrim<S::Out>>,
    ) -> FrontOut<S::Out>
    where
        S: PrimSource<D>,
    {
        let (src, setup, planes, capture) = (self.src, self.setup, self.planes, self.capture);
        let kind = src.kind();
        if setup.is_some() {
            // Room for clipping's extra triangles; a geometry program's output grows it.
            prims.reserve(range.len() + range.len() / 4);
        }
        let mut captured: Vec<VertexOutput<S::Out>> = Vec::new();
        // (tile, primitive) pairs, added as each primitive is set up: binning in a second
        // pass over the batch read every primitive back from memory (62% of `bin` on its
        // first load).
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(prims.capacity());
        let mut poly: Vec<ClipVertex<S::Out, D>> = Vec::new();
        let mut win: Vec<WindowVertex<S::Out>> = Vec::new();
        let mut scratch = S::Scratch::default();
        let per = kind_vertices(kind);
        src.each_in(range, &mut scratch, |v, prim_id| {
            if capture {
                captured.extend(v[..per].iter().map(|c| to_output(c)));
            }
            let Some((grid, setup)) = setup else { return };
            let first = prims.len();
            match kind {
                PrimitiveKind::Triangle => {
                    let [a, b, c] = v;
                    if a.outcode | b.outcode | c.outcode == 0 {
                        // Trivially inside every plane: no clipping, and the window
                        // vertices in a fixed array (written out: through `array::map`
                        // the three conversions were an out-of-line closure call each,
                        // ~20% of tris). The vertices have their window positions
                        // already (`ClipVertex::win`: each mesh vertex is shared by about
                        // six triangles; the divide and transform per triangle vertex were
                        // ~35% of this loop in the shadow workload's profile).
                        // Facing and culling first, from the window positions: a
                        // culled triangle (half of a closed mesh's) copies no varyings.
                        let area = triangle_area(a.win, b.win, c.win);
                        let Some(front) = setup.drawn_facing(area) else {
                            return;
                        };
                        let at = |v: &ClipVertex<S::Out, D>| WindowVertex::at(v.win, v.var);
                        let w = [at(a), at(b), at(c)];
                        setup.polygon_facing(&w, front, prim_id, &mut prims);
                    } else {
                        planes.clip_triangle([a, b, c], &mut poly);
                        win.clear();
                        win.extend(poly.iter().map(|c| setup.to_window(c)));
                        if win.len() >= 3 {
                            setup.polygon(&win, prim_id, &mut prims);
                        }
                    }
                }
                PrimitiveKind::Line => {
                    if let Some((a, b)) = planes.clip_line(v[0], v[1]) {
                        let (wa, wb) = (setup.to_window(&a), setup.to_window(&b));
                        setup.line(&wa, &wb, true, prim_id, &mut prims);
                    }
                }
                PrimitiveKind::Point => {
                    if planes.keeps_point(v[0]) {
                        let w = setup.to_window(v[0]);
                        setup.point(&w, true, prim_id, &mut prims);
                    }
                }
            }
            for (i, p) in prims.iter().enumerate().skip(first) {
                bin(p, i as u32, grid, &mut pairs);
            }
        });
        FrontOut {
            chunk: setup.map(|(grid, _)| Chunk::new(prims, &pairs, grid.tile_count())),
            captured,
            counters: S::counters(&scratch),
        }
    }
}

/// The back end of one batch's chunks (on the workers): the merge specialisation of the
/// bound state (see `raster::merge_kind`), then every tile.
fn raster_batch<FS: FragmentShader>(
    fs: &FS,
    be: &BackEnd,
    chunks: &[Chunk<FS::Varyings>],
    tiles: &TileQueue,
    portable: bool,
) -> RasterStats {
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
    // Every specialisation is a copy of the whole back end for each fragment shader, so
    // draws whose fast path is not the bound state share one: the depth and stencil bits
    // only say that the state may be bound (each use also checks it), so a superset is the
    // same arithmetic. A colour path without depth runs the depth one (its test is skipped
    // once per quad), and a stencil draw always runs the depth-and-stencil one.
    match kind {
        0 | 1 => raster_tiles::<FS, 1>(fs, be, chunks, tiles, portable),
        2 | 3 => raster_tiles::<FS, 3>(fs, be, chunks, tiles, portable),
        4 => raster_tiles::<FS, 4>(fs, be, chunks, tiles, portable),
        5 => raster_tiles::<FS, 5>(fs, be, chunks, tiles, portable),
        6 | 7 => raster_tiles::<FS, 7>(fs, be, chunks, tiles, portable),
        8 => raster_tiles::<FS, 8>(fs, be, chunks, tiles, portable),
        9 => raster_tiles::<FS, 9>(fs, be, chunks, tiles, portable),
        _ => raster_tiles::<FS, 11>(fs, be, chunks, tiles, portable),
    }
}

/// Returns the primitive buffers of a batch's chunks, emptied, to the draw's pool.
fn recycle<V>(pool: &mut Vec<Vec<RasterPrim<V>>>, chunks: Vec<Chunk<V>>) {
    pool.extend(chunks.into_iter().map(|c| {
        let mut prims = c.prims;
        prims.clear();
        prims
    }));
}

/// The state of one draw shared by its instance groups and batches.
struct Run<'r, 't, 'so, Vx, V, FS> {
    pipeline: &'r Pipeline,
    fs: &'r FS,
    draw: &'r Draw<'r, Vx>,
    asm: &'r Assembled,
    used: Option<&'r [AtomicBool]>,
    span: usize,
    planes: &'r ClipPlanes,
    raster: Option<(
        &'r mut RenderTargets<'t>,
        &'r TileGrid,
        &'r SetupState,
        &'r BackEnd,
    )>,
    stream: Option<&'r mut StreamOutput<'so, V>>,
    /// Stream output overflowed earlier in this draw: nothing more is written.
    stream_stopped: bool,
    /// Primitive buffers of earlier batches of this draw, emptied, for the next batch's
    /// chunks (no fresh allocation, and no fresh pages to fault in, per batch).
    prim_pool: Vec<Vec<RasterPrim<V>>>,
    stats: &'r mut DrawStats,
}

/// Vertices of one primitive of a kind.
fn kind_vertices(k: PrimitiveKind) -> usize {
    match k {
        PrimitiveKind::Point => 1,
        PrimitiveKind::Line => 2,
        PrimitiveKind::Triangle => 3,
    }
}

/// A shaded vertex as the programs see it (clip distances past `D` are zero).
#[inline]
fn to_output<V: Copy, const D: usize>(c: &ClipVertex<V, D>) -> VertexOutput<V> {
    let mut o = VertexOutput::new(c.pos, c.var);
    o.clip_distances[..D].copy_from_slice(&c.dist);
    o
}

/// What one front-end chunk produced.
struct FrontOut<V> {
    /// Set-up primitives and bins (when the draw rasterizes).
    chunk: Option<Chunk<V>>,
    /// Vertices for stream output, whole primitives in order (when the draw captures).
    captured: Vec<VertexOutput<V>>,
    counters: GeometryCounters,
}

/// Geometry-stage counters of a chunk.
#[derive(Clone, Copy, Default)]
struct GeometryCounters {
    invocations: u64,
    primitives: u64,
    dropped: u64,
}

/// What the front end needs to find an instance group's primitives.
struct SourceCtx<'s, V, const D: usize> {
    asm: &'s Assembled,
    shaded: &'s [ClipVertex<V, D>],
    span: usize,
    topology: crate::pipeline::Topology,
    planes: &'s ClipPlanes,
    /// The draw's setup where it rasterizes (for the window positions of emitted vertices).
    setup: Option<&'s SetupState>,
    first_instance: u32,
}

/// The primitives that leave the pre-raster stages, by input primitive.
trait PrimSource<const D: usize>: Sync {
    /// Their varyings.
    type Out: Varyings;
    /// Per-chunk working memory (and counters).
    type Scratch: Default;
    /// Their kind.
    fn kind(&self) -> PrimitiveKind;
    /// Calls `f` with the vertices (the first 1, 2 or 3 used) and primitive id of every
    /// primitive that the input primitives `range` (instance-major) become, in order.
    fn each_in<F>(&self, range: std::ops::Range<usize>, scratch: &mut Self::Scratch, f: F)
    where
        F: FnMut([&ClipVertex<Self::Out, D>; 3], u32);
    /// The chunk's counters.
    fn counters(scratch: &Self::Scratch) -> GeometryCounters;
}

/// The optional geometry stage of a draw, as a factory of primitive sources.
trait Stage<In: Varyings>: Sync {
    /// Varyings after the stage.
    type Out: Varyings;
    /// Most output primitives per input primitive.
    fn expansion(&self) -> usize;
    /// The primitives of one instance group.
    fn source<'s, const D: usize>(
        &'s self,
        ctx: SourceCtx<'s, In, D>,
    ) -> impl PrimSource<D, Out = Self::Out> + 's
    where
        In: 's;
}

/// No geometry stage: the assembled primitives themselves.
struct NoGeometry;

struct AssembledPrims<'s, V, const D: usize> {
    ctx: SourceCtx<'s, V, D>,
    nprims: usize,
    mains: &'static [usize],
}

impl<V: Varyings, const D: usize> PrimSource<D> for AssembledPrims<'_, V, D> {
    type Out = V;
    type Scratch = ();
    fn kind(&self) -> PrimitiveKind {
        self.ctx.topology.primitive()
    }
    /// The instance and primitive of `range.start` by one division, then counted on
    /// ([`crate::instance_major`]): a division and a remainder per primitive were ~1% of
    /// the shadow workload.
    #[inline]
    fn each_in<F>(&self, range: std::ops::Range<usize>, _: &mut (), mut f: F)
    where
        F: FnMut([&ClipVertex<V, D>; 3], u32),
    {
        let (asm, m) = (self.ctx.asm, self.mains);
        for (inst, k) in crate::instance_major(range.start, self.nprims).take(range.len()) {
            let ids = &asm.ids[k * asm.stride..(k + 1) * asm.stride];
            let v = |j: usize| {
                &self.ctx.shaded
                    [inst * self.ctx.span + (ids[m[j.min(m.len() - 1)]] - asm.min_id) as usize]
            };
            f([v(0), v(1), v(2)], k as u32);
        }
    }
    fn counters(_: &()) -> GeometryCounters {
        GeometryCounters::default()
    }
}

impl<In: Varyings> Stage<In> for NoGeometry {
    type Out = In;
    fn expansion(&self) -> usize {
        1
    }
    fn source<'s, const D: usize>(
        &'s self,
        ctx: SourceCtx<'s, In, D>,
    ) -> impl PrimSource<D, Out = In> + 's
    where
        In: 's,
    {
        AssembledPrims {
            nprims: ctx.asm.len(),
            mains: main_vertices(ctx.topology),
            ctx,
        }
    }
}

/// A geometry program between the vertex stage and the rest.
struct WithGeometry<'g, GS>(&'g GS);

struct GeometryPrims<'s, GS: GeometryShader, const D: usize> {
    gs: &'s GS,
    ctx: SourceCtx<'s, GS::In, D>,
    nprims: usize,
}

/// Working memory of a geometry chunk.
struct GeometryScratch<I, O, const D: usize> {
    input: Vec<VertexOutput<I>>,
    emitted: Vec<VertexOutput<O>>,
    strips: Vec<u32>,
    list: Vec<u32>,
    clipped: Vec<ClipVertex<O, D>>,
    counters: GeometryCounters,
}

impl<I, O, const D: usize> Default for GeometryScratch<I, O, D> {
    fn default() -> Self {
        GeometryScratch {
            input: Vec::new(),
            emitted: Vec::new(),
            strips: Vec::new(),
            list: Vec::new(),
            clipped: Vec::new(),
            counters: GeometryCounters::default(),
        }
    }
}

impl<GS: GeometryShader, const D: usize> PrimSource<D> for GeometryPrims<'_, GS, D> {
    type Out = GS::Out;
    type Scratch = GeometryScratch<GS::In, GS::Out, D>;
    fn kind(&self) -> PrimitiveKind {
        self.gs.output().primitive()
    }
    fn each_in<F>(&self, range: std::ops::Range<usize>, s: &mut Self::Scratch, mut f: F)
    where
        F: FnMut([&ClipVertex<GS::Out, D>; 3], u32),
    {
        let asm = self.ctx.asm;
        let output = self.gs.output();
        let per = kind_vertices(output.primitive());
        let (planes, setup) = (self.ctx.planes, self.ctx.setup);
        for (inst, k) in crate::instance_major(range.start, self.nprims).take(range.len()) {
            let ids = &asm.ids[k * asm.stride..(k + 1) * asm.stride];
            s.input.clear();
            s.input.extend(ids.iter().map(|&id| {
                to_output(&self.ctx.shaded[inst * self.ctx.span + (id - asm.min_id) as usize])
            }));
            for invocation in 0..self.gs.invocations().max(1) {
                s.emitted.clear();
                s.strips.clear();
                let input = GeometryInput::new(
                    &s.input,
                    self.ctx.topology,
                    k as u32,
                    invocation,
                    self.ctx.first_instance.wrapping_add(inst as u32),
                );
                let mut out =
                    GeometryEmitter::new(&mut s.emitted, &mut s.strips, self.gs.max_vertices());
                self.gs.shade(&input, &mut out);
                out.end_primitive();
                s.counters.invocations += 1;
                s.counters.dropped += out.dropped();
                s.list.clear();
                strips_to_list(output, &s.strips, &mut s.list);
                s.clipped.clear();
                s.clipped.extend(
                    s.emitted
                        .iter()
                        .map(|&o| ClipVertex::of_output(o, planes, setup)),
                );
                s.counters.primitives += (s.list.len() / per) as u64;
                for prim in s.list.chunks_exact(per) {
                    let v = |j: usize| &s.clipped[prim[j.min(per - 1)] as usize];
                    f([v(0), v(1), v(2)], k as u32);
                }
            }
        }
    }
    fn counters(s: &Self::Scratch) -> GeometryCounters {
        s.counters
    }
}

impl<GS: GeometryShader> Stage<GS::In> for WithGeometry<'_, GS> {
    type Out = GS::Out;
    fn expansion(&self) -> usize {
        self.0
            .max_vertices()
            .max(1)
            .saturating_mul(self.0.invocations().max(1) as usize)
    }
    fn source<'s, const D: usize>(
        &'s self,
        ctx: SourceCtx<'s, GS::In, D>,
    ) -> impl PrimSource<D, Out = GS::Out> + 's
    where
        GS::In: 's,
    {
        GeometryPrims {
            gs: self.0,
            nprims: ctx.asm.len(),
            ctx,
        }
    }
}

/// The fragment stage of a draw that rasterizes nothing.
struct NoFragments<V>(std::marker::PhantomData<V>);

impl<V: Varyings> FragmentShader for NoFragments<V> {
    type Varyings = V;
    type Output = ();
    fn shade(&self, _: &crate::shader::Fragment<V>) -> Option<()> {
        None
    }
}

/// Items each taken once, by whichever thread asks next (the calling thread and the
/// workers alike), with their index: front-end chunks and back-end tiles.
struct Claims<T> {
    items: Vec<Mutex<Option<T>>>,
    next: AtomicUsize,
}

impl<T> Claims<T> {
    fn new(items: impl IntoIterator<Item = T>) -> Self {
        Claims {
            items: items.into_iter().map(|t| Mutex::new(Some(t))).collect(),
            next: AtomicUsize::new(0),
        }
    }

    /// The next item not yet taken, with its index.
    fn take(&self) -> Option<(usize, T)> {
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            if let Some(item) = lock(self.items.get(i)?).take() {
                return Some((i, item));
            }
        }
    }
}

/// A batch's tiles, taken by whichever thread is free, and the deferred clears each tile
/// writes first. Tiles are independent (each owns its slices of the targets), so who runs
/// a tile does not change a bit.
struct TileQueue<'a> {
    tiles: Claims<TileTargets<'a>>,
    clear: TileClear,
}

/// A mutex's value; a panic elsewhere while it was held leaves it usable.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// [`lock`]'s rule for a mutex given up.
fn into_inner<T>(m: Mutex<T>) -> T {
    m.into_inner().unwrap_or_else(|e| e.into_inner())
}

/// The back end on this thread: tiles taken from `tiles` until none is left, each running
/// its bins of every chunk in order. The counters of the tiles it ran.
fn raster_tiles<FS: FragmentShader, const M: u8>(
    fs: &FS,
    be: &BackEnd,
    chunks: &[Chunk<FS::Varyings>],
    tiles: &TileQueue,
    portable: bool,
) -> RasterStats {
    let wide = !portable && wide_cpu();
    let mut st = RasterStats::default();
    while let Some((t, mut tile)) = tiles.tiles.take() {
        // The deferred clears first, while the tile's slices come into cache.
        tiles.clear.apply(&mut tile);
        let job = TileJob {
            fs,
            be,
            chunks,
            t,
            wide,
        };
        run_tile::<FS, M>(&job, &mut tile, &mut st);
    }
    st
}

/// What one tile of a draw's back end reads: the program, the draw's state, the chunks, the
/// tile's index (whose bins it runs) and whether the AVX2 copies run (chosen once per draw).
struct TileJob<'a, FS: FragmentShader> {
    fs: &'a FS,
    be: &'a BackEnd,
    chunks: &'a [Chunk<FS::Varyings>],
    t: usize,
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    wide: bool,
}

/// Whether the CPU has every feature the AVX2 copies of the back end are compiled for.
fn wide_cpu() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        has!("avx2")
            && has!("fma")
            && has!("bmi1")
            && has!("bmi2")
            && has!("popcnt")
            && has!("lzcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// One tile's bins of every chunk, in order, compiled for the widest vector instructions the
/// CPU has (AVX2 and FMA where `job.wide`; the same arithmetic, so the same bits, either
/// way).
fn run_tile<FS: FragmentShader, const M: u8>(
    job: &TileJob<FS>,
    tile: &mut TileTargets,
    st: &mut RasterStats,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,popcnt,lzcnt")]
        fn wide<FS: FragmentShader, const M: u8>(
            job: &TileJob<FS>,
            tile: &mut TileTargets,
            st: &mut RasterStats,
        ) {
            tile_bins::<FS, M>(job, tile, st)
        }
        if job.wide {
            // SAFETY: `job.wide` is set only where the CPU has every feature `wide` is
            // compiled for (`wide_cpu`).
            unsafe { wide::<FS, M>(job, tile, st) };
        } else {
            use crate::raster::merge_kind::{BLEND_RGBA8, DEPTH, FAST_RGBA8, STENCIL};
            // The portable copies: the inline RGBA8 store, the inline RGBA8 blend (both with
            // depth where bound), and the general merge for everything else.
            if M & STENCIL == 0 && M & FAST_RGBA8 != 0 {
                baseline::<FS, { DEPTH | FAST_RGBA8 }>(job, tile, st);
            } else if M & STENCIL == 0 && M & BLEND_RGBA8 != 0 {
                baseline::<FS, { DEPTH | BLEND_RGBA8 }>(job, tile, st);
            } else {
                baseline::<FS, { DEPTH | STENCIL }>(job, tile, st);
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    tile_bins::<FS, M>(job, tile, st)
}

/// The back end of an x86-64 CPU without AVX2, in baseline instructions: three copies per
/// fragment shader (not one per merge kind, and not inlined into each), which give the same
/// bits as every specialisation. A full second set of specialisations for the CPUs that
/// lack AVX2 would double the back end's code, and the compile time of every program that
/// draws.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
fn baseline<FS: FragmentShader, const M: u8>(
    job: &TileJob<FS>,
    tile: &mut TileTargets,
    st: &mut RasterStats,
) {
    tile_bins::<FS, M>(job, tile, st)
}

/// How many primitives ahead of the one being rasterized a tile asks for its record.
const PREFETCH_AHEAD: usize = 4;

/// Asks the cache for every line of `*v` (a hint: no effect on results).
#[inline(always)]
fn prefetch<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = (v as *const T).cast::<i8>();
        let mut off = 0;
        while off < std::mem::size_of::<T>() {
            // SAFETY: SSE (part of the x86-64 baseline) has the instruction; a prefetch
            // never faults, and the address stays inside `*v`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(off)) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// Rasterizes the tile's bins of every chunk, in submission order.
#[inline(always)]
fn tile_bins<FS: FragmentShader, const M: u8>(
    job: &TileJob<FS>,
    tile: &mut TileTargets,
    st: &mut RasterStats,
) {
    for c in job.chunks {
        let bin = c.bin(job.t);
        for (k, &pi) in bin.iter().enumerate() {
            if let Some(&ahead) = bin.get(k + PREFETCH_AHEAD) {
                if let Some(p) = c.prims.get(ahead as usize) {
                    prefetch(p);
                }
            }
            rasterize::<FS, M>(job.fs, job.be, &c.prims[pi as usize], tile, st);
        }
    }
}

/// Set-up primitives of one front-end chunk and their tile bins (counting-sorted by tile,
/// submission order kept inside each tile).
struct Chunk<V> {
    prims: Vec<RasterPrim<V>>,
    offsets: Vec<u32>,
    entries: Vec<u32>,
}

impl<V> Chunk<V> {
    /// The chunk of `prims` with their `(tile, primitive)` pairs ([`bin`]'s, in submission
    /// order).
    fn new(prims: Vec<RasterPrim<V>>, pairs: &[(u32, u32)], ntiles: usize) -> Self {
        let mut offsets = vec![0u32; ntiles + 1];
        for &(t, _) in pairs {
            offsets[t as usize + 1] += 1;
        }
        for i in 0..ntiles {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut entries = vec![0u32; pairs.len()];
        for &(t, p) in pairs {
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
        alpha_over: p.targets.first().and_then(|t| t.blend) == Some(crate::BlendState::ALPHA),
        lower_left: p.raster.fill_rule == crate::FillRule::BottomLeft,
        fb_height: targets.grid().map(|g| g.height as i32).unwrap_or(0),
    }
}

/// Splits every bound target into per-tile slices, with the targets' pending clears (which
/// the draw takes over: its tiles write them before their primitives).
fn split_tiles<'a>(targets: &'a mut RenderTargets, grid: &TileGrid) -> TileQueue<'a> {
    let n = grid.tile_count();
    let mut clear = TileClear::default();
    let mut color_iters: Vec<_> = targets
        .colors
        .iter_mut()
        .zip(clear.colors.iter_mut())
        .map(|(c, cc)| {
            let bpp = c.format.bytes_per_pixel();
            let (data, pending) = c.tiles_for_draw();
            *cc = pending;
            data.chunks_mut(TILE_PIXELS * bpp)
        })
        .collect();
    let (mut depth_iter, mut stencil_iter) = match targets.depth.as_deref_mut() {
        Some(d) => {
            let t = d.tiles_for_draw();
            (clear.depth, clear.stencil) = (t.clear_depth, t.clear_stencil);
            (
                Some(t.depth.chunks_mut(TILE_PIXELS)),
                if t.stencil.is_empty() {
                    None
                } else {
                    Some(t.stencil.chunks_mut(TILE_PIXELS))
                },
            )
        }
        None => (None, None),
    };
    let tiles = (0..n).map(|t| {
        let (x0, y0) = tile_origin(t, grid.tiles_x);
        TileTargets {
            x0,
            y0,
            colors: color_iters.iter_mut().filter_map(|it| it.next()).collect(),
            depth: depth_iter.as_mut().and_then(|it| it.next()),
            stencil: stencil_iter.as_mut().and_then(|it| it.next()),
        }
    });
    TileQueue {
        tiles: Claims::new(tiles),
        clear,
    }
}
