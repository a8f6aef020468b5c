//! # protok: the programmable real-time graphics pipeline, in software
//!
//! protok is a GPU you can read: every stage of the real-time pipeline, written in plain Rust,
//! running on the CPU's cores, bit-identical for any thread count.
//!
//! The execution model is that of a GPU:
//! - **set-up**: create programs (Rust values implementing [`VertexShader`] and
//!   [`FragmentShader`]; their fields are the constants, or uniforms), allocate resources
//!   (vertex buffers are slices of any `Copy` struct, [`Indices`], [`ColorTarget`],
//!   [`DepthStencilTarget`]);
//! - **render loop**: draw calls ([`Device::draw`]). One draw call is one pass of geometry
//!   through the pipeline:
//!
//! ```text
//! input assembly -> vertex -> [geometry] -> [stream output] -> clip -> setup + binning
//!   input.rs      vertex.rs  geometry.rs     stream.rs         clip.rs    setup.rs
//!   -> raster (2x2 quads) -> fragment -> merge
//!      raster.rs             shader.rs   merge.rs
//! ```
//!
//! The optional stages run through [`Device::draw_geometry`] (a [`GeometryShader`]),
//! [`Device::draw_stream`] / [`Device::stream_out`] (stream output into [`StreamBuffer`]s).
//!
//! ## Hello, triangle
//! ```
//! use protok::*;
//! use protok::glam::{Vec2, Vec4};
//!
//! #[derive(Clone, Copy, Default, Varyings)]
//! struct Colour { rgb: Vec4 }
//!
//! struct Pass;
//! impl VertexShader for Pass {
//!     type Vertex = (Vec2, Vec4);
//!     type Varyings = Colour;
//!     fn shade(&self, v: &(Vec2, Vec4), _: VertexIds) -> VertexOutput<Colour> {
//!         VertexOutput::new(v.0.extend(0.0).extend(1.0), Colour { rgb: v.1 })
//!     }
//! }
//! struct Flat;
//! impl FragmentShader for Flat {
//!     type Varyings = Colour;
//!     type Output = Vec4;
//!     fn shade(&self, f: &Fragment<Colour>) -> Option<Vec4> { Some(f.varyings().rgb) }
//! }
//!
//! let device = Device::new(0)?;
//! let mut image = ColorTarget::new(64, 64, ColorFormat::Rgba8Unorm)?;
//! image.clear(Vec4::new(0.0, 0.0, 0.0, 1.0));
//! let tri = [
//!     (Vec2::new(-0.8, -0.8), Vec4::new(1.0, 0.0, 0.0, 1.0)),
//!     (Vec2::new(0.8, -0.8), Vec4::new(0.0, 1.0, 0.0, 1.0)),
//!     (Vec2::new(0.0, 0.8), Vec4::new(0.0, 0.0, 1.0, 1.0)),
//! ];
//! let stats = device.draw(
//!     &mut RenderTargets::new().color(&mut image),
//!     &Pipeline::default(),
//!     &Pass,
//!     &Flat,
//!     &Draw::new(&tri),
//! )?;
//! assert!(stats.raster.fragments_written > 1000);
//! assert_ne!(image.pixel(32, 40), Vec4::new(0.0, 0.0, 0.0, 1.0));
//! # Ok::<(), protok::Error>(())
//! ```
//!
//! ## Conventions
//! - Clip space: `x, y` in `[-w, w]`, `y` up; `z` in `[0, w]` ([`ClipDepth::ZeroToOne`], as
//!   Vulkan and glam's `perspective_rh`) or `[-w, w]` ([`ClipDepth::NegativeOneToOne`]).
//! - Window space: pixel centres at `+0.5`, row 0 at the top of the image; front faces are
//!   counter-clockwise on screen by default.
//! - Rasterization: 8 sub-pixel bits, top-left fill rule, perspective-correct interpolation.
#![warn(missing_docs)]

pub mod clip;
pub mod device;
pub mod error;
pub mod geometry;
pub mod input;
pub mod limits;
pub mod merge;
pub mod pipeline;
pub mod raster;
pub mod resources;
pub mod reuse;
pub mod setup;
pub mod shader;
pub mod stream;
pub mod varyings;
mod vertex;

/// `[f(a[0]), f(a[1]), f(a[2]), f(a[3])]`, written out. The per-pixel paths use it instead
/// of `array::map`, which the compiler left there as an out-of-line closure call per element
/// (perf of phong_tex: `try_map` of the texel footprint fetch, ~5% of the frame).
#[inline(always)]
pub(crate) fn map4<T: Copy, U>(a: [T; 4], mut f: impl FnMut(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

/// The `(instance, index)` pairs of the instance-major positions `start, start + 1, ...`
/// with `per` items an instance: one division for the first, then counted on (the front
/// end's primitives and the vertex stage's vertices; `per` 0 yields `(0, 0)` pairs).
#[inline(always)]
pub(crate) fn instance_major(start: usize, per: usize) -> impl Iterator<Item = (usize, usize)> {
    let first = start.checked_div(per).map_or((0, 0), |i| (i, start % per));
    std::iter::successors(Some(first), move |&(i, k)| {
        Some(if k + 1 == per { (i + 1, 0) } else { (i, k + 1) })
    })
}

pub use glam;
pub use protok_derive::Varyings;

pub use device::{Device, DrawStats, RenderTargets};
pub use error::{Error, Result};
pub use geometry::{GeometryEmitter, GeometryInput, GeometryOutput, GeometryShader};
pub use input::{line_adjacency, triangle_adjacency, Draw, Indices};
pub use limits::{Allocation, Limits};
pub use merge::blend;
pub use pipeline::*;
pub use raster::RasterStats;
pub use resources::format::{ColorFormat, DepthFormat};
pub use resources::load::ColorSpace;
pub use resources::sampler::{
    cube_direction, cube_face, cube_face_uv, Filter, LodLog2, LodRule, MipFilter, Sampler, Wrap,
};
pub use resources::target::{ColorTarget, DepthStencilTarget, TILE_SIZE};
pub use resources::texture::{MipLevel, TexelSource, Texture, TextureKind};
pub use shader::{
    DepthOnly, Fragment, FragmentOutput, FragmentShader, Quad, QuadSource, VertexIds, VertexOutput,
    VertexShader, WithDepth,
};
pub use stream::{StreamBuffer, StreamOutput, StreamStats, MAX_STREAM_RECORDS};
pub use varyings::{Interpolation, Lanes, QuadLanes, Varyings, Weights};
