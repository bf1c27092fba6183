//! Fitting an image to another size, filtered: fast_image_resize's separable convolution, whose
//! filter widens with the reduction (a 512 → 100 downsample averages about five source pixels
//! per output pixel instead of sampling two), on f32 RGBA with HDR values kept as they are.
//! Colour is premultiplied, so channels are filtered alike, with no alpha arithmetic.

use crate::{Rgba, RgbaImage};
use fast_image_resize::images::{TypedImage, TypedImageRef};
use fast_image_resize::pixels::F32x4;
use fast_image_resize::{FilterType, ResizeAlg, ResizeOptions, Resizer};

/// How an image of another size is made to fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    /// Scaled to the size, each axis on its own (the aspect ratio is not kept).
    Distort,
    /// Scaled to fit inside, the aspect ratio kept, centred; transparent black around it.
    Fit,
    /// Scaled to cover, the aspect ratio kept, centred; what overhangs is cropped.
    Fill,
    /// Not scaled: centred, cropped where larger, transparent black where smaller.
    Crop,
}

/// The reconstruction filter of a resize.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Box,
    Bilinear,
    /// Mitchell–Netravali (B = C = 1/3): sharp, with little ringing at HDR highlights.
    Mitchell,
    CatmullRom,
    Lanczos3,
}

impl Filter {
    fn resize_alg(self) -> ResizeAlg {
        ResizeAlg::Convolution(match self {
            Filter::Box => FilterType::Box,
            Filter::Bilinear => FilterType::Bilinear,
            Filter::Mitchell => FilterType::Mitchell,
            Filter::CatmullRom => FilterType::CatmullRom,
            Filter::Lanczos3 => FilterType::Lanczos3,
        })
    }
}

/// `image` made `size` as `fit` says, resampled with `filter`.
pub fn fit_to(image: &RgbaImage, size: (u32, u32), fit: Fit, filter: Filter) -> RgbaImage {
    let (w, h) = image.size();
    let (tw, th) = size;
    if (w, h) == size {
        return image.clone();
    }
    match fit {
        Fit::Distort => resize(image, None, size, filter),
        Fit::Fill => {
            // The centred part of the source with the target's aspect ratio.
            let scale = (tw as f64 / w as f64).max(th as f64 / h as f64);
            let (cw, ch) = (tw as f64 / scale, th as f64 / scale);
            resize(image, Some([(w as f64 - cw) / 2.0, (h as f64 - ch) / 2.0, cw, ch]), size, filter)
        }
        Fit::Fit => {
            let scale = (tw as f64 / w as f64).min(th as f64 / h as f64);
            let inner = (((w as f64 * scale).round() as u32).clamp(1, tw), ((h as f64 * scale).round() as u32).clamp(1, th));
            place(&resize(image, None, inner, filter), size)
        }
        Fit::Crop => place(image, size),
    }
}

/// `image` centred in a transparent image of `size` (cropped where it is larger).
fn place(image: &RgbaImage, size: (u32, u32)) -> RgbaImage {
    let mut out = RgbaImage::filled(size.0, size.1, [0.0; 4]);
    let (w, h) = image.size();
    // Offsets of the source in the target (negative: the source is cropped).
    let (dx, dy) = ((size.0 as i64 - w as i64) / 2, (size.1 as i64 - h as i64) / 2);
    for (y, row) in out.rows_mut().enumerate() {
        let sy = y as i64 - dy;
        if !(0..h as i64).contains(&sy) {
            continue;
        }
        let src = image.row(sy as u32);
        for (x, px) in row.iter_mut().enumerate() {
            let sx = x as i64 - dx;
            if (0..w as i64).contains(&sx) {
                *px = src[sx as usize];
            }
        }
    }
    out
}

/// The `crop` ([left, top, width, height] in source pixels) of `image`, resampled to `size`.
fn resize(image: &RgbaImage, crop: Option<[f64; 4]>, size: (u32, u32), filter: Filter) -> RgbaImage {
    let pixels: Vec<F32x4> = image.pixels().iter().map(|&p| F32x4::new(p)).collect();
    let (w, h) = image.size();
    let src = TypedImageRef::new(w, h, &pixels).expect("the pixels of a w × h image");
    let mut dst = TypedImage::<F32x4>::new(size.0, size.1);
    let mut options = ResizeOptions::new().resize_alg(filter.resize_alg());
    // Premultiplied already: no multiplying by alpha before filtering, no dividing after.
    options.mul_div_alpha = false;
    if let Some([left, top, cw, ch]) = crop {
        options = options.crop(left, top, cw, ch);
    }
    Resizer::new().resize_typed(&src, &mut dst, &options).expect("sizes are non-zero and the pixel types agree");
    let out: Vec<Rgba> = dst.pixels().iter().map(|p| p.0).collect();
    RgbaImage::from_pixels(size.0, size.1, out).expect("a resized image of its size")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stripes(w: u32, h: u32, period: u32) -> RgbaImage {
        let pixels = (0..w * h).map(|i| if (i % w) / period % 2 == 0 { [1.0, 1.0, 1.0, 1.0] } else { [0.0, 0.0, 0.0, 1.0] }).collect();
        RgbaImage::from_pixels(w, h, pixels).unwrap()
    }

    fn contrast(image: &RgbaImage) -> f32 {
        let row = image.row(image.height() / 2);
        let (lo, hi) = row.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
        hi - lo
    }

    #[test]
    fn a_downsample_filters_detail_finer_than_its_pixels() {
        // 3-pixel stripes (a period of 6) at 512 wide, down to 100: a period of 1.17 output
        // pixels, beyond Nyquist. Point sampling keeps full contrast (aliasing); a filter
        // whose support widens with the reduction averages it away.
        let src = stripes(512, 8, 3);
        assert!(contrast(&src.resized(100, 8)) > 0.9, "bilinear lookups at output centres alias");
        for filter in [Filter::Box, Filter::Bilinear, Filter::Mitchell, Filter::Lanczos3] {
            let c = contrast(&fit_to(&src, (100, 8), Fit::Distort, filter));
            assert!(c < 0.35, "{filter:?}: contrast {c} left after filtering");
        }
        // Stripes 32 output pixels wide survive the same reduction.
        assert!(contrast(&fit_to(&stripes(512, 8, 160), (100, 8), Fit::Distort, Filter::Mitchell)) > 0.95);
    }

    #[test]
    fn hdr_values_and_flat_colour_are_kept() {
        let flat = RgbaImage::filled(37, 23, [8.0, 0.5, 1e4, 0.75]);
        for fit in [Fit::Distort, Fit::Fill] {
            let out = fit_to(&flat, (64, 64), fit, Filter::Lanczos3);
            assert!(out.pixels().iter().all(|p| p.iter().zip([8.0, 0.5, 1e4, 0.75]).all(|(a, b)| (a - b).abs() <= 1e-3 * b)), "{fit:?}: {:?}", out.pixels()[0]);
        }
    }

    #[test]
    fn fit_fill_and_crop_keep_the_aspect_ratio() {
        // A 40 × 20 image of ones into 20 × 20.
        let src = RgbaImage::filled(40, 20, [1.0; 4]);
        // Fit: 20 × 10 of image in the middle rows, transparent above and below.
        let fit = fit_to(&src, (20, 20), Fit::Fit, Filter::Mitchell);
        let covered: Vec<bool> = (0..20).map(|y| fit.get(10, y).unwrap()[3] > 0.5).collect();
        assert_eq!(covered.iter().filter(|&&c| c).count(), 10, "{covered:?}");
        assert!(covered[5..15].iter().all(|&c| c) && !covered[0] && !covered[19]);
        // Fill: covers everything.
        assert!(fit_to(&src, (20, 20), Fit::Fill, Filter::Mitchell).pixels().iter().all(|p| (p[3] - 1.0).abs() < 1e-4));
        // Crop: 1:1, the middle 20 columns of the source.
        let ramp = RgbaImage::from_pixels(40, 1, (0..40).map(|x| [x as f32, 0.0, 0.0, 1.0]).collect()).unwrap();
        let crop = fit_to(&ramp, (20, 1), Fit::Crop, Filter::Mitchell);
        assert_eq!(crop.row(0).iter().map(|p| p[0]).collect::<Vec<_>>(), (10..30).map(|x| x as f32).collect::<Vec<_>>());
    }
}
