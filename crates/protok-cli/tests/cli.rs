//! The `protok` command, run as a process: help, scene listing, rendering stills, EXR and
//! sharded animations, glTF and OBJ files, and every error path (one `protok:` line on
//! stderr, exit status 1; clap's usage errors exit 2; never a panic).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const EXE: &str = env!("CARGO_BIN_EXE_protok");

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("protok-cli-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
    fn s(&self, file: &str) -> String {
        self.path(file).display().to_string()
    }
    /// The names in the folder, sorted.
    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn protok(args: &[&str]) -> Output {
    let out = Command::new(EXE)
        .args(args)
        .output()
        .expect("run the protok binary");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("panicked"),
        "protok {args:?} panicked:\n{err}"
    );
    out
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs and expects success.
fn ok(args: &[&str]) -> Output {
    let o = protok(args);
    assert!(
        o.status.success(),
        "protok {args:?} failed ({:?}):\n{}",
        o.status.code(),
        stderr(&o)
    );
    o
}

/// Runs and expects one `protok: ...` line on stderr and exit status 1; returns the line.
fn fails(args: &[&str]) -> String {
    let o = protok(args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "protok {args:?}: exit status (stderr: {err})"
    );
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "protok {args:?}: one line on stderr, got {err:?}"
    );
    assert!(
        lines[0].starts_with("protok: "),
        "protok {args:?}: {:?}",
        lines[0]
    );
    lines[0].to_string()
}

fn png_size(path: &Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

// ---------------------------------------------------------------------------------------
// Help and listing.
// ---------------------------------------------------------------------------------------

#[test]
fn help_for_the_command_and_each_subcommand() {
    let o = ok(&["--help"]);
    let text = stdout(&o);
    for sub in ["render", "scenes", "bench", "replay"] {
        assert!(text.contains(sub), "--help lists {sub}:\n{text}");
    }
    for sub in [
        "render",
        "scenes",
        "bench",
        "bench-lights",
        "replay",
        "effects",
        "inspect",
        "gallery",
    ] {
        let o = ok(&[sub, "--help"]);
        let t = stdout(&o);
        assert!(t.contains("Usage"), "{sub} --help:\n{t}");
    }
    let t = stdout(&ok(&["render", "--help"]));
    for flag in [
        "--size",
        "--ssaa",
        "--frames",
        "--shard",
        "--camera",
        "--out",
        "--effect",
        "--technique",
        "--set",
    ] {
        assert!(t.contains(flag), "render --help documents {flag}");
    }
    ok(&["help", "render"]);
    let v = stdout(&ok(&["--version"]));
    assert!(v.starts_with("protok "), "{v}");
}

#[test]
fn scenes_lists_the_builtin_scenes() {
    let o = ok(&["scenes"]);
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), protok_scene::builtin::SCENES.len());
    for ((name, what), line) in protok_scene::builtin::SCENES.iter().zip(&lines) {
        assert_eq!(line.split_whitespace().next(), Some(*name), "{line}");
        assert!(line.contains(what), "{line}");
    }
}

// ---------------------------------------------------------------------------------------
// Rendering.
// ---------------------------------------------------------------------------------------

#[test]
fn render_a_builtin_scene_to_png() {
    let dir = TempDir::new("png");
    let out = dir.s("x.png");
    let o = ok(&[
        "render",
        "teapot",
        "--size",
        "64x36",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    let err = stderr(&o);
    assert!(err.starts_with("protok: 1 frame(s)"), "{err}");
    assert_eq!(png_size(&dir.path("x.png")), (64, 36));
    let img = image::open(dir.path("x.png")).unwrap().to_rgba8();
    let first = img.get_pixel(0, 0);
    assert!(img.pixels().any(|p| p != first), "not a flat image");
    assert_eq!(dir.files(), vec!["x.png"], "no leftover temporary file");
}

#[test]
fn render_to_exr_writes_openexr() {
    let dir = TempDir::new("exr");
    let out = dir.s("x.exr");
    ok(&[
        "render",
        "teapot",
        "--size",
        "64x36",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    let bytes = std::fs::read(dir.path("x.exr")).unwrap();
    assert_eq!(
        &bytes[..4],
        &[0x76, 0x2f, 0x31, 0x01],
        "OpenEXR magic number"
    );
    let t = protok::Texture::load(dir.path("x.exr"), protok::ColorSpace::Linear).unwrap();
    assert_eq!((t.width(), t.height()), (64, 36));
    assert_eq!(dir.files(), vec!["x.exr"]);
}

#[test]
fn render_with_ssaa_and_into_a_new_folder() {
    let dir = TempDir::new("ssaa");
    let out = dir.s("sub/folder/y.png");
    ok(&[
        "render",
        "alpha",
        "--size",
        "32x18",
        "--ssaa",
        "2",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    assert_eq!(png_size(&dir.path("sub/folder/y.png")), (32, 18));
}

#[test]
fn uppercase_output_extension_is_accepted() {
    let dir = TempDir::new("upper");
    let out = dir.s("X.PNG");
    ok(&[
        "render",
        "teapot",
        "--size",
        "16x16",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    assert_eq!(png_size(&dir.path("X.PNG")), (16, 16));
    assert_eq!(dir.files(), vec!["X.PNG"]);
}

#[test]
fn frames_and_shards_write_exactly_their_frames() {
    let dir = TempDir::new("shard");
    let out = dir.s("x.png");
    let o = ok(&[
        "render",
        "teapot",
        "--size",
        "16x9",
        "--threads",
        "2",
        "--frames",
        "0..5",
        "--shard",
        "1/3",
        "--out",
        &out,
    ]);
    assert!(
        stderr(&o).starts_with("protok: 2 frame(s)"),
        "{}",
        stderr(&o)
    );
    assert_eq!(dir.files(), vec!["x_0001.png", "x_0004.png"]);
    for f in dir.files() {
        assert_eq!(png_size(&dir.path(&f)), (16, 9));
    }

    let dir = TempDir::new("shard-all");
    let out = dir.s("x.png");
    ok(&[
        "render",
        "teapot",
        "--size",
        "16x9",
        "--threads",
        "2",
        "--frames",
        "0..2",
        "--shard",
        "0/1",
        "--out",
        &out,
    ]);
    assert_eq!(dir.files(), vec!["x_0000.png", "x_0001.png", "x_0002.png"]);
    // A turntable: the frames differ.
    let a = image::open(dir.path("x_0000.png")).unwrap().to_rgba8();
    let b = image::open(dir.path("x_0002.png")).unwrap().to_rgba8();
    assert_ne!(a.as_raw(), b.as_raw(), "the camera turns between frames");

    // Shards together render every frame once: 2/3 gets 2 and 5.
    let dir = TempDir::new("shard-last");
    let out = dir.s("x.exr");
    ok(&[
        "render",
        "teapot",
        "--size",
        "8x8",
        "--threads",
        "2",
        "--frames",
        "0..5",
        "--shard",
        "2/3",
        "--out",
        &out,
    ]);
    assert_eq!(dir.files(), vec!["x_0002.exr", "x_0005.exr"]);
}

/// A triangle in a glTF file with an external .bin buffer, and an orthographic camera.
fn write_gltf(dir: &TempDir) -> String {
    let pos: [f32; 9] = [-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 0.0, 1.0, 0.0];
    let bin: Vec<u8> = pos.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.path("tri.bin"), &bin).unwrap();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, 2.0]}],
        "cameras": [{"type": "orthographic",
                     "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]},
                       "extensions": {"KHR_materials_unlit": {}}}],
        "extensionsUsed": ["KHR_materials_unlit"],
        "buffers": [{"byteLength": bin.len(), "uri": "tri.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [-1.0, -1.0, 0.0], "max": [1.0, 1.0, 0.0]}]
    });
    let p = dir.s("tri.gltf");
    std::fs::write(&p, serde_json::to_vec(&doc).unwrap()).unwrap();
    p
}

#[test]
fn render_gltf_and_obj_files() {
    let dir = TempDir::new("files");
    let gltf = write_gltf(&dir);
    let out = dir.s("g.png");
    ok(&[
        "render",
        &gltf,
        "--size",
        "16x16",
        "--camera",
        "0",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    let img = image::open(dir.path("g.png")).unwrap().to_rgba8();
    // The unlit red triangle covers the centre, the background the top corners.
    assert_eq!(img.get_pixel(8, 10).0, [255, 0, 0, 255]);
    assert_ne!(img.get_pixel(0, 0).0, [255, 0, 0, 255]);

    let obj = dir.s("q.obj");
    std::fs::write(&obj, "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n").unwrap();
    let out = dir.s("o.png");
    ok(&[
        "render",
        &obj,
        "--size",
        "16x16",
        "--threads",
        "2",
        "--out",
        &out,
    ]);
    assert_eq!(png_size(&dir.path("o.png")), (16, 16));
}

// ---------------------------------------------------------------------------------------
// Errors.
// ---------------------------------------------------------------------------------------

#[test]
fn unknown_scene_lists_the_builtin_scenes() {
    let dir = TempDir::new("e-scene");
    let out = dir.s("x.png");
    let e = fails(&["render", "no-such-scene", "--size", "8x8", "--out", &out]);
    assert!(e.contains("no-such-scene"), "{e}");
    for (name, _) in protok_scene::builtin::SCENES {
        assert!(e.contains(name), "{e} lists {name}");
    }
    assert!(dir.files().is_empty(), "nothing written");
}

#[test]
fn missing_and_unsupported_scene_files() {
    let dir = TempDir::new("e-file");
    let out = dir.s("x.png");
    let missing = dir.s("missing.gltf");
    let e = fails(&["render", &missing, "--size", "8x8", "--out", &out]);
    assert!(e.contains(&missing), "{e}");
    let missing = dir.s("missing.obj");
    let e = fails(&["render", &missing, "--size", "8x8", "--out", &out]);
    assert!(e.contains(&missing), "{e}");
    let bad = dir.s("bad.gltf");
    std::fs::write(&bad, "{ not json").unwrap();
    let e = fails(&["render", &bad, "--size", "8x8", "--out", &out]);
    assert!(e.contains(&bad), "{e}");
    let txt = dir.s("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    let e = fails(&["render", &txt, "--size", "8x8", "--out", &out]);
    assert!(e.contains("notes.txt") && e.contains("unsupported"), "{e}");
    assert!(!dir.path("x.png").exists());
}

#[test]
fn bad_render_options_are_one_line_errors() {
    let dir = TempDir::new("e-opts");
    let out = dir.s("x.png");
    let cases: &[(&[&str], &str)] = &[
        (&["--size", "abc"], "size"),
        (&["--size", "0x10"], "size"),
        (&["--size", "64x"], "size"),
        (&["--size", "20000x10"], "size"),
        (&["--frames", "5..2"], "frames"),
        (&["--frames", "a..b"], "frames"),
        (&["--frames", "0..3", "--shard", "3/3"], "shard"),
        (&["--frames", "0..3", "--shard", "1/0"], "shard"),
        (&["--frames", "0..3", "--shard", "one"], "shard"),
        (&["--ssaa", "0"], "ssaa"),
        (&["--ssaa", "9"], "ssaa"),
        (&["--camera", "5"], "camera"),
    ];
    for (extra, word) in cases {
        let mut args = vec!["render", "teapot", "--threads", "2", "--out", &out];
        if !extra.contains(&"--size") {
            args.extend_from_slice(&["--size", "8x8"]);
        }
        args.extend_from_slice(extra);
        let e = fails(&args);
        assert!(e.contains(word), "{extra:?}: {e}");
    }
    for bad_out in ["x.jpg", "x", "x.png.txt"] {
        let p = dir.s(bad_out);
        let e = fails(&["render", "teapot", "--size", "8x8", "--out", &p]);
        assert!(e.contains(".png") && e.contains(".exr"), "{e}");
    }
    // The output's folder cannot be created: a file is in the way.
    std::fs::write(dir.path("file"), "x").unwrap();
    let p = dir.s("file/x.png");
    let e = fails(&[
        "render",
        "teapot",
        "--size",
        "8x8",
        "--threads",
        "2",
        "--out",
        &p,
    ]);
    assert!(e.contains("file"), "{e}");
    assert_eq!(dir.files(), vec!["file"], "nothing else written");
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &["render", "--bogus"][..],
        &["render", "--ssaa", "many"],
        &["render", "--camera", "-1"],
        &["frobnicate"],
        &[],
    ] {
        let o = protok(args);
        assert_eq!(o.status.code(), Some(2), "protok {args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty());
    }
}

#[test]
fn replay_runs_a_wgsl_fragment_program_as_the_fixed_one_and_names_its_errors() {
    let dir = TempDir::new("replay_wgsl");
    let draw = |fragment: serde_json::Value| {
        serde_json::json!({
            "width": 48, "height": 32,
            "draws": [{"positions": [[-0.9, -0.9, 0], [0.9, -0.7, 0], [-0.2, 0.9, 0]],
                       "colors": [[1, 0.5, 0.25, 1], [0.2, 1, 0.5, 1], [0.5, 0.5, 1, 1]],
                       "uvs": [[0, 0], [3, 0], [0, 2]],
                       "texture": {"checker": {"size": 16, "cell": 2,
                           "colors": [[255, 255, 255, 255], [40, 90, 200, 255]]}, "mipmaps": true},
                       "sampler": {"min": "LINEAR_MIPMAP_LINEAR"},
                       "fragment": fragment}]
        })
    };
    let render = |name: &str, doc: serde_json::Value| {
        let t = dir.s(&format!("{name}.json"));
        std::fs::write(&t, doc.to_string()).unwrap();
        let out = dir.s(&format!("{name}.png"));
        ok(&["replay", &t, "--threads", "2", "--out", &out]);
        image::open(dir.path(&format!("{name}.png")))
            .unwrap()
            .to_rgba8()
    };
    let fixed = render("fixed", draw(serde_json::Value::Null));
    let wgsl = render(
        "wgsl",
        draw(serde_json::json!({"wgsl": "
            @group(0) @binding(0) var tex: texture_2d<f32>;
            @group(0) @binding(1) var tex_sampler: sampler;
            @fragment fn fs(@location(0) c: vec4<f32>, @location(1) uv: vec2<f32>) -> @location(0) vec4<f32> {
                return c * textureSample(tex, tex_sampler, uv);
            }"})),
    );
    assert_eq!(
        fixed.as_raw(),
        wgsl.as_raw(),
        "the WGSL program is the fixed one"
    );
    assert!(fixed.pixels().filter(|p| p.0[0] > 30).count() > 300);
    // A broken program: the draw, the key, the line and naga's message.
    let t = dir.s("broken.json");
    std::fs::write(
        &t,
        draw(serde_json::json!({"wgsl": "@fragment fn fs() -> @location(0) vec4<f32> {\n  return 1.0;\n}"}))
            .to_string(),
    )
    .unwrap();
    let e = fails(&["replay", &t, "--out", &dir.s("broken.png")]);
    assert!(e.contains("draw 0") && e.contains("'fragment'"), "{e}");
    assert!(e.contains(":2:") || e.contains(":1:"), "{e}");
}

#[test]
fn replay_renders_a_trace_and_names_the_draw_of_a_malformed_one() {
    let dir = TempDir::new("replay");
    let good = serde_json::json!({
        "width": 8, "height": 8,
        "draws": [{"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]],
                   "colors": [[1, 0, 0, 1], [1, 0, 0, 1], [1, 0, 0, 1]]}]
    });
    let t = dir.s("good.json");
    std::fs::write(&t, good.to_string()).unwrap();
    let out = dir.s("good.png");
    ok(&["replay", &t, "--threads", "2", "--out", &out]);
    let img = image::open(dir.path("good.png")).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (8, 8));
    assert_eq!(img.get_pixel(4, 5).0, [255, 0, 0, 255]);

    let ok_draw = serde_json::json!({"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]});
    let bad_draws = [
        serde_json::json!({"positions": "oops"}),
        serde_json::json!({"positions": [[0, 0, 0]], "bogus": 1}),
        serde_json::json!({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "indices": [0, 1, 7]}),
        serde_json::json!({"positions": [[0, 0, 0], [1, 0, 0]], "colors": [[1, 1, 1, 1]]}),
        serde_json::json!({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                           "texture": {"png": "missing.png"}}),
        serde_json::json!({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                           "texture": {"checker": {"size": 48, "cell": 8,
                               "colors": [[0, 0, 0, 255], [255, 255, 255, 255]]},
                               "mipmaps": true}}),
    ];
    for (i, bad) in bad_draws.iter().enumerate() {
        let doc = serde_json::json!({"width": 8, "height": 8, "draws": [ok_draw, bad]});
        let t = dir.s(&format!("bad{i}.json"));
        std::fs::write(&t, doc.to_string()).unwrap();
        let out = dir.s(&format!("bad{i}.png"));
        let e = fails(&["replay", &t, "--threads", "2", "--out", &out]);
        assert!(e.contains("draw 1"), "{bad}: {e}");
        assert!(e.contains(&t), "names the trace: {e}");
        assert!(!dir.path(&format!("bad{i}.png")).exists());
    }
    // Not JSON, and no file.
    let t = dir.s("broken.json");
    std::fs::write(&t, "{\"width\": 8,").unwrap();
    let e = fails(&["replay", &t, "--out", &dir.s("b.png")]);
    assert!(e.contains(&t), "{e}");
    let e = fails(&["replay", &dir.s("none.json"), "--out", &dir.s("b.png")]);
    assert!(e.contains("none.json"), "{e}");
}

#[test]
fn bench_rejects_an_unknown_workload() {
    let e = fails(&[
        "bench",
        "--workload",
        "nope",
        "--frames",
        "1",
        "--warmup",
        "0",
    ]);
    assert!(e.contains("nope") && e.contains("fill"), "{e}");
}

/// A malformed glTF (a 4-byte stride for 12-byte VEC3 elements) is an error, not a panic.
#[test]
fn malformed_gltf_is_an_error_not_a_panic() {
    let dir = TempDir::new("e-stride");
    let bin = vec![0u8; 36];
    std::fs::write(dir.path("s.bin"), &bin).unwrap();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": 36, "uri": "s.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36, "byteStride": 4}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0]}]
    });
    let p = dir.s("s.gltf");
    std::fs::write(&p, doc.to_string()).unwrap();
    let e = fails(&["render", &p, "--size", "8x8", "--out", &dir.s("x.png")]);
    assert!(e.contains(&p), "{e}");
}

#[test]
fn inspect_writes_every_pass_and_a_summary_of_them() {
    let dir = TempDir::new("inspect");
    let out = protok(&["inspect", "alpha", "--size", "64x36", "--out", &dir.s("i")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sub = dir.path("i");
    let files = files_in(&sub);
    for name in [
        "final.png",
        "depth.png",
        "normals.png",
        "albedo.png",
        "overdraw.png",
        "mip_level.png",
        "quad_utilisation.png",
        "wireframe.png",
        "summary.json",
    ] {
        assert!(
            files.contains(&name.to_string()),
            "{name} missing from {files:?}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sub.join("summary.json")).unwrap()).unwrap();
    let passes = summary["passes"].as_array().unwrap();
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "forward",
            "depth",
            "normals",
            "albedo",
            "overdraw",
            "mip_level",
            "quad_utilisation",
            "wireframe"
        ]
    );
    let forward = &passes[0];
    // The alpha scene: a floor and three quads, one alpha-tested (MASK discards fragments).
    assert_eq!(forward["draws"], 4);
    assert!(forward["fragments_shaded"].as_u64().unwrap() > 0);
    assert!(forward["fragments_discarded"].as_u64().unwrap() > 0);
    assert!(
        forward["fragments_written"].as_u64().unwrap()
            + forward["fragments_discarded"].as_u64().unwrap()
            <= forward["fragments_shaded"].as_u64().unwrap()
    );
    // Overdraw runs without the depth test, so nothing fails it.
    assert_eq!(passes[4]["depth_failed"], 0);
}

/// The names in a folder, sorted.
fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn gallery_writes_every_scene_and_an_index() {
    let dir = TempDir::new("gallery");
    let out = protok(&["gallery", "--size", "48x27", "--out", &dir.s("g")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let g = dir.path("g");
    let files = files_in(&g);
    let html = std::fs::read_to_string(g.join("index.html")).unwrap();
    for scene in [
        "shapes",
        "teapot",
        "materials",
        "bricks",
        "terrain",
        "alpha",
        "lights",
    ] {
        let png = format!("{scene}.png");
        assert!(files.contains(&png), "{png} missing");
        assert!(
            html.contains(&format!("src=\"{png}\"")),
            "index.html lacks {png}"
        );
    }
    for (demo, _) in protok_fx::texturing::DEMOS {
        let png = format!("tx_{demo}.png");
        assert!(files.contains(&png), "{png} missing");
        assert!(
            html.contains(&format!("src=\"{png}\"")),
            "index.html lacks {png}"
        );
    }
    assert!(html.contains("ms per frame"));
    assert!(!files.iter().any(|f| f.contains(".partial")), "{files:?}");
}

// ---------------------------------------------------------------------------------------
// Effects.
// ---------------------------------------------------------------------------------------

#[test]
fn effects_lists_effects_techniques_and_annotated_parameters() {
    let t = stdout(&ok(&["effects"]));
    for name in ["standard", "phong", "blinn_phong", "gooch", "many_lights"] {
        assert!(t.contains(&format!("{name} — ")), "{name} listed:\n{t}");
    }
    for line in [
        "technique silhouette",
        "technique deferred",
        "pass lighting: fullscreen/deferred_lighting draw Fullscreen writes [frame] reads [albedo, normal, position, specular]",
        "pass lights: standard/one_light draw Opaque per light",
        "\"Warm tone\", widget color, group Tones",
        "range 1..256, step 1",
        "vertex programs:",
        "fragment programs:",
    ] {
        assert!(t.contains(line), "listing has {line:?}:\n{t}");
    }
    let one = stdout(&ok(&["effects", "gooch"]));
    assert!(
        one.starts_with("gooch — ") && !one.contains("phong — "),
        "{one}"
    );
    let e = fails(&["effects", "gouch"]);
    assert!(
        e.starts_with("protok: unknown effect `gouch`; the built-in effects are: standard, phong"),
        "{e}"
    );
}

#[test]
fn render_with_an_effect_a_technique_and_parameters() {
    let dir = TempDir::new("effect");
    let a = dir.s("a.png");
    ok(&[
        "render", "teapot", "--effect", "gooch", "--size", "64x36", "--out", &a,
    ]);
    assert_eq!(png_size(&dir.path("a.png")), (64, 36));
    let b = dir.s("b.png");
    ok(&[
        "render",
        "teapot",
        "--effect",
        "gooch",
        "--technique",
        "plain",
        "--set",
        "warm=1,0,0",
        "--set",
        "cool=0,0,1",
        "--size",
        "64x36",
        "--out",
        &b,
    ]);
    let (ia, ib) = (
        image::open(&a).unwrap().to_rgb8(),
        image::open(&b).unwrap().to_rgb8(),
    );
    assert_ne!(ia.as_raw(), ib.as_raw(), "parameters change the picture");
    // The built-in scene by default, and an effect file from disk.
    let file = dir.s("mine.fx.toml");
    std::fs::write(&file, "[effect]\nname = \"mine\"\n[[technique]]\nname = \"t\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n").unwrap();
    ok(&[
        "render",
        "--effect",
        &file,
        "--size",
        "32x18",
        "--out",
        &dir.s("c.png"),
    ]);
    ok(&[
        "render",
        "--effect",
        "many_lights",
        "--technique",
        "deferred",
        "--size",
        "32x18",
        "--out",
        &dir.s("d.png"),
    ]);
}

#[test]
fn effect_errors_are_one_line() {
    let dir = TempDir::new("effect-errors");
    let out = dir.s("x.png");
    let e = fails(&["render", "--effect", "nope", "--out", &out]);
    assert!(e.contains("unknown effect `nope`"), "{e}");
    let e = fails(&[
        "render",
        "--effect",
        "gooch",
        "--technique",
        "fancy",
        "--out",
        &out,
    ]);
    assert_eq!(
        e,
        "protok: effect `gooch` has no technique `fancy`; its techniques are: silhouette, plain, silhouette_wgsl"
    );
    let e = fails(&[
        "render", "--effect", "gooch", "--set", "warmth=1", "--out", &out,
    ]);
    assert!(
        e.starts_with(
            "protok: effect `gooch` has no parameter `warmth`; its parameters are: warm, cool"
        ),
        "{e}"
    );
    let e = fails(&[
        "render",
        "--effect",
        "gooch",
        "--set",
        "alpha=yes",
        "--out",
        &out,
    ]);
    assert_eq!(
        e,
        "protok: parameter `alpha` (float): cannot read `yes`: expected 1 comma-separated numbers"
    );
    let e = fails(&[
        "render", "--effect", "gooch", "--set", "alpha", "--out", &out,
    ]);
    assert_eq!(e, "protok: `alpha` is not of the form name=value");
    let bad = dir.s("bad.fx.toml");
    std::fs::write(&bad, "[effect]\nname = \"bad\"\n[[technique]]\nname = \"t\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"nope\"\n").unwrap();
    let e = fails(&["render", "--effect", &bad, "--out", &out]);
    assert!(
        e.starts_with(&format!(
            "protok: {bad}:7:12: unknown fragment program `nope`; the registered ones are:"
        )),
        "{e}"
    );
    // --technique and --set need --effect: a usage error.
    assert_eq!(
        protok(&["render", "--technique", "plain"]).status.code(),
        Some(2)
    );
    assert!(!Path::new(&out).exists());
}

#[test]
fn inspect_of_a_deferred_frame_lists_its_passes_and_gbuffers() {
    let dir = TempDir::new("inspect-deferred");
    let out = dir.s("i");
    ok(&[
        "inspect",
        "many_lights",
        "--effect",
        "many_lights",
        "--technique",
        "deferred",
        "--size",
        "64x36",
        "--out",
        &out,
    ]);
    let files = files_in(&dir.path("i"));
    for f in [
        "final.png",
        "target_albedo.png",
        "target_normal.png",
        "target_position.png",
        "target_specular.png",
        "frame_depth.png",
        "frame_stencil.png",
        "summary.json",
    ] {
        assert!(files.contains(&f.to_string()), "{f} in {files:?}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("i/summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["effect"], "many_lights");
    assert_eq!(j["technique"], "deferred");
    let names: Vec<&str> = j["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["gbuffer", "lighting", "transparent"]);
    assert_eq!(j["passes"][0]["writes"][1], "albedo");
    assert_eq!(j["passes"][1]["reads"][0], "albedo");
    assert_eq!(j["passes"][1]["programs"], "fullscreen/deferred_lighting");
    assert!(j["passes"][0]["fragments_shaded"].as_u64().unwrap() > 0);
    // The übershader technique reports its variants.
    let out2 = dir.s("u");
    ok(&[
        "inspect",
        "many_lights",
        "--effect",
        "many_lights",
        "--technique",
        "uber",
        "--size",
        "32x18",
        "--out",
        &out2,
    ]);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("u/summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["variants"]["compiled"], 64);
    assert!(
        j["variants"]["used"]["diffuse_map+normal_map"]
            .as_u64()
            .unwrap()
            > 0,
        "{}",
        j["variants"]
    );
}

#[test]
fn inspect_shows_a_depth_target_such_as_a_shadow_map() {
    let dir = TempDir::new("inspect-depth-target");
    let fx = dir.s("depth.fx.toml");
    std::fs::write(
        &fx,
        "[effect]\nname = \"depth_first\"\n\n[[target]]\nname = \"shadow_map\"\nformat = \"d32\"\nsize = [128, 128]\n\n\
         [[parameter]]\nname = \"ambient\"\ntype = \"color\"\n\n\
         [[technique]]\nname = \"t\"\n\n[[technique.pass]]\nname = \"depth\"\ndepth = \"shadow_map\"\n\n\
         [[technique.pass]]\nname = \"shade\"\nfragment = \"standard\"\n",
    )
    .unwrap();
    let out = dir.s("i");
    ok(&[
        "inspect", "teapot", "--effect", &fx, "--size", "64x36", "--out", &out,
    ]);
    let files = files_in(&dir.path("i"));
    assert!(
        files.contains(&"target_shadow_map.png".to_string()),
        "{files:?}"
    );
    assert_eq!(png_size(&dir.path("i/target_shadow_map.png")), (128, 128));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("i/summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["passes"][0]["programs"], "standard/depth-only");
    assert_eq!(j["passes"][0]["writes"][0], "shadow_map");
    // The depth picture is not blank: the teapot is nearer than the clear depth somewhere.
    let img = image::open(dir.path("i/target_shadow_map.png"))
        .unwrap()
        .to_rgb8();
    assert!(img.pixels().any(|p| p.0 != [0, 0, 0]));
}

#[test]
fn effects_lists_mirrored_passes_shadow_views_and_billboards() {
    let t = stdout(&ok(&["effects"]));
    for line in [
        "pass reflection: standard/standard draw Scene mirrored writes [frame, frame_depth]",
        "pass scene: standard/standard draw Scene without mirrors writes [frame, frame_depth]",
        "pass shadow_map: light_view/depth-only draw Scene per shadow view writes [shadow_map]",
        "pass billboards: billboard/standard draw Billboards writes [frame, frame_depth]",
        "technique pcss",
    ] {
        assert!(t.contains(line), "{line}:\n{t}");
    }
}

#[test]
fn the_shadow_mirror_and_billboard_scenes_render_with_their_effects() {
    let dir = TempDir::new("scene_effects");
    for (scene, effect) in [
        ("point_shadow", "shadows"),
        ("mirror_floor", "mirror"),
        ("billboards", "billboards"),
    ] {
        let out = dir.s(&format!("{scene}.png"));
        ok(&[
            "render", scene, "--effect", effect, "--size", "64x36", "--out", &out,
        ]);
        assert!(dir.path(&format!("{scene}.png")).exists());
    }
}
