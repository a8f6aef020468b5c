//! Run-time programs in effect files: `[[shader]]` modules of WGSL or GLSL whose entry points
//! become the effect's own vertex and fragment programs, next to the registered Rust ones.
//!
//! ```toml
//! [[shader]]
//! name = "phong_wgsl"        # passes name its programs "phong_wgsl.fs_main", or "phong_wgsl"
//! file = "phong.wgsl"        # relative to the effect file; or code = '''...''' embedded
//! language = "wgsl"          # wgsl or glsl (default: from the extension, .vert/.frag are glsl)
//! stage = "fragment"         # glsl only (default: from .vert/.frag)
//! ```
//!
//! Binding model (checked when the effect loads):
//! - uniform fields by name: the effect's parameters (`bool` parameters into `u32`, `i32` or
//!   `f32` fields, as WGSL uniforms hold no `bool`; colours into `vec3` or `vec4`), and the
//!   built-ins of [`VERTEX_BUILTINS`] and [`FRAGMENT_BUILTINS`];
//! - textures by name: texture parameters, `base_color_texture` and `normal_texture` (the
//!   material's, or white / a flat normal when it has none), `input0`, `input1`, ... (the
//!   pass's input targets); samplers by name: sampler parameters, `base_color_sampler`,
//!   `normal_sampler`;
//! - vertex inputs by location from [`protok_scene::render::StdVertex`] (0 position, 1 normal,
//!   2 tangent, 3 uv0, 4 uv1, 5 colour); varyings by location in
//!   [`protok_scene::render::StdVaryings`] (0 world position, 1 normal, 2 tangent, 3 uv0,
//!   4 uv1, 5 colour), so WGSL and Rust stages mix; fragment outputs by location are the
//!   pass's colour targets.
//!
//! Geometry programs stay in Rust (naga has no geometry stage): a pass may pair a registered
//! geometry program with run-time vertex and fragment programs.
use crate::param::{ParamDecl, ParamType, ParamValue, Params};
use crate::registry::{Input, PassDraw, ProgramInfo, Registry, VertexContext, VertexStage};
use crate::{Error, Result};
use glam::Vec4;
use protok::{
    ColorFormat, DrawStats, Sampler, Texture, Varyings, VertexIds, VertexOutput, VertexShader,
};
use protok_scene::render::{StdVaryings, StdVertex};
use protok_scene::scene::Material;
use protok_shader::{
    Bindings, FieldType, Program, ProgramFs, ProgramVs, ShaderModule, Stage, TextureRef,
};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

const MAT4: FieldType = FieldType::Matrix {
    columns: 4,
    rows: 4,
};

/// Uniform fields a run-time vertex program may read besides the effect's parameters.
pub const VERTEX_BUILTINS: &[(&str, FieldType)] = &[
    ("world", MAT4),
    (
        "normal_matrix",
        FieldType::Matrix {
            columns: 3,
            rows: 3,
        },
    ),
    ("view", MAT4),
    ("view_projection", MAT4),
    ("eye", FieldType::Float(3)),
    ("time", FieldType::Float(1)),
    ("base_color", FieldType::Float(4)),
];

/// Uniform fields a run-time fragment program may read besides the effect's parameters.
pub const FRAGMENT_BUILTINS: &[(&str, FieldType)] = &[
    ("eye", FieldType::Float(3)),
    ("view_projection", MAT4),
    ("time", FieldType::Float(1)),
    ("background", FieldType::Float(4)),
    ("base_color", FieldType::Float(4)),
    ("metallic", FieldType::Float(1)),
    ("roughness", FieldType::Float(1)),
    ("emissive", FieldType::Float(3)),
    ("normal_scale", FieldType::Float(1)),
    ("base_color_uv_scale", FieldType::Float(2)),
    ("base_color_uv_offset", FieldType::Float(2)),
    ("base_color_uv_rotation", FieldType::Float(1)),
    ("has_base_color_texture", FieldType::Uint(1)),
    ("has_normal_texture", FieldType::Uint(1)),
];

/// The effect's own programs, from its `[[shader]]` modules.
#[derive(Clone, Default)]
pub struct EffectPrograms {
    registry: Arc<Registry>,
    /// The shader files read (for watching), beside the effect file.
    pub files: Vec<PathBuf>,
}

impl std::fmt::Debug for EffectPrograms {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EffectPrograms")
            .field("vertex", &self.registry.vertex_names())
            .field("fragment", &self.registry.fragment_names())
            .field("files", &self.files)
            .finish()
    }
}

impl PartialEq for EffectPrograms {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.registry, &other.registry)
            || (self.registry.vertex_names() == other.registry.vertex_names()
                && self.registry.fragment_names() == other.registry.fragment_names()
                && self.files == other.files)
    }
}

impl EffectPrograms {
    /// The programs as a registry (looked up before the global one).
    pub fn registry(&self) -> &Registry {
        &self.registry
    }
    pub(crate) fn new(registry: Registry, files: Vec<PathBuf>) -> EffectPrograms {
        EffectPrograms {
            registry: Arc::new(registry),
            files,
        }
    }
}

/// Whether a parameter of type `p` can fill a uniform field of type `f`.
fn fits(p: ParamType, f: FieldType) -> bool {
    use FieldType as F;
    matches!(
        (p, f),
        (ParamType::Float, F::Float(1))
            | (ParamType::Int, F::Int(1) | F::Uint(1) | F::Float(1))
            | (
                ParamType::Bool,
                F::Bool(1) | F::Int(1) | F::Uint(1) | F::Float(1)
            )
            | (ParamType::Vec2, F::Float(2))
            | (ParamType::Vec3, F::Float(3))
            | (ParamType::Vec4, F::Float(4))
            | (ParamType::Color, F::Float(3) | F::Float(4))
            | (
                ParamType::Mat4,
                F::Matrix {
                    columns: 4,
                    rows: 4
                }
            )
    )
}

/// Checks a program's bindings against the effect's parameters and the built-ins; returns
/// what the registry records of it. `Err` carries the message.
pub(crate) fn check_program(
    p: &Arc<Program>,
    params: &[ParamDecl],
    describe: String,
) -> std::result::Result<ProgramInfo, String> {
    let builtins = match p.stage() {
        Stage::Vertex => VERTEX_BUILTINS,
        Stage::Fragment => FRAGMENT_BUILTINS,
    };
    let mut info = ProgramInfo::new(&describe).outputs(p.color_outputs());
    for u in p.uniforms().iter().filter(|u| u.used) {
        if let Some((_, t)) = builtins.iter().find(|(n, _)| *n == u.name) {
            if *t != u.ty {
                return Err(format!(
                    "uniform `{}` is a {}; the built-in is a {}",
                    u.name,
                    u.ty.wgsl(),
                    t.wgsl()
                ));
            }
            continue;
        }
        match params.iter().find(|d| d.name == u.name) {
            Some(d) if fits(d.ty, u.ty) => info = info.param(&u.name, d.ty),
            Some(d) => {
                return Err(format!(
                    "uniform `{}` is a {}; parameter `{}` is a {}",
                    u.name,
                    u.ty.wgsl(),
                    d.name,
                    d.ty.name()
                ))
            }
            None => {
                let mut valid: Vec<&str> = builtins.iter().map(|(n, _)| *n).collect();
                valid.extend(
                    params
                        .iter()
                        .filter(|d| !matches!(d.ty, ParamType::Texture | ParamType::Sampler))
                        .map(|d| d.name.as_str()),
                );
                return Err(format!(
                    "uniform `{}` is neither a parameter nor a built-in; those are: {}",
                    u.name,
                    valid.join(", ")
                ));
            }
        }
    }
    let mut inputs = 0;
    for t in p.textures() {
        if p.stage() == Stage::Vertex {
            return Err(format!(
                "texture `{}`: run-time vertex programs in effects sample no textures",
                t.name
            ));
        }
        if let Some(i) = t
            .name
            .strip_prefix("input")
            .and_then(|i| i.parse::<usize>().ok())
        {
            inputs = inputs.max(i + 1);
            continue;
        }
        if matches!(t.name.as_str(), "base_color_texture" | "normal_texture") {
            continue;
        }
        match params.iter().find(|d| d.name == t.name) {
            Some(d) if d.ty == ParamType::Texture => info = info.param(&t.name, d.ty),
            _ => {
                return Err(format!(
                    "texture `{}` is neither a texture parameter, base_color_texture, normal_texture nor inputN",
                    t.name
                ))
            }
        }
    }
    for s in p.samplers() {
        if matches!(s.name.as_str(), "base_color_sampler" | "normal_sampler") {
            continue;
        }
        match params.iter().find(|d| d.name == s.name) {
            Some(d) if d.ty == ParamType::Sampler => info = info.param(&s.name, d.ty),
            _ => {
                return Err(format!(
                    "sampler `{}` is neither a sampler parameter, base_color_sampler nor normal_sampler",
                    s.name
                ))
            }
        }
    }
    if p.stage() == Stage::Fragment && p.color_outputs() > protok::MAX_COLOR_TARGETS {
        return Err(format!(
            "writes {} colour targets; at most {}",
            p.color_outputs(),
            protok::MAX_COLOR_TARGETS
        ));
    }
    // The locations against the standard vertex and varyings.
    let b = Bindings::new(p);
    let located = match p.stage() {
        Stage::Vertex => ProgramVs::<StdVertex, StdVaryings>::new(b).map(drop),
        Stage::Fragment => Ok(()),
    };
    located.map_err(|e| e.to_string())?;
    if p.stage() == Stage::Fragment {
        for (l, n) in p.input_locations() {
            match StdVaryings::LAYOUT.get(l as usize) {
                Some(&(_, m)) if n <= m => {}
                _ => {
                    return Err(format!(
                        "@location({l}) with {n} components does not fit the standard varyings (0 world vec3, 1 normal vec3, 2 tangent vec4, 3 uv0 vec2, 4 uv1 vec2, 5 color vec4)"
                    ))
                }
            }
        }
    }
    Ok(info)
}

fn set_param(
    b: &mut Bindings,
    name: &str,
    v: &ParamValue,
    ty: FieldType,
) -> protok_shader::Result<()> {
    match v {
        ParamValue::Float(x) => b.set_floats(name, &[*x]),
        ParamValue::Int(i) => b.set_ints(name, &[*i]),
        ParamValue::Bool(x) => b.set_bools(name, &[*x]),
        ParamValue::Vec2(x) => b.set_floats(name, &x.to_array()),
        ParamValue::Vec3(x) => b.set_floats(name, &x.to_array()),
        ParamValue::Vec4(x) => b.set_floats(name, &x.to_array()),
        ParamValue::Color(c) if ty.components() == 3 => {
            b.set_floats(name, &c.truncate().to_array())
        }
        ParamValue::Color(c) => b.set_floats(name, &c.to_array()),
        ParamValue::Mat4(m) => b.set_floats(name, &m.to_cols_array()),
        ParamValue::Texture(_) | ParamValue::Sampler(_) => Ok(()),
    }
}

/// Sets every uniform field: a built-in from `builtin`, else the parameter of its name.
fn set_uniforms(
    b: &mut Bindings,
    params: &Params,
    builtin: impl Fn(&str) -> Option<Vec<f32>>,
) -> protok_shader::Result<()> {
    let fields: Vec<(String, FieldType)> = b
        .program()
        .uniforms()
        .iter()
        .map(|u| (u.name.clone(), u.ty))
        .collect();
    for (name, ty) in fields {
        if let Some(v) = builtin(&name) {
            b.set_floats(&name, &v)?;
        } else if let Some(v) = params.get(&name) {
            set_param(b, &name, v, ty)?;
        }
    }
    Ok(())
}

/// A run-time vertex program made for one draw.
struct ShaderVs(Option<ProgramVs<'static, StdVertex, StdVaryings>>);

impl VertexStage for ShaderVs {
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        match &self.0 {
            Some(p) => p.shade(v, ids),
            // Not reached: the bindings were checked when the effect loaded. A vertex at
            // w = 0 is clipped away.
            None => VertexOutput::new(Vec4::ZERO, StdVaryings::default()),
        }
    }
}

fn make_vertex(p: &Arc<Program>, c: &VertexContext) -> ShaderVs {
    let mut b = Bindings::new(p);
    let set = set_uniforms(&mut b, c.params, |name| {
        Some(match name {
            "world" => c.world.to_cols_array().to_vec(),
            "normal_matrix" => c.normal_matrix.to_cols_array().to_vec(),
            "view" => c.view.to_cols_array().to_vec(),
            "view_projection" => c.view_projection.to_cols_array().to_vec(),
            "eye" => c.eye.to_array().to_vec(),
            "time" => vec![c.time],
            "base_color" => c.material.base_color.to_array().to_vec(),
            _ => return None,
        })
    });
    ShaderVs(set.ok().and_then(|_| ProgramVs::new(b).ok()))
}

fn white() -> &'static Texture {
    static WHITE: OnceLock<Texture> = OnceLock::new();
    WHITE.get_or_init(|| {
        Texture::new(1, 1, ColorFormat::Rgba8Unorm, vec![255; 4]).expect("a 1x1 texture")
    })
}

fn flat_normal() -> &'static Texture {
    static FLAT: OnceLock<Texture> = OnceLock::new();
    FLAT.get_or_init(|| {
        Texture::new(1, 1, ColorFormat::Rgba8Unorm, vec![128, 128, 255, 255])
            .expect("a 1x1 texture")
    })
}

fn fragment_builtin(d: &PassDraw, m: &Material, name: &str) -> Option<Vec<f32>> {
    let uv = m.base_color_texture.as_ref().map(|t| t.transform);
    Some(match name {
        "eye" => d.eye.to_array().to_vec(),
        "view_projection" => d.view_projection.to_cols_array().to_vec(),
        "time" => vec![d.time],
        "background" => d.background.to_array().to_vec(),
        "base_color" => m.base_color.to_array().to_vec(),
        "metallic" => vec![m.metallic],
        "roughness" => vec![m.roughness],
        "emissive" => m.emissive.to_array().to_vec(),
        "normal_scale" => vec![m.normal_texture.as_ref().map_or(1.0, |(_, s)| *s)],
        "base_color_uv_scale" => uv.map_or(vec![1.0, 1.0], |t| t.scale.to_array().to_vec()),
        "base_color_uv_offset" => uv.map_or(vec![0.0, 0.0], |t| t.offset.to_array().to_vec()),
        "base_color_uv_rotation" => vec![uv.map_or(0.0, |t| t.rotation)],
        "has_base_color_texture" => vec![uv.map_or(0.0, |_| 1.0)],
        "has_normal_texture" => vec![m.normal_texture.as_ref().map_or(0.0, |_| 1.0)],
        _ => return None,
    })
}

fn run_fragment(p: &Arc<Program>, name: &str, d: &mut PassDraw) -> Result<DrawStats> {
    let fail = |why: String| Error::Program {
        pass: d.pass.to_string(),
        program: name.to_string(),
        why,
    };
    let m = d.material;
    let mut b = Bindings::new(p);
    set_uniforms(&mut b, d.params, |n| fragment_builtin(d, m, n))
        .map_err(|e| fail(e.to_string()))?;
    let textures: Vec<String> = p.textures().iter().map(|t| t.name.clone()).collect();
    for t in &textures {
        let r = match t.as_str() {
            "base_color_texture" => TextureRef::Texture(
                m.base_color_texture
                    .as_ref()
                    .map_or(white(), |t| &*t.texture),
            ),
            "normal_texture" => TextureRef::Texture(
                m.normal_texture
                    .as_ref()
                    .map_or(flat_normal(), |(t, _)| &*t.texture),
            ),
            other => match other
                .strip_prefix("input")
                .and_then(|i| i.parse::<usize>().ok())
            {
                Some(i) => match d.inputs.get(i) {
                    Some(Input::Color(c)) => TextureRef::Color(c),
                    Some(Input::Depth(z)) => TextureRef::Depth(z),
                    None => {
                        return Err(fail(format!(
                            "texture `{other}`: the pass binds {} inputs",
                            d.inputs.len()
                        )))
                    }
                },
                None => TextureRef::Texture(&**d.texture(other)?),
            },
        };
        b.bind_texture(t, r).map_err(|e| fail(e.to_string()))?;
    }
    let samplers: Vec<String> = p.samplers().iter().map(|s| s.name.clone()).collect();
    for s in &samplers {
        let v = match s.as_str() {
            "base_color_sampler" => m
                .base_color_texture
                .as_ref()
                .map_or(Sampler::TRILINEAR, |t| t.sampler),
            "normal_sampler" => m
                .normal_texture
                .as_ref()
                .map_or(Sampler::TRILINEAR, |(t, _)| t.sampler),
            other => d.params.sampler(other),
        };
        b.bind_sampler(s, v).map_err(|e| fail(e.to_string()))?;
    }
    fn draw<const N: usize, const D: bool>(
        b: Bindings,
        d: &mut PassDraw,
        fail: impl Fn(String) -> Error,
    ) -> Result<DrawStats> {
        let fs = ProgramFs::<StdVaryings, N, D>::new(b).map_err(|e| fail(e.to_string()))?;
        d.draw(&fs)
    }
    // Two instantiations of the pipeline (with and without a depth output): the bound
    // targets decide how many of the colours are written, and each instantiation compiles
    // the whole rasterizer once more.
    if p.writes_depth() {
        draw::<{ protok::MAX_COLOR_TARGETS }, true>(b, d, fail)
    } else {
        draw::<{ protok::MAX_COLOR_TARGETS }, false>(b, d, fail)
    }
}

/// Registers `program` (entry `entry` of module `module`) under its names in `r`.
pub(crate) fn register(
    r: &mut Registry,
    names: &[String],
    program: Arc<Program>,
    info: ProgramInfo,
) {
    for name in names {
        let p = program.clone();
        match program.stage() {
            Stage::Vertex => r.register_vertex(name, info.clone(), move |c: &VertexContext| {
                make_vertex(&p, c)
            }),
            Stage::Fragment => {
                let n = name.clone();
                r.register_fragment(name, info.clone(), move |d| run_fragment(&p, &n, d))
            }
        }
    }
}

/// Parses `source`; a located error becomes `(offset in source, message)`.
pub(crate) fn parse(
    origin: &str,
    source: &str,
    language: protok_shader::Language,
) -> std::result::Result<ShaderModule, (usize, String)> {
    ShaderModule::parse(origin, source, language).map_err(|e| match e {
        protok_shader::Error::Source {
            offset, message, ..
        } => (offset, message),
        other => (0, other.to_string()),
    })
}
