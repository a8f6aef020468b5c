//! The vertex stage: each referenced vertex shaded exactly once per instance.
//!
//! Stage: after input assembly. Vertices are shaded in parallel into a cache indexed by
//! vertex id (the post-transform cache of a GPU, here complete for the draw), and each gets
//! its clip outcode. A vertex sees only itself: the program receives one vertex and its ids.
use crate::clip::{ClipPlanes, ClipVertex};
use crate::setup::SetupState;
use crate::shader::{VertexIds, VertexShader};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Shades vertices `min_id ..= max_id` (those with `used[id - min_id]`, or all when `used` is
/// `None`) for `instances` consecutive instances starting at instance id `first_instance`.
/// The result holds `instances * span` vertices, instance-major. With `setup` (a draw that
/// rasterizes), each vertex inside every plane also gets its window position, once for all
/// the primitives that share it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_vertices<VS: VertexShader, const D: usize>(
    vs: &VS,
    vertices: &[VS::Vertex],
    min_id: u32,
    span: usize,
    used: Option<&[AtomicBool]>,
    first_instance: u32,
    instances: u32,
    planes: &ClipPlanes,
    setup: Option<&SetupState>,
    out: &mut Vec<ClipVertex<VS::Varyings, D>>,
) -> u64 {
    let len = span * instances as usize;
    out.clear();
    out.reserve(len);
    const CHUNK: usize = 1024;
    // Each slot is written once, where it is shaded: filling the buffer with default
    // vertices first (`resize`) was a serial pass over it before the parallel one, 1.1% of
    // the `tris` workload.
    let shaded = out.spare_capacity_mut()[..len]
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut n = 0u64;
            // The instance and vertex of each slot without a division per vertex.
            let at = crate::instance_major(c * CHUNK, span);
            for (slot, (inst, local)) in chunk.iter_mut().zip(at) {
                if used.is_some_and(|u| !u[local].load(Ordering::Relaxed)) {
                    slot.write(ClipVertex::default());
                    continue;
                }
                let id = min_id + local as u32;
                let o = vs.shade(
                    &vertices[id as usize],
                    VertexIds {
                        vertex: id,
                        instance: first_instance.wrapping_add(inst as u32),
                    },
                );
                slot.write(ClipVertex::of_output(o, planes, setup));
                n += 1;
            }
            n
        })
        .sum();
    // SAFETY: the capacity is at least `len` (reserved above), and every one of the first
    // `len` slots was written above: the chunks cover them all, and each slot gets its
    // shaded vertex or, unreferenced, the default one. (A panicking program unwinds before
    // this, leaving the buffer empty.)
    unsafe { out.set_len(len) };
    shaded
}
