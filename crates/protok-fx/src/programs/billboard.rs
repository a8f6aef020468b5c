//! The `billboard` vertex program: [`protok_scene::billboard::BillboardVs`] (one quad drawn
//! instanced, each instance turned toward the camera: screen-aligned, world-oriented or
//! axial; flipbook frames; blended sets sorted back to front) as a registry program.
use crate::registry::{VertexContext, VertexStage};
use protok::{VertexIds, VertexOutput, VertexShader};
pub use protok_scene::billboard::{quad_vertices, BillboardVs, QUAD_INDICES};
use protok_scene::render::{StdVaryings, StdVertex};

impl VertexStage for BillboardVs {
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        VertexShader::shade(self, v, ids)
    }
}

/// The program for the draw's billboard set (nothing when the draw has none).
pub fn billboard_vs(c: &VertexContext) -> BillboardVs {
    match c.billboards {
        Some(set) => BillboardVs::new(set, c.world, c.view, c.view_projection, c.time),
        None => BillboardVs::empty(),
    }
}
