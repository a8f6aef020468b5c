//! The JIT engine: the same register program compiled by Cranelift to native code, four
//! lanes per SIMD vector.
//!
//! Each register is a Cranelift variable (an `i32x4`, bit-cast to `f32x4` where an operation
//! computes in floats), so values stay in machine registers between operations; stores also
//! write through to the register file (16 bytes per register) that the caller and the
//! helper read, and after a helper call the registers it may have written are loaded again.
//! Control flow is compiled to branches over lane masks (an `i32x4` of all-ones lanes): `if`
//! runs a side only when one of its lanes is active, loops run while a lane is,
//! `break`/`continue`/`return` move lanes between masks as in the interpreter. Arithmetic, comparisons, selects, dot and
//! cross products, matrix products, normalisation and conversions are native; the rest
//! (texture sampling, transcendental functions, integer division, dynamic indexing,
//! derivatives) call the interpreter's implementation of that one operation, so every program
//! the interpreter runs, the JIT runs, with the same bits.
use crate::exec::{self, BinOp, Case, Ctx, Fun, Kind, Lane, Op, UnOp};
use crate::stage::TextureRef;
use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::types::{F32, F32X4, I32, I32X4, I64};
use cranelift_codegen::ir::{AbiParam, FuncRef, InstBuilder, MemFlagsData, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};
use protok::Sampler;

/// What generated code hands the per-operation helper besides the registers.
#[repr(C)]
pub(crate) struct Env<'r, 'a> {
    pub len: usize,
    pub textures: &'r [TextureRef<'a>],
    pub samplers: &'r [Sampler],
    pub lower_left: bool,
}

type Entry = unsafe extern "C" fn(*mut Lane, *const Env, u32) -> u32;

/// A compiled program: its code and the module that owns the code's memory.
pub(crate) struct JitCode {
    module: Option<JITModule>,
    entry: Entry,
}

// SAFETY: the module is only read after `finalize_definitions` (the code is immutable) and
// freed once, in `Drop`; the entry function reads nothing but its arguments.
unsafe impl Send for JitCode {}
// SAFETY: as for Send: calling the finished code from several threads shares nothing.
unsafe impl Sync for JitCode {}

impl std::fmt::Debug for JitCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("JitCode")
    }
}

impl Drop for JitCode {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: no function of the module runs any more: `JitCode` owns the only
            // pointer to it and is being dropped.
            unsafe { m.free_memory() };
        }
    }
}

impl JitCode {
    /// Runs the program on `regs` with the lanes of `mask`; returns the lanes it demoted
    /// (discard).
    pub(crate) fn run(
        &self,
        regs: &mut [Lane],
        textures: &[TextureRef],
        samplers: &[Sampler],
        lower_left: bool,
        mask: u8,
    ) -> u8 {
        let env = Env {
            len: regs.len(),
            textures,
            samplers,
            lower_left,
        };
        // SAFETY: the code was compiled for this program, whose every register slot is
        // below `regs.len()` (the register template's length, checked by the caller); it
        // writes nothing else, and calls only `step` with this `env`.
        unsafe { (self.entry)(regs.as_mut_ptr(), &env, mask as u32) as u8 }
    }
}

/// One operation the generated code does not compile itself, run by the interpreter.
///
/// # Safety
/// `regs` points to `env.len` registers no one else accesses during the call, and `op` to
/// an operation of the program the code was compiled from (alive as long as the code).
unsafe extern "C" fn step(regs: *mut Lane, env: *const Env, op: *const Op, mask: u32) {
    // SAFETY: the caller's contract.
    let (env, op) = unsafe { (&*env, &*op) };
    // SAFETY: as above: `regs` holds `env.len` registers, exclusively ours for this call.
    let regs = unsafe { std::slice::from_raw_parts_mut(regs, env.len) };
    let mut cx = Ctx {
        regs,
        textures: env.textures,
        samplers: env.samplers,
        lower_left: env.lower_left,
        killed: 0,
    };
    exec::run(std::slice::from_ref(op), &mut cx, mask as u8);
}

/// Compiles `ops` for registers `0..registers`; `Err` names why it could not.
pub(crate) fn compile(ops: &[Op], registers: usize) -> Result<JitCode, String> {
    if registers.saturating_mul(16) > i32::MAX as usize {
        return Err("too many registers for the JIT".into());
    }
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").map_err(|e| e.to_string())?;
    let isa = cranelift_native::builder()
        .map_err(|e| format!("no JIT for this CPU: {e}"))?
        .finish(settings::Flags::new(flags))
        .map_err(|e| e.to_string())?;
    let mut jb = JITBuilder::with_isa(isa, default_libcall_names());
    jb.symbol("protok_shader_step", step as *const u8);
    let mut module = JITModule::new(jb);
    let ptr = module.target_config().pointer_type();
    if ptr != I64 {
        return Err("the JIT needs a 64-bit target".into());
    }
    let mut step_sig = module.make_signature();
    for _ in 0..3 {
        step_sig.params.push(AbiParam::new(ptr));
    }
    step_sig.params.push(AbiParam::new(I32));
    let step_id = module
        .declare_function("protok_shader_step", Linkage::Import, &step_sig)
        .map_err(|e| e.to_string())?;
    let mut sig = module.make_signature();
    sig.params.push(AbiParam::new(ptr));
    sig.params.push(AbiParam::new(ptr));
    sig.params.push(AbiParam::new(I32));
    sig.returns.push(AbiParam::new(I32));
    let id = module
        .declare_function("program", Linkage::Local, &sig)
        .map_err(|e| e.to_string())?;
    let mut ctx = module.make_context();
    ctx.func.signature = sig;
    let mut fbc = FunctionBuilderContext::new();
    {
        let mut b = FunctionBuilder::new(&mut ctx.func, &mut fbc);
        let step_ref = module.declare_func_in_func(step_id, b.func);
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let params = b.block_params(entry).to_vec();
        let mask = b.declare_var(I32X4);
        let killed = b.declare_var(I32X4);
        let zero32 = b.ins().iconst(I32, 0);
        let zero = b.ins().splat(I32X4, zero32);
        let one32 = b.ins().iconst(I32, 1);
        let one = b.ins().splat(I32X4, one32);
        // Lane l's bit of the mask argument.
        let mut bits = zero;
        for l in 0..4u8 {
            let v = b.ins().iconst(I32, 1 << l);
            bits = b.ins().insertlane(bits, v, l);
        }
        let m = b.ins().splat(I32X4, params[2]);
        let m = b.ins().band(m, bits);
        let m = b.ins().icmp(IntCC::NotEqual, m, zero);
        b.def_var(mask, m);
        b.def_var(killed, zero);
        let ret = b.declare_var(I32X4);
        b.def_var(ret, zero);
        let flags = MemFlagsData::new().with_notrap();
        // Every register as a variable, defined by its load here: the loads of registers
        // the program never reads are dead code and removed.
        let vars: Vec<Variable> = (0..registers)
            .map(|s| {
                let v = b.declare_var(I32X4);
                let x = b.ins().load(I32X4, flags, params[0], (s as i32) * 16);
                b.def_var(v, x);
                v
            })
            .collect();
        let mut g = Gen {
            b,
            vars,
            regs: params[0],
            env: params[1],
            step: step_ref,
            mask,
            killed,
            zero,
            one,
            flags,
        };
        let flow = Flow {
            brk: None,
            cont: None,
            ret,
        };
        g.ops(ops, &flow);
        let k = g.b.use_var(g.killed);
        let kb = g.b.ins().vhigh_bits(I32, k);
        g.b.ins().return_(&[kb]);
        g.b.seal_all_blocks();
        g.b.finalize(module.target_config());
    }
    module
        .define_function(id, &mut ctx)
        .map_err(|e| format!("{e:?}"))?;
    module.clear_context(&mut ctx);
    module.finalize_definitions().map_err(|e| e.to_string())?;
    let code = module.get_finalized_function(id);
    // SAFETY: `code` is the finished function of signature `sig`, which is `Entry`'s.
    let entry = unsafe { std::mem::transmute::<*const u8, Entry>(code) };
    Ok(JitCode {
        module: Some(module),
        entry,
    })
}

struct Flow {
    brk: Option<Variable>,
    cont: Option<Variable>,
    ret: Variable,
}

struct Gen<'f> {
    b: FunctionBuilder<'f>,
    /// The registers' current values. Stores also write the register file (the helper and
    /// the caller read it); after a helper call the registers it may have written are
    /// loaded again.
    vars: Vec<Variable>,
    regs: Value,
    env: Value,
    step: FuncRef,
    mask: Variable,
    killed: Variable,
    zero: Value,
    one: Value,
    flags: MemFlagsData,
}

impl Gen<'_> {
    fn ld(&mut self, slot: u32, float: bool) -> Value {
        let v = self.b.use_var(self.vars[slot as usize]);
        if float {
            self.b.ins().bitcast(F32X4, MemFlagsData::new(), v)
        } else {
            v
        }
    }
    fn lf(&mut self, slot: u32) -> Value {
        self.ld(slot, true)
    }
    fn li(&mut self, slot: u32) -> Value {
        self.ld(slot, false)
    }
    fn st(&mut self, slot: u32, v: Value) {
        self.b
            .ins()
            .store(self.flags, v, self.regs, (slot as i32) * 16);
        let v = if self.b.func.dfg.value_type(v) == F32X4 {
            self.b.ins().bitcast(I32X4, MemFlagsData::new(), v)
        } else {
            v
        };
        self.b.def_var(self.vars[slot as usize], v);
    }
    /// Stores `vals` to `dst, dst + 1, ...`, after every operand was read (`dst` may overlap
    /// an operand).
    fn st_all(&mut self, dst: u32, vals: Vec<Value>) {
        for (c, v) in vals.into_iter().enumerate() {
            self.st(dst + c as u32, v);
        }
    }
    /// Reads registers `from..from + n` (clamped to the file) from memory again.
    fn reload(&mut self, from: u32, n: u32) {
        let end = (from as usize)
            .saturating_add(n as usize)
            .min(self.vars.len());
        for s in from as usize..end {
            let x = self
                .b
                .ins()
                .load(I32X4, self.flags, self.regs, (s as i32) * 16);
            self.b.def_var(self.vars[s], x);
        }
    }
    fn fsplat(&mut self, x: f32) -> Value {
        let c = self.b.ins().f32const(x);
        self.b.ins().splat(F32X4, c)
    }
    /// A comparison mask as the registers hold booleans: 0 or 1 per lane.
    fn bool_lanes(&mut self, m: Value) -> Value {
        self.b.ins().band(m, self.one)
    }
    fn truthy(&mut self, slot: u32) -> Value {
        let v = self.li(slot);
        self.b.ins().icmp(IntCC::NotEqual, v, self.zero)
    }
    fn mask(&mut self) -> Value {
        self.b.use_var(self.mask)
    }
    fn masked_store(&mut self, dst: u32, src: u32, n: u32) {
        let m = self.mask();
        for c in 0..n {
            let new = self.li(src + c);
            let old = self.li(dst + c);
            let v = self.b.ins().bitselect(m, new, old);
            self.st(dst + c, v);
        }
    }
    /// Runs one operation through the interpreter.
    fn helper(&mut self, op: &Op) {
        let m = self.mask();
        let bits = self.b.ins().vhigh_bits(I32, m);
        let p = self.b.ins().iconst(I64, op as *const Op as i64);
        self.b
            .ins()
            .call(self.step, &[self.regs, self.env, p, bits]);
        // Reloading more than the operation wrote is harmless (the file is up to date).
        match helper_writes(op) {
            Some((dst, n)) => self.reload(dst, n),
            None => self.reload(0, u32::MAX),
        }
    }
    /// Runs `f` in a new block entered only when `m` has an active lane; the mask is `m`
    /// inside and whatever `f` leaves after.
    fn guarded(&mut self, m: Value, f: impl FnOnce(&mut Self)) -> Value {
        self.b.def_var(self.mask, m);
        let inside = self.b.create_block();
        let after = self.b.create_block();
        let any = self.b.ins().vany_true(m);
        self.b.ins().brif(any, inside, &[], after, &[]);
        self.b.switch_to_block(inside);
        f(self);
        self.b.ins().jump(after, &[]);
        self.b.switch_to_block(after);
        self.mask()
    }

    fn ops(&mut self, ops: &[Op], flow: &Flow) {
        for op in ops {
            self.op(op, flow);
        }
    }

    fn dot(&mut self, a: u32, b: u32, n: u32) -> Value {
        let x = self.lf(a);
        let y = self.lf(b);
        let mut s = self.b.ins().fmul(x, y);
        for c in 1..n {
            let x = self.lf(a + c);
            let y = self.lf(b + c);
            let p = self.b.ins().fmul(x, y);
            s = self.b.ins().fadd(s, p);
        }
        s
    }

    fn op(&mut self, op: &Op, flow: &Flow) {
        match *op {
            Op::Copy { dst, src, n } => {
                let vals: Vec<Value> = (0..n).map(|c| self.li(src + c)).collect();
                self.st_all(dst, vals);
            }
            Op::Splat { dst, src, n } => {
                let v = self.li(src);
                for c in 0..n {
                    self.st(dst + c, v);
                }
            }
            Op::Bin {
                op: bop,
                kind,
                dst,
                a,
                b,
                n,
                sa,
                sb,
            } => {
                let native = match kind {
                    Kind::F => !matches!(
                        bop,
                        BinOp::And
                            | BinOp::Or
                            | BinOp::Xor
                            | BinOp::Shl
                            | BinOp::Shr
                            | BinOp::LogicalAnd
                            | BinOp::LogicalOr
                    ),
                    _ => !matches!(bop, BinOp::Div | BinOp::Rem | BinOp::Shl | BinOp::Shr),
                };
                if !native {
                    return self.helper(op);
                }
                let float = kind == Kind::F;
                let mut results = Vec::with_capacity(n as usize);
                for c in 0..n {
                    let x = self.ld(a + if sa { 0 } else { c }, float);
                    let y = self.ld(b + if sb { 0 } else { c }, float);
                    let r = self.binary(bop, kind, x, y);
                    results.push(r);
                }
                self.st_all(dst, results);
            }
            Op::Un {
                op: uop,
                kind,
                dst,
                a,
                n,
            } => {
                for c in 0..n {
                    let r = match (uop, kind) {
                        (UnOp::Neg, Kind::F) => {
                            let x = self.lf(a + c);
                            self.b.ins().fneg(x)
                        }
                        (UnOp::Neg, _) => {
                            let x = self.li(a + c);
                            self.b.ins().ineg(x)
                        }
                        (UnOp::Not, _) => {
                            let x = self.li(a + c);
                            let m = self.b.ins().icmp(IntCC::Equal, x, self.zero);
                            self.bool_lanes(m)
                        }
                        (UnOp::BitNot, _) => {
                            let x = self.li(a + c);
                            self.b.ins().bnot(x)
                        }
                    };
                    self.st(dst + c, r);
                }
            }
            Op::Select {
                dst,
                cond,
                a,
                b,
                n,
                scalar_cond,
            } => {
                let mut out = Vec::new();
                for c in 0..n {
                    let m = self.truthy(cond + if scalar_cond { 0 } else { c });
                    let x = self.li(a + c);
                    let y = self.li(b + c);
                    out.push(self.b.ins().bitselect(m, x, y));
                }
                self.st_all(dst, out);
            }
            Op::Math {
                f,
                kind: Kind::F,
                dst,
                args,
                n,
            } if matches!(
                f,
                Fun::Abs
                    | Fun::Min
                    | Fun::Max
                    | Fun::Clamp
                    | Fun::Saturate
                    | Fun::Floor
                    | Fun::Ceil
                    | Fun::Trunc
                    | Fun::Round
                    | Fun::Fract
                    | Fun::Sqrt
                    | Fun::InverseSqrt
                    | Fun::Fma
                    | Fun::Mix
                    | Fun::Step
                    | Fun::SmoothStep
            ) =>
            {
                let mut out = Vec::new();
                for c in 0..n {
                    let p = self.lf(args[0] + c);
                    let q = self.lf(args[1] + c);
                    let r = self.lf(args[2] + c);
                    out.push(self.math(f, p, q, r));
                }
                self.st_all(dst, out);
            }
            Op::Dot {
                kind: Kind::F,
                dst,
                a,
                b,
                n,
            } => {
                let s = self.dot(a, b, n);
                self.st(dst, s);
            }
            Op::Cross { dst, a, b } => {
                let u: Vec<Value> = (0..3).map(|c| self.lf(a + c)).collect();
                let v: Vec<Value> = (0..3).map(|c| self.lf(b + c)).collect();
                let mut out = Vec::new();
                for (i, j) in [(1, 2), (2, 0), (0, 1)] {
                    let p = self.b.ins().fmul(u[i], v[j]);
                    let q = self.b.ins().fmul(v[i], u[j]);
                    out.push(self.b.ins().fsub(p, q));
                }
                self.st_all(dst, out);
            }
            Op::Length { dst, a, n } => {
                let s = self.dot(a, a, n);
                let r = self.b.ins().sqrt(s);
                self.st(dst, r);
            }
            Op::Normalize { dst, a, n } => {
                let s = self.dot(a, a, n);
                let len = self.b.ins().sqrt(s);
                let one = self.fsplat(1.0);
                let r = self.b.ins().fdiv(one, len);
                let mut out = Vec::new();
                for c in 0..n {
                    let v = self.lf(a + c);
                    out.push(self.b.ins().fmul(v, r));
                }
                self.st_all(dst, out);
            }
            Op::MatVec {
                dst,
                m,
                v,
                cols,
                rows,
            } => {
                let mut out = Vec::new();
                for r in 0..rows {
                    let x = self.lf(m + r);
                    let y = self.lf(v);
                    let mut s = self.b.ins().fmul(x, y);
                    for c in 1..cols {
                        let x = self.lf(m + c * rows + r);
                        let y = self.lf(v + c);
                        let p = self.b.ins().fmul(x, y);
                        s = self.b.ins().fadd(s, p);
                    }
                    out.push(s);
                }
                self.st_all(dst, out);
            }
            Op::Cast {
                dst,
                src,
                n,
                from,
                to,
            } if matches!(
                (from, to),
                (Kind::F, Kind::I) | (Kind::I, Kind::F) | (Kind::I, Kind::U) | (Kind::U, Kind::I)
            ) || from == to =>
            {
                let mut out = Vec::new();
                for c in 0..n {
                    out.push(match (from, to) {
                        (Kind::F, Kind::I) => {
                            let x = self.lf(src + c);
                            self.b.ins().fcvt_to_sint_sat(I32X4, x)
                        }
                        (Kind::I, Kind::F) => {
                            let x = self.li(src + c);
                            self.b.ins().fcvt_from_sint(F32X4, x)
                        }
                        _ => self.li(src + c),
                    });
                }
                self.st_all(dst, out);
            }
            Op::Store { dst, src, n } => self.masked_store(dst, src, n),
            Op::If {
                cond,
                ref then,
                ref els,
            } => {
                let m0 = self.mask();
                let c = self.truthy(cond);
                let mt = self.b.ins().band(m0, c);
                let me = self.b.ins().band_not(m0, c);
                let mt_after = self.guarded(mt, |g| g.ops(then, flow));
                let me_after = if els.is_empty() {
                    self.b.def_var(self.mask, me);
                    me
                } else {
                    self.guarded(me, |g| g.ops(els, flow))
                };
                let m = self.b.ins().bor(mt_after, me_after);
                self.b.def_var(self.mask, m);
            }
            Op::Loop {
                ref body,
                ref cont,
                break_if,
            } => {
                let brk = self.b.declare_var(I32X4);
                self.b.def_var(brk, self.zero);
                let active = self.b.declare_var(I32X4);
                let m0 = self.mask();
                self.b.def_var(active, m0);
                let iters = self.b.declare_var(I32);
                let z = self.b.ins().iconst(I32, 0);
                self.b.def_var(iters, z);
                let header = self.b.create_block();
                let body_blk = self.b.create_block();
                let limit = self.b.create_block();
                let exit = self.b.create_block();
                self.b.ins().jump(header, &[]);
                self.b.switch_to_block(header);
                let a = self.b.use_var(active);
                let any = self.b.ins().vany_true(a);
                self.b.ins().brif(any, body_blk, &[], exit, &[]);
                self.b.switch_to_block(body_blk);
                let contv = self.b.declare_var(I32X4);
                self.b.def_var(contv, self.zero);
                self.b.def_var(self.mask, a);
                let inner = Flow {
                    brk: Some(brk),
                    cont: Some(contv),
                    ret: flow.ret,
                };
                self.ops(body, &inner);
                let m = self.mask();
                let cv = self.b.use_var(contv);
                let m = self.b.ins().bor(m, cv);
                self.b.def_var(self.mask, m);
                self.ops(cont, &inner);
                if let Some(bi) = break_if {
                    let m = self.mask();
                    let c = self.truthy(bi);
                    let t = self.b.ins().band(c, m);
                    let bv = self.b.use_var(brk);
                    let bv = self.b.ins().bor(bv, t);
                    self.b.def_var(brk, bv);
                    let m = self.b.ins().band_not(m, t);
                    self.b.def_var(self.mask, m);
                }
                let m = self.mask();
                self.b.def_var(active, m);
                let i = self.b.use_var(iters);
                let i = self.b.ins().iadd_imm_s(i, 1);
                self.b.def_var(iters, i);
                let over = self.b.ins().icmp_imm_u(
                    IntCC::UnsignedGreaterThanOrEqual,
                    i,
                    exec::MAX_LOOP_ITERATIONS as i64,
                );
                self.b.ins().brif(over, limit, &[], header, &[]);
                self.b.switch_to_block(limit);
                let bv = self.b.use_var(brk);
                let a = self.b.use_var(active);
                let bv = self.b.ins().bor(bv, a);
                self.b.def_var(brk, bv);
                self.b.ins().jump(exit, &[]);
                self.b.switch_to_block(exit);
                let bv = self.b.use_var(brk);
                self.b.def_var(self.mask, bv);
            }
            Op::Switch { sel, ref cases } => {
                let s = self.li(sel);
                let m0 = self.mask();
                let hit = |g: &mut Self, v: u32| {
                    let c = g.b.ins().iconst(I32, v as i64);
                    let c = g.b.ins().splat(I32X4, c);
                    g.b.ins().icmp(IntCC::Equal, s, c)
                };
                let mut matched = self.zero;
                for c in cases {
                    if let Case::Value(v, _, _) = c {
                        let h = hit(self, *v);
                        matched = self.b.ins().bor(matched, h);
                    }
                }
                let brk = self.b.declare_var(I32X4);
                self.b.def_var(brk, self.zero);
                let inner = Flow {
                    brk: Some(brk),
                    cont: flow.cont,
                    ret: flow.ret,
                };
                let (mut fall, mut done) = (self.zero, self.zero);
                for c in cases {
                    let (h, body, through) = match c {
                        Case::Value(v, body, t) => (hit(self, *v), body, *t),
                        Case::Default(body, t) => (self.b.ins().bnot(matched), body, *t),
                    };
                    let h = self.b.ins().band(h, m0);
                    let m = self.b.ins().bor(h, fall);
                    let after = self.guarded(m, |g| g.ops(body, &inner));
                    if through {
                        fall = after;
                    } else {
                        done = self.b.ins().bor(done, after);
                        fall = self.zero;
                    }
                }
                let bv = self.b.use_var(brk);
                let m = self.b.ins().bor(bv, done);
                let m = self.b.ins().bor(m, fall);
                self.b.def_var(self.mask, m);
            }
            Op::Break => {
                if let Some(brk) = flow.brk {
                    let m = self.mask();
                    let bv = self.b.use_var(brk);
                    let bv = self.b.ins().bor(bv, m);
                    self.b.def_var(brk, bv);
                }
                self.b.def_var(self.mask, self.zero);
            }
            Op::Continue => {
                if let Some(cont) = flow.cont {
                    let m = self.mask();
                    let cv = self.b.use_var(cont);
                    let cv = self.b.ins().bor(cv, m);
                    self.b.def_var(cont, cv);
                }
                self.b.def_var(self.mask, self.zero);
            }
            Op::Return { value } => {
                if let Some((dst, src, n)) = value {
                    self.masked_store(dst, src, n);
                }
                let m = self.mask();
                let rv = self.b.use_var(flow.ret);
                let rv = self.b.ins().bor(rv, m);
                self.b.def_var(flow.ret, rv);
                self.b.def_var(self.mask, self.zero);
            }
            Op::Kill => {
                let m = self.mask();
                let k = self.b.use_var(self.killed);
                let k = self.b.ins().bor(k, m);
                self.b.def_var(self.killed, k);
            }
            Op::Call { ref body } => {
                let ret = self.b.declare_var(I32X4);
                self.b.def_var(ret, self.zero);
                let inner = Flow {
                    brk: None,
                    cont: None,
                    ret,
                };
                self.ops(body, &inner);
                let m = self.mask();
                let rv = self.b.use_var(ret);
                let m = self.b.ins().bor(m, rv);
                self.b.def_var(self.mask, m);
            }
            _ => self.helper(op),
        }
    }

    fn binary(&mut self, op: BinOp, kind: Kind, x: Value, y: Value) -> Value {
        let ins = self.b.ins();
        if kind == Kind::F {
            let cc = match op {
                BinOp::Add => return ins.fadd(x, y),
                BinOp::Sub => return ins.fsub(x, y),
                BinOp::Mul => return ins.fmul(x, y),
                BinOp::Div => return ins.fdiv(x, y),
                BinOp::Rem => {
                    // e1 - e2 * trunc(e1 / e2), as the interpreter.
                    let q = ins.fdiv(x, y);
                    let t = self.b.ins().trunc(q);
                    let p = self.b.ins().fmul(y, t);
                    return self.b.ins().fsub(x, p);
                }
                BinOp::Eq => FloatCC::Equal,
                BinOp::Ne => FloatCC::NotEqual,
                BinOp::Lt => FloatCC::LessThan,
                BinOp::Le => FloatCC::LessThanOrEqual,
                BinOp::Gt => FloatCC::GreaterThan,
                _ => FloatCC::GreaterThanOrEqual,
            };
            let m = ins.fcmp(cc, x, y);
            return self.bool_lanes(m);
        }
        let signed = kind == Kind::I;
        let cc = match op {
            BinOp::Add => return ins.iadd(x, y),
            BinOp::Sub => return ins.isub(x, y),
            BinOp::Mul => return ins.imul(x, y),
            BinOp::And => return ins.band(x, y),
            BinOp::Or => return ins.bor(x, y),
            BinOp::Xor => return ins.bxor(x, y),
            BinOp::LogicalAnd | BinOp::LogicalOr => {
                let p = ins.icmp(IntCC::NotEqual, x, self.zero);
                let q = self.b.ins().icmp(IntCC::NotEqual, y, self.zero);
                let r = if op == BinOp::LogicalAnd {
                    self.b.ins().band(p, q)
                } else {
                    self.b.ins().bor(p, q)
                };
                return self.bool_lanes(r);
            }
            BinOp::Eq => IntCC::Equal,
            BinOp::Ne => IntCC::NotEqual,
            BinOp::Lt if signed => IntCC::SignedLessThan,
            BinOp::Le if signed => IntCC::SignedLessThanOrEqual,
            BinOp::Gt if signed => IntCC::SignedGreaterThan,
            BinOp::Ge if signed => IntCC::SignedGreaterThanOrEqual,
            BinOp::Lt => IntCC::UnsignedLessThan,
            BinOp::Le => IntCC::UnsignedLessThanOrEqual,
            BinOp::Gt => IntCC::UnsignedGreaterThan,
            _ => IntCC::UnsignedGreaterThanOrEqual,
        };
        let m = ins.icmp(cc, x, y);
        self.bool_lanes(m)
    }

    fn math(&mut self, f: Fun, p: Value, q: Value, r: Value) -> Value {
        match f {
            Fun::Abs => self.b.ins().fabs(p),
            Fun::Min => self.b.ins().fmin(p, q),
            Fun::Max => self.b.ins().fmax(p, q),
            Fun::Clamp => {
                let m = self.b.ins().fmax(p, q);
                self.b.ins().fmin(m, r)
            }
            Fun::Saturate => {
                let z = self.fsplat(0.0);
                let o = self.fsplat(1.0);
                let m = self.b.ins().fmax(p, z);
                self.b.ins().fmin(m, o)
            }
            Fun::Floor => self.b.ins().floor(p),
            Fun::Ceil => self.b.ins().ceil(p),
            Fun::Trunc => self.b.ins().trunc(p),
            Fun::Round => self.b.ins().nearest(p),
            Fun::Fract => {
                let fl = self.b.ins().floor(p);
                self.b.ins().fsub(p, fl)
            }
            Fun::Sqrt => self.b.ins().sqrt(p),
            Fun::InverseSqrt => {
                let s = self.b.ins().sqrt(p);
                let o = self.fsplat(1.0);
                self.b.ins().fdiv(o, s)
            }
            Fun::Fma => {
                let m = self.b.ins().fmul(p, q);
                self.b.ins().fadd(m, r)
            }
            Fun::Mix => {
                let o = self.fsplat(1.0);
                let t1 = self.b.ins().fsub(o, r);
                let a = self.b.ins().fmul(p, t1);
                let c = self.b.ins().fmul(q, r);
                self.b.ins().fadd(a, c)
            }
            Fun::Step => {
                // The mask selects 1.0's bits or zero (stored as bits either way).
                let m = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, q, p);
                let o = self.b.ins().iconst(I32, 1.0f32.to_bits() as i64);
                let o = self.b.ins().splat(I32X4, o);
                self.b.ins().band(m, o)
            }
            _ => {
                // SmoothStep: t = clamp((x - e0) / (e1 - e0), 0, 1); t t (3 - 2 t).
                let num = self.b.ins().fsub(r, p);
                let den = self.b.ins().fsub(q, p);
                let t = self.b.ins().fdiv(num, den);
                let z = self.fsplat(0.0);
                let o = self.fsplat(1.0);
                let t = self.b.ins().fmax(t, z);
                let t = self.b.ins().fmin(t, o);
                let tt = self.b.ins().fmul(t, t);
                let three = self.fsplat(3.0);
                let two = self.fsplat(2.0);
                let tw = self.b.ins().fmul(two, t);
                let s = self.b.ins().fsub(three, tw);
                self.b.ins().fmul(tt, s)
            }
        }
    }
}

/// The registers an operation run by the helper may write: `(first, at most how many)`;
/// `None`: any.
fn helper_writes(op: &Op) -> Option<(u32, u32)> {
    // Every vector or matrix operation writes at most 16 components from its `dst`.
    const MOST: u32 = 16;
    Some(match *op {
        Op::Copy { dst, n, .. }
        | Op::Splat { dst, n, .. }
        | Op::Bin { dst, n, .. }
        | Op::Un { dst, n, .. }
        | Op::Select { dst, n, .. }
        | Op::Math { dst, n, .. }
        | Op::Cast { dst, n, .. }
        | Op::Deriv { dst, n, .. }
        | Op::Rel { dst, n, .. }
        | Op::LoadDyn { dst, n, .. }
        | Op::Store { dst, n, .. } => (dst, n.max(MOST)),
        Op::Gather { dst, elem, .. } => (dst, elem.max(MOST)),
        Op::Dot { dst, .. }
        | Op::Cross { dst, .. }
        | Op::Length { dst, .. }
        | Op::Distance { dst, .. }
        | Op::Normalize { dst, .. }
        | Op::Reflect { dst, .. }
        | Op::Refract { dst, .. }
        | Op::FaceForward { dst, .. }
        | Op::MatVec { dst, .. }
        | Op::VecMat { dst, .. }
        | Op::MatMat { dst, .. }
        | Op::Transpose { dst, .. }
        | Op::Determinant { dst, .. }
        | Op::Inverse { dst, .. }
        | Op::Outer { dst, .. }
        | Op::Offset { dst, .. }
        | Op::Dimensions { dst, .. }
        | Op::NumLevels { dst, .. } => (dst, MOST),
        Op::Sample(ref s) => (s.dst, MOST),
        Op::Fetch(ref f) => (f.dst, MOST),
        _ => return None,
    })
}

// F32 is named for the helper's float constants' type.
const _: cranelift_codegen::ir::Type = F32;
