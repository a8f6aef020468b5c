//! Wavefront OBJ + MTL loading (through the `tobj` crate).
//!
//! Stage: set-up. Faces are triangulated; MTL diffuse colour and map become the base colour,
//! `Ns` (specular exponent) becomes roughness, `d` below 1 makes the material blended.
use crate::error::{file_len, referenced_file_len, Error};
use crate::gltf::{IMAGE_TEXEL_BYTES, MESH_VERTEX_BYTES};
use crate::mesh::Mesh;
use crate::scene::{AlphaMode, Material, Scene, TextureRef, UvTransform};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{Allocation, ColorSpace, Limits, Sampler, Texture};
use std::cell::RefCell;
use std::path::Path;
use std::sync::Arc;

/// Loads an OBJ file and the MTL files it references, under [`Limits::DEFAULT`].
pub fn load(path: impl AsRef<Path>) -> Result<Scene, Error> {
    load_with_limits(path, &Limits::DEFAULT)
}

/// Loads an OBJ file under `limits`: the OBJ, its MTL files and its textures are charged
/// to one [`Allocation`] of `max_allocation` bytes before they are read (they must be
/// regular files), textures are checked against the texture caps from their headers, and
/// every object's vertex and index counts against `max_vertices` and `max_indices`.
pub fn load_with_limits(path: impl AsRef<Path>, limits: &Limits) -> Result<Scene, Error> {
    let path = path.as_ref();
    let err = |m: String| Error::Load {
        path: path.display().to_string(),
        message: m,
    };
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let budget = RefCell::new(Allocation::new(limits));
    let charge = |what: &str, n: u64| {
        budget
            .borrow_mut()
            .charge(what, n)
            .map_err(|e| e.to_string())
    };
    charge("the file", file_len(limits, path).map_err(err)?).map_err(err)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let file = std::fs::File::open(path).map_err(|e| err(format!("cannot read: {e}")))?;
    let mtl_error = RefCell::new(None);
    let (models, materials) =
        tobj::load_obj_buf(&mut std::io::BufReader::new(file), &opts, |name| {
            let full = dir.join(name);
            let checked = referenced_file_len(limits, &full)
                .and_then(|n| charge(&format!("MTL file {}", name.display()), n));
            match checked {
                Ok(()) => tobj::load_mtl(&full),
                Err(m) => {
                    *mtl_error.borrow_mut() = Some(m);
                    Err(tobj::LoadError::OpenFileFailed)
                }
            }
        })
        .map_err(|e| err(format!("invalid OBJ: {e}")))?;
    let materials = materials.map_err(|e| {
        err(match mtl_error.take() {
            Some(m) => format!("cannot load its MTL: {m}"),
            None => format!("cannot load its MTL: {e}"),
        })
    })?;
    let mut scene = Scene {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        background: Vec4::new(0.05, 0.05, 0.07, 1.0),
        ..Scene::default()
    };
    for m in &materials {
        let d = m.diffuse.unwrap_or([0.8, 0.8, 0.8]);
        let alpha = m.dissolve.unwrap_or(1.0);
        let base_color_texture = match &m.diffuse_texture {
            Some(name) => {
                let mut t = Texture::load_with_limits(dir.join(name), ColorSpace::Srgb, limits)
                    .map_err(|e| err(format!("material '{}': {e}", m.name)))?;
                charge(
                    &format!("material '{}': texture {name}", m.name),
                    t.width() as u64 * t.height() as u64 * IMAGE_TEXEL_BYTES,
                )
                .map_err(err)?;
                t.generate_mipmaps();
                Some(TextureRef {
                    texture: Arc::new(t),
                    sampler: Sampler::TRILINEAR,
                    uv_set: 0,
                    transform: UvTransform::default(),
                })
            }
            None => None,
        };
        let shininess = m.shininess.unwrap_or(32.0).max(1.0);
        scene.materials.push(Material {
            name: m.name.clone(),
            base_color: Vec4::new(d[0], d[1], d[2], alpha),
            base_color_texture,
            // Inverse of the renderer's shininess = 2 / roughness^4 - 2.
            roughness: (2.0 / (shininess + 2.0)).powf(0.25),
            alpha_mode: if alpha < 1.0 {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            },
            ..Material::default()
        });
    }
    let default_material = scene.materials.len();
    scene.materials.push(Material::default());
    for model in models {
        let m = &model.mesh;
        let n = m.positions.len() / 3;
        let what = format!("object '{}'", model.name);
        limits
            .check_vertices(&what, n as u64)
            .and_then(|()| limits.check_indices(&what, m.indices.len() as u64))
            .map_err(|e| err(e.to_string()))?;
        charge(
            &what,
            n as u64 * MESH_VERTEX_BYTES + m.indices.len() as u64 * 4,
        )
        .map_err(err)?;
        let mut mesh = Mesh {
            positions: m
                .positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2]))
                .collect(),
            normals: m
                .normals
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2]))
                .collect(),
            // OBJ's v grows upward; protok's texture row 0 is v = 0 at the top of the image.
            uvs: m
                .texcoords
                .chunks_exact(2)
                .map(|p| Vec2::new(p[0], 1.0 - p[1]))
                .collect(),
            uvs1: Vec::new(),
            tangents: Vec::new(),
            colors: m
                .vertex_color
                .chunks_exact(3)
                .map(|p| Vec4::new(p[0], p[1], p[2], 1.0))
                .collect(),
            indices: m.indices.clone(),
        };
        if let Some(bad) = mesh.indices.iter().find(|&&i| i as usize >= n) {
            return Err(err(format!(
                "object '{}': index {bad} out of range for {n} vertices",
                model.name
            )));
        }
        if mesh.normals.len() != n {
            mesh.normals.clear();
            mesh.compute_normals();
        }
        if mesh.uvs.len() != n {
            mesh.uvs.clear();
        } else {
            mesh.compute_tangents();
        }
        if mesh.colors.len() != n {
            mesh.colors.clear();
        }
        mesh.validate()
            .map_err(|e| err(format!("object '{}': {e}", model.name)))?;
        let mat = m
            .material_id
            .filter(|&i| i < default_material)
            .unwrap_or(default_material);
        scene.add(Arc::new(mesh), mat, Mat4::IDENTITY);
    }
    Ok(scene)
}
