//! The structured draw fuzzer: arbitrary topology, vertices (NaN, infinite, huge
//! included), indices, instances, pipeline state and target size, straight into the pipeline
//! API. Checks what must hold for any draw: no panic, nothing written outside the scissor,
//! a failed draw writes nothing, and the frame is bit-identical on 1 and 2 workers.
#![no_main]
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use protok::glam::Vec4;
use protok::*;
use std::sync::OnceLock;

#[derive(Arbitrary, Debug)]
struct Input {
    width: u8,
    height: u8,
    topology: u8,
    cull: u8,
    front_ccw: bool,
    scissor: Option<(u8, u8, u8, u8)>,
    viewport: Option<(i8, i8, u8, u8)>,
    depth: u8,
    blend: u8,
    color_format: u8,
    vertices: Vec<([f32; 4], [f32; 4])>,
    indices: Option<Vec<u16>>,
    first: u8,
    count: Option<u8>,
    base_vertex: i8,
    instances: u8,
    restart: bool,
    point_size: u8,
    line_width: u8,
}

#[derive(Clone, Copy)]
struct V {
    pos: Vec4,
    attr: Vec4,
}

struct Vs;
impl VertexShader for Vs {
    type Vertex = V;
    type Varyings = Vec4;
    fn shade(&self, v: &V, ids: VertexIds) -> VertexOutput<Vec4> {
        let d = ids.instance as f32 * 0.05;
        VertexOutput::new(v.pos + Vec4::new(d, -d, 0.0, 0.0), v.attr)
    }
}

struct Fs;
impl FragmentShader for Fs {
    type Varyings = Vec4;
    type Output = Vec4;
    fn shade(&self, f: &Fragment<Vec4>) -> Option<Vec4> {
        let c = *f.varyings();
        // Discard on a data-dependent condition, so masks diverge inside quads.
        (c.w >= 0.05 || c.w.is_nan()).then_some(c)
    }
}

const TOPOLOGIES: [Topology; 6] = [
    Topology::PointList,
    Topology::LineList,
    Topology::LineStrip,
    Topology::TriangleList,
    Topology::TriangleStrip,
    Topology::TriangleFan,
];
const FORMATS: [ColorFormat; 4] = [
    ColorFormat::Rgba8Unorm,
    ColorFormat::Rgba8Srgb,
    ColorFormat::Rgba16Float,
    ColorFormat::Rgba32Float,
];

fn devices() -> &'static [Device; 2] {
    static D: OnceLock<[Device; 2]> = OnceLock::new();
    D.get_or_init(|| [Device::new(1).unwrap(), Device::new(2).unwrap()])
}

fn render(input: &Input, device: &Device, verts: &[V]) -> (Result<DrawStats>, Vec<u8>, Vec<f32>) {
    let (w, h) = (input.width as u32 % 96 + 1, input.height as u32 % 96 + 1);
    let format = FORMATS[input.color_format as usize % FORMATS.len()];
    let mut color = ColorTarget::new(w, h, format).unwrap();
    let mut depth = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
    color.clear(Vec4::new(0.25, 0.5, 0.75, 1.0));
    depth.clear_depth(1.0);
    let mut p = Pipeline::default();
    p.topology = TOPOLOGIES[input.topology as usize % TOPOLOGIES.len()];
    p.raster.cull = [CullMode::None, CullMode::Back, CullMode::Front][input.cull as usize % 3];
    p.raster.front_face = if input.front_ccw {
        FrontFace::Ccw
    } else {
        FrontFace::Cw
    };
    p.raster.point_size = input.point_size as f32 / 16.0;
    p.raster.line_width = input.line_width as f32 / 16.0;
    p.primitive_restart = input.restart;
    p.scissor = input.scissor.map(|(x, y, sw, sh)| Rect {
        x: x as u32,
        y: y as u32,
        width: sw as u32,
        height: sh as u32,
    });
    p.viewport = input.viewport.map(|(x, y, vw, vh)| Viewport {
        x: x as f32,
        y: y as f32,
        width: vw as f32,
        height: vh as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    });
    if input.depth % 2 == 1 {
        p.depth_stencil = DepthStencilState::LESS_WRITE;
    }
    p.targets[0].blend = match input.blend % 3 {
        0 => None,
        1 => Some(BlendState::ALPHA),
        _ => Some(BlendState::ADDITIVE),
    };
    let mut draw = Draw::new(verts).instances(input.instances as u32 % 5);
    let indices: Option<Vec<u32>> = input.indices.as_ref().map(|ix| {
        ix.iter()
            .map(|&i| if i == 0xFFFF { u32::MAX } else { i as u32 })
            .collect()
    });
    if let Some(ix) = &indices {
        draw = draw.indexed(Indices::U32(ix));
        draw.base_vertex = input.base_vertex as i32;
    }
    if let Some(c) = input.count {
        draw = draw.range(input.first as u32, c as u32);
    }
    let r = device.draw(
        &mut RenderTargets::new().color(&mut color).depth(&mut depth),
        &p,
        &Vs,
        &Fs,
        &draw,
    );
    (r, color.read_rgba8(), depth.read_depth())
}

fuzz_target!(|input: Input| {
    if input.vertices.len() > 300 {
        return;
    }
    let verts: Vec<V> = input
        .vertices
        .iter()
        .map(|(p, a)| V {
            pos: Vec4::from_array(*p),
            attr: Vec4::from_array(*a),
        })
        .collect();
    let [one, two] = devices();
    let (r1, c1, d1) = render(&input, one, &verts);
    let (r2, c2, d2) = render(&input, two, &verts);
    assert_eq!(
        r1.is_ok(),
        r2.is_ok(),
        "the same draw fails on one device only"
    );
    assert!(c1 == c2, "colour differs between 1 and 2 workers");
    assert!(
        d1.iter()
            .map(|z| z.to_bits())
            .eq(d2.iter().map(|z| z.to_bits())),
        "depth differs between 1 and 2 workers"
    );
    let (w, h) = (input.width as u32 % 96 + 1, input.height as u32 % 96 + 1);
    let (clear_c, clear_d) = {
        let mut t =
            ColorTarget::new(1, 1, FORMATS[input.color_format as usize % FORMATS.len()]).unwrap();
        t.clear(Vec4::new(0.25, 0.5, 0.75, 1.0));
        (t.read_rgba8(), 1.0f32)
    };
    let inside = |x: u32, y: u32| {
        input.scissor.is_none_or(|(sx, sy, sw, sh)| {
            x >= sx as u32
                && y >= sy as u32
                && x < sx as u32 + sw as u32
                && y < sy as u32 + sh as u32
        })
    };
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let untouched = c1[i * 4..i * 4 + 4] == clear_c[..] && d1[i] == clear_d;
            if r1.is_err() || !inside(x, y) {
                assert!(
                    untouched,
                    "pixel {x},{y} written outside the scissor or by a failed draw"
                );
            }
        }
    }
});
