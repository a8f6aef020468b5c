//! The benchmark workloads do the same work as llvmpipe's: their frames equal the frames
//! llvmpipe renders for the same workload (`bench.py --png`, stored in tests/data/bench for
//! the workloads whose images are small), with the exact tolerance of the trace format.
use protok::Device;
use protok_cli::bench::{run, BenchOptions};
use protok_cli::trace::Comparison;
use std::path::PathBuf;

fn compare_with_llvmpipe(name: &str) -> Comparison {
    let dev = Device::new(2).unwrap();
    let r = run(
        name,
        &dev,
        &BenchOptions {
            frames: 1,
            warmup: 0,
        },
    )
    .unwrap();
    assert_eq!(r.frame_ms.len(), 1);
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/bench/{name}.png"));
    let reference = image::open(path).unwrap().to_rgba8();
    Comparison::of(&r.image.read_rgba8(), reference.as_raw())
}

#[test]
fn fill_frame_equals_llvmpipe() {
    let c = compare_with_llvmpipe("fill");
    assert!(c.passes(false), "{c:?}");
}

#[test]
fn blend_frame_equals_llvmpipe() {
    let c = compare_with_llvmpipe("blend");
    assert!(c.passes(false), "{c:?}");
}

#[test]
fn json_lines_carry_the_schema() {
    let dev = Device::new(1).unwrap();
    let r = run(
        "fill",
        &dev,
        &BenchOptions {
            frames: 2,
            warmup: 0,
        },
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&r.json()).unwrap();
    for key in [
        "name",
        "width",
        "height",
        "triangles",
        "frames",
        "median_ms",
        "min_ms",
        "max_ms",
        "threads",
        "mpix_per_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["triangles"], 16);
    assert_eq!(v["frames"], 2);
    assert!(run("nope", &dev, &BenchOptions::default())
        .unwrap_err()
        .contains("fill, tris"));
}
