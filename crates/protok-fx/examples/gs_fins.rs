//! Renders the geometry-stage demonstration `fins` (see `protok_fx::geometry`) to
//! `gs_fins.png` (or the path given) and prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example gs_fins [-- out.png]`
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run("fins")
}
