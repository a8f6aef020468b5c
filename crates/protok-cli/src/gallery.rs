//! `protok inspect` (every pass of one frame as pictures, plus a JSON summary) and
//! `protok gallery` (every built-in scene and view, with an index.html).
use crate::render_cmd::{load_scene, write_atomically};
use protok::{Device, DrawStats};
use protok_scene::debug::{depth_picture, render_view, stencil_picture, target_picture, DebugView};
use protok_scene::render::{render, FrameSettings};
use protok_scene::scene::Scene;
use std::path::Path;
use std::time::Instant;

/// One pass of an inspected frame.
#[derive(Clone, Debug)]
pub struct PassReport {
    /// Pass name (also the picture's file stem).
    pub name: String,
    /// Draw calls.
    pub draws: usize,
    /// Pipeline counters summed over the draws.
    pub stats: DrawStats,
    /// Wall time in ms.
    pub ms: f64,
}

impl PassReport {
    fn json(&self) -> serde_json::Value {
        let s = &self.stats;
        serde_json::json!({
            "name": self.name,
            "draws": self.draws,
            "vertices_shaded": s.vertices_shaded,
            "primitives_in": s.primitives_in,
            "primitives_rasterized": s.primitives_rasterized,
            "quads": s.raster.quads,
            "fragments_covered": s.raster.fragments_covered,
            "fragments_shaded": s.raster.fragments_shaded,
            "fragments_discarded": s.raster.fragments_discarded,
            "stencil_failed": s.raster.stencil_failed,
            "depth_failed": s.raster.depth_failed,
            "fragments_written": s.raster.fragments_written,
            "ms": (self.ms * 1000.0).round() / 1000.0,
        })
    }
}

fn save(img: &protok::ColorTarget, path: &Path) -> Result<(), String> {
    write_atomically(path, |tmp| img.save_png(tmp).map_err(|e| e.to_string()))
}

/// Renders the final frame and every debug view of `scene` into `dir`; returns the passes.
pub fn inspect_scene(
    device: &Device,
    scene: &Scene,
    size: (u32, u32),
    dir: &Path,
    prefix: &str,
) -> Result<Vec<PassReport>, String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
    let camera = scene.default_camera();
    let mut passes = Vec::new();
    let t = Instant::now();
    let (img, stats) = render(
        device,
        scene,
        &camera,
        &FrameSettings {
            width: size.0,
            height: size.1,
            ssaa: 1,
        },
    )
    .map_err(|e| e.to_string())?;
    passes.push(PassReport {
        name: "forward".into(),
        draws: scene.instances.len(),
        stats,
        ms: t.elapsed().as_secs_f64() * 1000.0,
    });
    save(&img, &dir.join(format!("{prefix}final.png")))?;
    for view in DebugView::ALL {
        let t = Instant::now();
        let (img, stats) =
            render_view(device, scene, &camera, size.0, size.1, view).map_err(|e| e.to_string())?;
        passes.push(PassReport {
            name: view.name().into(),
            draws: scene.instances.len(),
            stats,
            ms: t.elapsed().as_secs_f64() * 1000.0,
        });
        save(&img, &dir.join(format!("{prefix}{}.png", view.name())))?;
    }
    Ok(passes)
}

/// `protok inspect`: pictures of every pass and `summary.json`.
pub fn inspect(
    scene_name: &str,
    size: (u32, u32),
    dir: &Path,
    threads: usize,
) -> Result<(), String> {
    let scene = load_scene(scene_name)?;
    let device = Device::new(threads).map_err(|e| e.to_string())?;
    let passes = inspect_scene(&device, &scene, size, dir, "")?;
    let summary = serde_json::json!({
        "scene": scene.name,
        "width": size.0,
        "height": size.1,
        "threads": device.threads(),
        "instances": scene.instances.len(),
        "lights": scene.lights.len(),
        "passes": passes.iter().map(PassReport::json).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    write_atomically(&dir.join("summary.json"), |tmp| {
        std::fs::write(tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))
    })
}

/// `protok gallery`: every built-in scene, and the debug views of one, with `index.html`.
pub fn gallery(
    dir: &Path,
    size: (u32, u32),
    threads: usize,
    progress: bool,
) -> Result<usize, String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
    let device = Device::new(threads).map_err(|e| e.to_string())?;
    let scenes = protok_scene::builtin::SCENES;
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new(
            (scenes.len()
                + GALLERY_EFFECTS.len()
                + protok_fx::geometry::DEMOS.len()
                + protok_fx::texturing::DEMOS.len()) as u64
                + 1,
        );
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut cards = Vec::new();
    for (name, what) in scenes {
        if let Some(b) = &bar {
            b.set_message(name.to_string());
        }
        let scene = protok_scene::builtin::scene(name).map_err(|e| e.to_string())?;
        let t = Instant::now();
        let (img, stats) = render(
            &device,
            &scene,
            &scene.default_camera(),
            &FrameSettings {
                width: size.0,
                height: size.1,
                ssaa: 2,
            },
        )
        .map_err(|e| e.to_string())?;
        let ms = t.elapsed().as_secs_f64() * 1000.0;
        save(&img, &dir.join(format!("{name}.png")))?;
        cards.push(card(
            &format!("{name}.png"),
            name,
            what,
            &format!(
                "1 forward pass, {} draws, {} triangles rasterized, 2x2 supersampling",
                scene.instances.len(),
                stats.primitives_rasterized
            ),
            ms,
        ));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let registry = protok_fx::Registry::with_builtin();
    for (effect, technique, scene_name, what, sets) in GALLERY_EFFECTS {
        if let Some(b) = &bar {
            b.set_message(format!("{effect}/{technique}"));
        }
        let choice = crate::render_cmd::EffectChoice {
            name: effect.to_string(),
            technique: Some(technique.to_string()),
            sets: sets.iter().map(|s| s.to_string()).collect(),
        };
        let scene = protok_scene::builtin::scene(scene_name).map_err(|e| e.to_string())?;
        let t = Instant::now();
        let (fx, frame) = effect_frame(&device, &registry, &choice, &scene, size)?;
        let ms = t.elapsed().as_secs_f64() * 1000.0;
        let file = format!("fx_{effect}_{technique}_{scene_name}.png");
        save(&frame.image, &dir.join(&file))?;
        let passes: Vec<String> = frame
            .passes
            .iter()
            .map(|p| format!("{} ({} draws)", p.name, p.draws))
            .collect();
        cards.push(card(
            &file,
            &format!("effect {effect}, technique {technique}"),
            what,
            &format!("passes: {}", passes.join(", ")),
            ms,
        ));
        for target in fx.written_targets() {
            if let Some(protok_fx::TargetView::Color(c)) = fx.target(target) {
                let file = format!("fx_{effect}_{technique}_{target}.png");
                save_rgba8(
                    &dir.join(&file),
                    c.width(),
                    c.height(),
                    &target_picture(target, c),
                )?;
                cards.push(card(
                    &file,
                    &format!("{effect}/{technique}: target {target}"),
                    "a render target written by one pass and sampled by a later one",
                    &format!("{:?}", c.format()),
                    0.0,
                ));
            }
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    for (demo, what) in protok_fx::geometry::DEMOS {
        if let Some(b) = &bar {
            b.set_message(format!("geometry stage: {demo}"));
        }
        let t = Instant::now();
        let frame = protok_fx::geometry::render_demo(demo, &device, size.0, size.1)
            .map_err(|e| format!("geometry demonstration {demo}: {e}"))?;
        let ms = t.elapsed().as_secs_f64() * 1000.0;
        let file = format!("gs_{demo}.png");
        save(&frame.image, &dir.join(&file))?;
        let passes: Vec<String> = frame
            .passes
            .iter()
            .map(|(name, s)| {
                let mut p = format!("{name}: {} primitives in", s.primitives_in);
                if s.geometry_invocations > 0 {
                    p += &format!(", {} emitted by the geometry stage", s.geometry_primitives);
                }
                if s.stream.primitives_needed > 0 {
                    p += &format!(", {} captured", s.stream.primitives_written);
                }
                p
            })
            .collect();
        cards.push(card(
            &file,
            &format!("geometry stage: {demo}"),
            what,
            &passes.join("; "),
            ms,
        ));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    for (demo, what) in protok_fx::texturing::DEMOS {
        if let Some(b) = &bar {
            b.set_message(format!("texture technique: {demo}"));
        }
        let t = Instant::now();
        let frame = protok_fx::texturing::render_demo(demo, &device, size.0, size.1)
            .map_err(|e| format!("texture demonstration {demo}: {e}"))?;
        let ms = t.elapsed().as_secs_f64() * 1000.0;
        let file = format!("tx_{demo}.png");
        save(&frame.image, &dir.join(&file))?;
        let passes: Vec<String> = frame
            .passes
            .iter()
            .map(|(name, s)| format!("{name}: {} fragments shaded", s.raster.fragments_shaded))
            .collect();
        cards.push(card(
            &file,
            &format!("texture technique: {demo}"),
            what,
            &passes.join("; "),
            ms,
        ));
        for p in &frame.pictures {
            let file = format!("tx_{demo}_{}.png", p.name);
            save_rgba8(&dir.join(&file), p.width, p.height, &p.rgba)?;
            cards.push(card(
                &file,
                &format!("{demo}: {}", p.name.replace('_', " ")),
                &p.caption,
                &format!("{}x{}", p.width, p.height),
                0.0,
            ));
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let scene = protok_scene::builtin::scene("shapes").map_err(|e| e.to_string())?;
    let passes = inspect_scene(&device, &scene, size, dir, "inspect_")?;
    for p in passes.iter().skip(1) {
        cards.push(card(
            &format!("inspect_{}.png", p.name),
            &format!("shapes: {}", p.name.replace('_', " ")),
            view_caption(&p.name),
            &format!(
                "{} draws, {} fragments shaded, {} failed the depth test",
                p.draws, p.stats.raster.fragments_shaded, p.stats.raster.depth_failed
            ),
            p.ms,
        ));
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let html = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>protok gallery</title>\n<style>body{{font-family:sans-serif;background:#181a1f;color:#ddd;margin:2em}} .g{{display:flex;flex-wrap:wrap;gap:1.5em}} figure{{margin:0;width:{w}px}} img{{width:100%}} figcaption b{{color:#fff}} small{{color:#999}}</style></head>\n<body><h1>protok gallery</h1><p>Rendered by protok, a software GPU, on the CPU. Each picture: what it shows, the passes it ran, and the time per frame.</p>\n<div class=\"g\">\n{}</div></body></html>\n",
        cards.join("\n"),
        w = size.0.min(640)
    );
    write_atomically(&dir.join("index.html"), |tmp| {
        std::fs::write(tmp, html).map_err(|e| format!("{}: {e}", tmp.display()))
    })?;
    Ok(cards.len())
}

/// The effects the gallery shows: (effect, technique, scene, caption, parameter settings).
pub const GALLERY_EFFECTS: &[(&str, &str, &str, &str, &[&str])] = &[
    (
        "gooch",
        "silhouette",
        "teapot",
        "Gooch warm/cool tones with silhouette edges (back faces as lines)",
        &[],
    ),
    (
        "phong",
        "per_pixel",
        "teapot",
        "Phong shading, the material and a directional light as parameters",
        &[],
    ),
    (
        "phong",
        "per_vertex",
        "teapot",
        "the per-vertex (Gouraud) fallback technique of the same effect",
        &[],
    ),
    (
        "many_lights",
        "uber",
        "many_lights",
        "16 lights on seven material types, übershader variants",
        &[],
    ),
    (
        "many_lights",
        "deferred",
        "many_lights",
        "the same by deferred shading: G-buffers, then one full-screen lighting pass",
        &[],
    ),
    (
        "shadows",
        "pcf",
        "shadow_lights",
        "a directional, a point (cube shadow map, six faces) and a spot light, each casting shadows from one 3072² atlas",
        &[],
    ),
    (
        "shadows",
        "pcss",
        "shadow_lights",
        "percentage-closer soft shadows: penumbrae widen with the distance between occluder and receiver",
        &[],
    ),
    (
        "shadows",
        "pcf",
        "shapes",
        "the sun's shadow map with the default slope-scaled and constant bias: no acne",
        &[],
    ),
    (
        "shadows",
        "no_bias",
        "shapes",
        "the same without a slope-scaled depth bias in the shadow pass: shadow acne",
        &["shadow_bias=0", "pcf=false", "pcf_radius=0"],
    ),
    (
        "mirror",
        "stencil",
        "mirror_floor",
        "a floor mirror: the scene mirrored about the floor's plane, clipped to what lies above it, masked by the stencil",
        &[],
    ),
    (
        "mirror",
        "stencil",
        "tilted_mirror",
        "a tilted mirror: M = F⁻¹ S(1,-1,1) F for a general plane, winding flipped",
        &[],
    ),
    (
        "mirror",
        "plain",
        "tilted_mirror",
        "the same without the stencil mask: the reflection spills past the mirror's edges",
        &[],
    ),
    (
        "billboards",
        "forward",
        "billboards",
        "axial trees (alpha-tested), world-oriented clouds and screen-aligned flipbook sparks (blended, sorted back to front), all instanced",
        &[],
    ),
    (
        "geometry",
        "fur",
        "shapes",
        "fur fins extruded by a geometry program on every silhouette edge, found through adjacency",
        &["fin_length=0.25"],
    ),
    (
        "geometry",
        "explode",
        "shapes",
        "every triangle pushed along its face normal by a geometry program",
        &[],
    ),
    (
        "geometry",
        "normals",
        "shapes",
        "vertex normals drawn as lines emitted by a geometry program",
        &[],
    ),
];

fn view_caption(name: &str) -> &'static str {
    match name {
        "depth" => "the depth buffer in false colour: near is red, far is blue",
        "normals" => "world-space normals as colour (n * 0.5 + 0.5)",
        "albedo" => "base colour without lighting, as a G-buffer stores it",
        "overdraw" => "fragments per pixel without the depth test: blue = 1, red = 8 or more",
        "mip_level" => "the mip level each pixel samples its base colour from (blue = 0, red = 10)",
        "quad_utilisation" => {
            "covered lanes of each 2x2 quad: red = 4 (full), blue = 1 (three helper lanes)"
        }
        "wireframe" => "polygon mode LINE: every triangle's edges",
        _ => "",
    }
}

fn card(img: &str, title: &str, what: &str, passes: &str, ms: f64) -> String {
    format!(
        "<figure><img src=\"{img}\" alt=\"{title}\"><figcaption><b>{title}</b>: {what}<br><small>{passes}; {ms:.1} ms per frame</small></figcaption></figure>"
    )
}

fn save_rgba8(path: &Path, w: u32, h: u32, rgba: &[u8]) -> Result<(), String> {
    write_atomically(path, |tmp| {
        protok::resources::target::save_png_rgba8(tmp, w, h, rgba).map_err(|e| e.to_string())
    })
}

/// The effect's report of a frame as JSON: passes with their programs, targets and
/// counters, and the übershader's variant use.
pub fn effect_summary(fx: &protok_fx::EffectRunner, frame: &protok_fx::Frame) -> serde_json::Value {
    let passes: Vec<serde_json::Value> = frame
        .passes
        .iter()
        .map(|p| {
            let mut j = PassReport {
                name: p.name.clone(),
                draws: p.draws as usize,
                stats: p.stats,
                ms: p.seconds * 1000.0,
            }
            .json();
            j["programs"] = serde_json::json!(p.programs);
            j["writes"] = serde_json::json!(p.writes);
            j["reads"] = serde_json::json!(p.reads);
            j
        })
        .collect();
    let used: serde_json::Map<String, serde_json::Value> = fx
        .variants
        .used
        .iter()
        .map(|(k, n)| (protok_fx::variants::flag_names(*k), serde_json::json!(n)))
        .collect();
    serde_json::json!({
        "effect": fx.effect().name,
        "technique": fx.technique().name,
        "passes": passes,
        "variants": {
            "compiled": fx.variants.compiled(),
            "used": used,
            "cache_hits": fx.variants.hits,
            "cache_misses": fx.variants.misses,
            "switches": fx.variants.switches,
        },
    })
}

/// Sets up an effect and renders one frame of `scene` from its default camera.
fn effect_frame(
    device: &Device,
    registry: &protok_fx::Registry,
    choice: &crate::render_cmd::EffectChoice,
    scene: &Scene,
    size: (u32, u32),
) -> Result<(protok_fx::EffectRunner, protok_fx::Frame), String> {
    let mut fx = crate::render_cmd::prepare_effect(choice, registry)?;
    let settings = FrameSettings {
        width: size.0,
        height: size.1,
        ssaa: 1,
    };
    let frame = fx
        .render(device, registry, scene, &scene.default_camera(), &settings)
        .map_err(|e| e.to_string())?;
    Ok((fx, frame))
}

/// `protok inspect --effect`: the final picture, every target the effect declares
/// (G-buffers, shadow maps), the frame's depth and stencil in false colour, and
/// summary.json listing the passes.
pub fn inspect_effect(
    scene_name: &str,
    size: (u32, u32),
    dir: &Path,
    threads: usize,
    choice: &crate::render_cmd::EffectChoice,
) -> Result<Vec<String>, String> {
    let registry = protok_fx::Registry::with_builtin();
    let scene = load_scene(scene_name)?;
    let device = Device::new(threads).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
    let (fx, frame) = effect_frame(&device, &registry, choice, &scene, size)?;
    let mut files = vec!["final.png".to_string()];
    save(&frame.image, &dir.join("final.png"))?;
    for t in fx.written_targets() {
        let name = format!("target_{t}.png");
        match fx.target(t) {
            Some(protok_fx::TargetView::Color(c)) => save_rgba8(
                &dir.join(&name),
                c.width(),
                c.height(),
                &target_picture(t, c),
            )?,
            Some(protok_fx::TargetView::Depth(d)) => {
                save_rgba8(&dir.join(&name), d.width(), d.height(), &depth_picture(d))?
            }
            None => continue,
        }
        files.push(name);
    }
    if let Some(d) = fx.frame_depth() {
        save_rgba8(
            &dir.join("frame_depth.png"),
            d.width(),
            d.height(),
            &depth_picture(d),
        )?;
        save_rgba8(
            &dir.join("frame_stencil.png"),
            d.width(),
            d.height(),
            &stencil_picture(d),
        )?;
        files.push("frame_depth.png".into());
        files.push("frame_stencil.png".into());
    }
    let mut summary = effect_summary(&fx, &frame);
    summary["scene"] = serde_json::json!(scene.name);
    summary["width"] = serde_json::json!(size.0);
    summary["height"] = serde_json::json!(size.1);
    summary["threads"] = serde_json::json!(device.threads());
    summary["pictures"] = serde_json::json!(files);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    write_atomically(&dir.join("summary.json"), |tmp| {
        std::fs::write(tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))
    })?;
    Ok(files)
}
