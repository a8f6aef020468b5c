//! `protok`: render traces and run the benchmarks of the software GPU.
use clap::{Parser, Subcommand};
use protok::Device;
use protok_cli::bench::{self, BenchOptions, WORKLOADS};
use protok_cli::trace::Trace;
use protok_cli::{lights_bench, render_cmd};
use std::path::PathBuf;
use std::process::ExitCode;

// Frames allocate and free large buffers (vertex caches, bins); mimalloc keeps the pages
// mapped between draws instead of returning them to the system and faulting them in again
// (with `keep_freed_pages`).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Tells mimalloc never to purge freed memory. By default it gives freed pages back to the
/// system 10 ms after they were freed, which is sooner than the next frame: every draw then
/// faulted its vertex caches and primitive bins in again, and the kernel zeroed them (about
/// 240 page faults a frame of `bench tris`; with this, only the set-up faults remain). The
/// price is that the process keeps its peak footprint until it exits.
fn keep_freed_pages() {
    // `mi_option_purge_delay` of mimalloc.h's `mi_option_e` (libmimalloc-sys names no
    // constant for it; `mi_option_use_numa_nodes`, which it names, is the next one).
    const PURGE_DELAY: libmimalloc_sys::mi_option_t = libmimalloc_sys::mi_option_use_numa_nodes - 1;
    // SAFETY: sets one of mimalloc's option values (a plain integer store); it takes no
    // pointers and may be called at any time.
    unsafe { libmimalloc_sys::mi_option_set(PURGE_DELAY, -1) };
}

#[derive(Parser)]
#[command(
    name = "protok",
    version,
    about = "protok: the programmable graphics pipeline, in software"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a built-in scene or a glTF/OBJ file to PNG (sRGB) or EXR (linear).
    ///
    /// With --frames the camera turns about the scene (a turntable of 120 frames) and each
    /// frame is written as OUT_NNNN.png; --shard K/N renders only every N-th frame from the
    /// K-th (0-based), so a job array can split an animation across machines.
    Render {
        /// A built-in scene (shapes, teapot, materials, bricks, terrain, alpha, lights,
        /// many_lights) or a .gltf, .glb or .obj file. Default: shapes.
        scene: Option<String>,
        /// Output size.
        #[arg(long, default_value = "960x540", value_name = "WxH")]
        size: String,
        /// Supersampling factor per axis (1..=8).
        #[arg(long, default_value_t = 1)]
        ssaa: u32,
        /// Frames A..B (inclusive) of the turntable animation.
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
        /// Render only shard K of N (0 <= K < N) of the frames.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// The scene camera to use (index; default: the first, or one framing the scene).
        #[arg(long)]
        camera: Option<usize>,
        /// Output file (.png or .exr).
        #[arg(long, short, default_value = "render.png")]
        out: PathBuf,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Render with an effect: a built-in one (see `protok effects`) or an effect file.
        #[arg(long, value_name = "NAME")]
        effect: Option<String>,
        /// The effect's technique (default: the first this pipeline supports).
        #[arg(long, value_name = "NAME", requires = "effect")]
        technique: Option<String>,
        /// Set an effect parameter (repeatable): --set warm=1,0.5,0 --set shininess=64.
        #[arg(long = "set", value_name = "NAME=VALUE", requires = "effect")]
        sets: Vec<String>,
    },
    /// List the built-in effects with their techniques, passes and parameters (with UI
    /// annotations), and the registered programs.
    Effects {
        /// Only this effect (a built-in name or an effect file).
        effect: Option<String>,
    },
    /// List the built-in scenes.
    Scenes,
    /// Render every built-in scene and the debug views into DIR, with an index.html.
    Gallery {
        /// Output directory.
        #[arg(long, default_value = "gallery")]
        out: PathBuf,
        /// Picture size.
        #[arg(long, default_value = "640x360", value_name = "WxH")]
        size: String,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Every pass of one frame as pictures (final, depth, normals, albedo, overdraw, mip
    /// level, quad utilisation, wireframe) plus summary.json with the pipeline counters.
    ///
    /// With --effect, the effect's passes instead: the final picture, every target it
    /// declares (G-buffers...), the frame's depth and stencil in false colour, and
    /// summary.json listing each pass with its programs, targets and counters.
    Inspect {
        /// A built-in scene or a .gltf, .glb or .obj file. Default: shapes.
        scene: Option<String>,
        /// Inspect this effect's frame (a built-in effect or an effect file).
        #[arg(long, value_name = "NAME")]
        effect: Option<String>,
        /// The effect's technique.
        #[arg(long, value_name = "NAME", requires = "effect")]
        technique: Option<String>,
        /// Set an effect parameter (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE", requires = "effect")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "inspect")]
        out: PathBuf,
        /// Picture size.
        #[arg(long, default_value = "640x360", value_name = "WxH")]
        size: String,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// The effect development tool: a window with the scene rendered by an effect, a panel
    /// of its parameters (from the effect's annotations), techniques, debug views and
    /// lights; the effect file is reloaded when saved.
    View {
        /// A built-in scene, a preview mesh (sphere, teapot, torus, cube, plane) or a
        /// .gltf, .glb or .obj file. Default: shapes.
        scene: Option<String>,
        /// A built-in effect (see `protok effects`) or an effect file (watched).
        #[arg(long, value_name = "NAME", default_value = "phong")]
        effect: String,
        /// The effect's technique (default: the first this pipeline supports).
        #[arg(long, value_name = "NAME")]
        technique: Option<String>,
        /// Set an effect parameter (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        sets: Vec<String>,
        /// Window size.
        #[arg(long, default_value = "1280x720", value_name = "WxH")]
        size: String,
        /// Render scale of the 3D view (0.1..=1).
        #[arg(long, default_value_t = 1.0)]
        scale: f32,
        /// Keep the render scale fixed (by default it drops while a frame takes over 1/30 s).
        #[arg(long)]
        fixed_scale: bool,
        /// Run a script of viewer commands (see the protok-view crate), then close.
        #[arg(long, value_name = "FILE")]
        script: Option<PathBuf>,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Run the benchmark workloads (fill, tris, phong_tex, shadow, blend, tex_bilinear,
    /// tex_trilinear, shadow_point, gs_particles) and report times.
    Bench {
        /// Run only this workload (repeatable).
        #[arg(long = "workload", value_name = "NAME")]
        workloads: Vec<String>,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Timed frames per workload.
        #[arg(long, default_value_t = 10)]
        frames: usize,
        /// Untimed warm-up frames.
        #[arg(long, default_value_t = 3)]
        warmup: usize,
        /// Print one JSON line per workload (the schema of the llvmpipe anchor).
        #[arg(long)]
        json: bool,
        /// Save each workload's last frame as DIR/NAME.png.
        #[arg(long, value_name = "DIR")]
        save: Option<PathBuf>,
        /// Run each draw's stages one after another on the workers only, instead of the
        /// calling thread setting up the next batch while the workers rasterize.
        #[arg(long)]
        no_overlap: bool,
    },
    /// Time the four many-light strategies (übershader variants, dynamic branching,
    /// multi-pass, deferred) on the many_lights scene for 1, 4, 16, 64 and 256 lights, and
    /// the cost of an übershader variant switch.
    BenchLights {
        /// Light counts (comma-separated).
        #[arg(long, default_value = "1,4,16,64,256")]
        lights: String,
        /// Frame size.
        #[arg(long, default_value = "960x540", value_name = "WxH")]
        size: String,
        /// Timed frames per measurement.
        #[arg(long, default_value_t = 3)]
        frames: usize,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print JSON lines.
        #[arg(long)]
        json: bool,
    },
    /// Render a draw-call trace (JSON, format version 1) to a PNG.
    Replay {
        /// The trace file.
        trace: PathBuf,
        /// Output PNG.
        #[arg(long, short, default_value = "replay.png")]
        out: PathBuf,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

fn main() -> ExitCode {
    keep_freed_pages();
    let cli = Cli::parse();
    // A bug must still end in one line on stderr and status 1, not a panic trace. The hook
    // only records the panic: the loaders turn panics of the crates they call into errors
    // (caught, nothing to print); one that reaches `main` is printed there.
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(format!("{what}{at}").replace('\n', " "));
        }
    }));
    protok_cli::interrupt::install();
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) if protok_cli::interrupt::requested() => {
            eprintln!("protok: interrupted; the frames written are complete");
            ExitCode::from(protok_cli::interrupt::EXIT_INTERRUPTED)
        }
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("protok: {e}");
            ExitCode::from(1)
        }
        Err(_) => {
            let what = LAST_PANIC
                .lock()
                .ok()
                .and_then(|mut l| l.take())
                .unwrap_or_else(|| "a panic".into());
            eprintln!("protok: internal error (a bug; please report it): {what}");
            ExitCode::from(1)
        }
    }
}

/// The message and place of the last panic, recorded by the panic hook.
static LAST_PANIC: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Render {
            scene,
            size,
            ssaa,
            frames,
            shard,
            camera,
            out,
            threads,
            effect,
            technique,
            sets,
        } => {
            if !(1..=8).contains(&ssaa) {
                return Err(format!("ssaa {ssaa}: expected 1..=8"));
            }
            let job = render_cmd::RenderJob {
                scene: scene.unwrap_or_else(|| protok_scene::builtin::DEFAULT_SCENE.to_string()),
                size: render_cmd::parse_size(&size)?,
                ssaa,
                frames: frames
                    .as_deref()
                    .map(render_cmd::parse_frames)
                    .transpose()?,
                shard: shard.as_deref().map(render_cmd::parse_shard).transpose()?,
                out,
                camera,
                threads,
                effect: effect.map(|name| render_cmd::EffectChoice {
                    name,
                    technique,
                    sets,
                }),
            };
            let t = std::time::Instant::now();
            let files =
                render_cmd::run(&job, std::io::IsTerminal::is_terminal(&std::io::stderr()))?;
            eprintln!(
                "protok: {} frame(s) in {:.2} s{}",
                files.len(),
                t.elapsed().as_secs_f64(),
                files
                    .first()
                    .map(|f| format!(", first {}", f.display()))
                    .unwrap_or_default()
            );
            Ok(())
        }
        Command::Gallery { out, size, threads } => {
            let size = render_cmd::parse_size(&size)?;
            let t = std::time::Instant::now();
            let n = protok_cli::gallery::gallery(
                &out,
                size,
                threads,
                std::io::IsTerminal::is_terminal(&std::io::stderr()),
            )?;
            eprintln!(
                "protok: {n} pictures in {:.1} s; open {}",
                t.elapsed().as_secs_f64(),
                out.join("index.html").display()
            );
            Ok(())
        }
        Command::Inspect {
            scene,
            effect,
            technique,
            sets,
            out,
            size,
            threads,
        } => {
            let size = render_cmd::parse_size(&size)?;
            let scene = scene.unwrap_or_else(|| protok_scene::builtin::DEFAULT_SCENE.to_string());
            match effect {
                Some(name) => {
                    let choice = render_cmd::EffectChoice {
                        name,
                        technique,
                        sets,
                    };
                    protok_cli::gallery::inspect_effect(&scene, size, &out, threads, &choice)?;
                }
                None => protok_cli::gallery::inspect(&scene, size, &out, threads)?,
            }
            eprintln!("protok: passes of '{scene}' in {}", out.display());
            Ok(())
        }
        Command::Effects { effect } => {
            print!("{}", protok_cli::effects_cmd::listing(effect.as_deref())?);
            Ok(())
        }
        Command::View {
            scene,
            effect,
            technique,
            sets,
            size,
            scale,
            fixed_scale,
            script,
            threads,
        } => {
            if !(0.1..=1.0).contains(&scale) {
                return Err(format!("scale {scale}: expected 0.1..=1"));
            }
            protok_view::window::run(protok_view::window::WindowOptions {
                viewer: protok_view::Options {
                    scene: scene
                        .unwrap_or_else(|| protok_scene::builtin::DEFAULT_SCENE.to_string()),
                    effect,
                    technique,
                    sets,
                    threads,
                    render_scale: scale,
                    auto_scale: !fixed_scale,
                    show_timings: true,
                },
                size: render_cmd::parse_size(&size)?,
                script,
            })
        }
        Command::Scenes => {
            for (name, what) in protok_scene::builtin::SCENES {
                println!("{name:<10} {what}");
            }
            Ok(())
        }
        Command::Bench {
            workloads,
            threads,
            frames,
            warmup,
            json,
            save,
            no_overlap,
        } => {
            let device = Device::new(threads)
                .map_err(|e| e.to_string())?
                .with_overlap(!no_overlap);
            let names: Vec<String> = if workloads.is_empty() {
                WORKLOADS.iter().map(|s| s.to_string()).collect()
            } else {
                workloads
            };
            for n in &names {
                if !WORKLOADS.contains(&n.as_str()) {
                    return Err(format!(
                        "unknown workload '{n}'; the workloads are {}",
                        WORKLOADS.join(", ")
                    ));
                }
            }
            if let Some(dir) = &save {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
            }
            let opts = BenchOptions {
                frames: frames.max(1),
                warmup,
            };
            for n in &names {
                let r = bench::run(n, &device, &opts)?;
                if json {
                    println!("{}", r.json());
                } else {
                    println!(
                        "{:<10} {:>9.2} ms/frame (min {:.2}, {} frames, {} threads)",
                        r.name,
                        r.median_ms(),
                        r.frame_ms.iter().cloned().fold(f64::INFINITY, f64::min),
                        r.frame_ms.len(),
                        r.threads
                    );
                }
                if let Some(dir) = &save {
                    let p = dir.join(format!("{n}.png"));
                    r.image.save_png(&p).map_err(|e| e.to_string())?;
                }
            }
            Ok(())
        }
        Command::BenchLights {
            lights,
            size,
            frames,
            threads,
            json,
        } => {
            let size = render_cmd::parse_size(&size)?;
            let counts: Vec<usize> = lights
                .split(',')
                .map(|s| match s.trim().parse::<usize>() {
                    Ok(n) if (1..=4096).contains(&n) => Ok(n),
                    _ => Err(format!(
                        "lights '{lights}': expected comma-separated counts in 1..=4096"
                    )),
                })
                .collect::<Result<_, _>>()?;
            let device = Device::new(threads).map_err(|e| e.to_string())?;
            let t = device.threads();
            if !json {
                println!(
                    "{:<10} {:>6} {:>11} {:>7} {:>12}",
                    "strategy", "lights", "ms/frame", "draws", "fragments"
                );
            }
            lights_bench::sweep(&device, &counts, size, frames, |r| {
                if json {
                    println!("{}", r.json(size.0, size.1, t));
                } else {
                    println!(
                        "{:<10} {:>6} {:>11.2} {:>7} {:>12}",
                        r.strategy, r.lights, r.median_ms, r.draws, r.fragments_shaded
                    );
                }
            })?;
            let registry = protok_fx::Registry::with_builtin();
            let (same, alt, switches, us) =
                lights_bench::variant_switch_cost(&device, &registry, frames.max(5))?;
            if json {
                println!(
                    "{}",
                    serde_json::json!({"name": "variant_switch", "renderer": "protok", "threads": t,
                        "variants_compiled": protok_fx::variants::flags::VARIANTS,
                        "one_variant_ms": same, "alternating_ms": alt, "switches_per_frame": switches, "us_per_switch": us})
                );
            } else {
                println!(
                    "übershader: {} variants compiled; 1000 draws: {same:.2} ms with one variant, {alt:.2} ms alternating two ({switches} switches): {us:.2} µs per switch",
                    protok_fx::variants::flags::VARIANTS
                );
            }
            Ok(())
        }
        Command::Replay {
            trace,
            out,
            threads,
        } => {
            let device = Device::new(threads).map_err(|e| e.to_string())?;
            let t = Trace::load(&trace).map_err(|e| e.to_string())?;
            let img = t
                .render(&device)
                .map_err(|e| format!("{}: {e}", trace.display()))?;
            render_cmd::write_atomically(&out, |tmp| img.save_png(tmp).map_err(|e| e.to_string()))?;
            Ok(())
        }
    }
}
