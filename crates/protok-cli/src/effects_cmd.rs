//! `protok effects`: the built-in effects, their techniques, passes and parameters with
//! their UI annotations, and the registered programs.
use protok_fx::{
    builtin_effect_names, find_effect, Capabilities, Effect, ParamValue, PassView, Registry,
    Repeat, TargetRef,
};
use std::fmt::Write;

fn value_text(v: &ParamValue) -> String {
    match v {
        ParamValue::Float(f) => format!("{f}"),
        ParamValue::Int(i) => format!("{i}"),
        ParamValue::Bool(b) => format!("{b}"),
        ParamValue::Vec2(v) => format!("{}, {}", v.x, v.y),
        ParamValue::Vec3(v) => format!("{}, {}, {}", v.x, v.y, v.z),
        ParamValue::Vec4(v) | ParamValue::Color(v) => format!("{}, {}, {}, {}", v.x, v.y, v.z, v.w),
        ParamValue::Mat4(m) => format!("{:?}", m.to_cols_array()),
        ParamValue::Texture(t) => t.clone(),
        ParamValue::Sampler(s) => format!(
            "{:?}/{:?}/{:?} wrap {:?}",
            s.min_filter, s.mag_filter, s.mip_filter, s.wrap_u
        ),
    }
}

fn target_name(e: &Effect, r: TargetRef) -> String {
    match r {
        TargetRef::Frame => "frame".into(),
        TargetRef::FrameDepth => "frame_depth".into(),
        TargetRef::Named(i) => e.targets[i].name.clone(),
    }
}

/// One effect, described.
pub fn describe(e: &Effect, out: &mut String) {
    let caps = Capabilities::protok();
    let _ = writeln!(out, "{} — {}", e.name, e.description);
    let _ = writeln!(out, "  file: {}", e.file.display());
    for t in &e.techniques {
        let missing: Vec<&str> = t
            .requires
            .iter()
            .filter(|c| !caps.has(**c))
            .map(|c| c.name())
            .collect();
        let status = if missing.is_empty() {
            String::new()
        } else {
            format!(" [unsupported here: needs {}]", missing.join(", "))
        };
        let _ = writeln!(out, "  technique {}{status}: {}", t.name, t.description);
        for p in &t.passes {
            let writes: Vec<String> = p
                .color
                .iter()
                .chain(p.depth.iter())
                .map(|r| target_name(e, *r))
                .collect();
            let reads: Vec<String> = p.inputs.iter().map(|r| target_name(e, *r)).collect();
            let _ = writeln!(
                out,
                "    pass {}: {}/{}{} draw {:?}{}{}{} writes [{}]{}",
                p.name,
                p.vertex,
                p.geometry
                    .as_ref()
                    .map(|g| format!("{g}/"))
                    .unwrap_or_default(),
                p.fragment.as_deref().unwrap_or("depth-only"),
                p.draw,
                match p.repeat {
                    Repeat::Once => "",
                    Repeat::PerLight => " per light",
                    Repeat::PerShadowView => " per shadow view",
                },
                if p.view == PassView::Mirror {
                    " mirrored"
                } else {
                    ""
                },
                if p.skip_mirrors && p.view != PassView::Mirror {
                    " without mirrors"
                } else {
                    ""
                },
                writes.join(", "),
                if reads.is_empty() {
                    String::new()
                } else {
                    format!(" reads [{}]", reads.join(", "))
                }
            );
        }
    }
    if !e.targets.is_empty() {
        let names: Vec<String> = e
            .targets
            .iter()
            .map(|t| format!("{} {:?}", t.name, t.format))
            .collect();
        let _ = writeln!(out, "  targets: {}", names.join(", "));
    }
    for p in &e.params {
        let mut ann = Vec::new();
        if let Some(n) = &p.ui.name {
            ann.push(format!("\"{n}\""));
        }
        if let Some(w) = &p.ui.widget {
            ann.push(format!("widget {w}"));
        }
        if let (Some(a), Some(b)) = (p.ui.min, p.ui.max) {
            ann.push(format!("range {a}..{b}"));
        }
        if let Some(s) = p.ui.step {
            ann.push(format!("step {s}"));
        }
        if let Some(g) = &p.ui.group {
            ann.push(format!("group {g}"));
        }
        if !p.ui.choices.is_empty() {
            ann.push(format!("choices {}", p.ui.choices.join("/")));
        }
        let _ = writeln!(
            out,
            "  param {:<16} {:<8} = {:<24} {}",
            p.name,
            p.ty.name(),
            value_text(&p.default),
            ann.join(", ")
        );
    }
}

/// The listing `protok effects [NAME]` prints.
pub fn listing(only: Option<&str>) -> Result<String, String> {
    let registry = Registry::with_builtin();
    let mut out = String::new();
    let names = match only {
        Some(n) => vec![n.to_string()],
        None => builtin_effect_names(),
    };
    for n in names {
        let e = find_effect(&n, &registry).map_err(|e| e.to_string())?;
        describe(&e, &mut out);
        out.push('\n');
    }
    if only.is_none() {
        let _ = writeln!(out, "vertex programs:");
        for n in registry.vertex_names() {
            let info = &registry
                .vertex_program(&n)
                .map(|p| p.info.clone())
                .unwrap_or_default();
            let _ = writeln!(out, "  {n:<18} {}", info.description);
        }
        let _ = writeln!(out, "geometry programs:");
        for n in registry.geometry_names() {
            if let Some(g) = registry.geometry_program(&n) {
                let _ = writeln!(
                    out,
                    "  {n:<18} {} ({:?}, at most {} vertices{})",
                    g.info.description,
                    g.layout.output,
                    g.layout.max_vertices,
                    if g.layout.adjacency {
                        ", adjacency"
                    } else {
                        ""
                    }
                );
            }
        }
        let _ = writeln!(out, "fragment programs:");
        for n in registry.fragment_names() {
            let info = &registry
                .fragment_program(&n)
                .map(|p| p.info.clone())
                .unwrap_or_default();
            let _ = writeln!(out, "  {n:<18} {}", info.description);
        }
    }
    Ok(out)
}
