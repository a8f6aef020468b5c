//! `protok`: render traces and run the benchmarks of the software GPU.
use clap::{Parser, Subcommand};
use protok::Device;
use protok_cli::bench::{self, BenchOptions, WORKLOADS};
use protok_cli::trace::Trace;
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Run the benchmark workloads (fill, tris, phong_tex, shadow, blend) and report times.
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
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("protok: {e}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Bench {
            workloads,
            threads,
            frames,
            warmup,
            json,
            save,
        } => {
            let device = Device::new(threads).map_err(|e| e.to_string())?;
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
            img.save_png(&out).map_err(|e| e.to_string())?;
            Ok(())
        }
    }
}
