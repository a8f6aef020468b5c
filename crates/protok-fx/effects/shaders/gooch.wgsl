// Gooch warm/cool shading in WGSL: the Rust program `gooch` (protok-fx/src/programs), in
// the same order of operations: lerp(cool + alpha kd, warm + beta kd, 0.5 (L.N + 1)).

struct Params {
    world: mat4x4<f32>,
    normal_matrix: mat3x3<f32>,
    view_projection: mat4x4<f32>,
    warm: vec3<f32>,
    cool: vec3<f32>,
    alpha: f32,
    beta: f32,
    light_direction: vec3<f32>,
    base_color: vec4<f32>,
    edge_color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Params;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_main(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    let w = u.world * vec4<f32>(pos, 1.0);
    var o: Varyings;
    o.clip = u.view_projection * w;
    o.world = w.xyz;
    o.normal = u.normal_matrix * normal;
    return o;
}

fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let r = 1.0 / sqrt(dot(v, v));
    return select(fallback, v * r, r > 0.0 && r <= 3.4e38);
}

@fragment
fn fs_gooch(in: Varyings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let kd = u.base_color.xyz;
    let to_light = -normalize_or(u.light_direction, vec3<f32>(0.0, -1.0, 0.0));
    let cool = u.cool + kd * u.alpha;
    let warm = u.warm + kd * u.beta;
    let m = normalize_or(in.normal, vec3<f32>(0.0));
    let n = select(-m, m, front);
    let mixer = 0.5 * (dot(to_light, n) + 1.0);
    return vec4<f32>(mix(cool, warm, mixer), 1.0);
}

@fragment
fn fs_edges() -> @location(0) vec4<f32> {
    return u.edge_color;
}
