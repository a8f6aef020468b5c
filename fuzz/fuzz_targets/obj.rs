//! OBJ files (the MTL library beside them is the same input): load, render what loads.
#![no_main]
use libfuzzer_sys::fuzz_target;
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let path = common::scratch("f.obj", data);
    common::scratch("f.mtl", data);
    if let Ok(scene) = protok_scene::obj::load_with_limits(&path, &common::LIMITS) {
        common::render_scene(&scene);
    }
});
