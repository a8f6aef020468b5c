//! What every geometry-stage example does: renders one demonstration of
//! `protok_fx::geometry` at 960x540 to the PNG named on the command line (default
//! `gs_NAME.png`) and prints what each pass did.

/// Renders demonstration `name` and reports it.
pub fn run(name: &str) -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| format!("gs_{name}.png"));
    let device = protok::Device::new(0)?;
    let t = std::time::Instant::now();
    let frame = protok_fx::geometry::render_demo(name, &device, 960, 540)?;
    println!("{name}: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    for (pass, s) in &frame.passes {
        println!(
            "  {pass}: {} primitives in, {} geometry invocations, {} emitted, {} captured, {} rasterized, {} fragments",
            s.primitives_in,
            s.geometry_invocations,
            s.geometry_primitives,
            s.stream.primitives_written,
            s.primitives_rasterized,
            s.raster.fragments_written
        );
    }
    frame.image.save_png(&out)?;
    println!("wrote {out}");
    Ok(())
}
