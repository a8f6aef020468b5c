//! Pipeline state: everything fixed-function a draw call is configured with.
//!
//! Stage: state objects for input assembly, rasterization, depth-stencil and blending
//! (the "configurable, not programmable" parts of the pipeline). A [`Pipeline`] is plain data,
//! validated once per draw and then read by the hot loops.
use glam::Vec4;

/// How vertices form primitives (input assembly).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Topology {
    /// Every vertex is a point.
    PointList,
    /// Pairs of vertices are lines.
    LineList,
    /// Each vertex after the first ends a line from the previous one.
    LineStrip,
    /// Triples of vertices are triangles.
    #[default]
    TriangleList,
    /// Each vertex after the second ends a triangle with the previous two (alternating winding
    /// is corrected, so all triangles keep the strip's orientation).
    TriangleStrip,
    /// Each vertex after the second ends a triangle with the first and the previous one.
    TriangleFan,
    /// Lines of 4 vertices: adjacent, start, end, adjacent.
    LineListWithAdjacency,
    /// A line strip with one adjacent vertex at each end.
    LineStripWithAdjacency,
    /// Triangles of 6 vertices: 0, 2, 4 are the triangle, 1, 3, 5 the adjacent vertices.
    TriangleListWithAdjacency,
    /// A triangle strip with adjacency (even vertices form the strip).
    TriangleStripWithAdjacency,
}

impl Topology {
    /// The kind of primitive this topology assembles.
    pub fn primitive(self) -> PrimitiveKind {
        match self {
            Topology::PointList => PrimitiveKind::Point,
            Topology::LineList
            | Topology::LineStrip
            | Topology::LineListWithAdjacency
            | Topology::LineStripWithAdjacency => PrimitiveKind::Line,
            _ => PrimitiveKind::Triangle,
        }
    }

    /// Whether primitive restart applies (strips and fans).
    pub fn is_strip(self) -> bool {
        matches!(
            self,
            Topology::LineStrip
                | Topology::TriangleStrip
                | Topology::TriangleFan
                | Topology::LineStripWithAdjacency
                | Topology::TriangleStripWithAdjacency
        )
    }
}

/// Points, lines or triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrimitiveKind {
    /// A point.
    Point,
    /// A line segment.
    Line,
    /// A triangle.
    Triangle,
}

/// Which faces are discarded before rasterization.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CullMode {
    /// Draw both faces.
    #[default]
    None,
    /// Discard front faces.
    Front,
    /// Discard back faces.
    Back,
    /// Discard all triangles (lines and points still draw).
    FrontAndBack,
}

/// The winding that makes a triangle front-facing, as seen on the screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FrontFace {
    /// Counter-clockwise on screen is front (OpenGL's and Vulkan's default).
    #[default]
    Ccw,
    /// Clockwise on screen is front (set while drawing a mirror's reflection).
    Cw,
}

/// How triangles are filled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PolygonMode {
    /// Filled triangles.
    #[default]
    Fill,
    /// Edges only (wireframe), drawn as lines of `line_width`.
    Line,
    /// Vertices only, drawn as points of `point_size`.
    Point,
}

/// The range of clip-space z that maps to the depth range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ClipDepth {
    /// `0 <= z <= w` (Vulkan, Direct3D, wgpu, glam's `perspective_rh`).
    #[default]
    ZeroToOne,
    /// `-w <= z <= w` (OpenGL, glam's `perspective_rh_gl`); window z = 0.5 z_ndc + 0.5.
    NegativeOneToOne,
}

/// Which pixel centres on an edge a triangle owns, so that triangles sharing an edge never
/// both cover (or both miss) a pixel centre lying exactly on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FillRule {
    /// The top-left rule of Direct3D and Vulkan in image space (row 0 at the top): centres
    /// on a left edge, or on a horizontal edge above the interior, are inside.
    #[default]
    TopLeft,
    /// The same rule applied to a framebuffer whose row 0 is the bottom of the image, as
    /// OpenGL's lower-left origin does (what llvmpipe renders): seen in the picture, left
    /// edges and horizontal edges *below* the interior are inside.
    BottomLeft,
}

/// Depth bias (polygon offset): `constant * r + slope * max(|dz/dx|, |dz/dy|)`, clamped.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DepthBias {
    /// Multiple of the format's minimum resolvable difference `r`.
    pub constant: f32,
    /// Multiple of the primitive's largest depth slope.
    pub slope: f32,
    /// Largest magnitude of the bias (0 = no clamp).
    pub clamp: f32,
}

/// Rasterizer state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterState {
    /// Face culling.
    pub cull: CullMode,
    /// Which winding is front-facing.
    pub front_face: FrontFace,
    /// Fill, wireframe or points.
    pub polygon_mode: PolygonMode,
    /// Clamp depth instead of clipping against the near and far planes.
    pub depth_clamp: bool,
    /// Depth bias for triangles.
    pub depth_bias: DepthBias,
    /// Width of lines in pixels.
    pub line_width: f32,
    /// Side of points in pixels.
    pub point_size: f32,
    /// Number of user clip distances the vertex stage writes (0..=8); a primitive is clipped
    /// where an interpolated distance is negative.
    pub clip_distances: u8,
    /// Clip-space depth convention.
    pub clip_depth: ClipDepth,
    /// Ownership of pixel centres on edges.
    pub fill_rule: FillRule,
}

impl Default for RasterState {
    fn default() -> Self {
        RasterState {
            cull: CullMode::None,
            front_face: FrontFace::Ccw,
            polygon_mode: PolygonMode::Fill,
            depth_clamp: false,
            depth_bias: DepthBias::default(),
            line_width: 1.0,
            point_size: 1.0,
            clip_distances: 0,
            clip_depth: ClipDepth::ZeroToOne,
            fill_rule: FillRule::TopLeft,
        }
    }
}

/// Comparison functions of depth and stencil tests (and comparison samplers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CompareFunction {
    /// Never passes.
    Never,
    /// `new < stored`.
    Less,
    /// `new == stored`.
    Equal,
    /// `new <= stored`.
    LessEqual,
    /// `new > stored`.
    Greater,
    /// `new != stored`.
    NotEqual,
    /// `new >= stored`.
    GreaterEqual,
    /// Always passes.
    #[default]
    Always,
}

impl CompareFunction {
    /// Every comparison function, in declaration order.
    ///
    /// ```
    /// use protok::CompareFunction;
    /// let passing = CompareFunction::ALL.iter().filter(|f| f.test(1.0, 2.0)).count();
    /// assert_eq!(passing, 4); // Less, LessEqual, NotEqual, Always
    /// ```
    pub const ALL: [CompareFunction; 8] = [
        CompareFunction::Never,
        CompareFunction::Less,
        CompareFunction::Equal,
        CompareFunction::LessEqual,
        CompareFunction::Greater,
        CompareFunction::NotEqual,
        CompareFunction::GreaterEqual,
        CompareFunction::Always,
    ];

    /// Evaluates `new OP stored`.
    #[inline(always)]
    pub fn test<T: PartialOrd>(self, new: T, stored: T) -> bool {
        match self {
            CompareFunction::Never => false,
            CompareFunction::Less => new < stored,
            CompareFunction::Equal => new == stored,
            CompareFunction::LessEqual => new <= stored,
            CompareFunction::Greater => new > stored,
            CompareFunction::NotEqual => new != stored,
            CompareFunction::GreaterEqual => new >= stored,
            CompareFunction::Always => true,
        }
    }
}

/// What a stencil test outcome does to the stored value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StencilOp {
    /// Keep the stored value.
    #[default]
    Keep,
    /// Set to 0.
    Zero,
    /// Set to the reference value.
    Replace,
    /// Add 1, saturating at 255.
    IncrementClamp,
    /// Subtract 1, saturating at 0.
    DecrementClamp,
    /// Bitwise invert.
    Invert,
    /// Add 1, wrapping to 0.
    IncrementWrap,
    /// Subtract 1, wrapping to 255.
    DecrementWrap,
}

impl StencilOp {
    /// The new stencil value (before the write mask).
    #[inline]
    pub fn apply(self, stored: u8, reference: u8) -> u8 {
        match self {
            StencilOp::Keep => stored,
            StencilOp::Zero => 0,
            StencilOp::Replace => reference,
            StencilOp::IncrementClamp => stored.saturating_add(1),
            StencilOp::DecrementClamp => stored.saturating_sub(1),
            StencilOp::Invert => !stored,
            StencilOp::IncrementWrap => stored.wrapping_add(1),
            StencilOp::DecrementWrap => stored.wrapping_sub(1),
        }
    }
}

/// Stencil state of one face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct StencilFace {
    /// `(reference & read_mask) OP (stored & read_mask)`.
    pub compare: CompareFunction,
    /// When the stencil test fails.
    pub fail_op: StencilOp,
    /// When the stencil test passes and the depth test fails.
    pub depth_fail_op: StencilOp,
    /// When both pass.
    pub pass_op: StencilOp,
}

/// Stencil test state (separate front and back faces).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StencilState {
    /// Ops for front-facing primitives (and all points and lines).
    pub front: StencilFace,
    /// Ops for back-facing triangles.
    pub back: StencilFace,
    /// Mask applied to reference and stored value before comparing.
    pub read_mask: u8,
    /// Bits of the stored value that may change.
    pub write_mask: u8,
    /// The reference value.
    pub reference: u8,
}

impl Default for StencilState {
    fn default() -> Self {
        StencilState {
            front: StencilFace::default(),
            back: StencilFace::default(),
            read_mask: 0xff,
            write_mask: 0xff,
            reference: 0,
        }
    }
}

/// Depth and stencil tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct DepthStencilState {
    /// Depth comparison; `Always` with `depth_write == false` disables depth entirely.
    pub depth_compare: CompareFunction,
    /// Whether passing fragments write their depth.
    pub depth_write: bool,
    /// Stencil test (`None` = off).
    pub stencil: Option<StencilState>,
}

impl DepthStencilState {
    /// The common opaque setup: `LESS` with writes.
    pub const LESS_WRITE: DepthStencilState = DepthStencilState {
        depth_compare: CompareFunction::Less,
        depth_write: true,
        stencil: None,
    };

    /// Whether the depth-stencil buffer is touched at all.
    pub fn is_enabled(&self) -> bool {
        self.depth_compare != CompareFunction::Always || self.depth_write || self.stencil.is_some()
    }
}

/// Blend factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlendFactor {
    /// 0.
    Zero,
    /// 1.
    One,
    /// Source colour.
    Src,
    /// 1 - source colour.
    OneMinusSrc,
    /// Source alpha.
    SrcAlpha,
    /// 1 - source alpha.
    OneMinusSrcAlpha,
    /// Destination colour.
    Dst,
    /// 1 - destination colour.
    OneMinusDst,
    /// Destination alpha.
    DstAlpha,
    /// 1 - destination alpha.
    OneMinusDstAlpha,
    /// `min(As, 1 - Ad)` for RGB, 1 for alpha.
    SrcAlphaSaturated,
    /// The blend constant.
    Constant,
    /// 1 - the blend constant.
    OneMinusConstant,
    /// The blend constant's alpha.
    ConstantAlpha,
    /// 1 - the blend constant's alpha.
    OneMinusConstantAlpha,
}

/// Blend equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BlendOp {
    /// `src*Fs + dst*Fd`.
    #[default]
    Add,
    /// `src*Fs - dst*Fd`.
    Subtract,
    /// `dst*Fd - src*Fs`.
    ReverseSubtract,
    /// `min(src, dst)` (factors ignored).
    Min,
    /// `max(src, dst)` (factors ignored).
    Max,
}

/// One blend equation (for colour or for alpha).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlendComponent {
    /// Source factor.
    pub src: BlendFactor,
    /// Destination factor.
    pub dst: BlendFactor,
    /// Equation.
    pub op: BlendOp,
}

impl BlendComponent {
    /// `src*1 + dst*0`: blending that changes nothing.
    pub const REPLACE: BlendComponent = BlendComponent {
        src: BlendFactor::One,
        dst: BlendFactor::Zero,
        op: BlendOp::Add,
    };
}

/// Colour and alpha blend equations of one target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlendState {
    /// RGB equation.
    pub color: BlendComponent,
    /// Alpha equation.
    pub alpha: BlendComponent,
}

impl BlendState {
    /// `SRC_ALPHA, ONE_MINUS_SRC_ALPHA` for colour and alpha.
    pub const ALPHA: BlendState = BlendState {
        color: BlendComponent {
            src: BlendFactor::SrcAlpha,
            dst: BlendFactor::OneMinusSrcAlpha,
            op: BlendOp::Add,
        },
        alpha: BlendComponent {
            src: BlendFactor::SrcAlpha,
            dst: BlendFactor::OneMinusSrcAlpha,
            op: BlendOp::Add,
        },
    };
    /// `ONE, ONE` (multi-pass lighting).
    pub const ADDITIVE: BlendState = BlendState {
        color: BlendComponent {
            src: BlendFactor::One,
            dst: BlendFactor::One,
            op: BlendOp::Add,
        },
        alpha: BlendComponent {
            src: BlendFactor::One,
            dst: BlendFactor::One,
            op: BlendOp::Add,
        },
    };
    /// `ONE, ONE_MINUS_SRC_ALPHA`.
    pub const PREMULTIPLIED: BlendState = BlendState {
        color: BlendComponent {
            src: BlendFactor::One,
            dst: BlendFactor::OneMinusSrcAlpha,
            op: BlendOp::Add,
        },
        alpha: BlendComponent {
            src: BlendFactor::One,
            dst: BlendFactor::OneMinusSrcAlpha,
            op: BlendOp::Add,
        },
    };
}

/// Which channels a target writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColorMask(pub u8);

impl ColorMask {
    /// Red.
    pub const R: ColorMask = ColorMask(1);
    /// Green.
    pub const G: ColorMask = ColorMask(2);
    /// Blue.
    pub const B: ColorMask = ColorMask(4);
    /// Alpha.
    pub const A: ColorMask = ColorMask(8);
    /// All channels.
    pub const ALL: ColorMask = ColorMask(15);
    /// No channel.
    pub const NONE: ColorMask = ColorMask(0);
}

/// Blending and write mask of one colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetState {
    /// Blend equations (`None` = the fragment's colour replaces the stored one).
    pub blend: Option<BlendState>,
    /// Channels written.
    pub write_mask: ColorMask,
}

impl Default for TargetState {
    fn default() -> Self {
        TargetState {
            blend: None,
            write_mask: ColorMask::ALL,
        }
    }
}

/// A viewport: the mapping from normalized device coordinates to pixels and depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// Left edge in pixels.
    pub x: f32,
    /// Top edge in pixels.
    pub y: f32,
    /// Width in pixels.
    pub width: f32,
    /// Height in pixels.
    pub height: f32,
    /// Depth at z_ndc = near.
    pub min_depth: f32,
    /// Depth at z_ndc = far.
    pub max_depth: f32,
}

impl Viewport {
    /// The whole of a `width` x `height` target with depth range [0, 1].
    pub fn full(width: u32, height: u32) -> Self {
        Viewport {
            x: 0.0,
            y: 0.0,
            width: width as f32,
            height: height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }
    }
}

/// A pixel rectangle (scissor).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// The maximum number of colour targets of one draw (MRT).
pub const MAX_COLOR_TARGETS: usize = 8;
/// The maximum number of user clip distances.
pub const MAX_CLIP_DISTANCES: usize = 8;

/// All fixed-function state of a draw call.
///
/// ```
/// use protok::{Pipeline, Topology, CullMode, DepthStencilState, BlendState};
/// let mut p = Pipeline::default();
/// p.topology = Topology::TriangleStrip;
/// p.raster.cull = CullMode::Back;
/// p.depth_stencil = DepthStencilState::LESS_WRITE;
/// p.targets[0].blend = Some(BlendState::ALPHA);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pipeline {
    /// Input assembly topology.
    pub topology: Topology,
    /// Restart strips at the all-ones index (0xFFFF or 0xFFFF_FFFF).
    pub primitive_restart: bool,
    /// Rasterizer state.
    pub raster: RasterState,
    /// Viewport (`None` = the whole target, depth range [0, 1]).
    pub viewport: Option<Viewport>,
    /// Scissor rectangle (`None` = off).
    pub scissor: Option<Rect>,
    /// Depth and stencil tests.
    pub depth_stencil: DepthStencilState,
    /// Blend state and write mask per colour target.
    pub targets: [TargetState; MAX_COLOR_TARGETS],
    /// The constant of `BlendFactor::Constant`.
    pub blend_constant: Vec4,
    /// Skip rasterization entirely (the draw only runs the pre-raster stages).
    pub rasterizer_discard: bool,
}

impl Default for Pipeline {
    fn default() -> Self {
        Pipeline {
            topology: Topology::TriangleList,
            primitive_restart: false,
            raster: RasterState::default(),
            viewport: None,
            scissor: None,
            depth_stencil: DepthStencilState::default(),
            targets: [TargetState::default(); MAX_COLOR_TARGETS],
            blend_constant: Vec4::ZERO,
            rasterizer_discard: false,
        }
    }
}
