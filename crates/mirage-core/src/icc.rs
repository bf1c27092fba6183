//! Which of mirage's colour spaces an ICC profile (a PNG's `iCCP` chunk) describes. mirage
//! converts by matrices, not through a colour management engine, so it reads what a matrix/TRC
//! RGB profile states: the primaries as D50-adapted colorants (`rXYZ`, `gXYZ`, `bXYZ`) and the
//! tone curves (`rTRC`, `gTRC`, `bTRC`), and names the space they match. A profile of another
//! space (Display P3, Adobe RGB, a LUT-based or grey profile) is an error that names it.

use crate::color_space::ColorSpace;

/// How close colorants must be to a space's: profiles round them to s15Fixed16 (1.5e-5) and
/// their makers adapt with slightly different white points (sRGB profiles in use differ by 1e-3).
const COLORANT_TOLERANCE: f64 = 2e-3;
/// How close a tone curve must be to sRGB's or the identity, anywhere on [0, 1]: a 1024-entry
/// table interpolated linearly is within 1e-4 of sRGB's curve; gamma 2.2 is 9e-3 away.
const CURVE_TOLERANCE: f64 = 2e-3;

/// The space `profile` (the ICC profile's bytes) describes, or why it is none of mirage's.
pub fn icc_color_space(profile: &[u8]) -> Result<ColorSpace, String> {
    let p = Profile::parse(profile)?;
    let name = p.description().map_or_else(|| "its ICC profile".to_owned(), |d| format!("its ICC profile `{d}`"));
    if p.bytes(16, 4) != Some(b"RGB ") {
        return Err(format!("{name} is not an RGB profile"));
    }
    let tag = |sig: &[u8; 4]| p.tag(sig).ok_or_else(|| format!("{name} has no `{}` tag: it is not a matrix/TRC profile", String::from_utf8_lossy(sig)));
    let colorants = [b"rXYZ", b"gXYZ", b"bXYZ"].map(|s| tag(s).and_then(|t| xyz(t).ok_or_else(|| format!("{name}: a malformed `{}` tag", String::from_utf8_lossy(s)))));
    let curves = [b"rTRC", b"gTRC", b"bTRC"].map(|s| tag(s).and_then(|t| Curve::parse(t).ok_or_else(|| format!("{name}: a malformed `{}` tag", String::from_utf8_lossy(s)))));
    let [r, g, b] = colorants;
    let colorants = [r?, g?, b?];
    let [r, g, b] = curves;
    let curves = [r?, g?, b?];

    let near = |s: ColorSpace| s.d50_colorants().iter().flatten().zip(colorants.iter().flatten()).all(|(a, b)| (a - b).abs() < COLORANT_TOLERANCE);
    let follows = |f: fn(f64) -> f64| curves.iter().all(|c| (0..=64).all(|i| (c.eval(i as f64 / 64.0) - f(i as f64 / 64.0)).abs() < CURVE_TOLERANCE));
    let linear = follows(|x| x);
    let srgb = follows(|x| crate::color::srgb_decode(x as f32) as f64);
    let primaries = [ColorSpace::LinearRec709, ColorSpace::AcesCg, ColorSpace::Aces2065].into_iter().find(|s| near(*s));
    match (primaries, linear, srgb) {
        (Some(ColorSpace::LinearRec709), false, true) => Ok(ColorSpace::Srgb),
        (Some(space), true, _) => Ok(space),
        (Some(space), false, _) => Err(format!("{name} has {} primaries with a tone curve that is neither sRGB's nor linear", primaries_name(space))),
        (None, ..) => Err(format!("{name} has primaries other than Rec. 709's, ACEScg's (AP1) or ACES2065-1's (AP0): D50 colorants {colorants:.4?}")),
    }
}

fn primaries_name(space: ColorSpace) -> &'static str {
    match space {
        ColorSpace::Srgb | ColorSpace::LinearRec709 => "Rec. 709",
        ColorSpace::AcesCg => "ACEScg (AP1)",
        ColorSpace::Aces2065 => "ACES2065-1 (AP0)",
    }
}

/// An ICC profile's header and tag table.
struct Profile<'a> {
    data: &'a [u8],
}

impl<'a> Profile<'a> {
    fn parse(data: &'a [u8]) -> Result<Self, String> {
        let p = Profile { data };
        if p.bytes(36, 4) != Some(b"acsp") {
            return Err("its ICC profile is malformed (no `acsp` signature)".into());
        }
        p.u32(128).ok_or("its ICC profile is malformed (no tag table)")?;
        Ok(p)
    }

    fn bytes(&self, at: usize, n: usize) -> Option<&'a [u8]> {
        self.data.get(at..at.checked_add(n)?)
    }

    fn u32(&self, at: usize) -> Option<u32> {
        self.bytes(at, 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The data of tag `sig`, if the table has it and it lies within the profile.
    fn tag(&self, sig: &[u8; 4]) -> Option<&'a [u8]> {
        let count = self.u32(128)? as usize;
        (0..count.min(self.data.len() / 12)).find_map(|i| {
            let entry = 132 + 12 * i;
            (self.bytes(entry, 4)? == sig).then_some(())?;
            self.bytes(self.u32(entry + 4)? as usize, self.u32(entry + 8)? as usize)
        })
    }

    /// The profile's name: `desc` as ICC v2's textDescription (ASCII) or v4's
    /// multiLocalizedUnicode (its first record, UTF-16).
    fn description(&self) -> Option<String> {
        let t = self.tag(b"desc")?;
        let be32 = |at: usize| t.get(at..at + 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize);
        let text = match t.get(0..4)? {
            b"desc" => String::from_utf8_lossy(t.get(12..12 + be32(8)?)?).trim_end_matches('\0').to_owned(),
            b"mluc" => {
                let (len, at) = (be32(20)?, be32(24)?);
                let units: Vec<u16> = t.get(at..at + len)?.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])).collect();
                String::from_utf16_lossy(&units)
            }
            _ => return None,
        };
        let text = text.trim();
        (!text.is_empty()).then(|| text.chars().filter(|c| !c.is_control()).collect())
    }
}

/// An s15Fixed16 number at `at` in `t`.
fn s15(t: &[u8], at: usize) -> Option<f64> {
    t.get(at..at + 4).map(|b| i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64 / 65536.0)
}

/// An `XYZ ` tag's first value.
fn xyz(t: &[u8]) -> Option<[f64; 3]> {
    (t.get(0..4)? == b"XYZ ").then_some(())?;
    Some([s15(t, 8)?, s15(t, 12)?, s15(t, 16)?])
}

/// A tone curve: `curv` (identity, a gamma, or a table) or `para` (a parametric function).
enum Curve {
    Gamma(f64),
    Table(Vec<f64>),
    /// ICC's parametric function with its parameters g, a, b, c, d, e, f (those a function type
    /// lacks set so that the general form reduces to it).
    Parametric([f64; 7]),
}

impl Curve {
    fn parse(t: &[u8]) -> Option<Curve> {
        let be16 = |at: usize| t.get(at..at + 2).map(|b| u16::from_be_bytes([b[0], b[1]]));
        match t.get(0..4)? {
            b"curv" => {
                let n = u32::from_be_bytes(t.get(8..12)?.try_into().ok()?) as usize;
                match n {
                    0 => Some(Curve::Gamma(1.0)),
                    1 => Some(Curve::Gamma(be16(12)? as f64 / 256.0)),
                    _ => (0..n).map(|i| be16(12 + 2 * i).map(|v| v as f64 / 65535.0)).collect::<Option<_>>().map(Curve::Table),
                }
            }
            b"para" => {
                let param = |i: usize| s15(t, 12 + 4 * i);
                let [g, a, b, c, d, e, f] = match be16(8)? {
                    0 => [param(0)?, 1.0, 0.0, 0.0, f64::NEG_INFINITY, 0.0, 0.0],
                    1 => [param(0)?, param(1)?, param(2)?, 0.0, -param(2)? / param(1)?, 0.0, 0.0],
                    2 => [param(0)?, param(1)?, param(2)?, 0.0, -param(2)? / param(1)?, param(3)?, param(3)?],
                    3 => [param(0)?, param(1)?, param(2)?, param(3)?, param(4)?, 0.0, 0.0],
                    4 => [param(0)?, param(1)?, param(2)?, param(3)?, param(4)?, param(5)?, param(6)?],
                    _ => return None,
                };
                // Types 1 and 2 are constant (0, or c) below −b/a: c·x + f with c = 0 there.
                Some(Curve::Parametric([g, a, b, c, d, e, f]))
            }
            _ => None,
        }
    }

    fn eval(&self, x: f64) -> f64 {
        match self {
            Curve::Gamma(g) => x.powf(*g),
            Curve::Table(t) => {
                let at = x.clamp(0.0, 1.0) * (t.len() - 1) as f64;
                let i = (at as usize).min(t.len() - 2);
                t[i] + (t[i + 1] - t[i]) * (at - i as f64)
            }
            &Curve::Parametric([g, a, b, c, d, e, f]) => {
                if x >= d {
                    (a * x + b).max(0.0).powf(g) + e
                } else {
                    c * x + f
                }
            }
        }
    }
}
