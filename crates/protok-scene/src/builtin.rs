//! Built-in scenes: procedural meshes and textures, so that nothing needs downloading.
//!
//! Stage: application data. Each scene shows one part of the material model or of the
//! pipeline; `protok render NAME` renders it.
use crate::error::Error;
use crate::procedural;
use crate::scene::{
    AlphaMode, Billboard, BillboardKind, BillboardSet, Camera, Light, LightKind, Material, Scene,
    TextureRef, UvTransform,
};
use crate::textures;
use protok::glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use protok::{ColorFormat, Sampler, Texture};
use std::sync::Arc;

/// Names and one-line descriptions of the built-in scenes.
pub const SCENES: &[(&str, &str)] = &[
    ("shapes", "every procedural mesh (plane, cube, UV and ico sphere, torus, cylinder, teapot) under a sun"),
    ("teapot", "the Utah teapot, from its Bezier patches, on a checkerboard floor"),
    ("materials", "a grid of spheres from rough to smooth and from dielectric to metal"),
    ("bricks", "a brick wall: albedo, and a normal map derived from its height map"),
    ("terrain", "a terrain mesh from a fractal height map, textured by noise"),
    ("alpha", "alpha modes: opaque, alpha-tested (MASK) and blended (BLEND) cut-outs"),
    ("lights", "directional, point and spot lights with range falloff"),
    ("shadow_lights", "a directional, a point and a spot light over columns, a teapot and a torus; `--effect shadows` makes each cast shadows"),
    ("point_shadow", "a point light inside a ring of columns and boxes; `--effect shadows` casts its shadows in every direction (a cube shadow map)"),
    ("mirror_floor", "objects standing on a translucent floor; `--effect mirror` reflects them in it (reflection factor 0.65)"),
    ("tilted_mirror", "a tilted rectangular pane of glass behind objects on a checkerboard floor; `--effect mirror` makes it a mirror"),
    ("billboards", "a field of axial trees, world-oriented clouds and a screen-aligned, flipbook-animated particle burst"),
    ("many_lights", "M light types x N material types x L lights: the scene of the many-light strategies (16 lights)"),
];

/// The single meshes of [`preview`]: what an effect author looks at an effect on.
pub const PREVIEW_MESHES: &[&str] = &["sphere", "teapot", "torus", "cube", "plane"];

/// One procedural mesh alone under a sun, for previewing an effect: `sphere`, `teapot`,
/// `torus`, `cube` or `plane` (a checker-textured square, which shows texture filtering).
///
/// ```
/// let s = protok_scene::builtin::preview("torus").unwrap();
/// assert_eq!(s.instances.len(), 1);
/// assert!(protok_scene::builtin::preview("dodecahedron").is_err());
/// ```
pub fn preview(mesh: &str) -> Result<Scene, Error> {
    let mut s = Scene {
        name: mesh.to_string(),
        background: Vec4::new(0.35, 0.45, 0.6, 1.0),
        ..Scene::default()
    };
    let (m, material) = match mesh {
        "sphere" => (
            procedural::uv_sphere(1.0, 48, 96),
            colour("sphere", Vec3::new(0.8, 0.3, 0.25), 0.4, 0.0),
        ),
        "teapot" => (
            procedural::teapot(12),
            colour("porcelain", Vec3::new(0.9, 0.88, 0.82), 0.25, 0.0),
        ),
        "torus" => (
            procedural::torus(1.0, 0.4, 96, 48),
            colour("torus", Vec3::new(0.25, 0.6, 0.3), 0.35, 0.0),
        ),
        "cube" => (
            procedural::cube(1.6),
            colour("cube", Vec3::new(0.3, 0.45, 0.8), 0.5, 0.0),
        ),
        "plane" => {
            let mut t = tex_ref(textures::checker(
                256,
                32,
                [230, 230, 230, 255],
                [40, 40, 40, 255],
            ));
            t.transform.scale = protok::glam::Vec2::splat(4.0);
            let m = Material {
                name: "checker".into(),
                base_color_texture: Some(t),
                roughness: 0.8,
                double_sided: true,
                ..Material::default()
            };
            (procedural::plane(4.0, 1), m)
        }
        other => {
            return Err(Error::Unknown(format!(
                "unknown preview mesh `{other}`; expected one of: {}",
                PREVIEW_MESHES.join(", ")
            )))
        }
    };
    let mi = s.add_material(material);
    s.add(Arc::new(m), mi, Mat4::IDENTITY);
    s.lights.push(sun());
    Ok(s)
}

/// Lights of the `many_lights` scene (see [`many_lights`]).
pub const MANY_LIGHTS_DEFAULT: usize = 16;

/// The many-lights scene with `count` lights: seven material types (plain, diffuse map,
/// normal map, gloss map, emissive, alpha-tested, metal) on a grid of objects over a
/// floor, lit by one dim directional light and `count - 1` coloured point and spot lights
/// (three spots to every point light beyond the first four) spread over the grid.
pub fn many_lights(count: usize) -> Scene {
    let mut s = Scene {
        name: "many_lights".into(),
        background: Vec4::new(0.02, 0.02, 0.03, 1.0),
        ..Scene::default()
    };
    floor(&mut s, 14.0, 0.0);
    let (bricks, heights, _) = textures::bricks(256);
    let normal = textures::normal_map_from_height(&heights, 256, 256, 4.0);
    let gloss = {
        // glTF metallic-roughness: roughness in G, metal in B.
        let n = textures::value_noise(128, 4, 3);
        let data: Vec<u8> = n
            .iter()
            .flat_map(|v| [0, (40.0 + v * 215.0) as u8, 0, 255])
            .collect();
        let mut t = Texture::new(128, 128, ColorFormat::Rgba8Unorm, data).expect("valid size");
        t.generate_mipmaps();
        t
    };
    let mats = [
        colour("plain", Vec3::new(0.8, 0.8, 0.8), 0.4, 0.0),
        Material {
            base_color_texture: Some(tex_ref(textures::checker(
                128,
                16,
                [230, 200, 120, 255],
                [60, 90, 160, 255],
            ))),
            ..colour("diffuse map", Vec3::ONE, 0.5, 0.0)
        },
        Material {
            base_color_texture: Some(tex_ref(bricks)),
            normal_texture: Some((tex_ref(normal), 1.0)),
            ..colour("normal map", Vec3::ONE, 0.6, 0.0)
        },
        Material {
            metallic_roughness_texture: Some(tex_ref(gloss)),
            ..colour("gloss map", Vec3::new(0.3, 0.7, 0.4), 1.0, 0.0)
        },
        Material {
            emissive: Vec3::new(0.6, 0.25, 0.05),
            ..colour("emissive", Vec3::new(0.5, 0.3, 0.2), 0.5, 0.0)
        },
        Material {
            base_color_texture: Some(tex_ref(circle_texture(128))),
            alpha_mode: AlphaMode::Mask(0.5),
            double_sided: true,
            ..colour("alpha test", Vec3::new(0.9, 0.5, 0.8), 0.5, 0.0)
        },
        colour("metal", Vec3::new(0.95, 0.8, 0.5), 0.25, 1.0),
    ];
    let ids: Vec<usize> = mats.into_iter().map(|m| s.add_material(m)).collect();
    let sphere = Arc::new(procedural::uv_sphere(0.55, 24, 48));
    let cube = Arc::new(procedural::cube(0.9));
    let torus = Arc::new(procedural::torus(0.45, 0.18, 40, 20));
    let quad = {
        let mut q = procedural::plane(1.1, 1);
        q.transform(&Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
        Arc::new(q)
    };
    for row in 0..3 {
        for (col, &m) in ids.iter().enumerate() {
            let mesh = if col == 5 {
                quad.clone()
            } else {
                [sphere.clone(), cube.clone(), torus.clone()][row].clone()
            };
            let x = col as f32 * 1.6 - 4.8;
            let z = row as f32 * 1.8 - 1.8;
            let world = Mat4::from_translation(Vec3::new(x, 0.6, z))
                * Mat4::from_rotation_y(0.4 + row as f32 * 0.3);
            s.add(mesh, m, world);
        }
    }
    if count > 0 {
        s.lights.push(Light {
            intensity: 0.4,
            ..sun()
        });
    }
    // The other lights on a golden-angle spiral above the grid, colours around the hue
    // circle; the same `count` always gives the same lights.
    let n = count.saturating_sub(1);
    for i in 0..n {
        let t = (i as f32 + 0.5) / n.max(1) as f32;
        let a = i as f32 * 2.399_963;
        let r = 6.0 * t.sqrt();
        let pos = Vec3::new(r * a.cos(), 1.4 + (i % 3) as f32 * 0.5, r * a.sin() * 0.6);
        let hue = i as f32 * 0.618_034 % 1.0;
        let color = Vec3::new(
            0.5 + 0.5 * (std::f32::consts::TAU * hue).cos(),
            0.5 + 0.5 * (std::f32::consts::TAU * (hue - 1.0 / 3.0)).cos(),
            0.5 + 0.5 * (std::f32::consts::TAU * (hue - 2.0 / 3.0)).cos(),
        );
        // Fewer lights share the energy when there are many.
        let energy = 24.0 / (n as f32).sqrt().max(1.0);
        let spot = i % 4 == 3;
        s.lights.push(Light {
            kind: if spot {
                LightKind::Spot {
                    inner: 0.3,
                    outer: 0.55,
                }
            } else {
                LightKind::Point
            },
            color,
            intensity: if spot { energy * 3.0 } else { energy },
            range: Some(5.0),
            position: pos,
            direction: (Vec3::new(pos.x * 0.8, 0.0, pos.z * 0.8) - pos).normalize(),
        });
    }
    s.cameras.push(Camera::look_at(
        Vec3::new(0.0, 5.5, 8.5),
        Vec3::new(0.0, 0.3, 0.0),
        0.75,
        0.1,
        60.0,
    ));
    s
}

/// The default scene of `protok render`.
pub const DEFAULT_SCENE: &str = "shapes";

fn tex_ref(t: Texture) -> TextureRef {
    TextureRef {
        texture: Arc::new(t),
        sampler: Sampler::TRILINEAR,
        uv_set: 0,
        transform: UvTransform::default(),
    }
}

fn sun() -> Light {
    Light {
        kind: LightKind::Directional,
        color: Vec3::new(1.0, 0.96, 0.9),
        intensity: 3.0,
        range: None,
        position: Vec3::ZERO,
        direction: Vec3::new(-0.5, -1.0, -0.6).normalize(),
    }
}

fn floor(scene: &mut Scene, size: f32, y: f32) {
    let checker = textures::checker(256, 32, [200, 200, 200, 255], [90, 90, 100, 255]);
    let mut floor = tex_ref(checker);
    floor.transform.scale = protok::glam::Vec2::splat(size / 2.0);
    let m = scene.add_material(Material {
        name: "floor".into(),
        base_color_texture: Some(floor),
        roughness: 0.8,
        ..Material::default()
    });
    scene.add(
        Arc::new(procedural::plane(size, 1)),
        m,
        Mat4::from_translation(Vec3::new(0.0, y, 0.0)),
    );
}

fn colour(name: &str, rgb: Vec3, roughness: f32, metallic: f32) -> Material {
    Material {
        name: name.into(),
        base_color: rgb.extend(1.0),
        roughness,
        metallic,
        ..Material::default()
    }
}

/// Occluders of the shadow scenes: a ring of columns and boxes round the origin, a teapot
/// and a torus, on a floor at y = 0.
fn shadow_casters(s: &mut Scene) {
    let stone = s.add_material(colour("stone", Vec3::new(0.75, 0.72, 0.68), 0.6, 0.0));
    let red = s.add_material(colour("red", Vec3::new(0.8, 0.25, 0.2), 0.4, 0.0));
    let gold = s.add_material(colour("gold", Vec3::new(0.9, 0.7, 0.3), 0.3, 0.6));
    let column = Arc::new(procedural::cylinder(0.3, 2.4, 24));
    let cube = Arc::new(procedural::cube(0.8));
    for k in 0..8 {
        let a = k as f32 * std::f32::consts::TAU / 8.0 + 0.2;
        let p = Vec3::new(a.cos(), 0.0, a.sin()) * 3.2;
        if k % 2 == 0 {
            s.add(
                column.clone(),
                stone,
                Mat4::from_translation(p + Vec3::Y * 1.2),
            );
        } else {
            s.add(
                cube.clone(),
                red,
                Mat4::from_rotation_translation(Quat::from_rotation_y(a), p + Vec3::Y * 0.4),
            );
        }
    }
    let teapot = procedural::teapot(8);
    let lift = -teapot.bounds().0.y * 0.5;
    s.add(
        Arc::new(teapot),
        gold,
        Mat4::from_scale_rotation_translation(
            Vec3::splat(0.5),
            Quat::from_rotation_y(-0.6),
            Vec3::new(1.2, lift, -0.6),
        ),
    );
    s.add(
        Arc::new(procedural::torus(0.55, 0.18, 48, 24)),
        stone,
        Mat4::from_rotation_translation(Quat::from_rotation_x(1.2), Vec3::new(-0.6, 0.75, -1.4)),
    );
}

/// Objects of the mirror scenes, standing on y = 0: a teapot, a sphere, a torus and a
/// column of boxes.
fn mirror_props(s: &mut Scene) {
    let red = s.add_material(colour("red", Vec3::new(0.85, 0.2, 0.15), 0.35, 0.0));
    let blue = s.add_material(colour("blue", Vec3::new(0.2, 0.35, 0.85), 0.3, 0.0));
    let gold = s.add_material(colour("gold", Vec3::new(0.95, 0.75, 0.35), 0.3, 0.7));
    let teapot = procedural::teapot(8);
    let lift = -teapot.bounds().0.y * 0.55;
    s.add(
        Arc::new(teapot),
        gold,
        Mat4::from_scale_rotation_translation(
            Vec3::splat(0.55),
            Quat::from_rotation_y(0.7),
            Vec3::new(-0.4, lift, 0.6),
        ),
    );
    s.add(
        Arc::new(procedural::ico_sphere(0.6, 3)),
        blue,
        Mat4::from_translation(Vec3::new(1.8, 0.6, -0.3)),
    );
    s.add(
        Arc::new(procedural::torus(0.5, 0.18, 48, 24)),
        red,
        Mat4::from_rotation_translation(Quat::from_rotation_x(1.4), Vec3::new(-2.1, 0.7, -0.6)),
    );
    let cube = Arc::new(procedural::cube(0.7));
    for k in 0..3 {
        s.add(
            cube.clone(),
            if k % 2 == 0 { red } else { blue },
            Mat4::from_rotation_translation(
                Quat::from_rotation_y(0.4 * k as f32),
                Vec3::new(0.6, 0.35 + 0.7 * k as f32, -1.4),
            ),
        );
    }
}

/// The billboard scene: a grass plain with a field of axial trees (alpha-tested), clouds
/// above (world-oriented toward the camera, blended) and a burst of screen-aligned sparks
/// (blended, a 4 x 4 flipbook).
fn billboard_field(s: &mut Scene) {
    let grass = s.add_material(Material {
        name: "grass".into(),
        base_color: Vec4::new(0.22, 0.42, 0.12, 1.0),
        roughness: 0.9,
        ..Material::default()
    });
    s.add(Arc::new(procedural::plane(60.0, 1)), grass, Mat4::IDENTITY);
    let tree = s.add_material(Material {
        name: "tree sprite".into(),
        base_color_texture: Some(tex_ref(textures::tree_sprite(128, 9))),
        alpha_mode: AlphaMode::Mask(0.5),
        double_sided: true,
        roughness: 0.9,
        ..Material::default()
    });
    let cloud = s.add_material(Material {
        name: "cloud sprite".into(),
        base_color_texture: Some(tex_ref(textures::cloud_sprite(128, 4))),
        alpha_mode: AlphaMode::Blend,
        double_sided: true,
        unlit: true,
        ..Material::default()
    });
    let spark = s.add_material(Material {
        name: "spark flipbook".into(),
        base_color_texture: Some(tex_ref(textures::spark_flipbook(32, 4, 4))),
        alpha_mode: AlphaMode::Blend,
        double_sided: true,
        unlit: true,
        ..Material::default()
    });
    let jitter = |i: u32, k: u32| {
        let h =
            (i.wrapping_mul(2_654_435_761) ^ k.wrapping_mul(40_503)).wrapping_mul(2_246_822_519);
        ((h >> 8) & 0xffff) as f32 / 65535.0
    };
    let mut trees = Vec::new();
    for i in 0..400u32 {
        let (gx, gz) = ((i % 20) as f32, (i / 20) as f32);
        let x = (gx - 9.5) * 2.2 + (jitter(i, 1) - 0.5) * 1.6;
        let z = -gz * 2.2 + 4.0 + (jitter(i, 2) - 0.5) * 1.6;
        if x.abs() < 3.0 && z > -6.0 {
            continue; // a clearing for the burst
        }
        let h = 2.0 + jitter(i, 3) * 1.6;
        trees.push(Billboard {
            position: Vec3::new(x, h * 0.5, z),
            size: Vec2::new(h * 0.8, h),
            rotation: 0.0,
            phase: 0.0,
            color: Vec4::ONE,
        });
    }
    s.billboards.push(BillboardSet {
        name: "trees".into(),
        kind: BillboardKind::Axial { axis: Vec3::Y },
        material: tree,
        items: trees,
        frames: (1, 1),
        fps: 0.0,
    });
    let clouds = (0..40u32)
        .map(|i| {
            let w = 6.0 + jitter(i, 4) * 6.0;
            Billboard {
                position: Vec3::new(
                    (jitter(i, 5) - 0.5) * 70.0,
                    11.0 + jitter(i, 6) * 5.0,
                    -8.0 - jitter(i, 7) * 45.0,
                ),
                size: Vec2::new(w, w * 0.55),
                rotation: 0.0,
                phase: 0.0,
                color: Vec4::new(1.0, 1.0, 1.0, 0.9),
            }
        })
        .collect();
    s.billboards.push(BillboardSet {
        name: "clouds".into(),
        kind: BillboardKind::WorldToCamera { up: Vec3::Y },
        material: cloud,
        items: clouds,
        frames: (1, 1),
        fps: 0.0,
    });
    let centre = Vec3::new(0.0, 2.2, -1.5);
    let sparks = (0..600u32)
        .map(|i| {
            // Directions spread over the sphere, distance growing with age.
            let z = jitter(i, 8) * 2.0 - 1.0;
            let a = jitter(i, 9) * std::f32::consts::TAU;
            let r = (1.0 - z * z).sqrt();
            let age = jitter(i, 10);
            let dir = Vec3::new(r * a.cos(), z, r * a.sin());
            Billboard {
                position: centre + dir * (0.3 + 2.2 * age.sqrt()) - Vec3::Y * (0.6 * age * age),
                size: Vec2::splat(0.35 - 0.2 * age),
                rotation: jitter(i, 11) * std::f32::consts::TAU,
                phase: age * 15.0,
                color: Vec4::new(1.0, 0.9, 0.7, 1.0),
            }
        })
        .collect();
    s.billboards.push(BillboardSet {
        name: "sparks".into(),
        kind: BillboardKind::Screen,
        material: spark,
        items: sparks,
        frames: (4, 4),
        fps: 12.0,
    });
    s.lights.push(sun());
    s.background = Vec4::new(0.45, 0.62, 0.85, 1.0);
    s.cameras.push(Camera::look_at(
        Vec3::new(0.0, 2.2, 7.0),
        Vec3::new(0.0, 3.0, -6.0),
        0.9,
        0.1,
        120.0,
    ));
}

/// Builds a built-in scene by name.
pub fn scene(name: &str) -> Result<Scene, Error> {
    let mut s = Scene {
        name: name.to_string(),
        background: Vec4::new(0.35, 0.45, 0.6, 1.0),
        ..Scene::default()
    };
    match name {
        "shapes" => {
            floor(&mut s, 12.0, -1.0);
            let meshes = [
                ("cube", procedural::cube(1.4), Vec3::new(0.8, 0.3, 0.25)),
                (
                    "uv sphere",
                    procedural::uv_sphere(0.8, 24, 48),
                    Vec3::new(0.25, 0.6, 0.3),
                ),
                (
                    "ico sphere",
                    procedural::ico_sphere(0.8, 2),
                    Vec3::new(0.3, 0.4, 0.85),
                ),
                (
                    "torus",
                    procedural::torus(0.6, 0.25, 48, 24),
                    Vec3::new(0.85, 0.7, 0.2),
                ),
                (
                    "cylinder",
                    procedural::cylinder(0.6, 1.6, 32),
                    Vec3::new(0.7, 0.3, 0.7),
                ),
                ("teapot", procedural::teapot(8), Vec3::new(0.9, 0.9, 0.9)),
            ];
            for (i, (n, mesh, rgb)) in meshes.into_iter().enumerate() {
                let m = s.add_material(colour(n, rgb, 0.4, 0.0));
                let x = (i % 3) as f32 * 2.4 - 2.4;
                let z = (i / 3) as f32 * -2.4 + 1.2;
                let scale = if n == "teapot" { 0.45 } else { 1.0 };
                let (lo, _) = mesh.bounds();
                let lift = -1.0 - lo.y * scale;
                s.add(
                    Arc::new(mesh),
                    m,
                    Mat4::from_scale_rotation_translation(
                        Vec3::splat(scale),
                        Quat::from_rotation_y(0.5),
                        Vec3::new(x, lift, z),
                    ),
                );
            }
            s.lights.push(sun());
            s.cameras.push(Camera::look_at(
                Vec3::new(2.5, 3.2, 6.5),
                Vec3::new(0.0, -0.3, -0.6),
                0.8,
                0.1,
                50.0,
            ));
        }
        "teapot" => {
            floor(&mut s, 10.0, 0.0);
            let mesh = procedural::teapot(12);
            let m = s.add_material(colour("porcelain", Vec3::new(0.9, 0.88, 0.82), 0.25, 0.0));
            s.add(Arc::new(mesh), m, Mat4::IDENTITY);
            s.lights.push(sun());
            s.cameras.push(Camera::look_at(
                Vec3::new(4.0, 3.2, 5.5),
                Vec3::new(0.0, 1.0, 0.0),
                0.7,
                0.1,
                50.0,
            ));
        }
        "materials" => {
            let sphere = Arc::new(procedural::uv_sphere(0.45, 32, 64));
            for row in 0..4 {
                for col in 0..6 {
                    let m = s.add_material(colour(
                        &format!("metal {row} rough {col}"),
                        Vec3::new(0.95, 0.64, 0.54),
                        0.05 + col as f32 * 0.18,
                        row as f32 / 3.0,
                    ));
                    s.add(
                        sphere.clone(),
                        m,
                        Mat4::from_translation(Vec3::new(col as f32 - 2.5, 1.5 - row as f32, 0.0)),
                    );
                }
            }
            s.lights.push(sun());
            s.lights.push(Light {
                kind: LightKind::Point,
                color: Vec3::new(0.6, 0.7, 1.0),
                intensity: 30.0,
                range: Some(20.0),
                position: Vec3::new(-3.0, 2.0, 3.0),
                direction: Vec3::NEG_Z,
            });
            s.cameras.push(Camera::look_at(
                Vec3::new(0.0, 0.0, 7.0),
                Vec3::ZERO,
                0.75,
                0.1,
                50.0,
            ));
        }
        "bricks" => {
            let (albedo, heights, _) = textures::bricks(256);
            let normal = textures::normal_map_from_height(&heights, 256, 256, 4.0);
            let mut normal_ref = tex_ref(normal);
            normal_ref.sampler = Sampler::TRILINEAR;
            let m = s.add_material(Material {
                name: "bricks".into(),
                base_color_texture: Some(tex_ref(albedo)),
                normal_texture: Some((normal_ref, 1.0)),
                roughness: 0.9,
                ..Material::default()
            });
            let mut wall = procedural::plane(4.0, 1);
            wall.transform(&Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
            s.add(Arc::new(wall), m, Mat4::IDENTITY);
            s.lights.push(Light {
                kind: LightKind::Directional,
                color: Vec3::ONE,
                intensity: 3.0,
                range: None,
                position: Vec3::ZERO,
                direction: Vec3::new(0.8, -0.3, -0.5).normalize(),
            });
            s.cameras.push(Camera::look_at(
                Vec3::new(-1.5, 0.5, 4.0),
                Vec3::ZERO,
                0.8,
                0.1,
                50.0,
            ));
        }
        "terrain" => {
            let n = 128;
            let heights = textures::height_map(n, 7);
            let mesh = procedural::terrain(&heights, n, n, 10.0, 2.0);
            let grey: Vec<u8> = textures::value_noise(256, 5, 3)
                .into_iter()
                .flat_map(|v| {
                    let b = (100.0 + 155.0 * v.clamp(0.0, 1.0)) as u8;
                    [b, b, b, 255]
                })
                .collect();
            let mut noise =
                Texture::new(256, 256, ColorFormat::Rgba8Srgb, grey).map_err(Error::Pipeline)?;
            noise.generate_mipmaps();
            let mut tex = tex_ref(noise);
            tex.transform.scale = protok::glam::Vec2::splat(4.0);
            let m = s.add_material(Material {
                name: "ground".into(),
                base_color: Vec4::new(0.55, 0.7, 0.4, 1.0),
                base_color_texture: Some(tex),
                roughness: 0.95,
                ..Material::default()
            });
            s.add(Arc::new(mesh), m, Mat4::IDENTITY);
            s.lights.push(sun());
            s.cameras.push(Camera::look_at(
                Vec3::new(7.0, 5.0, 7.0),
                Vec3::ZERO,
                0.8,
                0.1,
                100.0,
            ));
        }
        "alpha" => {
            floor(&mut s, 8.0, -1.0);
            let cutout = circle_texture(128);
            let quad = {
                let mut q = procedural::plane(1.6, 1);
                q.transform(&Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
                Arc::new(q)
            };
            for (i, mode) in [AlphaMode::Opaque, AlphaMode::Mask(0.5), AlphaMode::Blend]
                .into_iter()
                .enumerate()
            {
                let m = s.add_material(Material {
                    name: format!("{mode:?}"),
                    base_color: Vec4::new(1.0, 0.6, 0.2, 1.0),
                    base_color_texture: Some(tex_ref(cutout.clone())),
                    alpha_mode: mode,
                    double_sided: true,
                    ..Material::default()
                });
                s.add(
                    quad.clone(),
                    m,
                    Mat4::from_translation(Vec3::new(i as f32 * 2.0 - 2.0, 0.0, 0.0)),
                );
            }
            s.lights.push(sun());
            s.cameras.push(Camera::look_at(
                Vec3::new(0.0, 1.0, 5.0),
                Vec3::ZERO,
                0.8,
                0.1,
                50.0,
            ));
        }
        "lights" => {
            floor(&mut s, 12.0, 0.0);
            let m = s.add_material(colour("white", Vec3::splat(0.85), 0.35, 0.0));
            let sphere = Arc::new(procedural::uv_sphere(0.7, 32, 64));
            for x in [-2.5f32, 0.0, 2.5] {
                s.add(
                    sphere.clone(),
                    m,
                    Mat4::from_translation(Vec3::new(x, 0.7, 0.0)),
                );
            }
            s.lights.push(Light {
                intensity: 0.6,
                ..sun()
            });
            s.lights.push(Light {
                kind: LightKind::Point,
                color: Vec3::new(1.0, 0.3, 0.2),
                intensity: 20.0,
                range: Some(6.0),
                position: Vec3::new(-2.5, 2.0, 1.5),
                direction: Vec3::NEG_Y,
            });
            s.lights.push(Light {
                kind: LightKind::Spot {
                    inner: 0.25,
                    outer: 0.45,
                },
                color: Vec3::new(0.3, 0.6, 1.0),
                intensity: 60.0,
                range: None,
                position: Vec3::new(2.5, 4.0, 1.0),
                direction: Vec3::new(0.0, -1.0, -0.25).normalize(),
            });
            s.background = Vec4::new(0.03, 0.03, 0.05, 1.0);
            s.cameras.push(Camera::look_at(
                Vec3::new(0.0, 3.5, 7.5),
                Vec3::new(0.0, 0.5, 0.0),
                0.8,
                0.1,
                50.0,
            ));
        }
        "shadow_lights" => {
            floor(&mut s, 14.0, 0.0);
            shadow_casters(&mut s);
            s.lights.push(Light {
                intensity: 2.5,
                direction: Vec3::new(0.6, -1.0, -0.3).normalize(),
                ..sun()
            });
            s.lights.push(Light {
                kind: LightKind::Point,
                color: Vec3::new(1.0, 0.55, 0.3),
                intensity: 7.0,
                range: Some(9.0),
                position: Vec3::new(-1.2, 1.8, 0.6),
                direction: Vec3::NEG_Y,
            });
            s.lights.push(Light {
                kind: LightKind::Spot {
                    inner: 0.3,
                    outer: 0.5,
                },
                color: Vec3::new(0.35, 0.6, 1.0),
                intensity: 70.0,
                range: None,
                position: Vec3::new(3.5, 5.0, 2.0),
                direction: Vec3::new(-0.55, -1.0, -0.35).normalize(),
            });
            s.background = Vec4::new(0.05, 0.06, 0.09, 1.0);
            s.cameras.push(Camera::look_at(
                Vec3::new(1.5, 6.5, 9.0),
                Vec3::new(0.0, 0.3, 0.0),
                0.8,
                0.1,
                60.0,
            ));
        }
        "point_shadow" => {
            floor(&mut s, 16.0, 0.0);
            shadow_casters(&mut s);
            s.lights.push(Light {
                kind: LightKind::Point,
                color: Vec3::new(1.0, 0.85, 0.65),
                intensity: 25.0,
                range: None,
                position: Vec3::new(0.0, 1.6, 0.0),
                direction: Vec3::NEG_Y,
            });
            s.background = Vec4::new(0.02, 0.02, 0.03, 1.0);
            s.cameras.push(Camera::look_at(
                Vec3::new(2.0, 7.5, 8.5),
                Vec3::new(0.0, 0.5, 0.0),
                0.8,
                0.1,
                60.0,
            ));
        }
        "mirror_floor" => {
            let m = s.add_material(Material {
                name: "mirror floor".into(),
                base_color: Vec4::new(0.55, 0.6, 0.7, 0.35),
                roughness: 0.15,
                alpha_mode: AlphaMode::Blend,
                ..Material::default()
            });
            s.add(Arc::new(procedural::plane(9.0, 1)), m, Mat4::IDENTITY);
            mirror_props(&mut s);
            s.lights.push(sun());
            s.background = Vec4::new(0.3, 0.38, 0.5, 1.0);
            s.cameras.push(Camera::look_at(
                Vec3::new(0.5, 3.4, 7.5),
                Vec3::new(0.0, 0.4, 0.0),
                0.75,
                0.1,
                60.0,
            ));
        }
        "tilted_mirror" => {
            floor(&mut s, 12.0, 0.0);
            let m = s.add_material(Material {
                name: "mirror glass".into(),
                base_color: Vec4::new(0.7, 0.75, 0.8, 0.15),
                roughness: 0.1,
                alpha_mode: AlphaMode::Blend,
                double_sided: true,
                ..Material::default()
            });
            // A 4.4 x 3 mirror standing on its lower edge, leaning forward and turned.
            s.add(
                Arc::new(procedural::plane(1.0, 1)),
                m,
                Mat4::from_translation(Vec3::new(-0.8, 0.0, -3.0))
                    * Mat4::from_rotation_y(0.45)
                    * Mat4::from_rotation_x(1.8)
                    * Mat4::from_translation(Vec3::new(0.0, 0.0, -1.5))
                    * Mat4::from_scale(Vec3::new(4.4, 1.0, 3.0)),
            );
            mirror_props(&mut s);
            s.lights.push(sun());
            s.cameras.push(Camera::look_at(
                Vec3::new(2.5, 2.8, 6.5),
                Vec3::new(-0.3, 1.0, -1.2),
                0.8,
                0.1,
                60.0,
            ));
        }
        "billboards" => billboard_field(&mut s),
        "many_lights" => return Ok(many_lights(MANY_LIGHTS_DEFAULT)),
        other => {
            let names: Vec<&str> = SCENES.iter().map(|(n, _)| *n).collect();
            return Err(Error::Unknown(format!(
                "unknown scene '{other}'; the built-in scenes are {} (or give a .gltf, .glb or .obj file)",
                names.join(", ")
            )));
        }
    }
    Ok(s)
}

/// A white disc on transparent black (linear alpha with a soft one-texel edge).
fn circle_texture(size: u32) -> Texture {
    let mut data = Vec::with_capacity((size * size * 4) as usize);
    let c = size as f32 / 2.0;
    for y in 0..size {
        for x in 0..size {
            let d = ((x as f32 + 0.5 - c).powi(2) + (y as f32 + 0.5 - c).powi(2)).sqrt();
            let a = (c * 0.9 - d).clamp(0.0, 1.0);
            data.extend_from_slice(&[255, 255, 255, (a * 255.0) as u8]);
        }
    }
    let mut t = Texture::new(size, size, ColorFormat::Rgba8Srgb, data).expect("valid size");
    t.generate_mipmaps();
    t
}
