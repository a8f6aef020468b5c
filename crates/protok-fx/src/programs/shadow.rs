//! Shadow maps: pass 1 renders depth from the light into a depth target (no fragment colour
//! work); pass 2 shades from the camera and compares each point's light-space depth with the
//! map: farther than the stored depth (minus a bias) means in shadow, and a shadowed point
//! gets the constant light only (ambient, emission, reflection).
//!
//! Directional lights use an orthographic frustum fitted to the scene's bounds; spot lights
//! a perspective one along the cone. Bias: the shadow pass's slope-scaled depth bias (pipeline
//! state in the effect file) plus a constant subtracted before comparing (`shadow_bias`).
//! Filtering: the comparison sampler's 2x2 bilinear PCF, averaged over a
//! `(2 pcf_radius + 1)²` kernel of texel offsets.
use crate::lighting::{blinn_phong, Light, LightType};
use crate::registry::VertexStage;
use crate::variants::{eval_surface, SurfaceInputs};
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{
    CompareFunction, DepthStencilTarget, Filter, Fragment, FragmentShader, Sampler, VertexIds,
    VertexOutput, Wrap,
};
use protok_scene::render::{StdVaryings, StdVertex};

/// The world-to-clip matrix of a light's shadow map: orthographic and fitted to the bounds
/// for a directional light, perspective over the cone for a spot light, `None` for a point
/// light (a cube map's six faces).
pub fn light_view_projection(light: &Light, bounds: (Vec3, Vec3)) -> Option<Mat4> {
    let (lo, hi) = bounds;
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    let dir = light.direction.normalize_or(Vec3::NEG_Y);
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    match light.kind {
        LightType::Directional => {
            let eye = centre - dir * (radius * 2.0);
            let view = Mat4::look_at_rh(eye, centre, up);
            Some(
                Mat4::orthographic_rh(-radius, radius, -radius, radius, radius * 0.5, radius * 3.5)
                    * view,
            )
        }
        LightType::Spot => {
            let view = Mat4::look_at_rh(light.position, light.position + dir, up);
            let far = (light.position - centre).length() + radius;
            let fov = (2.0 * light.cos_outer.clamp(-1.0, 1.0).acos()).clamp(0.1, 3.0);
            Some(Mat4::perspective_rh(fov, 1.0, (far * 1e-3).max(0.05), far)).map(|p| p * view)
        }
        LightType::Point => None,
    }
}

/// The shadow pass's vertex program: positions into the light's clip space.
pub struct LightViewVs {
    /// Object to world.
    pub world: Mat4,
    /// World to the light's clip space.
    pub light_view_projection: Mat4,
}

impl VertexStage for LightViewVs {
    #[inline]
    fn shade(&self, v: &StdVertex, _: VertexIds) -> VertexOutput<StdVaryings> {
        let w = self.world * v.pos.extend(1.0);
        VertexOutput::new(
            self.light_view_projection * w,
            StdVaryings {
                world: w.truncate(),
                uv0: v.uv0,
                ..StdVaryings::default()
            },
        )
    }
}

/// The comparison sampler of the shadow pass: `z_ref <= stored` passes (lit), bilinear
/// (2x2 PCF) or nearest, clamped to the border (outside the map = lit).
pub fn shadow_sampler(filtered: bool) -> Sampler {
    let f = if filtered {
        Filter::Linear
    } else {
        Filter::Nearest
    };
    Sampler {
        min_filter: f,
        mag_filter: f,
        wrap_u: Wrap::ClampToBorder,
        wrap_v: Wrap::ClampToBorder,
        border: Vec4::ONE,
        compare: Some(CompareFunction::LessEqual),
        ..Sampler::NEAREST
    }
}

/// The shadow map of one light.
#[derive(Clone, Copy)]
pub struct ShadowMap<'a> {
    /// The depth target.
    pub map: &'a DepthStencilTarget,
    /// World to the light's clip space.
    pub light_view_projection: Mat4,
    /// Index of the light in the sorted light list.
    pub light: usize,
    /// Subtracted from the point's light depth before comparing.
    pub bias: f32,
    /// Kernel radius in texels (0 = the sampler's 2x2 only).
    pub pcf_radius: i32,
    /// The comparison sampler.
    pub sampler: Sampler,
}

impl ShadowMap<'_> {
    /// Fraction of the light reaching `world` (1 = lit, 0 = in shadow).
    #[inline]
    pub fn visibility(&self, world: Vec3) -> f32 {
        let p = self.light_view_projection * world.extend(1.0);
        if p.w <= 0.0 {
            return 1.0;
        }
        let ndc = p.truncate() / p.w;
        let uv = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) || ndc.z > 1.0 {
            return 1.0;
        }
        let z = ndc.z - self.bias;
        let texel = Vec2::new(
            1.0 / self.map.width() as f32,
            1.0 / self.map.height() as f32,
        );
        let r = self.pcf_radius.clamp(0, 8);
        let mut sum = 0.0;
        for j in -r..=r {
            for i in -r..=r {
                let o = Vec2::new(i as f32, j as f32) * texel;
                sum += self.sampler.sample_compare(self.map, uv + o, z);
            }
        }
        sum / ((2 * r + 1) * (2 * r + 1)) as f32
    }
}

/// The surface model with one light's shadow map: shadowed points get the constant light
/// only for that light.
pub struct ShadowedFs<'a> {
    /// Surface inputs.
    pub inputs: SurfaceInputs<'a>,
    /// Material switches.
    pub flags: u32,
    /// Lights (sorted by type).
    pub lights: &'a [Light],
    /// The shadow map, when the shadow light has one.
    pub shadow: Option<ShadowMap<'a>>,
}

impl FragmentShader for ShadowedFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let (s, view) = eval_surface(f, self.flags, &self.inputs)?;
        let p = f.varyings().world;
        let mut c = s.base;
        for (i, l) in self.lights.iter().enumerate() {
            let (d, r) = l.incident(p);
            let mut k = 1.0;
            if let Some(sm) = &self.shadow {
                if sm.light == i {
                    k = sm.visibility(p);
                }
            }
            if k > 0.0 {
                c += blinn_phong(&s, view, d, r) * k;
            }
        }
        Some(c.extend(s.alpha))
    }
}
