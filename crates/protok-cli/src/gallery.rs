//! `protok inspect` (every pass of one frame as pictures, plus a JSON summary) and
//! `protok gallery` (every built-in scene and view, with an index.html).
use crate::render_cmd::{load_scene, write_atomically};
use protok::{Device, DrawStats};
use protok_scene::debug::{render_view, DebugView};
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
        let b = indicatif::ProgressBar::new(scenes.len() as u64 + 1);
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
