//! Geometry programs in effect files: a pass names one between its vertex and fragment
//! programs; the technique then needs the geometry stage; meshes are drawn with adjacency
//! when the program reads neighbours.
mod common;

use common::{effect_frame, render_effect};
use protok_fx::*;
use protok_scene::builtin;

/// The `shapes` scene through the `geometry` effect at 160x90.
fn frame(technique: &str, sets: &[&str]) -> Frame {
    let scene = builtin::scene("shapes").unwrap();
    effect_frame(
        "geometry",
        technique,
        sets,
        &scene,
        &scene.default_camera(),
        (160, 90),
    )
}

/// An effect file's text parsed against the built-in registry.
fn parse(text: &str) -> Result<Effect> {
    parse_effect(
        text,
        std::path::Path::new("t.fx.toml"),
        &Registry::with_builtin(),
        &FileIncludes,
    )
}

#[test]
fn a_zero_explosion_draws_the_standard_image_through_the_geometry_stage() {
    let scene = builtin::scene("shapes").unwrap();
    let cam = scene.default_camera();
    let standard = render_effect("standard", "forward", &[], &scene, &cam, (160, 90));
    let exploded = render_effect(
        "geometry",
        "explode",
        &["explode=0"],
        &scene,
        &cam,
        (160, 90),
    );
    let differing = standard
        .iter()
        .zip(&exploded)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "pixels differ");
    let f = frame("explode", &["explode=0.2"]);
    let s = &f.passes[0].stats;
    assert_eq!(s.geometry_invocations, s.primitives_in);
    assert_eq!(
        s.geometry_primitives, s.primitives_in,
        "one triangle out per triangle in"
    );
    let moved = render_effect(
        "geometry",
        "explode",
        &["explode=0.2"],
        &scene,
        &cam,
        (160, 90),
    );
    assert!(standard.iter().zip(&moved).filter(|(a, b)| a != b).count() > 100);
}

#[test]
fn fins_grow_on_silhouettes_only_as_long_as_asked() {
    let f = frame("fur", &["fin_length=0.15"]);
    assert_eq!(f.passes[1].programs, "standard/fins/fur");
    let fins = &f.passes[1].stats;
    // Only a small share of the triangles has a silhouette edge.
    assert!(fins.geometry_primitives > 0 && fins.geometry_primitives < fins.primitives_in);
    assert!(fins.raster.fragments_written > 0);
    let flat = frame("fur", &["fin_length=0"]);
    assert_eq!(
        flat.passes[1].stats.geometry_primitives,
        fins.geometry_primitives
    );
    assert_eq!(
        flat.passes[1].stats.raster.fragments_written, 0,
        "zero-height fins cover nothing"
    );
}

#[test]
fn normals_are_one_line_per_vertex_of_every_triangle() {
    let f = frame("normals", &[]);
    let s = &f.passes[1].stats;
    assert_eq!(s.geometry_primitives, 3 * s.primitives_in);
    assert!(s.raster.fragments_written > 0);
}

#[test]
fn geometry_passes_need_the_geometry_stage_and_registered_programs() {
    let head = "[effect]\nname = \"t\"\n[[parameter]]\nname = \"explode\"\ntype = \"float\"\ndefault = 0.1\n";
    let e = parse(&format!("{head}[[technique]]\nname = \"a\"\n[[technique.pass]]\nname = \"p\"\ngeometry = \"explode\"\nfragment = \"vertex_color\"\n"))
    .unwrap();
    assert_eq!(e.techniques[0].requires, vec![Capability::Geometry]);
    let none = Capabilities(vec![]);
    let s = e.technique(None, &none).unwrap_err().to_string();
    assert!(s.contains("needs geometry"), "{s}");
    let s = parse(&format!("{head}[[technique]]\nname = \"a\"\n[[technique.pass]]\nname = \"p\"\ngeometry = \"explod\"\n"))
    .unwrap_err()
    .to_string();
    assert!(
        s.starts_with("t.fx.toml:")
            && s.contains("unknown geometry program `explod`")
            && s.contains("explode, fins, normals"),
        "{s}"
    );
    let s = parse("[effect]\nname = \"t\"\n[[technique]]\nname = \"a\"\n[[technique.pass]]\nname = \"p\"\ngeometry = \"fins\"\n")
    .unwrap_err()
    .to_string();
    assert!(
        s.contains("geometry program `fins` needs parameter `fin_length`"),
        "{s}"
    );
}

#[test]
fn mirrored_passes_explode_outwards_too() {
    use glam::{Mat4, Vec3, Vec4};
    use protok::{GeometryEmitter, GeometryInput, Topology, VertexOutput};
    use protok_scene::render::StdVaryings;
    let mut params = builtin_effect("geometry").unwrap().params();
    params.apply_assignments(&["explode=0.5"]).unwrap();
    let material = protok_scene::scene::Material::default();
    let moved_z = |mirrored: bool, xs: [f32; 3]| {
        let ctx = VertexContext {
            world: Mat4::IDENTITY,
            normal_matrix: glam::Mat3::IDENTITY,
            view: Mat4::IDENTITY,
            view_projection: Mat4::IDENTITY,
            eye: Vec3::new(0.0, 0.0, 5.0),
            params: &params,
            lights: &[],
            material: &material,
            time: 0.0,
            scene_bounds: (Vec3::splat(-1.0), Vec3::ONE),
            shadow_view: None,
            billboards: None,
            mirrored,
        };
        let stage = Registry::with_builtin()
            .geometry_program("explode")
            .unwrap()
            .make(&ctx);
        // A triangle in z = 1 whose outward side is +z (counter-clockwise from +z when
        // xs = [0, 1, 0]; the mirror image x -> -x is wound the other way).
        let tri: Vec<VertexOutput<StdVaryings>> = [(xs[0], 0.0), (xs[1], 0.0), (xs[2], 1.0)]
            .iter()
            .map(|&(x, y)| {
                let world = Vec3::new(x, y, 1.0);
                VertexOutput::new(
                    world.extend(1.0),
                    StdVaryings {
                        world,
                        color: Vec4::ONE,
                        ..Default::default()
                    },
                )
            })
            .collect();
        let (mut v, mut s) = (Vec::new(), Vec::new());
        stage.shade(
            &GeometryInput::new(&tri, Topology::TriangleList, 0, 0, 0),
            &mut GeometryEmitter::new(&mut v, &mut s, 3),
        );
        v[0].varyings.world.z - 1.0
    };
    assert!((moved_z(false, [0.0, 1.0, 0.0]) - 0.5).abs() < 1e-6);
    assert!(
        (moved_z(true, [0.0, -1.0, 0.0]) - 0.5).abs() < 1e-6,
        "the mirror image moves outwards"
    );
    assert!(
        (moved_z(false, [0.0, -1.0, 0.0]) + 0.5).abs() < 1e-6,
        "unflagged, it would move inwards"
    );
}
