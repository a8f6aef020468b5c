//! Helpers shared by the effect tests: render a scene through a built-in effect, and find
//! the pixel a world point projects to.
#![allow(dead_code)]
use glam::{Vec3, Vec4};
use protok::Device;
use protok_fx::*;
use protok_scene::render::FrameSettings;
use protok_scene::scene::{Camera, Scene};

/// `scene` through built-in `effect`'s `technique` with parameter assignments `sets`, seen
/// from `camera` at `w` x `h` (2 threads): the linear pixels.
pub fn render_effect(
    effect: &str,
    technique: &str,
    sets: &[&str],
    scene: &Scene,
    camera: &Camera,
    size: (u32, u32),
) -> Vec<Vec4> {
    effect_frame(effect, technique, sets, scene, camera, size)
        .image
        .read_linear()
}

/// The whole frame (image and pass reports) of [`render_effect`].
pub fn effect_frame(
    effect: &str,
    technique: &str,
    sets: &[&str],
    scene: &Scene,
    camera: &Camera,
    (w, h): (u32, u32),
) -> Frame {
    let registry = Registry::with_builtin();
    let mut fx = EffectRunner::new(
        builtin_effect(effect).unwrap(),
        Some(technique),
        &Capabilities::protok(),
    )
    .unwrap();
    fx.params_mut().apply_assignments(sets).unwrap();
    fx.render(
        &Device::new(2).unwrap(),
        &registry,
        scene,
        camera,
        &FrameSettings {
            width: w,
            height: h,
            ssaa: 1,
        },
    )
    .unwrap()
}

/// Index of the pixel of a `w` x `h` image that world point `p` projects to through `camera`.
pub fn pixel_at(camera: &Camera, (w, h): (u32, u32), p: Vec3) -> usize {
    let clip = camera.projection_matrix(w as f32 / h as f32) * camera.view() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x * 0.5 + 0.5) * w as f32) as usize;
    let y = ((0.5 - ndc.y * 0.5) * h as f32) as usize;
    y * w as usize + x
}

/// A linear congruential generator step: a value in [-1, 1).
pub fn rng(seed: &mut u32) -> f32 {
    *seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
    (*seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
}
