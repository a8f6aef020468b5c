//! Draw-call traces, format version 1: a frame as JSON resources and draws, replayed through
//! the pipeline (capture/replay, and conformance against llvmpipe's reference images).
//!
//! Conventions are OpenGL's: clip z in [-w, w], one RGBA8 target and a 24-bit depth buffer,
//! counter-clockwise front faces, the fixed program `colour * texture(tex, uv)`. Every error
//! names the draw and the key at fault.
use crate::programs::{
    checker_rgba8, integer_mip_chain, ColorTimesTexture, ColorVertex, PassThrough,
};
use protok::glam::{DMat4, DVec4, Vec2, Vec4};
use protok::{
    BlendComponent, BlendFactor, BlendOp, BlendState, ClipDepth, ColorFormat, ColorTarget,
    CompareFunction, CullMode, DepthFormat, DepthStencilState, DepthStencilTarget, Device, Draw,
    FillRule, Filter, FrontFace, Indices, Limits, LodLog2, MipFilter, Pipeline, RenderTargets,
    Sampler, Texture, Wrap,
};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The largest target side a trace may ask for.
pub const MAX_TRACE_SIZE: u64 = 16_384;

/// A trace error: where, and what.
#[derive(Debug)]
pub struct TraceError(pub String);

impl std::fmt::Display for TraceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for TraceError {}

type R<T> = Result<T, TraceError>;

fn fail<T>(msg: impl Into<String>) -> R<T> {
    Err(TraceError(msg.into()))
}

/// A parsed draw.
pub struct TraceDraw {
    vertices: Vec<ColorVertex>,
    indices: Vec<u32>,
    texture: Option<(Texture, Sampler)>,
    pipeline: Pipeline,
    /// A WGSL fragment program replacing the fixed one.
    program: Option<std::sync::Arc<protok_shader::Program>>,
}

/// A parsed trace.
pub struct Trace {
    /// Target width.
    pub width: u32,
    /// Target height.
    pub height: u32,
    clear_color: Vec4,
    clear_depth: f32,
    draws: Vec<TraceDraw>,
}

fn num(v: &Value, what: &str) -> R<f64> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => fail(format!("{what}: expected a finite number, found {v}")),
    }
}

fn floats<const N: usize>(v: &Value, what: &str) -> R<[f64; N]> {
    let a = v
        .as_array()
        .ok_or_else(|| TraceError(format!("{what}: expected a list of {N} numbers, found {v}")))?;
    if a.len() != N {
        return fail(format!("{what}: expected {N} numbers, found {}", a.len()));
    }
    let mut out = [0.0; N];
    for (i, x) in a.iter().enumerate() {
        out[i] = num(x, &format!("{what}[{i}]"))?;
    }
    Ok(out)
}

fn list<'a>(v: &'a Value, what: &str) -> R<&'a Vec<Value>> {
    v.as_array()
        .ok_or_else(|| TraceError(format!("{what}: expected a list, found {v}")))
}

fn string<'a>(v: &'a Value, what: &str) -> R<&'a str> {
    v.as_str()
        .ok_or_else(|| TraceError(format!("{what}: expected a string, found {v}")))
}

fn pick<T: Copy>(name: &str, what: &str, table: &[(&str, T)]) -> R<T> {
    table
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
            TraceError(format!(
                "{what}: unknown value '{name}'; expected one of {}",
                names.join(", ")
            ))
        })
}

const COMPARES: &[(&str, CompareFunction)] = &[
    ("NEVER", CompareFunction::Never),
    ("LESS", CompareFunction::Less),
    ("EQUAL", CompareFunction::Equal),
    ("LEQUAL", CompareFunction::LessEqual),
    ("GREATER", CompareFunction::Greater),
    ("NOTEQUAL", CompareFunction::NotEqual),
    ("GEQUAL", CompareFunction::GreaterEqual),
    ("ALWAYS", CompareFunction::Always),
];

const FACTORS: &[(&str, BlendFactor)] = &[
    ("ZERO", BlendFactor::Zero),
    ("ONE", BlendFactor::One),
    ("SRC_COLOR", BlendFactor::Src),
    ("ONE_MINUS_SRC_COLOR", BlendFactor::OneMinusSrc),
    ("DST_COLOR", BlendFactor::Dst),
    ("ONE_MINUS_DST_COLOR", BlendFactor::OneMinusDst),
    ("SRC_ALPHA", BlendFactor::SrcAlpha),
    ("ONE_MINUS_SRC_ALPHA", BlendFactor::OneMinusSrcAlpha),
    ("DST_ALPHA", BlendFactor::DstAlpha),
    ("ONE_MINUS_DST_ALPHA", BlendFactor::OneMinusDstAlpha),
    ("CONSTANT_COLOR", BlendFactor::Constant),
    ("ONE_MINUS_CONSTANT_COLOR", BlendFactor::OneMinusConstant),
    ("CONSTANT_ALPHA", BlendFactor::ConstantAlpha),
    (
        "ONE_MINUS_CONSTANT_ALPHA",
        BlendFactor::OneMinusConstantAlpha,
    ),
    ("SRC_ALPHA_SATURATE", BlendFactor::SrcAlphaSaturated),
];

const OPS: &[(&str, BlendOp)] = &[
    ("FUNC_ADD", BlendOp::Add),
    ("FUNC_SUBTRACT", BlendOp::Subtract),
    ("FUNC_REVERSE_SUBTRACT", BlendOp::ReverseSubtract),
    ("MIN", BlendOp::Min),
    ("MAX", BlendOp::Max),
];

const WRAPS: &[(&str, Wrap)] = &[
    ("REPEAT", Wrap::Repeat),
    ("MIRRORED_REPEAT", Wrap::MirroredRepeat),
    ("CLAMP_TO_EDGE", Wrap::ClampToEdge),
    ("CLAMP_TO_BORDER", Wrap::ClampToBorder),
    ("MIRROR_CLAMP_TO_EDGE", Wrap::MirrorClampToEdge),
];

const MIN_FILTERS: &[(&str, (Filter, MipFilter))] = &[
    ("NEAREST", (Filter::Nearest, MipFilter::None)),
    ("LINEAR", (Filter::Linear, MipFilter::None)),
    (
        "NEAREST_MIPMAP_NEAREST",
        (Filter::Nearest, MipFilter::Nearest),
    ),
    (
        "LINEAR_MIPMAP_NEAREST",
        (Filter::Linear, MipFilter::Nearest),
    ),
    (
        "NEAREST_MIPMAP_LINEAR",
        (Filter::Nearest, MipFilter::Linear),
    ),
    ("LINEAR_MIPMAP_LINEAR", (Filter::Linear, MipFilter::Linear)),
];

impl Trace {
    /// Reads and parses a trace file; textures named by file are resolved beside it.
    pub fn load(path: &Path) -> R<Trace> {
        Trace::load_with_limits(path, &Limits::DEFAULT)
    }

    /// [`Trace::load`] under `limits`: the file's size against `max_allocation` before it
    /// is read, then as [`Trace::parse_with_limits`].
    pub fn load_with_limits(path: &Path, limits: &Limits) -> R<Trace> {
        let at = |e: String| TraceError(format!("{}: {e}", path.display()));
        limits
            .check_file(path)
            .map_err(|e| TraceError(e.to_string()))?;
        let text = std::fs::read_to_string(path).map_err(|e| at(format!("cannot read: {e}")))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Trace::parse_with_limits(&text, &dir, limits).map_err(|e| at(e.0))
    }

    /// Parses trace JSON; `dir` resolves texture files.
    pub fn parse(text: &str, dir: &Path) -> R<Trace> {
        Trace::parse_with_limits(text, dir, &Limits::DEFAULT)
    }

    /// [`Trace::parse`] under `limits`: the target size against the target caps, every
    /// draw's vertex and index counts against `max_vertices` and `max_indices`, texture
    /// sizes against the texture caps (PNG files from their headers, before decoding).
    pub fn parse_with_limits(text: &str, dir: &Path, limits: &Limits) -> R<Trace> {
        let root: Value = serde_json::from_str(text).map_err(|e| {
            TraceError(format!(
                "invalid JSON at line {}, column {}: {e}",
                e.line(),
                e.column()
            ))
        })?;
        if !root.is_object() {
            return fail("the trace must be a JSON object");
        }
        let dim = |key: &str| -> R<u32> {
            let v = root
                .get(key)
                .ok_or_else(|| TraceError(format!("missing key '{key}'")))?;
            match v.as_u64() {
                Some(x) if (1..=MAX_TRACE_SIZE).contains(&x) => Ok(x as u32),
                _ => fail(format!(
                    "'{key}': expected an integer in 1..={MAX_TRACE_SIZE}, found {v}"
                )),
            }
        };
        let width = dim("width")?;
        let height = dim("height")?;
        limits
            .check_target("the trace's target", width, height)
            .map_err(|e| TraceError(e.to_string()))?;
        let clear_color = match root.get("clear_color") {
            Some(v) => {
                let c = floats::<4>(v, "clear_color")?;
                Vec4::new(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32)
            }
            None => Vec4::new(0.0, 0.0, 0.0, 1.0),
        };
        let clear_depth = match root.get("clear_depth") {
            Some(v) => num(v, "clear_depth")? as f32,
            None => 1.0,
        };
        let draws_v = list(
            root.get("draws")
                .ok_or_else(|| TraceError("missing key 'draws'".into()))?,
            "draws",
        )?;
        let mut draws = Vec::with_capacity(draws_v.len());
        for (i, d) in draws_v.iter().enumerate() {
            draws.push(
                parse_draw(d, dir, limits).map_err(|e| TraceError(format!("draw {i}: {e}")))?,
            );
        }
        Ok(Trace {
            width,
            height,
            clear_color,
            clear_depth,
            draws,
        })
    }

    /// Renders the frame on `device`.
    pub fn render(&self, device: &Device) -> R<ColorTarget> {
        let mut color = ColorTarget::new(self.width, self.height, ColorFormat::Rgba8Unorm)
            .map_err(|e| TraceError(e.to_string()))?;
        let mut depth =
            DepthStencilTarget::new(self.width, self.height, DepthFormat::D24UnormS8Uint)
                .map_err(|e| TraceError(e.to_string()))?;
        color.clear(self.clear_color);
        depth.clear_depth(self.clear_depth);
        for (i, d) in self.draws.iter().enumerate() {
            let targets = &mut RenderTargets::new().color(&mut color).depth(&mut depth);
            let draw = Draw::new(&d.vertices).indexed(Indices::U32(&d.indices));
            let done = match &d.program {
                None => {
                    let fs = ColorTimesTexture {
                        texture: d.texture.as_ref().map(|(t, s)| (t, *s)),
                    };
                    device.draw(targets, &d.pipeline, &PassThrough, &fs, &draw)
                }
                Some(p) => {
                    let mut b = protok_shader::Bindings::new(p);
                    let mut bound = Ok(());
                    if let Some((t, s)) = &d.texture {
                        if !p.textures().is_empty() {
                            bound = b.bind_texture("tex", protok_shader::TextureRef::Texture(t));
                        }
                        if bound.is_ok() && !p.samplers().is_empty() {
                            bound = b.bind_sampler("tex_sampler", *s);
                        }
                    }
                    let fs = bound
                        .and_then(|_| protok_shader::ProgramFs::<crate::programs::ColorUv>::new(b))
                        .map_err(|e| TraceError(format!("draw {i}: 'fragment': {e}")))?;
                    device.draw(targets, &d.pipeline, &PassThrough, &fs, &draw)
                }
            };
            done.map_err(|e| TraceError(format!("draw {i}: {e}")))?;
        }
        Ok(color)
    }
}

/// A texture file, its size checked against `limits` from its header before it is decoded
/// (and the decoder capped as well).
fn load_png(path: &Path, limits: &Limits) -> Result<image::DynamicImage, String> {
    // The caller names the file: only the reason here.
    limits
        .check_file(path)
        .map_err(protok::Error::without_path)?;
    let open = || {
        image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| e.to_string())
    };
    let (w, h) = open()?.into_dimensions().map_err(|e| e.to_string())?;
    limits
        .check_texture("texture", w, h, 1)
        .map_err(|e| e.to_string())?;
    let mut reader = open()?;
    let mut caps = image::Limits::default();
    caps.max_image_width = Some(w);
    caps.max_image_height = Some(h);
    reader.limits(caps);
    reader.decode().map_err(|e| e.to_string())
}

fn parse_draw(d: &Value, dir: &Path, limits: &Limits) -> R<TraceDraw> {
    if !d.is_object() {
        return fail(format!("expected an object, found {d}"));
    }
    const KNOWN: &[&str] = &[
        "positions",
        "matrix",
        "colors",
        "uvs",
        "indices",
        "texture",
        "sampler",
        "depth",
        "blend",
        "cull",
        "front_face",
        "fragment",
    ];
    if let Some(obj) = d.as_object() {
        for k in obj.keys() {
            if !KNOWN.contains(&k.as_str()) {
                return fail(format!(
                    "unknown key '{k}'; the keys of a draw are {}",
                    KNOWN.join(", ")
                ));
            }
        }
    }
    let positions = list(
        d.get("positions")
            .ok_or_else(|| TraceError("missing key 'positions'".into()))?,
        "'positions'",
    )?;
    let matrix = match d.get("matrix") {
        Some(m) => {
            let a = floats::<16>(m, "'matrix'")?;
            // Row-major in the file; glam is column-major.
            Some(DMat4::from_cols_array(&a).transpose())
        }
        None => None,
    };
    let n = positions.len();
    limits
        .check_vertices("'positions'", n as u64)
        .map_err(|e| TraceError(e.to_string()))?;
    let mut vertices = Vec::with_capacity(n);
    for (i, p) in positions.iter().enumerate() {
        let what = format!("'positions'[{i}]");
        let a = list(p, &what)?;
        let pos = match a.len() {
            3 => {
                let f = floats::<3>(p, &what)?;
                DVec4::new(f[0], f[1], f[2], 1.0)
            }
            4 => {
                let f = floats::<4>(p, &what)?;
                DVec4::new(f[0], f[1], f[2], f[3])
            }
            k => return fail(format!("{what}: expected 3 or 4 numbers, found {k}")),
        };
        let clip = match matrix {
            Some(m) => m * DVec4::new(pos.x, pos.y, pos.z, 1.0),
            None => pos,
        };
        vertices.push(ColorVertex {
            pos: clip.as_vec4(),
            color: Vec4::ONE,
            uv: Vec2::ZERO,
        });
    }
    if let Some(c) = d.get("colors") {
        let c = list(c, "'colors'")?;
        if c.len() != n {
            return fail(format!("'colors': {} entries for {n} positions", c.len()));
        }
        for (i, v) in c.iter().enumerate() {
            let f = floats::<4>(v, &format!("'colors'[{i}]"))?;
            vertices[i].color = Vec4::new(f[0] as f32, f[1] as f32, f[2] as f32, f[3] as f32);
        }
    }
    if let Some(u) = d.get("uvs") {
        let u = list(u, "'uvs'")?;
        if u.len() != n {
            return fail(format!("'uvs': {} entries for {n} positions", u.len()));
        }
        for (i, v) in u.iter().enumerate() {
            let f = floats::<2>(v, &format!("'uvs'[{i}]"))?;
            vertices[i].uv = Vec2::new(f[0] as f32, f[1] as f32);
        }
    }
    let indices = match d.get("indices") {
        Some(ix) => {
            let ix = list(ix, "'indices'")?;
            limits
                .check_indices("'indices'", ix.len() as u64)
                .map_err(|e| TraceError(e.to_string()))?;
            let mut out = Vec::with_capacity(ix.len());
            for (i, v) in ix.iter().enumerate() {
                match v.as_u64() {
                    Some(x) if (x as usize) < n => out.push(x as u32),
                    _ => {
                        return fail(format!(
                            "'indices'[{i}]: {v} is not an index of the {n} positions"
                        ))
                    }
                }
            }
            if out.len() % 3 != 0 {
                return fail(format!(
                    "'indices': {} entries is not a whole number of triangles",
                    out.len()
                ));
            }
            out
        }
        None => (0..(n / 3 * 3) as u32).collect(),
    };

    let mut pipeline = Pipeline::default();
    pipeline.raster.clip_depth = ClipDepth::NegativeOneToOne;
    pipeline.raster.fill_rule = FillRule::BottomLeft;
    match d.get("depth") {
        None | Some(Value::Null) => {}
        Some(v) if v.is_object() => {
            let func = match v.get("func") {
                Some(f) => pick(string(f, "'depth'.'func'")?, "'depth'.'func'", COMPARES)?,
                None => CompareFunction::Less,
            };
            let write = match v.get("write") {
                Some(w) => w.as_bool().ok_or_else(|| {
                    TraceError(format!(
                        "'depth'.'write': expected true or false, found {w}"
                    ))
                })?,
                None => true,
            };
            pipeline.depth_stencil = DepthStencilState {
                depth_compare: func,
                depth_write: write,
                stencil: None,
            };
        }
        Some(v) => return fail(format!("'depth': expected an object or null, found {v}")),
    }
    pipeline.targets[0].blend = match d.get("blend") {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) => Some(pick(
            s,
            "'blend'",
            &[
                ("alpha", BlendState::ALPHA),
                ("additive", BlendState::ADDITIVE),
                ("premultiplied", BlendState::PREMULTIPLIED),
            ],
        )?),
        Some(v) if v.is_object() => {
            let get = |k: &str,
                       table: &[(&str, BlendFactor)],
                       default: Option<BlendFactor>|
             -> R<BlendFactor> {
                match v.get(k) {
                    Some(x) => pick(
                        string(x, &format!("'blend'.'{k}'"))?,
                        &format!("'blend'.'{k}'"),
                        table,
                    ),
                    None => {
                        default.ok_or_else(|| TraceError(format!("'blend': missing key '{k}'")))
                    }
                }
            };
            let src = get("src", FACTORS, None)?;
            let dst = get("dst", FACTORS, None)?;
            let src_a = get("src_alpha", FACTORS, Some(src))?;
            let dst_a = get("dst_alpha", FACTORS, Some(dst))?;
            let op = match v.get("equation") {
                Some(x) => pick(string(x, "'blend'.'equation'")?, "'blend'.'equation'", OPS)?,
                None => BlendOp::Add,
            };
            Some(BlendState {
                color: BlendComponent { src, dst, op },
                alpha: BlendComponent {
                    src: src_a,
                    dst: dst_a,
                    op,
                },
            })
        }
        Some(v) => return fail(format!("'blend': expected a name or an object, found {v}")),
    };
    if let Some(c) = d.get("cull") {
        pipeline.raster.cull = pick(
            string(c, "'cull'")?,
            "'cull'",
            &[
                ("none", CullMode::None),
                ("back", CullMode::Back),
                ("front", CullMode::Front),
                ("front_and_back", CullMode::FrontAndBack),
            ],
        )?;
    }
    if let Some(f) = d.get("front_face") {
        pipeline.raster.front_face = pick(
            string(f, "'front_face'")?,
            "'front_face'",
            &[("ccw", FrontFace::Ccw), ("cw", FrontFace::Cw)],
        )?;
    }
    let texture = match d.get("texture") {
        None | Some(Value::Null) => None,
        Some(t) => Some(parse_texture(t, d.get("sampler"), dir, limits)?),
    };
    let program = match d.get("fragment") {
        None | Some(Value::Null) => None,
        Some(f) => Some(parse_fragment(f, dir, texture.is_some())?),
    };
    Ok(TraceDraw {
        vertices,
        indices,
        texture,
        pipeline,
        program,
    })
}

/// `"fragment": {"wgsl": CODE}` or `{"wgsl_file": PATH}`, with `"entry"` (default: the
/// module's fragment entry point): a WGSL program instead of the fixed one. Varyings by
/// location: 0 the colour, 1 the uv; the draw's texture binds as `tex` with its sampler
/// `tex_sampler`.
fn parse_fragment(
    f: &Value,
    dir: &Path,
    textured: bool,
) -> R<std::sync::Arc<protok_shader::Program>> {
    let (origin, code) = match (f.get("wgsl"), f.get("wgsl_file")) {
        (Some(c), None) => (
            "'fragment.wgsl'".to_string(),
            string(c, "'fragment.wgsl'")?.to_string(),
        ),
        (None, Some(p)) => {
            let path = dir.join(string(p, "'fragment.wgsl_file'")?);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                TraceError(format!("'fragment.wgsl_file': {}: {e}", path.display()))
            })?;
            (path.display().to_string(), text)
        }
        _ => return fail("'fragment': expected {\"wgsl\": code} or {\"wgsl_file\": path}"),
    };
    let module = protok_shader::ShaderModule::parse(&origin, &code, protok_shader::Language::Wgsl)
        .map_err(|e| TraceError(format!("'fragment': {e}")))?;
    let entry = match f.get("entry") {
        Some(e) => string(e, "'fragment.entry'")?.to_string(),
        None => module
            .entry_points()
            .into_iter()
            .find(|(_, s)| *s == protok_shader::Stage::Fragment)
            .map(|(n, _)| n)
            .ok_or_else(|| {
                TraceError("'fragment': the module has no fragment entry point".into())
            })?,
    };
    let program = module
        .program(&entry)
        .map_err(|e| TraceError(format!("'fragment': {e}")))?;
    if let Some(u) = program.uniforms().iter().find(|u| u.used) {
        return fail(format!(
            "'fragment': uniform `{}`: trace programs have no uniforms",
            u.name
        ));
    }
    for t in program.textures() {
        if t.name != "tex" || !textured {
            return fail(format!(
                "'fragment': texture `{}`: a trace program samples only `tex`, the draw's texture",
                t.name
            ));
        }
    }
    if let Some(s) = program.samplers().iter().find(|s| s.name != "tex_sampler") {
        return fail(format!(
            "'fragment': sampler `{}`: the draw's sampler is `tex_sampler`",
            s.name
        ));
    }
    if program.color_outputs() != 1 || program.writes_depth() {
        return fail("'fragment': the program writes one colour (@location(0)) and no depth");
    }
    Ok(program)
}

fn parse_texture(
    t: &Value,
    sampler: Option<&Value>,
    dir: &Path,
    limits: &Limits,
) -> R<(Texture, Sampler)> {
    let (w, h, rgba) = if let Some(png) = t.get("png") {
        let name = string(png, "'texture'.'png'")?;
        let path: PathBuf = dir.join(name);
        let img = load_png(&path, limits)
            .map_err(|e| {
                TraceError(format!(
                    "'texture'.'png': cannot load {}: {e}",
                    path.display()
                ))
            })?
            .to_rgba8();
        (img.width(), img.height(), img.into_raw())
    } else if let Some(c) = t.get("checker") {
        let size = c.get("size").and_then(Value::as_u64).ok_or_else(|| {
            TraceError("'texture'.'checker'.'size': expected a positive integer".into())
        })?;
        let cell = c.get("cell").and_then(Value::as_u64).ok_or_else(|| {
            TraceError("'texture'.'checker'.'cell': expected a positive integer".into())
        })?;
        if !(1..=4096).contains(&size) || cell == 0 {
            return fail(format!(
                "'texture'.'checker': size {size} must be in 1..=4096 and cell {cell} at least 1"
            ));
        }
        limits
            .check_texture("'texture'.'checker'", size as u32, size as u32, 1)
            .map_err(|e| TraceError(e.to_string()))?;
        let colors = list(
            c.get("colors")
                .ok_or_else(|| TraceError("'texture'.'checker': missing key 'colors'".into()))?,
            "'texture'.'checker'.'colors'",
        )?;
        if colors.len() != 2 {
            return fail("'texture'.'checker'.'colors': expected 2 colours");
        }
        let mut cs = [[0u8; 4]; 2];
        for (i, cv) in colors.iter().enumerate() {
            let f = floats::<4>(cv, &format!("'texture'.'checker'.'colors'[{i}]"))?;
            cs[i] = f.map(|x| x.clamp(0.0, 255.0) as u8);
        }
        (
            size as u32,
            size as u32,
            checker_rgba8(size as u32, cell as u32, cs[0], cs[1]),
        )
    } else {
        return fail("'texture': expected a 'png' or a 'checker' key");
    };
    let mipmaps = match t.get("mipmaps") {
        Some(m) => m.as_bool().ok_or_else(|| {
            TraceError(format!(
                "'texture'.'mipmaps': expected true or false, found {m}"
            ))
        })?,
        None => false,
    };
    let texture = if mipmaps {
        let levels =
            integer_mip_chain(w, h, rgba).map_err(|e| TraceError(format!("'texture': {e}")))?;
        Texture::from_levels(ColorFormat::Rgba8Unorm, levels)
    } else {
        Texture::new(w, h, ColorFormat::Rgba8Unorm, rgba)
    }
    .map_err(|e| TraceError(format!("'texture': {e}")))?;

    // The references are llvmpipe's: opt in to its piecewise-linear log2 in λ.
    let mut s = Sampler {
        lod_log2: LodLog2::PiecewiseLinear,
        ..Sampler::default()
    };
    if let Some(sv) = sampler {
        if !sv.is_object() {
            return fail(format!("'sampler': expected an object, found {sv}"));
        }
        if let Some(m) = sv.get("min") {
            let (f, mf) = pick(
                string(m, "'sampler'.'min'")?,
                "'sampler'.'min'",
                MIN_FILTERS,
            )?;
            s.min_filter = f;
            s.mip_filter = mf;
        }
        if let Some(m) = sv.get("mag") {
            s.mag_filter = pick(
                string(m, "'sampler'.'mag'")?,
                "'sampler'.'mag'",
                &[("NEAREST", Filter::Nearest), ("LINEAR", Filter::Linear)],
            )?;
        }
        if let Some(w) = sv.get("wrap_s") {
            s.wrap_u = pick(
                string(w, "'sampler'.'wrap_s'")?,
                "'sampler'.'wrap_s'",
                WRAPS,
            )?;
        }
        if let Some(w) = sv.get("wrap_t") {
            s.wrap_v = pick(
                string(w, "'sampler'.'wrap_t'")?,
                "'sampler'.'wrap_t'",
                WRAPS,
            )?;
        }
        if let Some(b) = sv.get("border_color") {
            let f = floats::<4>(b, "'sampler'.'border_color'")?;
            s.border = Vec4::new(f[0] as f32, f[1] as f32, f[2] as f32, f[3] as f32);
        }
    }
    if s.mip_filter != MipFilter::None && texture.mip_levels().len() == 1 && !mipmaps {
        // OpenGL: a mipmapped filter on an incomplete chain. The trace format builds chains
        // only with "mipmaps": true, so sample level 0 (as a complete 1-level chain would).
        s.max_lod = 0.0;
    }
    Ok((texture, s))
}

/// The tolerance classes of the trace README: the fraction of pixels within 1, 2 and 32 of
/// 255 on every channel, and whether they pass for an exact or a filtered trace.
#[derive(Clone, Copy, Debug)]
pub struct Comparison {
    /// Fraction within 1/255.
    pub within1: f64,
    /// Fraction within 2/255.
    pub within2: f64,
    /// Fraction within 32/255.
    pub within32: f64,
    /// Largest difference.
    pub max: u8,
}

impl Comparison {
    /// Compares two RGBA8 images of the same size.
    pub fn of(a: &[u8], b: &[u8]) -> Comparison {
        let n = (a.len() / 4).max(1) as f64;
        let (mut w1, mut w2, mut w32, mut max) = (0usize, 0usize, 0usize, 0u8);
        for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
            let d = pa
                .iter()
                .zip(pb)
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap_or(0);
            max = max.max(d);
            w1 += (d <= 1) as usize;
            w2 += (d <= 2) as usize;
            w32 += (d <= 32) as usize;
        }
        Comparison {
            within1: w1 as f64 / n,
            within2: w2 as f64 / n,
            within32: w32 as f64 / n,
            max,
        }
    }

    /// Whether it passes: exact traces need 99.9% within 1; filtered traces 99% within 2 and
    /// 99.5% within 32.
    pub fn passes(&self, filtered: bool) -> bool {
        if filtered {
            self.within2 >= 0.99 && self.within32 >= 0.995
        } else {
            self.within1 >= 0.999
        }
    }
}

/// Whether a trace samples with a LINEAR or mipmapped filter (the README's "filtered" class).
pub fn is_filtered(text: &str) -> bool {
    let Ok(v) = serde_json::from_str::<Value>(text) else {
        return false;
    };
    v.get("draws")
        .and_then(Value::as_array)
        .map(|draws| {
            draws.iter().any(|d| {
                d.get("texture").is_some() && {
                    let s = d.get("sampler");
                    let f = |k: &str| {
                        s.and_then(|s| s.get(k))
                            .and_then(Value::as_str)
                            .unwrap_or("LINEAR")
                            .to_string()
                    };
                    f("min") != "NEAREST" || f("mag") != "NEAREST"
                }
            })
        })
        .unwrap_or(false)
}
