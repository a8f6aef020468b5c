//! Frame time of the viewer without a window: the 3D view, the panel and the paint, at a
//! window size, with the render scale fixed or automatic.
//!
//! Run: `cargo run --release -p protok-view --example frame_time [SCENE] [EFFECT] [WxH] [fixed|auto]`
use protok_view::{Options, Viewer};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().cloned().unwrap_or_else(|| "shapes".into());
    let effect = args.get(1).cloned().unwrap_or_else(|| "phong".into());
    let (w, h) = args
        .get(2)
        .and_then(|s| s.split_once('x'))
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .unwrap_or((1280u32, 720u32));
    let auto = args.get(3).map(|s| s == "auto").unwrap_or(false);
    let mut v = Viewer::new(&Options {
        scene,
        effect,
        auto_scale: auto,
        ..Options::default()
    })?;
    let mut rows = Vec::new();
    for i in 0..90 {
        v.frame(protok_view::egui::RawInput::default(), (w, h))?;
        if i >= 30 {
            rows.push(v.timings.clone());
        }
    }
    let median = |f: &dyn Fn(&protok_view::Timings) -> f64| {
        let mut x: Vec<f64> = rows.iter().map(f).collect();
        x.sort_by(f64::total_cmp);
        x[x.len() / 2] * 1e3
    };
    println!(
        "{w}x{h}, scale {:.2} ({}): frame {:.1} ms ({:.1} fps), 3D view {:.1} ms, panel {:.1} ms, paint {:.1} ms (medians of 60 frames after 30)",
        v.scale_now,
        if auto { "auto" } else { "fixed" },
        median(&|t| t.frame),
        1e3 / median(&|t| t.frame),
        median(&|t| t.scene),
        median(&|t| t.ui),
        median(&|t| t.paint)
    );
    Ok(())
}
