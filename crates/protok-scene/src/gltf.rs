//! glTF 2.0 loading (.gltf and .glb, through the `gltf` crate): the node hierarchy, meshes,
//! metallic-roughness materials with their textures and samplers, cameras, and the
//! KHR_lights_punctual, KHR_texture_transform and KHR_materials_unlit extensions.
//!
//! Stage: set-up. Errors name the file and the object at fault.
use crate::error::{file_len, referenced_file_len, Error};
use crate::mesh::Mesh;
use crate::scene::{
    AlphaMode, Camera, Light, LightKind, Material, Projection, Scene, TextureRef, UvTransform,
};
use gltf::texture::{MagFilter, MinFilter, WrappingMode};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{Allocation, ColorFormat, Filter, Limits, MipFilter, Sampler, Texture, Wrap};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

fn load_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Load {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// Loads a .gltf or .glb file with its buffers and images, under [`Limits::DEFAULT`].
pub fn load(path: impl AsRef<Path>) -> Result<Scene, Error> {
    load_with_limits(path, &Limits::DEFAULT)
}

/// Loads a .gltf or .glb file under `limits`: before anything is read or decoded, the
/// file, every buffer (embedded, external or a data URI) and every decoded image are
/// charged to one [`Allocation`] of `max_allocation` bytes; image sizes are checked against
/// the texture caps from their headers, accessor counts against `max_vertices` and
/// `max_indices`. External files must be regular files (not devices or pipes).
///
/// ```no_run
/// use protok::Limits;
/// let small = Limits { max_allocation: 64 << 20, ..Limits::DEFAULT };
/// let scene = protok_scene::gltf::load_with_limits("upload.glb", &small)?;
/// # Ok::<(), protok_scene::Error>(())
/// ```
pub fn load_with_limits(path: impl AsRef<Path>, limits: &Limits) -> Result<Scene, Error> {
    let path = path.as_ref();
    let mut budget = Allocation::new(limits);
    let (doc, buffers, images) =
        import(path, limits, &mut budget).map_err(|e| load_err(path, e))?;
    let mut textures = TextureCache {
        images: &images,
        cache: HashMap::new(),
    };
    let mut scene = Scene {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        background: Vec4::new(0.05, 0.05, 0.07, 1.0),
        ..Scene::default()
    };
    for (i, m) in doc.materials().enumerate() {
        let mat = material(&m, &mut textures).map_err(|e| {
            load_err(
                path,
                format!("material {i} ({}): {e}", m.name().unwrap_or("")),
            )
        })?;
        scene.materials.push(mat);
    }
    let default_material = scene.materials.len();
    scene.materials.push(Material::default());
    let mut meshes: HashMap<usize, Vec<(Arc<Mesh>, usize)>> = HashMap::new();
    for m in doc.meshes() {
        let mut prims = Vec::new();
        for (pi, p) in m.primitives().enumerate() {
            let what = || {
                format!(
                    "mesh {} ({}) primitive {pi}",
                    m.index(),
                    m.name().unwrap_or("")
                )
            };
            if let Some(mesh) = primitive(&p, &buffers, limits, &mut budget)
                .map_err(|e| load_err(path, format!("{}: {e}", what())))?
            {
                let mat = p.material().index().unwrap_or(default_material);
                prims.push((Arc::new(mesh), mat));
            }
        }
        meshes.insert(m.index(), prims);
    }
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            // No scene: the nodes that are nobody's child are the roots.
            let children: std::collections::HashSet<usize> = doc
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
                .collect();
            doc.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    // Depth first in file order: a stack popped from the end gets its items reversed.
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY, 0))
        .collect();
    // The node hierarchy is a tree by the specification, but a file can make it a DAG that
    // multiplies: node i with children [i+1, i+1] for 40 levels is 2^40 instances in a few
    // hundred bytes. Node visits count against `max_instances` and the vertices of the mesh
    // instances against `max_vertex_invocations`, so loading and rendering stay bounded.
    let (mut visits, mut invocations) = (0u64, 0u64);
    while let Some((node, parent, depth)) = stack.pop() {
        visits += 1;
        Limits::check(
            "scene node instances",
            "max_instances",
            visits,
            limits.max_instances,
        )
        .map_err(|e| load_err(path, format!("node {}: {e}", node.index())))?;
        if depth > 256 {
            return Err(load_err(
                path,
                format!(
                    "node {}: hierarchy deeper than 256 levels (a cycle?)",
                    node.index()
                ),
            ));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        let world = parent * local;
        if let Some(m) = node.mesh() {
            for (mesh, mat) in meshes.get(&m.index()).into_iter().flatten() {
                invocations = invocations.saturating_add(mesh.positions.len() as u64);
                Limits::check(
                    "vertices of the scene's mesh instances",
                    "max_vertex_invocations",
                    invocations,
                    limits.max_vertex_invocations,
                )
                .map_err(|e| load_err(path, format!("node {}: {e}", node.index())))?;
                scene.add(mesh.clone(), *mat, world);
            }
        }
        if let Some(c) = node.camera() {
            scene.cameras.push(Camera {
                world,
                projection: match c.projection() {
                    gltf::camera::Projection::Perspective(p) => Projection::Perspective {
                        yfov: p.yfov(),
                        aspect: p.aspect_ratio(),
                        znear: p.znear(),
                        zfar: p.zfar(),
                    },
                    gltf::camera::Projection::Orthographic(o) => Projection::Orthographic {
                        xmag: o.xmag(),
                        ymag: o.ymag(),
                        znear: o.znear(),
                        zfar: o.zfar(),
                    },
                },
            });
        }
        if let Some(l) = node.light() {
            use gltf::khr_lights_punctual::Kind;
            scene.lights.push(Light {
                kind: match l.kind() {
                    Kind::Directional => LightKind::Directional,
                    Kind::Point => LightKind::Point,
                    Kind::Spot {
                        inner_cone_angle,
                        outer_cone_angle,
                    } => LightKind::Spot {
                        inner: inner_cone_angle,
                        outer: outer_cone_angle,
                    },
                },
                color: Vec3::from(l.color()),
                intensity: l.intensity(),
                range: l.range(),
                position: world.transform_point3(Vec3::ZERO),
                direction: world.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
            });
        }
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    Ok(scene)
}

/// Bytes of one mesh vertex with every attribute, as charged to the allocation budget.
pub(crate) const MESH_VERTEX_BYTES: u64 = 4 * (3 + 3 + 2 + 2 + 4 + 4);
/// Bytes per texel charged for a decoded image: the decoder's pixels (up to 16-bit RGBA),
/// the RGBA8 texture and its mip chain.
pub(crate) const IMAGE_TEXEL_BYTES: u64 = 16;

type Imported = (
    gltf::Document,
    Vec<gltf::buffer::Data>,
    Vec<gltf::image::Data>,
);

/// `gltf::import`, with every size checked against `limits` and charged to `budget` before
/// it is read or decoded (the crate itself trusts the file: it reads external files to
/// their end and decodes images of any size).
fn import(path: &Path, limits: &Limits, budget: &mut Allocation) -> Result<Imported, String> {
    let e = |e: protok::Error| e.to_string();
    let len = file_len(limits, path)?;
    budget.charge("the file", len).map_err(e)?;
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    // The crate's validation indexes the accessors by each primitive's POSITION attribute
    // without a bounds check (found by the `gltf` fuzz target): those indices are checked
    // here, between parsing and validation, and both stay guarded like the other steps.
    let gltf::Gltf { document, blob } = guarded("document", || {
        gltf::Gltf::from_slice_without_validation(&bytes)
    })?;
    check_what_the_crate_assumes(document.as_json())?;
    let document = guarded("document", || {
        gltf::Document::from_json(document.into_json())
    })?;
    drop(bytes);
    let base = path.parent().unwrap_or(Path::new("."));
    for b in document.buffers() {
        let what = format!("buffer {}", b.index());
        if let gltf::buffer::Source::Uri(uri) = b.source() {
            let n = match resolve_uri(base, uri).map_err(|m| format!("{what}: {m}"))? {
                Resolved::Data(payload) => payload.len() as u64 / 4 * 3,
                Resolved::File(p) => {
                    referenced_file_len(limits, &p).map_err(|m| format!("{what}: {m}"))?
                }
            };
            budget.charge(&what, n).map_err(e)?;
        }
    }
    let buffers = guarded("buffer", || {
        gltf::import_buffers(&document, Some(base), blob)
    })?;
    for img in document.images() {
        let what = format!("image {}", img.index());
        let (w, h) =
            image_size(&img, base, &buffers, limits).map_err(|m| format!("{what}: {m}"))?;
        limits.check_texture(&what, w, h, 1).map_err(e)?;
        budget
            .charge(
                &format!("{what} ({w}x{h}, decoded)"),
                w as u64 * h as u64 * IMAGE_TEXEL_BYTES,
            )
            .map_err(e)?;
    }
    let images = guarded("image", || {
        gltf::import_images(&document, Some(base), &buffers)
    })?;
    Ok((document, buffers, images))
}

/// Runs a `gltf` import step; its errors and any panic inside it become messages.
fn guarded<T>(what: &str, f: impl FnOnce() -> gltf::Result<T>) -> Result<T, String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| format!("invalid glTF ({what}): {e}")),
        Err(_) => Err(format!("invalid glTF: malformed {what} data")),
    }
}

/// Where a glTF URI points.
enum Resolved<'a> {
    /// The base64 payload of a `data:` URI.
    Data(&'a str),
    /// A file (relative to the glTF file, or a `file:` URI).
    File(std::path::PathBuf),
}

/// Resolves a URI the way the `gltf` crate reads it, refusing what it would panic on (a
/// percent-encoding that is not UTF-8) or cannot read (other schemes).
fn resolve_uri<'a>(base: &Path, uri: &'a str) -> Result<Resolved<'a>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        return Ok(Resolved::Data(
            rest.split_once(";base64,").map_or(rest, |(_, d)| d),
        ));
    }
    if let Some(rest) = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))
    {
        return Ok(Resolved::File(std::path::PathBuf::from(rest)));
    }
    if uri.contains(':') {
        return Err(format!(
            "URI '{uri}': unsupported scheme (data:, file: and relative paths are read)"
        ));
    }
    let decoded =
        percent_decode(uri).ok_or_else(|| format!("URI '{uri}': invalid percent-encoding"))?;
    Ok(Resolved::File(base.join(decoded)))
}

/// `%XX` escapes decoded; `None` when one is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The width and height in an image file's header.
fn header_size(bytes: &[u8]) -> Result<(u32, u32), String> {
    image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read: {e}"))?
        .into_dimensions()
        .map_err(|e| format!("cannot read the image header: {e}"))
}

/// What the gltf crate assumes of a document but neither its validation nor its parser
/// checks (each found by the `gltf` fuzz target as a panic): every primitive's POSITION
/// attribute names an accessor that exists (validation reads it unchecked), and every image
/// has a source, a URI or a buffer view with a MIME type (`Image::source` unwraps them).
fn check_what_the_crate_assumes(root: &gltf::json::Root) -> Result<(), String> {
    for (i, img) in root.images.iter().enumerate() {
        match (&img.buffer_view, &img.mime_type, &img.uri) {
            (Some(_), Some(_), _) | (None, _, Some(_)) => {}
            (Some(_), None, _) => {
                return Err(format!(
                    "invalid glTF: image {i} lies in a buffer view but has no mimeType"
                ))
            }
            (None, _, None) => {
                return Err(format!(
                    "invalid glTF: image {i} has neither a uri nor a bufferView"
                ))
            }
        }
    }
    let position = gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions);
    let n = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&position) {
                if a.value() >= n {
                    return Err(format!(
                        "invalid glTF: mesh {m} primitive {p}: POSITION names accessor {}, \
                         the file has {n}",
                        a.value()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// An image's width and height from its header (nothing is decoded).
fn image_size(
    img: &gltf::Image,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    limits: &Limits,
) -> Result<(u32, u32), String> {
    match img.source() {
        gltf::image::Source::View { view, .. } => {
            let buf = buffers
                .get(view.buffer().index())
                .ok_or_else(|| format!("buffer {} does not exist", view.buffer().index()))?;
            let bytes = view
                .offset()
                .checked_add(view.length())
                .and_then(|end| buf.0.get(view.offset()..end))
                .ok_or_else(|| {
                    format!(
                        "buffer view {} ({} bytes at {}) lies outside its {}-byte buffer",
                        view.index(),
                        view.length(),
                        view.offset(),
                        buf.0.len()
                    )
                })?;
            header_size(bytes)
        }
        gltf::image::Source::Uri { uri, .. } => match resolve_uri(base, uri)? {
            Resolved::Data(payload) => {
                use base64::Engine;
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| format!("invalid base64 data: {e}"))?;
                header_size(&bytes)
            }
            Resolved::File(p) => {
                referenced_file_len(limits, &p)?;
                image::ImageReader::open(&p)
                    .map_err(|e| format!("{}: cannot read: {e}", p.display()))?
                    .with_guessed_format()
                    .map_err(|e| format!("{}: cannot read: {e}", p.display()))?
                    .into_dimensions()
                    .map_err(|e| format!("{}: cannot read the image header: {e}", p.display()))
            }
        },
    }
}

/// Checks that an accessor's data lies inside its buffer view and buffer, before the `gltf`
/// crate's reader touches it (the reader trusts the file).
fn check_accessor(
    a: &gltf::Accessor,
    what: &str,
    buffers: &[gltf::buffer::Data],
) -> Result<(), String> {
    let count = a.count();
    if count == 0 {
        return Err(format!("{what}: accessor {} has count 0", a.index()));
    }
    let elem = a.size();
    let Some(view) = a.view() else {
        return Err(format!(
            "{what}: accessor {} has no buffer view (sparse-only accessors are not supported)",
            a.index()
        ));
    };
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!(
            "{what}: buffer view {} has byteStride {stride}, smaller than the {elem}-byte element of accessor {}",
            view.index(),
            a.index()
        ));
    }
    let end = a
        .offset()
        .checked_add(
            stride
                .checked_mul(count - 1)
                .ok_or("accessor size overflows")?,
        )
        .and_then(|v| v.checked_add(elem))
        .ok_or_else(|| format!("{what}: accessor {} size overflows", a.index()))?;
    if end > view.length() {
        return Err(format!(
            "{what}: accessor {} needs {end} bytes but buffer view {} has {}",
            a.index(),
            view.index(),
            view.length()
        ));
    }
    let buf_len = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
    if view.offset() + view.length() > buf_len {
        return Err(format!(
            "{what}: buffer view {} ends at byte {} of a {buf_len}-byte buffer",
            view.index(),
            view.offset() + view.length()
        ));
    }
    Ok(())
}

use gltf::accessor::{DataType as D, Dimensions as N};

/// The component types and shapes the glTF 2.0 specification allows for the indices.
const INDEX_FORMATS: &[(D, N)] = &[(D::U8, N::Scalar), (D::U16, N::Scalar), (D::U32, N::Scalar)];

/// An attribute accessor's component type and shape against what the specification allows
/// for its semantic (the crate's readers assume it: `unreachable!` otherwise, found by the
/// `gltf` fuzz target). Semantics protok does not read (joints, weights, custom) are not
/// checked.
fn check_format(sem: &gltf::Semantic, a: &gltf::Accessor, what: &str) -> Result<(), String> {
    use gltf::Semantic as S;
    let allowed: &[(D, N)] = match sem {
        S::Positions | S::Normals => &[(D::F32, N::Vec3)],
        S::Tangents => &[(D::F32, N::Vec4)],
        S::TexCoords(_) => &[(D::F32, N::Vec2), (D::U8, N::Vec2), (D::U16, N::Vec2)],
        S::Colors(_) => &[
            (D::F32, N::Vec3),
            (D::U8, N::Vec3),
            (D::U16, N::Vec3),
            (D::F32, N::Vec4),
            (D::U8, N::Vec4),
            (D::U16, N::Vec4),
        ],
        _ => return Ok(()),
    };
    check_format_of(what, a, allowed)
}

fn check_format_of(what: &str, a: &gltf::Accessor, allowed: &[(D, N)]) -> Result<(), String> {
    let got = (a.data_type(), a.dimensions());
    if allowed.contains(&got) {
        return Ok(());
    }
    Err(format!(
        "{what}: accessor {} holds {:?} {:?}, which the specification does not allow here",
        a.index(),
        got.0,
        got.1
    ))
}

fn primitive(
    p: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    limits: &Limits,
    budget: &mut Allocation,
) -> Result<Option<Mesh>, String> {
    let e = |e: protok::Error| e.to_string();
    let mut vertices = 0;
    for (sem, a) in p.attributes() {
        let what = format!("{sem:?}");
        check_accessor(&a, &what, buffers)?;
        check_format(&sem, &a, &what)?;
        vertices = vertices.max(a.count() as u64);
    }
    limits.check_vertices("mesh", vertices).map_err(e)?;
    let indices = match p.indices() {
        Some(a) => {
            check_accessor(&a, "indices", buffers)?;
            check_format_of("indices", &a, INDEX_FORMATS)?;
            a.count() as u64
        }
        None => vertices,
    };
    limits.check_indices("mesh", indices).map_err(e)?;
    // Every vertex attribute as f32 (position, normal, two u,v sets, tangent, colour) and
    // the indices as u32.
    budget
        .charge(
            "mesh",
            vertices.saturating_mul(MESH_VERTEX_BYTES) + indices.saturating_mul(4),
        )
        .map_err(e)?;
    // The reader is trusted only after the checks above; a panic inside it still becomes an
    // error rather than taking the process down.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_primitive(p, buffers)))
        .unwrap_or_else(|_| Err("malformed accessor data".to_string()))
}

fn read_primitive(
    p: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<Mesh>, String> {
    use gltf::mesh::Mode;
    let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let Some(positions) = reader.read_positions() else {
        return Err("no POSITION attribute".into());
    };
    let positions: Vec<Vec3> = positions.map(Vec3::from).collect();
    let n = positions.len();
    let mut mesh = Mesh {
        positions,
        normals: reader
            .read_normals()
            .map(|r| r.map(Vec3::from).collect())
            .unwrap_or_default(),
        uvs: reader
            .read_tex_coords(0)
            .map(|r| r.into_f32().map(Vec2::from).collect())
            .unwrap_or_default(),
        uvs1: reader
            .read_tex_coords(1)
            .map(|r| r.into_f32().map(Vec2::from).collect())
            .unwrap_or_default(),
        tangents: reader
            .read_tangents()
            .map(|r| r.map(Vec4::from).collect())
            .unwrap_or_default(),
        colors: reader
            .read_colors(0)
            .map(|r| r.into_rgba_f32().map(Vec4::from).collect())
            .unwrap_or_default(),
        indices: Vec::new(),
    };
    let raw: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = raw.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is out of range for {n} vertices"));
    }
    mesh.indices = match p.mode() {
        Mode::Triangles => raw[..raw.len() / 3 * 3].to_vec(),
        Mode::TriangleStrip => (2..raw.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [raw[i - 2], raw[i - 1], raw[i]]
                } else {
                    [raw[i - 2], raw[i], raw[i - 1]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..raw.len())
            .flat_map(|i| [raw[0], raw[i - 1], raw[i]])
            .collect(),
        // Points and lines are not part of the material model's surfaces.
        _ => return Ok(None),
    };
    for (what, len) in [
        ("NORMAL", mesh.normals.len()),
        ("TEXCOORD_0", mesh.uvs.len()),
        ("TEXCOORD_1", mesh.uvs1.len()),
        ("TANGENT", mesh.tangents.len()),
        ("COLOR_0", mesh.colors.len()),
    ] {
        if len != 0 && len != n {
            return Err(format!("{what} has {len} entries for {n} positions"));
        }
    }
    if mesh.normals.is_empty() {
        // glTF: without normals, flat normals MUST be used.
        mesh = flat_shaded(&mesh);
    }
    if mesh.tangents.is_empty() && !mesh.uvs.is_empty() {
        mesh.compute_tangents();
    }
    mesh.validate()?;
    Ok(Some(mesh))
}

/// Flat normals (glTF: a primitive without normals MUST be flat shaded): every corner gets
/// its triangle's face normal. A vertex is split only where the faces that share it have
/// different normals, so a flat surface keeps its vertices and indices as written.
fn flat_shaded(m: &Mesh) -> Mesh {
    let mut out = m.clone();
    out.normals = vec![Vec3::ZERO; m.positions.len()];
    let mut assigned = vec![false; m.positions.len()];
    let mut indices = Vec::with_capacity(m.indices.len());
    for tri in m.indices.chunks_exact(3) {
        let p: [Vec3; 3] = std::array::from_fn(|k| m.positions[tri[k] as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for &i in tri {
            let i = i as usize;
            if !assigned[i] {
                assigned[i] = true;
                out.normals[i] = n;
                indices.push(i as u32);
            } else if out.normals[i].dot(n) > 0.999_999 {
                indices.push(i as u32);
            } else {
                // A corner of a face with another normal: its own copy of the vertex.
                let j = out.positions.len();
                out.positions.push(m.positions[i]);
                out.normals.push(n);
                if let Some(uv) = m.uvs.get(i) {
                    out.uvs.push(*uv);
                }
                if let Some(uv) = m.uvs1.get(i) {
                    out.uvs1.push(*uv);
                }
                if let Some(t) = m.tangents.get(i) {
                    out.tangents.push(*t);
                }
                if let Some(c) = m.colors.get(i) {
                    out.colors.push(*c);
                }
                assigned.push(true);
                indices.push(j as u32);
            }
        }
    }
    out.indices = indices;
    out
}

struct TextureCache<'a> {
    images: &'a [gltf::image::Data],
    cache: HashMap<(usize, bool, bool), Arc<Texture>>,
}

impl TextureCache<'_> {
    fn get(&mut self, image: usize, srgb: bool, mips: bool) -> Result<Arc<Texture>, String> {
        if let Some(t) = self.cache.get(&(image, srgb, mips)) {
            return Ok(t.clone());
        }
        let data = self
            .images
            .get(image)
            .ok_or_else(|| format!("image {image} does not exist"))?;
        use gltf::image::Format as F;
        let (w, h) = (data.width, data.height);
        let px = &data.pixels;
        let rgba: Vec<u8> = match data.format {
            F::R8G8B8A8 => px.clone(),
            F::R8G8B8 => px
                .chunks_exact(3)
                .flat_map(|c| [c[0], c[1], c[2], 255])
                .collect(),
            // One and two channels are grey and grey + alpha (PNG's luma types).
            F::R8G8 => px
                .chunks_exact(2)
                .flat_map(|c| [c[0], c[0], c[0], c[1]])
                .collect(),
            F::R8 => px.iter().flat_map(|&c| [c, c, c, 255]).collect(),
            // 16-bit channels, little-endian: keep the high byte.
            F::R16 => px
                .chunks_exact(2)
                .flat_map(|c| [c[1], c[1], c[1], 255])
                .collect(),
            F::R16G16 => px
                .chunks_exact(4)
                .flat_map(|c| [c[1], c[1], c[1], c[3]])
                .collect(),
            F::R16G16B16A16 => px.chunks_exact(2).map(|c| c[1]).collect(),
            F::R16G16B16 => px
                .chunks_exact(6)
                .flat_map(|c| [c[1], c[3], c[5], 255])
                .collect(),
            other => return Err(format!("image {image}: unsupported pixel format {other:?}")),
        };
        let format = if srgb {
            ColorFormat::Rgba8Srgb
        } else {
            ColorFormat::Rgba8Unorm
        };
        let mut t = Texture::new(w, h, format, rgba).map_err(|e| format!("image {image}: {e}"))?;
        if mips {
            t.generate_mipmaps();
        }
        let t = Arc::new(t);
        self.cache.insert((image, srgb, mips), t.clone());
        Ok(t)
    }
}

fn sampler_of(s: &gltf::texture::Sampler) -> Sampler {
    let wrap = |w: WrappingMode| match w {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    };
    let (min, mip) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, MipFilter::None),
        Some(MinFilter::Linear) => (Filter::Linear, MipFilter::None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, MipFilter::Nearest),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, MipFilter::Nearest),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, MipFilter::Linear),
        // Unspecified: the viewer's choice; trilinear.
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, MipFilter::Linear),
    };
    Sampler {
        min_filter: min,
        mag_filter: match s.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Linear,
        },
        mip_filter: mip,
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
        ..Sampler::TRILINEAR
    }
}

fn texture_ref(
    tex: gltf::texture::Texture,
    tex_coord: u32,
    transform: Option<gltf::texture::TextureTransform>,
    srgb: bool,
    cache: &mut TextureCache,
) -> Result<TextureRef, String> {
    let sampler = sampler_of(&tex.sampler());
    let texture = cache.get(
        tex.source().index(),
        srgb,
        sampler.mip_filter != MipFilter::None,
    )?;
    let (uv_set, transform) = match transform {
        Some(t) => (
            t.tex_coord().unwrap_or(tex_coord),
            UvTransform {
                offset: Vec2::from(t.offset()),
                rotation: t.rotation(),
                scale: Vec2::from(t.scale()),
            },
        ),
        None => (tex_coord, UvTransform::default()),
    };
    Ok(TextureRef {
        texture,
        sampler,
        uv_set,
        transform,
    })
}

fn material(m: &gltf::Material, cache: &mut TextureCache) -> Result<Material, String> {
    let pbr = m.pbr_metallic_roughness();
    let info = |i: gltf::texture::Info, srgb: bool, cache: &mut TextureCache| {
        texture_ref(
            i.texture(),
            i.tex_coord(),
            i.texture_transform(),
            srgb,
            cache,
        )
    };
    Ok(Material {
        name: m.name().unwrap_or("material").to_string(),
        base_color: Vec4::from(pbr.base_color_factor()),
        base_color_texture: pbr
            .base_color_texture()
            .map(|i| info(i, true, cache))
            .transpose()?,
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        metallic_roughness_texture: pbr
            .metallic_roughness_texture()
            .map(|i| info(i, false, cache))
            .transpose()?,
        normal_texture: m
            .normal_texture()
            .map(|n| {
                texture_ref(n.texture(), n.tex_coord(), None, false, cache).map(|t| (t, n.scale()))
            })
            .transpose()?,
        occlusion_texture: m
            .occlusion_texture()
            .map(|o| {
                texture_ref(o.texture(), o.tex_coord(), None, false, cache)
                    .map(|t| (t, o.strength()))
            })
            .transpose()?,
        emissive: Vec3::from(m.emissive_factor()),
        emissive_texture: m
            .emissive_texture()
            .map(|i| info(i, true, cache))
            .transpose()?,
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        double_sided: m.double_sided(),
        unlit: m.unlit(),
    })
}
