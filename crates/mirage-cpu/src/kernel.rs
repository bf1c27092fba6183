//! Row-band parallelism for full-image kernels: plain slices of pixels, no per-pixel dispatch.

use crate::fused::with_band_buffers;
use mirage_core::{Rgba, StoredImage};
use rayon::prelude::*;

/// Rows per task: large enough to amortise scheduling, small enough to balance.
const BAND_ROWS: usize = 8;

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
