//! Texture filtering and wrap modes, side by side, on one render target (one viewport per
//! panel): a grazing checkerboard plane with nearest, bilinear, trilinear and 16x anisotropic
//! filtering, and a quad with u, v from -1 to 2 in every wrap mode.
//!
//! Run: `cargo run --release -p protok --example texture_filters [OUT_DIR]`
//! writes OUT_DIR/filters.png and OUT_DIR/wrap_modes.png.
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;

#[derive(Clone, Copy, Default, Varyings)]
struct Uv {
    uv: Vec2,
}

struct Project(Mat4);
impl VertexShader for Project {
    type Vertex = (Vec3, Vec2);
    type Varyings = Uv;
    fn shade(&self, v: &(Vec3, Vec2), _: VertexIds) -> VertexOutput<Uv> {
        VertexOutput::new(self.0 * v.0.extend(1.0), Uv { uv: v.1 })
    }
}

struct Sample<'a> {
    tex: &'a Texture,
    sampler: Sampler,
}
impl FragmentShader for Sample<'_> {
    type Varyings = Uv;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<Uv>) -> Option<Vec4> {
        Some(f.texture(&self.sampler, self.tex, |v| v.uv))
    }
}

fn checker(size: u32, cell: u32) -> Texture {
    let mut data = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let on = (x / cell + y / cell).is_multiple_of(2);
            data.extend_from_slice(if on {
                &[235, 235, 235, 255]
            } else {
                &[30, 60, 140, 255]
            });
        }
    }
    let mut t = Texture::new(size, size, ColorFormat::Rgba8Srgb, data).expect("valid size");
    t.generate_mipmaps();
    t
}

/// An asymmetric 4x4 image: an "L" of warm texels, so mirroring and wrapping are visible.
fn asymmetric() -> Texture {
    let mut data = Vec::new();
    for y in 0..4u32 {
        for x in 0..4u32 {
            let c: [u8; 4] = if x == 0 || y == 3 {
                [230, 90 + 40 * x as u8, 40, 255]
            } else {
                [40, 80 + 40 * y as u8, 200, 255]
            };
            data.extend_from_slice(&c);
        }
    }
    Texture::new(4, 4, ColorFormat::Rgba8Srgb, data).expect("valid size")
}

fn panel(p: &mut Pipeline, i: u32, w: u32, h: u32) {
    p.viewport = Some(Viewport {
        x: (i * w) as f32,
        y: 0.0,
        width: w as f32,
        height: h as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    });
}

fn main() -> Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let device = Device::new(0)?;

    // Filters on a grazing plane.
    let (w, h) = (320u32, 240u32);
    let tex = checker(256, 16);
    let plane = [
        (Vec3::new(-4.0, 0.0, 1.0), Vec2::new(0.0, 0.0)),
        (Vec3::new(4.0, 0.0, 1.0), Vec2::new(8.0, 0.0)),
        (Vec3::new(-4.0, 0.0, -60.0), Vec2::new(0.0, 60.0)),
        (Vec3::new(4.0, 0.0, -60.0), Vec2::new(8.0, 60.0)),
    ];
    let idx = [0u16, 1, 2, 2, 1, 3];
    let vs = Project(
        Mat4::perspective_rh(0.9, w as f32 / h as f32, 0.1, 100.0)
            * Mat4::look_at_rh(
                Vec3::new(0.0, 0.6, 2.0),
                Vec3::new(0.0, 0.0, -10.0),
                Vec3::Y,
            ),
    );
    let samplers = [
        Sampler::NEAREST,
        Sampler::BILINEAR,
        Sampler::TRILINEAR,
        Sampler {
            max_anisotropy: 16.0,
            ..Sampler::TRILINEAR
        },
    ];
    let mut image = ColorTarget::new(w * 4, h, ColorFormat::Rgba8Srgb)?;
    image.clear(Vec4::new(0.55, 0.7, 0.9, 1.0));
    let mut p = Pipeline::default();
    for (i, s) in samplers.iter().enumerate() {
        panel(&mut p, i as u32, w, h);
        let fs = Sample {
            tex: &tex,
            sampler: *s,
        };
        device.draw(
            &mut RenderTargets::new().color(&mut image),
            &p,
            &vs,
            &fs,
            &Draw::new(&plane).indexed(Indices::U16(&idx)),
        )?;
    }
    image.save_png(dir.join("filters.png"))?;

    // Wrap modes on u, v in [-1, 2].
    let s = 200u32;
    let tex = asymmetric();
    let quad = [
        (Vec3::new(-0.9, -0.9, 0.0), Vec2::new(-1.0, 2.0)),
        (Vec3::new(0.9, -0.9, 0.0), Vec2::new(2.0, 2.0)),
        (Vec3::new(-0.9, 0.9, 0.0), Vec2::new(-1.0, -1.0)),
        (Vec3::new(0.9, 0.9, 0.0), Vec2::new(2.0, -1.0)),
    ];
    let wraps = [
        Wrap::Repeat,
        Wrap::MirroredRepeat,
        Wrap::ClampToEdge,
        Wrap::ClampToBorder,
        Wrap::MirrorClampToEdge,
    ];
    let mut image = ColorTarget::new(s * wraps.len() as u32, s, ColorFormat::Rgba8Srgb)?;
    image.clear(Vec4::new(0.1, 0.1, 0.1, 1.0));
    let vs = Project(Mat4::IDENTITY);
    for (i, wrap) in wraps.iter().enumerate() {
        panel(&mut p, i as u32, s, s);
        let fs = Sample {
            tex: &tex,
            sampler: Sampler {
                wrap_u: *wrap,
                wrap_v: *wrap,
                border: Vec4::new(1.0, 0.0, 1.0, 1.0),
                ..Sampler::NEAREST
            },
        };
        device.draw(
            &mut RenderTargets::new().color(&mut image),
            &p,
            &vs,
            &fs,
            &Draw::new(&quad).indexed(Indices::U16(&idx)),
        )?;
    }
    image.save_png(dir.join("wrap_modes.png"))?;
    println!("{}: filters.png, wrap_modes.png", dir.display());
    Ok(())
}
