//! Front ends: WGSL and GLSL source to a validated naga module, errors with their location.
use crate::{Engine, Error, Program, Result};
use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use std::sync::Arc;

/// A programmable stage a run-time program can fill.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Runs once per vertex.
    Vertex,
    /// Runs once per fragment, on 2x2 quads.
    Fragment,
}

impl Stage {
    /// The stage's name in effect files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Vertex => "vertex",
            Stage::Fragment => "fragment",
        }
    }
}

/// A shading language naga reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Language {
    /// WGSL: one module may hold several entry points of both stages.
    Wgsl,
    /// GLSL 4.50 (Vulkan flavour): one stage per source, entry point `main`.
    Glsl(Stage),
}

thread_local! {
    static ENGINE: std::cell::Cell<Option<Engine>> = const { std::cell::Cell::new(None) };
}

/// The engine [`ShaderModule::program`] compiles for: the one [`with_engine`] sets on this
/// thread, else the one `PROTOK_SHADER_ENGINE` names (`jit`, `interpreter`), else the JIT.
pub fn default_engine() -> Engine {
    ENGINE.with(|e| e.get()).unwrap_or_else(|| {
        std::env::var("PROTOK_SHADER_ENGINE")
            .ok()
            .and_then(|e| Engine::from_name(&e))
            .unwrap_or(Engine::Jit)
    })
}

/// Runs `f` with [`ShaderModule::program`] compiling for `engine` on this thread (effects
/// loaded inside run on it).
///
/// ```
/// use protok_shader::{with_engine, Engine, Language, ShaderModule};
/// let m = ShaderModule::parse("t.wgsl",
///     "@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }", Language::Wgsl).unwrap();
/// let p = with_engine(Engine::Interpreter, || m.program("fs").unwrap());
/// assert_eq!(p.engine(), Engine::Interpreter);
/// ```
pub fn with_engine<R>(engine: Engine, f: impl FnOnce() -> R) -> R {
    let before = ENGINE.with(|e| e.replace(Some(engine)));
    let r = f();
    ENGINE.with(|e| e.set(before));
    r
}

/// A parsed and validated module: its source, naga's IR and naga's analysis of it.
#[derive(Clone, Debug)]
pub struct ShaderModule {
    pub(crate) origin: String,
    pub(crate) source: Arc<str>,
    pub(crate) module: naga::Module,
    pub(crate) info: ModuleInfo,
}

/// An error at byte `offset` of `source`, with line and column.
pub(crate) fn source_error(origin: &str, source: &str, offset: usize, message: String) -> Error {
    let offset = offset.min(source.len());
    let prefix = &source[..offset];
    let line = prefix.matches('\n').count() as u32 + 1;
    let line_start = prefix.rfind('\n').map_or(0, |p| p + 1);
    Error::Source {
        origin: origin.to_string(),
        line,
        column: (offset - line_start) as u32 + 1,
        offset,
        message,
    }
}

impl ShaderModule {
    /// Parses and validates `source`; `origin` names it in messages (a file name).
    ///
    /// ```
    /// use protok_shader::{Error, Language, ShaderModule};
    /// let bad = "@fragment fn main() -> @location(0) vec4<f32> {\n  return vec4<f32>(1.0, 2.0);\n}";
    /// let Err(Error::Source { line, message, .. }) = ShaderModule::parse("bad.wgsl", bad, Language::Wgsl)
    ///     else { panic!() };
    /// assert_eq!(line, 2);
    /// assert!(!message.is_empty());
    /// ```
    pub fn parse(origin: &str, source: &str, language: Language) -> Result<ShaderModule> {
        let module = match language {
            Language::Wgsl => naga::front::wgsl::parse_str(source).map_err(|e| {
                let offset = e.location(source).map_or(0, |l| l.offset as usize);
                let mut message = e.message().to_string();
                for (_, label) in e.labels() {
                    if !label.is_empty() && !message.contains(label) {
                        message.push_str(": ");
                        message.push_str(label);
                    }
                }
                source_error(origin, source, offset, message)
            })?,
            Language::Glsl(stage) => {
                let options = naga::front::glsl::Options::from(match stage {
                    Stage::Vertex => naga::ShaderStage::Vertex,
                    Stage::Fragment => naga::ShaderStage::Fragment,
                });
                naga::front::glsl::Frontend::default()
                    .parse(&options, source)
                    .map_err(|e| match e.errors.first() {
                        Some(first) => {
                            let offset = first.meta.to_range().map_or(0, |r| r.start);
                            source_error(origin, source, offset, first.kind.to_string())
                        }
                        None => source_error(origin, source, 0, "GLSL parse error".into()),
                    })?
            }
        };
        let info = Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&module)
            .map_err(|e| {
                let offset = e
                    .spans()
                    .next()
                    .and_then(|(span, _)| span.to_range())
                    .map_or(0, |r| r.start);
                let mut message = e.as_inner().to_string();
                let mut source_err: Option<&dyn std::error::Error> =
                    std::error::Error::source(e.as_inner());
                while let Some(s) = source_err {
                    message.push_str(": ");
                    message.push_str(&s.to_string());
                    source_err = s.source();
                }
                source_error(origin, source, offset, message)
            })?;
        Ok(ShaderModule {
            origin: origin.to_string(),
            source: source.into(),
            module,
            info,
        })
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The file (or label) the module came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Entry points of the stages protok runs, in source order: (name, stage).
    pub fn entry_points(&self) -> Vec<(String, Stage)> {
        self.module
            .entry_points
            .iter()
            .filter_map(|e| {
                let stage = match e.stage {
                    naga::ShaderStage::Vertex => Stage::Vertex,
                    naga::ShaderStage::Fragment => Stage::Fragment,
                    _ => return None,
                };
                Some((e.name.clone(), stage))
            })
            .collect()
    }

    /// Lowers entry point `entry` for execution by the default engine: the JIT, or the
    /// interpreter where the JIT cannot compile it ([`Program::jit_fallback`] says why), or
    /// the engine `PROTOK_SHADER_ENGINE` names (`jit`, `interpreter`).
    pub fn program(&self, entry: &str) -> Result<Arc<Program>> {
        self.program_with(entry, default_engine())
    }

    /// Lowers entry point `entry` for `engine`.
    pub fn program_with(&self, entry: &str, engine: Engine) -> Result<Arc<Program>> {
        let p = self.lower(entry)?;
        Ok(Arc::new(match engine {
            Engine::Interpreter => p,
            Engine::Jit => p.with_engine(Engine::Jit),
        }))
    }

    fn lower(&self, entry: &str) -> Result<Program> {
        let index = self
            .module
            .entry_points
            .iter()
            .position(|e| e.name == entry)
            .ok_or_else(|| Error::Unsupported {
                origin: self.origin.clone(),
                entry: entry.to_string(),
                message: format!(
                    "no such entry point; the module has: {}",
                    self.module
                        .entry_points
                        .iter()
                        .map(|e| e.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
        crate::lower::lower(self, index)
    }
}
