//! The standard renderer: built-in scenes, determinism, supersampling, lights and alpha
//! modes, checked on tiny images.
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{ColorFormat, ColorTarget, Device};
use protok_scene::builtin::{self, SCENES};
use protok_scene::mesh::Mesh;
use protok_scene::procedural;
use protok_scene::render::{attenuation, render, resolve, FrameSettings};
use protok_scene::scene::{AlphaMode, Camera, Light, LightKind, Material, Projection, Scene};
use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

fn settings(width: u32, height: u32, ssaa: u32) -> FrameSettings {
    FrameSettings {
        width,
        height,
        ssaa,
    }
}

fn render_with(device: &Device, scene: &Scene, camera: &Camera, s: FrameSettings) -> ColorTarget {
    let (img, _) = render(device, scene, camera, &s).unwrap();
    assert_eq!((img.width(), img.height()), (s.width, s.height));
    img
}

fn bits(img: &ColorTarget) -> Vec<u32> {
    img.read_linear()
        .iter()
        .flat_map(|c| c.to_array().map(f32::to_bits))
        .collect()
}

// ---------------------------------------------------------------------------------------
// Built-in scenes.
// ---------------------------------------------------------------------------------------

#[test]
fn every_builtin_scene_renders_and_is_not_flat() {
    let device = Device::new(2).unwrap();
    assert!(SCENES.len() >= 7);
    assert!(SCENES.iter().any(|(n, _)| *n == builtin::DEFAULT_SCENE));
    for (name, what) in SCENES {
        assert!(!what.is_empty());
        let scene = builtin::scene(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(scene.name, *name);
        assert!(!scene.instances.is_empty(), "{name}: no geometry");
        for i in &scene.instances {
            i.mesh.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(i.material < scene.materials.len(), "{name}: material index");
        }
        let img = render_with(
            &device,
            &scene,
            &scene.default_camera(),
            settings(64, 36, 1),
        );
        let lin = img.read_linear();
        assert!(
            lin.iter().all(|c| c.is_finite()),
            "{name}: non-finite pixels"
        );
        let rgba = img.read_rgba8();
        let mut distinct: Vec<&[u8]> = rgba.chunks(4).collect();
        distinct.sort();
        distinct.dedup();
        assert!(
            distinct.len() > 16,
            "{name}: only {} distinct colours",
            distinct.len()
        );
        // Geometry covers a fair part of the frame: pixels other than the background.
        let bg = scene.background;
        let covered = lin
            .iter()
            .filter(|c| (**c - bg).truncate().abs().max_element() > 1e-3)
            .count();
        assert!(
            covered > lin.len() / 10,
            "{name}: only {covered} of {} pixels show geometry",
            lin.len()
        );
    }
}

#[test]
fn unknown_builtin_scene_lists_the_scenes() {
    let e = builtin::scene("no-such-scene").unwrap_err().to_string();
    assert!(e.contains("no-such-scene"), "{e}");
    for (name, _) in SCENES {
        assert!(e.contains(name), "{e} lacks {name}");
    }
}

#[test]
fn rendering_is_bit_identical_across_thread_counts() {
    let one = Device::new(1).unwrap();
    let two = Device::new(2).unwrap();
    let three = Device::new(3).unwrap();
    for name in ["shapes", "alpha", "lights"] {
        let scene = builtin::scene(name).unwrap();
        let cam = scene.default_camera();
        // Tall enough for several 64-pixel tiles, so that threads split the work.
        let s = settings(150, 90, 1);
        let a = bits(&render_with(&one, &scene, &cam, s));
        let b = bits(&render_with(&two, &scene, &cam, s));
        let c = bits(&render_with(&three, &scene, &cam, s));
        assert!(a == b, "{name}: 1 vs 2 threads differ");
        assert!(a == c, "{name}: 1 vs 3 threads differ");
    }
}

// ---------------------------------------------------------------------------------------
// Supersampling.
// ---------------------------------------------------------------------------------------

#[test]
fn resolve_is_a_box_average() {
    let mut src = ColorTarget::new(4, 2, ColorFormat::Rgba32Float).unwrap();
    let px: Vec<Vec4> = (0..8)
        .map(|i| Vec4::new(i as f32, (i * i) as f32 * 0.5, 1.0, 0.25 * (i % 4) as f32))
        .collect();
    let bytes: Vec<u8> = px
        .iter()
        .flat_map(|c| c.to_array().into_iter().flat_map(f32::to_le_bytes))
        .collect();
    src.write_pixels(&bytes).unwrap();
    let out = resolve(&src, 2, 2, 1).unwrap();
    assert_eq!((out.width(), out.height()), (2, 1));
    assert_eq!(out.format(), ColorFormat::Rgba32Float);
    let e0 = (px[0] + px[1] + px[4] + px[5]) / 4.0;
    let e1 = (px[2] + px[3] + px[6] + px[7]) / 4.0;
    assert!((out.pixel(0, 0) - e0).abs().max_element() < 1e-6);
    assert!((out.pixel(1, 0) - e1).abs().max_element() < 1e-6);
    // Factor 1 is a copy.
    let same = resolve(&src, 1, 4, 2).unwrap();
    assert_eq!(same.read_linear(), px);
}

#[test]
fn ssaa_output_is_the_box_average_of_the_larger_render() {
    let device = Device::new(2).unwrap();
    for name in ["shapes", "alpha"] {
        let scene = builtin::scene(name).unwrap();
        let cam = scene.default_camera();
        let small = render_with(&device, &scene, &cam, settings(32, 18, 2));
        let big = render_with(&device, &scene, &cam, settings(64, 36, 1));
        let lin = big.read_linear();
        let out = small.read_linear();
        for y in 0..18usize {
            for x in 0..32usize {
                let p = |dx: usize, dy: usize| lin[(2 * y + dy) * 64 + 2 * x + dx];
                let e = (p(0, 0) + p(1, 0) + p(0, 1) + p(1, 1)) / 4.0;
                let a = out[y * 32 + x];
                assert!(
                    (a - e).abs().max_element() <= 1e-6 * e.abs().max_element().max(1.0),
                    "{name} ({x}, {y}): {a} vs {e}"
                );
            }
        }
        let again = resolve(&big, 2, 32, 18).unwrap();
        assert!(
            bits(&again) == bits(&small),
            "{name}: resolve(2x) == ssaa 2"
        );
        // And it is smoother: not identical to a plain 1x render.
        let plain = render_with(&device, &scene, &cam, settings(32, 18, 1));
        assert!(bits(&plain) != bits(&small), "{name}: ssaa changed nothing");
    }
}

// ---------------------------------------------------------------------------------------
// Test scenes: quads and planes under orthographic cameras.
// ---------------------------------------------------------------------------------------

/// An axis-aligned quad in the xy plane at depth z, facing +z, spanning [x0, x1] x [y0, y1].
fn quad(x0: f32, y0: f32, x1: f32, y1: f32, z: f32) -> Arc<Mesh> {
    let mut m = Mesh {
        positions: vec![
            Vec3::new(x0, y0, z),
            Vec3::new(x1, y0, z),
            Vec3::new(x1, y1, z),
            Vec3::new(x0, y1, z),
        ],
        normals: vec![Vec3::Z; 4],
        uvs: vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Mesh::default()
    };
    m.compute_tangents();
    Arc::new(m)
}

/// Looking down -z from z = 5 at [-2, 2] x [-1, 1]; a 32x16 image maps 8 pixels to a unit.
fn front_camera() -> Camera {
    Camera {
        world: Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0)),
        projection: Projection::Orthographic {
            xmag: 2.0,
            ymag: 1.0,
            znear: 0.1,
            zfar: 20.0,
        },
    }
}

/// World (x, y) of pixel (px, py) of the front camera's 32x16 image.
fn front_pixel(x: f32, y: f32) -> (u32, u32) {
    (((x + 2.0) * 8.0) as u32, ((1.0 - y) * 8.0) as u32)
}

fn unlit(rgba: Vec4, alpha_mode: AlphaMode) -> Material {
    Material {
        base_color: rgba,
        unlit: true,
        alpha_mode,
        ..Material::default()
    }
}

const BLUE: Vec4 = Vec4::new(0.0, 0.0, 1.0, 1.0);

fn blue_scene() -> Scene {
    Scene {
        background: BLUE,
        ..Scene::default()
    }
}

fn front_render(scene: &Scene) -> ColorTarget {
    render_with(
        &Device::new(1).unwrap(),
        scene,
        &front_camera(),
        settings(32, 16, 1),
    )
}

fn assert_close(a: Vec4, e: Vec4, eps: f32, what: &str) {
    assert!(
        (a - e).abs().max_element() <= eps,
        "{what}: {a} vs expected {e}"
    );
}

// ---------------------------------------------------------------------------------------
// Alpha modes.
// ---------------------------------------------------------------------------------------

#[test]
fn mask_discards_fragments_below_the_cutoff() {
    let mut s = blue_scene();
    let below = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.4), AlphaMode::Mask(0.5)));
    let above = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.6), AlphaMode::Mask(0.5)));
    let exact = s.add_material(unlit(Vec4::new(0.0, 1.0, 0.0, 0.5), AlphaMode::Mask(0.5)));
    s.add(quad(-2.0, -1.0, -0.5, 1.0, 0.0), below, Mat4::IDENTITY);
    s.add(quad(-0.5, -1.0, 1.0, 1.0, 0.0), above, Mat4::IDENTITY);
    s.add(quad(1.0, -1.0, 2.0, 1.0, 0.0), exact, Mat4::IDENTITY);
    let img = front_render(&s);
    let (x, y) = front_pixel(-1.25, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(1.0),
        BLUE,
        1e-6,
        "below the cutoff: background",
    );
    let (x, y) = front_pixel(0.25, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        1e-6,
        "above: the material, unblended",
    );
    let (x, y) = front_pixel(1.5, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(1.0),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
        1e-6,
        "at the cutoff: kept",
    );
}

#[test]
fn mask_uses_the_texture_alpha() {
    let mut s = blue_scene();
    // Left texel alpha 0.2, right texel alpha 0.8.
    let tex = protok::Texture::new(
        2,
        1,
        ColorFormat::Rgba8Srgb,
        vec![255, 255, 255, 51, 255, 255, 255, 204],
    )
    .unwrap();
    let m = s.add_material(Material {
        base_color_texture: Some(protok_scene::scene::TextureRef {
            texture: Arc::new(tex),
            sampler: protok::Sampler::NEAREST,
            uv_set: 0,
            transform: Default::default(),
        }),
        ..unlit(Vec4::new(1.0, 0.0, 0.0, 1.0), AlphaMode::Mask(0.5))
    });
    s.add(quad(-2.0, -1.0, 2.0, 1.0, 0.0), m, Mat4::IDENTITY);
    let img = front_render(&s);
    assert_close(
        img.pixel(4, 8).truncate().extend(1.0),
        BLUE,
        1e-6,
        "left half discarded",
    );
    assert_close(
        img.pixel(27, 8).truncate().extend(1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        1e-6,
        "right half kept",
    );
}

#[test]
fn blend_mixes_with_what_is_behind() {
    let mut s = blue_scene();
    let glass = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.25), AlphaMode::Blend));
    let green = s.add_material(unlit(Vec4::new(0.0, 1.0, 0.0, 1.0), AlphaMode::Opaque));
    // Listed first, drawn after the opaque quad it covers on the right.
    s.add(quad(-2.0, -1.0, 2.0, 1.0, 1.0), glass, Mat4::IDENTITY);
    s.add(quad(0.0, -1.0, 2.0, 1.0, 0.0), green, Mat4::IDENTITY);
    let img = front_render(&s);
    let (x, y) = front_pixel(-1.0, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(0.0),
        Vec4::new(0.25, 0.0, 0.75, 0.0),
        2e-3,
        "over the background",
    );
    let (x, y) = front_pixel(1.0, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(0.0),
        Vec4::new(0.25, 0.75, 0.0, 0.0),
        2e-3,
        "over the opaque quad",
    );
}

#[test]
fn blended_geometry_is_sorted_back_to_front_and_depth_tested() {
    let mut s = blue_scene();
    let red = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.5), AlphaMode::Blend));
    let green = s.add_material(unlit(Vec4::new(0.0, 1.0, 0.0, 0.5), AlphaMode::Blend));
    let wall = s.add_material(unlit(Vec4::new(1.0, 1.0, 1.0, 1.0), AlphaMode::Opaque));
    // Near first in the list; the far one must still be drawn first.
    s.add(quad(-2.0, -1.0, 1.0, 1.0, 1.0), red, Mat4::IDENTITY);
    s.add(quad(-2.0, -1.0, 1.0, 1.0, 0.0), green, Mat4::IDENTITY);
    // On the right, an opaque wall in front of both: they are hidden by the depth test.
    s.add(quad(0.0, -1.0, 2.0, 1.0, 2.0), wall, Mat4::IDENTITY);
    let img = front_render(&s);
    let (x, y) = front_pixel(-1.0, 0.0);
    // Green over blue, then red over that.
    assert_close(
        img.pixel(x, y).truncate().extend(0.0),
        Vec4::new(0.5, 0.25, 0.25, 0.0),
        2e-3,
        "back to front",
    );
    let (x, y) = front_pixel(0.5, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(0.0),
        Vec4::new(1.0, 1.0, 1.0, 0.0),
        1e-6,
        "behind the wall",
    );
}

/// glTF: OPAQUE "the rendered output is fully opaque"; MASK "either fully opaque or fully
/// transparent". Over an opaque background, the saved image must be opaque everywhere, or
/// a PNG of the built-in `alpha` scene shows holes where its opaque quad's texture is
/// transparent.
#[test]
fn opaque_and_masked_surfaces_are_opaque_in_the_output() {
    let mut s = blue_scene();
    let opaque = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.3), AlphaMode::Opaque));
    let lit = s.add_material(Material {
        base_color: Vec4::new(1.0, 1.0, 1.0, 0.2),
        ..Material::default()
    });
    let masked = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.6), AlphaMode::Mask(0.5)));
    s.add(quad(-2.0, -1.0, -0.5, 1.0, 0.0), opaque, Mat4::IDENTITY);
    s.add(quad(-0.5, -1.0, 0.5, 1.0, 0.0), lit, Mat4::IDENTITY);
    s.add(quad(0.5, -1.0, 2.0, 1.0, 0.0), masked, Mat4::IDENTITY);
    let img = front_render(&s);
    for (x, what) in [(-1.25, "OPAQUE unlit"), (0.0, "OPAQUE lit"), (1.25, "MASK")] {
        let (px, py) = front_pixel(x, 0.0);
        let a = img.pixel(px, py).w;
        assert!((a - 1.0).abs() < 1e-3, "{what}: output alpha {a}");
    }
    // The built-in scene shows it too.
    let alpha = builtin::scene("alpha").unwrap();
    let img = render_with(
        &Device::new(2).unwrap(),
        &alpha,
        &alpha.default_camera(),
        settings(64, 36, 1),
    );
    let min_alpha = img.read_rgba8().chunks(4).map(|p| p[3]).min().unwrap();
    assert_eq!(min_alpha, 255, "'alpha' scene PNG has translucent pixels");
}

/// Blending over an opaque background keeps the pixel opaque: 'over' composites alpha as
/// `a + (1 - a) * dst`, not `a * a + (1 - a) * dst` (SRC_ALPHA for the alpha channel too).
#[test]
fn blending_over_an_opaque_background_stays_opaque() {
    let mut s = blue_scene();
    let glass = s.add_material(unlit(Vec4::new(1.0, 0.0, 0.0, 0.5), AlphaMode::Blend));
    s.add(quad(-2.0, -1.0, 2.0, 1.0, 0.0), glass, Mat4::IDENTITY);
    let img = front_render(&s);
    let a = img.pixel(16, 8).w;
    assert!((a - 1.0).abs() < 1e-3, "output alpha {a}");
}

// ---------------------------------------------------------------------------------------
// Faces and material terms.
// ---------------------------------------------------------------------------------------

#[test]
fn back_faces_are_culled_unless_double_sided_and_then_lit_from_behind() {
    let mut s = blue_scene();
    let single = s.add_material(unlit(Vec4::ONE, AlphaMode::Opaque));
    let double = s.add_material(Material {
        double_sided: true,
        ..unlit(Vec4::ONE, AlphaMode::Opaque)
    });
    let double_lit = s.add_material(Material {
        double_sided: true,
        metallic: 0.0,
        roughness: 1.0,
        ..Material::default()
    });
    // Facing away from the camera (turned about y by half a turn).
    let away = Mat4::from_rotation_y(PI);
    s.add(quad(0.5, -1.0, 2.0, 1.0, 0.0), single, away);
    s.add(quad(-0.5, -1.0, 0.5, 1.0, 0.0), double, away);
    s.add(quad(-2.0, -1.0, -0.5, 1.0, 0.0), double_lit, away);
    // A light travelling away from the camera: it lights the faces the camera sees.
    s.lights.push(Light {
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 2.0,
        range: None,
        position: Vec3::ZERO,
        direction: Vec3::NEG_Z,
    });
    let img = front_render(&s);
    // Rotated by pi about y, x flips: the single-sided quad is on the left of the image.
    let (x, y) = front_pixel(-1.25, 0.0);
    assert_close(
        img.pixel(x, y).truncate().extend(1.0),
        BLUE,
        1e-6,
        "single-sided back face culled",
    );
    let (x, y) = front_pixel(0.0, 0.0);
    assert_close(
        img.pixel(x, y),
        Vec4::ONE,
        1e-6,
        "double-sided back face drawn",
    );
    let (x, y) = front_pixel(1.25, 0.0);
    let c = img.pixel(x, y);
    // Flipped normal faces the light: ambient plus diffuse, white albedo.
    let expected = 0.15 + (1.0 / PI + 0.04 * 9.0 / (8.0 * PI)) * 2.0;
    assert!(
        (c.x - expected).abs() < 2e-3 && (c.y - c.x).abs() < 1e-6,
        "lit back face {c}, expected {expected}"
    );
}

#[test]
fn emissive_and_occlusion_terms() {
    let mut s = blue_scene();
    // Black metal: no diffuse, no specular; only its emission remains.
    let glow = s.add_material(Material {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        metallic: 1.0,
        emissive: Vec3::new(0.5, 0.25, 0.0),
        ..Material::default()
    });
    // Occlusion 0 at strength 0.5 halves the ambient term.
    let occ = protok::Texture::new(1, 1, ColorFormat::Rgba8Unorm, vec![0, 0, 0, 255]).unwrap();
    let occluded = s.add_material(Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        occlusion_texture: Some((
            protok_scene::scene::TextureRef {
                texture: Arc::new(occ),
                sampler: protok::Sampler::NEAREST,
                uv_set: 0,
                transform: Default::default(),
            },
            0.5,
        )),
        ..Material::default()
    });
    let plain = s.add_material(Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        ..Material::default()
    });
    s.add(quad(-2.0, -1.0, -0.5, 1.0, 0.0), glow, Mat4::IDENTITY);
    s.add(quad(-0.5, -1.0, 0.5, 1.0, 0.0), occluded, Mat4::IDENTITY);
    s.add(quad(0.5, -1.0, 2.0, 1.0, 0.0), plain, Mat4::IDENTITY);
    // A light from behind the quads: no direct term on their fronts.
    s.lights.push(Light {
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 5.0,
        range: None,
        position: Vec3::ZERO,
        direction: Vec3::Z,
    });
    let img = front_render(&s);
    let (x, y) = front_pixel(-1.25, 0.0);
    assert_close(
        img.pixel(x, y),
        Vec4::new(0.5, 0.25, 0.0, 1.0),
        1e-3,
        "emission",
    );
    let (x, y) = front_pixel(0.0, 0.0);
    assert_close(
        img.pixel(x, y),
        Vec4::new(0.075, 0.075, 0.075, 1.0),
        1e-3,
        "half-occluded ambient",
    );
    let (x, y) = front_pixel(1.25, 0.0);
    assert_close(
        img.pixel(x, y),
        Vec4::new(0.15, 0.15, 0.15, 1.0),
        1e-3,
        "ambient",
    );
}

// ---------------------------------------------------------------------------------------
// Lights.
// ---------------------------------------------------------------------------------------

#[test]
fn attenuation_follows_the_gltf_range_window() {
    let r = 4.0f32;
    let window = |d: f32| (1.0 - (d / r).powi(4)).clamp(0.0, 1.0).powi(2);
    for (d, w) in [
        (0.5 * r, (1.0f32 - 0.0625).powi(2)),
        (0.25 * r, (1.0f32 - 1.0 / 256.0).powi(2)),
        (0.75 * r, (1.0f32 - 0.316_406_25).powi(2)),
    ] {
        assert!((window(d) - w).abs() < 1e-6);
        let a = attenuation(d, r);
        assert!((a - w / (d * d)).abs() < 1e-6 * a, "d = {d}: {a}");
    }
    assert_eq!(attenuation(r, r), 0.0, "zero at the range");
    assert_eq!(attenuation(1.5 * r, r), 0.0, "zero beyond it");
    assert_eq!(
        attenuation(2.0, f32::INFINITY),
        0.25,
        "no range: inverse square"
    );
    assert!(attenuation(0.0, r).is_finite(), "finite at the light");
    let mut last = f32::INFINITY;
    for i in 1..=40 {
        let a = attenuation(i as f32 * 0.1, r);
        assert!(a <= last, "decreasing");
        last = a;
    }
}

/// A camera above the xz plane looking straight down at [-half, half]^2 (image top = -z).
fn top_camera(half: f32) -> Camera {
    Camera {
        world: Mat4::from_translation(Vec3::new(0.0, 10.0, 0.0))
            * Mat4::from_rotation_x(-FRAC_PI_2),
        projection: Projection::Orthographic {
            xmag: half,
            ymag: half,
            znear: 0.1,
            zfar: 20.0,
        },
    }
}

/// The world point on the plane y = 0 at pixel (x, y) of the top camera's n x n image.
fn top_point(half: f32, n: u32, x: u32, y: u32) -> Vec3 {
    let f = |p: u32| ((p as f32 + 0.5) / n as f32 * 2.0 - 1.0) * half;
    Vec3::new(f(x), 0.0, f(y))
}

/// A white, fully rough dielectric floor under `light`.
fn lit_floor(light: Light) -> Scene {
    let mut s = Scene {
        background: Vec4::new(0.0, 0.0, 0.0, 1.0),
        ..Scene::default()
    };
    let m = s.add_material(Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        roughness: 1.0,
        ..Material::default()
    });
    s.add(Arc::new(procedural::plane(20.0, 1)), m, Mat4::IDENTITY);
    s.lights.push(light);
    s
}

/// The standard program's value for the white rough floor at `p`, lit by a light of
/// radiance `radiance` from `light_pos`, seen from straight above.
fn floor_value(p: Vec3, light_pos: Vec3, radiance: f32) -> f32 {
    let to = light_pos - p;
    let d = to.length();
    let dir = to / d;
    let ndl = dir.y;
    let h = (dir + Vec3::Y).normalize();
    let spec = 0.04 * 9.0 / (8.0 * PI) * h.y;
    0.15 + (1.0 / PI + spec) * radiance * ndl
}

#[test]
fn point_light_falls_off_within_its_range() {
    let (half, n) = (4.0, 32);
    let light_pos = Vec3::new(0.0, 1.0, 0.0);
    let range = 3.0;
    let scene = lit_floor(Light {
        kind: LightKind::Point,
        color: Vec3::ONE,
        intensity: 10.0,
        range: Some(range),
        position: light_pos,
        direction: Vec3::NEG_Y,
    });
    let img = render_with(
        &Device::new(2).unwrap(),
        &scene,
        &top_camera(half),
        settings(n, n, 1),
    );
    let (mut inside, mut outside) = (0, 0);
    for y in 0..n {
        for x in 0..n {
            let p = top_point(half, n, x, y);
            let d = (light_pos - p).length();
            let c = img.pixel(x, y);
            let e = floor_value(p, light_pos, 10.0 * attenuation(d, range));
            assert!(
                (c.x - e).abs() <= 2e-3 * e.max(1.0),
                "pixel ({x}, {y}) at distance {d}: {} vs {e}",
                c.x
            );
            if d >= range {
                outside += 1;
                assert!((c.x - 0.15).abs() < 1e-3, "beyond the range: ambient only");
            } else if d < range * 0.8 {
                inside += 1;
                assert!(c.x > 0.2, "within the range: lit, {}", c.x);
            }
        }
    }
    assert!(inside > 50 && outside > 50, "{inside} {outside}");
}

#[test]
fn spot_light_lights_inside_its_cone_only() {
    let (half, n) = (3.0, 32);
    let light_pos = Vec3::new(0.0, 2.0, 0.0);
    let (inner, outer) = (0.3f32, 0.5f32);
    let scene = lit_floor(Light {
        kind: LightKind::Spot { inner, outer },
        color: Vec3::ONE,
        intensity: 8.0,
        range: None,
        position: light_pos,
        direction: Vec3::NEG_Y,
    });
    let img = render_with(
        &Device::new(2).unwrap(),
        &scene,
        &top_camera(half),
        settings(n, n, 1),
    );
    let (mut lit, mut dark, mut edge) = (0, 0, 0);
    for y in 0..n {
        for x in 0..n {
            let p = top_point(half, n, x, y);
            let to = light_pos - p;
            let angle = (to.y / to.length()).acos();
            let c = img.pixel(x, y).x;
            if angle < inner {
                lit += 1;
                let e = floor_value(p, light_pos, 8.0 * attenuation(to.length(), f32::INFINITY));
                assert!(
                    (c - e).abs() <= 2e-3 * e,
                    "inside the inner cone: {c} vs {e}"
                );
                assert!(c > 0.5);
            } else if angle > outer {
                dark += 1;
                assert!(
                    (c - 0.15).abs() < 1e-3,
                    "outside the cone ({angle} rad): {c}"
                );
            } else {
                edge += 1;
                let t = ((angle.cos() - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
                let e = floor_value(
                    p,
                    light_pos,
                    8.0 * attenuation(to.length(), f32::INFINITY) * t * t,
                );
                assert!((c - e).abs() <= 2e-3 * e, "in the penumbra: {c} vs {e}");
            }
        }
    }
    assert!(lit > 10 && dark > 100 && edge > 10, "{lit} {dark} {edge}");
}

#[test]
fn without_lights_a_key_light_is_added() {
    let mut s = Scene::default();
    let m = s.add_material(Material::default());
    s.add(
        Arc::new(procedural::uv_sphere(1.0, 16, 32)),
        m,
        Mat4::IDENTITY,
    );
    let cam = s.default_camera();
    let lights = protok_scene::render::shading_lights(&s, &cam);
    assert_eq!(lights.len(), 1);
    assert_eq!(lights[0].kind, LightKind::Directional);
    // It shines along the view, from above.
    let view_dir = cam.world.transform_vector3(Vec3::NEG_Z).normalize();
    assert!(lights[0].direction.dot(view_dir) > 0.0 && lights[0].direction.y < 0.0);
    let img = render_with(&Device::new(2).unwrap(), &s, &cam, settings(32, 32, 1));
    let centre = img.pixel(16, 16);
    assert!(centre.x > 0.3, "the sphere's centre is lit: {centre}");
}
