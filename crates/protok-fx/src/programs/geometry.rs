//! Built-in geometry programs for effect files (standard varyings in and out):
//!
//! - `fins`: fur fins on silhouette edges, found through adjacency (the pass draws meshes as
//!   triangle lists with adjacency); `uv1 = (strand coordinate, height)` for the `fur`
//!   fragment program;
//! - `explode`: every triangle pushed along its face normal by `explode` world units;
//! - `normals`: one line per vertex along its normal, `normal_length` long (a debug view).
use crate::param::ParamType;
use crate::registry::{
    GeometryLayout, GeometryStage, PassDraw, ProgramInfo, Registry, VertexContext,
};
use crate::Result;
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{
    DrawStats, Fragment, FragmentShader, GeometryEmitter, GeometryInput, GeometryOutput,
    VertexOutput,
};
use protok_scene::render::StdVaryings;

impl crate::geometry::fins::FinVertex for StdVaryings {
    fn world(&self) -> Vec3 {
        self.world
    }
    fn normal(&self) -> Vec3 {
        self.normal
    }
    fn fin(&self, uv: Vec2) -> Self {
        StdVaryings { uv1: uv, ..*self }
    }
}

/// The `fins` geometry program ([`crate::geometry::fins::emit_fins`] on standard varyings,
/// fin coordinates in `uv1`).
pub struct FinsStage {
    /// Eye (world).
    pub eye: Vec3,
    /// World to clip.
    pub view_projection: Mat4,
    /// Fin height (world units).
    pub length: f32,
    /// Strands per world unit.
    pub strands: f32,
    /// Positions are mirrored (windings reversed).
    pub mirrored: bool,
}

impl GeometryStage for FinsStage {
    fn shade(&self, t: &GeometryInput<StdVaryings>, out: &mut GeometryEmitter<StdVaryings>) {
        crate::geometry::fins::emit_fins(
            t,
            self.eye,
            self.view_projection,
            self.length,
            self.strands,
            self.mirrored,
            out,
        );
    }
}

/// The `explode` geometry program.
pub struct ExplodeStage {
    /// World to clip.
    pub view_projection: Mat4,
    /// Distance along the face normal (negated for mirrored positions, whose windings are
    /// reversed, so triangles still move outwards).
    pub distance: f32,
}

impl GeometryStage for ExplodeStage {
    fn shade(&self, t: &GeometryInput<StdVaryings>, out: &mut GeometryEmitter<StdVaryings>) {
        let w = |i: usize| t.vertex(i).varyings.world;
        let n = (w(1) - w(0)).cross(w(2) - w(0)).normalize_or_zero();
        for i in 0..3 {
            let v = t.vertex(i).varyings;
            let p = v.world + n * self.distance;
            out.emit(VertexOutput::new(
                self.view_projection * p.extend(1.0),
                StdVaryings { world: p, ..v },
            ));
        }
    }
}

/// The `normals` geometry program.
pub struct NormalsStage {
    /// World to clip.
    pub view_projection: Mat4,
    /// Line length (world units).
    pub length: f32,
}

impl GeometryStage for NormalsStage {
    fn shade(&self, t: &GeometryInput<StdVaryings>, out: &mut GeometryEmitter<StdVaryings>) {
        for i in 0..t.len() {
            let v = t.vertex(i).varyings;
            let tip = v.world + v.normal.normalize_or_zero() * self.length;
            for (p, c) in [
                (v.world, Vec4::new(1.0, 0.85, 0.1, 1.0)),
                (tip, Vec4::new(1.0, 0.2, 0.1, 1.0)),
            ] {
                out.emit(VertexOutput::new(
                    self.view_projection * p.extend(1.0),
                    StdVaryings {
                        world: p,
                        color: c,
                        ..v
                    },
                ));
            }
            out.end_primitive();
        }
    }
}

/// The `fur` fragment program: strands of random length along `uv1.x`, thinning to their
/// tips at `uv1.y = 1`, in the material's colour, lit by the first light.
pub struct FurFs {
    /// Base colour (linear).
    pub color: Vec3,
    /// Direction towards the light and its radiance.
    pub light: (Vec3, Vec3),
    /// Constant light.
    pub ambient: Vec3,
}

impl FragmentShader for FurFs {
    type Varyings = StdVaryings;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let v = f.varyings();
        let (alpha, h) = crate::geometry::fins::strand_coverage(v.uv1)?;
        let n = v.normal.normalize_or(Vec3::Y);
        let diffuse = 0.5 + 0.5 * n.dot(self.light.0);
        let rgb = self.color * (0.55 + 0.9 * h) * (self.ambient + self.light.1 * diffuse);
        Some(rgb.extend(alpha))
    }
}

fn fur(d: &mut PassDraw) -> Result<DrawStats> {
    let light = d
        .lights
        .first()
        .map(|l| l.incident(d.eye))
        .unwrap_or((Vec3::Y, Vec3::ONE));
    let fs = FurFs {
        color: d.material.base_color.truncate(),
        light,
        ambient: d.params.vec3("ambient"),
    };
    d.draw(&fs)
}

/// Registers the built-in geometry programs and the `fur` fragment program.
pub fn register(r: &mut Registry) {
    r.register_geometry(
        "fins",
        ProgramInfo::new(
            "fur fins on silhouette edges (adjacency: one neighbour faces the eye, the other away)",
        )
        .param("fin_length", ParamType::Float),
        GeometryLayout {
            output: GeometryOutput::TriangleStrip,
            max_vertices: 12,
            adjacency: true,
        },
        |c: &VertexContext| FinsStage {
            eye: c.eye,
            view_projection: c.view_projection,
            length: c.params.float("fin_length"),
            strands: 10.0 / c.params.float("fin_length").max(1e-3),
            mirrored: c.mirrored,
        },
    );
    r.register_geometry(
        "explode",
        ProgramInfo::new("every triangle pushed along its face normal by `explode`")
            .param("explode", ParamType::Float),
        GeometryLayout {
            output: GeometryOutput::TriangleStrip,
            max_vertices: 3,
            adjacency: false,
        },
        |c: &VertexContext| ExplodeStage {
            view_projection: c.view_projection,
            distance: if c.mirrored {
                -c.params.float("explode")
            } else {
                c.params.float("explode")
            },
        },
    );
    r.register_geometry(
        "normals",
        ProgramInfo::new("a line along each vertex normal, `normal_length` long (yellow to red)")
            .param("normal_length", ParamType::Float),
        GeometryLayout {
            output: GeometryOutput::LineStrip,
            max_vertices: 6,
            adjacency: false,
        },
        |c: &VertexContext| NormalsStage {
            view_projection: c.view_projection,
            length: c.params.float("normal_length"),
        },
    );
    r.register_fragment(
        "fur",
        ProgramInfo::new(
            "fur strands on fins (uv1 = strand coordinate, height), the material's colour",
        )
        .param("ambient", ParamType::Color),
        fur,
    );
}
