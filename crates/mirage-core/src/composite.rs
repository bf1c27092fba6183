//! Compositing operators on premultiplied RGBA.

use crate::Rgba;

/// Linear interpolation `a·(1 − t) + b·t`, per channel.
#[inline]
pub fn mix(a: Rgba, b: Rgba, t: f32) -> Rgba {
    // Not a + (b − a)·t: that loses b when a is huge (1e30 + (b − 1e30) = 0 at t = 1).
    std::array::from_fn(|i| a[i] * (1.0 - t) + b[i] * t)
}

/// Porter-Duff `src over dst` on premultiplied colour: `src + dst·(1 − src.a)`.
#[inline]
pub fn over(src: Rgba, dst: Rgba) -> Rgba {
    let k = 1.0 - src[3];
    std::array::from_fn(|i| src[i] + dst[i] * k)
}

/// A flat mirror's view laid on the mirror's pixels (`PlanarMirror`): `mix(color, reflection,
/// w)` with `w = k·coverage` where the pixel's object (`object_at`, divided by the coverage as
/// a resolved G-buffer holds it, rounded) is the mirror `object`, and `color` unchanged
/// elsewhere (so nothing of the reflection, not even a NaN, leaks off the mirror).
#[inline]
pub fn planar_mirror(color: Rgba, reflection: Rgba, coverage: f32, object_at: f32, object: f32, k: f32) -> Rgba {
    let coverage = coverage.clamp(0.0, 1.0);
    if !(coverage > 0.0) || (object_at / coverage).round() != object {
        return color;
    }
    let w = k * coverage;
    if w == 0.0 { color } else { mix(color, reflection, w) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within one f32 rounding of values ≤ 1 (each channel is one multiply-add).
    fn close(a: Rgba, b: [f64; 4]) -> bool {
        a.iter().zip(b).all(|(x, y)| (*x as f64 - y).abs() <= 1.2e-7)
    }

    #[test]
    fn a_planar_mirror_shows_its_view_on_its_own_pixels_only() {
        let (color, view) = ([0.2, 0.4, 0.6, 1.0], [1.0, 0.0, 0.5, 1.0]);
        assert_eq!(planar_mirror(color, view, 1.0, 3.0, 3.0, 1.0), view);
        assert!(close(planar_mirror(color, view, 1.0, 3.0, 3.0, 0.25), [0.4, 0.3, 0.575, 1.0]));
        // Another object, an uncovered pixel, a mirror that reflects nothing: the colour as it is.
        let nan = [f32::NAN; 4];
        assert_eq!(planar_mirror(color, nan, 1.0, 2.0, 3.0, 1.0), color);
        assert_eq!(planar_mirror(color, nan, 0.0, 0.0, 0.0, 1.0), color);
        assert_eq!(planar_mirror(color, nan, 1.0, 3.0, 3.0, 0.0), color);
        // Half coverage of a resolved G-buffer: the object index is 3·0.5, the weight halves.
        assert!(close(planar_mirror(color, view, 0.5, 1.5, 3.0, 1.0), [0.6, 0.2, 0.55, 1.0]));
    }

    #[test]
    fn over_by_hand() {
        assert_eq!(over([0.1, 0.2, 0.3, 1.0], [9.0, 9.0, 9.0, 1.0]), [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(over([0.0; 4], [0.5, 0.5, 0.5, 0.5]), [0.5, 0.5, 0.5, 0.5]);
        // Half-transparent white (premultiplied 0.5) over opaque black.
        assert_eq!(over([0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 1.0]), [0.5, 0.5, 0.5, 1.0]);
        // Straight red at α 0.6 (premultiplied 0.6, 0, 0) over straight blue at α 0.5
        // (0, 0, 0.5): 0.6 + 0.4·0 = 0.6, 0, 0 + 0.4·0.5 = 0.2, α 0.6 + 0.4·0.5 = 0.8.
        assert!(close(over([0.6, 0.0, 0.0, 0.6], [0.0, 0.0, 0.5, 0.5]), [0.6, 0.0, 0.2, 0.8]));
        // Two 50 % layers over nothing: α = 1 − 0.5·0.5 = 0.75 (coverage adds as probabilities).
        assert_eq!(over([0.25, 0.0, 0.0, 0.5], [0.0, 0.25, 0.0, 0.5]), [0.25, 0.125, 0.0, 0.75]);
    }

    #[test]
    fn mix_by_hand() {
        let (a, b) = ([0.0, 1.0, 2.0, 1.0], [4.0, 3.0, 2.0, 0.0]);
        assert_eq!(mix(a, b, 0.0), a);
        assert_eq!(mix(a, b, 1.0), b);
        assert_eq!(mix(a, b, 0.5), [2.0, 2.0, 2.0, 0.5]);
        // 0.7·(0.2, 0.4, 1, 1) + 0.3·(1, 0, 0.5, 0.5) = (0.44, 0.28, 0.85, 0.85).
        assert!(close(mix([0.2, 0.4, 1.0, 1.0], [1.0, 0.0, 0.5, 0.5], 0.3), [0.44, 0.28, 0.85, 0.85]));
    }
}
