//! Planar mirrors: the scene drawn a second time, mirrored about the mirror's plane.
//!
//! For a plane through `P` with unit normal `N`, `F = R(N, +Y) T(-P)` takes the plane onto
//! `y = 0` (translate `P` to the origin, then rotate `N` onto `+Y`); the mirror matrix is
//! `M = F⁻¹ S(1, -1, 1) F` (column vectors; the row-vector texts write `F S F⁻¹`). A pass with
//! `view = "mirror"` draws the scene with every world matrix `W` replaced by `M W` and every
//! light mirrored, a user clip plane that keeps only what lies behind the mirror (what was in
//! front of it, reflected), and the front-face winding flipped (`det M = -1` reverses it).
//!
//! The mirror is the scene's first instance whose material name starts with `mirror`; its
//! plane comes from its first non-degenerate triangle, the normal turned toward the eye.
use crate::lighting::Light;
use crate::registry::VertexStage;
use glam::{Mat3, Mat4, Quat, Vec3, Vec4};
use protok::{VertexIds, VertexOutput};
use protok_scene::render::{StdVaryings, StdVertex};
use protok_scene::scene::{Instance, Material, Scene};

/// Whether a material marks a mirror (its name starts with `mirror`).
pub fn is_mirror(m: &Material) -> bool {
    m.name.starts_with("mirror")
}

/// The mirror matrix about the plane through `p` with normal `n`: `M = F⁻¹ S(1,-1,1) F`,
/// `F = R(n, +Y) T(-p)`. It keeps points of the plane, reverses `n`, and is its own inverse.
///
/// ```
/// use glam::Vec3;
/// use protok_fx::mirror::mirror_matrix;
/// let m = mirror_matrix(Vec3::new(0.0, 1.0, 0.0), Vec3::Y); // the plane y = 1
/// assert!((m.transform_point3(Vec3::new(2.0, 3.0, 4.0)) - Vec3::new(2.0, -1.0, 4.0)).length() < 1e-6);
/// ```
pub fn mirror_matrix(p: Vec3, n: Vec3) -> Mat4 {
    let n = n.normalize_or(Vec3::Y);
    let f = Mat4::from_quat(Quat::from_rotation_arc(n, Vec3::Y)) * Mat4::from_translation(-p);
    f.inverse() * Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0)) * f
}

/// A mirror in the world: a point of its plane and the unit normal on the eye's side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorPlane {
    /// A point of the plane.
    pub point: Vec3,
    /// Unit normal, toward the eye.
    pub normal: Vec3,
}

impl MirrorPlane {
    /// The plane of a mirror instance (its first non-degenerate triangle), the normal
    /// turned toward `eye`.
    pub fn of_instance(inst: &Instance, eye: Vec3) -> Option<MirrorPlane> {
        let pos = &inst.mesh.positions;
        for t in inst.mesh.indices.chunks_exact(3) {
            let v = |i: u32| pos.get(i as usize).map(|p| inst.world.transform_point3(*p));
            let (Some(a), Some(b), Some(c)) = (v(t[0]), v(t[1]), v(t[2])) else {
                continue;
            };
            let n = (b - a).cross(c - a);
            if n.length_squared() > 1e-12 && n.is_finite() {
                let n = n.normalize();
                let n = if n.dot(eye - a) < 0.0 { -n } else { n };
                return Some(MirrorPlane {
                    point: a,
                    normal: n,
                });
            }
        }
        None
    }
    /// The plane of the scene's first mirror.
    pub fn of_scene(scene: &Scene, eye: Vec3) -> Option<MirrorPlane> {
        scene
            .instances
            .iter()
            .filter(|i| scene.materials.get(i.material).is_some_and(is_mirror))
            .find_map(|i| MirrorPlane::of_instance(i, eye))
    }
    /// The mirror matrix of the plane.
    pub fn matrix(&self) -> Mat4 {
        mirror_matrix(self.point, self.normal)
    }
    /// The clip plane `(a, b, c, d)` with `a x + b y + c z + d >= 0` behind the mirror:
    /// reflected geometry is kept there and removed on the eye's side.
    pub fn clip_plane(&self) -> Vec4 {
        (-self.normal).extend(self.normal.dot(self.point))
    }
    /// A light seen in the mirror.
    pub fn reflect_light(&self, l: &Light) -> Light {
        let m = self.matrix();
        Light {
            position: m.transform_point3(l.position),
            direction: m.transform_vector3(l.direction).normalize_or_zero(),
            ..*l
        }
    }
    /// World and normal matrices of an instance seen in the mirror.
    pub fn reflect_instance(&self, world: Mat4) -> (Mat4, Mat3) {
        let w = self.matrix() * world;
        (w, Mat3::from_mat4(w).inverse().transpose())
    }
}

/// A vertex program seen in a mirror: the inner program's output (already given the
/// mirrored world matrix) with clip distance 0 set from the mirror's clip plane, and the
/// tangent's handedness flipped (a reflection reverses the bitangent `N × T`).
pub struct MirroredVs<'a> {
    /// The program that transforms the vertex.
    pub inner: &'a dyn VertexStage,
    /// The clip plane ([`MirrorPlane::clip_plane`]).
    pub plane: Vec4,
}

impl VertexStage for MirroredVs<'_> {
    #[inline]
    fn shade(&self, v: &StdVertex, ids: VertexIds) -> VertexOutput<StdVaryings> {
        let mut o = self.inner.shade(v, ids);
        o.clip_distances[0] = self.plane.truncate().dot(o.varyings.world) + self.plane.w;
        o.varyings.tangent.w = -o.varyings.tangent.w;
        o
    }
}
