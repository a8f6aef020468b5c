//! Renders the geometry-stage demonstration `particles` (see `protok_fx::geometry`) to
//! `gs_particles.png` (or the path given) and prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example gs_particles [-- out.png]`
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "gs_particles.png".into());
    let device = protok::Device::new(0)?;
    let t = std::time::Instant::now();
    let frame = protok_fx::geometry::render_demo("particles", &device, 960, 540)?;
    println!("particles: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    for (name, s) in &frame.passes {
        println!(
            "  {name}: {} primitives in, {} geometry invocations, {} emitted, {} captured, {} rasterized, {} fragments",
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
