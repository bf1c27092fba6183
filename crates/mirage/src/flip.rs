//! FLIP (NVIDIA's perceptual image difference, through the nv-flip crate) for `mirage compare`.

use mirage_core::RgbaImage;
use mirage_core::color::srgb_encode;

/// Mean LDR-FLIP of two images shown on a display: premultiplied colour over black, sRGB
/// encoded, 8 bits, at nv-flip's default viewing distance. `None` on a size mismatch.
pub fn flip_mean(reference: &RgbaImage, test: &RgbaImage) -> Option<f64> {
    if reference.size() != test.size() || reference.width() == 0 || reference.height() == 0 {
        return None;
    }
    let display = |img: &RgbaImage| {
        let bytes: Vec<u8> = img
            .pixels()
            .iter()
            .flat_map(|p| [p[0], p[1], p[2]])
            .map(|c| (srgb_encode(if c.is_finite() { c.clamp(0.0, 1.0) } else { 0.0 }) * 255.0).round() as u8)
            .collect();
        nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &bytes)
    };
    let error = nv_flip::flip(display(reference), display(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    Some(nv_flip::FlipPool::from_image(&error).mean() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_zero_flip_and_different_ones_do_not() {
        let a = RgbaImage::filled(32, 32, [0.2, 0.4, 0.6, 1.0]);
        assert_eq!(flip_mean(&a, &a), Some(0.0));
        let b = RgbaImage::filled(32, 32, [0.9, 0.1, 0.1, 1.0]);
        let f = flip_mean(&a, &b).unwrap();
        assert!(f > 0.3 && f <= 1.0, "{f}");
        assert_eq!(flip_mean(&a, &RgbaImage::filled(8, 8, [0.0; 4])), None);
    }
}
