//! Row-band parallelism for full-image kernels: plain slices of pixels, no per-pixel dispatch.

use crate::fused::with_band_buffers;
use mirage_core::{Rgba, StoredImage};
use rayon::prelude::*;

/// Rows per task: large enough to amortise scheduling, small enough to balance.
const BAND_ROWS: usize = 8;

/// `out.fill(value)`, two texels a store with AVX where the CPU has it: clearing a raster's band
/// and copying a uniform stretch write most of a fused pass's bytes.
pub fn fill_texels(out: &mut [Rgba], value: Rgba) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above.
        return unsafe { fill_texels_avx(out, value) };
    }
    out.fill(value);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn fill_texels_avx(out: &mut [Rgba], value: Rgba) {
    use std::arch::x86_64::{_mm256_loadu_ps, _mm256_storeu_ps};
    let pair = [value, value];
    // SAFETY: eight f32s read from `pair`; each store writes two texels of `out`'s own pairs.
    unsafe {
        let pair = _mm256_loadu_ps(pair.as_flattened().as_ptr());
        let mut pairs = out.chunks_exact_mut(2);
        for two in &mut pairs {
            _mm256_storeu_ps(two.as_flattened_mut().as_mut_ptr(), pair);
        }
        pairs.into_remainder().fill(value);
    }
}

/// Runs `f(y, row)` over every row of `out`, bands of rows in parallel. `f` computes f32 RGBA;
/// the row is stored in `out`'s format (in place where that is Rgba32Float).
pub fn par_rows(out: &mut StoredImage, f: impl Fn(u32, &mut [Rgba]) + Sync) {
    let width = out.width() as usize;
    if width == 0 {
        return;
    }
    if let Some(pixels) = out.as_rgba_mut() {
        pixels.par_chunks_mut(width * BAND_ROWS).enumerate().for_each(|(band, rows)| {
            for (i, row) in rows.chunks_exact_mut(width).enumerate() {
                f((band * BAND_ROWS + i) as u32, row);
            }
        });
        return;
    }
    out.chunks_mut(width * BAND_ROWS).into_par_iter().enumerate().for_each(|(band, mut rows)| {
        with_band_buffers(&[width], |row| {
            for i in 0..rows.len() / width {
                f((band * BAND_ROWS + i) as u32, row[0]);
                rows.write(i * width, row[0]);
            }
        })
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_texels_fills_every_texel_and_nothing_past_the_slice() {
        let value = [1.0, -2.0, f32::from_bits(0x7fc0_0001), -0.0];
        for len in 0..9 {
            // A slice of the middle of a row: the texels either side stay as they were.
            let mut row = vec![[7.0f32; 4]; len + 2];
            fill_texels(&mut row[1..=len], value);
            let bits = |t: &Rgba| t.map(f32::to_bits);
            assert!(row[1..=len].iter().all(|t| bits(t) == bits(&value)), "{len} texels");
            assert_eq!((row[0], row[len + 1]), ([7.0; 4], [7.0; 4]), "{len} texels");
        }
    }
}
