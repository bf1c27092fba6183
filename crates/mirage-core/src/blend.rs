//! The blend equation as a GPU's fixed-function blend evaluates it (Vulkan's and WebGPU's
//! rules): `c' = op(s·S, d·D)` per component, the factors S and D chosen for the colour (RGB) and
//! for alpha apart. `shaders/blend.wgsl` mirrors it.
//!
//! For a fixed-point (8-bit unorm) target the source, the destination and the constant are
//! clamped to [0, 1] before blending, as Vulkan specifies; a float target blends them as they
//! are. The result is then stored in the target's format (rounded), so a chain of blends rounds
//! after each one, as blending into an 8-bit or f16 target does.

use crate::Rgba;

/// A blend factor: what a source or destination component is multiplied by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Factor {
    Zero,
    One,
    SrcColor,
    OneMinusSrcColor,
    DstColor,
    OneMinusDstColor,
    SrcAlpha,
    OneMinusSrcAlpha,
    DstAlpha,
    OneMinusDstAlpha,
    ConstantColor,
    OneMinusConstantColor,
    /// min(src.a, 1 − dst.a) for RGB, 1 for alpha.
    SrcAlphaSaturate,
}

impl Factor {
    pub const ALL: [Factor; 13] = [
        Factor::Zero,
        Factor::One,
        Factor::SrcColor,
        Factor::OneMinusSrcColor,
        Factor::DstColor,
        Factor::OneMinusDstColor,
        Factor::SrcAlpha,
        Factor::OneMinusSrcAlpha,
        Factor::DstAlpha,
        Factor::OneMinusDstAlpha,
        Factor::ConstantColor,
        Factor::OneMinusConstantColor,
        Factor::SrcAlphaSaturate,
    ];

    /// The factor for component `i` (0..3 colour, 3 alpha) of source `s`, destination `d` and
    /// constant `k`. For alpha the colour factors read alpha (SrcColor is src.a) and
    /// SrcAlphaSaturate is 1.
    #[inline]
    pub fn value(self, i: usize, s: Rgba, d: Rgba, k: Rgba) -> f32 {
        match self {
            Factor::Zero => 0.0,
            Factor::One => 1.0,
            Factor::SrcColor => s[i],
            Factor::OneMinusSrcColor => 1.0 - s[i],
            Factor::DstColor => d[i],
            Factor::OneMinusDstColor => 1.0 - d[i],
            Factor::SrcAlpha => s[3],
            Factor::OneMinusSrcAlpha => 1.0 - s[3],
            Factor::DstAlpha => d[3],
            Factor::OneMinusDstAlpha => 1.0 - d[3],
            Factor::ConstantColor => k[i],
            Factor::OneMinusConstantColor => 1.0 - k[i],
            Factor::SrcAlphaSaturate if i == 3 => 1.0,
            Factor::SrcAlphaSaturate => s[3].min(1.0 - d[3]),
        }
    }
}

/// How the weighted source and destination combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// s·S + d·D
    Add,
    /// s·S − d·D
    Subtract,
    /// d·D − s·S
    ReverseSubtract,
    /// min(s, d): the factors are not applied
    Min,
    /// max(s, d): the factors are not applied
    Max,
}

impl Op {
    pub const ALL: [Op; 5] = [Op::Add, Op::Subtract, Op::ReverseSubtract, Op::Min, Op::Max];
}

/// One blend equation: source factor, destination factor, operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Equation {
    pub src: Factor,
    pub dst: Factor,
    pub op: Op,
}

impl Equation {
    /// Premultiplied src-over: s + d·(1 − s.a).
    pub const OVER: Equation = Equation { src: Factor::One, dst: Factor::OneMinusSrcAlpha, op: Op::Add };
}

/// The whole blend state: the colour's equation, alpha's, and the constant colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendState {
    pub color: Equation,
    pub alpha: Equation,
    pub constant: Rgba,
}

impl BlendState {
    /// Whether colour and alpha are premultiplied src-over (the default): [`blend_over`].
    pub fn is_over(&self) -> bool {
        self.color == Equation::OVER && self.alpha == Equation::OVER
    }
}

/// [`blend`] by premultiplied src-over, (One, OneMinusSrcAlpha, Add) for colour and alpha,
/// without the per-component dispatch: s·1 + d·(1 − s.a) in the same operations (s·1 is s
/// exactly), so the same bits; for a caller that decides once that its state is this one.
#[inline(always)]
pub fn blend_over(src: Rgba, dst: Rgba, unorm: bool) -> Rgba {
    let clamp = |c: f32| if !unorm { c } else if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    crate::composite::over(src.map(clamp), dst.map(clamp))
}

/// `src` blended onto `dst` by `state`; `unorm`: the target is fixed-point, so the inputs and
/// the constant are clamped to [0, 1] first (NaN to 0). Not yet rounded to the target's format.
#[inline]
pub fn blend(src: Rgba, dst: Rgba, state: &BlendState, unorm: bool) -> Rgba {
    // NaN clamps to 0 (Rust's clamp would keep it).
    let clamp = |p: Rgba| if unorm { p.map(|c| if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) }) } else { p };
    if state.is_over() {
        return blend_over(src, dst, unorm);
    }
    let (s, d, k) = (clamp(src), clamp(dst), clamp(state.constant));
    std::array::from_fn(|i| {
        let e = if i == 3 { state.alpha } else { state.color };
        match e.op {
            Op::Min => s[i].min(d[i]),
            Op::Max => s[i].max(d[i]),
            op => {
                let (ws, wd) = (s[i] * e.src.value(i, s, d, k), d[i] * e.dst.value(i, s, d, k));
                match op {
                    Op::Subtract => ws - wd,
                    Op::ReverseSubtract => wd - ws,
                    _ => ws + wd,
                }
            }
        }
    })
}

/// Weighted blended order-independent transparency (McGuire and Bavoil 2013): a fragment's
/// weight by their equation (7), `w = α · clamp(10 / (1e-5 + (z/5)² + (z/200)⁶), 1e-2, 3e3)`,
/// `z` the fragment's eye-space depth (distance along the view axis, > 0 in front).
#[inline]
pub fn oit_weight(z: f32, alpha: f32) -> f32 {
    let (a, b) = (z / 5.0, z / 200.0);
    let b3 = b * b * b;
    alpha * (10.0 / (1e-5 + a * a + b3 * b3)).clamp(1e-2, 3e3)
}

/// The weighted blended resolve over `background` (premultiplied): with `accum` = (Σ c·w, Σ α·w)
/// over the fragments (c premultiplied) and `revealage` = Π (1 − α),
/// `rgb = accum.rgb / max(accum.a, 1e-5) · (1 − r) + background.rgb · r`,
/// `a = (1 − r) + background.a · r`: the weighted mean colour over the background with the
/// exact coverage 1 − r.
#[inline]
pub fn oit_resolve(accum: Rgba, revealage: f32, background: Rgba) -> Rgba {
    let k = (1.0 - revealage) / accum[3].max(1e-5);
    [accum[0] * k + background[0] * revealage, accum[1] * k + background[1] * revealage, accum[2] * k + background[2] * revealage, (1.0 - revealage) + background[3] * revealage]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_classic_equations_by_hand() {
        let (s, d) = ([0.6, 0.2, 0.1, 0.5], [0.1, 0.4, 0.8, 1.0]);
        let straight = BlendState {
            color: Equation { src: Factor::SrcAlpha, dst: Factor::OneMinusSrcAlpha, op: Op::Add },
            alpha: Equation { src: Factor::One, dst: Factor::OneMinusSrcAlpha, op: Op::Add },
            constant: [0.0; 4],
        };
        let got = blend(s, d, &straight, false);
        let want = [0.6 * 0.5 + 0.1 * 0.5, 0.2 * 0.5 + 0.4 * 0.5, 0.1 * 0.5 + 0.8 * 0.5, 0.5 + 1.0 * 0.5];
        assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-7), "{got:?}");
        // SrcAlphaSaturate: min(0.5, 1 − 1) = 0 for colour, 1 for alpha.
        let sat = BlendState { color: Equation { src: Factor::SrcAlphaSaturate, dst: Factor::Zero, op: Op::Add }, alpha: Equation { src: Factor::SrcAlphaSaturate, dst: Factor::Zero, op: Op::Add }, ..straight };
        assert_eq!(blend(s, d, &sat, false), [0.0, 0.0, 0.0, 0.5]);
        // Min and max ignore the factors; reverse subtract is d·D − s·S.
        let min = BlendState { color: Equation { src: Factor::Zero, dst: Factor::Zero, op: Op::Min }, ..straight };
        assert_eq!(blend(s, d, &min, false)[..3], [0.1, 0.2, 0.1]);
        let rev = BlendState { color: Equation { src: Factor::One, dst: Factor::One, op: Op::ReverseSubtract }, ..straight };
        assert!((blend(s, d, &rev, false)[2] - 0.7).abs() < 1e-7);
        // A unorm target clamps its inputs first: 2.0 blends as 1.0.
        let add = BlendState { color: Equation { src: Factor::One, dst: Factor::Zero, op: Op::Add }, ..straight };
        assert_eq!(blend([2.0, -1.0, 0.5, 1.0], d, &add, true)[..3], [1.0, 0.0, 0.5]);
        assert_eq!(blend([2.0, -1.0, 0.5, 1.0], d, &add, false)[..3], [2.0, -1.0, 0.5]);
    }

    #[test]
    fn the_over_fast_path_is_the_equation_bit_for_bit() {
        // blend() dispatching per component with (One, OneMinusSrcAlpha, Add), written out here,
        // against blend_over, on values in and out of [0, 1], NaN and ±∞.
        let over = Equation { src: Factor::One, dst: Factor::OneMinusSrcAlpha, op: Op::Add };
        let state = BlendState { color: over, alpha: over, constant: [0.3; 4] };
        let values = [0.0, 0.37, 1.0, -0.5, 2.5, f32::NAN, f32::INFINITY, 1e-30];
        for (i, &a) in values.iter().enumerate() {
            for &b in &values {
                let (src, dst) = ([a, b, 0.6, values[(i + 3) % values.len()]], [b, 0.2, a, 0.9]);
                for unorm in [false, true] {
                    let fast = blend_over(src, dst, unorm);
                    let c = |p: Rgba| if unorm { p.map(|c| if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) }) } else { p };
                    let (s, d) = (c(src), c(dst));
                    let slow: Rgba = std::array::from_fn(|k| s[k] * 1.0 + d[k] * (1.0 - s[3]));
                    assert!(fast.iter().zip(slow).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())), "{src:?} over {dst:?} ({unorm}): {fast:?} against {slow:?}");
                    assert!(blend(src, dst, &state, unorm).iter().zip(fast).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())));
                }
            }
        }
    }
}
