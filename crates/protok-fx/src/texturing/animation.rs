//! Texture animation: a flipbook stored as a 3D texture whose third coordinate is time,
//! and texture coordinates animated by an affine transform of time (translate, rotate,
//! scale, shear) or flowing along a surface.
//!
//! A 3D flipbook samples frame `k` at `w = (k + 0.5) / frames`, the centre of slice `k`;
//! between frames, linear filtering along `w` blends the two neighbours (a smoother
//! animation than a 2D atlas of frames gives), and `Wrap::Repeat` along `w` loops it.
use super::{frame_targets, object_vs, wall_mesh, MeshBuffers, Picture, Sun, TechniqueFrame};
use crate::Result;
use protok::glam::{Affine2, Mat2, Mat4, Vec2, Vec3, Vec4};
use protok::*;
use protok_scene::mesh::Mesh;
use protok_scene::render::StdVaryings;
use protok_scene::textures;

/// A flipbook: a 3D texture of `frames` slices played at `fps` frames per second.
pub struct Flipbook {
    /// The frames, slice `k` = frame `k`.
    pub texture: Texture,
    /// Number of frames (the texture's depth).
    pub frames: u32,
    /// Playback rate.
    pub fps: f32,
}

impl Flipbook {
    /// The `w` coordinate that shows the animation at `time` seconds: the centre of slice
    /// `time * fps` (fractional times fall between two slices and blend them).
    pub fn w_at(&self, time: f32) -> f32 {
        (time * self.fps + 0.5) / self.frames as f32
    }
    /// The sampler of the flipbook: bilinear across a frame, linear between frames,
    /// clamped across (no bleeding over the sprite's edges), repeating in time (a loop).
    pub fn sampler() -> Sampler {
        Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            wrap_w: Wrap::Repeat,
            ..Sampler::default()
        }
    }
}

/// Linear colour of the fire's heat `h` in [0, 1]: black, red, orange, yellow, white.
pub fn fire_ramp(h: f32) -> Vec3 {
    let h = h.clamp(0.0, 1.0);
    let stops = [
        (0.0, Vec3::ZERO),
        (0.3, Vec3::new(0.5, 0.03, 0.0)),
        (0.55, Vec3::new(1.0, 0.25, 0.02)),
        (0.8, Vec3::new(1.0, 0.7, 0.15)),
        (1.0, Vec3::new(1.0, 0.97, 0.8)),
    ];
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if h <= b {
            return ca.lerp(cb, (h - a) / (b - a));
        }
    }
    stops[4].1
}

/// A looping procedural fire: `frames` frames of `size` x `size` (sRGB RGBA8, alpha the
/// flame's opacity) in a 3D texture, 16 frames per second. Each frame is a flame-shaped
/// window onto tiling value noise that rises by `size / frames` rows a frame, so after
/// `frames` frames the noise has risen one whole period and the loop closes seamlessly.
pub fn fire_flipbook(size: u32, frames: u32) -> Result<Flipbook> {
    let n = size as usize;
    let noise = textures::value_noise(size, 5, 0xf1e5);
    let coarse = textures::value_noise(size, 2, 0x5eed);
    let mut data = Vec::with_capacity(n * n * frames as usize * 4);
    for k in 0..frames as usize {
        let rise = k * n / frames as usize;
        for y in 0..n {
            for x in 0..n {
                let (u, v) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                let row = (y + rise) % n;
                let turbulence = noise[row * n + x];
                let sway = (coarse[row * n + x] - 0.5) * 0.25;
                // Flame profile: widest near the bottom, narrowing to a tip at the top.
                let up = 1.0 - v;
                let half = 0.42 * (1.0 - up).powf(0.6) + 0.02;
                let across = ((u - 0.5 - sway * up) / half).abs();
                let body = (1.0 - across * across).max(0.0) * (1.0 - up * up * 0.6);
                let heat = (body * (0.55 + 0.9 * turbulence) - 0.25 * up).clamp(0.0, 1.0);
                let alpha = (heat * 2.2).clamp(0.0, 1.0);
                let c = fire_ramp(heat).extend(alpha);
                let mut px = [0u8; 4];
                ColorFormat::Rgba8Srgb.encode(c, &mut px);
                data.extend_from_slice(&px);
            }
        }
    }
    Ok(Flipbook {
        texture: Texture::new_3d(size, size, frames, ColorFormat::Rgba8Srgb, data)?,
        frames,
        fps: 16.0,
    })
}

/// Fragment program: the flipbook at a time, on u,v set 0.
pub struct FlipbookFs<'a> {
    /// The flipbook.
    pub flipbook: &'a Flipbook,
    /// Its sampler.
    pub sampler: Sampler,
    /// The animation's time in seconds.
    pub time: f32,
}

impl FragmentShader for FlipbookFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let w = self.flipbook.w_at(self.time);
        Some(
            f.texture_3d(&self.sampler, &self.flipbook.texture, move |v| {
                v.uv0.extend(w)
            }),
        )
    }
}

/// Texture coordinates animated over time: `uv' = T(translate t) P R(rotate t) H(shear t)
/// S(2^(scale t)) P⁻¹ uv`, with `P` the translation to the pivot (rotation, shear and scale
/// act about it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvAnimation {
    /// Translation per second.
    pub translate: Vec2,
    /// Rotation in radians per second (counter-clockwise in u,v).
    pub rotate: f32,
    /// Scale as doublings per second, per axis.
    pub scale: Vec2,
    /// Shear per second: `u += shear.x v`, `v += shear.y u`.
    pub shear: Vec2,
    /// The point rotation, shear and scale keep fixed.
    pub pivot: Vec2,
}

impl Default for UvAnimation {
    fn default() -> Self {
        UvAnimation {
            translate: Vec2::ZERO,
            rotate: 0.0,
            scale: Vec2::ZERO,
            shear: Vec2::ZERO,
            pivot: Vec2::splat(0.5),
        }
    }
}

impl UvAnimation {
    /// The transform at `time` seconds.
    pub fn at(&self, time: f32) -> Affine2 {
        let s = Vec2::new((self.scale.x * time).exp2(), (self.scale.y * time).exp2());
        let shear = Mat2::from_cols(
            Vec2::new(1.0, self.shear.y * time),
            Vec2::new(self.shear.x * time, 1.0),
        );
        let linear = Mat2::from_angle(self.rotate * time) * shear * Mat2::from_diagonal(s);
        Affine2::from_translation(self.translate * time + self.pivot)
            * Affine2::from_mat2(linear)
            * Affine2::from_translation(-self.pivot)
    }
}

/// Fragment program: a texture on animated coordinates (set 0), lit by the sun, or
/// emitting (unlit) when `sun` is `None`.
pub struct AnimatedUvFs<'a> {
    /// The texture.
    pub texture: &'a Texture,
    /// Its sampler.
    pub sampler: Sampler,
    /// The coordinate transform of this frame (from [`UvAnimation::at`]).
    pub transform: Affine2,
    /// Lighting, or none.
    pub sun: Option<Sun>,
}

impl FragmentShader for AnimatedUvFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let m = self.transform;
        let c = f.texture(&self.sampler, self.texture, move |v| {
            m.transform_point2(v.uv0)
        });
        Some(match self.sun {
            Some(sun) => sun
                .shade(
                    f.varyings().world,
                    super::facing_normal(f),
                    c.truncate(),
                    Vec3::splat(0.1),
                    20.0,
                )
                .extend(c.w),
            None => c,
        })
    }
}

/// A ribbon that bends down a slope: `length` along an arc that falls away from the
/// camera and curls down, `width` across, `segments` pieces along it. Its v coordinate is
/// the arc length over the width (so the texture keeps its proportions and a translation
/// of v flows along the surface at constant speed), u runs across over [0, 1].
pub fn bent_ribbon(width: f32, length: f32, segments: u32) -> Mesh {
    let mut m = Mesh::new();
    let n = segments.max(1);
    // The centre line: a curve in the yz plane whose slope steepens (a quarter circle
    // after a straight run), parametrised by arc length.
    let point = |s: f32| -> (Vec3, Vec3) {
        let run = 0.4 * length;
        let radius = (length - run) / std::f32::consts::FRAC_PI_2;
        if s <= run {
            (Vec3::new(0.0, 0.0, -s), Vec3::new(0.0, 0.0, -1.0))
        } else {
            let a = (s - run) / radius;
            let p = Vec3::new(0.0, -radius * (1.0 - a.cos()), -run - radius * a.sin());
            (p, Vec3::new(0.0, -a.sin(), -a.cos()))
        }
    };
    for i in 0..=n {
        let s = length * i as f32 / n as f32;
        let (c, t) = point(s);
        let normal = Vec3::X.cross(t).normalize_or(Vec3::Y) * -1.0;
        let normal = if normal.y < 0.0 { -normal } else { normal };
        for side in 0..2 {
            let u = side as f32;
            m.positions.push(c + Vec3::X * (u - 0.5) * width);
            m.normals.push(normal);
            m.uvs.push(Vec2::new(u, s / width));
        }
    }
    for i in 0..n {
        let a = 2 * i;
        m.indices
            .extend_from_slice(&[a, a + 1, a + 2, a + 1, a + 3, a + 2]);
    }
    m.compute_tangents();
    m
}

/// A lava texture (sRGB RGBA8, tiling): glowing cracks between dark crust plates.
pub fn lava_texture(size: u32) -> Result<Texture> {
    let n = textures::value_noise(size, 5, 0x1a7a);
    let s = size as usize;
    super::texture_from_fn(size, size, true, |u, v| {
        let x = ((u * size as f32) as usize).min(s - 1);
        let y = ((v * size as f32) as usize).min(s - 1);
        let h = n[y * s + x];
        let crack = (1.0 - ((h - 0.5).abs() * 9.0)).clamp(0.0, 1.0);
        let crust = Vec3::new(0.06, 0.04, 0.035) * (0.6 + h);
        crust.lerp(fire_ramp(0.5 + 0.5 * crack), crack).extend(1.0)
    })
}

/// An arrow texture that shows motion and orientation: an upward arrow on a checkered
/// field, sRGB RGBA8 with mipmaps.
pub fn arrow_texture(size: u32) -> Result<Texture> {
    super::texture_from_fn(size, size, true, |u, v| {
        let checker = ((u * 4.0) as i32 + (v * 4.0) as i32) % 2 == 0;
        let mut c = if checker {
            Vec3::new(0.8, 0.78, 0.7)
        } else {
            Vec3::new(0.35, 0.45, 0.6)
        };
        let (x, y) = (u - 0.5, v);
        let head = y > 0.15 && y < 0.45 && x.abs() < (y - 0.15) * 0.8;
        let shaft = (0.45..0.85).contains(&y) && x.abs() < 0.07;
        if head || shaft {
            c = Vec3::new(0.75, 0.12, 0.08);
        }
        c.extend(1.0)
    })
}

/// The gallery picture of the flipbook: a row of fire quads at 8 successive frames (left
/// to right), each blended over the dark background.
pub fn flipbook_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let book = fire_flipbook(64, 16)?;
    let (mut color, _) = frame_targets(width, height, Vec3::new(0.03, 0.03, 0.05))?;
    let quad = MeshBuffers::new(&wall_mesh(2.0, 2.0, 1));
    let count = 8u32;
    let aspect = width as f32 / height.max(1) as f32;
    // Orthographic: the row of `count` quads spans the width.
    let half_w = count as f32 * 1.1;
    let proj = Mat4::orthographic_rh(
        -half_w,
        half_w,
        -half_w / aspect,
        half_w / aspect,
        -1.0,
        1.0,
    );
    let mut passes = Vec::new();
    for k in 0..count {
        let x = -half_w + 1.1 + 2.2 * k as f32;
        let vs = object_vs(Mat4::from_translation(Vec3::new(x, 0.0, 0.0)), proj);
        let pipeline = Pipeline {
            targets: [TargetState {
                blend: Some(super::OVER),
                ..TargetState::default()
            }; MAX_COLOR_TARGETS],
            ..Pipeline::default()
        };
        let fs = FlipbookFs {
            flipbook: &book,
            sampler: Flipbook::sampler(),
            time: 2.0 * k as f32 / book.fps,
        };
        let mut targets = RenderTargets::new().color(&mut color);
        let stats = device.draw(&mut targets, &pipeline, &vs, &fs, &quad.draw())?;
        passes.push((format!("frame {}", 2 * k), stats));
    }
    let slice = flipbook_strip(&book, 8)?;
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: vec![Picture::of_texture(
            "frames",
            "the 3D texture's slices 0, 2, .. 14 side by side: w is time",
            &slice,
            true,
        )],
    })
}

/// Every `(frames / count)`-th slice of a flipbook side by side, as a 2D texture.
fn flipbook_strip(book: &Flipbook, count: u32) -> Result<Texture> {
    let (w, h) = book.texture.level_size(0);
    let step = (book.frames / count.max(1)).max(1);
    let shown = book.frames.div_ceil(step);
    let mut data = Vec::with_capacity((w * h * shown * 4) as usize);
    for y in 0..h {
        for k in 0..shown {
            for x in 0..w {
                let c = book.texture.fetch_layer(0, x, y, k * step);
                let mut px = [0u8; 4];
                ColorFormat::Rgba8Srgb.encode(c, &mut px);
                data.extend_from_slice(&px);
            }
        }
    }
    Ok(Texture::new(w * shown, h, ColorFormat::Rgba8Srgb, data)?)
}

/// The gallery picture of animated coordinates at 0.75 s: the top row, four walls whose
/// arrow texture is translated, rotated, scaled and sheared over time; below, lava
/// flowing down a bent ribbon (its coordinates translated along the surface).
pub fn animated_uv_demo(device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    animated_uv_frame(device, width, height, 0.75)
}

/// [`animated_uv_demo`] at any time.
pub fn animated_uv_frame(
    device: &Device,
    width: u32,
    height: u32,
    time: f32,
) -> Result<TechniqueFrame> {
    let arrow = arrow_texture(128)?;
    let lava = lava_texture(128)?;
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.1, 0.1, 0.12))?;
    let top = height / 2;
    let w = (width / 4).max(1);
    let eye = Vec3::new(0.0, 0.0, 3.0);
    let vp = super::view_projection(eye, Vec3::ZERO, w, top.max(1));
    let sun = Sun::new(eye);
    let sampler = Sampler {
        mip_filter: MipFilter::Linear,
        ..Sampler::default()
    };
    let quad = MeshBuffers::new(&wall_mesh(2.0, 2.0, 1));
    let animations = [
        (
            "translate",
            UvAnimation {
                translate: Vec2::new(0.3, 0.2),
                ..UvAnimation::default()
            },
        ),
        (
            "rotate",
            UvAnimation {
                rotate: 1.0,
                ..UvAnimation::default()
            },
        ),
        (
            "scale",
            UvAnimation {
                scale: Vec2::new(-0.8, 0.6),
                ..UvAnimation::default()
            },
        ),
        (
            "shear",
            UvAnimation {
                shear: Vec2::new(0.6, 0.0),
                ..UvAnimation::default()
            },
        ),
    ];
    let mut passes = Vec::new();
    for (i, (name, anim)) in animations.into_iter().enumerate() {
        let pipeline = Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            viewport: Some(Viewport {
                x: (i as u32 * w) as f32,
                y: 0.0,
                width: w as f32,
                height: top as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }),
            ..Pipeline::default()
        };
        let fs = AnimatedUvFs {
            texture: &arrow,
            sampler,
            transform: anim.at(time),
            sun: Some(sun),
        };
        let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
        let stats = device.draw(
            &mut targets,
            &pipeline,
            &object_vs(Mat4::from_rotation_y(0.3), vp),
            &fs,
            &quad.draw(),
        )?;
        passes.push((name.to_string(), stats));
    }
    let ribbon = MeshBuffers::new(&bent_ribbon(1.2, 5.0, 48));
    let eye = Vec3::new(2.2, 1.6, 1.6);
    let vp = super::view_projection(eye, Vec3::new(0.0, -0.9, -2.6), width, height - top);
    let pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        viewport: Some(Viewport {
            x: 0.0,
            y: top as f32,
            width: width as f32,
            height: (height - top) as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }),
        ..Pipeline::default()
    };
    let flow = UvAnimation {
        translate: Vec2::new(0.0, -0.5),
        ..UvAnimation::default()
    };
    let fs = AnimatedUvFs {
        texture: &lava,
        sampler,
        transform: flow.at(time),
        sun: None,
    };
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    let stats = device.draw(
        &mut targets,
        &pipeline,
        &object_vs(Mat4::IDENTITY, vp),
        &fs,
        &ribbon.draw(),
    )?;
    passes.push(("lava flowing along the ribbon".to_string(), stats));
    drop(targets);
    Ok(TechniqueFrame {
        image: color,
        passes,
        pictures: Vec::new(),
    })
}
