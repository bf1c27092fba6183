//! Bump mapping (Blinn 1978) as the lecture derives it: the surface `P(u, v)` with unit normal
//! `N` displaced by the height `b(u, v)` along it, `P' = P + bN`, has
//! `P'_u = P_u + b_u N + b N_u` and `P'_v = P_v + b_v N + b N_v`; dropping the `b N_u`, `b N_v`
//! terms (b is small), `P'_u × P'_v ≈ P_u × P_v + b_u (N × P_v) + b_v (P_u × N)`.
//!
//! The lengths of `P_u` and `P_v` enter twice: `b_u`, `b_v` are per unit of u and v, and
//! `P_u × P_v` is `|P_u × P_v| N`, not `N`. [`bump_normal`] keeps that factor, so the result does
//! not depend on how the surface is parametrised; the lecture's `N + b_u (N × P_v) + b_v (P_u × N)`
//! is the same where `|P_u × P_v| = 1`. `BumpMap` calls it with the G-buffer's `tangent`
//! (∂P/∂u) and `bitangent` (∂P/∂v).

use glam::Vec3;

/// The bump-mapped unit normal from the unit normal `n`, the surface derivatives `p_u`, `p_v`
/// and the height's derivatives `b_u`, `b_v` (world units per unit of u and v):
/// `normalize(|P_u × P_v| N + σ (b_u (N × P_v) + b_v (P_u × N)))` with σ = sign(N · (P_u × P_v));
/// `n` itself where the frame is degenerate (P_u × P_v = 0) or the result is zero or not finite.
///
/// σ: the displaced surface's normal is ±(P'_u × P'_v), on the side of N. The meshes have
/// (P_u, P_v, N) left-handed (v runs down the image: N = −P_u × P_v / |P_u × P_v|), where the
/// lecture's right-handed formula would tilt the normal up the slope instead of down it.
pub fn bump_normal(n: Vec3, p_u: Vec3, p_v: Vec3, b_u: f32, b_v: f32) -> Vec3 {
    let c = p_u.cross(p_v);
    let area = c.length();
    if !(area > 0.0) {
        return n;
    }
    let sigma = if n.dot(c) < 0.0 { -1.0 } else { 1.0 };
    let m = n * area + (n.cross(p_v) * b_u + p_u.cross(n) * b_v) * sigma;
    m.try_normalize().unwrap_or(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn on_a_plane_the_approximation_is_exact() {
        // P = (2u, 3v, 0): N = z, and the displaced surface (2u, 3v, b) has the normal
        // (−3 b_u, −2 b_v, 6) exactly (P'_u = (2, 0, b_u), P'_v = (0, 3, b_v)).
        let (p_u, p_v) = (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0));
        for (b_u, b_v) in [(0.0, 0.0), (0.5, -0.25), (4.0, 7.0), (-0.01, 0.3)] {
            let exact = Vec3::new(-3.0 * b_u, -2.0 * b_v, 6.0).normalize();
            let got = bump_normal(Vec3::Z, p_u, p_v, b_u, b_v);
            // Measured ≤ 6e-8 (rounding of unit vectors).
            assert!((got - exact).length() < 3e-7, "b = ({b_u}, {b_v}): {got} against {exact}");
        }
        // Another parametrisation (u = 2w) doubles both P_w and b_w: the same normal.
        let a = bump_normal(Vec3::Z, p_u, p_v, 0.5, 0.2);
        let b = bump_normal(Vec3::Z, p_u * 2.0, p_v, 1.0, 0.2);
        assert!((a - b).length() < 3e-7);
        // A degenerate frame keeps the normal.
        assert_eq!(bump_normal(Vec3::Z, Vec3::ZERO, p_v, 1.0, 1.0), Vec3::Z);
        // The meshes' left-handed frame, v running down the image: P = (2u, −3v, 0), N = +z.
        // The displaced surface (2u, −3v, b) has P'_u × P'_v = (3 b_u, −2 b_v, −6), whose
        // outward (+z) side is (−3 b_u, 2 b_v, 6): the normal tilts away from rising height.
        for (b_u, b_v) in [(0.5, -0.25), (4.0, 7.0)] {
            let exact = Vec3::new(-3.0 * b_u, 2.0 * b_v, 6.0).normalize();
            let got = bump_normal(Vec3::Z, p_u, -p_v, b_u, b_v);
            assert!((got - exact).length() < 3e-7, "left-handed, b = ({b_u}, {b_v}): {got} against {exact}");
        }
    }

    /// On the unit sphere P(u, v) = (sin v cos u, cos v, sin v sin u), displaced by
    /// b = h·sin(3u)·sin(2v): the bump normal against the exact normal P'_u × P'_v (in f64, by
    /// central differences of P' at a step far below the bump's scale), largest angle over a
    /// grid of (u, v) away from the poles.
    fn worst_angle(h: f64) -> f64 {
        let p = |u: f64, v: f64| DVec3::new(v.sin() * u.cos(), v.cos(), v.sin() * u.sin());
        let b = |u: f64, v: f64| h * (3.0 * u).sin() * (2.0 * v).sin();
        let displaced = |u: f64, v: f64| p(u, v) * (1.0 + b(u, v));
        let e = 1e-5;
        let mut worst = 0.0f64;
        for i in 0..24 {
            for j in 1..12 {
                let (u, v) = (i as f64 * 0.26, 0.2 + j as f64 * 0.22);
                let d = |f: &dyn Fn(f64, f64) -> DVec3, du: f64, dv: f64| (f(u + du, v + dv) - f(u - du, v - dv)) / (2.0 * e);
                let (p_u, p_v) = (d(&p, e, 0.0), d(&p, 0.0, e));
                // Outward: P_u × P_v points out of this sphere.
                let exact = d(&displaced, e, 0.0).cross(d(&displaced, 0.0, e)).normalize();
                let n = p(u, v);
                let b_u = (b(u + e, v) - b(u - e, v)) / (2.0 * e);
                let b_v = (b(u, v + e) - b(u, v - e)) / (2.0 * e);
                let got = bump_normal(n.as_vec3(), p_u.as_vec3(), p_v.as_vec3(), b_u as f32, b_v as f32).as_dvec3();
                // The angle by atan2 of the cross and dot products: acos of a dot product near 1
                // would turn the f32 result's rounding (~1e-7) into 4e-4 rad.
                worst = worst.max(got.cross(exact).length().atan2(got.dot(exact)));
            }
        }
        worst
    }

    #[test]
    fn on_a_sphere_the_dropped_terms_cost_the_square_of_the_height() {
        // On a sphere N_u = P_u and N_v = P_v (unit radius): the dropped b N_u, b N_v only
        // lengthen P'_u × P'_v along N to first order, so the normal's direction is off by
        // O(h²), while the bump itself tilts it by O(h).
        let errors: Vec<f64> = [0.08, 0.04, 0.02, 0.01].iter().map(|&h| worst_angle(h)).collect();
        for pair in errors.windows(2) {
            let rate = (pair[0] / pair[1]).log2();
            // Measured 1.97, 2.00, 2.01 (errors 1.5e-2 … 2.3e-4 rad; the f32 result's rounding,
            // ~1e-7 rad, is far below).
            assert!((1.8..2.2).contains(&rate), "halving h divides the error by 2^{rate}: {errors:?}");
        }
        // With no bump, the sphere's own normal.
        let flat = worst_angle(0.0);
        assert!(flat < 1e-6, "no bump, no tilt: {flat}");
    }
}
