//! What an effect is once loaded: parameters, render targets, techniques and their passes.
use crate::param::{ParamDecl, Params};
use crate::{Error, Result};
use glam::Vec4;
use protok::{ColorFormat, DepthFormat, Pipeline};
use std::path::PathBuf;

/// What a technique may need from the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Capability {
    /// A geometry stage (primitives in, zero or more out).
    Geometry,
    /// Stream output (capture of pre-raster outputs).
    StreamOutput,
    /// Several colour targets written by one pass.
    MultipleRenderTargets,
    /// Floating-point render targets.
    FloatTargets,
    /// Cube-map textures.
    CubeMaps,
    /// Volume textures.
    Textures3d,
}

impl Capability {
    /// Every capability with its name in effect files.
    pub const ALL: [(Capability, &'static str); 6] = [
        (Capability::Geometry, "geometry"),
        (Capability::StreamOutput, "stream_output"),
        (Capability::MultipleRenderTargets, "mrt"),
        (Capability::FloatTargets, "float_targets"),
        (Capability::CubeMaps, "cube_maps"),
        (Capability::Textures3d, "textures_3d"),
    ];
    /// The name used in effect files.
    pub fn name(self) -> &'static str {
        Capability::ALL
            .iter()
            .find(|(c, _)| *c == self)
            .map(|(_, n)| *n)
            .unwrap_or("?")
    }
    /// The capability of a name.
    pub fn from_name(n: &str) -> Option<Capability> {
        Capability::ALL
            .iter()
            .find(|(_, m)| *m == n)
            .map(|(c, _)| *c)
    }
}

/// A set of capabilities: what a pipeline offers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Capabilities(pub Vec<Capability>);

impl Capabilities {
    /// What this build of protok offers.
    pub fn protok() -> Capabilities {
        Capabilities(vec![
            Capability::Geometry,
            Capability::StreamOutput,
            Capability::MultipleRenderTargets,
            Capability::FloatTargets,
            Capability::CubeMaps,
            Capability::Textures3d,
        ])
    }
    /// Whether `c` is offered.
    pub fn has(&self, c: Capability) -> bool {
        self.0.contains(&c)
    }
}

/// A render target that passes write and later passes read.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetDecl {
    /// Its name (passes refer to it).
    pub name: String,
    /// Colour or depth, and the format.
    pub format: TargetFormat,
    /// Its size.
    pub size: TargetSize,
}

/// A target's format.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetFormat {
    /// A colour target.
    Color(ColorFormat),
    /// A depth(-stencil) target.
    Depth(DepthFormat),
}

/// A target's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetSize {
    /// The frame's size times a scale.
    Frame(f32),
    /// A fixed size.
    Fixed(u32, u32),
}

impl TargetSize {
    /// The size in pixels for a frame of `w` x `h`.
    pub fn resolve(self, w: u32, h: u32) -> (u32, u32) {
        match self {
            TargetSize::Frame(s) => (
                ((w as f32 * s).round() as u32).max(1),
                ((h as f32 * s).round() as u32).max(1),
            ),
            TargetSize::Fixed(a, b) => (a, b),
        }
    }
}

/// A target a pass binds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TargetRef {
    /// The frame's colour (linear, RGBA32F).
    Frame,
    /// The frame's depth buffer (D32F with stencil: D32FloatS8Uint).
    FrameDepth,
    /// A declared target (index into [`Effect::targets`]).
    Named(usize),
}

/// What a pass draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawSource {
    /// Every instance of the scene: opaque and masked first, then blended back to front.
    Scene,
    /// Opaque and masked instances only.
    Opaque,
    /// Blended instances only, back to front.
    Blended,
    /// One triangle covering the targets (post-processing, deferred lighting).
    Fullscreen,
    /// The scene's mirrors only: instances whose material name starts with `mirror`.
    Mirrors,
    /// The scene's billboard sets, one instanced draw of quads per set (the vertex program
    /// turns each quad toward the camera: `billboard`).
    Billboards,
}

/// From where a pass sees the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassView {
    /// The camera.
    Camera,
    /// The camera, with the scene mirrored about the scene's first mirror
    /// ([`crate::mirror`]): geometry and lights transformed by the mirror matrix, a user
    /// clip plane that removes what lies behind the mirror, front-face winding flipped, and
    /// the mirrors themselves left out.
    Mirror,
}

/// How often a pass runs per frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Repeat {
    /// Once.
    Once,
    /// Once per light of the scene (multi-pass lighting); programs see the light's index.
    PerLight,
    /// Once per shadow view ([`crate::programs::shadow::shadow_views`]: one per directional
    /// or spot light, six per point light), each into its tile of the pass's depth target;
    /// vertex programs see the view.
    PerShadowView,
}

/// One trip through the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Pass {
    /// Its name.
    pub name: String,
    /// The vertex program (registry name).
    pub vertex: String,
    /// The geometry program (registry name), if the pass has a geometry stage.
    pub geometry: Option<String>,
    /// The fragment program (registry name); `None` = depth only.
    pub fragment: Option<String>,
    /// What is drawn.
    pub draw: DrawSource,
    /// How often.
    pub repeat: Repeat,
    /// From where.
    pub view: PassView,
    /// Leave the scene's mirrors out of a scene, opaque or blended draw.
    pub skip_mirrors: bool,
    /// The fixed-function state.
    pub state: Pipeline,
    /// Cull back faces unless the material is double-sided (instead of `state`'s cull).
    pub cull_from_material: bool,
    /// Blend as the material's alpha mode asks (instead of `state`'s blend).
    pub blend_from_material: bool,
    /// Colour targets written, MRT slot order.
    pub color: Vec<TargetRef>,
    /// Depth target (`None` = no depth buffer).
    pub depth: Option<TargetRef>,
    /// Targets read by the programs, in slot order.
    pub inputs: Vec<TargetRef>,
    /// Clear of the colour targets before the pass.
    pub clear_color: Option<Vec4>,
    /// Clear of the depth target before the pass.
    pub clear_depth: Option<f32>,
    /// Clear of the stencil before the pass.
    pub clear_stencil: Option<u8>,
}

/// A sequence of passes that realises the effect.
#[derive(Clone, Debug, PartialEq)]
pub struct Technique {
    /// Its name.
    pub name: String,
    /// A sentence for listings.
    pub description: String,
    /// Capabilities it needs.
    pub requires: Vec<Capability>,
    /// The passes, in order.
    pub passes: Vec<Pass>,
}

/// An effect: parameters, targets and techniques, loaded once and run per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// Its name.
    pub name: String,
    /// A sentence for listings.
    pub description: String,
    /// The file it came from.
    pub file: PathBuf,
    /// Parameters (includes first, then the file's own, in order).
    pub params: Vec<ParamDecl>,
    /// Render targets besides the frame.
    pub targets: Vec<TargetDecl>,
    /// Techniques, preferred first.
    pub techniques: Vec<Technique>,
    /// Its own programs, from its `[[shader]]` modules.
    pub programs: crate::shader::EffectPrograms,
}

impl Effect {
    /// Fresh parameter values (the defaults).
    pub fn params(&self) -> Params {
        Params::new(&self.name, &self.params)
    }

    /// Chooses a technique: the one named (an error when it does not exist or needs what
    /// `caps` lacks), or else the first whose requirements `caps` meets (the fallback
    /// order of the file).
    ///
    /// ```
    /// use protok_fx::{builtin_effect, Capabilities};
    /// let fx = builtin_effect("many_lights").unwrap();
    /// let t = fx.technique(Some("deferred"), &Capabilities::protok()).unwrap();
    /// assert_eq!(t.passes[0].name, "gbuffer");
    /// assert!(fx.technique(Some("nope"), &Capabilities::protok()).is_err());
    /// ```
    pub fn technique(&self, name: Option<&str>, caps: &Capabilities) -> Result<&Technique> {
        let missing = |t: &Technique| t.requires.iter().copied().find(|c| !caps.has(*c));
        if let Some(n) = name {
            let t = self
                .techniques
                .iter()
                .find(|t| t.name == n)
                .ok_or_else(|| Error::UnknownTechnique {
                    effect: self.name.clone(),
                    name: n.to_string(),
                    valid: self.techniques.iter().map(|t| t.name.clone()).collect(),
                })?;
            return match missing(t) {
                Some(c) => Err(Error::Unsupported {
                    effect: self.name.clone(),
                    technique: t.name.clone(),
                    missing: c.name().to_string(),
                }),
                None => Ok(t),
            };
        }
        if let Some(t) = self.techniques.iter().find(|t| missing(t).is_none()) {
            return Ok(t);
        }
        let last = self.techniques.last();
        Err(Error::Unsupported {
            effect: self.name.clone(),
            technique: last.map(|t| t.name.clone()).unwrap_or_default(),
            missing: last
                .and_then(missing)
                .map(|c| c.name().to_string())
                .unwrap_or_default(),
        })
    }
}
