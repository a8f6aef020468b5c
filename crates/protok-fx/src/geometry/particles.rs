//! A particle fountain on the GPU's own terms: the state lives in stream buffers, a vertex
//! program advances it and stream output captures the result into the other buffer of a
//! pair (ping-pong, no CPU update), and a geometry program expands each live particle into a
//! camera-facing quad of its own size and shape.
//!
//! ```
//! use protok::Device;
//! use protok_fx::geometry::particles::{ParticleSystem, Fountain};
//! let device = Device::new(1).unwrap();
//! let mut ps = ParticleSystem::new(1000, Fountain::default()).unwrap();
//! for _ in 0..30 {
//!     let stats = ps.update(&device).unwrap();
//!     assert_eq!(stats.stream.primitives_written, 1000);
//! }
//! assert!(ps.particles().iter().any(|p| p.age > 0.0 && p.position.y > 0.1));
//! ```
use super::{frame_targets, hash01, view_projection, DemoFrame, Lit, MeshVs};
use crate::Result;
use protok::glam::{Mat4, Vec2, Vec3, Vec4};
use protok::*;

/// One particle, as stored in the stream buffers (the vertex buffer of the next pass).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Particle {
    /// World position.
    pub position: Vec3,
    /// World velocity.
    pub velocity: Vec3,
    /// Seconds since birth; negative before the particle is first born.
    pub age: f32,
    /// Per-particle random seed (an integer below 2^24), renewed at every rebirth.
    pub seed: f32,
}

/// The emitter and the forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fountain {
    /// Where particles are born.
    pub emitter: Vec3,
    /// Mean launch speed (up).
    pub speed: f32,
    /// Half-angle of the launch cone, radians.
    pub spread: f32,
    /// Seconds a particle lives.
    pub lifetime: f32,
    /// Acceleration (gravity).
    pub gravity: Vec3,
    /// Velocity kept (vertically) by a bounce off the floor y = 0.
    pub restitution: f32,
    /// Seconds per update.
    pub dt: f32,
}

impl Default for Fountain {
    fn default() -> Self {
        Fountain {
            emitter: Vec3::new(0.0, 0.05, 0.0),
            speed: 5.4,
            spread: 0.32,
            lifetime: 2.4,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            restitution: 0.45,
            dt: 1.0 / 60.0,
        }
    }
}

/// The next seed of a particle.
#[inline]
fn next_seed(seed: f32) -> f32 {
    (hash01(seed as u32 ^ 0x5bd1_e995) * (1u32 << 24) as f32).floor()
}

impl Fountain {
    /// One update of one particle: born (or reborn) at the emitter with a velocity in the
    /// launch cone, else accelerated, moved, and bounced off the floor. The same function
    /// runs in the update vertex program and in CPU references.
    #[inline]
    pub fn step(&self, q: &Particle) -> Particle {
        let mut age = q.age + self.dt;
        let mut seed = q.seed;
        if q.age < 0.0 && age < 0.0 {
            return Particle { age, ..*q };
        }
        if q.age < 0.0 || age >= self.lifetime {
            // Birth: a direction in the cone around +Y and a speed from the seed.
            if age >= self.lifetime {
                age -= self.lifetime;
            }
            seed = next_seed(seed);
            let s = seed as u32;
            let phi = std::f32::consts::TAU * hash01(s);
            let theta = self.spread * hash01(s ^ 0x68e3_1da4).sqrt();
            let speed = self.speed * (0.8 + 0.4 * hash01(s ^ 0xb529_7a4d));
            let dir = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let v = dir * speed;
            return Particle {
                position: self.emitter + v * age,
                velocity: v,
                age,
                seed,
            };
        }
        let mut v = q.velocity + self.gravity * self.dt;
        let mut p = q.position + v * self.dt;
        if p.y < 0.0 {
            p.y = -p.y * self.restitution;
            v.y = -v.y * self.restitution;
            v.x *= 0.8;
            v.z *= 0.8;
        }
        Particle {
            position: p,
            velocity: v,
            age,
            seed,
        }
    }
}

/// What the update program hands to stream output besides the position.
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct ParticleState {
    /// Velocity.
    pub velocity: Vec3,
    /// Age.
    pub age: f32,
    /// Seed.
    pub seed: f32,
}

/// Vertex program of the update pass: one particle in, the next state out.
pub struct ParticleUpdate(pub Fountain);

impl VertexShader for ParticleUpdate {
    type Vertex = Particle;
    type Varyings = ParticleState;
    #[inline]
    fn shade(&self, q: &Particle, _: VertexIds) -> VertexOutput<ParticleState> {
        let n = self.0.step(q);
        VertexOutput::new(
            n.position.extend(1.0),
            ParticleState {
                velocity: n.velocity,
                age: n.age,
                seed: n.seed,
            },
        )
    }
}

/// What stream output writes: the captured vertex back as a particle.
#[inline]
pub fn capture(o: &VertexOutput<ParticleState>) -> Particle {
    Particle {
        position: o.position.truncate(),
        velocity: o.varyings.velocity,
        age: o.varyings.age,
        seed: o.varyings.seed,
    }
}

/// A particle system: its state in two stream buffers, swapped after every update.
pub struct ParticleSystem {
    current: StreamBuffer<Particle>,
    next: StreamBuffer<Particle>,
    /// The emitter and forces.
    pub fountain: Fountain,
}

impl ParticleSystem {
    /// `count` particles, not yet born, their births spread over one lifetime (so the
    /// fountain flows steadily from the start).
    pub fn new(count: usize, fountain: Fountain) -> Result<Self> {
        let start: Vec<Particle> = (0..count)
            .map(|i| Particle {
                position: fountain.emitter,
                velocity: Vec3::ZERO,
                age: -fountain.lifetime * hash01(i as u32 ^ 0x2545_f491),
                seed: (i % (1 << 24)) as f32,
            })
            .collect();
        Ok(ParticleSystem {
            current: StreamBuffer::with_contents(&start, count)?,
            next: StreamBuffer::new(count)?,
            fountain,
        })
    }

    /// The current state.
    pub fn particles(&self) -> &[Particle] {
        self.current.vertices()
    }

    /// One update: a point-list draw of the current buffer (draw-auto) through
    /// [`ParticleUpdate`], captured into the other buffer with the rasterizer off.
    pub fn update(&mut self, device: &Device) -> Result<DrawStats> {
        self.next.clear();
        let pipeline = Pipeline {
            topology: Topology::PointList,
            rasterizer_discard: true,
            ..Pipeline::default()
        };
        let mut so = StreamOutput::new().buffer(&mut self.next, capture);
        let stats = device.stream_out(
            &pipeline,
            &ParticleUpdate(self.fountain),
            &self.current.draw(),
            &mut so,
        )?;
        drop(so);
        std::mem::swap(&mut self.current, &mut self.next);
        Ok(stats)
    }

    /// Draws the particles into `targets` (additive, depth-tested, no depth writes) through
    /// [`ParticleView`] and [`ParticleQuads`].
    pub fn draw(
        &self,
        device: &Device,
        targets: &mut RenderTargets,
        view: Mat4,
        projection: Mat4,
        size: f32,
    ) -> Result<DrawStats> {
        let mut pipeline = Pipeline {
            topology: Topology::PointList,
            depth_stencil: DepthStencilState {
                depth_compare: CompareFunction::Less,
                depth_write: false,
                ..DepthStencilState::default()
            },
            ..Pipeline::default()
        };
        pipeline.targets[0].blend = Some(BlendState::ADDITIVE);
        Ok(device.draw_geometry(
            targets,
            &pipeline,
            &ParticleView { view },
            &ParticleQuads {
                projection,
                size,
                lifetime: self.fountain.lifetime,
            },
            &SpriteFs,
            &self.current.draw(),
        )?)
    }
}

/// Per-particle values the geometry stage reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct ParticleVarying {
    /// Age.
    pub age: f32,
    /// Seed.
    pub seed: f32,
    /// Speed.
    pub speed: f32,
}

/// Vertex program of the draw pass: the particle into view space (the geometry stage
/// projects).
pub struct ParticleView {
    /// World to view.
    pub view: Mat4,
}

impl VertexShader for ParticleView {
    type Vertex = Particle;
    type Varyings = ParticleVarying;
    #[inline]
    fn shade(&self, q: &Particle, _: VertexIds) -> VertexOutput<ParticleVarying> {
        VertexOutput::new(
            self.view * q.position.extend(1.0),
            ParticleVarying {
                age: q.age,
                seed: q.seed,
                speed: q.velocity.length(),
            },
        )
    }
}

/// What a particle quad carries to the fragment stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Varyings)]
pub struct Sprite {
    /// Quad coordinates in [-1, 1].
    pub uv: Vec2,
    /// Premultiplied colour and coverage.
    pub color: Vec4,
    /// 0 = soft disc, 1 = ring, 2 = star.
    #[flat]
    pub shape: f32,
}

/// Geometry program: a live particle (a point in view space) in, a camera-facing quad out
/// (a 4-vertex triangle strip), sized by its seed and age, coloured by its speed and age;
/// unborn particles are deleted.
pub struct ParticleQuads {
    /// View to clip.
    pub projection: Mat4,
    /// Mean half-size of a quad, world units.
    pub size: f32,
    /// Particle lifetime (fades the colour).
    pub lifetime: f32,
}

impl GeometryShader for ParticleQuads {
    type In = ParticleVarying;
    type Out = Sprite;
    const OUTPUT: GeometryOutput = GeometryOutput::TriangleStrip;
    const MAX_VERTICES: usize = 4;
    #[inline]
    fn shade(&self, p: &GeometryInput<ParticleVarying>, out: &mut GeometryEmitter<Sprite>) {
        let v = p.vertex(0);
        let q = v.varyings;
        if q.age < 0.0 {
            return;
        }
        let s = q.seed as u32;
        let life = (q.age / self.lifetime).clamp(0.0, 1.0);
        let half = self.size * (0.5 + hash01(s ^ 0x1b87_3593)) * (0.6 + 0.8 * life);
        let shape = (hash01(s ^ 0xcc9e_2d51) * 3.0).floor().min(2.0);
        // Hot and fast: white-yellow; slow and old: orange to deep red, fading out.
        let heat = (q.speed / 5.0).clamp(0.0, 1.0);
        let rgb = Vec3::new(1.0, 0.35 + 0.6 * heat, 0.1 + 0.7 * heat * heat);
        let fade = (1.0 - life) * (1.0 - life) * 0.5;
        let color = (rgb * fade).extend(fade);
        for (dx, dy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let corner = v.position + Vec4::new(dx * half, dy * half, 0.0, 0.0);
            out.emit(VertexOutput::new(
                self.projection * corner,
                Sprite {
                    uv: Vec2::new(dx, dy),
                    color,
                    shape,
                },
            ));
        }
    }
}

/// Fragment program of a particle quad: the shape's coverage times the colour.
pub struct SpriteFs;

impl FragmentShader for SpriteFs {
    type Varyings = Sprite;
    type Output = Vec4;
    #[inline]
    fn shade(&self, f: &Fragment<Sprite>) -> Option<Vec4> {
        let s = f.varyings();
        let r = s.uv.length();
        let a = if s.shape < 0.5 {
            (1.0 - r).max(0.0).powi(2)
        } else if s.shape < 1.5 {
            (1.0 - ((r - 0.7).abs() * 5.0)).max(0.0)
        } else {
            let (x, y) = (s.uv.x.abs(), s.uv.y.abs());
            ((1.0 - r) * (1.0 - (x * y * 12.0).min(1.0))).max(0.0)
        };
        if a <= 0.0 {
            return None;
        }
        Some(s.color * a)
    }
}

/// The gallery picture: 60,000 particles after two seconds, over a dark floor.
pub fn demo(device: &Device, width: u32, height: u32) -> Result<DemoFrame> {
    let mut ps = ParticleSystem::new(60_000, Fountain::default())?;
    let mut update = DrawStats::default();
    for _ in 0..120 {
        update.add(&ps.update(device)?);
    }
    let eye = Vec3::new(0.0, 2.2, 6.5);
    let target = Vec3::new(0.0, 1.2, 0.0);
    let vp = view_projection(eye, target, width, height);
    let view = Mat4::look_at_rh(eye, target, Vec3::Y);
    let projection = vp * view.inverse();
    let (mut color, mut depth) = frame_targets(width, height, Vec3::new(0.01, 0.012, 0.02))?;
    let mut targets = RenderTargets::new().color(&mut color).depth(&mut depth);
    let floor = protok_scene::procedural::plane(8.0, 1);
    let verts = super::mesh_vertices(&floor);
    let floor_stats = device.draw(
        &mut targets,
        &Pipeline {
            depth_stencil: DepthStencilState::LESS_WRITE,
            ..Pipeline::default()
        },
        &MeshVs {
            model: Mat4::IDENTITY,
            view_projection: vp,
            color: Vec3::new(0.08, 0.08, 0.1),
        },
        &Lit::new(eye),
        &Draw::new(&verts).indexed(Indices::U32(&floor.indices)),
    )?;
    let draw = ps.draw(device, &mut targets, view, projection, 0.035)?;
    drop(targets);
    Ok(DemoFrame {
        image: color,
        passes: vec![
            ("update x120 (stream output)".into(), update),
            ("floor".into(), floor_stats),
            ("particles (geometry quads)".into(), draw),
        ],
    })
}
