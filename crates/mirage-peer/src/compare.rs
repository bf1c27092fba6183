//! Image comparison in linear 8-bit levels, and the PNGs written for looking at the images.

use mirage::core::RgbaImage;
use std::path::Path;

/// mirage's linear f32 output as the 8-bit levels an RGBA8 framebuffer would hold:
/// round(clamp(v, 0, 1) · 255) per channel (not the sRGB encoding `Png8` writes).
pub fn linear_rgba8(image: &RgbaImage) -> Vec<u8> {
    image.pixels().iter().flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).collect()
}

/// Differences over the R, G and B channels (alpha is left out: the hand-written programs and
/// mirage do not define it the same way where nothing is drawn).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// Root mean square difference, in 8-bit levels.
    pub rmse: f64,
    /// Largest absolute difference of one channel, in 8-bit levels.
    pub max: u8,
    /// Pixels where any of R, G, B differ.
    pub pixels: usize,
    pub total: usize,
}

pub fn difference(a: &[u8], b: &[u8]) -> Option<Difference> {
    if a.len() != b.len() || !a.len().is_multiple_of(4) {
        return None;
    }
    let (mut sum, mut max, mut pixels) = (0u64, 0u8, 0usize);
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let mut any = false;
        for c in 0..3 {
            let d = p[c].abs_diff(q[c]);
            sum += d as u64 * d as u64;
            max = max.max(d);
            any |= d != 0;
        }
        pixels += any as usize;
    }
    let total = a.len() / 4;
    let rmse = if total == 0 { 0.0 } else { (sum as f64 / (3 * total) as f64).sqrt() };
    Some(Difference { rmse, max, pixels, total })
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let share = 100.0 * self.pixels as f64 / self.total.max(1) as f64;
        write!(f, "RMSE {:.3}, max {}, {} px differ ({share:.2} %)", self.rmse, self.max, self.pixels)
    }
}

/// |a − b| per channel, scaled by `gain`, opaque: where and how much two images differ.
pub fn difference_image(a: &[u8], b: &[u8], gain: u32) -> Vec<u8> {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .flat_map(|(p, q)| {
            let d = |c: usize| (p[c].abs_diff(q[c]) as u32 * gain).min(255) as u8;
            [d(0), d(1), d(2), 255]
        })
        .collect()
}

/// RGBA8 pixels (row 0 at the top) as a PNG, the bytes as they are (linear values, no sRGB
/// encoding), through a temporary file renamed into place.
pub fn write_png(path: &Path, pixels: &[u8], size: (u32, u32)) -> Result<(), String> {
    let tmp = path.with_extension("png.tmp");
    image::save_buffer_with_format(&tmp, pixels, size.0, size.1, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn difference_in_levels_over_rgb() {
        let a = [10, 20, 30, 255, 0, 0, 0, 0];
        let b = [13, 20, 26, 0, 0, 0, 0, 255];
        let d = difference(&a, &b).unwrap();
        // Squares 9 + 16 over 6 channels; alpha ignored.
        assert_eq!(d.max, 4);
        assert!((d.rmse - (25.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert_eq!((d.pixels, d.total), (1, 2));
        assert_eq!(difference(&a, &b[..4]), None);
        assert_eq!(difference(&a, &a).unwrap().rmse, 0.0);
    }

    #[test]
    fn mirage_output_quantises_linearly() {
        let image = RgbaImage::from_pixels(2, 1, vec![[0.8, 0.2, 0.1, 1.0], [-0.5, 1.5, 0.5, f32::NAN]]).unwrap();
        // 0.1 · 255 = 25.5000004 in f32: rounds up, as a UNORM conversion does.
        assert_eq!(linear_rgba8(&image), vec![204, 51, 26, 255, 0, 255, 128, 0]);
    }

    #[test]
    fn difference_image_scales_and_clamps() {
        assert_eq!(difference_image(&[0, 10, 200, 7], &[1, 0, 0, 9], 16), vec![16, 160, 255, 255]);
    }
}
