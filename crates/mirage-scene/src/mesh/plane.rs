//! Rectangle in the XZ plane facing +Y: u along +X, v along +Z (the top of the image is
//! the −Z edge, as seen from above with −Z ahead).

use super::{Displacement, MAX_SEGMENTS, Mesh, Sample};
use glam::{UVec2, Vec2, Vec3};

pub(crate) fn point(size: Vec2, u: f32, v: f32) -> Vec3 {
    Vec3::new((u - 0.5) * size.x, 0.0, (v - 0.5) * size.y)
}

impl Mesh {
    /// A `size.x` × `size.y` plane centred at the origin, `subdivisions` quads along X and Z
    /// (each clamped to [1, MAX_SEGMENTS]); uv spans [0, 1] over the whole plane.
    pub fn plane(size: Vec2, subdivisions: UVec2) -> Mesh {
        Self::plane_displaced(size, subdivisions, None)
    }

    /// [`Mesh::plane`] with each vertex moved along the normal by `displace` (its derivatives and
    /// normal the displaced surface's, exactly).
    pub fn plane_displaced(size: Vec2, subdivisions: UVec2, displace: Option<&Displacement>) -> Mesh {
        let nu = subdivisions.x.clamp(1, MAX_SEGMENTS);
        let nv = subdivisions.y.clamp(1, MAX_SEGMENTS);
        let mut m = Mesh::default();
        m.push_grid(nu, nv, |u, v| {
            let s = Sample { p: point(size, u, v), n: Vec3::Y, uv: Vec2::new(u, v), pu: Vec3::new(size.x, 0.0, 0.0), pv: Vec3::new(0.0, 0.0, size.y), t: Vec3::X };
            match displace {
                Some(d) => d.apply(s, 0.0),
                None => s,
            }
        });
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::checks::*;

    #[test]
    fn flat_facing_up_with_uv_over_the_plane() {
        let size = Vec2::new(10.0, 4.0);
        let m = Mesh::plane(size, UVec2::new(3, 2));
        assert_eq!(m.vertex_count(), 4 * 3);
        assert_eq!(m.triangle_count(), 3 * 2 * 2);
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        // Measured 2.5e-4 (the plane is linear: all of it is the rounding of p, |p| ≤ 5.4), ×3.
        assert_derivatives_match(&m, |u, v| point(size, u, v), 7.5e-4);
        assert!(m.positions.iter().all(|p| p.y == 0.0));
        assert!(m.normals.iter().all(|n| *n == Vec3::Y));
        assert_eq!(m.bounds(), Some((Vec3::new(-5.0, 0.0, -2.0), Vec3::new(5.0, 0.0, 2.0))));
        // uv (0, 0) is the −X, −Z corner.
        let corner = m.uvs.iter().position(|uv| *uv == Vec2::ZERO).unwrap();
        assert_eq!(m.positions[corner], Vec3::new(-5.0, 0.0, -2.0));
        assert!(m.tangents.iter().all(|t| t.w == -1.0));
    }

    #[test]
    fn zero_size_makes_no_nan() {
        let m = Mesh::plane(Vec2::ZERO, UVec2::ZERO);
        assert!(m.is_finite());
        assert_eq!(m.triangle_count(), 2);
        assert!(m.tangents.iter().all(|t| t.truncate() == Vec3::X));
    }
}
