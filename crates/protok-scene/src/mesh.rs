//! Indexed triangle meshes with the usual vertex attributes.
//!
//! A [`Mesh`] is a structure of arrays: one `Vec` per attribute, all of the same length (or
//! empty, for the optional ones), and a triangle list of indices, counter-clockwise seen from
//! outside (front faces under protok's default `FrontFace::Ccw`).
//!
//! Tangent frames follow Lengyel's convention: the tangent `T` points along increasing `u`,
//! the bitangent along increasing `v`, and `B = w * cross(N, T)` with the handedness `w`
//! (+1 or -1) stored in the tangent's fourth component.
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals (one per position, or empty).
    pub normals: Vec<Vec3>,
    /// Texture coordinates (one per position, or empty).
    pub uvs: Vec<Vec2>,
    /// A second set of texture coordinates (lightmaps, detail maps); empty if none.
    pub uvs1: Vec<Vec2>,
    /// Unit tangents in xyz, handedness (+1 or -1) in w; empty if none.
    pub tangents: Vec<Vec4>,
    /// Vertex colours (linear RGBA); empty if none.
    pub colors: Vec<Vec4>,
    /// A triangle list, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The triangles, as index triples.
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]])
    }

    /// The axis-aligned bounding box `(min, max)` of the positions; `(0, 0)` when empty.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.positions.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// Checks the mesh is well formed: every attribute either empty (normals, uvs and the
    /// optional ones) or one per position, whole triangles, indices in range and every value
    /// finite. The error says what is wrong first.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        let check_len = |name: &str, len: usize| {
            if len != 0 && len != n {
                Err(format!("{len} {name} for {n} positions"))
            } else {
                Ok(())
            }
        };
        check_len("normals", self.normals.len())?;
        check_len("uvs", self.uvs.len())?;
        check_len("uvs1", self.uvs1.len())?;
        check_len("tangents", self.tangents.len())?;
        check_len("colors", self.colors.len())?;
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!(
                "{} indices do not make whole triangles",
                self.indices.len()
            ));
        }
        if let Some((i, &v)) = self
            .indices
            .iter()
            .enumerate()
            .find(|(_, &v)| v as usize >= n)
        {
            return Err(format!("index {i} is {v}, out of range for {n} vertices"));
        }
        fn finite<T: Copy>(name: &str, v: &[T], ok: impl Fn(T) -> bool) -> Result<(), String> {
            match v.iter().position(|&x| !ok(x)) {
                Some(i) => Err(format!("{name}[{i}] is not finite")),
                None => Ok(()),
            }
        }
        finite("positions", &self.positions, Vec3::is_finite)?;
        finite("normals", &self.normals, Vec3::is_finite)?;
        finite("uvs", &self.uvs, Vec2::is_finite)?;
        finite("uvs1", &self.uvs1, Vec2::is_finite)?;
        finite("tangents", &self.tangents, Vec4::is_finite)?;
        finite("colors", &self.colors, Vec4::is_finite)?;
        Ok(())
    }

    /// Recomputes smooth vertex normals: the area-weighted average of the geometric normals
    /// `(b - a) x (c - a)` of the triangles around each vertex (so counter-clockwise faces
    /// give outward normals). Vertices with no triangle of any area get `+Y`.
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for [a, b, c] in self.triangles() {
            let (pa, pb, pc) = (
                self.positions[a as usize],
                self.positions[b as usize],
                self.positions[c as usize],
            );
            // The cross product's length is twice the area: area weighting for free.
            let n = (pb - pa).cross(pc - pa);
            acc[a as usize] += n;
            acc[b as usize] += n;
            acc[c as usize] += n;
        }
        self.normals = acc.into_iter().map(|n| n.normalize_or(Vec3::Y)).collect();
    }

    /// Recomputes per-vertex tangents from positions, uvs and normals (Lengyel's method):
    /// each triangle's `dP/du` and `dP/dv` are accumulated at its vertices, the sum of
    /// `dP/du` is Gram-Schmidt orthogonalised against the normal, and `w` is the sign that
    /// makes `w * cross(N, T)` agree with the accumulated `dP/dv`.
    ///
    /// Normals are computed first when missing. Where uvs are missing or degenerate, the
    /// tangent is any unit vector orthogonal to the normal, with `w = 1`.
    pub fn compute_tangents(&mut self) {
        if self.normals.len() != self.positions.len() {
            self.compute_normals();
        }
        let n = self.positions.len();
        let mut tan_u = vec![Vec3::ZERO; n];
        let mut tan_v = vec![Vec3::ZERO; n];
        if self.uvs.len() == n {
            for [a, b, c] in self.triangles() {
                let (a, b, c) = (a as usize, b as usize, c as usize);
                let e1 = self.positions[b] - self.positions[a];
                let e2 = self.positions[c] - self.positions[a];
                let d1 = self.uvs[b] - self.uvs[a];
                let d2 = self.uvs[c] - self.uvs[a];
                let det = d1.x * d2.y - d2.x * d1.y;
                if det.abs() <= f32::EPSILON * (d1.length_squared() + d2.length_squared()) {
                    continue;
                }
                let r = 1.0 / det;
                let sdir = (e1 * d2.y - e2 * d1.y) * r;
                let tdir = (e2 * d1.x - e1 * d2.x) * r;
                if !(sdir.is_finite() && tdir.is_finite()) {
                    continue;
                }
                for i in [a, b, c] {
                    tan_u[i] += sdir;
                    tan_v[i] += tdir;
                }
            }
        }
        self.tangents = (0..n)
            .map(|i| {
                let nrm = self.normals[i].normalize_or(Vec3::Y);
                let t = tan_u[i] - nrm * nrm.dot(tan_u[i]);
                let t = match t.try_normalize() {
                    Some(t) => t,
                    None => {
                        // No usable u direction: any tangent will do, built from v if there
                        // is one so the frame keeps its orientation.
                        let b = tan_v[i] - nrm * nrm.dot(tan_v[i]);
                        match b.try_normalize() {
                            Some(b) => b.cross(nrm),
                            None => nrm.any_orthonormal_vector(),
                        }
                    }
                };
                let w = if nrm.cross(t).dot(tan_v[i]) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                t.extend(w)
            })
            .collect();
    }

    /// Recomputes per-vertex tangents with MikkTSpace (Mikkelsen's algorithm, as Blender,
    /// glTF and most baking tools use it, through the `mikktspace` crate), so normal maps
    /// baked by those tools decode without seams. The convention is the same as
    /// [`compute_tangents`](Self::compute_tangents)': `T` along increasing `u`, handedness
    /// `w` (+1 or -1) with the bitangent `B = w * cross(N, T)` along increasing `v`.
    ///
    /// MikkTSpace computes a tangent per triangle corner. Where the corners that share a
    /// vertex get different tangents (uv seams, mirrored uvs, hard edges in uv space), the
    /// vertex is split: a copy with every attribute of the original is appended for each
    /// further tangent, and those corners' indices point to it. A mesh whose corners agree
    /// keeps its vertices and indices as they are.
    ///
    /// Normals are computed first when missing. Fails, leaving the mesh unchanged, when it
    /// does not [`validate`](Self::validate), has no uvs, or MikkTSpace rejects it.
    pub fn compute_tangents_mikktspace(&mut self) -> Result<(), String> {
        self.validate()?;
        let n = self.positions.len();
        if self.uvs.len() != n {
            return Err(format!(
                "MikkTSpace tangents need one uv a vertex: {} uvs for {n} positions",
                self.uvs.len()
            ));
        }
        if self.normals.len() != n {
            self.compute_normals();
        }
        if self.indices.is_empty() {
            self.tangents = self
                .normals
                .iter()
                .map(|nrm| nrm.any_orthonormal_vector().extend(1.0))
                .collect();
            return Ok(());
        }
        let mut geometry = MikkGeometry {
            mesh: self,
            corners: vec![Vec4::ZERO; self.indices.len()],
        };
        if !mikktspace::generate_tangents(&mut geometry) {
            return Err("MikkTSpace could not build a tangent space for the mesh".into());
        }
        let corners = geometry.corners;
        // Corners agree when their handedness is equal and their tangents within ~0.8 degree.
        let same = |a: Vec4, b: Vec4| a.w == b.w && a.truncate().dot(b.truncate()) > 0.9999;
        let mut tangents: Vec<Option<Vec4>> = vec![None; n];
        let mut copies: Vec<(usize, Vec4)> = Vec::new();
        let mut copies_of: std::collections::HashMap<usize, Vec<u32>> = Default::default();
        let mut indices = self.indices.clone();
        for (k, &c) in corners.iter().enumerate() {
            let i = indices[k] as usize;
            let nrm = self.normals[i].normalize_or(Vec3::Y);
            let d = c.truncate() - nrm * nrm.dot(c.truncate());
            let t = d
                .try_normalize()
                .unwrap_or_else(|| nrm.any_orthonormal_vector())
                .extend(if c.w < 0.0 { -1.0 } else { 1.0 });
            match tangents[i] {
                None => tangents[i] = Some(t),
                Some(s) if same(s, t) => {}
                Some(_) => {
                    let list = copies_of.entry(i).or_default();
                    let found = list
                        .iter()
                        .copied()
                        .find(|&j| same(copies[j as usize - n].1, t));
                    let j = match found {
                        Some(j) => j,
                        None => {
                            let j = (n + copies.len()) as u32;
                            copies.push((i, t));
                            list.push(j);
                            j
                        }
                    };
                    indices[k] = j;
                }
            }
        }
        fn append<T: Copy>(v: &mut Vec<T>, n: usize, copies: &[(usize, Vec4)]) {
            if v.len() == n {
                v.extend(copies.iter().map(|&(i, _)| v[i]).collect::<Vec<T>>());
            }
        }
        let mut out: Vec<Vec4> = tangents
            .iter()
            .zip(&self.normals)
            .map(|(t, nrm)| t.unwrap_or_else(|| nrm.any_orthonormal_vector().extend(1.0)))
            .collect();
        out.extend(copies.iter().map(|&(_, t)| t));
        append(&mut self.positions, n, &copies);
        append(&mut self.normals, n, &copies);
        append(&mut self.uvs, n, &copies);
        append(&mut self.uvs1, n, &copies);
        append(&mut self.colors, n, &copies);
        self.tangents = out;
        self.indices = indices;
        Ok(())
    }

    /// Reverses the winding of every triangle (turns the mesh inside out for culling).
    pub fn flip_winding(&mut self) {
        for t in self.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }

    /// Drops the vertices no triangle uses (keeping the others' order) and renumbers the
    /// indices.
    pub fn remove_unused_vertices(&mut self) {
        let n = self.positions.len();
        let mut used = vec![false; n];
        for &i in &self.indices {
            used[i as usize] = true;
        }
        if used.iter().all(|&u| u) {
            return;
        }
        let mut remap = vec![u32::MAX; n];
        for (next, (i, _)) in used.iter().enumerate().filter(|(_, &u)| u).enumerate() {
            remap[i] = next as u32;
        }
        fn keep<T: Copy>(v: &mut Vec<T>, used: &[bool]) {
            if v.len() == used.len() {
                let mut k = used.iter();
                v.retain(|_| *k.next().expect("one flag a vertex"));
            }
        }
        keep(&mut self.positions, &used);
        keep(&mut self.normals, &used);
        keep(&mut self.uvs, &used);
        keep(&mut self.uvs1, &used);
        keep(&mut self.tangents, &used);
        keep(&mut self.colors, &used);
        for i in &mut self.indices {
            *i = remap[*i as usize];
        }
    }

    /// Transforms the mesh by an affine matrix: positions as points, normals by the inverse
    /// transpose, tangents as directions (renormalised and re-orthogonalised). A mirroring
    /// matrix (negative determinant) also reverses the triangles' winding and the tangents'
    /// handedness, so the mesh stays counter-clockwise from outside.
    pub fn transform(&mut self, m: &Mat4) {
        let linear = Mat3::from_mat4(*m);
        let normal_matrix = linear.inverse().transpose();
        let mirrored = linear.determinant() < 0.0;
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = (normal_matrix * *n).normalize_or(Vec3::Y);
        }
        for (i, t) in self.tangents.iter_mut().enumerate() {
            let mut d = linear * t.truncate();
            if let Some(&n) = self.normals.get(i) {
                d -= n * n.dot(d);
            }
            let d = d.normalize_or(Vec3::X);
            let w = if mirrored { -t.w } else { t.w };
            *t = d.extend(w);
        }
        if mirrored {
            self.flip_winding();
        }
    }

    /// Appends another mesh (its indices offset past this mesh's vertices). An attribute
    /// that only one of the two meshes has is filled with defaults for the other's vertices:
    /// `+Y` normals, zero uvs, `(1, 0, 0, 1)` tangents and white colours.
    pub fn merge(&mut self, other: &Mesh) {
        let (n0, n1) = (self.positions.len(), other.positions.len());
        let base = n0 as u32;
        fn join<T: Copy>(a: &mut Vec<T>, b: &[T], n0: usize, n1: usize, default: T) {
            if a.is_empty() && b.is_empty() {
                return;
            }
            if a.len() != n0 {
                a.resize(n0, default);
            }
            if b.len() == n1 {
                a.extend_from_slice(b);
            } else {
                a.resize(n0 + n1, default);
            }
        }
        join(&mut self.normals, &other.normals, n0, n1, Vec3::Y);
        join(&mut self.uvs, &other.uvs, n0, n1, Vec2::ZERO);
        join(&mut self.uvs1, &other.uvs1, n0, n1, Vec2::ZERO);
        join(
            &mut self.tangents,
            &other.tangents,
            n0,
            n1,
            Vec4::new(1.0, 0.0, 0.0, 1.0),
        );
        join(&mut self.colors, &other.colors, n0, n1, Vec4::ONE);
        self.positions.extend_from_slice(&other.positions);
        self.indices.extend(other.indices.iter().map(|&i| i + base));
    }
}

/// A mesh as the `mikktspace` crate reads it (triangles, one corner at a time), with the
/// tangent it writes for each corner.
struct MikkGeometry<'a> {
    mesh: &'a Mesh,
    corners: Vec<Vec4>,
}

impl MikkGeometry<'_> {
    #[inline]
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.vertex(face, vert)].to_array()
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        if let Some(c) = self.corners.get_mut(face * 3 + vert) {
            *c = Vec4::from_array(tangent);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> Mesh {
        // A unit square in the xy plane facing +z, uv with v down (row 0 at the top).
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            uvs: vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        }
    }

    #[test]
    fn normals_and_tangents_of_a_quad() {
        let mut m = quad();
        m.compute_tangents();
        for (n, t) in m.normals.iter().zip(&m.tangents) {
            assert!((*n - Vec3::Z).length() < 1e-6, "{n}");
            assert!((t.truncate() - Vec3::X).length() < 1e-6, "{t}");
            // v grows downwards (-y) = -(N x T) = -(Z x X) = -Y: w = -1.
            assert_eq!(t.w, -1.0);
        }
        m.validate().unwrap();
    }

    #[test]
    fn mikktspace_tangents_of_a_quad_match_lengyel_and_split_mirrored_uvs() {
        let mut lengyel = quad();
        lengyel.compute_tangents();
        let mut mikk = quad();
        mikk.compute_tangents_mikktspace().unwrap();
        assert_eq!(mikk.vertex_count(), 4);
        for (a, b) in mikk.tangents.iter().zip(&lengyel.tangents) {
            assert!((*a - *b).length() < 1e-5, "{a} vs {b}");
        }
        // Fold the second triangle's uvs over its first edge (vertex 3's u from 0 to 2):
        // it is then mirrored in uv space, so the vertices both triangles share (0 and 2,
        // same position, normal and uv) need the other handedness there and are split.
        let mut mirrored = quad();
        mirrored.uvs[3] = Vec2::new(2.0, 0.0);
        mirrored.compute_tangents_mikktspace().unwrap();
        mirrored.validate().unwrap();
        assert_eq!(mirrored.vertex_count(), 6);
        let w: Vec<f32> = mirrored
            .triangles()
            .flatten()
            .map(|i| mirrored.tangents[i as usize].w)
            .collect();
        assert!(w[..3].iter().all(|&w| w == -1.0), "{w:?}");
        assert!(w[3..].iter().all(|&w| w == 1.0), "{w:?}");
        assert!(Mesh::new().compute_tangents_mikktspace().is_ok());
        let mut no_uvs = quad();
        no_uvs.uvs.clear();
        assert!(no_uvs.compute_tangents_mikktspace().is_err());
    }

    #[test]
    fn counts_bounds_and_validation() {
        let m = quad();
        assert_eq!((m.vertex_count(), m.triangle_count()), (4, 2));
        assert_eq!(m.bounds(), (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));
        m.validate().unwrap();
        let mut bad = m.clone();
        bad.indices[4] = 9;
        assert!(bad.validate().unwrap_err().contains("out of range"));
        let mut bad = m.clone();
        bad.normals = vec![Vec3::Z; 3];
        assert!(bad.validate().unwrap_err().contains("normals"));
        let mut bad = m.clone();
        bad.positions[1].x = f32::NAN;
        assert!(bad.validate().unwrap_err().contains("positions[1]"));
        let mut bad = m;
        bad.indices.pop();
        assert!(bad.validate().is_err());
    }

    #[test]
    fn transform_uses_the_inverse_transpose_and_keeps_winding_outward() {
        let mut m = quad();
        m.compute_tangents();
        // A non-uniform scale shears normals if transformed as directions.
        let mut sheared = m.clone();
        sheared.positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        sheared.compute_normals();
        let expect = sheared.normals[0];
        let mut t = m.clone();
        let shear = Mat4::from_cols(Vec4::X + Vec4::Z, Vec4::Y, Vec4::Z, Vec4::W);
        t.transform(&shear);
        assert!((t.normals[0] - expect).length() < 1e-5, "{}", t.normals[0]);
        assert!(t.normals[0].dot(t.tangents[0].truncate()).abs() < 1e-5);

        // A mirror keeps faces counter-clockwise from their normal's side.
        let mut mirrored = m.clone();
        mirrored.transform(&Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        let [a, b, c] = mirrored.triangles().next().unwrap();
        let p = &mirrored.positions;
        let g = (p[b as usize] - p[a as usize]).cross(p[c as usize] - p[a as usize]);
        assert!(g.dot(mirrored.normals[a as usize]) > 0.0);
        // And the stored frame matches freshly computed tangents.
        let mut fresh = mirrored.clone();
        fresh.compute_tangents();
        for (x, y) in mirrored.tangents.iter().zip(&fresh.tangents) {
            assert!((*x - *y).length() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn merge_offsets_indices_and_fills_missing_attributes() {
        let mut a = quad();
        let mut b = quad();
        b.colors = vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4];
        b.compute_normals();
        a.merge(&b);
        assert_eq!(a.vertex_count(), 8);
        assert_eq!(&a.indices[6..], &[4, 5, 6, 4, 6, 7]);
        assert_eq!(a.colors.len(), 8);
        assert_eq!(a.colors[0], Vec4::ONE);
        assert_eq!(a.normals.len(), 8);
        a.validate().unwrap();
        let mut e = Mesh::new();
        e.merge(&b);
        assert_eq!(e, b);
    }
}
