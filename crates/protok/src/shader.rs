//! Shader programs: the programmable stages as Rust traits.
//!
//! Stage: vertex ([`VertexShader`]) and fragment ([`FragmentShader`]). A program is a Rust
//! value; its fields are its constants (uniforms), set by the application between draws, and
//! the draw call is generic over the program type, so each pipeline is monomorphised and the
//! shader is inlined into the rasterizer's loop.
//!
//! Fragments are shaded in 2x2 quads. A [`Fragment`] sees its own interpolated varyings and,
//! through its quad, those of its three neighbours (helper lanes included), which gives the
//! derivatives `ddx`/`ddy` of any varying or of any value the shader computes from them.
use crate::resources::{
    sampler::{LodRule, Sampler},
    texture::TexelSource,
};
use crate::varyings::{Lanes, QuadLanes, Varyings};
use glam::{Vec2, Vec3, Vec4};

/// Identifiers a vertex shader receives with its vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VertexIds {
    /// The vertex's index in the vertex buffer (index buffer value + base vertex), as
    /// `gl_VertexIndex`.
    pub vertex: u32,
    /// The instance number, from `first_instance` (wrapping past `u32::MAX`), as
    /// `gl_InstanceIndex`.
    pub instance: u32,
}

/// What the vertex stage outputs for one vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VertexOutput<V> {
    /// Clip-space position (`gl_Position`).
    pub position: Vec4,
    /// Values interpolated across the primitive.
    pub varyings: V,
    /// User clip distances (`gl_ClipDistance`); the first `RasterState::clip_distances` are used.
    pub clip_distances: [f32; crate::pipeline::MAX_CLIP_DISTANCES],
}

impl<V> VertexOutput<V> {
    /// An output with no clip distances.
    #[inline(always)]
    pub fn new(position: Vec4, varyings: V) -> Self {
        VertexOutput {
            position,
            varyings,
            clip_distances: [0.0; crate::pipeline::MAX_CLIP_DISTANCES],
        }
    }
}

/// The vertex processor: runs once per vertex, with no access to other vertices.
///
/// ```
/// use protok::{VertexShader, VertexOutput, VertexIds, glam::{Mat4, Vec3, Vec4}};
/// struct Transform { mvp: Mat4 }           // the uniforms are the program's fields
/// impl VertexShader for Transform {
///     type Vertex = Vec3;
///     type Varyings = ();
///     fn shade(&self, p: &Vec3, _: VertexIds) -> VertexOutput<()> {
///         VertexOutput::new(self.mvp * p.extend(1.0), ())
///     }
/// }
/// ```
pub trait VertexShader: Sync {
    /// The vertex struct read from the vertex buffer.
    type Vertex: Copy + Send + Sync;
    /// What is interpolated to the fragment stage.
    type Varyings: Varyings;
    /// Shades one vertex.
    fn shade(&self, vertex: &Self::Vertex, ids: VertexIds) -> VertexOutput<Self::Varyings>;
}

/// What a fragment shader writes: one colour per target, optionally a depth.
pub trait FragmentOutput: Copy {
    /// Number of colour targets written.
    const TARGETS: usize;
    /// The colour for target `i < TARGETS`.
    fn color(&self, i: usize) -> Vec4;
    /// The fragment's depth when the shader writes it (`FragmentShader::WRITES_DEPTH`).
    #[inline(always)]
    fn depth(&self) -> Option<f32> {
        None
    }
}

/// Writes no colour (depth-only passes).
impl FragmentOutput for () {
    const TARGETS: usize = 0;
    #[inline(always)]
    fn color(&self, _: usize) -> Vec4 {
        Vec4::ZERO
    }
}

/// One colour target.
impl FragmentOutput for Vec4 {
    const TARGETS: usize = 1;
    #[inline(always)]
    fn color(&self, _: usize) -> Vec4 {
        *self
    }
}

/// Multiple render targets.
impl<const N: usize> FragmentOutput for [Vec4; N] {
    const TARGETS: usize = N;
    #[inline(always)]
    fn color(&self, i: usize) -> Vec4 {
        self[i]
    }
}

/// Colours plus a depth written by the shader (`gl_FragDepth`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WithDepth<T> {
    /// The colour output(s).
    pub colors: T,
    /// Window-space depth, clamped to the viewport's depth range.
    pub depth: f32,
}

impl<T: FragmentOutput> FragmentOutput for WithDepth<T> {
    const TARGETS: usize = T::TARGETS;
    #[inline(always)]
    fn color(&self, i: usize) -> Vec4 {
        self.colors.color(i)
    }
    #[inline(always)]
    fn depth(&self) -> Option<f32> {
        Some(self.depth)
    }
}

/// The fragment processor: computes the colour(s) of one fragment.
///
/// Returning `None` discards the fragment. A shader that writes depth sets `WRITES_DEPTH`
/// and returns [`WithDepth`]; that turns the early depth test off for its draws.
pub trait FragmentShader: Sync {
    /// The interpolated inputs (the vertex stage's outputs).
    type Varyings: Varyings;
    /// Colours (and depth) written.
    type Output: FragmentOutput;
    /// Whether the output carries a depth (disables early depth tests).
    const WRITES_DEPTH: bool = false;
    /// Whether `shade` may return `None`. `false` lets the merge stage apply stencil
    /// fail/depth-fail operations before shading.
    const MAY_DISCARD: bool = true;
    /// Whether the rasterizer's quads carry [`Quad::source`], what their varyings are
    /// interpolated from, so that [`Quad::lanes`] interpolates a field for the four lanes at
    /// once by component instead of transposing the per-lane varyings.
    const QUAD_SOURCE: bool = false;
    /// Shades one fragment.
    fn shade(&self, frag: &Fragment<Self::Varyings>) -> Option<Self::Output>;
    /// Shades the `live` lanes of a quad (bit i = lane i); `None` for the lanes it discards
    /// and for those not live. The rasterizer calls this once per quad; the default shades
    /// each live lane with [`FragmentShader::shade`]. Programs that execute a whole quad at
    /// once (run-time programs, helper lanes included) override it.
    #[inline(always)]
    fn shade_quad(&self, quad: &Quad<Self::Varyings>, live: u8) -> [Option<Self::Output>; 4] {
        // A plain loop rather than `array::from_fn`: the compiler inlines the program into the
        // rasterizer (and its wide instruction set) instead of calling a closure per lane.
        let mut out = [None; 4];
        if live == 0xF {
            // Every lane live (most quads): the same calls without a test per lane.
            for (l, o) in out.iter_mut().enumerate() {
                *o = self.shade(&Fragment::new(quad, l));
            }
            return out;
        }
        for (l, o) in out.iter_mut().enumerate() {
            if live & (1 << l) != 0 {
                *o = self.shade(&Fragment::new(quad, l));
            }
        }
        out
    }
}

/// The four fragments of a 2x2 quad as the fragment stage sees them. Lane order:
/// 0 = (x, y), 1 = (x+1, y), 2 = (x, y+1), 3 = (x+1, y+1); uncovered lanes are helpers,
/// interpolated (extrapolated) but never written.
#[derive(Clone, Copy, Debug)]
pub struct Quad<'s, V> {
    /// Interpolated varyings per lane.
    pub varyings: [V; 4],
    /// Window depth per lane.
    pub depth: [f32; 4],
    /// Interpolated 1/w per lane (`gl_FragCoord.w`).
    pub inv_w: [f32; 4],
    /// Screen-space (linear) barycentric weights `(b, c)` per lane.
    pub linear: [(f32, f32); 4],
    /// 1/w of the primitive's vertices a, b, c.
    pub vertex_inv_w: [f32; 3],
    /// Pixel of lane 0 (even coordinates).
    pub x: u32,
    /// Pixel row of lane 0.
    pub y: u32,
    /// Covered lanes (bit i = lane i).
    pub coverage: u8,
    /// The framebuffer's origin is its lower-left corner (OpenGL): the quad's first row,
    /// for coarse derivatives, is then the lower one (lanes 2, 3).
    pub lower_left: bool,
    /// Whether the primitive is front-facing.
    pub front_facing: bool,
    /// Index of the primitive in its draw (`gl_PrimitiveID`).
    pub primitive_id: u32,
    /// What the rasterizer interpolated `varyings` from, for [`Quad::lanes`]: given to the
    /// programs that ask for it ([`FragmentShader::QUAD_SOURCE`]); `None` otherwise, and
    /// for a quad built from its varyings alone.
    pub source: Option<QuadSource<'s, V>>,
}

/// What a rasterized quad's varyings were interpolated from, so that [`Quad::lanes`] can
/// interpolate a field for the four lanes at once, by component. It borrows the
/// primitive's varyings (`'s`) rather than copying them into every quad.
#[derive(Clone, Copy, Debug)]
pub struct QuadSource<'s, V> {
    /// The primitive's varyings at its vertices a, b, c, or for a planar primitive its
    /// plane coefficients: the value at the window origin, and the slopes along x and y.
    pub corners: &'s [V; 3],
    /// Whether the varyings are plane equations (the vertices' 1/w are equal).
    pub planar: bool,
    /// The lanes' perspective-correct barycentric weights of vertices b and c, or for a
    /// planar primitive the lanes' window x and y where the planes are evaluated.
    pub at: [[f32; 4]; 2],
}

impl<V: Varyings> Quad<'_, V> {
    /// The four lanes of a perspective-correct (default-qualified) field of the varyings,
    /// stored by component (component k of lane l at `[k][l]`): the values
    /// `field(&self.varyings[l])`, bit for bit, without their per-lane layout. `field`
    /// selects a field (`|v| v.normal`). From the interpolation's source when the quad
    /// has one (the rasterizer's quads), else from `varyings`.
    ///
    /// ```
    /// # use protok::*; use protok::glam::Vec3;
    /// let corners = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.5, 2.0), Vec3::ZERO];
    /// let (wb, wc) = ([0.0, 0.25, 0.5, 0.125], [0.0, 0.5, 0.125, 0.75]);
    /// let quad = Quad {
    ///     varyings: [0, 1, 2, 3].map(|l| {
    ///         let w = Weights { perspective: (wb[l], wc[l]), linear: (0.0, 0.0) };
    ///         Varyings::interpolate(&corners[0], &corners[1], &corners[2], &w)
    ///     }),
    ///     depth: [0.5; 4], inv_w: [1.0; 4], linear: [(0.0, 0.0); 4], vertex_inv_w: [1.0; 3],
    ///     x: 0, y: 0, coverage: 15, lower_left: false, front_facing: true, primitive_id: 0,
    ///     source: Some(QuadSource { corners: &corners, planar: false, at: [wb, wc] }),
    /// };
    /// let lanes = quad.lanes(|v| *v);
    /// for l in 0..4 {
    ///     assert_eq!([lanes[0][l], lanes[1][l], lanes[2][l]], quad.varyings[l].to_array());
    /// }
    /// ```
    #[inline(always)]
    pub fn lanes<T: QuadLanes>(&self, field: impl Fn(&V) -> T) -> T::Quad {
        match &self.source {
            Some(QuadSource {
                corners: [a, b, c],
                planar: false,
                at: [wb, wc],
            }) => T::interpolate_quad(&field(a), &field(b), &field(c), *wb, *wc),
            Some(QuadSource {
                corners: [a0, dx, dy],
                planar: true,
                at: [x, y],
            }) => T::plane_quad(&field(a0), &field(dx), &field(dy), *x, *y),
            None => {
                let v = &self.varyings;
                T::by_component([field(&v[0]), field(&v[1]), field(&v[2]), field(&v[3])])
            }
        }
    }
}

/// One fragment: a lane of a [`Quad`].
#[derive(Clone, Copy, Debug)]
pub struct Fragment<'q, V> {
    quad: &'q Quad<'q, V>,
    lane: usize,
}

impl<'q, V: Varyings> Fragment<'q, V> {
    /// The fragment at `lane` (0..4) of `quad`.
    #[inline(always)]
    pub fn new(quad: &'q Quad<'q, V>, lane: usize) -> Self {
        Fragment { quad, lane }
    }

    /// The quad the fragment belongs to.
    #[inline(always)]
    pub fn quad(&self) -> &'q Quad<'q, V> {
        self.quad
    }

    /// The fragment's lane in its quad (0..4).
    #[inline(always)]
    pub fn lane_index(&self) -> usize {
        self.lane
    }

    /// The interpolated varyings.
    #[inline(always)]
    pub fn varyings(&self) -> &'q V {
        &self.quad.varyings[self.lane]
    }

    /// The pixel (column, row; row 0 at the top).
    #[inline(always)]
    pub fn pixel(&self) -> (u32, u32) {
        (
            self.quad.x + (self.lane as u32 & 1),
            self.quad.y + (self.lane as u32 >> 1),
        )
    }

    /// `gl_FragCoord`: pixel centre x, y, window depth z, and 1/w.
    #[inline(always)]
    pub fn position(&self) -> Vec4 {
        let (x, y) = self.pixel();
        Vec4::new(
            x as f32 + 0.5,
            y as f32 + 0.5,
            self.quad.depth[self.lane],
            self.quad.inv_w[self.lane],
        )
    }

    /// Window-space depth before any shader write.
    #[inline(always)]
    pub fn depth(&self) -> f32 {
        self.quad.depth[self.lane]
    }

    /// Whether the primitive faces the viewer (`gl_FrontFacing`).
    #[inline(always)]
    pub fn front_facing(&self) -> bool {
        self.quad.front_facing
    }

    /// Perspective-correct barycentric coordinates of vertices (a, b, c).
    #[inline(always)]
    pub fn barycentric(&self) -> Vec3 {
        let (lb, lc) = self.quad.linear[self.lane];
        let [_, iwb, iwc] = self.quad.vertex_inv_w;
        let r = 1.0 / self.quad.inv_w[self.lane];
        let (pb, pc) = (lb * iwb * r, lc * iwc * r);
        Vec3::new(1.0 - pb - pc, pb, pc)
    }

    /// Screen-space barycentric coordinates of vertices (a, b, c) (`noperspective`).
    #[inline(always)]
    pub fn barycentric_linear(&self) -> Vec3 {
        let (lb, lc) = self.quad.linear[self.lane];
        Vec3::new(1.0 - lb - lc, lb, lc)
    }

    /// The primitive's index in its draw.
    #[inline(always)]
    pub fn primitive_id(&self) -> u32 {
        self.quad.primitive_id
    }

    /// Whether this lane is covered (always true for lanes the shader is run on).
    #[inline(always)]
    pub fn is_covered(&self) -> bool {
        self.quad.coverage & (1 << self.lane) != 0
    }

    /// The same quad's fragment at another lane.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> Fragment<'q, V> {
        Fragment {
            quad: self.quad,
            lane,
        }
    }

    /// Fine derivative along screen x of a value computed from the fragment:
    /// `f(right neighbour) - f(left neighbour)` in this fragment's quad row.
    #[inline(always)]
    pub fn ddx_of<T: Lanes>(&self, f: impl Fn(&Fragment<'q, V>) -> T) -> T {
        let row = self.lane & 2;
        f(&self.lane(row + 1)).sub(&f(&self.lane(row)))
    }

    /// Fine derivative along screen y (down the image) of a computed value.
    #[inline(always)]
    pub fn ddy_of<T: Lanes>(&self, f: impl Fn(&Fragment<'q, V>) -> T) -> T {
        let col = self.lane & 1;
        f(&self.lane(col + 2)).sub(&f(&self.lane(col)))
    }

    /// Both derivatives `(ddx, ddy)` of a computed value.
    #[inline(always)]
    pub fn derivatives_of<T: Lanes>(&self, f: impl Fn(&Fragment<'q, V>) -> T + Copy) -> (T, T) {
        (self.ddx_of(f), self.ddy_of(f))
    }

    /// Coarse derivatives, one pair per quad as GPUs use for LOD: along x in the quad's first
    /// row, along y (down the image) in its first column. The first row is the top one, or
    /// the bottom one with a lower-left framebuffer origin (as OpenGL's memory order has it).
    #[inline(always)]
    pub fn derivatives_coarse_of<T: Lanes>(
        &self,
        f: impl Fn(&Fragment<'q, V>) -> T + Copy,
    ) -> (T, T) {
        let first = if self.quad.lower_left { 2 } else { 0 };
        let top = f(&self.lane(0));
        let bottom = f(&self.lane(2));
        let row = f(&self.lane(first));
        (f(&self.lane(first + 1)).sub(&row), bottom.sub(&top))
    }

    /// Samples a 2D texture with implicit LOD (GLSL `texture(tex, uv)`). The derivatives of
    /// the coordinates come from the quad, once per quad (coarse), as GPUs and llvmpipe do;
    /// with [`LodRule::Footprint`] λ comes from the longest side of the quad's footprint.
    ///
    /// ```
    /// # use protok::*; use protok::glam::{Vec2, Vec4};
    /// # #[derive(Clone, Copy, Default, Varyings)] struct V { uv: Vec2 }
    /// struct Textured<'a> { tex: &'a Texture, sampler: Sampler }
    /// impl FragmentShader for Textured<'_> {
    ///     type Varyings = V;
    ///     type Output = Vec4;
    ///     fn shade(&self, f: &Fragment<V>) -> Option<Vec4> {
    ///         Some(f.texture(&self.sampler, self.tex, |v| v.uv))
    ///     }
    /// }
    /// ```
    #[inline(always)]
    pub fn texture(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        uv: impl Fn(&V) -> Vec2 + Copy,
    ) -> Vec4 {
        let at = uv(self.varyings());
        match sampler.lod_rule {
            LodRule::Derivatives => {
                let (dx, dy) = self.derivatives_coarse_of(|f| uv(f.varyings()));
                sampler.sample_grad(tex, at, dx, dy)
            }
            LodRule::Footprint => {
                let p: [Vec2; 4] = std::array::from_fn(|l| uv(&self.quad.varyings[l]));
                let sides = [p[1] - p[0], p[3] - p[2], p[2] - p[0], p[3] - p[1]];
                let lambda = sampler.lod_footprint(tex.level_size(0), sides);
                sampler.sample_level(tex, at, lambda)
            }
        }
    }

    /// [`texture`](Self::texture) for all four lanes of this fragment's quad at once: the
    /// same colours, with the quad's (coarse) derivatives and λ computed once instead of once
    /// per lane. For programs that shade a whole quad (`FragmentShader::shade_quad`).
    ///
    /// ```
    /// # use protok::*; use protok::glam::Vec2;
    /// let texels = (0..16 * 16 * 4).map(|i| (i * 37 % 251) as u8).collect();
    /// let mut tex = Texture::new(16, 16, ColorFormat::Rgba8Unorm, texels).unwrap();
    /// tex.generate_mipmaps();
    /// // A quad whose coordinates step 3.3 and 1.7 texels per pixel: between levels 1 and 2.
    /// let at = |x: f32, y: f32| Vec2::new(0.1 + x * 0.21, 0.3 + y * 0.11 + x * 0.02);
    /// let quad = Quad {
    ///     varyings: [at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)],
    ///     depth: [0.5; 4], inv_w: [1.0; 4], linear: [(0.0, 0.0); 4], vertex_inv_w: [1.0; 3],
    ///     x: 0, y: 0, coverage: 15, lower_left: false, front_facing: true, primitive_id: 0,
    ///     source: None,
    /// };
    /// let footprint = Sampler { lod_rule: LodRule::Footprint, ..Sampler::TRILINEAR };
    /// let aniso = Sampler { max_anisotropy: 8.0, ..Sampler::TRILINEAR };
    /// for s in [Sampler::TRILINEAR, footprint, aniso] {
    ///     let all = Fragment::new(&quad, 0).texture_quad(&s, &tex, |uv| *uv);
    ///     for l in 0..4 {
    ///         assert_eq!(all[l], Fragment::new(&quad, l).texture(&s, &tex, |uv| *uv));
    ///     }
    /// }
    /// ```
    #[inline(always)]
    pub fn texture_quad(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        uv: impl Fn(&V) -> Vec2 + Copy,
    ) -> [Vec4; 4] {
        let at: [Vec2; 4] = std::array::from_fn(|l| uv(&self.quad.varyings[l]));
        let lambda = match sampler.lod_rule {
            LodRule::Derivatives => {
                let (dx, dy) = self.derivatives_coarse_of(|f| uv(f.varyings()));
                if sampler.max_anisotropy > 1.0 {
                    return at.map(|p| sampler.sample_grad(tex, p, dx, dy));
                }
                sampler.lod_to_sample(tex.level_size(0), dx, dy)
            }
            LodRule::Footprint => {
                let sides = [at[1] - at[0], at[3] - at[2], at[2] - at[0], at[3] - at[1]];
                sampler.lod_footprint(tex.level_size(0), sides)
            }
        };
        sampler.sample_level_quad(tex, at, lambda)
    }

    /// [`texture_quad`](Self::texture_quad) at the four lanes' coordinates given by
    /// component (`[u, v]`, lane l's at `[u[l], v[l]]`), as [`Quad::lanes`] returns them:
    /// the same colours as `texture_quad` of the same coordinates.
    ///
    /// ```
    /// # use protok::*; use protok::glam::Vec2;
    /// # let texels = (0..16 * 16 * 4).map(|i| (i * 37 % 251) as u8).collect();
    /// # let mut tex = Texture::new(16, 16, ColorFormat::Rgba8Unorm, texels).unwrap();
    /// # tex.generate_mipmaps();
    /// let at = |x: f32, y: f32| Vec2::new(0.1 + x * 0.21, 0.3 + y * 0.11 + x * 0.02);
    /// let quad = Quad {
    ///     varyings: [at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)],
    ///     depth: [0.5; 4], inv_w: [1.0; 4], linear: [(0.0, 0.0); 4], vertex_inv_w: [1.0; 3],
    ///     x: 0, y: 0, coverage: 15, lower_left: true, front_facing: true, primitive_id: 0,
    ///     source: None,
    /// };
    /// let f = Fragment::new(&quad, 0);
    /// let s = Sampler::TRILINEAR;
    /// let lanes = f.texture_quad_at(&s, &tex, quad.lanes(|uv| *uv));
    /// assert_eq!(lanes, f.texture_quad(&s, &tex, |uv| *uv));
    /// ```
    #[inline(always)]
    pub fn texture_quad_at(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        [u, v]: [[f32; 4]; 2],
    ) -> [Vec4; 4] {
        let lane = |l: usize| Vec2::new(u[l], v[l]);
        let at = [lane(0), lane(1), lane(2), lane(3)];
        let lambda = match sampler.lod_rule {
            LodRule::Derivatives => {
                // The coarse derivatives of `derivatives_coarse_of`: along the quad's first
                // row (the lower one with a lower-left origin), and down its left column.
                let first = if self.quad.lower_left { 2 } else { 0 };
                let (dx, dy) = (at[first + 1] - at[first], at[2] - at[0]);
                if sampler.max_anisotropy > 1.0 {
                    return at.map(|p| sampler.sample_grad(tex, p, dx, dy));
                }
                sampler.lod_to_sample(tex.level_size(0), dx, dy)
            }
            LodRule::Footprint => {
                let sides = [at[1] - at[0], at[3] - at[2], at[2] - at[0], at[3] - at[1]];
                sampler.lod_footprint(tex.level_size(0), sides)
            }
        };
        sampler.sample_level_quad(tex, at, lambda)
    }

    /// Projective sampling (`textureProj(tex, stq)`): samples at `(s, t) / q`, with the
    /// derivatives of the projected coordinates.
    #[inline(always)]
    pub fn texture_proj(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        stq: impl Fn(&V) -> Vec3 + Copy,
    ) -> Vec4 {
        let project = move |v: &V| {
            let p = stq(v);
            Vec2::new(p.x, p.y) / p.z
        };
        self.texture(sampler, tex, project)
    }

    /// Samples a cube map in the direction `dir` computes (`texture(samplerCube, dir)`).
    #[inline(always)]
    pub fn texture_cube(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        dir: impl Fn(&V) -> Vec3 + Copy,
    ) -> Vec4 {
        let (dx, dy) = self.derivatives_coarse_of(|f| dir(f.varyings()));
        sampler.sample_cube_grad(tex, dir(self.varyings()), dx, dy)
    }

    /// Samples a 3D texture (`texture(sampler3D, uvw)`), e.g. a flipbook with w = time.
    #[inline(always)]
    pub fn texture_3d(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        uvw: impl Fn(&V) -> Vec3 + Copy,
    ) -> Vec4 {
        let (dx, dy) = self.derivatives_coarse_of(|f| uvw(f.varyings()));
        sampler.sample_3d_grad(tex, uvw(self.varyings()), dx, dy)
    }

    /// Samples layer `layer` of a 2D array texture.
    #[inline(always)]
    pub fn texture_array(
        &self,
        sampler: &Sampler,
        tex: &impl TexelSource,
        uv: impl Fn(&V) -> Vec2 + Copy,
        layer: f32,
    ) -> Vec4 {
        let (dx, dy) = self.derivatives_coarse_of(|f| uv(f.varyings()));
        sampler.sample_array_grad(tex, uv(self.varyings()), layer, dx, dy)
    }

    /// Fine derivative along x of every varying.
    #[inline(always)]
    pub fn ddx(&self) -> V {
        let row = self.lane & 2;
        self.quad.varyings[row + 1].difference(&self.quad.varyings[row])
    }

    /// Fine derivative along y of every varying.
    #[inline(always)]
    pub fn ddy(&self) -> V {
        let col = self.lane & 1;
        self.quad.varyings[col + 2].difference(&self.quad.varyings[col])
    }
}

/// A fragment shader that writes nothing: depth-only passes (shadow maps, depth pre-passes).
#[derive(Clone, Copy, Debug)]
pub struct DepthOnly<V>(std::marker::PhantomData<fn() -> V>);

impl<V> Default for DepthOnly<V> {
    fn default() -> Self {
        DepthOnly(std::marker::PhantomData)
    }
}

impl<V: Varyings> FragmentShader for DepthOnly<V> {
    type Varyings = V;
    type Output = ();
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, _: &Fragment<V>) -> Option<()> {
        Some(())
    }
}
