//! `protok view` in a real window, on a virtual X server (Xvfb): a script changes a
//! parameter, switches technique and debug view and takes screenshots, while the test edits
//! the effect file on disk (a good edit, then a broken one).
//!
//! Needs `Xvfb` (Debian: `apt-get install xvfb`; `.ci/run` installs it). Without it the
//! test fails, unless `PROTOK_SKIP_XVFB=1` says to skip it.
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts Xvfb on a free display; returns it and the display name.
fn xvfb() -> Option<(Xvfb, String)> {
    let child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x720x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            if std::env::var_os("PROTOK_SKIP_XVFB").is_some() {
                eprintln!("skipped: Xvfb not found ({e}) and PROTOK_SKIP_XVFB is set");
                return None;
            }
            panic!(
                "Xvfb not found ({e}): install it (apt-get install xvfb) or set PROTOK_SKIP_XVFB=1"
            );
        }
    };
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let n: u32 = line
        .trim()
        .parse()
        .expect("Xvfb printed its display number");
    Some((Xvfb(child), format!(":{n}")))
}

fn wait_for(p: &Path, child: &mut Child, what: &str) {
    let start = Instant::now();
    while !p.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the viewer exited ({status}) before {what}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no {what} within 120 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Written under its final name in one go by the PNG encoder; let it finish.
    std::thread::sleep(Duration::from_millis(100));
}

fn write_atomically(path: &Path, text: &str) {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

const W: u32 = 800;
const H: u32 = 450;

/// Pixels that differ (any channel by more than 2) in columns `xs`, rows `y0..H`.
fn region_diff(
    a: &image::RgbaImage,
    b: &image::RgbaImage,
    xs: std::ops::Range<u32>,
    y0: u32,
) -> usize {
    (y0..H)
        .flat_map(|y| xs.clone().map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            (0..3).any(|c| p[c].abs_diff(q[c]) > 2)
        })
        .count()
}

/// Pixels of the 3D view (below the frame-time line, left of the panel) that differ.
fn view_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    region_diff(a, b, 0..440, 40)
}

/// Pixels of the panel's lower part (below the frame times) that differ.
fn panel_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    region_diff(a, b, 480..W, 150)
}

#[test]
fn the_viewer_runs_a_script_and_reloads_the_effect_in_a_window() {
    let Some((_x, display)) = xvfb() else {
        return;
    };
    let dir: PathBuf =
        std::env::temp_dir().join(format!("protok_view_xvfb_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fx = dir.join("mine.fx.toml");
    let source = include_str!("../../protok-fx/effects/gooch.fx.toml");
    std::fs::write(&fx, source).unwrap();
    // The effect's WGSL technique reads its shader beside it.
    std::fs::create_dir_all(dir.join("shaders")).unwrap();
    std::fs::write(
        dir.join("shaders/gooch.wgsl"),
        include_str!("../../protok-fx/effects/shaders/gooch.wgsl"),
    )
    .unwrap();
    let script = dir.join("script.txt");
    let shot = |n: &str| dir.join(format!("{n}.png"));
    std::fs::write(
        &script,
        [
            "wait 2".to_string(),
            format!("screenshot {}", shot("a").display()),
            "set warm 1,0,0".into(),
            format!("screenshot {}", shot("b").display()),
            "technique plain".into(),
            format!("screenshot {}", shot("c").display()),
            "view normals".into(),
            format!("screenshot {}", shot("d").display()),
            "view final".into(),
            "wait 1".into(),
            format!("screenshot {}", shot("e").display()),
            "wait_reload 30".into(),
            "wait 1".into(),
            format!("screenshot {}", shot("f").display()),
            "wait_reload 30".into(),
            "wait 1".into(),
            format!("screenshot {}", shot("g").display()),
            "quit".into(),
        ]
        .join("\n"),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_protok"))
        .args(["view", "sphere", "--effect"])
        .arg(&fx)
        .args([
            "--size",
            &format!("{W}x{H}"),
            "--fixed-scale",
            "--threads",
            "2",
            "--script",
        ])
        .arg(&script)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A good edit once the viewer waits for it: the cool tone (never set by the script)
    // turns green; then a broken one.
    wait_for(&shot("e"), &mut child, "screenshot e");
    write_atomically(
        &fx,
        &source.replacen("default = [0.0, 0.0, 0.55]", "default = [0.0, 0.8, 0.0]", 1),
    );
    wait_for(&shot("f"), &mut child, "screenshot f (after the good edit)");
    let broken = source.replacen("default = 0.25", "default = \"a quarter\"", 1);
    write_atomically(&fx, &broken);
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{stdout}\nstderr:\n{stderr}",
        out.status
    );
    let img = |n: &str| {
        let i = image::open(shot(n)).unwrap().to_rgba8();
        assert_eq!(i.dimensions(), (W, H), "screenshot {n} is the window");
        i
    };
    let (a, b, c, d, e, f, g) = (
        img("a"),
        img("b"),
        img("c"),
        img("d"),
        img("e"),
        img("f"),
        img("g"),
    );
    assert!(view_diff(&a, &b) > 5000, "the warm tone changed the view");
    assert!(
        view_diff(&b, &c) > 200,
        "the plain technique has no silhouette edges"
    );
    assert!(view_diff(&c, &d) > 5000, "the normals view");
    assert!(view_diff(&c, &e) == 0, "back to the final view");
    assert!(view_diff(&e, &f) > 5000, "the good edit shows");
    assert_eq!(
        view_diff(&f, &g),
        0,
        "a broken edit keeps the last good effect running"
    );
    assert!(panel_diff(&f, &g) > 300, "the error shows in the panel");
    let line = broken
        .lines()
        .position(|l| l.contains("a quarter"))
        .unwrap()
        + 1;
    assert!(
        stdout.contains(&format!("reloaded {}", fx.display())),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("reload failed: {}:{line}:", fx.display())),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
