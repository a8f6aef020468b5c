//! Debug views of a frame: depth and normals, albedo, overdraw, the mip level each pixel
//! samples, quad utilisation and wireframe, as pictures; and the per-pass summary.
//!
//! Stage: application tooling (`protok inspect`, the gallery, the viewer). Each view is a pass
//! of the scene through the pipeline with a program that shows one quantity.
use crate::render::{material_pipeline, std_vertices, StdVaryings, StdVs};
use crate::scene::{Camera, Scene};
use crate::Error;
use protok::glam::{Vec3, Vec4};
use protok::{
    BlendState, ColorFormat, ColorTarget, CullMode, DepthFormat, DepthOnly, DepthStencilState,
    DepthStencilTarget, Device, Draw, DrawStats, Fragment, FragmentShader, Indices, Pipeline,
    PolygonMode, RenderTargets, TexelSource,
};

/// The quantities a debug view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebugView {
    /// Window depth, false colour (near = warm, far = cool).
    Depth,
    /// World normals as `n * 0.5 + 0.5`.
    Normals,
    /// Base colour without lighting (a G-buffer's albedo).
    Albedo,
    /// Fragments per pixel (no depth test), as a heat map.
    Overdraw,
    /// The mip level the base colour texture is sampled at, per pixel.
    MipLevel,
    /// How many lanes of each pixel's 2x2 quad are covered (1 = worst, 4 = full).
    QuadUtilisation,
    /// Triangle edges.
    Wireframe,
}

impl DebugView {
    /// Every view, in the order `protok inspect` writes them.
    pub const ALL: [DebugView; 7] = [
        DebugView::Depth,
        DebugView::Normals,
        DebugView::Albedo,
        DebugView::Overdraw,
        DebugView::MipLevel,
        DebugView::QuadUtilisation,
        DebugView::Wireframe,
    ];

    /// File-name stem of the view.
    pub fn name(self) -> &'static str {
        match self {
            DebugView::Depth => "depth",
            DebugView::Normals => "normals",
            DebugView::Albedo => "albedo",
            DebugView::Overdraw => "overdraw",
            DebugView::MipLevel => "mip_level",
            DebugView::QuadUtilisation => "quad_utilisation",
            DebugView::Wireframe => "wireframe",
        }
    }
}

/// A false-colour ramp for t in [0, 1]: blue, cyan, green, yellow, red.
pub fn heat(t: f32) -> Vec3 {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let stops = [
        Vec3::new(0.05, 0.05, 0.4),
        Vec3::new(0.0, 0.6, 0.9),
        Vec3::new(0.1, 0.8, 0.2),
        Vec3::new(0.95, 0.85, 0.1),
        Vec3::new(0.9, 0.1, 0.05),
    ];
    let x = t * (stops.len() - 1) as f32;
    let i = (x as usize).min(stops.len() - 2);
    stops[i].lerp(stops[i + 1], x - i as f32)
}

struct ViewFs<'a> {
    view: DebugView,
    material: &'a crate::scene::Material,
}

impl FragmentShader for ViewFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let v = f.varyings();
        let m = self.material;
        Some(match self.view {
            DebugView::Normals => {
                (v.normal.normalize_or_zero() * 0.5 + Vec3::splat(0.5)).extend(1.0)
            }
            DebugView::Albedo => {
                let mut c = m.base_color * v.color;
                if let Some(t) = &m.base_color_texture {
                    let tr = t.transform;
                    c *= f.texture(&t.sampler, &*t.texture, move |v| tr.apply(v.uv0));
                }
                c.truncate().extend(1.0)
            }
            DebugView::Overdraw => Vec4::new(1.0 / 16.0, 0.0, 0.0, 1.0),
            DebugView::MipLevel => {
                let (size, levels, sampler) = match &m.base_color_texture {
                    Some(t) => (t.texture.level_size(0), t.texture.levels(), t.sampler),
                    None => ((1024, 1024), 11, protok::Sampler::TRILINEAR),
                };
                let (dx, dy) = f.derivatives_coarse_of(|f| f.varyings().uv0);
                let lambda = sampler.lod(size, dx, dy).clamp(0.0, (levels - 1) as f32);
                heat(lambda / 10.0).extend(1.0)
            }
            DebugView::QuadUtilisation => {
                let n = (0..4).filter(|&l| f.lane(l).is_covered()).count();
                heat((n as f32 - 1.0) / 3.0).extend(1.0)
            }
            DebugView::Wireframe => Vec4::new(0.9, 0.95, 1.0, 1.0),
            DebugView::Depth => Vec4::ONE,
        })
    }
}

/// Renders one debug view of the scene at `width` x `height` (linear RGBA32F).
pub fn render_view(
    device: &Device,
    scene: &Scene,
    camera: &Camera,
    width: u32,
    height: u32,
    view: DebugView,
) -> Result<(ColorTarget, DrawStats), Error> {
    let mut color = ColorTarget::new(width, height, ColorFormat::Rgba32Float)?;
    let mut depth = DepthStencilTarget::new(width, height, DepthFormat::D32Float)?;
    color.clear(Vec4::new(0.0, 0.0, 0.0, 1.0));
    let vp = camera.projection_matrix(width as f32 / height as f32) * camera.view();
    let default_material = crate::scene::Material::default();
    let mut stats = DrawStats::default();
    for inst in &scene.instances {
        let material = scene
            .materials
            .get(inst.material)
            .unwrap_or(&default_material);
        // The material's own state (culling), opaque: debug views show every surface.
        let mut p = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            ..material_pipeline(material)
        };
        p.targets[0].blend = None;
        match view {
            DebugView::Overdraw => {
                p.depth_stencil = DepthStencilState::default();
                p.raster.cull = CullMode::None;
                p.targets[0].blend = Some(BlendState::ADDITIVE);
            }
            DebugView::Wireframe => p.raster.polygon_mode = PolygonMode::Line,
            _ => {}
        }
        let vs = StdVs::for_instance(inst, vp);
        let verts = std_vertices(&inst.mesh);
        let draw = Draw::new(&verts).indexed(Indices::U32(&inst.mesh.indices));
        let s = if view == DebugView::Depth {
            device.draw(
                &mut RenderTargets::new().depth(&mut depth),
                &p,
                &vs,
                &DepthOnly::default(),
                &draw,
            )?
        } else {
            let fs = ViewFs { view, material };
            device.draw(
                &mut RenderTargets::new().color(&mut color).depth(&mut depth),
                &p,
                &vs,
                &fs,
                &draw,
            )?
        };
        stats.add(&s);
    }
    match view {
        DebugView::Depth => {
            // Depth as false colour over the range actually covered.
            let d = depth.read_depth();
            let covered = d.iter().copied().filter(|&z| z < 1.0);
            let (lo, hi) = covered.fold((1.0f32, 0.0f32), |(lo, hi), z| (lo.min(z), hi.max(z)));
            let px: Vec<u8> = d
                .iter()
                .flat_map(|&z| {
                    let c = if z >= 1.0 {
                        Vec4::new(0.0, 0.0, 0.0, 1.0)
                    } else {
                        heat(1.0 - (z - lo) / (hi - lo).max(1e-6)).extend(1.0)
                    };
                    c.to_array().into_iter().flat_map(f32::to_le_bytes)
                })
                .collect();
            color.write_pixels(&px)?;
        }
        DebugView::Overdraw => {
            let px: Vec<u8> = color
                .read_linear()
                .into_iter()
                .flat_map(|c| {
                    let n = (c.x * 16.0).round();
                    let v = if n == 0.0 {
                        Vec4::new(0.0, 0.0, 0.0, 1.0)
                    } else {
                        heat((n - 1.0) / 7.0).extend(1.0)
                    };
                    v.to_array().into_iter().flat_map(f32::to_le_bytes)
                })
                .collect();
            color.write_pixels(&px)?;
        }
        _ => {}
    }
    Ok((color, stats))
}

/// A target's contents as 8-bit RGBA for a picture: normals as `n * 0.5 + 0.5`, positions
/// normalised to the covered pixels' bounds, other colours clamped (all shown as stored,
/// without the sRGB curve).
pub fn target_picture(name: &str, t: &protok::ColorTarget) -> Vec<u8> {
    let px = t.read_linear();
    let (mut lo, mut hi) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY));
    for p in &px {
        if p.w > 0.0 {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let map = |p: Vec4| -> Vec4 {
        if name.contains("normal") {
            (p * 0.5 + Vec4::splat(0.5)).with_w(1.0)
        } else if name.contains("position") {
            if p.w == 0.0 {
                Vec4::new(0.0, 0.0, 0.0, 1.0)
            } else {
                ((p - lo) / (hi - lo).max(Vec4::splat(1e-6))).with_w(1.0)
            }
        } else {
            p.with_w(1.0)
        }
    };
    px.iter()
        .flat_map(|p| {
            let q = map(*p).clamp(Vec4::ZERO, Vec4::ONE) * 255.0 + Vec4::splat(0.5);
            [q.x as u8, q.y as u8, q.z as u8, 255]
        })
        .collect()
}

/// A depth buffer as a picture: covered depths stretched over the false-colour ramp (near
/// red, far blue), cleared pixels black.
pub fn depth_picture(d: &protok::DepthStencilTarget) -> Vec<u8> {
    let z = d.read_depth();
    let covered = z.iter().copied().filter(|v| *v < 1.0);
    let (lo, hi) = covered.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    z.iter()
        .flat_map(|&v| {
            if v >= 1.0 {
                return [0, 0, 0, 255];
            }
            let c = heat(1.0 - (v - lo) / (hi - lo).max(1e-9)) * 255.0;
            [c.x as u8, c.y as u8, c.z as u8, 255]
        })
        .collect()
}

/// A stencil buffer in false colour: 0 black, other values along the ramp (1 blue .. the
/// largest value red).
pub fn stencil_picture(d: &protok::DepthStencilTarget) -> Vec<u8> {
    let s = d.read_stencil();
    let max = s.iter().copied().max().unwrap_or(0).max(1) as f32;
    s.iter()
        .flat_map(|&v| {
            if v == 0 {
                return [0, 0, 0, 255];
            }
            let c = heat(v as f32 / max) * 255.0;
            [c.x as u8, c.y as u8, c.z as u8, 255]
        })
        .collect()
}
