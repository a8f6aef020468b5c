//! glTF 2.0 loading: files built here (JSON with base64 data-URI buffers and images, and one
//! binary .glb), loaded through `protok_scene::gltf::load`, checked against the values put in.
use protok::glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use protok::{ColorFormat, Device, Filter, MipFilter, Wrap};
use protok_scene::render::{render, FrameSettings};
use protok_scene::scene::{AlphaMode, LightKind, Projection, Scene, UvTransform};
use serde_json::{json, Value};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};
use std::path::{Path, PathBuf};
use std::sync::Arc;

// ---------------------------------------------------------------------------------------
// Helpers: a temporary folder, base64, PNG encoding and a small glTF builder.
// ---------------------------------------------------------------------------------------

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p =
            std::env::temp_dir().join(format!("protok-scene-gltf-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn png(img: image::DynamicImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn png_rgba(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    png(image::DynamicImage::ImageRgba8(
        image::RgbaImage::from_raw(w, h, rgba.to_vec()).unwrap(),
    ))
}

fn png_rgb(w: u32, h: u32, rgb: &[u8]) -> Vec<u8> {
    png(image::DynamicImage::ImageRgb8(
        image::RgbImage::from_raw(w, h, rgb.to_vec()).unwrap(),
    ))
}

fn png_data_uri(bytes: &[u8]) -> String {
    format!("data:image/png;base64,{}", base64(bytes))
}

/// Accumulates one binary buffer with its buffer views and accessors.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

const FLOAT: u32 = 5126;
const UBYTE: u32 = 5121;
const USHORT: u32 = 5123;
const UINT: u32 = 5125;

fn components(ty: &str) -> usize {
    match ty {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        _ => panic!("{ty}"),
    }
}

impl Builder {
    /// A buffer view over `bytes` (4-byte aligned).
    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": bytes.len(),
        }));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn raw_accessor(&mut self, view: usize, component: u32, count: usize, ty: &str) -> usize {
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": component,
            "count": count,
            "type": ty,
        }));
        self.accessors.len() - 1
    }

    /// Float data; min and max included (required for POSITION).
    fn f32s(&mut self, vals: &[f32], ty: &str) -> usize {
        let n = components(ty);
        assert_eq!(vals.len() % n, 0);
        let bytes: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let i = self.raw_accessor(view, FLOAT, vals.len() / n, ty);
        let mut lo = vec![f32::INFINITY; n];
        let mut hi = vec![f32::NEG_INFINITY; n];
        for c in vals.chunks(n) {
            for k in 0..n {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        self.accessors[i]["min"] = json!(lo);
        self.accessors[i]["max"] = json!(hi);
        i
    }

    fn vec3s(&mut self, v: &[Vec3]) -> usize {
        let f: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
        self.f32s(&f, "VEC3")
    }

    fn vec2s(&mut self, v: &[Vec2]) -> usize {
        let f: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
        self.f32s(&f, "VEC2")
    }

    fn vec4s(&mut self, v: &[Vec4]) -> usize {
        let f: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
        self.f32s(&f, "VEC4")
    }

    /// Normalized unsigned bytes or shorts.
    fn normalized_u8(&mut self, vals: &[u8], ty: &str) -> usize {
        let view = self.view(vals);
        let i = self.raw_accessor(view, UBYTE, vals.len() / components(ty), ty);
        self.accessors[i]["normalized"] = json!(true);
        i
    }

    fn normalized_u16(&mut self, vals: &[u16], ty: &str) -> usize {
        let bytes: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let i = self.raw_accessor(view, USHORT, vals.len() / components(ty), ty);
        self.accessors[i]["normalized"] = json!(true);
        i
    }

    fn indices_u8(&mut self, idx: &[u8]) -> usize {
        let view = self.view(idx);
        self.raw_accessor(view, UBYTE, idx.len(), "SCALAR")
    }

    fn indices_u16(&mut self, idx: &[u16]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.raw_accessor(view, USHORT, idx.len(), "SCALAR")
    }

    fn indices_u32(&mut self, idx: &[u32]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.raw_accessor(view, UINT, idx.len(), "SCALAR")
    }

    /// The document: `rest`'s keys plus asset, buffers, bufferViews and accessors; the
    /// buffer as a base64 data URI.
    fn gltf(&self, rest: Value) -> Value {
        let mut doc = rest;
        doc["asset"] = json!({"version": "2.0"});
        if !self.bin.is_empty() {
            doc["buffers"] = json!([{
                "byteLength": self.bin.len(),
                "uri": format!("data:application/octet-stream;base64,{}", base64(&self.bin)),
            }]);
            doc["bufferViews"] = json!(self.views);
            doc["accessors"] = json!(self.accessors);
        }
        doc
    }

    /// The same document as a binary .glb (the buffer in the BIN chunk).
    fn glb(&self, rest: Value) -> Vec<u8> {
        let mut doc = rest;
        doc["asset"] = json!({"version": "2.0"});
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        doc["buffers"] = json!([{ "byteLength": bin.len() }]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
        let mut js = serde_json::to_vec(&doc).unwrap();
        while !js.len().is_multiple_of(4) {
            js.push(b' ');
        }
        let total = 12 + 8 + js.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(js.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
        out.extend_from_slice(&js);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&bin);
        out
    }
}

fn write_json(dir: &TempDir, name: &str, doc: &Value) -> PathBuf {
    let p = dir.path(name);
    std::fs::write(&p, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    p
}

fn load(path: &Path) -> Scene {
    match protok_scene::gltf::load(path) {
        Ok(s) => s,
        Err(e) => panic!("loading {}: {e}", path.display()),
    }
}

/// A unit quad in the xy plane facing +z: positions, uvs (v down: (0, 0) at the top left).
fn quad_positions() -> Vec<Vec3> {
    vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
    ]
}

fn quad_uvs() -> Vec<Vec2> {
    vec![
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 0.0),
    ]
}

const QUAD_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

fn mat_close(a: Mat4, b: Mat4, eps: f32) -> bool {
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array().iter())
        .all(|(x, y)| (x - y).abs() <= eps)
}

fn close3(a: Vec3, b: Vec3, eps: f32) -> bool {
    (a - b).abs().max_element() <= eps
}

fn geometric_normal(p: &[Vec3], t: [u32; 3]) -> Vec3 {
    let [a, b, c] = t.map(|i| p[i as usize]);
    (b - a).cross(c - a).normalize()
}

// ---------------------------------------------------------------------------------------
// Node hierarchy and transforms.
// ---------------------------------------------------------------------------------------

#[test]
fn node_hierarchy_world_transforms_are_the_products_of_the_local_ones() {
    let dir = TempDir::new("hierarchy");
    let mut b = Builder::default();
    let pos = b.vec3s(&quad_positions());
    let idx = b.indices_u16(&QUAD_INDICES);
    let r0 = Quat::from_rotation_y(FRAC_PI_2);
    let m1 = Mat4::from_scale_rotation_translation(
        Vec3::new(0.5, 1.0, 2.0),
        Quat::from_rotation_z(0.7),
        Vec3::new(-1.0, 0.5, 4.0),
    );
    let r3 = Quat::from_rotation_x(0.5);
    let doc = b.gltf(json!({
        "scene": 1,
        "scenes": [{"nodes": [4]}, {"nodes": [0]}],
        "nodes": [
            {"name": "root", "translation": [1.0, 2.0, 3.0], "rotation": r0.to_array(),
             "scale": [2.0, 2.0, 2.0], "mesh": 0, "children": [1, 2]},
            {"name": "matrix", "matrix": m1.to_cols_array(), "mesh": 0},
            {"name": "group", "translation": [0.0, 0.0, -1.0], "children": [3]},
            {"name": "leaf", "rotation": r3.to_array(), "scale": [1.0, 3.0, 1.0], "mesh": 0},
            {"name": "other scene", "translation": [100.0, 0.0, 0.0], "mesh": 0}
        ],
        "meshes": [{"name": "quad", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]
    }));
    let scene = load(&write_json(&dir, "hierarchy.gltf", &doc));
    assert_eq!(scene.name, "hierarchy");

    let w0 = Mat4::from_scale_rotation_translation(Vec3::splat(2.0), r0, Vec3::new(1.0, 2.0, 3.0));
    let w1 = w0 * m1;
    let w3 = w0
        * Mat4::from_translation(Vec3::new(0.0, 0.0, -1.0))
        * Mat4::from_scale_rotation_translation(Vec3::new(1.0, 3.0, 1.0), r3, Vec3::ZERO);
    let expected = [w0, w1, w3];
    // Only the default scene's nodes are instanced, each exactly once.
    assert_eq!(
        scene.instances.len(),
        3,
        "instances of the default scene only"
    );
    for e in &expected {
        let n = scene
            .instances
            .iter()
            .filter(|i| mat_close(i.world, *e, 1e-5))
            .count();
        assert_eq!(
            n,
            1,
            "one instance with world {e}; got {:?}",
            scene.instances.iter().map(|i| i.world).collect::<Vec<_>>()
        );
    }
    // All instances share the one mesh.
    assert!(scene
        .instances
        .windows(2)
        .all(|w| Arc::ptr_eq(&w[0].mesh, &w[1].mesh)));

    // Bounds are those of the transformed corners.
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for e in &expected {
        for p in quad_positions() {
            let w = e.transform_point3(p);
            lo = lo.min(w);
            hi = hi.max(w);
        }
    }
    let (blo, bhi) = scene.bounds().unwrap();
    assert!(
        close3(blo, lo, 1e-4) && close3(bhi, hi, 1e-4),
        "bounds {blo} {bhi}, expected {lo} {hi}"
    );

    // The normal matrix is the inverse transpose.
    for i in &scene.instances {
        let n = i.normal_matrix();
        let m = Mat3::from_mat4(i.world);
        assert!((n.transpose() * m).abs_diff_eq(Mat3::IDENTITY, 1e-5));
    }
    // No camera: the default camera frames the bounds and looks at their centre.
    let cam = scene.default_camera();
    let centre = (lo + hi) * 0.5;
    let view_centre = cam.view().transform_point3(centre);
    assert!(view_centre.z < 0.0 && view_centre.x.abs() < 1e-3 && view_centre.y.abs() < 1e-3);
}

/// A file without scenes: the loader shows every node, but a child node belongs under its
/// parent, once, not also at the root.
#[test]
fn without_scenes_child_nodes_are_instanced_once_under_their_parent() {
    let dir = TempDir::new("no-scene");
    let mut b = Builder::default();
    let pos = b.vec3s(&quad_positions());
    let doc = b.gltf(json!({
        "nodes": [
            {"translation": [5.0, 0.0, 0.0], "children": [1]},
            {"translation": [0.0, 1.0, 0.0], "mesh": 0}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}]
    }));
    let scene = load(&write_json(&dir, "no-scene.gltf", &doc));
    let worlds: Vec<Mat4> = scene.instances.iter().map(|i| i.world).collect();
    assert_eq!(
        worlds,
        vec![Mat4::from_translation(Vec3::new(5.0, 1.0, 0.0))],
        "one instance, under its parent"
    );
}

// ---------------------------------------------------------------------------------------
// Vertex attributes.
// ---------------------------------------------------------------------------------------

#[test]
fn vertex_attributes_arrive_as_written() {
    let dir = TempDir::new("attributes");
    let mut b = Builder::default();
    let positions = quad_positions();
    let normals: Vec<Vec3> = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.6, 0.0, 0.8),
        Vec3::new(0.0, 0.6, 0.8),
        Vec3::new(-0.6, 0.0, 0.8),
    ]
    .to_vec();
    let tangents = vec![
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(0.8, 0.0, -0.6, -1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(0.8, 0.0, 0.6, -1.0),
    ];
    let uv0 = vec![
        Vec2::new(0.0, 1.0),
        Vec2::new(2.0, 1.0),
        Vec2::new(2.0, -0.5),
        Vec2::new(0.25, 0.0),
    ];
    let uv1_raw: [u16; 8] = [0, 0, 65535, 0, 65535, 32768, 16384, 65535];
    let colors_raw: [u8; 16] = [
        255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0, 51, 102, 153, 204,
    ];
    let p = b.vec3s(&positions);
    let n = b.vec3s(&normals);
    let t = b.vec4s(&tangents);
    let u0 = b.vec2s(&uv0);
    let u1 = b.normalized_u16(&uv1_raw, "VEC2");
    let c = b.normalized_u8(&colors_raw, "VEC4");
    let idx16 = b.indices_u16(&QUAD_INDICES);
    // Second primitive: float RGB colours, u8 normalized uvs, u8 indices.
    let c3 = b.f32s(
        &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 0.0, 0.5],
        "VEC3",
    );
    let u8uv = b.normalized_u8(&[0, 255, 255, 255, 255, 0, 0, 0], "VEC2");
    let idx8 = b.indices_u8(&[0, 1, 2, 0, 2, 3]);
    // Third: u32 indices, no index buffer for a fourth.
    let idx32 = b.indices_u32(&[0, 1, 2, 0, 2, 3]);
    let tri = b.vec3s(&positions[..3]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": p, "NORMAL": n, "TANGENT": t, "TEXCOORD_0": u0,
                            "TEXCOORD_1": u1, "COLOR_0": c}, "indices": idx16},
            {"attributes": {"POSITION": p, "NORMAL": n, "COLOR_0": c3, "TEXCOORD_0": u8uv},
             "indices": idx8},
            {"attributes": {"POSITION": p}, "indices": idx32},
            {"attributes": {"POSITION": tri}}
        ]}]
    }));
    let scene = load(&write_json(&dir, "attributes.gltf", &doc));
    assert_eq!(scene.instances.len(), 4);
    let m = &scene.instances[0].mesh;
    assert_eq!(m.positions, positions);
    assert_eq!(m.normals, normals, "given normals are kept");
    assert_eq!(m.tangents, tangents, "given tangents are kept");
    assert_eq!(m.uvs, uv0);
    let expect_uv1: Vec<Vec2> = uv1_raw
        .chunks(2)
        .map(|c| Vec2::new(c[0] as f32 / 65535.0, c[1] as f32 / 65535.0))
        .collect();
    for (a, e) in m.uvs1.iter().zip(&expect_uv1) {
        assert!((*a - *e).abs().max_element() < 1e-6, "uv1 {a} vs {e}");
    }
    assert_eq!(m.uvs1.len(), 4);
    assert_eq!(m.uvs1[1], Vec2::new(1.0, 0.0));
    let expect_col: Vec<Vec4> = colors_raw
        .chunks(4)
        .map(|c| Vec4::new(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32) / 255.0)
        .collect();
    assert_eq!(m.colors.len(), 4);
    for (a, e) in m.colors.iter().zip(&expect_col) {
        assert!((*a - *e).abs().max_element() < 1e-6, "colour {a} vs {e}");
    }
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3]);
    m.validate().unwrap();

    let m = &scene.instances[1].mesh;
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3], "u8 indices");
    assert_eq!(
        m.colors[0],
        Vec4::new(0.1, 0.2, 0.3, 1.0),
        "RGB colours get alpha 1"
    );
    assert_eq!(m.colors[3], Vec4::new(1.0, 0.0, 0.5, 1.0));
    assert_eq!(
        m.uvs,
        vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::ZERO
        ]
    );
    assert!(m.uvs1.is_empty());
    // uvs but no tangents: tangents generated, unit and orthogonal to the normals.
    assert_eq!(m.tangents.len(), 4);
    for (t, n) in m.tangents.iter().zip(&m.normals) {
        assert!((t.truncate().length() - 1.0).abs() < 1e-4);
        assert!(t.truncate().dot(*n).abs() < 1e-4);
        assert!(t.w == 1.0 || t.w == -1.0);
    }

    let m = &scene.instances[2].mesh;
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3], "u32 indices");
    assert!(m.uvs.is_empty() && m.colors.is_empty() && m.tangents.is_empty());

    let m = &scene.instances[3].mesh;
    assert_eq!(m.indices, vec![0, 1, 2], "no index buffer: 0..n");
}

#[test]
fn missing_normals_are_computed_from_the_winding() {
    let dir = TempDir::new("normals");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let idx = b.indices_u16(&QUAD_INDICES);
    let uv = b.vec2s(&quad_uvs());
    // The same quad wound clockwise (seen from +z): normals point to -z.
    let idx_cw = b.indices_u16(&[0, 2, 1, 0, 3, 2]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": p}, "indices": idx},
            {"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "indices": idx_cw}
        ]}]
    }));
    let scene = load(&write_json(&dir, "normals.gltf", &doc));
    let m = &scene.instances[0].mesh;
    assert_eq!(m.normals.len(), 4);
    for n in &m.normals {
        assert!(close3(*n, Vec3::Z, 1e-6), "{n}");
    }
    assert!(m.tangents.is_empty(), "no uvs, no tangents");
    let m = &scene.instances[1].mesh;
    for n in &m.normals {
        assert!(close3(*n, Vec3::NEG_Z, 1e-6), "{n}");
    }
    assert_eq!(m.tangents.len(), 4, "uvs: tangents generated");
    m.validate().unwrap();
}

/// glTF 2.0 §3.7.2.1: "When normals are not specified, client implementations MUST
/// calculate flat normals". Two triangles folded along a shared edge (indexed, so the edge's
/// vertices are shared) must each be shaded with their own face normal.
#[test]
fn missing_normals_are_flat_as_the_spec_requires() {
    let dir = TempDir::new("flat");
    let mut b = Builder::default();
    // A roof: the ridge (vertices 0 and 1) is shared by both slopes.
    let pos = vec![
        Vec3::new(0.0, 1.0, -1.0),
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(-1.0, 0.0, -1.0),
    ];
    let p = b.vec3s(&pos);
    let idx = b.indices_u16(&[0, 1, 2, 0, 2, 3, 1, 0, 5, 1, 5, 4]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": idx}]}]
    }));
    let scene = load(&write_json(&dir, "flat.gltf", &doc));
    let m = &scene.instances[0].mesh;
    for t in m.triangles() {
        let g = geometric_normal(&m.positions, t);
        for i in t {
            let n = m.normals[i as usize];
            assert!(
                close3(n, g, 1e-5),
                "triangle {t:?}: vertex {i} has normal {n}, the face normal is {g}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Primitive modes.
// ---------------------------------------------------------------------------------------

#[test]
fn triangle_strips_and_fans_become_counter_clockwise_lists() {
    let dir = TempDir::new("modes");
    let mut b = Builder::default();
    let strip = b.vec3s(&[
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
    ]);
    let fan = b.vec3s(&[
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.7, 0.7, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(-0.7, 0.7, 0.0),
    ]);
    let fan_idx = b.indices_u16(&[0, 1, 2, 3, 4]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": strip}, "mode": 5},
            {"attributes": {"POSITION": fan}, "indices": fan_idx, "mode": 6},
            {"attributes": {"POSITION": strip}, "mode": 1},
            {"attributes": {"POSITION": strip}, "mode": 0}
        ]}]
    }));
    let scene = load(&write_json(&dir, "modes.gltf", &doc));
    assert_eq!(
        scene.instances.len(),
        2,
        "points and lines are not drawn as surfaces"
    );
    let s = &scene.instances[0].mesh;
    assert_eq!(s.indices, vec![0, 1, 2, 1, 3, 2, 2, 3, 4]);
    let f = &scene.instances[1].mesh;
    assert_eq!(f.indices, vec![0, 1, 2, 0, 2, 3, 0, 3, 4]);
    for m in [s, f] {
        for t in m.triangles() {
            assert!(
                close3(geometric_normal(&m.positions, t), Vec3::Z, 1e-5),
                "triangle {t:?} keeps the strip/fan's facing"
            );
        }
        for n in &m.normals {
            assert!(close3(*n, Vec3::Z, 1e-5));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Materials, textures and samplers.
// ---------------------------------------------------------------------------------------

const TEX0: [u8; 16] = [
    255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 255, 10, 20, 30, 40,
];
const TEX1_RGB: [u8; 12] = [200, 100, 50, 0, 128, 255, 77, 88, 99, 1, 2, 3];

#[test]
fn materials_factors_textures_and_alpha_modes() {
    let dir = TempDir::new("materials");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let uv = b.vec2s(&quad_uvs());
    let idx = b.indices_u16(&QUAD_INDICES);
    let prim = |m: Option<usize>| {
        let mut v = json!({"attributes": {"POSITION": p, "TEXCOORD_0": uv, "TEXCOORD_1": uv},
                           "indices": idx});
        if let Some(m) = m {
            v["material"] = json!(m);
        }
        v
    };
    let doc = b.gltf(json!({
        "extensionsUsed": ["KHR_materials_unlit"],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [prim(Some(0)), prim(Some(1)), prim(Some(2)), prim(Some(3)),
                                   prim(Some(4)), prim(None)]}],
        "images": [{"uri": png_data_uri(&png_rgba(2, 2, &TEX0))},
                   {"uri": png_data_uri(&png_rgb(2, 2, &TEX1_RGB))}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "materials": [
            {"name": "full",
             "pbrMetallicRoughness": {
                "baseColorFactor": [0.5, 0.25, 1.0, 0.75],
                "baseColorTexture": {"index": 0},
                "metallicFactor": 0.3, "roughnessFactor": 0.7,
                "metallicRoughnessTexture": {"index": 1, "texCoord": 1}},
             "normalTexture": {"index": 1, "scale": 0.5},
             "occlusionTexture": {"index": 1, "strength": 0.25, "texCoord": 1},
             "emissiveFactor": [1.0, 0.5, 0.25],
             "emissiveTexture": {"index": 0},
             "alphaMode": "MASK", "alphaCutoff": 0.3,
             "doubleSided": true},
            {"name": "blend", "alphaMode": "BLEND"},
            {"name": "defaults"},
            {"name": "mask", "alphaMode": "MASK"},
            {"name": "unlit", "extensions": {"KHR_materials_unlit": {}}}
        ]
    }));
    let scene = load(&write_json(&dir, "materials.gltf", &doc));
    assert_eq!(scene.materials.len(), 6, "5 from the file and a default");
    let mats: Vec<usize> = scene.instances.iter().map(|i| i.material).collect();
    assert_eq!(mats, vec![0, 1, 2, 3, 4, 5]);
    let dflt = &scene.materials[5];
    assert_eq!(dflt.base_color, Vec4::ONE);
    assert_eq!(dflt.alpha_mode, AlphaMode::Opaque);

    let m = &scene.materials[0];
    assert_eq!(m.name, "full");
    assert_eq!(m.base_color, Vec4::new(0.5, 0.25, 1.0, 0.75));
    assert_eq!((m.metallic, m.roughness), (0.3, 0.7));
    assert_eq!(m.emissive, Vec3::new(1.0, 0.5, 0.25));
    assert_eq!(m.alpha_mode, AlphaMode::Mask(0.3));
    assert!(m.double_sided && !m.unlit);
    let tex1_rgba: Vec<u8> = TEX1_RGB
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();

    // Colour textures are sRGB, data textures linear; bytes arrive unchanged.
    let bc = m.base_color_texture.as_ref().unwrap();
    assert_eq!(bc.texture.format(), ColorFormat::Rgba8Srgb);
    assert_eq!((bc.texture.width(), bc.texture.height()), (2, 2));
    assert_eq!(bc.texture.mip_levels()[0].data, TEX0.to_vec());
    assert_eq!(bc.uv_set, 0);
    assert_eq!(bc.transform, UvTransform::default());
    assert_eq!(bc.sampler.mag_filter, Filter::Nearest);
    assert_eq!(bc.sampler.mip_filter, MipFilter::None);
    assert_eq!(
        bc.texture.mip_levels().len(),
        1,
        "no mipmaps without a mip filter"
    );
    // Decoded through sRGB: byte 128 alpha stays linear, colour bytes are decoded.
    let t = bc.texture.texel_fetch(0, 1, 0, 0);
    assert!((t.w - 128.0 / 255.0).abs() < 1e-3, "{t}");
    let t = bc.texture.texel_fetch(0, 1, 1, 0);
    assert!(
        (t.x - protok::resources::format::srgb_to_linear(10.0 / 255.0)).abs() < 1e-4,
        "{t}"
    );

    let mr = m.metallic_roughness_texture.as_ref().unwrap();
    assert_eq!(mr.texture.format(), ColorFormat::Rgba8Unorm);
    assert_eq!(
        mr.texture.mip_levels()[0].data,
        tex1_rgba,
        "RGB images get alpha 255"
    );
    assert_eq!(mr.uv_set, 1);
    let (nt, scale) = m.normal_texture.as_ref().unwrap();
    assert_eq!(*scale, 0.5);
    assert_eq!(nt.texture.format(), ColorFormat::Rgba8Unorm);
    assert_eq!(nt.uv_set, 0);
    let (ot, strength) = m.occlusion_texture.as_ref().unwrap();
    assert_eq!(*strength, 0.25);
    assert_eq!(ot.uv_set, 1);
    assert_eq!(ot.texture.format(), ColorFormat::Rgba8Unorm);
    let em = m.emissive_texture.as_ref().unwrap();
    assert_eq!(em.texture.format(), ColorFormat::Rgba8Srgb);
    // One decoded texture per (image, colour space): shared, not copied.
    assert!(Arc::ptr_eq(&bc.texture, &em.texture));
    assert!(Arc::ptr_eq(&mr.texture, &nt.texture) && Arc::ptr_eq(&nt.texture, &ot.texture));

    assert_eq!(scene.materials[1].alpha_mode, AlphaMode::Blend);
    assert!(!scene.materials[1].double_sided);

    // glTF's defaults: white, fully metallic and rough, opaque, single-sided, no emission.
    let d = &scene.materials[2];
    assert_eq!(d.name, "defaults");
    assert_eq!(d.base_color, Vec4::ONE);
    assert_eq!((d.metallic, d.roughness), (1.0, 1.0));
    assert_eq!(d.emissive, Vec3::ZERO);
    assert_eq!(d.alpha_mode, AlphaMode::Opaque);
    assert!(!d.double_sided && !d.unlit);
    assert!(
        d.base_color_texture.is_none()
            && d.metallic_roughness_texture.is_none()
            && d.normal_texture.is_none()
            && d.occlusion_texture.is_none()
            && d.emissive_texture.is_none()
    );

    assert_eq!(
        scene.materials[3].alpha_mode,
        AlphaMode::Mask(0.5),
        "default cutoff 0.5"
    );
    assert!(scene.materials[4].unlit, "KHR_materials_unlit");
}

/// An 8-bit grey PNG is luminance: (L, L, L, 1).
#[test]
fn grey_png_textures_expand_to_rgb() {
    let dir = TempDir::new("grey");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let grey = png(image::DynamicImage::ImageLuma8(
        image::GrayImage::from_raw(2, 1, vec![10, 200]).unwrap(),
    ));
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "material": 0}]}],
        "images": [{"uri": png_data_uri(&grey)}],
        "textures": [{"source": 0}],
        "materials": [{"occlusionTexture": {"index": 0}}]
    }));
    let scene = load(&write_json(&dir, "grey.gltf", &doc));
    let (t, _) = scene.materials[0].occlusion_texture.as_ref().unwrap();
    assert_eq!(
        t.texture.mip_levels()[0].data,
        vec![10, 10, 10, 255, 200, 200, 200, 255]
    );
}

/// A grey-and-alpha PNG (common for cut-out foliage) as a base colour texture: luminance in
/// RGB and its alpha in A, as browsers and other viewers decode it.
#[test]
fn grey_alpha_png_textures_keep_their_alpha() {
    let dir = TempDir::new("grey-alpha");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let la = png(image::DynamicImage::ImageLumaA8(
        image::GrayAlphaImage::from_raw(2, 1, vec![10, 0, 200, 255]).unwrap(),
    ));
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "material": 0}]}],
        "images": [{"uri": png_data_uri(&la)}],
        "textures": [{"source": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                       "alphaMode": "MASK"}]
    }));
    let scene = load(&write_json(&dir, "la.gltf", &doc));
    let t = scene.materials[0].base_color_texture.as_ref().unwrap();
    assert_eq!(
        t.texture.mip_levels()[0].data,
        vec![10, 10, 10, 0, 200, 200, 200, 255]
    );
}

/// 16-bit grey PNGs are common for roughness, occlusion and height maps.
#[test]
fn sixteen_bit_grey_png_textures_load() {
    let dir = TempDir::new("grey16");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let l16 = png(image::DynamicImage::ImageLuma16(
        image::ImageBuffer::from_raw(2, 1, vec![0x0a00u16, 0xc8ff]).unwrap(),
    ));
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "material": 0}]}],
        "images": [{"uri": png_data_uri(&l16)}],
        "textures": [{"source": 0}],
        "materials": [{"occlusionTexture": {"index": 0}}]
    }));
    let path = write_json(&dir, "l16.gltf", &doc);
    let scene = protok_scene::gltf::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let (t, _) = scene.materials[0].occlusion_texture.as_ref().unwrap();
    let a = t.texture.texel_fetch(0, 0, 0, 0);
    let c = t.texture.texel_fetch(0, 1, 0, 0);
    assert!((a.x - 0x0a00 as f32 / 65535.0).abs() < 2.0 / 255.0, "{a}");
    assert!((c.x - 0xc8ff as f32 / 65535.0).abs() < 2.0 / 255.0, "{c}");
}

#[test]
fn samplers_map_filters_and_wrap_modes() {
    let dir = TempDir::new("samplers");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let uv = b.vec2s(&quad_uvs());
    let tex: Vec<u8> = (0..64).map(|i| (i * 4) as u8).collect();
    let samplers = json!([
        {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648},
        {"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497},
        {"minFilter": 9984},
        {"minFilter": 9985},
        {"minFilter": 9986},
        {"magFilter": 9728, "minFilter": 9729, "wrapS": 33648, "wrapT": 33071}
    ]);
    let mut textures: Vec<Value> = (0..6).map(|i| json!({"source": 0, "sampler": i})).collect();
    textures.push(json!({"source": 0}));
    let materials: Vec<Value> = (0..7)
        .map(|i| json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": i}}}))
        .collect();
    let prims: Vec<Value> = (0..7)
        .map(|i| json!({"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "material": i}))
        .collect();
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": prims}],
        "images": [{"uri": png_data_uri(&png_rgba(4, 4, &tex))}],
        "samplers": samplers,
        "textures": textures,
        "materials": materials
    }));
    let scene = load(&write_json(&dir, "samplers.gltf", &doc));
    use Filter::{Linear as L, Nearest as N};
    // (min, mag, mip, wrap u, wrap v)
    let expected = [
        (
            N,
            N,
            MipFilter::None,
            Wrap::ClampToEdge,
            Wrap::MirroredRepeat,
        ),
        (L, L, MipFilter::Linear, Wrap::Repeat, Wrap::Repeat),
        (N, L, MipFilter::Nearest, Wrap::Repeat, Wrap::Repeat),
        (L, L, MipFilter::Nearest, Wrap::Repeat, Wrap::Repeat),
        (N, L, MipFilter::Linear, Wrap::Repeat, Wrap::Repeat),
        (
            L,
            N,
            MipFilter::None,
            Wrap::MirroredRepeat,
            Wrap::ClampToEdge,
        ),
        // No sampler: repeat, and the filtering is the viewer's choice (trilinear here).
        (L, L, MipFilter::Linear, Wrap::Repeat, Wrap::Repeat),
    ];
    for (i, e) in expected.iter().enumerate() {
        let t = scene.materials[i].base_color_texture.as_ref().unwrap();
        let s = &t.sampler;
        assert_eq!(
            (s.min_filter, s.mag_filter, s.mip_filter, s.wrap_u, s.wrap_v),
            *e,
            "sampler of texture {i}"
        );
        let levels = t.texture.mip_levels().len();
        if s.mip_filter == MipFilter::None {
            assert_eq!(levels, 1, "texture {i}");
        } else {
            assert_eq!(levels, 3, "texture {i}: a full chain for 4x4");
        }
        assert_eq!(t.texture.mip_levels()[0].data, tex);
    }
}

// ---------------------------------------------------------------------------------------
// Cameras.
// ---------------------------------------------------------------------------------------

fn cameras_doc() -> (Value, Quat) {
    let r1 = Quat::from_rotation_y(0.4) * Quat::from_rotation_x(-0.3);
    let doc = Builder::default().gltf(json!({
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "persp", "camera": 0, "translation": [0.0, 1.0, 5.0]},
            {"name": "infinite", "camera": 1, "rotation": r1.to_array()},
            {"name": "parent", "translation": [0.0, 0.0, 10.0], "children": [3]},
            {"name": "ortho", "camera": 2, "translation": [1.0, 0.0, 0.0]}
        ],
        "cameras": [
            {"type": "perspective",
             "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1.5, "zfar": 50.0}},
            {"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.05}},
            {"type": "orthographic",
             "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}}
        ]
    }));
    (doc, r1)
}

#[test]
fn cameras_perspective_infinite_and_orthographic() {
    let dir = TempDir::new("cameras");
    let (doc, r1) = cameras_doc();
    let scene = load(&write_json(&dir, "cameras.gltf", &doc));
    assert_eq!(scene.cameras.len(), 3);
    let find = |pred: &dyn Fn(&Projection) -> bool| {
        scene
            .cameras
            .iter()
            .find(|c| pred(&c.projection))
            .copied()
            .expect("camera")
    };
    let c0 = find(&|p| matches!(p, Projection::Perspective { zfar: Some(_), .. }));
    assert_eq!(
        c0.projection,
        Projection::Perspective {
            yfov: 0.8,
            aspect: Some(1.5),
            znear: 0.1,
            zfar: Some(50.0)
        }
    );
    assert!(mat_close(
        c0.world,
        Mat4::from_translation(Vec3::new(0.0, 1.0, 5.0)),
        1e-6
    ));
    assert_eq!(c0.eye(), Vec3::new(0.0, 1.0, 5.0));
    // The file's aspect ratio wins over the target's.
    assert!(mat_close(
        c0.projection_matrix(3.0),
        Mat4::perspective_rh(0.8, 1.5, 0.1, 50.0),
        1e-6
    ));

    let c1 = find(&|p| matches!(p, Projection::Perspective { zfar: None, .. }));
    assert_eq!(
        c1.projection,
        Projection::Perspective {
            yfov: 1.0,
            aspect: None,
            znear: 0.05,
            zfar: None
        }
    );
    assert!(mat_close(c1.world, Mat4::from_quat(r1), 1e-6));
    // No aspect ratio: the target's; no zfar: an infinite projection.
    assert!(mat_close(
        c1.projection_matrix(2.0),
        Mat4::perspective_infinite_rh(1.0, 2.0, 0.05),
        1e-6
    ));
    // It looks down its -z: a point ahead of the camera is in front (negative view z).
    let ahead = c1.world.transform_point3(Vec3::new(0.0, 0.0, -3.0));
    assert!((c1.view().transform_point3(ahead) - Vec3::new(0.0, 0.0, -3.0)).length() < 1e-5);

    let c2 = find(&|p| matches!(p, Projection::Orthographic { .. }));
    assert_eq!(
        c2.projection,
        Projection::Orthographic {
            xmag: 2.0,
            ymag: 1.0,
            znear: 0.1,
            zfar: 10.0
        }
    );
    assert!(mat_close(
        c2.world,
        Mat4::from_translation(Vec3::new(1.0, 0.0, 10.0)),
        1e-6
    ));
    let clip = c2.projection_matrix(1.0) * Vec4::new(2.0, -1.0, -10.0, 1.0);
    assert!(
        (clip - Vec4::new(1.0, -1.0, 1.0, 1.0)).abs().max_element() < 1e-5,
        "{clip}"
    );
}

/// `Scene::cameras` is documented as "in file order", and `default_camera` (and `protok
/// render --camera 0`) as the first camera.
#[test]
fn cameras_keep_file_order_and_the_default_is_the_first() {
    let dir = TempDir::new("camera-order");
    let (doc, _) = cameras_doc();
    let scene = load(&write_json(&dir, "cameras.gltf", &doc));
    let yfovs: Vec<Option<f32>> = scene
        .cameras
        .iter()
        .map(|c| match c.projection {
            Projection::Perspective { yfov, .. } => Some(yfov),
            Projection::Orthographic { .. } => None,
        })
        .collect();
    assert_eq!(yfovs, vec![Some(0.8), Some(1.0), None]);
    assert_eq!(
        scene.default_camera().projection,
        Projection::Perspective {
            yfov: 0.8,
            aspect: Some(1.5),
            znear: 0.1,
            zfar: Some(50.0)
        }
    );
}

#[test]
fn default_camera_is_a_scene_camera_when_there_is_one() {
    let dir = TempDir::new("camera-default");
    let doc = Builder::default().gltf(json!({
        "nodes": [{"camera": 0, "translation": [0.0, 0.0, 7.0]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.5}}]
    }));
    let scene = load(&write_json(&dir, "one-camera.gltf", &doc));
    assert_eq!(scene.cameras.len(), 1);
    assert_eq!(scene.default_camera(), scene.cameras[0]);
    assert_eq!(scene.default_camera().eye(), Vec3::new(0.0, 0.0, 7.0));
}

// ---------------------------------------------------------------------------------------
// KHR_lights_punctual.
// ---------------------------------------------------------------------------------------

#[test]
fn punctual_lights_take_their_node_transforms() {
    let dir = TempDir::new("lights");
    let spot_matrix = Mat4::from_translation(Vec3::new(0.0, 4.0, 0.0))
        * Mat4::from_rotation_x(-FRAC_PI_2)
        * Mat4::from_scale(Vec3::splat(2.0));
    let doc = Builder::default().gltf(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "color": [1.0, 0.5, 0.25], "intensity": 3.0},
            {"type": "point", "intensity": 20.0, "range": 6.0},
            {"type": "spot", "intensity": 50.0,
             "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
            {"type": "spot", "spot": {}}
        ]}},
        "scenes": [{"nodes": [0, 1, 3, 4]}],
        "nodes": [
            {"rotation": Quat::from_rotation_x(-FRAC_PI_2).to_array(),
             "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"translation": [10.0, 0.0, 0.0], "children": [2]},
            {"translation": [1.0, 2.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"matrix": spot_matrix.to_cols_array(),
             "extensions": {"KHR_lights_punctual": {"light": 2}}},
            {"extensions": {"KHR_lights_punctual": {"light": 3}}}
        ]
    }));
    let scene = load(&write_json(&dir, "lights.gltf", &doc));
    assert_eq!(scene.lights.len(), 4);
    let find = |f: &dyn Fn(&protok_scene::scene::Light) -> bool| {
        *scene.lights.iter().find(|l| f(l)).expect("light")
    };
    let sun = find(&|l| l.kind == LightKind::Directional);
    assert_eq!(sun.color, Vec3::new(1.0, 0.5, 0.25));
    assert_eq!(sun.intensity, 3.0);
    assert_eq!(sun.range, None);
    assert!(
        close3(sun.direction, Vec3::NEG_Y, 1e-6),
        "{}",
        sun.direction
    );

    let point = find(&|l| l.kind == LightKind::Point);
    assert_eq!(point.intensity, 20.0);
    assert_eq!(point.color, Vec3::ONE, "default colour white");
    assert_eq!(point.range, Some(6.0));
    assert!(
        close3(point.position, Vec3::new(11.0, 2.0, 3.0), 1e-6),
        "{}",
        point.position
    );

    let spot = find(&|l| l.intensity == 50.0);
    assert_eq!(
        spot.kind,
        LightKind::Spot {
            inner: 0.2,
            outer: 0.5
        }
    );
    assert!(close3(spot.position, Vec3::new(0.0, 4.0, 0.0), 1e-6));
    assert!(
        close3(spot.direction, Vec3::NEG_Y, 1e-6),
        "direction normalised despite the node's scale: {}",
        spot.direction
    );

    let d = find(&|l| l.intensity == 1.0);
    assert_eq!(
        d.kind,
        LightKind::Spot {
            inner: 0.0,
            outer: FRAC_PI_4
        },
        "the extension's default cone"
    );
    assert_eq!(d.color, Vec3::ONE);
    assert_eq!(d.range, None);
    assert_eq!(d.position, Vec3::ZERO);
    assert!(close3(d.direction, Vec3::NEG_Z, 1e-6));
}

// ---------------------------------------------------------------------------------------
// KHR_texture_transform.
// ---------------------------------------------------------------------------------------

/// The extension's `T * R * S`, with the rotation that the sample model
/// (TextureTransformTest) and implementations use: counter-clockwise in uv space, where v
/// points down (KhronosGroup/glTF#1563: the README's GLSL listing has the sign the other
/// way round).
fn spec_matrix(t: &UvTransform) -> Mat3 {
    let (s, c) = t.rotation.sin_cos();
    let translation = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(t.offset.x, t.offset.y, 1.0));
    let rotation = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    let scale = Mat3::from_diagonal(Vec3::new(t.scale.x, t.scale.y, 1.0));
    translation * rotation * scale
}

#[test]
fn uv_transform_apply_matches_the_extension_matrix() {
    let transforms = [
        UvTransform::default(),
        UvTransform {
            offset: Vec2::new(0.5, 0.25),
            rotation: 0.0,
            scale: Vec2::ONE,
        },
        UvTransform {
            offset: Vec2::ZERO,
            // TextureTransformTest's 22.5 degrees.
            rotation: std::f32::consts::FRAC_PI_8,
            scale: Vec2::ONE,
        },
        UvTransform {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::new(2.0, 3.0),
        },
        UvTransform {
            offset: Vec2::new(-0.3, 0.7),
            rotation: 1.1,
            scale: Vec2::new(1.5, -0.5),
        },
    ];
    let uvs = [
        Vec2::ZERO,
        Vec2::X,
        Vec2::Y,
        Vec2::new(0.3, 0.8),
        Vec2::new(-2.0, 5.0),
    ];
    for t in &transforms {
        let m = spec_matrix(t);
        for uv in uvs {
            let e = (m * uv.extend(1.0)).truncate();
            let a = t.apply(uv);
            assert!((a - e).length() < 1e-5, "{t:?} at {uv}: {a} vs {e}");
        }
    }
    // Scale first, then rotate, then offset.
    let t = UvTransform {
        offset: Vec2::new(10.0, 20.0),
        rotation: FRAC_PI_2,
        scale: Vec2::new(2.0, 1.0),
    };
    let a = t.apply(Vec2::X);
    assert!((a - Vec2::new(10.0, 18.0)).length() < 1e-5, "{a}");
    assert_eq!(
        UvTransform::default().apply(Vec2::new(0.3, 0.4)),
        Vec2::new(0.3, 0.4)
    );
}

#[test]
fn texture_transform_extension_is_read_with_its_tex_coord_override() {
    let dir = TempDir::new("texture-transform");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let uv = b.vec2s(&quad_uvs());
    let doc = b.gltf(json!({
        "extensionsUsed": ["KHR_texture_transform"],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": uv,
                                                   "TEXCOORD_1": uv}, "material": 0}]}],
        "images": [{"uri": png_data_uri(&png_rgba(2, 2, &TEX0))}],
        "textures": [{"source": 0}],
        "materials": [{
            "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 0, "texCoord": 0, "extensions": {
                    "KHR_texture_transform": {"offset": [0.5, 0.25], "rotation": 0.3,
                                              "scale": [2.0, 3.0], "texCoord": 1}}},
                "metallicRoughnessTexture": {"index": 0, "texCoord": 1}
            },
            "emissiveTexture": {"index": 0, "texCoord": 1, "extensions": {
                "KHR_texture_transform": {"offset": [0.1, 0.2]}}}
        }]
    }));
    let scene = load(&write_json(&dir, "tt.gltf", &doc));
    let m = &scene.materials[0];
    let bc = m.base_color_texture.as_ref().unwrap();
    assert_eq!(
        bc.uv_set, 1,
        "the extension's texCoord overrides the textureInfo's"
    );
    assert_eq!(
        bc.transform,
        UvTransform {
            offset: Vec2::new(0.5, 0.25),
            rotation: 0.3,
            scale: Vec2::new(2.0, 3.0)
        }
    );
    let em = m.emissive_texture.as_ref().unwrap();
    assert_eq!(em.uv_set, 1, "no override: the textureInfo's texCoord");
    assert_eq!(
        em.transform,
        UvTransform {
            offset: Vec2::new(0.1, 0.2),
            rotation: 0.0,
            scale: Vec2::ONE
        }
    );
    let mr = m.metallic_roughness_texture.as_ref().unwrap();
    assert_eq!((mr.uv_set, mr.transform), (1, UvTransform::default()));
}

// ---------------------------------------------------------------------------------------
// Binary glTF.
// ---------------------------------------------------------------------------------------

#[test]
fn glb_with_buffer_view_image_loads() {
    let dir = TempDir::new("glb");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let uv = b.vec2s(&quad_uvs());
    let idx = b.indices_u16(&QUAD_INDICES);
    let img_view = b.view(&png_rgba(2, 2, &TEX0));
    let glb = b.glb(json!({
        "nodes": [{"mesh": 0, "translation": [0.0, 0.0, -2.0]}],
        "meshes": [{"name": "quad", "primitives": [{"attributes": {"POSITION": p,
                    "TEXCOORD_0": uv}, "indices": idx, "material": 0}]}],
        "images": [{"bufferView": img_view, "mimeType": "image/png"}],
        "textures": [{"source": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    }));
    let path = dir.path("binary.glb");
    std::fs::write(&path, glb).unwrap();
    let scene = load(&path);
    assert_eq!(scene.name, "binary");
    assert_eq!(scene.instances.len(), 1);
    let i = &scene.instances[0];
    assert_eq!(i.mesh.positions, quad_positions());
    assert_eq!(i.mesh.uvs, quad_uvs());
    assert_eq!(i.mesh.indices, vec![0, 1, 2, 0, 2, 3]);
    assert!(mat_close(
        i.world,
        Mat4::from_translation(Vec3::new(0.0, 0.0, -2.0)),
        0.0
    ));
    let t = scene.materials[0].base_color_texture.as_ref().unwrap();
    assert_eq!(t.texture.mip_levels()[0].data, TEX0.to_vec());
}

// ---------------------------------------------------------------------------------------
// Errors.
// ---------------------------------------------------------------------------------------

fn load_err(path: &Path) -> String {
    match protok_scene::gltf::load(path) {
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

/// Loads in a way that turns a panic into a test failure with a message.
fn load_no_panic(path: &Path) -> Result<Scene, String> {
    let p = path.to_path_buf();
    match std::panic::catch_unwind(move || protok_scene::gltf::load(&p)) {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(_) => panic!("gltf::load panicked on {}", path.display()),
    }
}

#[test]
fn missing_file_and_invalid_json_are_errors_naming_the_file() {
    let dir = TempDir::new("errors-io");
    let missing = dir.path("does-not-exist.gltf");
    load_err(&missing);
    let bad = dir.path("bad.gltf");
    std::fs::write(&bad, b"{ \"asset\": { \"version\": \"2.0\" }, nodes: [ }").unwrap();
    load_err(&bad);
    let empty = dir.path("empty.glb");
    std::fs::write(&empty, b"").unwrap();
    load_err(&empty);
    // A buffer file that is not there.
    let doc = json!({"asset": {"version": "2.0"},
                     "buffers": [{"byteLength": 12, "uri": "missing.bin"}]});
    load_err(&write_json(&dir, "missing-buffer.gltf", &doc));
}

#[test]
fn out_of_range_indices_are_errors_naming_the_mesh_and_primitive() {
    let dir = TempDir::new("errors-index");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let good = b.indices_u16(&QUAD_INDICES);
    let bad = b.indices_u16(&[0, 1, 2, 0, 2, 7]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 1}],
        "meshes": [
            {"name": "fine", "primitives": [{"attributes": {"POSITION": p}, "indices": good}]},
            {"name": "broken", "primitives": [
                {"attributes": {"POSITION": p}, "indices": good},
                {"attributes": {"POSITION": p}, "indices": bad}
            ]}
        ]
    }));
    let e = load_err(&write_json(&dir, "bad-index.gltf", &doc));
    assert!(e.contains("mesh 1") && e.contains("broken"), "{e}");
    assert!(e.contains("primitive 1"), "{e}");
    assert!(e.contains('7'), "the bad index: {e}");

    // An object reference out of range (accessor 99) is caught too.
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": 99}]}]
    }));
    load_err(&write_json(&dir, "bad-accessor.gltf", &doc));
    let doc = Builder::default().gltf(json!({"nodes": [{"mesh": 3}]}));
    load_err(&write_json(&dir, "bad-mesh.gltf", &doc));
}

#[test]
fn accessor_count_mismatch_is_an_error_naming_the_attribute() {
    let dir = TempDir::new("errors-count");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let n = b.vec3s(&[Vec3::Z, Vec3::Z, Vec3::Z]);
    let uv = b.vec2s(&quad_uvs()[..2]);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "short", "primitives": [{"attributes": {"POSITION": p, "NORMAL": n}}]}]
    }));
    let e = load_err(&write_json(&dir, "count.gltf", &doc));
    assert!(
        e.contains("mesh 0") && e.contains("short") && e.contains("primitive 0"),
        "{e}"
    );
    assert!(
        e.contains("NORMAL") && e.contains('3') && e.contains('4'),
        "{e}"
    );
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": uv}}]}]
    }));
    let e = load_err(&write_json(&dir, "count-uv.gltf", &doc));
    assert!(e.contains("TEXCOORD_0"), "{e}");
}

/// Malformed files are errors, never panics: an accessor with a byte stride smaller than
/// its element (a VEC3 of floats every 4 bytes).
#[test]
fn too_small_byte_stride_is_an_error_not_a_panic() {
    let dir = TempDir::new("errors-stride");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let view = b.accessors[p]["bufferView"].as_u64().unwrap() as usize;
    b.views[view]["byteStride"] = json!(4);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}}]}]
    }));
    let r = load_no_panic(&write_json(&dir, "stride.gltf", &doc));
    assert!(r.is_err(), "a 4-byte stride for 12-byte elements loaded");
}

/// Malformed files are errors, never panics: an accessor of count 0 (the schema's minimum
/// is 1).
#[test]
fn zero_count_accessor_is_an_error_not_a_panic() {
    let dir = TempDir::new("errors-zero");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    b.accessors[p]["count"] = json!(0);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}}]}]
    }));
    let r = load_no_panic(&write_json(&dir, "zero.gltf", &doc));
    assert!(r.is_err(), "an empty POSITION accessor loaded");
}

/// An attribute whose data runs past the end of its buffer view is corrupt, not absent.
#[test]
fn attribute_outside_its_buffer_view_is_an_error() {
    let dir = TempDir::new("errors-bounds");
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let n = b.vec3s(&[Vec3::Z; 4]);
    let view = b.accessors[n]["bufferView"].as_u64().unwrap() as usize;
    b.views[view]["byteLength"] = json!(24);
    let doc = b.gltf(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}}]}]
    }));
    let r = load_no_panic(&write_json(&dir, "bounds.gltf", &doc));
    assert!(
        r.is_err(),
        "a NORMAL accessor of 48 bytes in a 24-byte view loaded"
    );
}

// ---------------------------------------------------------------------------------------
// Rendering a loaded file.
// ---------------------------------------------------------------------------------------

/// A 4x4 texture of distinct sRGB colours.
fn texture_4x4() -> Vec<u8> {
    (0..16u32)
        .flat_map(|i| {
            [
                (i * 16 + 5) as u8,
                (255 - i * 13) as u8,
                ((i * 37) % 256) as u8,
                255,
            ]
        })
        .collect()
}

/// An unlit quad filling an orthographic camera's view, textured with `png` through a
/// nearest, non-mipmapped sampler, and `tt` as its KHR_texture_transform.
fn unlit_quad_gltf(png: &[u8], tt: Option<Value>) -> Value {
    let mut b = Builder::default();
    let p = b.vec3s(&quad_positions());
    let uv = b.vec2s(&quad_uvs());
    let idx = b.indices_u16(&QUAD_INDICES);
    let mut info = json!({"index": 0});
    if let Some(tt) = tt {
        info["extensions"] = json!({"KHR_texture_transform": tt});
    }
    b.gltf(json!({
        "extensionsUsed": ["KHR_materials_unlit", "KHR_texture_transform"],
        "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, 1.0]}],
        "cameras": [{"type": "orthographic",
                     "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": uv},
                                    "indices": idx, "material": 0}]}],
        "images": [{"uri": png_data_uri(png)}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 10497, "wrapT": 10497}],
        "textures": [{"source": 0, "sampler": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": info},
                       "extensions": {"KHR_materials_unlit": {}}}]
    }))
}

fn render_rgba8(scene: &Scene, w: u32, h: u32) -> Vec<u8> {
    let device = Device::new(2).unwrap();
    let cam = scene.default_camera();
    let (img, _) = render(
        &device,
        scene,
        &cam,
        &FrameSettings {
            width: w,
            height: h,
            ssaa: 1,
        },
    )
    .unwrap();
    assert_eq!((img.width(), img.height()), (w, h));
    img.read_rgba8()
}

#[test]
fn unlit_textured_quad_renders_the_texture_bytes_unchanged() {
    let dir = TempDir::new("render-unlit");
    let tex = texture_4x4();
    let doc = unlit_quad_gltf(&png_rgba(4, 4, &tex), None);
    let scene = load(&write_json(&dir, "unlit.gltf", &doc));
    assert_eq!(scene.cameras.len(), 1);
    let px = render_rgba8(&scene, 16, 16);
    for y in 0..16usize {
        for x in 0..16usize {
            let t = ((y / 4) * 4 + x / 4) * 4;
            let o = (y * 16 + x) * 4;
            for c in 0..3 {
                let d = (px[o + c] as i32 - tex[t + c] as i32).abs();
                assert!(
                    d <= 1,
                    "pixel ({x}, {y}) channel {c}: {} vs texel {}",
                    px[o + c],
                    tex[t + c]
                );
            }
            assert_eq!(px[o + 3], 255, "pixel ({x}, {y}) opaque");
        }
    }
}

#[test]
fn texture_transform_offset_shifts_the_rendered_texture() {
    let dir = TempDir::new("render-tt");
    let tex = texture_4x4();
    // Half a texture to the right: the left half of the quad shows texture columns 2 and 3.
    let doc = unlit_quad_gltf(&png_rgba(4, 4, &tex), Some(json!({"offset": [0.5, 0.0]})));
    let scene = load(&write_json(&dir, "tt.gltf", &doc));
    let px = render_rgba8(&scene, 16, 16);
    for y in (2..16usize).step_by(4) {
        for x in (2..16usize).step_by(4) {
            let tx = (x / 4 + 2) % 4;
            let t = ((y / 4) * 4 + tx) * 4;
            let o = (y * 16 + x) * 4;
            for c in 0..3 {
                assert!(
                    (px[o + c] as i32 - tex[t + c] as i32).abs() <= 1,
                    "pixel ({x}, {y}) shows texel ({tx}, {})",
                    y / 4
                );
            }
        }
    }
}
