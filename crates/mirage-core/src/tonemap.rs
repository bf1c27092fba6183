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
    /// The Khronos PBR Neutral tone mapper ([`pbr_neutral`]): on the colour as a whole, not per
    /// channel.
    PbrNeutral,
    /// AgX as three.js implements it ([`agx`]): on the colour as a whole.
    Agx,
}

/// The domain of the curves that map HDR to [0, 1] (Reinhard, ACES): NaN and negative values
/// become 0, +∞ its limit 1; huge values are capped where the curve has already reached its
/// limit in f32, so nothing overflows (ACES is exactly 1 from c ≈ 7.24 on; Reinhard's 1 + c
/// rounds to c from 2^24 on).
#[inline]
fn hdr_input(c: f32, cap: f32) -> f32 {
    if c > 0.0 { c.min(cap) } else { 0.0 }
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

/// The per-channel curves; [`ToneCurve::PbrNeutral`] and [`ToneCurve::Agx`] map the colour as a
/// whole ([`tonemap`] applies them), so here they pass the channel through.
#[inline]
pub fn tone_curve(curve: ToneCurve, c: f32) -> f32 {
    match curve {
        ToneCurve::Linear | ToneCurve::PbrNeutral | ToneCurve::Agx => c,
        ToneCurve::Reinhard => {
            let c = hdr_input(c, f32::MAX);
            c / (1.0 + c)
        }
        ToneCurve::Aces => {
            let c = hdr_input(c, 1e4);
            ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).clamp(0.0, 1.0)
        }
    }
}

/// The Khronos PBR Neutral tone mapper (KhronosGroup/ToneMapping, PBR_Neutral: its
/// specification's equations, in the order its sample GLSL evaluates them): with F90 = 0.04,
/// Ks = 0.8 − F90 and Kd = 0.15, x = min(R, G, B), f = x − x²/(4·F90) below 2·F90 else F90,
/// p = max(c − f); at or below Ks the colour is c − f, above it
/// (c − f)·(pn/p)·g + pn·(1 − g) with pn = 1 − (1 − Ks)²/(p + 1 − 2·Ks) and
/// g = 1/(Kd·(p − pn) + 1). Linear Rec. 709 in, linear [0, 1] out, no hue shift. Input as
/// `hdr_input` takes it: NaN and negatives 0, huge values capped at 1e6 (where the result is
/// already 1 to f32's precision), so +∞ gives white.
#[inline]
pub fn pbr_neutral(c: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let c = c.map(|v| hdr_input(v, 1e6));
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    // mix(c · new_peak / peak, new_peak, g)
    c.map(|v| {
        let scaled = v * (new_peak / peak);
        scaled + (new_peak - scaled) * g
    })
}

/// A 3 × 3 matrix, rows first, applied to a colour.
#[inline]
fn mat3(m: &[[f32; 3]; 3], c: [f32; 3]) -> [f32; 3] {
    m.map(|r| r[0] * c[0] + r[1] * c[1] + r[2] * c[2])
}

/// AgX (Troy Sobotka's, through Blender and Filament) as three.js ships it (`AgXToneMapping`,
/// r160 on): linear Rec. 709 → Rec. 2020 → AgX's inset matrix → log2, mapped from
/// [−12.47393, 4.026069] EV (middle grey 0.18 from 2^−10 to 2^6.5) onto [0, 1] → Wrensch's
/// sixth-order fit of the AgX contrast curve → the outset matrix → power 2.2 → Rec. 709,
/// clamped to [0, 1]. The matrices are three.js's, written here by rows (GLSL's `mat3` takes
/// columns). Input: NaN is 0, ±∞ and huge values ±1e30 (where the curve is flat in f32).
#[inline]
pub fn agx(c: [f32; 3]) -> [f32; 3] {
    const REC709_TO_REC2020: [[f32; 3]; 3] = [[0.6274, 0.3293, 0.0433], [0.0691, 0.9195, 0.0113], [0.0164, 0.0880, 0.8956]];
    const REC2020_TO_REC709: [[f32; 3]; 3] = [[1.6605, -0.5876, -0.0728], [-0.1246, 1.1329, -0.0083], [-0.0182, -0.1006, 1.1187]];
    const INSET: [[f32; 3]; 3] = [
        [0.856627153315983, 0.0951212405381588, 0.0482516061458583],
        [0.137318972929847, 0.761241990602591, 0.101439036467562],
        [0.11189821299995, 0.0767994186031903, 0.811302368396859],
    ];
    const OUTSET: [[f32; 3]; 3] = [
        [1.1271005818144368, -0.11060664309660323, -0.016493938717834573],
        [-0.1413297634984383, 1.157823702216272, -0.016493938717834257],
        [-0.14132976349843826, -0.11060664309660294, 1.2519364065950405],
    ];
    const MIN_EV: f32 = -12.47393;
    const MAX_EV: f32 = 4.026069;
    let c = c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(-1e30, 1e30) });
    let c = mat3(&INSET, mat3(&REC709_TO_REC2020, c));
    let c = c.map(|v| ((v.max(1e-10).log2() - MIN_EV) / (MAX_EV - MIN_EV)).clamp(0.0, 1.0));
    let c = c.map(agx_contrast);
    let c = mat3(&OUTSET, c).map(|v| v.max(0.0).powf(2.2));
    mat3(&REC2020_TO_REC709, c).map(|v| v.clamp(0.0, 1.0))
}

/// Wrensch's polynomial fit of AgX's default contrast curve, on [0, 1].
#[inline]
fn agx_contrast(x: f32) -> f32 {
    let (x2, x4) = (x * x, x * x * x * x);
    15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
}

/// Exposure, curve and optional sRGB encode of the colour channels; alpha passes through.
#[inline]
pub fn tonemap(p: Rgba, scale: f32, curve: ToneCurve, encode_srgb: bool) -> Rgba {
    let exposed = [p[0] * scale, p[1] * scale, p[2] * scale];
    let t = match curve {
        ToneCurve::PbrNeutral => pbr_neutral(exposed),
        ToneCurve::Agx => agx(exposed),
        _ => exposed.map(|c| tone_curve(curve, c)),
    };
    let f = |t: f32| if encode_srgb { crate::color::srgb_encode(t.max(0.0)) } else { t };
    [f(t[0]), f(t[1]), f(t[2]), p[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Narkowicz (2015), "ACES Filmic Tone Mapping Curve": x(ax + b) / (x(cx + d) + e) with his
    /// published a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14, in f64 (clamped as we clamp).
    fn aces_published(x: f64) -> f64 {
        let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
        ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
    }

    /// Largest |f32 − f64| of a curve over [0, 16] in 4096 steps.
    fn worst(curve: ToneCurve, truth: impl Fn(f64) -> f64) -> f64 {
        (0..=4096)
            .map(|i| {
                let x = 16.0 * i as f32 / 4096.0;
                (tone_curve(curve, x) as f64 - truth(x as f64)).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn aces_matches_narkowicz_published_fit() {
        let e = worst(ToneCurve::Aces, aces_published);
        println!("ACES f32 against f64: max abs {e:.2e}");
        // Measured 2.2e-7 (a few f32 ulps of values ≤ 1); margin 3×. Changing 2.51 to 2.515
        // moves ACES(1) by 1.6e-3.
        assert!(e <= 6.5e-7, "ACES f32 against f64: {e:e}");
        // The fit worked by hand in exact fractions: ACES(1) = 2.54/3.16 = 127/158,
        // ACES(0.5) = 0.6425/1.0425 = 257/417, ACES(2) = 10.1/11.04 = 505/552,
        // ACES(0.18) = 21681/81233.
        for (x, want) in [(1.0, 127.0 / 158.0), (0.5, 257.0 / 417.0), (2.0, 505.0 / 552.0), (0.18, 21681.0 / 81233.0)] {
            let got = tone_curve(ToneCurve::Aces, x as f32) as f64;
            assert!((got - want).abs() <= 1.2e-7, "ACES({x}) = {got}, by hand {want}");
        }
        // It crosses 1 where 0.08x² − 0.56x − 0.14 = 0, x = (0.56 + √0.3584)/0.16 ≈ 7.2417,
        // and is clamped to 1 above; its asymptote 2.51/2.43 > 1 is never reached.
        let cross = (0.56 + 0.3584f64.sqrt()) / 0.16;
        assert!(tone_curve(ToneCurve::Aces, (cross * 0.999) as f32) < 1.0);
        assert_eq!(tone_curve(ToneCurve::Aces, (cross * 1.001) as f32), 1.0);
        assert_eq!(tone_curve(ToneCurve::Aces, 0.0), 0.0);
        assert_eq!(tone_curve(ToneCurve::Aces, 1e6), 1.0);
    }

    #[test]
    fn reinhard_and_linear_match_their_formulas() {
        let e = worst(ToneCurve::Reinhard, |x| x / (1.0 + x));
        println!("Reinhard f32 against f64: max abs {e:.2e}");
        // Measured 3.0e-8 (one rounding of the division); margin 4×.
        assert!(e <= 1.2e-7, "Reinhard f32 against f64: {e:e}");
        // Exact in binary: 1/(1+1), 3/(1+3), 0.25/1.25.
        assert_eq!(tone_curve(ToneCurve::Reinhard, 1.0), 0.5);
        assert_eq!(tone_curve(ToneCurve::Reinhard, 3.0), 0.75);
        assert_eq!(tone_curve(ToneCurve::Reinhard, 0.25), 0.2);
        assert_eq!(worst(ToneCurve::Linear, |x| x), 0.0);
    }

    #[test]
    fn exposure_is_in_stops() {
        // 2^stops is exact in f32 for whole stops.
        for (stops, scale) in [(0.0, 1.0), (1.0, 2.0), (-2.0, 0.25), (5.0, 32.0)] {
            assert_eq!(exposure_scale(stops), scale);
        }
        assert!((exposure_scale(0.5) as f64 - std::f64::consts::SQRT_2).abs() <= 1.2e-7);
        assert_eq!(tonemap([0.25, 0.5, 1.0, 0.7], exposure_scale(1.0), ToneCurve::Linear, false), [0.5, 1.0, 2.0, 0.7]);
    }

    #[test]
    fn tonemap_is_exposure_then_curve_then_srgb() {
        // 0.5 at −1 stop is 0.25; Reinhard gives 0.2; sRGB of 0.2 by IEC 61966-2-1 in f64.
        let want = 1.055 * 0.2f64.powf(1.0 / 2.4) - 0.055;
        let got = tonemap([0.5, 0.5, 0.5, 0.3], exposure_scale(-1.0), ToneCurve::Reinhard, true);
        assert!((got[0] as f64 - want).abs() <= 1.2e-7, "{got:?} against {want}");
        assert_eq!(got[3], 0.3, "alpha passes through");
        // Negative colour is clamped to 0 before the encode (no NaN from pow).
        assert_eq!(tonemap([-1.0, 0.0, 0.0, 1.0], 1.0, ToneCurve::Linear, true)[0], 0.0);
    }
}
