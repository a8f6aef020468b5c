//! The geometry-stage demonstrations do what they exist for: the particle state after N
//! stream-output updates is N CPU steps, each live particle becomes one quad; fins stand on
//! exactly the silhouette edges; the fractal has 4^n tetrahedra where the recursion puts
//! them; true displacement moves every new vertex by height times scale.
use protok::glam::{Mat4, Vec2, Vec3};
use protok::*;
use protok_fx::geometry::displacement::{
    grid, height_texture, HeightField, PlainVs, TrueDisplacement,
};
use protok_fx::geometry::fins::{FinGs, FinVarying, FinVs};
use protok_fx::geometry::fractal::{grow, Tetrahedron};
use protok_fx::geometry::particles::{Fountain, ParticleSystem};
use protok_fx::geometry::{mesh_vertices, render_demo, MeshVs, DEMOS};
use std::collections::{BTreeSet, HashMap};

fn device() -> Device {
    Device::new(2).unwrap()
}

#[test]
fn particle_updates_by_stream_output_equal_cpu_steps_and_live_particles_become_quads() {
    let d = device();
    let fountain = Fountain::default();
    let mut ps = ParticleSystem::new(5000, fountain).unwrap();
    let mut cpu = ps.particles().to_vec();
    for _ in 0..90 {
        ps.update(&d).unwrap();
        cpu = cpu.iter().map(|p| fountain.step(p)).collect();
    }
    assert_eq!(ps.particles(), &cpu[..]);
    let alive = cpu.iter().filter(|p| p.age >= 0.0).count() as u64;
    assert!(
        alive > 2000 && alive < 5000,
        "{alive} of 5000 born after 1.5 s"
    );
    assert!(
        cpu.iter().all(|p| p.position.y >= 0.0),
        "nothing falls through the floor"
    );
    let mut c = ColorTarget::new(64, 64, ColorFormat::Rgba8Unorm).unwrap();
    let mut z = DepthStencilTarget::new(64, 64, DepthFormat::D32Float).unwrap();
    z.clear_depth(1.0);
    let eye = Vec3::new(0.0, 1.0, 6.0);
    let view = Mat4::look_at_rh(eye, Vec3::Y, Vec3::Y);
    let proj = Mat4::perspective_rh(0.8, 1.0, 0.1, 50.0);
    let st = ps
        .draw(
            &d,
            &mut RenderTargets::new().color(&mut c).depth(&mut z),
            view,
            proj,
            0.03,
        )
        .unwrap();
    assert_eq!(st.geometry_invocations, 5000);
    assert_eq!(
        st.geometry_primitives,
        2 * alive,
        "one quad (two triangles) per live particle"
    );
    assert!(st.raster.fragments_written > 0);
}

/// Silhouette edges by brute force: edges (by position) of exactly two triangles, one facing
/// the eye and one facing away.
fn cpu_silhouette(positions: &[Vec3], indices: &[u32], eye: Vec3) -> BTreeSet<[[i32; 3]; 2]> {
    let key = |p: Vec3| p.to_array().map(|x| (x * 1e4).round() as i32);
    let mut edges: HashMap<[[i32; 3]; 2], Vec<bool>> = HashMap::new();
    for t in indices.chunks(3) {
        let p = [0, 1, 2].map(|i| positions[t[i] as usize]);
        let faces = (p[1] - p[0]).cross(p[2] - p[0]).dot(eye - p[0]) > 0.0;
        for e in 0..3 {
            let (a, b) = (key(p[e]), key(p[(e + 1) % 3]));
            edges
                .entry(if a < b { [a, b] } else { [b, a] })
                .or_default()
                .push(faces);
        }
    }
    edges
        .into_iter()
        .filter(|(_, f)| f.len() == 2 && f[0] != f[1])
        .map(|(k, _)| k)
        .collect()
}

#[test]
fn fins_stand_on_exactly_the_silhouette_edges() {
    let mesh = protok_scene::procedural::torus(1.0, 0.4, 48, 24);
    let verts = mesh_vertices(&mesh);
    let adj = triangle_adjacency(&mesh.positions, &mesh.indices).unwrap();
    let eye = Vec3::new(0.3, 2.0, 3.0);
    let vp = Mat4::perspective_rh(0.8, 1.0, 0.1, 20.0) * Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
    let expected = cpu_silhouette(&mesh.positions, &mesh.indices, eye);
    assert!(expected.len() > 48, "{} silhouette edges", expected.len());
    let mut buf = StreamBuffer::new(100_000).unwrap();
    let mut so = StreamOutput::new().buffer(&mut buf, |o: &VertexOutput<FinVarying>| *o);
    let st = device()
        .stream_out_geometry(
            &Pipeline {
                topology: Topology::TriangleListWithAdjacency,
                ..Pipeline::default()
            },
            &FinVs(MeshVs {
                model: Mat4::IDENTITY,
                view_projection: vp,
                color: Vec3::ONE,
            }),
            &FinGs {
                eye,
                view_projection: vp,
                length: 0.1,
                strands: 100.0,
            },
            &Draw::new(&verts).indexed(Indices::U32(&adj)),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(
        st.geometry_primitives,
        2 * expected.len() as u64,
        "one fin per silhouette edge"
    );
    let key = |p: Vec3| p.to_array().map(|x| (x * 1e4).round() as i32);
    // Each fin is a strip (root a, root b, tip a, tip b): two triangles, six records.
    let got: BTreeSet<[[i32; 3]; 2]> = buf
        .vertices()
        .chunks(6)
        .map(|fin| {
            let (a, b) = (key(fin[0].varyings.world), key(fin[1].varyings.world));
            assert_eq!((fin[0].varyings.uv.y, fin[2].varyings.uv.y), (0.0, 1.0));
            if a < b {
                [a, b]
            } else {
                [b, a]
            }
        })
        .collect();
    assert_eq!(got, expected);
}

#[test]
fn the_fractal_has_four_to_the_n_tetrahedra_where_the_recursion_puts_them() {
    let (level4, stats) = grow(&device(), Tetrahedron::UNIT, 4).unwrap();
    assert_eq!(level4.len(), 256);
    assert_eq!(stats.len(), 4);
    assert_eq!(stats[3].stream.primitives_written, 256);
    let mut cpu = vec![Tetrahedron::UNIT];
    for _ in 0..4 {
        cpu = cpu.iter().flat_map(|t| t.children()).collect();
    }
    assert_eq!(level4, cpu);
    // Volume halves every generation: 4 copies of 1/8 the volume.
    let volume: f32 = level4.iter().map(|t| t.size.powi(3)).sum();
    assert!((volume - 0.5f32.powi(4)).abs() < 1e-6);
}

#[test]
fn true_displacement_moves_every_new_vertex_by_height_times_scale() {
    let tex = height_texture(64, 3).unwrap();
    let field = HeightField {
        texture: &tex,
        sampler: Sampler::default(),
        scale: 0.3,
    };
    let size = 2.0;
    let (verts, idx) = grid(size, 4);
    let mut buf = StreamBuffer::new(32 * 16 * 3).unwrap();
    let mut so = StreamOutput::new().buffer(
        &mut buf,
        |o: &VertexOutput<protok_fx::geometry::Surface>| o.varyings.world,
    );
    let st = device()
        .stream_out_geometry(
            &Pipeline::default(),
            &PlainVs,
            &TrueDisplacement::<4> {
                field,
                view_projection: Mat4::IDENTITY,
            },
            &Draw::new(&verts).indexed(Indices::U32(&idx)),
            &mut so,
        )
        .unwrap();
    drop(so);
    assert_eq!(
        st.geometry_primitives,
        32 * 16,
        "4 x 4 new triangles per triangle"
    );
    assert_eq!(st.stream.primitives_written, 32 * 16);
    let mut lattice = BTreeSet::new();
    for p in buf.vertices() {
        let uv = Vec2::new(p.x / size + 0.5, p.z / size + 0.5);
        let h = field.sampler.sample_level(&tex, uv, 0.0).x * field.scale;
        assert!((p.y - h).abs() < 1e-4, "at {p}: y {} but height {h}", p.y);
        lattice.insert(((p.x * 1e3).round() as i32, (p.z * 1e3).round() as i32));
    }
    // The 4x4 grid subdivided 4x4: a 17 x 17 lattice of distinct points.
    assert_eq!(lattice.len(), 17 * 17);
}

#[test]
fn every_demo_renders_something_and_unknown_names_are_errors() {
    let d = device();
    for (name, _) in DEMOS {
        let f = render_demo(name, &d, 80, 48).unwrap();
        let bg = f.image.pixel(0, 0);
        let differing = (0..48)
            .flat_map(|y| (0..80).map(move |x| (x, y)))
            .filter(|&(x, y)| (f.image.pixel(x, y) - bg).abs().max_element() > 0.05)
            .count();
        assert!(
            differing > 80 * 48 / 20,
            "{name}: only {differing} pixels drawn"
        );
        assert!(
            f.passes.iter().any(|(_, s)| s.geometry_invocations > 0),
            "{name}"
        );
    }
    let e = render_demo("nope", &d, 8, 8).err().unwrap().to_string();
    assert!(e.contains("particles") && e.contains("nope"), "{e}");
}
