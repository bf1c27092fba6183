//! What justifies each golden in tests/graphs/golden: it is computed here again in f64 from
//! the published formulas, independently of the code that blessed it. A golden is a
//! regression guard for both backends (tests/graphs/tonemap_curves_golden.ron); this test is
//! what makes it a truth.
//!
//! exposure_{reinhard,aces}.exr are the outputs of graphs/exposure_bracket.ron: a horizontal
//! gradient from (0, 0, 0) to (16, 12, 8) over 256 columns (column i is i/255 of the way),
//! exposure −2 stops, the curve, then the IEC 61966-2-1 sRGB encode; alpha 1.

use mirage::core::RgbaImage;
use mirage::core::io::load_image;
use std::path::Path;

fn srgb(c: f64) -> f64 {
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Narkowicz (2015): x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), clamped to [0, 1].
fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

fn golden(name: &str) -> RgbaImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/graphs/golden").join(name);
    load_image(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Largest |golden − formula| over the image.
fn worst(image: &RgbaImage, curve: impl Fn(f64) -> f64) -> f64 {
    assert_eq!(image.size(), (256, 64));
    let to = [16.0, 12.0, 8.0];
    let mut worst = 0.0f64;
    for y in 0..64 {
        for x in 0..256 {
            let p = image.get(x, y).expect("inside");
            assert_eq!(p[3], 1.0, "alpha at ({x}, {y})");
            for c in 0..3 {
                let linear = to[c] * x as f64 / 255.0 * 0.25;
                worst = worst.max((p[c] as f64 - srgb(curve(linear))).abs());
            }
        }
    }
    worst
}

#[test]
fn the_reinhard_golden_is_the_formula() {
    let e = worst(&golden("exposure_reinhard.exr"), |x| x / (1.0 + x));
    println!("exposure_reinhard.exr against f64: max abs {e:.2e}");
    // Measured 1.3e-7 (the f32 ramp, division and pow); margin 3×.
    assert!(e <= 4e-7, "the Reinhard golden is {e:e} from the formula");
}

#[test]
fn the_aces_golden_is_the_formula() {
    let e = worst(&golden("exposure_aces.exr"), aces);
    println!("exposure_aces.exr against f64: max abs {e:.2e}");
    // Measured 1.8e-7; margin 3×. ACES with 2.515 for 2.51 would be 1.6e-3 away.
    assert!(e <= 5.5e-7, "the ACES golden is {e:e} from the formula");
}
