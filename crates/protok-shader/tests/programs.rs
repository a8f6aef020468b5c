//! Run-time programs against Rust programs and against formulas: interpolation, derivatives,
//! implicit-LOD sampling, divergent control flow on every lane, discard, MRT and depth
//! writes, and errors with their locations.
use protok::glam::{Vec2, Vec3, Vec4};
use protok::*;
use protok_shader::{Bindings, Error, Language, ProgramFs, ProgramVs, ShaderModule, TextureRef};

const W: u32 = 64;
const H: u32 = 48;

mod common;
use common::{PassVs, Vert};

const PASS_VS: &str = "
struct Out { @builtin(position) pos: vec4<f32>, @location(0) attr: vec4<f32> };
@vertex fn vs(@location(0) pos: vec4<f32>, @location(1) attr: vec4<f32>) -> Out {
    var o: Out;
    o.pos = pos;
    o.attr = attr;
    return o;
}";

/// Every program here runs on the JIT (the default engine); `engines.rs` checks the
/// interpreter writes the same bits.
fn assert_jit(p: &protok_shader::Program) {
    assert_eq!(
        p.engine(),
        protok_shader::Engine::Jit,
        "{:?}",
        p.jit_fallback()
    );
}

fn module(src: &str) -> ShaderModule {
    match ShaderModule::parse("test.wgsl", src, Language::Wgsl) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

/// A triangle in pixels with per-vertex attributes, at varying w (perspective).
fn triangle(attrs: [Vec4; 3], ws: [f32; 3]) -> Vec<Vert> {
    let px = [[3.0f32, 4.0], [61.0, 9.0], [20.0, 45.0]];
    (0..3)
        .map(|i| {
            let x = px[i][0] / W as f32 * 2.0 - 1.0;
            let y = 1.0 - px[i][1] / H as f32 * 2.0;
            let w = ws[i];
            Vert {
                pos: Vec4::new(x * w, y * w, 0.5 * w, w),
                attr: attrs[i],
            }
        })
        .collect()
}

fn attrs() -> [Vec4; 3] {
    [
        Vec4::new(0.0, 0.0, 0.2, 1.0),
        Vec4::new(4.0, 0.5, 0.9, 0.5),
        Vec4::new(0.5, 3.0, 0.1, 0.0),
    ]
}

fn target() -> ColorTarget {
    let mut t = ColorTarget::new(W, H, ColorFormat::Rgba32Float).unwrap();
    t.clear(Vec4::splat(-7.0));
    t
}

fn pixels(t: &ColorTarget) -> Vec<Vec4> {
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| t.pixel(x, y))
        .collect()
}

/// Renders `verts` with the Rust pass-through vertex program and `fs`.
fn render_rust<FS: FragmentShader<Varyings = Vec4, Output = Vec4>>(
    fs: &FS,
    verts: &[Vert],
) -> Vec<Vec4> {
    pixels(&draw_fs(fs, verts, 2))
}

/// What a test binds: uniforms, textures, samplers.
#[derive(Default)]
struct Binds<'t> {
    floats: Vec<(&'static str, Vec<f32>)>,
    textures: Vec<(&'static str, TextureRef<'t>)>,
    samplers: Vec<(&'static str, Sampler)>,
}

/// Renders `verts` with the WGSL pass-through vertex program and the fragment entry `fs`
/// of `src`, with `binds`.
fn render_wgsl(src: &str, verts: &[Vert], threads: usize, binds: &Binds) -> Vec<Vec4> {
    let vm = module(PASS_VS);
    let vp = vm.program("vs").unwrap();
    assert_jit(&vp);
    let vb = Bindings::new(&vp);
    let vs = ProgramVs::<Vert, Vec4>::new(vb.clone()).unwrap();
    let fm = module(src);
    let fp = fm.program("fs").unwrap();
    assert_jit(&fp);
    let mut fb = Bindings::new(&fp);
    for (n, v) in &binds.floats {
        fb.set_floats(n, v).unwrap();
    }
    for (n, t) in &binds.textures {
        fb.bind_texture(n, *t).unwrap();
    }
    for (n, v) in &binds.samplers {
        fb.bind_sampler(n, *v).unwrap();
    }
    let fs = ProgramFs::<Vec4>::new(fb.clone()).unwrap();
    pixels(&draw_with(&vs, &fs, verts, threads))
}

/// One draw of `verts` through [`PassVs`] and `fs` into a fresh [`target`].
fn draw_fs<FS: FragmentShader<Varyings = Vec4>>(
    fs: &FS,
    verts: &[Vert],
    threads: usize,
) -> ColorTarget {
    draw_with(&PassVs, fs, verts, threads)
}

/// One draw of `verts` through `vs` and `fs` into a fresh [`target`].
fn draw_with<VS, FS>(vs: &VS, fs: &FS, verts: &[Vert], threads: usize) -> ColorTarget
where
    VS: VertexShader<Vertex = Vert, Varyings = Vec4>,
    FS: FragmentShader<Varyings = Vec4>,
{
    let mut t = target();
    Device::new(threads)
        .unwrap()
        .draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            vs,
            fs,
            &Draw::new(verts),
        )
        .unwrap();
    t
}

fn covered(p: &[Vec4]) -> usize {
    p.iter().filter(|c| c.x != -7.0).count()
}

struct Gain(f32);
impl FragmentShader for Gain {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(*f.varyings() * self.0)
    }
}

#[test]
fn interpolated_varyings_and_uniforms_match_the_rust_program_bit_for_bit() {
    let verts = triangle(attrs(), [1.0, 2.5, 0.7]);
    let rust = render_rust(&Gain(1.5), &verts);
    let src = "
        struct U { gain: f32 };
        @group(0) @binding(0) var<uniform> u: U;
        @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
            return a * u.gain;
        }";
    let gain = Binds {
        floats: vec![("gain", vec![1.5])],
        ..Binds::default()
    };
    let wgsl = render_wgsl(src, &verts, 2, &gain);
    assert!(covered(&rust) > 500);
    assert_eq!(rust, wgsl);
    // Any thread count gives the same bits.
    let one = render_wgsl(src, &verts, 1, &gain);
    assert_eq!(one, wgsl);
}

struct Derivs;
impl FragmentShader for Derivs {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        let (dx, dy) = (f.ddx(), f.ddy());
        let (cx, cy) = f.derivatives_coarse_of(|g| g.varyings().x * g.varyings().y);
        Some(Vec4::new(dx.x, dy.y, cx, cy))
    }
}

#[test]
fn derivatives_match_the_rust_quad_on_every_lane() {
    let verts = triangle(attrs(), [1.0, 2.5, 0.7]);
    let rust = render_rust(&Derivs, &verts);
    let src = "
        @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
            let p = a.x * a.y;
            return vec4<f32>(dpdxFine(a.x), dpdyFine(a.y), dpdxCoarse(p), dpdyCoarse(p));
        }";
    let wgsl = render_wgsl(src, &verts, 2, &Binds::default());
    assert!(covered(&rust) > 500);
    assert_eq!(rust, wgsl);
}

fn checker_texture() -> Texture {
    let n = 32u32;
    let mut data = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let on = ((x / 2) + (y / 2)) % 2 == 0;
            data.extend_from_slice(&if on {
                [230, 40, 30, 255]
            } else {
                [20, 60, 200, 255]
            });
        }
    }
    let mut t = Texture::new(n, n, ColorFormat::Rgba8Unorm, data).unwrap();
    t.generate_mipmaps();
    t
}

struct Textured<'a>(&'a Texture, Sampler);
impl FragmentShader for Textured<'_> {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(f.texture(&self.1, self.0, |v| Vec2::new(v.x, v.y)))
    }
}

#[test]
fn implicit_lod_sampling_matches_the_rust_program() {
    let tex = checker_texture();
    let verts = triangle(attrs(), [1.0, 4.0, 0.5]);
    for sampler in [
        Sampler::TRILINEAR,
        Sampler {
            lod_rule: LodRule::Footprint,
            ..Sampler::TRILINEAR
        },
        Sampler::NEAREST,
    ] {
        let rust = render_rust(&Textured(&tex, sampler), &verts);
        let src = "
            @group(0) @binding(0) var t: texture_2d<f32>;
            @group(0) @binding(1) var s: sampler;
            @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
                return textureSample(t, s, a.xy);
            }";
        let binds = Binds {
            textures: vec![("t", TextureRef::Texture(&tex))],
            samplers: vec![("s", sampler)],
            ..Binds::default()
        };
        let wgsl = render_wgsl(src, &verts, 2, &binds);
        assert!(covered(&rust) > 500);
        assert_eq!(rust, wgsl, "{sampler:?}");
    }
}

/// A full-screen pair of triangles with the attribute = pixel position.
fn screen() -> Vec<Vert> {
    let c = |x: f32, y: f32| Vert {
        pos: Vec4::new(x, y, 0.5, 1.0),
        attr: Vec4::ZERO,
    };
    vec![
        c(-1.0, -1.0),
        c(1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, 1.0),
    ]
}

fn program_on_screen(src: &str) -> Vec<Vec4> {
    let fm = module(src);
    let fp = fm.program("fs").unwrap();
    assert_jit(&fp);
    let fb = Bindings::new(&fp);
    let fs = ProgramFs::<Vec4>::new(fb.clone()).unwrap();
    let t = draw_fs(&fs, &screen(), 2);
    pixels(&t)
}

#[test]
fn divergent_loops_switches_and_early_returns_are_right_on_every_lane() {
    let src = "
        fn collatz(start: u32) -> u32 {
            var n = start;
            var steps = 0u;
            loop {
                if n == 1u { break; }
                if steps >= 200u { return 999u; }
                if n % 2u == 0u { n = n / 2u; } else { n = 3u * n + 1u; }
                steps += 1u;
            }
            return steps;
        }
        fn bucket(x: i32) -> f32 {
            switch x % 4 {
                case 0: { return 0.25; }
                case 1, 2: { return 0.5; }
                default: { return 1.0; }
            }
        }
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
            let x = u32(p.x);
            let y = u32(p.y);
            var sum = 0.0;
            for (var i = 0u; i < x % 5u; i++) {
                if i == 3u && y % 2u == 1u { continue; }
                sum += 1.0;
            }
            let arr = array<f32, 4>(10.0, 20.0, 30.0, 40.0);
            var a = arr;
            a[y % 4u] = -1.0;
            return vec4<f32>(f32(collatz(x + 1u + y * 64u)), sum, bucket(i32(x + y)), a[x % 4u]);
        }";
    let got = program_on_screen(src);
    let collatz = |start: u32| -> u32 {
        let (mut n, mut steps) = (start, 0);
        while n != 1 {
            if steps >= 200 {
                return 999;
            }
            n = if n % 2 == 0 { n / 2 } else { 3 * n + 1 };
            steps += 1;
        }
        steps
    };
    for y in 0..H {
        for x in 0..W {
            let sum = (0..x % 5).filter(|i| !(*i == 3 && y % 2 == 1)).count() as f32;
            let class = match (x + y) % 4 {
                0 => 0.25,
                1 | 2 => 0.5,
                _ => 1.0,
            };
            let mut a = [10.0, 20.0, 30.0, 40.0];
            a[(y % 4) as usize] = -1.0;
            let want = Vec4::new(
                collatz(x + 1 + y * 64) as f32,
                sum,
                class,
                a[(x % 4) as usize],
            );
            assert_eq!(got[(y * W + x) as usize], want, "pixel ({x}, {y})");
        }
    }
}

#[test]
fn discard_in_a_branch_drops_exactly_those_lanes_and_keeps_neighbours_derivatives() {
    let src = "
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
            let x = u32(p.x);
            let y = u32(p.y);
            if (x + y) % 3u == 0u {
                discard;
            }
            // The derivative of p.x is 1 on every lane, helper or not.
            return vec4<f32>(dpdx(p.x), dpdy(p.y), 0.0, 1.0);
        }";
    let got = program_on_screen(src);
    for y in 0..H {
        for x in 0..W {
            let c = got[(y * W + x) as usize];
            if (x + y) % 3 == 0 {
                assert_eq!(c, Vec4::splat(-7.0), "({x}, {y}) must be discarded");
            } else {
                assert_eq!(c, Vec4::new(1.0, 1.0, 0.0, 1.0), "({x}, {y})");
            }
        }
    }
}

#[test]
fn math_matrices_and_builtin_functions_follow_their_formulas() {
    let src = "
        struct U { m: mat3x3<f32>, v: vec3<f32>, k: i32 };
        @group(0) @binding(0) var<uniform> u: U;
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
            let r = u.m * u.v;
            let n = normalize(vec3<f32>(3.0, 0.0, 4.0));
            let c = cross(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0));
            let s = select(2.0f, 5.0f, u.k > 2);
            return vec4<f32>(r.x + r.y * 10.0 + r.z * 100.0, n.z + c.z, s + clamp(u.v.x - 4.0, 0.0, 1.0), mix(2.0f, 4.0f, 0.25f) + max(vec2<f32>(1.0, 7.0), vec2<f32>(3.0, 2.0)).y);
        }";
    let fm = module(src);
    let fp = fm.program("fs").unwrap();
    assert_jit(&fp);
    let mut fb = Bindings::new(&fp);
    // Columns (1,2,3), (4,5,6), (7,8,9).
    fb.set_floats("m", &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
        .unwrap();
    fb.set_floats("v", &[1.0, 0.0, 2.0]).unwrap();
    fb.set_ints("k", &[3]).unwrap();
    let fs = ProgramFs::<Vec4>::new(fb.clone()).unwrap();
    let t = draw_fs(&fs, &screen(), 1);
    // m * v = col0 * 1 + col2 * 2 = (15, 18, 21).
    let want = Vec4::new(15.0 + 180.0 + 2100.0, 0.8 + 1.0, 5.0, 2.5 + 7.0);
    assert_eq!(t.pixel(5, 7), want);
}

#[test]
fn several_targets_and_frag_depth() {
    let src = "
        struct Out { @location(0) a: vec4<f32>, @location(1) b: vec4<f32>, @builtin(frag_depth) d: f32 };
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> Out {
            var o: Out;
            o.a = vec4<f32>(1.0, 0.0, 0.0, 1.0);
            o.b = vec4<f32>(0.0, p.x, 0.0, 1.0);
            o.d = select(0.9, 0.1, p.x < 32.0);
            return o;
        }";
    let fm = module(src);
    let fp = fm.program("fs").unwrap();
    assert_jit(&fp);
    assert_eq!(fp.color_outputs(), 2);
    assert!(fp.writes_depth());
    let fb = Bindings::new(&fp);
    assert!(ProgramFs::<Vec4, 2, false>::new(fb.clone()).is_err());
    assert!(ProgramFs::<Vec4, 1, true>::new(fb.clone()).is_err());
    let fs = ProgramFs::<Vec4, 2, true>::new(fb.clone()).unwrap();
    let mut a = target();
    let mut b = target();
    let mut d = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
    d.clear_depth(0.5);
    let mut p = Pipeline::default();
    p.depth_stencil.depth_compare = CompareFunction::Less;
    p.depth_stencil.depth_write = true;
    Device::new(2)
        .unwrap()
        .draw(
            &mut RenderTargets::new()
                .color(&mut a)
                .color(&mut b)
                .depth(&mut d),
            &p,
            &PassVs,
            &fs,
            &Draw::new(&screen()),
        )
        .unwrap();
    // Left half passes the depth test (0.1 < 0.5), the right half fails (0.9).
    assert_eq!(a.pixel(3, 3), Vec4::new(1.0, 0.0, 0.0, 1.0));
    assert_eq!(b.pixel(3, 3), Vec4::new(0.0, 3.5, 0.0, 1.0));
    assert_eq!(a.pixel(40, 3), Vec4::splat(-7.0));
    assert_eq!(d.depth(3, 3), 0.1);
    assert_eq!(d.depth(40, 3), 0.5);
}

#[test]
fn glsl_programs_run_through_the_same_engine() {
    let src = "#version 450
        layout(location = 0) in vec4 a;
        layout(location = 0) out vec4 color;
        layout(set = 0, binding = 0) uniform U { float gain; };
        void main() {
            if (a.x > 2.0) { discard; }
            color = a * gain;
        }";
    let m = ShaderModule::parse(
        "t.frag",
        src,
        Language::Glsl(protok_shader::Stage::Fragment),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let p = m.program("main").unwrap();
    assert_jit(&p);
    let mut b = Bindings::new(&p);
    b.set_floats("gain", &[1.5]).unwrap();
    let fs = ProgramFs::<Vec4>::new(b.clone()).unwrap();
    let verts = triangle(attrs(), [1.0, 2.5, 0.7]);
    let t = draw_fs(&fs, &verts, 2);
    let got = pixels(&t);
    let rust = render_rust(&Gain(1.5), &verts);
    let mut kept = 0;
    for (g, r) in got.iter().zip(&rust) {
        if r.x > 2.0 * 1.5 || r.x == -7.0 {
            assert_eq!(g.x, -7.0);
        } else {
            assert_eq!(g, r);
            kept += 1;
        }
    }
    assert!(kept > 200);
}

#[test]
fn malformed_shaders_report_file_line_and_column() {
    let syntax = "@fragment fn fs() -> @location(0) vec4<f32> {\n    return vec4<f32>(1.0, 0.0, 0.0, 1.0)\n}\n";
    match ShaderModule::parse("bad.wgsl", syntax, Language::Wgsl) {
        Err(Error::Source { origin, line, .. }) => {
            assert_eq!(origin, "bad.wgsl");
            assert!(line == 2 || line == 3, "line {line}");
        }
        other => panic!("{other:?}"),
    }
    let types = "@fragment fn fs() -> @location(0) vec4<f32> {\n    let x: f32 = 1u;\n    return vec4<f32>(x);\n}\n";
    let e = ShaderModule::parse("types.wgsl", types, Language::Wgsl).unwrap_err();
    let text = e.to_string();
    assert!(text.starts_with("types.wgsl:2:"), "{text}");
    let glsl = "#version 450\nvoid main() {\n  float x = ;\n}\n";
    let e = ShaderModule::parse(
        "bad.frag",
        glsl,
        Language::Glsl(protok_shader::Stage::Fragment),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("bad.frag:3:"), "{e}");
    // Bindings name what they lack.
    let m = module("@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }");
    assert!(m.program("nope").unwrap_err().to_string().contains("fs"));
}

#[test]
fn endless_loops_end() {
    let src = "
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
            var i = 0.0;
            loop { if p.x < 0.0 { break; } i += 1.0; }
            return vec4<f32>(i);
        }";
    let fm = module(src);
    let fp = fm.program("fs").unwrap();
    assert_jit(&fp);
    let fb = Bindings::new(&fp);
    let fs = ProgramFs::<Vec4>::new(fb.clone()).unwrap();
    let mut t = ColorTarget::new(2, 2, ColorFormat::Rgba32Float).unwrap();
    Device::new(1)
        .unwrap()
        .draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            &PassVs,
            &fs,
            &Draw::new(&screen()),
        )
        .unwrap();
    assert_eq!(t.pixel(0, 0).x, 65536.0);
}

struct CompareFs<'a>(&'a DepthStencilTarget, Sampler);
impl FragmentShader for CompareFs<'_> {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        let v = f.varyings();
        Some(Vec4::splat(self.1.sample_compare(
            self.0,
            Vec2::new(v.x, v.y),
            v.z,
        )))
    }
}

#[test]
fn comparison_samplers_on_depth_targets_match_the_rust_program() {
    // A depth target with a ramp of depths to compare against.
    let mut depth = DepthStencilTarget::new(16, 16, DepthFormat::D32Float).unwrap();
    depth.clear_depth(1.0);
    let ramp: Vec<Vert> = [[-1.0f32, -1.0, 0.0], [1.0, -1.0, 0.5], [-1.0, 1.0, 1.0]]
        .iter()
        .map(|p| Vert {
            pos: Vec4::new(p[0], p[1], p[2], 1.0),
            attr: Vec4::ZERO,
        })
        .collect();
    let mut p = Pipeline::default();
    p.depth_stencil.depth_compare = CompareFunction::Always;
    p.depth_stencil.depth_write = true;
    Device::new(1)
        .unwrap()
        .draw(
            &mut RenderTargets::new().depth(&mut depth),
            &p,
            &PassVs,
            &DepthOnly::<Vec4>::default(),
            &Draw::new(&ramp),
        )
        .unwrap();
    let attrs = [
        Vec4::new(0.0, 0.0, 0.3, 0.0),
        Vec4::new(1.0, 0.0, 0.6, 0.0),
        Vec4::new(0.0, 1.0, 0.9, 0.0),
    ];
    let verts = triangle(attrs, [1.0, 1.0, 1.0]);
    for filter in [Filter::Linear, Filter::Nearest] {
        let sampler = Sampler {
            compare: Some(CompareFunction::LessEqual),
            min_filter: filter,
            mag_filter: filter,
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            ..Sampler::default()
        };
        let rust = render_rust(&CompareFs(&depth, sampler), &verts);
        let src = "
            @group(0) @binding(0) var shadow: texture_depth_2d;
            @group(0) @binding(1) var s: sampler_comparison;
            @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
                return vec4<f32>(textureSampleCompare(shadow, s, a.xy, a.z));
            }";
        let binds = Binds {
            textures: vec![("shadow", TextureRef::Depth(&depth))],
            samplers: vec![("s", sampler)],
            ..Binds::default()
        };
        let wgsl = render_wgsl(src, &verts, 2, &binds);
        // Some texels pass and some fail.
        assert!(rust.iter().any(|c| c.x == 1.0) && rust.iter().any(|c| c.x == 0.0));
        assert_eq!(rust, wgsl, "{filter:?}");
    }
}

struct CubeFs<'a>(&'a Texture, Sampler);
impl FragmentShader for CubeFs<'_> {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        Some(f.texture_cube(&self.1, self.0, |v| v.truncate() - Vec3::splat(0.5)))
    }
}

#[test]
fn cube_maps_match_the_rust_program() {
    let size = 8u32;
    let faces: [Vec<u8>; 6] = std::array::from_fn(|f| {
        (0..size * size)
            .flat_map(|i| [(f * 40) as u8, (i * 3) as u8, 255 - (f * 30) as u8, 255])
            .collect()
    });
    let mut cube = Texture::new_cube(size, ColorFormat::Rgba8Unorm, faces).unwrap();
    cube.generate_mipmaps();
    let attrs = [
        Vec4::new(0.0, 0.1, 0.9, 0.0),
        Vec4::new(1.0, 0.2, 0.1, 0.0),
        Vec4::new(0.3, 1.0, 0.5, 0.0),
    ];
    let verts = triangle(attrs, [1.0, 2.0, 0.8]);
    let rust = render_rust(&CubeFs(&cube, Sampler::TRILINEAR), &verts);
    let src = "
        @group(0) @binding(0) var env: texture_cube<f32>;
        @group(0) @binding(1) var s: sampler;
        @fragment fn fs(@location(0) a: vec4<f32>) -> @location(0) vec4<f32> {
            return textureSample(env, s, a.xyz - vec3<f32>(0.5));
        }";
    let binds = Binds {
        textures: vec![("env", TextureRef::Texture(&cube))],
        samplers: vec![("s", Sampler::TRILINEAR)],
        ..Binds::default()
    };
    let wgsl = render_wgsl(src, &verts, 2, &binds);
    assert!(covered(&rust) > 500);
    assert_eq!(rust, wgsl);
}

#[test]
fn vertex_and_instance_index_builtins_reach_the_vertex_program() {
    // Positions from a constant array indexed by vertex_index; the attribute says which
    // instance drew the pixel; instance 1 is shifted right by half the screen.
    let src = "
        struct Out { @builtin(position) pos: vec4<f32>, @location(0) attr: vec4<f32> };
        @vertex fn vs(@builtin(vertex_index) v: u32, @builtin(instance_index) i: u32) -> Out {
            var corners = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(0.0, -1.0), vec2<f32>(-1.0, 1.0));
            var o: Out;
            o.pos = vec4<f32>(corners[v] + vec2<f32>(f32(i), 0.0), 0.5, 1.0);
            o.attr = vec4<f32>(f32(i) + 1.0, f32(v), 0.0, 1.0);
            return o;
        }";
    let vm = module(src);
    let vp = vm.program("vs").unwrap();
    assert_jit(&vp);
    let vs = ProgramVs::<Vert, Vec4>::new(Bindings::new(&vp)).unwrap();
    let mut t = target();
    Device::new(2)
        .unwrap()
        .draw(
            &mut RenderTargets::new().color(&mut t),
            &Pipeline::default(),
            &vs,
            &Gain(1.0),
            &Draw::new(&[Vert::default(); 3]).instances(2),
        )
        .unwrap();
    // Lower-left corner of each half: instance 0 left, instance 1 right.
    assert_eq!(t.pixel(2, H - 2).x, 1.0);
    assert_eq!(t.pixel(W / 2 + 2, H - 2).x, 2.0);
    assert_eq!(t.pixel(W / 2 - 2, 2).x, -7.0, "outside both triangles");
}

#[test]
fn determinants_and_inverses_match_glam() {
    use protok::glam::{Mat2, Mat3, Mat4};
    let m2 = [2.0, 1.0, -1.0, 3.0];
    let m3 = [1.0, 2.0, 0.0, 0.0, 1.0, 4.0, 5.0, 6.0, 0.5];
    let m4 = [
        2.0, 0.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0, 4.0, 1.0, 0.0, 0.0, 2.0, 5.0,
    ];
    // `z` (zero at run time) keeps naga from folding the matrices into constants.
    let wgsl = "
        @fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
            let z = p.x * 0.0;
            let a = mat2x2<f32>(2.0 + z, 1.0, -1.0, 3.0);
            let b = mat3x3<f32>(1.0 + z, 2.0, 0.0, 0.0, 1.0, 4.0, 5.0, 6.0, 0.5);
            let c = mat4x4<f32>(2.0 + z, 0.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0, 4.0, 1.0, 0.0, 0.0, 2.0, 5.0);
            return vec4<f32>(determinant(a), determinant(b), determinant(c), 1.0);
        }";
    let want = Vec4::new(
        Mat2::from_cols_array(&m2).determinant(),
        Mat3::from_cols_array(&m3).determinant(),
        Mat4::from_cols_array(&m4).determinant(),
        1.0,
    );
    let got = program_on_screen(wgsl);
    assert!(got.iter().all(|&p| p == want), "{:?} != {want}", got[0]);

    let glsl = "#version 450
        layout(location = 0) out vec4 color;
        void main() {
            float z = gl_FragCoord.x * 0.0;
            mat2 a = mat2(2.0 + z, 1.0, -1.0, 3.0);
            mat3 b = mat3(1.0 + z, 2.0, 0.0, 0.0, 1.0, 4.0, 5.0, 6.0, 0.5);
            mat4 c = mat4(2.0 + z, 0.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0, 4.0, 1.0, 0.0, 0.0, 2.0, 5.0);
            color = vec4(inverse(a)[1][0], inverse(b)[2][1], inverse(c)[3][2], inverse(c)[0][0]);
        }";
    let m = ShaderModule::parse(
        "inv.frag",
        glsl,
        Language::Glsl(protok_shader::Stage::Fragment),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let p = m.program("main").unwrap();
    assert_jit(&p);
    let fs = ProgramFs::<Vec4>::new(Bindings::new(&p)).unwrap();
    let t = draw_fs(&fs, &screen(), 2);
    let (ia, ib, ic) = (
        Mat2::from_cols_array(&m2).inverse(),
        Mat3::from_cols_array(&m3).inverse(),
        Mat4::from_cols_array(&m4).inverse(),
    );
    let want = Vec4::new(ia.col(1).x, ib.col(2).y, ic.col(3).z, ic.col(0).x);
    assert_eq!(t.pixel(5, 7), want);
    assert_eq!(t.pixel(40, 30), want);
}
