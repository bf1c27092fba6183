//! The three layouts and their conventions. World space is right-handed with +y up; a
//! direction need not be unit length where a function says so.
//!
//! * **Latitude-longitude** (equirectangular), 2N × N: column `u ∈ [0, 1]` is the longitude
//!   `φ = 2π(u − ½)` measured from −z towards +x, row `v ∈ [0, 1]` the polar angle `θ = πv` from
//!   +y; so the top row is straight up, the centre column looks down −z, `u = ¾` looks along +x,
//!   `u = ¼` along −x, and the seam (`u` = 0 and 1) looks along +z.
//! * **Cube** (box), N × 6N: the faces +x, −x, +y, −y, +z, −z stacked top to bottom, each
//!   indexed as in the Vulkan/OpenGL cube-map face-selection table (major axis `ma`, then
//!   `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`), with `t = 0` the face's top row as stored in
//!   the file. A direction whose largest components tie picks x before y before z.
//! * **Sphere** (a mirror ball seen from far away), N × N, in eye space (right-handed, looking
//!   down −z): OpenGL's `GL_SPHERE_MAP`, `m = 2·sqrt(rx² + ry² + (rz + 1)²)`, `s = rx/m + ½`,
//!   `t = ry/m + ½`, with `t = 1` the top row of the file. It is the lecture's formula
//!   ([`sphere_st_left_handed`]) for a left-handed eye space looking down +z. The map covers
//!   every direction but one: `r = (0, 0, −1)`, straight away from the viewer, is the whole rim
//!   (`m = 0`); there it returns the rim's rightmost point, never NaN. Converting a sphere map
//!   to or from world space takes eye space to be world space (a ball photographed from +z).

use glam::Vec3;
use std::f32::consts::{PI, TAU};

/// How an environment map's image is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    LatLong,
    Cube,
    Sphere,
}

impl Layout {
    pub const ALL: [Layout; 3] = [Layout::LatLong, Layout::Cube, Layout::Sphere];

    pub fn name(self) -> &'static str {
        match self {
            Layout::LatLong => "LatLong",
            Layout::Cube => "Cube",
            Layout::Sphere => "Sphere",
        }
    }

    /// The image size of a map of resolution `n` (the height of a latitude-longitude map, the
    /// side of a cube face or of a sphere map).
    pub fn size(self, n: u32) -> (u32, u32) {
        match self {
            Layout::LatLong => (2 * n, n),
            Layout::Cube => (n, 6 * n),
            Layout::Sphere => (n, n),
        }
    }

    /// The layout of an image of this size (its shape), if it is one.
    pub fn of_size(width: u32, height: u32) -> Option<Layout> {
        match (width, height) {
            (0, _) | (_, 0) => None,
            (w, h) if w == 2 * h => Some(Layout::LatLong),
            (w, h) if h == 6 * w => Some(Layout::Cube),
            (w, h) if w == h => Some(Layout::Sphere),
            _ => None,
        }
    }

    /// The shader's code for the layout (envmap.wgsl's `ENV_LATLONG` …).
    pub fn code(self) -> u32 {
        match self {
            Layout::LatLong => 0,
            Layout::Cube => 1,
            Layout::Sphere => 2,
        }
    }
}

/// Latitude-longitude coordinates `(u, v)` of direction `d` (any length but zero).
pub fn latlong_uv(d: Vec3) -> (f32, f32) {
    let len = d.length();
    let u = 0.5 + d.x.atan2(-d.z) / TAU;
    let v = (d.y / len).clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

/// The unit direction at latitude-longitude coordinates `(u, v)`.
pub fn latlong_dir(u: f32, v: f32) -> Vec3 {
    let (phi, theta) = (TAU * (u - 0.5), PI * v);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// The cube face (0…5: +x, −x, +y, −y, +z, −z) and face coordinates `(s, t)` of direction `d`
/// (any length but zero).
pub fn cube_face_st(d: Vec3) -> (u32, f32, f32) {
    let a = d.abs();
    let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 { (0, -d.z, -d.y, a.x) } else { (1, d.z, -d.y, a.x) }
    } else if a.y >= a.z {
        if d.y >= 0.0 { (2, d.x, d.z, a.y) } else { (3, d.x, -d.z, a.y) }
    } else if d.z >= 0.0 {
        (4, d.x, -d.y, a.z)
    } else {
        (5, -d.x, -d.y, a.z)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// The direction through face coordinates `(s, t)` of `face`, on the face's plane at distance 1
/// (not unit length; `s` and `t` outside [0, 1] continue the plane past the face's edges).
pub fn cube_dir(face: u32, s: f32, t: f32) -> Vec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
}

/// Sphere-map coordinates `(s, t)` of the unit eye-space direction `r` (`GL_SPHERE_MAP`).
pub fn sphere_st(r: Vec3) -> (f32, f32) {
    let m = 2.0 * (r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0)).sqrt();
    if m > 0.0 { (r.x / m + 0.5, r.y / m + 0.5) } else { (1.0, 0.5) }
}

/// The lecture's sphere-map formula, for a unit direction `r` in a left-handed eye space whose
/// viewer looks down +z: `m = sqrt(rx² + ry² + (rz − 1)²)`, `s = rx/(2m) + ½`, `t = ry/(2m) + ½`.
pub fn sphere_st_left_handed(r: Vec3) -> (f32, f32) {
    let m = (r.x * r.x + r.y * r.y + (r.z - 1.0) * (r.z - 1.0)).sqrt();
    if m > 0.0 { (r.x / (2.0 * m) + 0.5, r.y / (2.0 * m) + 0.5) } else { (1.0, 0.5) }
}

/// The unit eye-space direction a sphere map shows at `(s, t)`: the view ray (0, 0, −1)
/// reflected by the ball's normal there. Outside the disk, the rim's direction.
pub fn sphere_dir(s: f32, t: f32) -> Vec3 {
    let (mut x, mut y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let rho2 = x * x + y * y;
    if rho2 > 1.0 {
        let rho = rho2.sqrt();
        (x, y) = (x / rho, y / rho);
    }
    let nz = (1.0 - (x * x + y * y)).max(0.0).sqrt();
    Vec3::new(2.0 * nz * x, 2.0 * nz * y, 2.0 * nz * nz - 1.0)
}

/// The unit direction through the centre of texel `(x, y)` of a `layout` map of `size`: what a
/// bake evaluates there, and what a lookup of that direction lands on.
pub fn texel_dir(layout: Layout, size: (u32, u32), x: f32, y: f32) -> Vec3 {
    let (w, h) = (size.0 as f32, size.1 as f32);
    match layout {
        Layout::LatLong => latlong_dir(x / w, y / h),
        Layout::Cube => {
            let n = w;
            let face = ((y / n).floor() as u32).min(5);
            cube_dir(face, x / n, (y - face as f32 * n) / n).normalize()
        }
        Layout::Sphere => sphere_dir(x / w, 1.0 - y / h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
        (a - b).abs().max_element() <= eps
    }

    #[test]
    fn latitude_longitude_orientation_is_as_stated() {
        // The centre column looks down −z, u = ¾ along +x, the top row straight up.
        assert!(close(latlong_dir(0.5, 0.5), Vec3::NEG_Z, 1e-6));
        assert!(close(latlong_dir(0.75, 0.5), Vec3::X, 1e-6));
        assert!(close(latlong_dir(0.25, 0.5), Vec3::NEG_X, 1e-6));
        assert!(close(latlong_dir(0.0, 0.5), Vec3::Z, 1e-6));
        assert!(close(latlong_dir(0.3, 0.0), Vec3::Y, 1e-6));
        assert_eq!(latlong_uv(Vec3::NEG_Z), (0.5, 0.5));
        assert_eq!(latlong_uv(Vec3::X), (0.75, 0.5));
        for (u, v) in [(0.1, 0.2), (0.5, 0.9), (0.99, 0.5), (0.62, 0.01)] {
            let (u2, v2) = latlong_uv(latlong_dir(u, v) * 3.0);
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "({u}, {v}) → ({u2}, {v2})");
        }
    }

    #[test]
    fn cube_faces_follow_the_vulkan_table() {
        // Each face's centre, and where its top-left corner (s, t) = (0, 0) points: the table's
        // (sc, tc) = (−1, −1).
        let corners = [
            (Vec3::X, Vec3::new(1.0, 1.0, 1.0)),
            (Vec3::NEG_X, Vec3::new(-1.0, 1.0, -1.0)),
            (Vec3::Y, Vec3::new(-1.0, 1.0, -1.0)),
            (Vec3::NEG_Y, Vec3::new(-1.0, -1.0, 1.0)),
            (Vec3::Z, Vec3::new(-1.0, 1.0, 1.0)),
            (Vec3::NEG_Z, Vec3::new(1.0, 1.0, -1.0)),
        ];
        for (face, (centre, corner)) in corners.into_iter().enumerate() {
            let face = face as u32;
            assert_eq!(cube_face_st(centre), (face, 0.5, 0.5));
            assert_eq!(cube_dir(face, 0.5, 0.5), centre);
            assert_eq!(cube_dir(face, 0.0, 0.0), corner, "face {face}");
            // Just inside the corner, the lookup lands on this face near (0, 0).
            let (f, s, t) = cube_face_st(cube_dir(face, 0.01, 0.02));
            assert_eq!(f, face);
            assert!((s - 0.01).abs() < 1e-6 && (t - 0.02).abs() < 1e-6);
        }
    }

    #[test]
    fn the_lecture_sphere_map_is_gl_sphere_map_in_the_other_handedness() {
        // Mirror z to go from mirage's right-handed eye space (looking down −z) to the lecture's
        // left-handed one (looking down +z): the coordinates agree to rounding.
        let mut worst = 0.0f32;
        for i in 0..2000 {
            let a = i as f32 * 2.399_963;
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / 2000.0;
            let r = Vec3::new((1.0 - z * z).sqrt() * a.cos(), (1.0 - z * z).sqrt() * a.sin(), z);
            let (s, t) = sphere_st(r);
            let (s2, t2) = sphere_st_left_handed(Vec3::new(r.x, r.y, -r.z));
            worst = worst.max((s - s2).abs()).max((t - t2).abs());
        }
        assert!(worst < 1e-6, "the two formulas differ by {worst}");
    }

    #[test]
    fn the_sphere_map_round_trips_and_has_no_nan_at_its_singularity() {
        // Straight back at the viewer is the centre; sideways the 45° ring.
        assert_eq!(sphere_st(Vec3::Z), (0.5, 0.5));
        let (s, _) = sphere_st(Vec3::X);
        assert!((s - (0.5 + 0.5 / 2f32.sqrt())).abs() < 1e-6);
        for (s, t) in [(0.5, 0.5), (0.7, 0.4), (0.2, 0.9), (0.51, 0.02)] {
            let (s2, t2) = sphere_st(sphere_dir(s, t));
            assert!((s - s2).abs() < 2e-5 && (t - t2).abs() < 2e-5, "({s}, {t}) → ({s2}, {t2})");
        }
        // Away from the viewer: m = 0 exactly, and the directions around it reach the rim.
        for r in [Vec3::NEG_Z, Vec3::new(1e-20, 0.0, -1.0), Vec3::new(0.0, -3e-4, -1.0).normalize()] {
            let (s, t) = sphere_st(r);
            assert!(s.is_finite() && t.is_finite(), "{r:?}");
            let rho = ((2.0 * s - 1.0).powi(2) + (2.0 * t - 1.0).powi(2)).sqrt();
            assert!((rho - 1.0).abs() < 1e-3, "{r:?} lands at radius {rho}");
        }
        assert!(sphere_dir(1.5, -0.2).is_finite());
    }

    #[test]
    fn a_shape_is_a_layout() {
        for layout in Layout::ALL {
            for n in [1, 7, 64] {
                let (w, h) = layout.size(n);
                assert_eq!(Layout::of_size(w, h), Some(layout));
            }
        }
        assert_eq!(Layout::of_size(3, 5), None);
        assert_eq!(Layout::of_size(0, 0), None);
    }

    #[test]
    fn texel_centres_look_where_the_lookup_lands() {
        for layout in Layout::ALL {
            let size = layout.size(8);
            for (x, y) in [(0.5, 0.5), (3.5, 7.5), (size.0 as f32 - 0.5, size.1 as f32 - 0.5), (5.5, 2.5)] {
                // A sphere map's corners are outside its disk: they show the rim's direction.
                if layout == Layout::Sphere && (x == 0.5 || y == size.1 as f32 - 0.5) {
                    continue;
                }
                let d = texel_dir(layout, size, x, y);
                assert!((d.length() - 1.0).abs() < 1e-5);
                let (u, v) = match layout {
                    Layout::LatLong => latlong_uv(d),
                    Layout::Cube => {
                        let (f, s, t) = cube_face_st(d);
                        (s, (t + f as f32) / 6.0)
                    }
                    Layout::Sphere => {
                        let (s, t) = sphere_st(d);
                        (s, 1.0 - t)
                    }
                };
                assert!((u * size.0 as f32 - x).abs() < 1e-3 && (v * size.1 as f32 - y).abs() < 1e-3, "{layout:?} ({x}, {y}) → ({u}, {v})");
            }
        }
    }
}
