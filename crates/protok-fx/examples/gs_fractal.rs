//! Renders the geometry-stage demonstration `fractal` (see `protok_fx::geometry`) to
//! `gs_fractal.png` (or the path given) and prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example gs_fractal [-- out.png]`
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run("fractal")
}
