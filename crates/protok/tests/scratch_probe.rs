mod common;
use common::*;
use protok::glam::Vec4;
use protok::*;

#[test]
fn probe_first_instance_overflow() {
    let verts = px_tris(&[[[4.0, 4.0], [4.0, 40.0], [40.0, 4.0]]], 64, 64, Vec4::ONE);
    let mut ct = ColorTarget::new(64, 64, ColorFormat::R8Unorm).unwrap();
    let r = device().draw(&mut RenderTargets::new().color(&mut ct), &Pipeline::default(), &Pass, &Solid(Vec4::ONE),
        &Draw::new(&verts).first_instance(u32::MAX).instances(2));
    println!("{r:?}");
}
#[test]
fn probe_huge_point() {
    for size in [1e6f32, 1e8, 1e12, f32::INFINITY, f32::NAN] {
        let mut p = Pipeline::default();
        p.topology = Topology::PointList;
        p.raster.point_size = size;
        let v = [px_vert(32.0, 32.0, 0.5, 64, 64, Vec4::ONE)];
        let mut ct = ColorTarget::new(64, 64, ColorFormat::R8Unorm).unwrap();
        let r = device().draw(&mut RenderTargets::new().color(&mut ct), &p, &Pass, &Solid(Vec4::ONE), &Draw::new(&v));
        println!("point {size}: {:?}", r.map(|s| s.raster.fragments_written));
    }
}
#[test]
fn probe_huge_line() {
    for size in [1e6f32, 1e8, 1e12, f32::INFINITY, f32::NAN] {
        let mut p = Pipeline::default();
        p.topology = Topology::LineList;
        p.raster.line_width = size;
        let v = [px_vert(2.0, 32.0, 0.5, 64, 64, Vec4::ONE), px_vert(60.0, 32.0, 0.5, 64, 64, Vec4::ONE)];
        let mut ct = ColorTarget::new(64, 64, ColorFormat::R8Unorm).unwrap();
        let r = device().draw(&mut RenderTargets::new().color(&mut ct), &p, &Pass, &Solid(Vec4::ONE), &Draw::new(&v));
        println!("line {size}: {:?}", r.map(|s| s.raster.fragments_written));
    }
}
#[test]
fn probe_depth_clamp_and_gl_depth() {
    let mut p = Pipeline::default();
    p.raster.depth_clamp = true;
    p.depth_stencil.depth_write = true;
    let verts = fullscreen(-0.5, Vec4::ONE);
    let mut ct = ColorTarget::new(64, 64, ColorFormat::R8Unorm).unwrap();
    let mut ds = DepthStencilTarget::new(64, 64, DepthFormat::D32Float).unwrap();
    let r = device().draw(&mut RenderTargets::new().color(&mut ct).depth(&mut ds), &p, &Pass, &Solid(Vec4::ONE), &Draw::new(&verts));
    println!("clamp {:?} depth {}", r.map(|s| s.raster.fragments_written), ds.depth(3,3));
    let mut p = Pipeline::default();
    p.raster.clip_depth = ClipDepth::NegativeOneToOne;
    p.depth_stencil.depth_write = true;
    let r = device().draw(&mut RenderTargets::new().color(&mut ct).depth(&mut ds), &p, &Pass, &Solid(Vec4::ONE), &Draw::new(&verts));
    println!("gl {:?} depth {}", r.map(|s| s.raster.fragments_written), ds.depth(3,3));
}
#[test]
fn probe_big_viewport_triangle() {
    let mut p = Pipeline::default();
    p.viewport = Some(Viewport { x: -32768.0, y: -32768.0, width: 32768.0, height: 32768.0, min_depth: 0.0, max_depth: 1.0 });
    let v = [Vert{pos: Vec4::new(-1e6,-1e6,0.5,1.0), attr: Vec4::ONE}, Vert{pos: Vec4::new(1e6,-1e6,0.5,1.0), attr: Vec4::ONE}, Vert{pos: Vec4::new(0.0,1e6,0.5,1.0), attr: Vec4::ONE}];
    let mut ct = ColorTarget::new(64, 64, ColorFormat::R8Unorm).unwrap();
    let r = device().draw(&mut RenderTargets::new().color(&mut ct), &p, &Pass, &Solid(Vec4::ONE), &Draw::new(&v));
    println!("vp {:?}", r.map(|s| s.raster.fragments_written));
}
