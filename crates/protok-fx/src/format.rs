//! The effect file format: TOML, after the D3D `.fx` / CgFX idea of parameters, techniques
//! and passes.
//!
//! ```toml
//! include = ["lights.fxh"]          # shared parameter blocks, relative to this file
//!
//! [effect]
//! name = "gooch"
//! description = "Warm toward the light, cool away"
//!
//! [[parameter]]
//! name = "warm"
//! type = "color"                    # float int bool vec2 vec3 vec4 color mat4 texture sampler
//! default = [0.6, 0.6, 0.0]
//! ui = { name = "Warm tone", widget = "color", group = "Tones" }
//!
//! [[target]]                        # render targets besides the frame
//! name = "albedo"
//! format = "rgba16f"                # r8 rgba8 rgba8_srgb r16f rg16f rgba16f r32f rgba32f d32 d24s8 d32s8
//! scale = 1.0                       # of the frame's size, or size = [w, h]
//!
//! [[technique]]
//! name = "main"
//! requires = []                     # geometry stream_output mrt float_targets cube_maps textures_3d
//!
//! [[technique.pass]]
//! name = "shade"
//! vertex = "standard"               # registry names
//! geometry = "fins"                 # optional geometry program (adds `geometry` to requires)
//! fragment = "gooch"
//! draw = "scene"                    # scene opaque blended fullscreen mirrors billboards
//! view = "camera"                   # camera, or mirror: the scene mirrored about its mirror
//! skip_mirrors = false              # leave mirror instances out
//! for_each = "once"                 # once light shadow_view
//! color = ["frame"]                 # targets written (MRT order)
//! depth = "frame"                   # frame, none or a depth target
//! inputs = []                       # targets the programs sample, in slot order
//! clear_color = [0, 0, 0, 1]        # optional clears
//! clear_depth = 1.0
//! depth_test = "less"               # never less equal less_equal greater not_equal greater_equal always off
//! depth_write = true
//! cull = "material"                 # material none back front
//! front_face = "ccw"
//! fill = "solid"                    # solid line point
//! line_width = 1.0
//! blend = "material"                # material none alpha additive premultiplied multiply, or a table
//! write_mask = "rgba"
//! depth_bias = { constant = 0.0, slope = 0.0, clamp = 0.0 }
//! stencil = { compare = "always", pass = "replace", reference = 1 }
//! ```
use crate::effect::*;
use crate::param::{parse_color, parse_sampler, ParamDecl, ParamType, ParamValue, Ui};
use crate::registry::Registry;
use crate::shader::EffectPrograms;
use crate::{Error, Result};
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{
    BlendComponent, BlendFactor, BlendOp, BlendState, ColorFormat, ColorMask, CompareFunction,
    CullMode, DepthBias, DepthFormat, FrontFace, Pipeline, PolygonMode, StencilFace, StencilOp,
    StencilState,
};
use serde::Deserialize;
use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::{Spanned, Value};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDoc {
    #[serde(default)]
    include: Vec<Spanned<String>>,
    effect: Option<Spanned<HeaderDoc>>,
    #[serde(default)]
    parameter: Vec<Spanned<ParamDoc>>,
    #[serde(default)]
    target: Vec<Spanned<TargetDoc>>,
    #[serde(default)]
    technique: Vec<Spanned<TechniqueDoc>>,
    #[serde(default)]
    shader: Vec<Spanned<ShaderDoc>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShaderDoc {
    name: Spanned<String>,
    file: Option<Spanned<String>>,
    code: Option<Spanned<String>>,
    language: Option<Spanned<String>>,
    stage: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HeaderDoc {
    name: String,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamDoc {
    name: Spanned<String>,
    #[serde(rename = "type")]
    ty: Spanned<String>,
    default: Option<Spanned<Value>>,
    #[serde(default)]
    ui: Option<UiDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UiDoc {
    name: Option<String>,
    description: Option<String>,
    min: Option<f32>,
    max: Option<f32>,
    step: Option<f32>,
    widget: Option<Spanned<String>>,
    group: Option<String>,
    #[serde(default)]
    choices: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetDoc {
    name: Spanned<String>,
    format: Spanned<String>,
    scale: Option<Spanned<f32>>,
    size: Option<Spanned<[u32; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TechniqueDoc {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    requires: Vec<Spanned<String>>,
    #[serde(default)]
    pass: Vec<Spanned<PassDoc>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PassDoc {
    name: String,
    vertex: Option<Spanned<String>>,
    geometry: Option<Spanned<String>>,
    fragment: Option<Spanned<String>>,
    draw: Option<Spanned<String>>,
    for_each: Option<Spanned<String>>,
    view: Option<Spanned<String>>,
    skip_mirrors: Option<bool>,
    color: Option<Vec<Spanned<String>>>,
    depth: Option<Spanned<String>>,
    #[serde(default)]
    inputs: Vec<Spanned<String>>,
    clear_color: Option<Spanned<Value>>,
    clear_depth: Option<f32>,
    clear_stencil: Option<u8>,
    depth_test: Option<Spanned<String>>,
    depth_write: Option<bool>,
    cull: Option<Spanned<String>>,
    front_face: Option<Spanned<String>>,
    fill: Option<Spanned<String>>,
    line_width: Option<f32>,
    point_size: Option<f32>,
    blend: Option<Spanned<Value>>,
    write_mask: Option<Spanned<String>>,
    depth_bias: Option<DepthBiasDoc>,
    stencil: Option<Spanned<StencilDoc>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DepthBiasDoc {
    #[serde(default)]
    constant: f32,
    #[serde(default)]
    slope: f32,
    #[serde(default)]
    clamp: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StencilDoc {
    compare: Option<Spanned<String>>,
    pass: Option<Spanned<String>>,
    fail: Option<Spanned<String>>,
    depth_fail: Option<Spanned<String>>,
    #[serde(default)]
    reference: u8,
    read_mask: Option<u8>,
    write_mask: Option<u8>,
}

/// Where included files come from: the file system next to the effect, or the built-in set.
pub trait IncludeSource {
    /// The text of `name` included from `from`, and the path to report for it.
    fn load(&self, from: &Path, name: &str) -> Result<(PathBuf, String)>;
}

/// Includes resolved relative to the including file's directory.
pub struct FileIncludes;

impl IncludeSource for FileIncludes {
    fn load(&self, from: &Path, name: &str) -> Result<(PathBuf, String)> {
        let p = from.parent().unwrap_or(Path::new(".")).join(name);
        crate::check_effect_file(&p)?;
        let text = std::fs::read_to_string(&p).map_err(|source| Error::Io {
            file: p.clone(),
            source,
        })?;
        Ok((p, text))
    }
}

/// One source file being read: its path and text, to turn byte spans into line:column.
struct Src<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Src<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        let upto = &self.text[..span.start.min(self.text.len())];
        let line = upto.matches('\n').count() + 1;
        let column = upto.len() - upto.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
        Error::At {
            file: self.file.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }
}

fn one_of(what: &str, got: &str, valid: &[&str]) -> String {
    format!(
        "unknown {what} `{got}`; expected one of: {}",
        valid.join(", ")
    )
}

fn pick<T: Copy>(src: &Src, s: &Spanned<String>, what: &str, table: &[(&str, T)]) -> Result<T> {
    table
        .iter()
        .find(|(n, _)| *n == s.get_ref())
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
            src.err(s.span(), one_of(what, s.get_ref(), &names))
        })
}

/// Parses an effect file's text. `file` names it in errors and resolves includes;
/// `registry` is where program names must exist.
pub fn parse_effect(
    text: &str,
    file: &Path,
    registry: &Registry,
    includes: &dyn IncludeSource,
) -> Result<Effect> {
    let src = Src { file, text };
    let doc = read_doc(&src)?;
    let header = doc
        .effect
        .as_ref()
        .ok_or_else(|| src.err(0..0, "missing [effect] table (with name = \"...\")"))?;
    let mut params = Vec::new();
    let mut seen = HashSet::new();
    let mut stack = vec![file.to_path_buf()];
    read_includes(&src, &doc, includes, &mut params, &mut seen, &mut stack)?;
    read_params(&src, &doc.parameter, &mut params, &mut seen)?;

    let programs = read_shaders(&src, &doc.shader, includes, &params)?;

    let mut targets: Vec<TargetDecl> = Vec::new();
    for t in &doc.target {
        let t = t.get_ref();
        let name = t.name.get_ref();
        if matches!(name.as_str(), "frame" | "none") || targets.iter().any(|x| &x.name == name) {
            return Err(src.err(
                t.name.span(),
                format!("target `{name}` is defined twice or uses a reserved name (frame, none)"),
            ));
        }
        let format = pick(&src, &t.format, "target format", TARGET_FORMATS)?;
        let size = match (&t.size, &t.scale) {
            (Some(_), Some(s)) => {
                return Err(src.err(s.span(), "give either size or scale, not both"))
            }
            (Some(s), None) => {
                let [w, h] = *s.get_ref();
                if w == 0 || h == 0 || w > 16384 || h > 16384 {
                    return Err(src.err(s.span(), "target size must be 1..=16384 on each side"));
                }
                TargetSize::Fixed(w, h)
            }
            (None, Some(s)) => {
                let v = *s.get_ref();
                if !(v > 0.0 && v <= 4.0) {
                    return Err(src.err(s.span(), "scale must be in (0, 4]"));
                }
                TargetSize::Frame(v)
            }
            (None, None) => TargetSize::Frame(1.0),
        };
        targets.push(TargetDecl {
            name: name.clone(),
            format,
            size,
        });
    }

    if doc.technique.is_empty() {
        return Err(src.err(header.span(), "an effect needs at least one [[technique]]"));
    }
    let mut techniques: Vec<Technique> = Vec::new();
    for t in &doc.technique {
        let span = t.span();
        let t = t.get_ref();
        let name = t.name.get_ref().clone();
        if techniques.iter().any(|x| x.name == name) {
            return Err(src.err(
                t.name.span(),
                format!("technique `{name}` is defined twice"),
            ));
        }
        let mut requires = Vec::new();
        for r in &t.requires {
            let names: Vec<(&str, Capability)> =
                Capability::ALL.iter().map(|(c, n)| (*n, *c)).collect();
            requires.push(pick(&src, r, "capability", &names)?);
        }
        if t.pass.is_empty() {
            return Err(src.err(
                span,
                format!("technique `{name}` has no [[technique.pass]]"),
            ));
        }
        let mut passes = Vec::new();
        for p in &t.pass {
            passes.push(read_pass(
                &src,
                p,
                &targets,
                &params,
                registry,
                programs.registry(),
            )?);
        }
        // A pass with a geometry program needs the geometry stage, declared or not.
        if passes.iter().any(|p| p.geometry.is_some()) && !requires.contains(&Capability::Geometry)
        {
            requires.push(Capability::Geometry);
        }
        techniques.push(Technique {
            name,
            description: t.description.clone(),
            requires,
            passes,
        });
    }
    Ok(Effect {
        name: header.get_ref().name.clone(),
        description: header.get_ref().description.clone(),
        file: file.to_path_buf(),
        params,
        targets,
        techniques,
        programs,
    })
}

/// The byte offset in the effect file of byte `off` of embedded code whose TOML string
/// spans `span`: exact for literal strings (and basic ones without escapes), by line and
/// column otherwise.
fn code_offset(text: &str, span: Range<usize>, code: &str, off: usize) -> usize {
    let raw = text.get(span.clone()).unwrap_or("");
    let open = if raw.starts_with("'''") || raw.starts_with("\"\"\"") {
        3
    } else {
        1
    };
    let mut start = (span.start + open).min(text.len());
    if open == 3 {
        if text[start..].starts_with("\r\n") {
            start += 2;
        } else if text[start..].starts_with('\n') {
            start += 1;
        }
    }
    let off = off.min(code.len());
    if text.get(start..start + code.len()) == Some(code) {
        return start + off;
    }
    let before = code.get(..off).unwrap_or(code);
    let line = before.matches('\n').count();
    let col = before.len() - before.rfind('\n').map_or(0, |p| p + 1);
    let mut at = start;
    for _ in 0..line {
        at = text[at..].find('\n').map_or(text.len(), |p| at + p + 1);
    }
    (at + col).min(text.len())
}

/// The `[[shader]]` modules: parsed, validated, lowered, checked against the parameters and
/// registered as the effect's own programs.
fn read_shaders(
    src: &Src,
    docs: &[Spanned<ShaderDoc>],
    includes: &dyn IncludeSource,
    params: &[ParamDecl],
) -> Result<EffectPrograms> {
    use protok_shader::{Language, Stage};
    let mut registry = Registry::new();
    let mut files = Vec::new();
    let mut seen = HashSet::new();
    for d in docs {
        let sd = d.get_ref();
        let name = sd.name.get_ref();
        if name.is_empty() || name.contains('.') || !seen.insert(name.clone()) {
            return Err(src.err(
                sd.name.span(),
                format!("shader `{name}`: names are unique, non-empty and without `.`"),
            ));
        }
        let (path, text, embedded) = match (&sd.file, &sd.code) {
            (Some(f), None) => {
                let (p, t) = includes.load(src.file, f.get_ref())?;
                files.push(p.clone());
                (p, t, None)
            }
            (None, Some(c)) => (src.file.to_path_buf(), c.get_ref().clone(), Some(c.span())),
            _ => {
                return Err(src.err(
                    d.span(),
                    format!("shader `{name}` needs `file` or `code` (one of them)"),
                ))
            }
        };
        let ext = sd
            .file
            .as_ref()
            .and_then(|f| Path::new(f.get_ref()).extension())
            .and_then(|e| e.to_str())
            .unwrap_or("");
        let stage = match &sd.stage {
            Some(s) => Some(pick(
                src,
                s,
                "stage",
                &[("vertex", Stage::Vertex), ("fragment", Stage::Fragment)],
            )?),
            None => match ext {
                "vert" => Some(Stage::Vertex),
                "frag" => Some(Stage::Fragment),
                _ => None,
            },
        };
        let glsl = match &sd.language {
            Some(l) => pick(src, l, "language", &[("wgsl", false), ("glsl", true)])?,
            None => matches!(ext, "vert" | "frag" | "glsl"),
        };
        let language = match (glsl, stage) {
            (false, _) => Language::Wgsl,
            (true, Some(s)) => Language::Glsl(s),
            (true, None) => {
                return Err(src.err(
                    d.span(),
                    format!("shader `{name}`: GLSL needs `stage` (vertex or fragment)"),
                ))
            }
        };
        let origin = path.display().to_string();
        let module =
            crate::shader::parse(&origin, &text, language).map_err(|(off, msg)| match embedded
                .clone()
            {
                Some(span) => {
                    let at = code_offset(src.text, span, &text, off);
                    src.err(at..at, msg)
                }
                None => Src {
                    file: &path,
                    text: &text,
                }
                .err(off..off, msg),
            })?;
        let entries = module.entry_points();
        if entries.is_empty() {
            return Err(src.err(
                d.span(),
                format!("shader `{name}` has no vertex or fragment entry point"),
            ));
        }
        for (entry, stage) in &entries {
            let at = |m: String| {
                src.err(
                    d.span(),
                    format!("shader `{name}`, entry point `{entry}`: {m}"),
                )
            };
            let program = module.program(entry).map_err(|e| at(e.to_string()))?;
            let describe = format!(
                "{} {} program `{entry}` of {}",
                if glsl { "GLSL" } else { "WGSL" },
                stage.name(),
                path.file_name().and_then(|f| f.to_str()).unwrap_or("")
            );
            let info = crate::shader::check_program(&program, params, describe).map_err(at)?;
            let mut names = vec![format!("{name}.{entry}")];
            if entries.iter().filter(|(_, s)| s == stage).count() == 1 {
                names.push(name.clone());
            }
            crate::shader::register(&mut registry, &names, program, info);
        }
    }
    Ok(EffectPrograms::new(registry, files))
}

fn read_doc(src: &Src) -> Result<FileDoc> {
    toml::from_str::<FileDoc>(src.text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        src.err(span, e.message().to_string())
    })
}

fn read_includes(
    src: &Src,
    doc: &FileDoc,
    includes: &dyn IncludeSource,
    params: &mut Vec<ParamDecl>,
    seen: &mut HashSet<String>,
    stack: &mut Vec<PathBuf>,
) -> Result<()> {
    for inc in &doc.include {
        let (path, text) = includes.load(src.file, inc.get_ref()).map_err(|e| {
            src.err(
                inc.span(),
                format!("cannot include `{}`: {e}", inc.get_ref()),
            )
        })?;
        if stack.contains(&path) || stack.len() > 8 {
            return Err(src.err(
                inc.span(),
                format!("include cycle (or deeper than 8): `{}`", inc.get_ref()),
            ));
        }
        let isrc = Src {
            file: &path,
            text: &text,
        };
        let idoc = read_doc(&isrc)?;
        if let Some(h) = &idoc.effect {
            return Err(isrc.err(
                h.span(),
                "an included file holds parameters only, not [effect]",
            ));
        }
        if let Some(t) = idoc.technique.first() {
            return Err(isrc.err(
                t.span(),
                "an included file holds parameters only, not techniques",
            ));
        }
        stack.push(path.clone());
        read_includes(&isrc, &idoc, includes, params, seen, stack)?;
        stack.pop();
        read_params(&isrc, &idoc.parameter, params, seen)?;
    }
    Ok(())
}

fn read_params(
    src: &Src,
    docs: &[Spanned<ParamDoc>],
    params: &mut Vec<ParamDecl>,
    seen: &mut HashSet<String>,
) -> Result<()> {
    for p in docs {
        let p = p.get_ref();
        let name = p.name.get_ref();
        if !seen.insert(name.clone()) {
            return Err(src.err(
                p.name.span(),
                format!("parameter `{name}` is declared twice"),
            ));
        }
        let ty = ParamType::from_name(p.ty.get_ref()).ok_or_else(|| {
            let names: Vec<&str> = ParamType::ALL.iter().map(|(_, n)| *n).collect();
            src.err(
                p.ty.span(),
                one_of("parameter type", p.ty.get_ref(), &names),
            )
        })?;
        let default = match &p.default {
            Some(v) => value_of(ty, v.get_ref()).map_err(|why| {
                src.err(
                    v.span(),
                    format!("default of `{name}` ({}): {why}", ty.name()),
                )
            })?,
            None => zero_of(ty),
        };
        let ui = match &p.ui {
            Some(u) => {
                const WIDGETS: &[(&str, ()); 7] = &[
                    ("slider", ()),
                    ("drag", ()),
                    ("color", ()),
                    ("checkbox", ()),
                    ("choice", ()),
                    ("direction", ()),
                    ("file", ()),
                ];
                if let Some(w) = &u.widget {
                    pick(src, w, "widget", WIDGETS)?;
                }
                Ui {
                    name: u.name.clone(),
                    description: u.description.clone(),
                    min: u.min,
                    max: u.max,
                    step: u.step,
                    widget: u.widget.as_ref().map(|w| w.get_ref().clone()),
                    group: u.group.clone(),
                    choices: u.choices.clone(),
                }
            }
            None => Ui::default(),
        };
        params.push(ParamDecl {
            name: name.clone(),
            ty,
            default,
            ui,
        });
    }
    Ok(())
}

fn zero_of(ty: ParamType) -> ParamValue {
    match ty {
        ParamType::Float => ParamValue::Float(0.0),
        ParamType::Int => ParamValue::Int(0),
        ParamType::Bool => ParamValue::Bool(false),
        ParamType::Vec2 => ParamValue::Vec2(Vec2::ZERO),
        ParamType::Vec3 => ParamValue::Vec3(Vec3::ZERO),
        ParamType::Vec4 => ParamValue::Vec4(Vec4::ZERO),
        ParamType::Color => ParamValue::Color(Vec4::ONE),
        ParamType::Mat4 => ParamValue::Mat4(Mat4::IDENTITY),
        ParamType::Texture => ParamValue::Texture("white".into()),
        ParamType::Sampler => ParamValue::Sampler(protok::Sampler::TRILINEAR),
    }
}

fn floats(v: &Value, n: &[usize]) -> std::result::Result<Vec<f32>, String> {
    let want = || {
        let ns: Vec<String> = n.iter().map(|k| k.to_string()).collect();
        format!("expected an array of {} numbers", ns.join(" or "))
    };
    let arr = v.as_array().ok_or_else(want)?;
    if !n.contains(&arr.len()) {
        return Err(want());
    }
    arr.iter()
        .map(|x| match x {
            Value::Float(f) if f.is_finite() => Ok(*f as f32),
            Value::Integer(i) => Ok(*i as f32),
            _ => Err(want()),
        })
        .collect()
}

/// A TOML value read as a parameter of type `ty`.
fn value_of(ty: ParamType, v: &Value) -> std::result::Result<ParamValue, String> {
    Ok(match ty {
        ParamType::Float => match v {
            Value::Float(f) if f.is_finite() => ParamValue::Float(*f as f32),
            Value::Integer(i) => ParamValue::Float(*i as f32),
            _ => return Err("expected a number".into()),
        },
        ParamType::Int => match v {
            Value::Integer(i) => ParamValue::Int(
                i32::try_from(*i).map_err(|_| "integer out of the 32-bit range".to_string())?,
            ),
            _ => return Err("expected an integer".into()),
        },
        ParamType::Bool => ParamValue::Bool(v.as_bool().ok_or("expected true or false")?),
        ParamType::Vec2 => ParamValue::Vec2(Vec2::from_slice(&floats(v, &[2])?)),
        ParamType::Vec3 => ParamValue::Vec3(Vec3::from_slice(&floats(v, &[3])?)),
        ParamType::Vec4 => ParamValue::Vec4(Vec4::from_slice(&floats(v, &[4])?)),
        ParamType::Color => match v {
            Value::String(s) => ParamValue::Color(parse_color(s)?),
            _ => {
                let f = floats(v, &[3, 4])?;
                ParamValue::Color(Vec4::new(
                    f[0],
                    f[1],
                    f[2],
                    f.get(3).copied().unwrap_or(1.0),
                ))
            }
        },
        ParamType::Mat4 => ParamValue::Mat4(Mat4::from_cols_slice(&floats(v, &[16])?)),
        ParamType::Texture => ParamValue::Texture(
            v.as_str()
                .ok_or("expected a texture name or an image path (a string)")?
                .to_string(),
        ),
        ParamType::Sampler => ParamValue::Sampler(parse_sampler(
            v.as_str().ok_or("expected a sampler preset string")?,
        )?),
    })
}

const TARGET_FORMATS: &[(&str, TargetFormat)] = &[
    ("r8", TargetFormat::Color(ColorFormat::R8Unorm)),
    ("rgba8", TargetFormat::Color(ColorFormat::Rgba8Unorm)),
    ("rgba8_srgb", TargetFormat::Color(ColorFormat::Rgba8Srgb)),
    ("r16f", TargetFormat::Color(ColorFormat::R16Float)),
    ("rg16f", TargetFormat::Color(ColorFormat::Rg16Float)),
    ("rgba16f", TargetFormat::Color(ColorFormat::Rgba16Float)),
    ("r32f", TargetFormat::Color(ColorFormat::R32Float)),
    ("rgba32f", TargetFormat::Color(ColorFormat::Rgba32Float)),
    ("d32", TargetFormat::Depth(DepthFormat::D32Float)),
    ("d24s8", TargetFormat::Depth(DepthFormat::D24UnormS8Uint)),
    ("d32s8", TargetFormat::Depth(DepthFormat::D32FloatS8Uint)),
];

const COMPARES: &[(&str, CompareFunction)] = &[
    ("never", CompareFunction::Never),
    ("less", CompareFunction::Less),
    ("equal", CompareFunction::Equal),
    ("less_equal", CompareFunction::LessEqual),
    ("greater", CompareFunction::Greater),
    ("not_equal", CompareFunction::NotEqual),
    ("greater_equal", CompareFunction::GreaterEqual),
    ("always", CompareFunction::Always),
];

const STENCIL_OPS: &[(&str, StencilOp)] = &[
    ("keep", StencilOp::Keep),
    ("zero", StencilOp::Zero),
    ("replace", StencilOp::Replace),
    ("increment_clamp", StencilOp::IncrementClamp),
    ("decrement_clamp", StencilOp::DecrementClamp),
    ("invert", StencilOp::Invert),
    ("increment_wrap", StencilOp::IncrementWrap),
    ("decrement_wrap", StencilOp::DecrementWrap),
];

const FACTORS: &[(&str, BlendFactor)] = &[
    ("zero", BlendFactor::Zero),
    ("one", BlendFactor::One),
    ("src", BlendFactor::Src),
    ("one_minus_src", BlendFactor::OneMinusSrc),
    ("src_alpha", BlendFactor::SrcAlpha),
    ("one_minus_src_alpha", BlendFactor::OneMinusSrcAlpha),
    ("dst", BlendFactor::Dst),
    ("one_minus_dst", BlendFactor::OneMinusDst),
    ("dst_alpha", BlendFactor::DstAlpha),
    ("one_minus_dst_alpha", BlendFactor::OneMinusDstAlpha),
    ("src_alpha_saturated", BlendFactor::SrcAlphaSaturated),
    ("constant", BlendFactor::Constant),
    ("one_minus_constant", BlendFactor::OneMinusConstant),
];

const OPS: &[(&str, BlendOp)] = &[
    ("add", BlendOp::Add),
    ("subtract", BlendOp::Subtract),
    ("reverse_subtract", BlendOp::ReverseSubtract),
    ("min", BlendOp::Min),
    ("max", BlendOp::Max),
];

/// `Some(None)` = no blending, `None` = from the material.
fn read_blend(src: &Src, v: &Spanned<Value>) -> Result<Option<Option<BlendState>>> {
    let multiply = BlendState {
        color: BlendComponent {
            src: BlendFactor::Dst,
            dst: BlendFactor::Zero,
            op: BlendOp::Add,
        },
        alpha: BlendComponent::REPLACE,
    };
    match v.get_ref() {
        Value::String(s) => Ok(match s.as_str() {
            "material" => None,
            "none" => Some(None),
            "alpha" => Some(Some(BlendState::ALPHA)),
            "additive" => Some(Some(BlendState::ADDITIVE)),
            "premultiplied" => Some(Some(BlendState::PREMULTIPLIED)),
            "multiply" => Some(Some(multiply)),
            _ => {
                return Err(src.err(
                    v.span(),
                    one_of(
                        "blend mode",
                        s,
                        &[
                            "material",
                            "none",
                            "alpha",
                            "additive",
                            "premultiplied",
                            "multiply",
                            "or a table {src, dst, op, src_alpha, dst_alpha, op_alpha}",
                        ],
                    ),
                ))
            }
        }),
        Value::Table(t) => {
            for k in t.keys() {
                if !["src", "dst", "op", "src_alpha", "dst_alpha", "op_alpha"].contains(&k.as_str())
                {
                    return Err(src.err(
                        v.span(),
                        format!("unknown blend key `{k}`; expected src, dst, op, src_alpha, dst_alpha, op_alpha"),
                    ));
                }
            }
            let color = BlendComponent {
                src: blend_key(src, v, t, "src", FACTORS)?.unwrap_or(BlendFactor::One),
                dst: blend_key(src, v, t, "dst", FACTORS)?.unwrap_or(BlendFactor::Zero),
                op: blend_key(src, v, t, "op", OPS)?.unwrap_or(BlendOp::Add),
            };
            let alpha = BlendComponent {
                src: blend_key(src, v, t, "src_alpha", FACTORS)?.unwrap_or(color.src),
                dst: blend_key(src, v, t, "dst_alpha", FACTORS)?.unwrap_or(color.dst),
                op: blend_key(src, v, t, "op_alpha", OPS)?.unwrap_or(color.op),
            };
            Ok(Some(Some(BlendState { color, alpha })))
        }
        _ => Err(src.err(v.span(), "blend must be a mode name or a table")),
    }
}

/// The value of `key` in a blend table, looked up in `table` (`None` when absent).
fn blend_key<T: Copy>(
    src: &Src,
    v: &Spanned<Value>,
    t: &toml::Table,
    key: &str,
    table: &[(&str, T)],
) -> Result<Option<T>> {
    let s = match t.get(key) {
        None => return Ok(None),
        Some(Value::String(s)) => s,
        Some(_) => return Err(src.err(v.span(), format!("blend `{key}` must be a string"))),
    };
    table
        .iter()
        .find(|(n, _)| n == s)
        .map(|(_, f)| Some(*f))
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
            src.err(v.span(), one_of(&format!("blend {key}"), s, &names))
        })
}

fn target_ref(
    src: &Src,
    s: &Spanned<String>,
    targets: &[TargetDecl],
    depth: bool,
) -> Result<TargetRef> {
    let n = s.get_ref();
    if n == "frame" {
        return Ok(if depth {
            TargetRef::FrameDepth
        } else {
            TargetRef::Frame
        });
    }
    match targets.iter().position(|t| &t.name == n) {
        Some(i) => {
            let is_depth = matches!(targets[i].format, TargetFormat::Depth(_));
            if is_depth != depth {
                return Err(src.err(
                    s.span(),
                    format!(
                        "target `{n}` is a {} target, bound as {}",
                        if is_depth { "depth" } else { "colour" },
                        if depth { "depth" } else { "colour" }
                    ),
                ));
            }
            Ok(TargetRef::Named(i))
        }
        None => {
            let mut valid = vec!["frame".to_string()];
            valid.extend(
                targets
                    .iter()
                    .filter(|t| matches!(t.format, TargetFormat::Depth(_)) == depth)
                    .map(|t| t.name.clone()),
            );
            if depth {
                valid.push("none".into());
            }
            Err(src.err(
                s.span(),
                format!(
                    "unknown target `{n}`; the {} targets are: {}",
                    if depth { "depth" } else { "colour" },
                    valid.join(", ")
                ),
            ))
        }
    }
}

/// The effect's own program names, then the registry's.
fn names(mut local: Vec<String>, global: Vec<String>) -> Vec<String> {
    local.extend(
        global
            .into_iter()
            .filter(|g| !local.contains(g))
            .collect::<Vec<_>>(),
    );
    local
}

fn read_pass(
    src: &Src,
    p: &Spanned<PassDoc>,
    targets: &[TargetDecl],
    params: &[ParamDecl],
    registry: &Registry,
    local: &Registry,
) -> Result<Pass> {
    let span = p.span();
    let p = p.get_ref();
    // A program name must be registered for its stage.
    let program = |name: &Spanned<String>, stage: &str, names: Vec<String>| -> Result<String> {
        if names.iter().any(|n| n == name.get_ref()) {
            Ok(name.get_ref().clone())
        } else {
            Err(src.err(
                name.span(),
                format!(
                    "unknown {stage} program `{}`; the registered ones are: {}",
                    name.get_ref(),
                    names.join(", ")
                ),
            ))
        }
    };
    let vertex = match &p.vertex {
        Some(v) => program(
            v,
            "vertex",
            names(local.vertex_names(), registry.vertex_names()),
        )?,
        None if p.draw.as_ref().is_some_and(|d| d.get_ref() == "fullscreen") => {
            "fullscreen".to_string()
        }
        None => "standard".to_string(),
    };
    let geometry = p
        .geometry
        .as_ref()
        .map(|g| program(g, "geometry", registry.geometry_names()))
        .transpose()?;
    let fragment = p
        .fragment
        .as_ref()
        .map(|f| {
            program(
                f,
                "fragment",
                names(local.fragment_names(), registry.fragment_names()),
            )
        })
        .transpose()?;
    let draw = match &p.draw {
        Some(d) => pick(
            src,
            d,
            "draw source",
            &[
                ("scene", DrawSource::Scene),
                ("opaque", DrawSource::Opaque),
                ("blended", DrawSource::Blended),
                ("fullscreen", DrawSource::Fullscreen),
                ("mirrors", DrawSource::Mirrors),
                ("billboards", DrawSource::Billboards),
            ],
        )?,
        None => DrawSource::Scene,
    };
    let view = match &p.view {
        Some(v) => pick(
            src,
            v,
            "view",
            &[("camera", PassView::Camera), ("mirror", PassView::Mirror)],
        )?,
        None => PassView::Camera,
    };
    let repeat = match &p.for_each {
        Some(d) => pick(
            src,
            d,
            "for_each",
            &[
                ("once", Repeat::Once),
                ("light", Repeat::PerLight),
                ("shadow_view", Repeat::PerShadowView),
            ],
        )?,
        None => Repeat::Once,
    };
    let color = match &p.color {
        Some(c) => c
            .iter()
            .map(|s| target_ref(src, s, targets, false))
            .collect::<Result<Vec<_>>>()?,
        None if fragment.is_some() => vec![TargetRef::Frame],
        None => vec![],
    };
    for (i, c) in color.iter().enumerate() {
        if color[..i].contains(c) {
            return Err(src.err(
                span,
                format!("pass `{}` binds a colour target twice", p.name),
            ));
        }
    }
    if color.len() > protok::MAX_COLOR_TARGETS {
        return Err(src.err(
            span,
            format!(
                "pass `{}` binds {} colour targets; at most {}",
                p.name,
                color.len(),
                protok::MAX_COLOR_TARGETS
            ),
        ));
    }
    let depth = match &p.depth {
        Some(d) if d.get_ref() == "none" => None,
        Some(d) => Some(target_ref(src, d, targets, true)?),
        None if draw == DrawSource::Fullscreen => None,
        None => Some(TargetRef::FrameDepth),
    };
    let mut inputs = Vec::new();
    for s in &p.inputs {
        let n = s.get_ref();
        let r = if n == "frame" {
            TargetRef::Frame
        } else if n == "frame_depth" {
            TargetRef::FrameDepth
        } else {
            match targets.iter().position(|t| &t.name == n) {
                Some(i) => TargetRef::Named(i),
                None => {
                    let mut valid = vec!["frame".to_string(), "frame_depth".to_string()];
                    valid.extend(targets.iter().map(|t| t.name.clone()));
                    return Err(src.err(
                        s.span(),
                        format!(
                            "unknown input target `{n}`; the targets are: {}",
                            valid.join(", ")
                        ),
                    ));
                }
            }
        };
        if color.contains(&r) || depth == Some(r) {
            return Err(src.err(
                s.span(),
                format!("pass `{}` reads target `{n}` that it also writes", p.name),
            ));
        }
        inputs.push(r);
    }
    // The programs' declared needs.
    for (stage, prog) in [
        ("vertex", Some(&vertex)),
        ("geometry", geometry.as_ref()),
        ("fragment", fragment.as_ref()),
    ] {
        let Some(prog) = prog else { continue };
        let info = match stage {
            "vertex" => local
                .vertex_program(prog)
                .or_else(|| registry.vertex_program(prog))
                .map(|v| &v.info),
            "geometry" => registry.geometry_program(prog).map(|g| &g.info),
            _ => local
                .fragment_program(prog)
                .or_else(|| registry.fragment_program(prog))
                .map(|f| &f.info),
        };
        let Some(info) = info else { continue };
        for (name, ty) in &info.params {
            match params.iter().find(|d| &d.name == name) {
                Some(d) if d.ty == *ty => {}
                Some(d) => {
                    return Err(src.err(span, format!("{stage} program `{prog}` reads parameter `{name}` as a {}, but it is declared a {}", ty.name(), d.ty.name())))
                }
                None => {
                    return Err(src.err(span, format!("{stage} program `{prog}` needs parameter `{name}` ({}), which the effect does not declare", ty.name())))
                }
            }
        }
        if inputs.len() < info.inputs {
            return Err(src.err(
                span,
                format!(
                    "{stage} program `{prog}` samples {} input targets; pass `{}` binds {}",
                    info.inputs,
                    p.name,
                    inputs.len()
                ),
            ));
        }
        if stage == "fragment" && info.outputs != color.len() {
            return Err(src.err(
                span,
                format!(
                    "fragment program `{prog}` writes {} colour targets; pass `{}` binds {}",
                    info.outputs,
                    p.name,
                    color.len()
                ),
            ));
        }
    }

    let mut state = Pipeline::default();
    let mut cull_from_material = true;
    if let Some(c) = &p.cull {
        match c.get_ref().as_str() {
            "material" => {}
            _ => {
                cull_from_material = false;
                state.raster.cull = pick(
                    src,
                    c,
                    "cull mode",
                    &[
                        ("none", CullMode::None),
                        ("back", CullMode::Back),
                        ("front", CullMode::Front),
                        ("material", CullMode::None),
                    ],
                )?;
            }
        }
    }
    if let Some(f) = &p.front_face {
        state.raster.front_face = pick(
            src,
            f,
            "front face",
            &[("ccw", FrontFace::Ccw), ("cw", FrontFace::Cw)],
        )?;
    }
    if let Some(f) = &p.fill {
        state.raster.polygon_mode = pick(
            src,
            f,
            "fill mode",
            &[
                ("solid", PolygonMode::Fill),
                ("line", PolygonMode::Line),
                ("point", PolygonMode::Point),
            ],
        )?;
    }
    if let Some(w) = p.line_width {
        state.raster.line_width = w.clamp(0.0, 64.0);
    }
    if let Some(w) = p.point_size {
        state.raster.point_size = w.clamp(0.0, 64.0);
    }
    if let Some(b) = &p.depth_bias {
        state.raster.depth_bias = DepthBias {
            constant: b.constant,
            slope: b.slope,
            clamp: b.clamp,
        };
    }
    if depth.is_some() {
        state.depth_stencil.depth_compare = CompareFunction::Less;
        state.depth_stencil.depth_write = true;
    }
    if let Some(t) = &p.depth_test {
        if t.get_ref() == "off" {
            state.depth_stencil.depth_compare = CompareFunction::Always;
            state.depth_stencil.depth_write = false;
        } else {
            state.depth_stencil.depth_compare = pick(src, t, "depth test", COMPARES)?;
        }
    }
    if let Some(w) = p.depth_write {
        state.depth_stencil.depth_write = w;
    }
    if let Some(s) = &p.stencil {
        let sd = s.get_ref();
        let op = |o: &Option<Spanned<String>>| -> Result<StencilOp> {
            match o {
                Some(o) => pick(src, o, "stencil op", STENCIL_OPS),
                None => Ok(StencilOp::Keep),
            }
        };
        let face = StencilFace {
            compare: match &sd.compare {
                Some(c) => pick(src, c, "stencil compare", COMPARES)?,
                None => CompareFunction::Always,
            },
            fail_op: op(&sd.fail)?,
            depth_fail_op: op(&sd.depth_fail)?,
            pass_op: op(&sd.pass)?,
        };
        state.depth_stencil.stencil = Some(StencilState {
            front: face,
            back: face,
            read_mask: sd.read_mask.unwrap_or(0xff),
            write_mask: sd.write_mask.unwrap_or(0xff),
            reference: sd.reference,
        });
    }
    let mut blend_from_material = draw != DrawSource::Fullscreen;
    if let Some(b) = &p.blend {
        match read_blend(src, b)? {
            None => blend_from_material = true,
            Some(bs) => {
                blend_from_material = false;
                for t in state.targets.iter_mut() {
                    t.blend = bs;
                }
            }
        }
    }
    if let Some(m) = &p.write_mask {
        let s = m.get_ref();
        if !s.chars().all(|c| "rgba".contains(c)) {
            return Err(src.err(
                m.span(),
                format!("write mask `{s}`: expected letters of rgba (or \"\" for none)"),
            ));
        }
        let mut mask = 0u8;
        for (i, c) in ['r', 'g', 'b', 'a'].iter().enumerate() {
            if s.contains(*c) {
                mask |= 1 << i;
            }
        }
        for t in state.targets.iter_mut() {
            t.write_mask = ColorMask(mask);
        }
    }
    let clear_color = match &p.clear_color {
        Some(v) => Some(match v.get_ref() {
            Value::String(s) => {
                parse_color(s).map_err(|e| src.err(v.span(), format!("clear_color: {e}")))?
            }
            other => {
                let f = floats(other, &[3, 4])
                    .map_err(|e| src.err(v.span(), format!("clear_color: {e}")))?;
                Vec4::new(f[0], f[1], f[2], f.get(3).copied().unwrap_or(1.0))
            }
        }),
        None => None,
    };
    Ok(Pass {
        name: p.name.clone(),
        vertex,
        geometry,
        fragment,
        draw,
        repeat,
        view,
        skip_mirrors: p.skip_mirrors.unwrap_or(false) || view == PassView::Mirror,
        state,
        cull_from_material,
        blend_from_material,
        color,
        depth,
        inputs,
        clear_color,
        clear_depth: p.clear_depth,
        clear_stencil: p.clear_stencil,
    })
}
