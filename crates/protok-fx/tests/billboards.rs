//! Billboards: the frames of the three kinds for several cameras, back-to-front order,
//! flipbook frames, and the covered area of a rendered billboard against its projection.
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::Device;
use protok_fx::*;
use protok_scene::procedural;
use protok_scene::render::FrameSettings;
use protok_scene::scene::{
    billboard_basis, AlphaMode, Billboard, BillboardKind, BillboardSet, Camera, Material, Scene,
};
use std::sync::Arc;

fn cameras() -> Vec<Mat4> {
    [
        (Vec3::new(0.0, 2.0, 6.0), Vec3::ZERO),
        (Vec3::new(5.0, 1.0, -3.0), Vec3::new(1.0, 0.5, 0.0)),
        (Vec3::new(-4.0, 6.0, 2.0), Vec3::new(0.0, 0.0, -1.0)),
        (Vec3::new(0.5, -3.0, 4.0), Vec3::new(0.0, 1.0, 0.0)),
    ]
    .iter()
    .map(|(eye, at)| Mat4::look_at_rh(*eye, *at, Vec3::Y).inverse())
    .collect()
}

fn orthonormal((r, u, n): (Vec3, Vec3, Vec3)) {
    for v in [r, u, n] {
        assert!((v.length() - 1.0).abs() < 1e-4, "{v} not unit");
    }
    assert!(r.dot(u).abs() < 1e-4 && r.dot(n).abs() < 1e-4 && u.dot(n).abs() < 1e-4);
    assert!((r.cross(u) - n).length() < 1e-4, "not right-handed");
}

#[test]
fn screen_aligned_billboards_face_along_the_view_axis() {
    for cam in cameras() {
        let centre = Vec3::new(1.0, 0.3, -0.5);
        let b = billboard_basis(BillboardKind::Screen, centre, cam);
        orthonormal(b);
        let back = cam.z_axis.truncate();
        assert!(
            (b.2 - back).length() < 1e-5,
            "normal parallel to the view axis"
        );
        assert!(
            (b.1 - cam.y_axis.truncate()).length() < 1e-5,
            "up = camera up"
        );
    }
}

#[test]
fn world_oriented_billboards_face_the_projection_plane_or_the_camera_and_keep_up() {
    for cam in cameras() {
        let centre = Vec3::new(-2.0, 1.0, 1.0);
        let plane = billboard_basis(BillboardKind::WorldViewPlane { up: Vec3::Y }, centre, cam);
        orthonormal(plane);
        assert!((plane.2 - cam.z_axis.truncate()).length() < 1e-5);
        // Up is world up made perpendicular to the normal: no sideways lean.
        assert!(plane.0.dot(Vec3::Y).abs() < 1e-5 && plane.1.dot(Vec3::Y) > 0.0);
        let toward = billboard_basis(BillboardKind::WorldToCamera { up: Vec3::Y }, centre, cam);
        orthonormal(toward);
        let to_eye = (cam.w_axis.truncate() - centre).normalize();
        assert!(
            (toward.2 - to_eye).length() < 1e-5,
            "normal toward the camera"
        );
        assert!(toward.0.dot(Vec3::Y).abs() < 1e-5 && toward.1.dot(Vec3::Y) > 0.0);
    }
}

#[test]
fn axial_billboards_keep_their_axis_and_turn_toward_the_camera_about_it() {
    for axis in [Vec3::Y, Vec3::new(0.3, 1.0, 0.1).normalize()] {
        for cam in cameras() {
            let centre = Vec3::new(0.5, 0.0, 0.5);
            let b = billboard_basis(BillboardKind::Axial { axis }, centre, cam);
            orthonormal(b);
            assert!(
                (b.1 - axis).length() < 1e-5,
                "the axis is the billboard's up"
            );
            let to_eye = cam.w_axis.truncate() - centre;
            let flat = (to_eye - axis * to_eye.dot(axis)).normalize();
            assert!(
                (b.2 - flat).length() < 1e-4,
                "normal toward the camera about the axis"
            );
        }
    }
}

fn item(position: Vec3, phase: f32) -> Billboard {
    Billboard {
        position,
        size: Vec2::ONE,
        rotation: 0.0,
        phase,
        color: Vec4::ONE,
    }
}

fn set(items: Vec<Billboard>, frames: (u32, u32), fps: f32) -> BillboardSet {
    BillboardSet {
        name: "test".into(),
        kind: BillboardKind::Screen,
        material: 0,
        items,
        frames,
        fps,
    }
}

fn context<'a>(
    params: &'a Params,
    material: &'a Material,
    view: Mat4,
    time: f32,
    set: &'a BillboardSet,
) -> VertexContext<'a> {
    VertexContext {
        world: Mat4::IDENTITY,
        normal_matrix: glam::Mat3::IDENTITY,
        view,
        view_projection: Mat4::perspective_rh(1.0, 1.0, 0.1, 100.0) * view,
        eye: view.inverse().w_axis.truncate(),
        params,
        lights: &[],
        material,
        time,
        scene_bounds: (Vec3::splat(-1.0), Vec3::ONE),
        shadow_view: None,
        billboards: Some(set),
        mirrored: false,
    }
}

#[test]
fn billboards_are_drawn_back_to_front_and_animate_through_their_flipbook() {
    let params = builtin_effect("billboards").unwrap().params();
    let material = Material::default();
    let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
    let s = set(
        (0..20)
            .map(|i| item(Vec3::new(0.0, 0.0, ((i * 7) % 20) as f32 - 10.0), i as f32))
            .collect(),
        (4, 2),
        2.0,
    );
    let vs =
        protok_fx::programs::billboard::billboard_vs(&context(&params, &material, view, 1.25, &s));
    let z: Vec<f32> = vs.items.iter().map(|b| b.position.z).collect();
    assert!(z.windows(2).all(|w| w[0] <= w[1]), "farthest first: {z:?}");
    // Frame = floor(time * fps + phase) mod 8, cells row by row.
    for b in &vs.items {
        let f = ((1.25f32 * 2.0 + b.phase).floor() as u32) % 8;
        let (offset, scale) = vs.cell(b);
        assert_eq!(scale, Vec2::new(0.25, 0.5));
        assert_eq!(
            offset,
            Vec2::new((f % 4) as f32 * 0.25, (f / 4) as f32 * 0.5)
        );
    }
}

#[test]
fn a_rendered_billboard_covers_its_projected_area() {
    let mut s = Scene {
        background: Vec4::new(0.0, 0.0, 0.0, 1.0),
        ..Scene::default()
    };
    let m = s.add_material(Material {
        name: "white sprite".into(),
        unlit: true,
        alpha_mode: AlphaMode::Mask(0.5),
        double_sided: true,
        ..Material::default()
    });
    // Far away, out of view: gives the scene an instance so nothing else matters.
    s.add(
        Arc::new(procedural::cube(0.01)),
        m,
        Mat4::from_translation(Vec3::new(0.0, 0.0, 50.0)),
    );
    let (w, h, fov, dist, side) = (200u32, 150u32, 0.8f32, 6.0f32, 1.5f32);
    s.billboards.push(BillboardSet {
        kind: BillboardKind::Screen,
        material: m,
        ..set(
            vec![Billboard {
                size: Vec2::splat(side),
                ..item(Vec3::new(0.5, 0.2, 0.0), 0.0)
            }],
            (1, 1),
            0.0,
        )
    });
    s.cameras.push(Camera::look_at(
        Vec3::new(0.5, 0.2, dist),
        Vec3::new(0.5, 0.2, 0.0),
        fov,
        0.1,
        40.0,
    ));
    let registry = Registry::with_builtin();
    let mut fx = EffectRunner::new(
        builtin_effect("billboards").unwrap(),
        None,
        &Capabilities::protok(),
    )
    .unwrap();
    let frame = fx
        .render(
            &Device::new(2).unwrap(),
            &registry,
            &s,
            &s.default_camera(),
            &FrameSettings {
                width: w,
                height: h,
                ssaa: 1,
            },
        )
        .unwrap();
    let covered = frame
        .image
        .read_linear()
        .iter()
        .filter(|p| p.x > 0.5)
        .count() as f32;
    // A screen-aligned square at distance d spans side / (2 d tan(fov/2)) of the height.
    let px = side / (2.0 * dist * (fov * 0.5).tan()) * h as f32;
    let expected = px * px;
    assert!(
        (covered - expected).abs() / expected < 0.03,
        "covered {covered} pixels, expected {expected}"
    );
    assert_eq!(frame.passes[1].draws, 1, "one instanced draw per set");
}
