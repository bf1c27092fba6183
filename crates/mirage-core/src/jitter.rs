//! Sample patterns for accumulation: sub-pixel jitter, lens samples, shutter times, filter taps.
//! Every pattern yields points in the unit square [0, 1)²; callers map them (jitter: −0.5…0.5
//! pixels, lens: the unit disk, time: the shutter interval).

/// How the points of N subframes are placed.
#[derive(Clone, Debug, PartialEq)]
pub enum Pattern {
    /// A regular k × k grid of cell centres (N must be a square).
    Grid,
    /// Halton's low-discrepancy sequence in bases 2 and 3 (skipping 0).
    Halton,
    /// Roberts' R2 sequence (the plastic number), offset by ½.
    R2,
    /// Independent uniform points from a seeded generator.
    Random { seed: u64 },
    /// One uniform point in each cell of a k × k grid (N must be a square).
    Stratified { seed: u64 },
    /// A k × k grid rotated by atan(1/k) and wrapped into the square (N must be a square):
    /// point (i, j) at ((i + (j + ½)/k)/k, (j + (k − i − ½)/k)/k), the lattice of basis
    /// (1/k, −1/k²), (1/k², 1/k), so that no two points share a column or a row of the N × N
    /// grid (N-rooks; RGSS at N = 4).
    RotatedGrid,
    /// The Sobol (0, 2)-sequence (van der Corput and Sobol's second dimension), each dimension
    /// Owen-scrambled by Burley's hash-based nested uniform scramble from `seed`: every first
    /// 2^m points have one point in each elementary interval of area 2^−m.
    Sobol { seed: u64 },
}

impl Pattern {
    /// Whether the pattern needs a square number of points.
    pub fn needs_square(&self) -> bool {
        matches!(self, Pattern::Grid | Pattern::Stratified { .. } | Pattern::RotatedGrid)
    }

    /// The first `n` points. Square patterns given a non-square `n` use the next square's
    /// grid and keep the first `n` points (callers validate to avoid that bias).
    pub fn points(&self, n: usize) -> Vec<[f32; 2]> {
        match self {
            Pattern::Grid => grid(n, |_, _| [0.5, 0.5]),
            Pattern::Stratified { seed } => {
                let mut rng = SplitMix64(*seed);
                grid(n, |_, _| [rng.next_f32(), rng.next_f32()])
            }
            Pattern::Halton => (1..=n as u64).map(|i| [radical_inverse(i, 2), radical_inverse(i, 3)]).collect(),
            Pattern::R2 => {
                // 1/g and 1/g² for the plastic number g, the root of x³ = x + 1.
                let g = 1.324_717_957_244_746_f64;
                let (a1, a2) = (1.0 / g, 1.0 / (g * g));
                (1..=n as u64).map(|i| [((0.5 + a1 * i as f64) % 1.0) as f32, ((0.5 + a2 * i as f64) % 1.0) as f32]).collect()
            }
            Pattern::Random { seed } => {
                let mut rng = SplitMix64(*seed);
                (0..n).map(|_| [rng.next_f32(), rng.next_f32()]).collect()
            }
            Pattern::RotatedGrid => {
                let k = (n as f64).sqrt().ceil().max(1.0) as f32;
                grid(n, |x, y| [(y as f32 + 0.5) / k, (k - x as f32 - 0.5) / k])
            }
            Pattern::Sobol { seed } => {
                let mut rng = SplitMix64(*seed);
                let (sx, sy) = (rng.next_u64() as u32, rng.next_u64() as u32);
                let unit = |v: u32| (v >> 8) as f32 / (1u32 << 24) as f32;
                (0..n as u32).map(|i| [unit(owen_scramble(i.reverse_bits(), sx)), unit(owen_scramble(sobol_second(i), sy))]).collect()
            }
        }
    }
}

/// Sobol's second dimension of index `i`: direction numbers v₀ = 2³¹, vₖ = vₖ₋₁ ⊕ (vₖ₋₁ >> 1)
/// (the Pascal matrix mod 2), XORed for each set bit of `i`.
fn sobol_second(mut i: u32) -> u32 {
    let (mut v, mut x) = (1u32 << 31, 0u32);
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

/// Burley's (2020) hash-based Owen scramble of a 32-bit fixed-point coordinate: a nested uniform
/// scramble, each bit flipped by a hash of the bits above it (the Laine–Karras permutation on
/// the reversed bits).
fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits().wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v.reverse_bits()
}

/// Points of a k × k grid, k = ⌈√n⌉, each at `offset(cell)` inside its cell.
fn grid(n: usize, mut offset: impl FnMut(usize, usize) -> [f32; 2]) -> Vec<[f32; 2]> {
    let k = (n as f64).sqrt().ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(n);
    'rows: for y in 0..k {
        for x in 0..k {
            if out.len() == n {
                break 'rows;
            }
            let o = offset(x, y);
            out.push([(x as f32 + o[0]) / k as f32, (y as f32 + o[1]) / k as f32]);
        }
    }
    out
}

/// The base-`b` radical inverse of `i`: its digits mirrored about the point.
pub fn radical_inverse(mut i: u64, b: u64) -> f32 {
    let (mut inv, mut f) = (0.0f64, 1.0f64 / b as f64);
    while i > 0 {
        inv += f * (i % b) as f64;
        i /= b;
        f /= b as f64;
    }
    inv as f32
}

/// A small, well-mixed generator (Steele et al.'s SplitMix64): reproducible from the seed.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1), 24 bits.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A stride near n/φ that shares no factor with n (1 when n ≤ 2): stepping through n points by
/// it visits each once, in an order far from the original, so dimensions that read the same
/// points in stride order (lens, time, offsets) are not correlated with the jitter.
pub fn coprime_stride(n: u64) -> u64 {
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut s = ((n as f64) * 0.618_034).round().max(1.0) as u64;
    while s > 1 && gcd(s, n) != 1 {
        s -= 1;
    }
    s.max(1)
}

/// `i · strideᵏ mod n`: the index of the point that dimension `k` of subframe `i` reads. Reduced
/// modulo n after every factor in u128, so no index or power overflows (`i · stride²` in 64 bits
/// wraps past a few million subframes); `n` must not be 0.
pub fn permuted(i: u64, stride: u64, k: u32, n: u64) -> u64 {
    let n = n as u128;
    let s = stride as u128 % n;
    let mut at = i as u128 % n;
    for _ in 0..k {
        at = at * s % n;
    }
    at as u64
}

/// Maps a unit-square point to the unit disk, area-preserving (Shirley–Chiu concentric map).
pub fn to_disk(p: [f32; 2]) -> [f32; 2] {
    let (a, b) = (2.0 * p[0] - 1.0, 2.0 * p[1] - 1.0);
    if a == 0.0 && b == 0.0 {
        return [0.0, 0.0];
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (b, std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b))
    };
    [r * phi.cos(), r * phi.sin()]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each of the N rows and N columns of the N × N grid holds one point.
    fn n_rooks(points: &[[f32; 2]]) -> bool {
        let n = points.len();
        (0..2).all(|d| {
            let mut cells: Vec<usize> = points.iter().map(|p| (p[d] * n as f32) as usize).collect();
            cells.sort();
            cells == (0..n).collect::<Vec<_>>()
        })
    }

    #[test]
    fn the_rotated_grid_is_n_rooks_and_rgss_at_four() {
        for n in [4, 9, 16, 64] {
            assert!(n_rooks(&Pattern::RotatedGrid.points(n)), "{n} points");
        }
        // RGSS: (⅛, ⅜), (⅝, ⅛), (⅜, ⅞), (⅞, ⅝): centred, (∓⅜, ∓⅛) and (±⅛, ∓⅜), a square
        // of side √10/8 rotated by atan(½).
        assert_eq!(Pattern::RotatedGrid.points(4), vec![[0.125, 0.375], [0.625, 0.125], [0.375, 0.875], [0.875, 0.625]]);
        // The lattice is square: the steps along i and j are orthogonal and of equal length.
        let p = Pattern::RotatedGrid.points(9);
        let (di, dj) = ([p[1][0] - p[0][0], p[1][1] - p[0][1]], [p[3][0] - p[0][0], p[3][1] - p[0][1]]);
        assert!((di[0] * dj[0] + di[1] * dj[1]).abs() < 1e-6 && (di[0].hypot(di[1]) - dj[0].hypot(dj[1])).abs() < 1e-6);
        assert!(!n_rooks(&Pattern::Grid.points(16)));
    }

    /// The first 2^m points of the scrambled Sobol sequence have one point in every elementary
    /// interval of area 2^−m (2^a × 2^(m−a) cells, every a): the (0, 2)-sequence property.
    #[test]
    fn sobol_is_a_scrambled_0_2_sequence() {
        for seed in [0, 1, 7] {
            for m in 0..=8u32 {
                let n = 1usize << m;
                let points = Pattern::Sobol { seed }.points(n);
                for a in 0..=m {
                    let (cx, cy) = (1usize << a, 1usize << (m - a));
                    let mut cells: Vec<usize> = points.iter().map(|p| (p[0] * cx as f32) as usize * cy + (p[1] * cy as f32) as usize).collect();
                    cells.sort();
                    assert_eq!(cells, (0..n).collect::<Vec<_>>(), "seed {seed}, {n} points, {cx} × {cy} cells");
                }
            }
        }
        // The scramble moves the points: seeds differ, and seed 0 is not the plain sequence.
        assert_ne!(Pattern::Sobol { seed: 1 }.points(8), Pattern::Sobol { seed: 2 }.points(8));
        assert_ne!(Pattern::Sobol { seed: 0 }.points(4)[1], [0.5, 0.5]);
    }

    #[test]
    fn sobols_second_dimension_starts_as_published() {
        // Joe and Kuo's dimension 2, direction numbers m = 1, 3, 5, 15 (v = ½, ¾, ⅝, 15/16),
        // in natural (not Gray-code) order: x(i) is the XOR of v_k over the set bits k of i.
        let x: Vec<f64> = (0..9).map(|i| f64::from(sobol_second(i)) / 2f64.powi(32)).collect();
        assert_eq!(x, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875, 0.9375]);
    }

    #[test]
    fn grid_is_cell_centres() {
        assert_eq!(Pattern::Grid.points(4), vec![[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]);
    }

    #[test]
    fn halton_starts_as_known() {
        let p = Pattern::Halton.points(3);
        assert_eq!(p[0], [0.5, 1.0 / 3.0]);
        assert_eq!(p[1], [0.25, 2.0 / 3.0]);
        assert_eq!(p[2], [0.75, 1.0 / 9.0]);
    }

    #[test]
    fn every_pattern_stays_in_the_unit_square_and_is_reproducible() {
        for pat in [Pattern::Grid, Pattern::Halton, Pattern::R2, Pattern::Random { seed: 3 }, Pattern::Stratified { seed: 3 }] {
            let p = pat.points(1024);
            assert_eq!(p.len(), 1024);
            assert!(p.iter().flatten().all(|c| (0.0..1.0).contains(c)), "{pat:?}");
            assert_eq!(p, pat.points(1024), "{pat:?} is deterministic");
        }
    }

    #[test]
    fn stratified_has_one_point_per_cell() {
        let p = Pattern::Stratified { seed: 9 }.points(16);
        let mut cells: Vec<(u32, u32)> = p.iter().map(|q| ((q[0] * 4.0) as u32, (q[1] * 4.0) as u32)).collect();
        cells.sort();
        cells.dedup();
        assert_eq!(cells.len(), 16);
    }

    #[test]
    fn permuted_index_is_exact_at_huge_indices() {
        // The whole product fits in u128 here (three factors below 2³²), so it is the formula's
        // value computed without any intermediate reduction.
        for n in [u32::MAX as u64, 4_000_037, (1 << 24) + 1] {
            let stride = coprime_stride(n);
            for i in [n - 1, n / 2, u32::MAX as u64 - 1] {
                for k in 0..=2 {
                    let expected = (i as u128 * (stride as u128).pow(k)) % n as u128;
                    assert_eq!(permuted(i, stride, k, n) as u128, expected, "i {i}, stride {stride}, k {k}, n {n}");
                }
            }
        }
        // Where 64-bit `i · stride²` wraps: n = 2²⁴ + 1 subframes, i = n − 1.
        let (n, i) = ((1u64 << 24) + 1, 1u64 << 24);
        let s = coprime_stride(n);
        assert!(i.checked_mul(s).and_then(|v| v.checked_mul(s)).is_none(), "this case overflows 64 bits");
        assert_eq!(permuted(i, s, 2, n), ((i as u128 * s as u128 * s as u128) % n as u128) as u64);
    }

    #[test]
    fn coprime_stride_is_coprime_and_near_n_over_phi() {
        let gcd = |mut a: u64, mut b: u64| {
            while b != 0 {
                (a, b) = (b, a % b);
            }
            a
        };
        for n in [1u64, 2, 3, 16, 64, 1000, 1 << 20, u32::MAX as u64] {
            let s = coprime_stride(n);
            assert_eq!(gcd(s, n), 1, "n {n}");
            assert!(n <= 2 || (s as f64 - n as f64 * 0.618_034).abs() < 64.0, "n {n}: stride {s}");
        }
        // n = 16: 10 is even, so 9; n = 64: 40 → 39.
        assert_eq!((coprime_stride(16), coprime_stride(64)), (9, 39));
        // A coprime stride is a permutation: every point is read once.
        let n = 1000;
        let mut seen: Vec<u64> = (0..n).map(|i| permuted(i, coprime_stride(n), 2, n)).collect();
        seen.sort();
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
    }

    #[test]
    fn disk_map_stays_in_the_disk() {
        for p in Pattern::Halton.points(500) {
            let d = to_disk(p);
            assert!(d[0] * d[0] + d[1] * d[1] <= 1.0 + 1e-6);
        }
        assert_eq!(to_disk([0.5, 0.5]), [0.0, 0.0]);
    }
}
