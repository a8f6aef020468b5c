//! Fractal geometry grown by stream output: a Sierpinski tetrahedron. Each tetrahedron is a
//! point (its centre) with a size; one pass draws the current point buffer through a
//! geometry program that replaces every tetrahedron by its four half-size corner copies, and
//! stream output captures the result into the other buffer (rasterizer off). After `n`
//! passes there are `4^n` tetrahedra; a last draw expands each point into its four faces.
//!
//! ```
//! use protok::Device;
//! use protok_fx::geometry::fractal::{grow, Tetrahedron};
//! let device = Device::new(1).unwrap();
//! let (level3, _) = grow(&device, Tetrahedron::UNIT, 3).unwrap();
//! assert_eq!(level3.len(), 64);
//! ```
use super::{frame_targets, view_projection, DemoFrame, Lit, Surface};
use crate::Result;
use protok::glam::{Mat4, Vec3};
use protok::*;

/// One tetrahedron: its centre and the distance from the centre to its vertices along each
/// axis (its vertices are `centre + size * CORNERS[i]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tetrahedron {
    /// Centre.
    pub centre: Vec3,
    /// Half the side of the cube the tetrahedron is inscribed in.
    pub size: f32,
}

/// The corners of the regular tetrahedron inscribed in the cube `[-1, 1]^3`.
pub const CORNERS: [Vec3; 4] = [
    Vec3::new(1.0, 1.0, 1.0),
    Vec3::new(1.0, -1.0, -1.0),
    Vec3::new(-1.0, 1.0, -1.0),
    Vec3::new(-1.0, -1.0, 1.0),
];

impl Tetrahedron {
    /// The level-0 tetrahedron: centred at the origin, inscribed in `[-1, 1]^3`.
    pub const UNIT: Tetrahedron = Tetrahedron {
        centre: Vec3::ZERO,
        size: 1.0,
    };
    /// Its four corner copies of half size (the Sierpinski rule), in corner order.
    pub fn children(&self) -> [Tetrahedron; 4] {
        CORNERS.map(|c| Tetrahedron {
            centre: self.centre + c * (self.size * 0.5),
            size: self.size * 0.5,
        })
    }
}

/// Vertex program: a tetrahedron as a point (centre, w = 1) carrying its size.
pub struct TetraVs;

impl VertexShader for TetraVs {
    type Vertex = Tetrahedron;
    type Varyings = f32;
    #[inline]
    fn shade(&self, t: &Tetrahedron, _: VertexIds) -> VertexOutput<f32> {
        VertexOutput::new(t.centre.extend(1.0), t.size)
    }
}

/// Geometry program of a growth pass: one tetrahedron (point) in, its four children out.
pub struct Subdivide;

impl GeometryShader for Subdivide {
    type In = f32;
    type Out = f32;
    const OUTPUT: GeometryOutput = GeometryOutput::Points;
    const MAX_VERTICES: usize = 4;
    fn shade(&self, p: &GeometryInput<f32>, out: &mut GeometryEmitter<f32>) {
        let v = p.vertex(0);
        let t = Tetrahedron {
            centre: v.position.truncate(),
            size: v.varyings,
        };
        for c in t.children() {
            out.emit(VertexOutput::new(c.centre.extend(1.0), c.size));
        }
    }
}

/// Grows `levels` generations from `seed` by stream-output passes; returns the last
/// generation and the statistics of each pass.
pub fn grow(
    device: &Device,
    seed: Tetrahedron,
    levels: u32,
) -> Result<(Vec<Tetrahedron>, Vec<DrawStats>)> {
    let cap = 4usize.saturating_pow(levels);
    let mut a = StreamBuffer::with_contents(&[seed], cap)?;
    let mut b = StreamBuffer::new(cap)?;
    let pipeline = Pipeline {
        topology: Topology::PointList,
        ..Pipeline::default()
    };
    let mut stats = Vec::new();
    for _ in 0..levels {
        b.clear();
        let mut so = StreamOutput::new().buffer(&mut b, |o: &VertexOutput<f32>| Tetrahedron {
            centre: o.position.truncate(),
            size: o.varyings,
        });
        stats.push(device.stream_out_geometry(
            &pipeline,
            &TetraVs,
            &Subdivide,
            &a.draw(),
            &mut so,
        )?);
        drop(so);
        std::mem::swap(&mut a, &mut b);
    }
    Ok((a.vertices().to_vec(), stats))
}

/// Geometry program of the draw: a tetrahedron (point) in, its four faces out (one 3-vertex
/// strip each, flat normals, counter-clockwise from outside), coloured by position.
pub struct TetraFaces {
    /// World to clip.
    pub view_projection: Mat4,
}

impl GeometryShader for TetraFaces {
    type In = f32;
    type Out = Surface;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 12;
    fn shade(&self, p: &GeometryInput<f32>, out: &mut GeometryEmitter<Surface>) {
        let v = p.vertex(0);
        let (c, s) = (v.position.truncate(), v.varyings);
        let corner = |i: usize| c + CORNERS[i] * s;
        let color = Vec3::new(0.35, 0.45, 0.9)
            .lerp(Vec3::new(1.0, 0.6, 0.2), (c.y * 0.5 + 0.5).clamp(0.0, 1.0));
        for skip in 0..4 {
            let mut f = [(skip + 1) % 4, (skip + 2) % 4, (skip + 3) % 4];
            let n = (corner(f[1]) - corner(f[0])).cross(corner(f[2]) - corner(f[0]));
            // Wind every face counter-clockwise seen from outside (away from the skipped
            // vertex).
            if n.dot(corner(f[0]) - corner(skip)) < 0.0 {
                f.swap(1, 2);
            }
            let n = (corner(f[1]) - corner(f[0])).cross(corner(f[2]) - corner(f[0]));
            for i in f {
                let world = corner(i);
                out.emit(VertexOutput::new(
                    self.view_projection * world.extend(1.0),
                    Surface {
                        world,
                        normal: n,
                        color,
                    },
                ));
            }
            out.end_primitive();
        }
    }
}

/// The gallery picture: six generations (4,096 tetrahedra, 16,384 faces).
pub fn demo(device: &Device, width: u32, height: u32) -> Result<DemoFrame> {
    let (tetras, grow_stats) = grow(device, Tetrahedron::UNIT, 6)?;
    let eye = Vec3::new(2.6, 1.7, 3.2);
    let vp = view_projection(eye, Vec3::new(0.0, -0.1, 0.0), width, height);
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.06, 0.06, 0.07))?;
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    let draw = device.draw_geometry(
        &mut targets,
        &Pipeline {
            topology: Topology::PointList,
            depth_stencil: DepthStencilState::LESS_WRITE,
            raster: RasterState {
                cull: CullMode::Back,
                ..RasterState::default()
            },
            ..Pipeline::default()
        },
        &TetraVs,
        &TetraFaces {
            view_projection: vp,
        },
        &Lit::new(eye),
        &Draw::new(&tetras),
    )?;
    drop(targets);
    let mut passes: Vec<(String, DrawStats)> = grow_stats
        .into_iter()
        .enumerate()
        .map(|(i, s)| (format!("grow {}", i + 1), s))
        .collect();
    passes.push(("faces".into(), draw));
    Ok(DemoFrame {
        image: color,
        passes,
    })
}
