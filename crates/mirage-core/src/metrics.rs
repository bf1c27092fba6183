//! Image error metrics, in linear light.

use crate::RgbaImage;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorMetrics {
    pub rmse: f64,
    pub max_abs: f64,
    /// Peak signal-to-noise ratio against a peak of 1.0, in dB (infinite for identical images).
    pub psnr: f64,
    /// Pixels where either image holds a NaN or an infinity.
    pub non_finite: u64,
}

/// Compares two images of the same size over all four channels; `None` on a size mismatch.
pub fn compare(a: &RgbaImage, b: &RgbaImage) -> Option<ErrorMetrics> {
    if a.size() != b.size() {
        return None;
    }
    let (mut sum, mut max_abs, mut non_finite) = (0.0f64, 0.0f64, 0u64);
    for (p, q) in a.pixels().iter().zip(b.pixels()) {
        if p.iter().chain(q).any(|c| !c.is_finite()) {
            non_finite += 1;
            continue;
        }
        for i in 0..4 {
            let d = (p[i] as f64 - q[i] as f64).abs();
            sum += d * d;
            max_abs = max_abs.max(d);
        }
    }
    let n = (a.pixels().len() * 4).max(1) as f64;
    let rmse = (sum / n).sqrt();
    let psnr = if rmse == 0.0 { f64::INFINITY } else { 20.0 * (1.0 / rmse).log10() };
    Some(ErrorMetrics { rmse, max_abs, psnr, non_finite })
}

/// Per-pixel absolute difference, scaled so the largest difference is white (for failure reports).
pub fn difference_image(a: &RgbaImage, b: &RgbaImage) -> Option<RgbaImage> {
    if a.size() != b.size() {
        return None;
    }
    let diffs: Vec<f32> = a
        .pixels()
        .iter()
        .zip(b.pixels())
        // f32::max drops NaN: a NaN channel must make the pixel non-finite (magenta), not black.
        .map(|(p, q)| (0..4).map(|i| (p[i] - q[i]).abs()).fold(0.0f32, |m, d| if d.is_nan() || m.is_nan() { f32::NAN } else { m.max(d) }))
        .collect();
    let peak = diffs.iter().copied().filter(|d| d.is_finite()).fold(0.0, f32::max);
    let scale = if peak > 0.0 { 1.0 / peak } else { 0.0 };
    let px = diffs.iter().map(|d| if d.is_finite() { [d * scale, d * scale, d * scale, 1.0] } else { [1.0, 0.0, 1.0, 1.0] });
    RgbaImage::from_pixels(a.width(), a.height(), px.collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn difference_images_show_non_finite_pixels_in_magenta() {
        let a = RgbaImage::from_pixels(3, 1, vec![[0.0; 4], [0.0; 4], [0.0; 4]]).unwrap();
        let b = RgbaImage::from_pixels(3, 1, vec![[0.5, 0.0, 0.0, 0.0], [0.0, f32::NAN, 0.0, 0.0], [0.0, 0.0, f32::INFINITY, 0.0]]).unwrap();
        let d = difference_image(&a, &b).unwrap();
        assert_eq!(d.pixels(), [[1.0, 1.0, 1.0, 1.0], [1.0, 0.0, 1.0, 1.0], [1.0, 0.0, 1.0, 1.0]]);
    }

    #[test]
    fn metrics_of_a_known_difference() {
        let a = RgbaImage::filled(4, 4, [0.0; 4]);
        let mut b = a.clone();
        b.pixels_mut()[0] = [0.5, 0.0, 0.0, 0.0];
        let m = compare(&a, &b).unwrap();
        assert!((m.rmse - (0.25f64 / 64.0).sqrt()).abs() < 1e-12);
        assert_eq!(m.max_abs, 0.5);
        assert!(m.psnr.is_finite());
        assert_eq!(compare(&a, &a).unwrap().psnr, f64::INFINITY);
        assert!(compare(&a, &RgbaImage::filled(2, 2, [0.0; 4])).is_none());
    }
}
