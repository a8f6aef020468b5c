//! Light mapping: diffuse lighting precomputed by a baker into a light map on the second
//! u,v set, and the real-time effect that applies it.
//!
//! The scene is a small built-in [`Room`]: a floor, three walls (red on the left, white at
//! the back, green on the right; open toward the camera and the sky), a box and a pillar.
//! Every face is a planar parallelogram with an albedo (a tint times a tiled texture on u,v
//! set 0) and its own rectangle (a [`Chart`]) of the light-map atlas on u,v set 1, with a
//! gutter of [`GUTTER`] texels around it.
//!
//! The baker, [`bake`], works as GPU bakers do:
//!
//! 1. **Texels to surface points.** The room is drawn by protok in light-map space: a
//!    vertex program ([`ChartVs`]) outputs u,v set 1 as the clip position, a fragment
//!    program ([`ChartFs`]) writes each covered texel's world position and face into two
//!    `Rgba32Float` targets.
//! 2. **Direct light.** For every covered texel: `E_direct = max(N·L, 0) E_sun V`, with the
//!    visibility `V` from a shadow ray toward the sun against the room's triangles (a
//!    brute-force Möller–Trumbore intersector; the room has a few dozen triangles).
//! 3. **One bounce.** For every covered texel, `N` cosine-weighted hemisphere rays
//!    (stratified, jittered by a fixed integer hash of texel and ray index, so every bake is
//!    bit-identical whatever the thread count). A ray that hits the front of a face brings
//!    the radiance `L = albedo/π · E_direct` leaving the hit point; with cosine-weighted
//!    sampling (pdf `cos θ / π`) the irradiance estimate is
//!    `E_indirect = π/N Σ L_i = 1/N Σ albedo(hit) E_direct(hit)`. `E_direct(hit)` is read
//!    bilinearly from the direct light map at the hit's u,v set 1. Rays that leave the room
//!    (the sky) or hit the back of a face bring nothing.
//! 4. **Dilation.** Each map is grown [`GUTTER`] texels into the gutters around its charts
//!    (each empty texel takes the mean of its filled neighbours, ring by ring), so bilinear
//!    sampling at a chart's edge never blends in black.
//!
//! The real-time effect, [`LightMappedFs`], is then a texture lookup: `albedo(uv0) ×
//! lightmap(uv1)` (plus an optional constant ambient term, off by default).
//!
//! ```
//! use protok::Device;
//! use protok_fx::texturing::lightmap::{bake, BakeSettings, Room};
//! let room = Room::new().unwrap();
//! let map = bake(&Device::new(0).unwrap(), &room, &BakeSettings { rays: 4 }).unwrap();
//! assert!(map.texels > 0 && map.width == room.atlas.0);
//! ```
//!
//! Stage: application (the bake: a pass of protok in light-map space and ray tracing on the
//! CPU) and the fragment stage (the effect).
use super::{frame_targets, object_vs, view_projection, Picture, TechniqueFrame};
use crate::{Error, Result};
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_scene::render::{StdVaryings, StdVertex};

/// Width and height of the light-map atlas, in texels.
pub const ATLAS: (u32, u32) = (256, 128);
/// Light-map texels per world unit along each side of a face.
pub const TEXELS_PER_UNIT: f32 = 16.0;
/// Empty texels kept around every chart (and filled by dilation).
pub const GUTTER: u32 = 2;
/// Height of the room's walls.
pub const WALL_HEIGHT: f32 = 1.8;
/// Where the demonstration's camera stands.
pub const EYE: Vec3 = Vec3::new(0.0, 2.7, 5.4);
/// Where the demonstration's camera looks.
pub const LOOK_AT: Vec3 = Vec3::new(0.0, 0.45, -0.4);

/// A rectangle of the atlas, in texels: columns `x .. x + width`, rows `y .. y + height`
/// (row 0 at v = 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Chart {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// A planar face of the room: the parallelogram `origin + s edge_s + t edge_t`,
/// `s, t ∈ [0, 1]`, seen from the side of `edge_s × edge_t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Corner at `s = t = 0`.
    pub origin: Vec3,
    /// Edge along `s`.
    pub edge_s: Vec3,
    /// Edge along `t`.
    pub edge_t: Vec3,
    /// Tint (linear), multiplied by the albedo texture.
    pub tint: Vec3,
    /// World units per repetition of the albedo texture (u,v set 0).
    pub tile: f32,
    /// The face's rectangle of the light-map atlas (u,v set 1).
    pub chart: Chart,
}

impl Face {
    /// The unit normal of the visible side.
    pub fn normal(&self) -> Vec3 {
        self.edge_s.cross(self.edge_t).normalize_or(Vec3::Y)
    }
    /// The world point at `(s, t)`.
    pub fn point(&self, s: f32, t: f32) -> Vec3 {
        self.origin + self.edge_s * s + self.edge_t * t
    }
    /// U,v set 0 at `(s, t)`: world distances along the edges over the tile size.
    pub fn uv0(&self, s: f32, t: f32) -> Vec2 {
        Vec2::new(s * self.edge_s.length(), t * self.edge_t.length()) / self.tile
    }
    /// U,v set 1 at `(s, t)` in an atlas of `atlas` texels: the chart's rectangle.
    pub fn uv1(&self, s: f32, t: f32, atlas: (u32, u32)) -> Vec2 {
        let c = self.chart;
        Vec2::new(
            (c.x as f32 + s * c.width as f32) / atlas.0 as f32,
            (c.y as f32 + t * c.height as f32) / atlas.1 as f32,
        )
    }
}

/// A directional light: the irradiance it gives a surface facing it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction toward the light.
    pub to_light: Vec3,
    /// Irradiance on a surface facing the light (linear RGB).
    pub irradiance: Vec3,
}

/// One triangle of the room, ready for ray tests.
#[derive(Clone, Copy, Debug)]
struct Triangle {
    p0: Vec3,
    e1: Vec3,
    e2: Vec3,
    face: usize,
    /// (s, t) of the face at the three corners.
    st: [Vec2; 3],
}

/// A ray's nearest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f32,
    /// Index of the face hit in [`Room::faces`].
    pub face: usize,
    /// The face's `(s, t)` at the hit.
    pub st: Vec2,
}

/// The built-in scene: faces, their albedo texture, the sun, and the triangles drawn and
/// traced.
pub struct Room {
    /// The faces: floor, back, left (red) and right (green) walls, then the box's and the
    /// pillar's sides and tops.
    pub faces: Vec<Face>,
    /// The boxes standing on the floor, as (min corner, max corner).
    pub boxes: Vec<(Vec3, Vec3)>,
    /// Atlas size in texels.
    pub atlas: (u32, u32),
    /// The albedo texture (sRGB RGBA8, tiled on u,v set 0), times each face's tint.
    pub albedo_texture: Texture,
    /// How the albedo texture is sampled (bilinear, repeat, no mipmaps).
    pub albedo_sampler: Sampler,
    /// The sun.
    pub sun: DirectionalLight,
    /// The mesh: four vertices and two triangles per face, faces in order.
    pub mesh: super::MeshBuffers,
    triangles: Vec<Triangle>,
}

/// The five visible faces of an axis-aligned box (four sides and the top), normals outward.
fn box_faces(min: Vec3, max: Vec3, tint: Vec3) -> Vec<Face> {
    let d = max - min;
    let face = |origin, edge_s, edge_t| Face {
        origin,
        edge_s,
        edge_t,
        tint,
        tile: 0.5,
        chart: Chart::default(),
    };
    vec![
        face(
            Vec3::new(min.x, max.y, max.z),
            Vec3::X * d.x,
            Vec3::NEG_Z * d.z,
        ),
        face(Vec3::new(min.x, min.y, max.z), Vec3::X * d.x, Vec3::Y * d.y),
        face(
            Vec3::new(max.x, min.y, min.z),
            Vec3::NEG_X * d.x,
            Vec3::Y * d.y,
        ),
        face(Vec3::new(min.x, min.y, min.z), Vec3::Z * d.z, Vec3::Y * d.y),
        face(
            Vec3::new(max.x, min.y, max.z),
            Vec3::NEG_Z * d.z,
            Vec3::Y * d.y,
        ),
    ]
}

/// Shelf packing of the faces' charts (tallest first, `GUTTER` texels around each).
fn pack_charts(faces: &mut [Face], atlas: (u32, u32)) -> Result<()> {
    let size = |f: &Face| {
        (
            ((f.edge_s.length() * TEXELS_PER_UNIT).round() as u32).max(1),
            ((f.edge_t.length() * TEXELS_PER_UNIT).round() as u32).max(1),
        )
    };
    let mut order: Vec<usize> = (0..faces.len()).collect();
    // Unstable sort with the index as the tie-break: a fixed order.
    order.sort_unstable_by_key(|&i| (std::cmp::Reverse(size(&faces[i]).1), i));
    let (mut x, mut y, mut row) = (0u32, 0u32, 0u32);
    for i in order {
        let (w, h) = size(&faces[i]);
        let (cw, ch) = (w + 2 * GUTTER, h + 2 * GUTTER);
        if x + cw > atlas.0 {
            x = 0;
            y += row;
            row = 0;
        }
        if x + cw > atlas.0 || y + ch > atlas.1 {
            return Err(Error::Program {
                pass: "bake".into(),
                program: "chart packing".into(),
                why: format!(
                    "the charts do not fit a {}x{} atlas at {TEXELS_PER_UNIT} texels per unit",
                    atlas.0, atlas.1
                ),
            });
        }
        faces[i].chart = Chart {
            x: x + GUTTER,
            y: y + GUTTER,
            width: w,
            height: h,
        };
        x += cw;
        row = row.max(ch);
    }
    Ok(())
}

impl Room {
    /// The built-in room: a 4 x 4 floor, walls [`WALL_HEIGHT`] high, a box and a pillar, the
    /// sun from the upper right front, charts packed into an [`ATLAS`]-sized atlas.
    pub fn new() -> Result<Room> {
        let h = WALL_HEIGHT;
        let wall = |origin, edge_s, edge_t, tint| Face {
            origin,
            edge_s,
            edge_t,
            tint,
            tile: 0.6,
            chart: Chart::default(),
        };
        let mut faces = vec![
            // Floor (normal +y): s along +x, t along -z.
            Face {
                tile: 0.5,
                ..wall(
                    Vec3::new(-2.0, 0.0, 2.0),
                    Vec3::X * 4.0,
                    Vec3::NEG_Z * 4.0,
                    Vec3::new(0.78, 0.74, 0.66),
                )
            },
            // Back wall (normal +z).
            wall(
                Vec3::new(-2.0, 0.0, -2.0),
                Vec3::X * 4.0,
                Vec3::Y * h,
                Vec3::new(0.8, 0.8, 0.78),
            ),
            // Left wall, red (normal +x).
            wall(
                Vec3::new(-2.0, 0.0, 2.0),
                Vec3::NEG_Z * 4.0,
                Vec3::Y * h,
                Vec3::new(0.85, 0.16, 0.1),
            ),
            // Right wall, green (normal -x).
            wall(
                Vec3::new(2.0, 0.0, -2.0),
                Vec3::Z * 4.0,
                Vec3::Y * h,
                Vec3::new(0.16, 0.7, 0.22),
            ),
        ];
        let boxes = vec![
            (Vec3::new(-1.5, 0.0, -0.8), Vec3::new(-0.6, 1.0, 0.2)),
            (Vec3::new(0.7, 0.0, -1.4), Vec3::new(1.2, 1.6, -0.9)),
        ];
        faces.extend(box_faces(boxes[0].0, boxes[0].1, Vec3::new(0.85, 0.8, 0.6)));
        faces.extend(box_faces(
            boxes[1].0,
            boxes[1].1,
            Vec3::new(0.55, 0.6, 0.85),
        ));
        let atlas = ATLAS;
        pack_charts(&mut faces, atlas)?;
        let albedo_texture = super::texture_from_fn(64, 64, true, |u, v| {
            // Four tiles with thin grout and a faint variation per tile.
            let grout = |x: f32| {
                let f = (x * 2.0).fract();
                !(0.04..=0.96).contains(&f)
            };
            let tile = ((u * 2.0) as u32 + 2 * (v * 2.0) as u32) as f32;
            let c = if grout(u) || grout(v) {
                0.62
            } else {
                0.9 + 0.03 * tile
            };
            Vec4::new(c, c, c, 1.0)
        })?;
        let corners = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let mut vertices = Vec::with_capacity(faces.len() * 4);
        let mut indices = Vec::with_capacity(faces.len() * 6);
        let mut triangles = Vec::with_capacity(faces.len() * 2);
        for (i, f) in faces.iter().enumerate() {
            let base = vertices.len() as u32;
            let n = f.normal();
            for c in corners {
                vertices.push(StdVertex {
                    pos: f.point(c.x, c.y),
                    normal: n,
                    tangent: f.edge_s.normalize_or(Vec3::X).extend(1.0),
                    uv0: f.uv0(c.x, c.y),
                    uv1: f.uv1(c.x, c.y, atlas),
                    color: f.tint.extend(1.0),
                });
            }
            indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            for [a, b, c] in [[0, 1, 2], [0, 2, 3]] {
                let (pa, pb, pc) = (
                    f.point(corners[a].x, corners[a].y),
                    f.point(corners[b].x, corners[b].y),
                    f.point(corners[c].x, corners[c].y),
                );
                triangles.push(Triangle {
                    p0: pa,
                    e1: pb - pa,
                    e2: pc - pa,
                    face: i,
                    st: [corners[a], corners[b], corners[c]],
                });
            }
        }
        Ok(Room {
            faces,
            boxes,
            atlas,
            albedo_texture,
            albedo_sampler: Sampler {
                wrap_u: Wrap::Repeat,
                wrap_v: Wrap::Repeat,
                ..Sampler::BILINEAR
            },
            sun: DirectionalLight {
                to_light: Vec3::new(0.5, 0.75, 0.45).normalize(),
                irradiance: Vec3::new(1.25, 1.17, 1.05),
            },
            mesh: super::MeshBuffers { vertices, indices },
            triangles,
        })
    }

    /// The albedo (linear) of face `face` at `(s, t)`: its tint times the albedo texture at
    /// u,v set 0, sampled as the effect samples it.
    pub fn albedo(&self, face: usize, st: Vec2) -> Vec3 {
        let f = &self.faces[face];
        let tex = self
            .albedo_sampler
            .sample_level(&self.albedo_texture, f.uv0(st.x, st.y), 0.0);
        f.tint * tex.truncate()
    }

    /// The nearest hit of the ray `origin + t dir` (`dir` unit) with `t_min < t < t_max`,
    /// either side of a face.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<(f32, usize, f32, f32)> = None;
        let mut limit = t_max;
        for (i, tri) in self.triangles.iter().enumerate() {
            // Möller–Trumbore.
            let p = dir.cross(tri.e2);
            let det = tri.e1.dot(p);
            if det.abs() < 1e-12 {
                continue;
            }
            let inv = 1.0 / det;
            let s = origin - tri.p0;
            let b1 = s.dot(p) * inv;
            if !(0.0..=1.0).contains(&b1) {
                continue;
            }
            let q = s.cross(tri.e1);
            let b2 = dir.dot(q) * inv;
            if b2 < 0.0 || b1 + b2 > 1.0 {
                continue;
            }
            let t = tri.e2.dot(q) * inv;
            if t > t_min && t < limit {
                limit = t;
                best = Some((t, i, b1, b2));
            }
        }
        best.map(|(t, i, b1, b2)| {
            let tri = &self.triangles[i];
            Hit {
                t,
                face: tri.face,
                st: tri.st[0] * (1.0 - b1 - b2) + tri.st[1] * b1 + tri.st[2] * b2,
            }
        })
    }

    /// Direct irradiance from the sun at `p` on a surface of unit normal `n`:
    /// `max(N·L, 0) E_sun`, zero where a shadow ray toward the sun hits the room.
    pub fn direct(&self, p: Vec3, n: Vec3) -> Vec3 {
        let cos = n.dot(self.sun.to_light);
        if cos <= 0.0 {
            return Vec3::ZERO;
        }
        let origin = p + n * RAY_OFFSET;
        if self
            .intersect(origin, self.sun.to_light, RAY_OFFSET, f32::INFINITY)
            .is_some()
        {
            return Vec3::ZERO;
        }
        self.sun.irradiance * cos
    }
}

/// How far rays start off the surface, and the nearest hit they accept.
const RAY_OFFSET: f32 = 1e-3;

/// Settings of the bake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BakeSettings {
    /// Hemisphere rays per texel for the bounce (rounded down to a square, at least 1: the
    /// rays are stratified on a `k x k` grid).
    pub rays: u32,
}

impl Default for BakeSettings {
    /// 64 rays per texel.
    fn default() -> Self {
        BakeSettings { rays: 64 }
    }
}

/// The baked light maps (irradiance, linear RGB, `Rgba32Float`, one level, dilated into
/// the gutters) and what the bake did.
pub struct LightMap {
    /// Atlas width in texels.
    pub width: u32,
    /// Atlas height in texels.
    pub height: u32,
    /// Direct irradiance from the sun, with shadows.
    pub direct: Texture,
    /// Irradiance of one indirect bounce.
    pub indirect: Texture,
    /// `direct + indirect`: the map the effect applies.
    pub total: Texture,
    /// Texels inside a chart (row-major), the ones the bake computed.
    pub covered: Vec<bool>,
    /// Number of covered texels.
    pub texels: usize,
    /// Hemisphere rays traced (texels x rays per texel).
    pub rays: u64,
    /// The pass that rasterized the charts (texels to surface points).
    pub raster: DrawStats,
}

impl LightMap {
    /// The sampler the effect reads the maps with (bilinear, clamp to edge, no mipmaps).
    pub const SAMPLER: Sampler = Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::BILINEAR
    };
}

/// What [`ChartVs`] passes on: the surface point of a texel.
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct ChartVaryings {
    /// World position.
    pub world: Vec3,
}

/// Vertex program of the bake: u,v set 1 as the clip position (`x = 2u - 1`,
/// `y = 1 - 2v`, so texel row 0 is v = 0), the world position as a varying.
pub struct ChartVs;

impl VertexShader for ChartVs {
    type Vertex = StdVertex;
    type Varyings = ChartVaryings;
    #[inline]
    fn shade(&self, v: &StdVertex, _: VertexIds) -> VertexOutput<ChartVaryings> {
        VertexOutput::new(
            Vec4::new(2.0 * v.uv1.x - 1.0, 1.0 - 2.0 * v.uv1.y, 0.5, 1.0),
            ChartVaryings { world: v.pos },
        )
    }
}

/// Fragment program of the bake: target 0 the texel's world position (alpha 1 marks it
/// covered), target 1 its face index (two triangles per face) in red.
pub struct ChartFs;

impl FragmentShader for ChartFs {
    type Varyings = ChartVaryings;
    type Output = [Vec4; 2];
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, f: &Fragment<ChartVaryings>) -> Option<[Vec4; 2]> {
        Some([
            f.varyings().world.extend(1.0),
            Vec4::new((f.primitive_id() / 2) as f32, 0.0, 0.0, 1.0),
        ])
    }
}

/// A 32-bit integer hash (lowbias32).
#[inline]
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// A number in [0, 1) from a hash.
#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A right-handed orthonormal basis around unit `n` (Duff et al. 2017).
#[inline]
fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Runs `f(index) -> Vec4` for every texel with `covered[index]` on `threads` threads
/// (contiguous row bands); uncovered texels stay zero. Each texel's value depends on its
/// index only, so the result does not depend on the thread count.
fn per_texel(
    covered: &[bool],
    width: usize,
    threads: usize,
    f: impl Fn(usize) -> Vec4 + Sync,
) -> Vec<Vec4> {
    let mut out = vec![Vec4::ZERO; covered.len()];
    let rows = covered.len() / width.max(1);
    let band = rows.div_ceil(threads.max(1)).max(1) * width;
    std::thread::scope(|scope| {
        for (b, chunk) in out.chunks_mut(band).enumerate() {
            let f = &f;
            scope.spawn(move || {
                for (k, v) in chunk.iter_mut().enumerate() {
                    let i = b * band + k;
                    if covered[i] {
                        *v = f(i);
                    }
                }
            });
        }
    });
    out
}

/// Grows the filled texels `rings` texels outward: each empty texel with filled
/// neighbours (8-connected, as of the previous ring) takes their mean.
fn dilate(values: &mut [Vec4], filled: &[bool], width: usize, height: usize, rings: u32) {
    let mut filled = filled.to_vec();
    for _ in 0..rings {
        let before = filled.clone();
        let snapshot = values.to_vec();
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                if before[i] {
                    continue;
                }
                let (mut sum, mut n) = (Vec4::ZERO, 0u32);
                for dy in -1i32..=1 {
                    for dx in -1i32..=1 {
                        let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                        if nx < 0 || ny < 0 || nx >= width as i32 || ny >= height as i32 {
                            continue;
                        }
                        let j = ny as usize * width + nx as usize;
                        if before[j] {
                            sum += snapshot[j];
                            n += 1;
                        }
                    }
                }
                if n > 0 {
                    values[i] = sum / n as f32;
                    filled[i] = true;
                }
            }
        }
    }
}

/// An `Rgba32Float` texture of `width` x `height` from linear values (alpha set to 1).
fn float_texture(values: &[Vec4], width: u32, height: u32) -> Result<Texture> {
    let format = ColorFormat::Rgba32Float;
    let bpp = format.bytes_per_pixel();
    let mut data = vec![0u8; values.len() * bpp];
    for (v, px) in values.iter().zip(data.chunks_exact_mut(bpp)) {
        format.encode(v.truncate().extend(1.0), px);
    }
    Ok(Texture::new(width, height, format, data)?)
}

/// Bakes the room's light maps: texels to surface points by a protok pass in light-map
/// space, then direct light with shadow rays and one indirect bounce on the CPU (with as
/// many threads as `device` has), each map dilated into the gutters. Bit-identical for any
/// thread count.
pub fn bake(device: &Device, room: &Room, settings: &BakeSettings) -> Result<LightMap> {
    let (w, h) = room.atlas;
    let (wu, hu) = (w as usize, h as usize);
    // 1. Texels to surface points.
    let mut positions = ColorTarget::new(w, h, ColorFormat::Rgba32Float)?;
    let mut face_ids = ColorTarget::new(w, h, ColorFormat::Rgba32Float)?;
    positions.clear(Vec4::ZERO);
    face_ids.clear(Vec4::ZERO);
    let raster = {
        let mut targets = RenderTargets::new()
            .color(&mut positions)
            .color(&mut face_ids);
        device.draw(
            &mut targets,
            &Pipeline::default(),
            &ChartVs,
            &ChartFs,
            &room.mesh.draw(),
        )?
    };
    let positions = positions.read_linear();
    let face_ids = face_ids.read_linear();
    let covered: Vec<bool> = positions.iter().map(|p| p.w > 0.5).collect();
    let face_of = |i: usize| (face_ids[i].x.round() as usize).min(room.faces.len() - 1);
    let threads = device.threads();
    // 2. Direct light.
    let mut direct = per_texel(&covered, wu, threads, |i| {
        let n = room.faces[face_of(i)].normal();
        room.direct(positions[i].truncate(), n).extend(1.0)
    });
    dilate(&mut direct, &covered, wu, hu, GUTTER);
    let direct_tex = float_texture(&direct, w, h)?;
    // 3. One bounce.
    let k = ((settings.rays.max(1) as f32).sqrt() as u32).max(1);
    let rays = k * k;
    let mut indirect = per_texel(&covered, wu, threads, |i| {
        let n = room.faces[face_of(i)].normal();
        let (tx, ty) = basis(n);
        let origin = positions[i].truncate() + n * RAY_OFFSET;
        let mut sum = Vec3::ZERO;
        for r in 0..rays {
            let seed = hash(i as u32 ^ hash(r.wrapping_mul(0x9e37_79b9)));
            let u1 = ((r % k) as f32 + unit(seed)) / k as f32;
            let u2 = ((r / k) as f32 + unit(hash(seed))) / k as f32;
            // Cosine-weighted: pdf cos θ / π.
            let radius = u1.sqrt();
            let phi = std::f32::consts::TAU * u2;
            let dir = (tx * (radius * phi.cos())
                + ty * (radius * phi.sin())
                + n * (1.0 - u1).max(0.0).sqrt())
            .normalize_or(n);
            if let Some(hit) = room.intersect(origin, dir, RAY_OFFSET, f32::INFINITY) {
                let face = &room.faces[hit.face];
                if face.normal().dot(dir) >= 0.0 {
                    continue; // the back of a face: nothing leaves it
                }
                let uv1 = face.uv1(hit.st.x, hit.st.y, room.atlas);
                let e = LightMap::SAMPLER.sample_level(&direct_tex, uv1, 0.0);
                sum += room.albedo(hit.face, hit.st) * e.truncate();
            }
        }
        (sum / rays as f32).extend(1.0)
    });
    dilate(&mut indirect, &covered, wu, hu, GUTTER);
    let total: Vec<Vec4> = direct
        .iter()
        .zip(&indirect)
        .map(|(d, i)| (d.truncate() + i.truncate()).extend(1.0))
        .collect();
    let texels = covered.iter().filter(|&&c| c).count();
    Ok(LightMap {
        width: w,
        height: h,
        direct: direct_tex,
        indirect: float_texture(&indirect, w, h)?,
        total: float_texture(&total, w, h)?,
        covered,
        texels,
        rays: texels as u64 * rays as u64,
        raster,
    })
}

/// The real-time effect: `albedo × lightmap(uv1) + ambient × albedo`, with `albedo =`
/// vertex colour (the face's tint) `× albedo texture(uv0)`. Diffuse lighting only; the
/// ambient term is zero by default ([`LightMappedFs::new`]).
pub struct LightMappedFs<'a> {
    /// The albedo texture (u,v set 0).
    pub albedo: &'a Texture,
    /// Its sampler.
    pub albedo_sampler: Sampler,
    /// The light map (u,v set 1): irradiance, linear.
    pub light_map: &'a Texture,
    /// Its sampler.
    pub light_sampler: Sampler,
    /// Constant irradiance added to the light map (linear).
    pub ambient: Vec3,
}

impl<'a> LightMappedFs<'a> {
    /// The effect for `room` with light map `light_map`, no ambient term.
    pub fn new(room: &'a Room, light_map: &'a Texture) -> Self {
        LightMappedFs {
            albedo: &room.albedo_texture,
            albedo_sampler: room.albedo_sampler,
            light_map,
            light_sampler: LightMap::SAMPLER,
            ambient: Vec3::ZERO,
        }
    }
}

impl FragmentShader for LightMappedFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    #[inline]
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let albedo = f.varyings().color.truncate()
            * f.texture(&self.albedo_sampler, self.albedo, |v| v.uv0)
                .truncate();
        let e = f
            .texture(&self.light_sampler, self.light_map, |v| v.uv1)
            .truncate();
        Some((albedo * (e + self.ambient)).extend(1.0))
    }
}

/// Draws the room light-mapped by `light_map` (one of a [`LightMap`]'s maps) through
/// `view_projection` into `targets` (depth test `LESS` with writes).
pub fn render(
    device: &Device,
    room: &Room,
    light_map: &Texture,
    view_projection: Mat4,
    targets: &mut RenderTargets,
) -> Result<DrawStats> {
    let pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    Ok(device.draw(
        targets,
        &pipeline,
        &object_vs(Mat4::IDENTITY, view_projection),
        &LightMappedFs::new(room, light_map),
        &room.mesh.draw(),
    )?)
}

/// A picture of a light map, irradiance times `scale`, clamped and sRGB-encoded.
fn map_picture(name: &str, caption: &str, map: &Texture, scale: f32) -> Picture {
    let (w, h) = map.level_size(0);
    let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
    for y in 0..h {
        for x in 0..w {
            let c = map.fetch(0, x, y).truncate() * scale;
            rgba.extend_from_slice(&super::encode_rgba8(c.extend(1.0), true));
        }
    }
    Picture {
        name: name.into(),
        caption: caption.into(),
        width: w,
        height: h,
        rgba,
    }
}

/// The sky colour behind the room.
const SKY: Vec3 = Vec3::new(0.5, 0.62, 0.8);

/// The gallery picture: the room from [`EYE`], light-mapped with direct light and one
/// bounce. Pictures: the light-map atlas (direct + bounce), the bounce alone (brightened
/// 3x), and the room lit by the direct map only, where the bounce is missing.
pub fn demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let room = Room::new()?;
    let map = bake(device, &room, &BakeSettings::default())?;
    let vp = view_projection(EYE, LOOK_AT, width, height);
    let (mut image, mut depth) = frame_targets(width, height, SKY)?;
    let lit = render(
        device,
        &room,
        &map.total,
        vp,
        &mut RenderTargets::new().color(&mut image).depth(&mut depth),
    )?;
    let (mut direct_image, mut direct_depth) = frame_targets(width, height, SKY)?;
    let direct_only = render(
        device,
        &room,
        &map.direct,
        vp,
        &mut RenderTargets::new()
            .color(&mut direct_image)
            .depth(&mut direct_depth),
    )?;
    Ok(TechniqueFrame {
        image,
        passes: vec![
            (
                format!("bake: {} texels in u,v set 1, {} bounce rays", map.texels, map.rays),
                map.raster,
            ),
            ("light-mapped room (direct + bounce)".into(), lit),
            ("direct light only".into(), direct_only),
        ],
        pictures: vec![
            map_picture(
                "atlas",
                "the light-map atlas on u,v set 1: direct sunlight with shadows plus one bounce, one chart per face",
                &map.total,
                0.8,
            ),
            map_picture(
                "bounce",
                "the indirect bounce alone (brightened 3x): red bleeding from the lit left wall, light in the shadows",
                &map.indirect,
                3.0,
            ),
            Picture::of_texture(
                "direct_only",
                "the room lit by the direct map only: shadows are black without the bounce",
                &direct_image,
                true,
            ),
        ],
    })
}
