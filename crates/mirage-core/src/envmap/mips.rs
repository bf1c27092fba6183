//! Mip chains of environment maps and their trilinear lookup, with the level of detail chosen
//! from the angle a pixel's reflection spans rather than from texture-coordinate derivatives,
//! which jump at a latitude-longitude seam and across cube faces (the classic seam line, where
//! a GPU's derivatives pick the smallest level): an angle has no seam. Mirrored by
//! envmap.wgsl's `env_lookup_level` and env_reflect.wgsl.

use super::layout::Layout;
use crate::floor::floor;
use super::lookup::EnvImage;
use crate::image::{Rgba, RgbaImage, lerp_texel};
use glam::Vec3;

/// A map and its mip levels, each half the resolution of the one before.
#[derive(Clone, Debug)]
pub struct EnvMips {
    pub levels: Vec<EnvImage>,
}

impl EnvImage {
    /// The next mip level: each texel the mean of the 2 × 2 texels it covers, summed row by row
    /// (a box filter; a cube's faces are stacked, so with an even side no block straddles two
    /// faces). `None` when the map cannot halve: an odd resolution, or 1.
    pub fn half(&self) -> Option<EnvImage> {
        let n = self.resolution();
        if n < 2 || n % 2 != 0 {
            return None;
        }
        let (w, h) = self.image.size();
        let (hw, hh) = (w / 2, h / 2);
        let src = self.image.pixels();
        let at = |x: u32, y: u32| src[(y * w + x) as usize];
        let pixels = (0..hh)
            .flat_map(|y| (0..hw).map(move |x| (x, y)))
            .map(|(x, y)| {
                let (a, b, c, d) = (at(2 * x, 2 * y), at(2 * x + 1, 2 * y), at(2 * x, 2 * y + 1), at(2 * x + 1, 2 * y + 1));
                std::array::from_fn(|k| (((a[k] + b[k]) + c[k]) + d[k]) * 0.25)
            })
            .collect();
        Some(EnvImage { layout: self.layout, image: RgbaImage::from_pixels(hw, hh, pixels)? })
    }
}

impl EnvMips {
    /// The chain from `base` down, as long as each level halves.
    pub fn new(base: EnvImage) -> Self {
        let mut mips = EnvMips { levels: vec![base] };
        mips.rebuild();
        mips
    }

    /// Remakes the levels below level 0 (after level 0 changed).
    pub fn rebuild(&mut self) {
        self.levels.truncate(1);
        while let Some(next) = self.levels.last().and_then(EnvImage::half) {
            self.levels.push(next);
        }
    }

    /// Trilinear: the bilinear lookups of the two levels around `lod` (clamped to the chain),
    /// blended by its fraction; an exact level (or a NaN lod: level 0) is one bilinear lookup.
    pub fn lookup(&self, d: Vec3, lod: f32) -> Rgba {
        let last = (self.levels.len() - 1) as f32;
        let lod = if lod.is_nan() { 0.0 } else { lod.clamp(0.0, last) };
        let l0 = floor(lod);
        let t = lod - l0;
        let a = self.levels[l0 as usize].lookup(d);
        if t == 0.0 {
            return a;
        }
        let b = self.levels[l0 as usize + 1].lookup(d);
        std::array::from_fn(|k| lerp_texel(a[k], b[k], t))
    }
}

/// The angle one texel of level 0 spans where the map resolves directions best: π/n a row of a
/// latitude-longitude map of n rows, (π/2)/n at a cube face's centre, 4/n at a sphere map's
/// centre (s = rx/m + ½ with m = 4 there).
pub fn texel_angle(layout: Layout, n: u32) -> f32 {
    let n = n.max(1) as f32;
    match layout {
        Layout::LatLong => std::f32::consts::PI / n,
        Layout::Cube => std::f32::consts::FRAC_PI_2 / n,
        Layout::Sphere => 4.0 / n,
    }
}

/// The level of detail of a pixel whose reflection spans `footprint` radians:
/// log2(footprint / texel angle), before clamping to the chain (negative: magnified).
pub fn level_of_detail(layout: Layout, n: u32, footprint: f32) -> f32 {
    (footprint / texel_angle(layout, n)).log2()
}

/// A pixel's footprint: the larger of the chords from its unit reflection `r` to its
/// neighbours' in x and in y (the chord is the angle to within 1 % below 0.35 rad); 0 where
/// it has none.
pub fn footprint(r: Vec3, rx: Option<Vec3>, ry: Option<Vec3>) -> f32 {
    let chord = |o: Option<Vec3>| o.map_or(0.0, |o| (o - r).length());
    chord(rx).max(chord(ry))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envmap::bake::bake;
    use crate::envmap::procedural::Procedural;

    #[test]
    fn each_level_is_the_box_filtered_level_above() {
        let sky = Procedural::Checker { cells: 4, a: [1.0, 0.5, 0.25], b: [0.0, 0.1, 0.2] };
        for layout in Layout::ALL {
            let base = EnvImage { layout, image: bake(|d| { let c = sky.radiance(d.as_dvec3()); [c.x as f32, c.y as f32, c.z as f32, 1.0] }, layout, 16, 2) };
            let mips = EnvMips::new(base.clone());
            // 16, 8, 4, 2, 1.
            assert_eq!(mips.levels.len(), 5, "{layout:?}");
            for (k, level) in mips.levels.iter().enumerate() {
                assert_eq!(level.image.size(), layout.size(16 >> k));
            }
            // Each level's mean is the level above's (a box filter keeps the mean).
            let mean = |m: &EnvImage| m.image.pixels().iter().map(|p| f64::from(p[0])).sum::<f64>() / m.image.pixels().len() as f64;
            for pair in mips.levels.windows(2) {
                assert!((mean(&pair[0]) - mean(&pair[1])).abs() < 1e-6);
            }
            // A texel of level 1 by hand.
            let p = base.image.pixels();
            let w = base.image.width() as usize;
            let expected = (((p[0][0] + p[1][0]) + p[w][0]) + p[w + 1][0]) * 0.25;
            assert_eq!(mips.levels[1].image.pixels()[0][0], expected);
        }
        // An odd resolution has no next level.
        let odd = EnvImage { layout: Layout::LatLong, image: RgbaImage::filled(6, 3, [1.0; 4]) };
        assert_eq!(EnvMips::new(odd).levels.len(), 1);
    }

    #[test]
    fn trilinear_blends_the_levels_around_the_lod() {
        let mk = |v: f32, n: u32| EnvImage { layout: Layout::LatLong, image: RgbaImage::filled(2 * n, n, [v, v, v, 1.0]) };
        let mips = EnvMips { levels: vec![mk(1.0, 8), mk(3.0, 4), mk(5.0, 2)] };
        let d = Vec3::new(0.3, 0.2, -1.0);
        assert_eq!(mips.lookup(d, 0.0)[0], 1.0);
        assert_eq!(mips.lookup(d, 1.0)[0], 3.0);
        assert_eq!(mips.lookup(d, 0.25)[0], 1.5);
        assert_eq!(mips.lookup(d, 1.5)[0], 4.0);
        // Clamped to the chain; NaN is level 0.
        assert_eq!(mips.lookup(d, -3.0)[0], 1.0);
        assert_eq!(mips.lookup(d, 9.0)[0], 5.0);
        assert_eq!(mips.lookup(d, f32::NAN)[0], 1.0);
    }

    #[test]
    fn the_lod_is_the_footprint_in_texels() {
        // A footprint of one texel is level 0, of four texels level 2, in every layout.
        for layout in Layout::ALL {
            let a = texel_angle(layout, 64);
            assert!(level_of_detail(layout, 64, a).abs() < 1e-6);
            assert!((level_of_detail(layout, 64, 4.0 * a) - 2.0).abs() < 1e-5);
        }
        let r = Vec3::Z;
        let f = footprint(r, Some(Vec3::new(0.01, 0.0, 1.0).normalize()), Some(Vec3::new(0.0, -0.03, 1.0).normalize()));
        assert!((f - 0.03).abs() < 1e-4, "{f}");
        assert_eq!(footprint(r, None, None), 0.0);
    }
}
