//! `protok bench-lights`: the cost of the four many-light strategies (übershader variants,
//! dynamic branching, multi-pass, deferred) for a range of light counts on the
//! `many_lights` scene, and the cost of an übershader variant switch.
use crate::bench::median;
use protok::Device;
use protok_fx::{builtin_effect, Capabilities, EffectRunner, Registry};
use protok_scene::builtin::many_lights;
use protok_scene::render::FrameSettings;
use protok_scene::scene::Scene;
use std::time::Instant;

/// The strategies, as techniques of the `many_lights` effect.
pub const STRATEGIES: [&str; 4] = ["uber", "dynamic", "multipass", "deferred"];

/// The light counts of the sweep.
pub const LIGHT_COUNTS: [usize; 5] = [1, 4, 16, 64, 256];

/// One measurement.
#[derive(Clone, Debug)]
pub struct LightsResult {
    /// Technique.
    pub strategy: String,
    /// Lights in the scene.
    pub lights: usize,
    /// Median frame time.
    pub median_ms: f64,
    /// Fastest frame.
    pub min_ms: f64,
    /// Draw calls per frame.
    pub draws: u64,
    /// Fragments shaded per frame.
    pub fragments_shaded: u64,
    /// Übershader variants used (uber only).
    pub variants_used: usize,
}

impl LightsResult {
    /// One JSON line.
    pub fn json(&self, width: u32, height: u32, threads: usize) -> String {
        serde_json::json!({
            "name": "many_lights",
            "renderer": "protok",
            "strategy": self.strategy,
            "lights": self.lights,
            "width": width,
            "height": height,
            "threads": threads,
            "median_ms": (self.median_ms * 1000.0).round() / 1000.0,
            "min_ms": (self.min_ms * 1000.0).round() / 1000.0,
            "draws": self.draws,
            "fragments_shaded": self.fragments_shaded,
            "variants_used": self.variants_used,
        })
        .to_string()
    }
}

/// Times `frames` frames (after one warm-up) of `strategy` on `scene`.
pub fn time_strategy(
    device: &Device,
    registry: &Registry,
    scene: &Scene,
    strategy: &str,
    size: (u32, u32),
    frames: usize,
) -> Result<LightsResult, String> {
    let effect = builtin_effect("many_lights").map_err(|e| e.to_string())?;
    let mut fx = EffectRunner::new(effect, Some(strategy), &Capabilities::protok())
        .map_err(|e| e.to_string())?;
    let cam = scene.default_camera();
    let settings = FrameSettings {
        width: size.0,
        height: size.1,
        ssaa: 1,
    };
    let mut last = fx
        .render(device, registry, scene, &cam, &settings)
        .map_err(|e| e.to_string())?;
    let mut times = Vec::new();
    for _ in 0..frames.max(1) {
        let t = Instant::now();
        last = fx
            .render(device, registry, scene, &cam, &settings)
            .map_err(|e| e.to_string())?;
        times.push(t.elapsed().as_secs_f64() * 1000.0);
    }
    let min_ms = times.iter().cloned().fold(f64::INFINITY, f64::min);
    Ok(LightsResult {
        strategy: strategy.to_string(),
        lights: scene.lights.len(),
        median_ms: median(&times),
        min_ms,
        draws: last.passes.iter().map(|p| p.draws).sum(),
        fragments_shaded: last.stats.raster.fragments_shaded,
        variants_used: fx.variants.used.len(),
    })
}

/// The cost of a variant switch: the same many small draws with one material, then with
/// two materials that select different variants but look the same (emission 1e-6),
/// alternating every draw. Returns (ms per frame with one variant, ms with alternating
/// variants, switches per frame, microseconds per switch).
pub fn variant_switch_cost(
    device: &Device,
    registry: &Registry,
    frames: usize,
) -> Result<(f64, f64, u64, f64), String> {
    use protok::glam::{Mat4, Vec3};
    use protok_scene::procedural;
    use protok_scene::scene::{Camera, Material};
    use std::sync::Arc;
    let build = |alternate: bool| {
        let mut s = Scene::default();
        let a = s.add_material(Material::default());
        let b = s.add_material(Material {
            emissive: Vec3::splat(1e-6),
            ..Material::default()
        });
        let cube = Arc::new(procedural::cube(0.1));
        for i in 0..1000 {
            let (x, y) = ((i % 40) as f32 * 0.2 - 4.0, (i / 40) as f32 * 0.2 - 2.5);
            let m = if alternate && i % 2 == 1 { b } else { a };
            s.add(
                cube.clone(),
                m,
                Mat4::from_translation(Vec3::new(x, y, 0.0)),
            );
        }
        s.cameras.push(Camera::look_at(
            Vec3::new(0.0, 0.0, 6.0),
            Vec3::ZERO,
            0.9,
            0.1,
            20.0,
        ));
        s
    };
    let mut out = [0.0; 2];
    let mut switches = 0;
    for (k, alternate) in [false, true].into_iter().enumerate() {
        let scene = build(alternate);
        let effect = builtin_effect("many_lights").map_err(|e| e.to_string())?;
        let mut fx = EffectRunner::new(effect, Some("uber"), &Capabilities::protok())
            .map_err(|e| e.to_string())?;
        let cam = scene.default_camera();
        let settings = FrameSettings {
            width: 320,
            height: 180,
            ssaa: 1,
        };
        fx.render(device, registry, &scene, &cam, &settings)
            .map_err(|e| e.to_string())?;
        let before = fx.variants.switches;
        let mut times = Vec::new();
        for _ in 0..frames.max(3) {
            let t = Instant::now();
            fx.render(device, registry, &scene, &cam, &settings)
                .map_err(|e| e.to_string())?;
            times.push(t.elapsed().as_secs_f64() * 1000.0);
        }
        if alternate {
            switches = (fx.variants.switches - before) / times.len() as u64;
        }
        out[k] = median(&times);
    }
    let per_switch_us = (out[1] - out[0]) * 1000.0 / switches.max(1) as f64;
    Ok((out[0], out[1], switches, per_switch_us))
}

/// Runs the sweep: every strategy at every light count.
pub fn sweep(
    device: &Device,
    counts: &[usize],
    size: (u32, u32),
    frames: usize,
    mut report: impl FnMut(&LightsResult),
) -> Result<Vec<LightsResult>, String> {
    let registry = Registry::with_builtin();
    let mut all = Vec::new();
    for &n in counts {
        let scene = many_lights(n);
        for s in STRATEGIES {
            let r = time_strategy(device, &registry, &scene, s, size, frames)?;
            report(&r);
            all.push(r);
        }
    }
    Ok(all)
}
