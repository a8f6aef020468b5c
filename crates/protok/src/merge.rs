//! Merge (output merger / ROP): stencil test, depth test, blending and write masks.
//!
//! Stage: the last, configurable but not programmable. Each function here is one rule of
//! the fixed-function pipeline, written the way the specifications state it.
use crate::pipeline::{
    BlendComponent, BlendFactor, BlendOp, BlendState, CompareFunction, StencilFace, StencilState,
};
use glam::Vec4;

/// The stencil test: `(reference & read_mask) OP (stored & read_mask)`.
#[inline(always)]
pub fn stencil_test(s: &StencilState, face: &StencilFace, stored: u8) -> bool {
    face.compare
        .test(s.reference & s.read_mask, stored & s.read_mask)
}

/// Applies a stencil op through the write mask.
#[inline(always)]
pub fn stencil_write(s: &StencilState, op: crate::pipeline::StencilOp, stored: u8) -> u8 {
    let new = op.apply(stored, s.reference);
    (stored & !s.write_mask) | (new & s.write_mask)
}

/// The depth test on stored keys (see [`DepthFormat::quantize`](crate::DepthFormat::quantize)).
#[inline(always)]
pub fn depth_test(f: CompareFunction, new: u32, stored: u32) -> bool {
    f.test(new, stored)
}

/// One blend factor, as a vector whose xyz apply to colour and w to alpha.
#[inline(always)]
fn factor(f: BlendFactor, src: Vec4, dst: Vec4, k: Vec4) -> Vec4 {
    match f {
        BlendFactor::Zero => Vec4::ZERO,
        BlendFactor::One => Vec4::ONE,
        BlendFactor::Src => src,
        BlendFactor::OneMinusSrc => Vec4::ONE - src,
        BlendFactor::SrcAlpha => Vec4::splat(src.w),
        BlendFactor::OneMinusSrcAlpha => Vec4::splat(1.0 - src.w),
        BlendFactor::Dst => dst,
        BlendFactor::OneMinusDst => Vec4::ONE - dst,
        BlendFactor::DstAlpha => Vec4::splat(dst.w),
        BlendFactor::OneMinusDstAlpha => Vec4::splat(1.0 - dst.w),
        BlendFactor::SrcAlphaSaturated => {
            let f = src.w.min(1.0 - dst.w);
            Vec4::new(f, f, f, 1.0)
        }
        BlendFactor::Constant => k,
        BlendFactor::OneMinusConstant => Vec4::ONE - k,
        BlendFactor::ConstantAlpha => Vec4::splat(k.w),
        BlendFactor::OneMinusConstantAlpha => Vec4::splat(1.0 - k.w),
    }
}

#[inline(always)]
fn equation(c: &BlendComponent, src: Vec4, dst: Vec4, k: Vec4) -> Vec4 {
    match c.op {
        BlendOp::Min => src.min(dst),
        BlendOp::Max => src.max(dst),
        op => {
            let s = src * factor(c.src, src, dst, k);
            let d = dst * factor(c.dst, src, dst, k);
            match op {
                BlendOp::Add => s + d,
                BlendOp::Subtract => s - d,
                _ => d - s,
            }
        }
    }
}

/// The blend equation: colour from the colour component, alpha from the alpha component.
///
/// ```
/// use protok::{blend, BlendState, glam::Vec4};
/// let src = Vec4::new(1.0, 0.0, 0.0, 0.25);
/// let dst = Vec4::new(0.0, 0.0, 1.0, 1.0);
/// let out = blend(&BlendState::ALPHA, src, dst, Vec4::ZERO);
/// assert_eq!(out, Vec4::new(0.25, 0.0, 0.75, 0.25 * 0.25 + 0.75));
/// ```
#[inline(always)]
pub fn blend(state: &BlendState, src: Vec4, dst: Vec4, constant: Vec4) -> Vec4 {
    let rgb = equation(&state.color, src, dst, constant);
    let a = equation(&state.alpha, src, dst, constant);
    rgb.truncate().extend(a.w)
}

/// Keeps the channels of `new` whose bit is set in `mask` and `old` elsewhere.
#[inline(always)]
pub fn apply_write_mask(mask: u8, new: Vec4, old: Vec4) -> Vec4 {
    Vec4::new(
        if mask & 1 != 0 { new.x } else { old.x },
        if mask & 2 != 0 { new.y } else { old.y },
        if mask & 4 != 0 { new.z } else { old.z },
        if mask & 8 != 0 { new.w } else { old.w },
    )
}
