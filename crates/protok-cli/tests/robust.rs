//! Hostile input at the CLI and trace level: the caps of [`protok::Limits`] on traces and on
//! the requested frame size, and Ctrl-C during a multi-frame render (complete frames only).
use protok::Limits;
use protok_cli::trace::Trace;
use std::path::{Path, PathBuf};
use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_protok");

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("protok-robust-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn triangle(extra: serde_json::Value) -> serde_json::Value {
    let mut d = serde_json::json!({"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]});
    if let (Some(d), Some(e)) = (d.as_object_mut(), extra.as_object()) {
        d.extend(e.clone());
    }
    d
}

fn parse_err(doc: &serde_json::Value, dir: &Path, limits: &Limits) -> String {
    match Trace::parse_with_limits(&doc.to_string(), dir, limits) {
        Ok(_) => panic!("parsed under {limits:?}: {doc}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn trace_caps_name_the_draw_and_the_cap() {
    let dir = TempDir::new("trace");
    let d = &dir.0;
    // 16384 x 16384 is a valid trace size but past the default pixel cap (1 GiB of colour).
    let huge = serde_json::json!({"width": 16384, "height": 16384, "draws": []});
    let e = parse_err(&huge, d, &Limits::DEFAULT);
    assert!(e.contains("max_target_pixels"), "{e}");
    let at_cap = serde_json::json!({"width": 8192, "height": 8192, "draws": []});
    assert!(Trace::parse(&at_cap.to_string(), d).is_ok());

    let doc =
        serde_json::json!({"width": 8, "height": 8, "draws": [triangle(serde_json::json!({}))]});
    let e = parse_err(
        &doc,
        d,
        &Limits {
            max_vertices: 2,
            ..Limits::DEFAULT
        },
    );
    assert!(
        e.contains("draw 0") && e.contains("max_vertices = 2"),
        "{e}"
    );
    let indexed = serde_json::json!({"width": 8, "height": 8,
        "draws": [triangle(serde_json::json!({"indices": [0, 1, 2, 2, 1, 0]}))]});
    let e = parse_err(
        &indexed,
        d,
        &Limits {
            max_indices: 5,
            ..Limits::DEFAULT
        },
    );
    assert!(e.contains("draw 0") && e.contains("max_indices = 5"), "{e}");

    // Texture files: checked from their header; a checker texture by its size.
    let img = image::RgbaImage::from_pixel(64, 4, image::Rgba([1, 2, 3, 255]));
    img.save(dir.path("wide.png")).unwrap();
    let textured = serde_json::json!({"width": 8, "height": 8,
        "draws": [triangle(serde_json::json!({"uvs": [[0, 0], [1, 0], [0, 1]], "texture": {"png": "wide.png"}}))]});
    let small = Limits {
        max_texture_dimension: 32,
        ..Limits::DEFAULT
    };
    assert!(Trace::parse(&textured.to_string(), d).is_ok());
    let e = parse_err(&textured, d, &small);
    assert!(
        e.contains("draw 0") && e.contains("wide.png") && e.contains("max_texture_dimension = 32"),
        "{e}"
    );
    let checker = serde_json::json!({"width": 8, "height": 8,
        "draws": [triangle(serde_json::json!({"texture": {"checker": {"size": 64, "cell": 8,
            "colors": [[0, 0, 0, 255], [255, 255, 255, 255]]}}}))]});
    let e = parse_err(&checker, d, &small);
    assert!(e.contains("max_texture_dimension = 32"), "{e}");

    // The file itself: its size against the allocation cap, and no devices.
    let p = dir.path("t.json");
    std::fs::write(&p, doc.to_string()).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    let e = Trace::load_with_limits(
        &p,
        &Limits {
            max_allocation: len - 1,
            ..Limits::DEFAULT
        },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("t.json") && e.contains("max_allocation"), "{e}");
    let e = Trace::load(Path::new("/dev/zero"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

#[test]
fn a_frame_past_the_target_caps_is_refused_before_rendering() {
    let dir = TempDir::new("size");
    let out = dir.path("x.png");
    let o = Command::new(EXE)
        .args([
            "render",
            "shapes",
            "--size",
            "8192x8192",
            "--ssaa",
            "8",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("max_target_dimension") && err.contains("65536x65536"),
        "{err}"
    );
    assert!(!out.exists());
}

/// Ctrl-C in the middle of an animation: the run stops after the frame it is on, exits 130,
/// and every file left is a complete frame under its final name (no partial files).
#[test]
fn ctrl_c_leaves_complete_frames_only() {
    let dir = TempDir::new("sigint");
    let out = dir.path("f.png");
    let child = Command::new(EXE)
        .args([
            "render",
            "teapot",
            "--size",
            "160x90",
            "--ssaa",
            "2",
            "--threads",
            "2",
            "--frames",
            "0..119",
            "--out",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the second frame, then interrupt.
    let second = dir.path("f_0001.png");
    let start = std::time::Instant::now();
    while !second.exists() {
        assert!(
            start.elapsed().as_secs() < 120,
            "no frame written in two minutes"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 2 && names.len() < 120, "{names:?}");
    for (i, n) in names.iter().enumerate() {
        assert_eq!(
            n,
            &format!("f_{i:04}.png"),
            "only complete frames, in order"
        );
        let img = image::open(dir.path(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert_eq!((img.width(), img.height()), (160, 90));
    }
}
