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

/// Geometry program: one triangle with adjacency in, a fin (a 4-vertex strip) out per
/// silhouette edge.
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

impl FinGs {
    /// Whether triangle (a, b, c), counter-clockwise, faces the eye.
    #[inline]
    pub fn faces_eye(&self, a: Vec3, b: Vec3, c: Vec3) -> bool {
        (b - a).cross(c - a).dot(self.eye - a) > 0.0
    }
}

impl GeometryShader for FinGs {
    type In = Surface;
    type Out = FinVarying;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 12;
    fn shade(&self, t: &GeometryInput<Surface>, out: &mut GeometryEmitter<FinVarying>) {
        let w = |i: usize| t.vertex(i).varyings.world;
        if !self.faces_eye(w(0), w(1), w(2)) {
            return;
        }
        for i in 0..3 {
            let (a, b) = (&t.vertex(i).varyings, &t.vertex((i + 1) % 3).varyings);
            let Some(o) = t.adjacent(i) else { return };
            // The neighbour, wound consistently, is (b, a, o).
            if self.faces_eye(b.world, a.world, o.varyings.world) {
                continue;
            }
            let along = (b.world - a.world).length() * self.strands;
            // Strand phase from the edge's position, so a fin looks the same from both
            // triangles' frames and from frame to frame.
            let u0 =
                hash01((a.world.x * 977.0 + a.world.y * 613.0 + a.world.z * 389.0) as i32 as u32)
                    * 7.0;
            for (end, h) in [(0, 0.0), (1, 0.0), (0, 1.0), (1, 1.0)] {
                let s = [a, b][end];
                let n = s.normal.normalize_or(Vec3::Y);
                let p = s.world + n * (self.length * h);
                let u = u0 + along * end as f32;
                out.emit(VertexOutput::new(
                    self.view_projection * p.extend(1.0),
                    FinVarying {
                        uv: Vec2::new(u, h),
                        world: s.world,
                        normal: s.normal,
                        color: s.color,
                    },
                ));
            }
            out.end_primitive();
        }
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
        let strand = v.uv.x.floor();
        let len = 0.45 + 0.55 * hash01(strand as i32 as u32);
        let h = v.uv.y / len;
        if h >= 1.0 {
            return None;
        }
        let across = (v.uv.x - strand - 0.5).abs() * 2.0;
        let width = 1.0 - h;
        if across > width {
            return None;
        }
        let alpha = (1.0 - across / width.max(1e-3)) * (1.0 - h * h) * 0.95;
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
        &vs,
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
