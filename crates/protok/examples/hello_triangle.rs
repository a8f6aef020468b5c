//! Hello, triangle: one draw call of three coloured vertices, saved as `hello_triangle.png`.
//!
//! Run: `cargo run --release -p protok --example hello_triangle [OUT.png]`
use protok::glam::{Vec2, Vec4};
use protok::*;

#[derive(Clone, Copy, Default, Varyings)]
struct Colour {
    rgba: Vec4,
}

/// Vertex program: the position is already in clip space; the colour is passed on.
struct PassColour;
impl VertexShader for PassColour {
    type Vertex = (Vec2, Vec4);
    type Varyings = Colour;
    fn shade(&self, v: &(Vec2, Vec4), _: VertexIds) -> VertexOutput<Colour> {
        VertexOutput::new(v.0.extend(0.0).extend(1.0), Colour { rgba: v.1 })
    }
}

/// Fragment program: the interpolated colour.
struct Interpolated;
impl FragmentShader for Interpolated {
    type Varyings = Colour;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Colour>) -> Option<Vec4> {
        Some(f.varyings().rgba)
    }
}

fn main() -> Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "hello_triangle.png".into());
    let device = Device::new(0)?;
    let mut image = ColorTarget::new(512, 512, ColorFormat::Rgba8Srgb)?;
    image.clear(Vec4::new(0.02, 0.02, 0.03, 1.0));
    let triangle = [
        (Vec2::new(-0.8, -0.7), Vec4::new(1.0, 0.0, 0.0, 1.0)),
        (Vec2::new(0.8, -0.7), Vec4::new(0.0, 1.0, 0.0, 1.0)),
        (Vec2::new(0.0, 0.8), Vec4::new(0.0, 0.0, 1.0, 1.0)),
    ];
    let stats = device.draw(
        &mut RenderTargets::new().color(&mut image),
        &Pipeline::default(),
        &PassColour,
        &Interpolated,
        &Draw::new(&triangle),
    )?;
    image.save_png(&out)?;
    println!("{out}: {} fragments", stats.raster.fragments_written);
    Ok(())
}
