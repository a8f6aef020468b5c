//! The geometry stage and stream output at work: demonstrations, each a small renderer with
//! its own programs, that produce the gallery's pictures (and the examples' PNGs).
//!
//! - [`particles`]: a particle system advanced every frame by a vertex program whose output
//!   stream output captures (no CPU update), drawn by a geometry program that expands each
//!   point into a camera-facing quad of its own size and shape;
//! - [`fins`]: fur fins extruded on the silhouette edges of a mesh, found through triangle
//!   adjacency (one adjacent face toward the camera, the other away);
//! - [`fractal`]: a Sierpinski tetrahedron grown by repeated stream-output passes (each pass
//!   turns every tetrahedron into four), expanded into faces by a geometry program;
//! - [`displacement`]: "true" displacement mapping: triangles subdivided in the geometry stage
//!   and displaced by a height texture, beside vertex-stage displacement of the same coarse
//!   mesh, which can only move the vertices it has.
//!
//! ```
//! use protok::Device;
//! let device = Device::new(0).unwrap();
//! let frame = protok_fx::geometry::render_demo("fractal", &device, 96, 64).unwrap();
//! assert_eq!(frame.image.width(), 96);
//! assert!(frame.passes.iter().any(|(name, _)| name == "grow 1"));
//! ```
//!
//! Stage: application programs on the geometry stage (see `protok::geometry`) and stream
//! output (`protok::stream`).
use crate::{Error, Result};
use protok::glam::{Mat4, Vec3, Vec4};
use protok::*;

pub mod displacement;
pub mod fins;
pub mod fractal;
pub mod particles;

/// The demonstrations: (name, what the picture shows).
pub const DEMOS: &[(&str, &str)] = &[
    (
        "particles",
        "a fountain of particles advanced by stream output every frame (no CPU update), each point expanded by the geometry stage into a camera-facing quad of its own size and shape (disc, ring, star)",
    ),
    (
        "fins",
        "fur fins extruded on the silhouette edges of a torus, found through triangle adjacency: one adjacent face toward the camera, the other away",
    ),
    (
        "fractal",
        "a Sierpinski tetrahedron grown by six stream-output passes (each turns every tetrahedron into four), expanded into faces by the geometry stage",
    ),
    (
        "displacement",
        "left: vertex-stage displacement of a coarse 8x8 grid (only its 81 vertices move); right: the geometry stage subdivides each triangle 8x8 and displaces the new vertices by the height texture",
    ),
];

/// A demonstration's picture and what each of its passes did.
pub struct DemoFrame {
    /// The picture (sRGB RGBA8).
    pub image: ColorTarget,
    /// Each pass: its name and its draw statistics.
    pub passes: Vec<(String, DrawStats)>,
}

/// Renders demonstration `name` (one of [`DEMOS`]) at `width` x `height`.
pub fn render_demo(name: &str, device: &Device, width: u32, height: u32) -> Result<DemoFrame> {
    match name {
        "particles" => particles::demo(device, width, height),
        "fins" => fins::demo(device, width, height),
        "fractal" => fractal::demo(device, width, height),
        "displacement" => displacement::demo(device, width, height),
        _ => Err(Error::Program {
            pass: "-".into(),
            program: name.into(),
            why: format!(
                "no such geometry demonstration; the demonstrations are: {}",
                DEMOS.iter().map(|d| d.0).collect::<Vec<_>>().join(", ")
            ),
        }),
    }
}

/// A colour target and depth buffer cleared for a demonstration.
pub(crate) fn frame_targets(
    width: u32,
    height: u32,
    clear: Vec3,
) -> Result<(ColorTarget, DepthStencilTarget)> {
    let mut c = ColorTarget::new(width, height, ColorFormat::Rgba8Srgb)?;
    c.clear(clear.extend(1.0));
    let mut d = DepthStencilTarget::new(width, height, DepthFormat::D32Float)?;
    d.clear_depth(1.0);
    Ok((c, d))
}

/// A perspective view-projection for a target of `width` x `height`.
pub(crate) fn view_projection(eye: Vec3, target: Vec3, width: u32, height: u32) -> Mat4 {
    let aspect = width as f32 / height.max(1) as f32;
    Mat4::perspective_rh(0.8, aspect, 0.05, 100.0) * Mat4::look_at_rh(eye, target, Vec3::Y)
}

/// A lit surface point: world position, normal and base colour (linear).
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct Surface {
    /// World-space position.
    pub world: Vec3,
    /// World-space normal (not necessarily unit length).
    pub normal: Vec3,
    /// Base colour (linear RGB).
    pub color: Vec3,
}

/// A mesh vertex: position and normal.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshVertex {
    /// Object-space position.
    pub position: Vec3,
    /// Object-space normal.
    pub normal: Vec3,
}

/// Interleaves a mesh's positions and normals.
pub fn mesh_vertices(mesh: &protok_scene::mesh::Mesh) -> Vec<MeshVertex> {
    mesh.positions
        .iter()
        .enumerate()
        .map(|(i, &position)| MeshVertex {
            position,
            normal: mesh.normals.get(i).copied().unwrap_or(Vec3::Y),
        })
        .collect()
}

/// Vertex program: model and view-projection transforms, one colour.
pub struct MeshVs {
    /// Object to world.
    pub model: Mat4,
    /// World to clip.
    pub view_projection: Mat4,
    /// Base colour.
    pub color: Vec3,
}

impl VertexShader for MeshVs {
    type Vertex = MeshVertex;
    type Varyings = Surface;
    fn shade(&self, v: &MeshVertex, _: VertexIds) -> VertexOutput<Surface> {
        let world = self.model.transform_point3(v.position);
        VertexOutput::new(
            self.view_projection * world.extend(1.0),
            Surface {
                world,
                normal: self.model.transform_vector3(v.normal),
                color: self.color,
            },
        )
    }
}

/// Fragment program: a directional light, Lambert diffuse plus a Blinn-Phong highlight, two
/// sided.
pub struct Lit {
    /// Eye position (world).
    pub eye: Vec3,
    /// Unit direction towards the light.
    pub light: Vec3,
    /// Constant light, as a fraction of the base colour.
    pub ambient: f32,
    /// Highlight strength.
    pub specular: f32,
}

impl Lit {
    /// The demonstrations' light, for an eye at `eye`.
    pub fn new(eye: Vec3) -> Self {
        Lit {
            eye,
            light: Vec3::new(0.5, 0.8, 0.35).normalize(),
            ambient: 0.18,
            specular: 0.25,
        }
    }
    /// The lit colour of a surface point.
    #[inline]
    pub fn shade_point(&self, s: &Surface, front: bool) -> Vec3 {
        let mut n = s.normal.normalize_or(Vec3::Y);
        if !front {
            n = -n;
        }
        let v = (self.eye - s.world).normalize_or(Vec3::Z);
        let (diffuse, spec) = crate::lighting::blinn_phong_terms(n, v, self.light, 40.0);
        s.color * (self.ambient + (1.0 - self.ambient) * diffuse)
            + Vec3::splat(spec * self.specular)
    }
}

impl FragmentShader for Lit {
    type Varyings = Surface;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<Surface>) -> Option<Vec4> {
        Some(self.shade_point(f.varyings(), f.front_facing()).extend(1.0))
    }
}

/// A deterministic hash of an integer to [0, 1).
#[inline]
pub fn hash01(mut x: u32) -> f32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    (x >> 8) as f32 / (1u32 << 24) as f32
}
