//! Fog: compositing with a fixed colour by a depth-dependent factor, `C' = f·Cs + (1 − f)·Cf`
//! (OpenGL's convention: f = 1 is no fog). Mirrored by shaders/fog.wgsl.

use crate::Rgba;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FogMode {
    /// `f = (end − d) / (end − start)`; needs `start ≠ end`.
    Linear { start: f32, end: f32 },
    /// `f = exp(−density · d)`.
    Exp { density: f32 },
    /// `f = exp(−(density · d)²)`, the Gaussian fog.
    Exp2 { density: f32 },
}

impl FogMode {
    /// Its index in the WGSL uniform block.
    pub fn index(self) -> u32 {
        match self {
            FogMode::Linear { .. } => 0,
            FogMode::Exp { .. } => 1,
            FogMode::Exp2 { .. } => 2,
        }
    }
    /// The two parameters as the WGSL block takes them: (start, end) or (density, 0).
    pub fn params(self) -> [f32; 2] {
        match self {
            FogMode::Linear { start, end } => [start, end],
            FogMode::Exp { density } | FogMode::Exp2 { density } => [density, 0.0],
        }
    }
}

/// The fog factor at distance `d`, clamped to [0, 1] (1: no fog).
#[inline]
pub fn fog_factor(mode: FogMode, d: f32) -> f32 {
    let f = match mode {
        FogMode::Linear { start, end } => (end - d) / (end - start),
        FogMode::Exp { density } => (-density * d).exp(),
        FogMode::Exp2 { density } => {
            let x = density * d;
            (-x * x).exp()
        }
    };
    // NaN (from 0 · inf, say) means no usable distance: leave the colour alone.
    if f.is_nan() { 1.0 } else { f.clamp(0.0, 1.0) }
}

/// Fogs premultiplied colour: `f·Cs + (1 − f)·α·Cf`, i.e. the straight-alpha blend of the
/// colour towards `fog` under the same alpha. Alpha is not fogged.
#[inline]
pub fn apply_fog(c: Rgba, fog: [f32; 3], f: f32) -> Rgba {
    let k = (1.0 - f) * c[3];
    [c[0] * f + fog[0] * k, c[1] * f + fog[1] * k, c[2] * f + fog[2] * k, c[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_match_the_opengl_formulas() {
        let lin = FogMode::Linear { start: 2.0, end: 10.0 };
        assert_eq!(fog_factor(lin, 0.0), 1.0);
        assert_eq!(fog_factor(lin, 6.0), 0.5);
        assert_eq!(fog_factor(lin, 20.0), 0.0);
        assert!((fog_factor(FogMode::Exp { density: 0.5 }, 2.0) - (-1.0f32).exp()).abs() < 1e-7);
        assert!((fog_factor(FogMode::Exp2 { density: 0.5 }, 2.0) - (-1.0f32).exp()).abs() < 1e-7);
        assert!((fog_factor(FogMode::Exp2 { density: 0.25 }, 2.0) - (-0.25f32).exp()).abs() < 1e-7);
        assert_eq!(fog_factor(FogMode::Exp { density: 1e30 }, 1e30), 0.0);
        assert_eq!(fog_factor(FogMode::Exp2 { density: 0.0 }, f32::INFINITY), 1.0, "0 · inf is no fog, not NaN");
    }

    #[test]
    fn factors_match_the_formulas_in_f64() {
        let f64_factor = |mode: FogMode, d: f64| {
            let f = match mode {
                FogMode::Linear { start, end } => (end as f64 - d) / (end as f64 - start as f64),
                FogMode::Exp { density } => (-(density as f64) * d).exp(),
                FogMode::Exp2 { density } => (-(density as f64 * d).powi(2)).exp(),
            };
            f.clamp(0.0, 1.0)
        };
        let modes = [FogMode::Linear { start: 2.0, end: 30.0 }, FogMode::Exp { density: 0.07 }, FogMode::Exp2 { density: 0.05 }];
        for mode in modes {
            let e = (0..=4000)
                .map(|i| {
                    let d = i as f32 / 40.0;
                    (fog_factor(mode, d) as f64 - f64_factor(mode, d as f64)).abs()
                })
                .fold(0.0, f64::max);
            println!("{mode:?}: f32 against f64, max abs {e:.2e}");
            // Measured 6.0e-8 (Linear), 4.1e-8 (Exp), 5.9e-8 (Exp2) over d in [0, 100]; ×3.
            assert!(e <= 1.8e-7, "{mode:?}: {e:e}");
        }
    }

    #[test]
    fn fog_blends_colour_and_keeps_alpha() {
        assert_eq!(apply_fog([1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0], 0.25), [0.25, 0.0, 0.75, 1.0]);
        // Half-transparent red (premultiplied 0.5) fully fogged: half-transparent fog colour.
        assert_eq!(apply_fog([0.5, 0.0, 0.0, 0.5], [0.0, 0.0, 1.0], 0.0), [0.0, 0.0, 0.5, 0.5]);
    }
}
