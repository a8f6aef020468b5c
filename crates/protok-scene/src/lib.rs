//! # protok-scene: scenes for protok
//!
//! Assets in ([`gltf`] 2.0, [`obj`] + MTL), a scene model ([`scene`]: instances, materials,
//! cameras, lights), the standard forward renderer ([`render`]) and [`builtin`] scenes made
//! from procedural assets, generated deterministically so that nothing needs downloading:
//! - [`mesh`]: [`Mesh`](mesh::Mesh), an indexed triangle mesh (positions, normals, uvs,
//!   tangents, ...) with normal and tangent generation, transforms and merging;
//! - [`procedural`]: planes, cubes, uv and geodesic spheres, tori, cylinders, height-map
//!   terrain and the Utah teapot, all y up, counter-clockwise seen from outside;
//! - [`textures`]: checkers, bricks, value noise, normal maps from height fields and an HDR
//!   sky cube map, as protok [`Texture`](protok::Texture)s.
//!
//! ```
//! use protok_scene::{procedural, textures};
//! let teapot = procedural::teapot(8);
//! assert!(teapot.validate().is_ok());
//! let albedo = textures::checker(64, 8, [230, 230, 230, 255], [40, 40, 40, 255]);
//! assert_eq!(albedo.width(), 64);
//! ```
#![warn(missing_docs)]

pub mod billboard;
pub mod builtin;
pub mod debug;
pub mod error;
pub mod gltf;
pub mod mesh;
pub mod obj;
pub mod procedural;
pub mod render;
pub mod scene;
pub mod textures;

pub use error::Error;

/// Opens a scene by name: a `.gltf`/`.glb` or `.obj` file, or a [`builtin`] scene.
///
/// ```
/// let s = protok_scene::open("teapot").unwrap();
/// assert!(!s.instances.is_empty());
/// assert!(protok_scene::open("no_such_scene").is_err());
/// ```
pub fn open(name: &str) -> Result<scene::Scene, Error> {
    let lower = name.to_ascii_lowercase();
    if lower.ends_with(".gltf") || lower.ends_with(".glb") {
        gltf::load(name)
    } else if lower.ends_with(".obj") {
        obj::load(name)
    } else if std::path::Path::new(name).exists() {
        Err(Error::Load {
            path: name.to_string(),
            message: "unsupported scene file (use .gltf, .glb or .obj)".into(),
        })
    } else {
        builtin::scene(name)
    }
}
