//! The standard forward renderer: a scene's instances drawn with the standard material
//! program (metallic-roughness approximated by energy-normalised Blinn-Phong), opaque and
//! masked geometry first, then blended geometry back to front.
//!
//! Stage: application, above the pipeline: this is how a scene becomes draw calls.
use crate::scene::{AlphaMode, Camera, Instance, LightKind, Material, Scene, TextureRef};
use crate::Error;
use protok::glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use protok::{
    BlendState, ColorFormat, ColorTarget, CullMode, DepthFormat, DepthStencilState,
    DepthStencilTarget, Device, Draw, DrawStats, Fragment, FragmentShader, Indices, Pipeline,
    RenderTargets, Varyings, VertexIds, VertexOutput, VertexShader,
};

/// The most lights the standard program evaluates per fragment.
pub const MAX_LIGHTS: usize = 16;

/// A vertex as the standard program reads it. Its [`Varyings`] layout lists its fields in
/// order: run-time programs read them as vertex inputs by location (0 position, 1 normal,
/// 2 tangent, 3 uv0, 4 uv1, 5 colour).
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct StdVertex {
    /// Object-space position.
    pub pos: Vec3,
    /// Object-space normal.
    pub normal: Vec3,
    /// Tangent and handedness.
    pub tangent: Vec4,
    /// First texture coordinate set.
    pub uv0: Vec2,
    /// Second texture coordinate set.
    pub uv1: Vec2,
    /// Vertex colour (linear).
    pub color: Vec4,
}

/// What the standard vertex program passes on.
#[derive(Clone, Copy, Debug, Default, Varyings)]
pub struct StdVaryings {
    /// World position.
    pub world: Vec3,
    /// World normal.
    pub normal: Vec3,
    /// World tangent (xyz) and handedness (w).
    pub tangent: Vec4,
    /// Texture coordinates, set 0.
    pub uv0: Vec2,
    /// Texture coordinates, set 1.
    pub uv1: Vec2,
    /// Vertex colour.
    pub color: Vec4,
}

/// The standard vertex program: world transform, normal matrix, projection.
pub struct StdVs {
    /// Object to world.
    pub world: Mat4,
    /// Inverse transpose of the world matrix.
    pub normal_matrix: Mat3,
    /// World to clip.
    pub view_projection: Mat4,
}

impl VertexShader for StdVs {
    type Vertex = StdVertex;
    type Varyings = StdVaryings;
    #[inline]
    fn shade(&self, v: &StdVertex, _: VertexIds) -> VertexOutput<StdVaryings> {
        let w = self.world * v.pos.extend(1.0);
        let t = Mat3::from_mat4(self.world) * v.tangent.truncate();
        VertexOutput::new(
            self.view_projection * w,
            StdVaryings {
                world: w.truncate(),
                normal: self.normal_matrix * v.normal,
                tangent: t.extend(v.tangent.w),
                uv0: v.uv0,
                uv1: v.uv1,
                color: v.color,
            },
        )
    }
}

impl StdVs {
    /// The program for one instance drawn with `view_projection`.
    pub fn for_instance(inst: &Instance, view_projection: Mat4) -> StdVs {
        StdVs {
            world: inst.world,
            normal_matrix: inst.normal_matrix(),
            view_projection,
        }
    }
}

/// The pipeline state a material is drawn with: depth test `LESS` with writes, back faces
/// culled unless double-sided, and for BLEND the "over" operator without depth writes.
pub fn material_pipeline(material: &Material) -> Pipeline {
    let mut p = Pipeline {
        depth_stencil: DepthStencilState::LESS_WRITE,
        ..Pipeline::default()
    };
    if !material.double_sided {
        p.raster.cull = CullMode::Back;
    }
    if material.alpha_mode == AlphaMode::Blend {
        // Colour: over; alpha: ONE, ONE_MINUS_SRC_ALPHA, so coverage accumulates and an
        // opaque background stays opaque.
        p.targets[0].blend = Some(BlendState {
            color: BlendState::ALPHA.color,
            alpha: BlendState::PREMULTIPLIED.alpha,
        });
        p.depth_stencil.depth_write = false;
    }
    p
}

/// A light as the fragment program sees it.
#[derive(Clone, Copy, Debug)]
pub struct ShadingLight {
    /// Kind.
    pub kind: LightKind,
    /// Colour times intensity.
    pub radiance: Vec3,
    /// Position.
    pub position: Vec3,
    /// Direction of travel.
    pub direction: Vec3,
    /// Range (`f32::INFINITY` = none).
    pub range: f32,
}

/// The standard material program.
pub struct StdFs<'a> {
    /// The material.
    pub material: &'a Material,
    /// Lights in world space.
    pub lights: &'a [ShadingLight],
    /// Eye position.
    pub eye: Vec3,
    /// Ambient light (linear).
    pub ambient: Vec3,
}

impl StdFs<'_> {
    #[inline]
    fn sample(f: &Fragment<StdVaryings>, t: &TextureRef) -> Vec4 {
        let set = t.uv_set;
        let tr = t.transform;
        f.texture(&t.sampler, &*t.texture, move |v| {
            tr.apply(if set == 1 { v.uv1 } else { v.uv0 })
        })
    }
}

/// glTF's recommended range falloff: `clamp(1 - (d/range)^4, 0, 1)^2 / d^2`.
#[inline]
pub fn attenuation(d: f32, range: f32) -> f32 {
    let window = if range.is_finite() {
        (1.0 - (d / range).powi(4)).clamp(0.0, 1.0).powi(2)
    } else {
        1.0
    };
    window / (d * d).max(1e-8)
}

impl FragmentShader for StdFs<'_> {
    type Varyings = StdVaryings;
    type Output = Vec4;

    fn shade(&self, f: &Fragment<StdVaryings>) -> Option<Vec4> {
        let m = self.material;
        let v = f.varyings();
        let mut base = m.base_color * v.color;
        if let Some(t) = &m.base_color_texture {
            base *= Self::sample(f, t);
        }
        if let AlphaMode::Mask(cutoff) = m.alpha_mode {
            if base.w < cutoff {
                return None;
            }
        }
        if m.unlit {
            let alpha = if m.alpha_mode == AlphaMode::Blend {
                base.w
            } else {
                1.0
            };
            return Some(base.truncate().extend(alpha));
        }
        let mut n = v.normal.normalize_or_zero();
        if !f.front_facing() && m.double_sided {
            n = -n;
        }
        if let Some((t, scale)) = &m.normal_texture {
            let tan = v.tangent.truncate();
            let tan = (tan - n * n.dot(tan)).normalize_or_zero();
            if tan != Vec3::ZERO {
                let bit = n.cross(tan) * if v.tangent.w < 0.0 { -1.0 } else { 1.0 };
                let s = Self::sample(f, t).truncate() * 2.0 - Vec3::ONE;
                let s = Vec3::new(s.x * scale, s.y * scale, s.z);
                n = (tan * s.x + bit * s.y + n * s.z).normalize_or_zero();
            }
        }
        let (mut metallic, mut rough) = (m.metallic, m.roughness);
        if let Some(t) = &m.metallic_roughness_texture {
            let s = Self::sample(f, t);
            rough *= s.y;
            metallic *= s.z;
        }
        let occlusion = match &m.occlusion_texture {
            Some((t, strength)) => 1.0 + strength * (Self::sample(f, t).x - 1.0),
            None => 1.0,
        };
        let albedo = base.truncate();
        let diffuse = albedo * (1.0 - metallic);
        let f0 = Vec3::splat(0.04).lerp(albedo, metallic);
        let a = (rough * rough).max(1e-3);
        let shininess = (2.0 / (a * a) - 2.0).clamp(1.0, 4096.0);
        let norm = (shininess + 8.0) / (8.0 * std::f32::consts::PI);
        let view = (self.eye - v.world).normalize_or_zero();
        let mut color = self.ambient * diffuse * occlusion;
        for l in self.lights.iter().take(MAX_LIGHTS) {
            let (dir, radiance) = match l.kind {
                LightKind::Directional => (-l.direction, l.radiance),
                LightKind::Point | LightKind::Spot { .. } => {
                    let to = l.position - v.world;
                    let d = to.length();
                    let dir = to / d.max(1e-8);
                    let mut r = l.radiance * attenuation(d, l.range);
                    if let LightKind::Spot { inner, outer } = l.kind {
                        let cd = l.direction.dot(-dir);
                        let (ci, co) = (inner.cos(), outer.cos());
                        let t = ((cd - co) / (ci - co).max(1e-4)).clamp(0.0, 1.0);
                        r *= t * t;
                    }
                    (dir, r)
                }
            };
            let ndl = n.dot(dir);
            if ndl <= 0.0 {
                continue;
            }
            let h = (dir + view).normalize_or_zero();
            let spec = f0 * norm * n.dot(h).max(0.0).powf(shininess);
            color += (diffuse * std::f32::consts::FRAC_1_PI + spec) * radiance * ndl;
        }
        let mut emissive = m.emissive;
        if let Some(t) = &m.emissive_texture {
            emissive *= Self::sample(f, t).truncate();
        }
        // Opaque and masked surfaces are opaque in the output (glTF); only BLEND keeps alpha.
        let alpha = if m.alpha_mode == AlphaMode::Blend {
            base.w
        } else {
            1.0
        };
        Some((color + emissive).extend(alpha))
    }
}

/// Converts a mesh to the standard vertex layout (missing attributes get defaults).
pub fn std_vertices(mesh: &crate::mesh::Mesh) -> Vec<StdVertex> {
    (0..mesh.positions.len())
        .map(|i| StdVertex {
            pos: mesh.positions[i],
            normal: mesh.normals.get(i).copied().unwrap_or(Vec3::Y),
            tangent: mesh
                .tangents
                .get(i)
                .copied()
                .unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0)),
            uv0: mesh.uvs.get(i).copied().unwrap_or(Vec2::ZERO),
            uv1: mesh.uvs1.get(i).copied().unwrap_or(Vec2::ZERO),
            color: mesh.colors.get(i).copied().unwrap_or(Vec4::ONE),
        })
        .collect()
}

/// What a frame needs besides the scene.
#[derive(Clone, Copy, Debug)]
pub struct FrameSettings {
    /// Output width.
    pub width: u32,
    /// Output height.
    pub height: u32,
    /// Supersampling factor per axis (1 = none).
    pub ssaa: u32,
}

/// The lights a scene is shaded with: its own, or a key light from above the camera's
/// shoulder when it has none.
pub fn shading_lights(scene: &Scene, camera: &Camera) -> Vec<ShadingLight> {
    if scene.lights.is_empty() {
        let view_dir = (camera.world.transform_vector3(Vec3::NEG_Z)).normalize_or_zero();
        let right = camera.world.transform_vector3(Vec3::X).normalize_or_zero();
        let dir = (view_dir - Vec3::Y * 0.8 + right * 0.4).normalize();
        return vec![ShadingLight {
            kind: LightKind::Directional,
            radiance: Vec3::splat(std::f32::consts::PI),
            position: Vec3::ZERO,
            direction: dir,
            range: f32::INFINITY,
        }];
    }
    scene
        .lights
        .iter()
        .map(|l| ShadingLight {
            kind: l.kind,
            radiance: l.color * l.intensity,
            position: l.position,
            direction: l.direction.normalize_or_zero(),
            range: l.range.unwrap_or(f32::INFINITY),
        })
        .collect()
}

/// Renders one frame of `scene` from `camera`. The result is linear RGBA32F (HDR);
/// `save_png` encodes it with the sRGB transfer function (so an unlit material shows its
/// sRGB texture's colours unchanged) and `save_exr` keeps it linear.
pub fn render(
    device: &Device,
    scene: &Scene,
    camera: &Camera,
    settings: &FrameSettings,
) -> Result<(ColorTarget, DrawStats), Error> {
    let ssaa = settings.ssaa.clamp(1, 8);
    let (w, h) = (settings.width * ssaa, settings.height * ssaa);
    let mut hdr = ColorTarget::new(w, h, ColorFormat::Rgba16Float)?;
    let mut depth = DepthStencilTarget::new(w, h, DepthFormat::D32Float)?;
    hdr.clear(scene.background);
    let view = camera.view();
    let vp = camera.projection_matrix(settings.width as f32 / settings.height as f32) * view;
    let lights = shading_lights(scene, camera);
    let eye = camera.eye();
    let mut stats = DrawStats::default();
    let order = draw_order(scene, view);
    let default_material = Material::default();
    for inst in order {
        let material = scene
            .materials
            .get(inst.material)
            .unwrap_or(&default_material);
        let p = material_pipeline(material);
        let vs = StdVs::for_instance(inst, vp);
        let fs = StdFs {
            material,
            lights: &lights,
            eye,
            ambient: Vec3::splat(0.15),
        };
        let verts = std_vertices(&inst.mesh);
        let s = device.draw(
            &mut RenderTargets::new().color(&mut hdr).depth(&mut depth),
            &p,
            &vs,
            &fs,
            &Draw::new(&verts).indexed(Indices::U32(&inst.mesh.indices)),
        )?;
        stats.add(&s);
    }
    // Billboard sets last, each one instanced draw of the quad, sorted back to front.
    let (quad, quad_indices) = (
        crate::billboard::quad_vertices(),
        crate::billboard::QUAD_INDICES,
    );
    for set in &scene.billboards {
        let material = scene
            .materials
            .get(set.material)
            .unwrap_or(&default_material);
        let vs = crate::billboard::BillboardVs::new(set, Mat4::IDENTITY, view, vp, 0.0);
        let fs = StdFs {
            material,
            lights: &lights,
            eye,
            ambient: Vec3::splat(0.15),
        };
        let s = device.draw(
            &mut RenderTargets::new().color(&mut hdr).depth(&mut depth),
            &material_pipeline(material),
            &vs,
            &fs,
            &Draw::new(&quad)
                .indexed(Indices::U32(&quad_indices))
                .instances(u32::try_from(set.items.len()).unwrap_or(u32::MAX)),
        )?;
        stats.add(&s);
    }
    Ok((resolve(&hdr, ssaa, settings.width, settings.height)?, stats))
}

/// The order instances are drawn in: opaque and masked first (scene order), then blended
/// ones farthest first (by the view-space depth of their bounds' centre).
pub fn draw_order(scene: &Scene, view: Mat4) -> Vec<&Instance> {
    let mut order: Vec<&Instance> = scene.instances.iter().collect();
    let blended = |i: &Instance| {
        scene
            .materials
            .get(i.material)
            .is_some_and(|m| m.alpha_mode == AlphaMode::Blend)
    };
    let view_depth = |i: &Instance| {
        let (lo, hi) = i.mesh.bounds();
        -(view * i.world).transform_point3((lo + hi) * 0.5).z
    };
    order.sort_by(|a, b| match (blended(a), blended(b)) {
        (false, true) => std::cmp::Ordering::Less,
        (true, false) => std::cmp::Ordering::Greater,
        (true, true) => view_depth(b).total_cmp(&view_depth(a)),
        (false, false) => std::cmp::Ordering::Equal,
    });
    order
}

/// Box-filters a supersampled linear image down by `factor` into a linear RGBA32F target.
pub fn resolve(
    src: &ColorTarget,
    factor: u32,
    width: u32,
    height: u32,
) -> Result<ColorTarget, Error> {
    let mut out = ColorTarget::new(width, height, ColorFormat::Rgba32Float)?;
    let lin = src.read_linear();
    let sw = src.width() as usize;
    let k = (factor * factor) as f32;
    let mut px = [0u8; 16];
    let mut data = Vec::with_capacity((width * height * 16) as usize);
    for y in 0..height as usize {
        for x in 0..width as usize {
            let mut acc = Vec4::ZERO;
            for dy in 0..factor as usize {
                for dx in 0..factor as usize {
                    acc += lin[(y * factor as usize + dy) * sw + x * factor as usize + dx];
                }
            }
            ColorFormat::Rgba32Float.encode(acc / k, &mut px);
            data.extend_from_slice(&px);
        }
    }
    out.write_pixels(&data)?;
    Ok(out)
}
