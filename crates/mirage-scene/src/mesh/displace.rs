//! Displaced parametric surfaces, P' = P + b·N: the true geometry a bump or normal map stands in
//! for, tessellated and moved by the height, with its exact derivatives and normal at each vertex.

use super::Sample;
use mirage_core::height::Height;

/// A height field `b = scale · height(u, v)` (world units along the normal) to displace a shape
/// by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Displacement {
    pub height: Height,
    pub scale: f32,
}

impl Displacement {
    /// `s` moved along its normal by b, for a shape whose normal turns as N_u = κ P_u,
    /// N_v = κ P_v (`curvature` κ: 0 for a plane, 1/r for a sphere): P'_u = (1 + κb) P_u + b_u N
    /// and P'_v = (1 + κb) P_v + b_v N exactly, the normal ±P'_u × P'_v on the side of N (N
    /// itself where P'_u × P'_v = 0, as at a sphere's pole).
    pub(super) fn apply(&self, s: Sample, curvature: f32) -> Sample {
        let h = self.height.sample(s.uv.x, s.uv.y);
        let (b, b_u, b_v) = (h.h * self.scale, h.du * self.scale, h.dv * self.scale);
        let k = 1.0 + curvature * b;
        let (pu, pv) = (s.pu * k + s.n * b_u, s.pv * k + s.n * b_v);
        let c = pu.cross(pv);
        let n = (c * if c.dot(s.n) < 0.0 { -1.0 } else { 1.0 }).try_normalize().unwrap_or(s.n);
        // The tangent follows P'_u where it is not zero; at a pole the undisplaced limit.
        let t = if pu.length_squared() > 0.0 { pu } else { s.t };
        Sample { p: s.p + s.n * b, n, uv: s.uv, pu, pv, t }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Mesh;
    use crate::mesh::checks::assert_well_formed;
    use glam::{DVec3, UVec2, Vec2};

    #[test]
    fn a_displaced_sphere_has_the_exact_normal_of_its_surface() {
        // Radius 1, bumps 4 × 2, 0.1 high: each vertex against central differences (f64) of the
        // displaced surface the vertices lie on, (1 + b) D(u, v).
        let d = Displacement { height: Height::Bumps { repeat: [4, 2] }, scale: 0.1 };
        let m = Mesh::sphere_displaced(1.0, 48, 24, Some(&d));
        assert_well_formed(&m);
        let surface = |u: f64, v: f64| {
            let (p, t) = (std::f64::consts::TAU * u, std::f64::consts::PI * v);
            let b = 0.1 * (std::f64::consts::PI * 4.0 * u).sin().powi(2) * (std::f64::consts::PI * 2.0 * v).sin().powi(2);
            DVec3::new(-p.cos() * t.sin(), t.cos(), p.sin() * t.sin()) * (1.0 + b)
        };
        let e = 1e-6;
        let mut worst = 0.0f64;
        for i in 0..m.vertex_count() {
            let (u, v) = (f64::from(m.uvs[i].x), f64::from(m.uvs[i].y));
            if !(0.02..0.98).contains(&v) {
                continue;
            }
            assert!((m.positions[i].as_dvec3() - surface(u, v)).length() < 1e-6, "vertex {i} is not on the surface");
            let pu = (surface(u + e, v) - surface(u - e, v)) / (2.0 * e);
            let pv = (surface(u, v + e) - surface(u, v - e)) / (2.0 * e);
            let exact = pu.cross(pv).normalize() * -1.0; // (P_u, P_v, N) is left-handed here
            worst = worst.max((m.normals[i].as_dvec3() - exact).length());
            assert!((m.dpdu[i].as_dvec3() - pu).length() < 1e-4 * pu.length().max(1.0), "vertex {i}: dpdu");
        }
        // Measured 2.4e-7 (f32 arithmetic).
        assert!(worst < 1e-6, "worst normal {worst}");
        // Undisplaced, the same mesh as before.
        assert_eq!(Mesh::sphere_displaced(1.0, 48, 24, None), Mesh::sphere(1.0, 48, 24));
        // A plane's displaced normal is its bump normal: (−3 b_u, 2·…) checked in mirage-core;
        // here only that it tilts away from rising height along u.
        let p = Mesh::plane_displaced(Vec2::new(2.0, 2.0), UVec2::new(16, 16), Some(&Displacement { height: Height::Bumps { repeat: [1, 1] }, scale: 0.2 }));
        assert_well_formed(&p);
        let rising = (0..p.vertex_count()).find(|&i| (0.2..0.3).contains(&p.uvs[i].x) && (0.45..0.55).contains(&p.uvs[i].y)).unwrap();
        assert!(p.normals[rising].x < -0.1, "rising along +x tilts the normal to −x: {}", p.normals[rising]);
    }
}
