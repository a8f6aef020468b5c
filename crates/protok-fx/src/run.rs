//! Running an effect: set up once ([`EffectRunner::new`]), then per frame
//! ([`EffectRunner::render`]) every pass of the chosen technique runs in order on the
//! scene's draws, writing its targets; later passes sample earlier passes' targets.
use crate::effect::{
    Capabilities, DrawSource, Effect, PassView, Repeat, TargetFormat, TargetRef, Technique,
};
use crate::lighting::scene_lights;
use crate::mirror::{MirrorPlane, MirroredVs};
use crate::param::{ParamType, ParamValue, Params};
use crate::programs::billboard::{quad_vertices, QUAD_INDICES};
use crate::programs::fullscreen_triangle;
use crate::programs::shadow::{shadow_caster, shadow_views, ShadowView};
use crate::registry::{GeometryStage, Input, PassDraw, Registry, VertexContext};
use crate::variants::VariantCache;
use crate::{Error, Result};
use glam::{Vec3, Vec4};
use protok::{
    ColorFormat, ColorSpace, ColorTarget, CullMode, DepthFormat, DepthOnly, DepthStencilTarget,
    Device, DrawStats, FrontFace, RenderTargets, Texture,
};
use protok_scene::mesh::Mesh;
use protok_scene::render::{
    draw_order, material_pipeline, resolve, std_vertices, FrameSettings, StdVertex,
};
use protok_scene::scene::{AlphaMode, BillboardSet, Camera, Instance, Material, Scene};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::time::Instant;

/// What one pass did in a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PassReport {
    /// The pass's name.
    pub name: String,
    /// Its programs: `vertex/fragment`.
    pub programs: String,
    /// Targets written.
    pub writes: Vec<String>,
    /// Targets read.
    pub reads: Vec<String>,
    /// Draw calls issued.
    pub draws: u64,
    /// Pipeline counters summed over the draws.
    pub stats: DrawStats,
    /// Wall time (seconds).
    pub seconds: f64,
}

/// One rendered frame.
pub struct Frame {
    /// The image: linear RGBA32F at the output size (supersampling resolved).
    pub image: ColorTarget,
    /// The passes in the order they ran.
    pub passes: Vec<PassReport>,
    /// Every pass's counters summed.
    pub stats: DrawStats,
}

enum Slot {
    Color(ColorTarget),
    Depth(DepthStencilTarget),
}

/// An effect ready to run: technique chosen, parameters, textures and targets.
///
/// ```
/// use protok::Device;
/// use protok_fx::{builtin_effect, EffectRunner, Registry, Capabilities};
/// use protok_scene::{builtin, render::FrameSettings};
/// let registry = Registry::with_builtin();
/// let mut fx = EffectRunner::new(builtin_effect("gooch").unwrap(), None, &Capabilities::protok()).unwrap();
/// fx.params_mut().set_str("warm", "1, 0.5, 0").unwrap();
/// let scene = builtin::scene("teapot").unwrap();
/// let frame = fx
///     .render(&Device::new(1).unwrap(), &registry, &scene, &scene.default_camera(),
///             &FrameSettings { width: 64, height: 36, ssaa: 1 })
///     .unwrap();
/// assert_eq!(frame.passes.len(), 2); // shade, then edges
/// ```
pub struct EffectRunner {
    effect: Effect,
    technique: usize,
    params: Params,
    textures: BTreeMap<String, Arc<Texture>>,
    texture_sources: HashMap<String, Arc<Texture>>,
    slots: Vec<Option<Slot>>,
    /// Standard vertices per mesh, keyed by the mesh's address; the entry holds the mesh so
    /// the address cannot be reused by another mesh while cached.
    vertices: HashMap<usize, (Arc<Mesh>, Vec<StdVertex>)>,
    /// Adjacency index buffers per mesh (keyed like `vertices`, whose `Arc` keeps the mesh
    /// alive so the key stays unique).
    adjacency: HashMap<usize, Vec<u32>>,
    /// Übershader variant selection and its counters.
    pub variants: VariantCache,
    /// Animation time (seconds) handed to vertex programs.
    pub time: f32,
}

impl EffectRunner {
    /// Chooses the technique (by name, or the first `caps` supports) and prepares
    /// default parameters.
    pub fn new(effect: Effect, technique: Option<&str>, caps: &Capabilities) -> Result<Self> {
        let t = effect.technique(technique, caps)?;
        let technique = effect
            .techniques
            .iter()
            .position(|x| std::ptr::eq(x, t))
            .unwrap_or(0);
        Ok(EffectRunner {
            params: effect.params(),
            effect,
            technique,
            textures: BTreeMap::new(),
            texture_sources: HashMap::new(),
            slots: Vec::new(),
            vertices: HashMap::new(),
            adjacency: HashMap::new(),
            variants: VariantCache::default(),
            time: 0.0,
        })
    }
    /// The effect.
    pub fn effect(&self) -> &Effect {
        &self.effect
    }
    /// The technique that runs.
    pub fn technique(&self) -> &Technique {
        &self.effect.techniques[self.technique]
    }
    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The parameters, to set.
    pub fn params_mut(&mut self) -> &mut Params {
        &mut self.params
    }

    /// A named target's contents after the last frame (G-buffers, shadow maps), as
    /// colour or depth.
    pub fn target(&self, name: &str) -> Option<TargetView<'_>> {
        let i = self.effect.targets.iter().position(|t| t.name == name)?;
        match self.slots.get(2 + i)?.as_ref()? {
            Slot::Color(c) => Some(TargetView::Color(c)),
            Slot::Depth(d) => Some(TargetView::Depth(d)),
        }
    }

    /// The declared targets the chosen technique writes, in declaration order.
    pub fn written_targets(&self) -> Vec<&str> {
        let t = self.technique();
        self.effect
            .targets
            .iter()
            .enumerate()
            .filter(|(i, _)| {
                t.passes.iter().any(|p| {
                    p.color.contains(&TargetRef::Named(*i)) || p.depth == Some(TargetRef::Named(*i))
                })
            })
            .map(|(_, d)| d.name.as_str())
            .collect()
    }

    /// The frame's depth-stencil buffer after the last frame (at the supersampled size).
    pub fn frame_depth(&self) -> Option<&DepthStencilTarget> {
        match self.slots.get(1)?.as_ref()? {
            Slot::Depth(d) => Some(d),
            Slot::Color(_) => None,
        }
    }

    fn resolve_textures(&mut self) -> Result<()> {
        self.textures.clear();
        for d in self.params.decls() {
            if d.ty != ParamType::Texture {
                continue;
            }
            let Some(ParamValue::Texture(src)) = self.params.get(&d.name) else {
                continue;
            };
            let tex = match self.texture_sources.get(src) {
                Some(t) => t.clone(),
                None => {
                    let t = Arc::new(named_texture(src).map_err(|why| Error::Texture {
                        name: d.name.clone(),
                        why,
                    })?);
                    self.texture_sources.insert(src.clone(), t.clone());
                    t
                }
            };
            self.textures.insert(d.name.clone(), tex);
        }
        Ok(())
    }

    fn prepare_targets(&mut self, w: u32, h: u32, background: Vec4) -> Result<()> {
        // Every target against the target caps, and all of them together against the
        // allocation cap, before any is allocated: an effect file is untrusted input (eight
        // 16384x16384 float targets would be 32 GiB).
        let limits = protok::Limits::DEFAULT;
        let mut budget = protok::Allocation::new(&limits);
        let px = |w: u32, h: u32| w as u64 * h as u64;
        budget.charge("the frame's colour and depth targets", px(w, h) * (16 + 8))?;
        for t in &self.effect.targets {
            let (tw, th) = t.size.resolve(w, h);
            let what = format!("target `{}`", t.name);
            limits.check_target(&what, tw, th)?;
            let bytes = match t.format {
                TargetFormat::Color(f) => f.bytes_per_pixel() as u64,
                TargetFormat::Depth(_) => 8,
            };
            budget.charge(&what, px(tw, th) * bytes)?;
        }
        let n = 2 + self.effect.targets.len();
        self.slots.resize_with(n, || None);
        let fits_color = |s: &Option<Slot>, w: u32, h: u32, f: ColorFormat| matches!(s, Some(Slot::Color(c)) if c.width() == w && c.height() == h && c.format() == f);
        let fits_depth = |s: &Option<Slot>, w: u32, h: u32, f: DepthFormat| matches!(s, Some(Slot::Depth(d)) if d.width() == w && d.height() == h && d.format() == f);
        if !fits_color(&self.slots[0], w, h, ColorFormat::Rgba32Float) {
            self.slots[0] = Some(Slot::Color(ColorTarget::new(
                w,
                h,
                ColorFormat::Rgba32Float,
            )?));
        }
        if !fits_depth(&self.slots[1], w, h, DepthFormat::D32FloatS8Uint) {
            self.slots[1] = Some(Slot::Depth(DepthStencilTarget::new(
                w,
                h,
                DepthFormat::D32FloatS8Uint,
            )?));
        }
        for (i, t) in self.effect.targets.iter().enumerate() {
            let (tw, th) = t.size.resolve(w, h);
            let s = &mut self.slots[2 + i];
            match t.format {
                TargetFormat::Color(f) if !fits_color(s, tw, th, f) => {
                    *s = Some(Slot::Color(ColorTarget::new(tw, th, f)?))
                }
                TargetFormat::Depth(f) if !fits_depth(s, tw, th, f) => {
                    *s = Some(Slot::Depth(DepthStencilTarget::new(tw, th, f)?))
                }
                _ => {}
            }
        }
        // Every frame starts from cleared targets: background colour, depth 1, zeros.
        for (i, s) in self.slots.iter_mut().enumerate() {
            match s {
                Some(Slot::Color(c)) => c.clear(if i == 0 { background } else { Vec4::ZERO }),
                Some(Slot::Depth(d)) => {
                    d.clear_depth(1.0);
                    d.clear_stencil(0);
                }
                None => {}
            }
        }
        Ok(())
    }

    fn slot_name(&self, r: TargetRef) -> String {
        match r {
            TargetRef::Frame => "frame".into(),
            TargetRef::FrameDepth => "frame_depth".into(),
            TargetRef::Named(i) => self.effect.targets[i].name.clone(),
        }
    }

    /// Renders one frame of `scene` from `camera`: every pass of the technique in order.
    pub fn render(
        &mut self,
        device: &Device,
        registry: &Registry,
        scene: &Scene,
        camera: &Camera,
        settings: &FrameSettings,
    ) -> Result<Frame> {
        let ssaa = settings.ssaa.clamp(1, 8);
        let (w, h) = (settings.width.max(1) * ssaa, settings.height.max(1) * ssaa);
        self.resolve_textures()?;
        self.prepare_targets(w, h, scene.background)?;
        let aspect = settings.width.max(1) as f32 / settings.height.max(1) as f32;
        let view = camera.view();
        let view_projection = camera.projection_matrix(aspect) * view;
        let eye = camera.eye();
        let lights = scene_lights(scene, camera);
        let scene_bounds = scene
            .bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let order = draw_order(scene, view);
        let default_material = Material::default();
        let fullscreen = fullscreen_triangle();
        let fullscreen_indices = [0u32, 1, 2];
        let quad = quad_vertices();
        for inst in &order {
            let key = Arc::as_ptr(&inst.mesh) as usize;
            self.vertices
                .entry(key)
                .or_insert_with(|| (inst.mesh.clone(), std_vertices(&inst.mesh)));
        }
        // Triangle lists with adjacency, for the geometry programs that read neighbours.
        let wants_adjacency = self.effect.techniques[self.technique]
            .passes
            .iter()
            .any(|p| {
                p.geometry
                    .as_ref()
                    .and_then(|g| registry.geometry_program(g))
                    .is_some_and(|g| g.layout.adjacency)
            });
        if wants_adjacency {
            for inst in &order {
                let key = Arc::as_ptr(&inst.mesh) as usize;
                if let std::collections::hash_map::Entry::Vacant(e) = self.adjacency.entry(key) {
                    e.insert(protok::triangle_adjacency(
                        &inst.mesh.positions,
                        &inst.mesh.indices,
                    )?);
                }
            }
        }

        let technique = self.effect.techniques[self.technique].clone();
        let mut reports = Vec::new();
        let mut total = DrawStats::default();
        for pass in &technique.passes {
            let start = Instant::now();
            let mut report = PassReport {
                name: pass.name.clone(),
                programs: match &pass.geometry {
                    Some(g) => format!(
                        "{}/{g}/{}",
                        pass.vertex,
                        pass.fragment.as_deref().unwrap_or("depth-only")
                    ),
                    None => format!(
                        "{}/{}",
                        pass.vertex,
                        pass.fragment.as_deref().unwrap_or("depth-only")
                    ),
                },
                writes: pass
                    .color
                    .iter()
                    .chain(pass.depth.iter())
                    .map(|r| self.slot_name(*r))
                    .collect(),
                reads: pass.inputs.iter().map(|r| self.slot_name(*r)).collect(),
                draws: 0,
                stats: DrawStats::default(),
                seconds: 0.0,
            };
            let index = |r: TargetRef| match r {
                TargetRef::Frame => 0,
                TargetRef::FrameDepth => 1,
                TargetRef::Named(i) => 2 + i,
            };
            // Take the written targets out, so the read ones can be borrowed beside them.
            let mut owned: Vec<(usize, Slot)> = Vec::new();
            for r in pass.color.iter().chain(pass.depth.iter()) {
                let i = index(*r);
                if let Some(s) = self.slots[i].take() {
                    owned.push((i, s));
                }
            }
            let result = (|| -> Result<()> {
                let inputs: Vec<Input> = pass
                    .inputs
                    .iter()
                    .filter_map(|r| match self.slots[index(*r)].as_ref() {
                        Some(Slot::Color(c)) => Some(Input::Color(c)),
                        Some(Slot::Depth(d)) => Some(Input::Depth(d)),
                        None => None,
                    })
                    .collect();
                let depth_size = owned.iter().find_map(|(_, s)| match s {
                    Slot::Depth(d) => Some((d.width(), d.height())),
                    Slot::Color(_) => None,
                });
                let mut targets = RenderTargets::new();
                for (_, s) in owned.iter_mut() {
                    match s {
                        Slot::Color(c) => targets = targets.color(c),
                        Slot::Depth(d) => targets = targets.depth(d),
                    }
                }
                if let Some(c) = pass.clear_color {
                    targets.clear_color(c);
                }
                if pass.clear_depth.is_some() || pass.clear_stencil.is_some() {
                    targets.clear_depth_stencil(
                        pass.clear_depth.unwrap_or(1.0),
                        pass.clear_stencil.unwrap_or(0),
                    );
                }
                let not_registered = |program: &str| Error::Program {
                    pass: pass.name.clone(),
                    program: program.to_string(),
                    why: "not registered".into(),
                };
                let own = self.effect.programs.registry();
                let vprog = own
                    .vertex_program(&pass.vertex)
                    .or_else(|| registry.vertex_program(&pass.vertex))
                    .ok_or_else(|| not_registered(&pass.vertex))?;
                let gprog = pass
                    .geometry
                    .as_deref()
                    .map(|g| {
                        registry
                            .geometry_program(g)
                            .ok_or_else(|| not_registered(g))
                    })
                    .transpose()?;
                let fprog = pass
                    .fragment
                    .as_deref()
                    .map(|f| {
                        own.fragment_program(f)
                            .or_else(|| registry.fragment_program(f))
                            .ok_or_else(|| not_registered(f))
                    })
                    .transpose()?;
                let repeats: Vec<(Option<usize>, Option<ShadowView>)> = match pass.repeat {
                    Repeat::Once => vec![(None, None)],
                    Repeat::PerLight => (0..lights.len()).map(|l| (Some(l), None)).collect(),
                    Repeat::PerShadowView => {
                        let atlas = depth_size.ok_or_else(|| Error::Program {
                            pass: pass.name.clone(),
                            program: pass.vertex.clone(),
                            why: "for_each = \"shadow_view\" needs a depth target".into(),
                        })?;
                        shadow_views(&lights, scene_bounds, shadow_caster(&self.params), atlas)
                            .into_iter()
                            .map(|v| (Some(v.light), Some(v)))
                            .collect()
                    }
                };
                let mirror = |i: &Instance| {
                    scene
                        .materials
                        .get(i.material)
                        .is_some_and(crate::mirror::is_mirror)
                };
                let meshes = |keep: &dyn Fn(&Instance) -> bool| -> Vec<DrawItem> {
                    order
                        .iter()
                        .filter(|i| !(pass.skip_mirrors && mirror(i)) && keep(i))
                        .map(|i| DrawItem::Mesh(i))
                        .collect()
                };
                let draws: Vec<DrawItem> = match pass.draw {
                    DrawSource::Fullscreen => vec![DrawItem::Fullscreen],
                    DrawSource::Scene => meshes(&|_| true),
                    DrawSource::Opaque | DrawSource::Blended => meshes(&|i| {
                        let blended = scene
                            .materials
                            .get(i.material)
                            .is_some_and(|m| m.alpha_mode == AlphaMode::Blend);
                        blended == (pass.draw == DrawSource::Blended)
                    }),
                    DrawSource::Mirrors => order
                        .iter()
                        .filter(|i| mirror(i))
                        .map(|i| DrawItem::Mesh(i))
                        .collect(),
                    DrawSource::Billboards => {
                        scene.billboards.iter().map(DrawItem::Billboards).collect()
                    }
                };
                // A mirrored pass: the mirror's plane, its matrix and the lights it shows.
                let mirrored = match pass.view {
                    PassView::Camera => None,
                    PassView::Mirror => match MirrorPlane::of_scene(scene, eye) {
                        Some(m) => Some((
                            m,
                            lights
                                .iter()
                                .map(|l| m.reflect_light(l))
                                .collect::<Vec<_>>(),
                        )),
                        // No mirror in the scene: the pass has nothing to draw.
                        None => return Ok(()),
                    },
                };
                let pass_lights: &[crate::lighting::Light] = match &mirrored {
                    Some((_, l)) => l,
                    None => &lights,
                };
                for (light, shadow_view) in repeats {
                    for item in &draws {
                        let (material, material_index, mut world, mut normal_matrix) = match item {
                            DrawItem::Mesh(i) => (
                                scene.materials.get(i.material).unwrap_or(&default_material),
                                i.material,
                                i.world,
                                i.normal_matrix(),
                            ),
                            DrawItem::Billboards(b) => (
                                scene.materials.get(b.material).unwrap_or(&default_material),
                                b.material,
                                glam::Mat4::IDENTITY,
                                glam::Mat3::IDENTITY,
                            ),
                            DrawItem::Fullscreen => (
                                &default_material,
                                usize::MAX,
                                glam::Mat4::IDENTITY,
                                glam::Mat3::IDENTITY,
                            ),
                        };
                        let mut pipeline = pass.state;
                        if let Some(v) = &shadow_view {
                            pipeline.viewport = Some(v.viewport());
                        }
                        if !matches!(item, DrawItem::Fullscreen) {
                            let mp = material_pipeline(material);
                            if pass.cull_from_material {
                                pipeline.raster.cull = mp.raster.cull;
                            }
                            if pass.blend_from_material && material.alpha_mode == AlphaMode::Blend {
                                pipeline.targets[0].blend = mp.targets[0].blend;
                                pipeline.depth_stencil.depth_write = false;
                            }
                        } else if pass.cull_from_material {
                            pipeline.raster.cull = CullMode::None;
                        }
                        if let Some((m, _)) = &mirrored {
                            (world, normal_matrix) = m.reflect_instance(world);
                            pipeline.raster.front_face = match pipeline.raster.front_face {
                                FrontFace::Ccw => FrontFace::Cw,
                                FrontFace::Cw => FrontFace::Ccw,
                            };
                            pipeline.raster.clip_distances = pipeline.raster.clip_distances.max(1);
                        }
                        let context = VertexContext {
                            world,
                            normal_matrix,
                            view,
                            view_projection,
                            eye,
                            params: &self.params,
                            lights: pass_lights,
                            material,
                            time: self.time,
                            scene_bounds,
                            shadow_view,
                            billboards: match item {
                                DrawItem::Billboards(b) => Some(b),
                                _ => None,
                            },
                            mirrored: mirrored.is_some(),
                        };
                        let vs = vprog.make(&context);
                        let gs = gprog.map(|g| (g.make(&context), g.layout));
                        // Meshes are drawn with adjacency for geometry programs that read
                        // neighbours (other draws have none: `adjacent` is then `None`).
                        let mut adjacency = false;
                        let (vertices, indices, instances): (&[StdVertex], &[u32], u32) = match item
                        {
                            DrawItem::Mesh(i) => {
                                let key = Arc::as_ptr(&i.mesh) as usize;
                                let indices = match &gs {
                                    Some((_, l)) if l.adjacency => {
                                        adjacency = true;
                                        self.adjacency[&key].as_slice()
                                    }
                                    _ => &i.mesh.indices,
                                };
                                (self.vertices[&key].1.as_slice(), indices, 1)
                            }
                            DrawItem::Billboards(b) => (
                                &quad,
                                &QUAD_INDICES,
                                u32::try_from(b.items.len()).unwrap_or(u32::MAX),
                            ),
                            DrawItem::Fullscreen => (&fullscreen, &fullscreen_indices, 1),
                        };
                        if instances == 0 {
                            continue;
                        }
                        let mirrored_vs;
                        let vs: &dyn crate::registry::VertexStage = match &mirrored {
                            Some((m, _)) => {
                                mirrored_vs = MirroredVs {
                                    inner: &*vs,
                                    plane: m.clip_plane(),
                                };
                                &mirrored_vs
                            }
                            None => &*vs,
                        };
                        let mut d = PassDraw {
                            device,
                            pass: &pass.name,
                            params: &self.params,
                            textures: &self.textures,
                            material,
                            material_index,
                            lights: pass_lights,
                            light,
                            eye,
                            view_projection,
                            time: self.time,
                            background: scene.background,
                            scene_bounds,
                            inputs: &inputs,
                            variants: &mut self.variants,
                            targets: &mut targets,
                            pipeline: &pipeline,
                            vs,
                            gs: gs.as_ref().map(|(g, l)| (&**g as &dyn GeometryStage, *l)),
                            adjacency,
                            vertices,
                            indices,
                            instances,
                        };
                        let s = match fprog {
                            Some(f) => f.run(&mut d)?,
                            None => d.draw(&DepthOnly::default())?,
                        };
                        report.draws += 1;
                        report.stats.add(&s);
                    }
                }
                Ok(())
            })();
            for (i, s) in owned {
                self.slots[i] = Some(s);
            }
            result?;
            report.seconds = start.elapsed().as_secs_f64();
            total.add(&report.stats);
            reports.push(report);
        }
        let Some(Slot::Color(frame)) = &self.slots[0] else {
            return Err(Error::Program {
                pass: String::new(),
                program: String::new(),
                why: "the frame target is missing".into(),
            });
        };
        let image = resolve(frame, ssaa, settings.width.max(1), settings.height.max(1))?;
        Ok(Frame {
            image,
            passes: reports,
            stats: total,
        })
    }
}

/// One draw of a pass.
enum DrawItem<'s> {
    /// A mesh instance.
    Mesh(&'s Instance),
    /// The full-screen triangle.
    Fullscreen,
    /// A billboard set: the quad, instanced.
    Billboards(&'s BillboardSet),
}

/// A named target's contents.
pub enum TargetView<'a> {
    /// Colour.
    Color(&'a ColorTarget),
    /// Depth(-stencil).
    Depth(&'a DepthStencilTarget),
}

/// A texture parameter's value made into a texture: a built-in procedural texture
/// (`white`, `black`, `flat_normal`, `checker`, `bricks`, `bricks_normal`, `noise`, `sky`)
/// or an image file (sRGB colour).
pub fn named_texture(name: &str) -> std::result::Result<Texture, String> {
    use protok_scene::textures as tx;
    let solid = |rgba: [u8; 4]| {
        Texture::new(1, 1, ColorFormat::Rgba8Unorm, rgba.to_vec()).map_err(|e| e.to_string())
    };
    Ok(match name {
        "white" => solid([255; 4])?,
        "black" => solid([0, 0, 0, 255])?,
        "flat_normal" => solid([128, 128, 255, 255])?,
        "checker" => tx::checker(256, 32, [230, 230, 230, 255], [40, 40, 40, 255]),
        "bricks" => tx::bricks(256).0,
        "bricks_normal" => tx::bricks(256).2,
        "noise" => tx::noise_texture(256, 5, 7),
        "sky" => tx::sky_cube(64),
        path => Texture::load(path, ColorSpace::Srgb).map_err(|e| {
            format!("`{path}` is not a built-in texture (white, black, flat_normal, checker, bricks, bricks_normal, noise, sky) and cannot be loaded: {e}")
        })?,
    })
}
