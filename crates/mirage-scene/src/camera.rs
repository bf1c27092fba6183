//! Perspective camera with a thin lens: the matrices both rasterisers use.
//!
//! World space is right-handed with +Y up, eye space looks down −Z, and clip space is
//! wgpu's (x, y in [−1, 1] with +y up, z in [0, 1]).

use crate::mirror::Mirror;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// A validated camera (the scene loader guarantees: finite values, `position != look_at`,
/// `up` not parallel to the view direction, 0 < near < far, fov_y in (0°, 180°),
/// aperture ≥ 0, focus_distance > 0, shutter.0 ≤ shutter.1).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
    /// Lens diameter in world units; 0 is a pinhole.
    pub aperture: f32,
    /// Distance of the plane in focus, along the view direction.
    pub focus_distance: f32,
    /// Shutter open and close times, seconds.
    pub shutter: (f32, f32),
    /// The mirror this camera is reflected in: then `position`, `look_at` and `up` are the
    /// reflected ones and the camera's frame is left-handed (its right is −forward × up), so
    /// that its view is the unreflected view of the mirrored world (`view_matrix` = the
    /// unreflected camera's view · the reflection). None for an ordinary camera.
    pub mirror: Option<Mirror>,
}

/// The camera's orthonormal frame in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// Unit view direction (eye space −Z).
    pub forward: Vec3,
    /// Unit eye space +X.
    pub right: Vec3,
    /// Unit eye space +Y.
    pub up: Vec3,
}

impl Camera {
    /// A pinhole camera at `position` looking at `look_at` with +Y up and the scene-file
    /// defaults (45°, near 0.1, far 100, focused on `look_at`).
    pub fn looking_at(position: Vec3, look_at: Vec3) -> Camera {
        Camera {
            name: String::new(),
            position,
            look_at,
            up: Vec3::Y,
            fov_y: 45.0,
            near: 0.1,
            far: 100.0,
            aperture: 0.0,
            focus_distance: (look_at - position).length(),
            shutter: (0.0, 0.0),
            mirror: None,
        }
    }

    /// This camera reflected in `mirror`: the camera a flat mirror's view is drawn with.
    pub fn reflected_in(&self, mirror: Mirror) -> Camera {
        Camera {
            position: mirror.reflect_point(self.position),
            look_at: mirror.reflect_point(self.look_at),
            up: mirror.reflect_vector(self.up),
            mirror: Some(mirror),
            ..self.clone()
        }
    }

    pub fn basis(&self) -> CameraBasis {
        let forward = (self.look_at - self.position).try_normalize().unwrap_or(Vec3::NEG_Z);
        let right = forward.cross(self.up).try_normalize().unwrap_or_else(|| forward.any_orthonormal_vector());
        let up = right.cross(forward);
        // A reflected frame is left-handed: the reflection of right = forward × up.
        let right = if self.mirror.is_some() { -right } else { right };
        CameraBasis { forward, right, up }
    }

    /// World → eye: looking down −Z; right-handed, except for a camera reflected in a mirror,
    /// whose eye x is its (left-handed) right.
    pub fn view_matrix(&self) -> Mat4 {
        let b = self.basis();
        let view = Mat4::look_to_rh(self.position, b.forward, b.up);
        if self.mirror.is_some() { Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * view } else { view }
    }

    /// Eye → clip: right-handed perspective with depth 0 at `near` and 1 at `far` (wgpu).
    /// An `aspect` (width / height) that is not a positive finite number is taken as 1.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        Mat4::perspective_rh(self.fov_y.to_radians(), aspect, self.near, self.far)
    }

    /// World position of the lens point `lens` (in the unit disk, or any square sampling
    /// of it): the eye moved by `lens · aperture/2` along the camera's right and up axes.
    pub fn lens_position(&self, lens: Vec2) -> Vec3 {
        let b = self.basis();
        let offset = lens * (0.5 * self.aperture);
        self.position + offset.x * b.right + offset.y * b.up
    }

    /// World → eye for the thin-lens sample `lens`, for depth of field by accumulation.
    ///
    /// The eye moves to [`lens_position`](Self::lens_position) and keeps the camera's
    /// orientation, and the frustum is sheared so that its axis still passes through the
    /// focal point `position + focus_distance · forward`: the focal plane (eye z =
    /// −focus_distance) stays fixed and parallel to the image, so everything on it lands on
    /// the same pixel for every lens sample, while nearer and farther points move. This is
    /// the red book's `accPerspective` shift folded into the view matrix. Eye-space z is the
    /// true distance along the view axis; x and y are sheared by `z / focus_distance`, so
    /// this matrix is for projection, not for eye-space lighting (use `view_matrix`).
    /// With `aperture = 0` it equals `view_matrix`.
    pub fn view_from_lens(&self, lens: Vec2) -> Mat4 {
        let d = lens * (0.5 * self.aperture);
        if d == Vec2::ZERO || !d.is_finite() {
            return self.view_matrix();
        }
        let f = self.focus_distance.max(1e-6);
        // Eye-space point q (relative to the moved eye) → q + (d / f)·(−q.z) in x, y.
        let shear = Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(-d.x / f, -d.y / f, 1.0, 0.0), Vec4::W);
        shear * Mat4::from_translation(-d.extend(0.0)) * self.view_matrix()
    }

    /// World → clip for one subframe: `translate(jitter_ndc) · projection(aspect) ·
    /// view_from_lens(lens)`. The jitter is a translation of NDC x, y (applied in clip space,
    /// scaled by w, so it is the same sub-pixel shift at every depth); the caller converts
    /// pixels to NDC: `(2·dx / width, −2·dy / height)` for a shift of (dx, dy) pixels with
    /// y down the image.
    pub fn clip_from_world(&self, aspect: f32, jitter_ndc: Vec2, lens: Vec2) -> Mat4 {
        let jitter = if jitter_ndc.is_finite() { jitter_ndc } else { Vec2::ZERO };
        Mat4::from_translation(jitter.extend(0.0)) * self.projection(aspect) * self.view_from_lens(lens)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera { aperture: 0.5, focus_distance: 5.0, ..Camera::looking_at(Vec3::new(1.0, 2.0, 6.0), Vec3::new(0.0, 0.5, 0.0)) }
    }

    fn ndc(m: Mat4, p: Vec3) -> Vec3 {
        m.project_point3(p)
    }

    #[test]
    fn view_looks_down_negative_z() {
        let c = camera();
        let v = c.view_matrix();
        // Measured 0, but R·position and the view's translation −R·position are rounded
        // separately and need not cancel exactly: allowed 4 ulp of |position| ≈ 6.4.
        assert!(v.transform_point3(c.position).length() < 2e-6);
        let target = v.transform_point3(c.look_at);
        // Measured 1.9e-9 (x) and 6.0e-8 (y), ×3 of the larger.
        assert!(target.x.abs() < 2e-7 && target.y.abs() < 2e-7);
        // Measured 4.8e-7 (1 ulp of the distance, 6.3), ×3.
        assert!((target.z + (c.look_at - c.position).length()).abs() < 1.5e-6);
        // World up stays up in eye space.
        assert!(v.transform_vector3(Vec3::Y).y > 0.0);
        let b = c.basis();
        // Measured 1.2e-7, ×3.
        assert!((b.right.cross(b.up) + b.forward).length() < 4e-7);
    }

    #[test]
    fn projection_maps_near_to_zero_and_far_to_one() {
        let c = Camera { near: 0.5, far: 40.0, ..camera() };
        let p = c.projection(16.0 / 9.0);
        // Exact: near = 0.5 is a power of two, so clip z = r·(−0.5) + r·0.5 (glam's
        // perspective_rh) is two exact products that cancel.
        assert_eq!(ndc(p, Vec3::new(0.0, 0.0, -0.5)).z, 0.0);
        // Measured 0, but r·far + r·near and the division by w round in general: 2 ulp of 1.
        assert!((ndc(p, Vec3::new(0.0, 0.0, -40.0)).z - 1.0).abs() < 2.4e-7);
        let mid = ndc(p, Vec3::new(0.0, 0.0, -10.0)).z;
        assert!(mid > 0.0 && mid < 1.0);
        // The top of the field of view is y = +1.
        // Both measured 1.2e-7 (1 ulp of 1), ×3.
        let top = (c.fov_y.to_radians() / 2.0).tan() * 10.0;
        assert!((ndc(p, Vec3::new(0.0, top, -10.0)).y - 1.0).abs() < 4e-7);
        let right = top * 16.0 / 9.0;
        assert!((ndc(p, Vec3::new(right, 0.0, -10.0)).x - 1.0).abs() < 4e-7);
        // A bad aspect is not NaN.
        for a in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert!(c.projection(a).is_finite());
        }
    }

    #[test]
    fn lens_samples_keep_the_focal_plane_fixed() {
        let c = camera();
        let b = c.basis();
        let centre = c.clip_from_world(1.5, Vec2::ZERO, Vec2::ZERO);
        let focal_centre = c.position + c.focus_distance * b.forward;
        let lenses = [Vec2::new(1.0, 0.0), Vec2::new(-0.3, 0.9), Vec2::new(0.7, -0.7), Vec2::new(0.05, 0.02)];
        let mut moved = 0.0_f32;
        for lens in lenses {
            let m = c.clip_from_world(1.5, Vec2::ZERO, lens);
            for (x, y) in [(0.0, 0.0), (1.2, 0.4), (-0.8, -1.1), (2.0, 1.5)] {
                let on_plane = focal_centre + x * b.right + y * b.up;
                let (a, z) = (ndc(centre, on_plane), ndc(m, on_plane));
                // Measured at most 1.3e-7 over these lenses and points, ×3.
                assert!((a.truncate() - z.truncate()).length() < 4e-7, "lens {lens}: {a} vs {z}");
                // Nearer and farther points do move: the test would catch a lens that does nothing.
                let near = focal_centre * 0.5 + c.position * 0.5 + x * b.right;
                moved = moved.max((ndc(centre, near).truncate() - ndc(m, near).truncate()).length());
            }
            // The sheared eye is at the lens position.
            let eye = c.view_from_lens(lens).transform_point3(c.lens_position(lens));
            // Measured at most 5.0e-7, ×3.
            assert!(eye.length() < 1.5e-6);
            // The offset's length equals aperture/2 · |lens| up to rounding: measured within
            // 3.8e-8 either side, ×3.
            assert!((c.lens_position(lens) - c.position).length() <= c.aperture / 2.0 * lens.length() + 1.2e-7);
        }
        assert!(moved > 1e-2);
        // A pinhole ignores the lens sample.
        let pinhole = Camera { aperture: 0.0, ..c.clone() };
        assert_eq!(pinhole.view_from_lens(Vec2::new(1.0, 1.0)), pinhole.view_matrix());
    }

    #[test]
    fn jitter_shifts_ndc_uniformly() {
        let c = camera();
        let j = Vec2::new(2.0 / 640.0, -2.0 / 360.0);
        let a = c.clip_from_world(640.0 / 360.0, Vec2::ZERO, Vec2::ZERO);
        let b = c.clip_from_world(640.0 / 360.0, j, Vec2::ZERO);
        for p in [Vec3::ZERO, Vec3::new(1.0, 1.0, -3.0), Vec3::new(-2.0, 0.0, -20.0)] {
            let (pa, pb) = (ndc(a, p), ndc(b, p));
            // Measured at most 4.4e-8, ×3.
            assert!((pb.truncate() - pa.truncate() - j).length() < 1.5e-7);
            // Exact: the jitter translation has no z or w terms, so the product copies
            // projection · view's z and w rows (products by 0 and 1).
            assert_eq!(pb.z, pa.z);
        }
    }

    #[test]
    fn a_reflected_camera_sees_the_mirror_image_of_the_world() {
        let c = camera();
        // A mirror plane tilted against the camera's axes, in front of it.
        let n = Vec3::new(0.2, 1.0, 0.3).normalize();
        let mirror = Mirror { object: 0, plane: n.extend(0.4) };
        let m = c.reflected_in(mirror);
        let r = mirror.matrix();
        for lens in [Vec2::ZERO, Vec2::new(0.6, -0.4)] {
            let (vm, v) = (m.view_from_lens(lens), c.view_from_lens(lens));
            for q in [Vec3::new(0.3, 1.0, -1.0), Vec3::new(-2.0, 3.0, 0.5), Vec3::new(1.0, 0.2, 2.0)] {
                // The reflected view of q is the unreflected view of q's mirror image.
                // Measured at most 1.4e-6 (coordinates ≈ 8), ×3.
                let d = vm.transform_point3(q) - v.transform_point3(r.transform_point3(q));
                assert!(d.length() < 4.5e-6, "lens {lens}, q {q}: {d}");
            }
        }
        // Its frame is the reflected frame: left-handed, and the eye is the mirrored eye.
        let (b, bm) = (c.basis(), m.basis());
        for (x, y) in [(b.forward, bm.forward), (b.right, bm.right), (b.up, bm.up)] {
            // Measured at most 1.2e-7, ×3.
            assert!((mirror.reflect_vector(x) - y).length() < 4e-7);
        }
        assert!((bm.right.cross(bm.up) - bm.forward).length() < 4e-7);
        assert!(mirror.distance(m.position) < 0.0 && mirror.distance(c.position) > 0.0);
        // The eye-space depth of a point is its distance along the reflected path.
        let q = Vec3::new(0.3, 1.0, -1.0);
        assert!((m.view_matrix().transform_point3(q).length() - (m.position - q).length()).abs() < 2e-6);
    }

    #[test]
    fn degenerate_cameras_make_no_nan() {
        let bad = [
            Camera::looking_at(Vec3::ZERO, Vec3::ZERO),
            Camera { up: Vec3::NEG_Z, ..Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z) },
            Camera { aperture: 1.0, focus_distance: 0.0, ..Camera::looking_at(Vec3::ZERO, Vec3::X) },
        ];
        for c in bad {
            assert!(c.view_matrix().is_finite());
            assert!(c.view_from_lens(Vec2::new(0.5, 0.5)).is_finite());
            assert!(c.clip_from_world(1.0, Vec2::NAN, Vec2::NAN).is_finite());
        }
    }
}
