//! The loaders' caps ([`protok::Limits`]): each one refuses a file past it with an error that
//! names the file, the object and the cap, exactly at the cap the file loads, and references
//! to devices or unreadable URIs are errors, never reads without end or panics.
use base64::Engine;
use protok::Limits;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p =
            std::env::temp_dir().join(format!("protok-scene-limits-{}-{name}", std::process::id()));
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

fn b64(data: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(data)
}

/// A 64x4 RGBA PNG.
fn png_64x4() -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(64, 4, image::Rgba([200, 100, 50, 255]));
    let mut out = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageRgba8(img)
        .write_to(&mut out, image::ImageFormat::Png)
        .unwrap();
    out.into_inner()
}

/// One textured triangle (3 vertices, no index buffer) whose buffer is `buffer_uri` (a data
/// URI of the real data when `None`) and whose base colour texture is a 64x4 PNG.
fn triangle_gltf(buffer_uri: Option<&str>) -> Value {
    let mut bytes = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for uv in [[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]] {
        for c in uv {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    let uri = buffer_uri
        .map(str::to_string)
        .unwrap_or_else(|| format!("data:application/octet-stream;base64,{}", b64(&bytes)));
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", b64(&png_64x4()))}],
        "buffers": [{"byteLength": bytes.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
        ]
    })
}

fn write(dir: &TempDir, name: &str, doc: &Value) -> PathBuf {
    let p = dir.path(name);
    std::fs::write(&p, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    p
}

/// The load error of an input the gltf fuzz target found (kept in fuzz/regressions/gltf),
/// loaded as a .gltf file under the default caps.
fn fuzz_input_error(dir: &TempDir, name: &str) -> String {
    let input = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions/gltf")
        .join(name);
    let q = dir.path("crash.gltf");
    std::fs::copy(&input, &q).unwrap();
    gltf_error(&q, &Limits::DEFAULT)
}

fn gltf_error(path: &Path, limits: &Limits) -> String {
    match protok_scene::gltf::load_with_limits(path, limits) {
        Ok(_) => panic!("{} loaded under {limits:?}", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn gltf_caps_refuse_with_the_cap_named_and_allow_exactly_the_cap() {
    let dir = TempDir::new("gltf");
    let p = write(&dir, "tri.gltf", &triangle_gltf(None));
    let scene = protok_scene::gltf::load(&p).unwrap();
    assert_eq!(scene.instances.len(), 1);
    let file_len = std::fs::metadata(&p).unwrap().len();
    let cases: [(Limits, &[&str]); 5] = [
        (
            Limits {
                max_texture_dimension: 63,
                ..Limits::DEFAULT
            },
            &["image 0", "64x4", "max_texture_dimension = 63"],
        ),
        (
            Limits {
                max_texture_texels: 255,
                ..Limits::DEFAULT
            },
            &["image 0", "max_texture_texels = 255"],
        ),
        (
            Limits {
                max_vertices: 2,
                ..Limits::DEFAULT
            },
            &["mesh 0", "primitive 0", "max_vertices = 2"],
        ),
        (
            Limits {
                max_indices: 2,
                ..Limits::DEFAULT
            },
            &["mesh 0", "max_indices = 2"],
        ),
        (
            Limits {
                max_allocation: file_len - 1,
                ..Limits::DEFAULT
            },
            &["file size (bytes): ", "max_allocation"],
        ),
    ];
    for (limits, words) in cases {
        let e = gltf_error(&p, &limits);
        assert!(e.contains("tri.gltf"), "{e}");
        for w in words {
            assert!(e.contains(w), "expected '{w}' in: {e}");
        }
    }
    // The image's decoded size (16 bytes a texel charged) is what passes the cap here.
    let e = gltf_error(
        &p,
        &Limits {
            max_allocation: file_len + 60 + 64 * 4 * 16 - 1,
            ..Limits::DEFAULT
        },
    );
    assert!(e.contains("image 0") && e.contains("max_allocation"), "{e}");
    // Exactly at every cap it loads.
    let exact = Limits {
        max_texture_dimension: 64,
        max_texture_texels: 256,
        max_vertices: 3,
        max_indices: 3,
        ..Limits::DEFAULT
    };
    assert!(protok_scene::gltf::load_with_limits(&p, &exact).is_ok());
}

#[test]
fn gltf_references_to_devices_and_unreadable_uris_are_errors() {
    let dir = TempDir::new("uris");
    let cases = [
        ("file:///dev/zero", "not a regular file"),
        ("zero.bin", "cannot read"),
        ("%FF%FE.bin", "invalid percent-encoding"),
        ("%4", "invalid percent-encoding"),
        ("http://example.com/b.bin", "unsupported scheme"),
    ];
    for (i, (uri, want)) in cases.iter().enumerate() {
        let p = write(&dir, &format!("u{i}.gltf"), &triangle_gltf(Some(uri)));
        let e = gltf_error(&p, &Limits::DEFAULT);
        assert!(e.contains("buffer 0") && e.contains(want), "{uri}: {e}");
    }
    // A folder named as a buffer is not read either.
    std::fs::create_dir_all(dir.path("sub.bin")).unwrap();
    let p = write(&dir, "dir.gltf", &triangle_gltf(Some("sub.bin")));
    let e = gltf_error(&p, &Limits::DEFAULT);
    assert!(e.contains("not a regular file"), "{e}");
}

#[test]
fn obj_caps_and_mtl_references() {
    let dir = TempDir::new("obj");
    let obj = "o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let p = dir.path("quad.obj");
    std::fs::write(&p, obj).unwrap();
    assert!(protok_scene::obj::load(&p).is_ok());
    let err = |limits: &Limits| match protok_scene::obj::load_with_limits(&p, limits) {
        Ok(_) => panic!("loaded under {limits:?}"),
        Err(e) => e.to_string(),
    };
    let e = err(&Limits {
        max_vertices: 3,
        ..Limits::DEFAULT
    });
    assert!(
        e.contains("quad.obj") && e.contains("object 'quad'") && e.contains("max_vertices = 3"),
        "{e}"
    );
    let e = err(&Limits {
        max_indices: 5,
        ..Limits::DEFAULT
    });
    assert!(e.contains("max_indices = 5") && e.contains(": 6 "), "{e}");
    let e = err(&Limits {
        max_allocation: obj.len() as u64 - 1,
        ..Limits::DEFAULT
    });
    assert!(e.contains("max_allocation"), "{e}");
    let exact = Limits {
        max_vertices: 4,
        max_indices: 6,
        ..Limits::DEFAULT
    };
    assert!(protok_scene::obj::load_with_limits(&p, &exact).is_ok());

    // An MTL library that is a device is refused, not read to its end.
    let q = dir.path("dev.obj");
    std::fs::write(&q, format!("mtllib /dev/zero\n{obj}")).unwrap();
    let e = protok_scene::obj::load(&q).unwrap_err().to_string();
    assert!(e.contains("MTL") && e.contains("not a regular file"), "{e}");
    // A texture past the texture caps is refused from its header.
    std::fs::write(dir.path("wide.png"), png_64x4()).unwrap();
    std::fs::write(dir.path("m.mtl"), "newmtl m\nKd 1 1 1\nmap_Kd wide.png\n").unwrap();
    let r = dir.path("tex.obj");
    std::fs::write(&r, format!("mtllib m.mtl\nusemtl m\n{obj}")).unwrap();
    assert!(protok_scene::obj::load(&r).is_ok());
    let e = protok_scene::obj::load_with_limits(
        &r,
        &Limits {
            max_texture_dimension: 32,
            ..Limits::DEFAULT
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("material 'm'") && e.contains("max_texture_dimension = 32"),
        "{e}"
    );
}

/// Found by the `gltf` fuzz target: a primitive whose POSITION names an accessor that does
/// not exist made the `gltf` crate's validation index out of bounds (a panic); now an error.
#[test]
fn a_dangling_accessor_index_is_an_error_not_a_panic() {
    let dir = TempDir::new("dangling");
    let doc = json!({
        "asset": {"version": "2.0"},
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]
    });
    let p = write(&dir, "dangling.gltf", &doc);
    let e = gltf_error(&p, &Limits::DEFAULT);
    // Checked before the crate's validation (which would panic), so the message names the
    // index rather than reporting caught malformed data.
    assert!(
        e.contains("dangling.gltf")
            && e.contains("mesh 0 primitive 0: POSITION names accessor 0, the file has 0"),
        "{e}"
    );
    // The fuzzer's own input.
    let e = fuzz_input_error(&dir, "crash-ff36841cc9128cb6c06abeec58245994da81ec6d");
    assert!(
        e.contains("invalid glTF") && !e.contains("malformed document"),
        "{e}"
    );
}

#[test]
fn an_image_without_a_source_is_an_error_not_a_panic() {
    // The gltf crate's `Image::source` unwraps the uri, or the mimeType of an image in a
    // buffer view; its validation checks neither (found by the gltf fuzz target).
    let dir = TempDir::new("imagesource");
    for (image, expected) in [
        (json!({}), "image 0 has neither a uri nor a bufferView"),
        (
            json!({"bufferView": 0}),
            "image 0 lies in a buffer view but has no mimeType",
        ),
    ] {
        let doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 4, "uri": "data:application/octet-stream;base64,AAAAAA=="}],
            "bufferViews": [{"buffer": 0, "byteLength": 4}],
            "images": [image],
            "textures": [{"source": 0}],
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        });
        let p = write(&dir, "image.gltf", &doc);
        let e = gltf_error(&p, &Limits::DEFAULT);
        assert!(e.contains("image.gltf") && e.contains(expected), "{e}");
    }
    let e = fuzz_input_error(&dir, "crash-b4dd7785fb0eb23dc51f12da3050fa717a6db1dc");
    assert!(
        e.contains("image 0 has neither a uri nor a bufferView"),
        "{e}"
    );
}

#[test]
fn accessors_of_a_type_the_specification_forbids_are_errors_not_panics() {
    // The gltf crate's readers hit `unreachable!` on, for example, float indices or integer
    // positions; its validation checks neither (found by the gltf fuzz target).
    let dir = TempDir::new("formats");
    let cases: [(&str, Value, &str); 3] = [
        (
            "indices",
            json!({"bufferView": 1, "componentType": 5126, "count": 3, "type": "SCALAR"}),
            "indices: accessor 2 holds F32 Scalar",
        ),
        (
            "TEXCOORD_0",
            json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}),
            "TexCoords(0): accessor 2 holds F32 Vec3",
        ),
        (
            "COLOR_0",
            json!({"bufferView": 0, "componentType": 5125, "count": 2, "type": "VEC4"}),
            "Colors(0): accessor 2 holds U32 Vec4",
        ),
    ];
    for (slot, accessor, expected) in cases {
        let mut doc = triangle_gltf(None);
        doc["accessors"].as_array_mut().unwrap().push(accessor);
        let prim = &mut doc["meshes"][0]["primitives"][0];
        if slot == "indices" {
            prim["indices"] = json!(2);
        } else {
            prim["attributes"][slot] = json!(2);
        }
        let p = write(&dir, "format.gltf", &doc);
        let e = gltf_error(&p, &Limits::DEFAULT);
        assert!(e.contains(expected) && e.contains("does not allow"), "{e}");
    }
    let e = fuzz_input_error(&dir, "crash-b134f75d09830b97c0320fdfdf8719573cb5e03a");
    assert!(e.contains("does not allow"), "{e}");
}

#[test]
fn a_node_graph_that_multiplies_is_capped_by_instances_and_vertex_work() {
    // Node i has children [i+1, i+1]: 2^41 - 1 node instances from 41 nodes, each with the
    // 3-vertex triangle.
    let dir = TempDir::new("dag");
    let mut doc = triangle_gltf(None);
    let nodes: Vec<Value> = (0..41)
        .map(|i| {
            if i < 40 {
                json!({"mesh": 0, "children": [i + 1, i + 1]})
            } else {
                json!({"mesh": 0})
            }
        })
        .collect();
    doc["nodes"] = Value::Array(nodes);
    let p = write(&dir, "dag.gltf", &doc);
    let e = gltf_error(&p, &Limits::DEFAULT);
    assert!(
        e.contains("dag.gltf")
            && e.contains(
                "scene node instances: 1048577 exceeds the limit max_instances = 1048576"
            ),
        "{e}"
    );
    // The vertex work of the instances: 10 levels are 1023 instances of 3 vertices.
    doc["nodes"] = Value::Array(
        (0..10)
            .map(|i| {
                if i < 9 {
                    json!({"mesh": 0, "children": [i + 1, i + 1]})
                } else {
                    json!({"mesh": 0})
                }
            })
            .collect(),
    );
    let p = write(&dir, "dag10.gltf", &doc);
    let work = |n| Limits {
        max_vertex_invocations: n,
        ..Limits::DEFAULT
    };
    let e = gltf_error(&p, &work(3068));
    assert!(
        e.contains("vertices of the scene's mesh instances: 3069 exceeds the limit max_vertex_invocations = 3068"),
        "{e}"
    );
    let scene = protok_scene::gltf::load_with_limits(&p, &work(3069)).unwrap();
    assert_eq!(scene.instances.len(), 1023);
    let visits = Limits {
        max_instances: 1022,
        ..Limits::DEFAULT
    };
    assert!(gltf_error(&p, &visits).contains("max_instances = 1022"));
    let at_cap = Limits {
        max_instances: 1023,
        ..Limits::DEFAULT
    };
    assert!(protok_scene::gltf::load_with_limits(&p, &at_cap).is_ok());
}
