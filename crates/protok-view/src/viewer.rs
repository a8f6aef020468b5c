//! The viewer without its window: state, the side panel, one frame (the scene rendered by
//! the effect, then the panel painted over it by protok), commands, presets and
//! screenshots. The window front end ([`crate::window`]) only feeds it input and shows
//! [`Viewer::window_image`]; tests drive it directly.
use crate::camera::{CameraMode, CameraRig};
use crate::effect_slot::{EffectSlot, Reload};
use crate::paint::Painter;
use crate::script::Command;
use egui::{Color32, TextureId};
use glam::Vec3;
use protok::{ColorFormat, ColorTarget, Device};
use protok_fx::{Registry, TargetView};
use protok_scene::debug::{depth_picture, render_view, target_picture, DebugView};
use protok_scene::render::FrameSettings;
use protok_scene::scene::{LightKind, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The side panel's width in points.
pub const PANEL_WIDTH: f32 = 330.0;
/// The texture id that stands for the 3D view in the panel's output (never uploaded: the
/// view is copied into the window before the panel is painted over it).
const VIEW_TEXTURE: u64 = 1;
/// Frame time the automatic render scale keeps under (30 frames per second).
pub const TARGET_FRAME_SECONDS: f64 = 1.0 / 30.0;

/// How the viewer starts.
#[derive(Clone, Debug)]
pub struct Options {
    /// A built-in scene, a preview mesh (`sphere`, `teapot`, `torus`, `cube`, `plane`) or a
    /// .gltf/.glb/.obj file.
    pub scene: String,
    /// A built-in effect or an effect file.
    pub effect: String,
    /// The technique (default: the first this pipeline runs).
    pub technique: Option<String>,
    /// `name=value` parameter assignments.
    pub sets: Vec<String>,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Render scale of the 3D view (0.1..=1): the largest the automatic scale goes to.
    pub render_scale: f32,
    /// Lower the render scale automatically while a frame takes longer than 1/30 s.
    pub auto_scale: bool,
    /// Show frame times (off for pictures that must be the same on every run).
    pub show_timings: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scene: protok_scene::builtin::DEFAULT_SCENE.into(),
            effect: "phong".into(),
            technique: None,
            sets: Vec::new(),
            threads: 0,
            render_scale: 1.0,
            auto_scale: true,
            show_timings: true,
        }
    }
}

/// What the 3D view shows.
#[derive(Clone, Debug, PartialEq)]
pub enum ViewMode {
    /// The effect's final image.
    Final,
    /// One of `protok inspect`'s debug views of the scene.
    Debug(DebugView),
    /// A target the effect declares (G-buffers, shadow maps), after the effect's frame.
    Target(String),
    /// The frame's depth buffer after the effect's frame.
    FrameDepth,
}

impl ViewMode {
    /// Parses a view name: `final`, a debug view's name, `target:NAME` or `frame_depth`.
    pub fn parse(s: &str) -> Result<ViewMode, String> {
        if s == "final" {
            return Ok(ViewMode::Final);
        }
        if s == "frame_depth" {
            return Ok(ViewMode::FrameDepth);
        }
        if let Some(t) = s.strip_prefix("target:") {
            return Ok(ViewMode::Target(t.to_string()));
        }
        DebugView::ALL
            .iter()
            .find(|v| v.name() == s)
            .map(|v| ViewMode::Debug(*v))
            .ok_or_else(|| {
                let names: Vec<&str> = DebugView::ALL.iter().map(|v| v.name()).collect();
                format!(
                    "unknown view `{s}`; expected final, {}, frame_depth or target:NAME",
                    names.join(", ")
                )
            })
    }

    /// The view's name as [`ViewMode::parse`] reads it.
    pub fn name(&self) -> String {
        match self {
            ViewMode::Final => "final".into(),
            ViewMode::Debug(v) => v.name().into(),
            ViewMode::Target(t) => format!("target:{t}"),
            ViewMode::FrameDepth => "frame_depth".into(),
        }
    }
}

/// Where the time of the last frame went (seconds).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timings {
    /// The whole frame, from input to the picture shown (including the front end's
    /// present of the frame before, as reported by [`Viewer::note_present`]).
    pub frame: f64,
    /// The 3D view: the effect's passes (or the debug view) and the conversion for display.
    pub scene: f64,
    /// Building the panel (egui's layout) and tessellating it.
    pub ui: f64,
    /// Painting the panel and the view through protok.
    pub paint: f64,
    /// Copying the picture to the window.
    pub present: f64,
    /// The effect's passes: name and seconds.
    pub passes: Vec<(String, f64)>,
}

/// Things done from the panel, applied after the panel is built.
enum Action {
    Scene(String),
    Effect(String),
    Technique(String),
    Reload,
    SavePreset,
    LoadPreset,
    Screenshot,
    ResetCamera,
}

/// A preset file: an effect's technique and parameter values.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct Preset {
    /// The effect's name.
    pub effect: String,
    /// The technique.
    pub technique: String,
    /// Parameter values as text (the syntax of `--set`), by name.
    pub parameters: std::collections::BTreeMap<String, String>,
}

/// The viewer's state.
pub struct Viewer {
    device: Device,
    registry: Registry,
    /// The scene's name as opened.
    pub scene_name: String,
    /// The scene (lights edited by the panel).
    pub scene: Scene,
    files: Vec<String>,
    /// The effect.
    pub effect: EffectSlot,
    /// The camera.
    pub camera: CameraRig,
    /// What the 3D view shows.
    pub view: ViewMode,
    /// The largest render scale (the user's setting).
    pub render_scale: f32,
    /// The scale the last frame rendered at.
    pub scale_now: f32,
    /// Whether the scale follows the frame time.
    pub auto_scale: bool,
    /// Whether frame times are shown.
    pub show_timings: bool,
    egui: egui::Context,
    painter: Painter,
    window: Option<ColorTarget>,
    /// The last frame's timings.
    pub timings: Timings,
    smoothed: f64,
    frames_since_scale: u32,
    frames: u64,
    present_seconds: f64,
    log: Vec<String>,
    messages: Vec<String>,
    /// The preset file the panel's buttons use.
    pub preset_path: String,
    screenshots: u32,
    view_size_points: egui::Vec2,
    view_rect: egui::Rect,
    image_size: (u32, u32),
    render_error: Option<String>,
}

fn open_scene(name: &str) -> Result<Scene, String> {
    if protok_scene::builtin::PREVIEW_MESHES.contains(&name)
        && !protok_scene::builtin::SCENES
            .iter()
            .any(|(n, _)| *n == name)
    {
        protok_scene::builtin::preview(name).map_err(|e| e.to_string())
    } else {
        protok_scene::open(name).map_err(|e| e.to_string())
    }
}

/// The name under which a preview mesh appears in the scene list (the `teapot` scene and
/// the `teapot` mesh differ: the mesh is alone, without a floor).
fn preview_name(mesh: &str) -> String {
    if protok_scene::builtin::SCENES
        .iter()
        .any(|(n, _)| *n == mesh)
    {
        format!("mesh:{mesh}")
    } else {
        mesh.to_string()
    }
}

fn open_scene_or_mesh(name: &str) -> Result<Scene, String> {
    match name.strip_prefix("mesh:") {
        Some(m) => protok_scene::builtin::preview(m).map_err(|e| e.to_string()),
        None => open_scene(name),
    }
}

/// Linear [0, 1] to 8-bit sRGB, through a table (display only: 4096 steps).
fn srgb8(x: f32) -> u8 {
    static LUT: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    let lut = LUT.get_or_init(|| {
        (0..4096)
            .map(|i| {
                let l = i as f32 / 4095.0;
                let s = if l <= 0.003_130_8 {
                    l * 12.92
                } else {
                    1.055 * l.powf(1.0 / 2.4) - 0.055
                };
                (s * 255.0 + 0.5) as u8
            })
            .collect()
    });
    let i = (x.clamp(0.0, 1.0) * 4095.0 + 0.5) as usize;
    lut[i.min(4095)]
}

/// A rendered image as sRGB RGBA8 for display: rows in parallel, read a tile's run at a time.
fn display_bytes(img: &ColorTarget) -> Vec<u8> {
    use rayon::prelude::*;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if img.format() != ColorFormat::Rgba32Float {
        return img
            .read_linear()
            .iter()
            .flat_map(|p| [srgb8(p.x), srgb8(p.y), srgb8(p.z), 255])
            .collect();
    }
    let mut out = vec![0u8; w * h * 4];
    out.par_chunks_mut(w * 4).enumerate().for_each_init(
        || vec![0u8; w * 16],
        |buf, (y, row)| {
            // Cannot fail: the row is inside and the buffer its size.
            let _ = img.read_row(y as u32, buf);
            for (px, o) in buf.chunks_exact(16).zip(row.chunks_exact_mut(4)) {
                let c = |k: usize| f32::from_le_bytes([px[k], px[k + 1], px[k + 2], px[k + 3]]);
                o.copy_from_slice(&[srgb8(c(0)), srgb8(c(4)), srgb8(c(8)), 255]);
            }
        },
    );
    out
}

/// The window's pixels (row-major RGBA8, opaque black) with the 3D view's picture `img`
/// (`iw` x `ih`) stretched over `rect` (x, y, width, height in pixels, clipped to the
/// window), bilinearly when the sizes differ (a render scale below 1).
fn compose(width: u32, height: u32, rect: [i64; 4], img: &[u8], iw: u32, ih: u32) -> Vec<u8> {
    use rayon::prelude::*;
    let (w, h) = (width as usize, height as usize);
    let mut out: Vec<u8> = [0, 0, 0, 255].repeat(w * h);
    let [rx, ry, rw, rh] = rect;
    if rw <= 0 || rh <= 0 || iw == 0 || ih == 0 || img.len() != (iw * ih * 4) as usize {
        return out;
    }
    let x0 = rx.clamp(0, w as i64) as usize;
    let x1 = (rx + rw).clamp(0, w as i64) as usize;
    let same = rw == iw as i64 && rh == ih as i64;
    out.par_chunks_mut(w * 4).enumerate().for_each(|(y, row)| {
        let yy = y as i64 - ry;
        if yy < 0 || yy >= rh || x1 <= x0 {
            return;
        }
        if same {
            let start = (yy as usize * iw as usize + (x0 as i64 - rx) as usize) * 4;
            row[x0 * 4..x1 * 4].copy_from_slice(&img[start..start + (x1 - x0) * 4]);
            return;
        }
        // Texel centres: v = (yy + 0.5) ih / rh - 0.5, weights in 8-bit fixed point.
        let fy = (((yy as f32 + 0.5) * ih as f32 / rh as f32 - 0.5).max(0.0) * 256.0) as u32;
        let (ty0, wy) = ((fy >> 8).min(ih - 1), fy & 255);
        let ty1 = (ty0 + 1).min(ih - 1);
        for x in x0..x1 {
            let xx = x as i64 - rx;
            let fx = (((xx as f32 + 0.5) * iw as f32 / rw as f32 - 0.5).max(0.0) * 256.0) as u32;
            let (tx0, wx) = ((fx >> 8).min(iw - 1), fx & 255);
            let tx1 = (tx0 + 1).min(iw - 1);
            let at = |tx: u32, ty: u32, c: usize| img[((ty * iw + tx) * 4) as usize + c] as u32;
            for c in 0..3 {
                let top = at(tx0, ty0, c) * (256 - wx) + at(tx1, ty0, c) * wx;
                let bottom = at(tx0, ty1, c) * (256 - wx) + at(tx1, ty1, c) * wx;
                row[x * 4 + c] = ((top * (256 - wy) + bottom * wy + (1 << 15)) >> 16) as u8;
            }
        }
    });
    out
}

impl Viewer {
    /// Opens the scene and the effect.
    pub fn new(o: &Options) -> Result<Viewer, String> {
        let registry = Registry::with_builtin();
        let effect = EffectSlot::open(&o.effect, o.technique.as_deref(), &o.sets, &registry)?;
        let scene = open_scene_or_mesh(&o.scene)?;
        let device = Device::new(o.threads).map_err(|e| e.to_string())?;
        let scale = o.render_scale.clamp(0.1, 1.0);
        let mut files = Vec::new();
        if Path::new(&o.scene).is_file() {
            files.push(o.scene.clone());
        }
        let egui = egui::Context::default();
        egui.set_visuals(egui::Visuals::dark());
        Ok(Viewer {
            device,
            registry,
            camera: CameraRig::for_scene(&scene),
            scene_name: o.scene.clone(),
            scene,
            files,
            preset_path: format!("{}.preset.json", effect.runner.effect().name),
            effect,
            view: ViewMode::Final,
            render_scale: scale,
            scale_now: scale,
            auto_scale: o.auto_scale,
            show_timings: o.show_timings,
            egui,
            painter: Painter::new(),
            window: None,
            timings: Timings::default(),
            smoothed: 0.0,
            frames_since_scale: 0,
            frames: 0,
            present_seconds: 0.0,
            log: Vec::new(),
            messages: Vec::new(),
            screenshots: 0,
            view_size_points: egui::Vec2::new(640.0, 480.0),
            view_rect: egui::Rect::NOTHING,
            image_size: (1, 1),
            render_error: None,
        })
    }

    /// The egui context (the front end feeds it input through egui-winit).
    pub fn egui(&self) -> &egui::Context {
        &self.egui
    }

    /// Lines for the front end to print (reloads, screenshots, errors), taken once.
    pub fn take_messages(&mut self) -> Vec<String> {
        std::mem::take(&mut self.messages)
    }

    fn say(&mut self, m: String) {
        self.log.push(m.clone());
        if self.log.len() > 6 {
            self.log.remove(0);
        }
        self.messages.push(m);
    }

    /// Frames rendered so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The last frame as shown in the window (sRGB-encoded RGBA8).
    pub fn window_image(&self) -> Option<&ColorTarget> {
        self.window.as_ref()
    }

    /// The front end reports how long showing the last frame took.
    pub fn note_present(&mut self, seconds: f64) {
        self.present_seconds = seconds;
    }

    /// The 3D view's size in pixels at the current scale.
    pub fn view_pixels(&self, pixels_per_point: f32) -> (u32, u32) {
        let s = self.view_size_points * pixels_per_point * self.scale_now;
        ((s.x.round() as u32).max(1), (s.y.round() as u32).max(1))
    }

    /// Renders one frame at `size` (pixels): reloads a changed effect file, builds the
    /// panel from `input`, renders the 3D view and paints everything into
    /// [`Viewer::window_image`]. Returns egui's platform output (cursor, links).
    pub fn frame(
        &mut self,
        mut input: egui::RawInput,
        size: (u32, u32),
    ) -> Result<egui::PlatformOutput, String> {
        let start = Instant::now();
        let ppp = input
            .viewports
            .get(&egui::ViewportId::ROOT)
            .and_then(|v| v.native_pixels_per_point)
            .unwrap_or(1.0);
        if input.screen_rect.is_none() {
            input.screen_rect = Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.0 as f32, size.1 as f32) / ppp,
            ));
        }
        match self.effect.poll(&self.registry) {
            Some(Reload::Loaded) => {
                let m = format!("reloaded {}", self.effect.name);
                self.say(m)
            }
            Some(Reload::Failed(e)) => self.say(format!("reload failed: {e}")),
            None => {}
        }
        // The panel.
        let ctx = self.egui.clone();
        let mut actions = Vec::new();
        let full = ctx.run(input, |ctx| self.build_ui(ctx, &mut actions));
        for a in actions {
            if let Err(e) = self.act(a) {
                self.say(format!("error: {e}"));
            }
        }
        let ui_done = Instant::now();
        // The 3D view.
        let (w, h) = self.view_pixels(ppp);
        let t_scene = Instant::now();
        let view = match self.render_view(w, h) {
            Ok(v) => {
                self.image_size = (v.0, v.1);
                self.render_error = None;
                v
            }
            Err(e) => {
                if self.render_error.as_ref() != Some(&e) {
                    self.say(format!("render error: {e}"));
                }
                self.render_error = Some(e);
                (1, 1, vec![0, 0, 0, 255])
            }
        };
        let scene_s = t_scene.elapsed().as_secs_f64();
        // Paint.
        let t_tess = Instant::now();
        let prims = ctx.tessellate(full.shapes, full.pixels_per_point);
        let tess_s = t_tess.elapsed().as_secs_f64();
        let t_paint = Instant::now();
        self.painter.update_textures(&full.textures_delta)?;
        let window = match self.window.take() {
            Some(t) if (t.width(), t.height()) == size => t,
            _ => ColorTarget::new(size.0.max(1), size.1.max(1), ColorFormat::Rgba8Unorm)
                .map_err(|e| e.to_string())?,
        };
        let mut window = window;
        // The view is copied in (stretched when the render scale is below 1); the panel's
        // mesh that stands for it names a texture the painter does not hold, so the
        // painter skips it and paints everything else over the copy.
        let r = self.view_rect * ppp;
        let rect = [
            r.min.x.round() as i64,
            r.min.y.round() as i64,
            r.width().round() as i64,
            r.height().round() as i64,
        ];
        let pixels = compose(size.0.max(1), size.1.max(1), rect, &view.2, view.0, view.1);
        window.write_pixels(&pixels).map_err(|e| e.to_string())?;
        self.painter
            .paint(&self.device, &mut window, &prims, full.pixels_per_point)?;
        self.window = Some(window);
        let paint_s = t_paint.elapsed().as_secs_f64();
        self.frames += 1;
        let total = start.elapsed().as_secs_f64() + self.present_seconds;
        self.timings.frame = total;
        self.timings.scene = scene_s;
        self.timings.ui = (ui_done - start).as_secs_f64() + tess_s;
        self.timings.paint = paint_s;
        self.timings.present = self.present_seconds;
        self.adapt_scale(total);
        Ok(full.platform_output)
    }

    /// The automatic render scale: every 5 frames, while the smoothed frame time is above
    /// 1/30 s, the scale shrinks by the square root of the ratio (the view's pixels are the
    /// part of the frame that scales), at most to 0.7 of itself and never below 0.25; well
    /// below 1/30 s it grows back toward the user's scale.
    fn adapt_scale(&mut self, seconds: f64) {
        self.smoothed = if self.smoothed == 0.0 {
            seconds
        } else {
            self.smoothed * 0.7 + seconds * 0.3
        };
        self.frames_since_scale += 1;
        if !self.auto_scale {
            self.scale_now = self.render_scale;
            return;
        }
        if self.frames_since_scale >= 5 {
            let ratio = (TARGET_FRAME_SECONDS / self.smoothed.max(1e-6)) as f32;
            let next = if ratio < 0.95 {
                self.scale_now * ratio.sqrt().clamp(0.7, 0.97)
            } else if ratio > 1.4 {
                self.scale_now * (ratio * 0.85).sqrt().min(1.1)
            } else {
                self.scale_now
            };
            let next = next.clamp(0.25, self.render_scale);
            if next != self.scale_now {
                self.scale_now = next;
                self.frames_since_scale = 0;
            }
        }
        self.scale_now = self.scale_now.min(self.render_scale);
    }

    /// The 3D view's picture: width, height, sRGB RGBA8 bytes.
    fn render_view(&mut self, w: u32, h: u32) -> Result<(u32, u32, Vec<u8>), String> {
        let camera = self.camera.camera();
        let settings = FrameSettings {
            width: w,
            height: h,
            ssaa: 1,
        };
        self.effect.runner.time = self.frames as f32 / 30.0;
        self.timings.passes.clear();
        if let ViewMode::Debug(v) = self.view {
            let (img, _) = render_view(&self.device, &self.scene, &camera, w, h, v)
                .map_err(|e| e.to_string())?;
            return Ok((w, h, display_bytes(&img)));
        }
        let frame = self
            .effect
            .runner
            .render(
                &self.device,
                &self.registry,
                &self.scene,
                &camera,
                &settings,
            )
            .map_err(|e| e.to_string())?;
        self.timings.passes = frame
            .passes
            .iter()
            .map(|p| (p.name.clone(), p.seconds))
            .collect();
        match &self.view {
            ViewMode::Final | ViewMode::Debug(_) => Ok((w, h, display_bytes(&frame.image))),
            ViewMode::FrameDepth => {
                let d = self
                    .effect
                    .runner
                    .frame_depth()
                    .ok_or("this technique has no frame depth buffer")?;
                Ok((d.width(), d.height(), depth_picture(d)))
            }
            ViewMode::Target(name) => match self.effect.runner.target(name) {
                Some(TargetView::Color(c)) => Ok((c.width(), c.height(), target_picture(name, c))),
                Some(TargetView::Depth(d)) => Ok((d.width(), d.height(), depth_picture(d))),
                None => Err(format!(
                    "effect `{}` has no target `{name}` (it writes: {})",
                    self.effect.runner.effect().name,
                    self.effect.runner.written_targets().join(", ")
                )),
            },
        }
    }

    fn act(&mut self, a: Action) -> Result<(), String> {
        match a {
            Action::Scene(s) => self.open_scene(&s),
            Action::Effect(e) => self.open_effect(&e),
            Action::Technique(t) => self.effect.set_technique(&t),
            Action::Reload => {
                match self.effect.reload(&self.registry) {
                    Reload::Loaded => {
                        let m = format!("reloaded {}", self.effect.name);
                        self.say(m)
                    }
                    Reload::Failed(e) => self.say(format!("reload failed: {e}")),
                }
                Ok(())
            }
            Action::SavePreset => {
                let p = PathBuf::from(&self.preset_path);
                self.save_preset(&p)
            }
            Action::LoadPreset => {
                let p = PathBuf::from(&self.preset_path);
                self.load_preset(&p)
            }
            Action::Screenshot => {
                self.screenshots += 1;
                let p = PathBuf::from(format!("protok_view_{:04}.png", self.screenshots));
                self.screenshot(&p)
            }
            Action::ResetCamera => {
                self.camera = CameraRig::for_scene(&self.scene);
                Ok(())
            }
        }
    }

    /// Opens a scene (built-in, preview mesh, `mesh:NAME` or file); the camera starts at
    /// its default view.
    pub fn open_scene(&mut self, name: &str) -> Result<(), String> {
        let s = open_scene_or_mesh(name)?;
        let mode = self.camera.mode;
        self.camera = CameraRig::for_scene(&s);
        self.camera.mode = mode;
        self.scene = s;
        self.scene_name = name.to_string();
        if Path::new(name).is_file() && !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
        Ok(())
    }

    /// Opens another effect (built-in name or file).
    pub fn open_effect(&mut self, name: &str) -> Result<(), String> {
        self.effect = EffectSlot::open(name, None, &[], &self.registry)?;
        self.preset_path = format!("{}.preset.json", self.effect.runner.effect().name);
        if let ViewMode::Target(_) | ViewMode::FrameDepth = self.view {
            self.view = ViewMode::Final;
        }
        Ok(())
    }

    /// Applies a command that changes state (the script's, and tests'). Frame-related
    /// commands (`wait`, `wait_reload`, `quit`) are the script runner's and do nothing here.
    pub fn apply(&mut self, c: &Command) -> Result<(), String> {
        match c {
            Command::Set(n, v) => self
                .effect
                .runner
                .params_mut()
                .set_str(n, v)
                .map_err(|e| e.to_string()),
            Command::Technique(t) => self.effect.set_technique(t),
            Command::View(v) => {
                self.view = ViewMode::parse(v)?;
                Ok(())
            }
            Command::Scene(s) => self.open_scene(s),
            Command::Effect(e) => self.open_effect(e),
            Command::Camera(m) => {
                self.camera.mode = *m;
                Ok(())
            }
            Command::Orbit(dx, dy) => {
                self.camera.drag_turn(*dx, *dy);
                Ok(())
            }
            Command::Zoom(s) => {
                self.camera.zoom(*s);
                Ok(())
            }
            Command::Scale(f) => {
                self.render_scale = f.clamp(0.1, 1.0);
                self.scale_now = self.render_scale;
                Ok(())
            }
            Command::AutoScale(on) => {
                self.auto_scale = *on;
                if !on {
                    self.scale_now = self.render_scale;
                }
                Ok(())
            }
            Command::Screenshot(p) => self.screenshot(p),
            Command::SavePreset(p) => self.save_preset(p),
            Command::LoadPreset(p) => self.load_preset(p),
            Command::Wait(_) | Command::WaitReload(_) | Command::Quit => Ok(()),
        }
    }

    /// Saves the window's last frame as PNG.
    pub fn screenshot(&mut self, path: &Path) -> Result<(), String> {
        let img = self.window.as_ref().ok_or("no frame rendered yet")?;
        if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        img.save_png(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        self.say(format!("screenshot {}", path.display()));
        Ok(())
    }

    /// The effect's technique and parameter values.
    pub fn preset(&self) -> Preset {
        let p = self.effect.runner.params();
        Preset {
            effect: self.effect.runner.effect().name.clone(),
            technique: self.effect.runner.technique().name.clone(),
            parameters: p
                .decls()
                .iter()
                .filter_map(|d| p.get(&d.name).map(|v| (d.name.clone(), v.to_text())))
                .collect(),
        }
    }

    /// Writes [`Viewer::preset`] as JSON.
    pub fn save_preset(&mut self, path: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(&self.preset()).map_err(|e| e.to_string())?;
        std::fs::write(path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))?;
        self.say(format!("saved preset {}", path.display()));
        Ok(())
    }

    /// Reads a preset: its technique (when the effect has it) and every parameter value;
    /// values the effect does not declare, or that do not parse, are reported and skipped.
    pub fn load_preset(&mut self, path: &Path) -> Result<(), String> {
        let limits = protok::Limits {
            max_allocation: protok_fx::MAX_EFFECT_FILE_BYTES,
            ..protok::Limits::DEFAULT
        };
        limits.check_file(path).map_err(|e| e.to_string())?;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let preset: Preset =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut problems = Vec::new();
        if preset.effect != self.effect.runner.effect().name {
            problems.push(format!(
                "made for effect `{}`, applied to `{}`",
                preset.effect,
                self.effect.runner.effect().name
            ));
        }
        if self.effect.runner.technique().name != preset.technique {
            if let Err(e) = self.effect.set_technique(&preset.technique) {
                problems.push(e);
            }
        }
        for (n, v) in &preset.parameters {
            if let Err(e) = self.effect.runner.params_mut().set_str(n, v) {
                problems.push(e.to_string());
            }
        }
        if problems.is_empty() {
            self.say(format!("loaded preset {}", path.display()));
            Ok(())
        } else {
            Err(format!("{}: {}", path.display(), problems.join("; ")))
        }
    }

    /// The side panel and the 3D view's area.
    fn build_ui(&mut self, ctx: &egui::Context, actions: &mut Vec<Action>) {
        let keys = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::F12),
                i.key_pressed(egui::Key::F5),
                i.key_pressed(egui::Key::Tab),
            )
        });
        if !ctx.wants_keyboard_input() {
            if keys.0 {
                actions.push(Action::Screenshot);
            }
            if keys.1 {
                actions.push(Action::Reload);
            }
            if keys.2 {
                self.camera.mode = match self.camera.mode {
                    CameraMode::Orbit => CameraMode::Fly,
                    CameraMode::Fly => CameraMode::Orbit,
                };
            }
        }
        // A fixed width: the 3D view keeps its size whatever the panel shows (an error,
        // a long file name), so frames compare and the render scale means the same.
        egui::SidePanel::right("panel")
            .resizable(false)
            .exact_width(PANEL_WIDTH)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.panel(ui, actions));
            });
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ctx, |ui| self.view_area(ui));
    }

    fn view_area(&mut self, ui: &mut egui::Ui) {
        let rect = ui.max_rect();
        self.view_size_points = rect.size();
        let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        // Debug targets keep their own aspect (a square shadow atlas); the rest fill it.
        let shown = match self.view {
            ViewMode::Target(_) | ViewMode::FrameDepth => {
                let (iw, ih) = (
                    self.image_size.0.max(1) as f32,
                    self.image_size.1.max(1) as f32,
                );
                let s = (rect.width() / iw).min(rect.height() / ih);
                egui::Rect::from_center_size(rect.center(), egui::vec2(iw * s, ih * s))
            }
            _ => rect,
        };
        self.view_rect = shown;
        ui.painter().image(
            TextureId::User(VIEW_TEXTURE),
            shown,
            egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        let d = resp.drag_delta();
        if resp.dragged_by(egui::PointerButton::Primary) {
            self.camera.drag_turn(d.x, d.y);
        } else if resp.dragged_by(egui::PointerButton::Secondary)
            || resp.dragged_by(egui::PointerButton::Middle)
        {
            self.camera.drag_pan(d.x, d.y, rect.height());
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.raw_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom(scroll / 50.0);
            }
        }
        if self.camera.mode == CameraMode::Fly && !ui.ctx().wants_keyboard_input() {
            let (dir, dt, fast) = ui.input(|i| {
                let k = |key| if i.key_down(key) { 1.0 } else { 0.0 };
                (
                    Vec3::new(
                        k(egui::Key::D) - k(egui::Key::A),
                        k(egui::Key::E) - k(egui::Key::Q),
                        k(egui::Key::W) - k(egui::Key::S),
                    ),
                    i.stable_dt.min(0.1),
                    i.modifiers.shift,
                )
            });
            if dir != Vec3::ZERO {
                self.camera.fly(dir, dt, fast);
                ui.ctx().request_repaint();
            }
        }
        if !self.show_timings {
            return;
        }
        // Frame time in the corner of the view.
        let t = &self.timings;
        let fps = if t.frame > 0.0 { 1.0 / t.frame } else { 0.0 };
        let text = format!(
            "{:.1} ms ({fps:.0} fps) · scale {:.2}{}",
            t.frame * 1e3,
            self.scale_now,
            if self.auto_scale { " auto" } else { "" }
        );
        let pos = rect.left_top() + egui::vec2(8.0, 6.0);
        ui.painter().text(
            pos + egui::vec2(1.0, 1.0),
            egui::Align2::LEFT_TOP,
            &text,
            egui::FontId::monospace(13.0),
            Color32::BLACK,
        );
        ui.painter().text(
            pos,
            egui::Align2::LEFT_TOP,
            &text,
            egui::FontId::monospace(13.0),
            Color32::from_rgb(255, 240, 160),
        );
    }

    fn panel(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        ui.heading("protok view");
        // Timing.
        let t = self.timings.clone();
        let show = self.show_timings;
        egui::CollapsingHeader::new("Frame time")
            .default_open(true)
            .show(ui, |ui| {
                if !show {
                    ui.small("(hidden)");
                    return;
                }
                ui.monospace(format!(
                    "frame {:6.1} ms\n  3D view {:6.1} ms\n  panel   {:6.1} ms\n  paint   {:6.1} ms\n  present {:6.1} ms",
                    t.frame * 1e3,
                    t.scene * 1e3,
                    t.ui * 1e3,
                    t.paint * 1e3,
                    t.present * 1e3
                ));
                for (name, s) in &t.passes {
                    ui.monospace(format!("    pass {name:<10} {:6.1} ms", s * 1e3));
                }
            });
        // Scene and camera.
        egui::CollapsingHeader::new("Scene")
            .default_open(true)
            .show(ui, |ui| {
                let mut choice = self.scene_name.clone();
                egui::ComboBox::from_id_salt("scene")
                    .selected_text(&choice)
                    .width(200.0)
                    .show_ui(ui, |ui| {
                        ui.label("Meshes");
                        for m in protok_scene::builtin::PREVIEW_MESHES {
                            let n = preview_name(m);
                            ui.selectable_value(&mut choice, n.clone(), n);
                        }
                        ui.separator();
                        ui.label("Scenes");
                        for (n, d) in protok_scene::builtin::SCENES {
                            ui.selectable_value(&mut choice, n.to_string(), *n)
                                .on_hover_text(*d);
                        }
                        if !self.files.is_empty() {
                            ui.separator();
                            ui.label("Files");
                            for f in &self.files {
                                ui.selectable_value(&mut choice, f.clone(), f.as_str());
                            }
                        }
                    });
                if choice != self.scene_name {
                    actions.push(Action::Scene(choice));
                }
                ui.horizontal(|ui| {
                    ui.label("Camera");
                    ui.radio_value(&mut self.camera.mode, CameraMode::Orbit, "orbit");
                    ui.radio_value(&mut self.camera.mode, CameraMode::Fly, "fly");
                    if ui.button("reset").clicked() {
                        actions.push(Action::ResetCamera);
                    }
                });
                ui.add(egui::Slider::new(&mut self.render_scale, 0.1..=1.0).text("render scale"));
                ui.checkbox(&mut self.auto_scale, "lower the scale below 30 fps");
                if !self.auto_scale {
                    self.scale_now = self.render_scale;
                }
            });
        // Effect, technique, view.
        egui::CollapsingHeader::new("Effect")
            .default_open(true)
            .show(ui, |ui| self.effect_panel(ui, actions));
        // Parameters, grouped.
        self.parameter_panel(ui);
        // Lights of the scene.
        egui::CollapsingHeader::new("Scene lights")
            .default_open(false)
            .show(ui, |ui| self.light_panel(ui));
        if !self.log.is_empty() {
            ui.separator();
            for l in &self.log {
                ui.small(l);
            }
        }
        ui.separator();
        ui.small("drag: turn · right drag: pan · wheel: zoom · Tab: orbit/fly (W A S D Q E) · F5: reload · F12: screenshot");
    }

    fn effect_panel(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let mut choice = self.effect.name.clone();
        // A file shows by its name (the full path is below, and would widen the panel).
        let shown = Path::new(&choice)
            .file_name()
            .filter(|_| self.effect.file.is_some())
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| choice.clone());
        egui::ComboBox::from_id_salt("effect")
            .selected_text(shown)
            .width(200.0)
            .show_ui(ui, |ui| {
                for n in protok_fx::builtin_effect_names() {
                    ui.selectable_value(&mut choice, n.clone(), n);
                }
                if let Some(f) = &self.effect.file {
                    let f = f.to_string_lossy().into_owned();
                    let n = Path::new(&f)
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_else(|| f.clone());
                    ui.selectable_value(&mut choice, f.clone(), n)
                        .on_hover_text(&f);
                }
            });
        if choice != self.effect.name {
            actions.push(Action::Effect(choice));
        }
        let fx = self.effect.runner.effect();
        if !fx.description.is_empty() {
            ui.small(&fx.description);
        }
        let current = self.effect.runner.technique().name.clone();
        let mut tech = current.clone();
        egui::ComboBox::from_label("technique")
            .selected_text(&tech)
            .show_ui(ui, |ui| {
                for t in &fx.techniques {
                    ui.selectable_value(&mut tech, t.name.clone(), &t.name)
                        .on_hover_text(&t.description);
                }
            });
        if tech != current {
            actions.push(Action::Technique(tech));
        }
        let mut view = self.view.name();
        let targets: Vec<String> = self
            .effect
            .runner
            .written_targets()
            .iter()
            .map(|s| s.to_string())
            .collect();
        egui::ComboBox::from_label("view")
            .selected_text(&view)
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut view, "final".to_string(), "final");
                for v in DebugView::ALL {
                    ui.selectable_value(&mut view, v.name().to_string(), v.name());
                }
                ui.selectable_value(&mut view, "frame_depth".to_string(), "frame_depth");
                for t in &targets {
                    let n = format!("target:{t}");
                    ui.selectable_value(&mut view, n.clone(), n);
                }
            });
        if view != self.view.name() {
            if let Ok(v) = ViewMode::parse(&view) {
                self.view = v;
            }
        }
        if let Some(e) = &self.render_error {
            ui.colored_label(Color32::from_rgb(255, 130, 110), e);
        }
        if let Some(file) = &self.effect.file {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!("watching {}", file.display())).small(),
                )
                .wrap(),
            );
            if ui.button("reload now").clicked() {
                actions.push(Action::Reload);
            }
        }
        if let Some(err) = &self.effect.error {
            egui::Frame::new()
                .fill(Color32::from_rgb(70, 20, 20))
                .inner_margin(6.0)
                .show(ui, |ui| {
                    ui.colored_label(
                        Color32::from_rgb(255, 150, 130),
                        "the file has an error; the last good version runs:",
                    );
                    ui.add(
                        egui::Label::new(
                            egui::RichText::new(err)
                                .monospace()
                                .color(Color32::from_rgb(255, 210, 200)),
                        )
                        .wrap(),
                    );
                });
        }
        ui.horizontal(|ui| {
            ui.label("preset");
            ui.add(egui::TextEdit::singleline(&mut self.preset_path).desired_width(140.0));
            if ui.button("save").clicked() {
                actions.push(Action::SavePreset);
            }
            if ui.button("load").clicked() {
                actions.push(Action::LoadPreset);
            }
        });
    }

    fn parameter_panel(&mut self, ui: &mut egui::Ui) {
        let decls = self.effect.runner.params().decls().to_vec();
        let mut groups: Vec<String> = Vec::new();
        for d in &decls {
            let g = d.ui.group.clone().unwrap_or_else(|| "Parameters".into());
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        for g in groups {
            egui::CollapsingHeader::new(&g)
                .id_salt(("group", &g))
                .default_open(true)
                .show(ui, |ui| {
                    for d in decls
                        .iter()
                        .filter(|d| d.ui.group.as_deref().unwrap_or("Parameters") == g)
                    {
                        let Some(mut v) = self.effect.runner.params().get(&d.name).cloned() else {
                            continue;
                        };
                        let changed = ui
                            .push_id(&d.name, |ui| crate::widgets::param_widget(ui, d, &mut v))
                            .inner;
                        if changed {
                            let _ = self.effect.runner.params_mut().set(&d.name, v);
                        }
                    }
                });
        }
    }

    fn light_panel(&mut self, ui: &mut egui::Ui) {
        if self.scene.lights.is_empty() {
            ui.small("the scene has no lights");
        }
        for (i, l) in self.scene.lights.iter_mut().enumerate() {
            let kind = match l.kind {
                LightKind::Directional => "directional",
                LightKind::Point => "point",
                LightKind::Spot { .. } => "spot",
            };
            ui.push_id(("light", i), |ui| {
                ui.label(format!("light {i}: {kind}"));
                ui.horizontal(|ui| {
                    let mut c = egui::Rgba::from_rgb(l.color.x, l.color.y, l.color.z);
                    if egui::color_picker::color_edit_button_rgba(
                        ui,
                        &mut c,
                        egui::color_picker::Alpha::Opaque,
                    )
                    .changed()
                    {
                        l.color = Vec3::new(c.r(), c.g(), c.b());
                    }
                    ui.add(
                        egui::DragValue::new(&mut l.intensity)
                            .speed(0.05)
                            .range(0.0..=1e5)
                            .prefix("intensity "),
                    );
                });
                if !matches!(l.kind, LightKind::Point) {
                    let d = l.direction.normalize_or(Vec3::NEG_Y);
                    let mut az = d.z.atan2(d.x).to_degrees();
                    let mut el = (-d.y).clamp(-1.0, 1.0).asin().to_degrees();
                    let a = ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth"));
                    let e = ui.add(egui::Slider::new(&mut el, -89.0..=89.0).text("elevation"));
                    if a.changed() || e.changed() {
                        let (az, el) = (az.to_radians(), el.to_radians());
                        l.direction =
                            Vec3::new(az.cos() * el.cos(), -el.sin(), az.sin() * el.cos());
                    }
                }
                if !matches!(l.kind, LightKind::Directional) {
                    ui.horizontal(|ui| {
                        ui.label("position");
                        for c in [&mut l.position.x, &mut l.position.y, &mut l.position.z] {
                            ui.add(egui::DragValue::new(c).speed(0.05));
                        }
                    });
                }
            });
        }
    }
}

/// A texture parameter's choices: the built-in names.
pub const TEXTURE_NAMES: &[&str] = &[
    "white",
    "black",
    "flat_normal",
    "checker",
    "bricks",
    "bricks_normal",
    "noise",
    "sky",
];
