//! Scenes: mesh instances with materials, cameras and lights, as loaded from glTF or OBJ or
//! built in code.
//!
//! Stage: application data, above the pipeline. A scene is plain data; [`crate::render`]
//! turns it into draw calls.
use crate::mesh::Mesh;
use protok::glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use protok::{Sampler, Texture};
use std::sync::Arc;

/// How a material's alpha is used (glTF `alphaMode`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha ignored.
    Opaque,
    /// Fragments with alpha below the cutoff are discarded (alpha test).
    Mask(f32),
    /// Alpha-blended over what is behind, drawn after opaque geometry, back to front.
    Blend,
}

/// A texture coordinate transform (KHR_texture_transform): scale, then rotate, then offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: Vec2,
    /// Radians, counter-clockwise in uv space.
    pub rotation: f32,
    /// Applied first.
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
        }
    }
}

impl UvTransform {
    /// Applies the transform (the matrix `T * R * S` of the extension).
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let s = uv * self.scale;
        let (sin, cos) = self.rotation.sin_cos();
        Vec2::new(cos * s.x + sin * s.y, -sin * s.x + cos * s.y) + self.offset
    }
}

/// A material's use of a texture.
#[derive(Clone, Debug)]
pub struct TextureRef {
    /// The image.
    pub texture: Arc<Texture>,
    /// How it is filtered and wrapped.
    pub sampler: Sampler,
    /// Which texture coordinate set (0 or 1).
    pub uv_set: u32,
    /// KHR_texture_transform.
    pub transform: UvTransform,
}

/// protok's material model: glTF's metallic-roughness parameters, shaded by the standard
/// program of [`crate::render`].
#[derive(Clone, Debug)]
pub struct Material {
    /// Name (for messages and listings).
    pub name: String,
    /// Linear base colour factor.
    pub base_color: Vec4,
    /// Base colour texture (sRGB).
    pub base_color_texture: Option<TextureRef>,
    /// Metalness 0..1.
    pub metallic: f32,
    /// Perceptual roughness 0..1.
    pub roughness: f32,
    /// Metallic (B) and roughness (G) texture.
    pub metallic_roughness_texture: Option<TextureRef>,
    /// Tangent-space normal map and its scale.
    pub normal_texture: Option<(TextureRef, f32)>,
    /// Ambient occlusion (R) and its strength.
    pub occlusion_texture: Option<(TextureRef, f32)>,
    /// Linear emitted colour.
    pub emissive: Vec3,
    /// Emissive texture (sRGB).
    pub emissive_texture: Option<TextureRef>,
    /// Alpha mode.
    pub alpha_mode: AlphaMode,
    /// Whether back faces are drawn (and lit with the flipped normal).
    pub double_sided: bool,
    /// KHR_materials_unlit: the base colour is output as it is.
    pub unlit: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 0.0,
            roughness: 0.5,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive: Vec3::ZERO,
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
        }
    }
}

/// A camera's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective: vertical field of view in radians, aspect (None = the image's), near and
    /// far (None = infinite).
    Perspective {
        /// Vertical field of view (radians).
        yfov: f32,
        /// Width / height; `None` uses the target's.
        aspect: Option<f32>,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance (`None` = infinite).
        zfar: Option<f32>,
    },
    /// Orthographic: half extents and depth range.
    Orthographic {
        /// Half width.
        xmag: f32,
        /// Half height.
        ymag: f32,
        /// Near plane.
        znear: f32,
        /// Far plane.
        zfar: f32,
    },
}

/// A camera: where it is (its world transform) and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Camera-to-world transform (the camera looks down its -Z, up is +Y).
    pub world: Mat4,
    /// Projection.
    pub projection: Projection,
}

impl Camera {
    /// A perspective camera at `eye` looking at `target`.
    pub fn look_at(eye: Vec3, target: Vec3, yfov: f32, znear: f32, zfar: f32) -> Camera {
        Camera {
            world: Mat4::look_at_rh(eye, target, Vec3::Y).inverse(),
            projection: Projection::Perspective {
                yfov,
                aspect: None,
                znear,
                zfar: Some(zfar),
            },
        }
    }

    /// A camera that frames the bounding box `(min, max)` from the front and slightly above.
    pub fn framing(min: Vec3, max: Vec3) -> Camera {
        let centre = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-3);
        let yfov = 0.8f32;
        let dist = radius / (yfov * 0.5).sin() * 1.05;
        let dir = Vec3::new(0.35, 0.45, 1.0).normalize();
        Camera::look_at(
            centre + dir * dist,
            centre,
            yfov,
            (dist - radius).max(dist * 0.01).max(1e-3) * 0.5,
            dist + radius * 2.0,
        )
    }

    /// Eye position in world space.
    pub fn eye(&self) -> Vec3 {
        self.world.w_axis.truncate()
    }

    /// World-to-view matrix.
    pub fn view(&self) -> Mat4 {
        self.world.inverse()
    }

    /// View-to-clip matrix for a target of `aspect` (width / height), clip z in [0, w].
    pub fn projection_matrix(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective {
                yfov,
                aspect: a,
                znear,
                zfar,
            } => {
                let a = a.unwrap_or(aspect);
                match zfar {
                    Some(f) => Mat4::perspective_rh(yfov, a, znear, f),
                    None => Mat4::perspective_infinite_rh(yfov, a, znear),
                }
            }
            Projection::Orthographic {
                xmag,
                ymag,
                znear,
                zfar,
            } => Mat4::orthographic_rh(-xmag, xmag, -ymag, ymag, znear, zfar),
        }
    }
}

/// Kinds of punctual lights (KHR_lights_punctual).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel rays along the light's -Z.
    Directional,
    /// From a point, in all directions.
    Point,
    /// A cone along -Z with inner and outer half angles (radians).
    Spot {
        /// Full intensity inside this angle.
        inner: f32,
        /// Zero outside this angle.
        outer: f32,
    },
}

/// A light in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Kind.
    pub kind: LightKind,
    /// Linear colour.
    pub color: Vec3,
    /// Intensity (lux for directional, candela for point and spot lights).
    pub intensity: f32,
    /// Range beyond which a point or spot light has no effect (`None` = infinite).
    pub range: Option<f32>,
    /// Position (point, spot).
    pub position: Vec3,
    /// Direction the light travels (directional, spot), normalised.
    pub direction: Vec3,
}

/// A mesh placed in the world with a material.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The geometry.
    pub mesh: Arc<Mesh>,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Object-to-world transform.
    pub world: Mat4,
}

impl Instance {
    /// The normal matrix (inverse transpose of the world matrix's upper 3x3).
    pub fn normal_matrix(&self) -> Mat3 {
        Mat3::from_mat4(self.world).inverse().transpose()
    }
}

/// A scene.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Name (file stem or built-in name).
    pub name: String,
    /// Placed meshes, in draw order.
    pub instances: Vec<Instance>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Cameras, in file order.
    pub cameras: Vec<Camera>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Billboard sets (drawn by effects with a `draw = "billboards"` pass).
    pub billboards: Vec<BillboardSet>,
    /// Background colour (linear).
    pub background: Vec4,
}

/// How a billboard turns toward the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BillboardKind {
    /// Screen-aligned: the normal is perpendicular to the projection plane (along the view
    /// axis) and up is the camera's up. Particles, text, lens flares.
    Screen,
    /// World-oriented with the normal perpendicular to the projection plane and up as close
    /// to the given world direction as that allows (clouds seen from afar).
    WorldViewPlane {
        /// The world up the billboard keeps.
        up: Vec3,
    },
    /// World-oriented with the normal toward the camera's position (clouds around the
    /// viewer: no shearing at the edges of a wide view).
    WorldToCamera {
        /// The world up the billboard keeps.
        up: Vec3,
    },
    /// Axial: rotates only about a fixed world axis to face the camera (trees).
    Axial {
        /// The axis (the billboard's up).
        axis: Vec3,
    },
}

/// The billboard's frame for a camera: (right, up, normal), orthonormal and right-handed
/// (`right × up = normal`), the normal on the camera's side.
///
/// ```
/// use protok_scene::scene::{billboard_basis, BillboardKind};
/// use protok::glam::{Mat4, Vec3};
/// let camera = Mat4::look_at_rh(Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y).inverse();
/// let (_, up, normal) = billboard_basis(BillboardKind::Axial { axis: Vec3::Y }, Vec3::ZERO, camera);
/// assert_eq!(up, Vec3::Y);
/// assert!((normal - Vec3::Z).length() < 1e-6); // toward the camera, about the axis
/// ```
pub fn billboard_basis(
    kind: BillboardKind,
    centre: Vec3,
    camera_world: Mat4,
) -> (Vec3, Vec3, Vec3) {
    let cam_right = camera_world.x_axis.truncate().normalize_or(Vec3::X);
    let cam_up = camera_world.y_axis.truncate().normalize_or(Vec3::Y);
    let cam_back = camera_world.z_axis.truncate().normalize_or(Vec3::Z);
    let eye = camera_world.w_axis.truncate();
    // An orthonormal frame from a normal and an approximate up (camera up when parallel).
    let frame = |normal: Vec3, up: Vec3| {
        let mut right = up.cross(normal);
        if right.length_squared() < 1e-10 {
            right = cam_up.cross(normal);
        }
        let right = right.normalize_or(cam_right);
        (right, normal.cross(right), normal)
    };
    match kind {
        BillboardKind::Screen => (cam_right, cam_up, cam_back),
        BillboardKind::WorldViewPlane { up } => frame(cam_back, up),
        BillboardKind::WorldToCamera { up } => frame((eye - centre).normalize_or(cam_back), up),
        BillboardKind::Axial { axis } => {
            let axis = axis.normalize_or(Vec3::Y);
            let to_eye = eye - centre;
            let n = (to_eye - axis * to_eye.dot(axis)).normalize_or(cam_back);
            (axis.cross(n).normalize_or(cam_right), axis, n)
        }
    }
}

/// One billboard of a set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Billboard {
    /// Centre (world).
    pub position: Vec3,
    /// Width and height (world units).
    pub size: Vec2,
    /// Rotation in the billboard's plane (radians, counter-clockwise).
    pub rotation: f32,
    /// Offset into the flipbook animation, in frames.
    pub phase: f32,
    /// Linear colour the texture is multiplied by (vertex colour).
    pub color: Vec4,
}

/// Billboards sharing a kind, a material (usually an alpha-mapped texture) and a flipbook
/// animation: drawn as one instanced draw of a quad.
#[derive(Clone, Debug)]
pub struct BillboardSet {
    /// Name (for listings).
    pub name: String,
    /// How they turn toward the camera.
    pub kind: BillboardKind,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// The billboards.
    pub items: Vec<Billboard>,
    /// Flipbook grid of the texture: columns and rows of animation frames, row by row
    /// from the top left; (1, 1) = no animation.
    pub frames: (u32, u32),
    /// Animation frames per second.
    pub fps: f32,
}

impl Scene {
    /// World-space bounding box of every instance and billboard (`None` for an empty
    /// scene).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for inst in &self.instances {
            for p in &inst.mesh.positions {
                let w = inst.world.transform_point3(*p);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        for b in self.billboards.iter().flat_map(|s| &s.items) {
            let r = Vec3::splat(b.size.max_element() * 0.5);
            lo = lo.min(b.position - r);
            hi = hi.max(b.position + r);
        }
        (lo.x <= hi.x).then_some((lo, hi))
    }

    /// The scene's first camera, or one that frames its bounds.
    pub fn default_camera(&self) -> Camera {
        if let Some(c) = self.cameras.first() {
            return *c;
        }
        let (lo, hi) = self
            .bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        Camera::framing(lo, hi)
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// Places a mesh.
    pub fn add(&mut self, mesh: Arc<Mesh>, material: usize, world: Mat4) {
        self.instances.push(Instance {
            mesh,
            material,
            world,
        });
    }
}
