//! Input assembly: the vertex stream of a draw grouped into primitives.
//!
//! Stage: first fixed-function step. Reads the index buffer (or consecutive vertices),
//! applies base vertex and primitive restart, validates every index against the vertex
//! buffer, and produces each primitive's vertex ids in the order the topology defines
//! (Vulkan's conventions for strips, fans and adjacency).
use crate::error::{Error, Result};
use crate::pipeline::Topology;
use glam::Vec3;
use std::collections::HashMap;

/// An index buffer.
#[derive(Clone, Copy, Debug)]
pub enum Indices<'a> {
    /// 16-bit indices (restart value 0xFFFF).
    U16(&'a [u16]),
    /// 32-bit indices (restart value 0xFFFF_FFFF).
    U32(&'a [u32]),
}

impl Indices<'_> {
    /// Number of indices.
    pub fn len(&self) -> usize {
        match self {
            Indices::U16(i) => i.len(),
            Indices::U32(i) => i.len(),
        }
    }
    /// Whether there are no indices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    #[inline]
    fn get(&self, i: usize) -> u32 {
        match self {
            Indices::U16(x) => x[i] as u32,
            Indices::U32(x) => x[i],
        }
    }
    fn restart_value(&self) -> u32 {
        match self {
            Indices::U16(_) => u16::RESTART,
            Indices::U32(_) => u32::RESTART,
        }
    }
}

/// The geometry of a draw call: vertex buffer, optional index buffer, ranges and instancing.
///
/// ```
/// use protok::{Draw, Indices};
/// let verts = [[0.0f32; 3]; 4];
/// let idx = [0u16, 1, 2, 2, 1, 3];
/// let d = Draw::new(&verts).indexed(Indices::U16(&idx)).instances(10);
/// assert_eq!(d.instance_count, 10);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Draw<'a, V> {
    /// The vertex buffer.
    pub vertices: &'a [V],
    /// The index buffer (`None` = consecutive vertices).
    pub indices: Option<Indices<'a>>,
    /// First vertex (non-indexed) or first index (indexed).
    pub first: u32,
    /// Number of vertices or indices (`None` = to the end of the buffer).
    pub count: Option<u32>,
    /// Added to every index before reading the vertex buffer.
    pub base_vertex: i32,
    /// Number of instances.
    pub instance_count: u32,
    /// Instance id of the first instance.
    pub first_instance: u32,
}

impl<'a, V> Draw<'a, V> {
    /// All vertices of `vertices`, one instance.
    pub fn new(vertices: &'a [V]) -> Self {
        Draw {
            vertices,
            indices: None,
            first: 0,
            count: None,
            base_vertex: 0,
            instance_count: 1,
            first_instance: 0,
        }
    }
    /// Draws through an index buffer.
    pub fn indexed(mut self, indices: Indices<'a>) -> Self {
        self.indices = Some(indices);
        self
    }
    /// Restricts the draw to `count` vertices or indices from `first`.
    pub fn range(mut self, first: u32, count: u32) -> Self {
        self.first = first;
        self.count = Some(count);
        self
    }
    /// Sets the base vertex.
    pub fn base_vertex(mut self, base: i32) -> Self {
        self.base_vertex = base;
        self
    }
    /// Sets the number of instances.
    pub fn instances(mut self, n: u32) -> Self {
        self.instance_count = n;
        self
    }
    /// Sets the first instance id.
    pub fn first_instance(mut self, first: u32) -> Self {
        self.first_instance = first;
        self
    }
}

/// Primitives of one draw as vertex ids, `stride` ids per primitive.
#[derive(Clone, Debug, Default)]
pub struct Assembled {
    /// Vertex ids per primitive (vertex buffer indices, base vertex applied).
    pub ids: Vec<u32>,
    /// Ids per primitive: 1, 2, 3, 4 (lines with adjacency) or 6 (triangles with adjacency).
    pub stride: usize,
    /// Smallest vertex id referenced.
    pub min_id: u32,
    /// Largest vertex id referenced.
    pub max_id: u32,
}

impl Assembled {
    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.ids.len().checked_div(self.stride).unwrap_or(0)
    }
    /// Whether no primitive was assembled.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Ids per primitive of a topology.
pub fn stride_of(t: Topology) -> usize {
    match t {
        Topology::PointList => 1,
        Topology::LineList | Topology::LineStrip => 2,
        Topology::TriangleList | Topology::TriangleStrip | Topology::TriangleFan => 3,
        Topology::LineListWithAdjacency | Topology::LineStripWithAdjacency => 4,
        Topology::TriangleListWithAdjacency | Topology::TriangleStripWithAdjacency => 6,
    }
}

/// Assembles a draw's primitives, validating every vertex id. Vertices that do not complete
/// a primitive at the end of the stream (or before a restart) are ignored, as in OpenGL and
/// Vulkan.
pub fn assemble<V>(draw: &Draw<V>, topology: Topology, restart: bool) -> Result<Assembled> {
    assemble_reusing(draw, topology, restart, Vec::new())
}

/// [`assemble`], writing the ids into `buffer`'s allocation where it is large enough (a
/// buffer an earlier draw kept): the same result.
pub(crate) fn assemble_reusing<V>(
    draw: &Draw<V>,
    topology: Topology,
    restart: bool,
    mut buffer: Vec<u32>,
) -> Result<Assembled> {
    let nverts = draw.vertices.len();
    let stride = stride_of(topology);
    let mut out = Assembled {
        ids: Vec::new(),
        stride,
        min_id: u32::MAX,
        max_id: 0,
    };
    // The stream of vertex ids, split at restarts.
    buffer.clear();
    let mut segment: Vec<u32> = buffer;
    let flush = |seg: &mut Vec<u32>, out: &mut Assembled| {
        if out.ids.is_empty() && is_list(topology) {
            // A list's ids are its stream: move it instead of copying (the common case of a
            // whole mesh without restarts).
            let n = seg.len() / stride * stride;
            seg.truncate(n);
            out.ids = std::mem::take(seg);
            return;
        }
        emit_primitives(topology, seg, &mut out.ids);
        seg.clear();
    };
    match draw.indices {
        None => {
            let first = draw.first as usize;
            let count = draw
                .count
                .map(|c| c as usize)
                .unwrap_or(nverts.saturating_sub(first));
            let end = first.saturating_add(count);
            if end > nverts {
                return Err(Error::RangeOutOfBounds {
                    what: "vertex",
                    first,
                    end,
                    len: nverts,
                });
            }
            if end > u32::MAX as usize {
                return Err(Error::LimitExceeded {
                    what: "draw: vertex count".into(),
                    cap: "32-bit vertex ids",
                    value: end as u64,
                    limit: u32::MAX as u64,
                });
            }
            segment.extend(first as u32..end as u32);
            flush(&mut segment, &mut out);
        }
        Some(ix) => {
            let first = draw.first as usize;
            let count = draw
                .count
                .map(|c| c as usize)
                .unwrap_or(ix.len().saturating_sub(first));
            let end = first.saturating_add(count);
            if end > ix.len() {
                return Err(Error::RangeOutOfBounds {
                    what: "index",
                    first,
                    end,
                    len: ix.len(),
                });
            }
            if is_list(topology) && count >= PARALLEL_IDS {
                let list = ListDraw {
                    first,
                    base_vertex: draw.base_vertex,
                    nverts,
                    restart,
                    stride,
                };
                let ids = std::mem::take(&mut segment);
                let par = match ix {
                    Indices::U16(x) => list_ids(&x[first..end], &list, ids),
                    Indices::U32(x) => list_ids(&x[first..end], &list, ids),
                };
                if let Some(r) = par {
                    return r;
                }
            }
            segment.reserve(count);
            let rv = ix.restart_value();
            for pos in first..end {
                let raw = ix.get(pos);
                if restart && raw == rv {
                    flush(&mut segment, &mut out);
                    continue;
                }
                let id = raw as i64 + draw.base_vertex as i64;
                if id < 0 || id >= nverts as i64 {
                    return Err(Error::IndexOutOfRange {
                        index: raw as i64,
                        position: pos,
                        base_vertex: draw.base_vertex,
                        vertex_count: nverts,
                    });
                }
                segment.push(id as u32);
            }
            flush(&mut segment, &mut out);
        }
    }
    for &id in &out.ids {
        out.min_id = out.min_id.min(id);
        out.max_id = out.max_id.max(id);
    }
    if out.ids.is_empty() {
        out.min_id = 0;
    }
    Ok(out)
}

/// Indices from which an indexed list draw is assembled in parallel chunks.
const PARALLEL_IDS: usize = 1 << 16;

/// Indices per parallel chunk of [`list_ids`].
const IDS_CHUNK: usize = 1 << 15;

/// What [`list_ids`] needs of an indexed list draw besides its indices.
struct ListDraw {
    /// Buffer position of the first index.
    first: usize,
    base_vertex: i32,
    /// Vertices bound.
    nverts: usize,
    /// Primitive restart enabled.
    restart: bool,
    /// Ids per primitive.
    stride: usize,
}

/// The ids of an indexed list draw, `src` being its index range, assembled in parallel
/// chunks (on the calling thread's rayon pool): the same result as the serial loop of
/// [`assemble`], the same error (the first out-of-range index in buffer order) included.
/// `None` when restart is on and a restart value occurs, which the serial loop handles.
fn list_ids<T: Copy + Into<u32> + Sync + RestartValue>(
    src: &[T],
    draw: &ListDraw,
    mut ids: Vec<u32>,
) -> Option<Result<Assembled>> {
    use rayon::prelude::*;
    let &ListDraw {
        first,
        base_vertex,
        nverts,
        restart,
        stride,
    } = draw;
    let id_of_u32 = |r: u32| r as i64 + base_vertex as i64;
    let id_of = |r: T| id_of_u32(r.into());
    // Ids past the last whole primitive are validated but not kept (nor counted in the
    // id range), as in the serial loop.
    let keep = src.len() / stride * stride;
    // First every index is checked, chunk by chunk: the id range of the chunk's kept ids,
    // and its first out-of-range position (or a restart).
    enum Stop {
        Bad(usize, u32),
        Restart,
    }
    let parts: Vec<(u32, u32, Option<Stop>)> = src
        .par_chunks(IDS_CHUNK)
        .enumerate()
        .map(|(c, raw)| {
            let (mut lo, mut hi) = (u32::MAX, 0u32);
            let start = c * IDS_CHUNK;
            // Kept ids of the chunk (the rest lies past the last whole primitive).
            let kept = keep.saturating_sub(start).min(raw.len());
            if !restart {
                // Without restart, the smallest and largest raw index of the chunk settle it
                // (two branch-free reductions, which vectorise): every id is in range when
                // both are. Only a chunk with a bad index takes the loop below, which finds
                // the first one.
                let range = |r: &[T]| {
                    r.iter().fold((u32::MAX, 0u32), |(lo, hi), &v| {
                        let v: u32 = v.into();
                        (lo.min(v), hi.max(v))
                    })
                };
                let (raw_lo, raw_hi) = range(raw);
                if id_of_u32(raw_lo) >= 0 && id_of_u32(raw_hi) < nverts as i64 {
                    let (klo, khi) = if kept == raw.len() {
                        (raw_lo, raw_hi)
                    } else {
                        range(&raw[..kept])
                    };
                    return if kept == 0 {
                        (lo, hi, None)
                    } else {
                        (id_of_u32(klo) as u32, id_of_u32(khi) as u32, None)
                    };
                }
            }
            for (k, &r) in raw.iter().enumerate() {
                if restart && r.into() == T::RESTART {
                    return (lo, hi, Some(Stop::Restart));
                }
                let id = id_of(r);
                if id < 0 || id >= nverts as i64 {
                    return (lo, hi, Some(Stop::Bad(first + start + k, r.into())));
                }
                if start + k < keep {
                    lo = lo.min(id as u32);
                    hi = hi.max(id as u32);
                }
            }
            (lo, hi, None)
        })
        .collect();
    let (mut min_id, mut max_id) = (u32::MAX, 0u32);
    for (lo, hi, stop) in parts {
        match stop {
            Some(Stop::Restart) => return None,
            Some(Stop::Bad(position, raw)) => {
                return Some(Err(Error::IndexOutOfRange {
                    index: raw as i64,
                    position,
                    base_vertex,
                    vertex_count: nverts,
                }))
            }
            None => {
                min_id = min_id.min(lo);
                max_id = max_id.max(hi);
            }
        }
    }
    // Then the kept ids, written in parallel straight into `ids` (no zero fill on the
    // calling thread first; its allocation is reused where large enough). `keep` is at
    // least PARALLEL_IDS - 2, so the range is set.
    src[..keep]
        .par_iter()
        .with_min_len(IDS_CHUNK)
        .map(|&r| id_of(r) as u32)
        .collect_into_vec(&mut ids);
    Some(Ok(Assembled {
        ids,
        stride,
        min_id,
        max_id,
    }))
}

/// The primitive restart value of an index type (all bits set).
trait RestartValue {
    /// The value.
    const RESTART: u32;
}

impl RestartValue for u16 {
    const RESTART: u32 = 0xFFFF;
}

impl RestartValue for u32 {
    const RESTART: u32 = 0xFFFF_FFFF;
}

/// Whether a topology's primitives are consecutive, disjoint groups of its vertex stream.
fn is_list(t: Topology) -> bool {
    matches!(
        t,
        Topology::PointList
            | Topology::LineList
            | Topology::TriangleList
            | Topology::LineListWithAdjacency
            | Topology::TriangleListWithAdjacency
    )
}

/// Appends the primitives of one restart-free segment (vertex ids `s`) to `out`.
pub(crate) fn emit_primitives(t: Topology, s: &[u32], out: &mut Vec<u32>) {
    let n = s.len();
    match t {
        Topology::PointList => out.extend_from_slice(s),
        Topology::LineList => out.extend_from_slice(&s[..n / 2 * 2]),
        Topology::LineStrip => {
            for i in 1..n {
                out.extend_from_slice(&[s[i - 1], s[i]]);
            }
        }
        Topology::TriangleList => out.extend_from_slice(&s[..n / 3 * 3]),
        Topology::TriangleStrip => {
            for i in 2..n {
                // Odd triangles swap their last two vertices to keep the strip's winding; the
                // first (provoking) vertex of triangle k stays vertex k (Vulkan).
                if i % 2 == 0 {
                    out.extend_from_slice(&[s[i - 2], s[i - 1], s[i]]);
                } else {
                    out.extend_from_slice(&[s[i - 2], s[i], s[i - 1]]);
                }
            }
        }
        Topology::TriangleFan => {
            for i in 2..n {
                out.extend_from_slice(&[s[i - 1], s[i], s[0]]);
            }
        }
        Topology::LineListWithAdjacency => out.extend_from_slice(&s[..n / 4 * 4]),
        Topology::LineStripWithAdjacency => {
            for i in 3..n {
                out.extend_from_slice(&[s[i - 3], s[i - 2], s[i - 1], s[i]]);
            }
        }
        Topology::TriangleListWithAdjacency => out.extend_from_slice(&s[..n / 6 * 6]),
        Topology::TriangleStripWithAdjacency => {
            if n < 6 {
                return;
            }
            let tris = (n - 4) / 2;
            // The OpenGL/Vulkan table of triangle strips with adjacency, 1-based vertex
            // numbers: (main 1, adj 1-2, main 2, adj 2-3, main 3, adj 3-1).
            for i in 0..tris {
                let v = |k: usize| s[k - 1];
                let prim = if tris == 1 {
                    [v(1), v(2), v(3), v(6), v(5), v(4)]
                } else if i == 0 {
                    [v(1), v(2), v(3), v(7), v(5), v(4)]
                } else {
                    let j = 2 * i;
                    let last = i == tris - 1;
                    if i % 2 == 1 {
                        let a23 = if last { j + 6 } else { j + 7 };
                        [v(j + 3), v(j - 1), v(j + 1), v(j + 4), v(j + 5), v(a23)]
                    } else {
                        [v(j + 1), v(j - 1), v(j + 3), v(j + 6), v(j + 5), v(j + 4)]
                    }
                };
                out.extend_from_slice(&prim);
            }
        }
    }
}

/// Positions (in the primitive's ids) of the vertices that form the rasterized primitive.
pub fn main_vertices(t: Topology) -> &'static [usize] {
    match t {
        Topology::PointList => &[0],
        Topology::LineList | Topology::LineStrip => &[0, 1],
        Topology::LineListWithAdjacency | Topology::LineStripWithAdjacency => &[1, 2],
        Topology::TriangleList | Topology::TriangleStrip | Topology::TriangleFan => &[0, 1, 2],
        Topology::TriangleListWithAdjacency | Topology::TriangleStripWithAdjacency => &[0, 2, 4],
    }
}

/// Position key for welding: bit patterns, with -0.0 folded into +0.0.
fn position_key(p: Vec3) -> [u32; 3] {
    let k = |x: f32| if x == 0.0 { 0 } else { x.to_bits() };
    [k(p.x), k(p.y), k(p.z)]
}

/// Canonical vertex per index: the first vertex with the same position.
fn weld(positions: &[Vec3], indices: &[u32]) -> Result<Vec<u32>> {
    let mut first: HashMap<[u32; 3], u32> = HashMap::new();
    indices
        .iter()
        .enumerate()
        .map(|(pos, &i)| {
            let p = *positions.get(i as usize).ok_or(Error::IndexOutOfRange {
                index: i as i64,
                position: pos,
                base_vertex: 0,
                vertex_count: positions.len(),
            })?;
            Ok(*first.entry(position_key(p)).or_insert(i))
        })
        .collect()
}

/// Builds the index buffer of a triangle list with adjacency
/// ([`Topology::TriangleListWithAdjacency`]) from an indexed triangle list.
///
/// Edges are shared by vertex *position* (vertices split for their normals or u,v still
/// join), so a closed mesh is closed whatever its vertex layout. Each triangle `(v0, v1, v2)`
/// becomes `v0, a01, v1, a12, v2, a20`, where `aij` is the vertex, opposite the edge, of the
/// first other triangle sharing edge `vi`–`vj`. An edge without a neighbour (the boundary of
/// an open mesh) gets the triangle's own opposite vertex: its adjacent triangle is itself
/// seen from behind, so a boundary edge is always a silhouette edge. Indices past a multiple
/// of 3 are ignored, as the input assembler does.
///
/// ```
/// use protok::{triangle_adjacency, glam::Vec3};
/// // Two triangles sharing the edge 1-2 of a unit square.
/// let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
/// let adj = triangle_adjacency(&p, &[0, 1, 2, 2, 1, 3]).unwrap();
/// assert_eq!(&adj[..6], &[0, 2, 1, 3, 2, 1]); // across 1-2 lies vertex 3
/// ```
pub fn triangle_adjacency(positions: &[Vec3], indices: &[u32]) -> Result<Vec<u32>> {
    let n = indices.len() / 3 * 3;
    let indices = &indices[..n];
    let canon = weld(positions, indices)?;
    // Undirected welded edge -> the (triangle, edge) pairs that have it, in order.
    let mut edges: HashMap<(u32, u32), Vec<(u32, u8)>> = HashMap::with_capacity(n);
    for t in 0..n / 3 {
        for e in 0..3 {
            let (a, b) = (canon[3 * t + e], canon[3 * t + (e + 1) % 3]);
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((t as u32, e as u8));
        }
    }
    let mut out = Vec::with_capacity(2 * n);
    for t in 0..n / 3 {
        for e in 0..3 {
            let (a, b) = (canon[3 * t + e], canon[3 * t + (e + 1) % 3]);
            let own_opposite = indices[3 * t + (e + 2) % 3];
            let adj = edges[&(a.min(b), a.max(b))]
                .iter()
                .find(|&&(u, _)| u as usize != t)
                .map(|&(u, f)| indices[3 * u as usize + (f as usize + 2) % 3])
                .unwrap_or(own_opposite);
            out.extend_from_slice(&[indices[3 * t + e], adj]);
        }
    }
    Ok(out)
}

/// Builds the index buffer of a line list with adjacency ([`Topology::LineListWithAdjacency`])
/// from an indexed line list: each segment `(a, b)` becomes `p, a, b, q`, where `p` is the far
/// end of the first other segment that touches `a` (by position) and `q` that of the first
/// that touches `b`; an end without a neighbour repeats itself. Indices past a multiple of 2
/// are ignored.
///
/// ```
/// use protok::{line_adjacency, glam::Vec3};
/// let p = [Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0)];
/// assert_eq!(line_adjacency(&p, &[0, 1, 1, 2]).unwrap(), vec![0, 0, 1, 2, 0, 1, 2, 2]);
/// ```
pub fn line_adjacency(positions: &[Vec3], indices: &[u32]) -> Result<Vec<u32>> {
    let n = indices.len() / 2 * 2;
    let indices = &indices[..n];
    let canon = weld(positions, indices)?;
    let mut ends: HashMap<u32, Vec<u32>> = HashMap::new();
    for (k, &c) in canon.iter().enumerate() {
        ends.entry(c).or_default().push(k as u32);
    }
    // The far end of the first other segment touching end `k`.
    let far = |k: usize| {
        ends[&canon[k]]
            .iter()
            .map(|&j| j as usize)
            .find(|&j| j / 2 != k / 2)
            .map(|j| indices[j ^ 1])
            .unwrap_or(indices[k])
    };
    let mut out = Vec::with_capacity(2 * n);
    for s in 0..n / 2 {
        out.extend_from_slice(&[
            far(2 * s),
            indices[2 * s],
            indices[2 * s + 1],
            far(2 * s + 1),
        ]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(t: Topology, n: usize) -> Vec<u32> {
        let v = vec![0u8; n];
        assemble(&Draw::new(&v), t, false).unwrap().ids
    }

    #[test]
    fn strips_and_fans_follow_vulkan() {
        assert_eq!(
            ids(Topology::TriangleStrip, 5),
            vec![0, 1, 2, 1, 3, 2, 2, 3, 4]
        );
        assert_eq!(
            ids(Topology::TriangleFan, 5),
            vec![1, 2, 0, 2, 3, 0, 3, 4, 0]
        );
        assert_eq!(ids(Topology::LineStrip, 3), vec![0, 1, 1, 2]);
        // Leftover vertices are ignored.
        assert_eq!(ids(Topology::TriangleList, 7).len(), 6);
        assert_eq!(ids(Topology::LineList, 3).len(), 2);
    }

    #[test]
    fn restart_splits_strips() {
        let v = vec![0u8; 8];
        let idx = [0u16, 1, 2, 0xFFFF, 3, 4, 5];
        let a = assemble(
            &Draw::new(&v).indexed(Indices::U16(&idx)),
            Topology::TriangleStrip,
            true,
        )
        .unwrap();
        assert_eq!(a.ids, vec![0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn out_of_range_indices_are_errors() {
        let v = vec![0u8; 3];
        let idx = [0u32, 1, 3];
        let e = assemble(
            &Draw::new(&v).indexed(Indices::U32(&idx)),
            Topology::TriangleList,
            false,
        )
        .unwrap_err();
        assert!(e.to_string().contains("index 3"), "{e}");
        let e = assemble(&Draw::new(&v).range(2, 5), Topology::TriangleList, false).unwrap_err();
        assert!(e.to_string().contains("2..7"), "{e}");
        let idx = [0u32, 1, 2];
        let e = assemble(
            &Draw::new(&v).indexed(Indices::U32(&idx)).base_vertex(-1),
            Topology::TriangleList,
            false,
        )
        .unwrap_err();
        assert!(e.to_string().contains("base vertex -1"), "{e}");
    }

    /// The ids of an indexed list computed one index at a time, independently of
    /// `assemble`: base vertex added, the incomplete last primitive dropped.
    fn expected_ids(idx: &[u32], base: i32, stride: usize) -> Vec<u32> {
        let n = idx.len() / stride * stride;
        idx[..n]
            .iter()
            .map(|&i| (i as i64 + base as i64) as u32)
            .collect()
    }

    #[test]
    fn large_lists_are_assembled_in_parallel_chunks_with_the_serial_results() {
        let nverts = 5000;
        let v = vec![0u8; nverts];
        // More indices than PARALLEL_IDS, over several chunks, with a partial last triangle.
        let n = 3 * (PARALLEL_IDS / 3 + 2 * IDS_CHUNK / 3) + 2;
        let idx: Vec<u32> = (0..n as u32).map(|i| (i * 7919 + 13) % 4990).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        // `assemble` on three threads.
        let run = |draw: Draw<u8>, t: Topology, restart: bool| {
            pool.install(|| assemble(&draw, t, restart))
        };
        // With restart on (the checking loop) and off (the chunks' index range).
        for (t, stride, restart) in [
            (Topology::TriangleList, 3, true),
            (Topology::LineList, 2, true),
            (Topology::TriangleList, 3, false),
            (Topology::LineList, 2, false),
        ] {
            let draw = Draw::new(&v).indexed(Indices::U32(&idx)).base_vertex(7);
            let a = run(draw, t, restart).unwrap();
            let want = expected_ids(&idx, 7, stride);
            assert_eq!(a.ids, want);
            assert_eq!(a.min_id, *want.iter().min().unwrap());
            assert_eq!(a.max_id, *want.iter().max().unwrap());
            assert_eq!(a.len(), n / stride);
        }
        // The id range counts only whole primitives: the extremes in the dropped tail of
        // the last chunk are validated but not kept.
        let mut ends = idx.clone();
        ends[n - 1] = 4999;
        ends[n - 2] = 0;
        let a = run(
            Draw::new(&v).indexed(Indices::U32(&ends)),
            Topology::TriangleList,
            false,
        )
        .unwrap();
        let want = expected_ids(&ends, 0, 3);
        assert_eq!(
            (a.min_id, a.max_id),
            (*want.iter().min().unwrap(), *want.iter().max().unwrap())
        );
        assert!(want.iter().all(|&i| i != 4999));
        // A negative base vertex that takes an index below zero.
        let e = run(
            Draw::new(&v).indexed(Indices::U32(&idx)).base_vertex(-20),
            Topology::TriangleList,
            false,
        )
        .unwrap_err();
        let first_low = idx.iter().position(|&i| i < 20).unwrap();
        assert!(
            e.to_string()
                .contains(&format!("at position {first_low} of")),
            "{e}"
        );
        let list = Topology::TriangleList;
        // 16-bit indices, and a range that starts inside the buffer.
        let idx16: Vec<u16> = idx.iter().map(|&i| i as u16).collect();
        let draw = Draw::new(&v)
            .indexed(Indices::U16(&idx16))
            .range(5, n as u32 - 5);
        let a = run(draw, list, false).unwrap();
        assert_eq!(a.ids, expected_ids(&idx[5..n], 0, 3));
        // The first out-of-range index in buffer order is the one reported, whichever chunk
        // finishes first; one in the dropped tail is still an error.
        let mut bad = idx.clone();
        bad[IDS_CHUNK + 100] = 6000;
        bad[3 * IDS_CHUNK / 2] = 5000;
        bad[40] = 9999 + 3;
        let e = run(Draw::new(&v).indexed(Indices::U32(&bad)), list, false).unwrap_err();
        assert!(
            e.to_string().contains("index 10002 (at position 40 of"),
            "{e}"
        );
        let mut tail = idx.clone();
        tail[n - 1] = 5000;
        let e = run(Draw::new(&v).indexed(Indices::U32(&tail)), list, false).unwrap_err();
        assert!(e.to_string().contains("index 5000"), "{e}");
        // Restart values: the serial loop splits the list there (each piece keeps only its
        // whole triangles).
        let mut rs = idx.clone();
        rs[IDS_CHUNK + 1] = u32::MAX;
        let a = run(Draw::new(&v).indexed(Indices::U32(&rs)), list, true).unwrap();
        let mut want = expected_ids(&rs[..IDS_CHUNK + 1], 0, 3);
        want.extend(expected_ids(&rs[IDS_CHUNK + 2..], 0, 3));
        assert_eq!(a.ids, want);
    }

    #[test]
    fn triangle_strip_with_adjacency_matches_the_table() {
        // 8 vertices, 2 triangles (1-based, the spec's table): first: main (1, 3, 5), adjacent
        // (2, 7, 4); last, odd: main (5, 3, 7), adjacent (1, 6, 8).
        let a = ids(Topology::TriangleStripWithAdjacency, 8);
        assert_eq!(a.len(), 12);
        assert_eq!(&a[..6], &[0, 1, 2, 6, 4, 3]);
        assert_eq!(&a[6..], &[4, 0, 2, 5, 6, 7]);
    }
}
