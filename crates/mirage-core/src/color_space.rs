//! What a file's RGB means, and its conversion to and from linear Rec. 709 light, the space
//! mirage computes in. The matrices come from each space's primaries and white point through
//! palette (RGB → XYZ from the primaries, Bradford adaptation between white points), once, in
//! f64; both backends convert on the host, as files are read and written.

use crate::Rgba;
use palette::chromatic_adaptation::adaptation_matrix;
use palette::convert::Convert;
use palette::encoding::{Linear, Srgb as SrgbSpace};
use palette::lms::matrix::Bradford;
use palette::rgb::{Primaries, Rgb};
use palette::white_point::{Any, D50, D65, WhitePoint};
use palette::xyz::meta::HasXyzMeta;
use palette::{Xyz, Yxy};
use std::sync::OnceLock;

/// The colour space of an image file's RGB.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB (IEC 61966-2-1): Rec. 709 primaries, D65, the sRGB transfer function.
    Srgb,
    /// Linear light with Rec. 709 primaries and D65: mirage's working space.
    LinearRec709,
    /// ACEScg (S-2014-004): linear, AP1 primaries, the ACES white point.
    AcesCg,
    /// ACES2065-1 (SMPTE ST 2065-1): linear, AP0 primaries, the ACES white point.
    Aces2065,
}

/// A 3 × 3 matrix, rows first, that takes linear RGB of one space to another.
pub type Mat3 = [[f64; 3]; 3];

/// Red, green, blue and white as CIE 1931 (x, y).
pub type Chromaticities = [[f32; 2]; 4];

const REC709: Chromaticities = [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06], [0.3127, 0.3290]];
const AP1: Chromaticities = [[0.713, 0.293], [0.165, 0.830], [0.128, 0.044], [0.32168, 0.33767]];
const AP0: Chromaticities = [[0.7347, 0.2653], [0.0, 1.0], [0.0001, -0.077], [0.32168, 0.33767]];

impl ColorSpace {
    pub const ALL: [ColorSpace; 4] = [ColorSpace::Srgb, ColorSpace::LinearRec709, ColorSpace::AcesCg, ColorSpace::Aces2065];

    /// As a graph file writes it.
    pub fn name(self) -> &'static str {
        match self {
            ColorSpace::Srgb => "Srgb",
            ColorSpace::LinearRec709 => "LinearRec709",
            ColorSpace::AcesCg => "AcesCg",
            ColorSpace::Aces2065 => "Aces2065",
        }
    }

    pub fn from_name(name: &str) -> Option<ColorSpace> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The primaries and white point, as an EXR `chromaticities` attribute holds them.
    pub fn chromaticities(self) -> Chromaticities {
        match self {
            ColorSpace::Srgb | ColorSpace::LinearRec709 => REC709,
            ColorSpace::AcesCg => AP1,
            ColorSpace::Aces2065 => AP0,
        }
    }

    /// The linear space whose chromaticities these are (to 1e-3, as files round them), if any.
    pub fn from_chromaticities(c: Chromaticities) -> Option<ColorSpace> {
        let near = |a: Chromaticities, b: Chromaticities| a.iter().flatten().zip(b.iter().flatten()).all(|(x, y)| (x - y).abs() < 1e-3);
        [ColorSpace::LinearRec709, ColorSpace::AcesCg, ColorSpace::Aces2065].into_iter().find(|s| near(s.chromaticities(), c))
    }

    /// Whether values are linear light (all but sRGB).
    pub fn is_linear(self) -> bool {
        self != ColorSpace::Srgb
    }

    /// This space's linear RGB to linear Rec. 709.
    pub fn to_rec709(self) -> &'static Mat3 {
        static MATRICES: OnceLock<[Mat3; 2]> = OnceLock::new();
        let [ap1, ap0] = MATRICES.get_or_init(|| [aces_to_rec709::<Ap1>(), aces_to_rec709::<Ap0>()]);
        match self {
            ColorSpace::Srgb | ColorSpace::LinearRec709 => &IDENTITY,
            ColorSpace::AcesCg => ap1,
            ColorSpace::Aces2065 => ap0,
        }
    }

    /// Linear Rec. 709 to this space's linear RGB.
    pub fn from_rec709(self) -> &'static Mat3 {
        static MATRICES: OnceLock<[Mat3; 2]> = OnceLock::new();
        let [ap1, ap0] = MATRICES.get_or_init(|| [inverse(ColorSpace::AcesCg.to_rec709()), inverse(ColorSpace::Aces2065.to_rec709())]);
        match self {
            ColorSpace::Srgb | ColorSpace::LinearRec709 => &IDENTITY,
            ColorSpace::AcesCg => ap1,
            ColorSpace::Aces2065 => ap0,
        }
    }

    /// XYZ of pure red, green and blue adapted to D50 (Bradford), as an ICC profile's `rXYZ`,
    /// `gXYZ` and `bXYZ` colorant tags hold them.
    pub fn d50_colorants(self) -> [[f64; 3]; 3] {
        match self {
            ColorSpace::Srgb | ColorSpace::LinearRec709 => colorants::<palette::encoding::srgb::Srgb, D65>(),
            ColorSpace::AcesCg => colorants::<Ap1, AcesWhite>(),
            ColorSpace::Aces2065 => colorants::<Ap0, AcesWhite>(),
        }
    }
}

/// Linear RGB with primaries `P` and white `W` → XYZ under `W` → Bradford to D50: the XYZ of
/// each primary.
fn colorants<P: Primaries<f64> + 'static, W: WhitePoint<f64> + HasXyzMeta<XyzMeta = W> + 'static>() -> [[f64; 3]; 3] {
    let to_xyz = Xyz::<W, f64>::matrix_from_rgb::<Linear<(P, W)>>();
    let adapt = adaptation_matrix::<f64, W, D50, Bradford>(None, None);
    let m = to_xyz.then(adapt);
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|[r, g, b]| {
        let c = m.convert(Rgb::<Linear<(P, W)>, f64>::new(r, g, b));
        [c.x, c.y, c.z]
    })
}

/// A `static`, not a `const`: `transform` knows it by its address, and every use of a `const`
/// is a value of its own, whose address may differ from use to use (it did in release builds,
/// where the identity was then applied: 0 · ∞ made NaN of every channel beside an infinity).
static IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `m` applied to a pixel's colour (alpha as it is), in f64 and rounded once to f32.
pub fn transform(m: &Mat3, p: Rgba) -> Rgba {
    if std::ptr::eq(m, &IDENTITY) {
        return p;
    }
    let c = [p[0] as f64, p[1] as f64, p[2] as f64];
    let row = |r: [f64; 3]| (r[0] * c[0] + r[1] * c[1] + r[2] * c[2]) as f32;
    [row(m[0]), row(m[1]), row(m[2]), p[3]]
}

fn inverse(m: &Mat3) -> Mat3 {
    let flat = [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]];
    let i = palette::matrix::matrix_inverse(flat);
    [[i[0], i[1], i[2]], [i[3], i[4], i[5]], [i[6], i[7], i[8]]]
}

/// ACES primaries, for palette.
struct Ap1;
struct Ap0;

fn yxy(c: [f32; 2]) -> Yxy<Any, f64> {
    Yxy::new(c[0] as f64, c[1] as f64, 1.0)
}

impl Primaries<f64> for Ap1 {
    fn red() -> Yxy<Any, f64> {
        yxy(AP1[0])
    }
    fn green() -> Yxy<Any, f64> {
        yxy(AP1[1])
    }
    fn blue() -> Yxy<Any, f64> {
        yxy(AP1[2])
    }
}

impl Primaries<f64> for Ap0 {
    fn red() -> Yxy<Any, f64> {
        yxy(AP0[0])
    }
    fn green() -> Yxy<Any, f64> {
        yxy(AP0[1])
    }
    fn blue() -> Yxy<Any, f64> {
        yxy(AP0[2])
    }
}

/// The ACES white point (x 0.32168, y 0.33767; near D60).
#[derive(Clone, Copy, Debug)]
struct AcesWhite;

impl WhitePoint<f64> for AcesWhite {
    /// XYZ of the chromaticity at luminance 1.
    fn get_xyz() -> Xyz<Any, f64> {
        let [x, y] = AP1[3].map(f64::from);
        Xyz::new(x / y, 1.0, (1.0 - x - y) / y)
    }
}

impl HasXyzMeta for AcesWhite {
    type XyzMeta = Self;
}

/// Linear RGB with ACES primaries `P` → XYZ under the ACES white → Bradford to D65 → linear
/// Rec. 709.
fn aces_to_rec709<P: Primaries<f64> + 'static>() -> Mat3 {
    let to_xyz = Xyz::<AcesWhite, f64>::matrix_from_rgb::<Linear<(P, AcesWhite)>>();
    let adapt = adaptation_matrix::<f64, AcesWhite, D65, Bradford>(None, None);
    let to_rec709 = Rgb::<Linear<SrgbSpace>, f64>::matrix_from_xyz();
    let m = to_xyz.then(adapt).then(to_rec709);
    // The matrix's columns are the images of the unit vectors.
    let column = |i: usize| {
        let mut e = [0.0; 3];
        e[i] = 1.0;
        let c = m.convert(Rgb::<Linear<(P, AcesWhite)>, f64>::new(e[0], e[1], e[2]));
        [c.red, c.green, c.blue]
    };
    let (r, g, b) = (column(0), column(1), column(2));
    [[r[0], g[0], b[0]], [r[1], g[1], b[1]], [r[2], g[2], b[2]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_leaves_every_pixel_alone_infinities_and_nan_included() {
        // Applied as a matrix, 0 · ∞ would make NaN of the other channels (it did, in release
        // builds, while the identity was a `const` recognised by address).
        let p = [f32::INFINITY, f32::NAN, -1e30, 0.5];
        for space in [ColorSpace::Srgb, ColorSpace::LinearRec709] {
            for m in [space.to_rec709(), space.from_rec709()] {
                let got = transform(m, p);
                assert!(got.iter().zip(&p).all(|(g, w)| g.to_bits() == w.to_bits()), "{space:?}: {got:?}");
            }
        }
    }

    /// ACEScg ↔ linear Rec. 709 with Bradford adaptation as published: Rec. 709 → AP1 as the
    /// ACES documentation's `sRGB_2_AP1` (also in MaterialX's `mx_srgb_texture_to_acescg`),
    /// AP1 → Rec. 709 as OpenColorIO's ACES 1.2 configuration (`ACEScg` to `Linear - sRGB`).
    /// To 2e-4: palette's D65 is the 5-digit XYZ (0.95047, 1, 1.08883), the published ones come
    /// from xy (0.3127, 0.3290), which moves entries by up to 1e-4.
    #[test]
    fn acescg_conversions_are_the_published_matrices() {
        let close = |m: &Mat3, published: Mat3| {
            for (row, want) in m.iter().zip(published) {
                for (got, want) in row.iter().zip(want) {
                    assert!((got - want).abs() < 2e-4, "{m:?} against {published:?}");
                }
            }
        };
        close(ColorSpace::AcesCg.from_rec709(), [[0.613097, 0.339523, 0.047380], [0.070194, 0.916355, 0.013451], [0.020615, 0.109569, 0.869816]]);
        close(ColorSpace::AcesCg.to_rec709(), [[1.705051, -0.621792, -0.083259], [-0.130256, 1.140805, -0.010548], [-0.024003, -0.128969, 1.152972]]);
        // White stays white (to the adaptation's rounding) and the inverse inverts.
        let m = ColorSpace::AcesCg.to_rec709();
        let white = transform(m, [1.0, 1.0, 1.0, 1.0]);
        assert!(white.iter().all(|c| (c - 1.0).abs() < 1e-3), "{white:?}");
        let back = transform(ColorSpace::AcesCg.from_rec709(), transform(m, [0.2, 0.5, 0.9, 0.5]));
        assert!(back.iter().zip([0.2, 0.5, 0.9, 0.5]).all(|(a, b)| (a - b).abs() < 1e-6), "{back:?}");
    }

    #[test]
    fn chromaticities_name_their_space() {
        for s in [ColorSpace::LinearRec709, ColorSpace::AcesCg, ColorSpace::Aces2065] {
            assert_eq!(ColorSpace::from_chromaticities(s.chromaticities()), Some(s));
        }
        let p3 = [[0.680, 0.320], [0.265, 0.690], [0.150, 0.060], [0.3127, 0.3290]];
        assert_eq!(ColorSpace::from_chromaticities(p3), None);
    }
}
