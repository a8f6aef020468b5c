//! Lights and the surface model every lighting program shares, so that the four many-light
//! strategies compute the same sums in the same order.
use glam::Vec3;
use protok_scene::render::{attenuation, shading_lights};
use protok_scene::scene::{Camera, LightKind, Scene};
use std::f32::consts::{FRAC_1_PI, PI};

/// A light's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LightType {
    /// Parallel rays.
    Directional,
    /// From a point.
    Point,
    /// A cone from a point.
    Spot,
}

/// A light as the lighting programs see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Type.
    pub kind: LightType,
    /// Colour times intensity.
    pub radiance: Vec3,
    /// Position (point, spot).
    pub position: Vec3,
    /// Direction of travel (directional, spot), normalised.
    pub direction: Vec3,
    /// Range (infinite = none).
    pub range: f32,
    /// Cosine of the spot's inner half angle.
    pub cos_inner: f32,
    /// Cosine of the spot's outer half angle.
    pub cos_outer: f32,
}

impl Light {
    /// The direction toward the light and the radiance arriving at `p`.
    #[inline(always)]
    pub fn incident(&self, p: Vec3) -> (Vec3, Vec3) {
        match self.kind {
            LightType::Directional => self.incident_directional(),
            LightType::Point => self.incident_point(p),
            LightType::Spot => self.incident_spot(p),
        }
    }
    /// [`Light::incident`] of a directional light.
    #[inline(always)]
    pub fn incident_directional(&self) -> (Vec3, Vec3) {
        (-self.direction, self.radiance)
    }
    /// [`Light::incident`] of a point light (glTF range falloff).
    #[inline(always)]
    pub fn incident_point(&self, p: Vec3) -> (Vec3, Vec3) {
        let to = self.position - p;
        let d = to.length();
        (to / d.max(1e-8), self.radiance * attenuation(d, self.range))
    }
    /// [`Light::incident`] of a spot light (smooth cone edge).
    #[inline(always)]
    pub fn incident_spot(&self, p: Vec3) -> (Vec3, Vec3) {
        let (dir, r) = self.incident_point(p);
        let cd = self.direction.dot(-dir);
        let t =
            ((cd - self.cos_outer) / (self.cos_inner - self.cos_outer).max(1e-4)).clamp(0.0, 1.0);
        (dir, r * (t * t))
    }
}

/// The scene's lights (or the default key light) for `camera`, sorted by type:
/// directional, point, spot (stable, so scene order is kept within a type).
pub fn scene_lights(scene: &Scene, camera: &Camera) -> Vec<Light> {
    let mut v: Vec<Light> = shading_lights(scene, camera)
        .iter()
        .map(|l| {
            let (kind, ci, co) = match l.kind {
                LightKind::Directional => (LightType::Directional, 1.0, 0.0),
                LightKind::Point => (LightType::Point, 1.0, 0.0),
                LightKind::Spot { inner, outer } => (LightType::Spot, inner.cos(), outer.cos()),
            };
            Light {
                kind,
                radiance: l.radiance,
                position: l.position,
                direction: l.direction,
                range: l.range,
                cos_inner: ci,
                cos_outer: co,
            }
        })
        .collect();
    v.sort_by_key(|l| l.kind);
    v
}

/// What the lighting model needs at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Surface {
    /// Diffuse albedo (linear).
    pub diffuse: Vec3,
    /// Specular colour at normal incidence.
    pub specular: Vec3,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Unit shading normal (world).
    pub normal: Vec3,
    /// Light that does not depend on the lights: ambient, emission, reflection.
    pub base: Vec3,
    /// Coverage (1 unless the material blends).
    pub alpha: f32,
}

/// Energy-normalised Blinn-Phong: `(kd/π + ks (n+8)/(8π) (N·H)^n) E (N·L)`.
#[inline(always)]
pub fn blinn_phong(s: &Surface, view: Vec3, to_light: Vec3, radiance: Vec3) -> Vec3 {
    let ndl = s.normal.dot(to_light);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let h = (to_light + view).normalize_or_zero();
    let norm = (s.shininess + 8.0) / (8.0 * PI);
    let spec = s.specular * norm * s.normal.dot(h).max(0.0).powf(s.shininess);
    (s.diffuse * FRAC_1_PI + spec) * radiance * ndl
}

/// Classic Phong: ambient + `kd (N·L) + ks (R·V)^n`, `R` the light reflected about `N`.
#[inline(always)]
pub fn phong_terms(n: Vec3, view: Vec3, to_light: Vec3, shininess: f32) -> (f32, f32) {
    let ndl = n.dot(to_light);
    if ndl <= 0.0 {
        return (0.0, 0.0);
    }
    let r = 2.0 * ndl * n - to_light;
    (ndl, r.dot(view).max(0.0).powf(shininess))
}

/// Blinn's variant: `ks (N·H)^n` with `H` halfway between light and view.
#[inline(always)]
pub fn blinn_phong_terms(n: Vec3, view: Vec3, to_light: Vec3, shininess: f32) -> (f32, f32) {
    let ndl = n.dot(to_light);
    if ndl <= 0.0 {
        return (0.0, 0.0);
    }
    let h = (to_light + view).normalize_or_zero();
    (ndl, n.dot(h).max(0.0).powf(shininess))
}

/// Gooch shading as the mission states it: `mixer = 0.5 (L·N + 1)`,
/// `lerp(cool, warm, mixer)`.
#[inline(always)]
pub fn gooch(n: Vec3, to_light: Vec3, cool: Vec3, warm: Vec3) -> Vec3 {
    let mixer = 0.5 * (to_light.dot(n) + 1.0);
    cool.lerp(warm, mixer)
}
