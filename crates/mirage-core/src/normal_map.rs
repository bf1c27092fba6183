//! Tangent-space normal maps: how a texel becomes a normal, the frame it is read in, and the
//! texel a height field bakes to (the exact normal of the displaced surface, which on a plane is
//! the one [`crate::bump::bump_normal`] gives).
//!
//! Tangent space: x along the tangent T (+u), y up the image (−v, OpenGL's convention, which
//! Blender and MikkTSpace bakers use; [`Green::Down`] is DirectX's), z along the normal N.
//! A texel stores `n·0.5 + 0.5` in rgb.

use glam::Vec3;

/// Which way a map's green channel points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Green {
    /// Up the image (−v): OpenGL, Blender, MikkTSpace bakers.
    Up,
    /// Down the image (+v): DirectX.
    Down,
}

/// The tangent-space vector a (filtered) texel holds: `(2c − 1)` of rgb, x and y times
/// `strength`, normalised; `None` where that is zero or not finite (a zero-length texel).
#[inline]
pub fn decode(texel: [f32; 4], strength: f32) -> Option<Vec3> {
    let t = Vec3::new((texel[0] * 2.0 - 1.0) * strength, (texel[1] * 2.0 - 1.0) * strength, texel[2] * 2.0 - 1.0);
    t.try_normalize()
}

/// The texel of tangent-space unit vector `t`: `t·0.5 + 0.5` in rgb, alpha 1.
#[inline]
pub fn encode(t: Vec3) -> [f32; 4] {
    [t.x * 0.5 + 0.5, t.y * 0.5 + 0.5, t.z * 0.5 + 0.5, 1.0]
}

/// The world normal of tangent-space unit vector `t` at a surface point with unit normal `n`,
/// tangent `tangent` (any length: only its direction off `n` counts) and handedness `w` (the
/// bitangent along +v is w·(N × T)): `normalize(t.x T + t.y Y + t.z N)` with
/// `T = normalize(tangent − N (N·tangent))` and `Y = ∓w (N × T)` (− for green up). `n` itself
/// where the tangent is parallel to `n` or zero (a sphere's pole), or the result not finite.
#[inline]
pub fn to_world(n: Vec3, tangent: Vec3, w: f32, t: Vec3, green: Green) -> Vec3 {
    let Some(tu) = (tangent - n * n.dot(tangent)).try_normalize() else { return n };
    let down = n.cross(tu) * if w < 0.0 { -1.0 } else { 1.0 };
    let y = match green {
        Green::Up => -down,
        Green::Down => down,
    };
    (tu * t.x + y * t.y + n * t.z).try_normalize().unwrap_or(n)
}

/// The tangent-space normal of the surface displaced by height `b` (world units, with
/// derivatives `b_u`, `b_v`), P' = P + bN, exactly (the b·N_u, b·N_v terms bump mapping drops
/// included), on a surface whose ∂P/∂u and ∂P/∂v are orthogonal with lengths `size[0]` and
/// `size[1]` and whose normal turns as N_u = κ P_u, N_v = κ P_v (`curvature` κ: 0 on a plane, 1/r
/// on a sphere): with s = 1 + κb, P'_u = s P_u + b_u N and P'_v = s P_v + b_v N, so
/// `normalize(−b_u / (s·size[0]), ±b_v / (s·size[1]), 1)` (+ for green up). The flat texel
/// (0, 0, 1) where that is not finite (a pole, where `size[0]` = 0). Read back by [`to_world`] on a
/// plane it is the normal [`crate::bump::bump_normal`] gives there (see the test).
#[inline]
pub fn from_height(b: f32, b_u: f32, b_v: f32, size: [f32; 2], curvature: f32, green: Green) -> Vec3 {
    let s = 1.0 + curvature * b;
    let y = b_v / (s * size[1]);
    let y = match green {
        Green::Up => y,
        Green::Down => -y,
    };
    Vec3::new(-b_u / (s * size[0]), y, 1.0).try_normalize().unwrap_or(Vec3::Z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bump::bump_normal;

    #[test]
    fn a_baked_height_reads_back_as_the_bump_on_both_handednesses() {
        // A plane with P_u = 2x, P_v = ∓3y, N = z: the two handednesses a uv layout can have.
        for (p_v, w) in [(Vec3::new(0.0, -3.0, 0.0), -1.0), (Vec3::new(0.0, 3.0, 0.0), 1.0)] {
            let p_u = Vec3::new(2.0, 0.0, 0.0);
            for green in [Green::Up, Green::Down] {
                for (b_u, b_v) in [(0.0, 0.0), (0.7, -0.2), (-3.0, 5.0)] {
                    let bump = bump_normal(Vec3::Z, p_u, p_v, b_u, b_v);
                    // The height itself does not tilt a plane's normal.
                    let t = from_height(0.37, b_u, b_v, [2.0, 3.0], 0.0, green);
                    let mapped = to_world(Vec3::Z, p_u, w, t, green);
                    // Measured ≤ 1.2e-7 (rounding of unit vectors).
                    assert!((bump - mapped).length() < 4e-7, "w {w}, {green:?}, b ({b_u}, {b_v}): bump {bump}, map {mapped}");
                }
            }
        }
    }

    #[test]
    fn a_sphere_bakes_the_exact_normal_of_its_displaced_surface() {
        // The unit sphere at (u, v) = (0.3, 0.4) as the Sphere mesh parametrises it, displaced by
        // b = 0.2 with b_u = 1.5, b_v = −0.7: the exact normal by central differences of
        // P' = (1 + b) D in f64, against the baked texel read back in the mesh's frame.
        use glam::DVec3;
        use std::f64::consts::{PI, TAU};
        let d = |u: f64, v: f64| DVec3::new(-(TAU * u).cos() * (PI * v).sin(), (PI * v).cos(), (TAU * u).sin() * (PI * v).sin());
        let (u, v, b, b_u, b_v) = (0.3, 0.4, 0.2, 1.5, -0.7);
        let height = |du: f64, dv: f64| b + b_u * du + b_v * dv;
        let p = |du: f64, dv: f64| d(u + du, v + dv) * (1.0 + height(du, dv));
        let e = 1e-6;
        let (p_u, p_v) = ((p(e, 0.0) - p(-e, 0.0)) / (2.0 * e), (p(0.0, e) - p(0.0, -e)) / (2.0 * e));
        let n = d(u, v);
        let exact = p_u.cross(p_v).normalize() * p_u.cross(p_v).dot(n).signum();
        // The mesh's frame there: T along ∂D/∂u, w = −1 (v runs down the image).
        let (size_u, size_v) = (TAU * (PI * v).sin(), PI);
        let tangent = DVec3::new((TAU * u).sin(), 0.0, (TAU * u).cos());
        let t = from_height(b as f32, b_u as f32, b_v as f32, [size_u as f32, size_v as f32], 1.0, Green::Up);
        let got = to_world(n.as_vec3(), tangent.as_vec3(), -1.0, t, Green::Up).as_dvec3();
        // Measured 1.1e-7 (f32 rounding; the differences' truncation is ~1e-12).
        assert!((got - exact).length() < 5e-7, "baked {got}, exact {exact}");
        // Bump mapping drops the s = 1 + κb factor: off by about b·|∇b|.
        let bump = crate::bump::bump_normal(n.as_vec3(), (tangent * size_u).as_vec3(), DVec3::new(-(TAU * u).cos() * (PI * v).cos(), -(PI * v).sin(), (TAU * u).sin() * (PI * v).cos()).as_vec3() * PI as f32, b_u as f32, b_v as f32);
        assert!((bump.as_dvec3() - exact).length() > 1e-2, "the approximation should show at b = 0.2: {bump}");
    }

    #[test]
    fn texels_round_trip_and_degenerate_cases_keep_the_normal() {
        let t = Vec3::new(0.3, -0.4, 0.866).normalize();
        let back = decode(encode(t), 1.0).unwrap();
        assert!((back - t).length() < 3e-7);
        // The flat texel (0.5, 0.5, 1) is the normal itself; strength 0 flattens any texel.
        assert_eq!(decode([0.5, 0.5, 1.0, 1.0], 1.0), Some(Vec3::Z));
        assert_eq!(decode([0.9, 0.1, 0.7, 1.0], 0.0).map(|v| (v - Vec3::Z).length() < 1e-7), Some(true));
        // A zero-length texel (an unwritten map) and NaN decode to nothing.
        assert_eq!(decode([0.5, 0.5, 0.5, 1.0], 1.0), None);
        assert_eq!(decode([f32::NAN, 0.5, 1.0, 1.0], 1.0), None);
        // A tangent along the normal (a pole) or zero: the normal unperturbed.
        let n = Vec3::Y;
        assert_eq!(to_world(n, Vec3::Y * 2.0, 1.0, t, Green::Up), n);
        assert_eq!(to_world(n, Vec3::ZERO, 1.0, t, Green::Up), n);
        // A map pointing straight along T tilts the normal to T, whatever T's length.
        let got = to_world(n, Vec3::new(5.0, 1.0, 0.0), -1.0, Vec3::X, Green::Up);
        assert!((got - Vec3::X).length() < 1e-7, "{got}");
    }
}
