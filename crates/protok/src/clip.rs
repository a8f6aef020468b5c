//! Clipping: primitives against the view volume and user clip planes, in homogeneous space.
//!
//! Stage: after the vertex (and geometry) stage, before the perspective divide. Each vertex
//! carries an outcode, one bit per plane it lies outside of; a primitive entirely inside is
//! accepted untouched, one entirely outside a single plane is rejected, and only the rest is
//! clipped (Sutherland-Hodgman). Near and far are clipped exactly (so triangles crossing the
//! eye plane are correct); x and y are clipped only against a guard band far outside the
//! viewport, which keeps window coordinates inside the rasterizer's fixed-point range.
use crate::pipeline::{ClipDepth, RasterState, Viewport, MAX_CLIP_DISTANCES};
use crate::setup::SetupState;
use crate::shader::VertexOutput;
use crate::varyings::Varyings;
use glam::Vec4;

/// Pixels of guard band around the viewport before x/y are clipped.
pub const GUARD_BAND_PIXELS: f32 = 8192.0;

/// A vertex after the pre-raster stages, in clip space, with `D` user clip distances (0 when
/// the draw uses none, so the vertex cache stays small).
#[derive(Clone, Copy, Debug)]
pub struct ClipVertex<V, const D: usize = MAX_CLIP_DISTANCES> {
    /// Clip-space position.
    pub pos: Vec4,
    /// Varyings.
    pub var: V,
    /// User clip distances.
    pub dist: [f32; D],
    /// One bit per plane the vertex is outside of (see [`ClipPlanes`]).
    pub outcode: u16,
    /// The window position `(x, y, z, 1/w)` of [`SetupState::window_position`], which the
    /// vertex and geometry stages compute once for each vertex they output inside every
    /// plane (outcode 0) in a draw that rasterizes, for all the primitives that share the
    /// vertex. Zero elsewhere; read only for primitives whose vertices are all inside.
    pub win: Vec4,
}

impl<V, const D: usize> ClipVertex<V, D> {
    /// The vertex a pre-raster stage outputs: its first `D` clip distances, its outcode
    /// against `planes` and, with `setup` (a draw that rasterizes), its window position where
    /// it is inside every plane.
    #[inline(always)]
    pub(crate) fn of_output(
        o: VertexOutput<V>,
        planes: &ClipPlanes,
        setup: Option<&SetupState>,
    ) -> Self {
        let mut c = ClipVertex {
            pos: o.position,
            var: o.varyings,
            dist: std::array::from_fn(|i| o.clip_distances[i]),
            outcode: 0,
            win: Vec4::ZERO,
        };
        c.outcode = planes.outcode(&c);
        if let (0, Some(s)) = (c.outcode, setup) {
            c.win = s.window_position(c.pos);
        }
        c
    }
}

impl<V: Default, const D: usize> Default for ClipVertex<V, D> {
    fn default() -> Self {
        ClipVertex {
            pos: Vec4::ZERO,
            var: V::default(),
            dist: [0.0; D],
            outcode: 0,
            win: Vec4::ZERO,
        }
    }
}

/// The planes of one draw, as signed distances (inside >= 0).
#[derive(Clone, Copy, Debug)]
pub struct ClipPlanes {
    depth: ClipDepth,
    clip_depth: bool,
    guard_x: f32,
    guard_y: f32,
    user: u8,
}

// Outcode bits: 0 near, 1 far, 2 w > 0, 3..=6 guard band +x, -x, +y, -y, 7.. user planes.
const PLANES_FIXED: usize = 7;
/// Smallest w kept: the eye plane itself is never reached.
const W_EPSILON: f32 = 1e-7;

impl ClipPlanes {
    /// The planes for a draw's raster state and viewport.
    pub fn new(raster: &RasterState, vp: &Viewport) -> Self {
        ClipPlanes {
            depth: raster.clip_depth,
            clip_depth: !raster.depth_clamp,
            guard_x: 1.0 + 2.0 * GUARD_BAND_PIXELS / vp.width.max(1.0),
            guard_y: 1.0 + 2.0 * GUARD_BAND_PIXELS / vp.height.max(1.0),
            user: raster.clip_distances.min(MAX_CLIP_DISTANCES as u8),
        }
    }

    /// Signed distance of a vertex to plane `i` (inside >= 0), in f64 so that even huge
    /// finite coordinates are cut at the right place.
    #[inline(always)]
    fn distance<V, const D: usize>(&self, i: usize, v: &ClipVertex<V, D>) -> f64 {
        let p = v.pos.as_dvec4();
        match i {
            0 => match self.depth {
                ClipDepth::ZeroToOne => p.z,
                ClipDepth::NegativeOneToOne => p.z + p.w,
            },
            1 => p.w - p.z,
            2 => p.w - W_EPSILON as f64,
            3 => self.guard_x as f64 * p.w - p.x,
            4 => self.guard_x as f64 * p.w + p.x,
            5 => self.guard_y as f64 * p.w - p.y,
            6 => self.guard_y as f64 * p.w + p.y,
            u => v.dist.get(u - PLANES_FIXED).map_or(0.0, |&d| d as f64),
        }
    }

    /// Computes the outcode of a vertex. A vertex with a non-finite position gets all bits,
    /// so every primitive using it is rejected (documented robust behaviour).
    #[inline]
    pub fn outcode<V, const D: usize>(&self, v: &ClipVertex<V, D>) -> u16 {
        if !v.pos.is_finite() {
            return u16::MAX;
        }
        let mut code = 0u16;
        let n = PLANES_FIXED + (self.user as usize).min(D);
        for i in 0..n {
            if !self.clip_depth && (i == 0 || i == 1) {
                continue;
            }
            let d = self.distance(i, v);
            // NaN clip distances count as outside.
            if d.is_nan() || d < 0.0 {
                code |= 1 << i;
            }
        }
        code
    }

    /// Clips a triangle. Returns the clipped polygon (empty when rejected). `out` is reused.
    pub fn clip_triangle<V: Varyings, const D: usize>(
        &self,
        tri: [&ClipVertex<V, D>; 3],
        out: &mut Vec<ClipVertex<V, D>>,
    ) {
        out.clear();
        let any = tri[0].outcode | tri[1].outcode | tri[2].outcode;
        if tri[0].outcode & tri[1].outcode & tri[2].outcode != 0
            || tri.iter().any(|v| v.outcode == u16::MAX)
        {
            return;
        }
        out.extend(tri.iter().map(|v| **v));
        if any == 0 {
            return;
        }
        let mut tmp: Vec<ClipVertex<V, D>> = Vec::with_capacity(out.len() + 8);
        for plane in 0..16 {
            if any & (1 << plane) == 0 {
                continue;
            }
            tmp.clear();
            let n = out.len();
            for i in 0..n {
                let a = &out[i];
                let b = &out[(i + 1) % n];
                let da = self.distance(plane, a);
                let db = self.distance(plane, b);
                let a_in = da >= 0.0;
                let b_in = db >= 0.0;
                if a_in {
                    tmp.push(*a);
                }
                if a_in != b_in {
                    // Interpolate from the inside vertex toward the outside one, so that an
                    // edge shared by two triangles is cut at exactly the same point.
                    let mut v = if a_in {
                        intersect(a, b, da, db)
                    } else {
                        intersect(b, a, db, da)
                    };
                    self.snap_to_plane(plane, &mut v);
                    tmp.push(v);
                }
            }
            std::mem::swap(out, &mut tmp);
            if out.len() < 3 {
                out.clear();
                return;
            }
        }
        for v in out.iter_mut() {
            v.var.copy_flat(&tri[0].var);
        }
    }

    /// Clips a line segment; `None` when it is entirely outside.
    pub fn clip_line<V: Varyings, const D: usize>(
        &self,
        a: &ClipVertex<V, D>,
        b: &ClipVertex<V, D>,
    ) -> Option<(ClipVertex<V, D>, ClipVertex<V, D>)> {
        if a.outcode & b.outcode != 0 || a.outcode == u16::MAX || b.outcode == u16::MAX {
            return None;
        }
        let any = a.outcode | b.outcode;
        if any == 0 {
            return Some((*a, *b));
        }
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for plane in 0..16 {
            if any & (1 << plane) == 0 {
                continue;
            }
            let da = self.distance(plane, a);
            let db = self.distance(plane, b);
            if da < 0.0 && db < 0.0 {
                return None;
            }
            if da < 0.0 {
                t0 = t0.max(da / (da - db));
            } else if db < 0.0 {
                t1 = t1.min(da / (da - db));
            }
        }
        if t0 >= t1 {
            return None;
        }
        let mut na = lerp_vertex(a, b, t0);
        let mut nb = lerp_vertex(a, b, t1);
        for (v, d) in [(&mut na, a), (&mut nb, b)] {
            for plane in 0..16 {
                if any & (1 << plane) != 0 && self.distance(plane, d) < 0.0 {
                    self.snap_to_plane(plane, v);
                }
            }
        }
        na.var.copy_flat(&a.var);
        nb.var.copy_flat(&a.var);
        Some((na, nb))
    }

    /// Puts a vertex cut by `plane` exactly on it: with huge coordinates the cut's parameter
    /// loses the plane's offset to rounding, but the plane equation itself is exact.
    fn snap_to_plane<V, const D: usize>(&self, plane: usize, v: &mut ClipVertex<V, D>) {
        let p = &mut v.pos;
        match plane {
            0 => {
                p.z = match self.depth {
                    ClipDepth::ZeroToOne => 0.0,
                    ClipDepth::NegativeOneToOne => -p.w,
                }
            }
            1 => p.z = p.w,
            2 => p.w = p.w.max(W_EPSILON),
            3 => p.x = self.guard_x * p.w,
            4 => p.x = -self.guard_x * p.w,
            5 => p.y = self.guard_y * p.w,
            6 => p.y = -self.guard_y * p.w,
            u => {
                if let Some(d) = v.dist.get_mut(u - PLANES_FIXED) {
                    *d = 0.0;
                }
            }
        }
    }

    /// Whether a point survives clipping (points are discarded whole, not clipped).
    pub fn keeps_point<V, const D: usize>(&self, v: &ClipVertex<V, D>) -> bool {
        // A point is kept when its vertex is inside the view volume in x and y (not just the
        // guard band), as in Vulkan.
        if v.outcode != 0 {
            return false;
        }
        let p = v.pos;
        p.x.abs() <= p.w && p.y.abs() <= p.w
    }
}

#[inline]
fn intersect<V: Varyings, const D: usize>(
    inside: &ClipVertex<V, D>,
    outside: &ClipVertex<V, D>,
    d_in: f64,
    d_out: f64,
) -> ClipVertex<V, D> {
    let t = d_in / (d_in - d_out);
    lerp_vertex(inside, outside, t)
}

/// The vertex at clip-space parameter `t` of the segment a-b, computed in f64.
#[inline]
fn lerp_vertex<V: Varyings, const D: usize>(
    a: &ClipVertex<V, D>,
    b: &ClipVertex<V, D>,
    t: f64,
) -> ClipVertex<V, D> {
    let (pa, pb) = (a.pos.as_dvec4(), b.pos.as_dvec4());
    let p = pa + (pb - pa) * t;
    // The same point's parameter along the projected (screen-space) segment:
    // s = t w_b / ((1 - t) w_a + t w_b).
    let w = p.w;
    let s = if w != 0.0 && w.is_finite() {
        (t * pb.w / w).clamp(0.0, 1.0)
    } else {
        t
    };
    let tf = t as f32;
    ClipVertex {
        pos: p.as_vec4(),
        var: V::lerp(&a.var, &b.var, tf, s as f32),
        dist: std::array::from_fn(|i| a.dist[i] + (b.dist[i] - a.dist[i]) * tf),
        outcode: 0,
        win: Vec4::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32) -> ClipVertex<f32> {
        ClipVertex {
            pos: Vec4::new(x, y, z, w),
            var: z,
            ..Default::default()
        }
    }

    #[test]
    fn triangle_crossing_the_near_plane_becomes_a_quad_inside() {
        let planes = ClipPlanes::new(&RasterState::default(), &Viewport::full(100, 100));
        let mut tri = [
            v(0.0, 0.0, -1.0, 1.0),
            v(0.5, 0.0, 0.5, 1.0),
            v(0.0, 0.5, 0.5, 1.0),
        ];
        for t in tri.iter_mut() {
            t.outcode = planes.outcode(t);
        }
        let mut out = Vec::new();
        planes.clip_triangle([&tri[0], &tri[1], &tri[2]], &mut out);
        assert_eq!(out.len(), 4);
        for o in &out {
            assert!(o.pos.z >= -1e-6, "{o:?}");
            // The varying was interpolated along with the position.
            assert!((o.var - o.pos.z).abs() < 1e-6);
        }
    }

    #[test]
    fn non_finite_vertices_reject_the_primitive() {
        let planes = ClipPlanes::new(&RasterState::default(), &Viewport::full(100, 100));
        let mut a = v(f32::NAN, 0.0, 0.5, 1.0);
        a.outcode = planes.outcode(&a);
        let mut b = v(0.0, 0.0, 0.5, 1.0);
        b.outcode = planes.outcode(&b);
        let mut out = Vec::new();
        planes.clip_triangle([&a, &b, &b], &mut out);
        assert!(out.is_empty());
        assert!(planes.clip_line(&a, &b).is_none());
    }
}
