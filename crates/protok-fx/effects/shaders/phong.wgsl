// Phong and Blinn-Phong in WGSL: the same formulas as the Rust programs `phong` and
// `blinn_phong` (protok-fx/src/programs), in the same order of operations.
//
// Uniform fields are bound by name: the effect's parameters (phong_light.fxh.toml) and the
// built-ins (world, normal_matrix, view_projection, eye, base_color, ...).

struct Params {
    // The standard vertex transform.
    world: mat4x4<f32>,
    normal_matrix: mat3x3<f32>,
    view_projection: mat4x4<f32>,
    eye: vec3<f32>,
    // The material.
    ambient_color: vec3<f32>,
    diffuse_color: vec3<f32>,
    specular_color: vec3<f32>,
    shininess: f32,
    use_material: u32,
    base_color: vec4<f32>,
    has_base_color_texture: u32,
    base_color_uv_scale: vec2<f32>,
    base_color_uv_offset: vec2<f32>,
    base_color_uv_rotation: f32,
    // The light: 0 directional, 1 point, 2 spot.
    light_type: i32,
    light_position: vec3<f32>,
    light_direction: vec3<f32>,
    light_color: vec3<f32>,
    light_intensity: f32,
    attenuation: vec3<f32>,
    spot_inner: f32,
    spot_outer: f32,
};

@group(0) @binding(0) var<uniform> u: Params;
@group(0) @binding(1) var base_color_texture: texture_2d<f32>;
@group(0) @binding(2) var base_color_sampler: sampler;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
) -> Varyings {
    let w = u.world * vec4<f32>(pos, 1.0);
    let m3 = mat3x3<f32>(u.world[0].xyz, u.world[1].xyz, u.world[2].xyz);
    var o: Varyings;
    o.clip = u.view_projection * w;
    o.world = w.xyz;
    o.normal = u.normal_matrix * normal;
    o.tangent = vec4<f32>(m3 * tangent.xyz, tangent.w);
    o.uv0 = uv0;
    o.uv1 = uv1;
    o.color = color;
    return o;
}

// glam's normalize_or: v / |v|, or the fallback where that is not finite.
fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let r = 1.0 / sqrt(dot(v, v));
    return select(fallback, v * r, r > 0.0 && r <= 3.4e38);
}

// The direction toward the light and the light arriving at p.
fn incident(p: vec3<f32>) -> array<vec3<f32>, 2> {
    let direction = normalize_or(u.light_direction, vec3<f32>(0.0, -1.0, 0.0));
    let color = u.light_color * u.light_intensity;
    if u.light_type == 0 {
        return array<vec3<f32>, 2>(-direction, color);
    }
    let to = u.light_position - p;
    let d = length(to);
    let dir = to / max(d, 1e-8);
    let a = u.attenuation;
    var k = 1.0 / max(a.x + a.y * d + a.z * d * d, 1e-6);
    if u.light_type == 2 {
        let cos_inner = cos(radians(u.spot_inner));
        let cos_outer = cos(radians(u.spot_outer));
        let cd = dot(direction, -dir);
        k *= clamp((cd - cos_outer) / max(cos_inner - cos_outer, 1e-4), 0.0, 1.0);
    }
    return array<vec3<f32>, 2>(dir, color * k);
}

fn uv_transform(uv: vec2<f32>) -> vec2<f32> {
    let s = uv * u.base_color_uv_scale;
    let sn = sin(u.base_color_uv_rotation);
    let cs = cos(u.base_color_uv_rotation);
    return vec2<f32>(cs * s.x + sn * s.y, -sn * s.x + cs * s.y) + u.base_color_uv_offset;
}

// The diffuse colour: the parameter, times the material's colour and texture.
fn diffuse(uv0: vec2<f32>) -> vec3<f32> {
    var kd = u.diffuse_color;
    if u.use_material != 0u {
        kd *= u.base_color.xyz;
        if u.has_base_color_texture != 0u {
            kd *= textureSample(base_color_texture, base_color_sampler, uv_transform(uv0)).xyz;
        }
    }
    return kd;
}

fn two_sided(n: vec3<f32>, front: bool) -> vec3<f32> {
    let m = normalize_or(n, vec3<f32>(0.0));
    return select(-m, m, front);
}

// ambient kd + (kd (N.L) + ks spec) E
fn shade(world: vec3<f32>, n: vec3<f32>, kd: vec3<f32>, blinn: bool) -> vec3<f32> {
    let view = normalize_or(u.eye - world, vec3<f32>(0.0));
    let light = incident(world);
    let l = light[0];
    let ndl = dot(n, l);
    var spec = 0.0;
    var lit = 0.0;
    if ndl > 0.0 {
        lit = ndl;
        let sh = max(u.shininess, 0.0);
        if blinn {
            let h = normalize_or(l + view, vec3<f32>(0.0));
            spec = pow(max(dot(n, h), 0.0), sh);
        } else {
            let r = 2.0 * ndl * n - l;
            spec = pow(max(dot(r, view), 0.0), sh);
        }
    }
    return u.ambient_color * kd + (kd * lit + u.specular_color * spec) * light[1];
}

@fragment
fn fs_phong(in: Varyings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let kd = diffuse(in.uv0);
    return vec4<f32>(shade(in.world, two_sided(in.normal, front), kd, false), 1.0);
}

@fragment
fn fs_blinn(in: Varyings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let kd = diffuse(in.uv0);
    return vec4<f32>(shade(in.world, two_sided(in.normal, front), kd, true), 1.0);
}
