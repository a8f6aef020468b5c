//! Shadow maps: an occluded point gets constant light only and a lit one does not; shadow
//! acne covers a bare floor with bias 0 and is gone with the default bias.
use glam::{Mat4, Vec3, Vec4};
use protok::Device;
use protok_fx::programs::shadow::light_view_projection;
use protok_fx::*;
use protok_scene::procedural;
use protok_scene::render::FrameSettings;
use protok_scene::scene::{Camera, Light, LightKind, Material, Scene};
use std::sync::Arc;

const W: u32 = 160;
const H: u32 = 120;

fn scene(with_cube: bool, light_dir: Vec3) -> Scene {
    let mut s = Scene {
        background: Vec4::new(0.0, 0.0, 0.0, 1.0),
        ..Scene::default()
    };
    let m = s.add_material(Material {
        roughness: 1.0,
        ..Material::default()
    });
    s.add(Arc::new(procedural::plane(10.0, 1)), m, Mat4::IDENTITY);
    if with_cube {
        s.add(
            Arc::new(procedural::cube(1.0)),
            m,
            Mat4::from_translation(Vec3::new(0.0, 1.5, 0.0)),
        );
    }
    s.lights.push(Light {
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 3.0,
        range: None,
        position: Vec3::ZERO,
        direction: light_dir.normalize(),
    });
    s.cameras.push(Camera::look_at(
        Vec3::new(0.0, 7.0, 6.0),
        Vec3::ZERO,
        0.9,
        0.1,
        40.0,
    ));
    s
}

fn render(s: &Scene, technique: &str, sets: &[&str]) -> Vec<Vec4> {
    let registry = Registry::with_builtin();
    let mut fx = EffectRunner::new(
        builtin_effect("shadows").unwrap(),
        Some(technique),
        &Capabilities::protok(),
    )
    .unwrap();
    fx.params_mut().apply_assignments(sets).unwrap();
    let frame = fx
        .render(
            &Device::new(2).unwrap(),
            &registry,
            s,
            &s.default_camera(),
            &FrameSettings {
                width: W,
                height: H,
                ssaa: 1,
            },
        )
        .unwrap();
    frame.image.read_linear()
}

fn pixel_of(s: &Scene, p: Vec3) -> usize {
    let c = s.default_camera();
    let clip = c.projection_matrix(W as f32 / H as f32) * c.view() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x * 0.5 + 0.5) * W as f32) as usize;
    let y = ((0.5 - ndc.y * 0.5) * H as f32) as usize;
    y * W as usize + x
}

#[test]
fn an_occluded_point_gets_ambient_only_and_a_lit_one_does_not() {
    let dir = Vec3::new(1.0, -1.0, 0.0);
    let s = scene(true, dir);
    let img = render(&s, "pcf", &["reflectivity=0"]);
    // The cube's centre (0, 1.5, 0) casts along dir onto y = 0 at (1.5, 0, 0).
    let shadowed = img[pixel_of(&s, Vec3::new(1.5, 0.0, 0.0))];
    let lit = img[pixel_of(&s, Vec3::new(-3.0, 0.0, 1.0))];
    let ambient = Vec3::splat(0.15); // ambient x white albedo
    assert!(
        (shadowed.truncate() - ambient).abs().max_element() < 1e-3,
        "shadowed {shadowed}"
    );
    assert!(lit.x > ambient.x * 3.0, "lit {lit}");
    // Without the cube the same point is lit.
    let bare = render(&scene(false, dir), "pcf", &["reflectivity=0"]);
    assert!(bare[pixel_of(&s, Vec3::new(1.5, 0.0, 0.0))].x > ambient.x * 3.0);
}

/// Fraction of floor pixels darker than half the light a fully lit floor gets there.
fn shadowed_fraction(img: &[Vec4], reference: &[Vec4]) -> f64 {
    let mut floor = 0;
    let mut dark = 0;
    for (p, r) in img.iter().zip(reference) {
        if r.x > 0.2 {
            floor += 1;
            if p.x < 0.15 + (r.x - 0.15) * 0.5 {
                dark += 1;
            }
        }
    }
    dark as f64 / floor.max(1) as f64
}

#[test]
fn acne_with_bias_zero_and_none_with_the_default_bias() {
    // A bare floor lit at a grazing angle: nothing can cast a shadow on it.
    let s = scene(false, Vec3::new(1.0, -0.35, 0.4));
    let reference = render(&s, "pcf", &["shadow_bias=1", "reflectivity=0"]);
    let acne = shadowed_fraction(
        &render(
            &s,
            "no_bias",
            &[
                "shadow_bias=0",
                "pcf=false",
                "pcf_radius=0",
                "reflectivity=0",
            ],
        ),
        &reference,
    );
    let biased = shadowed_fraction(&render(&s, "pcf", &["reflectivity=0"]), &reference);
    assert!(acne > 0.2, "acne covers {acne} of the floor");
    assert!(
        biased < 0.005,
        "{biased} of the floor still in shadow with the default bias"
    );
}

#[test]
fn light_frusta_contain_the_scene() {
    let s = scene(true, Vec3::new(0.3, -1.0, 0.2));
    let bounds = s.bounds().unwrap();
    let lights = lighting::scene_lights(&s, &s.default_camera());
    let vp = light_view_projection(&lights[0], bounds).unwrap();
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { bounds.0.x } else { bounds.1.x },
            if i & 2 == 0 { bounds.0.y } else { bounds.1.y },
            if i & 4 == 0 { bounds.0.z } else { bounds.1.z },
        );
        let p = vp * c.extend(1.0);
        let n = p.truncate() / p.w;
        assert!(
            n.x.abs() <= 1.0 && n.y.abs() <= 1.0 && (0.0..=1.0).contains(&n.z),
            "corner {c} -> {n}"
        );
    }
}
