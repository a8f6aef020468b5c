//! # protok-fx: effects
//!
//! An **effect** is a set of programs plus every pipeline setting they need, written in one
//! file: global **parameters** (typed, with defaults and UI annotations) are how a user
//! controls it; a **technique** is the sequence of **passes** that realises it (an effect
//! may have several, e.g. a cheaper fallback); a **pass** is one trip through the pipeline:
//! programs per stage (by name, from a [`Registry`] of Rust programs), the fixed-function
//! state, the targets it writes and those it reads, and its clears.
//!
//! Effect files are TOML (see [`format`] for the whole grammar). The built-in effects ship
//! in `crates/protok-fx/effects/` and are compiled into the library ([`BUILTIN_EFFECTS`]).
//!
//! ```
//! use protok::Device;
//! use protok_fx::{builtin_effect, Capabilities, EffectRunner, Registry};
//! use protok_scene::{builtin, render::FrameSettings};
//!
//! let registry = Registry::with_builtin();                 // set-up: programs,
//! let effect = builtin_effect("many_lights").unwrap();      // the effect,
//! let mut fx = EffectRunner::new(effect, Some("deferred"), &Capabilities::protok()).unwrap();
//! fx.params_mut().set_str("ambient", "0.1, 0.1, 0.1").unwrap();
//! let scene = builtin::scene("shapes").unwrap();
//! let device = Device::new(0).unwrap();
//! let frame = fx                                            // render loop: per frame
//!     .render(&device, &registry, &scene, &scene.default_camera(),
//!             &FrameSettings { width: 96, height: 54, ssaa: 1 })
//!     .unwrap();
//! let names: Vec<_> = frame.passes.iter().map(|p| p.name.as_str()).collect();
//! assert_eq!(names, ["gbuffer", "lighting", "transparent"]);
//! ```
//!
//! Stage: application, above the pipeline: effects turn a scene into passes of draw calls.
#![warn(missing_docs)]

pub mod effect;
pub mod error;
pub mod format;
pub mod geometry;
pub mod lighting;
pub mod mirror;
pub mod param;
pub mod programs;
pub mod registry;
pub mod run;
pub mod shader;
pub mod texturing;
pub mod variants;

pub use effect::{
    Capabilities, Capability, DrawSource, Effect, Pass, PassView, Repeat, TargetDecl, TargetFormat,
    TargetRef, TargetSize, Technique,
};
pub use error::{Error, Result};
pub use format::{parse_effect, FileIncludes, IncludeSource};
pub use param::{ParamDecl, ParamType, ParamValue, Params, Ui};
pub use registry::{
    FragmentProgram, GeometryLayout, GeometryProgram, GeometryStage, Input, PassDraw, ProgramInfo,
    Registry, VertexContext, VertexProgram, VertexStage,
};
pub use run::{named_texture, EffectRunner, Frame, PassReport, TargetView};

use std::path::{Path, PathBuf};

/// The built-in effects: (name, file name, text).
pub const BUILTIN_EFFECTS: &[(&str, &str, &str)] = &[
    (
        "standard",
        "standard.fx.toml",
        include_str!("../effects/standard.fx.toml"),
    ),
    (
        "phong",
        "phong.fx.toml",
        include_str!("../effects/phong.fx.toml"),
    ),
    (
        "blinn_phong",
        "blinn_phong.fx.toml",
        include_str!("../effects/blinn_phong.fx.toml"),
    ),
    (
        "gooch",
        "gooch.fx.toml",
        include_str!("../effects/gooch.fx.toml"),
    ),
    (
        "many_lights",
        "many_lights.fx.toml",
        include_str!("../effects/many_lights.fx.toml"),
    ),
    (
        "shadows",
        "shadows.fx.toml",
        include_str!("../effects/shadows.fx.toml"),
    ),
    (
        "mirror",
        "mirror.fx.toml",
        include_str!("../effects/mirror.fx.toml"),
    ),
    (
        "billboards",
        "billboards.fx.toml",
        include_str!("../effects/billboards.fx.toml"),
    ),
    (
        "geometry",
        "geometry.fx.toml",
        include_str!("../effects/geometry.fx.toml"),
    ),
];

/// The built-in include files: (file name, text).
pub const BUILTIN_INCLUDES: &[(&str, &str)] = &[
    (
        "phong_light.fxh.toml",
        include_str!("../effects/phong_light.fxh.toml"),
    ),
    (
        "surface.fxh.toml",
        include_str!("../effects/surface.fxh.toml"),
    ),
    (
        "shaders/phong.wgsl",
        include_str!("../effects/shaders/phong.wgsl"),
    ),
    (
        "shaders/gooch.wgsl",
        include_str!("../effects/shaders/gooch.wgsl"),
    ),
];

/// Includes of the built-in effects, from [`BUILTIN_INCLUDES`].
pub struct BuiltinIncludes;

impl IncludeSource for BuiltinIncludes {
    fn load(&self, _from: &Path, name: &str) -> Result<(PathBuf, String)> {
        BUILTIN_INCLUDES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, t)| (PathBuf::from("effects").join(n), t.to_string()))
            .ok_or_else(|| Error::Io {
                file: PathBuf::from("effects").join(name),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "no such built-in include",
                ),
            })
    }
}

/// Names of the built-in effects.
pub fn builtin_effect_names() -> Vec<String> {
    BUILTIN_EFFECTS
        .iter()
        .map(|(n, _, _)| n.to_string())
        .collect()
}

/// A built-in effect, checked against the built-in programs.
pub fn builtin_effect(name: &str) -> Result<Effect> {
    builtin_effect_with(name, &Registry::with_builtin())
}

/// A built-in effect, checked against `registry`.
pub fn builtin_effect_with(name: &str, registry: &Registry) -> Result<Effect> {
    let (_, file, text) = BUILTIN_EFFECTS
        .iter()
        .find(|(n, _, _)| *n == name)
        .ok_or_else(|| Error::UnknownEffect {
            name: name.to_string(),
            valid: builtin_effect_names(),
        })?;
    parse_effect(
        text,
        &PathBuf::from("effects").join(file),
        registry,
        &BuiltinIncludes,
    )
}

/// An effect file from disk (includes relative to it).
pub fn load_effect(path: impl AsRef<Path>, registry: &Registry) -> Result<Effect> {
    load_effect_with(path, registry, &FileIncludes)
}

/// [`load_effect`] with includes from `includes` (a viewer records what it reads, to watch
/// it). The file is checked as [`load_effect`] checks it before it is read.
pub fn load_effect_with(
    path: impl AsRef<Path>,
    registry: &Registry,
    includes: &dyn IncludeSource,
) -> Result<Effect> {
    let path = path.as_ref();
    check_effect_file(path)?;
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_effect(&text, path, registry, includes)
}

/// Effect files (and their includes) are text of a few kilobytes: anything larger than
/// [`MAX_EFFECT_FILE_BYTES`], or not a regular file, is refused before it is read.
pub(crate) fn check_effect_file(path: &Path) -> Result<()> {
    let limits = protok::Limits {
        max_allocation: MAX_EFFECT_FILE_BYTES,
        ..protok::Limits::DEFAULT
    };
    limits.check_file(path).map(drop).map_err(|e| {
        // The message names the file already: only the reason goes into the source.
        let why = e.without_path();
        let why = why
            .strip_prefix("cannot read: ")
            .unwrap_or(&why)
            .to_string();
        Error::Io {
            file: path.to_path_buf(),
            source: std::io::Error::other(why),
        }
    })
}

/// The largest effect file (or included file) protok reads: 4 MiB.
pub const MAX_EFFECT_FILE_BYTES: u64 = 4 << 20;

/// A built-in effect by name, or an effect file when `name` is a path to one (it ends
/// in `.toml` or names an existing file).
pub fn find_effect(name: &str, registry: &Registry) -> Result<Effect> {
    if name.ends_with(".toml") || Path::new(name).is_file() {
        load_effect(name, registry)
    } else {
        builtin_effect_with(name, registry)
    }
}
