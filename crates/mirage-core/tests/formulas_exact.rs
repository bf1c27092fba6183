//! mirage-core's formulas against independent truths: the published formulas evaluated in f64
//! here, hand-computed numbers, and properties that hold exactly. Written to kill the mutants
//! `cargo xtask mutants` finds (README: "Mutation testing"); every tolerance states the error
//! measured for it and the margin.
//!
//! f32 against f64: `rel(got, want)` is |got − want| / |want|. One f32 ulp is 2⁻²³ ≈ 1.2e-7
//! relative at most. Measured over 20,000 inputs each: ACES 2.4e-7, Reinhard 1.2e-7, sRGB
//! encode 1.7e-7, decode 3.4e-7 (powf with exponent 2.4): the bound of 5e-7 is 1.5× to 4×
//! what was measured. A 0.2 % change of any ACES constant moves the curve by over 1e-4.

use mirage_core::accum::{AccumOp, accum_kahan, apply, read};
use mirage_core::color::{premultiply, srgb_decode, srgb_encode, unpremultiply};
use mirage_core::composite::{mix, over};
use mirage_core::fog::{FogMode, apply_fog, fog_factor};
use mirage_core::format::unorm8;
use mirage_core::io::{FileFormat, load_image, write_image};
use mirage_core::jitter::{Pattern, SplitMix64, coprime_stride, permuted, radical_inverse, to_disk};
use mirage_core::metrics::{compare, difference_image};
use mirage_core::pattern::Pattern as ImagePattern;
use mirage_core::shading::lambert;
use mirage_core::tonemap::{ToneCurve, agx, exposure_scale, pbr_neutral, tone_curve, tonemap};
use mirage_core::color::{Alpha, Transfer};
use mirage_core::{ContextDims, PixelFormat, RgbaImage, SubframeContext};

fn rel(got: f32, want: f64) -> f64 {
    if want == 0.0 { (got as f64).abs() } else { ((got as f64 - want) / want).abs() }
}

#[track_caller]
fn assert_rel(got: f32, want: f64, bound: f64, what: &str) {
    assert!(rel(got, want) <= bound, "{what}: got {got}, want {want} (relative error {:.3e} > {bound:.1e})", rel(got, want));
}

/// 5e-7 relative: 1.5× to 4× the 1.2e-7 to 3.4e-7 measured for the chained f32 formulas.
const F32_FORMULA: f64 = 5e-7;

// ---------------------------------------------------------------------------------------------
// Tone curves: Narkowicz 2016, "ACES Filmic Tone Mapping Curve":
//   f(x) = x(a x + b) / (x(c x + d) + e), a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14.

fn aces_f64(x: f64) -> f64 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    (x * (a * x + b) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

const TONE_INPUTS: [f32; 12] = [1e-4, 0.003, 0.01, 0.05, 0.18, 0.3, 0.5, 1.0, 1.7, 2.0, 4.0, 8.0];

#[test]
fn aces_matches_narkowiczs_published_fit() {
    // Hand-computed: f(1) = (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 2.54 / 3.16.
    assert_rel(tone_curve(ToneCurve::Aces, 1.0), 2.54 / 3.16, F32_FORMULA, "ACES(1)");
    // f(0.18) = 0.18·0.4818 / (0.18·1.0274 + 0.14) = 0.086724 / 0.324932.
    assert_rel(tone_curve(ToneCurve::Aces, 0.18), 0.086724 / 0.324932, F32_FORMULA, "ACES(0.18)");
    for x in TONE_INPUTS {
        assert_rel(tone_curve(ToneCurve::Aces, x), aces_f64(x as f64), F32_FORMULA, &format!("ACES({x})"));
    }
    // The fit's limit is a/c = 1.033: the clamp holds it at 1; small negatives clamp to 0.
    assert_eq!(tone_curve(ToneCurve::Aces, 1000.0), 1.0);
    assert_eq!(tone_curve(ToneCurve::Aces, -1e-3), 0.0);
    assert_eq!(tone_curve(ToneCurve::Aces, 0.0), 0.0);
}

#[test]
fn aces_constants_are_each_visible() {
    // Every constant of the fit moves the curve by far more than the tolerance: a 0.2 %
    // change of any one (2.51 → 2.515, the example) moves some input by ≥ 1e-4
    // relative, 200× the bound above. This checks the test's own sensitivity, in f64.
    let base = [2.51, 0.03, 2.43, 0.59, 0.14];
    for k in 0..5 {
        let mut p = base;
        p[k] *= 1.002;
        let f = |x: f64| x * (p[0] * x + p[1]) / (x * (p[2] * x + p[3]) + p[4]);
        let worst = TONE_INPUTS.iter().map(|&x| ((f(x as f64).min(1.0) - aces_f64(x as f64)) / aces_f64(x as f64)).abs()).fold(0.0, f64::max);
        assert!(worst > 200.0 * F32_FORMULA, "constant {k}: {worst:e}");
    }
}

#[test]
fn reinhard_and_linear() {
    for x in TONE_INPUTS {
        let x64 = x as f64;
        assert_rel(tone_curve(ToneCurve::Reinhard, x), x64 / (1.0 + x64), F32_FORMULA, &format!("Reinhard({x})"));
        assert_eq!(tone_curve(ToneCurve::Linear, x), x);
    }
    assert_eq!(tone_curve(ToneCurve::Reinhard, 1.0), 0.5);
    assert_eq!(tone_curve(ToneCurve::Reinhard, 3.0), 0.75);
    assert_eq!(tone_curve(ToneCurve::Linear, -2.5), -2.5);
}

#[test]
fn exposure_is_two_to_the_stops() {
    for (stops, want) in [(-3.0, 0.125), (-1.0, 0.5), (0.0, 1.0), (1.0, 2.0), (2.0, 4.0), (5.0, 32.0)] {
        assert_eq!(exposure_scale(stops), want);
    }
    assert_rel(exposure_scale(0.5), std::f64::consts::SQRT_2, 1.2e-7, "2^0.5");
    assert_rel(exposure_scale(-1.5), 0.5 / std::f64::consts::SQRT_2, 1.2e-7, "2^-1.5");
}

/// The Khronos PBR Neutral specification's equations (KhronosGroup/ToneMapping,
/// PBR_Neutral/README.md), in f64 and as the specification writes them.
fn pbr_neutral_spec(c: [f64; 3]) -> [f64; 3] {
    let (f90, ks, kd) = (0.04, 0.8 - 0.04, 0.15);
    let x = c[0].min(c[1]).min(c[2]);
    let f = if x <= 2.0 * f90 { x - x * x / (4.0 * f90) } else { f90 };
    let p = (c[0] - f).max(c[1] - f).max(c[2] - f);
    if p <= ks {
        return c.map(|v| v - f);
    }
    let pn = 1.0 - (1.0 - ks) * (1.0 - ks) / (p + 1.0 - 2.0 * ks);
    let g = 1.0 / (kd * (p - pn) + 1.0);
    c.map(|v| (v - f) * (pn / p) * g + pn * (1.0 - g))
}

#[test]
fn pbr_neutral_follows_the_khronos_specification() {
    // Over a grid of colours from black to 64, below and above the compression start.
    let levels = [0.0, 0.01, 0.05, 0.079, 0.08, 0.2, 0.5, 0.76, 0.8, 0.9, 1.0, 1.5, 3.0, 10.0, 64.0];
    let mut worst = 0.0f64;
    for &r in &levels {
        for &g in &levels {
            for &b in &levels {
                let got = pbr_neutral([r as f32, g as f32, b as f32]);
                let want = pbr_neutral_spec([r, g, b]);
                for i in 0..3 {
                    worst = worst.max((f64::from(got[i]) - want[i]).abs());
                    assert!((0.0..=1.0).contains(&got[i]), "PbrNeutral({r}, {g}, {b}) = {got:?} leaves [0, 1]");
                }
            }
        }
    }
    assert!(worst <= 1e-6, "f32 against the specification's f64: {worst:e}");
    // The specification's guarantee: base colours in [0.08, 0.8]³ come out less F90 = 0.04.
    for c in [[0.08, 0.5, 0.8], [0.3, 0.3, 0.3], [0.8, 0.8, 0.8], [0.1, 0.7, 0.25]] {
        let got = pbr_neutral(c);
        for i in 0..3 {
            assert!((got[i] - (c[i] - 0.04)).abs() <= 1e-7, "{c:?} → {got:?}");
        }
    }
    // No hue shift: only the plane of the colour and the white axis, so the ratio of channel
    // differences stays.
    for c in [[2.0f32, 1.0, 0.5], [0.9, 0.3, 0.1], [20.0, 5.0, 1.0]] {
        let o = pbr_neutral(c);
        let (a, b) = ((c[0] - c[1]) / (c[1] - c[2]), (o[0] - o[1]) / (o[1] - o[2]));
        assert!((a - b).abs() <= 1e-4 * a.abs(), "{c:?} → {o:?}: {a} against {b}");
    }
    // Brighter grey is brighter, up to white; +∞ is white, NaN and negatives black.
    let greys: Vec<f32> = [0.5f32, 1.0, 2.0, 4.0, 16.0, 1e3].iter().map(|&v| pbr_neutral([v; 3])[0]).collect();
    assert!(greys.windows(2).all(|w| w[0] < w[1]) && greys[5] > 0.999, "{greys:?}");
    assert_eq!(pbr_neutral([f32::NAN, -1.0, 0.0]), [0.0; 3]);
    assert!(pbr_neutral([f32::INFINITY; 3]).iter().all(|&v| v > 0.9999 && v <= 1.0));
}

/// three.js's `AgXToneMapping` (src/renderers/shaders/ShaderChunk/tonemapping_pars_fragment),
/// in f64, its matrices as it writes them: GLSL's `mat3(a, b, c)` has columns a, b, c.
fn agx_three_js(c: [f64; 3]) -> [f64; 3] {
    type Columns = [[f64; 3]; 3];
    let times = |m: Columns, v: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2]) };
    let srgb_to_2020: Columns = [[0.6274, 0.0691, 0.0164], [0.3293, 0.9195, 0.0880], [0.0433, 0.0113, 0.8956]];
    let rec2020_to_srgb: Columns = [[1.6605, -0.1246, -0.0182], [-0.5876, 1.1329, -0.1006], [-0.0728, -0.0083, 1.1187]];
    let inset: Columns = [
        [0.856627153315983, 0.137318972929847, 0.11189821299995],
        [0.0951212405381588, 0.761241990602591, 0.0767994186031903],
        [0.0482516061458583, 0.101439036467562, 0.811302368396859],
    ];
    let outset: Columns = [
        [1.1271005818144368, -0.1413297634984383, -0.14132976349843826],
        [-0.11060664309660323, 1.157823702216272, -0.11060664309660294],
        [-0.016493938717834573, -0.016493938717834257, 1.2519364065950405],
    ];
    let (min_ev, max_ev) = (-12.47393, 4.026069);
    let contrast = |x: f64| {
        let (x2, x4) = (x * x, x * x * x * x);
        15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
    };
    let c = times(inset, times(srgb_to_2020, c));
    let c = c.map(|v| ((v.max(1e-10).log2() - min_ev) / (max_ev - min_ev)).clamp(0.0, 1.0)).map(contrast);
    let c = times(outset, c).map(|v| v.max(0.0).powf(2.2));
    times(rec2020_to_srgb, c).map(|v| v.clamp(0.0, 1.0))
}

#[test]
fn agx_is_three_js_agx() {
    let levels = [0.0, 1e-4, 0.01, 0.05, 0.18, 0.5, 1.0, 2.0, 4.0, 16.0, 100.0];
    let mut worst = 0.0f64;
    for &r in &levels {
        for &g in &levels {
            for &b in &levels {
                let got = agx([r as f32, g as f32, b as f32]);
                let want = agx_three_js([r, g, b]);
                for i in 0..3 {
                    worst = worst.max((f64::from(got[i]) - want[i]).abs());
                    assert!((0.0..=1.0).contains(&got[i]), "AgX({r}, {g}, {b}) = {got:?} leaves [0, 1]");
                }
            }
        }
    }
    // The bound, derived: the contrast polynomial's terms reach 40 and cancel to about 1, so f32
    // loses about 3 · 40 · 2^-24 ≈ 7e-6 there; the 2.2 power multiplies that by up to 2.2 and
    // the Rec. 2020 → 709 matrix (rows of |m| summing to at most 2.3) by 2.3: 3.6e-5. Measured
    // 2.4e-5 (over this grid).
    assert!(worst <= 3.6e-5, "f32 against three.js's formula in f64: {worst:e}");
    // Grey stays grey (each matrix's rows sum to 1) and brightens monotonically toward white;
    // middle grey lands mid-range, as AgX's log encoding centres it.
    let greys: Vec<f32> = [0.0f32, 0.01, 0.05, 0.18, 0.5, 1.0, 4.0, 16.0, 1e3].iter().map(|&v| agx([v; 3])[0]).collect();
    assert!(greys.windows(2).all(|w| w[0] < w[1]), "{greys:?}");
    let mid = agx([0.18; 3]);
    assert!((mid[0] - mid[1]).abs() < 1e-4 && (mid[1] - mid[2]).abs() < 1e-4 && (0.1..0.3).contains(&mid[0]), "{mid:?}");
    // A bright saturated red desaturates toward white rather than clipping to pure red.
    let red = agx([50.0, 0.0, 0.0]);
    assert!(red[0] > 0.9 && red[1] > 0.2 && red[2] > 0.1, "{red:?}");
    // Edges: NaN black, +∞ white, −∞ black.
    assert!(agx([f32::NAN; 3]).iter().all(|&v| v < 1e-3), "{:?}", agx([f32::NAN; 3]));
    assert!(agx([f32::INFINITY; 3]).iter().all(|&v| v > 0.99), "{:?}", agx([f32::INFINITY; 3]));
    assert!(agx([f32::NEG_INFINITY; 3]).iter().all(|&v| v < 1e-3));
}

#[test]
fn tonemap_applies_scale_then_curve_then_srgb_and_keeps_alpha() {
    let p = [0.3, 0.05, 1.5, 0.625];
    let scale = 1.5f32;
    for curve in [ToneCurve::Linear, ToneCurve::Reinhard, ToneCurve::Aces] {
        let curve64 = |x: f64| match curve {
            ToneCurve::Linear => x,
            ToneCurve::Reinhard => x / (1.0 + x),
            ToneCurve::Aces => aces_f64(x),
            ToneCurve::PbrNeutral | ToneCurve::Agx => unreachable!("not a per-channel curve: checked below"),
        };
        let plain = tonemap(p, scale, curve, false);
        let encoded = tonemap(p, scale, curve, true);
        for i in 0..3 {
            let t = curve64(p[i] as f64 * scale as f64);
            assert_rel(plain[i], t, F32_FORMULA, &format!("{curve:?} channel {i}"));
            assert_rel(encoded[i], srgb_encode_f64(t.max(0.0)), F32_FORMULA, &format!("{curve:?} encoded channel {i}"));
        }
        assert_eq!(plain[3], 0.625);
        assert_eq!(encoded[3], 0.625);
    }
    // PbrNeutral maps the exposed colour as a whole, then encodes.
    let want = pbr_neutral_spec([0.3 * 1.5, 0.05 * 1.5, 1.5 * 1.5]);
    let got = tonemap(p, scale, ToneCurve::PbrNeutral, true);
    for i in 0..3 {
        assert_rel(got[i], srgb_encode_f64(want[i]), 2e-6, &format!("PbrNeutral encoded channel {i}"));
    }
    assert_eq!(got[3], 0.625);
    let want = agx_three_js([0.3 * 1.5, 0.05 * 1.5, 1.5 * 1.5]);
    let got = tonemap(p, scale, ToneCurve::Agx, true);
    for i in 0..3 {
        assert_rel(got[i], srgb_encode_f64(want[i]), 1e-5, &format!("Agx encoded channel {i}"));
    }
    // Negative light encodes as 0 (the encode takes max(0, t)); unencoded it passes through.
    assert_eq!(tonemap([-0.5, 0.0, 0.0, 1.0], 1.0, ToneCurve::Linear, true)[0], 0.0);
    assert_eq!(tonemap([-0.5, 0.0, 0.0, 1.0], 1.0, ToneCurve::Linear, false)[0], -0.5);
}

/// The case label of the `switch curve` arm in tonemap.wgsl whose body contains `needle`.
fn wgsl_case_containing(src: &str, needle: &str) -> Option<u32> {
    let at = src.find(needle)?;
    let case = src[..at].rfind("case ")?;
    let label = &src[case + 5..];
    label[..label.find('u')?].trim().parse().ok()
}

#[test]
fn curve_and_fog_indices_are_the_shaders_labels() {
    let tonemap_wgsl = include_str!("../../../shaders/tonemap.wgsl");
    assert_eq!(wgsl_case_containing(tonemap_wgsl, "c / (1.0 + c)"), Some(ToneCurve::Reinhard.index()));
    assert_eq!(wgsl_case_containing(tonemap_wgsl, "2.51 * c"), Some(ToneCurve::Aces.index()));
    // PbrNeutral is the branch on the colour as a whole.
    assert!(tonemap_wgsl.contains(&format!("if tonemap_curve == {}u {{\n        t = pbr_neutral(exposed);", ToneCurve::PbrNeutral.index())));
    assert!(tonemap_wgsl.contains(&format!("}} else if tonemap_curve == {}u {{\n        t = agx(exposed);", ToneCurve::Agx.index())));
    // Linear is the shader's `default`: no case label may claim its index.
    assert!(!tonemap_wgsl.contains(&format!("case {}u", ToneCurve::Linear.index())));
    // fog.wgsl: `if fog_mode == 0u { linear } else if fog_mode == 1u { exp } else { exp2 }`.
    let fog_wgsl = include_str!("../../../shaders/fog.wgsl");
    let branch = |n: u32| {
        let at = fog_wgsl.find(&format!("fog_mode == {n}u")).unwrap();
        fog_wgsl[at..].split('}').next().unwrap().to_string()
    };
    assert!(branch(FogMode::Linear { start: 0.0, end: 1.0 }.index()).contains("(fog.p1 - d) / (fog.p1 - fog.p0)"));
    assert!(branch(FogMode::Exp { density: 1.0 }.index()).contains("exp(-fog.p0 * d)"));
    let exp2 = FogMode::Exp2 { density: 1.0 }.index();
    assert!(exp2 != 0 && exp2 != 1, "Exp2 is the shader's final else");
}

// ---------------------------------------------------------------------------------------------
// sRGB, IEC 61966-2-1: encode 12.92·c for c ≤ 0.0031308, else 1.055·c^(1/2.4) − 0.055;
// decode c/12.92 for c ≤ 0.04045, else ((c + 0.055)/1.055)^2.4.

fn srgb_encode_f64(c: f64) -> f64 {
    if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

fn srgb_decode_f64(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Away from the thresholds (at them the f32 constant and the f64 one fall on different sides).
/// 0.003135 and 0.04052 lie just above the thresholds, where the two segments differ by 2.4e-5
/// and 3.1e-5 relative: a threshold 0.2 % too high would take the wrong one.
const SRGB_INPUTS: [f32; 15] = [0.0, 1e-4, 0.001, 0.003, 0.003135, 0.0033, 0.004, 0.01, 0.038, 0.04052, 0.05, 0.18, 0.214, 0.5, 0.8];

#[test]
fn srgb_matches_the_standard() {
    for c in SRGB_INPUTS {
        assert_rel(srgb_encode(c), srgb_encode_f64(c as f64), F32_FORMULA, &format!("encode({c})"));
        assert_rel(srgb_decode(c), srgb_decode_f64(c as f64), F32_FORMULA, &format!("decode({c})"));
    }
    // Published values: 18 % grey encodes to 0.46136 (118/255); linear 0.5 to 0.73536 (188/255).
    assert!((srgb_encode(0.18) - 0.461_356).abs() < 1e-6);
    assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-6);
    assert_eq!((srgb_encode(0.18) * 255.0).round(), 118.0);
    assert_eq!((srgb_encode(0.5) * 255.0).round(), 188.0);
    // Both ends of the curve are fixed points.
    assert_eq!(srgb_encode(0.0), 0.0);
    assert!((srgb_encode(1.0) - 1.0).abs() < 2e-7 && (srgb_decode(1.0) - 1.0).abs() < 2e-7);
    // The thresholds belong to the linear segments (≤), at their f32 values.
    assert_eq!(srgb_encode(0.003_130_8), 12.92 * 0.003_130_8);
    assert_eq!(srgb_decode(0.040_45), 0.040_45 / 12.92);
    // The linear segment's slope: exact for small values.
    assert_eq!(srgb_encode(0.001), 12.92 * 0.001);
    assert_eq!(srgb_decode(0.02), 0.02 / 12.92);
}

// ---------------------------------------------------------------------------------------------
// Premultiplied alpha.

#[test]
fn premultiply_and_back() {
    assert_eq!(premultiply([0.5, 0.25, 1.0, 0.5]), [0.25, 0.125, 0.5, 0.5]);
    assert_eq!(premultiply([0.75, 0.5, 0.25, 0.25]), [0.1875, 0.125, 0.0625, 0.25]);
    assert_eq!(unpremultiply([0.25, 0.125, 0.5, 0.5]), [0.5, 0.25, 1.0, 0.5]);
    assert_eq!(unpremultiply([0.1875, 0.125, 0.0625, 0.25]), [0.75, 0.5, 0.25, 0.25]);
    assert_eq!(unpremultiply([0.3, 0.2, 0.1, 1.0]), [0.3, 0.2, 0.1, 1.0]);
    // Any alpha above 0 divides, however small.
    let tiny = unpremultiply([1e-4, 2e-4, 0.0, 5e-4]);
    assert!((tiny[0] - 0.2).abs() < 1e-6 && (tiny[1] - 0.4).abs() < 1e-6 && tiny[3] == 5e-4, "{tiny:?}");
    // No alpha: transparent black, not a division by zero.
    assert_eq!(unpremultiply([0.5, 0.5, 0.5, 0.0]), [0.0; 4]);
    assert_eq!(unpremultiply([0.5, 0.5, 0.5, -0.25]), [0.0; 4]);
}

// ---------------------------------------------------------------------------------------------
// Compositing (Porter & Duff 1984, premultiplied).

#[test]
fn mix_and_over_by_hand() {
    let (a, b) = ([1.0, 0.5, 0.0, 1.0], [0.0, 0.25, 1.0, 0.5]);
    // a·(1 − t) + b·t at t = 0.25.
    assert_eq!(mix(a, b, 0.25), [0.75, 0.4375, 0.25, 0.875]);
    assert_eq!(mix(a, b, 0.0), a);
    assert_eq!(mix(a, b, 1.0), b);
    // src + dst·(1 − αs): src 25 % covering, dst opaque.
    let (src, dst) = ([0.125, 0.25, 0.0, 0.25], [1.0, 0.5, 0.5, 1.0]);
    assert_eq!(over(src, dst), [0.875, 0.625, 0.375, 1.0]);
    assert_eq!(over([0.0; 4], dst), dst);
    assert_eq!(over([0.5, 0.5, 0.5, 1.0], dst), [0.5, 0.5, 0.5, 1.0]);
}

// ---------------------------------------------------------------------------------------------
// Fog (OpenGL 1.x, glFog): f = (end − d)/(end − start), exp(−density·d), exp(−(density·d)²).

#[test]
fn fog_factors_match_the_opengl_formulas() {
    let lin = FogMode::Linear { start: 2.0, end: 10.0 };
    for (d, want) in [(3.0, 0.875), (4.0, 0.75), (9.0, 0.125), (2.0, 1.0), (10.0, 0.0), (0.0, 1.0), (1.0, 1.0), (12.0, 0.0)] {
        assert_eq!(fog_factor(lin, d), want, "linear at {d}");
    }
    // Reversed ends work the same way: f = (end − d)/(end − start) with end < start.
    assert_eq!(fog_factor(FogMode::Linear { start: 10.0, end: 2.0 }, 4.0), 0.25);
    for (density, d) in [(0.3f32, 2.5f32), (0.05, 7.0), (1.2, 0.4), (0.7, 3.0)] {
        let x = density as f64 * d as f64;
        // exp(−y) turns y's rounding (relative 2⁻²⁴ per operation) into a relative error of y
        // times that: the bound is 4 ulps of the argument's size plus the formula's own.
        let bound = |y: f64| F32_FORMULA + 4.0 * y * 6e-8;
        assert_rel(fog_factor(FogMode::Exp { density }, d), (-x).exp(), bound(x), &format!("exp {density} {d}"));
        assert_rel(fog_factor(FogMode::Exp2 { density }, d), (-x * x).exp(), bound(x * x), &format!("exp2 {density} {d}"));
    }
    // 0 · ∞ is NaN, which means no usable distance: no fog. So is 0/0 in the linear form.
    assert_eq!(fog_factor(FogMode::Exp { density: 0.0 }, f32::INFINITY), 1.0);
    assert_eq!(fog_factor(FogMode::Exp2 { density: 0.0 }, f32::INFINITY), 1.0);
    assert_eq!(fog_factor(FogMode::Linear { start: 5.0, end: 5.0 }, 5.0), 1.0);
    assert_eq!(fog_factor(FogMode::Exp { density: 2.0 }, 1e30), 0.0);
}

#[test]
fn fog_mode_parameters_as_the_shader_reads_them() {
    // fog.wgsl reads p0, p1: (start, end) for Linear, (density, 0) otherwise.
    assert_eq!(FogMode::Linear { start: 1.5, end: 7.0 }.params(), [1.5, 7.0]);
    assert_eq!(FogMode::Exp { density: 0.25 }.params(), [0.25, 0.0]);
    assert_eq!(FogMode::Exp2 { density: 0.75 }.params(), [0.75, 0.0]);
}

#[test]
fn fog_blend_by_hand() {
    // f·Cs + (1 − f)·α·Cf with f = 0.25, α = 0.5: k = 0.375.
    let c = [0.5, 0.25, 0.125, 0.5];
    let fog = [0.0, 1.0, 0.5];
    assert_eq!(apply_fog(c, fog, 0.25), [0.125, 0.0625 + 0.375, 0.03125 + 0.1875, 0.5]);
    assert_eq!(apply_fog(c, fog, 1.0), c);
    // Fully fogged, half covered: half the fog colour.
    assert_eq!(apply_fog(c, fog, 0.0), [0.0, 0.5, 0.25, 0.5]);
    assert_eq!(apply_fog([0.25, 0.5, 0.75, 1.0], [1.0, 0.0, 0.5], 0.5), [0.625, 0.25, 0.625, 1.0]);
}

// ---------------------------------------------------------------------------------------------
// The accumulation buffer (glAccum).

#[test]
fn accumulation_ops_by_hand() {
    let acc = [1.0, 2.0, 3.0, 4.0];
    let c = [0.5, 0.25, 2.0, 8.0];
    assert_eq!(apply(AccumOp::Accum(0.5), acc, c), [1.25, 2.125, 4.0, 8.0]);
    assert_eq!(apply(AccumOp::Load(0.25), acc, c), [0.125, 0.0625, 0.5, 2.0]);
    assert_eq!(apply(AccumOp::Mult(0.5), acc, c), [0.5, 1.0, 1.5, 2.0]);
    assert_eq!(apply(AccumOp::Add(0.5), acc, c), [1.5, 2.5, 3.5, 4.5]);
    assert_eq!(apply(AccumOp::Return(3.0), acc, c), acc);
    assert_eq!(read(acc, 0.25), [0.25, 0.5, 0.75, 1.0]);
    assert_eq!(read(acc, 3.0), [3.0, 6.0, 9.0, 12.0]);
}

#[test]
fn kahan_sum_is_exact_to_an_ulp() {
    // 200,000 terms 0.5·c (exact products) per channel; the true sum in f64.
    let c = [0.1f32, 0.3, 0.7, 1.3];
    let n = 200_000;
    let (mut acc, mut comp, mut plain) = ([0.0f32; 4], [0.0f32; 4], [0.0f32; 4]);
    for _ in 0..n {
        accum_kahan(&mut acc, &mut comp, 0.5, c);
        for i in 0..4 {
            plain[i] += 0.5 * c[i];
        }
    }
    for i in 0..4 {
        let exact = n as f64 * 0.5 * c[i] as f64;
        let ulp = (exact as f32).abs() * f32::EPSILON;
        // Measured: 0.13 to 0.21 ulp; the bound, 1 ulp, is within Kahan's 2.
        assert!((acc[i] as f64 - exact).abs() <= ulp as f64, "channel {i}: {} vs {exact}", acc[i]);
        // The test can see a broken compensation: plain f32 is off by thousands of ulps.
        assert!((plain[i] as f64 - exact).abs() > 100.0 * ulp as f64, "channel {i}: plain {}", plain[i]);
    }
    // One step from zero is the product itself, with nothing left over.
    let (mut a, mut k) = ([0.0f32; 4], [0.0f32; 4]);
    accum_kahan(&mut a, &mut k, 0.25, [1.0, 2.0, 4.0, 8.0]);
    assert_eq!((a, k), ([0.25, 0.5, 1.0, 2.0], [0.0; 4]));
    // 1 + 2⁻²⁵ loses the small term in f32; the compensation holds it (−2⁻²⁵).
    let (mut a, mut k) = ([1.0f32; 4], [0.0f32; 4]);
    let tiny = 2f32.powi(-25);
    accum_kahan(&mut a, &mut k, 1.0, [tiny; 4]);
    assert_eq!((a, k), ([1.0; 4], [-tiny; 4]));
    // Four such terms make 2⁻²³, one ulp of 1: the compensated sum gets there.
    for _ in 0..3 {
        accum_kahan(&mut a, &mut k, 1.0, [tiny; 4]);
    }
    assert_eq!(a, [1.0 + f32::EPSILON; 4]);
}

// ---------------------------------------------------------------------------------------------
// Pixel formats.

#[test]
fn format_names_sizes_and_rounding() {
    for f in PixelFormat::ALL {
        assert_eq!(f.name(), format!("{f:?}"));
        assert_eq!(PixelFormat::from_name(&format!("{f:?}")), Some(f));
        // channels × bytes per channel.
        let want = match f {
            PixelFormat::Rgba32Float => 4 * 4,
            PixelFormat::Rgba16Float => 4 * 2,
            PixelFormat::Rgba8Unorm => 4,
            PixelFormat::R32Float => 4,
            PixelFormat::Rg32Float => 2 * 4,
            PixelFormat::Rg16Float => 2 * 2,
            PixelFormat::R16Float => 2,
            PixelFormat::R8Unorm => 1,
        };
        assert_eq!(f.bytes_per_pixel(), want);
    }
    assert_eq!(PixelFormat::from_name("Rgba32float"), None);
    assert_eq!(PixelFormat::from_name(""), None);

    // 8-bit UNORM: round(c·255)/255, ties to even, clamped, NaN → 0.
    assert_eq!(unorm8(0.2), 51.0 / 255.0);
    assert_eq!(unorm8(0.25), 64.0 / 255.0, "63.75 rounds up");
    assert_eq!(unorm8(0.5), 128.0 / 255.0, "127.5 is a tie: to even");
    assert_eq!(unorm8(0.9), 230.0 / 255.0, "229.5 is a tie: to even");
    assert_eq!(unorm8(1.0), 1.0);
    assert_eq!(unorm8(3.0), 1.0);
    assert_eq!(unorm8(-0.25), 0.0);
    assert_eq!(unorm8(f32::NAN), 0.0);

    // f16 (binary16: 10 mantissa bits): values worked out by hand.
    let q = PixelFormat::Rgba16Float.quantize_pixel([1.0 + 1.0 / 4096.0, 0.1, 1.0 + 3.0 / 2048.0, 65504.0]);
    assert_eq!(q, [1.0, 0.0999755859375, 1.0 + 2.0 / 1024.0, 65504.0]);
    let q8 = PixelFormat::Rgba8Unorm.quantize_pixel([0.2, 0.25, 0.5, 2.0]);
    assert_eq!(q8, [51.0 / 255.0, 64.0 / 255.0, 128.0 / 255.0, 1.0]);
    assert_eq!(PixelFormat::Rgba32Float.quantize_pixel([0.1, 0.2, 0.3, 0.4]), [0.1, 0.2, 0.3, 0.4]);
    assert_eq!(PixelFormat::R32Float.quantize_pixel([0.1, 0.2, 0.3, 0.4]), [0.1, 0.0, 0.0, 1.0]);

    let mut row = [[0.2, 0.25, 0.5, 2.0], [0.1, 0.1, 0.1, 0.1]];
    PixelFormat::Rgba8Unorm.quantize(&mut row);
    assert_eq!(row, [q8, [26.0 / 255.0; 4]]);
    let mut row = [[0.1, 0.2, 0.3, 0.4]];
    PixelFormat::Rgba32Float.quantize(&mut row);
    assert_eq!(row, [[0.1, 0.2, 0.3, 0.4]]);
}

// ---------------------------------------------------------------------------------------------
// Sample patterns.

/// SplitMix64 (Steele, Lea & Flood 2014; Vigna's splitmix64.c): the published outputs for
/// seeds 0 and 1234567.
#[test]
fn splitmix64_reproduces_the_reference_outputs() {
    let mut g = SplitMix64(0);
    assert_eq!([g.next_u64(), g.next_u64(), g.next_u64()], [0xe220_a839_7b1d_cdaf, 0x6e78_9e6a_a1b9_65f4, 0x06c4_5d18_8009_454f]);
    let mut g = SplitMix64(1234567);
    assert_eq!(
        [g.next_u64(), g.next_u64(), g.next_u64(), g.next_u64(), g.next_u64()],
        [6457827717110365317, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821]
    );
    // next_f32: the top 24 bits of the next output over 2^24.
    let mut g = SplitMix64(0);
    assert_eq!(g.next_f32() as f64, (0xe220_a839_7b1d_cdafu64 >> 40) as f64 / 16_777_216.0);
    assert_eq!(g.next_f32() as f64, (0x6e78_9e6a_a1b9_65f4u64 >> 40) as f64 / 16_777_216.0);
}

#[test]
fn radical_inverse_by_hand() {
    // Base 2: 1 → .1, 2 → .01, 3 → .11, 4 → .001, 5 → .101, 6 → .011, 7 → .111 (binary).
    let b2 = [0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875];
    for (i, want) in b2.iter().enumerate() {
        assert_eq!(radical_inverse(i as u64 + 1, 2), *want as f32, "base 2, {}", i + 1);
    }
    // Base 3: 1/3, 2/3, 1/9, 4/9, 7/9, 2/9, 5/9, 8/9, 1/27.
    let b3 = [1.0 / 3.0, 2.0 / 3.0, 1.0 / 9.0, 4.0 / 9.0, 7.0 / 9.0, 2.0 / 9.0, 5.0 / 9.0, 8.0 / 9.0, 1.0 / 27.0];
    for (i, want) in b3.iter().enumerate() {
        // f32 rounding (half an ulp is 3e-8 at most below 1): measured 2.6e-8.
        assert!((radical_inverse(i as u64 + 1, 3) as f64 - want).abs() < 6e-8, "base 3, {}", i + 1);
    }
    assert_eq!(radical_inverse(0, 2), 0.0);
    // Base 5 at 7 = "12": 2/5 + 1/25 = 0.44.
    assert!((radical_inverse(7, 5) as f64 - 0.44).abs() < 1e-8, "measured 2.4e-9");
}

#[test]
fn halton_r2_random_points() {
    let h = Pattern::Halton.points(9);
    assert_eq!(h.len(), 9);
    for (i, p) in h.iter().enumerate() {
        assert_eq!(*p, [radical_inverse(i as u64 + 1, 2), radical_inverse(i as u64 + 1, 3)]);
    }
    // Roberts' R2: the plastic number g (x³ = x + 1) by Newton's method, then
    // ((0.5 + i/g) mod 1, (0.5 + i/g²) mod 1) for i = 1, 2, ...
    let mut g = 1.5f64;
    for _ in 0..60 {
        g -= (g * g * g - g - 1.0) / (3.0 * g * g - 1.0);
    }
    let r2 = Pattern::R2.points(300);
    assert_eq!(r2.len(), 300);
    for (k, p) in r2.iter().enumerate() {
        let i = (k + 1) as f64;
        let want = [(0.5 + i / g).fract(), (0.5 + i / (g * g)).fract()];
        assert!((p[0] as f64 - want[0]).abs() < 6e-8 && (p[1] as f64 - want[1]).abs() < 6e-8, "R2 {k}: {p:?} vs {want:?}");
    }
    // Random: consecutive pairs from the seeded generator.
    let mut rng = SplitMix64(42);
    for p in (Pattern::Random { seed: 42 }).points(50) {
        assert_eq!(p, [rng.next_f32(), rng.next_f32()]);
    }
}

#[test]
fn grid_and_stratified_points() {
    // 3 × 3 cell centres, row by row.
    let want: Vec<[f32; 2]> = (0..9).map(|i| [((i % 3) as f32 + 0.5) / 3.0, ((i / 3) as f32 + 0.5) / 3.0]).collect();
    assert_eq!(Pattern::Grid.points(9), want);
    assert_eq!(Pattern::Grid.points(1), vec![[0.5, 0.5]]);
    // Not a square: the next square's grid, its first n cells.
    assert_eq!(Pattern::Grid.points(5), want[..5].to_vec());
    assert!(Pattern::Grid.points(0).is_empty());
    // Stratified: one uniform point in each cell, in the same order, from the seeded generator.
    let mut rng = SplitMix64(7);
    let s = Pattern::Stratified { seed: 7 }.points(16);
    assert_eq!(s.len(), 16);
    for (i, p) in s.iter().enumerate() {
        let (u, v) = (rng.next_f32(), rng.next_f32());
        assert_eq!(*p, [((i % 4) as f32 + u) / 4.0, ((i / 4) as f32 + v) / 4.0]);
    }
    assert!(Pattern::Grid.needs_square() && Pattern::Stratified { seed: 1 }.needs_square());
    assert!(!Pattern::Halton.needs_square() && !Pattern::R2.needs_square() && !Pattern::Random { seed: 1 }.needs_square());
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

#[test]
fn coprime_stride_is_the_largest_coprime_not_above_n_over_phi() {
    let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
    for n in 1..=2000u64 {
        let s = coprime_stride(n);
        let top = ((n as f64) * inv_phi).round().max(1.0) as u64;
        assert!(s >= 1 && s <= top, "n = {n}: stride {s}, n/φ rounds to {top}");
        assert_eq!(gcd(s, n), 1, "n = {n}: stride {s}");
        // Nothing coprime with n between it and n/φ.
        assert!((s + 1..=top).all(|t| gcd(t, n) != 1), "n = {n}: stride {s} is not the largest coprime ≤ {top}");
    }
    // By hand: 3 → 2 (1.85 rounds to 2); 4 → 1 (2 shares 2); 10 → 3 (6, 5, 4 share a factor);
    // 12 → 7; 16 → 9 (10 shares 2).
    assert_eq!([1, 2, 3, 4, 10, 12, 16].map(coprime_stride), [1, 1, 2, 1, 3, 7, 9]);
}

#[test]
fn permuted_is_i_times_stride_to_the_k_mod_n_without_overflow() {
    for n in [1u64, 2, 7, 16, 1000] {
        let s = coprime_stride(n);
        for i in 0..n.min(50) {
            for k in 0..4u32 {
                let want = (i as u128 * (s as u128).pow(k)) % n as u128;
                assert_eq!(permuted(i, s, k, n) as u128, want, "i {i} s {s} k {k} n {n}");
            }
        }
    }
    // Past 2^32 the product i·s² needs 96 bits: against the unreduced u128 product.
    let (i, n) = (u32::MAX as u64 - 1, u32::MAX as u64);
    let s = coprime_stride(n);
    assert_eq!(permuted(i, s, 2, n) as u128, (i as u128 * s as u128 * s as u128) % n as u128);
    assert_eq!(permuted(i, s, 1, n) as u128, (i as u128 * s as u128) % n as u128);
    assert_eq!(permuted(i + n, s, 0, n), i, "i is reduced mod n too");
    assert_eq!(permuted(3, s + n, 1, n) as u128, (3 * s as u128) % n as u128, "and the stride");
    // The largest n: products of two reduced factors just fit 128 bits (a factor left
    // unreduced, n + s, would not).
    let n = u64::MAX;
    let s = coprime_stride(n);
    let i = n - 2;
    let step = |a: u128| a * s as u128 % n as u128;
    assert_eq!(permuted(i, s, 2, n) as u128, step(step(i as u128)));
}

/// Shirley & Chiu 1997's concentric map, in f64: (a, b) = 2p − 1; r = a, φ = (π/4)(b/a) when
/// |a| > |b|, else r = b, φ = π/2 − (π/4)(a/b).
fn disk_f64(p: [f32; 2]) -> [f64; 2] {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let (a, b) = (2.0 * p[0] as f64 - 1.0, 2.0 * p[1] as f64 - 1.0);
    if a == 0.0 && b == 0.0 {
        return [0.0, 0.0];
    }
    let (r, phi) = if a.abs() > b.abs() { (a, FRAC_PI_4 * (b / a)) } else { (b, FRAC_PI_2 - FRAC_PI_4 * (a / b)) };
    [r * phi.cos(), r * phi.sin()]
}

#[test]
fn concentric_disk_map() {
    // Measured against f64: 1.5e-7 (bound 5e-7); the radius 6e-8 (bound 2e-7).
    for i in 0..16 {
        for j in 0..16 {
            let p = [i as f32 / 16.0 + 0.01, j as f32 / 16.0 + 0.02];
            let (got, want) = (to_disk(p), disk_f64(p));
            assert!((got[0] as f64 - want[0]).abs() < 5e-7 && (got[1] as f64 - want[1]).abs() < 5e-7, "{p:?}: {got:?} vs {want:?}");
            // Concentric: the radius is the square's max-norm.
            let r = (2.0 * p[0] - 1.0).abs().max((2.0 * p[1] - 1.0).abs());
            assert!((got[0].hypot(got[1]) - r).abs() < 2e-7);
        }
    }
    assert_eq!(to_disk([0.5, 0.5]), [0.0, 0.0]);
    // On the axes: (a, 0) → (a, 0) and (0, b) → (0, b).
    assert_eq!(to_disk([0.75, 0.5]), [0.5, 0.0]);
    assert_eq!(to_disk([0.25, 0.5]), [-0.5, 0.0]);
    let up = to_disk([0.5, 0.875]);
    assert!(up[0].abs() < 1e-7 && up[1] == 0.75);
}

// ---------------------------------------------------------------------------------------------
// Procedural images, shading, the subframe context.

#[test]
fn image_patterns_by_hand() {
    let (from, to) = ([0.0, 1.0, 0.5, 1.0], [1.0, 0.0, 0.5, 0.0]);
    let g = ImagePattern::Gradient { from, to, vertical: false };
    // Five columns: pixel centres at t = 0, 1/4, 1/2, 3/4, 1.
    assert_eq!(g.eval(1, 2, 5, 3), [0.25, 0.75, 0.5, 0.75]);
    assert_eq!(g.eval(4, 0, 5, 3), to);
    assert_eq!(g.eval(0, 0, 5, 3), from);
    let v = ImagePattern::Gradient { from, to, vertical: true };
    assert_eq!(v.eval(4, 1, 5, 3), [0.5, 0.5, 0.5, 0.5]);
    // One pixel wide: the `from` colour.
    assert_eq!(g.eval(0, 0, 1, 1), from);
    let c = ImagePattern::Checker { a: [1.0; 4], b: [0.0; 4], cell: 3 };
    for (x, y, a) in [(0, 0, true), (1, 0, true), (2, 2, true), (3, 0, false), (0, 3, false), (0, 1, true), (3, 3, true), (5, 4, true), (6, 1, true), (6, 3, false), (4, 2, false)] {
        assert_eq!(c.eval(x, y, 9, 9), if a { [1.0; 4] } else { [0.0; 4] }, "({x}, {y})");
    }
    // A zero cell counts as one pixel.
    let c0 = ImagePattern::Checker { a: [1.0; 4], b: [0.0; 4], cell: 0 };
    assert_eq!([c0.eval(0, 0, 4, 4), c0.eval(1, 0, 4, 4), c0.eval(1, 1, 4, 4)], [[1.0; 4], [0.0; 4], [1.0; 4]]);
    let k = ImagePattern::Constant { color: [0.1, 0.2, 0.3, 0.4] };
    assert_eq!(k.eval(3, 2, 4, 4), [0.1, 0.2, 0.3, 0.4]);
}

#[test]
fn lambert_cosine_law() {
    use glam::Vec3;
    let n = Vec3::Z;
    for deg in [0.0f32, 30.0, 60.0, 89.0] {
        let l = Vec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
        // Measured 3e-8.
        assert!((lambert(n, l) as f64 - (deg as f64).to_radians().cos()).abs() < 1.2e-7, "{deg}°");
    }
    assert_eq!(lambert(n, -Vec3::Z), 0.0);
    assert_eq!(lambert(n, Vec3::new(0.6, 0.0, -0.8)), 0.0);
}

#[test]
fn context_dims_are_a_bit_set() {
    let dims = [ContextDims::JITTER, ContextDims::LENS, ContextDims::TIME, ContextDims::OFFSET];
    for (i, a) in dims.iter().enumerate() {
        assert!(!a.is_empty());
        for (j, b) in dims.iter().enumerate() {
            assert_eq!(a.intersects(*b), i == j);
        }
    }
    let all = dims.iter().fold(ContextDims::NONE, |s, d| s.union(*d));
    assert_eq!(all, ContextDims::ALL);
    assert_eq!(ContextDims::ALL.names(), ["jitter", "lens", "time", "offset"]);
    let lt = ContextDims::LENS.union(ContextDims::TIME);
    assert!(lt.intersects(ContextDims::TIME) && lt.intersects(ContextDims::LENS) && !lt.intersects(ContextDims::JITTER));
    assert_eq!(lt.names(), ["lens", "time"]);
    // A union with what is already there changes nothing.
    assert_eq!(lt.union(ContextDims::LENS), lt);
    assert_eq!(ContextDims::ALL.union(lt), ContextDims::ALL);
    assert_eq!(ContextDims::ALL.minus(lt), ContextDims::JITTER.union(ContextDims::OFFSET));
    assert_eq!(lt.minus(ContextDims::LENS), ContextDims::TIME);
    assert_eq!(lt.minus(ContextDims::JITTER), lt);
    assert!(ContextDims::NONE.is_empty() && ContextDims::NONE.names().is_empty());
    assert!(!ContextDims::NONE.intersects(ContextDims::ALL));
    assert!(lt.minus(lt).is_empty());
    let d = SubframeContext::default();
    assert_eq!((d.jitter, d.lens, d.time, d.offset, d.weight), (glam::Vec2::ZERO, glam::Vec2::ZERO, 0.0, glam::Vec2::ZERO, 1.0));
}

// ---------------------------------------------------------------------------------------------
// Images: bilinear filtering reproduces any bilinear function F(x, y) = a + bx + cy + dxy of
// the texel coordinates exactly, so samples are checked against F itself.

fn f_bilinear(x: f64, y: f64) -> [f64; 4] {
    [1.0 + 2.0 * x + 3.0 * y + 0.5 * x * y, -x + 0.25 * y, 4.0 - 0.5 * x * y, 0.125 * x]
}

fn image_of_f(w: u32, h: u32) -> RgbaImage {
    let px = (0..h).flat_map(|y| (0..w).map(move |x| f_bilinear(x as f64, y as f64).map(|c| c as f32))).collect();
    RgbaImage::from_pixels(w, h, px).unwrap()
}

#[test]
fn bilinear_is_exact_on_bilinear_functions_and_clamps_at_the_edges() {
    let (w, h) = (4u32, 3u32);
    let img = image_of_f(w, h);
    for (u, v) in [(0.3, 0.4), (0.5, 0.5), (0.125, 1.0 / 6.0), (0.8, 0.7), (0.61, 0.23), (0.0, 0.0), (1.0, 1.0), (0.05, 0.95), (0.99, 0.01)] {
        // Texel coordinate x = u·w − 0.5, clamped to the texel centres.
        let x = (u * w as f64 - 0.5).clamp(0.0, (w - 1) as f64);
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let got = img.bilinear(u as f32, v as f32);
        let want = f_bilinear(x, y);
        for i in 0..4 {
            // Measured 3.4e-7 (values up to 16, whose f32 ulp is 1.9e-6 at most).
            assert!((got[i] as f64 - want[i]).abs() < 1e-6, "({u}, {v}) channel {i}: {} vs {}", got[i], want[i]);
        }
    }
    // A texel centre gives the texel.
    assert_eq!(img.bilinear(2.5 / 4.0, 1.5 / 3.0), img.get(2, 1).unwrap());

    // Resizing samples at the new pixel centres.
    let big = img.resized(8, 5);
    assert_eq!(big.size(), (8, 5));
    for y in 0..5 {
        for x in 0..8 {
            let (u, v) = ((x as f32 + 0.5) / 8.0, (y as f32 + 0.5) / 5.0);
            assert_eq!(big.get(x, y).unwrap(), img.bilinear(u, v));
        }
    }
    assert_eq!(img.resized(4, 3), img);
}

#[test]
fn repeat_bilinear_wraps() {
    let (w, h) = (4u32, 3u32);
    let img = image_of_f(w, h);
    let texel = |x: i64, y: i64| img.get(x.rem_euclid(w as i64) as u32, y.rem_euclid(h as i64) as u32).unwrap().map(|c| c as f64);
    for (u, v) in [(0.3, 0.4), (0.05, 0.05), (0.97, 0.9), (1.3, -0.2), (-0.6, 2.45), (0.5, 0.5)] {
        let (x, y) = (u * w as f64 - 0.5, v * h as f64 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let got = img.bilinear_repeat(u as f32, v as f32);
        for i in 0..4 {
            let top = texel(x0, y0)[i] * (1.0 - fx) + texel(x0 + 1, y0)[i] * fx;
            let bottom = texel(x0, y0 + 1)[i] * (1.0 - fx) + texel(x0 + 1, y0 + 1)[i] * fx;
            let want = top * (1.0 - fy) + bottom * fy;
            // Measured 1.6e-6 (at u = −0.6: the f32 texel coordinate's rounding times the slope).
            assert!((got[i] as f64 - want).abs() < 4e-6, "({u}, {v}) channel {i}: {} vs {want}", got[i]);
        }
    }
    assert_eq!(img.bilinear_repeat(f32::NAN, 0.5), [0.0; 4]);
    assert_eq!(img.bilinear_repeat(0.5, f32::INFINITY), [0.0; 4]);
    let empty_w = RgbaImage::from_pixels(0, 3, vec![]).unwrap();
    assert_eq!(empty_w.bilinear_repeat(0.5, 0.5), [0.0; 4]);
    let empty_h = RgbaImage::from_pixels(3, 0, vec![]).unwrap();
    assert_eq!(empty_h.bilinear_repeat(0.5, 0.5), [0.0; 4]);
}

#[test]
fn image_accessors() {
    let img = image_of_f(4, 3);
    assert_eq!((img.width(), img.height(), img.size()), (4, 3, (4, 3)));
    assert_eq!(img.pixels().len(), 12);
    assert_eq!(img.get(3, 2).unwrap()[0], f_bilinear(3.0, 2.0)[0] as f32);
    assert_eq!(img.get(4, 0), None);
    assert_eq!(img.get(0, 3), None);
    assert_eq!(img.row(1), &img.pixels()[4..8]);
    assert_eq!(img.row(2)[3], img.get(3, 2).unwrap());
    assert!(RgbaImage::from_pixels(4, 3, vec![[0.0; 4]; 11]).is_none());
    assert!(RgbaImage::from_pixels(4, 3, vec![[0.0; 4]; 13]).is_none());
    let mut m = RgbaImage::filled(3, 2, [0.5; 4]);
    assert_eq!(m.rows_mut().count(), 2);
    for (y, row) in m.rows_mut().enumerate() {
        assert_eq!(row.len(), 3);
        row[1] = [y as f32; 4];
    }
    assert_eq!(m.get(1, 1), Some([1.0; 4]));
    m.pixels_mut()[0] = [2.0; 4];
    assert_eq!(m.clone().into_pixels()[0], [2.0; 4]);
}

// ---------------------------------------------------------------------------------------------
// Error metrics: RMSE over all channels, PSNR = 20·log10(1/RMSE).

#[test]
fn metrics_by_hand() {
    let a = RgbaImage::from_pixels(2, 1, vec![[0.0; 4], [1.0; 4]]).unwrap();
    let b = RgbaImage::from_pixels(2, 1, vec![[0.5, 0.0, 0.0, 0.0], [1.0, 0.75, 1.0, 1.0]]).unwrap();
    let m = compare(&a, &b).unwrap();
    // Squared differences 0.25 + 0.0625 over 8 channels.
    let rmse = (0.3125f64 / 8.0).sqrt();
    assert!((m.rmse - rmse).abs() < 1e-15);
    assert_eq!(m.max_abs, 0.5);
    assert!((m.psnr - 20.0 * (1.0 / rmse).log10()).abs() < 1e-12);
    assert_eq!(m.non_finite, 0);
    // A NaN pixel is counted and left out of the sums.
    let c = RgbaImage::from_pixels(2, 1, vec![[f32::NAN, 0.0, 0.0, 0.0], [1.0, 0.75, 1.0, 1.0]]).unwrap();
    let mc = compare(&a, &c).unwrap();
    assert_eq!(mc.non_finite, 1);
    assert!((mc.rmse - (0.0625f64 / 8.0).sqrt()).abs() < 1e-15);
    assert_eq!(mc.max_abs, 0.25);
    let same = compare(&a, &a).unwrap();
    assert_eq!((same.rmse, same.max_abs, same.psnr), (0.0, 0.0, f64::INFINITY));
    assert!(compare(&a, &RgbaImage::filled(1, 2, [0.0; 4])).is_none());

    // The difference image: per-pixel max |a − b| over the channels, scaled so the peak is 1;
    // non-finite pixels magenta.
    let d = difference_image(&a, &b).unwrap();
    assert_eq!(d.pixels(), &[[1.0, 1.0, 1.0, 1.0], [0.5, 0.5, 0.5, 1.0]]);
    // (An infinity: a NaN channel is dropped by the max over channels and shows black, see
    // the mutation-testing notes in the README.)
    let inf = RgbaImage::from_pixels(2, 1, vec![[f32::INFINITY, 0.0, 0.0, 0.0], [1.0, 0.75, 1.0, 1.0]]).unwrap();
    assert_eq!(compare(&a, &inf).unwrap().non_finite, 1);
    let dc = difference_image(&a, &inf).unwrap();
    assert_eq!(dc.pixels(), &[[1.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]]);
    assert_eq!(difference_image(&a, &a).unwrap().pixels(), &[[0.0, 0.0, 0.0, 1.0]; 2]);
    assert!(difference_image(&a, &RgbaImage::filled(1, 1, [0.0; 4])).is_none());
}

// ---------------------------------------------------------------------------------------------
// Files: the stored bytes against the sRGB encode computed here.

#[test]
fn png_bytes_are_the_encoded_values() {
    let dir = tempfile::tempdir().unwrap();
    // Straight linear colour; PNG stores round(255·encode(c)) and alpha as it is.
    let px = vec![[0.5, 0.18, 0.0, 1.0], [1.0, 0.002, 2.0, 0.4], [0.25, 0.75, -0.5, 0.0]];
    let img = RgbaImage::from_pixels(3, 1, px.clone()).unwrap();
    let path = dir.path().join("s.png");
    write_image(&path, &img, FileFormat::Png8, Transfer::Linear, Alpha::Straight).unwrap();
    let stored = image::open(&path).unwrap().into_rgba8();
    for (i, p) in px.iter().enumerate() {
        let want: Vec<u8> = (0..4).map(|c| {
            let v = if c == 3 { p[3] as f64 } else { srgb_encode_f64((p[c] as f64).max(0.0)) };
            (v.clamp(0.0, 1.0) * 255.0).round() as u8
        }).collect();
        assert_eq!(stored.get_pixel(i as u32, 0).0.to_vec(), want, "pixel {i}");
    }
    // 16-bit: round(65535·encode(c)).
    let path16 = dir.path().join("s16.png");
    write_image(&path16, &img, FileFormat::Png16, Transfer::Linear, Alpha::Straight).unwrap();
    let stored16 = image::open(&path16).unwrap().into_rgba16();
    let want16 = (srgb_encode_f64(0.5) * 65535.0).round() as u16;
    assert_eq!(stored16.get_pixel(0, 0).0, [want16, (srgb_encode_f64(0.18_f32 as f64) * 65535.0).round() as u16, 0, 65535]);
    // Premultiplied input is unpremultiplied before the encode; sRGB input is stored as it is.
    let pre = RgbaImage::from_pixels(1, 1, vec![[0.25, 0.09, 0.0, 0.5]]).unwrap();
    write_image(&path, &pre, FileFormat::Png8, Transfer::Linear, Alpha::Premultiplied).unwrap();
    let got = image::open(&path).unwrap().into_rgba8().get_pixel(0, 0).0;
    assert_eq!(got, [(srgb_encode_f64(0.5) * 255.0).round() as u8, (srgb_encode_f64(0.18) * 255.0).round() as u8, 0, 128]);
    let enc = RgbaImage::from_pixels(1, 1, vec![[0.5, 0.2, 1.0, 1.0]]).unwrap();
    write_image(&path, &enc, FileFormat::Png8, Transfer::Srgb, Alpha::Straight).unwrap();
    assert_eq!(image::open(&path).unwrap().into_rgba8().get_pixel(0, 0).0, [128, 51, 255, 255]);

    // Loading decodes sRGB to linear and premultiplies.
    let mut raw = image::RgbaImage::new(1, 1);
    raw.put_pixel(0, 0, image::Rgba([188, 51, 255, 102]));
    let path_in = dir.path().join("in.png");
    raw.save(&path_in).unwrap();
    let loaded = load_image(&path_in).unwrap().pixels()[0];
    let a = 102.0 / 255.0;
    for (c, byte) in [188.0, 51.0, 255.0].iter().enumerate() {
        assert!((loaded[c] as f64 - srgb_decode_f64(byte / 255.0) * a).abs() < 1e-6, "channel {c}");
    }
    assert!((loaded[3] as f64 - a).abs() < 1e-7);

    // EXR holds linear premultiplied f32: straight sRGB input is decoded and premultiplied.
    let path_exr = dir.path().join("s.exr");
    write_image(&path_exr, &enc, FileFormat::EXR, Transfer::Srgb, Alpha::Straight).unwrap();
    let back = load_image(&path_exr).unwrap().pixels()[0];
    for c in 0..3 {
        assert!((back[c] as f64 - srgb_decode_f64([0.5f32, 0.2, 1.0][c] as f64)).abs() < 2e-7, "exr channel {c}");
    }
    let half = RgbaImage::from_pixels(1, 1, vec![[0.5, 0.25, 1.0, 0.5]]).unwrap();
    write_image(&path_exr, &half, FileFormat::EXR, Transfer::Linear, Alpha::Straight).unwrap();
    assert_eq!(load_image(&path_exr).unwrap().pixels()[0], [0.25, 0.125, 0.5, 0.5]);
    // A 3 × 2 image of distinct pixels comes back in place (rows and columns not swapped).
    let px: Vec<[f32; 4]> = (0..6).map(|i| [i as f32 / 8.0, 1.0 - i as f32 / 8.0, 0.5, 1.0]).collect();
    let grid = RgbaImage::from_pixels(3, 2, px).unwrap();
    write_image(&path_exr, &grid, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
    assert_eq!(load_image(&path_exr).unwrap(), grid);
    assert_eq!(FileFormat::EXR.extension(), "exr");
    assert_eq!(FileFormat::Png8.extension(), "png");
    assert_eq!(FileFormat::Png16.extension(), "png");
}
