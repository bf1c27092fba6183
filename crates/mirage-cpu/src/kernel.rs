//! Row-band parallelism for full-image kernels: plain slices of pixels, no per-pixel dispatch.

use mirage_core::{Rgba, RgbaImage};
use rayon::prelude::*;

/// Rows per task: large enough to amortise scheduling, small enough to balance.
const BAND_ROWS: usize = 8;

/// Runs `f(y, row)` over every row of `out`, bands of rows in parallel.
pub fn par_rows(out: &mut RgbaImage, f: impl Fn(u32, &mut [Rgba]) + Sync) {
    let width = out.width() as usize;
    if width == 0 {
        return;
    }
    out.pixels_mut().par_chunks_mut(width * BAND_ROWS).enumerate().for_each(|(band, rows)| {
        for (i, row) in rows.chunks_exact_mut(width).enumerate() {
            f((band * BAND_ROWS + i) as u32, row);
        }
    });
}

/// Like [`par_rows`], with the matching rows of `inputs` (same size as `out`).
pub fn par_rows_with<const N: usize>(out: &mut RgbaImage, inputs: [&RgbaImage; N], f: impl Fn(u32, &mut [Rgba], [&[Rgba]; N]) + Sync) {
    let width = out.width() as usize;
    par_rows(out, |y, row| {
        let start = y as usize * width;
        let ins = inputs.map(|img| &img.pixels()[start..start + width]);
        f(y, row, ins)
    });
}
