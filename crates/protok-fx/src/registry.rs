//! The program registry: Rust vertex, geometry and fragment programs by name, so effect files
//! can name them. Users register their own next to the built-in ones.
//!
//! A vertex program is a factory that makes a [`VertexStage`] per draw (from the instance's
//! matrices and the effect's parameters). A fragment program is a function that builds its
//! concrete `FragmentShader` from the draw's context and hands it to [`PassDraw::draw`]: the
//! fragment shader stays monomorphised (inlined into the rasterizer), the vertex stage is
//! called through one virtual call per vertex. A geometry program is a factory of a
//! [`GeometryStage`] (one virtual call per primitive) with its output layout
//! ([`GeometryLayout`]); a pass that names one draws its meshes through the geometry stage,
//! as triangle lists with adjacency when the program asks for it.
use crate::param::{ParamType, Params};
use crate::{Error, Result};
use glam::{Mat3, Mat4, Vec3, Vec4};
use protok::{
    ColorTarget, DepthStencilTarget, Device, Draw, DrawStats, FragmentShader, GeometryEmitter,
    GeometryInput, GeometryOutput, GeometryShader, Indices, Pipeline, RenderTargets, Texture,
    Topology, VertexIds, VertexOutput, VertexShader,
};
use protok_scene::render::{StdVaryings, StdVertex};
use protok_scene::scene::Material;
use std::collections::BTreeMap;
use std::sync::Arc;

use crate::lighting::Light;
use crate::variants::VariantCache;

/// What a program declares about itself: shown by `protok effects` and checked when an
/// effect is loaded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProgramInfo {
    /// A sentence for listings.
    pub description: String,
    /// The effect parameters it reads, with their types.
    pub params: Vec<(String, ParamType)>,
    /// How many input targets it samples.
    pub inputs: usize,
    /// How many colour targets it writes (fragment programs).
    pub outputs: usize,
}

impl ProgramInfo {
    /// A description with no parameters, no inputs and one output.
    pub fn new(description: &str) -> ProgramInfo {
        ProgramInfo {
            description: description.to_string(),
            outputs: 1,
            ..ProgramInfo::default()
        }
    }
    /// Adds a parameter read by the program.
    pub fn param(mut self, name: &str, ty: ParamType) -> ProgramInfo {
        self.params.push((name.to_string(), ty));
        self
    }
    /// Sets the number of input targets.
    pub fn inputs(mut self, n: usize) -> ProgramInfo {
        self.inputs = n;
        self
    }
    /// Sets the number of colour outputs.
    pub fn outputs(mut self, n: usize) -> ProgramInfo {
        self.outputs = n;
        self
    }
}

/// A vertex program made for one draw: standard vertices in, standard varyings out.
pub trait VertexStage: Sync {
    /// Shades one vertex.
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings>;
}

/// What a vertex program is made from.
#[derive(Clone, Copy, Debug)]
pub struct VertexContext<'a> {
    /// Object to world.
    pub world: Mat4,
    /// Inverse transpose of `world`'s upper 3x3.
    pub normal_matrix: Mat3,
    /// World to view.
    pub view: Mat4,
    /// World to clip.
    pub view_projection: Mat4,
    /// Eye position (world).
    pub eye: Vec3,
    /// The effect's parameters.
    pub params: &'a Params,
    /// The scene's lights (sorted: directional, point, spot).
    pub lights: &'a [Light],
    /// The material of the instance.
    pub material: &'a Material,
    /// Seconds of animation time.
    pub time: f32,
    /// The scene's bounds (min, max), for fitting light frusta.
    pub scene_bounds: (Vec3, Vec3),
    /// The shadow view of this repetition of a `for_each = "shadow_view"` pass.
    pub shadow_view: Option<crate::programs::shadow::ShadowView>,
    /// The billboard set of a `draw = "billboards"` draw.
    pub billboards: Option<&'a protok_scene::scene::BillboardSet>,
    /// The pass draws the scene mirrored (`view = "mirror"`): `world` includes a
    /// reflection, so world-space triangles are wound the other way (geometry programs that
    /// judge facing by winding flip their test).
    pub mirrored: bool,
}

/// A geometry program made for one draw: standard varyings in and out.
pub trait GeometryStage: Sync {
    /// Processes one primitive (see [`protok::GeometryShader::shade`]).
    fn shade(&self, prim: &GeometryInput<StdVaryings>, out: &mut GeometryEmitter<StdVaryings>);
}

/// The output layout of a registered geometry program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GeometryLayout {
    /// What it emits.
    pub output: GeometryOutput,
    /// The most vertices one invocation emits.
    pub max_vertices: usize,
    /// Whether it reads adjacent vertices: meshes are then drawn as triangle lists with
    /// adjacency (built once per mesh by [`protok::triangle_adjacency`]).
    pub adjacency: bool,
}

type MakeVertex = dyn Fn(&VertexContext) -> Box<dyn VertexStage> + Send + Sync;
type MakeGeometry = dyn Fn(&VertexContext) -> Box<dyn GeometryStage> + Send + Sync;

/// A registered geometry program.
pub struct GeometryProgram {
    /// What it declares.
    pub info: ProgramInfo,
    /// Its output layout.
    pub layout: GeometryLayout,
    make: Arc<MakeGeometry>,
}

impl GeometryProgram {
    /// Makes the program's stage for one draw.
    pub fn make(&self, c: &VertexContext) -> Box<dyn GeometryStage> {
        (self.make)(c)
    }
}
type RunFragment = dyn Fn(&mut PassDraw) -> Result<DrawStats> + Send + Sync;

/// A registered vertex program.
pub struct VertexProgram {
    /// What it declares.
    pub info: ProgramInfo,
    make: Arc<MakeVertex>,
}

/// A registered fragment program.
pub struct FragmentProgram {
    /// What it declares.
    pub info: ProgramInfo,
    run: Arc<RunFragment>,
}

impl FragmentProgram {
    /// Runs the program for one draw.
    pub fn run(&self, d: &mut PassDraw) -> Result<DrawStats> {
        (self.run)(d)
    }
}

impl VertexProgram {
    /// Makes the program's stage for one draw.
    pub fn make(&self, c: &VertexContext) -> Box<dyn VertexStage> {
        (self.make)(c)
    }
}

/// Programs by name.
///
/// ```
/// use protok_fx::{Registry, ProgramInfo, ParamType};
/// use protok_fx::programs::SolidColor;
/// let mut r = Registry::with_builtin();
/// r.register_fragment(
///     "tint",
///     ProgramInfo::new("a constant colour").param("tint", ParamType::Color),
///     |d| {
///         let color = d.params.vec4("tint");
///         d.draw(&SolidColor { color })
///     },
/// );
/// assert!(r.fragment_names().contains(&"tint".to_string()));
/// ```
#[derive(Default)]
pub struct Registry {
    vertex: BTreeMap<String, VertexProgram>,
    geometry: BTreeMap<String, GeometryProgram>,
    fragment: BTreeMap<String, FragmentProgram>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Registry {
        Registry::default()
    }
    /// The built-in programs ([`crate::programs`]).
    pub fn with_builtin() -> Registry {
        let mut r = Registry::new();
        crate::programs::register(&mut r);
        r
    }
    /// Registers (or replaces) a vertex program.
    pub fn register_vertex<S: VertexStage + 'static>(
        &mut self,
        name: &str,
        info: ProgramInfo,
        make: impl Fn(&VertexContext) -> S + Send + Sync + 'static,
    ) {
        self.vertex.insert(
            name.to_string(),
            VertexProgram {
                info,
                make: Arc::new(move |c| Box::new(make(c))),
            },
        );
    }
    /// Registers (or replaces) a fragment program.
    pub fn register_fragment(
        &mut self,
        name: &str,
        info: ProgramInfo,
        run: impl Fn(&mut PassDraw) -> Result<DrawStats> + Send + Sync + 'static,
    ) {
        self.fragment.insert(
            name.to_string(),
            FragmentProgram {
                info,
                run: Arc::new(run),
            },
        );
    }
    /// Registers (or replaces) a geometry program.
    pub fn register_geometry<S: GeometryStage + 'static>(
        &mut self,
        name: &str,
        info: ProgramInfo,
        layout: GeometryLayout,
        make: impl Fn(&VertexContext) -> S + Send + Sync + 'static,
    ) {
        self.geometry.insert(
            name.to_string(),
            GeometryProgram {
                info,
                layout,
                make: Arc::new(move |c| Box::new(make(c))),
            },
        );
    }
    /// A geometry program.
    pub fn geometry_program(&self, name: &str) -> Option<&GeometryProgram> {
        self.geometry.get(name)
    }
    /// Names of the geometry programs, sorted.
    pub fn geometry_names(&self) -> Vec<String> {
        self.geometry.keys().cloned().collect()
    }
    /// A vertex program.
    pub fn vertex_program(&self, name: &str) -> Option<&VertexProgram> {
        self.vertex.get(name)
    }
    /// A fragment program.
    pub fn fragment_program(&self, name: &str) -> Option<&FragmentProgram> {
        self.fragment.get(name)
    }
    /// Names of the vertex programs, sorted.
    pub fn vertex_names(&self) -> Vec<String> {
        self.vertex.keys().cloned().collect()
    }
    /// Names of the fragment programs, sorted.
    pub fn fragment_names(&self) -> Vec<String> {
        self.fragment.keys().cloned().collect()
    }
}

/// A target a program samples.
#[derive(Clone, Copy)]
pub enum Input<'a> {
    /// A colour target.
    Color(&'a ColorTarget),
    /// A depth(-stencil) target.
    Depth(&'a DepthStencilTarget),
}

/// The calling convention of `VertexShader` around a [`VertexStage`].
struct DynVs<'a>(&'a dyn VertexStage);

impl VertexShader for DynVs<'_> {
    type Vertex = StdVertex;
    type Varyings = StdVaryings;
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        self.0.shade(v, ids)
    }
}

/// The calling convention of `GeometryShader` around a [`GeometryStage`] and its layout.
struct DynGs<'a>(&'a dyn GeometryStage, GeometryLayout);

impl GeometryShader for DynGs<'_> {
    type In = StdVaryings;
    type Out = StdVaryings;
    // The layout is read at run time through the methods below.
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 0;
    #[inline]
    fn shade(&self, prim: &GeometryInput<StdVaryings>, out: &mut GeometryEmitter<StdVaryings>) {
        self.0.shade(prim, out)
    }
    fn output(&self) -> GeometryOutput {
        self.1.output
    }
    fn max_vertices(&self) -> usize {
        self.1.max_vertices
    }
}

/// One draw of a pass as a fragment program sees it: the effect's parameters and textures,
/// the material, lights and camera, the input targets, and [`PassDraw::draw`].
pub struct PassDraw<'a, 'b> {
    /// The device.
    pub device: &'a Device,
    /// The pass's name.
    pub pass: &'a str,
    /// The effect's parameters.
    pub params: &'a Params,
    /// Texture parameters, resolved.
    pub textures: &'a BTreeMap<String, Arc<Texture>>,
    /// The instance's material (the default material for full-screen draws).
    pub material: &'a Material,
    /// The material's index in the scene (`usize::MAX` for full-screen draws).
    pub material_index: usize,
    /// The scene's lights, sorted: directional, point, spot.
    pub lights: &'a [Light],
    /// The light of this repetition of a `for_each = "light"` pass.
    pub light: Option<usize>,
    /// Eye position (world).
    pub eye: Vec3,
    /// World to clip.
    pub view_projection: Mat4,
    /// Seconds of animation time.
    pub time: f32,
    /// The scene's background colour.
    pub background: Vec4,
    /// The scene's bounds (min, max).
    pub scene_bounds: (Vec3, Vec3),
    /// The targets the pass reads, in slot order.
    pub inputs: &'a [Input<'a>],
    /// Übershader variant selection, cached per material.
    pub variants: &'a mut VariantCache,
    pub(crate) targets: &'a mut RenderTargets<'b>,
    pub(crate) pipeline: &'a Pipeline,
    pub(crate) vs: &'a dyn VertexStage,
    /// The pass's geometry program and its layout.
    pub(crate) gs: Option<(&'a dyn GeometryStage, GeometryLayout)>,
    /// `indices` form a triangle list with adjacency (built for the geometry program).
    pub(crate) adjacency: bool,
    pub(crate) vertices: &'a [StdVertex],
    pub(crate) indices: &'a [u32],
    pub(crate) instances: u32,
}

impl<'a> PassDraw<'a, '_> {
    /// Draws the pass's geometry with fragment shader `fs`.
    pub fn draw<FS: FragmentShader<Varyings = StdVaryings>>(
        &mut self,
        fs: &FS,
    ) -> Result<DrawStats> {
        let draw = Draw::new(self.vertices)
            .indexed(Indices::U32(self.indices))
            .instances(self.instances);
        let vs = DynVs(self.vs);
        Ok(match self.gs {
            None => self
                .device
                .draw(self.targets, self.pipeline, &vs, fs, &draw)?,
            Some((gs, layout)) => {
                let mut pipeline = *self.pipeline;
                if self.adjacency && pipeline.topology == Topology::TriangleList {
                    pipeline.topology = Topology::TriangleListWithAdjacency;
                }
                self.device.draw_geometry(
                    self.targets,
                    &pipeline,
                    &vs,
                    &DynGs(gs, layout),
                    fs,
                    &draw,
                )?
            }
        })
    }

    /// The colour target in input slot `i`.
    pub fn color_input(&self, i: usize) -> Result<&'a ColorTarget> {
        match self.inputs.get(i) {
            Some(Input::Color(c)) => Ok(c),
            _ => Err(Error::Program {
                pass: self.pass.to_string(),
                program: String::new(),
                why: format!("input slot {i} is not a colour target"),
            }),
        }
    }

    /// The depth target in input slot `i`.
    pub fn depth_input(&self, i: usize) -> Result<&'a DepthStencilTarget> {
        match self.inputs.get(i) {
            Some(Input::Depth(d)) => Ok(d),
            _ => Err(Error::Program {
                pass: self.pass.to_string(),
                program: String::new(),
                why: format!("input slot {i} is not a depth target"),
            }),
        }
    }

    /// A texture parameter, resolved.
    pub fn texture(&self, param: &str) -> Result<&'a Arc<Texture>> {
        self.textures.get(param).ok_or_else(|| Error::Program {
            pass: self.pass.to_string(),
            program: String::new(),
            why: format!("texture parameter `{param}` is not declared"),
        })
    }
}
