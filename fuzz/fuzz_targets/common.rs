//! Shared by the fuzz targets: small caps (so a case runs in milliseconds and cannot
//! allocate much), a scratch file per process, one small device.
#![allow(dead_code)]
use protok::{Device, Limits};
use std::path::PathBuf;
use std::sync::OnceLock;

/// Caps for fuzzing: the loaders must refuse anything larger with an error, not allocate it.
pub const LIMITS: Limits = Limits {
    max_texture_dimension: 512,
    max_texture_texels: 1 << 16,
    max_target_dimension: 256,
    max_target_pixels: 1 << 14,
    max_vertices: 1 << 14,
    max_indices: 1 << 16,
    max_instances: 16,
    max_vertex_invocations: 1 << 18,
    max_allocation: 64 << 20,
};

/// A two-worker device (the threads' interplay is part of what is fuzzed).
pub fn device() -> &'static Device {
    static D: OnceLock<Device> = OnceLock::new();
    D.get_or_init(|| Device::new(2).expect("device").with_limits(LIMITS))
}

/// `data` written to a per-process scratch file named `name` (loaders that take paths).
pub fn scratch(name: &str, data: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("protok-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let p = dir.join(name);
    std::fs::write(&p, data).expect("scratch file");
    p
}

/// Renders a loaded scene at a thumbnail size (any error is fine, a panic is not).
pub fn render_scene(scene: &protok_scene::scene::Scene) {
    let camera = scene.default_camera();
    let settings = protok_scene::render::FrameSettings {
        width: 24,
        height: 16,
        ssaa: 1,
    };
    let _ = protok_scene::render::render(device(), scene, &camera, &settings);
}
