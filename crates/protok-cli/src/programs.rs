//! Shader programs and assets shared by the benchmarks and trace replay.
use protok::glam::{DMat4, Mat4, Vec2, Vec3, Vec4};
use protok::{
    ColorFormat, CompareFunction, Filter, Fragment, FragmentShader, MipLevel, Quad, Sampler,
    TexelSource, Texture, Varyings, VertexIds, VertexOutput, VertexShader, Wrap,
};
use std::marker::PhantomData;
use wide::f32x4;

/// Vertex with a clip-space (or object-space) position, a colour and a texture coordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ColorVertex {
    /// Position (w included).
    pub pos: Vec4,
    /// RGBA colour.
    pub color: Vec4,
    /// Texture coordinate.
    pub uv: Vec2,
}

/// Interpolated colour and texture coordinate.
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct ColorUv {
    /// Colour (perspective-correct).
    pub color: Vec4,
    /// Texture coordinate.
    pub uv: Vec2,
}

/// The fixed program of the trace format, vertex half: position passes through.
pub struct PassThrough;

impl VertexShader for PassThrough {
    type Vertex = ColorVertex;
    type Varyings = ColorUv;
    #[inline(always)]
    fn shade(&self, v: &ColorVertex, _: VertexIds) -> VertexOutput<ColorUv> {
        VertexOutput::new(
            v.pos,
            ColorUv {
                color: v.color,
                uv: v.uv,
            },
        )
    }
}

/// The fixed program of the trace format, fragment half: `colour * texture(tex, uv)` or
/// `colour`.
pub struct ColorTimesTexture<'a> {
    /// Texture and sampler, when the draw has a texture.
    pub texture: Option<(&'a Texture, Sampler)>,
}

impl FragmentShader for ColorTimesTexture<'_> {
    type Varyings = ColorUv;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, f: &Fragment<ColorUv>) -> Option<Vec4> {
        let c = f.varyings().color;
        Some(match &self.texture {
            Some((t, s)) => c * f.texture(s, *t, |v| v.uv),
            None => c,
        })
    }
}

/// `checker(size, cell, c0, c1)`: `c0` where `(x / cell + y / cell)` is even.
pub fn checker_rgba8(size: u32, cell: u32, c0: [u8; 4], c1: [u8; 4]) -> Vec<u8> {
    let mut v = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            v.extend_from_slice(if (x / cell + y / cell).is_multiple_of(2) {
                &c0
            } else {
                &c1
            });
        }
    }
    v
}

/// The integer mip chain of the trace and benchmark conventions: level n+1 per channel is
/// `(a + b + c + d + 2) / 4` over each 2x2 block (blocks of 2 or 1 texels once a side is 1),
/// down to 1x1. Power-of-two sizes only.
pub fn integer_mip_chain(width: u32, height: u32, rgba: Vec<u8>) -> Result<Vec<MipLevel>, String> {
    if !width.is_power_of_two() || !height.is_power_of_two() {
        return Err(format!(
            "mipmaps need power-of-two sizes, the texture is {width}x{height}"
        ));
    }
    let mut levels = vec![MipLevel::new(width, height, rgba)];
    loop {
        let l = levels.last().expect("at least one level");
        if l.width == 1 && l.height == 1 {
            break;
        }
        let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
        let (bx, by) = (
            if l.width > 1 { 2 } else { 1 },
            if l.height > 1 { 2 } else { 1 },
        );
        let k = bx * by;
        let mut data = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                for c in 0..4 {
                    let mut sum = 0u32;
                    for dy in 0..by {
                        for dx in 0..bx {
                            let sx = x * bx + dx;
                            let sy = y * by + dy;
                            sum += l.data[((sy * l.width + sx) * 4 + c) as usize] as u32;
                        }
                    }
                    data[((y * w + x) * 4 + c) as usize] = ((sum * 4 / k + 2) / 4) as u8;
                }
            }
        }
        levels.push(MipLevel::new(w, h, data));
    }
    Ok(levels)
}

/// `checker(1024, 64, white, (32, 96, 200))` with its integer chain: the benchmark texture.
pub fn bench_checker() -> Texture {
    let img = checker_rgba8(1024, 64, [255, 255, 255, 255], [32, 96, 200, 255]);
    let levels = integer_mip_chain(1024, 1024, img).expect("1024 is a power of two");
    Texture::from_levels(ColorFormat::Rgba8Unorm, levels).expect("valid chain")
}

/// Converts a float64 matrix to the float32 one a GPU would receive.
pub fn to_f32(m: DMat4) -> Mat4 {
    m.as_mat4()
}

/// Position, normal and texture coordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshVertex {
    /// Object-space position.
    pub pos: Vec3,
    /// Object-space normal.
    pub normal: Vec3,
    /// Texture coordinate.
    pub uv: Vec2,
}

/// The fragment program of [`PhongFs`] (without the shadow) in WGSL: the `phong_tex_wgsl`
/// workload. Varyings by location: 0 position, 1 normal, 2 uv (of [`PhongVaryings`]).
pub const PHONG_TEX_WGSL: &str = "
struct U { eye: vec3<f32>, light_dir: vec3<f32> };
@group(0) @binding(0) var<uniform> u: U;
@group(0) @binding(1) var albedo: texture_2d<f32>;
@group(0) @binding(2) var albedo_sampler: sampler;

@fragment
fn fs(@location(0) pos: vec3<f32>, @location(1) nrm: vec3<f32>, @location(2) uv: vec2<f32>)
    -> @location(0) vec4<f32> {
    let n = normalize(nrm);
    let view = normalize(u.eye - pos);
    let l = u.light_dir;
    let h = normalize(l + view);
    let ndl = max(dot(n, l), 0.0);
    var spec = 0.0;
    if ndl > 0.0 {
        spec = pow(max(dot(n, h), 0.0), 32.0);
    }
    let c = textureSample(albedo, albedo_sampler, uv);
    let rgb = c.xyz * (vec3<f32>(0.1) + ndl * vec3<f32>(1.0)) + spec * vec3<f32>(0.5);
    return vec4<f32>(rgb, 1.0);
}
";

/// Varyings of the Blinn-Phong benchmark program.
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct PhongVaryings {
    /// World position.
    pub pos: Vec3,
    /// World normal.
    pub normal: Vec3,
    /// Texture coordinate.
    pub uv: Vec2,
}

/// [`PhongVaryings`] plus the position in the shadow map's [0, 1]^3 space: the shadow
/// workload's camera pass.
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct ShadowedVaryings {
    /// World position.
    pub pos: Vec3,
    /// World normal.
    pub normal: Vec3,
    /// Texture coordinate.
    pub uv: Vec2,
    /// Position in the shadow map's [0, 1]^3 space.
    pub light_pos: Vec3,
}

/// What [`PhongFs`] reads from its varyings.
pub trait PhongInput: Varyings {
    /// Position, normal and texture coordinate.
    fn surface(&self) -> (Vec3, Vec3, Vec2);
    /// Whether the varyings carry a position in the shadow map's space (`light_pos` is
    /// then `Some` for every value).
    const SHADOWED: bool;
    /// The position in the shadow map's space, for shadowed varyings.
    fn light_pos(&self) -> Option<Vec3>;
}

impl PhongInput for PhongVaryings {
    const SHADOWED: bool = false;
    #[inline(always)]
    fn surface(&self) -> (Vec3, Vec3, Vec2) {
        (self.pos, self.normal, self.uv)
    }
    #[inline(always)]
    fn light_pos(&self) -> Option<Vec3> {
        None
    }
}

impl PhongInput for ShadowedVaryings {
    const SHADOWED: bool = true;
    #[inline(always)]
    fn surface(&self) -> (Vec3, Vec3, Vec2) {
        (self.pos, self.normal, self.uv)
    }
    #[inline(always)]
    fn light_pos(&self) -> Option<Vec3> {
        Some(self.light_pos)
    }
}

/// Vertex program: `H = mul(P, WVP)`, world = object space.
pub struct PhongVs {
    /// Model-view-projection.
    pub mvp: Mat4,
}

impl VertexShader for PhongVs {
    type Vertex = MeshVertex;
    type Varyings = PhongVaryings;
    #[inline(always)]
    fn shade(&self, v: &MeshVertex, _: VertexIds) -> VertexOutput<PhongVaryings> {
        VertexOutput::new(
            self.mvp * v.pos.extend(1.0),
            PhongVaryings {
                pos: v.pos,
                normal: v.normal,
                uv: v.uv,
            },
        )
    }
}

/// [`PhongVs`] plus the shadow-map coordinate `light * P`.
pub struct ShadowedPhongVs {
    /// Model-view-projection.
    pub mvp: Mat4,
    /// `T * LIGHT_VP` (NDC to [0, 1] times the light's view-projection).
    pub light: Mat4,
}

impl VertexShader for ShadowedPhongVs {
    type Vertex = MeshVertex;
    type Varyings = ShadowedVaryings;
    #[inline(always)]
    fn shade(&self, v: &MeshVertex, _: VertexIds) -> VertexOutput<ShadowedVaryings> {
        let p = v.pos.extend(1.0);
        VertexOutput::new(
            self.mvp * p,
            ShadowedVaryings {
                pos: v.pos,
                normal: v.normal,
                uv: v.uv,
                light_pos: (self.light * p).truncate(),
            },
        )
    }
}

/// Position only (`gl_Position = MVP * P`, no outputs): the vertex program of a depth pass.
pub struct PositionVs {
    /// Model-view-projection.
    pub mvp: Mat4,
}

impl VertexShader for PositionVs {
    type Vertex = MeshVertex;
    type Varyings = ();
    #[inline(always)]
    fn shade(&self, v: &MeshVertex, _: VertexIds) -> VertexOutput<()> {
        VertexOutput::new(self.mvp * v.pos.extend(1.0), ())
    }
}

/// The shadow workload's comparison sampler: `LEQUAL`, bilinear (the hardware 2x2 PCF),
/// clamped to the edge.
pub fn shadow_compare_sampler() -> Sampler {
    Sampler {
        min_filter: Filter::Linear,
        mag_filter: Filter::Linear,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        compare: Some(CompareFunction::LessEqual),
        ..Sampler::default()
    }
}

/// Blinn-Phong with one directional light, a texture for albedo and an optional shadow map
/// (the shadow workload; used with [`ShadowedVaryings`]).
pub struct PhongFs<'a, S: TexelSource, V = PhongVaryings> {
    /// Albedo texture.
    pub albedo: &'a Texture,
    /// Its sampler (trilinear).
    pub sampler: Sampler,
    /// Eye position.
    pub eye: Vec3,
    /// Direction toward the light (normalised).
    pub light_dir: Vec3,
    /// Shadow map and its comparison sampler, with the depth bias subtracted from z.
    pub shadow: Option<(&'a S, Sampler, f32)>,
    /// The varyings read.
    pub varyings: PhantomData<fn() -> V>,
}

impl<S: TexelSource, V: PhongInput> PhongFs<'_, S, V> {
    /// The shadow term at a point of the shadow map's space (1 = lit).
    #[inline(always)]
    fn lit(&self, light_pos: Option<Vec3>) -> f32 {
        match (&self.shadow, light_pos) {
            (Some((map, s, bias)), Some(p)) => {
                s.sample_compare(*map, Vec2::new(p.x, p.y), p.z - bias)
            }
            _ => 1.0,
        }
    }

    /// [`Self::lit`] of the four lanes of a quad (the helpers' too: their colours are never
    /// written, and a copy of only the live lanes cost a branch per lane): one
    /// [`Sampler::sample_compare_quad`] of the positions by component (`Quad::lanes`).
    #[inline(always)]
    fn lit_quad(&self, quad: &Quad<V>) -> [f32; 4] {
        let (Some((map, s, bias)), true) = (&self.shadow, V::SHADOWED) else {
            return [1.0; 4];
        };
        // Written out rather than `array::map`, which the compiler left as a call copying
        // the lanes through the stack (3.9% of the shadow workload, with store-forwarding
        // stalls).
        let [x, y, z] = quad.lanes(|v| v.light_pos().unwrap_or(Vec3::ZERO));
        let uv = |l: usize| Vec2::new(x[l], y[l]);
        let z = |l: usize| z[l] - bias;
        s.sample_compare_quad(*map, [uv(0), uv(1), uv(2), uv(3)], [z(0), z(1), z(2), z(3)])
    }
}

impl<S: TexelSource, V: PhongInput> FragmentShader for PhongFs<'_, S, V> {
    type Varyings = V;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    // The shadow map's coordinates by component (`Quad::lanes`, in `lit_quad`).
    const QUAD_SOURCE: bool = V::SHADOWED;

    /// One fragment: the reference form of the program, which [`Self::shade_quad`] runs
    /// four lanes at a time.
    #[inline(always)]
    fn shade(&self, f: &Fragment<V>) -> Option<Vec4> {
        let (pos, normal, _) = f.varyings().surface();
        let n = normal.normalize();
        let view = (self.eye - pos).normalize();
        let l = self.light_dir;
        let h = (l + view).normalize();
        let ndl = n.dot(l).max(0.0);
        let spec = if ndl > 0.0 {
            // x^32 by five squarings (the exponent is a constant, as a shader compiler sees it).
            n.dot(h).max(0.0).powi(32)
        } else {
            0.0
        };
        let lit = self.lit(f.varyings().light_pos());
        let albedo = f.texture(&self.sampler, self.albedo, |v| v.surface().2);
        let ambient = Vec3::splat(0.1);
        let rgb =
            albedo.truncate() * (ambient + lit * ndl * Vec3::ONE) + lit * spec * Vec3::splat(0.5);
        Some(rgb.extend(1.0))
    }

    /// The whole quad at once, as a shader compiler runs it: the vector arithmetic on the
    /// four lanes side by side (structure of arrays in `wide::f32x4`, one SSE operation per
    /// step) and the texture's λ once for the quad. Each lane performs the same IEEE
    /// operations in the same order as [`Self::shade`] (`max` keeps `f32::max`'s NaN rule),
    /// so the colours are the same bit for bit.
    #[inline(always)]
    fn shade_quad(&self, quad: &Quad<V>, live: u8) -> [Option<Vec4>; 4] {
        // The texture first: sampled after the lighting, with the lighting's values live
        // across it, phong_tex took 11% longer (a library-only driver, 1 thread: 89.9
        // against 80.9 ms a frame, the same pixels).
        // With the interpolation's source (the shadowed varyings): the texture coordinates,
        // position and normal by component (`Quad::lanes`), instead of transposing the lanes'
        // varyings. The same colours either way.
        let (albedo, n, view) = if Self::QUAD_SOURCE {
            let albedo = Fragment::new(quad, 0).texture_quad_at(
                &self.sampler,
                self.albedo,
                quad.lanes(|v| v.surface().2),
            );
            let n = V3x4::by(quad.lanes(|v| v.surface().1)).normalize();
            let pos = V3x4::by(quad.lanes(|v| v.surface().0));
            (albedo, n, (V3x4::splat(self.eye) - pos).normalize())
        } else {
            let albedo =
                Fragment::new(quad, 0).texture_quad(&self.sampler, self.albedo, |v| v.surface().2);
            // Written out rather than `array::map`, which the compiler left as a call copying
            // the lanes through the stack (3.9% of the shadow workload, with store-forwarding
            // stalls).
            let lane = |k: usize| quad.varyings[k].surface();
            let surface = [lane(0), lane(1), lane(2), lane(3)];
            let n = V3x4::of(surface.map(|s| s.1)).normalize();
            let view = (V3x4::splat(self.eye) - V3x4::of(surface.map(|s| s.0))).normalize();
            (albedo, n, view)
        };
        let l = V3x4::splat(self.light_dir);
        let h = (l + view).normalize();
        let zero = f32x4::ZERO;
        let ndl = n.dot(l).max(zero);
        let mut spec = n.dot(h).max(zero);
        for _ in 0..5 {
            spec = spec * spec;
        }
        let spec = ndl.simd_gt(zero).select(spec, zero);
        let lit = f32x4::new(self.lit_quad(quad));
        // albedo * (ambient + lit * ndl * 1) + lit * spec * 0.5, per channel.
        let diffuse = f32x4::splat(0.1) + lit * ndl * f32x4::ONE;
        let specular = lit * spec * f32x4::HALF;
        let channel = |c: usize| (f32x4::new(albedo.map(|a| a[c])) * diffuse + specular).to_array();
        let (r, g, b) = (channel(0), channel(1), channel(2));
        let mut out = [None; 4];
        for (k, o) in out.iter_mut().enumerate() {
            if live & (1 << k) != 0 {
                *o = Some(Vec4::new(r[k], g[k], b[k], 1.0));
            }
        }
        out
    }
}

/// A `Vec3` per lane of a quad, stored by component.
#[derive(Clone, Copy, Debug)]
struct V3x4 {
    x: f32x4,
    y: f32x4,
    z: f32x4,
}

impl V3x4 {
    #[inline(always)]
    fn of(v: [Vec3; 4]) -> Self {
        V3x4 {
            x: f32x4::new(v.map(|v| v.x)),
            y: f32x4::new(v.map(|v| v.y)),
            z: f32x4::new(v.map(|v| v.z)),
        }
    }
    /// From [`Quad::lanes`]' components.
    #[inline(always)]
    fn by([x, y, z]: [[f32; 4]; 3]) -> Self {
        V3x4 {
            x: f32x4::new(x),
            y: f32x4::new(y),
            z: f32x4::new(z),
        }
    }
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        V3x4 {
            x: f32x4::splat(v.x),
            y: f32x4::splat(v.y),
            z: f32x4::splat(v.z),
        }
    }
    /// `Vec3::dot`: `(x*x') + (y*y') + (z*z')`.
    #[inline(always)]
    fn dot(self, o: Self) -> f32x4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// `Vec3::normalize`: times `1 / sqrt(dot(v, v))`.
    #[inline(always)]
    fn normalize(self) -> Self {
        let r = f32x4::ONE / self.dot(self).sqrt();
        V3x4 {
            x: self.x * r,
            y: self.y * r,
            z: self.z * r,
        }
    }
}

impl std::ops::Add for V3x4 {
    type Output = V3x4;
    #[inline(always)]
    fn add(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl std::ops::Sub for V3x4 {
    type Output = V3x4;
    #[inline(always)]
    fn sub(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protok::{DepthFormat, DepthStencilTarget, QuadSource, Varyings, Weights};

    /// A quad of shadowed varyings whose values follow a small pseudo-random walk: by seed,
    /// lanes given as they are (no source), lanes interpolated from three vertices at
    /// perspective weights, or from plane equations at pixel positions, as the rasterizer
    /// builds them (so that `Quad::lanes` reads the source, whose corners `store` keeps).
    fn quad(seed: u32, store: &mut [ShadowedVaryings; 3]) -> Quad<'_, ShadowedVaryings> {
        let mut s = seed.wrapping_mul(2_654_435_761).wrapping_add(12345);
        let mut r = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s % 20_000) as f32 / 10_000.0 - 1.0
        };
        let mut v3 = || Vec3::new(r(), r(), r());
        let base = ShadowedVaryings {
            pos: v3(),
            normal: v3(),
            uv: v3().truncate(),
            light_pos: v3() * 0.5 + Vec3::splat(0.5),
        };
        let mut step = || ShadowedVaryings {
            pos: v3() * 0.01,
            normal: v3() * 0.02,
            uv: v3().truncate() * 0.003,
            light_pos: v3() * 0.001,
        };
        let (step, step2) = (step(), step());
        let at = |i: f32, j: f32| ShadowedVaryings {
            pos: base.pos + step.pos * i + step2.pos * j,
            normal: base.normal + step.normal * i + step2.normal * j,
            uv: base.uv + step.uv * i + step2.uv * j,
            light_pos: base.light_pos + step.light_pos * i + step2.light_pos * j,
        };
        // The lanes, and the interpolation source they came from: the corners, whether
        // they are plane coefficients, and the lanes' weights or pixel positions.
        let (varyings, from) = match seed % 3 {
            0 => (
                [at(0.0, 0.0), at(1.0, 0.0), at(1.7, 0.3), at(2.9, 0.1)],
                None,
            ),
            1 => {
                let corners = [at(0.0, 0.0), at(3.0, 0.5), at(-1.0, 2.5)];
                let (wb, wc) = ([0.1, 0.4, 0.15, 0.45], [0.2, 0.25, 0.5, 0.55]);
                let lane = |l: usize| {
                    let w = Weights {
                        perspective: (wb[l], wc[l]),
                        linear: (0.0, 0.0),
                    };
                    Varyings::interpolate(&corners[0], &corners[1], &corners[2], &w)
                };
                let lanes = [lane(0), lane(1), lane(2), lane(3)];
                (lanes, Some((corners, false, [wb, wc])))
            }
            _ => {
                // Plane coefficients: the value at the origin and the steps along x and y.
                let corners = [base, step, step2];
                let (x, y) = ([6.0, 7.0, 6.0, 7.0], [9.0, 9.0, 8.0, 8.0]);
                let lane =
                    |l: usize| Varyings::plane(&corners[0], &corners[1], &corners[2], x[l], y[l]);
                let lanes = [lane(0), lane(1), lane(2), lane(3)];
                (lanes, Some((corners, true, [x, y])))
            }
        };
        let source = from.map(|(corners, planar, at)| {
            *store = corners;
            QuadSource {
                corners: &*store,
                planar,
                at,
            }
        });
        Quad {
            varyings,
            depth: [0.5; 4],
            inv_w: [1.0; 4],
            linear: [(0.0, 0.0); 4],
            vertex_inv_w: [1.0; 3],
            x: 0,
            y: 0,
            coverage: 15,
            lower_left: true,
            front_facing: true,
            primitive_id: 0,
            source,
        }
    }

    #[test]
    fn phong_quads_shade_as_their_fragments_do() {
        let tex = bench_checker();
        let mut map = DepthStencilTarget::new(64, 64, DepthFormat::D24UnormS8Uint).unwrap();
        map.clear_depth(0.5);
        let compare = shadow_compare_sampler();
        for shadow in [None, Some((&map, compare, 0.002))] {
            let fs = PhongFs {
                albedo: &tex,
                sampler: Sampler::TRILINEAR,
                eye: Vec3::new(0.0, 2.0, 6.0),
                light_dir: Vec3::new(1.0, 2.0, 1.0).normalize(),
                shadow,
                varyings: PhantomData::<fn() -> ShadowedVaryings>,
            };
            let (mut bright, mut dark) = (0, 0);
            for seed in 0..2000 {
                let mut store = [ShadowedVaryings::default(); 3];
                let q = quad(seed, &mut store);
                let live = (seed % 15 + 1) as u8;
                let all = fs.shade_quad(&q, live);
                for (l, out) in all.iter().enumerate() {
                    let expect = (live & (1 << l) != 0).then(|| {
                        fs.shade(&Fragment::new(&q, l))
                            .expect("the program never discards")
                    });
                    assert_eq!(*out, expect, "seed {seed}, lane {l}");
                    if let Some(c) = out {
                        if c.x > 0.2 {
                            bright += 1;
                        } else {
                            dark += 1;
                        }
                    }
                }
            }
            // Lit and unlit (back-facing or shadowed) lanes both occur.
            assert!(bright > 100 && dark > 100, "{bright} bright, {dark} dark");
        }
    }
}
