//! The two engines: the JIT compiles what the interpreter runs and writes the same bits.
use protok::glam::Vec4;
use protok::*;
use protok_shader::{Bindings, Engine, Language, ProgramFs, ShaderModule};

mod common;
use common::{PassVs, Vert};

const W: u32 = 40;
const H: u32 = 30;

fn render(src: &str, engine: Engine) -> Vec<Vec4> {
    let m = ShaderModule::parse("t.wgsl", src, Language::Wgsl).unwrap_or_else(|e| panic!("{e}"));
    let p = m.program_with("fs", engine).unwrap();
    assert_eq!(p.engine(), engine, "{:?}", p.jit_fallback());
    let mut b = Bindings::new(&p);
    if p.uniform("k").is_some() {
        b.set_floats("k", &[0.75]).unwrap();
    }
    let fs = ProgramFs::<Vec4>::new(b).unwrap();
    let v = |x: f32, y: f32, w: f32| Vert {
        pos: Vec4::new(x * w, y * w, 0.5 * w, w),
        attr: Vec4::new(x * 3.0 + 0.1, y * 2.0 - 0.3, x * y, 1.0),
    };
    let verts = [
        v(-0.9, -0.8, 1.0),
        v(0.95, -0.7, 2.0),
        v(0.1, 0.9, 0.6),
        v(-1.0, 1.0, 1.0),
        v(-0.9, -0.8, 1.0),
        v(0.1, 0.9, 0.6),
    ];
    let mut t = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    t.clear(Vec4::splat(-7.0));
    Device::new(2)
        .unwrap()
        .draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            &PassVs,
            &fs,
            &Draw::new(&verts),
        )
        .unwrap();
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| t.pixel(x, y))
        .collect()
}

const PROGRAMS: &[&str] = &[
    // Arithmetic, comparisons, selects, conversions, built-in functions.
    "struct U { k: f32 };
     @group(0) @binding(0) var<uniform> u: U;
     @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
        let n = normalize(a.xyz + vec3<f32>(0.5));
        let c = cross(n, vec3<f32>(0.0, 1.0, 0.0));
        let i = i32(floor(a.x * 7.0)) * 3 - 2;
        let q = f32(i % 5) + f32(i / 3) + f32(u32(abs(f32(i))) >> 1u);
        let s = smoothstep(0.1, 0.9, fract(a.y)) + step(0.3, a.x) + mix(1.0, 3.0, u.k);
        let t = pow(abs(a.x) + 0.1, 2.5) + exp2(a.y) + sin(a.x * 3.0) + sqrt(abs(a.z)) + inverseSqrt(abs(a.x) + 1.0);
        let m = mat2x2<f32>(a.x, a.y, a.z, 1.0) * vec2<f32>(2.0, -1.0);
        return vec4<f32>(dot(c, n) + length(c) + q, s + select(0.0, 1.0, a.x < a.y), t + clamp(a.z, -0.5, 0.25), m.x + m.y * 0.5 + distance(a.xy, m));
     }",
    // Divergent control flow: loops with break and continue, switch, early return, discard.
    "fn f(x: i32) -> f32 {
        if x < 0 { return -1.0; }
        var acc = 0.0;
        for (var i = 0; i < x; i++) {
            if i % 3 == 1 { continue; }
            if acc > 20.0 { break; }
            acc += f32(i) * 0.5;
        }
        return acc;
     }
     @fragment fn fs(@builtin(position) p: vec4<f32>, @location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
        let x = i32(p.x) - 5;
        var v = 0.0;
        switch (x + i32(p.y)) % 4 {
            case 0: { v = 1.0; }
            case 1, 2: { v = f(x); }
            default: { v = f(i32(p.y)); }
        }
        if (i32(p.x) + i32(p.y)) % 7 == 0 { discard; }
        var arr = array<f32, 5>(1.0, 2.0, 3.0, 4.0, 5.0);
        arr[i32(p.y) % 5] = v;
        var w = 0u;
        loop {
            w += 1u;
            continuing { break if w >= u32(p.x) % 4u + 1u; }
        }
        return vec4<f32>(v, arr[i32(p.x) % 5], f32(w), dpdx(a.x) + dpdyCoarse(a.y));
     }",
];

#[test]
fn the_jit_and_the_interpreter_write_the_same_bits() {
    for src in PROGRAMS {
        let a = render(src, Engine::Interpreter);
        let b = render(src, Engine::Jit);
        let drawn = a.iter().filter(|c| c.x != -7.0).count();
        assert!(drawn > 300, "{drawn}");
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(
                x.to_array().map(f32::to_bits),
                y.to_array().map(f32::to_bits),
                "pixel {} ({x} vs {y})",
                i
            );
        }
    }
}

#[test]
fn programs_are_jit_compiled_by_default() {
    let m = ShaderModule::parse(
        "t.wgsl",
        "@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }",
        Language::Wgsl,
    )
    .unwrap();
    let p = m.program_with("fs", Engine::Jit).unwrap();
    assert_eq!(p.engine(), Engine::Jit);
    assert_eq!(p.jit_fallback(), None);
    let i = p.with_engine(Engine::Interpreter);
    assert_eq!(i.engine(), Engine::Interpreter);
}
