// Tangent-space normal mapping in WGSL: the Rust program `NormalMapFs`
// (protok-fx/src/texturing/bump.rs), in the same order of operations. The tangent frame is
// the interpolated vertex tangent (MikkTSpace), or, with `derivative_frame`, the cotangent
// frame from the screen derivatives of the position and the texture coordinates.

struct Params {
    eye: vec3<f32>,
    to_light: vec3<f32>,
    light_color: vec3<f32>,
    ambient: vec3<f32>,
    tiling: vec2<f32>,
    specular: f32,
    gloss: f32,
    derivative_frame: u32,
};

@group(0) @binding(0) var<uniform> u: Params;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var normal_sampler: sampler;
@group(0) @binding(3) var albedo: texture_2d<f32>;
@group(0) @binding(4) var albedo_sampler: sampler;

struct In {
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
};

// 1 / |v| where that is a finite positive number, else 0 (glam's try_normalize fails).
fn recip_length(v: vec3<f32>) -> f32 {
    let r = 1.0 / sqrt(dot(v, v));
    return select(0.0, r, r > 0.0 && r <= 3.4e38);
}

fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let r = recip_length(v);
    return select(fallback, v * r, r > 0.0);
}

// The unit tangent and handedness, or w = 0 where there is none.
fn vertex_frame(n: vec3<f32>, tangent: vec4<f32>) -> vec4<f32> {
    let t = tangent.xyz - n * dot(n, tangent.xyz);
    let r = recip_length(t);
    if r == 0.0 {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(t * r, select(1.0, -1.0, tangent.w < 0.0));
}

fn derivative_frame(n: vec3<f32>, dpdx: vec3<f32>, dpdy: vec3<f32>, duvdx: vec2<f32>, duvdy: vec2<f32>) -> vec4<f32> {
    let det = duvdx.x * duvdy.y - duvdx.y * duvdy.x;
    if det == 0.0 || !(abs(det) <= 3.4e38) {
        return vec4<f32>(0.0);
    }
    let s = sign(det);
    let pu = (dpdx * duvdy.y - dpdy * duvdx.y) * s;
    let pv = (dpdy * duvdx.x - dpdx * duvdy.x) * s;
    let t = pu - n * dot(n, pu);
    let r = recip_length(t);
    if r == 0.0 {
        return vec4<f32>(0.0);
    }
    let tn = t * r;
    return vec4<f32>(tn, select(1.0, -1.0, dot(cross(n, tn), pv) < 0.0));
}

@fragment
fn fs(in: In, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let m = normalize_or(in.normal, vec3<f32>(0.0, 1.0, 0.0));
    let n = select(-m, m, front);
    let uv = in.uv0 * u.tiling;
    // Sampled before any branch: implicit-LOD sampling needs uniform control flow.
    let s = textureSample(normal_texture, normal_sampler, uv).xyz * 2.0 - vec3<f32>(1.0);
    let kd = textureSample(albedo, albedo_sampler, uv).xyz;
    var frame: vec4<f32>;
    if u.derivative_frame != 0u {
        frame = derivative_frame(n, dpdxFine(in.world), dpdyFine(in.world), dpdxFine(in.uv0) * u.tiling, dpdyFine(in.uv0) * u.tiling);
    } else {
        frame = vertex_frame(n, in.tangent);
    }
    var normal = n;
    if frame.w != 0.0 {
        let t = frame.xyz;
        let b = cross(n, t) * frame.w;
        normal = normalize_or(t * s.x + b * s.y + n * s.z, n);
    }
    // Blinn-Phong (Sun::shade).
    let v = normalize_or(u.eye - in.world, vec3<f32>(0.0, 0.0, 1.0));
    let ndl = dot(normal, u.to_light);
    var diffuse = 0.0;
    var spec = 0.0;
    if ndl > 0.0 {
        diffuse = ndl;
        let hv = u.to_light + v;
        let h = hv * recip_length(hv);
        spec = pow(max(dot(normal, h), 0.0), u.gloss);
    }
    let c = u.ambient * kd + (kd * diffuse + vec3<f32>(u.specular) * spec) * u.light_color;
    return vec4<f32>(c, 1.0);
}
