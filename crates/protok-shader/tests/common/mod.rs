//! What the program tests share: a vertex of clip position (location 0) and one attribute
//! (location 1), and the Rust vertex program that passes both on.
use protok::glam::Vec4;
use protok::*;

/// A vertex: clip position (location 0) and one attribute (location 1).
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct Vert {
    pub pos: Vec4,
    pub attr: Vec4,
}

/// Passes the position and the attribute on.
pub struct PassVs;
impl VertexShader for PassVs {
    type Vertex = Vert;
    type Varyings = Vec4;
    fn shade(&self, v: &Vert, _: VertexIds) -> VertexOutput<Vec4> {
        VertexOutput::new(v.pos, v.attr)
    }
}
