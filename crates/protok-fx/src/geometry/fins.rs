//! Fur fins on silhouettes: the mesh is drawn as a triangle list *with adjacency*
//! ([`protok::triangle_adjacency`] builds the index buffer), so the geometry program sees,
//! with each triangle, the third vertex of each neighbour. An edge whose own triangle faces
//! the eye and whose neighbour faces away is on the silhouette: there the program extrudes
//! a fin, a quad standing on the edge along the vertex normals, textured with fur strands.
//! Each silhouette edge gets exactly one fin (only its front-facing triangle emits it).
//!
//! ```
//! use protok::Device;
//! let frame = protok_fx::geometry::fins::demo(&Device::new(1).unwrap(), 64, 48).unwrap();
//! let fins = &frame.passes[1].1;
//! assert!(fins.geometry_primitives > 0 && fins.geometry_primitives % 2 == 0);
//! ```
use super::{
    frame_targets, hash01, mesh_vertices, view_projection, DemoFrame, Lit, MeshVs, Surface,
};
use crate::Result;
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;

/// What a fin carries to the fragment stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct FinVarying {
    /// `x`: distance along the edge in strands; `y`: 0 at the surface, 1 at the fin's tip.
    pub uv: Vec2,
    /// World position of the fin's root.
    pub world: Vec3,
    /// Normal of the surface at the root.
    pub normal: Vec3,
    /// Fur colour at the root.
    pub color: Vec3,
}

/// Whether the counter-clockwise triangle (a, b, c) faces `eye`.
#[inline]
pub fn faces_eye(eye: Vec3, a: Vec3, b: Vec3, c: Vec3) -> bool {
    (b - a).cross(c - a).dot(eye - a) > 0.0
}

/// Where the fin emitter finds a vertex's world position and normal, and how it makes a fin
/// vertex from a root vertex and its fin coordinates `(strand coordinate, height)`.
pub trait FinVertex: Copy {
    /// World position.
    fn world(&self) -> Vec3;
    /// Normal (any length).
    fn normal(&self) -> Vec3;
    /// The fin vertex grown from this root at fin coordinates `uv`.
    fn fin(&self, uv: Vec2) -> Self;
}

/// The fins of one triangle with adjacency: if the triangle faces `eye`, a fin (a 4-vertex
/// strip standing on the edge along the vertex normals, `length` high) on every edge whose
/// neighbour faces away. Strand coordinates run along the edge, `strands` per world unit,
/// from a phase hashed from the edge's first vertex (stable from frame to frame). `mirrored`:
/// the positions went through a reflection, which reverses every triangle's winding.
#[allow(clippy::too_many_arguments)]
pub fn emit_fins<V: FinVertex>(
    t: &GeometryInput<V>,
    eye: Vec3,
    view_projection: Mat4,
    length: f32,
    strands: f32,
    mirrored: bool,
    out: &mut GeometryEmitter<V>,
) {
    let faces_eye = |a: Vec3, b: Vec3, c: Vec3| faces_eye(eye, a, b, c) != mirrored;
    let w = |i: usize| t.vertex(i).varyings.world();
    if !faces_eye(w(0), w(1), w(2)) {
        return;
    }
    for i in 0..3 {
        let ends = [t.vertex(i).varyings, t.vertex((i + 1) % 3).varyings];
        let Some(o) = t.adjacent(i) else { return };
        // The neighbour, wound consistently, is (b, a, o).
        if faces_eye(ends[1].world(), ends[0].world(), o.varyings.world()) {
            continue;
        }
        let along = (ends[1].world() - ends[0].world()).length() * strands;
        let a = ends[0].world();
        let u0 = hash01((a.x * 977.0 + a.y * 613.0 + a.z * 389.0) as i32 as u32) * 7.0;
        for (end, h) in [(0usize, 0.0f32), (1, 0.0), (0, 1.0), (1, 1.0)] {
            let s = ends[end];
            let p = s.world() + s.normal().normalize_or(Vec3::Y) * (length * h);
            out.emit(VertexOutput::new(
                view_projection * p.extend(1.0),
                s.fin(Vec2::new(u0 + along * end as f32, h)),
            ));
        }
        out.end_primitive();
    }
}

/// Coverage of fur strands at fin coordinates `uv` (strand coordinate, height in [0, 1]):
/// strands one unit apart, of hashed lengths, thinning to their tips. `None` between
/// strands; else `(alpha, height along the strand in [0, 1))`.
#[inline]
pub fn strand_coverage(uv: Vec2) -> Option<(f32, f32)> {
    let strand = uv.x.floor();
    let len = 0.45 + 0.55 * hash01(strand as i32 as u32);
    let h = uv.y / len;
    let across = (uv.x - strand - 0.5).abs() * 2.0;
    let width = 1.0 - h;
    if h >= 1.0 || across > width {
        return None;
    }
    Some(((1.0 - across / width.max(1e-3)) * (1.0 - h * h) * 0.95, h))
}

impl FinVertex for FinVarying {
    fn world(&self) -> Vec3 {
        self.world
    }
    fn normal(&self) -> Vec3 {
        self.normal
    }
    fn fin(&self, uv: Vec2) -> Self {
        FinVarying { uv, ..*self }
    }
}

/// Vertex program of the fins pass: [`MeshVs`]'s surface, with fin coordinates zero.
pub struct FinVs(pub MeshVs);

impl VertexShader for FinVs {
    type Vertex = super::MeshVertex;
    type Varyings = FinVarying;
    fn shade(&self, v: &super::MeshVertex, ids: VertexIds) -> VertexOutput<FinVarying> {
        let o = self.0.shade(v, ids);
        VertexOutput::new(
            o.position,
            FinVarying {
                uv: Vec2::ZERO,
                world: o.varyings.world,
                normal: o.varyings.normal,
                color: o.varyings.color,
            },
        )
    }
}

/// Geometry program: one triangle with adjacency in, a fin (a 4-vertex strip) out per
/// silhouette edge ([`emit_fins`]).
pub struct FinGs {
    /// Eye position (world).
    pub eye: Vec3,
    /// World to clip.
    pub view_projection: Mat4,
    /// Fin height, world units.
    pub length: f32,
    /// Fur strands per world unit along an edge.
    pub strands: f32,
}

impl GeometryShader for FinGs {
    type In = FinVarying;
    type Out = FinVarying;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 12;
    fn shade(&self, t: &GeometryInput<FinVarying>, out: &mut GeometryEmitter<FinVarying>) {
        emit_fins(
            t,
            self.eye,
            self.view_projection,
            self.length,
            self.strands,
            false,
            out,
        );
    }
}

/// Fragment program of a fin: fur strands of random lengths, thinning to their tips, lit as
/// the surface they grow from.
pub struct FurFs {
    /// The surface lighting.
    pub lit: Lit,
}

impl FragmentShader for FurFs {
    type Varyings = FinVarying;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<FinVarying>) -> Option<Vec4> {
        let v = f.varyings();
        let (alpha, h) = strand_coverage(v.uv)?;
        let root = Surface {
            world: v.world,
            normal: v.normal,
            color: v.color * (0.55 + 0.9 * h),
        };
        let rgb = self.lit.shade_point(&root, true);
        Some(rgb.extend(alpha))
    }
}

/// The gallery picture: a torus with fur fins on its silhouette.
pub fn demo(device: &Device, width: u32, height: u32) -> Result<DemoFrame> {
    let mesh = protok_scene::procedural::torus(1.0, 0.42, 64, 32);
    let verts = mesh_vertices(&mesh);
    let adjacency = triangle_adjacency(&mesh.positions, &mesh.indices)?;
    let eye = Vec3::new(0.0, 2.1, 3.4);
    let vp = view_projection(eye, Vec3::new(0.0, -0.1, 0.0), width, height);
    let model = Mat4::from_rotation_x(0.35);
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.05, 0.06, 0.08))?;
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    let lit = Lit::new(eye);
    let vs = MeshVs {
        model,
        view_projection: vp,
        color: Vec3::new(0.55, 0.33, 0.16),
    };
    let base = device.draw(
        &mut targets,
        &Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            raster: RasterState {
                cull: CullMode::Back,
                ..RasterState::default()
            },
            ..Pipeline::default()
        },
        &vs,
        &lit,
        &Draw::new(&verts).indexed(Indices::U32(&mesh.indices)),
    )?;
    let mut pipeline = Pipeline {
        topology: Topology::TriangleListWithAdjacency,
        depth_stencil: DepthStencilState {
            depth_compare: CompareFunction::Less,
            depth_write: false,
            ..DepthStencilState::default()
        },
        ..Pipeline::default()
    };
    pipeline.targets[0].blend = Some(BlendState::ALPHA);
    let fins = device.draw_geometry(
        &mut targets,
        &pipeline,
        &FinVs(vs),
        &FinGs {
            eye,
            view_projection: vp,
            length: 0.16,
            strands: 140.0,
        },
        &FurFs { lit },
        &Draw::new(&verts).indexed(Indices::U32(&adjacency)),
    )?;
    drop(targets);
    Ok(DemoFrame {
        image: color,
        passes: vec![("surface".into(), base), ("fins (adjacency)".into(), fins)],
    })
}
