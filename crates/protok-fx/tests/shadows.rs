//! Shadow maps: an occluded point gets constant light only and a lit one does not; shadow
//! acne covers a bare floor with bias 0 and is gone with the default bias.
use glam::{Mat4, Vec3, Vec4};
use protok_fx::programs::shadow::light_view_projection;
use protok_fx::*;
use protok_scene::procedural;
use protok_scene::scene::{Camera, Light, LightKind, Material, Scene};
use std::sync::Arc;

mod common;

const W: u32 = 160;
const H: u32 = 120;

/// A black scene with a rough floor `size` on a side; returns it and the floor's material.
fn floor_scene(size: f32) -> (Scene, usize) {
    let mut s = Scene {
        background: Vec4::new(0.0, 0.0, 0.0, 1.0),
        ..Scene::default()
    };
    let m = s.add_material(Material {
        roughness: 1.0,
        ..Material::default()
    });
    s.add(Arc::new(procedural::plane(size, 1)), m, Mat4::IDENTITY);
    (s, m)
}

fn scene(with_cube: bool, light_dir: Vec3) -> Scene {
    let (mut s, m) = floor_scene(10.0);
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
    render_with(s, &s.default_camera(), technique, sets)
}

fn render_with(s: &Scene, camera: &Camera, technique: &str, sets: &[&str]) -> Vec<Vec4> {
    common::render_effect("shadows", technique, sets, s, camera, (W, H))
}

fn pixel_of(s: &Scene, p: Vec3) -> usize {
    pixel_at(&s.default_camera(), p)
}

fn pixel_at(c: &Camera, p: Vec3) -> usize {
    common::pixel_at(c, (W, H), p)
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

/// A point light at (0, 1, 0) with a small box on each side (±x, ±z) at half its height.
fn point_scene() -> (Scene, Camera) {
    let (mut s, m) = floor_scene(14.0);
    for d in [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z] {
        s.add(
            Arc::new(procedural::cube(0.4)),
            m,
            Mat4::from_translation(d * 2.0 + Vec3::Y * 0.5),
        );
    }
    s.lights.push(Light {
        kind: LightKind::Point,
        color: Vec3::ONE,
        intensity: 60.0,
        range: None,
        position: Vec3::Y,
        direction: Vec3::NEG_Y,
    });
    let cam = Camera::look_at(Vec3::new(0.0, 14.0, 0.01), Vec3::ZERO, 0.9, 0.5, 40.0);
    (s, cam)
}

#[test]
fn a_point_light_casts_shadows_through_every_side_face_of_its_cube_map() {
    let (s, cam) = point_scene();
    let img = render_with(&s, &cam, "pcf", &["reflectivity=0"]);
    let ambient = 0.15;
    for d in [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z] {
        // From (0, 1, 0) through the box centre (2d, 0.5) the ray meets the floor at 4d.
        let shadowed = img[pixel_at(&cam, d * 4.0)];
        assert!(
            (shadowed.x - ambient).abs() < 1e-3,
            "behind the box toward {d}: {shadowed}"
        );
        // Beside the shadow, as far from the light, the floor is lit.
        let side = (d * 4.0 + d.cross(Vec3::Y) * 1.5).normalize() * 4.0;
        let lit = img[pixel_at(&cam, side)];
        // 60 cd at sqrt(17) m, 14° above the floor: E = 60 / 17 x 1/sqrt(17) on albedo 1/pi.
        let expected = ambient + 60.0 / 17.0 / 17f32.sqrt() / std::f32::consts::PI;
        assert!(
            (lit.x - expected).abs() < 0.03,
            "beside the shadow toward {d}: {lit}, expected {expected}"
        );
    }
    // Straight below the light (the -Y face) nothing is in the way.
    assert!(img[pixel_at(&cam, Vec3::new(0.3, 0.0, 0.3))].x > 1.0);
}

#[test]
fn every_direction_falls_inside_the_cube_face_it_selects() {
    use protok_fx::programs::shadow::{cube_face, cube_face_view_projection};
    let (s, _) = point_scene();
    let lights = lighting::scene_lights(&s, &s.default_camera());
    let mut seed = 7u32;
    let mut rnd = || common::rng(&mut seed);
    for _ in 0..500 {
        let d = Vec3::new(rnd(), rnd(), rnd());
        if d.length() < 0.1 {
            continue;
        }
        let p = lights[0].position + d.normalize() * 3.0;
        let m = cube_face_view_projection(&lights[0], s.bounds().unwrap(), cube_face(d));
        let c = m * p.extend(1.0);
        let n = c.truncate() / c.w;
        assert!(
            c.w > 0.0 && n.x.abs() <= 1.0001 && n.y.abs() <= 1.0001 && (0.0..=1.0).contains(&n.z),
            "{d} -> face {} at {n}",
            cube_face(d)
        );
    }
}

#[test]
fn the_atlas_holds_one_tile_per_directional_or_spot_light_and_six_per_point_light() {
    use protok_fx::programs::shadow::shadow_views;
    let s = protok_scene::builtin::scene("shadow_lights").unwrap();
    let lights = lighting::scene_lights(&s, &s.default_camera());
    let views = shadow_views(&lights, s.bounds().unwrap(), None, (3072, 3072));
    assert_eq!(views.len(), 8); // sun, point (6 faces), spot
    let faces: Vec<usize> = views
        .iter()
        .filter(|v| v.light == 1)
        .map(|v| v.face)
        .collect();
    assert_eq!(faces, vec![0, 1, 2, 3, 4, 5]);
    for (i, a) in views.iter().enumerate() {
        assert!(a.origin.0 + a.size <= 3072 && a.origin.1 + a.size <= 3072);
        assert_eq!(a.size, 1024);
        for b in &views[i + 1..] {
            let apart = a.origin.0 + a.size <= b.origin.0
                || b.origin.0 + b.size <= a.origin.0
                || a.origin.1 + a.size <= b.origin.1
                || b.origin.1 + b.size <= a.origin.1;
            assert!(apart, "tiles {a:?} and {b:?} overlap");
        }
    }
    // One light only: it takes the whole atlas.
    let one = shadow_views(&lights, s.bounds().unwrap(), Some(2), (3072, 3072));
    assert_eq!((one.len(), one[0].light, one[0].size), (1, 2, 3072));
}

/// Pixels in partial shadow (neither lit nor fully shadowed) on the floor.
fn penumbra_pixels(img: &[Vec4], lit: &[Vec4]) -> usize {
    img.iter()
        .zip(lit)
        .filter(|(p, l)| {
            l.x > 0.3 && {
                let t = (p.x - 0.15) / (l.x - 0.15);
                (0.1..0.9).contains(&t)
            }
        })
        .count()
}

#[test]
fn soft_shadows_have_penumbrae_that_grow_with_the_light_size() {
    let s = scene(true, Vec3::new(0.6, -1.0, 0.2));
    let cam = s.default_camera();
    let lit = render_with(
        &scene(false, Vec3::new(0.6, -1.0, 0.2)),
        &cam,
        "pcf",
        &["reflectivity=0"],
    );
    let hard = penumbra_pixels(
        &render_with(&s, &cam, "pcf", &["reflectivity=0", "pcf_radius=0"]),
        &lit,
    );
    let small = penumbra_pixels(
        &render_with(&s, &cam, "pcss", &["reflectivity=0", "light_size=0.05"]),
        &lit,
    );
    let large = penumbra_pixels(
        &render_with(&s, &cam, "pcss", &["reflectivity=0", "light_size=0.2"]),
        &lit,
    );
    assert!(small > hard, "pcss {small} vs hard {hard}");
    assert!(
        large > small * 3 / 2,
        "light size 0.2: {large}, 0.05: {small}"
    );
}
