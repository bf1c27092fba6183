//! Procedural test patterns, evaluated at pixel centres so tests need no files.

use crate::Rgba;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    Constant { color: Rgba },
    /// Linear ramp from `from` at the left (or top) pixel centre to `to` at the right (bottom).
    Gradient { from: Rgba, to: Rgba, vertical: bool },
    /// Squares of `cell` pixels, `a` where (x/cell + y/cell) is even.
    Checker { a: Rgba, b: Rgba, cell: u32 },
}

impl Pattern {
    /// The pattern's colour at pixel (x, y) of a width × height image (straight alpha).
    #[inline]
    pub fn eval(&self, x: u32, y: u32, width: u32, height: u32) -> Rgba {
        match *self {
            Pattern::Constant { color } => color,
            Pattern::Gradient { from, to, vertical } => {
                let (i, n) = if vertical { (y, height) } else { (x, width) };
                let t = if n > 1 { i as f32 / (n - 1) as f32 } else { 0.0 };
                crate::composite::mix(from, to, t)
            }
            Pattern::Checker { a, b, cell } => {
                let cell = cell.max(1);
                if ((x / cell) + (y / cell)) % 2 == 0 { a } else { b }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_hits_both_ends() {
        let g = Pattern::Gradient { from: [0.0; 4], to: [1.0; 4], vertical: false };
        assert_eq!(g.eval(0, 5, 11, 3), [0.0; 4]);
        assert_eq!(g.eval(10, 0, 11, 3), [1.0; 4]);
        assert_eq!(g.eval(5, 0, 11, 3), [0.5; 4]);
    }

    #[test]
    fn checker_alternates() {
        let c = Pattern::Checker { a: [1.0; 4], b: [0.0; 4], cell: 2 };
        assert_eq!(c.eval(0, 0, 8, 8), [1.0; 4]);
        assert_eq!(c.eval(2, 0, 8, 8), [0.0; 4]);
        assert_eq!(c.eval(2, 2, 8, 8), [1.0; 4]);
    }
}
