//! Renders the texture-technique demonstrations (see `protok_fx::texturing`) to
//! `<dir>/tx_<name>.png`, with their intermediate images (`tx_<name>_<picture>.png`), and
//! prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example texturing [-- DIR [NAME...]]` (all
//! demonstrations into `texturing/` by default).
use protok::Device;
use protok_fx::texturing::{render_demo, DEMOS};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "texturing".into()));
    let mut names: Vec<String> = args.collect();
    if names.is_empty() {
        names = DEMOS.iter().map(|d| d.0.to_string()).collect();
    }
    std::fs::create_dir_all(&dir)?;
    let device = Device::new(0)?;
    for name in names {
        let t = std::time::Instant::now();
        let frame = render_demo(&name, &device, 640, 360)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        frame.image.save_png(dir.join(format!("tx_{name}.png")))?;
        for p in &frame.pictures {
            protok::resources::target::save_png_rgba8(
                &dir.join(format!("tx_{name}_{}.png", p.name)),
                p.width,
                p.height,
                &p.rgba,
            )?;
        }
        println!("{name}: {ms:.1} ms");
        for (pass, s) in &frame.passes {
            println!("  {pass}: {} fragments shaded", s.raster.fragments_shaded);
        }
    }
    Ok(())
}
