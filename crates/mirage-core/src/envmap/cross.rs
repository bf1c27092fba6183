//! Cube maps stored as one cross-shaped image, unfolded into the N × 6N strip of faces.
//!
//! * Horizontal cross, 4N × 3N: −x, +z, +x, −z across the middle row, +y above +z, −y below it,
//!   every face as the face-selection table orients it (then the cross is continuous across
//!   every edge it shows: +z's right column meets +x's left one, +z's top row +y's bottom row…).
//! * Vertical cross, 3N × 4N: −x, +z, +x across the second row, +y above +z, −y below it and −z
//!   below −y turned by 180° (so that it continues −y's bottom edge).

use crate::image::{Rgba, RgbaImage};

/// The strip of faces (+x, −x, +y, −y, +z, −z stacked) of a cross image, or `None` when its
/// shape is neither cross's.
pub fn cube_from_cross(image: &RgbaImage) -> Option<RgbaImage> {
    let (w, h) = image.size();
    // Where each face's top-left texel is, in faces, and whether it is turned by 180°.
    let (n, places): (u32, [(u32, u32, bool); 6]) = if w > 0 && 3 * w == 4 * h {
        (w / 4, [(2, 1, false), (0, 1, false), (1, 0, false), (1, 2, false), (1, 1, false), (3, 1, false)])
    } else if h > 0 && 4 * w == 3 * h {
        (w / 3, [(2, 1, false), (0, 1, false), (1, 0, false), (1, 2, false), (1, 1, false), (1, 3, true)])
    } else {
        return None;
    };
    let mut faces: Vec<Rgba> = Vec::with_capacity((6 * n * n) as usize);
    for (fx, fy, turned) in places {
        for y in 0..n {
            for x in 0..n {
                let (sx, sy) = if turned { (n - 1 - x, n - 1 - y) } else { (x, y) };
                faces.push(image.pixels()[((fy * n + sy) * w + fx * n + sx) as usize]);
            }
        }
    }
    RgbaImage::from_pixels(n, 6 * n, faces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envmap::layout::{cube_dir, texel_dir, Layout};

    /// A cross whose every texel holds the direction of the cube texel it stands for, laid out
    /// by the cross's own rules from the face-selection table.
    fn cross(n: u32, vertical: bool) -> RgbaImage {
        let (w, h) = if vertical { (3 * n, 4 * n) } else { (4 * n, 3 * n) };
        let mut image = RgbaImage::filled(w, h, [0.0; 4]);
        let places: [(u32, u32, u32, bool); 6] = if vertical {
            [(0, 2, 1, false), (1, 0, 1, false), (2, 1, 0, false), (3, 1, 2, false), (4, 1, 1, false), (5, 1, 3, true)]
        } else {
            [(0, 2, 1, false), (1, 0, 1, false), (2, 1, 0, false), (3, 1, 2, false), (4, 1, 1, false), (5, 3, 1, false)]
        };
        for (face, fx, fy, turned) in places {
            for y in 0..n {
                for x in 0..n {
                    let d = cube_dir(face, (x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32).normalize();
                    let (cx, cy) = if turned { (n - 1 - x, n - 1 - y) } else { (x, y) };
                    image.pixels_mut()[((fy * n + cy) * w + fx * n + cx) as usize] = [d.x, d.y, d.z, 1.0];
                }
            }
        }
        image
    }

    #[test]
    fn both_crosses_unfold_into_the_strip_of_faces() {
        for vertical in [false, true] {
            let n = 8;
            let strip = cube_from_cross(&cross(n, vertical)).expect("a cross's shape");
            assert_eq!(strip.size(), (n, 6 * n));
            for (i, p) in strip.pixels().iter().enumerate() {
                let d = texel_dir(Layout::Cube, (n, 6 * n), (i as u32 % n) as f32 + 0.5, (i as u32 / n) as f32 + 0.5);
                assert!((p[0] - d.x).abs() < 1e-6 && (p[1] - d.y).abs() < 1e-6 && (p[2] - d.z).abs() < 1e-6, "vertical {vertical}, texel {i}: {p:?} against {d:?}");
            }
        }
        assert!(cube_from_cross(&RgbaImage::filled(5, 3, [0.0; 4])).is_none());
    }

    #[test]
    fn both_crosses_are_continuous_across_their_edges() {
        // Neighbouring texels across each edge the middle row shows look in nearly the same
        // direction (one texel apart), so a photo's cross shows no seam there.
        let n = 16;
        let image = cross(n, false);
        let at = |x: u32, y: u32| {
            let p = image.pixels()[(y * 4 * n + x) as usize];
            glam::Vec3::new(p[0], p[1], p[2])
        };
        for y in n..2 * n {
            for edge in [n, 2 * n, 3 * n] {
                let gap = at(edge - 1, y).angle_between(at(edge, y));
                assert!(gap < 2.5 / n as f32, "row {y}, edge at column {edge}: {gap} rad apart");
            }
        }
        for x in n..2 * n {
            assert!(at(x, n - 1).angle_between(at(x, n)) < 2.5 / n as f32);
            assert!(at(x, 2 * n - 1).angle_between(at(x, 2 * n)) < 2.5 / n as f32);
        }
        // The vertical cross's column: +y, +z, −y and the turned −z, continuous down every edge.
        let image = cross(n, true);
        let at = |x: u32, y: u32| {
            let p = image.pixels()[(y * 3 * n + x) as usize];
            glam::Vec3::new(p[0], p[1], p[2])
        };
        for x in n..2 * n {
            for edge in [n, 2 * n, 3 * n] {
                let gap = at(x, edge - 1).angle_between(at(x, edge));
                assert!(gap < 2.5 / n as f32, "column {x}, edge at row {edge}: {gap} rad apart");
            }
        }
    }
}
