//! Renders the geometry-stage demonstration `displacement` (see `protok_fx::geometry`) to
//! `gs_displacement.png` (or the path given) and prints what each pass did.
//!
//! `cargo run --release -p protok-fx --example gs_displacement [-- out.png]`
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run("displacement")
}
