//! Exact pixel coverage: the area of a screen-space triangle inside each pixel square, the truth
//! that anti-aliasing by jittered subframes (a box filter over the pixel) converges to. In f64,
//! by clipping, independent of any rasteriser.

/// A point in pixel coordinates (x right, y down; pixel (i, j) is the square [i, i+1] × [j, j+1]).
pub type Point = [f64; 2];

/// The area of the triangle `t` inside the axis-aligned box [x0, x1] × [y0, y1]: the triangle
/// clipped against the box's four edges (Sutherland–Hodgman; a convex polygon stays convex),
/// then the shoelace formula. Independent of the triangle's winding.
pub fn area_in_box(t: [Point; 3], (x0, y0): (f64, f64), (x1, y1): (f64, f64)) -> f64 {
    let mut poly: Vec<Point> = t.to_vec();
    // Each edge as (axis, bound, keep the side ≥ bound?).
    for (axis, bound, above) in [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)] {
        poly = clip(&poly, axis, bound, above);
        if poly.len() < 3 {
            return 0.0;
        }
    }
    shoelace(&poly).abs()
}

/// The part of `poly` on one side of the line `p[axis] = bound`.
fn clip(poly: &[Point], axis: usize, bound: f64, above: bool) -> Vec<Point> {
    let inside = |p: &Point| if above { p[axis] >= bound } else { p[axis] <= bound };
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (i, p) in poly.iter().enumerate() {
        let q = &poly[(i + 1) % poly.len()];
        if inside(p) {
            out.push(*p);
        }
        if inside(p) != inside(q) {
            let t = (bound - p[axis]) / (q[axis] - p[axis]);
            let mut x = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
            x[axis] = bound;
            out.push(x);
        }
    }
    out
}

/// Twice the signed area, halved: positive for counter-clockwise in a y-up frame.
pub fn shoelace(poly: &[Point]) -> f64 {
    let n = poly.len();
    0.5 * (0..n).map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1]).sum::<f64>()
}

/// Adds each triangle's area inside every pixel of a `width` × `height` image to `coverage`
/// (row-major): for triangles that do not overlap, each pixel's covered fraction.
pub fn add_coverage(triangles: &[[Point; 3]], (width, height): (u32, u32), coverage: &mut [f64]) {
    for t in triangles {
        let lo = |a: usize| t.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let hi = |a: usize, n: u32| t.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max).ceil().min(f64::from(n));
        let (x0, x1, y0, y1) = (lo(0), hi(0, width), lo(1), hi(1, height));
        if !(x0 < x1 && y0 < y1) {
            continue;
        }
        for y in y0 as u32..y1 as u32 {
            for x in x0 as u32..x1 as u32 {
                let (fx, fy) = (f64::from(x), f64::from(y));
                coverage[(y * width + x) as usize] += area_in_box(*t, (fx, fy), (fx + 1.0, fy + 1.0));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_over_whole_pixels_covers_them_fully_and_halves_the_diagonal() {
        // The lower-left half of the 4 × 4 square: pixels below the diagonal fully, on it half.
        let t = [[0.0, 0.0], [0.0, 4.0], [4.0, 4.0]];
        let mut c = vec![0.0; 16];
        add_coverage(&[t], (4, 4), &mut c);
        for y in 0..4 {
            for x in 0..4 {
                let want = match x.cmp(&y) {
                    std::cmp::Ordering::Less => 1.0,
                    std::cmp::Ordering::Equal => 0.5,
                    std::cmp::Ordering::Greater => 0.0,
                };
                assert!((c[y * 4 + x] - want).abs() < 1e-12, "pixel ({x}, {y}): {}", c[y * 4 + x]);
            }
        }
    }

    #[test]
    fn the_pieces_add_up_to_the_triangles_area_in_either_winding() {
        let t = [[0.3, 0.7], [5.9, 1.2], [2.2, 4.6]];
        let whole = shoelace(&t).abs();
        for t in [t, [t[0], t[2], t[1]]] {
            let mut c = vec![0.0; 36];
            add_coverage(&[t], (6, 6), &mut c);
            assert!((c.iter().sum::<f64>() - whole).abs() < 1e-12);
            assert!(c.iter().all(|&a| (0.0..=1.0).contains(&a)));
        }
        // A pixel's share by hand: the triangle (0, 0), (1, 0), (0, 1) in the unit square is ½,
        // and a corner of area 1/8 when the square is [0.5, 1.5]².
        assert!((area_in_box([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], (0.0, 0.0), (1.0, 1.0)) - 0.5).abs() < 1e-15);
        assert!((area_in_box([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]], (0.5, 0.5), (1.5, 1.5)) - 0.5).abs() < 1e-15);
        assert!((area_in_box([[0.0, 0.0], [1.5, 0.0], [0.0, 1.5]], (0.5, 0.5), (1.5, 1.5)) - 0.125).abs() < 1e-15);
    }

    #[test]
    fn triangles_off_the_image_add_nothing() {
        let mut c = vec![0.0; 4];
        add_coverage(&[[[-5.0, -5.0], [-1.0, -5.0], [-3.0, -1.0]], [[3.0, 3.0], [9.0, 3.0], [3.0, 9.0]]], (2, 2), &mut c);
        assert!(c.iter().all(|&a| a == 0.0));
    }
}
