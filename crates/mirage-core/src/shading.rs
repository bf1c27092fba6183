//! Local illumination terms, shared by every shading node (and mirrored in WGSL).

use glam::Vec3;

/// Lambert's cosine term: `max(0, n · l)` for unit normal `n` and unit direction to the light `l`.
#[inline]
pub fn lambert(n: Vec3, l: Vec3) -> f32 {
    n.dot(l).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_law_and_clamp() {
        assert_eq!(lambert(Vec3::Y, Vec3::Y), 1.0);
        assert!((lambert(Vec3::Y, Vec3::new(1.0, 1.0, 0.0).normalize()) - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        assert_eq!(lambert(Vec3::Y, -Vec3::Y), 0.0);
    }
}
