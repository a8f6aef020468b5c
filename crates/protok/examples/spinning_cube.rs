//! A lit spinning cube: per-vertex normals, a model-view-projection and a Blinn-Phong fragment
//! program, depth-tested and back-face culled, rendered to numbered PNG frames.
//!
//! Run: `cargo run --release -p protok --example spinning_cube [OUT_DIR] [FRAMES]`
use protok::glam::{Mat3, Mat4, Vec3, Vec4};
use protok::*;

#[derive(Clone, Copy)]
struct Vertex {
    pos: Vec3,
    normal: Vec3,
    color: Vec3,
}

#[derive(Clone, Copy, Default, Varyings)]
struct Lit {
    world: Vec3,
    normal: Vec3,
    color: Vec3,
}

/// `H = mul(P, WVP)`, the normal by the inverse transpose of the world matrix.
struct Transform {
    world: Mat4,
    view_projection: Mat4,
}
impl VertexShader for Transform {
    type Vertex = Vertex;
    type Varyings = Lit;
    fn shade(&self, v: &Vertex, _: VertexIds) -> VertexOutput<Lit> {
        let world = self.world * v.pos.extend(1.0);
        let normal_matrix = Mat3::from_mat4(self.world).inverse().transpose();
        VertexOutput::new(
            self.view_projection * world,
            Lit {
                world: world.truncate(),
                normal: normal_matrix * v.normal,
                color: v.color,
            },
        )
    }
}

/// Blinn-Phong: ambient + diffuse + specular from one point light.
struct BlinnPhong {
    eye: Vec3,
    lamp: Vec3,
}
impl FragmentShader for BlinnPhong {
    type Varyings = Lit;
    type Output = Vec4;
    const MAY_DISCARD: bool = false;
    fn shade(&self, f: &Fragment<Lit>) -> Option<Vec4> {
        let v = f.varyings();
        let n = v.normal.normalize();
        let l = (self.lamp - v.world).normalize();
        let h = (l + (self.eye - v.world).normalize()).normalize();
        let diffuse = n.dot(l).max(0.0);
        let specular = if diffuse > 0.0 {
            n.dot(h).max(0.0).powf(48.0)
        } else {
            0.0
        };
        Some((v.color * (0.08 + 0.9 * diffuse) + Vec3::splat(0.5 * specular)).extend(1.0))
    }
}

fn cube() -> (Vec<Vertex>, Vec<u16>) {
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::new(0.9, 0.3, 0.2)),
        (Vec3::NEG_X, Vec3::Y, Vec3::new(0.2, 0.7, 0.3)),
        (Vec3::Y, Vec3::Z, Vec3::new(0.2, 0.4, 0.9)),
        (Vec3::NEG_Y, Vec3::Z, Vec3::new(0.9, 0.8, 0.2)),
        (Vec3::Z, Vec3::Y, Vec3::new(0.8, 0.3, 0.8)),
        (Vec3::NEG_Z, Vec3::Y, Vec3::new(0.3, 0.8, 0.8)),
    ];
    let (mut verts, mut idx) = (Vec::new(), Vec::new());
    for (n, up, color) in faces {
        let right = up.cross(n);
        let base = verts.len() as u16;
        for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            verts.push(Vertex {
                pos: n + right * s + up * t,
                normal: n,
                color,
            });
        }
        // Counter-clockwise seen from outside.
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    (verts, idx)
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "cube_frames".into()));
    let frames: u32 = args.next().and_then(|f| f.parse().ok()).unwrap_or(24);
    std::fs::create_dir_all(&dir).map_err(|e| Error::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let device = Device::new(0)?;
    let (w, h) = (480, 360);
    let mut color = ColorTarget::new(w, h, ColorFormat::Rgba8Srgb)?;
    let mut depth = DepthStencilTarget::new(w, h, DepthFormat::D32Float)?;
    let (verts, idx) = cube();
    let eye = Vec3::new(0.0, 2.0, 6.0);
    let view_projection = Mat4::perspective_rh(0.8, w as f32 / h as f32, 0.1, 50.0)
        * Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
    let mut pipeline = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    pipeline.raster.cull = CullMode::Back;
    let fs = BlinnPhong {
        eye,
        lamp: Vec3::new(4.0, 5.0, 3.0),
    };
    for frame in 0..frames {
        let angle = frame as f32 / frames as f32 * std::f32::consts::TAU;
        let vs = Transform {
            world: Mat4::from_rotation_y(angle) * Mat4::from_rotation_x(0.4),
            view_projection,
        };
        color.clear(Vec4::new(0.05, 0.05, 0.08, 1.0));
        depth.clear_depth(1.0);
        device.draw(
            &mut RenderTargets::new().color(&mut color).depth(&mut depth),
            &pipeline,
            &vs,
            &fs,
            &Draw::new(&verts).indexed(Indices::U16(&idx)),
        )?;
        color.save_png(dir.join(format!("frame_{frame:04}.png")))?;
    }
    println!("{frames} frames in {}", dir.display());
    Ok(())
}
