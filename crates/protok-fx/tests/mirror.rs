//! Planar mirrors: the mirror matrix's properties for random planes; a marker's reflection at
//! the mirrored screen position; nothing behind the mirror reflected; the stencil variant
//! keeps the reflection inside the mirror.
use glam::{Mat4, Vec3, Vec4};
use protok_fx::mirror::{mirror_matrix, MirrorPlane};
use protok_scene::procedural;
use protok_scene::scene::{AlphaMode, Camera, Material, Scene};
use std::sync::Arc;

mod common;

const W: u32 = 160;
const H: u32 = 120;

#[test]
fn the_mirror_matrix_keeps_the_plane_reverses_the_normal_and_is_an_involution() {
    let mut seed = 3;
    for _ in 0..200 {
        let p = Vec3::new(
            common::rng(&mut seed),
            common::rng(&mut seed),
            common::rng(&mut seed),
        ) * 10.0;
        let n = Vec3::new(
            common::rng(&mut seed),
            common::rng(&mut seed),
            common::rng(&mut seed),
        );
        if n.length() < 0.05 {
            continue;
        }
        let n = n.normalize();
        let m = mirror_matrix(p, n);
        assert!((m.transform_point3(p) - p).length() < 1e-4, "P moves");
        assert!(
            (m.transform_vector3(n) + n).length() < 1e-5,
            "N is not reversed"
        );
        // Points of the plane stay, a point off it lands as far on the other side.
        let t = n.any_orthonormal_vector();
        assert!((m.transform_point3(p + t * 2.0) - (p + t * 2.0)).length() < 1e-4);
        let q = p + n * 1.5;
        assert!((m.transform_point3(q) - (p - n * 1.5)).length() < 1e-4);
        assert!((m * m).abs_diff_eq(Mat4::IDENTITY, 1e-4), "M*M != I");
        assert!(
            (m.determinant() + 1.0).abs() < 1e-4,
            "a reflection has det -1"
        );
    }
}

/// A floor mirror at y = 0 reflecting everything (alpha 0), a red marker above it, a green
/// marker below it (behind the mirror), and black all round.
fn scene() -> Scene {
    let mut s = Scene {
        background: Vec4::new(0.0, 0.0, 0.0, 1.0),
        ..Scene::default()
    };
    let mirror = s.add_material(Material {
        name: "mirror".into(),
        base_color: Vec4::new(0.0, 0.0, 0.0, 0.0),
        alpha_mode: AlphaMode::Blend,
        ..Material::default()
    });
    let marker = |s: &mut Scene, rgb: Vec3| {
        s.add_material(Material {
            name: "marker".into(),
            base_color: rgb.extend(1.0),
            unlit: true,
            ..Material::default()
        })
    };
    let red = marker(&mut s, Vec3::X);
    let green = marker(&mut s, Vec3::Y);
    s.add(Arc::new(procedural::plane(4.0, 1)), mirror, Mat4::IDENTITY);
    s.add(
        Arc::new(procedural::cube(0.5)),
        red,
        Mat4::from_translation(Vec3::new(-0.8, 1.0, 0.0)),
    );
    s.add(
        Arc::new(procedural::cube(0.5)),
        green,
        Mat4::from_translation(Vec3::new(0.8, -1.0, 0.0)),
    );
    s.cameras.push(Camera::look_at(
        Vec3::new(0.0, 4.0, 6.0),
        Vec3::new(0.0, 0.0, 0.0),
        0.9,
        0.1,
        40.0,
    ));
    s
}

fn render(s: &Scene, technique: &str) -> Vec<Vec4> {
    common::render_effect("mirror", technique, &[], s, &s.default_camera(), (W, H))
}

fn pixel_of(s: &Scene, p: Vec3) -> usize {
    common::pixel_at(&s.default_camera(), (W, H), p)
}

#[test]
fn the_reflection_of_a_marker_appears_at_the_mirrored_position() {
    let s = scene();
    let plane = MirrorPlane::of_scene(&s, s.default_camera().eye()).unwrap();
    assert!(
        (plane.normal - Vec3::Y).length() < 1e-6,
        "normal toward the eye"
    );
    for technique in ["stencil", "plain"] {
        let img = render(&s, technique);
        let red = Vec3::new(-0.8, 1.0, 0.0);
        let mirrored = plane.matrix().transform_point3(red);
        assert!((mirrored - Vec3::new(-0.8, -1.0, 0.0)).length() < 1e-5);
        let seen = img[pixel_of(&s, mirrored)];
        assert!(
            seen.x > 0.9 && seen.y < 0.1,
            "{technique}: the reflection at {mirrored} is {seen}"
        );
        // The marker itself is there too.
        assert!(img[pixel_of(&s, red)].x > 0.9);
    }
}

#[test]
fn nothing_behind_the_mirror_appears_in_the_reflection() {
    let s = scene();
    for technique in ["stencil", "plain"] {
        let img = render(&s, technique);
        // The green marker is below the floor: its reflection would stand above it.
        let green_pixels = img.iter().filter(|p| p.y > 0.5 && p.x < 0.1).count();
        assert_eq!(green_pixels, 0, "{technique}: green visible");
    }
}

#[test]
fn the_stencil_keeps_the_reflection_inside_the_mirror() {
    // A small mirror: the red marker's reflection falls past its edge.
    let mut s = scene();
    s.instances[0].world = Mat4::from_scale(Vec3::new(0.2, 1.0, 0.2)) * s.instances[0].world;
    let red = Vec3::new(-0.8, -1.0, 0.0);
    let plain = render(&s, "plain");
    let stencil = render(&s, "stencil");
    assert!(
        plain[pixel_of(&s, red)].x > 0.9,
        "plain: reflection past the edge"
    );
    assert!(
        stencil[pixel_of(&s, red)].x < 0.1,
        "stencil: nothing past the edge"
    );
}
