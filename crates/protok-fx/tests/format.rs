//! The effect format: every built-in effect parses, and every error path names the file,
//! the line and column, and what was expected.
use protok_fx::*;
use std::path::{Path, PathBuf};

struct MapIncludes(Vec<(&'static str, &'static str)>);

impl IncludeSource for MapIncludes {
    fn load(&self, _from: &Path, name: &str) -> Result<(PathBuf, String)> {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, t)| (PathBuf::from(n), t.to_string()))
            .ok_or_else(|| Error::Io {
                file: PathBuf::from(name),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "not found"),
            })
    }
}

fn parse_with(text: &str, inc: &[(&'static str, &'static str)]) -> Result<Effect> {
    parse_effect(
        text,
        Path::new("test.fx.toml"),
        &Registry::with_builtin(),
        &MapIncludes(inc.to_vec()),
    )
}

fn parse(text: &str) -> Result<Effect> {
    parse_with(text, &[])
}

/// The error's text, which must start with `test.fx.toml:LINE:COL:`.
fn err_at(text: &str, line: usize, col: usize) -> String {
    let e = parse(text).expect_err("must be an error");
    let s = e.to_string();
    assert!(
        s.starts_with(&format!("test.fx.toml:{line}:{col}: ")),
        "wrong place: {s}"
    );
    s
}

const HEAD: &str = "[effect]\nname = \"t\"\n";

#[test]
fn every_builtin_effect_parses_and_has_a_supported_technique() {
    let names = builtin_effect_names();
    assert!(names.len() >= 5);
    for n in names {
        let e = builtin_effect(&n).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert_eq!(e.name, n);
        assert!(e.technique(None, &Capabilities::protok()).is_ok(), "{n}");
        for t in &e.techniques {
            assert!(!t.passes.is_empty());
        }
    }
}

#[test]
fn shipped_files_match_the_compiled_in_copies() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("effects");
    for (name, file, text) in BUILTIN_EFFECTS {
        let on_disk = std::fs::read_to_string(dir.join(file)).unwrap();
        assert_eq!(&on_disk, text, "{name}");
        // And the file loads from disk with its includes.
        let e = load_effect(dir.join(file), &Registry::with_builtin()).unwrap();
        assert_eq!(&e.name, name);
    }
}

#[test]
fn a_minimal_effect_gets_the_documented_defaults() {
    let e = parse(&format!("{HEAD}[[technique]]\nname = \"main\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"gooch\"\n"));
    // gooch needs its parameters: the error names them.
    let s = e.unwrap_err().to_string();
    assert!(
        s.contains("fragment program `gooch` needs parameter `warm` (color)"),
        "{s}"
    );
    let e = parse(&format!("{HEAD}[[technique]]\nname = \"main\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n")).unwrap();
    let p = &e.techniques[0].passes[0];
    assert_eq!(p.vertex, "standard");
    assert_eq!(p.draw, DrawSource::Scene);
    assert_eq!(p.color, vec![TargetRef::Frame]);
    assert_eq!(p.depth, Some(TargetRef::FrameDepth));
    assert_eq!(
        p.state.depth_stencil.depth_compare,
        protok::CompareFunction::Less
    );
    assert!(p.state.depth_stencil.depth_write);
    assert!(p.cull_from_material && p.blend_from_material);
}

#[test]
fn syntax_errors_name_line_and_column() {
    let s = err_at("[effect]\nname = \"t\"\nx = = 1\n", 3, 5);
    assert!(
        s.contains("string values must be quoted") || s.contains("expected"),
        "{s}"
    );
}

#[test]
fn unknown_keys_are_errors() {
    let s = err_at(&format!("{HEAD}[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragmnet = \"gooch\"\n"), 7, 1);
    assert!(s.contains("unknown field `fragmnet`"), "{s}");
}

#[test]
fn missing_header_and_techniques() {
    let s = parse("[[parameter]]\nname = \"a\"\ntype = \"float\"\n")
        .unwrap_err()
        .to_string();
    assert!(s.contains("missing [effect] table"), "{s}");
    let s = parse(HEAD).unwrap_err().to_string();
    assert!(s.contains("at least one [[technique]]"), "{s}");
    let s = err_at(&format!("{HEAD}[[technique]]\nname = \"m\"\n"), 3, 1);
    assert!(s.contains("technique `m` has no [[technique.pass]]"), "{s}");
}

#[test]
fn unknown_programs_list_the_registered_ones() {
    let s = err_at(&format!("{HEAD}[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"gooh\"\n"), 7, 12);
    assert!(s.contains("unknown fragment program `gooh`"), "{s}");
    assert!(
        s.contains("gooch") && s.contains("phong") && s.contains("uber"),
        "{s}"
    );
    let s = err_at(&format!("{HEAD}[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nvertex = \"nope\"\n"), 7, 10);
    assert!(
        s.contains("unknown vertex program `nope`") && s.contains("gouraud, light_view, standard"),
        "{s}"
    );
}

#[test]
fn parameter_declarations_are_checked() {
    let s = err_at(
        &format!("{HEAD}[[parameter]]\nname = \"a\"\ntype = \"flaot\"\n"),
        5,
        8,
    );
    assert!(
        s.contains("unknown parameter type `flaot`") && s.contains("float, int, bool"),
        "{s}"
    );
    let s = err_at(
        &format!("{HEAD}[[parameter]]\nname = \"a\"\ntype = \"vec3\"\ndefault = [1, 2]\n"),
        6,
        11,
    );
    assert!(
        s.contains("default of `a` (vec3): expected an array of 3 numbers"),
        "{s}"
    );
    let s = err_at(
        &format!("{HEAD}[[parameter]]\nname = \"a\"\ntype = \"int\"\ndefault = 1.5\n"),
        6,
        11,
    );
    assert!(s.contains("expected an integer"), "{s}");
    let s = err_at(&format!("{HEAD}[[parameter]]\nname = \"a\"\ntype = \"int\"\n[[parameter]]\nname = \"a\"\ntype = \"int\"\n"), 7, 8);
    assert!(s.contains("parameter `a` is declared twice"), "{s}");
    let s = err_at(
        &format!(
            "{HEAD}[[parameter]]\nname = \"a\"\ntype = \"int\"\nui = {{ widget = \"knob\" }}\n"
        ),
        6,
        17,
    );
    assert!(
        s.contains("unknown widget `knob`") && s.contains("slider"),
        "{s}"
    );
}

#[test]
fn a_program_reading_a_parameter_of_another_type_is_an_error() {
    let text = format!(
        "{HEAD}[[parameter]]\nname = \"edge_color\"\ntype = \"float\"\n[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"edges\"\n"
    );
    let s = err_at(&text, 8, 1);
    assert!(
        s.contains("reads parameter `edge_color` as a color, but it is declared a float"),
        "{s}"
    );
}

#[test]
fn targets_are_checked() {
    let pass = "[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n";
    let s = err_at(&format!("{HEAD}{pass}color = [\"albedo\"]\n"), 8, 10);
    assert!(
        s.contains("unknown target `albedo`; the colour targets are: frame"),
        "{s}"
    );
    let s = err_at(
        &format!("{HEAD}[[target]]\nname = \"t\"\nformat = \"rgb9\"\n"),
        5,
        10,
    );
    assert!(
        s.contains("unknown target format `rgb9`") && s.contains("rgba16f"),
        "{s}"
    );
    let s = err_at(
        &format!("{HEAD}[[target]]\nname = \"frame\"\nformat = \"rgba8\"\n"),
        4,
        8,
    );
    assert!(s.contains("reserved name"), "{s}");
    let s = err_at(
        &format!("{HEAD}[[target]]\nname = \"t\"\nformat = \"rgba8\"\nsize = [0, 4]\n"),
        6,
        8,
    );
    assert!(s.contains("1..=16384"), "{s}");
    let s = err_at(&format!("{HEAD}[[target]]\nname = \"t\"\nformat = \"rgba8\"\n{pass}color = [\"t\"]\ninputs = [\"t\"]\n"), 12, 11);
    assert!(s.contains("reads target `t` that it also writes"), "{s}");
    let s = err_at(
        &format!("{HEAD}[[target]]\nname = \"t\"\nformat = \"d32\"\n{pass}color = [\"t\"]\n"),
        11,
        10,
    );
    assert!(
        s.contains("target `t` is a depth target, bound as colour"),
        "{s}"
    );
    // MRT: the program's outputs must match the targets bound.
    let s = err_at(&format!("{HEAD}[[target]]\nname = \"t\"\nformat = \"rgba8\"\n{pass}color = [\"frame\", \"t\"]\n"), 8, 1);
    assert!(
        s.contains("writes 1 colour targets; pass `p` binds 2"),
        "{s}"
    );
}

#[test]
fn state_values_are_checked() {
    let pass = "[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n";
    for (line, col, msg) in [
        (
            "depth_test = \"lesser\"",
            14,
            "unknown depth test `lesser`; expected one of: never, less",
        ),
        ("cull = \"sideways\"", 8, "unknown cull mode `sideways`"),
        ("fill = \"dots\"", 8, "unknown fill mode `dots`"),
        ("blend = \"screen\"", 9, "unknown blend mode `screen`"),
        (
            "blend = { src = \"one\", dst = \"two\" }",
            9,
            "unknown blend dst `two`",
        ),
        ("write_mask = \"rgbx\"", 14, "expected letters of rgba"),
        (
            "draw = \"everything\"",
            8,
            "unknown draw source `everything`",
        ),
        ("for_each = \"object\"", 12, "unknown for_each `object`"),
        (
            "stencil = { compare = \"always\", pass = \"explode\" }",
            40,
            "unknown stencil op `explode`",
        ),
    ] {
        let s = err_at(&format!("{HEAD}{pass}{line}\n"), 8, col);
        assert!(s.contains(msg), "{line}: {s}");
    }
    let s = err_at(
        &format!("{HEAD}[[technique]]\nname = \"m\"\nrequires = [\"raytracing\"]\n"),
        5,
        13,
    );
    assert!(
        s.contains("unknown capability `raytracing`") && s.contains("geometry"),
        "{s}"
    );
}

#[test]
fn blend_tables_and_state_reach_the_pipeline() {
    let e = parse(&format!(
        "{HEAD}[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n\
         blend = {{ src = \"src_alpha\", dst = \"one\", op = \"add\" }}\ncull = \"front\"\nfill = \"line\"\nline_width = 2.5\n\
         depth_test = \"greater_equal\"\ndepth_write = false\nwrite_mask = \"rg\"\ndepth_bias = {{ constant = 2.0, slope = 1.5 }}\n"
    ))
    .unwrap();
    let p = &e.techniques[0].passes[0];
    let b = p.state.targets[0].blend.unwrap();
    assert_eq!(b.color.src, protok::BlendFactor::SrcAlpha);
    assert_eq!(b.color.dst, protok::BlendFactor::One);
    assert_eq!(b.alpha, b.color);
    assert!(!p.blend_from_material && !p.cull_from_material);
    assert_eq!(p.state.raster.cull, protok::CullMode::Front);
    assert_eq!(p.state.raster.polygon_mode, protok::PolygonMode::Line);
    assert_eq!(p.state.raster.line_width, 2.5);
    assert_eq!(
        p.state.depth_stencil.depth_compare,
        protok::CompareFunction::GreaterEqual
    );
    assert!(!p.state.depth_stencil.depth_write);
    assert_eq!(p.state.targets[0].write_mask, protok::ColorMask(3));
    assert_eq!(p.state.raster.depth_bias.constant, 2.0);
    assert_eq!(p.state.raster.depth_bias.slope, 1.5);
}

#[test]
fn includes_add_parameters_and_their_errors_name_the_included_file() {
    let block = "[[parameter]]\nname = \"edge_color\"\ntype = \"color\"\ndefault = \"#ff0000\"\n";
    let text = format!("include = [\"block.fxh\"]\n{HEAD}[[technique]]\nname = \"m\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"edges\"\n");
    let e = parse_with(&text, &[("block.fxh", block)]).unwrap();
    assert_eq!(e.params.len(), 1);
    assert_eq!(
        e.params[0].default,
        ParamValue::Color(glam::Vec4::new(1.0, 0.0, 0.0, 1.0))
    );

    let bad = "[[parameter]]\nname = \"edge_color\"\ntype = \"colour\"\n";
    let s = parse_with(&text, &[("block.fxh", bad)])
        .unwrap_err()
        .to_string();
    assert!(
        s.starts_with("block.fxh:3:8: unknown parameter type `colour`"),
        "{s}"
    );

    let s = parse_with(&text, &[]).unwrap_err().to_string();
    assert!(
        s.starts_with("test.fx.toml:1:12: cannot include `block.fxh`"),
        "{s}"
    );

    let cyc = "include = [\"block.fxh\"]\n";
    let s = parse_with(&text, &[("block.fxh", cyc)])
        .unwrap_err()
        .to_string();
    assert!(s.contains("include cycle"), "{s}");
}

#[test]
fn parameters_are_typed() {
    let fx = builtin_effect("phong").unwrap();
    let mut p = fx.params();
    p.set_str("shininess", "64").unwrap();
    assert_eq!(p.float("shininess"), 64.0);
    p.set_str("light_color", "#808080").unwrap();
    assert!(
        (p.vec3("light_color").x - 0.2158605).abs() < 1e-5,
        "sRGB-decoded"
    );
    p.set_str("light_position", "1,2,3").unwrap();
    assert_eq!(p.vec3("light_position"), glam::Vec3::new(1.0, 2.0, 3.0));
    p.set_str("use_material", "off").unwrap();
    assert!(!p.bool("use_material"));
    p.set("light_type", ParamValue::Int(2)).unwrap();
    assert_eq!(p.int("light_type"), 2);

    let e = p
        .set("shininess", ParamValue::Int(3))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "parameter `shininess` is a float, not a int");
    let e = p.set_str("light_type", "1.5").unwrap_err().to_string();
    assert_eq!(
        e,
        "parameter `light_type` (int): cannot read `1.5`: expected an integer"
    );
    let e = p.set_str("light_position", "1,2").unwrap_err().to_string();
    assert!(
        e.contains("expected 3 comma-separated numbers, got 2"),
        "{e}"
    );
    let e = p.set_str("shininess", "nan").unwrap_err().to_string();
    assert!(e.contains("finite"), "{e}");
    let e = p.set_str("shinyness", "3").unwrap_err().to_string();
    assert!(
        e.starts_with(
            "effect `phong` has no parameter `shinyness`; its parameters are: ambient_color,"
        ),
        "{e}"
    );
    let e = p.apply_assignments(&["shininess"]).unwrap_err().to_string();
    assert_eq!(e, "`shininess` is not of the form name=value");
    // A failed set leaves the value as it was.
    assert_eq!(p.float("shininess"), 64.0);
}

#[test]
fn technique_fallback_follows_capabilities() {
    let text = format!(
        "{HEAD}[[technique]]\nname = \"fancy\"\nrequires = [\"geometry\"]\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n\
         [[technique]]\nname = \"fallback\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n"
    );
    let e = parse(&text).unwrap();
    // A pipeline without a geometry stage (protok has one).
    let here = Capabilities(vec![Capability::MultipleRenderTargets]);
    assert!(Capabilities::protok().has(Capability::Geometry));
    assert_eq!(e.technique(None, &here).unwrap().name, "fallback");
    let s = e.technique(Some("fancy"), &here).unwrap_err().to_string();
    assert_eq!(
        s,
        "effect `t`: technique `fancy` needs geometry, which this pipeline does not have"
    );
    let with_gs = Capabilities(vec![Capability::Geometry]);
    assert_eq!(e.technique(None, &with_gs).unwrap().name, "fancy");
    let s = e.technique(Some("nope"), &here).unwrap_err().to_string();
    assert_eq!(
        s,
        "effect `t` has no technique `nope`; its techniques are: fancy, fallback"
    );
    let none = Capabilities(vec![]);
    let only_fancy = parse(&format!("{HEAD}[[technique]]\nname = \"fancy\"\nrequires = [\"geometry\"]\n[[technique.pass]]\nname = \"p\"\nfragment = \"vertex_color\"\n")).unwrap();
    assert!(only_fancy.technique(None, &none).is_err());
}

#[test]
fn unknown_effects_list_the_builtin_ones() {
    let s = builtin_effect("goch").unwrap_err().to_string();
    assert!(
        s.starts_with("unknown effect `goch`; the built-in effects are: standard, phong"),
        "{s}"
    );
    let s = load_effect("/no/such/file.fx.toml", &Registry::with_builtin())
        .unwrap_err()
        .to_string();
    assert!(s.starts_with("cannot read /no/such/file.fx.toml"), "{s}");
}

#[test]
fn pass_views_draw_sources_and_repeats_of_mirrors_billboards_and_shadow_atlases() {
    let fx = builtin_effect("mirror").unwrap();
    let t = fx
        .technique(Some("stencil"), &Capabilities::protok())
        .unwrap();
    let names: Vec<&str> = t.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["mark", "reflection", "mirror_depth", "scene", "mirror"]
    );
    assert_eq!(t.passes[1].view, PassView::Mirror);
    assert!(
        t.passes[1].skip_mirrors,
        "a mirrored pass leaves the mirrors out"
    );
    assert!(t.passes[3].skip_mirrors && t.passes[3].view == PassView::Camera);
    assert_eq!(t.passes[0].draw, DrawSource::Mirrors);
    let b = builtin_effect("billboards").unwrap();
    assert_eq!(b.techniques[0].passes[1].draw, DrawSource::Billboards);
    let s = builtin_effect("shadows").unwrap();
    assert_eq!(s.techniques[0].passes[0].repeat, Repeat::PerShadowView);
    let bad = "[effect]\nname = \"x\"\n[[technique]]\nname = \"t\"\n[[technique.pass]]\nname = \"p\"\nfragment = \"standard\"\nview = \"sideways\"\n";
    let e = err_at(bad, 8, 8);
    assert!(e.contains("camera") && e.contains("mirror"), "{e}");
}
