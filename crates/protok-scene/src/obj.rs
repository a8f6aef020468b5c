//! Wavefront OBJ + MTL loading (through the `tobj` crate).
//!
//! Stage: set-up. Faces are triangulated; MTL diffuse colour and map become the base colour,
//! `Ns` (specular exponent) becomes roughness, `d` below 1 makes the material blended.
use crate::error::Error;
use crate::mesh::Mesh;
use crate::scene::{AlphaMode, Material, Scene, TextureRef, UvTransform};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{ColorSpace, Sampler, Texture};
use std::path::Path;
use std::sync::Arc;

/// Loads an OBJ file and the MTL files it references.
pub fn load(path: impl AsRef<Path>) -> Result<Scene, Error> {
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
    let (models, materials) =
        tobj::load_obj(path, &opts).map_err(|e| err(format!("invalid OBJ: {e}")))?;
    let materials = materials.map_err(|e| err(format!("cannot load its MTL: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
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
                let mut t = Texture::load(dir.join(name), ColorSpace::Srgb)
                    .map_err(|e| err(format!("material '{}': {e}", m.name)))?;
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
