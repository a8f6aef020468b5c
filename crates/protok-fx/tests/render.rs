//! Running effects: the four many-light strategies agree, passes run in order and pass
//! render-to-texture results along, übershader variants are selected and cached, and
//! Gooch matches its formula.
use glam::{Mat4, Vec3, Vec4};
use protok::{ColorTarget, Device};
use protok_fx::programs::SolidColor;
use protok_fx::variants::{flag_names, flags, material_flags};
use protok_fx::*;
use protok_scene::builtin;
use protok_scene::procedural;
use protok_scene::render::FrameSettings;
use protok_scene::scene::{Camera, Material, Scene};
use std::path::Path;
use std::sync::Arc;

fn run(
    effect: Effect,
    technique: Option<&str>,
    registry: &Registry,
    scene: &Scene,
    size: (u32, u32),
    sets: &[&str],
) -> (Frame, EffectRunner) {
    let mut fx = EffectRunner::new(effect, technique, &Capabilities::protok()).unwrap();
    fx.params_mut().apply_assignments(sets).unwrap();
    let device = Device::new(2).unwrap();
    let frame = fx
        .render(
            &device,
            registry,
            scene,
            &scene.default_camera(),
            &FrameSettings {
                width: size.0,
                height: size.1,
                ssaa: 1,
            },
        )
        .unwrap();
    (frame, fx)
}

fn pixels(t: &ColorTarget) -> Vec<Vec4> {
    t.read_linear()
}

/// Largest per-channel difference and the fraction of pixels differing by more than
/// `eps` in any channel.
fn compare(a: &[Vec4], b: &[Vec4], eps: f32) -> (f32, f64) {
    assert_eq!(a.len(), b.len());
    let mut max = 0.0f32;
    let mut over = 0usize;
    for (x, y) in a.iter().zip(b) {
        let d = (*x - *y).abs().max_element();
        max = max.max(d);
        if d > eps {
            over += 1;
        }
    }
    (max, over as f64 / a.len() as f64)
}

#[test]
fn the_four_many_light_strategies_render_the_same_image() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(12);
    let size = (160, 90);
    let mut images = Vec::new();
    for t in ["uber", "dynamic", "multipass", "deferred"] {
        let (frame, _) = run(
            builtin_effect("many_lights").unwrap(),
            Some(t),
            &registry,
            &scene,
            size,
            &[],
        );
        images.push((t, pixels(&frame.image)));
    }
    // The image is lit: not just background.
    let lit = images[0]
        .1
        .iter()
        .filter(|p| p.truncate().max_element() > 0.2)
        .count();
    assert!(lit > images[0].1.len() / 4, "only {lit} lit pixels");
    for (t, img) in &images[1..] {
        let (max, frac) = compare(&images[0].1, img, 1e-4);
        // Same surface model, same sums in the same order: equal to float rounding.
        assert!(max < 2e-3, "{t}: max difference {max}");
        assert!(
            frac < 0.01,
            "{t}: {frac} of pixels differ by more than 1e-4"
        );
    }
    // Übershader variants and dynamic branching run the same source: bit-identical.
    assert_eq!(images[0].1, images[1].1);
}

#[test]
fn the_deferred_frame_lists_its_passes_and_fills_its_gbuffers() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(4);
    let (frame, fx) = run(
        builtin_effect("many_lights").unwrap(),
        Some("deferred"),
        &registry,
        &scene,
        (96, 54),
        &[],
    );
    let names: Vec<&str> = frame.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["gbuffer", "lighting", "transparent"]);
    assert_eq!(
        frame.passes[0].writes,
        [
            "frame",
            "albedo",
            "normal",
            "position",
            "specular",
            "frame_depth"
        ]
    );
    assert_eq!(
        frame.passes[1].reads,
        ["albedo", "normal", "position", "specular"]
    );
    assert_eq!(frame.passes[1].draws, 1, "one full-screen triangle");
    assert_eq!(frame.passes[1].stats.primitives_in, 1);
    // Normals in the G-buffer are unit length where something was drawn.
    let Some(TargetView::Color(n)) = fx.target("normal") else {
        panic!("no normal target")
    };
    let Some(TargetView::Color(p)) = fx.target("position") else {
        panic!("no position target")
    };
    let mut covered = 0;
    for (nn, pp) in n.read_linear().iter().zip(p.read_linear()) {
        if pp.w == 1.0 {
            covered += 1;
            assert!((nn.truncate().length() - 1.0).abs() < 1e-3);
        }
    }
    assert!(covered > 96 * 54 / 3, "{covered}");
}

#[test]
fn multipass_runs_one_additive_pass_per_light() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(5);
    let (frame, _) = run(
        builtin_effect("many_lights").unwrap(),
        Some("multipass"),
        &registry,
        &scene,
        (64, 36),
        &[],
    );
    let opaque = scene
        .instances
        .iter()
        .filter(|i| scene.materials[i.material].alpha_mode != protok_scene::scene::AlphaMode::Blend)
        .count() as u64;
    assert_eq!(frame.passes[0].draws, opaque);
    assert_eq!(
        frame.passes[1].draws,
        opaque * 5,
        "one draw per light per opaque instance"
    );
}

/// A program that writes a constant from a parameter, and one that copies input 0 at each
/// pixel: a pass renders to a texture that the next samples.
fn rtt_registry() -> Registry {
    let mut r = Registry::with_builtin();
    r.register_fragment(
        "fill",
        ProgramInfo::new("constant").param("fill", ParamType::Color),
        |d| {
            let color = d.params.vec4("fill");
            d.draw(&SolidColor { color })
        },
    );
    struct CopyFs<'a>(&'a ColorTarget);
    impl protok::FragmentShader for CopyFs<'_> {
        type Varyings = protok_scene::render::StdVaryings;
        type Output = Vec4;
        fn shade(&self, f: &protok::Fragment<Self::Varyings>) -> Option<Vec4> {
            let (x, y) = f.pixel();
            // Sampled with a sampler at the pixel centre's u,v: exercises filtering too.
            let uv = f.varyings().uv0;
            let s = protok::Sampler::NEAREST.sample_grad(
                self.0,
                uv,
                glam::Vec2::ZERO,
                glam::Vec2::ZERO,
            );
            assert_eq!(s, self.0.pixel(x, y));
            Some(s * 0.5)
        }
    }
    r.register_fragment(
        "copy_half",
        ProgramInfo::new("half of input 0").inputs(1),
        |d| {
            let src = d.color_input(0)?;
            d.draw(&CopyFs(src))
        },
    );
    r
}

const RTT: &str = r#"
[effect]
name = "rtt"

[[parameter]]
name = "fill"
type = "color"
default = [0.8, 0.4, 0.2, 1.0]

[[target]]
name = "tex"
format = "rgba32f"

[[technique]]
name = "main"

[[technique.pass]]
name = "first"
draw = "fullscreen"
fragment = "fill"
color = ["tex"]

[[technique.pass]]
name = "second"
draw = "fullscreen"
fragment = "copy_half"
inputs = ["tex"]
"#;

#[test]
fn a_pass_samples_what_an_earlier_pass_rendered() {
    let registry = rtt_registry();
    let e = parse_effect(RTT, Path::new("rtt.fx.toml"), &registry, &FileIncludes).unwrap();
    let scene = Scene::default();
    let (frame, fx) = run(e, None, &registry, &scene, (33, 17), &["fill=1,0.5,0.25,1"]);
    let names: Vec<&str> = frame.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["first", "second"]);
    for p in pixels(&frame.image) {
        assert_eq!(p, Vec4::new(0.5, 0.25, 0.125, 0.5));
    }
    let Some(TargetView::Color(t)) = fx.target("tex") else {
        panic!()
    };
    assert_eq!(t.pixel(32, 16), Vec4::new(1.0, 0.5, 0.25, 1.0));
    // Swapping the passes reads a target that is still clear: order matters.
    let swapped = RTT.replace("name = \"first\"", "name = \"tmp\"");
    let i = swapped.find("[[technique.pass]]\nname = \"tmp\"").unwrap();
    let j = swapped
        .find("[[technique.pass]]\nname = \"second\"")
        .unwrap();
    let text = format!("{}{}{}", &swapped[..i], &swapped[j..], &swapped[i..j]);
    let e = parse_effect(&text, Path::new("rtt.fx.toml"), &registry, &FileIncludes).unwrap();
    let (frame, _) = run(e, None, &registry, &scene, (8, 8), &[]);
    assert_eq!(frame.passes[0].name, "second");
    assert_eq!(frame.image.pixel(3, 3), Vec4::ZERO);
}

#[test]
fn uber_variants_are_chosen_from_the_material_and_cached() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(3);
    let mut fx = EffectRunner::new(
        builtin_effect("many_lights").unwrap(),
        Some("uber"),
        &Capabilities::protok(),
    )
    .unwrap();
    let device = Device::new(1).unwrap();
    let cam = scene.default_camera();
    let settings = FrameSettings {
        width: 48,
        height: 27,
        ssaa: 1,
    };
    fx.render(&device, &registry, &scene, &cam, &settings)
        .unwrap();
    let expected: std::collections::BTreeSet<u32> = scene
        .materials
        .iter()
        .map(|m| material_flags(m, true))
        .collect();
    let used: std::collections::BTreeSet<u32> = fx.variants.used.keys().copied().collect();
    assert_eq!(used, expected);
    let distinct = scene
        .instances
        .iter()
        .map(|i| i.material)
        .collect::<std::collections::BTreeSet<_>>()
        .len() as u64;
    assert_eq!(fx.variants.misses, distinct, "one selection per material");
    assert_eq!(
        fx.variants.hits + fx.variants.misses,
        scene.instances.len() as u64
    );
    fx.render(&device, &registry, &scene, &cam, &settings)
        .unwrap();
    assert_eq!(
        fx.variants.misses, distinct,
        "the second frame is all cache hits"
    );
    assert_eq!(fx.variants.compiled(), flags::VARIANTS);
    // The switches name the material's features.
    let normal_mapped = scene
        .materials
        .iter()
        .find(|m| m.name == "normal map")
        .unwrap();
    assert_eq!(
        flag_names(material_flags(normal_mapped, true)),
        "diffuse_map+normal_map"
    );
    let metal = scene.materials.iter().find(|m| m.name == "metal").unwrap();
    assert_eq!(flag_names(material_flags(metal, true)), "env_map");
    assert_eq!(flag_names(material_flags(metal, false)), "base");
    // reflectivity = 0 turns the env_map switch off.
    fx.params_mut().set_str("reflectivity", "0").unwrap();
    fx.render(&device, &registry, &scene, &cam, &settings)
        .unwrap();
    assert!(fx.variants.used.contains_key(&0));
}

/// A plane facing the camera (normal +Z) filling the view, with one white material.
fn facing_plane() -> Scene {
    let mut s = Scene::default();
    let m = s.add_material(Material::default());
    s.add(
        Arc::new(procedural::plane(4.0, 1)),
        m,
        Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
    );
    s.cameras.push(Camera::look_at(
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::ZERO,
        0.6,
        0.1,
        10.0,
    ));
    s
}

#[test]
fn gooch_matches_its_formula_at_known_normals() {
    let registry = Registry::with_builtin();
    let scene = facing_plane();
    let n = Vec3::Z;
    let (warm, cool) = (Vec3::new(0.9, 0.6, 0.1), Vec3::new(0.05, 0.1, 0.6));
    for dir in [
        Vec3::NEG_Z,
        Vec3::Z,
        Vec3::new(1.0, 0.0, -1.0).normalize(),
        Vec3::new(0.0, 1.0, 0.0),
    ] {
        let set = [
            "warm=0.9,0.6,0.1".to_string(),
            "cool=0.05,0.1,0.6".to_string(),
            "alpha=0".to_string(),
            "beta=0".to_string(),
            format!("light_direction={},{},{}", dir.x, dir.y, dir.z),
        ];
        let sets: Vec<&str> = set.iter().map(|s| s.as_str()).collect();
        let (frame, _) = run(
            builtin_effect("gooch").unwrap(),
            Some("plain"),
            &registry,
            &scene,
            (16, 16),
            &sets,
        );
        let l = -dir;
        let mixer = 0.5 * (l.dot(n) + 1.0);
        let expected = cool + (warm - cool) * mixer;
        let got = frame.image.pixel(8, 8).truncate();
        assert!(
            (got - expected).abs().max_element() < 1e-5,
            "L={l}: got {got}, expected {expected}"
        );
    }
}

#[test]
fn phong_matches_its_formula_for_a_directional_light() {
    let registry = Registry::with_builtin();
    let scene = facing_plane();
    let (frame, _) = run(
        builtin_effect("phong").unwrap(),
        Some("per_pixel"),
        &registry,
        &scene,
        (17, 17),
        &[
            "light_direction=0,0,-1",
            "ambient_color=0.1,0.1,0.1",
            "diffuse_color=0.5,0.5,0.5",
            "specular_color=0.25,0.25,0.25",
            "light_color=1,1,1",
            "shininess=8",
        ],
    );
    // Centre pixel: N = L = V = +Z, so N·L = 1 and R·V = 1.
    let got = frame.image.pixel(8, 8).truncate();
    let expected = Vec3::splat(0.1 * 0.5 + 0.5 + 0.25);
    assert!(
        (got - expected).abs().max_element() < 1e-3,
        "{got} vs {expected}"
    );
}

#[test]
fn effect_frames_are_deterministic_across_thread_counts() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(6);
    let mut out = Vec::new();
    for threads in [1, 2, 3] {
        let mut fx = EffectRunner::new(
            builtin_effect("many_lights").unwrap(),
            Some("deferred"),
            &Capabilities::protok(),
        )
        .unwrap();
        let f = fx
            .render(
                &Device::new(threads).unwrap(),
                &registry,
                &scene,
                &scene.default_camera(),
                &FrameSettings {
                    width: 80,
                    height: 45,
                    ssaa: 1,
                },
            )
            .unwrap();
        out.push(pixels(&f.image));
    }
    assert_eq!(out[0], out[1]);
    assert_eq!(out[0], out[2]);
}

#[test]
fn a_bad_texture_parameter_is_an_error_naming_it() {
    let registry = Registry::with_builtin();
    let scene = builtin::many_lights(1);
    let mut fx = EffectRunner::new(
        builtin_effect("many_lights").unwrap(),
        None,
        &Capabilities::protok(),
    )
    .unwrap();
    fx.params_mut()
        .set_str("environment", "/no/such/sky.hdr")
        .unwrap();
    let e = fx
        .render(
            &Device::new(1).unwrap(),
            &registry,
            &scene,
            &scene.default_camera(),
            &FrameSettings {
                width: 8,
                height: 8,
                ssaa: 1,
            },
        )
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with(
            "texture parameter `environment`: `/no/such/sky.hdr` is not a built-in texture"
        ),
        "{e}"
    );
}
