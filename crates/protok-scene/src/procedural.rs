//! Procedural meshes: the usual primitives, height-map terrain and the Utah teapot.
//!
//! Every mesh comes with positions, unit normals, uvs and tangents (see
//! [`Mesh::compute_tangents`]), y up, and triangles counter-clockwise seen from outside, so
//! protok's default `FrontFace::Ccw` with back-face culling keeps the outside.
//!
//! Texture coordinates put `v = 0` at the top of the image (protok's row 0), so an image
//! appears upright on a face seen from outside with `+y` up. Round shapes share one
//! convention for the angle around the y axis: `u = 0` (the seam) faces `-z`, `u = 0.5`
//! faces `+z`, and `u` grows to the right seen from outside.
use crate::mesh::Mesh;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::f32::consts::{PI, TAU};

#[path = "teapot_data.rs"]
mod teapot_data;

/// The direction around the y axis at `u` in [0, 1]: `-z` at 0, `-x` at 0.25, `+z` at 0.5.
fn around(u: f32) -> Vec3 {
    let (s, c) = (u * TAU).sin_cos();
    Vec3::new(-s, 0.0, -c)
}

/// Triangles of a grid of `(rows + 1) x (cols + 1)` vertices, row-major from `base`, whose
/// columns run right and rows run down seen from outside.
fn grid_indices(indices: &mut Vec<u32>, base: u32, rows: u32, cols: u32) {
    let stride = cols + 1;
    for r in 0..rows {
        for c in 0..cols {
            let a = base + r * stride + c;
            let (b, d) = (a + 1, a + stride);
            let e = d + 1;
            indices.extend_from_slice(&[a, d, e, a, e, b]);
        }
    }
}

fn finish(mut mesh: Mesh) -> Mesh {
    mesh.compute_tangents();
    debug_assert_eq!(mesh.validate(), Ok(()));
    mesh
}

/// A square in the xz plane at y = 0, facing `+y`, `size` on a side, centred on the origin,
/// split into `subdivisions` x `subdivisions` cells (at least 1): `(n + 1)^2` vertices and
/// `2 n^2` triangles. `u` runs along `+x` and `v` along `+z`, both over [0, 1].
pub fn plane(size: f32, subdivisions: u32) -> Mesh {
    let n = subdivisions.max(1);
    let mut m = Mesh::new();
    for r in 0..=n {
        for c in 0..=n {
            let uv = Vec2::new(c as f32 / n as f32, r as f32 / n as f32);
            m.positions
                .push(Vec3::new((uv.x - 0.5) * size, 0.0, (uv.y - 0.5) * size));
            m.normals.push(Vec3::Y);
            m.uvs.push(uv);
        }
    }
    grid_indices(&mut m.indices, 0, n, n);
    finish(m)
}

/// An axis-aligned cube `size` on a side centred on the origin: 24 vertices (4 a face, with
/// the face's normal) and 12 triangles. Each face carries the whole [0, 1] uv square,
/// upright seen from outside (the top face with `-z` up, the bottom one with `+z` up).
pub fn cube(size: f32) -> Mesh {
    let h = 0.5 * size;
    // (normal, right, up) seen from outside: right x up = normal.
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    let mut m = Mesh::new();
    for (n, right, up) in faces {
        let base = m.positions.len() as u32;
        for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.positions.push((n + right * s + up * t) * h);
            m.normals.push(n);
            m.uvs.push(Vec2::new(0.5 * (s + 1.0), 0.5 * (1.0 - t)));
        }
        m.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    finish(m)
}

/// A latitude-longitude sphere centred on the origin: `stacks` bands from pole to pole (at
/// least 2) and `slices` around (at least 3). The seam is duplicated and each pole has one
/// vertex per slice (at the middle of its cell's longitude), so it has
/// `(stacks - 1) (slices + 1) + 2 slices` vertices and `2 slices (stacks - 1)` triangles.
/// `v` runs from the north pole (`+y`, `v = 0`) to the south pole.
pub fn uv_sphere(radius: f32, stacks: u32, slices: u32) -> Mesh {
    let (stacks, slices) = (stacks.max(2), slices.max(3));
    let mut m = Mesh::new();
    let mut vertex = |u: f32, v: f32| {
        let (st, ct) = (v * PI).sin_cos();
        let n = if v == 0.0 {
            Vec3::Y
        } else if v == 1.0 {
            Vec3::NEG_Y
        } else {
            around(u) * st + Vec3::Y * ct
        };
        m.positions.push(n * radius);
        m.normals.push(n);
        m.uvs.push(Vec2::new(u, v));
    };
    for j in 0..slices {
        vertex((j as f32 + 0.5) / slices as f32, 0.0);
    }
    for i in 1..stacks {
        for j in 0..=slices {
            vertex(j as f32 / slices as f32, i as f32 / stacks as f32);
        }
    }
    for j in 0..slices {
        vertex((j as f32 + 0.5) / slices as f32, 1.0);
    }
    let ring = |i: u32| slices + (i - 1) * (slices + 1);
    let south = ring(stacks);
    for j in 0..slices {
        let r = ring(1) + j;
        m.indices.extend_from_slice(&[j, r, r + 1]);
        let r = ring(stacks - 1) + j;
        m.indices.extend_from_slice(&[r, south + j, r + 1]);
    }
    // The bands between the first and the last ring.
    grid_indices(&mut m.indices, ring(1), stacks - 2, slices);
    finish(m)
}

/// A geodesic sphere: an icosahedron whose triangles are split in four `subdivisions` times,
/// with every vertex pushed onto the sphere: `20 * 4^n` triangles of nearly equal size.
///
/// The uvs are the same longitude-latitude mapping as [`uv_sphere`]'s; vertices on the
/// triangles that cross the seam are duplicated with `u + 1`, and each triangle touching a
/// pole gets its own pole vertex, so there are a few more than the `10 * 4^n + 2` positions
/// of the geodesic sphere.
pub fn ico_sphere(radius: f32, subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut dirs: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    #[rustfmt::skip]
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, dirs: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                dirs.push((dirs[a as usize] + dirs[b as usize]).normalize());
                dirs.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut dirs);
            let bc = midpoint(b, c, &mut dirs);
            let ca = midpoint(c, a, &mut dirs);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }

    // Longitude-latitude uvs, matching `around`: u = 0 at -z, growing towards -x.
    let uv_of = |d: Vec3| {
        let mut u = (-d.x).atan2(-d.z) / TAU;
        if u < 0.0 {
            u += 1.0;
        }
        Vec2::new(u, d.y.clamp(-1.0, 1.0).acos() / PI)
    };
    let is_pole = |d: Vec3| d.x.abs() < 1e-6 && d.z.abs() < 1e-6;
    let mut m = Mesh::new();
    for &d in &dirs {
        m.positions.push(d * radius);
        m.normals.push(d);
        m.uvs.push(uv_of(d));
    }
    let mut wrapped: HashMap<u32, u32> = HashMap::new();
    let mut pole_seen = std::collections::HashSet::new();
    for tri in &tris {
        let mut tri = *tri;
        let us = tri.map(|i| m.uvs[i as usize].x);
        let poles = tri.map(|i| is_pole(dirs[i as usize]));
        // Pole vertices have no longitude of their own: leave them out of the seam test.
        let (lo, hi) = (0..3)
            .filter(|&k| !poles[k])
            .fold((1.0f32, 0.0f32), |(lo, hi), k| {
                (lo.min(us[k]), hi.max(us[k]))
            });
        if hi - lo > 0.5 {
            for k in 0..3 {
                if !poles[k] && us[k] < 0.5 {
                    let i = tri[k];
                    tri[k] = *wrapped.entry(i).or_insert_with(|| {
                        m.positions.push(m.positions[i as usize]);
                        m.normals.push(m.normals[i as usize]);
                        m.uvs.push(m.uvs[i as usize] + Vec2::X);
                        m.positions.len() as u32 - 1
                    });
                }
            }
        }
        for k in 0..3 {
            if poles[k] {
                // A pole has no longitude of its own: give each triangle its own pole vertex
                // at the longitude of the opposite edge's middle (the first one reuses the
                // original vertex).
                let others = [(k + 1) % 3, (k + 2) % 3].map(|o| m.uvs[tri[o] as usize].x);
                let u = 0.5 * (others[0] + others[1]);
                let i = tri[k];
                if pole_seen.insert(i) {
                    m.uvs[i as usize].x = u;
                } else {
                    m.positions.push(m.positions[i as usize]);
                    m.normals.push(m.normals[i as usize]);
                    m.uvs.push(Vec2::new(u, m.uvs[i as usize].y));
                    tri[k] = m.positions.len() as u32 - 1;
                }
            }
        }
        m.indices.extend_from_slice(&tri);
    }
    finish(m)
}

/// A torus around the y axis: the tube's centre circle has radius `major` in the xz plane,
/// the tube radius `minor`. `(major_segments + 1) (minor_segments + 1)` vertices (seams
/// duplicated) and `2 major_segments minor_segments` triangles (at least 3 segments each
/// way). `u` runs around the y axis, `v` around the tube, from the outer equator downwards.
pub fn torus(major: f32, minor: f32, major_segments: u32, minor_segments: u32) -> Mesh {
    let (nu, nv) = (major_segments.max(3), minor_segments.max(3));
    let mut m = Mesh::new();
    for j in 0..=nv {
        let v = j as f32 / nv as f32;
        // Seam vertices repeat the first ones bit for bit (welding by position finds them).
        let (s, c) = ((j % nv) as f32 / nv as f32 * TAU).sin_cos();
        for i in 0..=nu {
            let u = i as f32 / nu as f32;
            let dir = around((i % nu) as f32 / nu as f32);
            let n = dir * c - Vec3::Y * s;
            m.positions.push(dir * major + n * minor);
            m.normals.push(n);
            m.uvs.push(Vec2::new(u, v));
        }
    }
    grid_indices(&mut m.indices, 0, nv, nu);
    finish(m)
}

/// A closed cylinder around the y axis from `y = -height / 2` to `height / 2`, with
/// `segments` sides (at least 3): the side (seam duplicated, `v = 0` at the top) and two
/// caps of a centre and a ring each: `4 segments + 4` vertices and `4 segments` triangles.
/// Cap uvs map the disc onto [0, 1]^2 (`u` along `+x`; `v` along `+z` on the top cap and
/// `-z` on the bottom one, so both read upright from outside).
pub fn cylinder(radius: f32, height: f32, segments: u32) -> Mesh {
    let s = segments.max(3);
    let h = 0.5 * height;
    let mut m = Mesh::new();
    for (row, y) in [h, -h].into_iter().enumerate() {
        for j in 0..=s {
            let u = j as f32 / s as f32;
            let n = around(u);
            m.positions.push(n * radius + Vec3::Y * y);
            m.normals.push(n);
            m.uvs.push(Vec2::new(u, row as f32));
        }
    }
    grid_indices(&mut m.indices, 0, 1, s);
    for (y, n, vz) in [(h, Vec3::Y, 1.0f32), (-h, Vec3::NEG_Y, -1.0)] {
        let centre = m.positions.len() as u32;
        m.positions.push(Vec3::Y * y);
        m.normals.push(n);
        m.uvs.push(Vec2::splat(0.5));
        for j in 0..s {
            let d = around(j as f32 / s as f32);
            m.positions.push(d * radius + Vec3::Y * y);
            m.normals.push(n);
            m.uvs.push(Vec2::new(0.5 + 0.5 * d.x, 0.5 + 0.5 * vz * d.z));
        }
        for j in 0..s {
            let (a, b) = (centre + 1 + j, centre + 1 + (j + 1) % s);
            // The ring turns counter-clockwise seen from +y.
            if y > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    finish(m)
}

/// A terrain grid from a height map of `w` x `h` samples (row-major, row 0 at `-z`): one
/// vertex per sample at height `heights[i] * height_scale`, on square cells, the larger side
/// spanning `size`, centred on the origin. Normals come from the surface's slopes (central
/// differences, one-sided at the borders); `u` runs along `+x` and `v` along `+z` over
/// [0, 1].
///
/// # Panics
/// When `w` or `h` is under 2 or `heights.len() != w * h`.
pub fn terrain(heights: &[f32], w: u32, h: u32, size: f32, height_scale: f32) -> Mesh {
    assert!(w >= 2 && h >= 2, "a terrain needs at least 2x2 samples");
    assert_eq!(
        heights.len(),
        (w * h) as usize,
        "{w}x{h} terrain needs {} heights",
        w * h
    );
    let step = size / (w.max(h) - 1) as f32;
    let (wi, hi) = (w as i64, h as i64);
    let y_at = |c: i64, r: i64| {
        heights[(r.clamp(0, hi - 1) * wi + c.clamp(0, wi - 1)) as usize] * height_scale
    };
    let mut m = Mesh::new();
    for r in 0..hi {
        for c in 0..wi {
            let x = (c as f32 - (w - 1) as f32 * 0.5) * step;
            let z = (r as f32 - (h - 1) as f32 * 0.5) * step;
            m.positions.push(Vec3::new(x, y_at(c, r), z));
            let (c0, c1) = ((c - 1).max(0), (c + 1).min(wi - 1));
            let (r0, r1) = ((r - 1).max(0), (r + 1).min(hi - 1));
            let dx = (y_at(c1, r) - y_at(c0, r)) / ((c1 - c0) as f32 * step);
            let dz = (y_at(c, r1) - y_at(c, r0)) / ((r1 - r0) as f32 * step);
            m.normals.push(Vec3::new(-dx, 1.0, -dz).normalize());
            m.uvs.push(Vec2::new(
                c as f32 / (w - 1) as f32,
                r as f32 / (h - 1) as f32,
            ));
        }
    }
    grid_indices(&mut m.indices, 0, h - 1, w - 1);
    finish(m)
}

/// The cubic Bernstein polynomials at `t` and their derivatives.
fn bernstein(t: f32) -> ([f32; 4], [f32; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * s - 6.0 * t * s,
            6.0 * t * s - 3.0 * t * t,
            3.0 * t * t,
        ],
    )
}

/// A bicubic Bezier patch: the point and its derivatives along `u` (within a row of the
/// control net) and `v` (across the rows).
fn eval_patch(p: &[Vec3; 16], u: f32, v: f32) -> (Vec3, Vec3, Vec3) {
    let (bu, du) = bernstein(u);
    let (bv, dv) = bernstein(v);
    let (mut pos, mut su, mut sv) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    for i in 0..4 {
        for j in 0..4 {
            let c = p[i * 4 + j];
            pos += c * (bv[i] * bu[j]);
            su += c * (bv[i] * du[j]);
            sv += c * (dv[i] * bu[j]);
        }
    }
    (pos, su, sv)
}

/// The Utah teapot: Newell's 32 bicubic Bezier patches (rim, body, handle, spout, lid and
/// bottom), each tessellated into `tessellation` x `tessellation` cells (at least 1).
///
/// In its classic units, y up: it stands on `y = 0`, the lid's knob reaches `y = 3.15`, the
/// body's widest radius is 2, the spout points to `+x` and the handle to `-x`. Normals come
/// from the patch derivatives (near the degenerate poles of the lid and bottom, from a
/// nearby sample). Each patch carries its own [0, 1] uv square; triangles that collapse at
/// the poles are left out (and the one pole vertex of each such patch that no triangle then
/// uses), so for `t >= 2` there are `32 (t + 1)^2 - 8` vertices and `64 t^2 - 8 t`
/// triangles. (At `t = 1` the spout's end patches collapse to lines and are left out too.) The surface is not closed: the lid sits loose in the rim, and the
/// handle and spout pierce the body.
pub fn teapot(tessellation: u32) -> Mesh {
    let t = tessellation.max(1);
    let mut m = Mesh::new();
    // Degenerate samples fall back to a parameter this far inside the patch.
    let nudge = 1e-3;
    for patch in &teapot_data::PATCHES {
        // z-up to y-up: (x, y, z) -> (x, z, -y), a rotation, so orientation is kept.
        let p: [Vec3; 16] = std::array::from_fn(|k| {
            let [x, y, z] = teapot_data::VERTICES[patch[k] as usize];
            Vec3::new(x, z, -y)
        });
        let base = m.positions.len() as u32;
        for r in 0..=t {
            for c in 0..=t {
                let uv = Vec2::new(c as f32 / t as f32, r as f32 / t as f32);
                // The patches' own u runs leftwards seen from outside: flip it so the uvs
                // read upright and the grid's triangles face out.
                let (u, v) = (1.0 - uv.x, uv.y);
                let (pos, su, sv) = eval_patch(&p, u, v);
                let scale = su.length_squared().max(sv.length_squared()).max(1e-12);
                let mut n = su.cross(sv);
                if n.length_squared() <= 1e-10 * scale {
                    // A pole (a collapsed row of the net): take the normal just inside.
                    let candidates = [
                        (u, v + nudge),
                        (u, v - nudge),
                        (u + nudge, v),
                        (u - nudge, v),
                    ];
                    n = candidates
                        .iter()
                        .filter(|(a, b)| (0.0..=1.0).contains(a) && (0.0..=1.0).contains(b))
                        .map(|&(a, b)| {
                            let (_, su, sv) = eval_patch(&p, a, b);
                            su.cross(sv)
                        })
                        .find(|n| n.length_squared() > 0.0)
                        .unwrap_or(Vec3::Y);
                }
                m.positions.push(pos);
                m.normals.push(n.normalize_or(Vec3::Y));
                m.uvs.push(uv);
            }
        }
        let mut idx = Vec::new();
        grid_indices(&mut idx, base, t, t);
        for tri in idx.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
            let (e1, e2) = (b - a, c - a);
            let area2 = e1.cross(e2).length_squared();
            let edges = e1.length_squared().max(e2.length_squared());
            if area2 > 1e-10 * edges * edges {
                m.indices.extend_from_slice(tri);
            }
        }
    }
    // The collapsed triangles leave one pole vertex of each pole patch unused.
    m.remove_unused_vertices();
    finish(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bernstein_derivatives_match_differences() {
        let h = 1e-3;
        for t in [0.1f32, 0.5, 0.9] {
            let (b0, _) = bernstein(t - h);
            let (b1, _) = bernstein(t + h);
            let (b, d) = bernstein(t);
            assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            for k in 0..4 {
                assert!(((b1[k] - b0[k]) / (2.0 * h) - d[k]).abs() < 1e-2);
            }
        }
    }

    #[test]
    fn teapot_data_is_the_classic_set() {
        assert_eq!(teapot_data::VERTICES.len(), 306);
        assert_eq!(teapot_data::PATCHES.len(), 32);
        assert!(teapot_data::PATCHES
            .iter()
            .flatten()
            .all(|&i| (i as usize) < 306));
    }
}
