//! Exposure and tone curves (display-referred output in [0, 1] for the curves that map HDR).

use crate::Rgba;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ToneCurve {
    /// Exposure only, values pass through (clamped later by an 8-bit encode).
    Linear,
    /// Reinhard `c / (1 + c)` per channel.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve, clamped to [0, 1].
    Aces,
}

impl ToneCurve {
    /// Its index in the WGSL uniform block.
    pub fn index(self) -> u32 {
        self as u32
    }
}

#[inline]
pub fn exposure_scale(stops: f32) -> f32 {
    stops.exp2()
}

#[inline]
pub fn tone_curve(curve: ToneCurve, c: f32) -> f32 {
    match curve {
        ToneCurve::Linear => c,
        ToneCurve::Reinhard => c / (1.0 + c),
        ToneCurve::Aces => ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).clamp(0.0, 1.0),
    }
}

/// Exposure, curve and optional sRGB encode of the colour channels; alpha passes through.
#[inline]
pub fn tonemap(p: Rgba, scale: f32, curve: ToneCurve, encode_srgb: bool) -> Rgba {
    let f = |c: f32| {
        let t = tone_curve(curve, c * scale);
        if encode_srgb { crate::color::srgb_encode(t.max(0.0)) } else { t }
    };
    [f(p[0]), f(p[1]), f(p[2]), p[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_map_zero_to_zero_and_saturate() {
        for c in [ToneCurve::Linear, ToneCurve::Reinhard, ToneCurve::Aces] {
            assert_eq!(tone_curve(c, 0.0), 0.0);
        }
        assert!((tone_curve(ToneCurve::Reinhard, 1.0) - 0.5).abs() < 1e-7);
        assert_eq!(tone_curve(ToneCurve::Aces, 1e6), 1.0);
        assert!(tone_curve(ToneCurve::Aces, 0.18) > 0.1 && tone_curve(ToneCurve::Aces, 0.18) < 0.3);
    }

    #[test]
    fn exposure_is_in_stops() {
        assert_eq!(exposure_scale(1.0), 2.0);
        assert_eq!(tonemap([0.25, 0.5, 1.0, 0.7], exposure_scale(1.0), ToneCurve::Linear, false), [0.5, 1.0, 2.0, 0.7]);
    }
}
