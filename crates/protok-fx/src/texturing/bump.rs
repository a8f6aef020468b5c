//! Bump mapping from a height map, normal mapping in tangent space, and vertex-stage
//! displacement beside normal mapping.
//!
//! All three change the normal the lighting sees by a height field `h(u, v)` laid over the
//! surface, `S = P + h N`; only displacement also moves the surface.
//!
//! - **Bump mapping** ([`BumpFs`]) derives the perturbed normal from the height texture in
//!   the fragment stage, by one of two [`BumpMethod`]s: [`BumpMethod::TextureSpace`] takes
//!   central differences of `h` one texel apart in u and v (the tangent-space gradient) and
//!   tilts the normal through the per-vertex tangent frame; [`BumpMethod::ScreenSpace`]
//!   needs no tangents at all: it takes the screen derivatives `dP/dx`, `dP/dy`, `dh/dx`,
//!   `dh/dy` from the 2x2 quad and builds the surface gradient (Mikkelsen 2010, "Bump
//!   Mapping Unparametrized Surfaces on the GPU"), see [`surface_gradient_normal`].
//! - **Normal mapping** ([`NormalMapFs`]) stores the tangent-space normal per texel
//!   instead: the map is generated from a height map
//!   ([`normal_map_from_height`](protok_scene::textures::normal_map_from_height)), each
//!   texel `normalize(-s dh/dx, -s dh/dy, 1) * 0.5 + 0.5`, which is why normal maps are
//!   blue: a flat texel is `(0.5, 0.5, 1)`. The tangent frame that turns it into world space
//!   comes from per-vertex MikkTSpace tangents ([`TangentFrame::Vertex`], through
//!   [`Mesh::compute_tangents_mikktspace`](protok_scene::mesh::Mesh::compute_tangents_mikktspace))
//!   or from the fragment stage's derivatives of the world position and u,v (the cotangent
//!   frame, [`TangentFrame::Derivatives`], see [`derivative_frame`]).
//! - **Displacement** moves the vertices themselves, in the vertex stage, by the height
//!   texture sampled with an explicit level of detail
//!   ([`DisplaceVs`](crate::geometry::displacement::DisplaceVs)): the silhouette and the
//!   occlusion change too, which normal mapping cannot do ([`displacement_demo`]).
//!
//! The tangent-space convention is the project's: `T` along increasing `u`, `B = w N x T`
//! along increasing `v` (rows down the image), `w` the handedness in the tangent's fourth
//! component; the normal map's red channel is along `T`, green along `B`.
//!
//! ```
//! use protok::Device;
//! let device = Device::new(1).unwrap();
//! let frame = protok_fx::texturing::bump::normal_map_demo(&device, 64, 32).unwrap();
//! assert_eq!(frame.passes.len(), 2);
//! assert!(frame.pictures.iter().any(|p| p.name == "normal_map"));
//! ```
use super::{
    column_viewport, facing_normal, frame_targets, object_vs, texture_from_fn, view_projection,
    MeshBuffers, Picture, Sun, TechniqueFrame,
};
use crate::geometry::displacement::{grid, height_texture, DisplaceVs, HeightField};
use crate::geometry::Surface;
use crate::Result;
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_scene::mesh::Mesh;
use protok_scene::render::StdVaryings;
use protok_scene::{procedural, textures};

/// A height texture (red channel) over a surface's u,v set 0.
#[derive(Clone, Copy)]
pub struct HeightMap<'a> {
    /// The heights, in [0, 1] (red channel).
    pub texture: &'a Texture,
    /// How it is sampled (implicit LOD in the fragment stage).
    pub sampler: Sampler,
    /// Texture coordinates are `uv0 * tiling`.
    pub tiling: Vec2,
    /// World units per unit of height.
    pub scale: f32,
}

impl HeightMap<'_> {
    /// The height at a fragment, in world units.
    #[inline]
    pub fn height(&self, f: &Fragment<StdVaryings>) -> f32 {
        let t = self.tiling;
        f.texture(&self.sampler, self.texture, move |v| v.uv0 * t).x * self.scale
    }

    /// The gradient `(dh/du, dh/dv)` at a fragment, in world units per unit of the mesh's
    /// u,v: central differences of samples one texel either side in u and in v.
    #[inline]
    pub fn gradient_uv(&self, f: &Fragment<StdVaryings>) -> Vec2 {
        let t = self.tiling;
        let (eu, ev) = (
            1.0 / self.texture.width().max(1) as f32,
            1.0 / self.texture.height().max(1) as f32,
        );
        let at = |o: Vec2| {
            f.texture(&self.sampler, self.texture, move |v| v.uv0 * t + o)
                .x
        };
        let du = (at(Vec2::new(eu, 0.0)) - at(Vec2::new(-eu, 0.0))) / (2.0 * eu);
        let dv = (at(Vec2::new(0.0, ev)) - at(Vec2::new(0.0, -ev))) / (2.0 * ev);
        Vec2::new(du * t.x, dv * t.y) * self.scale
    }
}

/// The unit tangent (xyz) and handedness (w) of an interpolated vertex tangent, made
/// orthogonal to the unit normal `n` (Gram-Schmidt); `None` when it is parallel to `n`.
#[inline]
pub fn vertex_frame(n: Vec3, tangent: Vec4) -> Option<Vec4> {
    let t = tangent.truncate();
    let t = (t - n * n.dot(t)).try_normalize()?;
    Some(t.extend(if tangent.w < 0.0 { -1.0 } else { 1.0 }))
}

/// The tangent frame from screen derivatives (the cotangent frame): with `dP/dx`, `dP/dy`
/// of the world position and `duv/dx`, `duv/dy` of the texture coordinates across the quad,
/// `dP/du = (dP/dx dv/dy - dP/dy dv/dx) / det` and `dP/dv = (dP/dy du/dx - dP/dx du/dy) / det`
/// with `det = du/dx dv/dy - dv/dx du/dy`. Returns the unit tangent along `dP/du` made
/// orthogonal to the unit normal `n`, and in w the handedness that makes `w N x T` point
/// along `dP/dv`; `None` where the u,v derivatives are degenerate.
#[inline]
pub fn derivative_frame(n: Vec3, dpdx: Vec3, dpdy: Vec3, duvdx: Vec2, duvdy: Vec2) -> Option<Vec4> {
    let det = duvdx.x * duvdy.y - duvdx.y * duvdy.x;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    // Only directions matter: multiply by sign(det) instead of dividing by det.
    let s = det.signum();
    let pu = (dpdx * duvdy.y - dpdy * duvdx.y) * s;
    let pv = (dpdy * duvdx.x - dpdx * duvdy.x) * s;
    let t = (pu - n * n.dot(pu)).try_normalize()?;
    let w = if n.cross(t).dot(pv) < 0.0 { -1.0 } else { 1.0 };
    Some(t.extend(w))
}

/// The normal of the surface displaced by a height field, from screen derivatives only
/// (Mikkelsen's surface gradient): with `R1 = dP/dy x N`, `R2 = N x dP/dx` and
/// `det = dP/dx . R1`, the surface gradient is `sign(det) (dh/dx R1 + dh/dy R2)` and the
/// normal `normalize(|det| N - gradient)`. `n` is the unit normal, `dh` in world units.
/// Returns `n` where the position derivatives are degenerate.
#[inline]
pub fn surface_gradient_normal(n: Vec3, dpdx: Vec3, dpdy: Vec3, dhdx: f32, dhdy: f32) -> Vec3 {
    let r1 = dpdy.cross(n);
    let r2 = n.cross(dpdx);
    let det = dpdx.dot(r1);
    let gradient = det.signum() * (r1 * dhdx + r2 * dhdy);
    (n * det.abs() - gradient).normalize_or(n)
}

/// Which tangent frame turns a tangent-space normal into world space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TangentFrame {
    /// The interpolated per-vertex tangent (e.g. MikkTSpace), re-orthogonalised.
    Vertex,
    /// The frame from the fragment stage's derivatives of position and u,v
    /// ([`derivative_frame`]); needs no tangents in the mesh.
    Derivatives,
}

/// The world tangent and handedness of a fragment by `frame`, for the unit normal `n`
/// (`None` where the frame is degenerate). The derivative frame uses the coordinates
/// `uv0 * tiling`.
#[inline]
pub fn fragment_tangent(
    f: &Fragment<StdVaryings>,
    n: Vec3,
    frame: TangentFrame,
    tiling: Vec2,
) -> Option<Vec4> {
    match frame {
        TangentFrame::Vertex => vertex_frame(n, f.varyings().tangent),
        TangentFrame::Derivatives => {
            let (dx, dy) = (f.ddx(), f.ddy());
            derivative_frame(n, dx.world, dy.world, dx.uv0 * tiling, dy.uv0 * tiling)
        }
    }
}

/// A tangent-space normal `s` (x along `T`, y along `B`, z along `N`) in world space.
#[inline]
fn to_world(n: Vec3, tangent: Vec4, s: Vec3) -> Vec3 {
    let t = tangent.truncate();
    let b = n.cross(t) * tangent.w;
    (t * s.x + b * s.y + n * s.z).normalize_or(n)
}

/// A surface's diffuse colour: a texture on `uv0 * tiling` or a constant.
#[derive(Clone, Copy)]
pub enum Albedo<'a> {
    /// One colour (linear).
    Constant(Vec3),
    /// A colour texture and its sampler.
    Texture(&'a Texture, Sampler),
}

impl Albedo<'_> {
    #[inline]
    fn at(&self, f: &Fragment<StdVaryings>, tiling: Vec2) -> Vec3 {
        match self {
            Albedo::Constant(c) => *c,
            Albedo::Texture(t, s) => f.texture(s, *t, move |v| v.uv0 * tiling).truncate(),
        }
    }
}

/// How [`BumpFs`] derives the normal from the height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BumpMethod {
    /// Central differences of the height one texel apart in u and v
    /// ([`HeightMap::gradient_uv`]), divided by the world length of one unit of the mesh's
    /// u and of v (`uv_extent`: constant on a plane, a typical value on a curved mesh), give
    /// the slopes `(h_T, h_B)`; the tangent-space normal `normalize(-h_T, -h_B, 1)` is turned
    /// into world space by the per-vertex tangent frame.
    TextureSpace {
        /// World length of one unit of u and of v on the surface.
        uv_extent: Vec2,
    },
    /// The surface gradient from the screen derivatives of the world position and of the
    /// height across the quad ([`surface_gradient_normal`]): no tangents, no extents.
    ScreenSpace,
}

/// Fragment program: bump mapping from a height map, lit by the sun (Blinn-Phong).
pub struct BumpFs<'a> {
    /// The height field.
    pub height: HeightMap<'a>,
    /// How the normal is derived.
    pub method: BumpMethod,
    /// The diffuse colour (on the height map's tiling).
    pub albedo: Albedo<'a>,
    /// The light.
    pub sun: Sun,
    /// Specular intensity and Blinn-Phong exponent.
    pub specular: (f32, f32),
}

impl BumpFs<'_> {
    /// The perturbed world normal at a fragment.
    #[inline]
    pub fn normal(&self, f: &Fragment<StdVaryings>) -> Vec3 {
        let n = facing_normal(f);
        match self.method {
            BumpMethod::TextureSpace { uv_extent } => {
                let Some(t) = vertex_frame(n, f.varyings().tangent) else {
                    return n;
                };
                let g = self.height.gradient_uv(f) / uv_extent.max(Vec2::splat(1e-6));
                to_world(n, t, Vec3::new(-g.x, -g.y, 1.0))
            }
            BumpMethod::ScreenSpace => {
                let (dx, dy) = (f.ddx(), f.ddy());
                let height = self.height;
                let (hx, hy) = f.derivatives_of(move |g| height.height(g));
                surface_gradient_normal(n, dx.world, dy.world, hx, hy)
            }
        }
    }
}

impl FragmentShader for BumpFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let n = self.normal(f);
        let kd = self.albedo.at(f, self.height.tiling);
        let (ks, gloss) = self.specular;
        Some(
            self.sun
                .shade(f.varyings().world, n, kd, Vec3::splat(ks), gloss)
                .extend(1.0),
        )
    }
}

/// Fragment program: tangent-space normal mapping, lit by the sun (Blinn-Phong).
pub struct NormalMapFs<'a> {
    /// The normal map (`n * 0.5 + 0.5`, red along `T`, green along `B`).
    pub normal_map: &'a Texture,
    /// How it is sampled.
    pub sampler: Sampler,
    /// Texture coordinates are `uv0 * tiling` (normal map and albedo).
    pub tiling: Vec2,
    /// Where the tangent frame comes from.
    pub frame: TangentFrame,
    /// The diffuse colour.
    pub albedo: Albedo<'a>,
    /// The light.
    pub sun: Sun,
    /// Specular intensity and Blinn-Phong exponent.
    pub specular: (f32, f32),
}

impl NormalMapFs<'_> {
    /// The mapped world normal at a fragment (the interpolated normal where the frame is
    /// degenerate).
    #[inline]
    pub fn normal(&self, f: &Fragment<StdVaryings>) -> Vec3 {
        let n = facing_normal(f);
        let Some(t) = fragment_tangent(f, n, self.frame, self.tiling) else {
            return n;
        };
        let tiling = self.tiling;
        let s = f.texture(&self.sampler, self.normal_map, move |v| v.uv0 * tiling);
        to_world(n, t, s.truncate() * 2.0 - Vec3::ONE)
    }
}

impl FragmentShader for NormalMapFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let n = self.normal(f);
        let kd = self.albedo.at(f, self.tiling);
        let (ks, gloss) = self.specular;
        Some(
            self.sun
                .shade(f.varyings().world, n, kd, Vec3::splat(ks), gloss)
                .extend(1.0),
        )
    }
}

/// Fragment program for the displaced surface of
/// [`DisplaceVs`](crate::geometry::displacement::DisplaceVs): its interpolated normal and
/// colour, lit by the sun as [`NormalMapFs`] lights, so the two compare.
pub struct SurfaceFs {
    /// The light.
    pub sun: Sun,
    /// Specular intensity and Blinn-Phong exponent.
    pub specular: (f32, f32),
}

impl FragmentShader for SurfaceFs {
    type Varyings = Surface;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<Surface>) -> Option<Vec4> {
        let s = f.varyings();
        let mut n = s.normal.normalize_or(Vec3::Y);
        if !f.front_facing() {
            n = -n;
        }
        let (ks, gloss) = self.specular;
        Some(
            self.sun
                .shade(s.world, n, s.color, Vec3::splat(ks), gloss)
                .extend(1.0),
        )
    }
}

/// A trilinear, repeating sampler.
fn trilinear() -> Sampler {
    Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    }
}

/// A grey picture of heights in [0, 1] (row-major, `w` x `h`).
pub fn height_picture(name: &str, caption: &str, heights: &[f32], w: u32, h: u32) -> Picture {
    let rgba = heights
        .iter()
        .flat_map(|&v| {
            let g = (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            [g, g, g, 255]
        })
        .collect();
    Picture {
        name: name.into(),
        caption: caption.into(),
        width: w,
        height: h,
        rgba,
    }
}

/// An R32Float height texture (full mip chain) of `w` x `h` heights (row-major).
pub fn height_texture_from(heights: &[f32], w: u32, h: u32) -> Result<Texture> {
    let bytes = heights.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut t = Texture::new(w, h, ColorFormat::R32Float, bytes)?;
    t.generate_mipmaps();
    Ok(t)
}

/// The level-0 red channel of a texture, row-major.
fn red_channel(t: &Texture) -> Vec<f32> {
    let (w, h) = (t.width(), t.height());
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| t.fetch(0, x, y).x)
        .collect()
}

/// A sphere's mesh for the demonstrations (radius 1, 64 stacks, 128 slices).
fn sphere() -> Mesh {
    procedural::uv_sphere(1.0, 64, 128)
}

/// The gallery picture of bump mapping: the same brick-textured sphere with its normal
/// from texture-space differences of the height through the vertex tangents (left) and
/// from the screen-space surface gradient without tangents (right). Pictures: the height
/// map.
pub fn bump_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (albedo, heights, height_tex) = textures::bricks(256);
    let mesh = MeshBuffers::new(&sphere());
    let half = (width / 2).max(1);
    let eye = Vec3::new(0.0, 0.5, 2.9);
    let vp = view_projection(eye, Vec3::ZERO, half, height);
    let vs = object_vs(Mat4::from_rotation_y(0.4), vp);
    let sun = Sun {
        to_light: Vec3::new(-0.6, 0.55, 0.6).normalize(),
        ..Sun::new(eye)
    };
    let tiling = Vec2::new(4.0, 2.0);
    let map = HeightMap {
        texture: &height_tex,
        sampler: trilinear(),
        tiling,
        scale: 0.015,
    };
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.1, 0.1, 0.12))?;
    let mut passes = Vec::new();
    let methods = [
        (
            "texture-space differences, vertex tangents",
            BumpMethod::TextureSpace {
                // Around the equator u spans 2 pi, v spans pi from pole to pole.
                uv_extent: Vec2::new(std::f32::consts::TAU, std::f32::consts::PI),
            },
        ),
        ("screen-space surface gradient", BumpMethod::ScreenSpace),
    ];
    for (i, (name, method)) in methods.into_iter().enumerate() {
        let pipeline = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            viewport: Some(column_viewport(i as u32 * (width - half), half, height)),
            raster: RasterState {
                cull: CullMode::Back,
                ..RasterState::default()
            },
            ..Pipeline::default()
        };
        let fs = BumpFs {
            height: map,
            method,
            albedo: Albedo::Texture(&albedo, trilinear()),
            sun,
            specular: (0.2, 40.0),
        };
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        passes.push((
            name.to_string(),
            device.draw(&mut targets, &pipeline, &vs, &fs, &mesh.draw())?,
        ));
    }
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![height_picture(
            "height",
            "the brick height map (white = high): both methods differentiate it",
            &heights,
            256,
            256,
        )],
    })
}

/// The gallery picture of normal mapping: a torus with a brick normal map generated from
/// the brick height map, its tangent frame from MikkTSpace vertex tangents (left) and from
/// the fragment stage's derivatives of position and u,v (right). Pictures: the height map
/// and the generated normal map (blue: a flat texel is `(0.5, 0.5, 1)`).
pub fn normal_map_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    normal_map_frames(device, width, height, None)
}

/// [`normal_map_demo`] with its fragment program in WGSL (`effects/shaders/normal_map.wgsl`,
/// run by protok-shader's default engine): the same picture.
pub fn normal_map_wgsl_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let module = protok_shader::ShaderModule::parse(
        "effects/shaders/normal_map.wgsl",
        include_str!("../../effects/shaders/normal_map.wgsl"),
        protok_shader::Language::Wgsl,
    )
    .map_err(|e| wgsl_error(e.to_string()))?;
    let program = module
        .program("fs")
        .map_err(|e| wgsl_error(e.to_string()))?;
    normal_map_frames(device, width, height, Some(&program))
}

fn wgsl_error(why: String) -> crate::Error {
    crate::Error::Program {
        pass: "normal map".into(),
        program: "normal_map.wgsl".into(),
        why,
    }
}

fn normal_map_frames(
    device: &Device,
    width: u32,
    height: u32,
    wgsl: Option<&std::sync::Arc<protok_shader::Program>>,
) -> Result<TechniqueFrame> {
    let (albedo, heights, _) = textures::bricks(256);
    let normal_map = textures::normal_map_from_height(&heights, 256, 256, 3.0);
    let mut torus = procedural::torus(1.0, 0.42, 96, 48);
    torus
        .compute_tangents_mikktspace()
        .map_err(|why| crate::Error::Program {
            pass: "MikkTSpace tangents".into(),
            program: "normal_map_demo".into(),
            why,
        })?;
    let mesh = MeshBuffers::new(&torus);
    let half = (width / 2).max(1);
    // 4.2 from the centre: the torus (outer radius 1.42) fits its panel's width.
    let eye = Vec3::new(0.0, 1.9, 2.6) * 1.3;
    let vp = view_projection(eye, Vec3::new(0.0, -0.1, 0.0), half, height);
    let vs = object_vs(Mat4::from_rotation_y(0.3), vp);
    let sun = Sun {
        to_light: Vec3::new(-0.5, 0.7, 0.5).normalize(),
        ..Sun::new(eye)
    };
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.1, 0.1, 0.12))?;
    let mut passes = Vec::new();
    let frames = [
        ("MikkTSpace vertex tangents", TangentFrame::Vertex),
        ("tangent frame from ddx/ddy", TangentFrame::Derivatives),
    ];
    for (i, (name, frame)) in frames.into_iter().enumerate() {
        let pipeline = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            viewport: Some(column_viewport(i as u32 * (width - half), half, height)),
            raster: RasterState {
                cull: CullMode::Back,
                ..RasterState::default()
            },
            ..Pipeline::default()
        };
        let fs = NormalMapFs {
            normal_map: &normal_map,
            sampler: trilinear(),
            tiling: Vec2::new(6.0, 3.0),
            frame,
            albedo: Albedo::Texture(&albedo, trilinear()),
            sun,
            specular: (0.25, 48.0),
        };
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        let stats = match wgsl {
            None => device.draw(&mut targets, &pipeline, &vs, &fs, &mesh.draw())?,
            Some(program) => {
                let wfs =
                    normal_map_program(program, &fs).map_err(|e| wgsl_error(e.to_string()))?;
                device.draw(&mut targets, &pipeline, &vs, &wfs, &mesh.draw())?
            }
        };
        passes.push((name.to_string(), stats));
    }
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![
            height_picture(
                "height",
                "the brick height map the normal map is made from (white = high)",
                &heights,
                256,
                256,
            ),
            Picture::of_texture(
                "normal_map",
                "the tangent-space normal map, n * 0.5 + 0.5: flat texels are (0.5, 0.5, 1), blue; \
                 slopes along u tint red/cyan, along v green/magenta",
                &normal_map,
                false,
            ),
        ],
    })
}

/// The WGSL program bound to the values of the Rust program `fs`.
fn normal_map_program<'a>(
    program: &std::sync::Arc<protok_shader::Program>,
    fs: &NormalMapFs<'a>,
) -> protok_shader::Result<protok_shader::ProgramFs<'a, StdVaryings>> {
    use protok_shader::TextureRef;
    let mut b = protok_shader::Bindings::new(program);
    b.set_floats("eye", &fs.sun.eye.to_array())?;
    b.set_floats("to_light", &fs.sun.to_light.to_array())?;
    b.set_floats("light_color", &fs.sun.color.to_array())?;
    b.set_floats("ambient", &fs.sun.ambient.to_array())?;
    b.set_floats("tiling", &fs.tiling.to_array())?;
    b.set_floats("specular", &[fs.specular.0])?;
    b.set_floats("gloss", &[fs.specular.1])?;
    b.set_bools("derivative_frame", &[fs.frame == TangentFrame::Derivatives])?;
    b.bind_texture("normal_texture", TextureRef::Texture(fs.normal_map))?;
    b.bind_sampler("normal_sampler", fs.sampler)?;
    if let Albedo::Texture(t, s) = fs.albedo {
        b.bind_texture("albedo", TextureRef::Texture(t))?;
        b.bind_sampler("albedo_sampler", s)?;
    }
    protok_shader::ProgramFs::new(b)
}

/// The colour of the height field, from the valleys to the peaks (as the displaced
/// surface of [`DisplaceVs`](crate::geometry::displacement::DisplaceVs) is coloured).
#[inline]
fn height_color(h: f32) -> Vec3 {
    Vec3::new(0.25, 0.42, 0.2).lerp(Vec3::new(0.75, 0.7, 0.62), h.clamp(0.0, 1.0))
}

/// The gallery picture of displacement beside normal mapping, at a grazing angle: a flat
/// two-triangle plane normal-mapped with the normal map of a height texture (left, the
/// outline and the far edge stay straight) and a 160 x 160 grid displaced in the vertex
/// stage by the same texture sampled at an explicit level (right: the bumps rise against
/// the sky and hide what is behind them). The flat plane lies at the mean height. Pictures:
/// the height texture and its normal map.
pub fn displacement_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    const SIZE: u32 = 256;
    let heights_tex = height_texture(SIZE, 11)?;
    let heights = red_channel(&heights_tex);
    let (size, scale) = (2.0f32, 0.22f32);
    // Slope per texel difference: world height per unit over world length per texel.
    let strength = scale * SIZE as f32 / size;
    let normal_map = textures::normal_map_from_height(&heights, SIZE, SIZE, strength);
    let albedo = texture_from_fn(SIZE, SIZE, false, |u, v| {
        let x = ((u * SIZE as f32) as usize).min(SIZE as usize - 1);
        let y = ((v * SIZE as f32) as usize).min(SIZE as usize - 1);
        height_color(heights[y * SIZE as usize + x]).extend(1.0)
    })?;
    let half = (width / 2).max(1);
    // Low over the near edge, looking along the surface: the far half is at a grazing angle.
    let eye = Vec3::new(0.0, 0.5, 1.25);
    let vp = view_projection(eye, Vec3::new(0.0, 0.0, -0.6), half, height);
    let sun = Sun {
        to_light: Vec3::new(-0.75, 0.45, -0.45).normalize(),
        ambient: Vec3::splat(0.2),
        ..Sun::new(eye)
    };
    let specular = (0.1, 24.0);
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.55, 0.65, 0.8))?;
    let pipeline = |x: u32| Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        viewport: Some(column_viewport(x, half, height)),
        ..Pipeline::default()
    };
    let plane = MeshBuffers::new(&procedural::plane(size, 1));
    let normal_mapped = {
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        device.draw(
            &mut targets,
            &pipeline(0),
            &object_vs(Mat4::from_translation(Vec3::Y * (0.5 * scale)), vp),
            &NormalMapFs {
                normal_map: &normal_map,
                sampler: trilinear(),
                tiling: Vec2::ONE,
                frame: TangentFrame::Vertex,
                albedo: Albedo::Texture(&albedo, trilinear()),
                sun,
                specular,
            },
            &plane.draw(),
        )?
    };
    let (verts, indices) = grid(size, 160);
    let displaced = {
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        device.draw(
            &mut targets,
            &pipeline(width - half),
            &DisplaceVs {
                field: HeightField {
                    texture: &heights_tex,
                    sampler: Sampler::default(),
                    scale,
                },
                view_projection: vp,
                derivatives: (Vec3::X * size, Vec3::Z * size),
            },
            &SurfaceFs { sun, specular },
            &Draw::new(&verts).indexed(Indices::U32(&indices)),
        )?
    };
    Ok(TechniqueFrame {
        image: color,
        passes: vec![
            ("normal mapping (flat plane)".into(), normal_mapped),
            (
                "vertex-stage displacement (160 x 160 grid)".into(),
                displaced,
            ),
        ],
        pictures: vec![
            height_picture(
                "height",
                "the height texture (fractal value noise; white = high)",
                &heights,
                SIZE,
                SIZE,
            ),
            Picture::of_texture(
                "normal_map",
                "its tangent-space normal map, with the slope scale of the displacement",
                &normal_map,
                false,
            ),
        ],
    })
}
