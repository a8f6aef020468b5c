//! The interpreter: a tree of register operations run on four lanes under lane masks.
//!
//! Every value lives in registers of [`Lane`] (one 32-bit word per lane: `f32` bits, `i32`,
//! `u32`, or a bool as 0/1). Arithmetic computes all four lanes; only stores (to variables
//! and outputs) and control flow look at the mask, so inactive lanes compute harmless
//! values that no active lane reads.
// Lane loops index several per-lane arrays at once; `for l in 0..4` reads best.
#![allow(clippy::needless_range_loop)]
use crate::stage::TextureRef;
use glam::{Vec2, Vec3, Vec4};
use protok::{Fragment, Quad, Sampler};

/// One register: a 32-bit word per lane of the quad.
pub(crate) type Lane = [u32; 4];

/// The scalar kind an operation works on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    F,
    I,
    U,
    B,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
    Xor,
    LogicalAnd,
    LogicalOr,
    Shl,
    Shr,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum UnOp {
    Neg,
    Not,
    BitNot,
}

/// Component-wise math functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fun {
    Abs,
    Min,
    Max,
    Clamp,
    Saturate,
    Cos,
    Cosh,
    Sin,
    Sinh,
    Tan,
    Tanh,
    Acos,
    Asin,
    Atan,
    Atan2,
    Asinh,
    Acosh,
    Atanh,
    Radians,
    Degrees,
    Ceil,
    Floor,
    Round,
    Fract,
    Trunc,
    Exp,
    Exp2,
    Log,
    Log2,
    Pow,
    Sign,
    Fma,
    Mix,
    Step,
    SmoothStep,
    Sqrt,
    InverseSqrt,
    CountOneBits,
    ReverseBits,
    CountTrailingZeros,
    CountLeadingZeros,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RelFun {
    All,
    Any,
    IsNan,
    IsInf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Axis {
    X,
    Y,
    Width,
}

/// How a texture sample chooses its level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Level {
    Auto,
    Zero,
    Exact(u32),
    Bias(u32),
    Grad(u32, u32),
}

#[derive(Clone, Debug)]
pub(crate) struct SampleOp {
    pub dst: u32,
    pub tex: u32,
    pub sampler: u32,
    pub dim: crate::TextureDim,
    pub coord: u32,
    pub array: Option<(u32, Kind)>,
    pub level: Level,
    pub depth_ref: Option<u32>,
    /// Components written (1 for depth textures and comparisons).
    pub n: u32,
}

#[derive(Clone, Debug)]
pub(crate) struct FetchOp {
    pub dst: u32,
    pub tex: u32,
    pub coord: u32,
    pub coord_n: u32,
    pub array: Option<u32>,
    pub level: Option<u32>,
    /// Components written (1 for depth textures).
    pub n: u32,
}

#[derive(Clone, Debug)]
pub(crate) enum Case {
    Value(u32, Vec<Op>, bool),
    Default(Vec<Op>, bool),
}

/// One operation. Slots index the register file.
#[derive(Clone, Debug)]
pub(crate) enum Op {
    Copy {
        dst: u32,
        src: u32,
        n: u32,
    },
    Splat {
        dst: u32,
        src: u32,
        n: u32,
    },
    /// `sa`/`sb`: the operand is one scalar applied to every component.
    Bin {
        op: BinOp,
        kind: Kind,
        dst: u32,
        a: u32,
        b: u32,
        n: u32,
        sa: bool,
        sb: bool,
    },
    Un {
        op: UnOp,
        kind: Kind,
        dst: u32,
        a: u32,
        n: u32,
    },
    Select {
        dst: u32,
        cond: u32,
        a: u32,
        b: u32,
        n: u32,
        scalar_cond: bool,
    },
    Math {
        f: Fun,
        kind: Kind,
        dst: u32,
        args: [u32; 3],
        n: u32,
    },
    Dot {
        kind: Kind,
        dst: u32,
        a: u32,
        b: u32,
        n: u32,
    },
    Cross {
        dst: u32,
        a: u32,
        b: u32,
    },
    Length {
        dst: u32,
        a: u32,
        n: u32,
    },
    Distance {
        dst: u32,
        a: u32,
        b: u32,
        n: u32,
    },
    Normalize {
        dst: u32,
        a: u32,
        n: u32,
    },
    Reflect {
        dst: u32,
        a: u32,
        b: u32,
        n: u32,
    },
    Refract {
        dst: u32,
        a: u32,
        b: u32,
        eta: u32,
        n: u32,
    },
    FaceForward {
        dst: u32,
        a: u32,
        b: u32,
        c: u32,
        n: u32,
    },
    /// `m` (cols x rows, column-major) times column vector `v` (cols): rows out.
    MatVec {
        dst: u32,
        m: u32,
        v: u32,
        cols: u32,
        rows: u32,
    },
    /// Row vector `v` (rows) times `m` (cols x rows): cols out.
    VecMat {
        dst: u32,
        v: u32,
        m: u32,
        cols: u32,
        rows: u32,
    },
    /// `a` (k columns of `rows`) times `b` (`cols` columns of k).
    MatMat {
        dst: u32,
        a: u32,
        b: u32,
        k: u32,
        rows: u32,
        cols: u32,
    },
    Transpose {
        dst: u32,
        a: u32,
        cols: u32,
        rows: u32,
    },
    Determinant {
        dst: u32,
        a: u32,
        n: u32,
    },
    Inverse {
        dst: u32,
        a: u32,
        n: u32,
    },
    Outer {
        dst: u32,
        a: u32,
        b: u32,
        rows: u32,
        cols: u32,
    },
    Cast {
        dst: u32,
        src: u32,
        n: u32,
        from: Kind,
        to: Kind,
    },
    Deriv {
        dst: u32,
        src: u32,
        n: u32,
        axis: Axis,
        coarse: bool,
    },
    Rel {
        f: RelFun,
        dst: u32,
        src: u32,
        n: u32,
    },
    /// `dst = base[clamp(idx) * elem ..][..elem]` per lane.
    Gather {
        dst: u32,
        base: u32,
        elem: u32,
        count: u32,
        idx: u32,
        signed: bool,
    },
    /// `dst = base[off ..][..n]` per lane (`off` holds component offsets).
    LoadDyn {
        dst: u32,
        base: u32,
        n: u32,
        off: u32,
    },
    /// Masked copy into a variable.
    Store {
        dst: u32,
        src: u32,
        n: u32,
    },
    /// Masked scatter into a variable at per-lane offsets.
    StoreDyn {
        base: u32,
        src: u32,
        n: u32,
        off: u32,
    },
    /// `dst = prev + clamp(idx, 0, count - 1) * stride` (component offsets, per lane).
    Offset {
        dst: u32,
        prev: Option<u32>,
        idx: u32,
        signed: bool,
        stride: u32,
        count: u32,
    },
    Sample(Box<SampleOp>),
    Fetch(Box<FetchOp>),
    /// Width and height of a level (`level`: a slot, or level 0).
    Dimensions {
        dst: u32,
        tex: u32,
        level: Option<u32>,
        n: u32,
    },
    NumLevels {
        dst: u32,
        tex: u32,
    },
    If {
        cond: u32,
        then: Vec<Op>,
        els: Vec<Op>,
    },
    Loop {
        body: Vec<Op>,
        cont: Vec<Op>,
        break_if: Option<u32>,
    },
    Switch {
        sel: u32,
        cases: Vec<Case>,
    },
    Break,
    Continue,
    /// Copies the value (dst, src, n) under the mask and ends the lanes' function.
    Return {
        value: Option<(u32, u32, u32)>,
    },
    Kill,
    /// An inlined function body: the scope of its `Return`s.
    Call {
        body: Vec<Op>,
    },
}

/// The most iterations a loop runs before its remaining lanes leave it (a robust end for
/// programs that would never finish).
pub(crate) const MAX_LOOP_ITERATIONS: u32 = 1 << 16;

/// What the interpreter reads besides its registers.
pub(crate) struct Ctx<'r, 'a> {
    pub regs: &'r mut [Lane],
    pub textures: &'r [TextureRef<'a>],
    pub samplers: &'r [Sampler],
    pub lower_left: bool,
    /// Lanes demoted to helpers by `discard`.
    pub killed: u8,
}

#[derive(Default)]
struct Flow {
    brk: u8,
    cont: u8,
    ret: u8,
}

#[inline(always)]
fn f(x: u32) -> f32 {
    f32::from_bits(x)
}

#[inline(always)]
fn b(x: f32) -> u32 {
    x.to_bits()
}

/// Runs `ops` on the lanes of `mask`; returns the lanes still running at the end (those
/// that neither returned nor were cut off).
pub(crate) fn run(ops: &[Op], cx: &mut Ctx, mask: u8) -> u8 {
    let mut fl = Flow::default();
    let mut m = mask;
    block(ops, cx, &mut m, &mut fl);
    m | fl.ret
}

fn block(ops: &[Op], cx: &mut Ctx, mask: &mut u8, fl: &mut Flow) {
    for op in ops {
        if *mask == 0 {
            return;
        }
        step(op, cx, mask, fl);
    }
}

#[inline]
fn lanes_true(r: &Lane, mask: u8) -> u8 {
    let mut m = 0;
    for (l, v) in r.iter().enumerate() {
        if *v != 0 {
            m |= 1 << l;
        }
    }
    m & mask
}

fn step(op: &Op, cx: &mut Ctx, mask: &mut u8, fl: &mut Flow) {
    let regs = &mut *cx.regs;
    match *op {
        Op::Copy { dst, src, n } => {
            let (d, s) = (dst as usize, src as usize);
            regs.copy_within(s..s + n as usize, d);
        }
        Op::Splat { dst, src, n } => {
            let v = regs[src as usize];
            regs[dst as usize..(dst + n) as usize].fill(v);
        }
        Op::Bin {
            op,
            kind,
            dst,
            a,
            b: bb,
            n,
            sa,
            sb,
        } => {
            for c in 0..n {
                let x = regs[(a + if sa { 0 } else { c }) as usize];
                let y = regs[(bb + if sb { 0 } else { c }) as usize];
                let mut out = [0u32; 4];
                for l in 0..4 {
                    out[l] = binary(op, kind, x[l], y[l]);
                }
                regs[(dst + c) as usize] = out;
            }
        }
        Op::Un {
            op,
            kind,
            dst,
            a,
            n,
        } => {
            for c in 0..n {
                let x = regs[(a + c) as usize];
                regs[(dst + c) as usize] = x.map(|v| match (op, kind) {
                    (UnOp::Neg, Kind::F) => b(-f(v)),
                    (UnOp::Neg, _) => (v as i32).wrapping_neg() as u32,
                    (UnOp::Not, _) => (v == 0) as u32,
                    (UnOp::BitNot, _) => !v,
                });
            }
        }
        Op::Select {
            dst,
            cond,
            a,
            b: bb,
            n,
            scalar_cond,
        } => {
            for c in 0..n {
                let k = regs[(cond + if scalar_cond { 0 } else { c }) as usize];
                let x = regs[(a + c) as usize];
                let y = regs[(bb + c) as usize];
                let mut out = [0u32; 4];
                for l in 0..4 {
                    out[l] = if k[l] != 0 { x[l] } else { y[l] };
                }
                regs[(dst + c) as usize] = out;
            }
        }
        Op::Math {
            f: fun,
            kind,
            dst,
            args,
            n,
        } => {
            for c in 0..n {
                let x = regs[(args[0] + c) as usize];
                let y = regs[(args[1] + c) as usize];
                let z = regs[(args[2] + c) as usize];
                let mut out = [0u32; 4];
                for l in 0..4 {
                    out[l] = math(fun, kind, x[l], y[l], z[l]);
                }
                regs[(dst + c) as usize] = out;
            }
        }
        Op::Dot {
            kind,
            dst,
            a,
            b: bb,
            n,
        } => {
            let mut out = [0u32; 4];
            for (l, o) in out.iter_mut().enumerate() {
                *o = match kind {
                    Kind::F => {
                        let mut s = f(regs[a as usize][l]) * f(regs[bb as usize][l]);
                        for c in 1..n {
                            s += f(regs[(a + c) as usize][l]) * f(regs[(bb + c) as usize][l]);
                        }
                        b(s)
                    }
                    _ => {
                        let mut s = 0u32;
                        for c in 0..n {
                            s = s.wrapping_add(
                                regs[(a + c) as usize][l].wrapping_mul(regs[(bb + c) as usize][l]),
                            );
                        }
                        s
                    }
                };
            }
            regs[dst as usize] = out;
        }
        Op::Cross { dst, a, b: bb } => {
            let mut out = [[0u32; 4]; 3];
            for l in 0..4 {
                let u = vec3(regs, a, l);
                let v = vec3(regs, bb, l);
                let w = u.cross(v);
                out[0][l] = b(w.x);
                out[1][l] = b(w.y);
                out[2][l] = b(w.z);
            }
            regs[dst as usize..dst as usize + 3].copy_from_slice(&out);
        }
        Op::Length { dst, a, n } => {
            let mut out = [0u32; 4];
            for (l, o) in out.iter_mut().enumerate() {
                *o = b(dotf(regs, a, a, n, l).sqrt());
            }
            regs[dst as usize] = out;
        }
        Op::Distance { dst, a, b: bb, n } => {
            let mut out = [0u32; 4];
            for (l, o) in out.iter_mut().enumerate() {
                let mut s = 0.0;
                for c in 0..n {
                    let d = f(regs[(a + c) as usize][l]) - f(regs[(bb + c) as usize][l]);
                    s = if c == 0 { d * d } else { s + d * d };
                }
                *o = b(s.sqrt());
            }
            regs[dst as usize] = out;
        }
        Op::Normalize { dst, a, n } => {
            for l in 0..4 {
                // As glam: v * (1 / |v|).
                let r = 1.0 / dotf(regs, a, a, n, l).sqrt();
                for c in 0..n {
                    let v = f(regs[(a + c) as usize][l]);
                    regs[(dst + c) as usize][l] = b(v * r);
                }
            }
        }
        Op::Reflect { dst, a, b: bb, n } => {
            // e1 - 2 dot(e2, e1) e2
            for l in 0..4 {
                let d = dotf(regs, bb, a, n, l);
                for c in 0..n {
                    let e1 = f(regs[(a + c) as usize][l]);
                    let e2 = f(regs[(bb + c) as usize][l]);
                    regs[(dst + c) as usize][l] = b(e1 - 2.0 * d * e2);
                }
            }
        }
        Op::Refract {
            dst,
            a,
            b: bb,
            eta,
            n,
        } => {
            for l in 0..4 {
                let e = f(regs[eta as usize][l]);
                let d = dotf(regs, bb, a, n, l);
                let k = 1.0 - e * e * (1.0 - d * d);
                for c in 0..n {
                    let i = f(regs[(a + c) as usize][l]);
                    let nn = f(regs[(bb + c) as usize][l]);
                    let r = if k < 0.0 {
                        0.0
                    } else {
                        e * i - (e * d + k.sqrt()) * nn
                    };
                    regs[(dst + c) as usize][l] = b(r);
                }
            }
        }
        Op::FaceForward {
            dst,
            a,
            b: bb,
            c: cc,
            n,
        } => {
            // faceForward(e1, e2, e3) = e1 if dot(e2, e3) < 0 else -e1
            for l in 0..4 {
                let d = dotf(regs, bb, cc, n, l);
                for c in 0..n {
                    let e1 = f(regs[(a + c) as usize][l]);
                    regs[(dst + c) as usize][l] = b(if d < 0.0 { e1 } else { -e1 });
                }
            }
        }
        Op::MatVec {
            dst,
            m,
            v,
            cols,
            rows,
        } => {
            // Column by column, as glam: col0 * v.x + col1 * v.y + ...
            let mut out = [[0u32; 4]; 4];
            for l in 0..4 {
                for r in 0..rows {
                    let mut s = f(regs[(m + r) as usize][l]) * f(regs[v as usize][l]);
                    for c in 1..cols {
                        s += f(regs[(m + c * rows + r) as usize][l]) * f(regs[(v + c) as usize][l]);
                    }
                    out[r as usize][l] = b(s);
                }
            }
            regs[dst as usize..(dst + rows) as usize].copy_from_slice(&out[..rows as usize]);
        }
        Op::VecMat {
            dst,
            v,
            m,
            cols,
            rows,
        } => {
            let mut out = [[0u32; 4]; 4];
            for l in 0..4 {
                for c in 0..cols {
                    out[c as usize][l] = b(dotf(regs, v, m + c * rows, rows, l));
                }
            }
            regs[dst as usize..(dst + cols) as usize].copy_from_slice(&out[..cols as usize]);
        }
        Op::MatMat {
            dst,
            a,
            b: bb,
            k,
            rows,
            cols,
        } => {
            let mut out = [[0u32; 4]; 16];
            for l in 0..4 {
                for c in 0..cols {
                    for r in 0..rows {
                        let mut s =
                            f(regs[(a + r) as usize][l]) * f(regs[(bb + c * k) as usize][l]);
                        for i in 1..k {
                            s += f(regs[(a + i * rows + r) as usize][l])
                                * f(regs[(bb + c * k + i) as usize][l]);
                        }
                        out[(c * rows + r) as usize][l] = b(s);
                    }
                }
            }
            let total = (rows * cols) as usize;
            regs[dst as usize..dst as usize + total].copy_from_slice(&out[..total]);
        }
        Op::Transpose { dst, a, cols, rows } => {
            let mut out = [[0u32; 4]; 16];
            for c in 0..cols {
                for r in 0..rows {
                    out[(r * cols + c) as usize] = regs[(a + c * rows + r) as usize];
                }
            }
            let total = (rows * cols) as usize;
            regs[dst as usize..dst as usize + total].copy_from_slice(&out[..total]);
        }
        Op::Determinant { dst, a, n } => {
            regs[dst as usize] = std::array::from_fn(|l| match square(regs, a, n, l) {
                Square::M2(m) => b(m.determinant()),
                Square::M3(m) => b(m.determinant()),
                Square::M4(m) => b(m.determinant()),
            });
        }
        Op::Inverse { dst, a, n } => {
            let mut out = [[0u32; 4]; 16];
            for l in 0..4 {
                let mut inv = [0f32; 16];
                match square(regs, a, n, l) {
                    Square::M2(m) => inv[..4].copy_from_slice(&m.inverse().to_cols_array()),
                    Square::M3(m) => inv[..9].copy_from_slice(&m.inverse().to_cols_array()),
                    Square::M4(m) => inv = m.inverse().to_cols_array(),
                }
                for (o, v) in out.iter_mut().zip(inv) {
                    o[l] = b(v);
                }
            }
            let total = (n * n) as usize;
            regs[dst as usize..dst as usize + total].copy_from_slice(&out[..total]);
        }
        Op::Outer {
            dst,
            a,
            b: bb,
            rows,
            cols,
        } => {
            for c in 0..cols {
                for r in 0..rows {
                    let x = regs[(a + r) as usize];
                    let y = regs[(bb + c) as usize];
                    regs[(dst + c * rows + r) as usize] =
                        std::array::from_fn(|l| b(f(x[l]) * f(y[l])));
                }
            }
        }
        Op::Cast {
            dst,
            src,
            n,
            from,
            to,
        } => {
            for c in 0..n {
                let x = regs[(src + c) as usize];
                regs[(dst + c) as usize] = x.map(|v| cast(v, from, to));
            }
        }
        Op::Deriv {
            dst,
            src,
            n,
            axis,
            coarse,
        } => {
            let first = if cx.lower_left { 2 } else { 0 };
            for c in 0..n {
                let v = regs[(src + c) as usize].map(f);
                let dx = |l: usize| -> f32 {
                    if coarse {
                        v[first + 1] - v[first]
                    } else {
                        let row = l & 2;
                        v[row + 1] - v[row]
                    }
                };
                let dy = |l: usize| -> f32 {
                    if coarse {
                        v[2] - v[0]
                    } else {
                        let col = l & 1;
                        v[col + 2] - v[col]
                    }
                };
                regs[(dst + c) as usize] = std::array::from_fn(|l| {
                    b(match axis {
                        Axis::X => dx(l),
                        Axis::Y => dy(l),
                        Axis::Width => dx(l).abs() + dy(l).abs(),
                    })
                });
            }
        }
        Op::Rel {
            f: fun,
            dst,
            src,
            n,
        } => match fun {
            RelFun::All | RelFun::Any => {
                let mut out = [0u32; 4];
                for (l, o) in out.iter_mut().enumerate() {
                    let mut acc = fun == RelFun::All;
                    for c in 0..n {
                        let t = regs[(src + c) as usize][l] != 0;
                        acc = if fun == RelFun::All {
                            acc && t
                        } else {
                            acc || t
                        };
                    }
                    *o = acc as u32;
                }
                regs[dst as usize] = out;
            }
            RelFun::IsNan | RelFun::IsInf => {
                for c in 0..n {
                    let x = regs[(src + c) as usize];
                    regs[(dst + c) as usize] = x.map(|v| {
                        (if fun == RelFun::IsNan {
                            f(v).is_nan()
                        } else {
                            f(v).is_infinite()
                        }) as u32
                    });
                }
            }
        },
        Op::Gather {
            dst,
            base,
            elem,
            count,
            idx,
            signed,
        } => {
            let ix = regs[idx as usize];
            for l in 0..4 {
                let i = clamp_index(ix[l], signed, count);
                for c in 0..elem {
                    regs[(dst + c) as usize][l] = regs[(base + i * elem + c) as usize][l];
                }
            }
        }
        Op::LoadDyn { dst, base, n, off } => {
            let o = regs[off as usize];
            for l in 0..4 {
                for c in 0..n {
                    regs[(dst + c) as usize][l] = regs[(base + o[l] + c) as usize][l];
                }
            }
        }
        Op::Store { dst, src, n } => {
            let m = *mask;
            for c in 0..n {
                let s = regs[(src + c) as usize];
                let d = &mut regs[(dst + c) as usize];
                for l in 0..4 {
                    if m & (1 << l) != 0 {
                        d[l] = s[l];
                    }
                }
            }
        }
        Op::StoreDyn { base, src, n, off } => {
            let o = regs[off as usize];
            for l in 0..4 {
                if *mask & (1 << l) != 0 {
                    for c in 0..n {
                        regs[(base + o[l] + c) as usize][l] = regs[(src + c) as usize][l];
                    }
                }
            }
        }
        Op::Offset {
            dst,
            prev,
            idx,
            signed,
            stride,
            count,
        } => {
            let ix = regs[idx as usize];
            let p = prev.map_or([0; 4], |p| regs[p as usize]);
            regs[dst as usize] =
                std::array::from_fn(|l| p[l] + clamp_index(ix[l], signed, count) * stride);
        }
        Op::Sample(ref s) => sample(s, cx),
        Op::Fetch(ref s) => fetch(s, cx),
        Op::Dimensions { dst, tex, level, n } => {
            let t = &cx.textures[tex as usize];
            for l in 0..4 {
                let lv = level.map_or(0, |s| cx.regs[s as usize][l]);
                let (w, h, d) = t.size(lv);
                let dims = [w, h, d];
                for c in 0..n {
                    cx.regs[(dst + c) as usize][l] = dims[c as usize];
                }
            }
        }
        Op::NumLevels { dst, tex } => {
            let n = cx.textures[tex as usize].levels();
            regs[dst as usize] = [n; 4];
        }
        Op::If {
            cond,
            ref then,
            ref els,
        } => {
            let t = lanes_true(&regs[cond as usize], *mask);
            let mut mt = t;
            let mut me = *mask & !t;
            if mt != 0 {
                block(then, cx, &mut mt, fl);
            }
            if me != 0 {
                block(els, cx, &mut me, fl);
            }
            *mask = mt | me;
        }
        Op::Loop {
            ref body,
            ref cont,
            break_if,
        } => {
            let mut active = *mask;
            let mut inner = Flow {
                brk: 0,
                cont: 0,
                ret: fl.ret,
            };
            let mut iterations = 0;
            while active != 0 {
                inner.cont = 0;
                let mut m = active;
                block(body, cx, &mut m, &mut inner);
                m |= inner.cont;
                if m != 0 {
                    block(cont, cx, &mut m, &mut inner);
                }
                if let Some(bi) = break_if {
                    let t = lanes_true(&cx.regs[bi as usize], m);
                    inner.brk |= t;
                    m &= !t;
                }
                active = m;
                iterations += 1;
                if iterations >= MAX_LOOP_ITERATIONS {
                    inner.brk |= active;
                    break;
                }
            }
            fl.ret = inner.ret;
            *mask = inner.brk;
        }
        Op::Switch { sel, ref cases } => {
            let s = regs[sel as usize];
            let mut matched = 0u8;
            for c in cases {
                if let Case::Value(v, _, _) = c {
                    for (l, x) in s.iter().enumerate() {
                        if x == v {
                            matched |= 1 << l;
                        }
                    }
                }
            }
            let mut inner = Flow {
                brk: 0,
                cont: fl.cont,
                ret: fl.ret,
            };
            let (mut fall, mut done) = (0u8, 0u8);
            for c in cases {
                let (hit, body, through) = match c {
                    Case::Value(v, body, through) => {
                        let mut h = 0u8;
                        for (l, x) in s.iter().enumerate() {
                            if x == v {
                                h |= 1 << l;
                            }
                        }
                        (h, body, *through)
                    }
                    Case::Default(body, through) => (!matched, body, *through),
                };
                let mut m = (hit & *mask) | fall;
                if m != 0 {
                    block(body, cx, &mut m, &mut inner);
                }
                if through {
                    fall = m;
                } else {
                    done |= m;
                    fall = 0;
                }
            }
            fl.cont = inner.cont;
            fl.ret = inner.ret;
            *mask = inner.brk | done | fall;
        }
        Op::Break => {
            fl.brk |= *mask;
            *mask = 0;
        }
        Op::Continue => {
            fl.cont |= *mask;
            *mask = 0;
        }
        Op::Return { value } => {
            if let Some((dst, src, n)) = value {
                let m = *mask;
                for c in 0..n {
                    let s = regs[(src + c) as usize];
                    let d = &mut regs[(dst + c) as usize];
                    for l in 0..4 {
                        if m & (1 << l) != 0 {
                            d[l] = s[l];
                        }
                    }
                }
            }
            fl.ret |= *mask;
            *mask = 0;
        }
        Op::Kill => {
            // Demote to a helper: keeps running for its neighbours' derivatives.
            cx.killed |= *mask;
        }
        Op::Call { ref body } => {
            let mut inner = Flow::default();
            let mut m = *mask;
            block(body, cx, &mut m, &mut inner);
            *mask = m | inner.ret;
        }
    }
}

#[inline(always)]
fn clamp_index(v: u32, signed: bool, count: u32) -> u32 {
    let i = if signed && (v as i32) < 0 { 0 } else { v };
    i.min(count.saturating_sub(1))
}

#[inline(always)]
fn vec3(regs: &[Lane], a: u32, l: usize) -> Vec3 {
    Vec3::new(
        f(regs[a as usize][l]),
        f(regs[a as usize + 1][l]),
        f(regs[a as usize + 2][l]),
    )
}

/// `a · b` of `n` components in lane `l`, summed left to right (as glam).
#[inline(always)]
fn dotf(regs: &[Lane], a: u32, bb: u32, n: u32, l: usize) -> f32 {
    let mut s = f(regs[a as usize][l]) * f(regs[bb as usize][l]);
    for c in 1..n {
        s += f(regs[(a + c) as usize][l]) * f(regs[(bb + c) as usize][l]);
    }
    s
}

fn cast(v: u32, from: Kind, to: Kind) -> u32 {
    match (from, to) {
        (a, b) if a == b => v,
        (Kind::F, Kind::I) => f(v) as i32 as u32,
        (Kind::F, Kind::U) => f(v) as u32,
        (Kind::F, Kind::B) => (f(v) != 0.0) as u32,
        (Kind::I, Kind::F) => b(v as i32 as f32),
        (Kind::U, Kind::F) => b(v as f32),
        (Kind::B, Kind::F) => b(if v != 0 { 1.0 } else { 0.0 }),
        (Kind::I | Kind::U, Kind::B) => (v != 0) as u32,
        (Kind::B, _) => (v != 0) as u32,
        // i32 <-> u32: the same bits.
        _ => v,
    }
}

fn binary(op: BinOp, kind: Kind, x: u32, y: u32) -> u32 {
    match kind {
        Kind::F => {
            let (p, q) = (f(x), f(y));
            match op {
                BinOp::Add => b(p + q),
                BinOp::Sub => b(p - q),
                BinOp::Mul => b(p * q),
                BinOp::Div => b(p / q),
                // WGSL: e1 - e2 * trunc(e1 / e2).
                BinOp::Rem => b(p - q * (p / q).trunc()),
                BinOp::Eq => (p == q) as u32,
                BinOp::Ne => (p != q) as u32,
                BinOp::Lt => (p < q) as u32,
                BinOp::Le => (p <= q) as u32,
                BinOp::Gt => (p > q) as u32,
                BinOp::Ge => (p >= q) as u32,
                _ => 0,
            }
        }
        Kind::I => {
            let (p, q) = (x as i32, y as i32);
            (match op {
                BinOp::Add => p.wrapping_add(q),
                BinOp::Sub => p.wrapping_sub(q),
                BinOp::Mul => p.wrapping_mul(q),
                // WGSL: division by zero (or MIN / -1) gives e1; remainder gives 0.
                BinOp::Div => {
                    if q == 0 || (p == i32::MIN && q == -1) {
                        p
                    } else {
                        p / q
                    }
                }
                BinOp::Rem => {
                    if q == 0 || (p == i32::MIN && q == -1) {
                        0
                    } else {
                        p % q
                    }
                }
                BinOp::Eq => (p == q) as i32,
                BinOp::Ne => (p != q) as i32,
                BinOp::Lt => (p < q) as i32,
                BinOp::Le => (p <= q) as i32,
                BinOp::Gt => (p > q) as i32,
                BinOp::Ge => (p >= q) as i32,
                BinOp::And => p & q,
                BinOp::Or => p | q,
                BinOp::Xor => p ^ q,
                BinOp::Shl => p.wrapping_shl(y & 31),
                BinOp::Shr => p.wrapping_shr(y & 31),
                BinOp::LogicalAnd => (p != 0 && q != 0) as i32,
                BinOp::LogicalOr => (p != 0 || q != 0) as i32,
            }) as u32
        }
        Kind::U | Kind::B => match op {
            BinOp::Add => x.wrapping_add(y),
            BinOp::Sub => x.wrapping_sub(y),
            BinOp::Mul => x.wrapping_mul(y),
            BinOp::Div => x.checked_div(y).unwrap_or(x),
            BinOp::Rem => x.checked_rem(y).unwrap_or(0),
            BinOp::Eq => (x == y) as u32,
            BinOp::Ne => (x != y) as u32,
            BinOp::Lt => (x < y) as u32,
            BinOp::Le => (x <= y) as u32,
            BinOp::Gt => (x > y) as u32,
            BinOp::Ge => (x >= y) as u32,
            BinOp::And => x & y,
            BinOp::Or => x | y,
            BinOp::Xor => x ^ y,
            BinOp::Shl => x.wrapping_shl(y & 31),
            BinOp::Shr => x.wrapping_shr(y & 31),
            BinOp::LogicalAnd => (x != 0 && y != 0) as u32,
            BinOp::LogicalOr => (x != 0 || y != 0) as u32,
        },
    }
}

fn math(fun: Fun, kind: Kind, x: u32, y: u32, z: u32) -> u32 {
    match kind {
        Kind::F => {
            let (p, q, r) = (f(x), f(y), f(z));
            b(match fun {
                Fun::Abs => p.abs(),
                // WGSL leaves min/max of NaN open; glam's min/max are f32::min/max.
                Fun::Min => p.min(q),
                Fun::Max => p.max(q),
                Fun::Clamp => p.max(q).min(r),
                Fun::Saturate => p.clamp(0.0, 1.0),
                Fun::Cos => p.cos(),
                Fun::Cosh => p.cosh(),
                Fun::Sin => p.sin(),
                Fun::Sinh => p.sinh(),
                Fun::Tan => p.tan(),
                Fun::Tanh => p.tanh(),
                Fun::Acos => p.acos(),
                Fun::Asin => p.asin(),
                Fun::Atan => p.atan(),
                Fun::Atan2 => p.atan2(q),
                Fun::Asinh => p.asinh(),
                Fun::Acosh => p.acosh(),
                Fun::Atanh => p.atanh(),
                Fun::Radians => p.to_radians(),
                Fun::Degrees => p.to_degrees(),
                Fun::Ceil => p.ceil(),
                Fun::Floor => p.floor(),
                Fun::Round => p.round_ties_even(),
                Fun::Fract => p - p.floor(),
                Fun::Trunc => p.trunc(),
                Fun::Exp => p.exp(),
                Fun::Exp2 => p.exp2(),
                Fun::Log => p.ln(),
                Fun::Log2 => p.log2(),
                Fun::Pow => p.powf(q),
                Fun::Sign => {
                    if p > 0.0 {
                        1.0
                    } else if p < 0.0 {
                        -1.0
                    } else {
                        0.0
                    }
                }
                Fun::Fma => p * q + r,
                // WGSL's and glam's form: a (1 - t) + b t.
                Fun::Mix => p * (1.0 - r) + q * r,
                Fun::Step if q >= p => 1.0,
                Fun::Step => 0.0,
                Fun::SmoothStep => {
                    let t = ((r - p) / (q - p)).clamp(0.0, 1.0);
                    t * t * (3.0 - 2.0 * t)
                }
                Fun::Sqrt => p.sqrt(),
                Fun::InverseSqrt => 1.0 / p.sqrt(),
                _ => 0.0,
            })
        }
        Kind::I => {
            let (p, q, r) = (x as i32, y as i32, z as i32);
            (match fun {
                Fun::Abs => p.wrapping_abs(),
                Fun::Min => p.min(q),
                Fun::Max => p.max(q),
                Fun::Clamp => p.max(q).min(r),
                Fun::Sign => p.signum(),
                Fun::CountOneBits => p.count_ones() as i32,
                Fun::ReverseBits => p.reverse_bits(),
                Fun::CountTrailingZeros => p.trailing_zeros() as i32,
                Fun::CountLeadingZeros => p.leading_zeros() as i32,
                _ => 0,
            }) as u32
        }
        Kind::U | Kind::B => match fun {
            Fun::Abs => x,
            Fun::Min => x.min(y),
            Fun::Max => x.max(y),
            Fun::Clamp => x.max(y).min(z),
            Fun::Sign => (x != 0) as u32,
            Fun::CountOneBits => x.count_ones(),
            Fun::ReverseBits => x.reverse_bits(),
            Fun::CountTrailingZeros => x.trailing_zeros(),
            Fun::CountLeadingZeros => x.leading_zeros(),
            _ => 0,
        },
    }
}

fn quad_of<V: Copy>(varyings: [V; 4], lower_left: bool) -> Quad<'static, V> {
    Quad {
        varyings,
        depth: [0.0; 4],
        inv_w: [1.0; 4],
        linear: [(0.0, 0.0); 4],
        vertex_inv_w: [1.0; 3],
        x: 0,
        y: 0,
        coverage: 15,
        lower_left,
        front_facing: true,
        primitive_id: 0,
        source: None,
    }
}

/// A square matrix of one lane (Determinant, Inverse).
enum Square {
    M2(glam::Mat2),
    M3(glam::Mat3),
    M4(glam::Mat4),
}

/// Lane `l`'s `n` x `n` matrix (2, 3, else 4), column-major from register `a`.
fn square(regs: &[Lane], a: u32, n: u32, l: usize) -> Square {
    let e = |i: usize| f(regs[a as usize + i][l]);
    match n {
        2 => Square::M2(glam::Mat2::from_cols_array(&std::array::from_fn(e))),
        3 => Square::M3(glam::Mat3::from_cols_array(&std::array::from_fn(e))),
        _ => Square::M4(glam::Mat4::from_cols_array(&std::array::from_fn(e))),
    }
}

fn sample(s: &SampleOp, cx: &mut Ctx) {
    use crate::TextureDim as D;
    let tex = &cx.textures[s.tex as usize];
    let mut sampler = cx.samplers[s.sampler as usize];
    let regs = &*cx.regs;
    let c = s.coord as usize;
    let v2 = |l: usize, at: usize| Vec2::new(f(regs[at][l]), f(regs[at + 1][l]));
    let v3 =
        |l: usize, at: usize| Vec3::new(f(regs[at][l]), f(regs[at + 1][l]), f(regs[at + 2][l]));
    let layer = |l: usize| -> f32 {
        match s.array {
            Some((a, Kind::F)) => f(regs[a as usize][l]),
            Some((a, Kind::I)) => regs[a as usize][l] as i32 as f32,
            Some((a, _)) => regs[a as usize][l] as f32,
            None => 0.0,
        }
    };
    let mut out = [Vec4::ZERO; 4];
    if let Some(z) = s.depth_ref {
        for (l, o) in out.iter_mut().enumerate() {
            let zr = f(regs[z as usize][l]);
            *o = Vec4::splat(tex.sample_compare(&sampler, v2(l, c), zr));
        }
    } else {
        // An explicit level: λ pinned by the sampler's range, zero derivatives.
        let pin = |sampler: &mut Sampler, lambda: f32| {
            sampler.min_lod = lambda;
            sampler.max_lod = lambda;
            sampler.lod_bias = 0.0;
        };
        let grads: Option<(u32, u32)> = match s.level {
            Level::Auto => None,
            Level::Bias(bias) => {
                // One bias per quad would be the GPU's; per lane is as general.
                sampler.lod_bias += f(regs[bias as usize][0]);
                None
            }
            Level::Zero => {
                pin(&mut sampler, 0.0);
                Some((u32::MAX, u32::MAX))
            }
            Level::Exact(e) => {
                pin(&mut sampler, f(regs[e as usize][0]));
                Some((u32::MAX, u32::MAX))
            }
            Level::Grad(x, y) => Some((x, y)),
        };
        match s.dim {
            D::D2 | D::D2Array => match grads {
                None => {
                    let q = quad_of(std::array::from_fn(|l| v2(l, c)), cx.lower_left);
                    if s.dim == D::D2 {
                        out = tex.texture_quad(&q, &sampler);
                    } else {
                        for (l, o) in out.iter_mut().enumerate() {
                            let fr = Fragment::new(&q, l);
                            *o = tex.texture_array(&fr, &sampler, layer(l));
                        }
                    }
                }
                Some((gx, gy)) => {
                    for (l, o) in out.iter_mut().enumerate() {
                        let (dx, dy) = if gx == u32::MAX {
                            (Vec2::ZERO, Vec2::ZERO)
                        } else {
                            (v2(l, gx as usize), v2(l, gy as usize))
                        };
                        *o =
                            tex.sample_grad2(&sampler, v2(l, c), dx, dy, s.array.map(|_| layer(l)));
                    }
                }
            },
            D::Cube | D::D3 => {
                let (dxs, dys): ([Vec3; 4], [Vec3; 4]) = match grads {
                    None => {
                        let p: [Vec3; 4] = std::array::from_fn(|l| v3(l, c));
                        let first = if cx.lower_left { 2 } else { 0 };
                        let dx = p[first + 1] - p[first];
                        let dy = p[2] - p[0];
                        ([dx; 4], [dy; 4])
                    }
                    Some((gx, _)) if gx == u32::MAX => ([Vec3::ZERO; 4], [Vec3::ZERO; 4]),
                    Some((gx, gy)) => (
                        std::array::from_fn(|l| v3(l, gx as usize)),
                        std::array::from_fn(|l| v3(l, gy as usize)),
                    ),
                };
                for (l, o) in out.iter_mut().enumerate() {
                    *o = tex.sample_grad3(&sampler, s.dim == D::Cube, v3(l, c), dxs[l], dys[l]);
                }
            }
        }
    }
    for (l, o) in out.iter().enumerate() {
        for k in 0..s.n as usize {
            cx.regs[s.dst as usize + k][l] = b(o[k]);
        }
    }
}

fn fetch(s: &FetchOp, cx: &mut Ctx) {
    let tex = &cx.textures[s.tex as usize];
    for l in 0..4 {
        let r = &*cx.regs;
        let x = r[s.coord as usize][l] as i32;
        let y = if s.coord_n > 1 {
            r[s.coord as usize + 1][l] as i32
        } else {
            0
        };
        let layer = s.array.map_or(0, |a| r[a as usize][l] as i32);
        let level = s.level.map_or(0, |a| r[a as usize][l] as i32);
        let v = tex.load(level, x, y, layer);
        for k in 0..s.n as usize {
            cx.regs[s.dst as usize + k][l] = b(v[k]);
        }
    }
}
