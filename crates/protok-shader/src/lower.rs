//! Lowering: one naga entry point to a register program.
//!
//! Every function call is inlined (WGSL and GLSL forbid recursion), every expression gets
//! its registers (or aliases those of the value it reads: swizzles of contiguous
//! components, constant indexing, uniform loads), constants are written once into the
//! register template, and pointers are resolved at lowering time to a variable's registers
//! plus, for dynamic indexing, a per-lane offset register. Out-of-range dynamic indices are
//! clamped to the last element (robust access, as Vulkan's robustBufferAccess allows).
use crate::exec::{Axis, BinOp, Case, FetchOp, Fun, Kind, Lane, Level, Op, RelFun, SampleOp, UnOp};
use crate::front::ShaderModule;
use crate::{Error, Result, Stage};
use naga::valid::FunctionInfo;
use naga::{
    AddressSpace, ArraySize, Binding, BuiltIn, Expression, Function, Handle, ImageClass,
    ImageDimension, Literal, MathFunction, Module, ScalarKind, Statement, TypeInner,
};

/// The type of a uniform field as the caller sets it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldType {
    /// `f32` or `vecN<f32>` (the component count).
    Float(u8),
    /// `i32` or `vecN<i32>`.
    Int(u8),
    /// `u32` or `vecN<u32>`.
    Uint(u8),
    /// `bool` or `vecN<bool>`.
    Bool(u8),
    /// `matCxR<f32>`, column-major.
    Matrix {
        /// Columns.
        columns: u8,
        /// Rows.
        rows: u8,
    },
}

impl FieldType {
    /// Number of 32-bit components.
    pub fn components(self) -> usize {
        match self {
            FieldType::Float(n) | FieldType::Int(n) | FieldType::Uint(n) | FieldType::Bool(n) => {
                n as usize
            }
            FieldType::Matrix { columns, rows } => columns as usize * rows as usize,
        }
    }
    /// The WGSL spelling, for messages.
    pub fn wgsl(self) -> String {
        let (s, n) = match self {
            FieldType::Float(n) => ("f32", n),
            FieldType::Int(n) => ("i32", n),
            FieldType::Uint(n) => ("u32", n),
            FieldType::Bool(n) => ("bool", n),
            FieldType::Matrix { columns, rows } => return format!("mat{columns}x{rows}<f32>"),
        };
        if n == 1 {
            s.to_string()
        } else {
            format!("vec{n}<{s}>")
        }
    }
}

/// One field of the program's uniforms, set by name at draw time.
#[derive(Clone, Debug, PartialEq)]
pub struct UniformField {
    /// The struct member's name (`outer.inner` when nested, `name[i]` in arrays), or the
    /// variable's name for a uniform that is not a struct.
    pub name: String,
    /// Its type.
    pub ty: FieldType,
    /// Whether the entry point reads it (a uniform block shared by several entry points
    /// holds fields some of them never read).
    pub used: bool,
    pub(crate) slot: u32,
}

/// The shape of a texture binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextureDim {
    /// `texture_2d`.
    D2,
    /// `texture_2d_array`.
    D2Array,
    /// `texture_cube`.
    Cube,
    /// `texture_3d`.
    D3,
}

/// A texture the program samples, bound by the variable's name.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureBinding {
    /// The variable's name.
    pub name: String,
    /// Its shape.
    pub dim: TextureDim,
    /// A depth texture (`texture_depth_2d`: one component).
    pub depth: bool,
}

/// A sampler the program uses, bound by the variable's name.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplerBinding {
    /// The variable's name.
    pub name: String,
    /// `sampler_comparison`.
    pub comparison: bool,
}

/// A builtin input or output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// Clip position (vertex output) or `gl_FragCoord` (fragment input).
    Position,
    /// `front_facing`.
    FrontFacing,
    /// `vertex_index`.
    VertexIndex,
    /// `instance_index`.
    InstanceIndex,
    /// `frag_depth`.
    FragDepth,
}

/// Where an entry point's input or output goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Io {
    Location(u32),
    Builtin(Builtin),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct IoMap {
    pub slot: u32,
    pub n: u32,
    pub io: Io,
}

/// One entry point lowered for execution.
#[derive(Clone, Debug)]
pub struct Program {
    pub(crate) stage: Stage,
    pub(crate) origin: String,
    pub(crate) entry: String,
    pub(crate) ops: Vec<Op>,
    pub(crate) template: Vec<Lane>,
    pub(crate) uniforms: Vec<UniformField>,
    pub(crate) textures: Vec<TextureBinding>,
    pub(crate) samplers: Vec<SamplerBinding>,
    pub(crate) inputs: Vec<IoMap>,
    pub(crate) outputs: Vec<IoMap>,
    pub(crate) may_discard: bool,
    pub(crate) jit: Option<std::sync::Arc<crate::jit::JitCode>>,
    pub(crate) jit_fallback: Option<String>,
}

/// Which engine runs a program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The reference: the register program interpreted, operation by operation.
    Interpreter,
    /// The register program compiled by Cranelift to native SIMD code.
    Jit,
}

impl Engine {
    /// The engine's name (`interpreter`, `jit`).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Interpreter => "interpreter",
            Engine::Jit => "jit",
        }
    }
    /// The engine of a name.
    pub fn from_name(n: &str) -> Option<Engine> {
        match n {
            "interpreter" => Some(Engine::Interpreter),
            "jit" => Some(Engine::Jit),
            _ => None,
        }
    }
}

impl Program {
    /// The engine that runs it.
    pub fn engine(&self) -> Engine {
        if self.jit.is_some() {
            Engine::Jit
        } else {
            Engine::Interpreter
        }
    }
    /// Why the JIT was asked for and the interpreter runs the program instead.
    pub fn jit_fallback(&self) -> Option<&str> {
        self.jit_fallback.as_deref()
    }
    /// The program compiled for `engine` (the JIT falls back to the interpreter, reported by
    /// [`Program::jit_fallback`], where it cannot compile it).
    pub fn with_engine(&self, engine: Engine) -> Program {
        let mut p = self.clone();
        match engine {
            Engine::Interpreter => {
                p.jit = None;
                p.jit_fallback = None;
            }
            Engine::Jit if p.jit.is_none() => match crate::jit::compile(&p.ops, p.template.len()) {
                Ok(code) => {
                    p.jit = Some(std::sync::Arc::new(code));
                    p.jit_fallback = None;
                }
                Err(e) => p.jit_fallback = Some(e),
            },
            Engine::Jit => {}
        }
        p
    }
    /// The stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }
    /// The entry point's name.
    pub fn entry(&self) -> &str {
        &self.entry
    }
    /// The file (or label) of its source.
    pub fn origin(&self) -> &str {
        &self.origin
    }
    /// Its uniform fields, in declaration order.
    pub fn uniforms(&self) -> &[UniformField] {
        &self.uniforms
    }
    /// Its textures.
    pub fn textures(&self) -> &[TextureBinding] {
        &self.textures
    }
    /// Its samplers.
    pub fn samplers(&self) -> &[SamplerBinding] {
        &self.samplers
    }
    /// Input locations with their component counts.
    pub fn input_locations(&self) -> Vec<(u32, usize)> {
        locations(&self.inputs)
    }
    /// Output locations with their component counts (fragment: the colour targets).
    pub fn output_locations(&self) -> Vec<(u32, usize)> {
        locations(&self.outputs)
    }
    /// The number of colour targets a fragment program writes (highest location + 1).
    pub fn color_outputs(&self) -> usize {
        self.output_locations()
            .iter()
            .map(|(l, _)| *l as usize + 1)
            .max()
            .unwrap_or(0)
    }
    /// Whether it writes `frag_depth`.
    pub fn writes_depth(&self) -> bool {
        self.outputs
            .iter()
            .any(|o| o.io == Io::Builtin(Builtin::FragDepth))
    }
    /// Whether it may `discard`.
    pub fn may_discard(&self) -> bool {
        self.may_discard
    }
    /// The registers one invocation uses (of four lanes each).
    pub fn registers(&self) -> usize {
        self.template.len()
    }
    /// The index of a uniform field by name.
    pub fn uniform(&self, name: &str) -> Option<usize> {
        self.uniforms.iter().position(|u| u.name == name)
    }
}

fn locations(io: &[IoMap]) -> Vec<(u32, usize)> {
    io.iter()
        .filter_map(|m| match m.io {
            Io::Location(l) => Some((l, m.n as usize)),
            Io::Builtin(_) => None,
        })
        .collect()
}

/// How an expression's value is reached.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Val {
    None,
    Reg {
        slot: u32,
        n: u32,
    },
    /// A place: `n` components at `base` (+ the per-lane offsets in `off`).
    Ptr {
        base: u32,
        n: u32,
        off: Option<u32>,
        readonly: bool,
    },
    Texture(u32),
    Sampler(u32),
}

struct Lower<'m> {
    m: &'m Module,
    sm: &'m ShaderModule,
    entry: String,
    template: Vec<Lane>,
    globals: Vec<Val>,
    uniforms: Vec<UniformField>,
    textures: Vec<TextureBinding>,
    samplers: Vec<SamplerBinding>,
    may_discard: bool,
    depth: u32,
    /// Uniform registers read: (first, count).
    uniform_reads: Vec<(u32, u32)>,
}

struct Inst<'f> {
    func: &'f Function,
    finfo: &'f FunctionInfo,
    vals: Vec<Val>,
    args: Vec<Val>,
    locals: Vec<u32>,
    /// Registers of the return value.
    result: Option<(u32, u32)>,
    /// Constant expressions evaluated before the body.
    pre: Vec<bool>,
}

pub(crate) fn lower(sm: &ShaderModule, index: usize) -> Result<Program> {
    let m = &sm.module;
    let ep = &m.entry_points[index];
    let stage = match ep.stage {
        naga::ShaderStage::Vertex => Stage::Vertex,
        naga::ShaderStage::Fragment => Stage::Fragment,
        other => {
            return Err(Error::Unsupported {
                origin: sm.origin.clone(),
                entry: ep.name.clone(),
                message: format!(
                    "{other:?} shaders are not run by protok (vertex and fragment are)"
                ),
            })
        }
    };
    let mut lw = Lower {
        m,
        sm,
        entry: ep.name.clone(),
        template: Vec::new(),
        globals: Vec::new(),
        uniforms: Vec::new(),
        textures: Vec::new(),
        samplers: Vec::new(),
        may_discard: false,
        depth: 0,
        uniform_reads: Vec::new(),
    };
    let mut ops = Vec::new();
    lw.lower_globals(&mut ops, sm.info.get_entry_point(index))?;
    let f = &ep.function;
    // Inputs.
    let mut inputs = Vec::new();
    let mut args = Vec::new();
    for a in &f.arguments {
        let n = lw.size(a.ty)?;
        let slot = lw.alloc(n);
        lw.io_maps(a.ty, a.binding.as_ref(), slot, &mut inputs, true)?;
        args.push(Val::Reg { slot, n });
    }
    let mut outputs = Vec::new();
    let result = match &f.result {
        Some(r) => {
            let n = lw.size(r.ty)?;
            let slot = lw.alloc(n);
            lw.io_maps(r.ty, r.binding.as_ref(), slot, &mut outputs, false)?;
            Some((slot, n))
        }
        None => None,
    };
    for o in &outputs {
        match (stage, o.io) {
            (Stage::Vertex, Io::Builtin(Builtin::FragDepth))
            | (Stage::Fragment, Io::Builtin(Builtin::Position)) => {
                return Err(lw.unsupported(format!("{:?} is not an output of this stage", o.io)))
            }
            _ => {}
        }
    }
    if stage == Stage::Vertex
        && !outputs
            .iter()
            .any(|o| o.io == Io::Builtin(Builtin::Position))
    {
        return Err(lw.unsupported("a vertex entry point must output @builtin(position)".into()));
    }
    let finfo = sm.info.get_entry_point(index);
    if let Some((slot, n)) = result {
        let zero = lw.alloc(n);
        ops.push(Op::Copy {
            dst: slot,
            src: zero,
            n,
        });
    }
    let body = lw.lower_function(f, finfo, args, result)?;
    ops.extend(body);
    for u in lw.uniforms.iter_mut() {
        let (a, n) = (u.slot, u.ty.components() as u32);
        u.used = lw
            .uniform_reads
            .iter()
            .any(|&(b, m)| b < a + n && a < b.saturating_add(m));
    }
    Ok(Program {
        stage,
        origin: sm.origin.clone(),
        entry: ep.name.clone(),
        ops,
        template: lw.template,
        uniforms: lw.uniforms,
        textures: lw.textures,
        samplers: lw.samplers,
        inputs,
        outputs,
        may_discard: lw.may_discard,
        jit: None,
        jit_fallback: None,
    })
}

fn scalar_kind(k: ScalarKind) -> Option<Kind> {
    match k {
        ScalarKind::Float => Some(Kind::F),
        ScalarKind::Sint => Some(Kind::I),
        ScalarKind::Uint => Some(Kind::U),
        ScalarKind::Bool => Some(Kind::B),
        _ => None,
    }
}

fn is_const_index(func: &Function, h: Handle<Expression>) -> Option<u32> {
    match func.expressions[h] {
        Expression::Literal(Literal::I32(i)) if i >= 0 => Some(i as u32),
        Expression::Literal(Literal::U32(u)) => Some(u),
        _ => None,
    }
}

impl<'m> Lower<'m> {
    fn unsupported(&self, message: String) -> Error {
        Error::Unsupported {
            origin: self.sm.origin.clone(),
            entry: self.entry.clone(),
            message,
        }
    }

    fn alloc(&mut self, n: u32) -> u32 {
        let s = self.template.len() as u32;
        self.template
            .resize(self.template.len() + n.max(1) as usize, [0; 4]);
        s
    }

    fn konst(&mut self, bits: &[u32]) -> u32 {
        let s = self.alloc(bits.len() as u32);
        for (i, v) in bits.iter().enumerate() {
            self.template[s as usize + i] = [*v; 4];
        }
        s
    }

    /// Flattened 32-bit components of a type.
    fn size(&self, ty: Handle<naga::Type>) -> Result<u32> {
        self.inner_size(&self.m.types[ty].inner)
    }

    fn inner_size(&self, inner: &TypeInner) -> Result<u32> {
        Ok(match *inner {
            TypeInner::Scalar(s) => self.scalar_ok(s)?,
            TypeInner::Vector { size, scalar } => self.scalar_ok(scalar)? * size as u32,
            TypeInner::Matrix {
                columns,
                rows,
                scalar,
            } => self.scalar_ok(scalar)? * columns as u32 * rows as u32,
            TypeInner::Array { base, size, .. } => match size {
                ArraySize::Constant(n) => self.size(base)? * n.get(),
                _ => return Err(self.unsupported("runtime-sized arrays are not supported".into())),
            },
            TypeInner::Struct { ref members, .. } => {
                let mut s = 0;
                for mem in members {
                    s += self.size(mem.ty)?;
                }
                s
            }
            TypeInner::Pointer { .. } | TypeInner::ValuePointer { .. } => 0,
            TypeInner::Image { .. } | TypeInner::Sampler { .. } => 0,
            ref other => return Err(self.unsupported(format!("type {other:?} is not supported"))),
        })
    }

    fn scalar_ok(&self, s: naga::Scalar) -> Result<u32> {
        match (s.kind, s.width) {
            (ScalarKind::Bool, _) | (_, 4) => Ok(1),
            _ => Err(self.unsupported(format!(
                "{:?} of {} bytes is not supported (32-bit scalars and bool are)",
                s.kind, s.width
            ))),
        }
    }

    fn field_type(&self, inner: &TypeInner) -> Option<FieldType> {
        let f = |k: ScalarKind, n: u8| match k {
            ScalarKind::Float => Some(FieldType::Float(n)),
            ScalarKind::Sint => Some(FieldType::Int(n)),
            ScalarKind::Uint => Some(FieldType::Uint(n)),
            ScalarKind::Bool => Some(FieldType::Bool(n)),
            _ => None,
        };
        match *inner {
            TypeInner::Scalar(s) => f(s.kind, 1),
            TypeInner::Vector { size, scalar } => f(scalar.kind, size as u8),
            TypeInner::Matrix { columns, rows, .. } => Some(FieldType::Matrix {
                columns: columns as u8,
                rows: rows as u8,
            }),
            _ => None,
        }
    }

    /// Registers the uniform fields of a value of type `ty` at `slot`.
    fn uniform_fields(&mut self, name: String, ty: Handle<naga::Type>, slot: u32) -> Result<()> {
        let inner = &self.m.types[ty].inner;
        if let Some(ft) = self.field_type(inner) {
            self.uniforms.push(UniformField {
                name,
                ty: ft,
                used: false,
                slot,
            });
            return Ok(());
        }
        match *inner {
            TypeInner::Struct { ref members, .. } => {
                let mut off = slot;
                for mem in members {
                    let n = mem.name.clone().unwrap_or_default();
                    let full = if name.is_empty() {
                        n
                    } else {
                        format!("{name}.{n}")
                    };
                    self.uniform_fields(full, mem.ty, off)?;
                    off += self.size(mem.ty)?;
                }
                Ok(())
            }
            TypeInner::Array { base, size, .. } => {
                let n = match size {
                    ArraySize::Constant(n) => n.get(),
                    _ => return Err(self.unsupported("runtime-sized uniform arrays".into())),
                };
                let e = self.size(base)?;
                for i in 0..n {
                    self.uniform_fields(format!("{name}[{i}]"), base, slot + i * e)?;
                }
                Ok(())
            }
            ref other => Err(self.unsupported(format!("uniform of type {other:?}"))),
        }
    }

    fn lower_globals(&mut self, ops: &mut Vec<Op>, ep: &FunctionInfo) -> Result<()> {
        let m = self.m;
        for (h, g) in m.global_variables.iter() {
            let name = g
                .name
                .clone()
                .unwrap_or_else(|| format!("global{}", h.index()));
            let inner = &m.types[g.ty].inner;
            // Globals the entry point never touches (a module shared by several entry
            // points) bind nothing.
            if ep[h].is_empty() {
                self.globals.push(Val::None);
                continue;
            }
            let v = match (g.space, inner) {
                (_, TypeInner::Image { dim, arrayed, class }) => {
                    let dim = match (dim, arrayed) {
                        (ImageDimension::D2, false) => crate::TextureDim::D2,
                        (ImageDimension::D2, true) => crate::TextureDim::D2Array,
                        (ImageDimension::Cube, false) => crate::TextureDim::Cube,
                        (ImageDimension::D3, false) => crate::TextureDim::D3,
                        _ => {
                            return Err(self.unsupported(format!(
                                "texture `{name}`: {dim:?} (arrayed: {arrayed}) textures are not supported"
                            )))
                        }
                    };
                    let depth = match class {
                        ImageClass::Sampled { multi: false, .. } => false,
                        ImageClass::Depth { multi: false } => true,
                        other => {
                            return Err(self.unsupported(format!(
                                "texture `{name}`: {other:?} textures are not supported"
                            )))
                        }
                    };
                    self.textures.push(TextureBinding { name, dim, depth });
                    Val::Texture(self.textures.len() as u32 - 1)
                }
                (_, TypeInner::Sampler { comparison }) => {
                    self.samplers.push(SamplerBinding {
                        name,
                        comparison: *comparison,
                    });
                    Val::Sampler(self.samplers.len() as u32 - 1)
                }
                (AddressSpace::Uniform | AddressSpace::Immediate, _) => {
                    let n = self.size(g.ty)?;
                    let slot = self.alloc(n);
                    let prefix = if matches!(inner, TypeInner::Struct { .. }) {
                        String::new()
                    } else {
                        name
                    };
                    self.uniform_fields(prefix, g.ty, slot)?;
                    Val::Ptr {
                        base: slot,
                        n,
                        off: None,
                        readonly: true,
                    }
                }
                (AddressSpace::Private, _) => {
                    let n = self.size(g.ty)?;
                    let slot = self.alloc(n);
                    if let Some(init) = g.init {
                        let bits = self.const_bits(init)?;
                        let src = self.konst(&bits);
                        ops.push(Op::Copy { dst: slot, src, n });
                    } else {
                        let zero = self.alloc(n);
                        ops.push(Op::Copy {
                            dst: slot,
                            src: zero,
                            n,
                        });
                    }
                    Val::Ptr {
                        base: slot,
                        n,
                        off: None,
                        readonly: false,
                    }
                }
                (space, _) => {
                    return Err(self.unsupported(format!(
                        "global `{name}` in address space {space:?} is not supported (uniform, private, textures and samplers are)"
                    )))
                }
            };
            self.globals.push(v);
        }
        Ok(())
    }

    /// The bits of a constant expression of the global arena.
    fn const_bits(&self, h: Handle<Expression>) -> Result<Vec<u32>> {
        let e = &self.m.global_expressions[h];
        Ok(match *e {
            Expression::Literal(l) => vec![self.literal(l)?],
            Expression::Constant(c) => self.const_bits(self.m.constants[c].init)?,
            Expression::ZeroValue(ty) => vec![0; self.size(ty)? as usize],
            Expression::Compose { ref components, .. } => {
                let mut v = Vec::new();
                for c in components {
                    v.extend(self.const_bits(*c)?);
                }
                v
            }
            Expression::Splat { size, value } => {
                let one = self.const_bits(value)?;
                one.repeat(size as usize)
            }
            ref other => return Err(self.unsupported(format!("constant expression {other:?}"))),
        })
    }

    fn literal(&self, l: Literal) -> Result<u32> {
        Ok(match l {
            Literal::F32(v) => v.to_bits(),
            Literal::F64(v) | Literal::AbstractFloat(v) => (v as f32).to_bits(),
            Literal::I32(v) => v as u32,
            Literal::U32(v) => v,
            Literal::AbstractInt(v) => v as i32 as u32,
            Literal::Bool(v) => v as u32,
            other => return Err(self.unsupported(format!("literal {other:?}"))),
        })
    }

    fn io_maps(
        &self,
        ty: Handle<naga::Type>,
        binding: Option<&Binding>,
        slot: u32,
        out: &mut Vec<IoMap>,
        input: bool,
    ) -> Result<()> {
        let n = self.size(ty)?;
        match binding {
            Some(Binding::Location { location, .. }) => {
                match &self.m.types[ty].inner {
                    TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. }
                        if s.kind == ScalarKind::Float => {}
                    other => {
                        return Err(self.unsupported(format!(
                            "@location({location}) of type {other:?}: locations carry f32 scalars and vectors"
                        )))
                    }
                }
                out.push(IoMap {
                    slot,
                    n,
                    io: Io::Location(*location),
                });
            }
            Some(Binding::BuiltIn(b)) => {
                let bi = match b {
                    BuiltIn::Position { .. } => Builtin::Position,
                    BuiltIn::FrontFacing if input => Builtin::FrontFacing,
                    BuiltIn::VertexIndex if input => Builtin::VertexIndex,
                    BuiltIn::InstanceIndex if input => Builtin::InstanceIndex,
                    BuiltIn::FragDepth if !input => Builtin::FragDepth,
                    other => {
                        return Err(self.unsupported(format!(
                            "builtin {other:?} is not supported (position, front_facing, vertex_index, instance_index, frag_depth are)"
                        )))
                    }
                };
                out.push(IoMap {
                    slot,
                    n,
                    io: Io::Builtin(bi),
                });
            }
            None => match &self.m.types[ty].inner {
                TypeInner::Struct { members, .. } => {
                    let mut off = slot;
                    for mem in members {
                        self.io_maps(mem.ty, mem.binding.as_ref(), off, out, input)?;
                        off += self.size(mem.ty)?;
                    }
                }
                _ => {
                    return Err(self.unsupported("an entry point argument without a binding".into()))
                }
            },
        }
        Ok(())
    }

    fn lower_function(
        &mut self,
        func: &Function,
        finfo: &FunctionInfo,
        args: Vec<Val>,
        result: Option<(u32, u32)>,
    ) -> Result<Vec<Op>> {
        self.depth += 1;
        if self.depth > 64 {
            return Err(self.unsupported("calls nested deeper than 64".into()));
        }
        let mut inst = Inst {
            func,
            finfo,
            vals: vec![Val::None; func.expressions.len()],
            args,
            locals: Vec::new(),
            result,
            pre: vec![false; func.expressions.len()],
        };
        let mut emitted = vec![false; func.expressions.len()];
        mark_emitted(&func.body, &mut emitted);
        let mut ops = Vec::new();
        for (h, e) in func.expressions.iter() {
            // Locals are set up below; their handles resolve once they are.
            if matches!(e, Expression::CallResult(_) | Expression::LocalVariable(_)) {
                continue;
            }
            // Constant expressions (which a front end may also cover by an Emit, and which
            // initialise locals) are evaluated once here, before the body.
            let constant = match e {
                Expression::Literal(_) | Expression::Constant(_) | Expression::ZeroValue(_) => true,
                Expression::Compose { components, .. } => {
                    components.iter().all(|c| inst.pre[c.index()])
                }
                Expression::Splat { value, .. } => inst.pre[value.index()],
                _ => false,
            };
            if emitted[h.index()] && !constant {
                continue;
            }
            self.expr(&mut inst, h, &mut ops)?;
            inst.pre[h.index()] = constant;
        }
        for (_, lv) in func.local_variables.iter() {
            let n = self.size(lv.ty)?;
            let slot = self.alloc(n);
            let src = match lv.init {
                Some(init) => match inst.vals[init.index()] {
                    Val::Reg { slot, .. } => slot,
                    Val::None => {
                        // An initialiser that is emitted later is stored where it is.
                        self.alloc(n)
                    }
                    _ => return Err(self.unsupported("local initialiser".into())),
                },
                None => self.alloc(n),
            };
            ops.push(Op::Copy { dst: slot, src, n });
            inst.locals.push(slot);
        }
        for (h, e) in func.expressions.iter() {
            if let Expression::LocalVariable(l) = e {
                let n = self.size(func.local_variables[*l].ty)?;
                inst.vals[h.index()] = Val::Ptr {
                    base: inst.locals[l.index()],
                    n,
                    off: None,
                    readonly: false,
                };
            }
        }
        self.block(&mut inst, &func.body, &mut ops)?;
        self.depth -= 1;
        Ok(ops)
    }

    fn block(&mut self, inst: &mut Inst, b: &naga::Block, ops: &mut Vec<Op>) -> Result<()> {
        for st in b.iter() {
            self.statement(inst, st, ops)?;
        }
        Ok(())
    }

    fn sub_block(&mut self, inst: &mut Inst, b: &naga::Block) -> Result<Vec<Op>> {
        let mut ops = Vec::new();
        self.block(inst, b, &mut ops)?;
        Ok(ops)
    }

    fn reg(&self, inst: &Inst, h: Handle<Expression>) -> Result<(u32, u32)> {
        match inst.vals[h.index()] {
            Val::Reg { slot, n } => Ok((slot, n)),
            other => Err(self.unsupported(format!(
                "expression {:?} used as a value ({other:?})",
                inst.func.expressions[h]
            ))),
        }
    }

    fn statement(&mut self, inst: &mut Inst, st: &Statement, ops: &mut Vec<Op>) -> Result<()> {
        match *st {
            Statement::Emit(ref range) => {
                for h in range.clone() {
                    if !inst.pre[h.index()] {
                        self.expr(inst, h, ops)?;
                    }
                }
            }
            Statement::Block(ref b) => self.block(inst, b, ops)?,
            Statement::If {
                condition,
                ref accept,
                ref reject,
            } => {
                let (cond, _) = self.reg(inst, condition)?;
                let then = self.sub_block(inst, accept)?;
                let els = self.sub_block(inst, reject)?;
                ops.push(Op::If { cond, then, els });
            }
            Statement::Switch {
                selector,
                ref cases,
            } => {
                let (sel, _) = self.reg(inst, selector)?;
                let mut cs = Vec::new();
                for c in cases {
                    let body = self.sub_block(inst, &c.body)?;
                    cs.push(match c.value {
                        naga::SwitchValue::I32(v) => Case::Value(v as u32, body, c.fall_through),
                        naga::SwitchValue::U32(v) => Case::Value(v, body, c.fall_through),
                        naga::SwitchValue::Default => Case::Default(body, c.fall_through),
                    });
                }
                ops.push(Op::Switch { sel, cases: cs });
            }
            Statement::Loop {
                ref body,
                ref continuing,
                break_if,
            } => {
                let body = self.sub_block(inst, body)?;
                let mut cont = Vec::new();
                self.block(inst, continuing, &mut cont)?;
                let break_if = match break_if {
                    Some(h) => Some(self.reg(inst, h)?.0),
                    None => None,
                };
                ops.push(Op::Loop {
                    body,
                    cont,
                    break_if,
                });
            }
            Statement::Break => ops.push(Op::Break),
            Statement::Continue => ops.push(Op::Continue),
            Statement::Kill => {
                self.may_discard = true;
                ops.push(Op::Kill);
            }
            Statement::Return { value } => {
                let value = match (value, inst.result) {
                    (Some(v), Some((dst, n))) => {
                        let (src, _) = self.reg(inst, v)?;
                        Some((dst, src, n))
                    }
                    _ => None,
                };
                ops.push(Op::Return { value });
            }
            Statement::Store { pointer, value } => {
                let (src, _) = self.reg(inst, value)?;
                match inst.vals[pointer.index()] {
                    Val::Ptr {
                        base,
                        n,
                        off,
                        readonly: false,
                    } => ops.push(match off {
                        None => Op::Store { dst: base, src, n },
                        Some(off) => Op::StoreDyn { base, src, n, off },
                    }),
                    _ => return Err(self.unsupported("a store to something not a variable".into())),
                }
            }
            Statement::Call {
                function,
                ref arguments,
                result,
            } => {
                let callee = &self.m.functions[function];
                let args: Vec<Val> = arguments.iter().map(|a| inst.vals[a.index()]).collect();
                let res = match (&callee.result, result) {
                    (Some(r), Some(h)) => {
                        let n = self.size(r.ty)?;
                        let slot = self.alloc(n);
                        inst.vals[h.index()] = Val::Reg { slot, n };
                        // Returns write it under the mask: every invocation starts it at
                        // zero, so lanes that do not return read no earlier invocation's.
                        let zero = self.alloc(n);
                        ops.push(Op::Copy {
                            dst: slot,
                            src: zero,
                            n,
                        });
                        Some((slot, n))
                    }
                    _ => None,
                };
                let finfo = &self.sm.info[function];
                let body = self.lower_function(callee, finfo, args, res)?;
                ops.push(Op::Call { body });
            }
            Statement::ControlBarrier(_) | Statement::MemoryBarrier(_) => {}
            ref other => {
                return Err(self.unsupported(format!("statement {other:?} is not supported")))
            }
        }
        Ok(())
    }

    fn inner<'a>(&'a self, inst: &'a Inst, h: Handle<Expression>) -> &'a TypeInner {
        inst.finfo[h].ty.inner_with(&self.m.types)
    }

    fn kind(&self, inst: &Inst, h: Handle<Expression>) -> Result<Kind> {
        let k = match *self.inner(inst, h) {
            TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. } => scalar_kind(s.kind),
            TypeInner::Matrix { scalar, .. } => scalar_kind(scalar.kind),
            _ => None,
        };
        k.ok_or_else(|| self.unsupported(format!("operand {:?}", inst.func.expressions[h])))
    }

    /// The element size and count of indexing into `inner`.
    fn elements(&self, inner: &TypeInner) -> Result<(u32, u32)> {
        Ok(match *inner {
            TypeInner::Vector { size, .. } => (1, size as u32),
            TypeInner::Matrix { columns, rows, .. } => (rows as u32, columns as u32),
            TypeInner::Array { base, size, .. } => match size {
                ArraySize::Constant(n) => (self.size(base)?, n.get()),
                _ => return Err(self.unsupported("runtime-sized arrays".into())),
            },
            TypeInner::ValuePointer { size: Some(s), .. } => (1, s as u32),
            TypeInner::Pointer { base, .. } => return self.elements(&self.m.types[base].inner),
            ref other => return Err(self.unsupported(format!("indexing into {other:?}"))),
        })
    }

    /// Static offset and size of member/element `index` of `inner`.
    fn member(&self, inner: &TypeInner, index: u32) -> Result<(u32, u32)> {
        match *inner {
            TypeInner::Struct { ref members, .. } => {
                let mut off = 0;
                for mem in &members[..index as usize] {
                    off += self.size(mem.ty)?;
                }
                Ok((off, self.size(members[index as usize].ty)?))
            }
            TypeInner::Pointer { base, .. } => self.member(&self.m.types[base].inner, index),
            _ => {
                let (e, count) = self.elements(inner)?;
                Ok((index.min(count - 1) * e, e))
            }
        }
    }

    /// `x^e` for a constant integer exponent by squaring, as shader compilers (and Rust's
    /// `powi`) evaluate a constant exponent: `res *= square` for each set bit, low first.
    fn pow_by_squaring(&mut self, ops: &mut Vec<Op>, x: u32, n: u32, e: u32) -> Val {
        let mul = |lw: &mut Self, ops: &mut Vec<Op>, a: u32, b: u32| {
            let dst = lw.alloc(n);
            ops.push(Op::Bin {
                op: BinOp::Mul,
                kind: Kind::F,
                dst,
                a,
                b,
                n,
                sa: false,
                sb: false,
            });
            dst
        };
        let (mut res, mut square, mut e) = (None, x, e);
        while e > 0 {
            if e & 1 == 1 {
                res = Some(match res {
                    None => square,
                    Some(r) => mul(self, ops, r, square),
                });
            }
            e >>= 1;
            if e > 0 {
                square = mul(self, ops, square, square);
            }
        }
        Val::Reg {
            slot: res.unwrap_or(x),
            n,
        }
    }

    fn tmp_splat(&mut self, ops: &mut Vec<Op>, src: (u32, u32), n: u32) -> u32 {
        if src.1 >= n {
            return src.0;
        }
        let dst = self.alloc(n);
        ops.push(Op::Splat { dst, src: src.0, n });
        dst
    }

    fn expr(&mut self, inst: &mut Inst, h: Handle<Expression>, ops: &mut Vec<Op>) -> Result<()> {
        let func = inst.func;
        let e = &func.expressions[h];
        let out_size = self.inner_size(self.inner(inst, h));
        let out_n = || out_size.clone();
        let v = match *e {
            Expression::Literal(l) => {
                let bits = self.literal(l)?;
                Val::Reg {
                    slot: self.konst(&[bits]),
                    n: 1,
                }
            }
            Expression::Constant(c) => {
                let bits = self.const_bits(self.m.constants[c].init)?;
                Val::Reg {
                    slot: self.konst(&bits),
                    n: bits.len() as u32,
                }
            }
            Expression::ZeroValue(ty) => {
                let n = self.size(ty)?;
                Val::Reg {
                    slot: self.alloc(n),
                    n,
                }
            }
            Expression::Compose { ref components, .. } => {
                let n = out_n()?;
                let slot = self.alloc(n);
                let mut at = slot;
                for c in components {
                    let (src, cn) = self.reg(inst, *c)?;
                    ops.push(Op::Copy {
                        dst: at,
                        src,
                        n: cn,
                    });
                    at += cn;
                }
                Val::Reg { slot, n }
            }
            Expression::Splat { size, value } => {
                let (src, _) = self.reg(inst, value)?;
                let n = size as u32;
                let dst = self.alloc(n);
                ops.push(Op::Splat { dst, src, n });
                Val::Reg { slot: dst, n }
            }
            Expression::Swizzle {
                size,
                vector,
                pattern,
            } => {
                let (src, _) = self.reg(inst, vector)?;
                let n = size as u32;
                let p: Vec<u32> = pattern[..n as usize].iter().map(|c| *c as u32).collect();
                if p.windows(2).all(|w| w[1] == w[0] + 1) {
                    Val::Reg {
                        slot: src + p[0],
                        n,
                    }
                } else {
                    let dst = self.alloc(n);
                    for (i, c) in p.iter().enumerate() {
                        ops.push(Op::Copy {
                            dst: dst + i as u32,
                            src: src + c,
                            n: 1,
                        });
                    }
                    Val::Reg { slot: dst, n }
                }
            }
            Expression::FunctionArgument(i) => inst.args[i as usize],
            Expression::GlobalVariable(g) => self.globals[g.index()],
            Expression::LocalVariable(_) => inst.vals[h.index()],
            Expression::Access { base, index } => {
                let base_inner = self.inner(inst, base).clone();
                let (elem, count) = self.elements(&base_inner)?;
                let stat = is_const_index(func, index);
                match (inst.vals[base.index()], stat) {
                    (
                        Val::Ptr {
                            base: b,
                            off,
                            readonly,
                            ..
                        },
                        Some(i),
                    ) => Val::Ptr {
                        base: b + i.min(count - 1) * elem,
                        n: elem,
                        off,
                        readonly,
                    },
                    (
                        Val::Ptr {
                            base: b,
                            off,
                            readonly,
                            ..
                        },
                        None,
                    ) => {
                        let (idx, _) = self.reg(inst, index)?;
                        let signed = self.kind(inst, index)? == Kind::I;
                        let dst = self.alloc(1);
                        ops.push(Op::Offset {
                            dst,
                            prev: off,
                            idx,
                            signed,
                            stride: elem,
                            count,
                        });
                        Val::Ptr {
                            base: b,
                            n: elem,
                            off: Some(dst),
                            readonly,
                        }
                    }
                    (Val::Reg { slot, .. }, Some(i)) => Val::Reg {
                        slot: slot + i.min(count - 1) * elem,
                        n: elem,
                    },
                    (Val::Reg { slot, .. }, None) => {
                        let (idx, _) = self.reg(inst, index)?;
                        let signed = self.kind(inst, index)? == Kind::I;
                        let dst = self.alloc(elem);
                        ops.push(Op::Gather {
                            dst,
                            base: slot,
                            elem,
                            count,
                            idx,
                            signed,
                        });
                        Val::Reg { slot: dst, n: elem }
                    }
                    (other, _) => {
                        return Err(self.unsupported(format!("indexing {other:?}")));
                    }
                }
            }
            Expression::AccessIndex { base, index } => {
                let base_inner = self.inner(inst, base).clone();
                let (off, n) = self.member(&base_inner, index)?;
                match inst.vals[base.index()] {
                    Val::Ptr {
                        base: b,
                        off: dynoff,
                        readonly,
                        ..
                    } => Val::Ptr {
                        base: b + off,
                        n,
                        off: dynoff,
                        readonly,
                    },
                    Val::Reg { slot, .. } => Val::Reg {
                        slot: slot + off,
                        n,
                    },
                    other => return Err(self.unsupported(format!("member of {other:?}"))),
                }
            }
            Expression::Load { pointer } => match inst.vals[pointer.index()] {
                Val::Ptr {
                    base,
                    n,
                    off: None,
                    readonly: true,
                } => {
                    self.uniform_reads.push((base, n));
                    Val::Reg { slot: base, n }
                }
                Val::Ptr {
                    base,
                    n,
                    off: Some(off),
                    readonly: true,
                } => {
                    // A dynamic index into a uniform: any field may be read.
                    self.uniform_reads.push((0, u32::MAX));
                    let dst = self.alloc(n);
                    ops.push(Op::LoadDyn { dst, base, n, off });
                    Val::Reg { slot: dst, n }
                }
                Val::Ptr {
                    base, n, off: None, ..
                } => {
                    let dst = self.alloc(n);
                    ops.push(Op::Copy { dst, src: base, n });
                    Val::Reg { slot: dst, n }
                }
                Val::Ptr {
                    base,
                    n,
                    off: Some(off),
                    ..
                } => {
                    let dst = self.alloc(n);
                    ops.push(Op::LoadDyn { dst, base, n, off });
                    Val::Reg { slot: dst, n }
                }
                other => return Err(self.unsupported(format!("load from {other:?}"))),
            },
            Expression::Unary { op, expr } => {
                let (a, n) = self.reg(inst, expr)?;
                let kind = self.kind(inst, expr)?;
                let dst = self.alloc(n);
                let op = match op {
                    naga::UnaryOperator::Negate => UnOp::Neg,
                    naga::UnaryOperator::LogicalNot => UnOp::Not,
                    naga::UnaryOperator::BitwiseNot => UnOp::BitNot,
                };
                ops.push(Op::Un {
                    op,
                    kind,
                    dst,
                    a,
                    n,
                });
                Val::Reg { slot: dst, n }
            }
            Expression::Binary { op, left, right } => self.binary(inst, h, op, left, right, ops)?,
            Expression::Select {
                condition,
                accept,
                reject,
            } => {
                let (cond, cn) = self.reg(inst, condition)?;
                let (a, n) = self.reg(inst, accept)?;
                let (b, _) = self.reg(inst, reject)?;
                let dst = self.alloc(n);
                ops.push(Op::Select {
                    dst,
                    cond,
                    a,
                    b,
                    n,
                    scalar_cond: cn == 1,
                });
                Val::Reg { slot: dst, n }
            }
            Expression::Derivative { axis, ctrl, expr } => {
                let (src, n) = self.reg(inst, expr)?;
                let dst = self.alloc(n);
                ops.push(Op::Deriv {
                    dst,
                    src,
                    n,
                    axis: match axis {
                        naga::DerivativeAxis::X => Axis::X,
                        naga::DerivativeAxis::Y => Axis::Y,
                        naga::DerivativeAxis::Width => Axis::Width,
                    },
                    coarse: ctrl == naga::DerivativeControl::Coarse,
                });
                Val::Reg { slot: dst, n }
            }
            Expression::Relational { fun, argument } => {
                let (src, n) = self.reg(inst, argument)?;
                let f = match fun {
                    naga::RelationalFunction::All => RelFun::All,
                    naga::RelationalFunction::Any => RelFun::Any,
                    naga::RelationalFunction::IsNan => RelFun::IsNan,
                    naga::RelationalFunction::IsInf => RelFun::IsInf,
                };
                let on = out_n()?;
                let dst = self.alloc(on);
                ops.push(Op::Rel { f, dst, src, n });
                Val::Reg { slot: dst, n: on }
            }
            Expression::Math {
                fun,
                arg,
                arg1,
                arg2,
                arg3,
            } => self.math(inst, h, fun, [Some(arg), arg1, arg2, arg3], ops)?,
            Expression::As { expr, target, .. } => {
                let (src, n) = self.reg(inst, expr)?;
                let from = self.kind(inst, expr)?;
                let to = scalar_kind(target.kind)
                    .ok_or_else(|| self.unsupported(format!("conversion to {target:?}")))?;
                self.scalar_ok(target)?;
                let dst = self.alloc(n);
                ops.push(Op::Cast {
                    dst,
                    src,
                    n,
                    from,
                    to,
                });
                Val::Reg { slot: dst, n }
            }
            Expression::Bitcast { expr, .. } => inst.vals[expr.index()],
            Expression::ImageSample {
                image,
                sampler,
                gather,
                coordinate,
                array_index,
                offset,
                level,
                depth_ref,
                ..
            } => {
                if gather.is_some() || offset.is_some() {
                    return Err(self
                        .unsupported("textureGather and texel offsets are not supported".into()));
                }
                let Val::Texture(tex) = inst.vals[image.index()] else {
                    return Err(self.unsupported("sampling something not a texture".into()));
                };
                let Val::Sampler(smp) = inst.vals[sampler.index()] else {
                    return Err(self.unsupported("sampling with something not a sampler".into()));
                };
                let binding = self.textures[tex as usize].clone();
                let (coord, _) = self.reg(inst, coordinate)?;
                let array = match array_index {
                    Some(a) => Some((self.reg(inst, a)?.0, self.kind(inst, a)?)),
                    None => None,
                };
                let level = match level {
                    naga::SampleLevel::Auto => Level::Auto,
                    naga::SampleLevel::Zero => Level::Zero,
                    naga::SampleLevel::Exact(e) => Level::Exact(self.float_reg(inst, e, ops)?),
                    naga::SampleLevel::Bias(e) => Level::Bias(self.reg(inst, e)?.0),
                    naga::SampleLevel::Gradient { x, y } => {
                        Level::Grad(self.reg(inst, x)?.0, self.reg(inst, y)?.0)
                    }
                };
                let depth_ref = match depth_ref {
                    Some(d) => {
                        if binding.dim != crate::TextureDim::D2 {
                            return Err(self.unsupported(
                                "depth comparison is supported on 2D depth textures".into(),
                            ));
                        }
                        Some(self.reg(inst, d)?.0)
                    }
                    None => None,
                };
                let n = out_n()?;
                let dst = self.alloc(n);
                ops.push(Op::Sample(Box::new(SampleOp {
                    dst,
                    n,
                    tex,
                    sampler: smp,
                    dim: binding.dim,
                    coord,
                    array,
                    level,
                    depth_ref,
                })));
                Val::Reg { slot: dst, n }
            }
            Expression::ImageLoad {
                image,
                coordinate,
                array_index,
                sample,
                level,
            } => {
                if sample.is_some() {
                    return Err(self.unsupported("multisampled loads are not supported".into()));
                }
                let Val::Texture(tex) = inst.vals[image.index()] else {
                    return Err(self.unsupported("textureLoad of something not a texture".into()));
                };
                let (coord, coord_n) = self.reg(inst, coordinate)?;
                let array = match array_index {
                    Some(a) => Some(self.reg(inst, a)?.0),
                    None => None,
                };
                let level = match level {
                    Some(l) => Some(self.reg(inst, l)?.0),
                    None => None,
                };
                let n = out_n()?;
                let dst = self.alloc(n);
                ops.push(Op::Fetch(Box::new(FetchOp {
                    dst,
                    n,
                    tex,
                    coord,
                    coord_n,
                    array,
                    level,
                })));
                Val::Reg { slot: dst, n }
            }
            Expression::ImageQuery { image, query } => {
                let Val::Texture(tex) = inst.vals[image.index()] else {
                    return Err(self.unsupported("query of something not a texture".into()));
                };
                let n = out_n()?;
                let dst = self.alloc(n);
                match query {
                    naga::ImageQuery::Size { level } => {
                        let level = match level {
                            Some(l) => Some(self.reg(inst, l)?.0),
                            None => None,
                        };
                        ops.push(Op::Dimensions { dst, tex, level, n });
                    }
                    naga::ImageQuery::NumLevels => ops.push(Op::NumLevels { dst, tex }),
                    other => {
                        return Err(self.unsupported(format!("texture query {other:?}")));
                    }
                }
                Val::Reg { slot: dst, n }
            }
            Expression::CallResult(_) => inst.vals[h.index()],
            ref other => {
                return Err(self.unsupported(format!("expression {other:?} is not supported")))
            }
        };
        inst.vals[h.index()] = v;
        Ok(())
    }

    /// A float register of an expression that may be an integer (explicit levels).
    fn float_reg(&mut self, inst: &Inst, e: Handle<Expression>, ops: &mut Vec<Op>) -> Result<u32> {
        let (src, n) = self.reg(inst, e)?;
        let k = self.kind(inst, e)?;
        if k == Kind::F {
            return Ok(src);
        }
        let dst = self.alloc(n);
        ops.push(Op::Cast {
            dst,
            src,
            n,
            from: k,
            to: Kind::F,
        });
        Ok(dst)
    }

    fn binary(
        &mut self,
        inst: &Inst,
        h: Handle<Expression>,
        op: naga::BinaryOperator,
        left: Handle<Expression>,
        right: Handle<Expression>,
        ops: &mut Vec<Op>,
    ) -> Result<Val> {
        use naga::BinaryOperator as B;
        let (a, an) = self.reg(inst, left)?;
        let (b, bn) = self.reg(inst, right)?;
        let li = self.inner(inst, left).clone();
        let ri = self.inner(inst, right).clone();
        let n = self.inner_size(self.inner(inst, h))?;
        let dst = self.alloc(n);
        if op == B::Multiply {
            match (&li, &ri) {
                (TypeInner::Matrix { columns, rows, .. }, TypeInner::Vector { .. }) => {
                    ops.push(Op::MatVec {
                        dst,
                        m: a,
                        v: b,
                        cols: *columns as u32,
                        rows: *rows as u32,
                    });
                    return Ok(Val::Reg { slot: dst, n });
                }
                (TypeInner::Vector { .. }, TypeInner::Matrix { columns, rows, .. }) => {
                    ops.push(Op::VecMat {
                        dst,
                        v: a,
                        m: b,
                        cols: *columns as u32,
                        rows: *rows as u32,
                    });
                    return Ok(Val::Reg { slot: dst, n });
                }
                (
                    TypeInner::Matrix { columns, rows, .. },
                    TypeInner::Matrix { columns: bcols, .. },
                ) => {
                    ops.push(Op::MatMat {
                        dst,
                        a,
                        b,
                        k: *columns as u32,
                        rows: *rows as u32,
                        cols: *bcols as u32,
                    });
                    return Ok(Val::Reg { slot: dst, n });
                }
                _ => {}
            }
        }
        let kind = self.kind(inst, left)?;
        let bop = match op {
            B::Add => BinOp::Add,
            B::Subtract => BinOp::Sub,
            B::Multiply => BinOp::Mul,
            B::Divide => BinOp::Div,
            B::Modulo => BinOp::Rem,
            B::Equal => BinOp::Eq,
            B::NotEqual => BinOp::Ne,
            B::Less => BinOp::Lt,
            B::LessEqual => BinOp::Le,
            B::Greater => BinOp::Gt,
            B::GreaterEqual => BinOp::Ge,
            B::And => BinOp::And,
            B::ExclusiveOr => BinOp::Xor,
            B::InclusiveOr => BinOp::Or,
            B::LogicalAnd => BinOp::LogicalAnd,
            B::LogicalOr => BinOp::LogicalOr,
            B::ShiftLeft => BinOp::Shl,
            B::ShiftRight => BinOp::Shr,
        };
        ops.push(Op::Bin {
            op: bop,
            kind,
            dst,
            a,
            b,
            n,
            sa: an == 1 && n > 1,
            sb: bn == 1 && n > 1,
        });
        Ok(Val::Reg { slot: dst, n })
    }

    fn math(
        &mut self,
        inst: &Inst,
        h: Handle<Expression>,
        fun: MathFunction,
        args: [Option<Handle<Expression>>; 4],
        ops: &mut Vec<Op>,
    ) -> Result<Val> {
        use MathFunction as M;
        let a0 = args[0].expect("math has an argument");
        let (a, an) = self.reg(inst, a0)?;
        let arg_regs: Vec<Result<(u32, u32)>> = (0..4)
            .map(|i| match args[i] {
                Some(x) => self.reg(inst, x),
                None => Err(self.unsupported(format!("{fun:?} is missing argument {i}"))),
            })
            .collect();
        let arg = |i: usize| arg_regs[i].clone();
        let kind = self.kind(inst, a0)?;
        let n = self.inner_size(self.inner(inst, h))?;
        if let (M::Pow, Some(e)) = (fun, args[1].and_then(|e| const_float(inst.func, e))) {
            if e.fract() == 0.0 && (1.0..=64.0).contains(&e) {
                return Ok(self.pow_by_squaring(ops, a, n, e as u32));
            }
        }
        let dst = self.alloc(n);
        let op = match fun {
            M::Dot => Op::Dot {
                kind,
                dst,
                a,
                b: arg(1)?.0,
                n: an,
            },
            M::Cross => Op::Cross {
                dst,
                a,
                b: arg(1)?.0,
            },
            M::Length => Op::Length { dst, a, n: an },
            M::Distance => Op::Distance {
                dst,
                a,
                b: arg(1)?.0,
                n: an,
            },
            M::Normalize => Op::Normalize { dst, a, n: an },
            M::Reflect => Op::Reflect {
                dst,
                a,
                b: arg(1)?.0,
                n: an,
            },
            M::Refract => Op::Refract {
                dst,
                a,
                b: arg(1)?.0,
                eta: arg(2)?.0,
                n: an,
            },
            M::FaceForward => Op::FaceForward {
                dst,
                a,
                b: arg(1)?.0,
                c: arg(2)?.0,
                n: an,
            },
            M::Transpose | M::Determinant | M::Inverse | M::Outer => {
                let (cols, rows) = match *self.inner(inst, a0) {
                    TypeInner::Matrix { columns, rows, .. } => (columns as u32, rows as u32),
                    TypeInner::Vector { size, .. } => (1, size as u32),
                    _ => (1, 1),
                };
                match fun {
                    M::Transpose => Op::Transpose { dst, a, cols, rows },
                    M::Determinant => Op::Determinant { dst, a, n: cols },
                    M::Inverse => Op::Inverse { dst, a, n: cols },
                    _ => {
                        let (b, bn) = arg(1)?;
                        Op::Outer {
                            dst,
                            a,
                            b,
                            rows,
                            cols: bn,
                        }
                    }
                }
            }
            _ => {
                let f = match fun {
                    M::Abs => Fun::Abs,
                    M::Min => Fun::Min,
                    M::Max => Fun::Max,
                    M::Clamp => Fun::Clamp,
                    M::Saturate => Fun::Saturate,
                    M::Cos => Fun::Cos,
                    M::Cosh => Fun::Cosh,
                    M::Sin => Fun::Sin,
                    M::Sinh => Fun::Sinh,
                    M::Tan => Fun::Tan,
                    M::Tanh => Fun::Tanh,
                    M::Acos => Fun::Acos,
                    M::Asin => Fun::Asin,
                    M::Atan => Fun::Atan,
                    M::Atan2 => Fun::Atan2,
                    M::Asinh => Fun::Asinh,
                    M::Acosh => Fun::Acosh,
                    M::Atanh => Fun::Atanh,
                    M::Radians => Fun::Radians,
                    M::Degrees => Fun::Degrees,
                    M::Ceil => Fun::Ceil,
                    M::Floor => Fun::Floor,
                    M::Round => Fun::Round,
                    M::Fract => Fun::Fract,
                    M::Trunc => Fun::Trunc,
                    M::Exp => Fun::Exp,
                    M::Exp2 => Fun::Exp2,
                    M::Log => Fun::Log,
                    M::Log2 => Fun::Log2,
                    M::Pow => Fun::Pow,
                    M::Sign => Fun::Sign,
                    M::Fma => Fun::Fma,
                    M::Mix => Fun::Mix,
                    M::Step => Fun::Step,
                    M::SmoothStep => Fun::SmoothStep,
                    M::Sqrt => Fun::Sqrt,
                    M::InverseSqrt => Fun::InverseSqrt,
                    M::CountOneBits => Fun::CountOneBits,
                    M::ReverseBits => Fun::ReverseBits,
                    M::CountTrailingZeros => Fun::CountTrailingZeros,
                    M::CountLeadingZeros => Fun::CountLeadingZeros,
                    other => return Err(self.unsupported(format!("{other:?} is not supported"))),
                };
                // Scalar arguments of vector functions (mix(v, v, t), step(edge, v)) are
                // splatted to the result's width.
                let mut regs = [a, a, a];
                for (i, r) in regs.iter_mut().enumerate() {
                    if let Some(x) = args[i] {
                        let v = self.reg(inst, x)?;
                        *r = self.tmp_splat(ops, v, n);
                    }
                }
                Op::Math {
                    f,
                    kind,
                    dst,
                    args: regs,
                    n,
                }
            }
        };
        ops.push(op);
        Ok(Val::Reg { slot: dst, n })
    }
}

/// The value of a float literal (or of a splat of one).
fn const_float(func: &Function, h: Handle<Expression>) -> Option<f32> {
    match func.expressions[h] {
        Expression::Literal(Literal::F32(v)) => Some(v),
        Expression::Literal(Literal::AbstractFloat(v)) => Some(v as f32),
        Expression::Splat { value, .. } => const_float(func, value),
        _ => None,
    }
}

fn mark_emitted(b: &naga::Block, emitted: &mut [bool]) {
    for st in b.iter() {
        match st {
            Statement::Emit(r) => {
                for h in r.clone() {
                    emitted[h.index()] = true;
                }
            }
            Statement::Block(b) => mark_emitted(b, emitted),
            Statement::If { accept, reject, .. } => {
                mark_emitted(accept, emitted);
                mark_emitted(reject, emitted);
            }
            Statement::Switch { cases, .. } => {
                for c in cases {
                    mark_emitted(&c.body, emitted);
                }
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                mark_emitted(body, emitted);
                mark_emitted(continuing, emitted);
            }
            _ => {}
        }
    }
}
