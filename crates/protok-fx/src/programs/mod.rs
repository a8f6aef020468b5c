//! The built-in programs: the standard material, Phong, Blinn-Phong, Gouraud, Gooch,
//! edges, the übershader and its dynamic twin, multi-pass and deferred lighting, shadow
//! maps.
//!
//! Every program reads standard vertices ([`StdVertex`]) and writes or reads standard
//! varyings ([`StdVaryings`]), so any vertex program combines with any fragment program.
pub mod billboard;
pub mod geometry;
pub mod shadow;

use crate::lighting::{blinn_phong, blinn_phong_terms, gooch, phong_terms, Light, Surface};
use crate::param::{ParamType, Params};
use crate::registry::{PassDraw, ProgramInfo, Registry, VertexContext, VertexStage};
use crate::variants::{
    eval_surface, flags, DynamicFs, LightsByType, SurfaceInputs, UberFs, UberState, VARIANT_TABLE,
};
use crate::Result;
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{DrawStats, Fragment, FragmentShader, VertexIds, VertexOutput, VertexShader};
use protok_scene::render::{StdFs, StdVaryings, StdVertex, StdVs};
use protok_scene::scene::Material;

/// The standard vertex program is protok-scene's [`StdVs`], run through the registry.
impl VertexStage for StdVs {
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        VertexShader::shade(self, v, ids)
    }
}

fn std_vs(c: &VertexContext) -> StdVs {
    StdVs {
        world: c.world,
        normal_matrix: c.normal_matrix,
        view_projection: c.view_projection,
    }
}

/// Full-screen geometry: positions are already in clip space.
pub struct FullscreenVs;

impl VertexStage for FullscreenVs {
    #[inline]
    fn shade(&self, v: &StdVertex, _: VertexIds) -> VertexOutput<StdVaryings> {
        VertexOutput::new(
            v.pos.extend(1.0),
            StdVaryings {
                uv0: v.uv0,
                color: v.color,
                ..StdVaryings::default()
            },
        )
    }
}

/// The light of the Phong family's parameters (`light_type` 0 directional, 1 point,
/// 2 spot; classic `1 / (c + l d + q d²)` attenuation).
#[derive(Clone, Copy, Debug)]
pub struct ParamLight {
    kind: i32,
    position: Vec3,
    direction: Vec3,
    color: Vec3,
    attenuation: Vec3,
    cos_inner: f32,
    cos_outer: f32,
}

impl ParamLight {
    /// Reads the light parameters.
    pub fn from_params(p: &Params) -> ParamLight {
        ParamLight {
            kind: p.int("light_type"),
            position: p.vec3("light_position"),
            direction: p.vec3("light_direction").normalize_or(Vec3::NEG_Y),
            color: p.vec3("light_color") * p.float("light_intensity"),
            attenuation: p.vec3("attenuation"),
            cos_inner: p.float("spot_inner").to_radians().cos(),
            cos_outer: p.float("spot_outer").to_radians().cos(),
        }
    }
    /// Direction toward the light and the light's colour arriving at `p`.
    #[inline(always)]
    pub fn incident(&self, p: Vec3) -> (Vec3, Vec3) {
        if self.kind == 0 {
            return (-self.direction, self.color);
        }
        let to = self.position - p;
        let d = to.length();
        let dir = to / d.max(1e-8);
        let a = self.attenuation;
        let mut k = 1.0 / (a.x + a.y * d + a.z * d * d).max(1e-6);
        if self.kind == 2 {
            let cd = self.direction.dot(-dir);
            k *= ((cd - self.cos_outer) / (self.cos_inner - self.cos_outer).max(1e-4))
                .clamp(0.0, 1.0);
        }
        (dir, self.color * k)
    }
}

const PHONG_PARAMS: [(&str, ParamType); 12] = [
    ("ambient_color", ParamType::Color),
    ("diffuse_color", ParamType::Color),
    ("specular_color", ParamType::Color),
    ("shininess", ParamType::Float),
    ("use_material", ParamType::Bool),
    ("light_type", ParamType::Int),
    ("light_position", ParamType::Vec3),
    ("light_direction", ParamType::Vec3),
    ("light_color", ParamType::Color),
    ("light_intensity", ParamType::Float),
    ("attenuation", ParamType::Vec3),
    ("spot_inner", ParamType::Float),
];

fn phong_info(description: &str) -> ProgramInfo {
    let mut i = ProgramInfo::new(description);
    for (n, t) in PHONG_PARAMS {
        i = i.param(n, t);
    }
    i.param("spot_outer", ParamType::Float)
}

/// The Phong family's material and light, read from the parameters once per draw.
#[derive(Clone, Copy, Debug)]
pub struct PhongParams {
    /// Ambient colour (times the diffuse colour).
    pub ambient: Vec3,
    /// Diffuse colour.
    pub diffuse: Vec3,
    /// Specular colour.
    pub specular: Vec3,
    /// Exponent.
    pub shininess: f32,
    /// The light.
    pub light: ParamLight,
    /// Eye position.
    pub eye: Vec3,
}

impl PhongParams {
    fn new(p: &Params, material: &Material, eye: Vec3) -> PhongParams {
        let mut diffuse = p.vec3("diffuse_color");
        if p.bool("use_material") {
            diffuse *= material.base_color.truncate();
        }
        PhongParams {
            ambient: p.vec3("ambient_color"),
            diffuse,
            specular: p.vec3("specular_color"),
            shininess: p.float("shininess").max(0.0),
            light: ParamLight::from_params(p),
            eye,
        }
    }
    /// `ambient kd + (kd (N·L) + ks spec) E` with the given specular term function.
    #[inline(always)]
    fn shade(
        &self,
        world: Vec3,
        n: Vec3,
        kd: Vec3,
        terms: fn(Vec3, Vec3, Vec3, f32) -> (f32, f32),
    ) -> Vec3 {
        let view = (self.eye - world).normalize_or_zero();
        let (dir, e) = self.light.incident(world);
        let (ndl, spec) = terms(n, view, dir, self.shininess);
        self.ambient * kd + (kd * ndl + self.specular * spec) * e
    }
}

/// Per-pixel Phong (`BLINN = false`) or Blinn-Phong (`BLINN = true`).
pub struct PhongFs<'a, const BLINN: bool> {
    /// Material and light.
    pub p: PhongParams,
    /// The material (its base colour texture when `use_material`).
    pub material: Option<&'a Material>,
}

fn two_sided_normal(f: &Fragment<StdVaryings>) -> Vec3 {
    let n = f.varyings().normal.normalize_or_zero();
    if f.front_facing() {
        n
    } else {
        -n
    }
}

impl<const BLINN: bool> FragmentShader for PhongFs<'_, BLINN> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let mut kd = self.p.diffuse;
        if let Some(t) = self.material.and_then(|m| m.base_color_texture.as_ref()) {
            let tr = t.transform;
            kd *= f
                .texture(&t.sampler, &*t.texture, move |v| tr.apply(v.uv0))
                .truncate();
        }
        let terms = if BLINN {
            blinn_phong_terms
        } else {
            phong_terms
        };
        let c = self
            .p
            .shade(f.varyings().world, two_sided_normal(f), kd, terms);
        Some(c.extend(1.0))
    }
}

/// Per-vertex (Gouraud) Phong: lighting in the vertex stage, colours interpolated.
pub struct GouraudVs {
    inner: StdVs,
    p: PhongParams,
}

impl VertexStage for GouraudVs {
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        let mut o = VertexShader::shade(&self.inner, v, ids);
        let n = o.varyings.normal.normalize_or_zero();
        let c = self
            .p
            .shade(o.varyings.world, n, self.p.diffuse, phong_terms);
        o.varyings.color = c.extend(1.0);
        o
    }
}

/// Writes the interpolated vertex colour.
pub struct VertexColorFs;

impl FragmentShader for VertexColorFs {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        Some(f.varyings().color)
    }
}

/// Writes one colour (edges, masks, debugging).
pub struct SolidColor {
    /// The colour.
    pub color: Vec4,
}

impl FragmentShader for SolidColor {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, _: &Fragment<StdVaryings>) -> Option<Vec4> {
        Some(self.color)
    }
}

/// Gooch shading: `lerp(cool, warm, 0.5 (L·N + 1))`, the tones optionally mixed with the
/// surface colour (`cool + α kd`, `warm + β kd`, Gooch et al. 1998).
pub struct GoochFs {
    /// Unit direction toward the light.
    pub to_light: Vec3,
    /// Cool tone (facing away).
    pub cool: Vec3,
    /// Warm tone (facing the light).
    pub warm: Vec3,
}

impl FragmentShader for GoochFs {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        Some(gooch(two_sided_normal(f), self.to_light, self.cool, self.warm).extend(1.0))
    }
}

fn surface_inputs<'a>(d: &PassDraw<'a, '_>) -> Result<SurfaceInputs<'a>> {
    Ok(SurfaceInputs {
        material: d.material,
        ambient: d.params.vec3("ambient"),
        environment: d.texture("environment")?,
        env_sampler: d.params.sampler("env_sampler"),
        reflectivity: d.params.float("reflectivity"),
        eye: d.eye,
    })
}

fn uses_env(d: &PassDraw) -> bool {
    d.params.float("reflectivity") > 0.0
}

/// The constant part of the lighting (ambient, emission, reflection) for the depth pass of
/// multi-pass lighting.
pub struct AmbientFs<'a> {
    inputs: SurfaceInputs<'a>,
    flags: u32,
}

impl FragmentShader for AmbientFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let (s, _) = eval_surface(f, self.flags, &self.inputs)?;
        Some(s.base.extend(s.alpha))
    }
}

/// One light's contribution (multi-pass lighting: blended ONE, ONE).
pub struct OneLightFs<'a> {
    inputs: SurfaceInputs<'a>,
    flags: u32,
    light: Light,
}

impl FragmentShader for OneLightFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let (s, view) = eval_surface(f, self.flags, &self.inputs)?;
        let (d, r) = self.light.incident(f.varyings().world);
        Some(blinn_phong(&s, view, d, r).extend(0.0))
    }
}

/// The G-buffer pass of deferred shading: the constant lighting into the frame, and the
/// surface into four targets (diffuse, normal + shininess, position + coverage, specular).
pub struct GBufferFs<'a> {
    inputs: SurfaceInputs<'a>,
    flags: u32,
}

impl FragmentShader for GBufferFs<'_> {
    type Varyings = StdVaryings;
    type Output = [Vec4; 5];
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<[Vec4; 5]> {
        let (s, _) = eval_surface(f, self.flags, &self.inputs)?;
        Some([
            s.base.extend(s.alpha),
            s.diffuse.extend(1.0),
            s.normal.extend(s.shininess),
            f.varyings().world.extend(1.0),
            s.specular.extend(1.0),
        ])
    }
}

/// The lighting pass of deferred shading: reads the G-buffers at its pixel and adds every
/// light (blended ONE, ONE onto the frame).
pub struct DeferredLightingFs<'a> {
    gbuffer: [&'a protok::ColorTarget; 4],
    lights: LightsByType<'a>,
    eye: Vec3,
}

impl FragmentShader for DeferredLightingFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let (x, y) = f.pixel();
        let pos = self.gbuffer[2].pixel(x, y);
        if pos.w == 0.0 {
            return None;
        }
        let n = self.gbuffer[1].pixel(x, y);
        let s = Surface {
            diffuse: self.gbuffer[0].pixel(x, y).truncate(),
            specular: self.gbuffer[3].pixel(x, y).truncate(),
            shininess: n.w,
            normal: n.truncate(),
            base: Vec3::ZERO,
            alpha: 1.0,
        };
        let p = pos.truncate();
        let view = (self.eye - p).normalize_or_zero();
        Some(self.lights.shade(&s, view, p, Vec3::ZERO).extend(0.0))
    }
}

/// Draws with übershader variant `key`.
fn draw_uber(d: &mut PassDraw, key: u32) -> Result<DrawStats> {
    let state = UberState {
        inputs: surface_inputs(d)?,
        lights: LightsByType::split(d.lights),
    };
    let variant = VARIANT_TABLE[key as usize % VARIANT_TABLE.len()];
    if key & flags::ALPHA_TEST != 0 {
        d.draw(&UberFs::<true> { state, variant })
    } else {
        d.draw(&UberFs::<false> { state, variant })
    }
}

const SURFACE_PARAMS: [(&str, ParamType); 4] = [
    ("ambient", ParamType::Color),
    ("environment", ParamType::Texture),
    ("env_sampler", ParamType::Sampler),
    ("reflectivity", ParamType::Float),
];

fn surface_info(description: &str) -> ProgramInfo {
    let mut i = ProgramInfo::new(description);
    for (n, t) in SURFACE_PARAMS {
        i = i.param(n, t);
    }
    i
}

/// Full-screen geometry: one triangle covering clip space, u,v = (0,0) at the top left.
pub fn fullscreen_triangle() -> [StdVertex; 3] {
    let v = |x: f32, y: f32| StdVertex {
        pos: Vec3::new(x, y, 0.0),
        normal: Vec3::Z,
        tangent: Vec4::X,
        uv0: Vec2::new((x + 1.0) * 0.5, (1.0 - y) * 0.5),
        uv1: Vec2::ZERO,
        color: Vec4::ONE,
    };
    [v(-1.0, -1.0), v(3.0, -1.0), v(-1.0, 3.0)]
}

/// Registers the built-in programs.
pub fn register(r: &mut Registry) {
    geometry::register(r);
    r.register_vertex(
        "standard",
        ProgramInfo::new("world transform, normal matrix, projection"),
        std_vs,
    );
    r.register_vertex(
        "billboard",
        ProgramInfo::new("quads turned toward the camera (screen-aligned, world-oriented or axial), flipbook frames, sorted back to front (draw = \"billboards\")"),
        billboard::billboard_vs,
    );
    r.register_vertex(
        "fullscreen",
        ProgramInfo::new("full-screen geometry, positions already in clip space"),
        |_: &VertexContext| FullscreenVs,
    );
    r.register_vertex(
        "gouraud",
        phong_info("Phong lighting per vertex (Gouraud shading)"),
        |c: &VertexContext| GouraudVs {
            inner: std_vs(c),
            p: PhongParams::new(c.params, c.material, c.eye),
        },
    );

    r.register_fragment(
        "standard",
        ProgramInfo::new("the scene's own material (metallic-roughness as normalised Blinn-Phong)")
            .param("ambient", ParamType::Color),
        |d| {
            let lights: Vec<_> = d
                .lights
                .iter()
                .map(|l| protok_scene::render::ShadingLight {
                    kind: match l.kind {
                        crate::lighting::LightType::Directional => {
                            protok_scene::scene::LightKind::Directional
                        }
                        crate::lighting::LightType::Point => protok_scene::scene::LightKind::Point,
                        crate::lighting::LightType::Spot => protok_scene::scene::LightKind::Spot {
                            inner: l.cos_inner.clamp(-1.0, 1.0).acos(),
                            outer: l.cos_outer.clamp(-1.0, 1.0).acos(),
                        },
                    },
                    radiance: l.radiance,
                    position: l.position,
                    direction: l.direction,
                    range: l.range,
                })
                .collect();
            let fs = StdFs {
                material: d.material,
                lights: &lights,
                eye: d.eye,
                ambient: d.params.vec3("ambient"),
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "phong",
        phong_info("per-pixel Phong: ambient + kd (N·L) + ks (R·V)^n"),
        |d| {
            let fs = PhongFs::<false> {
                p: PhongParams::new(d.params, d.material, d.eye),
                material: d.params.bool("use_material").then_some(d.material),
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "blinn_phong",
        phong_info("per-pixel Blinn-Phong: ks (N·H)^n"),
        |d| {
            let fs = PhongFs::<true> {
                p: PhongParams::new(d.params, d.material, d.eye),
                material: d.params.bool("use_material").then_some(d.material),
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "vertex_color",
        ProgramInfo::new("the interpolated vertex colour"),
        |d| d.draw(&VertexColorFs),
    );
    r.register_fragment(
        "edges",
        ProgramInfo::new("a constant edge colour (silhouette passes)")
            .param("edge_color", ParamType::Color),
        |d| {
            let color = d.params.vec4("edge_color");
            d.draw(&SolidColor { color })
        },
    );
    r.register_fragment(
        "gooch",
        ProgramInfo::new("Gooch warm/cool shading: lerp(cool, warm, 0.5 (L·N + 1))")
            .param("warm", ParamType::Color)
            .param("cool", ParamType::Color)
            .param("alpha", ParamType::Float)
            .param("beta", ParamType::Float)
            .param("light_direction", ParamType::Vec3),
        |d| {
            let kd = d.material.base_color.truncate();
            let fs = GoochFs {
                to_light: -d.params.vec3("light_direction").normalize_or(Vec3::NEG_Y),
                cool: d.params.vec3("cool") + kd * d.params.float("alpha"),
                warm: d.params.vec3("warm") + kd * d.params.float("beta"),
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "uber",
        surface_info("übershader: one compiled variant per combination of material switches"),
        |d| {
            let env = uses_env(d);
            let key = d.variants.select(d.material_index, d.material, env);
            draw_uber(d, key)
        },
    );
    r.register_fragment(
        "dynamic",
        surface_info("the übershader's source with run-time switches and light-type branches"),
        |d| {
            let flags = crate::variants::material_flags(d.material, uses_env(d));
            let fs = DynamicFs {
                inputs: surface_inputs(d)?,
                flags,
                lights: d.lights,
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "ambient",
        surface_info("ambient, emission and reflection only (depth pass of multi-pass lighting)"),
        |d| {
            let flags = crate::variants::material_flags(d.material, uses_env(d));
            let fs = AmbientFs {
                inputs: surface_inputs(d)?,
                flags,
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "one_light",
        surface_info("one light's contribution (for_each = \"light\" passes, blended ONE, ONE)"),
        |d| {
            let Some(light) = d.light.and_then(|i| d.lights.get(i)).copied() else {
                return Ok(DrawStats::default());
            };
            let flags = crate::variants::material_flags(d.material, uses_env(d));
            let fs = OneLightFs {
                inputs: surface_inputs(d)?,
                flags,
                light,
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "gbuffer",
        surface_info(
            "deferred shading, pass 1: constant lighting + diffuse, normal, position, specular",
        )
        .outputs(5),
        |d| {
            let flags = crate::variants::material_flags(d.material, uses_env(d));
            let fs = GBufferFs {
                inputs: surface_inputs(d)?,
                flags,
            };
            d.draw(&fs)
        },
    );
    r.register_fragment(
        "deferred_lighting",
        ProgramInfo::new("deferred shading, pass 2: every light from the G-buffers (diffuse, normal, position, specular)").inputs(4),
        |d| {
            let g = [d.color_input(0)?, d.color_input(1)?, d.color_input(2)?, d.color_input(3)?];
            let fs = DeferredLightingFs {
                gbuffer: g,
                lights: LightsByType::split(d.lights),
                eye: d.eye,
            };
            d.draw(&fs)
        },
    );
    r.register_vertex(
        "light_view",
        ProgramInfo::new(
            "positions into the clip space of the pass's shadow view (for_each = \"shadow_view\")",
        ),
        |c: &VertexContext| shadow::LightViewVs {
            world: c.world,
            light_view_projection: c
                .shadow_view
                .map(|v| v.view_projection)
                .unwrap_or(Mat4::ZERO),
        },
    );
    let shadowed_info = |what: &str| {
        surface_info(what)
            .param("shadow_light", ParamType::Int)
            .param("shadow_bias", ParamType::Float)
            .param("pcf", ParamType::Bool)
            .inputs(1)
    };
    r.register_fragment(
        "shadowed",
        shadowed_info("the surface model with a shadow atlas: points a light's view hides get constant light only for it (PCF)")
            .param("pcf_radius", ParamType::Int),
        |d| {
            let filter = shadow::ShadowFilter::Pcf {
                radius: d.params.int("pcf_radius"),
            };
            draw_shadowed(d, filter)
        },
    );
    r.register_fragment(
        "shadowed_pcss",
        shadowed_info("the surface model with percentage-closer soft shadows: blocker search, penumbra from the light's size, PCF of that width")
            .param("light_size", ParamType::Float),
        |d| {
            let filter = shadow::ShadowFilter::Pcss {
                light_size: d.params.float("light_size"),
            };
            draw_shadowed(d, filter)
        },
    );
}

/// Draws with [`shadow::ShadowedFs`] over the shadow atlas in input slot 0.
fn draw_shadowed(d: &mut PassDraw, filter: shadow::ShadowFilter) -> Result<DrawStats> {
    let flags = crate::variants::material_flags(d.material, uses_env(d));
    let map = d.depth_input(0)?;
    let views = shadow::shadow_views(
        d.lights,
        d.scene_bounds,
        shadow::shadow_caster(d.params),
        (map.width(), map.height()),
    );
    let shadow = Some(shadow::ShadowAtlas::new(
        map,
        &views,
        d.lights.len(),
        d.params.float("shadow_bias"),
        filter,
        shadow::shadow_sampler(d.params.bool("pcf")),
    ));
    let fs = shadow::ShadowedFs {
        inputs: surface_inputs(d)?,
        flags,
        lights: d.lights,
        shadow,
    };
    d.draw(&fs)
}
