//! Wavefront OBJ meshes: positions, normals and uvs from tobj; tangents from MikkTSpace;
//! dpdu/dpdv from each triangle's uv gradient.

use super::{Mesh, orthonormal_tangent};
use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

/// Why an OBJ file could not become a mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjError(pub String);

impl fmt::Display for ObjError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ObjError {}

impl Mesh {
    /// Reads an OBJ file; see [`Mesh::from_obj_bytes`].
    pub fn load_obj(path: &Path) -> Result<Mesh, ObjError> {
        let bytes = std::fs::read(path).map_err(|e| ObjError(format!("cannot read: {e}")))?;
        Mesh::from_obj_bytes(&bytes)
    }

    /// Parses OBJ text into one mesh (all its groups and objects together; polygons are
    /// triangulated, points and lines dropped, `mtllib`/`usemtl` ignored: the scene gives
    /// the material). OBJ's v runs up the image, so v is flipped to the top-left origin.
    /// Missing or zero normals are made smooth (area-weighted, shared across uv seams);
    /// without uvs, dpdu/dpdv are zero and tangents are an arbitrary unit vector orthogonal
    /// to the normal.
    pub fn from_obj_bytes(bytes: &[u8]) -> Result<Mesh, ObjError> {
        let options = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
        // tobj is third-party code over user input: a panic in it becomes an error here.
        let loaded = std::panic::catch_unwind(|| {
            let mut reader = bytes;
            tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::GenericFailure))
        })
        .map_err(|_| ObjError("the OBJ parser failed on this file".into()))?;
        let (models, _materials) = loaded.map_err(|e| ObjError(e.to_string()))?;

        let mut m = Mesh::default();
        let mut given_normals = Vec::new();
        for model in &models {
            let t = &model.mesh;
            let base = m.positions.len();
            let count = t.positions.len() / 3;
            m.positions.extend(t.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
            if t.texcoords.len() == 2 * count {
                m.uvs.extend(t.texcoords.chunks_exact(2).map(|c| Vec2::new(c[0], 1.0 - c[1])));
            } else {
                m.uvs.extend(std::iter::repeat_n(Vec2::ZERO, count));
            }
            if t.normals.len() == 3 * count {
                given_normals.extend(t.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
            } else {
                given_normals.extend(std::iter::repeat_n(Vec3::ZERO, count));
            }
            for &i in &t.indices {
                let i = base + i as usize;
                if i >= base + count {
                    return Err(ObjError("a face refers to a vertex that does not exist".into()));
                }
                let i = u32::try_from(i).map_err(|_| ObjError("too many vertices".into()))?;
                m.indices.push(i);
            }
        }
        if m.indices.is_empty() {
            return Err(ObjError("the file has no faces".into()));
        }
        if !m.positions.iter().all(|p| p.is_finite()) || !m.uvs.iter().all(|uv| uv.is_finite()) {
            return Err(ObjError("the file has a coordinate that is not a finite number".into()));
        }

        let smooth = smooth_normals(&m.positions, &m.indices);
        m.normals = given_normals.iter().zip(&smooth).map(|(given, smooth)| given.try_normalize().unwrap_or(*smooth)).collect();
        (m.dpdu, m.dpdv) = uv_derivatives(&m.positions, &m.uvs, &m.indices);
        m.tangents = mikk_tangents(&m);
        Ok(m)
    }
}

/// Area-weighted vertex normals, summed over all vertices at the same position so that
/// uv seams (split vertices) do not show as creases. A vertex with no area around it
/// gets +Y: any unit vector is as right as any other there, and it must not be NaN.
fn smooth_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    let mut by_position: HashMap<[u32; 3], Vec3> = HashMap::new();
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i as usize]);
        // The cross product's length is twice the area: larger faces weigh more.
        let g = (b - a).cross(c - a);
        if g.is_finite() {
            for p in [a, b, c] {
                *by_position.entry(key(p)).or_default() += g;
            }
        }
    }
    positions.iter().map(|p| by_position.get(&key(*p)).and_then(|n| n.try_normalize()).unwrap_or(Vec3::Y)).collect()
}

/// P_u and P_v from each triangle's positions and uvs (solving
/// [e1 e2] = [P_u P_v]·[[du1 du2] [dv1 dv2]]), averaged over the triangles at each vertex.
/// Triangles whose uvs have no area (degenerate mapping) contribute nothing.
fn uv_derivatives(positions: &[Vec3], uvs: &[Vec2], indices: &[u32]) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = positions.len();
    let (mut du, mut dv, mut count) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n], vec![0u32; n]);
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let (e1, e2) = (positions[b] - positions[a], positions[c] - positions[a]);
        let (d1, d2) = (uvs[b] - uvs[a], uvs[c] - uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-12 {
            continue;
        }
        let pu = (e1 * d2.y - e2 * d1.y) / det;
        let pv = (e2 * d1.x - e1 * d2.x) / det;
        if !(pu.is_finite() && pv.is_finite()) {
            continue;
        }
        for i in [a, b, c] {
            du[i] += pu;
            dv[i] += pv;
            count[i] += 1;
        }
    }
    for i in 0..n {
        if count[i] > 0 {
            du[i] /= count[i] as f32;
            dv[i] /= count[i] as f32;
        }
    }
    (du, dv)
}

/// MikkTSpace tangents (the de-facto standard baked normal maps assume). Where it yields
/// none (degenerate uvs with no neighbour to borrow from), the tangent follows dpdu, or is
/// any unit vector orthogonal to the normal. Handedness follows the same rule as the
/// procedural shapes: +1 where w·cross(n, t) points along +v.
fn mikk_tangents(m: &Mesh) -> Vec<Vec4> {
    struct Geometry<'m> {
        m: &'m Mesh,
        out: Vec<Option<[f32; 4]>>,
    }
    impl Geometry<'_> {
        fn vertex(&self, face: usize, vert: usize) -> usize {
            self.m.indices[face * 3 + vert] as usize
        }
    }
    impl bevy_mikktspace::Geometry for Geometry<'_> {
        fn num_faces(&self) -> usize {
            self.m.indices.len() / 3
        }
        fn num_vertices_of_face(&self, _face: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.m.positions[self.vertex(face, vert)].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            self.m.normals[self.vertex(face, vert)].to_array()
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            self.m.uvs[self.vertex(face, vert)].to_array()
        }
        fn set_tangent(&mut self, space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
            // One tangent per vertex: corners that share a vertex share (position, normal, uv),
            // which is what MikkTSpace welds on, so they get the same answer.
            let i = self.vertex(face, vert);
            if let Some(space) = space {
                self.out[i] = Some(space.tangent_encoded());
            }
        }
    }
    let mut g = Geometry { m, out: vec![None; m.vertex_count()] };
    // Its error type has no variants, but vertices may still get none. A panic on some
    // geometry nobody foresaw leaves the vertices it did not reach to the fallback.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| bevy_mikktspace::generate_tangents(&mut g)));
    (0..m.vertex_count())
        .map(|i| {
            let n = m.normals[i];
            let candidate = g.out[i].map_or(m.dpdu[i], |t| Vec3::new(t[0], t[1], t[2]));
            let t = orthonormal_tangent(n, candidate);
            let b = n.cross(t);
            let w = match g.out[i] {
                _ if b.dot(m.dpdv[i]) > 0.0 => 1.0,
                _ if b.dot(m.dpdv[i]) < 0.0 => -1.0,
                Some(t) if t[3] > 0.0 => 1.0,
                _ => -1.0,
            };
            t.extend(w)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::checks::*;

    /// A unit quad in XY facing +Z, uv over it (OBJ's v up), as two triangles of one polygon.
    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

    #[test]
    fn quad_with_uvs_and_normals() {
        let m = Mesh::from_obj_bytes(QUAD.as_bytes()).unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.triangle_count(), 2);
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        // v flipped to the top-left origin: the OBJ's (0, 0) corner is the bottom left.
        assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
        for i in 0..4 {
            // Exact: edges, uv differences and the determinant are small integers.
            assert_eq!(m.dpdu[i], Vec3::X);
            assert_eq!(m.dpdv[i], Vec3::NEG_Y);
            // Measured 0; MikkTSpace normalises on the way: 2 ulp of 1.
            assert!((m.tangents[i].truncate() - Vec3::X).length() < 2.4e-7);
            // Unmirrored texture, v down: the same handedness as the procedural shapes.
            assert_eq!(m.tangents[i].w, -1.0);
        }
    }

    #[test]
    fn mirrored_uvs_flip_handedness() {
        let mirrored = QUAD.replace("vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1", "vt 1 0\nvt 0 0\nvt 0 1\nvt 1 1");
        let m = Mesh::from_obj_bytes(mirrored.as_bytes()).unwrap();
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        // Measured 0; MikkTSpace normalises on the way: 2 ulp of 1.
        assert!(m.tangents.iter().all(|t| t.w == 1.0 && (t.truncate() + Vec3::X).length() < 2.4e-7));
    }

    #[test]
    fn missing_normals_and_uvs() {
        // A tetrahedron, counter-clockwise from outside, no vn and no vt.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let m = Mesh::from_obj_bytes(text.as_bytes()).unwrap();
        assert_well_formed(&m);
        assert!(m.dpdu.iter().chain(&m.dpdv).all(|d| *d == Vec3::ZERO));
        // The smooth normal at the origin corner points away from the body: by symmetry it is
        // −(1, 1, 1)/√3. Exact: the three faces' cross products there are integer vectors
        // summing to (−1, −1, −1), normalised by the same glam code as here.
        assert_eq!(m.normals[0], Vec3::splat(-1.0).normalize());
    }

    #[test]
    fn degenerate_triangles_make_no_nan() {
        // Zero-area faces, repeated uvs, a zero normal.
        let text = "v 0 0 0\nv 0 0 0\nv 0 0 0\nv 1 0 0\nvt 0 0\nvn 0 0 0\nf 1/1/1 2/1/1 3/1/1\nf 1/1/1 2/1/1 4/1/1\n";
        let m = Mesh::from_obj_bytes(text.as_bytes()).unwrap();
        assert!(m.is_finite());
        // Lengths and the dot product measured 0 here and below; unit vectors are unit only up
        // to rounding: 2 ulp of 1.
        assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 2.4e-7));
        assert!(m.tangents.iter().all(|t| (t.truncate().length() - 1.0).abs() < 2.4e-7 && t.truncate().dot(Vec3::Y).abs() < 2.4e-7));
        // Coordinates so large that edge products overflow f32.
        let huge = "v 3e38 0 0\nv -3e38 0 0\nv 0 3e38 0\nvt 0 0\nvt 1e-30 0\nvt 0 1e-30\nf 1/1 2/2 3/3\n";
        let m = Mesh::from_obj_bytes(huge.as_bytes()).unwrap();
        assert!(m.is_finite());
        assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 2.4e-7));
    }

    #[test]
    fn bad_files_are_errors_not_panics() {
        for text in [
            "",
            "v 0 0 0\n",
            "f 1 2 3\n",
            "v 0 0 0\nf 0 0 0\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -9 -8 -7\n",
            "v x y z\n",
            "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n",
            "\u{0}\u{ff}garbage",
        ] {
            assert!(Mesh::from_obj_bytes(text.as_bytes()).is_err(), "{text:?} loaded");
        }
        assert!(Mesh::from_obj_bytes(&[0xff, 0xfe, b'v']).is_err());
    }
}
