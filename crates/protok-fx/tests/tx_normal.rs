//! Bump mapping, normal mapping and displacement (texturing::bump) against independent
//! expectations: the displaced surface a normal map encodes, the two tangent frames, the
//! vertex displacement itself, and the normal map and MikkTSpace conventions.
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_fx::geometry::displacement::{DisplaceVs, HeightField, UvVertex};
use protok_fx::texturing::bump::*;
use protok_fx::texturing::{self, object_vs, MeshBuffers, Sun};
use protok_scene::mesh::Mesh;
use protok_scene::procedural;
use protok_scene::render::StdVaryings;
use protok_scene::textures::normal_map_from_height;
use std::f32::consts::TAU;

fn device() -> Device {
    Device::new(2).unwrap()
}

/// Targets `w` x `h`: one Rgba32Float colour target per `colors`, cleared to zero, and depth.
fn float_targets(w: u32, h: u32, colors: usize) -> (Vec<ColorTarget>, DepthStencilTarget) {
    let c = (0..colors)
        .map(|_| {
            let mut t = ColorTarget::new(w, h, ColorFormat::Rgba32Float).unwrap();
            t.clear(Vec4::ZERO);
            t
        })
        .collect();
    (
        c,
        DepthStencilTarget::new(w, h, DepthFormat::D32Float).unwrap(),
    )
}

/// The smooth test height field over [0, 1]^2 (tiling, in [0.05, 0.95]) and its gradient.
fn field(u: f32, v: f32) -> (f32, Vec2) {
    let (a, b) = ((2.0 * TAU * u).sin(), (TAU * v).cos());
    let c = (TAU * (u + 2.0 * v)).sin();
    let h = 0.5 + 0.25 * a * b + 0.2 * c;
    let dc = (TAU * (u + 2.0 * v)).cos() * TAU * 0.2;
    let du = 0.25 * (2.0 * TAU) * (2.0 * TAU * u).cos() * b + dc;
    let dv = -0.25 * a * TAU * (TAU * v).sin() + 2.0 * dc;
    (h, Vec2::new(du, dv))
}

/// Diffuse only, from the interpolated normal: the reference shading of the displaced grid.
struct Diffuse {
    to_light: Vec3,
}

impl FragmentShader for Diffuse {
    type Varyings = StdVaryings;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let n = f.varyings().normal.normalize();
        Some(Vec3::splat(n.dot(self.to_light).max(0.0)).extend(1.0))
    }
}

/// Differences of two grey images in 1/255 units: (mean, fraction within `within`).
fn compare(a: &ColorTarget, b: &ColorTarget, within: f32) -> (f32, f32) {
    let (a, b) = (a.read_linear(), b.read_linear());
    let d: Vec<f32> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.x - y.x).abs() * 255.0)
        .collect();
    let mean = d.iter().sum::<f32>() / d.len() as f32;
    let close = d.iter().filter(|&&e| e <= within).count() as f32 / d.len() as f32;
    (mean, close)
}

#[test]
fn a_normal_mapped_flat_plane_shades_like_the_displaced_surface_it_encodes() {
    let device = device();
    // The plane [-1, 1]^2 (u along +x, v along +z) seen straight down through an
    // orthographic camera that fits it to the image: a pixel sees the same (x, z) whether
    // the surface is displaced along y or not.
    const N: u32 = 256;
    let (size, scale, px) = (2.0f32, 0.2f32, 128u32);
    let vp = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::Y * 3.0, Vec3::ZERO, Vec3::NEG_Z);
    let to_light = Vec3::new(0.5, 0.8, 0.3).normalize();
    let sun = Sun {
        to_light,
        color: Vec3::ONE,
        ambient: Vec3::ZERO,
        eye: Vec3::Y * 3.0,
    };
    let heights: Vec<f32> = (0..N * N)
        .map(|i| {
            let (x, y) = (i % N, i / N);
            field((x as f32 + 0.5) / N as f32, (y as f32 + 0.5) / N as f32).0
        })
        .collect();
    // A texel's height difference times the strength is the world slope.
    let normal_map = normal_map_from_height(&heights, N, N, scale * N as f32 / size);
    let height_tex = height_texture_from(&heights, N, N).unwrap();
    let pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    let flat = MeshBuffers::new(&procedural::plane(size, 1));
    let vs = object_vs(Mat4::IDENTITY, vp);
    let sampler = Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    };
    let render = |fs: &dyn Fn(&mut RenderTargets) -> DrawStats| {
        let (mut c, mut d) = float_targets(px, px, 1);
        let mut t = RenderTargets::new().color(&mut c[0]).depth(&mut d);
        fs(&mut t);
        drop(t);
        c.pop().unwrap()
    };
    let normal_mapped = render(&|t| {
        let fs = NormalMapFs {
            normal_map: &normal_map,
            sampler,
            tiling: Vec2::ONE,
            frame: TangentFrame::Vertex,
            albedo: Albedo::Constant(Vec3::ONE),
            sun,
            specular: (0.0, 1.0),
        };
        device.draw(t, &pipeline, &vs, &fs, &flat.draw()).unwrap()
    });
    // The displaced surface, independently: a 128 x 128 grid (one cell a pixel) moved to
    // y = scale h(u, v), with the analytic normal (-scale h_u / size, 1, -scale h_v / size).
    let mut grid: Mesh = procedural::plane(size, 128);
    for i in 0..grid.positions.len() {
        let uv = grid.uvs[i];
        let (h, g) = field(uv.x, uv.y);
        grid.positions[i].y = scale * h;
        grid.normals[i] = Vec3::new(-scale * g.x / size, 1.0, -scale * g.y / size).normalize();
    }
    let grid = MeshBuffers::new(&grid);
    let displaced = render(&|t| {
        device
            .draw(t, &pipeline, &vs, &Diffuse { to_light }, &grid.draw())
            .unwrap()
    });
    // Tolerances: the normal map stores each component in 8 bits (+-0.5/255, so N.L moves
    // by up to ~0.8/255, more after bilinear filtering and renormalising), its central
    // differences and the grid's linearly interpolated normals each err by well under 1%
    // of the slope for a field of 2-3 periods over 256 texels / 128 cells: mean < 1/255,
    // 99% of pixels within 2/255 (measured: mean 0.35/255, all within 2/255). A wrong sign
    // or axis of the frame errs by tens of levels (a flipped bitangent: mean 25/255).
    let (mean, close) = compare(&normal_mapped, &displaced, 2.0);
    eprintln!("normal map vs displaced: mean {mean}/255, {close} within 2/255");
    assert!(
        mean < 1.0 && close >= 0.99,
        "normal map: mean {mean}/255, {close} within 2/255"
    );

    // Bump mapping from the height texture itself, no 8-bit storage: texture-space
    // differences through the vertex tangents match more closely still (measured: mean
    // 0.04/255; the grid's interpolation is then the main error).
    let bumped = render(&|t| {
        let fs = BumpFs {
            height: HeightMap {
                texture: &height_tex,
                sampler,
                tiling: Vec2::ONE,
                scale,
            },
            method: BumpMethod::TextureSpace {
                uv_extent: Vec2::splat(size),
            },
            albedo: Albedo::Constant(Vec3::ONE),
            sun,
            specular: (0.0, 1.0),
        };
        device.draw(t, &pipeline, &vs, &fs, &flat.draw()).unwrap()
    });
    let (mean, close) = compare(&bumped, &displaced, 1.0);
    eprintln!("texture-space bump vs displaced: mean {mean}/255, {close} within 1/255");
    assert!(
        mean < 0.5 && close >= 0.99,
        "texture-space bump: mean {mean}/255, {close} within 1/255"
    );

    // The screen-space surface gradient differentiates the height over one pixel (fine
    // derivatives: a forward difference shared by the quad's two lanes, half a pixel off
    // centre, about 0.1 rad of the field's phase here): looser, mean < 2.5/255, 95% within
    // 6/255 (measured: mean 0.95/255).
    let screen = render(&|t| {
        let fs = BumpFs {
            height: HeightMap {
                texture: &height_tex,
                sampler,
                tiling: Vec2::ONE,
                scale,
            },
            method: BumpMethod::ScreenSpace,
            albedo: Albedo::Constant(Vec3::ONE),
            sun,
            specular: (0.0, 1.0),
        };
        device.draw(t, &pipeline, &vs, &fs, &flat.draw()).unwrap()
    });
    let (mean, close) = compare(&screen, &displaced, 6.0);
    eprintln!("screen-space bump vs displaced: mean {mean}/255, {close} within 6/255");
    assert!(
        mean < 2.5 && close >= 0.95,
        "screen-space bump: mean {mean}/255, {close} within 6/255"
    );

    // And the surface is not flat: unperturbed shading differs from all of these.
    let plain = render(&|t| {
        device
            .draw(t, &pipeline, &vs, &Diffuse { to_light }, &flat.draw())
            .unwrap()
    });
    let (mean, _) = compare(&plain, &displaced, 3.0);
    assert!(mean > 15.0, "the field's relief shades: {mean}/255");
}

/// Writes the MikkTSpace vertex tangent and the derivative frame's tangent of a fragment
/// (w: handedness), and in the second target's w whether the fragment is away from the
/// poles and the silhouette.
struct BothFrames {
    eye: Vec3,
}

impl FragmentShader for BothFrames {
    type Varyings = StdVaryings;
    type Output = [Vec4; 2];
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<[Vec4; 2]> {
        let v = f.varyings();
        let n = v.normal.normalize();
        let a = fragment_tangent(f, n, TangentFrame::Vertex, Vec2::ONE)?;
        let b = fragment_tangent(f, n, TangentFrame::Derivatives, Vec2::ONE)?;
        let view = (self.eye - v.world).normalize();
        let interior = n.y.abs() < 0.8 && n.dot(view) > 0.3 && v.uv0.x > 0.02 && v.uv0.x < 0.98;
        Some([
            a.truncate().extend(a.w),
            b.truncate().extend(if interior { 2.0 * b.w } else { 0.0 }),
        ])
    }
}

#[test]
fn tangent_frames_from_ddx_ddy_and_from_mikktspace_agree_on_a_smooth_mesh() {
    let device = device();
    let mut sphere = procedural::uv_sphere(1.0, 64, 128);
    sphere.compute_tangents_mikktspace().unwrap();
    let mesh = MeshBuffers::new(&sphere);
    let eye = Vec3::new(0.3, 0.4, 2.8);
    let px = 160;
    let vp = texturing::view_projection(eye, Vec3::ZERO, px, px);
    let (mut c, mut d) = float_targets(px, px, 2);
    let (c0, c1) = c.split_at_mut(1);
    let mut t = RenderTargets::new()
        .color(&mut c0[0])
        .color(&mut c1[0])
        .depth(&mut d);
    let pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        raster: RasterState {
            cull: CullMode::Back,
            ..RasterState::default()
        },
        ..Pipeline::default()
    };
    // Rotated so that neither frame is axis-aligned in world space.
    let world = Mat4::from_rotation_y(0.7) * Mat4::from_rotation_x(0.3);
    device
        .draw(
            &mut t,
            &pipeline,
            &object_vs(world, vp),
            &BothFrames { eye },
            &mesh.draw(),
        )
        .unwrap();
    drop(t);
    let (a, b) = (c[0].read_linear(), c[1].read_linear());
    let (mut n, mut close, mut same_hand) = (0, 0, 0);
    for (ta, tb) in a.iter().zip(&b) {
        if tb.w == 0.0 {
            continue;
        }
        n += 1;
        let cos = ta.truncate().dot(tb.truncate());
        if cos > 5f32.to_radians().cos() {
            close += 1;
        }
        if ta.w * 2.0 == tb.w {
            same_hand += 1;
        }
    }
    assert!(n > 5000, "{n} interior pixels");
    let (close, same_hand) = (close as f32 / n as f32, same_hand as f32 / n as f32);
    eprintln!("{n} pixels: {close} within 5 degrees, {same_hand} of the same handedness");
    assert!(close >= 0.99, "{close} of the pixels within 5 degrees");
    assert!(
        same_hand >= 0.99,
        "{same_hand} of the pixels of the same handedness"
    );
}

#[test]
fn vertex_displacement_moves_vertices_by_the_height_times_the_scale() {
    // A 16 x 8 R32Float height texture of hashed values, with a mip chain (whose coarser
    // levels average the texels: the explicit level 0 must not see them).
    let (w, h) = (16u32, 8u32);
    let value = |x: u32, y: u32| ((x * 7 + y * 13) % 17) as f32 / 16.0;
    let bytes = (0..h)
        .flat_map(|y| (0..w).map(move |x| value(x, y)))
        .flat_map(f32::to_le_bytes)
        .collect();
    let mut texture = Texture::new(w, h, ColorFormat::R32Float, bytes).unwrap();
    texture.generate_mipmaps();
    let scale = 0.3;
    let vp = texturing::view_projection(Vec3::new(0.0, 2.0, 3.0), Vec3::ZERO, 64, 64);
    let vs = DisplaceVs {
        field: HeightField {
            texture: &texture,
            sampler: Sampler {
                mip_filter: MipFilter::Linear,
                ..Sampler::default()
            },
            scale,
        },
        view_projection: vp,
        derivatives: (Vec3::X, Vec3::Z),
    };
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            // At the texel centre, with a normal that is not the plane's.
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let position = Vec3::new(x as f32 * 0.1 - 0.8, 0.05 * y as f32, y as f32 * 0.1);
            let normal = Vec3::new((x as f32).sin(), 1.0, (y as f32).cos()).normalize();
            let out = vs.shade(
                &UvVertex {
                    position,
                    normal,
                    uv,
                },
                VertexIds::default(),
            );
            let expect = position + normal * value(x, y) * scale;
            let got = out.varyings.world;
            assert!(
                (got - expect).length() < 1e-5,
                "texel ({x}, {y}): {got} vs {expect}"
            );
            let clip = vp * expect.extend(1.0);
            assert!((out.position - clip).length() < 1e-4 * clip.w.abs().max(1.0));
            checked += 1;
        }
    }
    assert_eq!(checked, 128);
}

#[test]
fn normal_map_and_mikktspace_conventions() {
    // A flat height field: (128, 128, 255) everywhere.
    let (w, h) = (8u32, 8u32);
    let flat = normal_map_from_height(&vec![0.3; 64], w, h, 5.0);
    assert!(flat.mip_levels()[0]
        .data
        .chunks_exact(4)
        .all(|t| t == [128, 128, 255, 255]));
    // A ramp rising along x (u): the normal leans towards -u (red below 128), not along v.
    let ramp: Vec<f32> = (0..64).map(|i| (i % 8) as f32 * 0.05).collect();
    let tilted = normal_map_from_height(&ramp, w, h, 4.0);
    let expect = Vec3::new(-4.0 * 0.05, 0.0, 1.0).normalize();
    for y in 0..h {
        for x in 1..w - 1 {
            // (the edge columns wrap around to the other end of the ramp)
            let t = tilted.fetch(0, x, y).truncate() * 2.0 - Vec3::ONE;
            assert!((t - expect).length() < 0.01, "({x}, {y}): {t}");
        }
    }
    // Rising along y (v, down the rows): green below 128.
    let ramp_v: Vec<f32> = (0..64).map(|i| (i / 8) as f32 * 0.05).collect();
    let t = normal_map_from_height(&ramp_v, w, h, 4.0).fetch(0, 3, 3);
    assert!(t.y < 0.45 && (t.x - 0.5).abs() < 0.01, "{t}");

    // MikkTSpace on a plane with u along +x and v along +z: T = +x, and v along +z is
    // w N x T = w (+y x +x) = -w z, so w = -1; orthogonal to the normal; the same frame as
    // the project's own tangents.
    let mut plane = procedural::plane(2.0, 4);
    let lengyel = plane.tangents.clone();
    plane.compute_tangents_mikktspace().unwrap();
    assert_eq!(plane.vertex_count(), 25);
    for ((t, n), l) in plane.tangents.iter().zip(&plane.normals).zip(&lengyel) {
        assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
        assert_eq!(t.w, -1.0);
        assert!(t.truncate().dot(*n).abs() < 1e-6);
        assert!((*t - *l).length() < 1e-5);
    }
    // The derivative frame of the same plane: screen x along +x, screen y along +z.
    let t = derivative_frame(
        Vec3::Y,
        Vec3::X * 0.01,
        Vec3::Z * 0.01,
        Vec2::new(0.005, 0.0),
        Vec2::new(0.0, 0.005),
    )
    .unwrap();
    assert!((t - Vec4::new(1.0, 0.0, 0.0, -1.0)).length() < 1e-6, "{t}");
    // The surface gradient of h = 0.5 x on that plane tilts the normal towards -x.
    let n = surface_gradient_normal(Vec3::Y, Vec3::X * 0.01, Vec3::Z * 0.01, 0.005, 0.0);
    assert!(
        (n - Vec3::new(-0.5, 1.0, 0.0).normalize()).length() < 1e-5,
        "{n}"
    );
}

#[test]
fn the_demos_render_with_their_pictures() {
    let device = device();
    for name in ["bump", "normal_map", "displacement"] {
        let start = std::time::Instant::now();
        let frame = texturing::render_demo(name, &device, 128, 64).unwrap();
        eprintln!("{name}: {:?} at 128 x 64", start.elapsed());
        assert_eq!((frame.image.width(), frame.image.height()), (128, 64));
        assert_eq!(frame.passes.len(), 2, "{name}");
        assert!(
            frame
                .passes
                .iter()
                .all(|(_, s)| s.raster.fragments_shaded > 0),
            "{name}: every pass draws"
        );
        assert!(!frame.pictures.is_empty(), "{name}");
        for p in &frame.pictures {
            assert_eq!(p.rgba.len(), (p.width * p.height * 4) as usize);
        }
        if let Some(p) = frame.pictures.iter().find(|p| p.name == "normal_map") {
            // Why normal maps are blue: mostly flat, (0.5, 0.5, 1).
            let mean = |c: usize| {
                p.rgba.chunks_exact(4).map(|t| t[c] as f32).sum::<f32>() / (p.rgba.len() / 4) as f32
            };
            assert!(mean(2) > 200.0, "{name}: blue {}", mean(2));
            assert!((mean(0) - 128.0).abs() < 12.0 && (mean(1) - 128.0).abs() < 12.0);
        }
    }
}
