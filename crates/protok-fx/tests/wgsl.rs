//! Run-time (WGSL) programs in effect files: the built-in lighting effects' WGSL techniques
//! render what their Rust techniques render, and shader errors point into the files.
mod common;

use common::effect_frame;
use glam::Vec4;
use protok_fx::*;
use protok_scene::builtin;
use protok_shader::{with_engine, Engine};
use std::path::Path;

/// The fraction of channels of `a` and `b` within 1/255, and the largest difference.
fn agreement(a: &[Vec4], b: &[Vec4]) -> (f64, f32) {
    assert_eq!(a.len(), b.len());
    let mut close = 0usize;
    let mut worst = 0f32;
    for (x, y) in a.iter().zip(b) {
        let d = (*x - *y).abs().max_element();
        worst = worst.max(d);
        if d <= 1.0 / 255.0 {
            close += 1;
        }
    }
    (close as f64 / a.len() as f64, worst)
}

/// The Rust technique against the WGSL one, through each engine (the effect's programs are
/// compiled for the engine it is loaded under).
fn compare(effect: &str, rust: &str, wgsl: &str, scene: &str, sets: &[&str]) {
    let scene = builtin::scene(scene).unwrap();
    let camera = scene.default_camera();
    let size = (96, 72);
    let a = effect_frame(effect, rust, sets, &scene, &camera, size)
        .image
        .read_linear();
    for engine in [Engine::Jit, Engine::Interpreter] {
        let frame = with_engine(engine, || {
            effect_frame(effect, wgsl, sets, &scene, &camera, size)
        });
        let b = frame.image.read_linear();
        let (share, worst) = agreement(&a, &b);
        eprintln!(
            "{effect} {sets:?} {engine:?}: {:.4}% within 1/255, worst {worst:e}",
            share * 100.0
        );
        assert!(
            share >= 0.999,
            "{effect} {sets:?} {engine:?}: {:.4}% of pixels within 1/255 (worst {worst})",
            share * 100.0
        );
        // The WGSL technique did draw (not a cleared frame that agrees by accident).
        let lit = b
            .iter()
            .filter(|c| c.truncate().max_element() > 0.02)
            .count();
        assert!(lit > b.len() / 10, "{effect}: only {lit} lit pixels");
    }
}

#[test]
fn wgsl_phong_renders_the_rust_phong_for_every_light_type() {
    for light in ["light_type=0", "light_type=1", "light_type=2"] {
        compare(
            "phong",
            "per_pixel",
            "per_pixel_wgsl",
            "teapot",
            &[light, "spot_outer=40", "spot_inner=20"],
        );
    }
}

#[test]
fn wgsl_blinn_phong_renders_the_rust_blinn_phong() {
    for light in ["light_type=0", "light_type=1"] {
        compare(
            "blinn_phong",
            "per_pixel",
            "per_pixel_wgsl",
            "shapes",
            &[light],
        );
    }
}

#[test]
fn wgsl_gooch_renders_the_rust_gooch_with_its_silhouettes() {
    compare("gooch", "silhouette", "silhouette_wgsl", "shapes", &[]);
}

fn parse(text: &str) -> Result<Effect> {
    parse_effect(
        text,
        Path::new("test.fx.toml"),
        &Registry::with_builtin(),
        &FileIncludes,
    )
}

const HEADER: &str = "[effect]\nname = \"t\"\n\n[[technique]]\nname = \"main\"\n\n[[technique.pass]]\nname = \"p\"\nfragment = \"s\"\n\n";

#[test]
fn an_embedded_shader_error_points_at_its_line_in_the_effect_file() {
    let text = format!(
        "{HEADER}[[shader]]\nname = \"s\"\ncode = '''\n@fragment fn fs() -> @location(0) vec4<f32> {{\n    return vec4<f32>(1.0, 2.0) + ;\n}}\n'''\n"
    );
    let e = parse(&text).unwrap_err();
    let msg = e.to_string();
    // Line 15 of the effect file is the `return` line.
    assert!(msg.starts_with("test.fx.toml:15:"), "{msg}");
}

#[test]
fn a_uniform_that_is_no_parameter_is_an_error_naming_both_lists() {
    let text = format!(
        "{HEADER}[[shader]]\nname = \"s\"\ncode = '''\nstruct U {{ glow: f32 }};\n@group(0) @binding(0) var<uniform> u: U;\n@fragment fn fs() -> @location(0) vec4<f32> {{ return vec4<f32>(u.glow); }}\n'''\n"
    );
    let msg = parse(&text).unwrap_err().to_string();
    assert!(msg.contains("uniform `glow`"), "{msg}");
    assert!(msg.contains("eye"), "{msg}");
    // Declared as a parameter, it binds.
    let ok = format!(
        "[[parameter]]\nname = \"glow\"\ntype = \"float\"\ndefault = 0.5\n\n{}",
        text
    );
    let fx = parse(&ok).unwrap();
    assert!(fx
        .programs
        .registry()
        .fragment_names()
        .contains(&"s.fs".to_string()));
}

#[test]
fn a_pass_naming_a_missing_entry_point_lists_the_programs() {
    let text = HEADER.replace("fragment = \"s\"", "fragment = \"s.nope\"")
        + "[[shader]]\nname = \"s\"\ncode = '''\n@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\n'''\n";
    let msg = parse(&text).unwrap_err().to_string();
    assert!(msg.contains("s.fs"), "{msg}");
}

#[test]
fn an_embedded_glsl_program_renders() {
    let text = HEADER.to_string()
        + "[[shader]]\nname = \"s\"\nlanguage = \"glsl\"\nstage = \"fragment\"\ncode = '''\n#version 450\nlayout(location = 1) in vec3 normal;\nlayout(location = 0) out vec4 color;\nvoid main() { color = vec4(normalize(normal) * 0.5 + 0.5, 1.0); }\n'''\n";
    let fx = parse(&text).unwrap();
    let scene = builtin::scene("shapes").unwrap();
    let mut run = EffectRunner::new(fx, None, &Capabilities::protok()).unwrap();
    let frame = run
        .render(
            &protok::Device::new(2).unwrap(),
            &Registry::with_builtin(),
            &scene,
            &scene.default_camera(),
            &protok_scene::render::FrameSettings {
                width: 64,
                height: 48,
                ssaa: 1,
            },
        )
        .unwrap();
    let px = frame.image.read_linear();
    // Normals mapped to colours: the teapot's and spheres' pixels vary in every channel.
    let distinct: std::collections::BTreeSet<[u32; 3]> = px
        .iter()
        .map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()])
        .collect();
    assert!(distinct.len() > 200, "{}", distinct.len());
}

#[test]
fn wgsl_normal_mapping_renders_the_rust_normal_mapping_with_both_tangent_frames() {
    let device = protok::Device::new(2).unwrap();
    let a = texturing::render_demo("normal_map", &device, 160, 80).unwrap();
    let a = a.image.read_linear();
    for engine in [Engine::Jit, Engine::Interpreter] {
        let b = with_engine(engine, || {
            texturing::render_demo("normal_map_wgsl", &device, 160, 80).unwrap()
        });
        let b = b.image.read_linear();
        let (share, worst) = agreement(&a, &b);
        eprintln!(
            "normal_map {engine:?}: {:.4}% within 1/255, worst {worst:e}",
            share * 100.0
        );
        assert!(
            share >= 0.999,
            "{engine:?}: {:.4}% within 1/255",
            share * 100.0
        );
        let lit = b.iter().filter(|c| c.x > 0.2).count();
        assert!(lit > b.len() / 5, "{lit}");
    }
}
