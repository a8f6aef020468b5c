//! Conformance: the example traces replayed through protok match the images Mesa's llvmpipe
//! (a conformant OpenGL 4.5 implementation) renders for them, within the tolerance of the
//! trace format (tests/data/traces/FORMAT.md, the same rule as compare.py).
use protok::Device;
use protok_cli::trace::{is_filtered, Comparison, Trace};
use std::path::PathBuf;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/traces")
}

fn check(name: &str) -> (Comparison, bool) {
    let path = data().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap();
    let trace = Trace::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let ours = trace.render(&Device::new(2).unwrap()).unwrap().read_rgba8();
    let reference = image::open(data().join(format!("refs/{name}.png")))
        .unwrap()
        .to_rgba8();
    assert_eq!(
        (reference.width(), reference.height()),
        (trace.width, trace.height)
    );
    let c = Comparison::of(&ours, reference.as_raw());
    (c, is_filtered(&text))
}

fn assert_conforms(name: &str) {
    let (c, filtered) = check(name);
    assert!(c.passes(filtered), "{name}: {c:?} (filtered: {filtered})");
}

#[test]
fn fill_rule_matches_llvmpipe_exactly() {
    let (c, filtered) = check("fill_rule");
    assert!(!filtered);
    // Not a single pixel differs: shared diagonal, included and excluded edges, the sliver.
    assert_eq!(c.max, 0, "{c:?}");
}

#[test]
fn alpha_blend_matches_llvmpipe() {
    assert_conforms("alpha_blend");
}

#[test]
fn depth_interpenetrate_matches_llvmpipe() {
    assert_conforms("depth_interpenetrate");
}

#[test]
fn perspective_quad_matches_llvmpipe() {
    assert_conforms("perspective_quad");
}

#[test]
fn mip_grazing_matches_llvmpipe() {
    assert_conforms("mip_grazing");
}

#[test]
fn wrap_modes_matches_llvmpipe() {
    assert_conforms("wrap_modes");
}

#[test]
fn malformed_traces_name_the_draw_and_key() {
    let cases = [
        ("{", "invalid JSON"),
        (r#"{"width": 4, "height": 4}"#, "missing key 'draws'"),
        (r#"{"width": 0, "height": 4, "draws": []}"#, "'width'"),
        (
            r#"{"width": 4, "height": 4, "draws": [{}]}"#,
            "draw 0: missing key 'positions'",
        ),
        (
            r#"{"width": 4, "height": 4, "draws": [{"positions": [[0,0,0],[1,0,0],[0,1,0]], "indices": [0, 1, 7]}]}"#,
            "draw 0: 'indices'[2]",
        ),
        (
            r#"{"width": 4, "height": 4, "draws": [{"positions": [[0,0,0],[1,0,0],[0,1,0]], "blend": "weird"}]}"#,
            "draw 0: 'blend': unknown value 'weird'",
        ),
        (
            r#"{"width": 4, "height": 4, "draws": [{"positions": [[0,0,0],[1,0,0],[0,1,0]], "texture": {"png": "missing.png"}}]}"#,
            "draw 0: 'texture'.'png': cannot load",
        ),
        (
            r#"{"width": 4, "height": 4, "draws": [{"positions": [[0,0,0],[1,0,0],[0,1,0]], "texture": {"checker": {"size": 6, "cell": 2, "colors": [[0,0,0,255],[255,255,255,255]]}, "mipmaps": true}}]}"#,
            "power-of-two",
        ),
        (
            r#"{"width": 4, "height": 4, "draws": [{"positions": [[0,0,"x"]]}]}"#,
            "draw 0: 'positions'[0][2]",
        ),
    ];
    for (text, expect) in cases {
        let e = Trace::parse(text, &data())
            .err()
            .unwrap_or_else(|| panic!("{text} parsed"));
        assert!(
            e.to_string().contains(expect),
            "{text}: '{e}' lacks '{expect}'"
        );
    }
}
