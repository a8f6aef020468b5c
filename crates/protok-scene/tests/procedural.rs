//! Procedural meshes: counts, well-formedness, outward orientation and tangent frames.
use glam::{Mat4, Quat, Vec3};
use protok_scene::mesh::Mesh;
use protok_scene::procedural::*;
use std::collections::HashMap;

fn tri_positions(m: &Mesh, t: [u32; 3]) -> [Vec3; 3] {
    t.map(|i| m.positions[i as usize])
}

/// The geometric normal `(b - a) x (c - a)` of a triangle.
fn geometric(m: &Mesh, t: [u32; 3]) -> Vec3 {
    let [a, b, c] = tri_positions(m, t);
    (b - a).cross(c - a)
}

/// Every triangle's geometric normal agrees with its vertex normals.
fn assert_normals_agree_with_winding(name: &str, m: &Mesh) {
    for t in m.triangles() {
        let g = geometric(m, t);
        assert!(g.length() > 0.0, "{name}: degenerate triangle {t:?}");
        let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
        assert!(
            g.normalize().dot(n.normalize()) > 0.5,
            "{name}: triangle {t:?} winds against its normals"
        );
    }
}

/// Every triangle faces away from `centre_of(triangle centroid)`.
fn assert_outward(name: &str, m: &Mesh, centre_of: impl Fn(Vec3) -> Vec3) {
    for t in m.triangles() {
        let [a, b, c] = tri_positions(m, t);
        let mid = (a + b + c) / 3.0;
        assert!(
            geometric(m, t).dot(mid - centre_of(mid)) > 0.0,
            "{name}: triangle {t:?} at {mid} faces inwards"
        );
    }
}

/// Welding vertices by position, every directed edge has its reverse exactly once: the
/// surface is closed and consistently oriented.
fn assert_closed(name: &str, m: &Mesh) {
    let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
    let mut edges: HashMap<([i32; 3], [i32; 3]), i32> = HashMap::new();
    for t in m.triangles() {
        let p = tri_positions(m, t).map(key);
        for k in 0..3 {
            let (a, b) = (p[k], p[(k + 1) % 3]);
            *edges.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        assert_eq!(count, 1, "{name}: edge {a:?}->{b:?} used {count} times");
        assert_eq!(
            edges.get(&(b, a)),
            Some(&1),
            "{name}: edge {a:?}->{b:?} has no twin"
        );
    }
}

fn assert_tangent_frames(name: &str, m: &Mesh) {
    assert_eq!(m.tangents.len(), m.vertex_count(), "{name}");
    for (i, (t, n)) in m.tangents.iter().zip(&m.normals).enumerate() {
        let t3 = t.truncate();
        assert!((n.length() - 1.0).abs() < 1e-4, "{name}: normal {i} = {n}");
        assert!(
            (t3.length() - 1.0).abs() < 1e-4,
            "{name}: tangent {i} = {t}"
        );
        assert!(
            t3.dot(*n).abs() < 1e-4,
            "{name}: tangent {i} not orthogonal"
        );
        assert!(t.w == 1.0 || t.w == -1.0, "{name}: handedness {}", t.w);
    }
}

/// Tangents follow increasing u: over each triangle, moving along T increases u.
fn assert_tangents_follow_u(name: &str, m: &Mesh) {
    let mut agree = 0;
    let mut total = 0;
    for t in m.triangles() {
        let [a, b, c] = t.map(|i| i as usize);
        let (e1, e2) = (
            m.positions[b] - m.positions[a],
            m.positions[c] - m.positions[a],
        );
        let (d1, d2) = (m.uvs[b] - m.uvs[a], m.uvs[c] - m.uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-9 {
            continue;
        }
        let dpdu = (e1 * d2.y - e2 * d1.y) / det;
        total += 1;
        if dpdu.dot(m.tangents[a].truncate()) > 0.0 {
            agree += 1;
        }
    }
    assert!(agree * 100 >= total * 99, "{name}: {agree}/{total}");
}

fn all_meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("plane", plane(2.0, 4)),
        ("cube", cube(2.0)),
        ("uv_sphere", uv_sphere(1.0, 8, 12)),
        ("ico_sphere", ico_sphere(1.0, 2)),
        ("torus", torus(1.0, 0.3, 16, 8)),
        ("cylinder", cylinder(0.5, 2.0, 10)),
        (
            "terrain",
            terrain(
                &protok_scene::textures::height_map(16, 1),
                16,
                16,
                10.0,
                2.0,
            ),
        ),
        ("teapot", teapot(6)),
    ]
}

#[test]
fn counts_for_known_parameters() {
    let counts = |m: &Mesh| (m.vertex_count(), m.triangle_count());
    assert_eq!(counts(&plane(1.0, 4)), (25, 32));
    assert_eq!(counts(&plane(1.0, 0)), (4, 2));
    assert_eq!(counts(&cube(1.0)), (24, 12));
    assert_eq!(counts(&uv_sphere(1.0, 8, 12)), (7 * 13 + 24, 2 * 12 * 7));
    assert_eq!(counts(&uv_sphere(1.0, 2, 3)), (4 + 6, 6));
    assert_eq!(counts(&torus(1.0, 0.25, 16, 8)), (17 * 9, 2 * 16 * 8));
    assert_eq!(counts(&cylinder(1.0, 1.0, 10)), (44, 40));
    assert_eq!(counts(&terrain(&[0.0; 12], 4, 3, 1.0, 1.0)), (12, 12));
    for n in 0..4 {
        let ico = ico_sphere(1.0, n);
        assert_eq!(ico.triangle_count(), 20 << (2 * n));
        assert!(ico.vertex_count() >= 10 * (1 << (2 * n)) + 2);
    }
    for t in [2, 5, 10] {
        let m = teapot(t);
        let t = t as usize;
        assert_eq!(m.vertex_count(), 32 * (t + 1) * (t + 1) - 8);
        assert_eq!(m.triangle_count(), 64 * t * t - 8 * t, "tessellation {t}");
    }
}

#[test]
fn every_mesh_is_valid_with_unit_orthogonal_tangents() {
    for (name, m) in all_meshes() {
        m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.uvs.len(), m.vertex_count(), "{name}");
        assert_tangent_frames(name, &m);
        assert_tangents_follow_u(name, &m);
        assert_normals_agree_with_winding(name, &m);
        let mut used = vec![false; m.vertex_count()];
        m.indices.iter().for_each(|&i| used[i as usize] = true);
        assert!(used.iter().all(|&u| u), "{name}: unused vertices");
    }
    // Tessellation 1 is too coarse to look like a teapot but still well formed.
    let coarse = teapot(1);
    coarse.validate().unwrap();
    assert_tangent_frames("teapot(1)", &coarse);
}

#[test]
fn closed_meshes_face_outwards() {
    for (name, m) in [
        ("cube", cube(2.0)),
        ("uv_sphere", uv_sphere(1.5, 6, 9)),
        ("ico_sphere", ico_sphere(1.5, 2)),
        ("cylinder", cylinder(0.5, 3.0, 7)),
    ] {
        assert_outward(name, &m, |_| Vec3::ZERO);
        assert_closed(name, &m);
    }
    let (major, minor) = (1.0, 0.3);
    let t = torus(major, minor, 12, 7);
    assert_outward("torus", &t, |p| {
        Vec3::new(p.x, 0.0, p.z).normalize() * major
    });
    assert_closed("torus", &t);
    // The plane faces up.
    let p = plane(1.0, 3);
    assert!(p.triangles().all(|t| geometric(&p, t).y > 0.0));
}

#[test]
fn unit_spheres_have_unit_positions_and_normals_equal_to_positions() {
    for (name, m) in [
        ("uv_sphere", uv_sphere(1.0, 10, 16)),
        ("ico_sphere", ico_sphere(1.0, 3)),
    ] {
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!((p.length() - 1.0).abs() < 1e-5, "{name}: {p}");
            assert!((*p - *n).length() < 1e-5, "{name}: {p} vs {n}");
        }
        // uvs follow the shared longitude-latitude convention: v = 0 at the north pole.
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            assert!(
                (p.y - (uv.y * std::f32::consts::PI).cos()).abs() < 1e-4,
                "{name}"
            );
        }
    }
    let s = uv_sphere(2.0, 4, 4);
    let (lo, hi) = s.bounds();
    assert!((lo + Vec3::splat(2.0)).abs().max_element() < 1e-5, "{lo}");
    assert!((hi - Vec3::splat(2.0)).abs().max_element() < 1e-5, "{hi}");
}

#[test]
fn ico_sphere_uvs_do_not_wrap_across_triangles() {
    let m = ico_sphere(1.0, 3);
    for t in m.triangles() {
        let us = t.map(|i| m.uvs[i as usize].x);
        let spread = us.iter().cloned().fold(f32::MIN, f32::max)
            - us.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread < 0.3, "triangle {t:?} spans u {us:?}");
    }
}

#[test]
fn terrain_normals_follow_the_slope() {
    // A ramp rising along +x by 1 per unit: the normal is (-1, 1, 0) / sqrt 2.
    let (w, h) = (5u32, 4u32);
    let heights: Vec<f32> = (0..w * h).map(|i| (i % w) as f32).collect();
    let m = terrain(&heights, w, h, 4.0, 1.0);
    let expect = Vec3::new(-1.0, 1.0, 0.0).normalize();
    for n in &m.normals {
        assert!((*n - expect).length() < 1e-5, "{n}");
    }
    let (lo, hi) = m.bounds();
    assert_eq!((lo.x, hi.x, lo.y, hi.y), (-2.0, 2.0, 0.0, 4.0));
    assert!((hi.z - 1.5).abs() < 1e-6);
    let flat = terrain(&[0.25; 9], 3, 3, 1.0, 2.0);
    assert!(flat.normals.iter().all(|n| *n == Vec3::Y));
    assert!(flat.positions.iter().all(|p| p.y == 0.5));
}

/// Ray-triangle intersection (Moller-Trumbore): the distance along `d`, if hit ahead.
fn ray_hits(o: Vec3, d: Vec3, [a, b, c]: [Vec3; 3]) -> bool {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return false;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-4
}

#[test]
fn teapot_is_y_up_and_faces_outwards() {
    let m = teapot(8);
    let (lo, hi) = m.bounds();
    assert!(lo.y.abs() < 1e-5 && (hi.y - 3.15).abs() < 1e-5, "{lo} {hi}");
    // Spout to +x (tip at x = 3.4), handle to -x (x = -3).
    assert!(
        (hi.x - 3.434).abs() < 0.05 && (lo.x + 3.0).abs() < 0.05,
        "{lo} {hi}"
    );
    assert_normals_agree_with_winding("teapot", &m);
    // At the poles the normals are the axis: the knob's top faces up, the base down.
    for (p, n) in m.positions.iter().zip(&m.normals) {
        if p.x.abs() < 1e-5 && p.z.abs() < 1e-5 {
            let want = if p.y > 1.0 { Vec3::Y } else { Vec3::NEG_Y };
            assert!((*n - want).length() < 1e-3, "pole at {p}: {n}");
        }
    }
    // Outward: rays along the normals mostly escape, rays against them mostly hit the
    // teapot (the surface is not closed, so a few go either way).
    let tris: Vec<[Vec3; 3]> = m.triangles().map(|t| tri_positions(&m, t)).collect();
    let escapes = |o: Vec3, d: Vec3| !tris.iter().any(|&t| ray_hits(o + d * 1e-3, d, t));
    let (mut out, mut back, mut total) = (0, 0, 0);
    for i in (0..m.vertex_count()).step_by(7) {
        let (p, n) = (m.positions[i], m.normals[i]);
        total += 1;
        out += escapes(p, n) as usize;
        back += escapes(p, -n) as usize;
    }
    assert!(out * 100 > total * 75, "{out}/{total} outward rays escape");
    assert!(back * 100 < total * 20, "{back}/{total} inward rays escape");
}

#[test]
fn transforms_and_merges_keep_meshes_valid_and_outward() {
    let mut m = cube(1.0);
    let mut s = uv_sphere(0.5, 6, 8);
    s.transform(&Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0)));
    m.merge(&s);
    assert_eq!(m.vertex_count(), 24 + 5 * 9 + 16);
    m.validate().unwrap();
    let xf = Mat4::from_scale_rotation_translation(
        Vec3::new(2.0, 0.5, -1.0),
        Quat::from_rotation_y(0.7),
        Vec3::new(0.0, 1.0, 0.0),
    );
    m.transform(&xf);
    m.validate().unwrap();
    assert_tangent_frames("transformed", &m);
    assert_normals_agree_with_winding("transformed", &m);
    let mut fresh = m.clone();
    fresh.compute_tangents();
    for (a, b) in m.tangents.iter().zip(&fresh.tangents) {
        assert_eq!(
            a.w,
            b.w,
            "{a} vs {b} at {}",
            m.tangents.iter().position(|t| t == a).unwrap()
        );
    }
}

mod render {
    use super::*;
    use protok::{
        CullMode, DepthFormat, DepthOnly, DepthStencilState, DepthStencilTarget, Device, Draw,
        Indices, Pipeline, RenderTargets, VertexIds, VertexOutput, VertexShader,
    };

    struct Project(Mat4);
    impl VertexShader for Project {
        type Vertex = Vec3;
        type Varyings = ();
        fn shade(&self, v: &Vec3, _: VertexIds) -> VertexOutput<()> {
            VertexOutput::new(self.0 * v.extend(1.0), ())
        }
    }

    /// The depth buffer of a mesh drawn from `eye` towards its bounding box's centre.
    fn depth_image(m: &Mesh, eye: Vec3, cull: CullMode) -> Vec<f32> {
        let (lo, hi) = m.bounds();
        let centre = 0.5 * (lo + hi);
        let radius = 0.5 * (hi - lo).length();
        let eye = centre + eye.normalize() * radius * 3.0;
        let proj = Mat4::perspective_rh(0.8, 1.0, 0.1 * radius, 10.0 * radius)
            * Mat4::look_at_rh(eye, centre, Vec3::Y);
        let mut depth = DepthStencilTarget::new(96, 96, DepthFormat::D32Float).unwrap();
        depth.clear_depth(1.0);
        let mut p = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            ..Default::default()
        };
        p.raster.cull = cull;
        Device::new(0)
            .unwrap()
            .draw(
                &mut RenderTargets::new().depth(&mut depth),
                &p,
                &Project(proj),
                &DepthOnly::<()>::default(),
                &Draw::new(&m.positions).indexed(Indices::U32(&m.indices)),
            )
            .unwrap();
        depth.read_depth()
    }

    /// Drawn by protok with its default `FrontFace::Ccw`, culling back faces leaves the
    /// visible surface as it is, and culling front faces shows the far side instead.
    #[test]
    fn protok_sees_the_outside_as_front_faces() {
        for (name, m, closed) in [
            ("cube", cube(1.0), true),
            ("uv_sphere", uv_sphere(1.0, 12, 16), true),
            ("ico_sphere", ico_sphere(1.0, 2), true),
            ("torus", torus(1.0, 0.35, 24, 12), true),
            ("cylinder", cylinder(0.5, 1.5, 16), true),
            ("teapot", teapot(8), false),
            ("plane", plane(2.0, 2), false),
        ] {
            let eye = Vec3::new(0.6, 0.8, 1.0);
            let all = depth_image(&m, eye, CullMode::None);
            let back = depth_image(&m, eye, CullMode::Back);
            let front = depth_image(&m, eye, CullMode::Front);
            let covered = all.iter().filter(|&&d| d < 1.0).count();
            assert!(covered > 500, "{name}: {covered} pixels");
            let same = all.iter().zip(&back).filter(|(a, b)| a == b).count();
            let farther = all.iter().zip(&front).filter(|(a, f)| **f > **a).count();
            let changed = all.len() - same;
            let allowed = if closed { covered / 200 } else { covered / 50 };
            assert!(
                changed <= allowed,
                "{name}: back culling changed {changed}/{covered}"
            );
            if closed {
                assert!(farther * 10 > covered * 9, "{name}: {farther}/{covered}");
            } else if name == "plane" {
                assert_eq!(front.iter().filter(|&&d| d < 1.0).count(), 0, "{name}");
            }
        }
    }
}
