//! Local illumination terms, shared by every shading node (and mirrored in WGSL).

use glam::Vec3;

/// Lambert's cosine term: `max(0, n · l)` for unit normal `n` and unit direction to the light `l`.
#[inline]
pub fn lambert(n: Vec3, l: Vec3) -> f32 {
    n.dot(l).max(0.0)
}

/// `x^s` for the specular terms, with `0^0 = 1` and `x^s = 0` for `x ≤ 0` (a GPU's `pow` is
/// undefined there).
#[inline]
pub fn specular_power(x: f32, s: f32) -> f32 {
    if s == 0.0 {
        1.0
    } else if !(x > 0.0) {
        0.0
    } else {
        x.powf(s)
    }
}

/// Phong's specular term: `max(0, r·v)^s` with `r = 2(n·l)n − l`, the direction to the light
/// mirrored about the normal, for unit `n`, `l` (towards the light) and `v` (towards the eye);
/// 0 where `n·l ≤ 0` (a light behind the surface makes no highlight).
#[inline]
pub fn phong(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    let nl = n.dot(l);
    if !(nl > 0.0) {
        return 0.0;
    }
    let r = n * (2.0 * nl) - l;
    specular_power(r.dot(v), shininess)
}

/// Blinn-Phong's specular term: `max(0, n·h)^s` with `h = normalize(l + v)` the half vector;
/// 0 where `n·l ≤ 0`, and where `l + v = 0`.
#[inline]
pub fn blinn_phong(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    if !(n.dot(l) > 0.0) {
        return 0.0;
    }
    let h = (l + v).normalize_or_zero();
    specular_power(n.dot(h), shininess)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specular_terms_by_hand() {
        let n = Vec3::Y;
        // The light and the eye mirror each other about n: both peak at 1.
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = Vec3::new(-1.0, 1.0, 0.0).normalize();
        // An ulp of r·v or n·h, raised to the 32nd power: up to 32 ulp of 1.
        assert!((phong(n, l, v, 32.0) - 1.0).abs() < 4e-6);
        assert!((blinn_phong(n, l, v, 32.0) - 1.0).abs() < 4e-6);
        // Eye straight up, light at 45°: r·v = cos 45°, n·h = cos 22.5°.
        let up = Vec3::Y;
        assert!((phong(n, l, up, 2.0) - 0.5).abs() < 1e-6);
        let c = (std::f32::consts::PI / 8.0).cos();
        assert!((blinn_phong(n, l, up, 4.0) - c.powi(4)).abs() < 1e-6);
        // A light behind the surface makes no highlight, whatever the eye.
        assert_eq!(phong(n, -l, v, 8.0), 0.0);
        assert_eq!(blinn_phong(n, -l, v, 8.0), 0.0);
        // Shininess 0 is a constant 1 where lit; r·v < 0 is 0, never NaN.
        assert_eq!(phong(n, l, -v, 0.0), 1.0);
        assert_eq!(phong(n, l, Vec3::new(1.0, -0.2, 0.0).normalize(), 16.0), 0.0);
        assert_eq!(specular_power(0.0, 0.0), 1.0);
        assert_eq!(specular_power(f32::NAN, 4.0), 0.0);
    }

    #[test]
    fn cosine_law_and_clamp() {
        assert_eq!(lambert(Vec3::Y, Vec3::Y), 1.0);
        assert!((lambert(Vec3::Y, Vec3::new(1.0, 1.0, 0.0).normalize()) - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        assert_eq!(lambert(Vec3::Y, -Vec3::Y), 0.0);
    }
}
