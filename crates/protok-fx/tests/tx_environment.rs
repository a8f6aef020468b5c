//! Environment mapping does what it claims: a cube-mapped mirror sphere shows, at known
//! pixels, the face the reflected view ray selects; a cube rendered into six faces holds at
//! each texel the direction `cube_direction` gives it; the generated sphere map looked up
//! with the sphere-map formula gives the environment's colour in that direction; cube maps
//! load from images (and refuse mismatched faces, naming the file); Fresnel and HDR behave.
use protok::glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use protok::resources::target::save_png_rgba8;
use protok::*;
use protok_fx::texturing::environment::*;
use protok_fx::texturing::{object_vs, render_demo, MeshBuffers};
use protok_scene::procedural;
use protok_scene::render::StdVaryings;
use protok_scene::textures::{sky_color, sky_cube, sun_direction};
use std::path::PathBuf;

fn device() -> Device {
    Device::new(2).unwrap()
}

/// Six distinct solid colours, exactly representable.
const FACE_COLORS: [[f32; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 1.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
];

fn solid_cube(size: u32) -> Texture {
    let f = ColorFormat::Rgba32Float;
    let faces: [Vec<u8>; 6] = std::array::from_fn(|i| {
        let mut px = [0u8; 16];
        let [r, g, b] = FACE_COLORS[i];
        f.encode(Vec4::new(r, g, b, 1.0), &mut px);
        px.repeat(size as usize * size as usize)
    });
    let mut t = Texture::new_cube(size, f, faces).unwrap();
    t.generate_mipmaps();
    t
}

/// The face of the major axis of `d` (the test's own rule) and the ratio of the second
/// largest component to the largest (how close to a face edge).
fn major_face(d: Vec3) -> (usize, f32) {
    let a = d.abs().to_array();
    let k = (0..3)
        .max_by(|&i, &j| a[i].partial_cmp(&a[j]).unwrap())
        .unwrap();
    let second = (0..3).filter(|&i| i != k).map(|i| a[i]).fold(0.0, f32::max);
    let neg = d.to_array()[k] < 0.0;
    (2 * k + neg as usize, second / a[k])
}

/// An orthographic view of [-1.25, 1.25]² down -z, and the world x, y of a pixel centre.
const HALF: f32 = 1.25;
fn ortho_vp() -> Mat4 {
    Mat4::orthographic_rh(-HALF, HALF, -HALF, HALF, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::Z * 5.0, Vec3::ZERO, Vec3::Y)
}
fn pixel_xy(x: u32, y: u32, size: u32) -> Vec2 {
    Vec2::new(
        -HALF + 2.0 * HALF * (x as f32 + 0.5) / size as f32,
        HALF - 2.0 * HALF * (y as f32 + 0.5) / size as f32,
    )
}

fn draw_mirror_sphere(reflectance: Reflectance, env: &Texture, size: u32) -> ColorTarget {
    let mut c = ColorTarget::new(size, size, ColorFormat::Rgba32Float).unwrap();
    let mut d = DepthStencilTarget::new(size, size, DepthFormat::D32Float).unwrap();
    d.clear_depth(1.0);
    let sphere = MeshBuffers::new(&procedural::uv_sphere(1.0, 64, 128));
    let pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    let mut targets = RenderTargets::new().color(&mut c).depth(&mut d);
    device()
        .draw(
            &mut targets,
            &pipeline,
            &object_vs(Mat4::IDENTITY, ortho_vp()),
            &EnvironmentReflection {
                environment: env,
                sampler: Sampler::TRILINEAR,
                view: ViewRay::Direction(Vec3::NEG_Z),
                reflectance,
                tone: ToneMap::LINEAR,
            },
            &sphere.draw(),
        )
        .unwrap();
    drop(targets);
    c
}

#[test]
fn cube_mapped_mirror_sphere_shows_the_face_the_reflected_view_ray_selects() {
    let size = 160;
    let env = solid_cube(32);
    let image = draw_mirror_sphere(Reflectance::MIRROR, &env, size);
    let mut checked = [0usize; 6];
    for y in (0..size).step_by(3) {
        for x in (0..size).step_by(3) {
            let p = pixel_xy(x, y, size);
            if p.length_squared() > 0.96 * 0.96 {
                continue;
            }
            // The sphere's normal at the pixel, the view ray (0, 0, -1) reflected about it.
            let n = Vec3::new(p.x, p.y, (1.0 - p.length_squared()).sqrt());
            let i = Vec3::NEG_Z;
            let r = i - 2.0 * n.dot(i) * n;
            let (face, edge) = major_face(r);
            if edge > 0.85 {
                continue; // near a face edge, where filtering blends neighbours
            }
            assert_eq!(cube_face(r).0 as usize, face, "the sampler's rule agrees");
            let got = image.pixel(x, y).truncate();
            let want = Vec3::from(FACE_COLORS[face]);
            assert!(
                (got - want).abs().max_element() < 1.5 / 255.0,
                "pixel ({x}, {y}): n {n}, reflected ray {r} selects face {}: want {want}, got {got}",
                FACE_NAMES[face]
            );
            checked[face] += 1;
        }
    }
    assert!(
        checked.iter().all(|&c| c >= 3),
        "every face seen at several pixels: {checked:?}"
    );
    // Outside the sphere nothing was drawn.
    assert_eq!(image.pixel(1, 1), Vec4::ZERO);

    // With Fresnel at normal incidence (the centre pixel, reflecting +z) the colour is
    // base (1 - F0) + env F0.
    let f0 = 0.25;
    let base = Vec3::new(0.2, 0.4, 0.6);
    let fresnel = draw_mirror_sphere(
        Reflectance {
            base,
            fresnel: Fresnel::Schlick(Vec3::splat(f0)),
            sun: None,
        },
        &env,
        size,
    );
    let centre = fresnel.pixel(size / 2, size / 2).truncate();
    let p = pixel_xy(size / 2, size / 2, size);
    let cos = (1.0 - p.length_squared()).sqrt();
    let f = f0 + (1.0 - f0) * (1.0 - cos).powi(5);
    let want = base * (1.0 - f) + Vec3::from(FACE_COLORS[4]) * f;
    assert!(
        (centre - want).abs().max_element() < 2e-3,
        "Fresnel at the centre: want {want}, got {centre}"
    );
    // Near the rim (grazing) the reflection dominates: F close to 1.
    let (x, y) = (
        size / 2 + (0.985 * size as f32 / (2.0 * HALF)) as u32,
        size / 2,
    );
    let p = pixel_xy(x, y, size);
    assert!(p.length() < 1.0);
    let rim = fresnel.pixel(x, y).truncate();
    let r = reflect(
        Vec3::NEG_Z,
        Vec3::new(p.x, p.y, (1.0 - p.length_squared()).sqrt()),
    );
    let env_colour = Vec3::from(FACE_COLORS[major_face(r).0]);
    assert!(
        (rim - env_colour).length() < (rim - base).length(),
        "at grazing incidence the reflection ({env_colour}) outweighs the base: {rim}"
    );
}

/// Writes the world direction from `centre` (as `d / 2 + 1/2`).
struct DirectionFs {
    centre: Vec3,
}
impl FragmentShader for DirectionFs {
    type Varyings = StdVaryings;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let d = (f.varyings().world - self.centre).normalize();
        Some((d * 0.5 + Vec3::splat(0.5)).extend(1.0))
    }
}

#[test]
fn rendering_into_six_faces_puts_each_direction_where_cube_direction_says() {
    let d = device();
    let centre = Vec3::new(1.0, 2.0, -3.0);
    // A box around the centre, seen from inside; culled back faces check the front face.
    let room = MeshBuffers::new(&procedural::cube(20.0));
    let size = 24;
    let (cube, stats) = render_cube_map(centre, size, Vec3::ZERO, |face, targets| {
        let mut pipeline = face.pipeline();
        pipeline.raster.cull = CullMode::Front; // the inside of the box faces the centre
        Ok(d.draw(
            targets,
            &pipeline,
            &object_vs(Mat4::from_translation(centre), face.view_projection),
            &DirectionFs { centre },
            &room.draw(),
        )?)
    })
    .unwrap();
    assert!(stats.primitives_rasterized > 0);
    assert_eq!(cube.kind(), TextureKind::Cube);
    assert_eq!(cube.format(), ColorFormat::Rgba16Float);
    let mut worst = 0.0f32;
    for face in 0..6 {
        for y in 0..size {
            for x in 0..size {
                let s = 2.0 * (x as f32 + 0.5) / size as f32 - 1.0;
                let t = 2.0 * (y as f32 + 0.5) / size as f32 - 1.0;
                let want = cube_direction(face, s, t).normalize();
                let got = cube.fetch_layer(0, x, y, face).truncate() * 2.0 - Vec3::ONE;
                assert!(
                    (got - want).length() < 4e-3,
                    "face {} texel ({x}, {y}): direction {got}, cube_direction says {want}",
                    FACE_NAMES[face as usize]
                );
                worst = worst.max((got - want).length());
                // And the sampler reads that texel for that direction.
                let (f, uv) = cube_face(want);
                assert_eq!(f, face);
                let texel = (uv * size as f32).floor();
                assert_eq!((texel.x as u32, texel.y as u32), (x, y));
            }
        }
    }
}

#[test]
fn the_generated_sphere_map_looked_up_with_the_formula_gives_the_environment() {
    let env_colour = |d: Vec3| {
        let d = d.normalize();
        Vec3::new(0.5 + 0.5 * d.x, 0.5 + 0.5 * d.y, 0.5 + 0.5 * d.z)
    };
    let env = cube_from_fn(64, |d| env_colour(d).extend(1.0)).unwrap();
    // A sphere map for a camera turned 90° about y: its view space's -z is world -x.
    let view_to_world = Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let (map, _) = generate_sphere_map(&device(), &env, 256, view_to_world).unwrap();
    let sampler = Sampler::BILINEAR;
    let dirs = [
        Vec3::Z,
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::new(0.3, -0.5, 0.8),
        Vec3::new(-0.7, 0.4, 0.2),
        Vec3::new(0.5, 0.5, -0.4),
        Vec3::new(-0.2, -0.9, -0.3),
    ];
    for r in dirs {
        let r = r.normalize();
        // Independent of the formula: the mirror normal halves the angle between the
        // reversed view ray (+z) and r; the sphere's image puts normal n at
        // ((n.x + 1) / 2, (1 - n.y) / 2).
        let n = (r + Vec3::Z).normalize();
        let want_uv = Vec2::new(0.5 * (n.x + 1.0), 0.5 * (1.0 - n.y));
        let uv = sphere_map_uv(r);
        assert!(
            (uv - want_uv).length() < 1e-5,
            "r {r}: uv {uv}, expected {want_uv}"
        );
        assert!((sphere_map_direction(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y) - r).length() < 1e-4);
        let got = sampler.sample_level(&map, uv, 0.0).truncate();
        let want = env_colour(view_to_world * r);
        assert!(
            (got - want).abs().max_element() < 0.01,
            "direction {r} (world {}): the sphere map gives {got}, the environment {want}",
            view_to_world * r
        );
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!(
        "protok-tx-env-{tag}-{}-{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn face_pixels(face: usize, n: u32) -> Vec<u8> {
    let mut v = Vec::new();
    for y in 0..n {
        for x in 0..n {
            v.extend_from_slice(&[
                (face * 40 + x as usize * 7) as u8,
                (y * 29) as u8,
                ((face * 13) as u32 ^ (x * y)) as u8,
                255,
            ]);
        }
    }
    v
}

#[test]
fn cube_maps_load_from_six_images_and_a_cross_and_refuse_mismatched_faces() {
    let dir = temp_dir("load");
    let n = 8;
    let paths: Vec<PathBuf> = (0..6)
        .map(|i| {
            let p = dir.join(format!("face{i}.png"));
            save_png_rgba8(&p, n, n, &face_pixels(i, n)).unwrap();
            p
        })
        .collect();
    let refs: [&std::path::Path; 6] = std::array::from_fn(|i| paths[i].as_path());
    let cube = load_cube_map(refs, ColorSpace::Linear).unwrap();
    assert_eq!((cube.kind(), cube.width()), (TextureKind::Cube, n));
    for face in 0..6 {
        let px = face_pixels(face, n);
        for y in 0..n {
            for x in 0..n {
                let i = ((y * n + x) * 4) as usize;
                let want = Vec4::new(
                    px[i] as f32 / 255.0,
                    px[i + 1] as f32 / 255.0,
                    px[i + 2] as f32 / 255.0,
                    1.0,
                );
                let got = cube.fetch_layer(0, x, y, face as u32);
                assert!(
                    (got - want).abs().max_element() < 1e-6,
                    "face {face} ({x}, {y})"
                );
            }
        }
    }

    // A face of another size: the error names that file and both sizes.
    let odd = dir.join("small_minus_y.png");
    save_png_rgba8(&odd, 4, 4, &face_pixels(3, 4)).unwrap();
    let mut bad = refs;
    bad[3] = odd.as_path();
    let e = load_cube_map(bad, ColorSpace::Linear)
        .unwrap_err()
        .to_string();
    assert!(e.contains("small_minus_y.png"), "{e}");
    assert!(e.contains("4x4") && e.contains("8x8"), "{e}");
    // A face that is not square.
    let wide = dir.join("wide_plus_z.png");
    save_png_rgba8(&wide, 8, 4, &face_pixels(4, 8)[..8 * 4 * 4]).unwrap();
    let mut bad = refs;
    bad[4] = wide.as_path();
    let e = load_cube_map(bad, ColorSpace::Linear)
        .unwrap_err()
        .to_string();
    assert!(e.contains("wide_plus_z.png") && e.contains("square"), "{e}");
    // A missing file.
    let mut bad = refs;
    let missing = dir.join("missing.png");
    bad[0] = missing.as_path();
    let e = load_cube_map(bad, ColorSpace::Linear)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.png"), "{e}");

    // The cross picture of the cube, saved and loaded back: the same faces.
    let pic = cube_cross_picture("c", "c", &cube, ToneMap::LINEAR);
    assert_eq!((pic.width, pic.height), (4 * n, 3 * n));
    let cross = dir.join("cross.png");
    save_png_rgba8(&cross, pic.width, pic.height, &pic.rgba).unwrap();
    let back = load_cube_cross(&cross, ColorSpace::Srgb).unwrap();
    for face in 0..6u32 {
        for (x, y) in [(0, 0), (3, 5), (7, 7), (6, 1)] {
            let a = cube.fetch_layer(0, x, y, face);
            let b = back.fetch_layer(0, x, y, face);
            assert!(
                (a - b).abs().max_element() < 0.01,
                "face {face} ({x}, {y}): {a} vs {b}"
            );
        }
    }
    let e = load_cube_cross(&paths[0], ColorSpace::Srgb)
        .unwrap_err()
        .to_string();
    assert!(e.contains("face0.png") && e.contains("8x8"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn schlick_fresnel_and_tone_mapping_behave() {
    for f0 in [0.02f32, 0.04, 0.5, 1.0] {
        let f = |c: f32| schlick(Vec3::splat(f0), c).x;
        assert!((f(1.0) - f0).abs() < 1e-6, "normal incidence gives F0");
        assert!((f(0.0) - 1.0).abs() < 1e-6, "grazing gives 1");
        let half = f0 + (1.0 - f0) / 32.0;
        assert!(
            (f(0.5) - half).abs() < 1e-6,
            "the fifth power: {} vs {half}",
            f(0.5)
        );
        let mut last = f(0.0);
        for k in 1..=100 {
            let v = f(k as f32 / 100.0);
            assert!(v <= last + 1e-7, "F falls as cos θ rises");
            last = v;
        }
    }
    for tone in [ToneMap::REINHARD, ToneMap::ACES] {
        let mut last = -1.0;
        for k in 0..200 {
            let v = tone.apply(Vec3::splat(k as f32 * 0.25)).x;
            assert!(v >= last && v <= 1.0, "{tone:?} monotonic into [0, 1]");
            last = v;
        }
        assert!(
            tone.apply(Vec3::splat(40.0)).x > 0.95,
            "the sun stays near white"
        );
    }
    assert_eq!(ToneMap::REINHARD.apply(Vec3::ONE), Vec3::splat(0.5));
}

#[test]
fn a_rendered_hdr_cube_keeps_the_sun_far_above_one() {
    let d = device();
    let sky = sky_cube(64);
    let (cube, _) = render_cube_map(Vec3::new(0.0, 1.0, 0.0), 48, Vec3::ZERO, |face, targets| {
        draw_sky(
            &d,
            targets,
            &face.pipeline(),
            face.view_projection,
            face.eye,
            &sky,
            ToneMap::LINEAR,
        )
    })
    .unwrap();
    assert_eq!(cube.format(), ColorFormat::Rgba16Float);
    let (face, uv) = cube_face(sun_direction());
    let n = cube.width();
    let (x, y) = ((uv.x * n as f32) as u32, (uv.y * n as f32) as u32);
    let sun = cube.fetch_layer(0, x, y, face);
    assert!(sun.x > 10.0, "the sun's texel keeps its radiance: {sun}");
    // Away from the sun, the rendered sky is the sky function.
    for dir in [Vec3::Y, Vec3::new(1.0, 0.2, 0.3), Vec3::new(0.2, -0.5, 1.0)] {
        let got = Sampler::BILINEAR
            .sample_cube_grad(&cube, dir, Vec3::ZERO, Vec3::ZERO)
            .truncate();
        let want = sky_color(dir);
        assert!(
            (got - want).abs().max_element() < 0.03,
            "direction {dir}: {got} vs {want}"
        );
    }
}

#[test]
fn equirectangular_images_resample_into_the_cube() {
    // An equirectangular image whose texel colour encodes its own direction.
    let (w, h) = (256, 128);
    let dir_of = |u: f32, v: f32| {
        let (theta, phi) = (v * std::f32::consts::PI, (u - 0.5) * std::f32::consts::TAU);
        Vec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            -theta.sin() * phi.cos(),
        )
    };
    let img = protok_fx::texturing::texture_from_fn(w, h, false, |u, v| {
        (dir_of(u, v) * 0.5 + Vec3::splat(0.5)).extend(1.0)
    })
    .unwrap();
    for d in [Vec3::X, Vec3::NEG_Z, Vec3::new(0.3, 0.4, 0.5)] {
        let uv = equirect_uv(d);
        assert!((dir_of(uv.x, uv.y) - d.normalize()).length() < 1e-4);
    }
    let cube = equirect_to_cube(&img, 32).unwrap();
    for d in [
        Vec3::X,
        Vec3::NEG_Z,
        Vec3::new(0.3, 0.4, 0.5),
        Vec3::new(-0.6, -0.2, 0.4),
    ] {
        let got = Sampler::BILINEAR
            .sample_cube_grad(&cube, d, Vec3::ZERO, Vec3::ZERO)
            .truncate();
        let want = d.normalize() * 0.5 + Vec3::splat(0.5);
        assert!(
            (got - want).abs().max_element() < 0.02,
            "{d}: {got} vs {want}"
        );
    }
}

#[test]
fn the_demonstrations_render_and_the_water_moves() {
    let d = device();
    for name in ["sphere_map", "cube_map", "hdr_environment", "water"] {
        let frame = render_demo(name, &d, 96, 60).unwrap();
        assert_eq!((frame.image.width(), frame.image.height()), (96, 60));
        assert!(
            !frame.pictures.is_empty(),
            "{name} shows its intermediate images"
        );
        for p in &frame.pictures {
            assert_eq!(p.rgba.len(), (p.width * p.height * 4) as usize);
        }
        let px = frame.image.read_rgba8();
        let distinct: std::collections::HashSet<_> = px.chunks(4).collect();
        assert!(distinct.len() > 50, "{name}: a picture, not a fill");
    }
    let a = water_frame(&d, 64, 40, 0.0).unwrap().image.read_rgba8();
    let b = water_frame(&d, 64, 40, 5.0).unwrap().image.read_rgba8();
    assert_ne!(a, b, "the waves scroll with time");
}
