//! Bilinear lookup of an environment map by direction, with the seams handled: a
//! latitude-longitude map wraps around in longitude and clamps at the poles; a cube map's taps
//! that fall off a face are taken from the face they fall onto (seamless filtering: the tap's
//! direction on the face's plane continued past its edge, looked up again); a sphere map clamps
//! at the image's edges. Mirrored by envmap.wgsl's `env_lookup`.

use super::layout::{Layout, cube_dir, cube_face_st, latlong_uv, sphere_st};
use crate::floor::floor;
use crate::image::{Rgba, RgbaImage, lerp_texel};
use glam::Vec3;

/// An environment map: an image and the layout its shape says.
#[derive(Clone, Debug)]
pub struct EnvImage {
    pub layout: Layout,
    pub image: RgbaImage,
}

impl EnvImage {
    /// `None` when the image's shape is no layout's.
    pub fn new(image: RgbaImage) -> Option<Self> {
        let (w, h) = image.size();
        Layout::of_size(w, h).map(|layout| Self { layout, image })
    }

    /// The map's resolution: the height of a latitude-longitude map, a cube face's side, a
    /// sphere map's side.
    pub fn resolution(&self) -> u32 {
        self.image.width().min(self.image.height())
    }

    /// The radiance arriving from direction `d` (any length; zero or non-finite gives 0).
    pub fn lookup(&self, d: Vec3) -> Rgba {
        if !d.is_finite() || d == Vec3::ZERO {
            return [0.0; 4];
        }
        let (w, h) = self.image.size();
        match self.layout {
            Layout::LatLong => {
                let (u, v) = latlong_uv(d);
                let (x, y) = (u * w as f32 - 0.5, v * h as f32 - 0.5);
                let (x0, y0) = (floor(x), floor(y));
                let col = |i: f32| (i as i64).rem_euclid(w as i64) as u32;
                let row = |j: f32| (j.max(0.0) as u32).min(h - 1);
                let texel = |i: f32, j: f32| self.texel(col(i), row(j));
                blend(texel(x0, y0), texel(x0 + 1.0, y0), texel(x0, y0 + 1.0), texel(x0 + 1.0, y0 + 1.0), x - x0, y - y0)
            }
            Layout::Cube => {
                let n = w;
                let (face, s, t) = cube_face_st(d);
                let (x, y) = (s * n as f32 - 0.5, t * n as f32 - 0.5);
                let (x0, y0) = (floor(x), floor(y));
                let texel = |i: f32, j: f32| {
                    let (f, ci, cj) = cube_texel(n, face, i, j);
                    self.texel(ci, f * n + cj)
                };
                blend(texel(x0, y0), texel(x0 + 1.0, y0), texel(x0, y0 + 1.0), texel(x0 + 1.0, y0 + 1.0), x - x0, y - y0)
            }
            Layout::Sphere => {
                let (s, t) = sphere_st(d.normalize());
                self.image.bilinear(s, 1.0 - t)
            }
        }
    }

    fn texel(&self, x: u32, y: u32) -> Rgba {
        self.image.pixels()[(y * self.image.width() + x) as usize]
    }
}

/// The texel `(face, column, row)` of a cube map of side `n` that tap `(i, j)` of `face` reads:
/// itself inside the face; past an edge, the texel its direction lands in on the next face.
pub fn cube_texel(n: u32, face: u32, i: f32, j: f32) -> (u32, u32, u32) {
    let last = n as f32 - 1.0;
    if (0.0..=last).contains(&i) && (0.0..=last).contains(&j) {
        return (face, i as u32, j as u32);
    }
    let d = cube_dir(face, (i + 0.5) / n as f32, (j + 0.5) / n as f32);
    let (f, s, t) = cube_face_st(d);
    let clamp = |c: f32| (c * n as f32).floor().clamp(0.0, last) as u32;
    (f, clamp(s), clamp(t))
}

/// The bilinear blend of four taps (top-left, top-right, bottom-left, bottom-right), as
/// `RgbaImage::bilinear` blends them.
fn blend(a: Rgba, b: Rgba, c: Rgba, d: Rgba, fx: f32, fy: f32) -> Rgba {
    std::array::from_fn(|k| lerp_texel(lerp_texel(a[k], b[k], fx), lerp_texel(c[k], d[k], fx), fy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envmap::layout::texel_dir;

    /// A map whose every texel holds its own direction.
    fn directions(layout: Layout, n: u32) -> EnvImage {
        let size = layout.size(n);
        let mut image = RgbaImage::filled(size.0, size.1, [0.0; 4]);
        for (y, row) in image.rows_mut().enumerate() {
            for (x, px) in row.iter_mut().enumerate() {
                let d = texel_dir(layout, size, x as f32 + 0.5, y as f32 + 0.5);
                *px = [d.x, d.y, d.z, 1.0];
            }
        }
        EnvImage { layout, image }
    }

    #[test]
    fn a_lookup_of_a_map_of_directions_gives_back_about_the_direction() {
        // Everywhere, seams and poles included, the blend of the four nearest texels' directions
        // is within a texel or two of the direction looked up.
        for layout in Layout::ALL {
            let n = 64;
            let map = directions(layout, n);
            let mut worst = 0.0f32;
            for i in 0..4000 {
                let a = i as f32 * 2.399_963;
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 4000.0;
                let d = Vec3::new((1.0 - z * z).sqrt() * a.cos(), (1.0 - z * z).sqrt() * a.sin(), z);
                // The sphere map squeezes the hemisphere away from the viewer into its rim.
                if layout == Layout::Sphere && d.z < -0.5 {
                    continue;
                }
                let p = map.lookup(d);
                let got = Vec3::new(p[0], p[1], p[2]);
                worst = worst.max(got.angle_between(d));
            }
            // A latitude-longitude texel spans π/n, a cube texel up to 2/n, a sphere texel near
            // the 60° ring about 4/n.
            let bound = 5.0 / n as f32;
            assert!(worst < bound, "{layout:?}: a lookup lands {worst} rad from its direction (bound {bound})");
        }
    }

    #[test]
    fn cube_taps_past_an_edge_read_the_neighbouring_face() {
        let n = 8;
        // Right of +x's last column is −z's first (+x's right edge is where −z begins).
        assert_eq!(cube_texel(n, 0, 8.0, 3.0), (5, 0, 3));
        // Above +z's top row is +y's bottom row, same columns.
        assert_eq!(cube_texel(n, 4, 2.0, -1.0), (2, 2, 7));
        // Inside, the tap itself.
        assert_eq!(cube_texel(n, 3, 7.0, 0.0), (3, 7, 0));
    }
}
