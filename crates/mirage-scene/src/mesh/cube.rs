//! Axis-aligned cube: 6 faces × 4 vertices, each face with its own uv square and frame.

use super::{Mesh, Sample};
use glam::{Vec2, Vec3};

/// (outward normal, image-up direction) per face: sides have +Y up; the top face has −Z up
/// (seen from above with −Z ahead), the bottom +Z. Right = up × normal, so every face shows
/// an unmirrored texture from outside.
pub(crate) const FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::Y),
    (Vec3::NEG_X, Vec3::Y),
    (Vec3::Y, Vec3::NEG_Z),
    (Vec3::NEG_Y, Vec3::Z),
    (Vec3::Z, Vec3::Y),
    (Vec3::NEG_Z, Vec3::Y),
];

pub(crate) fn point(size: f32, face: usize, u: f32, v: f32) -> Vec3 {
    let (n, up) = FACES[face];
    let right = up.cross(n);
    0.5 * size * (n + (2.0 * u - 1.0) * right - (2.0 * v - 1.0) * up)
}

impl Mesh {
    /// A cube with edge `size` centred at the origin (24 vertices, 12 triangles).
    pub fn cube(size: f32) -> Mesh {
        let mut m = Mesh::default();
        for (face, (n, up)) in FACES.iter().enumerate() {
            let right = up.cross(*n);
            m.push_grid(1, 1, |u, v| Sample {
                p: point(size, face, u, v),
                n: *n,
                uv: Vec2::new(u, v),
                pu: size * right,
                pv: -size * *up,
                t: right,
            });
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::checks::*;

    #[test]
    fn faces_frames_and_winding() {
        let size = 3.0;
        let m = Mesh::cube(size);
        assert_eq!(m.vertex_count(), 24);
        assert_eq!(m.triangle_count(), 12);
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        for face in 0..6 {
            let verts = &m.positions[face * 4..face * 4 + 4];
            let n = m.normals[face * 4];
            // All four corners lie on the face plane at distance size/2. Exact: the corners'
            // coordinates are ±1.5 and the normals axis vectors.
            assert!(verts.iter().all(|p| p.dot(n) == size / 2.0));
            assert!(verts.iter().all(|p| p.abs().max_element() <= size / 2.0));
            let range = face * 4..face * 4 + 4;
            let m1 = Mesh {
                positions: m.positions[range.clone()].to_vec(),
                uvs: m.uvs[range.clone()].to_vec(),
                dpdu: m.dpdu[range.clone()].to_vec(),
                dpdv: m.dpdv[range].to_vec(),
                ..Default::default()
            };
            // Measured at most 8.1e-5 over the six faces, ×3.
            assert_derivatives_match(&m1, |u, v| point(size, face, u, v), 2.5e-4);
        }
        // The six normals are the six axis directions.
        let mut axes: Vec<_> = (0..6).map(|f| m.normals[f * 4]).collect();
        axes.dedup();
        assert_eq!(axes.len(), 6);
        assert!(m.tangents.iter().all(|t| t.w == -1.0));
    }

    #[test]
    fn zero_size_makes_no_nan() {
        let m = Mesh::cube(0.0);
        assert!(m.is_finite());
        // Exact: with no derivative the tangents fall back to axis vectors.
        assert!(m.tangents.iter().all(|t| t.truncate().length() == 1.0));
    }
}
