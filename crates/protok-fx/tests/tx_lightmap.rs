//! Light mapping: the baker's direct term against the analytic sun, its shadows against an
//! independent box test, the bounce's colour bleeding, determinism across thread counts, and
//! the effect: a light-mapped surface equals the baked value times the albedo.
use protok::glam::{Mat4, Vec2, Vec3};
use protok::*;
use protok_fx::texturing::lightmap::*;
use protok_fx::texturing::{linear_to_srgb, view_projection};
use std::sync::OnceLock;

/// The room and its default bake, shared by the tests (baked once).
fn baked() -> &'static (Room, LightMap) {
    static BAKED: OnceLock<(Room, LightMap)> = OnceLock::new();
    BAKED.get_or_init(|| {
        let room = Room::new().unwrap();
        let t = std::time::Instant::now();
        let map = bake(&Device::new(2).unwrap(), &room, &BakeSettings::default()).unwrap();
        eprintln!(
            "bake: {} texels, {} rays, {:.3} s",
            map.texels,
            map.rays,
            t.elapsed().as_secs_f64()
        );
        (room, map)
    })
}

/// The floor: face 0, the square y = 0, x and z in [-2, 2].
const FLOOR: usize = 0;

/// The texel (column, row) of the floor chart nearest `(x, z)`, and its centre's world point,
/// from the floor's parametrisation (s along +x from x = -2, t along -z from z = 2).
fn floor_texel(room: &Room, col: u32, row: u32) -> Vec3 {
    let c = room.faces[FLOOR].chart;
    let s = (col as f32 + 0.5 - c.x as f32) / c.width as f32;
    let t = (row as f32 + 0.5 - c.y as f32) / c.height as f32;
    Vec3::new(-2.0 + 4.0 * s, 0.0, 2.0 - 4.0 * t)
}

fn texel(map: &Texture, x: u32, y: u32) -> Vec3 {
    map.fetch(0, x, y).truncate()
}

/// Whether the ray `o + t d` (t > 0) passes through the box `[lo, hi]` (slab test).
fn ray_hits_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        let inv = 1.0 / d[a];
        let (mut ta, mut tb) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
    }
    t0 <= t1
}

/// Floor texels classified by independent geometry: `Some(true)` where the sun ray from the
/// texel centre certainly passes every box and clears the right wall (x = 2) above its top,
/// `Some(false)` where it certainly passes through a box, `None` near the boundaries.
fn classify(room: &Room, p: Vec3) -> Option<bool> {
    let l = room.sun.to_light;
    let margin = Vec3::splat(0.08);
    let through = |grow: Vec3| {
        room.boxes
            .iter()
            .any(|&(lo, hi)| ray_hits_box(p, l, lo - grow, hi + grow))
    };
    if through(-margin) {
        return Some(false);
    }
    // The sun is toward +x: the ray crosses the right wall's plane at this height.
    let y_at_wall = (2.0 - p.x) / l.x * l.y;
    let z_at_wall = p.z + (2.0 - p.x) / l.x * l.z;
    let clears_wall = y_at_wall > WALL_HEIGHT + 0.08 || z_at_wall > 2.08;
    if !through(margin) && clears_wall {
        return Some(true);
    }
    if y_at_wall < WALL_HEIGHT - 0.08 && z_at_wall < 1.92 {
        return Some(false);
    }
    None
}

#[test]
fn direct_light_is_n_dot_l_times_the_sun_and_zero_in_shadows() {
    let (room, map) = baked();
    let c = room.faces[FLOOR].chart;
    let l = room.sun.to_light;
    // Floor normal +y: max(N·L, 0) E = L.y E.
    let expected = room.sun.irradiance * l.y.max(0.0);
    let (mut lit, mut shadowed) = (0, 0);
    for row in c.y..c.y + c.height {
        for col in c.x..c.x + c.width {
            let p = floor_texel(room, col, row);
            let got = texel(&map.direct, col, row);
            match classify(room, p) {
                Some(true) => {
                    lit += 1;
                    let err = (got - expected).abs().max_element() / expected.max_element();
                    assert!(
                        err < 1e-4,
                        "lit floor texel ({col}, {row}) at {p}: {got} vs {expected}"
                    );
                }
                Some(false) => {
                    shadowed += 1;
                    assert_eq!(
                        got,
                        Vec3::ZERO,
                        "shadowed floor texel ({col}, {row}) at {p}"
                    );
                }
                None => {}
            }
        }
    }
    assert!(
        lit > 1500 && shadowed > 400,
        "{lit} lit, {shadowed} shadowed texels tested"
    );
    // A point whose sun ray passes through the middle of the box's upper half.
    let (lo, hi) = room.boxes[0];
    let mid = Vec3::new((lo.x + hi.x) / 2.0, 0.9 * hi.y, (lo.z + hi.z) / 2.0);
    let p = mid - l * (mid.y / l.y);
    assert!(
        p.x < lo.x || p.z < lo.z,
        "the shadow point is outside the box's footprint"
    );
    let col = c.x + ((p.x + 2.0) / 4.0 * c.width as f32) as u32;
    let row = c.y + ((2.0 - p.z) / 4.0 * c.height as f32) as u32;
    assert_eq!(texel(&map.direct, col, row), Vec3::ZERO);
    // Walls: the left one faces the sun (N = +x), the right one faces away.
    let left = room.faces[2].chart;
    let e = texel(
        &map.direct,
        left.x + left.width / 2,
        left.y + left.height - 2,
    );
    assert!(
        (e - room.sun.irradiance * l.x).abs().max_element() < 1e-4,
        "{e}"
    );
    let right = room.faces[3].chart;
    assert_eq!(
        texel(
            &map.direct,
            right.x + right.width / 2,
            right.y + right.height / 2
        ),
        Vec3::ZERO
    );
}

#[test]
fn the_bounce_lights_the_shadows_and_bleeds_the_walls_colour() {
    let (room, map) = baked();
    let (w, h) = (map.width, map.height);
    for y in 0..h {
        for x in 0..w {
            let v = texel(&map.indirect, x, y);
            assert!(v.is_finite() && v.min_element() >= 0.0, "({x}, {y}): {v}");
            // One bounce cannot bring more than the brightest albedo times the sun.
            assert!(
                v.max_element() <= room.sun.irradiance.max_element(),
                "({x}, {y}): {v}"
            );
        }
    }
    let c = room.faces[FLOOR].chart;
    let at = |x: f32, z: f32| {
        let col = c.x + ((x + 2.0) / 4.0 * c.width as f32) as u32;
        let row = c.y + ((2.0 - z) / 4.0 * c.height as f32) as u32;
        (floor_texel(room, col, row), col, row)
    };
    // In the box's shadow, 0.3 from the lit red wall: no direct light, red indirect light.
    let (p, col, row) = at(-1.7, -0.6);
    assert_eq!(classify(room, p), Some(false));
    assert_eq!(texel(&map.direct, col, row), Vec3::ZERO);
    let red = texel(&map.indirect, col, row);
    assert!(red.x > 0.05, "indirect light in the shadow: {red}");
    let red_tint = room.faces[2].tint;
    assert!(
        red.x > 2.0 * red.y && red.x > 2.0 * red.z,
        "the red wall's bounce is red: {red} (wall albedo {red_tint})"
    );
    // In the right wall's shadow, by the unlit green wall: lit by the white floor and
    // back wall and the far red wall, much less red.
    let (p, col, row) = at(1.8, 0.8);
    assert_eq!(classify(room, p), Some(false));
    let neutral = texel(&map.indirect, col, row);
    assert!(neutral.max_element() > 0.02, "{neutral}");
    assert!(
        neutral.x / neutral.y < 0.6 * red.x / red.y,
        "{neutral} vs {red}: the bleeding follows the nearby wall"
    );
    // The total is the sum.
    for (x, y) in [(col, row), (c.x + 5, c.y + 7), (40, 90)] {
        let sum = texel(&map.direct, x, y) + texel(&map.indirect, x, y);
        assert!((texel(&map.total, x, y) - sum).abs().max_element() < 1e-6);
    }
}

#[test]
fn the_bake_is_bit_identical_for_any_thread_count() {
    let room = Room::new().unwrap();
    let settings = BakeSettings { rays: 16 };
    let a = bake(&Device::new(1).unwrap(), &room, &settings).unwrap();
    let b = bake(&Device::new(2).unwrap(), &room, &settings).unwrap();
    let c = bake(&Device::new(3).unwrap(), &room, &settings).unwrap();
    for m in [&b, &c] {
        assert_eq!(a.covered, m.covered);
        for (x, y) in [
            (&a.direct, &m.direct),
            (&a.indirect, &m.indirect),
            (&a.total, &m.total),
        ] {
            assert!(x.mip_levels()[0].data == y.mip_levels()[0].data);
        }
    }
    assert!(a.indirect.mip_levels()[0].data.iter().any(|&b| b != 0));
}

/// Linear albedo of the floor at `uv0` times the bilinear light map at `uv1`, computed from
/// the floor's parametrisation for the ray through the window point (x, y).
fn expected_floor_color(
    room: &Room,
    map: &Texture,
    vp: Mat4,
    size: (u32, u32),
    x: f32,
    y: f32,
) -> Vec3 {
    let inv = vp.inverse();
    let ndc = Vec2::new(2.0 * x / size.0 as f32 - 1.0, 1.0 - 2.0 * y / size.1 as f32);
    let near = inv.project_point3(ndc.extend(0.0));
    let far = inv.project_point3(ndc.extend(1.0));
    let d = far - near;
    let hit = near + d * (-near.y / d.y);
    let floor = &room.faces[FLOOR];
    let (s, t) = ((hit.x + 2.0) / 4.0, (2.0 - hit.z) / 4.0);
    assert!(
        (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t),
        "{hit}"
    );
    let uv0 = Vec2::new(s * 4.0, t * 4.0) / floor.tile;
    let c = floor.chart;
    let uv1 = Vec2::new(
        (c.x as f32 + s * c.width as f32) / room.atlas.0 as f32,
        (c.y as f32 + t * c.height as f32) / room.atlas.1 as f32,
    );
    let albedo = floor.tint
        * room
            .albedo_sampler
            .sample_level(&room.albedo_texture, uv0, 0.0)
            .truncate();
    let light = LightMap::SAMPLER.sample_level(map, uv1, 0.0).truncate();
    albedo * light
}

/// The range of [`expected_floor_color`] over points within 0.1 pixel of the centre of
/// pixel (px, py) (the rasterizer snaps vertices to a sub-pixel grid), per channel.
fn expected_floor_pixel(
    room: &Room,
    map: &Texture,
    vp: Mat4,
    size: (u32, u32),
    px: u32,
    py: u32,
) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for dy in [-0.1, 0.0, 0.1] {
        for dx in [-0.1, 0.0, 0.1] {
            let (x, y) = (px as f32 + 0.5 + dx, py as f32 + 0.5 + dy);
            let c = expected_floor_color(room, map, vp, size, x, y);
            lo = lo.min(c);
            hi = hi.max(c);
        }
    }
    (lo, hi)
}

/// The pixel a world point projects to.
fn pixel_of(vp: Mat4, p: Vec3, size: (u32, u32)) -> (u32, u32) {
    let c = vp.project_point3(p);
    (
        ((c.x + 1.0) / 2.0 * size.0 as f32) as u32,
        ((1.0 - c.y) / 2.0 * size.1 as f32) as u32,
    )
}

#[test]
fn a_light_mapped_surface_equals_the_baked_value_times_albedo() {
    let (room, map) = baked();
    let device = Device::new(2).unwrap();
    let size = (192u32, 128u32);
    let vp = view_projection(EYE, LOOK_AT, size.0, size.1);
    let mut color = ColorTarget::new(size.0, size.1, ColorFormat::Rgba32Float).unwrap();
    let mut depth = DepthStencilTarget::new(size.0, size.1, DepthFormat::D32Float).unwrap();
    depth.clear_depth(1.0);
    render(
        &device,
        room,
        &map.total,
        vp,
        &mut RenderTargets::new().color(&mut color).depth(&mut depth),
    )
    .unwrap();
    let frame = protok_fx::texturing::render_demo("lightmap", &device, size.0, size.1).unwrap();
    // Floor points in front of the box and pillar: lit, in the right wall's shadow, by the
    // red wall.
    let points = [
        Vec3::new(0.3, 0.0, 1.2),
        Vec3::new(1.75, 0.0, 0.6),
        Vec3::new(-1.8, 0.0, 1.0),
        Vec3::new(-0.5, 0.0, 1.5),
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::new(-0.9, 0.0, 0.6),
    ];
    for p in points {
        let (px, py) = pixel_of(vp, p, size);
        let (lo, hi) = expected_floor_pixel(room, &map.total, vp, size, px, py);
        let slack = 1e-3 * hi.max_element().max(0.1);
        let got = color.pixel(px, py).truncate();
        assert!(
            got.cmpge(lo - slack).all() && got.cmple(hi + slack).all(),
            "pixel ({px}, {py}) of {p}: {got} vs {lo} .. {hi}"
        );
        // The gallery picture is the same, in sRGB RGBA8.
        let srgb = frame.image.read_rgba8();
        let i = (py * size.0 + px) as usize * 4;
        for ch in 0..3 {
            let enc = |v: f32| linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0;
            let g = srgb[i + ch] as f32;
            assert!(
                g >= enc(lo[ch]) - 1.0 && g <= enc(hi[ch]) + 1.0,
                "sRGB pixel ({px}, {py}) channel {ch}: {g} vs {} .. {}",
                enc(lo[ch]),
                enc(hi[ch])
            );
        }
    }
    // Without the bounce the shadows go darker: the light map is what the pixel shows.
    let mut direct = ColorTarget::new(size.0, size.1, ColorFormat::Rgba32Float).unwrap();
    depth.clear_depth(1.0);
    render(
        &device,
        room,
        &map.direct,
        vp,
        &mut RenderTargets::new().color(&mut direct).depth(&mut depth),
    )
    .unwrap();
    let (px, py) = pixel_of(vp, Vec3::new(1.75, 0.0, 0.6), size);
    let (a, b) = (direct.pixel(px, py), color.pixel(px, py));
    assert_eq!(a.truncate(), Vec3::ZERO);
    assert!(b.truncate().min_element() > 0.0, "{b}");
}
