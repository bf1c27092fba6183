//! UV sphere: u around the Y axis, v from the north pole (v = 0) down to the south pole.

use super::{Displacement, MAX_SEGMENTS, Mesh, Sample, push_quad};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// The sphere's surface at (u, v): φ = 2πu around +Y, θ = πv from +Y. u = 0 is the −X
/// meridian and u grows towards +Z, so an unmirrored texture reads left to right from outside.
pub(crate) fn point(radius: f32, u: f32, v: f32) -> Vec3 {
    radius * direction(u, v)
}

fn direction(u: f32, v: f32) -> Vec3 {
    let (sp, cp) = (TAU * u).sin_cos();
    let (st, ct) = (PI * v).sin_cos();
    Vec3::new(-cp * st, ct, sp * st)
}

fn sample(radius: f32, u: f32, v: f32) -> Sample {
    let (sp, cp) = (TAU * u).sin_cos();
    let (st, ct) = (PI * v).sin_cos();
    Sample {
        p: point(radius, u, v),
        n: direction(u, v),
        uv: Vec2::new(u, v),
        pu: TAU * radius * Vec3::new(sp * st, 0.0, cp * st),
        pv: PI * radius * Vec3::new(-cp * ct, -st, sp * ct),
        // ∂P/∂u / |∂P/∂u|, written without the sin θ factor: at the poles P_u is zero and this
        // is its limit along the meridian of the vertex's u.
        t: Vec3::new(sp, 0.0, cp),
    }
}

impl Mesh {
    /// A UV sphere of `radius` with `segments` (≥ 3) divisions around Y and `rings` (≥ 2)
    /// from pole to pole; counts are clamped to [minimum, MAX_SEGMENTS].
    ///
    /// Each pole is one vertex per segment with u at the segment's middle (a fan, not a
    /// row of zero-area triangles); there `dpdu` is exactly zero (the true derivative) and
    /// the tangent is the limit of the meridian's tangent. The seam at u = 0/1 is duplicated.
    pub fn sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
        Self::sphere_displaced(radius, segments, rings, None)
    }

    /// [`Mesh::sphere`] with each vertex moved along its normal by `displace` (its derivatives
    /// and normal the displaced surface's, exactly).
    pub fn sphere_displaced(radius: f32, segments: u32, rings: u32, displace: Option<&Displacement>) -> Mesh {
        let sample = |u: f32, v: f32| {
            let s = sample(radius, u, v);
            match displace {
                Some(d) => d.apply(s, 1.0 / radius),
                None => s,
            }
        };
        let s = segments.clamp(3, MAX_SEGMENTS);
        let r = rings.clamp(2, MAX_SEGMENTS);
        let mut m = Mesh::default();
        for i in 0..s {
            m.push(sample((i as f32 + 0.5) / s as f32, 0.0));
        }
        for j in 1..r {
            for i in 0..=s {
                m.push(sample(i as f32 / s as f32, j as f32 / r as f32));
            }
        }
        for i in 0..s {
            m.push(sample((i as f32 + 0.5) / s as f32, 1.0));
        }
        let at = |i: u32, j: u32| match j {
            0 => i,
            j if j == r => s + (r - 1) * (s + 1) + i,
            j => s + (j - 1) * (s + 1) + i,
        };
        for j in 0..r {
            for i in 0..s {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
                if j == 0 {
                    // a is the pole vertex of this segment; (a, d, b) would be degenerate.
                    m.indices.extend_from_slice(&[a, c, d]);
                } else if j == r - 1 {
                    // c is the pole vertex of this segment; (a, c, d) would be degenerate.
                    m.indices.extend_from_slice(&[a, c, b]);
                } else {
                    push_quad(&mut m.indices, a, b, c, d);
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::checks::*;

    #[test]
    fn positions_normals_and_frames() {
        let radius = 2.5;
        let m = Mesh::sphere(radius, 24, 12);
        assert_eq!(m.vertex_count(), 24 * 2 + 11 * 25);
        assert_eq!(m.triangle_count(), 24 * 2 + 24 * 10 * 2);
        assert_well_formed(&m);
        assert_frames_follow_derivatives(&m);
        for i in 0..m.vertex_count() {
            let p = m.positions[i];
            // Measured 2.4e-7 (1 ulp of 2.5) and 6.8e-8, ×3.
            assert!((p.length() - radius).abs() < 7e-7);
            assert!((m.normals[i] - p / radius).length() < 2e-7);
            // Unmirrored v-down texture from outside.
            assert_eq!(m.tangents[i].w, -1.0);
        }
        // Measured 5.4e-4 (dpdu; dpdv 2.4e-4), ×3.
        assert_derivatives_match(&m, |u, v| point(radius, u, v), 1.6e-3);
    }

    #[test]
    fn uv_layout() {
        let m = Mesh::sphere(1.0, 8, 4);
        // Top-left origin: v = 0 is the north pole, v = 1 the south pole.
        // Exact: with radius 1, y is the same cos(π·v) of the same f32 (sin_cos is sin and cos).
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            assert_eq!(p.y, (std::f32::consts::PI * uv.y).cos());
        }
        // Measured exactly ±1: cos 0 = 1; cos(π as f32) = −1 + 4e-16 rounds to −1, and half an
        // ulp is allowed for a cos that is faithful rather than correctly rounded.
        assert!(m.positions[0].y == 1.0 && m.positions.last().unwrap().y <= -1.0 + f32::EPSILON / 2.0);
        // Pole tangents are finite, unit and orthogonal to the pole normal (checked above),
        // and pole dpdu is the true derivative, zero.
        // Exact: every component is a product with sin 0 = 0.
        assert_eq!(m.dpdu[0], Vec3::ZERO);
    }

    #[test]
    fn degenerate_parameters_make_no_nan() {
        for m in [Mesh::sphere(0.0, 0, 0), Mesh::sphere(1.0, 1, 1), Mesh::sphere(1e-30, 3, 2), Mesh::sphere(1e30, 3, 2)] {
            assert!(m.is_finite());
            assert!(m.triangle_count() >= 6);
            // Measured 0; the length of (sin, 0, cos) is 1 only up to rounding: 2 ulp of 1.
            assert!(m.tangents.iter().all(|t| (t.truncate().length() - 1.0).abs() < 2.4e-7));
        }
        assert_eq!(Mesh::sphere(1.0, u32::MAX, 2).vertex_count(), 2 * 4096 + 4097);
    }
}
