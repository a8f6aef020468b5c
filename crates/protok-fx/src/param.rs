//! Effect parameters: typed values with defaults and UI annotations, set from code, from
//! effect files or from the command line (`--set name=value`).
use crate::{Error, Result};
use glam::{Mat4, Vec2, Vec3, Vec4};
use protok::{Filter, MipFilter, Sampler, Wrap};

/// The type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    /// `f32`.
    Float,
    /// `i32`.
    Int,
    /// `bool`.
    Bool,
    /// Two floats.
    Vec2,
    /// Three floats.
    Vec3,
    /// Four floats.
    Vec4,
    /// A linear RGBA colour (written as `[r, g, b]`, `[r, g, b, a]` or `"#rrggbb"`, which is
    /// sRGB-decoded).
    Color,
    /// A 4x4 matrix, 16 floats in column-major order.
    Mat4,
    /// A texture: the name of a built-in procedural texture or an image file.
    Texture,
    /// Sampler state.
    Sampler,
}

impl ParamType {
    /// Every type with its name in effect files.
    pub const ALL: [(ParamType, &'static str); 10] = [
        (ParamType::Float, "float"),
        (ParamType::Int, "int"),
        (ParamType::Bool, "bool"),
        (ParamType::Vec2, "vec2"),
        (ParamType::Vec3, "vec3"),
        (ParamType::Vec4, "vec4"),
        (ParamType::Color, "color"),
        (ParamType::Mat4, "mat4"),
        (ParamType::Texture, "texture"),
        (ParamType::Sampler, "sampler"),
    ];

    /// The name used in effect files.
    pub fn name(self) -> &'static str {
        ParamType::ALL
            .iter()
            .find(|(t, _)| *t == self)
            .map(|(_, n)| *n)
            .unwrap_or("?")
    }

    /// The type of a name used in effect files.
    pub fn from_name(name: &str) -> Option<ParamType> {
        ParamType::ALL
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(t, _)| *t)
    }
}

/// A parameter's value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// `float`.
    Float(f32),
    /// `int`.
    Int(i32),
    /// `bool`.
    Bool(bool),
    /// `vec2`.
    Vec2(Vec2),
    /// `vec3`.
    Vec3(Vec3),
    /// `vec4`.
    Vec4(Vec4),
    /// `color` (linear RGBA).
    Color(Vec4),
    /// `mat4`.
    Mat4(Mat4),
    /// `texture`: a built-in texture name or an image path.
    Texture(String),
    /// `sampler`.
    Sampler(Sampler),
}

impl ParamValue {
    /// The value's type.
    pub fn ty(&self) -> ParamType {
        match self {
            ParamValue::Float(_) => ParamType::Float,
            ParamValue::Int(_) => ParamType::Int,
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Vec2(_) => ParamType::Vec2,
            ParamValue::Vec3(_) => ParamType::Vec3,
            ParamValue::Vec4(_) => ParamType::Vec4,
            ParamValue::Color(_) => ParamType::Color,
            ParamValue::Mat4(_) => ParamType::Mat4,
            ParamValue::Texture(_) => ParamType::Texture,
            ParamValue::Sampler(_) => ParamType::Sampler,
        }
    }

    /// The value as text that [`ParamValue::parse`] reads back to the same value (presets,
    /// `--set`): numbers in their shortest exact form, vectors and colours as
    /// comma-separated numbers, samplers as their preset name and wrap mode.
    ///
    /// ```
    /// use protok_fx::{ParamType, ParamValue};
    /// use glam::Vec4;
    /// let c = ParamValue::Color(Vec4::new(0.1, 0.25, 1.0, 1.0));
    /// assert_eq!(c.to_text(), "0.1, 0.25, 1, 1");
    /// assert_eq!(ParamValue::parse(ParamType::Color, &c.to_text()), Ok(c));
    /// ```
    pub fn to_text(&self) -> String {
        let join = |v: &[f32]| {
            v.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            ParamValue::Float(x) => format!("{x}"),
            ParamValue::Int(i) => i.to_string(),
            ParamValue::Bool(b) => b.to_string(),
            ParamValue::Vec2(v) => join(&v.to_array()),
            ParamValue::Vec3(v) => join(&v.to_array()),
            ParamValue::Vec4(v) | ParamValue::Color(v) => join(&v.to_array()),
            ParamValue::Mat4(m) => join(&m.to_cols_array()),
            ParamValue::Texture(t) => t.clone(),
            ParamValue::Sampler(s) => sampler_text(s),
        }
    }

    /// Parses `text` as a value of type `ty` (the command line's `--set name=value`):
    /// numbers, `true`/`false`, comma-separated vectors, colours as `r,g,b[,a]` or
    /// `#rrggbb`, samplers as `nearest`, `bilinear`, `trilinear` or `anisotropic`
    /// (optionally `:clamp`, `:mirror` or `:repeat`).
    ///
    /// ```
    /// use protok_fx::{ParamType, ParamValue};
    /// use glam::Vec3;
    /// assert_eq!(ParamValue::parse(ParamType::Vec3, "1, 2, 3"), Ok(ParamValue::Vec3(Vec3::new(1.0, 2.0, 3.0))));
    /// assert!(ParamValue::parse(ParamType::Int, "2.5").is_err());
    /// ```
    pub fn parse(ty: ParamType, text: &str) -> std::result::Result<ParamValue, String> {
        let t = text.trim();
        let floats = |n: usize| -> std::result::Result<Vec<f32>, String> {
            let v: Vec<f32> = t
                .split(',')
                .map(|s| s.trim().parse::<f32>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| format!("expected {n} comma-separated numbers"))?;
            if v.len() != n {
                return Err(format!(
                    "expected {n} comma-separated numbers, got {}",
                    v.len()
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err("numbers must be finite".into());
            }
            Ok(v)
        };
        Ok(match ty {
            ParamType::Float => ParamValue::Float(floats(1)?[0]),
            ParamType::Int => ParamValue::Int(t.parse().map_err(|_| "expected an integer")?),
            ParamType::Bool => ParamValue::Bool(match t {
                "true" | "1" | "on" | "yes" => true,
                "false" | "0" | "off" | "no" => false,
                _ => return Err("expected true or false".into()),
            }),
            ParamType::Vec2 => ParamValue::Vec2(Vec2::from_slice(&floats(2)?)),
            ParamType::Vec3 => ParamValue::Vec3(Vec3::from_slice(&floats(3)?)),
            ParamType::Vec4 => ParamValue::Vec4(Vec4::from_slice(&floats(4)?)),
            ParamType::Color => ParamValue::Color(parse_color(t)?),
            ParamType::Mat4 => ParamValue::Mat4(Mat4::from_cols_slice(&floats(16)?)),
            ParamType::Texture => {
                if t.is_empty() {
                    return Err("expected a texture name or an image path".into());
                }
                ParamValue::Texture(t.to_string())
            }
            ParamType::Sampler => ParamValue::Sampler(parse_sampler(t)?),
        })
    }
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A colour from `#rrggbb[aa]` (sRGB, decoded to linear) or `r,g,b[,a]` (linear).
pub(crate) fn parse_color(t: &str) -> std::result::Result<Vec4, String> {
    if let Some(hex) = t.strip_prefix('#') {
        let ok = (hex.len() == 6 || hex.len() == 8) && hex.chars().all(|c| c.is_ascii_hexdigit());
        if !ok {
            return Err("expected #rrggbb or #rrggbbaa".into());
        }
        let b = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0) as f32 / 255.0;
        let a = if hex.len() == 8 { b(6) } else { 1.0 };
        return Ok(Vec4::new(
            srgb_to_linear(b(0)),
            srgb_to_linear(b(2)),
            srgb_to_linear(b(4)),
            a,
        ));
    }
    let v: Vec<f32> = t
        .split(',')
        .map(|s| s.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| "expected r,g,b[,a] or #rrggbb")?;
    match v.as_slice() {
        [r, g, b] if [r, g, b].iter().all(|x| x.is_finite()) => Ok(Vec4::new(*r, *g, *b, 1.0)),
        [r, g, b, a] if [r, g, b, a].iter().all(|x| x.is_finite()) => Ok(Vec4::new(*r, *g, *b, *a)),
        _ => Err("expected 3 or 4 finite numbers or #rrggbb".into()),
    }
}

/// The preset name and wrap mode closest to `s` (what [`parse_sampler`] reads).
fn sampler_text(s: &Sampler) -> String {
    let filter = if s.max_anisotropy > 1.0 {
        "anisotropic"
    } else if s.min_filter == Filter::Nearest && s.mag_filter == Filter::Nearest {
        "nearest"
    } else if s.mip_filter == MipFilter::Linear {
        "trilinear"
    } else {
        "bilinear"
    };
    let wrap = match s.wrap_u {
        Wrap::Repeat => "repeat",
        Wrap::MirroredRepeat => "mirror",
        Wrap::ClampToBorder => "border",
        _ => "clamp",
    };
    format!("{filter}:{wrap}")
}

/// A sampler from a preset name with an optional `:wrap` suffix.
pub(crate) fn parse_sampler(t: &str) -> std::result::Result<Sampler, String> {
    let (filter, wrap) = t.split_once(':').unwrap_or((t, "repeat"));
    let mut s = match filter {
        "nearest" => Sampler::NEAREST,
        "bilinear" => Sampler {
            mip_filter: MipFilter::Nearest,
            ..Sampler::TRILINEAR
        },
        "trilinear" => Sampler::TRILINEAR,
        "anisotropic" => Sampler {
            max_anisotropy: 16.0,
            ..Sampler::TRILINEAR
        },
        _ => return Err("expected nearest, bilinear, trilinear or anisotropic".into()),
    };
    let w = match wrap {
        "repeat" => Wrap::Repeat,
        "mirror" => Wrap::MirroredRepeat,
        "clamp" => Wrap::ClampToEdge,
        "border" => Wrap::ClampToBorder,
        _ => return Err("expected a wrap mode: repeat, mirror, clamp or border".into()),
    };
    s.wrap_u = w;
    s.wrap_v = w;
    s.wrap_w = w;
    Ok(s)
}

/// How a tool shows a parameter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ui {
    /// Display name (default: the parameter's name).
    pub name: Option<String>,
    /// A sentence for a tooltip.
    pub description: Option<String>,
    /// Smallest value offered.
    pub min: Option<f32>,
    /// Largest value offered.
    pub max: Option<f32>,
    /// Step of a slider or drag widget.
    pub step: Option<f32>,
    /// Widget kind: `slider`, `drag`, `color`, `checkbox`, `choice`, `direction`, `file`.
    pub widget: Option<String>,
    /// The panel group.
    pub group: Option<String>,
    /// For `choice` widgets on ints: the label of each value 0, 1, ...
    pub choices: Vec<String>,
}

/// A declared parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Its name.
    pub name: String,
    /// Its type.
    pub ty: ParamType,
    /// Its default value.
    pub default: ParamValue,
    /// UI annotations.
    pub ui: Ui,
}

/// The current values of an effect's parameters (its declarations and one value each).
///
/// ```
/// use protok_fx::{builtin_effect, ParamValue};
/// let fx = builtin_effect("gooch").unwrap();
/// let mut p = fx.params();
/// p.set_str("alpha", "0.5").unwrap();
/// assert_eq!(p.float("alpha"), 0.5);
/// assert!(p.set("alpha", ParamValue::Bool(true)).is_err()); // wrong type
/// assert!(p.set_str("no_such", "1").is_err());
/// ```
#[derive(Clone, Debug)]
pub struct Params {
    effect: String,
    decls: Vec<ParamDecl>,
    values: Vec<ParamValue>,
}

impl Params {
    pub(crate) fn new(effect: &str, decls: &[ParamDecl]) -> Params {
        Params {
            effect: effect.to_string(),
            values: decls.iter().map(|d| d.default.clone()).collect(),
            decls: decls.to_vec(),
        }
    }

    /// The declarations, in file order.
    pub fn decls(&self) -> &[ParamDecl] {
        &self.decls
    }

    fn index(&self, name: &str) -> Result<usize> {
        self.decls
            .iter()
            .position(|d| d.name == name)
            .ok_or_else(|| Error::UnknownParameter {
                effect: self.effect.clone(),
                name: name.to_string(),
                valid: self.decls.iter().map(|d| d.name.clone()).collect(),
            })
    }

    /// Sets a parameter; the value's type must be the declared type.
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<()> {
        let i = self.index(name)?;
        let expected = self.decls[i].ty;
        if value.ty() != expected {
            return Err(Error::ParameterType {
                name: name.to_string(),
                expected: expected.name(),
                got: value.ty().name(),
            });
        }
        self.values[i] = value;
        Ok(())
    }

    /// Sets a parameter from text, parsed as its declared type ([`ParamValue::parse`]).
    pub fn set_str(&mut self, name: &str, text: &str) -> Result<()> {
        let i = self.index(name)?;
        let ty = self.decls[i].ty;
        let v = ParamValue::parse(ty, text).map_err(|why| Error::BadValue {
            name: name.to_string(),
            ty: ty.name(),
            value: text.to_string(),
            why,
        })?;
        self.values[i] = v;
        Ok(())
    }

    /// Applies `name=value` assignments (the command line's `--set`).
    pub fn apply_assignments<S: AsRef<str>>(&mut self, sets: &[S]) -> Result<()> {
        for s in sets {
            let s = s.as_ref();
            let (n, v) = s
                .split_once('=')
                .ok_or_else(|| Error::BadAssignment(s.to_string()))?;
            self.set_str(n.trim(), v)?;
        }
        Ok(())
    }

    /// The value of a parameter, if declared.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.decls
            .iter()
            .position(|d| d.name == name)
            .map(|i| &self.values[i])
    }

    /// Whether the effect declares `name`.
    pub fn has(&self, name: &str) -> bool {
        self.get(name).is_some()
    }

    /// A float parameter (0 when absent or of another type; programs check their
    /// parameters when an effect is loaded, see [`crate::Registry`]).
    pub fn float(&self, name: &str) -> f32 {
        match self.get(name) {
            Some(ParamValue::Float(v)) => *v,
            Some(ParamValue::Int(v)) => *v as f32,
            _ => 0.0,
        }
    }
    /// An int parameter (0 when absent).
    pub fn int(&self, name: &str) -> i32 {
        match self.get(name) {
            Some(ParamValue::Int(v)) => *v,
            _ => 0,
        }
    }
    /// A bool parameter (false when absent).
    pub fn bool(&self, name: &str) -> bool {
        matches!(self.get(name), Some(ParamValue::Bool(true)))
    }
    /// A vec3 or colour parameter's xyz (zero when absent).
    pub fn vec3(&self, name: &str) -> Vec3 {
        match self.get(name) {
            Some(ParamValue::Vec3(v)) => *v,
            Some(ParamValue::Color(v) | ParamValue::Vec4(v)) => v.truncate(),
            _ => Vec3::ZERO,
        }
    }
    /// A vec4 or colour parameter (zero when absent).
    pub fn vec4(&self, name: &str) -> Vec4 {
        match self.get(name) {
            Some(ParamValue::Vec4(v) | ParamValue::Color(v)) => *v,
            Some(ParamValue::Vec3(v)) => v.extend(1.0),
            _ => Vec4::ZERO,
        }
    }
    /// A sampler parameter (trilinear, repeat when absent).
    pub fn sampler(&self, name: &str) -> Sampler {
        match self.get(name) {
            Some(ParamValue::Sampler(s)) => *s,
            _ => Sampler::TRILINEAR,
        }
    }
    /// A texture parameter's name or path.
    pub fn texture_name(&self, name: &str) -> Option<&str> {
        match self.get(name) {
            Some(ParamValue::Texture(s)) => Some(s),
            _ => None,
        }
    }
}
