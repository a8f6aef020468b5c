//! "True" displacement mapping in the geometry stage, beside vertex-stage displacement.
//!
//! Vertex-stage displacement moves each vertex of the mesh along its normal by the height
//! texture, sampled at an explicit level of detail: it can only move the vertices the mesh
//! has, so a coarse mesh keeps a coarse silhouette. The geometry program [`TrueDisplacement`]
//! first subdivides every triangle into `N x N` smaller ones (a barycentric lattice emitted as
//! `N` triangle strips), then displaces the new vertices the same way: the detail of the
//! height texture appears in the geometry itself, visible at grazing angles and on the
//! silhouette. Both shade with the normal of the displaced surface (`S_u x S_v`, with
//! `S = P + h N` and the height's derivatives by central differences).
//!
//! ```
//! use protok::Device;
//! let frame = protok_fx::geometry::displacement::demo(&Device::new(1).unwrap(), 64, 32).unwrap();
//! let (gs, vs) = (&frame.passes[1].1, &frame.passes[0].1);
//! assert_eq!(gs.geometry_primitives, vs.primitives_in * 64); // 8 x 8 per triangle
//! ```
use super::{frame_targets, view_projection, DemoFrame, Lit, Surface};
use crate::Result;
use protok::glam::{Mat4, Vec2, Vec3};
use protok::*;

/// A vertex with texture coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UvVertex {
    /// Position (world).
    pub position: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Texture coordinates of the height texture.
    pub uv: Vec2,
}

/// The height field: a texture (red channel), its sampler and the world height of 1.0.
#[derive(Clone, Copy)]
pub struct HeightField<'a> {
    /// The height texture.
    pub texture: &'a Texture,
    /// How it is sampled (explicit level 0).
    pub sampler: Sampler,
    /// World units per unit of height.
    pub scale: f32,
}

impl HeightField<'_> {
    /// The height at `uv`, in world units.
    #[inline]
    pub fn height(&self, uv: Vec2) -> f32 {
        self.sampler.sample_level(self.texture, uv, 0.0).x * self.scale
    }
    /// The displaced point and its normal, for a surface point `p` with unit normal `n` and
    /// surface derivatives `pu = dP/du`, `pv = dP/dv`.
    #[inline]
    pub fn displace(&self, p: Vec3, n: Vec3, uv: Vec2, pu: Vec3, pv: Vec3) -> (Vec3, Vec3) {
        let h = self.height(uv);
        let e = 1.0 / self.texture.width().max(1) as f32;
        let hu =
            (self.height(uv + Vec2::new(e, 0.0)) - self.height(uv - Vec2::new(e, 0.0))) / (2.0 * e);
        let hv =
            (self.height(uv + Vec2::new(0.0, e)) - self.height(uv - Vec2::new(0.0, e))) / (2.0 * e);
        let mut normal = (pu + n * hu).cross(pv + n * hv);
        if normal.dot(n) < 0.0 {
            normal = -normal;
        }
        (p + n * h, normal)
    }
}

/// A colour by height, from the valleys to the peaks.
#[inline]
fn height_color(h: f32) -> Vec3 {
    Vec3::new(0.25, 0.42, 0.2).lerp(Vec3::new(0.75, 0.7, 0.62), h.clamp(0.0, 1.0))
}

/// Vertex program: displacement in the vertex stage (the mesh's vertices only).
pub struct DisplaceVs<'a> {
    /// The height field.
    pub field: HeightField<'a>,
    /// World to clip.
    pub view_projection: Mat4,
    /// `dP/du` and `dP/dv` of the mesh (constant on a plane).
    pub derivatives: (Vec3, Vec3),
}

impl VertexShader for DisplaceVs<'_> {
    type Vertex = UvVertex;
    type Varyings = Surface;
    fn shade(&self, v: &UvVertex, _: VertexIds) -> VertexOutput<Surface> {
        let (pu, pv) = self.derivatives;
        let (world, normal) = self.field.displace(v.position, v.normal, v.uv, pu, pv);
        VertexOutput::new(
            self.view_projection * world.extend(1.0),
            Surface {
                world,
                normal,
                color: height_color((world.y - v.position.y) / self.field.scale),
            },
        )
    }
}

/// What the geometry stage reads per vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct SurfaceUv {
    /// World position.
    pub world: Vec3,
    /// Normal.
    pub normal: Vec3,
    /// Height-texture coordinates.
    pub uv: Vec2,
}

/// Vertex program before the geometry stage: the vertex as it is.
pub struct PlainVs;

impl VertexShader for PlainVs {
    type Vertex = UvVertex;
    type Varyings = SurfaceUv;
    fn shade(&self, v: &UvVertex, _: VertexIds) -> VertexOutput<SurfaceUv> {
        VertexOutput::new(
            v.position.extend(1.0),
            SurfaceUv {
                world: v.position,
                normal: v.normal,
                uv: v.uv,
            },
        )
    }
}

/// Geometry program: each triangle subdivided into `N x N` triangles, the new vertices
/// displaced by the height field.
pub struct TrueDisplacement<'a, const N: usize> {
    /// The height field.
    pub field: HeightField<'a>,
    /// World to clip.
    pub view_projection: Mat4,
}

impl<const N: usize> GeometryShader for TrueDisplacement<'_, N> {
    type In = SurfaceUv;
    type Out = Surface;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    /// `N` strips of `2 (N - j) + 1` vertices.
    const MAX_VERTICES: usize = N * N + 2 * N;
    fn shade(&self, t: &GeometryInput<SurfaceUv>, out: &mut GeometryEmitter<Surface>) {
        let [a, b, c] = [0, 1, 2].map(|i| t.vertex(i).varyings);
        // dP/du and dP/dv of the triangle, from its positions and u,v.
        let (e1, e2) = (b.world - a.world, c.world - a.world);
        let (d1, d2) = (b.uv - a.uv, c.uv - a.uv);
        let det = d1.x * d2.y - d2.x * d1.y;
        let (pu, pv) = if det.abs() > 1e-12 {
            ((e1 * d2.y - e2 * d1.y) / det, (e2 * d1.x - e1 * d2.x) / det)
        } else {
            (e1, e2)
        };
        let n = N as f32;
        // Lattice point: `i` steps towards b, `j` towards c; strip `i` runs between rows
        // `i` and `i + 1`, so its first triangle (i, 0), (i + 1, 0), (i, 1) keeps the
        // winding of (a, b, c).
        let point = |i: usize, j: usize| {
            let (wb, wc) = (i as f32 / n, j as f32 / n);
            let wa = 1.0 - wb - wc;
            let world = a.world * wa + b.world * wb + c.world * wc;
            let normal = (a.normal * wa + b.normal * wb + c.normal * wc).normalize_or(Vec3::Y);
            let uv = a.uv * wa + b.uv * wb + c.uv * wc;
            let (p, nn) = self.field.displace(world, normal, uv, pu, pv);
            VertexOutput::new(
                self.view_projection * p.extend(1.0),
                Surface {
                    world: p,
                    normal: nn,
                    color: height_color((p - world).dot(normal) / self.field.scale),
                },
            )
        };
        for i in 0..N {
            for j in 0..N - i {
                out.emit(point(i, j));
                out.emit(point(i + 1, j));
            }
            out.emit(point(i, N - i));
            out.end_primitive();
        }
    }
}

/// A `size` x `size` height texture (R32Float): tiling fractal value noise of 4 octaves,
/// stretched to span [0, 1].
pub fn height_texture(size: u32, seed: u32) -> Result<Texture> {
    let h = protok_scene::textures::value_noise(size, 4, seed);
    let (lo, hi) = h
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let range = (hi - lo).max(f32::EPSILON);
    let bytes: Vec<u8> = h
        .iter()
        .flat_map(|v| ((v - lo) / range).to_le_bytes())
        .collect();
    Ok(Texture::new(size, size, ColorFormat::R32Float, bytes)?)
}

/// A square grid in the xz plane (y = 0, normal +y) of `cells` x `cells` cells, `size` on a
/// side, u along +x and v along +z over [0, 1]; triangles counter-clockwise from above.
pub fn grid(size: f32, cells: u32) -> (Vec<UvVertex>, Vec<u32>) {
    let mesh = protok_scene::procedural::plane(size, cells);
    let verts = mesh
        .positions
        .iter()
        .zip(&mesh.uvs)
        .map(|(&position, &uv)| UvVertex {
            position,
            normal: Vec3::Y,
            uv,
        })
        .collect();
    (verts, mesh.indices)
}

/// The gallery picture: a coarse 8x8 grid seen at a grazing angle, displaced in the vertex
/// stage (left) and by the geometry stage after 8x8 subdivision (right).
pub fn demo(device: &Device, width: u32, height: u32) -> Result<DemoFrame> {
    let texture = height_texture(256, 11)?;
    let field = HeightField {
        texture: &texture,
        sampler: Sampler::default(),
        scale: 0.45,
    };
    let size = 2.0;
    let (verts, indices) = grid(size, 8);
    let eye = Vec3::new(0.0, 1.0, 2.1);
    let half = (width / 2).max(1);
    let vp = view_projection(eye, Vec3::new(0.0, 0.05, 0.0), half, height);
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.55, 0.65, 0.8))?;
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    let lit = Lit::new(eye);
    let viewport = |x: u32| Viewport {
        x: x as f32,
        y: 0.0,
        width: half as f32,
        height: height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let mut pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        viewport: Some(viewport(0)),
        ..Pipeline::default()
    };
    let draw = Draw::new(&verts).indexed(Indices::U32(&indices));
    let vertex_stage = device.draw(
        &mut targets,
        &pipeline,
        &DisplaceVs {
            field,
            view_projection: vp,
            derivatives: (Vec3::X * size, Vec3::Z * size),
        },
        &lit,
        &draw,
    )?;
    pipeline.viewport = Some(viewport(width - half));
    let geometry_stage = device.draw_geometry(
        &mut targets,
        &pipeline,
        &PlainVs,
        &TrueDisplacement::<8> {
            field,
            view_projection: vp,
        },
        &lit,
        &draw,
    )?;
    drop(targets);
    Ok(DemoFrame {
        image: color,
        passes: vec![
            ("vertex-stage displacement".into(), vertex_stage),
            ("geometry-stage displacement (8x8)".into(), geometry_stage),
        ],
    })
}
