//! The viewer without a window: the panel painted by protok, parameters, techniques, views,
//! presets, hot reload and scripts.
use protok_view::script::{Command, Runner, Script, Step};
use protok_view::{Options, Viewer};
use std::path::{Path, PathBuf};

const SIZE: (u32, u32) = (640, 360);

fn viewer(scene: &str, effect: &str) -> Viewer {
    let o = Options {
        scene: scene.into(),
        effect: effect.into(),
        threads: 2,
        auto_scale: false,
        show_timings: false,
        ..Options::default()
    };
    Viewer::new(&o).unwrap()
}

/// Renders a frame and returns the window's RGBA8 bytes.
fn frame(v: &mut Viewer) -> Vec<u8> {
    v.frame(protok_view::egui::RawInput::default(), SIZE)
        .unwrap();
    v.window_image().unwrap().read_rgba8()
}

/// Pixels that differ (any channel by more than 2) inside columns `x0..x1`.
fn differing(a: &[u8], b: &[u8], x0: u32, x1: u32) -> usize {
    let mut n = 0;
    for y in 0..SIZE.1 {
        for x in x0..x1 {
            let i = ((y * SIZE.0 + x) * 4) as usize;
            if (0..3).any(|c| a[i + c].abs_diff(b[i + c]) > 2) {
                n += 1;
            }
        }
    }
    n
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("protok_view_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 3D view spans the window left of the panel: columns 0..250 are the scene, the
/// last 240 columns are the panel (PANEL_WIDTH points wide).
const VIEW: (u32, u32) = (0, 250);
const PANEL: (u32, u32) = (400, 640);

#[test]
fn the_view_and_the_panel_share_the_window() {
    let mut v = viewer("sphere", "gooch");
    let img = frame(&mut v);
    // The panel: egui's dark theme (grey around 27) with light text on it.
    let px = |x: u32, y: u32| {
        let i = ((y * SIZE.0 + x) * 4) as usize;
        [img[i], img[i + 1], img[i + 2]]
    };
    let panel_bg = px(SIZE.0 - 3, SIZE.1 - 3);
    assert!(
        panel_bg.iter().all(|c| (20..=40).contains(c)),
        "panel background {panel_bg:?}"
    );
    let bright = (PANEL.0..PANEL.1)
        .flat_map(|x| (0..SIZE.1).map(move |y| (x, y)))
        .filter(|&(x, y)| px(x, y)[0] > 150)
        .count();
    assert!(bright > 500, "text in the panel: {bright} bright pixels");
    // The view: the scene's background colour at the corner, the sphere in the middle.
    let bg = px(2, SIZE.1 - 3);
    let centre = px(VIEW.1 / 2, SIZE.1 / 2);
    assert_ne!(bg, centre);
    assert!(bg[2] > bg[0], "sky-blue background: {bg:?}");
}

#[test]
fn a_parameter_change_shows_in_the_view() {
    let mut v = viewer("sphere", "gooch");
    let a = frame(&mut v);
    v.apply(&Command::Set("warm".into(), "1, 0, 0".into()))
        .unwrap();
    let b = frame(&mut v);
    assert!(differing(&a, &b, VIEW.0, VIEW.1) > 2000);
    assert!(v
        .apply(&Command::Set("warm".into(), "not a colour".into()))
        .is_err());
    assert!(v
        .apply(&Command::Set("no_such".into(), "1".into()))
        .is_err());
}

#[test]
fn techniques_and_views_switch() {
    let mut v = viewer("sphere", "phong");
    let per_pixel = frame(&mut v);
    v.apply(&Command::Technique("per_vertex".into())).unwrap();
    assert_eq!(v.effect.runner.technique().name, "per_vertex");
    let per_vertex = frame(&mut v);
    assert!(differing(&per_pixel, &per_vertex, VIEW.0, VIEW.1) > 100);
    assert!(v.apply(&Command::Technique("no_such".into())).is_err());
    let mut seen = vec![per_vertex];
    for name in ["normals", "depth", "wireframe", "frame_depth"] {
        v.apply(&Command::View(name.into())).unwrap();
        let img = frame(&mut v);
        for other in &seen {
            assert!(differing(other, &img, VIEW.0, VIEW.1) > 1000, "view {name}");
        }
        seen.push(img);
    }
    assert!(v.apply(&Command::View("no_such".into())).is_err());
}

#[test]
fn effect_targets_are_views() {
    let mut v = viewer("many_lights", "many_lights");
    v.apply(&Command::Technique("deferred".into())).unwrap();
    let final_img = frame(&mut v);
    v.apply(&Command::View("target:normal".into())).unwrap();
    let normals = frame(&mut v);
    assert!(differing(&final_img, &normals, VIEW.0, VIEW.1) > 5000);
    // A target the effect does not write: an error, shown, and no panic.
    v.apply(&Command::View("target:nothing".into())).unwrap();
    frame(&mut v);
}

#[test]
fn presets_round_trip() {
    let dir = scratch("preset");
    let p = dir.join("gooch.preset.json");
    let mut v = viewer("sphere", "gooch");
    v.apply(&Command::Set("warm".into(), "0.9, 0.1, 0.2".into()))
        .unwrap();
    v.apply(&Command::Set("alpha".into(), "0.75".into()))
        .unwrap();
    v.apply(&Command::Technique("plain".into())).unwrap();
    v.save_preset(&p).unwrap();
    let mut w = viewer("sphere", "gooch");
    w.load_preset(&p).unwrap();
    assert_eq!(w.preset(), v.preset());
    assert_eq!(w.effect.runner.params().float("alpha"), 0.75);
    assert_eq!(w.effect.runner.technique().name, "plain");
    // A preset naming an unknown parameter: the others are applied, the error names it.
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("\"alpha\"", "\"alpah\"");
    std::fs::write(&p, text).unwrap();
    let mut x = viewer("sphere", "gooch");
    let e = x.load_preset(&p).unwrap_err();
    assert!(e.contains("alpah"), "{e}");
    assert_eq!(
        x.effect.runner.params().vec4("warm"),
        w.effect.runner.params().vec4("warm")
    );
}

fn write_atomically(path: &Path, text: &str) {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// Frames until the effect was reloaded (or failed to), at most ~3 s.
fn frames_until_reload(v: &mut Viewer, before: u32) -> Vec<u8> {
    for _ in 0..300 {
        std::thread::sleep(std::time::Duration::from_millis(10));
        v.frame(protok_view::egui::RawInput::default(), SIZE)
            .unwrap();
        if v.effect.attempts() > before {
            return frame(v);
        }
    }
    panic!("no reload within 3 s");
}

#[test]
fn saving_the_effect_file_reloads_it_and_a_broken_edit_keeps_the_last_good_one() {
    let dir = scratch("reload");
    let file = dir.join("mine.fx.toml");
    let source = include_str!("../../protok-fx/effects/gooch.fx.toml");
    std::fs::write(&file, source).unwrap();
    // The effect's WGSL technique reads its shader beside it.
    std::fs::create_dir_all(dir.join("shaders")).unwrap();
    std::fs::write(
        dir.join("shaders/gooch.wgsl"),
        include_str!("../../protok-fx/effects/shaders/gooch.wgsl"),
    )
    .unwrap();
    let mut v = viewer("sphere", file.to_str().unwrap());
    v.apply(&Command::Set("alpha".into(), "0.6".into()))
        .unwrap();
    let first = frame(&mut v);
    // A good edit: the warm tone's default changes; the value set by hand stays.
    write_atomically(
        &file,
        &source.replacen("default = [0.3, 0.3, 0.0]", "default = [1.0, 0.0, 0.0]", 1),
    );
    let edited = frames_until_reload(&mut v, 0);
    assert_eq!(v.effect.reloads, 1);
    assert!(v.effect.error.is_none());
    assert_eq!(v.effect.runner.params().float("alpha"), 0.6);
    let warm = v.effect.runner.params().vec4("warm");
    assert_eq!(
        warm,
        protok::glam::Vec4::new(1.0, 0.0, 0.0, 1.0),
        "the new default"
    );
    assert!(differing(&first, &edited, VIEW.0, VIEW.1) > 2000);
    // A broken edit: the error names the file, line and column; the view is unchanged.
    let broken = source.replacen("default = 0.25", "default = \"a quarter\"", 1);
    write_atomically(&file, &broken);
    let shown = frames_until_reload(&mut v, 1);
    if std::env::var_os("PROTOK_VIEW_DUMP").is_some() {
        for (n, img) in [("edited", &edited), ("shown", &shown)] {
            let p = dir.join(format!("{n}.png"));
            image::save_buffer(p, img, SIZE.0, SIZE.1, image::ExtendedColorType::Rgba8).unwrap();
        }
    }
    let e = v.effect.error.clone().expect("an error");
    let line = broken
        .lines()
        .position(|l| l.contains("a quarter"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("mine.fx.toml:{line}:")), "{e}");
    assert_eq!(
        differing(&edited, &shown, VIEW.0, VIEW.1),
        0,
        "the last good effect runs"
    );
    assert!(
        differing(&edited, &shown, PANEL.0, PANEL.1) > 200,
        "the panel shows the error"
    );
    // Fixed again: it reloads and the error goes.
    write_atomically(&file, source);
    let fixed = frames_until_reload(&mut v, 2);
    assert!(v.effect.error.is_none());
    assert_eq!(v.effect.reloads, 2);
    if std::env::var_os("PROTOK_VIEW_DUMP").is_some() {
        for (n, img) in [("first", &first), ("fixed", &fixed)] {
            let p = dir.join(format!("{n}.png"));
            image::save_buffer(p, img, SIZE.0, SIZE.1, image::ExtendedColorType::Rgba8).unwrap();
        }
    }
    assert_eq!(differing(&first, &fixed, VIEW.0, VIEW.1), 0);
}

#[test]
fn a_script_drives_the_viewer() {
    let dir = scratch("script");
    let text = format!(
        "# a parameter, a technique, a view\n\
         screenshot {d}/a.png\n\
         set warm 1,0,0\n\
         screenshot {d}/b.png\n\
         technique plain\n\
         view normals\n\
         screenshot {d}/c.png\n\
         wait 2\n\
         quit\n\
         screenshot {d}/never.png\n",
        d = dir.display()
    );
    let script = Script::parse(&text, Path::new("test.script")).unwrap();
    let mut v = viewer("sphere", "gooch");
    let mut r = Runner::new(script);
    let mut frames = 0;
    loop {
        frame(&mut v);
        frames += 1;
        if r.after_frame(&mut v).unwrap() == Step::Quit {
            break;
        }
        assert!(frames < 20);
    }
    let load = |n: &str| image::open(dir.join(n)).unwrap().to_rgba8().into_raw();
    let (a, b, c) = (load("a.png"), load("b.png"), load("c.png"));
    assert!(differing(&a, &b, VIEW.0, VIEW.1) > 2000, "warm tone");
    assert!(differing(&b, &c, VIEW.0, VIEW.1) > 2000, "normals view");
    assert!(!dir.join("never.png").exists());
    // A failing command names the script's line.
    let bad = Script::parse("set warm 1,0,0\nset nothing 1\n", Path::new("bad.script")).unwrap();
    let mut r = Runner::new(bad);
    frame(&mut v);
    let e = r.after_frame(&mut v).unwrap_err();
    assert!(e.starts_with("bad.script:2:"), "{e}");
}

#[test]
fn saving_a_wgsl_program_reloads_it_and_a_broken_one_shows_its_line() {
    let dir = scratch("wgsl");
    let file = dir.join("mine.fx.toml");
    std::fs::write(
        &file,
        "[effect]\nname = \"mine\"\n\n[[technique]]\nname = \"main\"\n\n[[technique.pass]]\nname = \"shade\"\nfragment = \"mine\"\n\n[[shader]]\nname = \"mine\"\nfile = \"mine.wgsl\"\n",
    )
    .unwrap();
    let wgsl = dir.join("mine.wgsl");
    let normals = "@fragment\nfn fs(@location(1) n: vec3<f32>) -> @location(0) vec4<f32> {\n    return vec4<f32>(normalize(n) * 0.5 + 0.5, 1.0);\n}\n";
    std::fs::write(&wgsl, normals).unwrap();
    let mut v = viewer("sphere", file.to_str().unwrap());
    assert!(v.effect.error.is_none(), "{:?}", v.effect.error);
    let first = frame(&mut v);
    // Saving the shader (not the effect file) reloads the effect.
    write_atomically(
        &wgsl,
        &normals.replace("normalize(n) * 0.5 + 0.5", "vec3<f32>(1.0, 0.0, 0.0)"),
    );
    let red = frames_until_reload(&mut v, 0);
    assert!(v.effect.error.is_none(), "{:?}", v.effect.error);
    assert!(differing(&first, &red, VIEW.0, VIEW.1) > 2000);
    // A broken program: its file, line and column, and the last good one keeps running.
    write_atomically(
        &wgsl,
        "@fragment\nfn fs() -> @location(0) vec4<f32> {\n    return vec4<f32>(1.0, 0.0) +;\n}\n",
    );
    let shown = frames_until_reload(&mut v, 1);
    let e = v.effect.error.clone().expect("an error");
    assert!(e.contains("mine.wgsl:3:"), "{e}");
    assert_eq!(differing(&red, &shown, VIEW.0, VIEW.1), 0);
}
