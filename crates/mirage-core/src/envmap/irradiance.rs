//! Diffuse lighting by an environment: the radiance a white Lambertian surface of normal `n`
//! reflects under the environment `L`,
//!
//! `D(n) = (1/π) ∫ L(ω) max(0, n·ω) dω`
//!
//! (the irradiance over π), so that a surface of albedo ρ shows ρ·D(n). It is computed from a
//! latitude-longitude grid of the environment (2g × g texels, each box-filtered by a bake) as the
//! sum over the grid's texels of `L_j · Δω_j · max(0, n·ω_j) / π`, with `ω_j` the texel's centre
//! direction and `Δω_j = (2π / 2g)·(cos θ_top − cos θ_bottom)` its exact solid angle. A constant
//! environment c gives c up to the grid's quadrature error; `env_irradiance.wgsl` mirrors it in
//! the same order of operations.

use super::layout::{Layout, texel_dir};
use crate::image::{Rgba, RgbaImage};
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::PI;

/// The solid angle of a texel of row `y` of a `width` × `height` latitude-longitude map.
pub fn latlong_texel_solid_angle(y: u32, width: u32, height: u32) -> f32 {
    let (h, w) = (height.max(1) as f32, width.max(1) as f32);
    let top = (PI * y as f32 / h).cos();
    let bottom = (PI * (y + 1) as f32 / h).cos();
    (2.0 * PI / w) * (top - bottom)
}

/// The grid's texels as (centre direction, solid angle), row-major.
fn grid_texels(grid: &RgbaImage) -> Vec<(Vec3, f32)> {
    let size = (grid.width(), grid.height());
    (0..size.1)
        .flat_map(|y| {
            let solid = latlong_texel_solid_angle(y, size.0, size.1);
            (0..size.0).map(move |x| (texel_dir(Layout::LatLong, size, x as f32 + 0.5, y as f32 + 0.5), solid))
        })
        .collect()
}

/// `D(n)` for unit `n` from the latitude-longitude `grid` (its texels with their directions
/// and solid angles, as [`grid_texels`] lists them), alpha 1.
fn diffuse_with(grid: &RgbaImage, texels: &[(Vec3, f32)], n: Vec3) -> Rgba {
    let mut sum = [0.0f32; 3];
    for (l, &(w, solid)) in grid.pixels().iter().zip(texels) {
        let d = n.x * w.x + n.y * w.y + n.z * w.z;
        let k = solid * d.max(0.0);
        for c in 0..3 {
            sum[c] += l[c] * k;
        }
    }
    [sum[0] / PI, sum[1] / PI, sum[2] / PI, 1.0]
}

/// `D(n)` for unit `n` from the latitude-longitude `grid`.
pub fn diffuse(grid: &RgbaImage, n: Vec3) -> Rgba {
    diffuse_with(grid, &grid_texels(grid), n)
}

/// The map of `D` in `layout` at resolution `n`: each texel `D` at its centre direction.
pub fn diffuse_map(grid: &RgbaImage, layout: Layout, n: u32) -> RgbaImage {
    let texels = grid_texels(grid);
    let size = layout.size(n);
    let mut out = RgbaImage::filled(size.0, size.1, [0.0; 4]);
    out.pixels_mut().par_chunks_mut(size.0 as usize).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            *px = diffuse_with(grid, &texels, texel_dir(layout, size, x as f32 + 0.5, y as f32 + 0.5));
        }
    });
    out
}

/// A surface of premultiplied `albedo` lit by the diffuse lighting `d` (a texel of a [`diffuse_map`]),
/// added to `color`: `color + albedo·d` in RGB, `color`'s alpha (`EnvDiffuse`).
#[inline]
pub fn lit_diffuse(color: Rgba, albedo: Rgba, d: Rgba) -> Rgba {
    [color[0] + albedo[0] * d[0], color[1] + albedo[1] * d[1], color[2] + albedo[2] * d[2], color[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_covers_the_sphere_and_a_cosine_lobe_integrates_to_pi() {
        for g in [4u32, 16, 64] {
            let (w, h) = (2 * g, g);
            let total: f32 = (0..h).map(|y| latlong_texel_solid_angle(y, w, h) * w as f32).sum();
            // Exactly 4π up to f32 rounding of the cosines (measured ≤ 1.9e-6).
            assert!((total - 4.0 * PI).abs() < 1e-5, "{g}: {total}");
        }
        // A constant environment gives itself back, the error the grid's quadrature of the cosine
        // lobe, falling as the square of the grid's step (9.8e-3, 2.4e-3, 6.0e-4, 1.5e-4).
        let mut previous = f32::INFINITY;
        for g in [8u32, 16, 32, 64] {
            let grid = RgbaImage::filled(2 * g, g, [0.5, 1.0, 2.0, 1.0]);
            let worst = [Vec3::Y, Vec3::X, Vec3::new(0.3, -0.8, 0.52).normalize(), Vec3::NEG_Z]
                .iter()
                .map(|&n| {
                    let d = diffuse(&grid, n);
                    (d[0] - 0.5).abs().max((d[2] - 2.0).abs() / 4.0)
                })
                .fold(0.0f32, f32::max);
            assert!(worst < previous, "{g}: {worst} after {previous}");
            previous = worst;
        }
        assert!(previous < 4.5e-4, "{previous}");
    }

    #[test]
    fn light_from_one_side_lights_only_the_normals_that_face_it() {
        // The upper hemisphere at radiance 1, the lower black: D(n) = (1 + n_y)/2 exactly.
        let g = 64;
        let mut grid = RgbaImage::filled(2 * g, g, [0.0, 0.0, 0.0, 1.0]);
        for (i, px) in grid.pixels_mut().iter_mut().enumerate() {
            if (i as u32 / (2 * g)) < g / 2 {
                *px = [1.0; 4];
            }
        }
        for n in [Vec3::Y, Vec3::NEG_Y, Vec3::X, Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.48, -0.6, 0.64)] {
            let d = diffuse(&grid, n)[0];
            // Measured ≤ 3.0e-4 (the grid's quadrature at 64 rows).
            assert!((d - (1.0 + n.y) / 2.0).abs() < 1e-3, "{n}: {d}");
        }
    }
}
