//! egui's output painted by protok itself: every panel, slider and glyph is a textured,
//! alpha-blended, scissored triangle that goes through the same pipeline as the scene.
//!
//! egui hands over meshes in points with premultiplied sRGB vertex colours, a clip rectangle
//! each, and texture updates (the font atlas, images). [`Painter`] keeps one protok
//! [`Texture`] per egui texture, draws each mesh with a scissor equal to its clip rectangle
//! and `ONE, ONE_MINUS_SRC_ALPHA` blending, into an `Rgba8Unorm` target holding sRGB-encoded
//! bytes: blending happens on the encoded values, which is the space egui's colours are
//! designed for (its own back ends blend the same way on a non-sRGB framebuffer).
use egui::epaint::textures::TexturesDelta;
use egui::epaint::{ClippedPrimitive, ImageDelta, Primitive, TextureId};
use glam::{Vec2, Vec4};
use protok::{
    BlendState, ColorTarget, CullMode, Device, Draw, Filter, Fragment, FragmentShader, Indices,
    MipFilter, Pipeline, Rect, Sampler, Texture, VertexIds, VertexOutput, VertexShader, Wrap,
};
use std::collections::HashMap;

/// One egui vertex as protok reads it: position in physical pixels, texture coordinates,
/// premultiplied sRGB colour in [0, 1].
#[derive(Clone, Copy, Debug)]
pub struct UiVertex {
    /// Position in pixels from the top-left corner.
    pub pos: Vec2,
    /// Texture coordinates.
    pub uv: Vec2,
    /// Premultiplied, sRGB-encoded colour.
    pub color: Vec4,
}

#[derive(Clone, Copy, Default, protok::Varyings)]
struct UiVaryings {
    uv: Vec2,
    color: Vec4,
}

/// Pixels to clip space for a target of the given size.
struct ScreenVs {
    scale: Vec2,
}

impl VertexShader for ScreenVs {
    type Vertex = UiVertex;
    type Varyings = UiVaryings;
    fn shade(&self, v: &UiVertex, _: VertexIds) -> VertexOutput<UiVaryings> {
        let ndc = Vec2::new(v.pos.x * self.scale.x - 1.0, 1.0 - v.pos.y * self.scale.y);
        VertexOutput::new(
            ndc.extend(0.0).extend(1.0),
            UiVaryings {
                uv: v.uv,
                color: v.color,
            },
        )
    }
}

/// The texel times the vertex colour (both premultiplied).
struct TexturedFs<'a> {
    texture: &'a Texture,
    sampler: Sampler,
}

impl FragmentShader for TexturedFs<'_> {
    type Varyings = UiVaryings;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<UiVaryings>) -> Option<Vec4> {
        let texel = f.texture(&self.sampler, self.texture, |v| v.uv);
        Some(texel * f.varyings().color)
    }
}

struct UiTexture {
    texture: Texture,
    sampler: Sampler,
    /// RGBA bytes (premultiplied sRGB), kept to apply partial updates.
    pixels: Vec<u8>,
}

/// Paints egui's tessellated output into a protok colour target.
pub struct Painter {
    textures: HashMap<TextureId, UiTexture>,
}

impl Default for Painter {
    fn default() -> Self {
        Painter::new()
    }
}

fn sampler_for(o: &egui::TextureOptions) -> Sampler {
    let filter = |f: egui::TextureFilter| match f {
        egui::TextureFilter::Nearest => Filter::Nearest,
        egui::TextureFilter::Linear => Filter::Linear,
    };
    let wrap = match o.wrap_mode {
        egui::TextureWrapMode::Repeat => Wrap::Repeat,
        egui::TextureWrapMode::MirroredRepeat => Wrap::MirroredRepeat,
        egui::TextureWrapMode::ClampToEdge => Wrap::ClampToEdge,
    };
    Sampler {
        min_filter: filter(o.minification),
        mag_filter: filter(o.magnification),
        mip_filter: MipFilter::None,
        wrap_u: wrap,
        wrap_v: wrap,
        wrap_w: wrap,
        ..Sampler::default()
    }
}

impl Painter {
    /// A painter with no textures yet (the first frame's delta brings the font atlas).
    pub fn new() -> Painter {
        Painter {
            textures: HashMap::new(),
        }
    }

    /// Applies egui's texture updates: whole images and patches (the font atlas grows
    /// as new glyphs are needed), then frees what egui no longer uses.
    pub fn update_textures(&mut self, delta: &TexturesDelta) -> Result<(), String> {
        for (id, d) in &delta.set {
            self.set_texture(*id, d)?;
        }
        for id in &delta.free {
            self.textures.remove(id);
        }
        Ok(())
    }

    fn set_texture(&mut self, id: TextureId, d: &ImageDelta) -> Result<(), String> {
        let egui::ImageData::Color(img) = &d.image;
        let [w, h] = img.size;
        let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
        let sampler = sampler_for(&d.options);
        match (d.pos, self.textures.get_mut(&id)) {
            (Some([x0, y0]), Some(t)) => {
                let tw = t.texture.width() as usize;
                let th = t.texture.height() as usize;
                if x0 + w > tw || y0 + h > th {
                    return Err(format!(
                        "egui texture {id:?}: a {w}x{h} patch at ({x0}, {y0}) outside its {tw}x{th}"
                    ));
                }
                for row in 0..h {
                    let dst = ((y0 + row) * tw + x0) * 4;
                    t.pixels[dst..dst + w * 4]
                        .copy_from_slice(&bytes[row * w * 4..(row + 1) * w * 4]);
                }
                t.texture = make_texture(tw, th, t.pixels.clone())?;
                t.sampler = sampler;
            }
            (Some(_), None) => {
                return Err(format!("egui texture {id:?}: a patch before the image"));
            }
            (None, _) => {
                let texture = make_texture(w, h, bytes.clone())?;
                self.textures.insert(
                    id,
                    UiTexture {
                        texture,
                        sampler,
                        pixels: bytes,
                    },
                );
            }
        }
        Ok(())
    }

    /// The number of textures held (egui's plus user textures).
    pub fn texture_count(&self) -> usize {
        self.textures.len()
    }

    /// Draws the primitives into `target` (sRGB-encoded `Rgba8Unorm`) at `pixels_per_point`.
    /// A mesh that names a texture the painter does not hold is skipped: egui's own
    /// textures always arrive first, and the viewer's 3D view (a user texture id) is copied
    /// into the target before painting instead.
    pub fn paint(
        &self,
        device: &Device,
        target: &mut ColorTarget,
        primitives: &[ClippedPrimitive],
        pixels_per_point: f32,
    ) -> Result<(), String> {
        let (tw, th) = (target.width(), target.height());
        let vs = ScreenVs {
            scale: Vec2::new(2.0 / tw as f32, 2.0 / th as f32),
        };
        let mut pipeline = Pipeline::default();
        pipeline.raster.cull = CullMode::None;
        pipeline.targets[0].blend = Some(BlendState::PREMULTIPLIED);
        let mut vertices: Vec<UiVertex> = Vec::new();
        for p in primitives {
            let Primitive::Mesh(mesh) = &p.primitive else {
                continue; // paint callbacks are for GPU back ends; the viewer adds none
            };
            let Some(tex) = self.textures.get(&mesh.texture_id) else {
                continue;
            };
            let Some(scissor) = scissor(p.clip_rect, pixels_per_point, tw, th) else {
                continue;
            };
            vertices.clear();
            vertices.extend(mesh.vertices.iter().map(|v| {
                let [r, g, b, a] = v.color.to_array();
                UiVertex {
                    pos: Vec2::new(v.pos.x, v.pos.y) * pixels_per_point,
                    uv: Vec2::new(v.uv.x, v.uv.y),
                    color: Vec4::new(r as f32, g as f32, b as f32, a as f32) / 255.0,
                }
            }));
            pipeline.scissor = Some(scissor);
            let fs = TexturedFs {
                texture: &tex.texture,
                sampler: tex.sampler,
            };
            device
                .draw(
                    &mut protok::RenderTargets::new().color(target),
                    &pipeline,
                    &vs,
                    &fs,
                    &Draw::new(&vertices).indexed(Indices::U32(&mesh.indices)),
                )
                .map_err(|e| format!("painting the panel: {e}"))?;
        }
        Ok(())
    }
}

fn make_texture(w: usize, h: usize, rgba: Vec<u8>) -> Result<Texture, String> {
    Texture::new(w as u32, h as u32, protok::ColorFormat::Rgba8Unorm, rgba)
        .map_err(|e| e.to_string())
}

/// A clip rectangle in points as a pixel scissor inside the target (`None` when empty).
pub fn scissor(clip: egui::Rect, pixels_per_point: f32, width: u32, height: u32) -> Option<Rect> {
    let x0 = (clip.min.x * pixels_per_point)
        .round()
        .clamp(0.0, width as f32) as u32;
    let y0 = (clip.min.y * pixels_per_point)
        .round()
        .clamp(0.0, height as f32) as u32;
    let x1 = (clip.max.x * pixels_per_point)
        .round()
        .clamp(0.0, width as f32) as u32;
    let y1 = (clip.max.y * pixels_per_point)
        .round()
        .clamp(0.0, height as f32) as u32;
    (x1 > x0 && y1 > y0).then(|| Rect {
        x: x0,
        y: y0,
        width: x1 - x0,
        height: y1 - y0,
    })
}
