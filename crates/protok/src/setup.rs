//! Primitive setup and binning: window coordinates, fixed-point edge functions, culling,
//! depth bias, polygon mode, and the screen tiles each primitive touches.
//!
//! Stage: after clipping, before rasterization. Vertices are snapped to a grid of
//! 1/[`SUBPIXEL`] pixel; every edge function is then exact 64-bit integer arithmetic, which is
//! what makes shared edges watertight: a pixel centre on an edge shared by two triangles is
//! owned by exactly one of them (the top-left rule, as in Direct3D 10 and Vulkan).
//! Lines become parallelograms and points squares, so one rasterizer serves all primitives.
use crate::clip::ClipVertex;
use crate::pipeline::{
    ClipDepth, CullMode, DepthBias, FillRule, FrontFace, PolygonMode, RasterState, Viewport,
};
use crate::resources::format::DepthFormat;
use crate::resources::target::{TileGrid, TILE_SHIFT, TILE_SIZE};
use crate::varyings::{Varyings, Weights};
use glam::Vec4;

/// Sub-pixel bits of the rasterizer's fixed-point grid.
pub const SUBPIXEL_BITS: u32 = 8;
/// Sub-pixel steps per pixel (256).
pub const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = SUBPIXEL / 2;

/// The largest point size and line width in pixels; larger values are clamped.
pub const MAX_POINT_SIZE: f32 = 4096.0;

/// `x` clamped to `[0, MAX_POINT_SIZE]`, NaN to 0.
fn clamp_size(x: f32) -> f32 {
    if x > 0.0 {
        x.min(MAX_POINT_SIZE)
    } else {
        0.0
    }
}

/// A vertex in window coordinates (after the perspective divide and the viewport).
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowVertex<V> {
    /// Pixels from the left.
    pub x: f32,
    /// Pixels from the top.
    pub y: f32,
    /// Window depth.
    pub z: f32,
    /// 1 / clip w.
    pub inv_w: f32,
    /// Varyings.
    pub var: V,
}

impl<V> WindowVertex<V> {
    /// The vertex at window position `(x, y, z, 1/w)` (see [`SetupState::window_position`])
    /// with varyings `var`.
    #[inline(always)]
    pub fn at(p: Vec4, var: V) -> Self {
        WindowVertex {
            x: p.x,
            y: p.y,
            z: p.z,
            inv_w: p.w,
            var,
        }
    }
}

/// One term `p.x*q.y - q.x*p.y` of the shoelace sum (twice the signed area) over the edge
/// from `p` to `q`, in f64: the products of f32 values are exact there.
#[inline(always)]
fn shoelace_term(p: (f32, f32), q: (f32, f32)) -> f64 {
    p.0 as f64 * q.1 as f64 - q.0 as f64 * p.1 as f64
}

/// Twice the signed area of the triangle at window positions `a`, `b`, `c` (x, y of each):
/// the same sum, in the same order, as [`SetupState::polygon`]'s over three vertices, so
/// the same facing decision.
#[inline(always)]
pub(crate) fn triangle_area(a: Vec4, b: Vec4, c: Vec4) -> f64 {
    let mut area = 0.0f64;
    for (p, q) in [(a, b), (b, c), (c, a)] {
        area += shoelace_term((p.x, p.y), (q.x, q.y));
    }
    area
}

/// An edge function `E(X, Y) = a*X + b*Y + c` over sub-pixel coordinates; a sample is inside
/// when `E >= min` (`min` is 0 on top and left edges, 1 elsewhere: the top-left rule).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Edge {
    /// Coefficient of X.
    pub a: i64,
    /// Coefficient of Y.
    pub b: i64,
    /// Constant.
    pub c: i64,
    /// Smallest inside value.
    pub min: i64,
}

impl Edge {
    /// The edge from `p` to `q` (sub-pixel coordinates) of a triangle with positive area.
    #[inline]
    fn new(p: (i64, i64), q: (i64, i64), rule: FillRule) -> Edge {
        let a = p.1 - q.1;
        let b = q.0 - p.0;
        let c = -(a * p.0 + b * p.1);
        // Top edge: horizontal with the interior below; left edge: going up the screen
        // (y decreasing) with this orientation. Top-left rule, Direct3D 10 / Vulkan.
        let dy = q.1 - p.1;
        let dx = q.0 - p.0;
        // With the lower-left origin the horizontal case flips: the edge below the interior.
        let top_left = match rule {
            FillRule::TopLeft => dy < 0 || (dy == 0 && dx > 0),
            FillRule::BottomLeft => dy < 0 || (dy == 0 && dx < 0),
        };
        Edge {
            a,
            b,
            c,
            min: if top_left { 0 } else { 1 },
        }
    }

    /// E at the centre of pixel (x, y).
    #[inline(always)]
    pub fn at_pixel(&self, x: i32, y: i32) -> i64 {
        self.a * (x as i64 * SUBPIXEL + HALF) + self.b * (y as i64 * SUBPIXEL + HALF) + self.c
    }
}

/// A primitive ready for rasterization: a triangle with positive area in sub-pixel space.
#[derive(Clone, Copy, Debug)]
pub struct RasterPrim<V> {
    /// Edges a->b, b->c, c->a.
    pub edges: [Edge; 3],
    /// Pixel bounds `[x0, y0, x1, y1)` clipped to viewport, scissor and target.
    pub bbox: [i32; 4],
    /// `1 / (2 * area)` in sub-pixel units: E / (2 area) is a barycentric weight.
    pub inv_area: f32,
    /// Window depth at a, b, c (bias included).
    pub z: [f32; 3],
    /// Change of the screen-space weight of b per pixel step in x and y.
    pub lb_step: [f32; 2],
    /// Change of the screen-space weight of c per pixel step in x and y.
    pub lc_step: [f32; 2],
    /// 1/w at a, b, c.
    pub inv_w: [f32; 3],
    /// Varyings at a (the provoking vertex), b, c; or, with `planar`, their plane
    /// coefficients (value at the window origin, d/dx, d/dy): see [`plane_coefficients`].
    pub var: [V; 3],
    /// The vertices have equal 1/w (perspective correction is the identity) and `var`
    /// holds plane coefficients; otherwise interpolation is perspective-correct
    /// barycentric.
    pub planar: bool,
    /// Front-facing (always true for lines and points).
    pub front: bool,
    /// Triangle (false: a line or point expanded to triangles; it uses front stencil state).
    pub is_triangle: bool,
    /// Index of the primitive in its draw.
    pub prim_id: u32,
}

/// Per-draw setup parameters.
#[derive(Clone, Copy, Debug)]
pub struct SetupState {
    sx: f32,
    ox: f32,
    sy: f32,
    oy: f32,
    min_depth: f32,
    max_depth: f32,
    clip_depth: ClipDepth,
    /// Pixel rectangle drawable: viewport ∩ scissor ∩ target, `[x0, y0, x1, y1)`.
    pub rect: [i32; 4],
    cull: CullMode,
    front_face: FrontFace,
    polygon_mode: PolygonMode,
    bias: DepthBias,
    depth_format: Option<DepthFormat>,
    line_width: f32,
    point_size: f32,
    fill_rule: FillRule,
    /// Framebuffer height with the lower-left origin (`FillRule::BottomLeft`): plane
    /// equations then use window y pointing up (y = height - row).
    fb_height: Option<f32>,
}

impl SetupState {
    /// Builds the setup state of a draw.
    pub fn new(
        vp: &Viewport,
        rect: [i32; 4],
        raster: &RasterState,
        depth_format: Option<DepthFormat>,
    ) -> Self {
        SetupState {
            sx: vp.width * 0.5,
            ox: vp.x + vp.width * 0.5,
            sy: vp.height * 0.5,
            oy: vp.y + vp.height * 0.5,
            min_depth: vp.min_depth,
            max_depth: vp.max_depth,
            clip_depth: raster.clip_depth,
            rect,
            cull: raster.cull,
            front_face: raster.front_face,
            polygon_mode: raster.polygon_mode,
            bias: raster.depth_bias,
            depth_format,
            // Clamped to the supported range (NaN becomes 0), as a GPU's lineWidthRange and
            // pointSizeRange do; this also keeps the fixed-point setup inside its range.
            line_width: clamp_size(raster.line_width),
            point_size: clamp_size(raster.point_size),
            fill_rule: raster.fill_rule,
            fb_height: None,
        }
    }

    /// Sets the framebuffer height, used with a lower-left origin.
    pub fn with_framebuffer_height(mut self, height: u32) -> Self {
        if self.fill_rule == FillRule::BottomLeft {
            self.fb_height = Some(height as f32);
        }
        self
    }

    /// Perspective divide and viewport transform (y grows down the image).
    #[inline]
    pub fn to_window<V: Copy, const D: usize>(&self, v: &ClipVertex<V, D>) -> WindowVertex<V> {
        WindowVertex::at(self.window_position(v.pos), v.var)
    }

    /// The window position `(x, y, z, 1/w)` of clip-space position `pos`: its perspective
    /// divide and viewport transform, as [`to_window`](Self::to_window) computes it.
    ///
    /// ```
    /// use protok::glam::Vec4;
    /// use protok::setup::SetupState;
    /// use protok::{RasterState, Viewport};
    ///
    /// let s = SetupState::new(&Viewport::full(100, 50), [0, 0, 100, 50], &RasterState::default(), None);
    /// // The clip-space centre at w = 2: the viewport's centre, depth z/w, 1/w = 0.5; the
    /// // top right corner of the near plane at w = 1 (y grows down the image).
    /// let at = |x, y, z, w| s.window_position(Vec4::new(x, y, z, w));
    /// assert_eq!(at(0.0, 0.0, 1.0, 2.0), Vec4::new(50.0, 25.0, 0.5, 0.5));
    /// assert_eq!(at(1.0, 1.0, 0.0, 1.0), Vec4::new(100.0, 0.0, 0.0, 1.0));
    /// ```
    #[inline(always)]
    pub fn window_position(&self, pos: Vec4) -> Vec4 {
        let iw = 1.0 / pos.w;
        let xn = pos.x * iw;
        let yn = pos.y * iw;
        let zn = pos.z * iw;
        let z01 = match self.clip_depth {
            ClipDepth::ZeroToOne => zn,
            ClipDepth::NegativeOneToOne => zn * 0.5 + 0.5,
        };
        Vec4::new(
            self.ox + xn * self.sx,
            self.oy - yn * self.sy,
            self.min_depth + z01 * (self.max_depth - self.min_depth),
            iw,
        )
    }

    /// Sets up a clipped polygon (a convex fan, 3 or more vertices) as triangles, lines or
    /// points according to the polygon mode, after culling.
    // Inlined into the front end's loop: there the window vertices of an unclipped triangle
    // are still in registers. Called, the orientation loop loaded each vertex's (x, y) as
    // one 8-byte word from two 4-byte stores just made (a store-forwarding stall: 72% of
    // `polygon`, ~14% of tris at 1 thread).
    #[inline(always)]
    pub fn polygon<V: Varyings>(
        &self,
        poly: &[WindowVertex<V>],
        prim_id: u32,
        out: &mut Vec<RasterPrim<V>>,
    ) {
        if poly.len() < 3 {
            return;
        }
        // Orientation of the whole polygon (all fan triangles share it): shoelace formula.
        // (The next vertex without `%`: a division per edge was a visible part of setup.)
        let mut area = 0.0f64;
        for (i, p) in poly.iter().enumerate() {
            let q = poly.get(i + 1).unwrap_or(&poly[0]);
            area += shoelace_term((p.x, p.y), (q.x, q.y));
        }
        if let Some(front) = self.drawn_facing(area) {
            self.polygon_facing(poly, front, prim_id, out);
        }
    }

    /// The facing of a polygon of twice the signed area `area` (the shoelace sum of
    /// [`polygon`](Self::polygon) over window positions): `Some(front)` when it is drawn,
    /// `None` when it has no area, a non-finite one, or its facing is culled.
    #[inline(always)]
    pub(crate) fn drawn_facing(&self, area: f64) -> Option<bool> {
        if area == 0.0 || !area.is_finite() {
            return None;
        }
        // y grows downward: a positive shoelace area is clockwise on screen.
        let ccw_on_screen = area < 0.0;
        let front = ccw_on_screen == (self.front_face == FrontFace::Ccw);
        let culled = match self.cull {
            CullMode::None => false,
            CullMode::Front => front,
            CullMode::Back => !front,
            CullMode::FrontAndBack => true,
        };
        (!culled).then_some(front)
    }

    /// [`polygon`](Self::polygon) after its orientation test: sets up the polygon with
    /// facing `front` (from [`drawn_facing`](Self::drawn_facing)) by the polygon mode.
    #[inline(always)]
    pub(crate) fn polygon_facing<V: Varyings>(
        &self,
        poly: &[WindowVertex<V>],
        front: bool,
        prim_id: u32,
        out: &mut Vec<RasterPrim<V>>,
    ) {
        match self.polygon_mode {
            PolygonMode::Fill => {
                for i in 1..poly.len() - 1 {
                    self.triangle(
                        [&poly[0], &poly[i], &poly[i + 1]],
                        front,
                        true,
                        prim_id,
                        out,
                    );
                }
            }
            PolygonMode::Line => {
                for i in 0..poly.len() {
                    self.line(&poly[i], &poly[(i + 1) % poly.len()], front, prim_id, out);
                }
            }
            PolygonMode::Point => {
                for v in poly {
                    self.point(v, front, prim_id, out);
                }
            }
        }
    }

    /// Sets up one filled triangle (no culling: the caller decided the facing).
    pub fn triangle<V: Varyings>(
        &self,
        v: [&WindowVertex<V>; 3],
        front: bool,
        is_triangle: bool,
        prim_id: u32,
        out: &mut Vec<RasterPrim<V>>,
    ) {
        // Round to the nearest sub-pixel, halves away from zero (no libm call).
        let round = |v: f32| (v + 0.5f32.copysign(v)) as i64;
        let snap =
            |w: &WindowVertex<V>| (round(w.x * SUBPIXEL as f32), round(w.y * SUBPIXEL as f32));
        let (pa, mut pb, mut pc) = (snap(v[0]), snap(v[1]), snap(v[2]));
        let mut area2 = (pb.0 - pa.0) * (pc.1 - pa.1) - (pb.1 - pa.1) * (pc.0 - pa.0);
        if area2 == 0 {
            return;
        }
        // Plane equations, from the vertices in the order llvmpipe's setup uses: its
        // triangle is counter-clockwise in its own orientation test, got by swapping the
        // first two vertices (the sign of that test is area2's with a lower-left origin,
        // its opposite otherwise).
        let swap01 = if self.fb_height.is_some() {
            area2 < 0
        } else {
            area2 > 0
        };
        let affine = V::LANES > 0 && v[0].inv_w == v[1].inv_w && v[0].inv_w == v[2].inv_w;
        let plane = match (affine, swap01) {
            (false, _) => None,
            (true, true) => Some(plane_coefficients([v[1], v[0], v[2]], v[0], self.fb_height)),
            (true, false) => Some(plane_coefficients([v[0], v[1], v[2]], v[0], self.fb_height)),
        };
        let (a, mut b, mut c) = (v[0], v[1], v[2]);
        if area2 < 0 {
            std::mem::swap(&mut pb, &mut pc);
            std::mem::swap(&mut b, &mut c);
            area2 = -area2;
        }
        let minx = pa.0.min(pb.0).min(pc.0);
        let maxx = pa.0.max(pb.0).max(pc.0);
        let miny = pa.1.min(pb.1).min(pc.1);
        let maxy = pa.1.max(pb.1).max(pc.1);
        // Pixels whose centres can be inside: centre X = x*256 + 128.
        let bbox = [
            ((minx - HALF).div_euclid(SUBPIXEL) as i32).max(self.rect[0]),
            ((miny - HALF).div_euclid(SUBPIXEL) as i32).max(self.rect[1]),
            ((maxx - HALF).div_euclid(SUBPIXEL) as i32 + 1).min(self.rect[2]),
            ((maxy - HALF).div_euclid(SUBPIXEL) as i32 + 1).min(self.rect[3]),
        ];
        if bbox[0] >= bbox[2] || bbox[1] >= bbox[3] {
            return;
        }
        let mut z = [a.z, b.z, c.z];
        if is_triangle && self.polygon_mode == PolygonMode::Fill {
            let bias = self.depth_bias(a, b, c);
            if bias != 0.0 {
                for zi in z.iter_mut() {
                    *zi += bias;
                }
            }
        }
        let edges = [
            Edge::new(pa, pb, self.fill_rule),
            Edge::new(pb, pc, self.fill_rule),
            Edge::new(pc, pa, self.fill_rule),
        ];
        let inv = 1.0 / area2 as f64;
        let step = |e: &Edge| {
            [
                (e.a as f64 * SUBPIXEL as f64 * inv) as f32,
                (e.b as f64 * SUBPIXEL as f64 * inv) as f32,
            ]
        };
        out.push(RasterPrim {
            lb_step: step(&edges[2]),
            lc_step: step(&edges[0]),
            edges,
            bbox,
            inv_area: inv as f32,
            z,
            inv_w: [a.inv_w, b.inv_w, c.inv_w],
            var: plane.unwrap_or([a.var, b.var, c.var]),
            planar: plane.is_some(),
            front,
            is_triangle,
            prim_id,
        });
    }

    /// `constant * r + slope * max(|dz/dx|, |dz/dy|)`, clamped (Vulkan depth bias).
    fn depth_bias<V>(&self, a: &WindowVertex<V>, b: &WindowVertex<V>, c: &WindowVertex<V>) -> f32 {
        let DepthBias {
            constant,
            slope,
            clamp,
        } = self.bias;
        if constant == 0.0 && slope == 0.0 {
            return 0.0;
        }
        let (x1, y1, z1) = (b.x - a.x, b.y - a.y, b.z - a.z);
        let (x2, y2, z2) = (c.x - a.x, c.y - a.y, c.z - a.z);
        let det = x1 * y2 - x2 * y1;
        let m = if det != 0.0 {
            let dzdx = (z1 * y2 - z2 * y1) / det;
            let dzdy = (x1 * z2 - x2 * z1) / det;
            dzdx.abs().max(dzdy.abs())
        } else {
            0.0
        };
        let r = self
            .depth_format
            .map(|f| f.bias_unit(a.z.abs().max(b.z.abs()).max(c.z.abs())))
            .unwrap_or(1.0 / 16_777_216.0);
        let mut bias = constant * r + slope * m;
        if clamp > 0.0 {
            bias = bias.min(clamp);
        } else if clamp < 0.0 {
            bias = bias.max(clamp);
        }
        if bias.is_finite() {
            bias
        } else {
            0.0
        }
    }

    /// Sets up a line of `line_width` pixels as a parallelogram: extended along the minor
    /// axis by half the width on each side (Vulkan's non-strict lines; for width 1 the same
    /// pixels as the diamond-exit rule in almost all cases).
    pub fn line<V: Varyings>(
        &self,
        a: &WindowVertex<V>,
        b: &WindowVertex<V>,
        front: bool,
        prim_id: u32,
        out: &mut Vec<RasterPrim<V>>,
    ) {
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        if dx == 0.0 && dy == 0.0 || !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let h = self.line_width * 0.5;
        let (ox, oy) = if dx.abs() >= dy.abs() {
            (0.0, h)
        } else {
            (h, 0.0)
        };
        let off = |v: &WindowVertex<V>, s: f32| WindowVertex {
            x: v.x + ox * s,
            y: v.y + oy * s,
            ..*v
        };
        let (a0, a1, b0, b1) = (off(a, -1.0), off(a, 1.0), off(b, -1.0), off(b, 1.0));
        // b0/b1 carry b's varyings, a0/a1 a's: interpolation runs along the line.
        self.triangle([&a0, &b0, &b1], front, false, prim_id, out);
        self.triangle([&a0, &b1, &a1], front, false, prim_id, out);
    }

    /// Sets up a point of `point_size` pixels as a square centred on the vertex.
    pub fn point<V: Varyings>(
        &self,
        p: &WindowVertex<V>,
        front: bool,
        prim_id: u32,
        out: &mut Vec<RasterPrim<V>>,
    ) {
        let h = self.point_size * 0.5;
        let corner = |sx: f32, sy: f32| WindowVertex {
            x: p.x + h * sx,
            y: p.y + h * sy,
            ..*p
        };
        let (tl, tr, bl, br) = (
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(-1.0, 1.0),
            corner(1.0, 1.0),
        );
        self.triangle([&tl, &tr, &bl], front, false, prim_id, out);
        self.triangle([&bl, &tr, &br], front, false, prim_id, out);
    }
}

/// Plane coefficients `(a0, dadx, dady)` of every varying, with the value `a0` at the
/// window origin and pixel centres at integer + 0.5: the value at pixel (x, y) is
/// `fma(dady, y, fma(dadx, x, a0))`. Computed in f32 from the float window positions with
/// vertex p[0] as the reference, in the operation order of llvmpipe's triangle setup
/// (lp_state_setup.c: init_args, calc_coef4), so that sample points that fall on texel
/// boundaries resolve the same way. Only for primitives with equal 1/w at their vertices
/// (llvmpipe's planes of value/w times w then reduce to these); flat fields keep the
/// provoking vertex's value.
fn plane_coefficients<V: Varyings>(
    p: [&WindowVertex<V>; 3],
    provoking: &WindowVertex<V>,
    fb_height: Option<f32>,
) -> [V; 3] {
    let y = |w: &WindowVertex<V>| match fb_height {
        Some(h) => h - w.y,
        None => w.y,
    };
    let (x0, y0) = (p[0].x, y(p[0]));
    let (x1, y1) = (p[1].x, y(p[1]));
    let (x2, y2) = (p[2].x, y(p[2]));
    let x0c = x0 - 0.5;
    let y0c = y0 - 0.5;
    let (dx01, dy01) = (x0 - x1, y0 - y1);
    let (dx20, dy20) = (x2 - x0, y2 - y0);
    let e = dx01 * dy20;
    let f = dy01 * dx20;
    let mut ooa = 1.0 / (e - f);
    if !ooa.is_finite() {
        ooa = 0.0;
    }
    let (dx20o, dy20o) = (dx20 * ooa, dy20 * ooa);
    let (dx01o, dy01o) = (dx01 * ooa, dy01 * ooa);
    // On whole varyings structs: interpolate from zero is `b*wb + c*wc`, evaluated in the
    // same order as llvmpipe's f32 expressions (x - y as x + (-y), exact).
    let zero = V::default();
    let w = |wb: f32, wc: f32| Weights {
        perspective: (wb, wc),
        linear: (wb, wc),
    };
    let (a0, a1, a2) = (&p[0].var, &p[1].var, &p[2].var);
    let da01 = a0.difference(a1);
    let da20 = a2.difference(a0);
    let dadx = V::interpolate(&zero, &da01, &da20, &w(dy20o, -dy01o));
    let dady = V::interpolate(&zero, &da20, &da01, &w(dx01o, -dx20o));
    let mut at0 = a0.difference(&V::interpolate(&zero, &dadx, &dady, &w(x0c, y0c)));
    at0.copy_flat(&provoking.var);
    [at0, dadx, dady]
}

/// Adds `(tile, prim)` entries for every tile a primitive may cover. Tiles that lie wholly
/// outside one of the edges are skipped (the corner test of a 64x64 block).
pub fn bin<V>(prim: &RasterPrim<V>, index: u32, grid: &TileGrid, bins: &mut Vec<(u32, u32)>) {
    let tx0 = (prim.bbox[0] >> TILE_SHIFT) as u32;
    let ty0 = (prim.bbox[1] >> TILE_SHIFT) as u32;
    let tx1 = ((prim.bbox[2] - 1) >> TILE_SHIFT) as u32;
    let ty1 = ((prim.bbox[3] - 1) >> TILE_SHIFT) as u32;
    let single = tx0 == tx1 && ty0 == ty1;
    for ty in ty0..=ty1 {
        for tx in tx0..=tx1 {
            if !single
                && block_outside(
                    &prim.edges,
                    (tx * TILE_SIZE) as i32,
                    (ty * TILE_SIZE) as i32,
                    TILE_SIZE as i32,
                )
            {
                continue;
            }
            bins.push((ty * grid.tiles_x + tx, index));
        }
    }
}

/// Whether the `size`x`size` block of pixels at (x, y) lies wholly outside one of the edges
/// (tested at the block corner where each edge function is largest).
#[inline(always)]
pub fn block_outside(edges: &[Edge; 3], x: i32, y: i32, size: i32) -> bool {
    let span = (size - 1) as i64 * SUBPIXEL;
    edges.iter().any(|e| {
        let v = e.at_pixel(x, y) + e.a.max(0) * span + e.b.max(0) * span;
        v < e.min
    })
}

/// Whether the block lies wholly inside all edges (tested at the smallest corners).
#[inline(always)]
pub fn block_inside(edges: &[Edge; 3], x: i32, y: i32, size: i32) -> bool {
    let span = (size - 1) as i64 * SUBPIXEL;
    edges.iter().all(|e| {
        let v = e.at_pixel(x, y) + e.a.min(0) * span + e.b.min(0) * span;
        v >= e.min
    })
}
