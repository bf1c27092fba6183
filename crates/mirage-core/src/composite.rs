//! Compositing operators on premultiplied RGBA.

use crate::Rgba;

/// Linear interpolation `a·(1 − t) + b·t`, per channel.
#[inline]
pub fn mix(a: Rgba, b: Rgba, t: f32) -> Rgba {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// Porter-Duff `src over dst` on premultiplied colour: `src + dst·(1 − src.a)`.
#[inline]
pub fn over(src: Rgba, dst: Rgba) -> Rgba {
    let k = 1.0 - src[3];
    std::array::from_fn(|i| src[i] + dst[i] * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_opaque_source_hides_destination() {
        assert_eq!(over([0.1, 0.2, 0.3, 1.0], [9.0, 9.0, 9.0, 1.0]), [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(over([0.0; 4], [0.5, 0.5, 0.5, 0.5]), [0.5, 0.5, 0.5, 0.5]);
        // Half-transparent white (premultiplied 0.5) over opaque black.
        assert_eq!(over([0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 1.0]), [0.5, 0.5, 0.5, 1.0]);
    }

    #[test]
    fn mix_endpoints() {
        let (a, b) = ([0.0, 1.0, 2.0, 1.0], [4.0, 3.0, 2.0, 0.0]);
        assert_eq!(mix(a, b, 0.0), a);
        assert_eq!(mix(a, b, 1.0), b);
        assert_eq!(mix(a, b, 0.5), [2.0, 2.0, 2.0, 0.5]);
    }
}
