//! `protok render`: a built-in scene or a glTF/OBJ file to PNG or EXR, one frame or an
//! animation, optionally one shard of it.
use protok::glam::{Mat4, Vec3};
use protok::Device;
use protok_scene::render::{render, FrameSettings};
use protok_scene::scene::{Camera, Scene};
use std::path::{Path, PathBuf};

/// Frames of a turntable animation: the camera orbits the scene once in this many frames.
pub const TURNTABLE_FRAMES: u32 = 120;

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}': expected WIDTHxHEIGHT, e.g. 960x540"))?;
    let p = |v: &str| -> Result<u32, String> {
        match v.trim().parse::<u32>() {
            Ok(n) if (1..=16_384).contains(&n) => Ok(n),
            _ => Err(format!(
                "size '{s}': each side must be an integer in 1..=16384"
            )),
        }
    };
    Ok((p(w)?, p(h)?))
}

/// Parses `A..B` (inclusive) or a single frame `A`.
pub fn parse_frames(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("frames '{s}': expected A..B (inclusive) or a single frame number");
    match s.split_once("..") {
        Some((a, b)) => {
            let a: u32 = a.trim().parse().map_err(|_| bad())?;
            let b: u32 = b.trim().parse().map_err(|_| bad())?;
            if b < a {
                return Err(format!(
                    "frames '{s}': the last frame {b} is before the first {a}"
                ));
            }
            Ok((a, b))
        }
        None => {
            let a: u32 = s.trim().parse().map_err(|_| bad())?;
            Ok((a, a))
        }
    }
}

/// Parses `K/N` (0 <= K < N).
pub fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("shard '{s}': expected K/N with 0 <= K < N, e.g. 3/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u32 = k.trim().parse().map_err(|_| bad())?;
    let n: u32 = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The frames of `first..=last` that shard `k` of `n` renders: every n-th, from the k-th.
pub fn shard_frames(first: u32, last: u32, shard: Option<(u32, u32)>) -> Vec<u32> {
    let (k, n) = shard.unwrap_or((0, 1));
    (first..=last).filter(|f| (f - first) % n == k).collect()
}

/// Loads a scene: a built-in name, or a .gltf/.glb/.obj file.
pub fn load_scene(name: &str) -> Result<Scene, String> {
    protok_scene::open(name).map_err(|e| e.to_string())
}

/// The camera for frame `frame`: the chosen camera, turned about the scene's centre when
/// animating (a turntable of [`TURNTABLE_FRAMES`] frames).
pub fn frame_camera(
    scene: &Scene,
    camera: Option<usize>,
    frame: u32,
    animate: bool,
) -> Result<Camera, String> {
    let base = match camera {
        Some(i) => *scene.cameras.get(i).ok_or_else(|| {
            format!(
                "camera {i}: the scene has {} camera(s)",
                scene.cameras.len()
            )
        })?,
        None => scene.default_camera(),
    };
    if !animate {
        return Ok(base);
    }
    let (lo, hi) = scene
        .bounds()
        .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
    let c = (lo + hi) * 0.5;
    let angle = frame as f32 / TURNTABLE_FRAMES as f32 * std::f32::consts::TAU;
    let turn =
        Mat4::from_translation(c) * Mat4::from_rotation_y(angle) * Mat4::from_translation(-c);
    Ok(Camera {
        world: turn * base.world,
        ..base
    })
}

/// The output path of a frame: `out` itself for a single frame, else `stem_NNNN.ext`.
pub fn frame_path(out: &Path, frame: u32, animation: bool) -> PathBuf {
    if !animation {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    out.with_file_name(format!("{stem}_{frame:04}.{ext}"))
}

/// Options of one `render` run.
pub struct RenderJob {
    /// Scene name or file.
    pub scene: String,
    /// Output size.
    pub size: (u32, u32),
    /// Supersampling.
    pub ssaa: u32,
    /// First and last frame (inclusive), `None` = one still frame.
    pub frames: Option<(u32, u32)>,
    /// This machine's shard.
    pub shard: Option<(u32, u32)>,
    /// Output file (PNG or EXR by extension).
    pub out: PathBuf,
    /// Camera index.
    pub camera: Option<usize>,
    /// Worker threads.
    pub threads: usize,
    /// The effect to render with (`None` = the standard forward renderer).
    pub effect: Option<EffectChoice>,
}

/// `--effect NAME [--technique NAME] [--set name=value]...`
#[derive(Clone, Debug, Default)]
pub struct EffectChoice {
    /// A built-in effect or an effect file.
    pub name: String,
    /// A technique (default: the first the pipeline supports).
    pub technique: Option<String>,
    /// Parameter assignments, `name=value`.
    pub sets: Vec<String>,
}

/// Loads an effect, chooses its technique and applies the assignments (the set-up step).
pub fn prepare_effect(
    choice: &EffectChoice,
    registry: &protok_fx::Registry,
) -> Result<protok_fx::EffectRunner, String> {
    let effect = protok_fx::find_effect(&choice.name, registry).map_err(|e| e.to_string())?;
    let mut runner = protok_fx::EffectRunner::new(
        effect,
        choice.technique.as_deref(),
        &protok_fx::Capabilities::protok(),
    )
    .map_err(|e| e.to_string())?;
    runner
        .params_mut()
        .apply_assignments(&choice.sets)
        .map_err(|e| e.to_string())?;
    Ok(runner)
}

/// Runs a render job; returns the files written.
pub fn run(job: &RenderJob, progress: bool) -> Result<Vec<PathBuf>, String> {
    let ext = job
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "png" && ext != "exr" {
        return Err(format!(
            "{}: the output must be a .png or .exr file",
            job.out.display()
        ));
    }
    let (w, h) = job.size;
    protok::Limits::DEFAULT
        .check_target("--size x --ssaa", w * job.ssaa, h * job.ssaa)
        .map_err(|e| e.to_string())?;
    let registry = protok_fx::Registry::with_builtin();
    let mut effect = job
        .effect
        .as_ref()
        .map(|c| prepare_effect(c, &registry))
        .transpose()?;
    let scene = load_scene(&job.scene)?;
    let device = Device::new(job.threads).map_err(|e| e.to_string())?;
    let animation = job.frames.is_some_and(|(a, b)| b > a);
    let (first, last) = job.frames.unwrap_or((0, 0));
    let frames = shard_frames(first, last, job.shard);
    let bar = if progress && frames.len() > 1 {
        let b = indicatif::ProgressBar::new(frames.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else if progress {
        // One frame: a spinner, so a long render (large size, high --ssaa) shows it is alive.
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message(format!("rendering {}", job.scene));
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(b)
    } else {
        None
    };
    let mut written = Vec::new();
    for f in frames {
        if crate::interrupt::requested() {
            break;
        }
        let cam = frame_camera(&scene, job.camera, f, job.frames.is_some())?;
        let settings = FrameSettings {
            width: job.size.0,
            height: job.size.1,
            ssaa: job.ssaa,
        };
        let img = match effect.as_mut() {
            Some(fx) => {
                fx.time = f as f32 / 30.0;
                fx.render(&device, &registry, &scene, &cam, &settings)
                    .map_err(|e| e.to_string())?
                    .image
            }
            None => {
                render(&device, &scene, &cam, &settings)
                    .map_err(|e| e.to_string())?
                    .0
            }
        };
        let path = frame_path(&job.out, f, animation);
        write_atomically(&path, |tmp| {
            if ext == "exr" {
                img.save_exr(tmp)
            } else {
                img.save_png(tmp)
            }
            .map_err(|e| e.to_string())
        })?;
        written.push(path);
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(written)
}

/// Writes through a temporary file in the same folder, then renames it into place, so an
/// interrupted run never leaves a partial image under the final name.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial.{ext}"));
    crate::interrupt::writing(Some(tmp.clone()));
    let result = write(&tmp)
        .inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
        .and_then(|()| {
            std::fs::rename(&tmp, path)
                .map_err(|e| format!("{}: cannot rename into place: {e}", path.display()))
        });
    crate::interrupt::writing(None);
    result
}
