//! Shadow maps: pass 1 renders depth from each shadow-casting light into a shadow atlas (a
//! depth target divided into square tiles, no fragment colour work); pass 2 shades from the
//! camera and compares each point's light-space depth with its tile: farther than the stored
//! depth (minus a bias) means in shadow, and a shadowed point gets the constant light only
//! (ambient, emission, reflection) for that light.
//!
//! Views: a directional light has one orthographic view fitted to the scene's bounds; a
//! spot light one perspective view over its cone; a point light a cube shadow map, six 90°
//! perspective views (+X, -X, +Y, -Y, +Z, -Z), of which a point reads the face its direction
//! from the light picks by the largest component (the cube-map rule). Bias: the shadow pass's
//! slope-scaled depth bias (pipeline state in the effect file) plus a constant subtracted
//! before comparing (`shadow_bias`). Filtering: the comparison sampler's 2x2 bilinear PCF,
//! averaged over a `(2 pcf_radius + 1)²` kernel of texel offsets kept inside the tile; or
//! percentage-closer soft shadows (PCSS): a blocker search gives the mean occluder distance,
//! the penumbra grows with `light_size (receiver - blocker) / blocker`, and the PCF kernel
//! takes the penumbra's width.
use crate::lighting::{blinn_phong, Light, LightType};
use crate::registry::VertexStage;
use crate::variants::{eval_surface, SurfaceInputs};
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{
    CompareFunction, DepthStencilTarget, Filter, Fragment, FragmentShader, Sampler, VertexIds,
    VertexOutput, Viewport, Wrap,
};
use protok_scene::render::{StdVaryings, StdVertex};

/// The world-to-clip matrix of a light's shadow map: orthographic and fitted to the bounds
/// for a directional light, perspective over the cone for a spot light, `None` for a point
/// light (see [`cube_face_view_projection`]).
pub fn light_view_projection(light: &Light, bounds: (Vec3, Vec3)) -> Option<Mat4> {
    (light.kind != LightType::Point).then(|| frustum(light, bounds, 0).view_projection)
}

/// One shadow frustum of a light: its matrix, depth range and half width.
struct Frustum {
    view_projection: Mat4,
    near: f32,
    far: f32,
    /// World units (orthographic) or the tangent of half the field of view (perspective).
    half_extent: f32,
}

/// The frustum of a light's shadow view: orthographic and fitted to the bounds for a
/// directional light, perspective over the cone for a spot light, cube face `face` of a
/// point light.
fn frustum(light: &Light, bounds: (Vec3, Vec3), face: usize) -> Frustum {
    let (lo, hi) = bounds;
    let dir = light.direction.normalize_or(Vec3::NEG_Y);
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    match light.kind {
        LightType::Directional => {
            let centre = (lo + hi) * 0.5;
            let radius = ((hi - lo).length() * 0.5).max(1e-3);
            let (near, far) = (radius * 0.5, radius * 3.5);
            let view = Mat4::look_at_rh(centre - dir * (radius * 2.0), centre, up);
            Frustum {
                view_projection: Mat4::orthographic_rh(-radius, radius, -radius, radius, near, far)
                    * view,
                near,
                far,
                half_extent: radius,
            }
        }
        LightType::Spot => {
            let (near, far) = local_depth_range(light, bounds);
            let view = Mat4::look_at_rh(light.position, light.position + dir, up);
            let fov = (2.0 * light.cos_outer.clamp(-1.0, 1.0).acos()).clamp(0.1, 3.0);
            Frustum {
                view_projection: Mat4::perspective_rh(fov, 1.0, near, far) * view,
                near,
                far,
                half_extent: (fov * 0.5).tan(),
            }
        }
        LightType::Point => {
            let (near, far) = local_depth_range(light, bounds);
            let (dir, up) = CUBE_FACES[face % 6];
            Frustum {
                view_projection: Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, near, far)
                    * Mat4::look_at_rh(light.position, light.position + dir, up),
                near,
                far,
                half_extent: 1.0,
            }
        }
    }
}

/// Near and far distances of a point or spot light's shadow views: far reaches the farthest
/// corner of the scene's bounds (or the light's range, when shorter).
fn local_depth_range(light: &Light, (lo, hi): (Vec3, Vec3)) -> (f32, f32) {
    let mut far: f32 = 1e-3;
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        far = far.max((c - light.position).length());
    }
    if light.range.is_finite() && light.range > 0.0 {
        far = far.min(light.range);
    }
    let far = far.max(0.2);
    ((far * 1e-3).max(0.05).min(far * 0.5), far)
}

/// Look direction and up vector of cube face `face` (+X, -X, +Y, -Y, +Z, -Z).
pub const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// The cube face a direction falls on: the largest component and its sign.
#[inline]
pub fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    }
}

/// World-to-clip matrix of face `face` of a point light's cube shadow map: a 90° square
/// frustum from the light along the face's axis.
pub fn cube_face_view_projection(light: &Light, bounds: (Vec3, Vec3), face: usize) -> Mat4 {
    frustum(
        &Light {
            kind: LightType::Point,
            ..*light
        },
        bounds,
        face,
    )
    .view_projection
}

/// One view a shadow map is rendered from: a light (and a cube face of a point light), its
/// matrix, and its square tile in the shadow atlas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowView {
    /// Index of the light in the sorted light list.
    pub light: usize,
    /// Cube face (0..6) of a point light, 0 otherwise.
    pub face: usize,
    /// World to the view's clip space.
    pub view_projection: Mat4,
    /// Left and top texel of the tile.
    pub origin: (u32, u32),
    /// Side of the tile in texels.
    pub size: u32,
    /// Near and far distance (perspective views) or depth range (orthographic).
    pub near: f32,
    /// See `near`.
    pub far: f32,
    /// Perspective (spot, point) or orthographic (directional).
    pub perspective: bool,
    /// Half the view's width: world units (orthographic) or per unit of distance, the
    /// tangent of half the field of view (perspective).
    pub half_extent: f32,
}

impl ShadowView {
    /// The viewport that renders this view into its tile.
    pub fn viewport(&self) -> Viewport {
        Viewport {
            x: self.origin.0 as f32,
            y: self.origin.1 as f32,
            width: self.size as f32,
            height: self.size as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }
    }
    /// Distance from the light plane (orthographic) or the light (perspective) of NDC depth `z`.
    #[inline]
    pub fn linear_depth(&self, z: f32) -> f32 {
        if self.perspective {
            self.far * self.near / (self.far - z * (self.far - self.near))
        } else {
            self.near + z * (self.far - self.near)
        }
    }
}

/// The shadow views of `lights` (every light when `only` is `None`, else that one) laid out
/// on a grid of square tiles in an atlas of `atlas` texels: one view per directional or spot
/// light, six per point light, in light order. The shadow pass (`for_each = "shadow_view"`)
/// renders one repetition per view; the shading pass finds each light's views here again.
///
/// ```
/// use glam::Vec3;
/// use protok_fx::lighting::{Light, LightType};
/// use protok_fx::programs::shadow::shadow_views;
/// let point = Light { kind: LightType::Point, radiance: Vec3::ONE, position: Vec3::Y,
///     direction: Vec3::NEG_Y, range: f32::INFINITY, cos_inner: 1.0, cos_outer: 0.0 };
/// let views = shadow_views(&[point], (Vec3::splat(-1.0), Vec3::ONE), None, (3072, 2048));
/// assert_eq!(views.len(), 6); // a cube: 3 x 2 tiles of 1024
/// assert_eq!((views[5].origin, views[5].size), ((2048, 1024), 1024));
/// ```
pub fn shadow_views(
    lights: &[Light],
    bounds: (Vec3, Vec3),
    only: Option<usize>,
    atlas: (u32, u32),
) -> Vec<ShadowView> {
    let mut views = Vec::new();
    for (i, l) in lights.iter().enumerate() {
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let faces = if l.kind == LightType::Point { 6 } else { 1 };
        for face in 0..faces {
            let f = frustum(l, bounds, face);
            views.push(ShadowView {
                light: i,
                face,
                view_projection: f.view_projection,
                origin: (0, 0),
                size: 0,
                near: f.near,
                far: f.far,
                perspective: l.kind != LightType::Directional,
                half_extent: f.half_extent,
            });
        }
    }
    let n = views.len() as u32;
    if n == 0 {
        return views;
    }
    // The grid with the largest square tiles that holds every view.
    let (mut best_cols, mut best) = (1, 0);
    for cols in 1..=n {
        let rows = n.div_ceil(cols);
        let size = (atlas.0 / cols).min(atlas.1 / rows);
        if size > best {
            (best_cols, best) = (cols, size);
        }
    }
    for (k, v) in views.iter_mut().enumerate() {
        let k = k as u32;
        v.origin = ((k % best_cols) * best, (k / best_cols) * best);
        v.size = best;
    }
    views
}

/// The light the `shadow_light` parameter selects (`None`: the parameter is absent or
/// negative, every light casts shadows).
pub fn shadow_caster(params: &crate::Params) -> Option<usize> {
    match params.get("shadow_light") {
        Some(crate::ParamValue::Int(i)) => usize::try_from(*i).ok(),
        _ => None,
    }
}

/// The shadow pass's vertex program: positions into the clip space of the pass
/// repetition's shadow view (`for_each = "shadow_view"`).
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

/// How a shadow atlas is filtered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadowFilter {
    /// Hard shadows: the sampler's comparison over a `(2 r + 1)²` kernel of texel offsets.
    Pcf {
        /// Kernel radius in texels (0 = the sampler's 2x2 only).
        radius: i32,
    },
    /// Percentage-closer soft shadows for an area light of this size (world units for
    /// spot and point lights; for directional lights the angle it subtends, in radians).
    Pcss {
        /// The light's size.
        light_size: f32,
    },
}

/// The shadow atlas of a frame: the depth target, its views, and how it is compared.
#[derive(Clone, Debug)]
pub struct ShadowAtlas<'a> {
    /// The depth target.
    pub map: &'a DepthStencilTarget,
    /// The views rendered into it ([`shadow_views`]).
    pub views: &'a [ShadowView],
    /// Per light, the index of its first view (`usize::MAX`: casts no shadow).
    first_view: Vec<usize>,
    /// Subtracted from the point's light depth before comparing.
    pub bias: f32,
    /// Filtering.
    pub filter: ShadowFilter,
    /// The comparison sampler.
    pub sampler: Sampler,
}

impl<'a> ShadowAtlas<'a> {
    /// The atlas of `views` (made by [`shadow_views`] for `lights` lights) in `map`.
    pub fn new(
        map: &'a DepthStencilTarget,
        views: &'a [ShadowView],
        lights: usize,
        bias: f32,
        filter: ShadowFilter,
        sampler: Sampler,
    ) -> Self {
        let mut first_view = vec![usize::MAX; lights];
        for (i, v) in views.iter().enumerate().rev() {
            if let Some(f) = first_view.get_mut(v.light) {
                *f = i;
            }
        }
        ShadowAtlas {
            map,
            views,
            first_view,
            bias,
            filter,
            sampler,
        }
    }

    /// Fraction of light `index` (`light`) reaching `world` (1 = lit, 0 = in shadow).
    #[inline]
    pub fn visibility(&self, index: usize, light: &Light, world: Vec3) -> f32 {
        let Some(&first) = self.first_view.get(index) else {
            return 1.0;
        };
        if first == usize::MAX {
            return 1.0;
        }
        let v = if light.kind == LightType::Point {
            self.views.get(first + cube_face(world - light.position))
        } else {
            self.views.get(first)
        };
        match v {
            Some(v) if v.light == index => self.view_visibility(v, world),
            _ => 1.0,
        }
    }

    fn view_visibility(&self, v: &ShadowView, world: Vec3) -> f32 {
        let p = v.view_projection * world.extend(1.0);
        if p.w <= 0.0 {
            return 1.0;
        }
        let ndc = p.truncate() / p.w;
        let uv = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) || ndc.z > 1.0 {
            return 1.0;
        }
        let z = ndc.z - self.bias;
        let (w, h) = (self.map.width() as f32, self.map.height() as f32);
        let size = v.size as f32;
        // Texel coordinates in the atlas, and the tile's texel centres to keep taps inside.
        let t = Vec2::new(v.origin.0 as f32, v.origin.1 as f32) + uv * size;
        let lo = Vec2::new(v.origin.0 as f32, v.origin.1 as f32) + 0.5;
        let hi = lo + (size - 1.0);
        let inv = Vec2::new(1.0 / w, 1.0 / h);
        let compare = |o: Vec2| {
            self.sampler
                .sample_compare(self.map, (t + o).clamp(lo, hi) * inv, z)
        };
        let kernel = |r: f32, n: i32| {
            let mut sum = 0.0;
            for j in -n..=n {
                for i in -n..=n {
                    sum += compare(Vec2::new(i as f32, j as f32) * (r / n.max(1) as f32));
                }
            }
            sum / ((2 * n + 1) * (2 * n + 1)) as f32
        };
        match self.filter {
            ShadowFilter::Pcf { radius } => {
                let r = radius.clamp(0, 8);
                kernel(r as f32, r)
            }
            ShadowFilter::Pcss { light_size } => {
                let d_r = v.linear_depth(ndc.z);
                // Texels per world unit across the view at the receiver's depth.
                let half = if v.perspective {
                    d_r * v.half_extent
                } else {
                    v.half_extent
                };
                let px = size / (2.0 * half.max(1e-6));
                // Blocker search over the light's footprint.
                let reach = if v.perspective {
                    light_size
                } else {
                    light_size * (d_r - v.near)
                };
                let search = (reach * px).clamp(1.0, 24.0);
                let (mut blockers, mut sum) = (0, 0.0);
                for j in -2..=2 {
                    for i in -2..=2 {
                        let q = (t + Vec2::new(i as f32, j as f32) * (search * 0.5)).clamp(lo, hi);
                        let d = self.map.depth_clamped(q.x as i32, q.y as i32);
                        if d < z {
                            blockers += 1;
                            sum += v.linear_depth(d);
                        }
                    }
                }
                if blockers == 0 {
                    return 1.0;
                }
                let d_b = sum / blockers as f32;
                let penumbra = if v.perspective {
                    light_size * (d_r - d_b) / d_b.max(1e-6)
                } else {
                    light_size * (d_r - d_b)
                };
                kernel((penumbra * px * 0.5).clamp(1.0, 24.0), 3)
            }
        }
    }
}

/// The surface model with a shadow atlas: for each light, points its view hides get the
/// constant light only.
pub struct ShadowedFs<'a> {
    /// Surface inputs.
    pub inputs: SurfaceInputs<'a>,
    /// Material switches.
    pub flags: u32,
    /// Lights (sorted by type).
    pub lights: &'a [Light],
    /// The shadow atlas.
    pub shadow: Option<ShadowAtlas<'a>>,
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
            if s.normal.dot(d) <= 0.0 || r == Vec3::ZERO {
                continue;
            }
            let k = match &self.shadow {
                Some(sm) => sm.visibility(i, l, p),
                None => 1.0,
            };
            if k > 0.0 {
                c += blinn_phong(&s, view, d, r) * k;
            }
        }
        Some(c.extend(s.alpha))
    }
}
