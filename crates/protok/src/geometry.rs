//! The geometry stage: one primitive in, zero or more primitives out.
//!
//! Stage: optional, between the vertex stage and stream output / clipping. A
//! [`GeometryShader`] runs once per assembled primitive (and per invocation, for geometry
//! instancing). It sees the primitive's shaded vertices, plus the adjacent vertices when the
//! draw's topology has adjacency, and emits vertices into output strips: points, line strips
//! or triangle strips, each strip ended by [`GeometryEmitter::end_primitive`]. It may delete
//! primitives (emit nothing), add them (emit several strips) and change them (move, recolour,
//! retype: a point in, a quad out). Output order is deterministic: input primitive order, then
//! invocation, then emission order, whatever the thread count.
//!
//! ```
//! use protok::*;
//! use protok::glam::Vec4;
//!
//! /// Deletes every other triangle.
//! struct EveryOther;
//! impl GeometryShader for EveryOther {
//!     type In = ();
//!     type Out = ();
//!     const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
//!     const MAX_VERTICES: usize = 3;
//!     fn shade(&self, prim: &GeometryInput<()>, out: &mut GeometryEmitter<()>) {
//!         if prim.primitive_id % 2 == 0 {
//!             for i in 0..3 {
//!                 out.emit(*prim.vertex(i));
//!             }
//!         }
//!     }
//! }
//! # let _ = EveryOther;
//! ```
use crate::input::{emit_primitives, main_vertices};
use crate::pipeline::{PrimitiveKind, Topology};
use crate::shader::VertexOutput;
use crate::varyings::Varyings;

/// The primitive type a geometry program writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeometryOutput {
    /// Every emitted vertex is a point.
    Points,
    /// Each strip is a line strip (a vertex after the first ends a line).
    LineStrip,
    /// Each strip is a triangle strip (a vertex after the second ends a triangle; odd
    /// triangles are reordered to keep the strip's winding, as the input assembler does).
    TriangleStrip,
}

impl GeometryOutput {
    /// The primitives the rasterizer (and stream output) receive.
    pub fn primitive(self) -> PrimitiveKind {
        match self {
            GeometryOutput::Points => PrimitiveKind::Point,
            GeometryOutput::LineStrip => PrimitiveKind::Line,
            GeometryOutput::TriangleStrip => PrimitiveKind::Triangle,
        }
    }
    fn strip_topology(self) -> Topology {
        match self {
            GeometryOutput::Points => Topology::PointList,
            GeometryOutput::LineStrip => Topology::LineStrip,
            GeometryOutput::TriangleStrip => Topology::TriangleStrip,
        }
    }
}

/// The geometry processor: runs once per input primitive and invocation.
///
/// `MAX_VERTICES` is the declared maximum of vertices one invocation emits (as
/// `max_vertices` in GLSL); emissions past it are dropped and counted in
/// [`DrawStats::geometry_vertices_dropped`](crate::DrawStats::geometry_vertices_dropped).
/// `INVOCATIONS` runs the program several times per primitive (geometry instancing), each
/// invocation seeing its number in [`GeometryInput::invocation`].
pub trait GeometryShader: Sync {
    /// The vertex stage's varyings (the input vertices).
    type In: Varyings;
    /// What the emitted vertices carry to the fragment stage (and to stream output).
    type Out: Varyings;
    /// The output primitive type.
    const OUTPUT: GeometryOutput;
    /// The most vertices one invocation may emit.
    const MAX_VERTICES: usize;
    /// Invocations per input primitive (geometry instancing), at least 1.
    const INVOCATIONS: u32 = 1;
    /// Processes one primitive.
    fn shade(&self, prim: &GeometryInput<Self::In>, out: &mut GeometryEmitter<Self::Out>);

    /// The output primitive type the pipeline uses: [`OUTPUT`](Self::OUTPUT) unless a
    /// program whose layout is chosen at run time (an effect file's) overrides it.
    fn output(&self) -> GeometryOutput {
        Self::OUTPUT
    }
    /// The maximum the pipeline enforces: [`MAX_VERTICES`](Self::MAX_VERTICES) unless
    /// overridden.
    fn max_vertices(&self) -> usize {
        Self::MAX_VERTICES
    }
    /// The invocations the pipeline runs: [`INVOCATIONS`](Self::INVOCATIONS) unless
    /// overridden.
    fn invocations(&self) -> u32 {
        Self::INVOCATIONS
    }
}

/// One input primitive of the geometry stage.
///
/// Vertices are kept in the topology's order: for triangles with adjacency that is
/// `v0, a01, v1, a12, v2, a20` (the main vertices at 0, 2, 4), for lines with adjacency
/// `a0, v0, v1, a1`. [`vertex`](Self::vertex) and [`adjacent`](Self::adjacent) hide the order.
#[derive(Clone, Copy, Debug)]
pub struct GeometryInput<'a, V> {
    vertices: &'a [VertexOutput<V>],
    topology: Topology,
    /// Index of the primitive in its draw (`gl_PrimitiveIDIn`), counted per instance.
    pub primitive_id: u32,
    /// Which invocation of the primitive this is (`gl_InvocationID`), `0..INVOCATIONS`.
    pub invocation: u32,
    /// The draw instance the primitive belongs to (`gl_InstanceIndex` of its vertices).
    pub instance: u32,
}

impl<'a, V> GeometryInput<'a, V> {
    /// An input primitive of `topology` (used by the pipeline; public for testing programs).
    pub fn new(
        vertices: &'a [VertexOutput<V>],
        topology: Topology,
        primitive_id: u32,
        invocation: u32,
        instance: u32,
    ) -> Self {
        GeometryInput {
            vertices,
            topology,
            primitive_id,
            invocation,
            instance,
        }
    }
    /// The kind of primitive (point, line, triangle).
    pub fn kind(&self) -> PrimitiveKind {
        self.topology.primitive()
    }
    /// Number of main vertices: 1, 2 or 3.
    pub fn len(&self) -> usize {
        main_vertices(self.topology).len()
    }
    /// Never true: a primitive has at least one vertex.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Main vertex `i` (`i < len()`).
    pub fn vertex(&self, i: usize) -> &'a VertexOutput<V> {
        &self.vertices[main_vertices(self.topology)[i]]
    }
    /// Whether the draw's topology carries adjacent vertices.
    pub fn has_adjacency(&self) -> bool {
        self.vertices.len() > self.len()
    }
    /// The adjacent vertex of edge `i`: for a triangle, the vertex of the neighbour across
    /// edge `v_i`–`v_{i+1}`; for a line, the vertex before `v0` (`i = 0`) or after `v1`
    /// (`i = 1`). `None` without adjacency.
    pub fn adjacent(&self, i: usize) -> Option<&'a VertexOutput<V>> {
        if !self.has_adjacency() {
            return None;
        }
        match self.kind() {
            PrimitiveKind::Triangle => self.vertices.get(2 * i + 1),
            PrimitiveKind::Line => self.vertices.get(if i == 0 { 0 } else { 3 }),
            PrimitiveKind::Point => None,
        }
    }
    /// Every vertex in topology order (main and adjacent).
    pub fn all(&self) -> &'a [VertexOutput<V>] {
        self.vertices
    }
}

/// Where a geometry program writes its vertices.
pub struct GeometryEmitter<'a, V> {
    vertices: &'a mut Vec<VertexOutput<V>>,
    strips: &'a mut Vec<u32>,
    left: usize,
    dropped: u64,
}

impl<'a, V: Copy> GeometryEmitter<'a, V> {
    /// An emitter that appends to `vertices`, with strip ends (exclusive vertex counts) in
    /// `strips`, accepting `max` vertices.
    pub fn new(
        vertices: &'a mut Vec<VertexOutput<V>>,
        strips: &'a mut Vec<u32>,
        max: usize,
    ) -> Self {
        GeometryEmitter {
            vertices,
            strips,
            left: max,
            dropped: 0,
        }
    }
    /// Emits a vertex into the current strip (`EmitVertex`). Returns `false`, and drops the
    /// vertex, past the program's `MAX_VERTICES`.
    #[inline]
    pub fn emit(&mut self, v: VertexOutput<V>) -> bool {
        if self.left == 0 {
            self.dropped += 1;
            return false;
        }
        self.left -= 1;
        self.vertices.push(v);
        true
    }
    /// Ends the current strip; the next vertex starts a new one (`EndPrimitive`). Ending an
    /// empty strip does nothing.
    #[inline]
    pub fn end_primitive(&mut self) {
        let n = self.vertices.len() as u32;
        if self.strips.last().copied().unwrap_or(0) != n {
            self.strips.push(n);
        }
    }
    /// Vertices this invocation may still emit.
    pub fn remaining(&self) -> usize {
        self.left
    }
    /// Vertices dropped for exceeding the maximum.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// Decomposes emitted strips into a list of primitives: appends the vertex indices (into the
/// emitted vertices, `stride` = 1, 2 or 3 per primitive) to `out`. Strips too short for one
/// primitive emit nothing.
pub fn strips_to_list(output: GeometryOutput, strip_ends: &[u32], out: &mut Vec<u32>) {
    let mut start = 0u32;
    let mut seg: Vec<u32> = Vec::new();
    for &end in strip_ends {
        seg.clear();
        seg.extend(start..end);
        emit_primitives(output.strip_topology(), &seg, out);
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn strips_decompose_like_the_input_assembler() {
        let mut ids = Vec::new();
        strips_to_list(GeometryOutput::TriangleStrip, &[4, 7, 9], &mut ids);
        // Strip 0..4: (0,1,2), odd (1,3,2); strip 4..7: (4,5,6); strip 7..9: too short.
        assert_eq!(ids, vec![0, 1, 2, 1, 3, 2, 4, 5, 6]);
        ids.clear();
        strips_to_list(GeometryOutput::LineStrip, &[3, 4], &mut ids);
        assert_eq!(ids, vec![0, 1, 1, 2]);
        ids.clear();
        strips_to_list(GeometryOutput::Points, &[2, 3], &mut ids);
        assert_eq!(ids, vec![0, 1, 2]);
    }

    #[test]
    fn emitter_enforces_the_maximum_and_ignores_empty_strips() {
        let (mut v, mut s) = (Vec::new(), Vec::new());
        let mut e = GeometryEmitter::new(&mut v, &mut s, 2);
        e.end_primitive();
        let o = VertexOutput::new(Vec4::ONE, ());
        assert!(e.emit(o) && e.emit(o));
        assert!(!e.emit(o));
        e.end_primitive();
        e.end_primitive();
        assert_eq!(e.dropped(), 1);
        assert_eq!((v.len(), s), (2, vec![2]));
    }

    #[test]
    fn adjacency_accessors_follow_the_topology_order() {
        let vs: Vec<VertexOutput<f32>> = (0..6)
            .map(|i| VertexOutput::new(Vec4::splat(i as f32), i as f32))
            .collect();
        let t = GeometryInput::new(&vs, Topology::TriangleListWithAdjacency, 0, 0, 0);
        assert_eq!(t.len(), 3);
        assert_eq!(
            [
                t.vertex(0).varyings,
                t.vertex(1).varyings,
                t.vertex(2).varyings
            ],
            [0.0, 2.0, 4.0]
        );
        assert_eq!(t.adjacent(1).unwrap().varyings, 3.0);
        let l = GeometryInput::new(&vs[..4], Topology::LineListWithAdjacency, 0, 0, 0);
        assert_eq!((l.vertex(0).varyings, l.vertex(1).varyings), (1.0, 2.0));
        assert_eq!(
            (
                l.adjacent(0).unwrap().varyings,
                l.adjacent(1).unwrap().varyings
            ),
            (0.0, 3.0)
        );
        let p = GeometryInput::new(&vs[..3], Topology::TriangleList, 0, 0, 0);
        assert!(!p.has_adjacency() && p.adjacent(0).is_none());
    }
}
