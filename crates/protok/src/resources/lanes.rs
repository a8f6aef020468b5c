//! Four `u32` lanes per operation: the integer arithmetic of texel addressing (wrapping,
//! clamping, bounds checks, tiled shadow-map addresses) for the four footprints of a quad.
//! The RGBA8 texture indices stay lane-wise (see `footprint_indices_u32`).
//!
//! On x86-64 each function is a few SSE2 instructions on one register. Written lane by lane
//! (`map4` and folds), the compiler had kept these steps scalar: in the shadow workload's
//! profile the bounds checks alone were sixteen compares and branches a call, the
//! multiplications eight `imul`s, and the lanes went through the stack between the steps.
//! Every function gives the same bits as its scalar form (the fallback below), so the
//! texels fetched are the same.

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use std::arch::x86_64::*;

/// Four lanes.
pub(crate) type U32x4 = [u32; 4];

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
fn v(a: U32x4) -> __m128i {
    bytemuck::cast(a)
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
fn a(x: __m128i) -> U32x4 {
    bytemuck::cast(x)
}

/// The lanes of `i`, reinterpreted (`i as u32` of each).
#[inline(always)]
pub(crate) fn bits(i: [i32; 4]) -> U32x4 {
    bytemuck::cast(i)
}

/// `x + y` of each lane, wrapping.
#[inline(always)]
pub(crate) fn add(x: U32x4, y: U32x4) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        a(_mm_add_epi32(v(x), v(y)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4([0, 1, 2, 3], |l| x[l].wrapping_add(y[l]))
}

/// `x + n` of each lane, wrapping.
#[inline(always)]
pub(crate) fn add_n(x: U32x4, n: u32) -> U32x4 {
    add(x, [n; 4])
}

/// `x * n` of each lane, wrapping (the low 32 bits of the product).
#[inline(always)]
pub(crate) fn mul_n(x: U32x4, n: u32) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        // SSE2 multiplies lanes 0 and 2 to 64 bits; lanes 1 and 3 are shifted down to take
        // their places, and the low halves of the four products are gathered back.
        let (x, n) = (v(x), _mm_set1_epi32(n as i32));
        let even = _mm_mul_epu32(x, n);
        let odd = _mm_mul_epu32(_mm_srli_epi64::<32>(x), n);
        let low = |p: __m128i| _mm_shuffle_epi32::<0b00_00_10_00>(p);
        a(_mm_unpacklo_epi32(low(even), low(odd)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(x, |x| x.wrapping_mul(n))
}

/// `x & m` of each lane.
#[inline(always)]
pub(crate) fn and_n(x: U32x4, m: u32) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        a(_mm_and_si128(v(x), _mm_set1_epi32(m as i32)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(x, |x| x & m)
}

/// `x | y` of each lane.
#[inline(always)]
pub(crate) fn or(x: U32x4, y: U32x4) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        a(_mm_or_si128(v(x), v(y)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4([0, 1, 2, 3], |l| x[l] | y[l])
}

/// `x << S` of each lane.
#[inline(always)]
pub(crate) fn shl<const S: i32>(x: U32x4) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        a(_mm_slli_epi32::<S>(v(x)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(x, |x| x.checked_shl(S as u32).unwrap_or(0))
}

/// `x >> S` of each lane (logical).
#[inline(always)]
pub(crate) fn shr<const S: i32>(x: U32x4) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        a(_mm_srli_epi32::<S>(v(x)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(x, |x| x.checked_shr(S as u32).unwrap_or(0))
}

/// All-ones in the lanes where `x < n` (unsigned), zero elsewhere.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
unsafe fn below_mask(x: __m128i, n: __m128i) -> __m128i {
    // Unsigned order is the signed order of the values with their top bit flipped.
    let flip = _mm_set1_epi32(i32::MIN);
    _mm_cmplt_epi32(_mm_xor_si128(x, flip), _mm_xor_si128(n, flip))
}

/// Whether every lane of every array is below `n` (unsigned).
#[inline(always)]
pub(crate) fn all_below<const N: usize>(c: [U32x4; N], n: u32) -> bool {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        let n = _mm_set1_epi32(n as i32);
        let mut m = _mm_set1_epi32(-1);
        for x in c {
            m = _mm_and_si128(m, below_mask(v(x), n));
        }
        _mm_movemask_epi8(m) == 0xFFFF
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    c.iter().all(|x| x.iter().all(|&x| x < n))
}

/// `min(x, n)` of each lane (unsigned).
#[inline(always)]
pub(crate) fn min_n(x: U32x4, n: u32) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        let (x, n) = (v(x), _mm_set1_epi32(n as i32));
        let m = below_mask(x, n);
        a(_mm_or_si128(_mm_and_si128(m, x), _mm_andnot_si128(m, n)))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(x, |x| x.min(n))
}

/// `clamp(i, 0, hi)` of each lane, `i` and `hi` signed (`hi >= 0`).
#[inline(always)]
pub(crate) fn clamp_i32(i: U32x4, hi: i32) -> U32x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: SSE2 is enabled (the cfg above).
    unsafe {
        let (i, hi) = (v(i), _mm_set1_epi32(hi));
        // Negative lanes to 0 (their sign bit, spread, masks them), then those above `hi`
        // to `hi`.
        let i = _mm_andnot_si128(_mm_srai_epi32::<31>(i), i);
        let over = _mm_cmpgt_epi32(i, hi);
        a(_mm_or_si128(
            _mm_andnot_si128(over, i),
            _mm_and_si128(over, hi),
        ))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    crate::map4(i, |i| (i as i32).clamp(0, hi) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lanes that reach the edges: 0, the sign bit's neighbours, the top.
    const EDGES: [u32; 12] = [
        0,
        1,
        2,
        63,
        64,
        1023,
        1 << 30,
        i32::MAX as u32,
        1 << 31,
        (1 << 31) + 1,
        u32::MAX - 1,
        u32::MAX,
    ];

    fn quads() -> impl Iterator<Item = U32x4> {
        (0..EDGES.len()).map(|k| crate::map4([0, 3, 7, 11], |o| EDGES[(k + o) % EDGES.len()]))
    }

    #[test]
    fn every_operation_matches_the_lane_by_lane_arithmetic() {
        for x in quads() {
            for n in EDGES {
                let each = |f: fn(u32, u32) -> u32| crate::map4(x, |x| f(x, n));
                assert_eq!(add_n(x, n), each(u32::wrapping_add));
                assert_eq!(mul_n(x, n), each(u32::wrapping_mul));
                assert_eq!(and_n(x, n), each(|x, n| x & n));
                assert_eq!(min_n(x, n), each(u32::min));
                assert_eq!(or(x, [n; 4]), each(|x, n| x | n));
                assert_eq!(all_below([x], n), x.iter().all(|&x| x < n), "{x:?} < {n}");
                let hi = (n >> 1) as i32;
                let clamped = crate::map4(x, |x| (x as i32).clamp(0, hi) as u32);
                assert_eq!(clamp_i32(x, hi), clamped, "{x:?} to [0, {hi}]");
            }
            assert_eq!(shl::<6>(x), crate::map4(x, |x| x << 6));
            assert_eq!(shr::<6>(x), crate::map4(x, |x| x >> 6));
            assert_eq!(shl::<12>(x), crate::map4(x, |x| x << 12));
        }
        assert!(all_below([[0, 1, 2, 3], [4, 5, 6, 7]], 8));
        assert!(!all_below([[0, 1, 2, 3], [4, 5, 6, 8]], 8));
        assert!(!all_below([[u32::MAX, 1, 2, 3]], 8));
        assert_eq!(bits([-1, 0, i32::MIN, 5]), [u32::MAX, 0, 1 << 31, 5]);
    }
}
