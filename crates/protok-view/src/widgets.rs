//! One panel widget per effect parameter, chosen from its type and its UI annotations
//! (`widget`, `min`, `max`, `step`, `choices`, `description`).
use crate::viewer::TEXTURE_NAMES;
use egui::Ui;
use protok_fx::{ParamDecl, ParamType, ParamValue};

fn label(d: &ParamDecl) -> String {
    d.ui.name.clone().unwrap_or_else(|| d.name.clone())
}

fn float_widget(ui: &mut Ui, d: &ParamDecl, x: &mut f32) -> bool {
    let step = d.ui.step.unwrap_or(0.0);
    let r = match (d.ui.min, d.ui.max, d.ui.widget.as_deref()) {
        (Some(lo), Some(hi), w) if w != Some("drag") && lo < hi => {
            // Snapped and clamped only when the user edits: a value set by a script or a
            // preset between the grid's steps stays as it is.
            let mut s = egui::Slider::new(x, lo..=hi)
                .text(label(d))
                .clamping(egui::SliderClamping::Edits);
            if step > 0.0 {
                // The step as written (0.01), not its f32 neighbour, so steps land on it.
                s = s.step_by(format!("{step}").parse().unwrap_or(step as f64));
            }
            ui.add(s)
        }
        (lo, hi, _) => {
            let mut v = egui::DragValue::new(x).speed(if step > 0.0 { step } else { 0.01 });
            v = v.range(lo.unwrap_or(f32::MIN)..=hi.unwrap_or(f32::MAX));
            ui.horizontal(|ui| {
                let r = ui.add(v);
                ui.label(label(d));
                r
            })
            .inner
        }
    };
    r.changed()
}

fn int_widget(ui: &mut Ui, d: &ParamDecl, i: &mut i32) -> bool {
    if !d.ui.choices.is_empty() {
        let mut v = *i;
        let shown =
            d.ui.choices
                .get(v.max(0) as usize)
                .cloned()
                .unwrap_or_else(|| v.to_string());
        egui::ComboBox::from_label(label(d))
            .selected_text(shown)
            .show_ui(ui, |ui| {
                for (k, c) in d.ui.choices.iter().enumerate() {
                    ui.selectable_value(&mut v, k as i32, c);
                }
            });
        let changed = v != *i;
        *i = v;
        return changed;
    }
    match (d.ui.min, d.ui.max) {
        (Some(lo), Some(hi)) if lo < hi => ui
            .add(
                egui::Slider::new(i, lo as i32..=hi as i32)
                    .text(label(d))
                    .clamping(egui::SliderClamping::Edits),
            )
            .changed(),
        _ => ui
            .horizontal(|ui| {
                let r = ui.add(egui::DragValue::new(i).speed(0.1));
                ui.label(label(d));
                r
            })
            .inner
            .changed(),
    }
}

fn components(ui: &mut Ui, d: &ParamDecl, v: &mut [f32]) -> bool {
    let step = d.ui.step.unwrap_or(0.01);
    ui.label(label(d));
    ui.horizontal(|ui| {
        let mut changed = false;
        for c in v.iter_mut() {
            let mut w = egui::DragValue::new(c).speed(step);
            if let (Some(lo), Some(hi)) = (d.ui.min, d.ui.max) {
                w = w.range(lo..=hi);
            }
            changed |= ui.add(w).changed();
        }
        changed
    })
    .inner
}

fn color_widget(ui: &mut Ui, d: &ParamDecl, c: &mut glam::Vec4) -> bool {
    ui.horizontal(|ui| {
        // egui's Rgba is linear, as protok's colour parameters are.
        let mut rgba = egui::Rgba::from_rgba_unmultiplied(c.x, c.y, c.z, c.w);
        let alpha = if c.w < 1.0 {
            egui::color_picker::Alpha::BlendOrAdditive
        } else {
            egui::color_picker::Alpha::Opaque
        };
        let changed = egui::color_picker::color_edit_button_rgba(ui, &mut rgba, alpha).changed();
        ui.label(label(d));
        if changed {
            let [r, g, b, a] = rgba.to_rgba_unmultiplied();
            *c = glam::Vec4::new(r, g, b, a);
        }
        changed
    })
    .inner
}

fn texture_widget(ui: &mut Ui, d: &ParamDecl, t: &mut String) -> bool {
    let mut v = t.clone();
    egui::ComboBox::from_label(label(d))
        .selected_text(&v)
        .show_ui(ui, |ui| {
            for n in TEXTURE_NAMES {
                ui.selectable_value(&mut v, n.to_string(), *n);
            }
        });
    let mut changed = v != *t;
    // An image file: typed, applied on Enter.
    let id = ui.id().with("path");
    let mut path = ui
        .data_mut(|m| m.get_temp::<String>(id))
        .unwrap_or_default();
    let r = ui.add(
        egui::TextEdit::singleline(&mut path)
            .hint_text("or an image file, Enter")
            .desired_width(180.0),
    );
    if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) && !path.trim().is_empty() {
        v = path.trim().to_string();
        changed = true;
    }
    ui.data_mut(|m| m.insert_temp(id, path));
    if changed {
        *t = v;
    }
    changed
}

fn sampler_widget(ui: &mut Ui, d: &ParamDecl, s: &mut protok::Sampler) -> bool {
    let text = ParamValue::Sampler(*s).to_text();
    let (filter, wrap) = text.split_once(':').unwrap_or((&text, "repeat"));
    let (mut f, mut w) = (filter.to_string(), wrap.to_string());
    ui.horizontal(|ui| {
        egui::ComboBox::from_id_salt("filter")
            .selected_text(&f)
            .show_ui(ui, |ui| {
                for n in ["nearest", "bilinear", "trilinear", "anisotropic"] {
                    ui.selectable_value(&mut f, n.to_string(), n);
                }
            });
        egui::ComboBox::from_id_salt("wrap")
            .selected_text(&w)
            .show_ui(ui, |ui| {
                for n in ["repeat", "mirror", "clamp", "border"] {
                    ui.selectable_value(&mut w, n.to_string(), n);
                }
            });
        ui.label(label(d));
    });
    if f != filter || w != wrap {
        if let Ok(ParamValue::Sampler(n)) =
            ParamValue::parse(ParamType::Sampler, &format!("{f}:{w}"))
        {
            *s = n;
            return true;
        }
    }
    false
}

/// Shows the widget of parameter `d` for value `v`; true when the user changed it.
pub fn param_widget(ui: &mut Ui, d: &ParamDecl, v: &mut ParamValue) -> bool {
    let r = ui.scope(|ui| widget(ui, d, v));
    if let Some(desc) = &d.ui.description {
        r.response.on_hover_text(desc);
    }
    r.inner
}

fn widget(ui: &mut Ui, d: &ParamDecl, v: &mut ParamValue) -> bool {
    match v {
        ParamValue::Float(x) => float_widget(ui, d, x),
        ParamValue::Int(i) => int_widget(ui, d, i),
        ParamValue::Bool(b) => ui.checkbox(b, label(d)).changed(),
        ParamValue::Vec2(x) => {
            let mut a = x.to_array();
            let c = components(ui, d, &mut a);
            *x = glam::Vec2::from_array(a);
            c
        }
        ParamValue::Vec3(x) => {
            let mut a = x.to_array();
            let c = components(ui, d, &mut a);
            let n = glam::Vec3::from_array(a);
            // A direction stays a unit vector.
            *x = if d.ui.widget.as_deref() == Some("direction") && c {
                n.normalize_or(*x)
            } else {
                n
            };
            c
        }
        ParamValue::Vec4(x) => {
            let mut a = x.to_array();
            let c = components(ui, d, &mut a);
            *x = glam::Vec4::from_array(a);
            c
        }
        ParamValue::Color(c) => color_widget(ui, d, c),
        ParamValue::Mat4(m) => {
            let mut a = m.to_cols_array();
            let mut changed = false;
            ui.label(label(d));
            egui::Grid::new("m").show(ui, |ui| {
                for row in 0..4 {
                    for col in 0..4 {
                        changed |= ui
                            .add(egui::DragValue::new(&mut a[col * 4 + row]).speed(0.01))
                            .changed();
                    }
                    ui.end_row();
                }
            });
            *m = glam::Mat4::from_cols_array(&a);
            changed
        }
        ParamValue::Texture(t) => texture_widget(ui, d, t),
        ParamValue::Sampler(s) => sampler_widget(ui, d, s),
    }
}
