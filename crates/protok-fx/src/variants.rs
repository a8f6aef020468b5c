//! The übershader: one program family whose feature switches are compile-time constants,
//! so each combination is a separately compiled variant (the Rust analogue of preprocessor
//! switches and multiple compilation), and the same source run with the switches as
//! run-time values (dynamic branching).
//!
//! [`eval_surface`] is the one source. [`variant::<F>`](variant) calls it with a constant
//! `F`: the compiler removes the untaken branches, one machine-code copy per combination
//! ([`VARIANT_TABLE`]), and its light loops run per light type (no branch on the type
//! inside a loop); [`UberFs`] calls the selected variant per fragment. [`DynamicFs`] calls it with the material's switches read at
//! run time and branches on each light's type.
use crate::lighting::{blinn_phong, Light, LightType, Surface};
use glam::{Vec3, Vec4};
use protok::{Fragment, FragmentShader, Sampler, Texture};
use protok_scene::render::StdVaryings;
use protok_scene::scene::{AlphaMode, Material, TextureRef};
use std::collections::{BTreeMap, HashMap};

/// The feature switches.
pub mod flags {
    /// Diffuse (base colour) texture.
    pub const DIFFUSE_MAP: u32 = 1;
    /// Tangent-space normal map.
    pub const NORMAL_MAP: u32 = 2;
    /// Specular / gloss map (glTF metallic-roughness: roughness in G, metal in B).
    pub const SPECULAR_MAP: u32 = 4;
    /// Emission (constant and texture).
    pub const EMISSION: u32 = 8;
    /// Reflection of an environment cube map (metals).
    pub const ENV_MAP: u32 = 16;
    /// Alpha test (glTF MASK).
    pub const ALPHA_TEST: u32 = 32;
    /// Number of combinations (compiled variants).
    pub const VARIANTS: usize = 64;
    /// Names, bit order.
    pub const NAMES: [&str; 6] = [
        "diffuse_map",
        "normal_map",
        "specular_map",
        "emission",
        "env_map",
        "alpha_test",
    ];
}

/// The switches a material needs (`env`: the effect has an environment map).
pub fn material_flags(m: &Material, env: bool) -> u32 {
    use flags::*;
    let mut f = 0;
    if m.base_color_texture.is_some() {
        f |= DIFFUSE_MAP;
    }
    if m.normal_texture.is_some() {
        f |= NORMAL_MAP;
    }
    if m.metallic_roughness_texture.is_some() {
        f |= SPECULAR_MAP;
    }
    if m.emissive != Vec3::ZERO || m.emissive_texture.is_some() {
        f |= EMISSION;
    }
    if env && m.metallic > 0.0 {
        f |= ENV_MAP;
    }
    if matches!(m.alpha_mode, AlphaMode::Mask(_)) {
        f |= ALPHA_TEST;
    }
    f
}

/// A variant's switches as text: `diffuse_map+normal_map`, or `base`.
pub fn flag_names(key: u32) -> String {
    let v: Vec<&str> = (0..6)
        .filter(|b| key & (1 << b) != 0)
        .map(|b| flags::NAMES[b])
        .collect();
    if v.is_empty() {
        "base".into()
    } else {
        v.join("+")
    }
}

/// Inputs of the surface model besides the material.
#[derive(Clone, Copy)]
pub struct SurfaceInputs<'a> {
    /// The material.
    pub material: &'a Material,
    /// Ambient light.
    pub ambient: Vec3,
    /// The environment cube map.
    pub environment: &'a Texture,
    /// Its sampler.
    pub env_sampler: Sampler,
    /// Scale of the reflection.
    pub reflectivity: f32,
    /// Eye position.
    pub eye: Vec3,
}

#[inline(always)]
fn sample(f: &Fragment<StdVaryings>, t: &TextureRef) -> Vec4 {
    let set = t.uv_set;
    let tr = t.transform;
    f.texture(&t.sampler, &*t.texture, move |v| {
        tr.apply(if set == 1 { v.uv1 } else { v.uv0 })
    })
}

/// The surface at a fragment with switches `flags` (constant in a variant, a run-time
/// value in the dynamic program): `None` when the alpha test discards it. Also returns
/// the unit direction toward the eye.
#[inline(always)]
pub fn eval_surface(
    f: &Fragment<StdVaryings>,
    flags: u32,
    inp: &SurfaceInputs,
) -> Option<(Surface, Vec3)> {
    use flags::*;
    let m = inp.material;
    let v = f.varyings();
    let mut base = m.base_color * v.color;
    if flags & DIFFUSE_MAP != 0 {
        if let Some(t) = &m.base_color_texture {
            base *= sample(f, t);
        }
    }
    if flags & ALPHA_TEST != 0 {
        if let AlphaMode::Mask(cutoff) = m.alpha_mode {
            if base.w < cutoff {
                return None;
            }
        }
    }
    let mut n = v.normal.normalize_or_zero();
    if !f.front_facing() && m.double_sided {
        n = -n;
    }
    if flags & NORMAL_MAP != 0 {
        if let Some((t, scale)) = &m.normal_texture {
            let tan = v.tangent.truncate();
            let tan = (tan - n * n.dot(tan)).normalize_or_zero();
            if tan != Vec3::ZERO {
                let bit = n.cross(tan) * if v.tangent.w < 0.0 { -1.0 } else { 1.0 };
                let s = sample(f, t).truncate() * 2.0 - Vec3::ONE;
                n = (tan * (s.x * scale) + bit * (s.y * scale) + n * s.z).normalize_or_zero();
            }
        }
    }
    let (mut metallic, mut rough) = (m.metallic, m.roughness);
    if flags & SPECULAR_MAP != 0 {
        if let Some(t) = &m.metallic_roughness_texture {
            let s = sample(f, t);
            rough *= s.y;
            metallic *= s.z;
        }
    }
    let albedo = base.truncate();
    let diffuse = albedo * (1.0 - metallic);
    let specular = Vec3::splat(0.04).lerp(albedo, metallic);
    let a = (rough * rough).max(1e-3);
    let shininess = (2.0 / (a * a) - 2.0).clamp(1.0, 4096.0);
    let view = (inp.eye - v.world).normalize_or_zero();
    let mut light = inp.ambient * diffuse;
    if flags & EMISSION != 0 {
        let mut e = m.emissive;
        if let Some(t) = &m.emissive_texture {
            e *= sample(f, t).truncate();
        }
        light += e;
    }
    if flags & ENV_MAP != 0 {
        let eye = inp.eye;
        let r = f.texture_cube(&inp.env_sampler, inp.environment, move |v| {
            let i = v.world - eye;
            let nn = v.normal.normalize_or_zero();
            i - 2.0 * i.dot(nn) * nn
        });
        light += r.truncate() * specular * inp.reflectivity;
    }
    let alpha = if m.alpha_mode == AlphaMode::Blend {
        base.w
    } else {
        1.0
    };
    Some((
        Surface {
            diffuse,
            specular,
            shininess,
            normal: n,
            base: light,
            alpha,
        },
        view,
    ))
}

/// The lights split by type (the übershader's loops).
#[derive(Clone, Copy)]
pub struct LightsByType<'a> {
    /// Directional lights.
    pub directional: &'a [Light],
    /// Point lights.
    pub point: &'a [Light],
    /// Spot lights.
    pub spot: &'a [Light],
}

impl<'a> LightsByType<'a> {
    /// Splits a list sorted by type ([`crate::lighting::scene_lights`]).
    pub fn split(lights: &'a [Light]) -> LightsByType<'a> {
        let d = lights.partition_point(|l| l.kind < LightType::Point);
        let p = lights.partition_point(|l| l.kind < LightType::Spot);
        LightsByType {
            directional: &lights[..d],
            point: &lights[d..p],
            spot: &lights[p..],
        }
    }

    /// `acc` plus every light's Blinn-Phong contribution at `p`, added in the sorted order,
    /// one loop per type (no branch on the type inside a loop).
    #[inline(always)]
    pub fn shade(&self, s: &Surface, view: Vec3, p: Vec3, acc: Vec3) -> Vec3 {
        let mut c = acc;
        for l in self.directional {
            let (d, r) = l.incident_directional();
            c += blinn_phong(s, view, d, r);
        }
        for l in self.point {
            let (d, r) = l.incident_point(p);
            c += blinn_phong(s, view, d, r);
        }
        for l in self.spot {
            let (d, r) = l.incident_spot(p);
            c += blinn_phong(s, view, d, r);
        }
        c
    }
}

/// What every variant reads.
#[derive(Clone, Copy)]
pub struct UberState<'a> {
    /// Surface inputs.
    pub inputs: SurfaceInputs<'a>,
    /// Lights by type.
    pub lights: LightsByType<'a>,
}

/// A compiled variant: the fragment program with its switches fixed.
pub type VariantFn = fn(&UberState, &Fragment<StdVaryings>) -> Option<Vec4>;

/// Variant `F` (a combination of [`flags`]): `eval_surface` with constant switches, the
/// light loops per light type (no branch on the type inside a loop).
#[inline(never)]
pub fn variant<const F: u32>(s: &UberState, f: &Fragment<StdVaryings>) -> Option<Vec4> {
    let (surf, view) = eval_surface(f, F, &s.inputs)?;
    let c = s.lights.shade(&surf, view, f.varyings().world, surf.base);
    Some(c.extend(surf.alpha))
}

macro_rules! variant_table {
    ($($k:literal)*) => { [$(variant::<$k> as VariantFn),*] };
}

/// Every compiled variant, indexed by its switches.
pub const VARIANT_TABLE: [VariantFn; flags::VARIANTS] = variant_table!(
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31
    32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61
    62 63
);

/// The übershader as the rasterizer sees it: the selected variant, called per fragment
/// (like a GPU's bound shader binary). `ALPHA_TEST` tells the merge stage whether the
/// variant may discard.
pub struct UberFs<'a, const ALPHA_TEST: bool> {
    /// Inputs of the variant.
    pub state: UberState<'a>,
    /// The variant.
    pub variant: VariantFn,
}

impl<const ALPHA_TEST: bool> FragmentShader for UberFs<'_, ALPHA_TEST> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = ALPHA_TEST;
    #[inline(always)]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        (self.variant)(&self.state, f)
    }
}

/// The same model with run-time switches and a branch on each light's type.
pub struct DynamicFs<'a> {
    /// Surface inputs.
    pub inputs: SurfaceInputs<'a>,
    /// The switches (read from the material at run time).
    pub flags: u32,
    /// Lights.
    pub lights: &'a [Light],
}

impl FragmentShader for DynamicFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let (s, view) = eval_surface(f, self.flags, &self.inputs)?;
        let p = f.varyings().world;
        let mut c = s.base;
        for l in self.lights {
            let (d, r) = l.incident(p);
            c += blinn_phong(&s, view, d, r);
        }
        Some(c.extend(s.alpha))
    }
}

/// Which variant each material uses, chosen once and cached, and how often variants were
/// used and switched.
#[derive(Clone, Debug, Default)]
pub struct VariantCache {
    by_material: HashMap<(usize, bool), u32>,
    /// Draws per variant used.
    pub used: BTreeMap<u32, u64>,
    /// Selections answered from the cache.
    pub hits: u64,
    /// Selections computed from the material.
    pub misses: u64,
    /// Draws whose variant differed from the previous draw's.
    pub switches: u64,
    last: Option<u32>,
}

impl VariantCache {
    /// The variant of material `index` (`env`: the effect has an environment map).
    pub fn select(&mut self, index: usize, m: &Material, env: bool) -> u32 {
        let key = match self.by_material.get(&(index, env)) {
            Some(k) => {
                self.hits += 1;
                *k
            }
            None => {
                self.misses += 1;
                let k = material_flags(m, env);
                if index != usize::MAX {
                    self.by_material.insert((index, env), k);
                }
                k
            }
        };
        *self.used.entry(key).or_default() += 1;
        if self.last.is_some_and(|l| l != key) {
            self.switches += 1;
        }
        self.last = Some(key);
        key
    }

    /// Number of compiled variants.
    pub fn compiled(&self) -> usize {
        flags::VARIANTS
    }
}
