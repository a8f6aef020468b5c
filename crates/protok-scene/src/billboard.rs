//! Billboards: one quad, drawn instanced, each instance turned toward the camera by the
//! vertex program ([`crate::scene::billboard_basis`]: screen-aligned, world-oriented
//! or axial), textured with a frame of a flipbook animation. Blended sets are drawn back to
//! front: the program's instance order is the set sorted by distance along the view axis.
//!
//! Stage: application, above the pipeline: the standard renderer and protok-fx's `billboard`
//! vertex program both draw sets with [`BillboardVs`].
use crate::render::{StdVaryings, StdVertex};
use crate::scene::{billboard_basis, Billboard, BillboardKind, BillboardSet};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{VertexIds, VertexOutput, VertexShader};

/// The quad every billboard instance draws: corners at ±0.5 in the billboard's (right, up)
/// plane, `v = 0` at the top, counter-clockwise seen from the normal's side.
pub const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// The quad's vertices (see [`QUAD_INDICES`]).
pub fn quad_vertices() -> [StdVertex; 4] {
    let v = |x: f32, y: f32| StdVertex {
        pos: Vec3::new(x, y, 0.0),
        normal: Vec3::Z,
        tangent: Vec4::new(1.0, 0.0, 0.0, 1.0),
        uv0: Vec2::new(x + 0.5, 0.5 - y),
        uv1: Vec2::ZERO,
        color: Vec4::ONE,
    };
    [v(-0.5, -0.5), v(0.5, -0.5), v(0.5, 0.5), v(-0.5, 0.5)]
}

/// The billboard vertex program for one set and one camera.
pub struct BillboardVs {
    /// The set's billboards in draw order (back to front).
    pub items: Vec<Billboard>,
    /// How they turn.
    pub kind: BillboardKind,
    /// Camera to world.
    pub camera_world: Mat4,
    /// Applied to the billboard's world position (identity, or a mirror matrix).
    pub world: Mat4,
    /// World to clip.
    pub view_projection: Mat4,
    /// Flipbook columns and rows.
    pub frames: (u32, u32),
    /// Current animation frame (before each billboard's phase).
    pub frame: f32,
}

impl BillboardVs {
    /// The program for `set` seen through `view` (world to view) and `view_projection`,
    /// positions moved by `world` (identity, or a mirror matrix), at `time` seconds: items
    /// sorted back to front along the view axis (ties keep the set's order).
    pub fn new(
        set: &BillboardSet,
        world: Mat4,
        view: Mat4,
        view_projection: Mat4,
        time: f32,
    ) -> BillboardVs {
        let mut items = set.items.clone();
        let depth = |b: &Billboard| view.transform_point3(world.transform_point3(b.position)).z;
        items.sort_by(|a, b| depth(a).total_cmp(&depth(b)));
        BillboardVs {
            items,
            kind: set.kind,
            camera_world: view.inverse(),
            world,
            view_projection,
            frames: (set.frames.0.max(1), set.frames.1.max(1)),
            frame: time * set.fps,
        }
    }

    /// A program that draws nothing (every instance is past its empty set).
    pub fn empty() -> BillboardVs {
        BillboardVs {
            items: Vec::new(),
            kind: BillboardKind::Screen,
            camera_world: Mat4::IDENTITY,
            world: Mat4::IDENTITY,
            view_projection: Mat4::IDENTITY,
            frames: (1, 1),
            frame: 0.0,
        }
    }

    /// The flipbook cell's uv offset and scale for billboard `b`.
    #[inline]
    pub fn cell(&self, b: &Billboard) -> (Vec2, Vec2) {
        let (cols, rows) = self.frames;
        let n = cols * rows;
        let f = (self.frame + b.phase).floor();
        let f = if f.is_finite() {
            (f.rem_euclid(n as f32) as u32).min(n - 1)
        } else {
            0
        };
        let scale = Vec2::new(1.0 / cols as f32, 1.0 / rows as f32);
        (
            Vec2::new((f % cols) as f32, (f / cols) as f32) * scale,
            scale,
        )
    }
}

impl VertexShader for BillboardVs {
    type Vertex = StdVertex;
    type Varyings = StdVaryings;
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        let Some(b) = self.items.get(ids.instance as usize) else {
            // Robust: an instance past the set draws nothing (w = 0 is clipped).
            return VertexOutput::new(Vec4::ZERO, StdVaryings::default());
        };
        let centre = self.world.transform_point3(b.position);
        let (r, u, n) = billboard_basis(self.kind, centre, self.camera_world);
        let (s, c) = b.rotation.sin_cos();
        let (r2, u2) = (r * c + u * s, u * c - r * s);
        let p = centre + r2 * (v.pos.x * b.size.x) + u2 * (v.pos.y * b.size.y);
        let (offset, scale) = self.cell(b);
        VertexOutput::new(
            self.view_projection * p.extend(1.0),
            StdVaryings {
                world: p,
                normal: n,
                tangent: r2.extend(1.0),
                uv0: offset + v.uv0 * scale,
                uv1: v.uv0,
                color: b.color,
            },
        )
    }
}
