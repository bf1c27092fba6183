//! A placed, optionally moving instance of a mesh.

use crate::mesh::Mesh;
use glam::{Mat3, Mat4, Quat, Vec3};
use std::sync::Arc;

/// A validated object (finite values, scale > 0 on every axis, unit axes).
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub name: String,
    /// Shared between objects that name the same shape or file.
    pub mesh: Arc<Mesh>,
    /// Index into `Scene::materials`.
    pub material: usize,
    /// The transform at time 0.
    pub transform: Transform,
    /// World units per second.
    pub velocity: Vec3,
    pub spin: Spin,
}

/// Scale, then rotate, then translate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE }
    }
}

/// Rotation per second about a world-space axis through the object's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spin {
    /// Unit axis.
    pub axis: Vec3,
    pub degrees_per_second: f32,
}

impl Default for Spin {
    fn default() -> Self {
        Spin { axis: Vec3::Y, degrees_per_second: 0.0 }
    }
}

impl Object {
    /// The rotation at `time`: the base rotation, then the spin's `degrees_per_second · time`.
    pub fn rotation(&self, time: f32) -> Quat {
        let angle = (self.spin.degrees_per_second * time).to_radians();
        let spin = if angle.is_finite() && angle != 0.0 { Quat::from_axis_angle(self.spin.axis, angle) } else { Quat::IDENTITY };
        (spin * self.transform.rotation).normalize()
    }

    /// Object → world at `time` (seconds): scale, then rotate (base rotation, then spin ·
    /// time), then translate by `translation + velocity · time`.
    pub fn world_matrix(&self, time: f32) -> Mat4 {
        let t = self.transform;
        Mat4::from_scale_rotation_translation(t.scale, self.rotation(time), t.translation + self.velocity * time)
    }

    /// The matrix that takes object-space normals to world space at `time`: the
    /// inverse transpose of `world_matrix`'s upper 3×3, i.e. R · S⁻¹ (rows of a
    /// non-uniform scale stretch normals the other way). Its results need renormalising.
    pub fn normal_matrix(&self, time: f32) -> Mat3 {
        let s = self.transform.scale;
        // Scales are validated > 0; a hand-built zero scale gives 0, not inf.
        let inv = Vec3::new(recip(s.x), recip(s.y), recip(s.z));
        Mat3::from_quat(self.rotation(time)) * Mat3::from_diagonal(inv)
    }
}

fn recip(x: f32) -> f32 {
    let r = 1.0 / x;
    if r.is_finite() { r } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object() -> Object {
        Object {
            name: "o".into(),
            mesh: Arc::new(Mesh::cube(1.0)),
            material: 0,
            transform: Transform {
                translation: Vec3::new(1.0, 2.0, 3.0),
                rotation: Quat::from_rotation_x(30f32.to_radians()),
                scale: Vec3::new(2.0, 1.0, 0.5),
            },
            velocity: Vec3::new(1.0, 0.0, -2.0),
            spin: Spin { axis: Vec3::Y, degrees_per_second: 90.0 },
        }
    }

    #[test]
    fn world_matrix_moves_and_spins_over_time() {
        let o = object();
        let m0 = o.world_matrix(0.0);
        // At t = 0: the base transform.
        // Exact: a rotation about X keeps the x axis, its column is exactly (1, 0, 0) (the
        // quaternion's y and z are 0), and 0.5 · 2 + 1 = 2.
        let p = m0.transform_point3(Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(p, Vec3::new(2.0, 2.0, 3.0));
        // At t = 1: translated by the velocity and spun 90° about Y after the base rotation.
        let m1 = o.world_matrix(1.0);
        // Exact: the origin maps to the translation, (1, 2, 3) + (1, 0, −2) · 1.
        assert_eq!(m1.transform_point3(Vec3::ZERO), Vec3::new(2.0, 2.0, 1.0));
        let expected = Quat::from_rotation_y(90f32.to_radians()) * (Quat::from_rotation_x(30f32.to_radians()) * Vec3::new(1.0, 0.0, 0.0));
        let got = m1.transform_vector3(Vec3::new(0.5, 0.0, 0.0));
        // Measured 2.1e-7, ×3.
        assert!((got - expected).length() < 7e-7, "{got} vs {expected}");
        // Half a second: half the motion. Exact: (1, 2, 3) + (1, 0, −2) · 0.5.
        assert_eq!(o.world_matrix(0.5).transform_point3(Vec3::ZERO), Vec3::new(1.5, 2.0, 2.0));
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular() {
        let o = object();
        let (m, n) = (o.world_matrix(0.7), o.normal_matrix(0.7));
        // A surface tangent and its normal: transformed, they stay perpendicular.
        let (t, nn) = (Vec3::new(1.0, 1.0, 0.0), Vec3::new(1.0, -1.0, 0.0));
        // Measured 2.4e-7, ×3.
        assert!(m.transform_vector3(t).dot(n * nn).abs() < 8e-7);
        // Measured 1.2e-7 (largest element), ×3.
        assert!((n - Mat3::from_mat4(m).inverse().transpose()).abs_diff_eq(Mat3::ZERO, 4e-7));
    }

    #[test]
    fn extreme_times_make_no_nan() {
        let mut o = object();
        for t in [1e30, -1e30, f32::NAN, f32::INFINITY] {
            assert!(o.rotation(t).is_finite());
            assert!(o.normal_matrix(t).is_finite());
        }
        o.transform.scale = Vec3::ZERO;
        assert!(o.normal_matrix(1.0).is_finite());
    }
}
