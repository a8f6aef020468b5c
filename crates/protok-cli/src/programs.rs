//! Shader programs and assets shared by the benchmarks and trace replay.
use protok::glam::{DMat4, Mat4, Vec2, Vec3, Vec4};
use protok::{
    ColorFormat, Fragment, FragmentShader, MipLevel, Sampler, TexelSource, Texture, Varyings,
    VertexIds, VertexOutput, VertexShader,
};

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
    /// Position in the shadow map's [0, 1]^3 space.
    pub light_pos: Vec3,
}

/// Vertex program: `H = mul(P, WVP)`, world = object space; plus the shadow-map coordinate.
pub struct PhongVs {
    /// Model-view-projection.
    pub mvp: Mat4,
    /// `T * LIGHT_VP` (NDC to [0, 1] times the light's view-projection).
    pub light: Mat4,
}

impl VertexShader for PhongVs {
    type Vertex = MeshVertex;
    type Varyings = PhongVaryings;
    #[inline(always)]
    fn shade(&self, v: &MeshVertex, _: VertexIds) -> VertexOutput<PhongVaryings> {
        let p = v.pos.extend(1.0);
        VertexOutput::new(
            self.mvp * p,
            PhongVaryings {
                pos: v.pos,
                normal: v.normal,
                uv: v.uv,
                light_pos: (self.light * p).truncate(),
            },
        )
    }
}

/// Blinn-Phong with one directional light, a texture for albedo and an optional shadow map
/// (the `phong_tex` and `shadow` workloads).
pub struct PhongFs<'a, S: TexelSource> {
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
}

impl<S: TexelSource> FragmentShader for PhongFs<'_, S> {
    type Varyings = PhongVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, f: &Fragment<PhongVaryings>) -> Option<Vec4> {
        let v = f.varyings();
        let n = v.normal.normalize();
        let view = (self.eye - v.pos).normalize();
        let l = self.light_dir;
        let h = (l + view).normalize();
        let ndl = n.dot(l).max(0.0);
        let spec = if ndl > 0.0 {
            // x^32 by five squarings (the exponent is a constant, as a shader compiler sees it).
            n.dot(h).max(0.0).powi(32)
        } else {
            0.0
        };
        let lit = match &self.shadow {
            Some((map, s, bias)) => s.sample_compare(
                *map,
                Vec2::new(v.light_pos.x, v.light_pos.y),
                v.light_pos.z - bias,
            ),
            None => 1.0,
        };
        let albedo = f.texture(&self.sampler, self.albedo, |v| v.uv);
        let ambient = Vec3::splat(0.1);
        let rgb =
            albedo.truncate() * (ambient + lit * ndl * Vec3::ONE) + lit * spec * Vec3::splat(0.5);
        Some(rgb.extend(1.0))
    }
}
