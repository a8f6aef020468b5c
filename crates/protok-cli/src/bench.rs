//! The benchmark workloads of `protok bench` (the same work as the llvmpipe anchor's
//! `bench.py`: geometry, covered pixels, filtering and shading).
//!
//! Every workload uses OpenGL's conventions so that its pictures can be compared with
//! llvmpipe's: clip z in [-w, w] (window z = 0.5 z_ndc + 0.5), an RGBA8 colour target and a
//! 24-bit depth buffer, front faces counter-clockwise.
use crate::programs::{
    bench_checker, shadow_compare_sampler, to_f32, ColorTimesTexture, ColorVertex, MeshVertex,
    PassThrough, PhongFs, PhongVs, PositionVs, ShadowedPhongVs, ShadowedVaryings,
};
use protok::glam::{DMat4, DVec3, Mat4, Vec2, Vec3, Vec4};
use protok::{
    BlendState, ClipDepth, ColorFormat, ColorTarget, CullMode, DepthFormat, DepthOnly,
    DepthStencilState, DepthStencilTarget, Device, Draw, FillRule, Fragment, FragmentShader,
    Indices, Pipeline, RenderTargets, Sampler, Texture, Varyings, VertexIds, VertexOutput,
    VertexShader,
};
use std::marker::PhantomData;
use std::time::Instant;

/// Width of every workload's target.
pub const WIDTH: u32 = 1920;
/// Height of every workload's target.
pub const HEIGHT: u32 = 1080;

/// Names of the workloads, in the order they run.
pub const WORKLOADS: &[&str] = &[
    "fill",
    "tris",
    "phong_tex",
    "phong_tex_wgsl",
    "phong_tex_wgsl_interp",
    "shadow",
    "blend",
    "tex_bilinear",
    "tex_trilinear",
    "shadow_point",
    "gs_particles",
];

/// The workloads that llvmpipe's anchor (`bench.py`) also runs.
pub const PEER_WORKLOADS: &[&str] = &["fill", "tris", "phong_tex", "shadow", "blend"];

/// The result of one workload.
#[derive(Clone, Debug)]
pub struct BenchResult {
    /// Workload name.
    pub name: String,
    /// Triangles per frame.
    pub triangles: u64,
    /// Per-frame times in ms.
    pub frame_ms: Vec<f64>,
    /// Per-pass times of the frames (shadow, shadow_point: [shadow map, camera pass];
    /// gs_particles: [stream-output update, geometry-stage draw]).
    pub pass_ms: Vec<Vec<f64>>,
    /// Worker threads.
    pub threads: usize,
    /// Whether the draws overlapped their stages (the calling thread set up the next batch
    /// while the workers rasterized: see `Device::with_overlap`).
    pub overlap: bool,
    /// Fragments per frame for Mpix/s (fill, blend).
    pub fragments: Option<u64>,
    /// Texture samples per frame for Msamples/s (texture workloads).
    pub samples: Option<u64>,
    /// The last frame.
    pub image: ColorTarget,
}

/// The median of `v` (the mean of the middle two for an even count).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

impl BenchResult {
    /// Median frame time.
    pub fn median_ms(&self) -> f64 {
        median(&self.frame_ms)
    }

    /// The JSON line of the schema in WORKLOADS.md.
    pub fn json(&self) -> String {
        let med = self.median_ms();
        let min = self.frame_ms.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = self.frame_ms.iter().cloned().fold(0.0, f64::max);
        let mut o = serde_json::json!({
            "name": self.name,
            "renderer": "protok",
            "width": WIDTH,
            "height": HEIGHT,
            "triangles": self.triangles,
            "frames": self.frame_ms.len(),
            "median_ms": round3(med),
            "min_ms": round3(min),
            "max_ms": round3(max),
            "threads": self.threads,
            "overlap": self.overlap,
        });
        if let Some(f) = self.fragments {
            o["mpix_per_s"] = serde_json::json!(round3(f as f64 / med / 1000.0));
        }
        if let Some(n) = self.samples {
            o["msamples_per_s"] = serde_json::json!(round3(n as f64 / med / 1000.0));
        }
        if self.name == "tris" {
            o["mtri_per_s"] = serde_json::json!(round3(self.triangles as f64 / med / 1000.0));
        }
        if !self.pass_ms.is_empty() {
            let passes = self.pass_ms[0].len();
            let meds: Vec<f64> = (0..passes)
                .map(|p| {
                    round3(median(
                        &self.pass_ms.iter().map(|f| f[p]).collect::<Vec<_>>(),
                    ))
                })
                .collect();
            o["pass_median_ms"] = serde_json::json!(meds);
        }
        o.to_string()
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Options of a run.
#[derive(Clone, Copy, Debug)]
pub struct BenchOptions {
    /// Timed frames.
    pub frames: usize,
    /// Untimed frames first.
    pub warmup: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            frames: 10,
            warmup: 3,
        }
    }
}

/// A flat colour from a `#[flat]` varying.
#[derive(Clone, Copy, Debug, Default, Varyings)]
struct FlatColor {
    #[flat]
    color: Vec4,
}

struct FlatVs;
impl VertexShader for FlatVs {
    type Vertex = ColorVertex;
    type Varyings = FlatColor;
    #[inline(always)]
    fn shade(&self, v: &ColorVertex, _: VertexIds) -> VertexOutput<FlatColor> {
        VertexOutput::new(v.pos, FlatColor { color: v.color })
    }
}
struct FlatFs;
impl FragmentShader for FlatFs {
    type Varyings = FlatColor;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, f: &Fragment<FlatColor>) -> Option<Vec4> {
        Some(f.varyings().color)
    }
}

struct ConstVs;
impl VertexShader for ConstVs {
    type Vertex = ColorVertex;
    type Varyings = ();
    #[inline(always)]
    fn shade(&self, v: &ColorVertex, _: VertexIds) -> VertexOutput<()> {
        VertexOutput::new(v.pos, ())
    }
}
struct ConstFs(Vec4);
impl FragmentShader for ConstFs {
    type Varyings = ();
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, _: &Fragment<()>) -> Option<Vec4> {
        Some(self.0)
    }
}

/// Full-screen quads at the given NDC depths (and colours): vertices (-1,-1), (1,-1),
/// (-1,1), (1,1), triangles (0,1,2), (2,1,3).
fn quad_layers(zs: &[f32], colors: &[Vec4]) -> (Vec<ColorVertex>, Vec<u32>) {
    let xy = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
    let mut v = Vec::new();
    let mut idx = Vec::new();
    for (k, &z) in zs.iter().enumerate() {
        for &(x, y) in &xy {
            v.push(ColorVertex {
                pos: Vec4::new(x, y, z, 1.0),
                color: colors.get(k).copied().unwrap_or(Vec4::ONE),
                uv: Vec2::ZERO,
            });
        }
        let b = 4 * k as u32;
        idx.extend_from_slice(&[b, b + 1, b + 2, b + 2, b + 1, b + 3]);
    }
    (v, idx)
}

/// The tris grid: n cells per side, colours (i/n, j/n, ((7i + 13j) mod 17)/16, 1).
pub fn grid(n: u32) -> (Vec<ColorVertex>, Vec<u32>) {
    let mut v = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        for i in 0..=n {
            let (fi, fj, fnn) = (i as f64, j as f64, n as f64);
            v.push(ColorVertex {
                pos: Vec4::new(
                    (-1.0 + 2.0 * fi / fnn) as f32,
                    (-1.0 + 2.0 * fj / fnn) as f32,
                    0.0,
                    1.0,
                ),
                color: Vec4::new(
                    (fi / fnn) as f32,
                    (fj / fnn) as f32,
                    (((7 * i + 13 * j) % 17) as f64 / 16.0) as f32,
                    1.0,
                ),
                uv: Vec2::ZERO,
            });
        }
    }
    let mut idx = Vec::with_capacity((n * n * 6) as usize);
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            idx.extend_from_slice(&[a, b, c, c, b, d]);
        }
    }
    (v, idx)
}

/// The unit UV sphere of the workloads (stacks x slices cells, seam duplicated).
pub fn sphere(stacks: u32, slices: u32) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut v = Vec::new();
    for s in 0..=stacks {
        for t in 0..=slices {
            let th = std::f64::consts::PI * s as f64 / stacks as f64;
            let ph = 2.0 * std::f64::consts::PI * t as f64 / slices as f64;
            let p = DVec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()).as_vec3();
            v.push(MeshVertex {
                pos: p,
                normal: p,
                uv: Vec2::new(
                    (2.0 * t as f64 / slices as f64) as f32,
                    (s as f64 / stacks as f64) as f32,
                ),
            });
        }
    }
    let mut idx = Vec::new();
    for s in 0..stacks {
        for t in 0..slices {
            let a = s * (slices + 1) + t;
            let (b, c) = (a + slices + 1, a + 1);
            idx.extend_from_slice(&[a, b, c, c, b, b + 1]);
        }
    }
    (v, idx)
}

fn ground_plane() -> (Vec<MeshVertex>, Vec<u32>) {
    let n = Vec3::Y;
    let v = [
        (Vec3::new(-4.0, -1.5, 4.0), Vec2::new(0.0, 0.0)),
        (Vec3::new(4.0, -1.5, 4.0), Vec2::new(4.0, 0.0)),
        (Vec3::new(-4.0, -1.5, -4.0), Vec2::new(0.0, 4.0)),
        (Vec3::new(4.0, -1.5, -4.0), Vec2::new(4.0, 4.0)),
    ]
    .map(|(pos, uv)| MeshVertex { pos, normal: n, uv })
    .to_vec();
    (v, vec![0, 1, 2, 2, 1, 3])
}

/// The direction toward the light of the phong_tex and shadow workloads (normalised).
fn light_dir() -> Vec3 {
    Vec3::new(1.0, 2.0, 1.0).normalize()
}

/// The phong_tex workload's sphere, texture, eye, vertex program and pipeline.
fn phong_tex_setup() -> (Vec<MeshVertex>, Vec<u32>, Texture, DVec3, PhongVs, Pipeline) {
    let (v, idx) = sphere(256, 512);
    let eye = DVec3::new(0.0, 0.0, 2.0);
    let vs = PhongVs {
        mvp: to_f32(camera(eye, DVec3::ZERO)),
    };
    let mut p = gl_pipeline();
    p.depth_stencil = DepthStencilState::LESS_WRITE;
    p.raster.cull = CullMode::Back;
    (v, idx, bench_checker(), eye, vs, p)
}

fn gl_pipeline() -> Pipeline {
    let mut p = Pipeline::default();
    p.raster.clip_depth = ClipDepth::NegativeOneToOne;
    p.raster.fill_rule = FillRule::BottomLeft;
    p
}

fn targets() -> (ColorTarget, DepthStencilTarget) {
    (
        ColorTarget::new(WIDTH, HEIGHT, ColorFormat::Rgba8Unorm).expect("valid size"),
        DepthStencilTarget::new(WIDTH, HEIGHT, DepthFormat::D24UnormS8Uint).expect("valid size"),
    )
}

/// Times `frame` (which returns its per-pass times) over warm-up and timed frames.
fn time_frames(
    opts: &BenchOptions,
    mut frame: impl FnMut() -> Vec<f64>,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    for _ in 0..opts.warmup {
        frame();
    }
    let mut total = Vec::new();
    let mut passes = Vec::new();
    for _ in 0..opts.frames {
        let t = Instant::now();
        let p = frame();
        total.push(t.elapsed().as_secs_f64() * 1000.0);
        passes.push(p);
    }
    (total, passes)
}

/// Times a one-draw workload: every frame clears the targets and draws once.
#[allow(clippy::too_many_arguments)]
fn one_draw<VS, FS>(
    device: &Device,
    opts: &BenchOptions,
    color: &mut ColorTarget,
    depth: Option<&mut DepthStencilTarget>,
    pipeline: &Pipeline,
    vs: &VS,
    fs: &FS,
    draw: &Draw<VS::Vertex>,
) -> Result<Vec<f64>, protok::Error>
where
    VS: VertexShader,
    FS: FragmentShader<Varyings = VS::Varyings>,
{
    let mut failure = None;
    let mut depth = depth;
    let (times, _) = time_frames(opts, || {
        let t0 = Instant::now();
        color.clear(Vec4::new(0.0, 0.0, 0.0, 1.0));
        let mut targets = RenderTargets::new().color(color);
        if let Some(d) = depth.as_deref_mut() {
            d.clear_depth(1.0);
            targets = targets.depth(d);
        }
        if let Err(e) = device.draw(&mut targets, pipeline, vs, fs, draw) {
            failure.get_or_insert(e);
        }
        vec![ms_since(t0)]
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(times),
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

/// `perspective(45°, 16:9, 0.1, 100) @ look_at(eye, target)` in float64 (gluPerspective,
/// gluLookAt).
pub fn camera(eye: DVec3, target: DVec3) -> DMat4 {
    DMat4::perspective_rh_gl(45f64.to_radians(), WIDTH as f64 / HEIGHT as f64, 0.1, 100.0)
        * DMat4::look_at_rh(eye, target, DVec3::Y)
}

/// `ortho(-6, 6, -6, 6, 1, 20) @ look_at((4, 8, 4), 0)`: the shadow workload's light.
pub fn light_view_projection() -> DMat4 {
    DMat4::orthographic_rh_gl(-6.0, 6.0, -6.0, 6.0, 1.0, 20.0)
        * DMat4::look_at_rh(DVec3::new(4.0, 8.0, 4.0), DVec3::ZERO, DVec3::Y)
}

/// NDC to shadow-map coordinates: x, z to [0, 1]; y to [0, 1] downward, because protok's row
/// 0 (texture v = 0) is the top of the rendered image.
pub fn ndc_to_shadow_uv() -> DMat4 {
    DMat4::from_cols_array_2d(&[
        [0.5, 0.0, 0.0, 0.0],
        [0.0, -0.5, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [0.5, 0.5, 0.5, 1.0],
    ])
}

/// Runs one workload by name.
pub fn run(name: &str, device: &Device, opts: &BenchOptions) -> Result<BenchResult, String> {
    let threads = device.threads();
    let (mut color, mut depth) = targets();
    let clear = |c: &mut ColorTarget, d: &mut DepthStencilTarget| {
        c.clear(Vec4::new(0.0, 0.0, 0.0, 1.0));
        d.clear_depth(1.0);
    };
    let err = |e: protok::Error| format!("{name}: {e}");
    let mut failure: Option<String> = None;
    let mut samples = None;
    let (frame_ms, pass_ms, triangles, fragments) = match name {
        "fill" => {
            let zs: Vec<f32> = (0..8).map(|k| 0.9 - 0.1 * k as f32).collect();
            let (v, idx) = quad_layers(&zs, &[]);
            let mut p = gl_pipeline();
            p.depth_stencil = DepthStencilState::LESS_WRITE;
            let fs = ConstFs(Vec4::new(1.0, 0.5, 0.25, 1.0));
            let draw = Draw::new(&v).indexed(Indices::U32(&idx));
            let t = one_draw(
                device,
                opts,
                &mut color,
                Some(&mut depth),
                &p,
                &ConstVs,
                &fs,
                &draw,
            )
            .map_err(err)?;
            (t, Vec::new(), 16, Some(16_588_800))
        }
        "tris" => {
            let (v, idx) = grid(708);
            let mut p = gl_pipeline();
            p.depth_stencil = DepthStencilState::LESS_WRITE;
            let draw = Draw::new(&v).indexed(Indices::U32(&idx));
            let t = one_draw(
                device,
                opts,
                &mut color,
                Some(&mut depth),
                &p,
                &PassThrough,
                &ColorTimesTexture { texture: None },
                &draw,
            )
            .map_err(err)?;
            (t, Vec::new(), (idx.len() / 3) as u64, None)
        }
        "phong_tex_wgsl" | "phong_tex_wgsl_interp" => {
            // phong_tex with its fragment program in WGSL: compiled by the JIT, or run by
            // the interpreter (`_interp`).
            let engine = if name.ends_with("_interp") {
                protok_shader::Engine::Interpreter
            } else {
                protok_shader::Engine::Jit
            };
            let (v, idx, tex, eye, vs, p) = phong_tex_setup();
            let serr = |e: protok_shader::Error| format!("{name}: {e}");
            let module = protok_shader::ShaderModule::parse(
                "phong_tex.wgsl",
                crate::programs::PHONG_TEX_WGSL,
                protok_shader::Language::Wgsl,
            )
            .map_err(serr)?;
            let program = module.program_with("fs", engine).map_err(serr)?;
            if let Some(why) = program.jit_fallback() {
                return Err(format!("{name}: the JIT cannot compile the program: {why}"));
            }
            let mut b = protok_shader::Bindings::new(&program);
            b.set_floats("eye", &eye.as_vec3().to_array())
                .map_err(serr)?;
            b.set_floats("light_dir", &light_dir().to_array())
                .map_err(serr)?;
            b.bind_texture("albedo", protok_shader::TextureRef::Texture(&tex))
                .map_err(serr)?;
            b.bind_sampler("albedo_sampler", Sampler::TRILINEAR)
                .map_err(serr)?;
            let fs =
                protok_shader::ProgramFs::<crate::programs::PhongVaryings>::new(b).map_err(serr)?;
            let draw = Draw::new(&v).indexed(Indices::U32(&idx));
            let t = one_draw(
                device,
                opts,
                &mut color,
                Some(&mut depth),
                &p,
                &vs,
                &fs,
                &draw,
            )
            .map_err(err)?;
            (t, Vec::new(), (idx.len() / 3) as u64, None)
        }
        "phong_tex" => {
            let (v, idx, tex, eye, vs, p) = phong_tex_setup();
            let fs: PhongFs<'_, Texture> = PhongFs {
                albedo: &tex,
                sampler: Sampler::TRILINEAR,
                eye: eye.as_vec3(),
                light_dir: light_dir(),
                shadow: None,
                varyings: PhantomData,
            };
            let draw = Draw::new(&v).indexed(Indices::U32(&idx));
            let t = one_draw(
                device,
                opts,
                &mut color,
                Some(&mut depth),
                &p,
                &vs,
                &fs,
                &draw,
            )
            .map_err(err)?;
            (t, Vec::new(), (idx.len() / 3) as u64, None)
        }
        "shadow" => {
            let (sv, sidx) = sphere(256, 512);
            let (pv, pidx) = ground_plane();
            let tex = bench_checker();
            let mut shadow_map =
                DepthStencilTarget::new(2048, 2048, DepthFormat::D24UnormS8Uint).map_err(err)?;
            let light_vp = light_view_projection();
            let eye = DVec3::new(0.0, 2.0, 6.0);
            // The depth pass outputs only positions (its fragment program reads nothing).
            let depth_vs = PositionVs {
                mvp: to_f32(light_vp),
            };
            let cam_vs = ShadowedPhongVs {
                mvp: to_f32(camera(eye, DVec3::new(0.0, -0.5, 0.0))),
                light: to_f32(ndc_to_shadow_uv() * light_vp),
            };
            let mut p1 = gl_pipeline();
            p1.depth_stencil = DepthStencilState::LESS_WRITE;
            p1.raster.cull = CullMode::Back;
            let p2 = p1;
            let compare = shadow_compare_sampler();
            let depth_fs = DepthOnly::default();
            let (t, ps) = time_frames(opts, || {
                let t0 = Instant::now();
                shadow_map.clear_depth(1.0);
                for (v, idx) in [(&sv, &sidx), (&pv, &pidx)] {
                    let r = device.draw(
                        &mut RenderTargets::new().depth(&mut shadow_map),
                        &p1,
                        &depth_vs,
                        &depth_fs,
                        &Draw::new(v).indexed(Indices::U32(idx)),
                    );
                    if let Err(e) = r {
                        failure.get_or_insert(err(e));
                    }
                }
                let pass1 = ms_since(t0);
                let t1 = Instant::now();
                clear(&mut color, &mut depth);
                let fs = PhongFs {
                    albedo: &tex,
                    sampler: Sampler::TRILINEAR,
                    eye: eye.as_vec3(),
                    light_dir: light_dir(),
                    shadow: Some((&shadow_map, compare, 0.002)),
                    varyings: PhantomData::<fn() -> ShadowedVaryings>,
                };
                for (v, idx) in [(&sv, &sidx), (&pv, &pidx)] {
                    let r = device.draw(
                        &mut RenderTargets::new().color(&mut color).depth(&mut depth),
                        &p2,
                        &cam_vs,
                        &fs,
                        &Draw::new(v).indexed(Indices::U32(idx)),
                    );
                    if let Err(e) = r {
                        failure.get_or_insert(err(e));
                    }
                }
                vec![pass1, ms_since(t1)]
            });
            (t, ps, 2 * (262_144 + 2), None)
        }
        "blend" => {
            let colors: Vec<Vec4> = (0..8)
                .map(|k| {
                    let f = (k + 1) as f32 / 8.0;
                    Vec4::new(f, 0.5, 1.0 - f, 0.25)
                })
                .collect();
            let (v, idx) = quad_layers(&[0.0; 8], &colors);
            let mut p = gl_pipeline();
            p.targets[0].blend = Some(BlendState::ALPHA);
            let draw = Draw::new(&v).indexed(Indices::U32(&idx));
            let t = one_draw(
                device,
                opts,
                &mut color,
                Some(&mut depth),
                &p,
                &FlatVs,
                &FlatFs,
                &draw,
            )
            .map_err(err)?;
            (t, Vec::new(), 16, Some(16_588_800))
        }
        "tex_bilinear" | "tex_trilinear" => {
            // A full-screen quad sampling the 1024² checker at 1.6 texels per pixel along x
            // (minified: trilinear blends levels 0 and 1).
            let tex = bench_checker();
            let (u1, v1) = (3.0, 3.0 * HEIGHT as f32 / WIDTH as f32);
            let quad: Vec<ColorVertex> = [
                (-1.0, -1.0, 0.0, v1),
                (1.0, -1.0, u1, v1),
                (-1.0, 1.0, 0.0, 0.0),
                (1.0, 1.0, u1, 0.0),
            ]
            .iter()
            .map(|&(x, y, u, v)| ColorVertex {
                pos: Vec4::new(x, y, 0.0, 1.0),
                color: Vec4::ONE,
                uv: Vec2::new(u, v),
            })
            .collect();
            let idx = [0u32, 1, 2, 2, 1, 3];
            let sampler = if name == "tex_bilinear" {
                Sampler::BILINEAR
            } else {
                Sampler::TRILINEAR
            };
            // Vertex colour 1: `colour * texture` is the texture.
            let fs = ColorTimesTexture {
                texture: Some((&tex, sampler)),
            };
            let p = gl_pipeline();
            let draw = Draw::new(&quad).indexed(Indices::U32(&idx));
            let t = one_draw(device, opts, &mut color, None, &p, &PassThrough, &fs, &draw)
                .map_err(err)?;
            samples = Some(WIDTH as u64 * HEIGHT as u64);
            (t, Vec::new(), 2, None)
        }
        "shadow_point" => {
            // The point_shadow scene through the shadows effect: six cube faces of 1024²
            // into the atlas, then the camera pass comparing against them.
            let scene = protok_scene::builtin::scene("point_shadow").map_err(|e| e.to_string())?;
            let registry = protok_fx::Registry::with_builtin();
            let mut fx = protok_fx::EffectRunner::new(
                protok_fx::builtin_effect("shadows").map_err(|e| e.to_string())?,
                Some("pcf"),
                &protok_fx::Capabilities::protok(),
            )
            .map_err(|e| e.to_string())?;
            let camera = scene.default_camera();
            let settings = protok_scene::render::FrameSettings {
                width: WIDTH,
                height: HEIGHT,
                ssaa: 1,
            };
            let (t, passes) = time_frames(opts, || {
                match fx.render(device, &registry, &scene, &camera, &settings) {
                    Ok(f) => {
                        color = f.image;
                        f.passes.iter().map(|p| p.seconds * 1000.0).collect()
                    }
                    Err(e) => {
                        failure.get_or_insert(format!("{name}: {e}"));
                        Vec::new()
                    }
                }
            });
            let tris: u64 = scene
                .instances
                .iter()
                .map(|i| i.mesh.indices.len() as u64 / 3)
                .sum();
            (t, passes, tris * 7, None)
        }
        "gs_particles" => {
            // 1,000,000 particles: per frame one stream-output update pass (no rasterizer),
            // then one draw that expands every live particle into a quad in the geometry
            // stage (additive, depth-tested). Warmed up for 3 s so the fountain is full.
            use protok_fx::geometry::particles::{Fountain, ParticleSystem};
            let mut ps =
                ParticleSystem::new(1_000_000, Fountain::default()).map_err(|e| e.to_string())?;
            for _ in 0..180 {
                ps.update(device).map_err(|e| e.to_string())?;
            }
            let eye = Vec3::new(0.0, 2.2, 6.5);
            let target = Vec3::new(0.0, 1.2, 0.0);
            let view = Mat4::look_at_rh(eye, target, Vec3::Y);
            let projection = Mat4::perspective_rh(0.8, WIDTH as f32 / HEIGHT as f32, 0.05, 100.0);
            let mut quads = 0;
            let (t, passes) = time_frames(opts, || {
                let t0 = Instant::now();
                if let Err(e) = ps.update(device) {
                    failure.get_or_insert(format!("{name}: {e}"));
                }
                let update = ms_since(t0);
                let t1 = Instant::now();
                clear(&mut color, &mut depth);
                let targets = &mut RenderTargets::new().color(&mut color).depth(&mut depth);
                match ps.draw(device, targets, view, projection, 0.012) {
                    Ok(s) => quads = s.geometry_primitives,
                    Err(e) => {
                        failure.get_or_insert(format!("{name}: {e}"));
                    }
                }
                vec![update, ms_since(t1)]
            });
            (t, passes, quads, None)
        }
        other => {
            return Err(format!(
                "unknown workload '{other}'; the workloads are {}",
                WORKLOADS.join(", ")
            ))
        }
    };
    if let Some(f) = failure {
        return Err(f);
    }
    Ok(BenchResult {
        name: name.to_string(),
        triangles,
        frame_ms,
        pass_ms: if matches!(name, "shadow" | "shadow_point" | "gs_particles") {
            pass_ms
        } else {
            Vec::new()
        },
        threads,
        overlap: device.overlap(),
        fragments,
        samples,
        image: color,
    })
}
