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

/// A pixel whose colour is `transfer`-encoded with the `alpha` convention, as linear
/// premultiplied colour (how EXR stores colour, and what compositing nodes take).
#[inline]
pub fn linear_premultiplied(p: Rgba, transfer: Transfer, alpha: Alpha) -> Rgba {
    let p = if transfer == Transfer::Srgb { [srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]), p[3]] } else { p };
    if alpha == Alpha::Straight { premultiply(p) } else { p }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// IEC 61966-2-1 in f64, from the standard's constants.
    fn encode_iec(c: f64) -> f64 {
        if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
    }
    fn decode_iec(v: f64) -> f64 {
        if v <= 0.040_45 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
    }

    #[test]
    fn srgb_matches_iec_61966_2_1() {
        let (mut enc, mut dec, mut trip) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..=4096 {
            let c = i as f32 / 4096.0;
            enc = enc.max((srgb_encode(c) as f64 - encode_iec(c as f64)).abs());
            dec = dec.max((srgb_decode(c) as f64 - decode_iec(c as f64)).abs());
            trip = trip.max((srgb_decode(srgb_encode(c)) - c).abs() as f64);
        }
        println!("sRGB f32 against f64: encode {enc:.2e}, decode {dec:.2e}, round trip {trip:.2e}");
        // Measured: encode 1.4e-7, decode 1.9e-7, round trip 2.4e-7 (pow in f32); margin 3×.
        assert!(enc <= 4.5e-7 && dec <= 6e-7 && trip <= 7.5e-7, "encode {enc:e}, decode {dec:e}, round trip {trip:e}");
        // The two pieces meet: 12.92 · 0.0031308 = 0.040449936, the standard's 0.04045 to the
        // 5 digits it gives (6.4e-8 off).
        assert!((srgb_encode(0.003_130_8) - 0.040_45).abs() <= 1e-7);
        // The linear segment below 0.0031308 (one f32 rounding of the product: 1 ulp).
        assert!((srgb_encode(0.001) - 0.012_92).abs() <= 1e-9, "linear segment below 0.0031308");
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() <= 1.2e-7);
    }

    #[test]
    fn srgb_gives_the_known_8_bit_codes() {
        // Linear 0.5 is sRGB code 188, 18 % grey is 118, 0.214 is 127 (127.489), 0.001 is 3;
        // code 128 decodes to 0.2158605, code 10 (linear segment) to 10/255/12.92 = 0.00303527.
        let code = |c: f32| (srgb_encode(c) * 255.0).round() as u8;
        for (linear, want) in [(0.5, 188), (0.18, 118), (0.214, 127), (0.001, 3), (1.0, 255), (0.0, 0)] {
            assert_eq!(code(linear), want, "sRGB code of linear {linear}");
        }
        for (c, want) in [(128u8, 0.215_860_5), (10, 0.003_035_27), (11, 0.003_346_536), (188, 0.502_886_5)] {
            let got = srgb_decode(c as f32 / 255.0) as f64;
            assert!((got - want).abs() <= 1e-7, "code {c} decodes to {got}, expected {want}");
        }
    }

    #[test]
    fn premultiply_by_hand() {
        assert_eq!(premultiply([0.2, 0.4, 0.8, 0.5]), [0.1, 0.2, 0.4, 0.5]);
        assert_eq!(unpremultiply([0.1, 0.2, 0.4, 0.5]), [0.2, 0.4, 0.8, 0.5]);
        assert_eq!(unpremultiply([1.0, 1.0, 1.0, 0.0]), [0.0; 4], "transparent black, not NaN");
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
