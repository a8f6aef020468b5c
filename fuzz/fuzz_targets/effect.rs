//! Effect files: parse against the built-in registry (includes from the built-in set), then
//! prepare and render a frame of what parses on a small scene.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    static REGISTRY: OnceLock<protok_fx::Registry> = OnceLock::new();
    let registry = REGISTRY.get_or_init(protok_fx::Registry::with_builtin);
    let Ok(effect) = protok_fx::parse_effect(
        text,
        Path::new("fuzz.toml"),
        registry,
        &protok_fx::BuiltinIncludes,
    ) else {
        return;
    };
    let caps = protok_fx::Capabilities::protok();
    let Ok(mut runner) = protok_fx::EffectRunner::new(effect, None, &caps) else {
        return;
    };
    static SCENE: OnceLock<protok_scene::scene::Scene> = OnceLock::new();
    let scene = SCENE.get_or_init(|| protok_scene::builtin::scene("shapes").expect("scene"));
    let camera = scene.default_camera();
    let settings = protok_scene::render::FrameSettings {
        width: 24,
        height: 16,
        ssaa: 1,
    };
    let _ = runner.render(common::device(), registry, scene, &camera, &settings);
});
