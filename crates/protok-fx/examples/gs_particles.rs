//! Renders the geometry-stage demonstration `particles` (see `protok_fx::geometry`) to
//! `gs_particles.png` (or the path given) and prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example gs_particles [-- out.png]`
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run("particles")
}
