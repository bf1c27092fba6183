//! Flat mirrors: the plane of a flat scene object, and the reflection in it.
//!
//! A camera reflected in a mirror's plane sees what the mirror shows: a point Q in front of
//! the mirror appears in the reflected camera's image at the pixel where the unreflected
//! camera sees the mirror reflect Q (the reflected ray through that pixel meets Q). So the
//! reflected view, drawn at the main view's size, textures the mirror pixel for pixel, with
//! the parallax of nearby objects exact: nothing is assumed far away.

use crate::object::Object;
use glam::{DVec3, Mat4, Vec3, Vec4};

/// The plane of a flat object, oriented towards the side a camera is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Index into `Scene::objects` of the flat object.
    pub object: usize,
    /// Unit normal (xyz) and offset (w) of the plane `n·p + w = 0`; the normal points to the
    /// side the mirror shows (where the unreflected camera is).
    pub plane: Vec4,
}

/// How far (relative to the object's size) a vertex may lie off the plane of a flat object.
const FLATNESS: f64 = 1e-5;

impl Mirror {
    /// The plane of scene object `index` (its world transform, which must not change with
    /// time), oriented so that `eye` is in front of it: an error says why the object cannot
    /// be a mirror (it moves, is not flat, has no area, or `eye` lies in its plane).
    pub fn of_object(index: usize, object: &Object, eye: Vec3) -> Result<Mirror, String> {
        if object.velocity != Vec3::ZERO || object.spin.degrees_per_second != 0.0 {
            return Err(format!("object `{}` moves (velocity or spin): a mirror's plane must stay put", object.name));
        }
        let world = object.world_matrix(0.0).as_dmat4();
        let points: Vec<DVec3> = object.mesh.positions.iter().map(|p| world.transform_point3(p.as_dvec3())).collect();
        // The normal of the largest triangle: the best-conditioned one of the mesh.
        let normal = object
            .mesh
            .indices
            .chunks_exact(3)
            .filter_map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| points.get(t[k] as usize).copied());
                Some((b? - a?).cross(c? - a?))
            })
            .max_by(|x, y| x.length_squared().total_cmp(&y.length_squared()))
            .and_then(|n| n.try_normalize())
            .ok_or_else(|| format!("object `{}` has no triangle with an area: it has no plane to be a mirror", object.name))?;
        let origin = points.iter().copied().sum::<DVec3>() / points.len() as f64;
        let extent = points.iter().map(|p| (*p - origin).length()).fold(0.0, f64::max);
        let off = points.iter().map(|p| (*p - origin).dot(normal).abs()).fold(0.0, f64::max);
        if off > FLATNESS * extent {
            return Err(format!("object `{}` is not flat (a vertex lies {off:.3e} off its plane, {:.1e} of its size): only a flat object can be a mirror", object.name, off / extent));
        }
        let w = -normal.dot(origin);
        let side = normal.dot(eye.as_dvec3()) + w;
        if side.abs() <= FLATNESS * extent.max(1.0) {
            return Err(format!("the camera lies in the plane of object `{}`: it sees the mirror edge-on", object.name));
        }
        let plane = if side > 0.0 { normal.extend(w) } else { -normal.extend(w) };
        Ok(Mirror { object: index, plane: plane.as_vec4() })
    }

    /// The signed distance of `p` from the plane: positive on the side the mirror shows.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.plane.truncate().dot(p) + self.plane.w
    }

    /// The mirror image of point `p`.
    pub fn reflect_point(&self, p: Vec3) -> Vec3 {
        p - 2.0 * self.distance(p) * self.plane.truncate()
    }

    /// The mirror image of direction `v`.
    pub fn reflect_vector(&self, v: Vec3) -> Vec3 {
        let n = self.plane.truncate();
        v - 2.0 * n.dot(v) * n
    }

    /// The reflection as a matrix (an involution with determinant −1).
    pub fn matrix(&self) -> Mat4 {
        let n = self.plane.truncate();
        let d = self.plane.w;
        Mat4::from_cols(
            (Vec3::X - 2.0 * n.x * n).extend(0.0),
            (Vec3::Y - 2.0 * n.y * n).extend(0.0),
            (Vec3::Z - 2.0 * n.z * n).extend(0.0),
            (-2.0 * d * n).extend(1.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::object::{Spin, Transform};
    use glam::Quat;
    use std::sync::Arc;

    fn tilted_plane() -> Object {
        Object {
            name: "glass".into(),
            mesh: Arc::new(Mesh::plane(glam::Vec2::new(2.0, 1.0), glam::UVec2::new(3, 2))),
            material: 0,
            transform: Transform { translation: Vec3::new(0.5, 1.0, -2.0), rotation: Quat::from_rotation_x(1.2) * Quat::from_rotation_y(0.3), scale: Vec3::new(2.0, 1.0, 0.5) },
            velocity: Vec3::ZERO,
            spin: Spin::default(),
        }
    }

    #[test]
    fn the_plane_holds_every_vertex_and_faces_the_eye() {
        let o = tilted_plane();
        let eye = Vec3::new(0.0, 3.0, 4.0);
        let m = Mirror::of_object(7, &o, eye).unwrap();
        assert_eq!(m.object, 7);
        // The plane's normal is the rotated +y of the plane mesh, up to sign.
        let n = o.transform.rotation * Vec3::Y;
        assert!(m.plane.truncate().cross(n).length() < 1e-6);
        assert!(m.distance(eye) > 0.0);
        let world = o.world_matrix(0.0);
        for p in &o.mesh.positions {
            // Measured ≤ 2.4e-7 (f32 rounding of coordinates ≈ 2).
            assert!(m.distance(world.transform_point3(*p)).abs() < 1e-6);
        }
        // Seen from the other side, the normal turns round.
        let back = Mirror::of_object(7, &o, m.reflect_point(eye)).unwrap();
        assert!((back.plane + m.plane).length() < 1e-6);
    }

    #[test]
    fn reflection_is_an_involution_and_agrees_with_its_matrix() {
        let m = Mirror::of_object(0, &tilted_plane(), Vec3::new(0.0, 3.0, 4.0)).unwrap();
        let r = m.matrix();
        assert!((r.determinant() + 1.0).abs() < 1e-5);
        for p in [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-4.0, 0.5, 0.0), Vec3::ZERO] {
            let q = m.reflect_point(p);
            assert!((r.transform_point3(p) - q).length() < 1e-5);
            assert!((m.reflect_point(q) - p).length() < 1e-5);
            // The mirror image is as far behind the plane as p is in front, and the
            // midpoint lies in the plane.
            assert!((m.distance(q) + m.distance(p)).abs() < 1e-5);
            assert!(m.distance((p + q) * 0.5).abs() < 1e-5);
        }
        let v = Vec3::new(0.3, -1.0, 2.0);
        assert!((r.transform_vector3(v) - m.reflect_vector(v)).length() < 1e-6);
    }

    #[test]
    fn what_cannot_be_a_mirror_is_refused() {
        let eye = Vec3::new(0.0, 3.0, 4.0);
        let moving = Object { velocity: Vec3::X, ..tilted_plane() };
        assert!(Mirror::of_object(0, &moving, eye).unwrap_err().contains("moves"));
        let ball = Object { mesh: Arc::new(Mesh::sphere(1.0, 16, 8)), ..tilted_plane() };
        assert!(Mirror::of_object(0, &ball, eye).unwrap_err().contains("not flat"));
        let empty = Object { mesh: Arc::new(Mesh::default()), ..tilted_plane() };
        assert!(Mirror::of_object(0, &empty, eye).unwrap_err().contains("no triangle"));
        let flat = Object { transform: Transform::default(), ..tilted_plane() };
        assert!(Mirror::of_object(0, &flat, Vec3::new(0.0, 0.0, 5.0)).unwrap_err().contains("edge-on"));
    }
}
