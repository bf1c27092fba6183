//! Colour transfer functions and alpha conventions. Linear light inside; sRGB only at the edges.

use crate::Rgba;

/// IEC 61966-2-1 sRGB encode of one linear channel (mirrored by `srgb_encode` in WGSL).
#[inline]
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Inverse of [`srgb_encode`].
#[inline]
pub fn srgb_decode(c: f32) -> f32 {
    if c <= 0.040_45 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

#[inline]
pub fn premultiply(p: Rgba) -> Rgba {
    [p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]]
}

/// Straight alpha from premultiplied; a fully transparent pixel becomes transparent black.
#[inline]
pub fn unpremultiply(p: Rgba) -> Rgba {
    if p[3] > 0.0 { [p[0] / p[3], p[1] / p[3], p[2] / p[3], p[3]] } else { [0.0; 4] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_known_values() {
        for i in 0..=100 {
            let c = i as f32 / 100.0;
            assert!((srgb_decode(srgb_encode(c)) - c).abs() < 1e-6);
        }
        assert!((srgb_encode(0.5) - 0.735_356_6).abs() < 1e-6);
        assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-7);
    }

    #[test]
    fn premultiply_inverts() {
        let p = [0.2, 0.4, 0.8, 0.5];
        let q = unpremultiply(premultiply(p));
        assert!(p.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-7));
        assert_eq!(unpremultiply([1.0, 1.0, 1.0, 0.0]), [0.0; 4]);
    }
}

/// Whether colour channels hold alpha-multiplied values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Alpha {
    Premultiplied,
    Straight,
}

/// Whether values are linear light or already sRGB-encoded for display.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Transfer {
    Linear,
    Srgb,
}
