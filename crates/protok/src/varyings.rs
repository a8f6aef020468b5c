//! Varyings: the values a pre-raster stage outputs and the rasterizer interpolates.
//!
//! Stage: the interface between the vertex (or geometry) stage and the fragment stage.
//! A varyings struct derives [`Varyings`] (`#[derive(Varyings)]`); each of its fields is a
//! [`Lanes`] value (a group of `f32` lanes). The derive generates field-by-field
//! interpolation, so each pipeline is monomorphised and the interpolation is inlined into the
//! rasterizer. [`Varyings::write_lanes`]/[`Varyings::read_lanes`] view the same values as a flat
//! slice of `f32` lanes, the form a dynamically typed program (or stream output) uses.
use glam::{Vec2, Vec3, Vec4};

/// `a*b + c` rounded once (the product is exact in f64; the f64 sum is then rounded to
/// f32, which differs from a true fused multiply-add only in rare double-rounding cases).
/// Written this way because `f32::mul_add` is a libm call without the `fma` target feature.
#[inline(always)]
fn fma(a: f32, b: f32, c: f32) -> f32 {
    (a as f64 * b as f64 + c as f64) as f32
}

/// Interpolation qualifier of a varying, as in GLSL (`smooth`, `noperspective`, `flat`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Perspective-correct (the default): linear in eye space.
    Perspective,
    /// Linear in screen space (`#[noperspective]`).
    NoPerspective,
    /// The provoking (first) vertex's value, not interpolated (`#[flat]`).
    Flat,
}

/// Barycentric weights of vertices b and c (vertex a gets `1 - b - c`) at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Weights {
    /// Perspective-correct weights `(b, c)`.
    pub perspective: (f32, f32),
    /// Screen-space (linear) weights `(b, c)`.
    pub linear: (f32, f32),
}

/// A value made of `f32` lanes that the rasterizer can interpolate.
///
/// Implemented for `f32`, `Vec2`, `Vec3`, `Vec4`, `[f32; N]` and `u32`/`i32` (bit-cast lanes,
/// meaningful only with `#[flat]`).
pub trait Lanes: Copy {
    /// Number of `f32` lanes.
    const COUNT: usize;
    /// `a + wb*(b - a) + wc*(c - a)`.
    fn interpolate(a: &Self, b: &Self, c: &Self, w: (f32, f32)) -> Self;
    /// `a + t*(b - a)`.
    fn lerp(a: &Self, b: &Self, t: f32) -> Self;
    /// `self - other` (derivatives).
    fn sub(&self, other: &Self) -> Self;
    /// The plane `a0 + dx*x + dy*y` at (x, y), evaluated as `fma(dy, y, fma(dx, x, a0))`.
    fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self;
    /// Writes the lanes into `out` (`out.len() == COUNT`).
    fn write_lanes(&self, out: &mut [f32]);
    /// Reads the lanes back (`lanes.len() == COUNT`).
    fn read_lanes(lanes: &[f32]) -> Self;
}

impl Lanes for f32 {
    const COUNT: usize = 1;
    #[inline(always)]
    fn interpolate(a: &Self, b: &Self, c: &Self, (wb, wc): (f32, f32)) -> Self {
        a + wb * (b - a) + wc * (c - a)
    }
    #[inline(always)]
    fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self {
        fma(*dy, y, fma(*dx, x, *a0))
    }
    #[inline(always)]
    fn lerp(a: &Self, b: &Self, t: f32) -> Self {
        a + t * (b - a)
    }
    #[inline(always)]
    fn sub(&self, other: &Self) -> Self {
        self - other
    }
    fn write_lanes(&self, out: &mut [f32]) {
        out[0] = *self;
    }
    fn read_lanes(lanes: &[f32]) -> Self {
        lanes[0]
    }
}

macro_rules! vec_lanes {
    ($t:ty, $n:expr, $d:ident, $f:ident) => {
        impl Lanes for $t {
            const COUNT: usize = $n;
            #[inline(always)]
            fn interpolate(a: &Self, b: &Self, c: &Self, (wb, wc): (f32, f32)) -> Self {
                *a + (*b - *a) * wb + (*c - *a) * wc
            }
            #[inline(always)]
            fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self {
                // fma(dy, y, fma(dx, x, a0)) lane-wise, in f64 vectors (see `fma`).
                let t = (dx.$d() * x as f64 + a0.$d()).$f();
                (dy.$d() * y as f64 + t.$d()).$f()
            }
            #[inline(always)]
            fn lerp(a: &Self, b: &Self, t: f32) -> Self {
                *a + (*b - *a) * t
            }
            #[inline(always)]
            fn sub(&self, other: &Self) -> Self {
                *self - *other
            }
            fn write_lanes(&self, out: &mut [f32]) {
                out.copy_from_slice(&self.to_array());
            }
            fn read_lanes(lanes: &[f32]) -> Self {
                <$t>::from_slice(lanes)
            }
        }
    };
}
vec_lanes!(Vec2, 2, as_dvec2, as_vec2);
vec_lanes!(Vec3, 3, as_dvec3, as_vec3);
vec_lanes!(Vec4, 4, as_dvec4, as_vec4);

impl<const N: usize> Lanes for [f32; N] {
    const COUNT: usize = N;
    #[inline(always)]
    fn interpolate(a: &Self, b: &Self, c: &Self, w: (f32, f32)) -> Self {
        std::array::from_fn(|i| <f32 as Lanes>::interpolate(&a[i], &b[i], &c[i], w))
    }
    #[inline(always)]
    fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self {
        std::array::from_fn(|i| fma(dy[i], y, fma(dx[i], x, a0[i])))
    }
    #[inline(always)]
    fn lerp(a: &Self, b: &Self, t: f32) -> Self {
        std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
    }
    #[inline(always)]
    fn sub(&self, other: &Self) -> Self {
        std::array::from_fn(|i| self[i] - other[i])
    }
    fn write_lanes(&self, out: &mut [f32]) {
        out.copy_from_slice(self);
    }
    fn read_lanes(lanes: &[f32]) -> Self {
        std::array::from_fn(|i| lanes[i])
    }
}

/// A [`Lanes`] value of the four lanes of a quad at once, stored by component: what
/// [`Quad::lanes`](crate::Quad::lanes) returns, so that a program shading a whole quad
/// reads its inputs as vectors of four lanes (structure of arrays) without transposing the
/// quad's per-lane varyings.
///
/// Implemented for `f32` (`[f32; 4]`, one value per lane) and `Vec2`, `Vec3`, `Vec4`
/// (`[[f32; 4]; N]`: component k of lane l at `[k][l]`).
pub trait QuadLanes: Lanes {
    /// The four lanes by component.
    type Quad: Copy;
    /// [`Lanes::interpolate`] at four weights `(wb[l], wc[l])`, the same operations in the
    /// same order for each lane.
    fn interpolate_quad(a: &Self, b: &Self, c: &Self, wb: [f32; 4], wc: [f32; 4]) -> Self::Quad;
    /// [`Lanes::plane`] at four points `(x[l], y[l])`, the same operations for each lane.
    fn plane_quad(a0: &Self, dx: &Self, dy: &Self, x: [f32; 4], y: [f32; 4]) -> Self::Quad;
    /// The lanes of four values, by component.
    fn by_component(v: [Self; 4]) -> Self::Quad;
}

impl QuadLanes for f32 {
    type Quad = [f32; 4];
    #[inline(always)]
    fn interpolate_quad(a: &Self, b: &Self, c: &Self, wb: [f32; 4], wc: [f32; 4]) -> [f32; 4] {
        let (db, dc) = (b - a, c - a);
        let mut out = [0.0; 4];
        for l in 0..4 {
            out[l] = a + wb[l] * db + wc[l] * dc;
        }
        out
    }
    #[inline(always)]
    fn plane_quad(a0: &Self, dx: &Self, dy: &Self, x: [f32; 4], y: [f32; 4]) -> [f32; 4] {
        let mut out = [0.0; 4];
        for l in 0..4 {
            out[l] = fma(*dy, y[l], fma(*dx, x[l], *a0));
        }
        out
    }
    #[inline(always)]
    fn by_component(v: [Self; 4]) -> [f32; 4] {
        v
    }
}

macro_rules! vec_quad_lanes {
    ($t:ty, $n:expr) => {
        impl QuadLanes for $t {
            type Quad = [[f32; 4]; $n];
            #[inline(always)]
            fn interpolate_quad(
                a: &Self,
                b: &Self,
                c: &Self,
                wb: [f32; 4],
                wc: [f32; 4],
            ) -> Self::Quad {
                // `*a + (*b - *a) * wb + (*c - *a) * wc` of each lane, component by component.
                let (a, db, dc) = (a.to_array(), (*b - *a).to_array(), (*c - *a).to_array());
                let mut out = [[0.0; 4]; $n];
                for k in 0..$n {
                    for l in 0..4 {
                        out[k][l] = a[k] + db[k] * wb[l] + dc[k] * wc[l];
                    }
                }
                out
            }
            #[inline(always)]
            fn plane_quad(a0: &Self, dx: &Self, dy: &Self, x: [f32; 4], y: [f32; 4]) -> Self::Quad {
                let (a0, dx, dy) = (a0.to_array(), dx.to_array(), dy.to_array());
                let mut out = [[0.0; 4]; $n];
                for k in 0..$n {
                    for l in 0..4 {
                        out[k][l] = fma(dy[k], y[l], fma(dx[k], x[l], a0[k]));
                    }
                }
                out
            }
            #[inline(always)]
            fn by_component(v: [Self; 4]) -> Self::Quad {
                let mut out = [[0.0; 4]; $n];
                for k in 0..$n {
                    for l in 0..4 {
                        out[k][l] = v[l][k];
                    }
                }
                out
            }
        }
    };
}
vec_quad_lanes!(Vec2, 2);
vec_quad_lanes!(Vec3, 3);
vec_quad_lanes!(Vec4, 4);

macro_rules! int_lanes {
    ($t:ty) => {
        /// Integer varyings are carried bit for bit; interpolation keeps vertex a's value,
        /// so they are meaningful with `#[flat]` (as GLSL requires for integers).
        impl Lanes for $t {
            const COUNT: usize = 1;
            #[inline(always)]
            fn interpolate(a: &Self, _: &Self, _: &Self, _: (f32, f32)) -> Self {
                *a
            }
            #[inline(always)]
            fn plane(a0: &Self, _: &Self, _: &Self, _: f32, _: f32) -> Self {
                *a0
            }
            #[inline(always)]
            fn lerp(a: &Self, _: &Self, _: f32) -> Self {
                *a
            }
            #[inline(always)]
            fn sub(&self, other: &Self) -> Self {
                self.wrapping_sub(*other)
            }
            fn write_lanes(&self, out: &mut [f32]) {
                out[0] = f32::from_bits(*self as u32);
            }
            fn read_lanes(lanes: &[f32]) -> Self {
                lanes[0].to_bits() as $t
            }
        }
    };
}
int_lanes!(u32);
int_lanes!(i32);

/// A struct of shader outputs that the rasterizer interpolates. Derive it:
///
/// ```
/// use protok::{Varyings, glam::{Vec2, Vec3}};
/// #[derive(Clone, Copy, Default, Varyings)]
/// struct Out {
///     normal: Vec3,              // perspective-correct
///     #[noperspective] screen: Vec2,
///     #[flat] material: u32,     // from the provoking vertex
/// }
/// assert_eq!(<Out as Varyings>::LANES, 6);
/// ```
pub trait Varyings: Copy + Default + Send + Sync + 'static {
    /// Total number of `f32` lanes.
    const LANES: usize;
    /// The interpolation qualifier and lane count of each field, in order.
    const LAYOUT: &'static [(Interpolation, usize)];
    /// Interpolates at barycentric weights `w` (a is the provoking vertex).
    fn interpolate(a: &Self, b: &Self, c: &Self, w: &Weights) -> Self;
    /// The value at a point cut from the segment a-b (used by clipping): `a + t*(b - a)`
    /// with the clip-space parameter `t` for perspective-correct fields, and the screen-space
    /// parameter `t_screen` for `#[noperspective]` ones, so they stay linear on screen.
    fn lerp(a: &Self, b: &Self, t: f32, t_screen: f32) -> Self;
    /// Copies the `#[flat]` fields from the provoking vertex.
    fn copy_flat(&mut self, provoking: &Self);
    /// Field-wise difference `self - other` (used for derivatives).
    fn difference(&self, other: &Self) -> Self;
    /// Evaluates plane coefficients (value at the origin `a0`, slopes `dx`, `dy`) at (x, y)
    /// field by field ([`Lanes::plane`]); `#[flat]` fields are `a0`'s. Used for primitives
    /// whose vertices have equal 1/w, where every qualifier interpolates linearly.
    fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self;
    /// Writes all lanes in field order (`out.len() == LANES`).
    fn write_lanes(&self, out: &mut [f32]);
    /// Reads all lanes in field order (`lanes.len() == LANES`).
    fn read_lanes(lanes: &[f32]) -> Self;
}

/// No varyings (a depth-only pass, or a constant colour).
impl Varyings for () {
    const LANES: usize = 0;
    const LAYOUT: &'static [(Interpolation, usize)] = &[];
    #[inline(always)]
    fn interpolate(_: &Self, _: &Self, _: &Self, _: &Weights) -> Self {}
    #[inline(always)]
    fn lerp(_: &Self, _: &Self, _: f32, _: f32) -> Self {}
    #[inline(always)]
    fn copy_flat(&mut self, _: &Self) {}
    #[inline(always)]
    fn difference(&self, _: &Self) -> Self {}
    #[inline(always)]
    fn plane(_: &Self, _: &Self, _: &Self, _: f32, _: f32) -> Self {}
    fn write_lanes(&self, _: &mut [f32]) {}
    fn read_lanes(_: &[f32]) -> Self {}
}

macro_rules! plain_varyings {
    ($t:ty) => {
        /// A single perspective-correct value is a varyings struct by itself.
        impl Varyings for $t {
            const LANES: usize = <$t as Lanes>::COUNT;
            const LAYOUT: &'static [(Interpolation, usize)] =
                &[(Interpolation::Perspective, <$t as Lanes>::COUNT)];
            #[inline(always)]
            fn interpolate(a: &Self, b: &Self, c: &Self, w: &Weights) -> Self {
                Lanes::interpolate(a, b, c, w.perspective)
            }
            #[inline(always)]
            fn lerp(a: &Self, b: &Self, t: f32, _: f32) -> Self {
                Lanes::lerp(a, b, t)
            }
            #[inline(always)]
            fn copy_flat(&mut self, _: &Self) {}
            #[inline(always)]
            fn difference(&self, other: &Self) -> Self {
                Lanes::sub(self, other)
            }
            #[inline(always)]
            fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self {
                Lanes::plane(a0, dx, dy, x, y)
            }
            fn write_lanes(&self, out: &mut [f32]) {
                Lanes::write_lanes(self, out)
            }
            fn read_lanes(lanes: &[f32]) -> Self {
                Lanes::read_lanes(lanes)
            }
        }
    };
}
plain_varyings!(f32);
plain_varyings!(Vec2);
plain_varyings!(Vec3);
plain_varyings!(Vec4);
