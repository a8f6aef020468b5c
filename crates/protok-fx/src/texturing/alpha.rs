//! Alpha mapping: a texture's alpha channel decides where a surface is.
//!
//! - **Decals**: a non-rectangular mark (a round sign, a scorch) added to a surface at run
//!   time: a quad laid on the surface (a [`Decal`]), drawn after it with the depth test
//!   `LESS_EQUAL`, no depth writes, a depth bias toward the camera (against z-fighting),
//!   and alpha blending, so only the texels inside the shape show.
//! - **Cut-outs**: foliage or a fence drawn as one polygon whose alpha cuts its outline:
//!   by the *alpha test* (fragments with alpha below a cutoff are discarded: hard edges,
//!   depth written, any draw order), or by *alpha blending* (soft edges, no depth writes,
//!   drawn back to front); both combine with animated texture coordinates.
use super::animation::UvAnimation;
use super::{
    facing_normal, frame_targets, object_vs, view_projection, wall_mesh, MeshBuffers, Picture, Sun,
    TechniqueFrame,
};
use crate::Result;
use protok::glam::{Affine2, Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_scene::mesh::Mesh;
use protok_scene::render::StdVaryings;
use protok_scene::textures;

/// A decal: a square mark of side `size` centred on a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decal {
    /// Centre (world), on the surface.
    pub center: Vec3,
    /// The surface's unit normal there.
    pub normal: Vec3,
    /// Side length.
    pub size: f32,
    /// Rotation about the normal, in radians.
    pub rotation: f32,
}

/// Decals added at run time, drawn as one mesh of quads (u,v over [0, 1] on each).
#[derive(Clone, Debug, Default)]
pub struct Decals {
    /// The decals, in the order they were added (later ones over earlier ones).
    pub items: Vec<Decal>,
}

impl Decals {
    /// Adds a decal.
    pub fn add(&mut self, decal: Decal) {
        self.items.push(decal);
    }
    /// The quads: each decal's square in its surface's tangent plane.
    pub fn mesh(&self) -> Mesh {
        let mut m = Mesh::new();
        for d in &self.items {
            let n = d.normal.normalize_or(Vec3::Z);
            let helper = if n.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
            let right0 = helper.cross(n).normalize();
            let up0 = n.cross(right0);
            let (s, c) = d.rotation.sin_cos();
            let right = right0 * c + up0 * s;
            let up = up0 * c - right0 * s;
            let base = m.positions.len() as u32;
            for (u, v) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                m.positions
                    .push(d.center + (right * (u - 0.5) + up * (0.5 - v)) * d.size);
                m.normals.push(n);
                m.uvs.push(Vec2::new(u, v));
                m.tangents.push(right.extend(1.0));
            }
            m.indices
                .extend_from_slice(&[base, base + 2, base + 1, base + 1, base + 2, base + 3]);
        }
        m
    }
    /// The pipeline state decals are drawn with over the surfaces they lie on.
    pub fn pipeline() -> Pipeline {
        let mut p = Pipeline {
            depth_stencil: DepthStencilState {
                depth_compare: CompareFunction::LessEqual,
                depth_write: false,
                stencil: None,
            },
            ..Pipeline::default()
        };
        p.raster.depth_bias = DepthBias {
            constant: -4.0,
            slope: -1.0,
            clamp: 0.0,
        };
        p.targets[0].blend = Some(super::OVER);
        p
    }
}

/// A round sign for decals (sRGB RGBA8 with mipmaps): concentric rings in a disc, alpha
/// 1 inside the circle and 0 outside, with a one-texel soft edge.
pub fn round_decal(size: u32) -> Result<Texture> {
    let s = size as f32;
    super::texture_from_fn(size, size, true, move |u, v| {
        let r = Vec2::new(u - 0.5, v - 0.5).length() * 2.0;
        let alpha = ((1.0 - r) * s * 0.5).clamp(0.0, 1.0);
        let ring = ((r * 4.0) as i32) % 2 == 0;
        let c = if r < 0.25 {
            Vec3::new(0.95, 0.8, 0.1)
        } else if ring {
            Vec3::new(0.1, 0.3, 0.8)
        } else {
            Vec3::new(0.95, 0.95, 0.9)
        };
        c.extend(alpha)
    })
}

/// A scorch mark for decals (sRGB RGBA8 with mipmaps): a dark, ragged, roughly round
/// blot whose alpha fades out toward a noisy rim.
pub fn scorch_decal(size: u32, seed: u32) -> Result<Texture> {
    let n = textures::value_noise(size, 4, seed);
    let s = size as usize;
    super::texture_from_fn(size, size, true, move |u, v| {
        let x = ((u * size as f32) as usize).min(s - 1);
        let y = ((v * size as f32) as usize).min(s - 1);
        let r = Vec2::new(u - 0.5, v - 0.5).length() * 2.0 + (n[y * s + x] - 0.5) * 0.5;
        let alpha = (1.0 - r).clamp(0.0, 1.0).powf(0.6);
        Vec3::new(0.04, 0.03, 0.025).extend(alpha * 0.95)
    })
}

/// A chain-link fence (sRGB RGBA8 with mipmaps): diagonal wires on transparent texels
/// (alpha 0 or 1).
pub fn fence_texture(size: u32) -> Result<Texture> {
    super::texture_from_fn(size, size, true, |u, v| {
        let cells = 8.0;
        let a = ((u + v) * cells).fract();
        let b = ((u - v + 1.0) * cells).fract();
        let wire = a < 0.12 || b < 0.12;
        if wire {
            Vec4::new(0.55, 0.57, 0.6, 1.0)
        } else {
            Vec4::ZERO
        }
    })
}

/// The colour a textured surface lit by the sun shows.
fn lit(sun: &Sun, f: &Fragment<StdVaryings>, c: Vec4) -> Vec4 {
    sun.shade(
        f.varyings().world,
        facing_normal(f),
        c.truncate(),
        Vec3::splat(0.05),
        16.0,
    )
    .extend(c.w)
}

/// Fragment program: a texture (set 0, animated coordinates) lit by the sun, or unlit when
/// `sun` is `None`; with `ALPHA_TEST`, fragments whose alpha is below `cutoff` are
/// discarded, else the texel's alpha goes to blending.
pub struct AlphaFs<'a, const ALPHA_TEST: bool> {
    /// The texture (alpha = coverage).
    pub texture: &'a Texture,
    /// Its sampler.
    pub sampler: Sampler,
    /// The alpha test's threshold (kept: alpha >= cutoff).
    pub cutoff: f32,
    /// Coordinate transform of this frame.
    pub transform: Affine2,
    /// Lighting.
    pub sun: Option<Sun>,
}

impl<const ALPHA_TEST: bool> FragmentShader for AlphaFs<'_, ALPHA_TEST> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = ALPHA_TEST;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let m = self.transform;
        let c = f.texture(&self.sampler, self.texture, move |v| {
            m.transform_point2(v.uv0)
        });
        if ALPHA_TEST && c.w < self.cutoff {
            return None;
        }
        let c = if ALPHA_TEST { c.with_w(1.0) } else { c };
        Some(match &self.sun {
            Some(sun) => lit(sun, f, c),
            None => c,
        })
    }
}

/// Wind in foliage: coordinates sheared along u by `amplitude sin(2π time / period)`,
/// about the bottom edge (v = 1), so the top of a sprite sways and its foot stays.
pub fn sway(time: f32, amplitude: f32, period: f32) -> Affine2 {
    let k = amplitude * (std::f32::consts::TAU * time / period).sin();
    UvAnimation {
        shear: Vec2::new(k, 0.0),
        pivot: Vec2::new(0.5, 1.0),
        ..UvAnimation::default()
    }
    .at(1.0)
}

/// The gallery picture of decals: a brick wall with round signs and scorch marks added
/// at run time at places a ray from the camera hits it.
pub fn decals_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (bricks, _, _) = textures::bricks(256);
    let sign = round_decal(128)?;
    let scorch = scorch_decal(128, 5)?;
    let wall = MeshBuffers::new(&wall_mesh(4.0, 2.5, 1));
    let eye = Vec3::new(1.2, 0.3, 3.2);
    let vp = view_projection(eye, Vec3::new(0.0, 0.0, 0.0), width, height);
    let sun = Sun {
        to_light: Vec3::new(-0.3, 0.5, 0.8).normalize(),
        ..Sun::new(eye)
    };
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.1, 0.1, 0.12))?;
    let mut passes = Vec::new();
    let sampler = Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    };
    let wall_fs = AlphaFs::<false> {
        texture: &bricks,
        sampler,
        cutoff: 0.0,
        transform: Affine2::from_scale(Vec2::new(2.0, 1.25)),
        sun: Some(sun),
    };
    let vs = object_vs(Mat4::IDENTITY, vp);
    let opaque = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    passes.push((
        "wall".to_string(),
        device.draw(&mut targets, &opaque, &vs, &wall_fs, &wall.draw())?,
    ));
    // "Run time": marks where rays from a point in front of the wall hit its plane z = 0.
    let mut signs = Decals::default();
    let mut scorches = Decals::default();
    for i in 0..9u32 {
        let h = |k: u32| crate::geometry::hash01(i * 7 + k);
        let target = Vec3::new(-1.7 + 3.4 * h(1), -1.0 + 2.0 * h(2), 0.0);
        let origin = Vec3::new(0.0, 0.0, 5.0);
        let dir = (target - origin).normalize();
        let t = -origin.z / dir.z;
        let hit = origin + dir * t;
        let d = Decal {
            center: hit,
            normal: Vec3::Z,
            size: 0.35 + 0.4 * h(3),
            rotation: std::f32::consts::TAU * h(4),
        };
        if i % 3 == 0 {
            signs.add(d);
        } else {
            scorches.add(d);
        }
    }
    for (name, set, tex) in [
        ("scorch decals", &scorches, &scorch),
        ("sign decals", &signs, &sign),
    ] {
        let mesh = MeshBuffers::new(&set.mesh());
        let fs = AlphaFs::<false> {
            texture: tex,
            sampler,
            cutoff: 0.0,
            transform: Affine2::IDENTITY,
            sun: Some(sun),
        };
        passes.push((
            name.to_string(),
            device.draw(&mut targets, &Decals::pipeline(), &vs, &fs, &mesh.draw())?,
        ));
    }
    drop(targets);
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![Picture::of_texture(
            "sign",
            "a decal texture: its alpha (outside the circle 0) makes the quad round",
            &sign,
            true,
        )],
    })
}

/// The gallery picture of cut-outs at 0.4 s: left, a fence and trees, each one polygon,
/// cut out by the alpha test (hard edges); right, the same by alpha blending (soft edges,
/// drawn back to front without depth writes). The trees sway in the wind (animated
/// coordinates).
pub fn cutout_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    cutout_frame(device, width, height, 0.4)
}

/// [`cutout_demo`] at any time.
pub fn cutout_frame(device: &Device, width: u32, height: u32, time: f32) -> Result<TechniqueFrame> {
    let tree = textures::tree_sprite(128, 3);
    let fence = fence_texture(256)?;
    let ground = textures::checker(64, 8, [90, 120, 60, 255], [80, 108, 52, 255]);
    let half = (width / 2).max(1);
    let eye = Vec3::new(0.0, 1.0, 4.2);
    let vp = view_projection(eye, Vec3::new(0.0, 0.7, 0.0), half, height);
    let sun = Sun::new(eye);
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.55, 0.7, 0.9))?;
    let sampler = Sampler {
        mip_filter: MipFilter::Linear,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    };
    let repeat = Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    };
    let floor = {
        let mut m = protok_scene::procedural::plane(8.0, 1);
        m.uvs.iter_mut().for_each(|uv| *uv *= 6.0);
        MeshBuffers::new(&m)
    };
    let quad = MeshBuffers::new(&wall_mesh(1.0, 1.0, 1));
    let fence_quad = {
        let mut m = wall_mesh(3.6, 1.0, 1);
        m.uvs.iter_mut().for_each(|uv| *uv *= Vec2::new(3.6, 1.0));
        MeshBuffers::new(&m)
    };
    // Trees back to front (for blending), then the fence in front of them.
    let trees = [
        (Vec3::new(-0.9, 0.0, -1.2), 1.8, 0.0),
        (Vec3::new(0.7, 0.0, -0.8), 1.5, 0.6),
        (Vec3::new(-0.1, 0.0, -0.2), 1.2, 1.3),
    ];
    let mut passes = Vec::new();
    for (side, blend) in [(0u32, false), (1, true)] {
        let mut pipeline = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            viewport: Some(super::column_viewport(side * half, half, height)),
            ..Pipeline::default()
        };
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        let ground_fs = AlphaFs::<false> {
            texture: &ground,
            sampler: repeat,
            cutoff: 0.0,
            transform: Affine2::IDENTITY,
            sun: Some(sun),
        };
        let label = if blend {
            "alpha blending"
        } else {
            "alpha test"
        };
        passes.push((
            format!("{label}: ground"),
            device.draw(
                &mut targets,
                &pipeline,
                &object_vs(Mat4::IDENTITY, vp),
                &ground_fs,
                &floor.draw(),
            )?,
        ));
        if blend {
            pipeline.depth_stencil.depth_write = false;
            pipeline.targets[0].blend = Some(super::OVER);
        }
        let mut draws = Vec::new();
        for (i, (pos, size, phase)) in trees.iter().enumerate() {
            let world = Mat4::from_translation(*pos + Vec3::Y * size * 0.5)
                * Mat4::from_scale(Vec3::splat(*size));
            draws.push((
                format!("tree {i}"),
                world,
                &tree,
                sway(time + phase, 0.08, 2.5),
                sampler,
                &quad,
            ));
        }
        draws.push((
            "fence".into(),
            Mat4::from_translation(Vec3::new(0.0, 0.5, 0.6)),
            &fence,
            Affine2::IDENTITY,
            repeat,
            &fence_quad,
        ));
        for (name, world, tex, transform, sampler, mesh) in draws {
            let vs = object_vs(world, vp);
            let stats = if blend {
                let fs = AlphaFs::<false> {
                    texture: tex,
                    sampler,
                    cutoff: 0.0,
                    transform,
                    sun: Some(sun),
                };
                device.draw(&mut targets, &pipeline, &vs, &fs, &mesh.draw())?
            } else {
                let fs = AlphaFs::<true> {
                    texture: tex,
                    sampler,
                    cutoff: 0.5,
                    transform,
                    sun: Some(sun),
                };
                device.draw(&mut targets, &pipeline, &vs, &fs, &mesh.draw())?
            };
            passes.push((format!("{label}: {name}"), stats));
        }
    }
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![Picture::of_texture(
            "fence",
            "the fence texture: wires on alpha 0 (shown black), one polygon for the whole fence",
            &fence,
            true,
        )],
    })
}
