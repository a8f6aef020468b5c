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
