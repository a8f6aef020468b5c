//! glTF and GLB files: load under small caps, render what loads at a thumbnail size.
#![no_main]
use libfuzzer_sys::fuzz_target;
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    // Binary glTF starts with its magic; anything else is tried as JSON glTF.
    let name = if data.starts_with(b"glTF") {
        "f.glb"
    } else {
        "f.gltf"
    };
    let path = common::scratch(name, data);
    if let Ok(scene) = protok_scene::gltf::load_with_limits(&path, &common::LIMITS) {
        common::render_scene(&scene);
    }
});
