//! Resources: formats, render targets, depth-stencil buffers, textures and samplers.
//!
//! Stage: set-up. Everything a draw reads or writes is allocated here, with sizes checked.
//! Vertex buffers are plain slices of any `Copy` struct (`&[V]`), index buffers are
//! [`Indices`](crate::Indices), and uniforms are the fields of the shader program values.
pub mod format;
pub(crate) mod lanes;
pub mod load;
pub mod sampler;
pub mod target;
pub mod texture;
