//! Coverage: which pixel centres a triangle covers (analytic counts, the top-left rule,
//! watertight shared edges), and robust handling of degenerate, huge, near-plane-crossing
//! and non-finite triangles.
// Pipeline state is built the way the crate documents it: a default, then field by field.
#![allow(clippy::field_reassign_with_default)]
mod common;

use common::*;
use protok::glam::{Mat4, Vec3, Vec4};
use protok::*;

const W: u32 = 64;
const H: u32 = 64;

/// Upper-left right triangle (legs on the top and left) and its lower-right complement,
/// vertices on pixel corners: the number of covered centres is given by the inequality
/// `(2i+1) b + (2j+1) a < 2ab` (strict: the hypotenuse is a bottom-right edge of the first
/// triangle and a left edge of the second).
#[test]
fn right_triangles_cover_the_analytic_pixel_count() {
    let cases = [
        (1, 1),
        (2, 1),
        (5, 5),
        (7, 3),
        (3, 11),
        (16, 16),
        (31, 17),
        (40, 13),
    ];
    for &(a, b) in &cases {
        let (ox, oy) = (5.0f32, 7.0f32);
        let (af, bf) = (a as f32, b as f32);
        let upper = [[ox, oy], [ox + af, oy], [ox, oy + bf]];
        let lower = [[ox + af, oy], [ox + af, oy + bf], [ox, oy + bf]];
        for (tri, is_upper) in [(upper, true), (lower, false)] {
            for winding in 0..2 {
                let t = if winding == 0 {
                    tri
                } else {
                    [tri[0], tri[2], tri[1]]
                };
                let counts = hit_counts(W, H, &[t], &Pipeline::default());
                let mut expected = 0;
                for y in 0..H as i64 {
                    for x in 0..W as i64 {
                        let (i, j) = (x - ox as i64, y - oy as i64);
                        let inside_box = i >= 0 && j >= 0 && i < a && j < b;
                        let below_hyp = (2 * i + 1) * b + (2 * j + 1) * a < 2 * a * b;
                        let want = inside_box && (below_hyp == is_upper);
                        expected += want as usize;
                        assert_eq!(
                            counts[(y * W as i64 + x) as usize],
                            want as u8,
                            "legs {a}x{b} upper={is_upper} winding={winding} pixel ({x}, {y})"
                        );
                    }
                }
                let got = counts.iter().filter(|&&c| c != 0).count();
                assert_eq!(got, expected);
                // The analytic count for the isosceles case: n(n-1)/2 and n(n+1)/2.
                if a == b {
                    let n = a as usize;
                    let want = if is_upper {
                        n * (n - 1) / 2
                    } else {
                        n * (n + 1) / 2
                    };
                    assert_eq!(got, want, "legs {a}x{b} upper={is_upper}");
                }
            }
        }
    }
}

/// A pixel centre exactly on a top or left edge is covered; on a bottom or right edge it is
/// not.
#[test]
fn top_left_rule_on_pixel_centres() {
    // Rectangle with every edge through pixel centres: columns 10..20, rows 5..15.
    let counts = hit_counts(W, H, &px_rect(10.5, 5.5, 20.5, 15.5), &Pipeline::default());
    for y in 0..H {
        for x in 0..W {
            let want = (10..20).contains(&x) && (5..15).contains(&y);
            assert_eq!(
                counts[(y * W + x) as usize],
                want as u8,
                "rect pixel ({x}, {y})"
            );
        }
    }

    // Triangle with a top edge (y = 8.5), a left edge (x = 8.5) and a bottom-right
    // hypotenuse through centres (x + y = 39).
    for t in [
        [[8.5, 8.5], [30.5, 8.5], [8.5, 30.5]],
        [[8.5, 8.5], [8.5, 30.5], [30.5, 8.5]],
    ] {
        let counts = hit_counts(W, H, &[t], &Pipeline::default());
        for y in 0..H {
            for x in 0..W {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                let want = cx >= 8.5 && cy >= 8.5 && cx + cy < 39.0;
                assert_eq!(
                    counts[(y * W + x) as usize],
                    want as u8,
                    "UL pixel ({x}, {y})"
                );
            }
        }
        assert_eq!(counts[(8 * W + 8) as usize], 1, "top-left corner centre");
        assert_eq!(counts[(8 * W + 30) as usize], 0, "top-right vertex centre");
    }

    // Its complement: a right edge (x = 30.5), a bottom edge (y = 30.5) and a left
    // hypotenuse (covered).
    for t in [
        [[30.5, 8.5], [30.5, 30.5], [8.5, 30.5]],
        [[30.5, 8.5], [8.5, 30.5], [30.5, 30.5]],
    ] {
        let counts = hit_counts(W, H, &[t], &Pipeline::default());
        for y in 0..H {
            for x in 0..W {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                let want = cx < 30.5 && cy < 30.5 && cx + cy >= 39.0;
                assert_eq!(
                    counts[(y * W + x) as usize],
                    want as u8,
                    "LR pixel ({x}, {y})"
                );
            }
        }
    }

    // A horizontal bottom edge through centres is excluded, a horizontal top edge included.
    let counts = hit_counts(
        W,
        H,
        &[[[4.5, 20.5], [40.5, 20.5], [22.5, 2.5]]],
        &Pipeline::default(),
    );
    assert!(
        (5..40).all(|x| counts[(20 * W + x) as usize] == 0),
        "bottom edge row"
    );
    let counts = hit_counts(
        W,
        H,
        &[[[4.5, 2.5], [40.5, 2.5], [22.5, 20.5]]],
        &Pipeline::default(),
    );
    assert!(
        (5..40).all(|x| counts[(2 * W + x) as usize] == 1),
        "top edge row"
    );
}

/// Random triangles with vertices on the 1/256 sub-pixel grid match a reference rasterizer
/// written from the definition of the top-left rule.
#[test]
fn random_triangles_match_the_reference_rasterizer() {
    let mut rng = Rng::new(7);
    for i in 0..300 {
        let mut pt = || {
            let x = rng.below(W * 256 + 2048) as f32 / 256.0 - 4.0;
            let y = rng.below(H * 256 + 2048) as f32 / 256.0 - 4.0;
            // Every few triangles, put vertices exactly on pixel centres or corners.
            [x, y]
        };
        let mut t = [pt(), pt(), pt()];
        if i % 5 == 0 {
            for p in t.iter_mut() {
                p[0] = p[0].floor() + 0.5;
                p[1] = p[1].floor() + 0.5;
            }
        } else if i % 5 == 1 {
            for p in t.iter_mut() {
                p[0] = p[0].floor();
                p[1] = p[1].floor();
            }
        }
        let counts = hit_counts(W, H, &[t], &Pipeline::default());
        let s = [snap(t[0]), snap(t[1]), snap(t[2])];
        for y in 0..H {
            for x in 0..W {
                let want = reference_covers(s, x as i64, y as i64);
                assert_eq!(
                    counts[(y * W + x) as usize],
                    want as u8,
                    "triangle {i} {t:?} pixel ({x}, {y})"
                );
            }
        }
    }
}

/// Two triangles sharing an edge cover their union exactly once.
#[test]
fn shared_edges_are_hit_exactly_once() {
    let quads: [[[f32; 2]; 4]; 3] = [
        // Axis-aligned square split on the diagonal through pixel centres.
        [[4.0, 4.0], [36.0, 4.0], [36.0, 36.0], [4.0, 36.0]],
        // A skewed quad with a diagonal through sub-pixel positions.
        [[3.25, 10.75], [50.125, 2.5], [60.0, 55.875], [7.5, 40.0625]],
        // Vertices on pixel centres: the diagonal passes through many centres.
        [[0.5, 0.5], [63.5, 0.5], [63.5, 63.5], [0.5, 63.5]],
    ];
    for q in quads {
        for diag in 0..2 {
            let (a, b, c, d) = if diag == 0 {
                (q[0], q[1], q[2], q[3])
            } else {
                (q[1], q[2], q[3], q[0])
            };
            let tris = [[a, b, c], [a, c, d]];
            let counts = hit_counts(W, H, &tris, &Pipeline::default());
            assert!(counts.iter().all(|&c| c <= 1), "double hit in {q:?}");
            let s = |p| snap(p);
            for y in 0..H {
                for x in 0..W {
                    let want = reference_covers([s(a), s(b), s(c)], x as i64, y as i64)
                        || reference_covers([s(a), s(c), s(d)], x as i64, y as i64);
                    assert_eq!(
                        counts[(y * W + x) as usize],
                        want as u8,
                        "{q:?} pixel ({x},{y})"
                    );
                }
            }
        }
    }
}

/// A grid of randomly jittered points, triangulated with random diagonals and drawn in random
/// order with random windings, covering more than the screen: every pixel is hit exactly once.
#[test]
fn random_meshes_have_no_gaps_and_no_double_hits() {
    for (seed, (w, h)) in [
        (1u64, (64u32, 64u32)),
        (2, (128, 96)),
        (3, (100, 75)),
        (4, (200, 130)),
    ] {
        let mut rng = Rng::new(seed);
        let (nx, ny) = (9usize, 7usize);
        let cell_x = (w as f32 + 8.0) / (nx - 1) as f32;
        let cell_y = (h as f32 + 8.0) / (ny - 1) as f32;
        let mut pts = vec![[0.0f32; 2]; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let jitter = |r: &mut Rng, c: f32| r.range(-0.4, 0.4) * c;
                let x = -4.0 + i as f32 * cell_x + jitter(&mut rng, cell_x);
                let y = -4.0 + j as f32 * cell_y + jitter(&mut rng, cell_y);
                pts[j * nx + i] = [x, y];
            }
        }
        // Outer ring pinned outside the screen so the mesh covers all of it.
        for j in 0..ny {
            for i in 0..nx {
                let p = &mut pts[j * nx + i];
                if i == 0 {
                    p[0] = -4.0;
                }
                if i == nx - 1 {
                    p[0] = w as f32 + 4.0;
                }
                if j == 0 {
                    p[1] = -4.0;
                }
                if j == ny - 1 {
                    p[1] = h as f32 + 4.0;
                }
            }
        }
        let mut tris = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let a = pts[j * nx + i];
                let b = pts[j * nx + i + 1];
                let c = pts[(j + 1) * nx + i + 1];
                let d = pts[(j + 1) * nx + i];
                if rng.below(2) == 0 {
                    tris.push([a, b, c]);
                    tris.push([a, c, d]);
                } else {
                    tris.push([b, c, d]);
                    tris.push([b, d, a]);
                }
            }
        }
        // Random order and windings.
        for i in (1..tris.len()).rev() {
            let k = rng.below(i as u32 + 1) as usize;
            tris.swap(i, k);
        }
        for t in tris.iter_mut() {
            if rng.below(2) == 0 {
                t.swap(1, 2);
            }
        }

        let counts = hit_counts(w, h, &tris, &Pipeline::default());
        let bad: Vec<_> = counts
            .iter()
            .enumerate()
            .filter(|(_, &c)| c != 1)
            .map(|(i, &c)| (i as u32 % w, i as u32 / w, c))
            .take(10)
            .collect();
        assert!(
            bad.is_empty(),
            "seed {seed} {w}x{h}: pixels not hit exactly once: {bad:?}"
        );

        // The same with a stencil counter (IncrementWrap) and no colour target.
        let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D24UnormS8Uint).unwrap();
        let mut p = Pipeline::default();
        let face = StencilFace {
            compare: CompareFunction::Always,
            fail_op: StencilOp::Keep,
            depth_fail_op: StencilOp::Keep,
            pass_op: StencilOp::IncrementWrap,
        };
        p.depth_stencil.stencil = Some(StencilState {
            front: face,
            back: face,
            ..Default::default()
        });
        let verts = px_tris(&tris, w, h, Vec4::ONE);
        device()
            .draw(
                &mut RenderTargets::new().depth(&mut ds),
                &p,
                &Pass,
                &Solid(Vec4::ONE),
                &Draw::new(&verts),
            )
            .unwrap();
        assert!(
            ds.read_stencil().iter().all(|&s| s == 1),
            "seed {seed}: stencil counts"
        );
    }
}

/// A fan of thin triangles around a sub-pixel centre: the convex polygon is covered once.
#[test]
fn triangle_fans_are_watertight() {
    let mut rng = Rng::new(99);
    let centre = [31.3, 33.7];
    let n = 97;
    let mut ring = Vec::new();
    for k in 0..n {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        let r = 27.0 + rng.range(-0.2, 0.2);
        ring.push([centre[0] + r * a.cos(), centre[1] + r * a.sin()]);
    }
    let tris: Vec<_> = (0..n)
        .map(|k| [centre, ring[k], ring[(k + 1) % n]])
        .collect();
    let counts = hit_counts(W, H, &tris, &Pipeline::default());
    assert!(counts.iter().all(|&c| c <= 1), "double hits");
    // Everything well inside the ring is covered; everything well outside is not.
    for y in 0..H {
        for x in 0..W {
            let d = ((x as f32 + 0.5 - centre[0]).powi(2) + (y as f32 + 0.5 - centre[1]).powi(2))
                .sqrt();
            let c = counts[(y * W + x) as usize];
            if d < 26.0 {
                assert_eq!(c, 1, "gap at ({x}, {y})");
            } else if d > 28.0 {
                assert_eq!(c, 0, "outside hit at ({x}, {y})");
            }
        }
    }
}

#[test]
fn degenerate_triangles_draw_nothing() {
    let device = device();
    let degenerate: [[[f32; 2]; 3]; 5] = [
        [[3.0, 3.0], [30.0, 30.0], [60.0, 60.0]], // collinear, diagonal
        [[2.5, 10.5], [30.5, 10.5], [60.5, 10.5]], // collinear on a row of centres
        [[10.5, 2.5], [10.5, 20.5], [10.5, 50.5]], // collinear on a column of centres
        [[10.0, 10.0], [10.0, 10.0], [40.0, 50.0]], // repeated vertex
        [[20.0, 20.0], [20.0, 20.0], [20.0, 20.0]], // a single point
    ];
    for t in degenerate {
        let mut ct = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
        let stats = draw_px(
            &device,
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &[t],
            Vec4::ONE,
        );
        assert_eq!(stats.raster.fragments_covered, 0, "{t:?}");
        assert!(r8(&ct).iter().all(|&c| c == 0), "{t:?}");
    }
}

/// A triangle with clip coordinates of 1e6 fills the screen; every pixel once, and an
/// attribute that is constant across it arrives unchanged.
#[test]
fn huge_triangle_fills_the_screen() {
    let big = 1.0e6f32;
    let attr = Vec4::new(0.25, 0.5, 0.75, 1.0);
    for (w, h) in [(64u32, 64u32), (256, 160)] {
        let verts = [
            Vert {
                pos: Vec4::new(-big, -big, 0.5, 1.0),
                attr,
            },
            Vert {
                pos: Vec4::new(big, -big, 0.5, 1.0),
                attr,
            },
            Vert {
                pos: Vec4::new(0.0, big, 0.5, 1.0),
                attr,
            },
        ];
        // Hit counter.
        let mut ct = ColorTarget::new(w, h, ColorFormat::R8Unorm).unwrap();
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &counting_pipeline(),
                &Pass,
                &Solid(ONE_UNIT),
                &Draw::new(&verts),
            )
            .unwrap();
        assert!(
            r8(&ct).iter().all(|&c| c == 1),
            "{w}x{h}: not every pixel hit once"
        );

        // Interpolated attribute, float target.
        let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba32Float).unwrap();
        let mut ds = DepthStencilTarget::new(w, h, DepthFormat::D32Float).unwrap();
        let mut p = Pipeline::default();
        p.depth_stencil = DepthStencilState::LESS_WRITE;
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                &p,
                &Pass,
                &Interp,
                &Draw::new(&verts),
            )
            .unwrap();
        for (i, c) in ct.read_linear().into_iter().enumerate() {
            assert!(
                (c - attr).abs().max_element() < 1e-4,
                "{w}x{h} pixel {i}: {c}"
            );
        }
        assert!(ds.read_depth().iter().all(|&d| (d - 0.5).abs() < 1e-6));
    }
}

// --- Near-plane clipping -------------------------------------------------------------------

/// Sutherland-Hodgman against `z >= 0` in f64 (the reference clipper).
fn clip_near(poly: &[[f64; 4]]) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (da, db) = (a[2], b[2]);
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            out.push(std::array::from_fn(|k| a[k] + t * (b[k] - a[k])));
        }
    }
    out
}

/// A floor triangle with one vertex behind the eye (w < 0) is clipped at the near plane: the
/// covered pixels are those of the clipped polygon (computed independently in f64), and the
/// perspective-correct eye depth interpolated across it matches a ray cast.
#[test]
fn triangle_crossing_the_near_plane_is_clipped() {
    // Floor y = -1: one vertex behind the camera, two far ahead (the clipped polygon is a
    // quad).
    near_plane_case(
        [
            Vec3::new(0.5, -1.0, 1.0),
            Vec3::new(-6.0, -1.0, -10.0),
            Vec3::new(7.0, -1.0, -12.0),
        ],
        4,
        500,
    );
    // Two vertices behind the camera (a triangle remains), in another vertex order.
    near_plane_case(
        [
            Vec3::new(-3.0, -1.0, 0.5),
            Vec3::new(0.5, -1.0, -14.0),
            Vec3::new(4.0, -1.0, 2.0),
        ],
        3,
        100,
    );
}

fn near_plane_case(eye: [Vec3; 3], corners: usize, min_pixels: usize) {
    let (w, h) = (128u32, 128u32);
    let near = 2.0f32;
    let proj = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, near, 100.0);
    let verts: Vec<Vert> = eye
        .iter()
        .map(|p| Vert {
            pos: proj * p.extend(1.0),
            attr: Vec4::new(p.z, p.x, 0.0, 1.0),
        })
        .collect();
    assert!(
        verts.iter().any(|v| v.pos.w < 0.0),
        "a vertex is behind the eye"
    );

    let mut ct = ColorTarget::new(w, h, ColorFormat::Rgba32Float).unwrap();
    ct.clear(Vec4::splat(-1000.0));
    device()
        .draw(
            &mut RenderTargets::new().color(&mut ct),
            &Pipeline::default(),
            &Pass,
            &Interp,
            &Draw::new(&verts),
        )
        .unwrap();

    // Reference polygon in window coordinates.
    let clip: Vec<[f64; 4]> = verts
        .iter()
        .map(|v| {
            [
                v.pos.x as f64,
                v.pos.y as f64,
                v.pos.z as f64,
                v.pos.w as f64,
            ]
        })
        .collect();
    let poly = clip_near(&clip);
    assert_eq!(poly.len(), corners, "corners of the clipped polygon");
    let win: Vec<(f64, f64)> = poly
        .iter()
        .map(|p| {
            let (x, y) = (p[0] / p[3], p[1] / p[3]);
            ((x + 1.0) * 0.5 * w as f64, (1.0 - y) * 0.5 * h as f64)
        })
        .collect();
    // Signed distance (pixels) of a point to the convex polygon's edges; > 0 inside.
    let area: f64 = (0..win.len())
        .map(|i| {
            let (a, b) = (win[i], win[(i + 1) % win.len()]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    let inside_margin = |x: f64, y: f64| -> f64 {
        (0..win.len())
            .map(|i| {
                let (a, b) = (win[i], win[(i + 1) % win.len()]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let c = ex * (y - a.1) - ey * (x - a.0);
                c * area.signum() / (ex * ex + ey * ey).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };

    let f = 1.0 / (std::f64::consts::FRAC_PI_4).tan();
    let mut covered = 0;
    for y in 0..h {
        for x in 0..w {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let m = inside_margin(cx, cy);
            let got = ct.pixel(x, y);
            let drawn = got.w == 1.0;
            if m.abs() < 0.02 {
                continue;
            }
            assert_eq!(drawn, m > 0.0, "pixel ({x}, {y}) margin {m}");
            if drawn {
                covered += 1;
                // Ray through the pixel centre hits the floor at eye z = f / ny (ny < 0).
                let ny = 1.0 - cy / h as f64 * 2.0;
                let nx = cx / w as f64 * 2.0 - 1.0;
                let t = -f / ny;
                let (ez, ex) = (-t, t * nx / f);
                assert!(
                    (got.x as f64 - ez).abs() < 1e-3 * ez.abs().max(1.0),
                    "({x},{y}) z {} vs {ez}",
                    got.x
                );
                assert!(
                    (got.y as f64 - ex).abs() < 1e-3 * ez.abs().max(1.0),
                    "({x},{y}) x {} vs {ex}",
                    got.y
                );
            }
        }
    }
    assert!(
        covered > min_pixels,
        "the visible part is substantial ({covered} pixels)"
    );
}

/// NaN and infinite positions drop their primitives without panicking; other primitives of
/// the same draw are unaffected.
#[test]
fn non_finite_vertices_draw_nothing() {
    let device = device();
    let good = px_tris(&[[[4.0, 4.0], [40.0, 4.0], [4.0, 40.0]]], W, H, Vec4::ONE);
    let mut reference = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
    device
        .draw(
            &mut RenderTargets::new().color(&mut reference),
            &counting_pipeline(),
            &Pass,
            &Solid(ONE_UNIT),
            &Draw::new(&good),
        )
        .unwrap();
    let reference = r8(&reference);
    assert!(reference.contains(&1));

    let bad_values = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    for &bad in &bad_values {
        for comp in 0..4 {
            for vi in 0..3 {
                let mut tri = px_tris(
                    &[[[10.0, 50.0], [60.0, 50.0], [60.0, 10.0]]],
                    W,
                    H,
                    Vec4::ONE,
                );
                tri[vi].pos[comp] = bad;
                let mut verts = tri.clone();
                verts.extend_from_slice(&good);
                let mut ct = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
                let r = device.draw(
                    &mut RenderTargets::new().color(&mut ct),
                    &counting_pipeline(),
                    &Pass,
                    &Solid(ONE_UNIT),
                    &Draw::new(&verts),
                );
                assert!(r.is_ok(), "{bad} at vertex {vi} component {comp}: {r:?}");
                assert_eq!(r8(&ct), reference, "{bad} at vertex {vi} component {comp}");

                // Lines and points with the bad vertex draw nothing either.
                for topo in [Topology::LineList, Topology::PointList] {
                    let mut p = counting_pipeline();
                    p.topology = topo;
                    let v = [tri[vi], tri[vi]];
                    let mut ct = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
                    let r = device
                        .draw(
                            &mut RenderTargets::new().color(&mut ct),
                            &p,
                            &Pass,
                            &Solid(ONE_UNIT),
                            &Draw::new(&v),
                        )
                        .unwrap();
                    assert_eq!(r.raster.fragments_covered, 0, "{topo:?} {bad}");
                }
            }
        }
    }
}

/// With depth clamping, geometry before the near plane is not clipped but clamped to the
/// depth range; with the OpenGL convention, z in [-w, w] is kept and mapped to [0, 1].
#[test]
fn depth_clamp_and_clip_depth_conventions() {
    let device = device();
    for (z, clamp, gl, want) in [
        (-0.5f32, false, false, None),
        (-0.5, true, false, Some(0.0f32)),
        (1.5, true, false, Some(1.0)),
        (1.5, false, false, None),
        (-0.5, false, true, Some(0.25)),
        (-1.5, false, true, None),
        (0.5, false, true, Some(0.75)),
    ] {
        let mut p = Pipeline::default();
        p.raster.depth_clamp = clamp;
        if gl {
            p.raster.clip_depth = ClipDepth::NegativeOneToOne;
        }
        p.depth_stencil.depth_write = true;
        let verts = fullscreen(z, Vec4::ONE);
        let mut ct = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
        let mut ds = DepthStencilTarget::new(W, H, DepthFormat::D32Float).unwrap();
        ds.clear_depth(0.9);
        let st = device
            .draw(
                &mut RenderTargets::new().color(&mut ct).depth(&mut ds),
                &p,
                &Pass,
                &Solid(Vec4::ONE),
                &Draw::new(&verts),
            )
            .unwrap();
        match want {
            None => assert_eq!(
                st.raster.fragments_written, 0,
                "z {z} clamp {clamp} gl {gl}"
            ),
            Some(d) => {
                assert_eq!(
                    st.raster.fragments_written,
                    (W * H) as u64,
                    "z {z} clamp {clamp} gl {gl}"
                );
                assert!(
                    ds.read_depth().iter().all(|&v| v == d),
                    "z {z}: depth {}",
                    ds.depth(0, 0)
                );
            }
        }
    }
}

/// Finite clip coordinates far beyond 1e6 still describe a triangle that covers the screen.
#[test]
fn enormous_finite_triangles_fill_the_screen() {
    for big in [1.0e10f32, 1.0e20, 1.0e30, 1.0e38] {
        let verts = [
            Vert {
                pos: Vec4::new(-big, -big, 0.5, 1.0),
                attr: Vec4::ONE,
            },
            Vert {
                pos: Vec4::new(big, -big, 0.5, 1.0),
                attr: Vec4::ONE,
            },
            Vert {
                pos: Vec4::new(0.0, big, 0.5, 1.0),
                attr: Vec4::ONE,
            },
        ];
        let mut ct = ColorTarget::new(W, H, ColorFormat::R8Unorm).unwrap();
        device()
            .draw(
                &mut RenderTargets::new().color(&mut ct),
                &counting_pipeline(),
                &Pass,
                &Solid(ONE_UNIT),
                &Draw::new(&verts),
            )
            .unwrap();
        let once = r8(&ct).iter().filter(|&&c| c == 1).count();
        assert_eq!(
            once,
            (W * H) as usize,
            "clip coordinates {big}: pixels hit once"
        );
    }
}

/// `FillRule::BottomLeft` (OpenGL's lower-left origin seen in the image): centres on left
/// edges and on horizontal edges *below* the interior are inside; meshes stay watertight.
#[test]
fn bottom_left_fill_rule() {
    let mut p = Pipeline::default();
    p.raster.fill_rule = FillRule::BottomLeft;
    let counts = hit_counts(W, H, &px_rect(10.5, 5.5, 20.5, 15.5), &p);
    for y in 0..H {
        for x in 0..W {
            let want = (10..20).contains(&x) && (6..16).contains(&y);
            assert_eq!(
                counts[(y * W + x) as usize],
                want as u8,
                "rect pixel ({x}, {y})"
            );
        }
    }
    let mut rng = Rng::new(11);
    for i in 0..200 {
        let mut pt = || {
            let x = (rng.below(W * 2 + 16) as f32 - 8.0) * 0.5;
            let y = (rng.below(H * 2 + 16) as f32 - 8.0) * 0.5;
            [x, y]
        };
        let t = [pt(), pt(), pt()];
        let counts = hit_counts(W, H, &[t], &p);
        let s = [snap(t[0]), snap(t[1]), snap(t[2])];
        for y in 0..H {
            for x in 0..W {
                let want = reference_covers_with(s, x as i64, y as i64, FillRule::BottomLeft);
                assert_eq!(
                    counts[(y * W + x) as usize],
                    want as u8,
                    "triangle {i} {t:?} ({x}, {y})"
                );
            }
        }
    }
    // Two triangles sharing edges through many centres: still exactly once.
    let q = [[0.5f32, 0.5], [63.5, 0.5], [63.5, 63.5], [0.5, 63.5]];
    let counts = hit_counts(W, H, &[[q[0], q[1], q[2]], [q[0], q[2], q[3]]], &p);
    assert!(counts.iter().all(|&c| c <= 1));
    assert_eq!(counts.iter().filter(|&&c| c == 1).count(), 63 * 63);
}

/// Triangles within 2x2 pixel centres, many of which cover no centre (slivers, and triangles
/// between centres), the rest one to four: each covers exactly the reference's centres under
/// both fill rules, and writes one fragment for each.
#[test]
fn small_triangles_cover_exactly_their_centres() {
    const S: u32 = 16;
    let mut rng = Rng::new(23);
    let mut seen = [0u32; 2];
    for i in 0..600 {
        // Vertices in [6.5, 8.5) on both axes, on the sub-pixel grid, so that the box of
        // pixel centres a triangle can cover is at most 2x2 (centres 6.5 and 7.5); every
        // few triangles on pixel centres or half-pixel positions, where the fill rule
        // decides.
        let mut pt = || {
            let mut c = [0.0f32; 2];
            for c in c.iter_mut() {
                *c = 6.5 + rng.below(2 * 256) as f32 / 256.0;
                match i % 4 {
                    0 => *c = (*c - 0.5).floor() + 0.5,
                    1 => *c = (*c * 2.0).floor() / 2.0,
                    _ => {}
                }
            }
            c
        };
        let t = [pt(), pt(), pt()];
        let s = [snap(t[0]), snap(t[1]), snap(t[2])];
        for rule in [FillRule::TopLeft, FillRule::BottomLeft] {
            let mut p = counting_pipeline();
            p.raster.fill_rule = rule;
            let mut ct = ColorTarget::new(S, S, ColorFormat::R8Unorm).unwrap();
            let st = draw_px(
                &device(),
                &mut RenderTargets::new().color(&mut ct),
                &p,
                &[t],
                ONE_UNIT,
            );
            let counts = r8(&ct);
            let mut covered = 0;
            for y in 0..S {
                for x in 0..S {
                    let want = reference_covers_with(s, x as i64, y as i64, rule);
                    covered += want as u64;
                    assert_eq!(
                        counts[(y * S + x) as usize],
                        want as u8,
                        "triangle {i} {t:?} {rule:?} pixel ({x}, {y})"
                    );
                }
            }
            assert_eq!(
                st.raster.fragments_written, covered,
                "triangle {i} {t:?} {rule:?}"
            );
            seen[(covered > 0) as usize] += 1;
        }
    }
    // Both kinds occur often enough for the test to mean something.
    assert!(seen.iter().all(|&n| n > 100), "empty / covering: {seen:?}");
}
