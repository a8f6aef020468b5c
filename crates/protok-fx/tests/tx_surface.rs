//! Texture techniques on the surface: multitexturing, flipbooks, animated coordinates,
//! alpha test and blending, decals. Each draws a quad that covers a 64x64 target exactly
//! (orthographic, so pixel centres are texel centres) into a float target, and compares
//! with the texels read back independently.
use protok::glam::{Affine2, Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_fx::texturing::alpha::{round_decal, AlphaFs, Decal, Decals};
use protok_fx::texturing::animation::{
    arrow_texture, fire_flipbook, AnimatedUvFs, Flipbook, FlipbookFs, UvAnimation,
};
use protok_fx::texturing::multitexture::{Combine, Layer, Lighting, MultiTextureFs, ParameterMap};
use protok_fx::texturing::{object_vs, texture_from_fn, wall_mesh, MeshBuffers, Sun};
use protok_scene::render::StdVaryings;

const N: u32 = 64;

fn nearest() -> Sampler {
    Sampler {
        min_filter: Filter::Nearest,
        mag_filter: Filter::Nearest,
        ..Sampler::default()
    }
}

/// A texture of hashed colours and alphas, one per texel, without mipmaps.
fn noise_texture(size: u32, seed: u32) -> Texture {
    let h = |x: u32| protok_fx::geometry::hash01(x);
    let mut data = Vec::new();
    for i in 0..size * size {
        let k = (seed * 1_000_003 + i) * 4;
        let c = Vec4::new(h(k), h(k + 1), h(k + 2), h(k + 3));
        data.extend_from_slice(bytemuck_f32(c).as_slice());
    }
    Texture::new(size, size, ColorFormat::Rgba32Float, data).unwrap()
}

fn bytemuck_f32(c: Vec4) -> Vec<u8> {
    c.to_array().iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The quad drawn with `fs` over a target cleared to `clear`: the pixels, and the depths.
fn draw_quad<FS: FragmentShader<Varyings = StdVaryings, Output = Vec4>>(
    fs: &FS,
    pipeline: &Pipeline,
    clear: Vec4,
) -> (Vec<Vec4>, Vec<f32>) {
    let mut color = ColorTarget::new(N, N, ColorFormat::Rgba32Float).unwrap();
    color.clear(clear);
    let mut depth = DepthStencilTarget::new(N, N, DepthFormat::D32Float).unwrap();
    depth.clear_depth(1.0);
    let quad = MeshBuffers::new(&wall_mesh(2.0, 2.0, 1));
    let proj = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
    let device = Device::new(2).unwrap();
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    device
        .draw(
            &mut targets,
            pipeline,
            &object_vs(Mat4::IDENTITY, proj),
            fs,
            &quad.draw(),
        )
        .unwrap();
    drop(targets);
    (color.read_linear(), depth.read_depth())
}

fn opaque() -> Pipeline {
    Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    }
}

fn close(a: Vec4, b: Vec4, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

#[test]
fn layers_on_both_uv_sets_modulate_texel_by_texel() {
    let a = noise_texture(32, 1);
    let b = noise_texture(64, 2);
    let layers = [
        Layer {
            sampler: nearest(),
            ..Layer::new(&a, 0, Combine::Replace).tiled(Vec2::splat(2.0))
        },
        Layer {
            sampler: nearest(),
            ..Layer::new(&b, 1, Combine::Modulate)
        },
    ];
    let fs = MultiTextureFs {
        layers: &layers,
        lighting: Lighting::Unlit,
        specular: (0.0, 0.0),
        parameters: None,
    };
    let (px, _) = draw_quad(&fs, &opaque(), Vec4::ZERO);
    for y in 0..N {
        for x in 0..N {
            // Set 0 tiled twice: texel (x mod 32, y mod 32); set 1 once: texel (x, y).
            let want = a.fetch(0, x % 32, y % 32) * b.fetch(0, x, y);
            let got = px[(y * N + x) as usize];
            assert!(close(got, want, 1e-6), "({x}, {y}): {got} != {want}");
        }
    }
}

#[test]
fn combine_operations_follow_their_formulas() {
    let c = Vec4::new(0.2, 0.4, 0.6, 0.8);
    let t = Vec4::new(0.5, 0.25, 1.0, 0.5);
    assert_eq!(Combine::Replace.apply(c, t), t);
    assert!(close(Combine::Modulate.apply(c, t), c * t, 1e-7));
    assert!(close(
        Combine::Modulate2x.apply(c, t),
        Vec4::new(0.2, 0.2, 1.2, 0.8),
        1e-6
    ));
    assert!(close(
        Combine::Add.apply(c, t),
        Vec4::new(0.7, 0.65, 1.6, 0.8),
        1e-6
    ));
    assert!(close(
        Combine::Decal.apply(c, t),
        Vec4::new(0.35, 0.325, 0.8, 0.8),
        1e-6
    ));
    // A mid-grey detail texel leaves the colour as it is.
    assert!(close(
        Combine::Modulate2x.apply(c, Vec4::splat(0.5)),
        c,
        1e-7
    ));
}

#[test]
fn lit_layers_are_the_texel_times_the_light_and_the_gloss_map_sets_the_highlight() {
    let a = noise_texture(64, 3);
    // Specular intensity 0 on the left half, 1 on the right; gloss 0.5 everywhere.
    let params = texture_from_fn(64, 64, false, |u, _| {
        Vec4::new(if u < 0.5 { 0.0 } else { 1.0 }, 0.5, 0.0, 1.0)
    })
    .unwrap();
    let layers = [Layer {
        sampler: nearest(),
        ..Layer::new(&a, 0, Combine::Replace)
    }];
    let sun = Sun {
        to_light: Vec3::new(0.3, 0.2, 1.0).normalize(),
        color: Vec3::new(1.0, 0.9, 0.8),
        ambient: Vec3::splat(0.1),
        eye: Vec3::new(0.0, 0.0, 50.0),
    };
    let fs = MultiTextureFs {
        layers: &layers,
        lighting: Lighting::Modulate(sun),
        specular: (0.0, 0.0),
        parameters: Some(ParameterMap {
            layer: Layer {
                sampler: nearest(),
                ..Layer::new(&params, 0, Combine::Replace)
            },
        }),
    };
    let (px, _) = draw_quad(&fs, &opaque(), Vec4::ZERO);
    let exponent = 2.0 + 254.0 * 0.5;
    for y in (0..N).step_by(5) {
        for x in (0..N).step_by(3) {
            let kd = a.fetch(0, x, y).truncate();
            let world = Vec3::new(
                (x as f32 + 0.5) / 32.0 - 1.0,
                1.0 - (y as f32 + 0.5) / 32.0,
                0.0,
            );
            let ndl = Vec3::Z.dot(sun.to_light);
            let h = ((sun.eye - world).normalize() + sun.to_light).normalize();
            let ks = if x < 32 { 0.0 } else { 1.0 };
            let want =
                sun.ambient * kd + (kd * ndl + Vec3::splat(ks * h.z.powf(exponent))) * sun.color;
            let got = px[(y * N + x) as usize].truncate();
            assert!(
                (got - want).abs().max_element() < 1e-4,
                "({x}, {y}): {got} != {want}"
            );
        }
    }
}

/// The flipbook quad at `time`.
fn flipbook_at(book: &Flipbook, time: f32) -> Vec<Vec4> {
    let fs = FlipbookFs {
        flipbook: book,
        sampler: Flipbook::sampler(),
        time,
    };
    draw_quad(&fs, &opaque(), Vec4::ZERO).0
}

fn slice(book: &Flipbook, k: u32) -> Vec<Vec4> {
    (0..N * N)
        .map(|i| book.texture.fetch_layer(0, i % N, i / N, k))
        .collect()
}

fn max_difference(a: &[Vec4], b: &[Vec4]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max)
}

#[test]
fn the_flipbook_shows_frame_k_at_time_k_and_blends_between_frames() {
    let book = fire_flipbook(N, 16).unwrap();
    for k in [0u32, 5, 15] {
        let img = flipbook_at(&book, k as f32 / book.fps);
        assert!(max_difference(&img, &slice(&book, k)) < 1e-4, "frame {k}");
        let next = slice(&book, (k + 1) % 16);
        assert!(
            max_difference(&img, &next) > 0.1,
            "frames {k} and {} differ",
            k + 1
        );
    }
    // Half-way between frames 3 and 4: the average of the two (linear filtering along w).
    let mid = flipbook_at(&book, 3.5 / book.fps);
    let want: Vec<Vec4> = slice(&book, 3)
        .iter()
        .zip(slice(&book, 4))
        .map(|(a, b)| (*a + b) * 0.5)
        .collect();
    assert!(max_difference(&mid, &want) < 1e-3);
    // The loop: time 16 frames is frame 0 again.
    let wrapped = flipbook_at(&book, 16.0 / book.fps);
    assert!(max_difference(&wrapped, &slice(&book, 0)) < 1e-4);
}

fn animated(texture: &Texture, transform: Affine2) -> Vec<Vec4> {
    let fs = AnimatedUvFs {
        texture,
        sampler: nearest(),
        transform,
        sun: None,
    };
    draw_quad(&fs, &opaque(), Vec4::ZERO).0
}

#[test]
fn animated_coordinates_translate_and_rotate_the_texture() {
    let tex = arrow_texture(N).unwrap();
    let still = animated(&tex, UvAnimation::default().at(2.0));
    let texel = |x: u32, y: u32| tex.fetch(0, x, y);
    for i in 0..N * N {
        assert_eq!(still[i as usize], texel(i % N, i / N));
    }
    // Translation by (0.25, 0) per second, after 1 s: 16 texels along u.
    let moved = animated(
        &tex,
        UvAnimation {
            translate: Vec2::new(0.25, 0.0),
            ..UvAnimation::default()
        }
        .at(1.0),
    );
    for i in 0..N * N {
        let (x, y) = (i % N, i / N);
        assert_eq!(
            moved[i as usize],
            texel((x + 16) % N, y),
            "translated ({x}, {y})"
        );
    }
    // A quarter turn about the centre: (u, v) -> (1 - v, u).
    let turned = animated(
        &tex,
        UvAnimation {
            rotate: std::f32::consts::FRAC_PI_2,
            ..UvAnimation::default()
        }
        .at(1.0),
    );
    for i in 0..N * N {
        let (x, y) = (i % N, i / N);
        assert_eq!(
            turned[i as usize],
            texel(N - 1 - y, x),
            "rotated ({x}, {y})"
        );
    }
}

#[test]
fn uv_animation_composes_scale_shear_and_pivot() {
    let a = UvAnimation {
        scale: Vec2::new(1.0, -1.0),
        shear: Vec2::new(0.5, 0.0),
        pivot: Vec2::new(0.5, 0.5),
        ..UvAnimation::default()
    };
    let m = a.at(1.0);
    // The pivot stays; a point one unit right of it goes to 2 units (u doubled); one unit
    // down goes to half a unit down and the shear's 0.5 * 0.5 to the right.
    assert!(m
        .transform_point2(Vec2::splat(0.5))
        .abs_diff_eq(Vec2::splat(0.5), 1e-6));
    assert!(m
        .transform_point2(Vec2::new(1.5, 0.5))
        .abs_diff_eq(Vec2::new(2.5, 0.5), 1e-6));
    assert!(m
        .transform_point2(Vec2::new(0.5, 1.5))
        .abs_diff_eq(Vec2::new(0.75, 1.0), 1e-6));
}

#[test]
fn alpha_test_leaves_holes_where_alpha_is_below_the_cutoff() {
    let tex = noise_texture(N, 4);
    let bg = Vec4::new(0.1, 0.2, 0.3, 1.0);
    let fs = AlphaFs::<true> {
        texture: &tex,
        sampler: nearest(),
        cutoff: 0.5,
        transform: Affine2::IDENTITY,
        sun: None,
    };
    let (px, depth) = draw_quad(&fs, &opaque(), bg);
    let (mut holes, mut kept) = (0, 0);
    for i in 0..(N * N) as usize {
        let t = tex.fetch(0, i as u32 % N, i as u32 / N);
        if t.w < 0.5 {
            holes += 1;
            assert_eq!(px[i], bg, "hole at {i}: the background shows");
            assert_eq!(depth[i], 1.0, "hole at {i}: no depth written");
        } else {
            kept += 1;
            assert!(close(px[i], t.truncate().extend(1.0), 1e-6));
            assert!(depth[i] < 1.0);
        }
    }
    assert!(holes > 1000 && kept > 1000, "{holes} holes, {kept} kept");
}

#[test]
fn alpha_blending_mixes_the_texel_over_the_background_by_its_alpha() {
    let tex = noise_texture(N, 5);
    let bg = Vec4::new(0.9, 0.5, 0.1, 1.0);
    let fs = AlphaFs::<false> {
        texture: &tex,
        sampler: nearest(),
        cutoff: 0.0,
        transform: Affine2::IDENTITY,
        sun: None,
    };
    let mut p = opaque();
    p.depth_stencil.depth_write = false;
    p.targets[0].blend = Some(protok_fx::texturing::OVER);
    let (px, _) = draw_quad(&fs, &p, bg);
    for (i, p) in px.iter().enumerate() {
        let t = tex.fetch(0, i as u32 % N, i as u32 / N);
        let want = t.truncate() * t.w + bg.truncate() * (1.0 - t.w);
        assert!((p.truncate() - want).abs().max_element() < 1e-5, "{i}");
        // Over an opaque background the picture stays opaque.
        assert!((p.w - 1.0).abs() < 1e-6, "{i}: alpha {}", p.w);
    }
}

#[test]
fn a_decal_changes_the_surface_only_inside_its_shape() {
    let wall = noise_texture(N, 6);
    let sign = round_decal(64).unwrap();
    let wall_fs = AlphaFs::<false> {
        texture: &wall,
        sampler: nearest(),
        cutoff: 0.0,
        transform: Affine2::IDENTITY,
        sun: None,
    };
    let proj = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
    let device = Device::new(1).unwrap();
    let render = |with_decal: bool| {
        let mut color = ColorTarget::new(N, N, ColorFormat::Rgba32Float).unwrap();
        let mut depth = DepthStencilTarget::new(N, N, DepthFormat::D32Float).unwrap();
        depth.clear_depth(1.0);
        let quad = MeshBuffers::new(&wall_mesh(2.0, 2.0, 1));
        let vs = object_vs(Mat4::IDENTITY, proj);
        let mut t = RenderTargets::new().color(&mut color).depth(&mut depth);
        device
            .draw(&mut t, &opaque(), &vs, &wall_fs, &quad.draw())
            .unwrap();
        if with_decal {
            let mut decals = Decals::default();
            decals.add(Decal {
                center: Vec3::new(0.25, 0.25, 0.0),
                normal: Vec3::Z,
                size: 1.0,
                rotation: 0.0,
            });
            let mesh = MeshBuffers::new(&decals.mesh());
            let fs = AlphaFs::<false> {
                texture: &sign,
                sampler: Sampler::default(),
                cutoff: 0.0,
                transform: Affine2::IDENTITY,
                sun: None,
            };
            let stats = device
                .draw(&mut t, &Decals::pipeline(), &vs, &fs, &mesh.draw())
                .unwrap();
            assert!(stats.raster.fragments_written > 0);
        }
        drop(t);
        color.read_linear()
    };
    let (plain, marked) = (render(false), render(true));
    // The decal covers pixels 24..56 across and 8..40 down, its circle of radius 16 px
    // around pixel (40, 24).
    let (cx, cy) = (40.0, 24.0);
    let mut changed = 0;
    for y in 0..N {
        for x in 0..N {
            let r = Vec2::new(x as f32 + 0.5 - cx, y as f32 + 0.5 - cy).length();
            let i = (y * N + x) as usize;
            if r > 16.5 {
                assert_eq!(plain[i], marked[i], "({x}, {y}) outside the circle");
            } else if r < 3.0 {
                // The sign's yellow centre.
                assert!(
                    close(marked[i], Vec4::new(0.95, 0.8, 0.1, 1.0), 0.02),
                    "{}",
                    marked[i]
                );
                changed += 1;
            }
        }
    }
    assert!(changed > 20);
}
