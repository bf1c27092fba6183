//! Torus around the Y axis: u around the major circle (in XZ), v around the tube.

use super::{MAX_SEGMENTS, Mesh, Sample};
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

/// The torus at (u, v): φ = 2πu around Y starting at +X and turning towards −Z, ψ = 2πv
/// around the tube starting at the outer equator and turning downwards, so an unmirrored
/// texture reads left to right, top to bottom from outside.
pub(crate) fn point(major: f32, minor: f32, u: f32, v: f32) -> Vec3 {
    let (sp, cp) = (TAU * u).sin_cos();
    let (ss, cs) = (TAU * v).sin_cos();
    let ring = major + minor * cs;
    Vec3::new(ring * cp, -minor * ss, -ring * sp)
}

fn sample(major: f32, minor: f32, u: f32, v: f32) -> Sample {
    let (sp, cp) = (TAU * u).sin_cos();
    let (ss, cs) = (TAU * v).sin_cos();
    let ring = major + minor * cs;
    Sample {
        p: point(major, minor, u, v),
        n: Vec3::new(cs * cp, -ss, -cs * sp),
        uv: Vec2::new(u, v),
        pu: TAU * ring * Vec3::new(-sp, 0.0, -cp),
        pv: TAU * minor * Vec3::new(-ss * cp, -cs, ss * sp),
        // Independent of the radii, so defined where the ring radius is zero (spindle tori).
        t: Vec3::new(-sp, 0.0, -cp),
    }
}

impl Mesh {
    /// A torus with major radius `major` (centre of the tube) and tube radius `minor`,
    /// `segments` (≥ 3) around the major circle and `sides` (≥ 3) around the tube, each
    /// clamped to [3, MAX_SEGMENTS]. Seams at u = 0/1 and v = 0/1 are duplicated.
    pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
        let mut m = Mesh::default();
        m.push_grid(segments.clamp(3, MAX_SEGMENTS), sides.clamp(3, MAX_SEGMENTS), |u, v| sample(major, minor, u, v));
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::checks::*;

    #[test]
    fn surface_normals_and_frames() {
        let (major, minor) = (1.5, 0.4);
        let m = Mesh::torus(major, minor, 20, 10);
        assert_eq!(m.vertex_count(), 21 * 11);
        assert_eq!(m.triangle_count(), 20 * 10 * 2);
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        // Measured 4.0e-4 (dpdu; dpdv 1.6e-4), ×3.
        assert_derivatives_match(&m, |u, v| point(major, minor, u, v), 1.2e-3);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            // Distance from the major circle (in XZ) is the tube radius, along the normal.
            let centre = Vec3::new(p.x, 0.0, p.z).normalize() * major;
            // Measured 1.5e-7 and 5.0e-7, ×3.
            assert!(((*p - centre).length() - minor).abs() < 4.5e-7);
            assert!(((*p - centre) / minor - *n).length() < 1.5e-6);
        }
        assert!(m.tangents.iter().all(|t| t.w == -1.0));
    }

    #[test]
    fn spindle_and_zero_tori_make_no_nan() {
        for m in [Mesh::torus(0.5, 1.0, 8, 8), Mesh::torus(0.0, 0.0, 0, 0), Mesh::torus(1.0, 1.0, 3, 3)] {
            assert!(m.is_finite());
            // Measured 0; a unit vector's length is 1 only up to rounding: 2 ulp of 1.
            assert!(m.tangents.iter().all(|t| (t.truncate().length() - 1.0).abs() < 2.4e-7));
        }
    }
}
