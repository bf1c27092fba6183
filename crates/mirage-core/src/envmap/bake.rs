//! A bake: an environment given by a function of direction, sampled into a map of a layout
//! (envmap.wgsl's `fs_env_bake` mirrors it).

use super::layout::{Layout, texel_dir};
use crate::image::{Rgba, RgbaImage};
use glam::Vec3;
use rayon::prelude::*;

/// Texel (x, y) of a `layout` map of resolution `n` is the mean of `samples`² radiances at
/// directions spread evenly over the texel (sample (a, b) at (x + (a + ½)/k, y + (b + ½)/k)),
/// summed in row-major sample order: a box filter over the texel's footprint.
pub fn bake(radiance: impl Fn(Vec3) -> Rgba + Sync, layout: Layout, n: u32, samples: u32) -> RgbaImage {
    let size = layout.size(n);
    let k = samples.max(1);
    let mut image = RgbaImage::filled(size.0, size.1, [0.0; 4]);
    image.pixels_mut().par_chunks_mut(size.0 as usize).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let mut sum = [0.0f32; 4];
            for b in 0..k {
                for a in 0..k {
                    let sx = x as f32 + (a as f32 + 0.5) / k as f32;
                    let sy = y as f32 + (b as f32 + 0.5) / k as f32;
                    let c = radiance(texel_dir(layout, size, sx, sy));
                    for i in 0..4 {
                        sum[i] += c[i];
                    }
                }
            }
            let norm = 1.0 / (k * k) as f32;
            *px = sum.map(|s| s * norm);
        }
    });
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bake_is_the_mean_of_its_samples_over_the_texel() {
        // A radiance linear in the direction's y: one sample is the texel centre's direction, and
        // many samples average over the texel (for latitude-longitude rows: the mean of cos θ over
        // the row's band of θ, here checked against the midpoint rule it is).
        let y = |d: Vec3| [d.y, 0.0, 0.0, 1.0];
        let one = bake(y, Layout::LatLong, 8, 1);
        let centre = texel_dir(Layout::LatLong, (16, 8), 3.5, 2.5);
        assert_eq!(one.pixels()[2 * 16 + 3][0], centre.y);
        let four = bake(y, Layout::LatLong, 8, 4);
        let expected: f32 = (0..4).map(|b| (std::f32::consts::PI * (2.0 + (b as f32 + 0.5) / 4.0) / 8.0).cos()).sum::<f32>() / 4.0;
        assert!((four.pixels()[2 * 16 + 3][0] - expected).abs() < 1e-6);
        assert_eq!(four.pixels()[2 * 16 + 3][3], 1.0);
    }
}
