//! Wavefront OBJ + MTL loading: files written here, loaded through `protok_scene::obj::load`.
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::ColorFormat;
use protok_scene::scene::{AlphaMode, Scene};
use std::path::{Path, PathBuf};

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p =
            std::env::temp_dir().join(format!("protok-scene-obj-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn write(&self, file: &str, text: &str) -> PathBuf {
        let p = self.0.join(file);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn load(path: &Path) -> Scene {
    protok_scene::obj::load(path).unwrap_or_else(|e| panic!("loading {}: {e}", path.display()))
}

fn close3(a: Vec3, b: Vec3, eps: f32) -> bool {
    (a - b).abs().max_element() <= eps
}

/// Roughness from an MTL specular exponent, the inverse of the renderer's
/// `shininess = 2 / roughness^4 - 2`.
fn roughness_of(ns: f32) -> f32 {
    (2.0 / (ns + 2.0)).powf(0.25)
}

const TEXTURE: [u8; 16] = [
    255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 250, 240, 230, 255,
];

const MTL: &str = "\
# materials
newmtl red
Kd 0.8 0.1 0.1
Ns 100

newmtl textured
Kd 1.0 1.0 1.0
map_Kd checker.png

newmtl glass
Kd 0.2 0.3 0.9
d 0.4
Ns 10
";

const OBJ: &str = "\
# a few objects
mtllib scene.mtl

o red_quad
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl red
f 1/1/1 2/2/1 3/3/1 4/4/1

o textured_tri
v 0 0 1
v 1 0 1
v 0 1 1
vt 0 0.25
vt 1 0.25
vt 0 1
usemtl textured
f 5/5 6/6 7/7

o glass_pentagon
v 0 0 2
v 1 0 2
v 1.3 1 2
v 0.5 1.6 2
v -0.3 1 2
usemtl glass
f -5 -4 -3 -2 -1
";

/// Vertex colours (an extension to OBJ: `v x y z r g b`), on every vertex of the file.
const COLOURED_OBJ: &str = "\
o coloured
v 0 0 3 1 0 0
v 1 0 3 0 1 0
v 0 0 4 0 0 1
f 1 3 2
o plain
v 5 0 0 1 1 1
v 6 0 0 1 1 1
v 5 1 0 0.5 0.5 0.5
f 4 5 6
";

fn scene_files(dir: &TempDir) -> PathBuf {
    dir.write("scene.mtl", MTL);
    image::save_buffer(
        dir.0.join("checker.png"),
        &TEXTURE,
        2,
        2,
        image::ColorType::Rgba8,
    )
    .unwrap();
    dir.write("scene.obj", OBJ)
}

#[test]
fn objects_materials_and_attributes() {
    let dir = TempDir::new("scene");
    let scene = load(&scene_files(&dir));
    assert_eq!(scene.name, "scene");
    assert_eq!(scene.instances.len(), 3, "one instance per object");
    assert_eq!(scene.materials.len(), 4, "three from the MTL and a default");
    for i in &scene.instances {
        assert_eq!(i.world, Mat4::IDENTITY);
        i.mesh.validate().unwrap();
    }

    // The quad: triangulated, given normals kept, v flipped.
    let q = &scene.instances[0];
    assert_eq!(scene.materials[q.material].name, "red");
    let m = &q.mesh;
    assert_eq!(m.vertex_count(), 4);
    assert_eq!(m.triangle_count(), 2, "the quad is triangulated");
    for t in m.triangles() {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        assert!(
            (b - a).cross(c - a).dot(Vec3::Z) > 0.0,
            "{t:?} counter-clockwise"
        );
    }
    for n in &m.normals {
        assert_eq!(*n, Vec3::Z);
    }
    let uv_of = |p: Vec3| m.uvs[m.positions.iter().position(|&q| q == p).unwrap()];
    // OBJ's v grows upwards, protok's downwards (row 0 of the image at v = 0).
    assert_eq!(uv_of(Vec3::new(-1.0, -1.0, 0.0)), Vec2::new(0.0, 1.0));
    assert_eq!(uv_of(Vec3::new(1.0, -1.0, 0.0)), Vec2::new(1.0, 1.0));
    assert_eq!(uv_of(Vec3::new(1.0, 1.0, 0.0)), Vec2::new(1.0, 0.0));
    assert_eq!(uv_of(Vec3::new(-1.0, 1.0, 0.0)), Vec2::new(0.0, 0.0));
    assert_eq!(m.tangents.len(), 4, "uvs: tangents generated");
    assert!(m.colors.is_empty());

    let red = &scene.materials[q.material];
    assert_eq!(red.base_color, Vec4::new(0.8, 0.1, 0.1, 1.0));
    assert!((red.roughness - roughness_of(100.0)).abs() < 1e-6);
    assert_eq!(red.alpha_mode, AlphaMode::Opaque);
    assert!(red.base_color_texture.is_none());

    // The textured triangle: no normals in the file, so computed; a texture map.
    let t = &scene.instances[1];
    let mat = &scene.materials[t.material];
    assert_eq!(mat.name, "textured");
    assert!(
        (mat.roughness - roughness_of(32.0)).abs() < 1e-6,
        "no Ns: 32"
    );
    let tex = mat.base_color_texture.as_ref().expect("map_Kd");
    assert_eq!(
        tex.texture.format(),
        ColorFormat::Rgba8Srgb,
        "colour maps are sRGB"
    );
    assert_eq!(tex.texture.mip_levels()[0].data, TEXTURE.to_vec());
    assert!(tex.texture.mip_levels().len() > 1, "mipmapped");
    assert_eq!(tex.uv_set, 0);
    let m = &t.mesh;
    assert_eq!(m.normals.len(), 3);
    for n in &m.normals {
        assert!(close3(*n, Vec3::Z, 1e-6), "computed normal {n}");
    }
    let uvs: Vec<Vec2> = m.uvs.clone();
    assert!(uvs.contains(&Vec2::new(0.0, 0.75)) && uvs.contains(&Vec2::new(1.0, 0.75)));
    assert!(uvs.contains(&Vec2::new(0.0, 0.0)));

    // The pentagon: negative indices, fan-triangulated, blended (d < 1).
    let g = &scene.instances[2];
    let glass = &scene.materials[g.material];
    assert_eq!(glass.name, "glass");
    assert_eq!(glass.alpha_mode, AlphaMode::Blend);
    assert_eq!(glass.base_color, Vec4::new(0.2, 0.3, 0.9, 0.4));
    assert!((glass.roughness - roughness_of(10.0)).abs() < 1e-6);
    assert_eq!(g.mesh.vertex_count(), 5);
    assert_eq!(g.mesh.triangle_count(), 3);
    for n in &g.mesh.normals {
        assert!(close3(*n, Vec3::Z, 1e-6), "{n}");
    }
    assert!(g.mesh.uvs.is_empty() && g.mesh.tangents.is_empty());

    let (lo, hi) = scene.bounds().unwrap();
    assert_eq!(lo, Vec3::new(-1.0, -1.0, 0.0));
    assert_eq!(hi, Vec3::new(1.3, 1.6, 2.0));
}

#[test]
fn vertex_colours_arrive_with_alpha_one() {
    let dir = TempDir::new("colours");
    let scene = load(&dir.write("coloured.obj", COLOURED_OBJ));
    assert_eq!(scene.instances.len(), 2);
    // Vertex colours, and no material: the default.
    let c = &scene.instances[0];
    assert_eq!(c.material, scene.materials.len() - 1);
    assert_eq!(scene.materials[c.material].name, "default");
    let m = &c.mesh;
    assert_eq!(m.colors.len(), 3);
    let colour_of = |p: Vec3| m.colors[m.positions.iter().position(|&q| q == p).unwrap()];
    assert_eq!(
        colour_of(Vec3::new(0.0, 0.0, 3.0)),
        Vec4::new(1.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(
        colour_of(Vec3::new(1.0, 0.0, 3.0)),
        Vec4::new(0.0, 1.0, 0.0, 1.0)
    );
    assert_eq!(
        colour_of(Vec3::new(0.0, 0.0, 4.0)),
        Vec4::new(0.0, 0.0, 1.0, 1.0)
    );
    // f 1 3 2: (0,0,3) (0,0,4) (1,0,3), counter-clockwise seen from +y.
    for n in &m.normals {
        assert!(close3(*n, Vec3::Y, 1e-6), "{n}");
    }

    let m = &scene.instances[1].mesh;
    assert_eq!(m.colors.len(), 3);
    assert!(m.colors.contains(&Vec4::new(0.5, 0.5, 0.5, 1.0)));
}

#[test]
fn obj_without_mtllib_uses_the_default_material() {
    let dir = TempDir::new("plain");
    let p = dir.write(
        "plain.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    );
    let scene = load(&p);
    assert_eq!(scene.instances.len(), 1);
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.instances[0].material, 0);
    let m = &scene.instances[0].mesh;
    assert_eq!(m.triangle_count(), 2);
    assert!(m.normals.iter().all(|n| close3(*n, Vec3::Z, 1e-6)));
}

fn load_err(path: &Path) -> String {
    match protok_scene::obj::load(path) {
        Ok(_) => panic!("{} loaded but should not have", path.display()),
        Err(e) => {
            let s = e.to_string();
            assert!(
                s.contains(&path.display().to_string()),
                "the error names the file: {s}"
            );
            assert!(!s.contains('\n'), "one line: {s:?}");
            s
        }
    }
}

#[test]
fn bad_index_is_an_error_naming_the_file() {
    let dir = TempDir::new("bad-index");
    load_err(&dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"));
    load_err(&dir.write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"));
    load_err(&dir.write(
        "bad-uv.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/5 3/1\n",
    ));
}

#[test]
fn missing_files_are_errors_naming_the_file() {
    let dir = TempDir::new("missing");
    load_err(&dir.0.join("nothing-here.obj"));
    // A material whose texture map is not there: the error names the material.
    dir.write("m.mtl", "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n");
    let p = dir.write(
        "tex.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl wood\nf 1 2 3\n",
    );
    let e = load_err(&p);
    assert!(e.contains("wood"), "{e}");
}

/// End to end: a textured OBJ quad facing the camera shows its image upright (the first row
/// of the PNG at the top), so the v flip and protok's row order agree.
#[test]
fn textured_obj_quad_renders_upright() {
    use protok_scene::render::{render, FrameSettings};
    use protok_scene::scene::{Camera, Projection};
    let dir = TempDir::new("upright");
    // 8x8: quadrants red (top left), green (top right), blue (bottom left), white.
    let quadrant = |x: u32, y: u32| match (x < 4, y < 4) {
        (true, true) => [255, 0, 0, 255],
        (false, true) => [0, 255, 0, 255],
        (true, false) => [0, 0, 255, 255],
        (false, false) => [255, 255, 255, 255],
    };
    let px: Vec<u8> = (0..64).flat_map(|i| quadrant(i % 8, i / 8)).collect();
    image::save_buffer(dir.0.join("q.png"), &px, 8, 8, image::ColorType::Rgba8).unwrap();
    dir.write("q.mtl", "newmtl q\nKd 1 1 1\nmap_Kd q.png\n");
    let p = dir.write(
        "q.obj",
        "mtllib q.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl q\nf 1/1 2/2 3/3 4/4\n",
    );
    let mut scene = load(&p);
    for m in &mut scene.materials {
        m.unlit = true;
    }
    let camera = Camera {
        world: Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)),
        projection: Projection::Orthographic {
            xmag: 1.0,
            ymag: 1.0,
            znear: 0.1,
            zfar: 10.0,
        },
    };
    let device = protok::Device::new(1).unwrap();
    let settings = FrameSettings {
        width: 16,
        height: 16,
        ssaa: 1,
    };
    let (img, _) = render(&device, &scene, &camera, &settings).unwrap();
    let rgba = img.read_rgba8();
    let at = |x: usize, y: usize| &rgba[(y * 16 + x) * 4..(y * 16 + x) * 4 + 3];
    assert_eq!(at(4, 4), &[255, 0, 0], "top left red");
    assert_eq!(at(11, 4), &[0, 255, 0], "top right green");
    assert_eq!(at(4, 11), &[0, 0, 255], "bottom left blue");
    assert_eq!(at(11, 11), &[255, 255, 255], "bottom right white");
}
