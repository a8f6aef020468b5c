//! Generalised texturing with several texture layers and several u,v sets per vertex, as
//! the fixed-function texture stages of OpenGL (`GL_ARB_texture_env_combine`) and Direct3D
//! (texture stage states) combined them, written as one fragment program.
//!
//! Each [`Layer`] samples one texture on one u,v set and folds its texel into the running
//! colour by a [`Combine`] operation (replace, modulate, modulate 2x for detail maps, add,
//! decal by the texel's alpha). The result is used as it is ([`Lighting::Unlit`], "colour")
//! or as the diffuse colour of a lit surface ([`Lighting::Modulate`]), whose specular
//! intensity and gloss may come from a material parameter map ([`ParameterMap`]).
use super::{
    column_viewport, facing_normal, frame_targets, object_vs, view_projection, MeshBuffers,
    Picture, Sun, TechniqueFrame,
};
use crate::Result;
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_scene::render::StdVaryings;
use protok_scene::textures;

/// How a layer's texel `t` folds into the colour `c` of the layers before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// `c = t`.
    Replace,
    /// `c = c * t` (all four channels).
    Modulate,
    /// `c.rgb = 2 c.rgb t.rgb`: a detail map, mid grey leaves the colour as it is.
    Modulate2x,
    /// `c.rgb = c.rgb + t.rgb`.
    Add,
    /// `c.rgb = mix(c.rgb, t.rgb, t.a)`: the texel laid over the colour by its alpha.
    Decal,
}

impl Combine {
    /// The folded colour.
    #[inline]
    pub fn apply(self, c: Vec4, t: Vec4) -> Vec4 {
        match self {
            Combine::Replace => t,
            Combine::Modulate => c * t,
            Combine::Modulate2x => (c.truncate() * t.truncate() * 2.0).extend(c.w),
            Combine::Add => (c.truncate() + t.truncate()).extend(c.w),
            Combine::Decal => c.truncate().lerp(t.truncate(), t.w).extend(c.w),
        }
    }
}

/// One texture layer.
#[derive(Clone, Copy)]
pub struct Layer<'a> {
    /// The texture.
    pub texture: &'a Texture,
    /// How it is sampled.
    pub sampler: Sampler,
    /// Which u,v set of the vertex it reads (0 or 1).
    pub uv_set: u32,
    /// Scale of the coordinates (tiling).
    pub tiling: Vec2,
    /// How its texel folds into the colour.
    pub combine: Combine,
}

impl<'a> Layer<'a> {
    /// A layer on set `uv_set`, untiled, trilinear and repeating.
    pub fn new(texture: &'a Texture, uv_set: u32, combine: Combine) -> Self {
        Layer {
            texture,
            sampler: Sampler {
                mip_filter: MipFilter::Linear,
                ..Sampler::default()
            },
            uv_set,
            tiling: Vec2::ONE,
            combine,
        }
    }
    /// The same layer with its coordinates scaled by `tiling`.
    pub fn tiled(mut self, tiling: Vec2) -> Self {
        self.tiling = tiling;
        self
    }
    /// The layer's texel at a fragment.
    #[inline]
    pub fn sample(&self, f: &Fragment<StdVaryings>) -> Vec4 {
        let (set, tiling) = (self.uv_set, self.tiling);
        f.texture(&self.sampler, self.texture, move |v| {
            (if set == 1 { v.uv1 } else { v.uv0 }) * tiling
        })
    }
}

/// A material parameter map: red is the specular intensity, green the gloss (the Blinn-Phong
/// exponent `2 + 254 g`).
#[derive(Clone, Copy)]
pub struct ParameterMap<'a> {
    /// The map, on its u,v set and tiling (its `combine` is not used).
    pub layer: Layer<'a>,
}

impl ParameterMap<'_> {
    /// The Blinn-Phong exponent a gloss value stands for.
    #[inline]
    pub fn exponent(gloss: f32) -> f32 {
        2.0 + 254.0 * gloss.clamp(0.0, 1.0)
    }
}

/// What the combined colour is.
#[derive(Clone, Copy, Debug)]
pub enum Lighting {
    /// The colour itself.
    Unlit,
    /// The diffuse colour of a surface lit by the sun (Blinn-Phong).
    Modulate(Sun),
}

/// The multitexturing fragment program.
pub struct MultiTextureFs<'a> {
    /// The layers, folded in order starting from opaque white.
    pub layers: &'a [Layer<'a>],
    /// How the colour is lit.
    pub lighting: Lighting,
    /// Specular intensity and gloss when there is no parameter map.
    pub specular: (f32, f32),
    /// Specular intensity and gloss per texel.
    pub parameters: Option<ParameterMap<'a>>,
}

impl MultiTextureFs<'_> {
    /// The folded colour of the layers at a fragment.
    #[inline]
    pub fn combined(&self, f: &Fragment<StdVaryings>) -> Vec4 {
        self.layers
            .iter()
            .fold(Vec4::ONE, |c, l| l.combine.apply(c, l.sample(f)))
    }
}

impl FragmentShader for MultiTextureFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let c = self.combined(f);
        Some(match self.lighting {
            Lighting::Unlit => c,
            Lighting::Modulate(sun) => {
                let (ks, gloss) = match &self.parameters {
                    Some(p) => {
                        let t = p.layer.sample(f);
                        (t.x, t.y)
                    }
                    None => self.specular,
                };
                let exponent = ParameterMap::exponent(gloss);
                sun.shade(
                    f.varyings().world,
                    facing_normal(f),
                    c.truncate(),
                    Vec3::splat(ks),
                    exponent,
                )
                .extend(c.w)
            }
        })
    }
}

/// A grey detail texture: fine value noise around mid grey (0.5 ± 0.3), for [`Combine::Modulate2x`].
pub fn detail_texture(size: u32, seed: u32) -> Result<Texture> {
    let n = textures::value_noise(size, 5, seed);
    super::texture_from_fn(size, size, false, |u, v| {
        let x = ((u * size as f32) as usize).min(size as usize - 1);
        let y = ((v * size as f32) as usize).min(size as usize - 1);
        Vec3::splat(0.2 + 0.6 * n[y * size as usize + x]).extend(1.0)
    })
}

/// A stain mask for the whole surface (u,v set 1): white with soft dark blotches.
pub fn stain_texture(size: u32, seed: u32) -> Result<Texture> {
    let n = textures::value_noise(size, 3, seed);
    super::texture_from_fn(size, size, false, |u, v| {
        let x = ((u * size as f32) as usize).min(size as usize - 1);
        let y = ((v * size as f32) as usize).min(size as usize - 1);
        let s = ((n[y * size as usize + x] - 0.55) * 5.0).clamp(0.0, 1.0);
        Vec3::new(1.0, 0.97, 0.92)
            .lerp(Vec3::new(0.3, 0.33, 0.22), s)
            .extend(1.0)
    })
}

/// A specular/gloss map from a brick height field: glossy, strongly specular bricks
/// (glazed) in rough, dull mortar.
pub fn brick_parameter_map(heights: &[f32], size: u32) -> Result<Texture> {
    super::texture_from_fn(size, size, false, |u, v| {
        let x = ((u * size as f32) as usize).min(size as usize - 1);
        let y = ((v * size as f32) as usize).min(size as usize - 1);
        let brick = ((heights[y * size as usize + x] - 0.3) / 0.5).clamp(0.0, 1.0);
        Vec4::new(0.02 + 0.6 * brick, 0.05 + 0.45 * brick, 0.0, 1.0)
    })
}

/// The gallery picture: four panels of the same brick ball, left to right: the base
/// texture alone (colour), modulated with the sun's light, with a detail map (set 0, tiled
/// finer) and a stain mask over the whole ball (set 1), and with a specular/gloss map.
pub fn demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (bricks, heights, _) = textures::bricks(256);
    let detail = detail_texture(128, 7)?;
    let stain = stain_texture(128, 21)?;
    let params = brick_parameter_map(&heights, 256)?;
    let mut ball = protok_scene::procedural::uv_sphere(1.0, 48, 96);
    ball.uvs1 = ball.uvs.clone();
    let ball = MeshBuffers::new(&ball);
    let base = Layer::new(&bricks, 0, Combine::Replace).tiled(Vec2::new(4.0, 2.0));
    let detailed = [
        base,
        Layer::new(&detail, 0, Combine::Modulate2x).tiled(Vec2::new(16.0, 8.0)),
        Layer::new(&stain, 1, Combine::Modulate),
    ];
    let panels = 4u32;
    let w = (width / panels).max(1);
    // Far enough that the unit ball fits its panel across the narrower field of view (the
    // projection's vertical field is 0.8 rad), with a little margin.
    let aspect = (w as f32 / height.max(1) as f32).min(1.0);
    let half_fov = ((0.4f32).tan() * aspect).atan();
    let distance = 1.12 / half_fov.sin();
    let eye = Vec3::new(0.0, 0.18, 1.0).normalize() * distance;
    let vp = view_projection(eye, Vec3::ZERO, w, height);
    let sun = Sun {
        to_light: Vec3::new(-0.5, 0.55, 0.65).normalize(),
        ..Sun::new(eye)
    };
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.1, 0.1, 0.12))?;
    let mut passes = Vec::new();
    let world = Mat4::from_rotation_y(0.4);
    let vs = object_vs(world, vp);
    let base_layers = [base];
    let programs = [
        ("colour (replace)", &base_layers[..], Lighting::Unlit, None),
        (
            "modulate with lighting",
            &base_layers[..],
            Lighting::Modulate(sun),
            None,
        ),
        (
            "detail + stain on u,v set 1",
            &detailed[..],
            Lighting::Modulate(sun),
            None,
        ),
        (
            "specular/gloss map",
            &detailed[..],
            Lighting::Modulate(sun),
            Some(ParameterMap {
                layer: Layer::new(&params, 0, Combine::Replace).tiled(Vec2::new(4.0, 2.0)),
            }),
        ),
    ];
    for (i, (name, layers, lighting, parameters)) in programs.into_iter().enumerate() {
        let pipeline = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            viewport: Some(column_viewport(i as u32 * w, w, height)),
            ..Pipeline::default()
        };
        let fs = MultiTextureFs {
            layers,
            lighting,
            specular: (0.15, 0.2),
            parameters,
        };
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        let stats = device.draw(&mut targets, &pipeline, &vs, &fs, &ball.draw())?;
        passes.push((name.to_string(), stats));
    }
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![
            Picture::of_texture("detail", "the detail map (u,v set 0, tiled 9x), modulated 2x: mid grey changes nothing", &detail, false),
            Picture::of_texture("stain", "the stain mask over the whole ball (u,v set 1, untiled)", &stain, false),
            Picture::of_texture("gloss", "the parameter map: specular intensity in red, gloss in green (bricks glazed, mortar dull)", &params, false),
        ],
    })
}
