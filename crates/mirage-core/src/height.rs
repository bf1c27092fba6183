//! Procedural height fields `b(u, v)` over texture space (u, v in [0, 1], origin top-left, v runs
//! down), each periodic over [0, 1]² (a whole number of repeats, so a sphere's u seam and a tiled
//! plane show no joint), with analytic derivatives. Values in [0, 1].
//!
//! `shaders/height.wgsl` mirrors [`Height::sample`] operation for operation; change both together.
//! Every formula is written in plain left-to-right f32 arithmetic (no fused ops) so the WGSL can
//! copy it exactly.

use std::f32::consts::PI;

/// 1/√2 as its nearest f32, written as the same literal in height.wgsl.
const S: f32 = 0.70710677;
/// Largest repeat or brick count: keeps `repeat · 2^7` cells well inside i32 and f32's integers.
const MAX_REPEAT: u32 = 4096;
const MAX_OCTAVES: u32 = 8;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Height {
    /// `h = sin²(π·r_u·u)·sin²(π·r_v·v)` with `[r_u, r_v] = repeat`: r_u × r_v round bumps, 1 at
    /// their tops, 0 between.
    Bumps { repeat: [u32; 2] },
    /// `count[0] × count[1]` bricks over [0, 1]² (`count[0]` along u); odd rows
    /// (row = `floor(v·count[1])`) are shifted by half a brick along u.
    /// `h = s(dx)·s(dy)`: dx = distance in u (texture units) to the brick's nearest vertical joint,
    /// dy = distance in v to its nearest horizontal joint,
    /// `s(d) = smoothstep(mortar/2, mortar/2 + bevel, d)` (t = clamp((d − e0)/(e1 − e0), 0, 1),
    /// t²(3 − 2t)). mortar and bevel are in texture units.
    Bricks { count: [u32; 2], mortar: f32, bevel: f32 },
    /// Periodic gradient (Perlin) noise with quintic fade `f(t) = t³(t(6t − 15) + 10)`, fBm of
    /// `octaves` octaves: octave k has lattice period `p_k = repeat·2^k` cells over [0, 1] in both
    /// u and v (indices wrapped mod p_k, so it tiles) and amplitude `a_k = 0.5^k`;
    /// `h = 0.5 + 0.5·(Σ_k a_k n_k)/(Σ_k a_k)`. Gradients: one of (±1, 0), (0, ±1), (±s, ±s),
    /// s = 0.70710677, picked by a hash of the corner, the seed and the octave.
    Noise { repeat: u32, octaves: u32, seed: u32 },
}

/// A height and its derivatives ∂h/∂u, ∂h/∂v (per unit of texture coordinate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightSample {
    pub h: f32,
    pub du: f32,
    pub dv: f32,
}

impl HeightSample {
    pub const ZERO: Self = Self { h: 0.0, du: 0.0, dv: 0.0 };
}

impl Height {
    /// The height and its derivatives at (u, v); u and v wrap (each pattern is periodic).
    /// Zeros for non-finite (u, v) or parameters that [`Height::check`] refuses.
    pub fn sample(&self, u: f32, v: f32) -> HeightSample {
        if !(u.is_finite() && v.is_finite()) || self.check().is_err() {
            return HeightSample::ZERO;
        }
        // Wrapped into [0, 1]: a tiny negative can round to 1.0, which every pattern treats as 0
        // (its cell index wraps), so no extra case.
        let (u, v) = (u - u.floor(), v - v.floor());
        match *self {
            Height::Bumps { repeat } => {
                let (hu, gu) = bump(repeat[0], u);
                let (hv, gv) = bump(repeat[1], v);
                HeightSample { h: hu * hv, du: gu * hv, dv: hu * gv }
            }
            Height::Bricks { count, mortar, bevel } => bricks(count, mortar, bevel, u, v),
            Height::Noise { repeat, octaves, seed } => noise(repeat, octaves, seed, u, v),
        }
    }

    /// Why the parameters cannot make a height (for validation messages).
    pub fn check(&self) -> Result<(), String> {
        let repeat_ok = |r: u32| (1..=MAX_REPEAT).contains(&r);
        match *self {
            Height::Bumps { repeat } => {
                if !repeat.iter().all(|&r| repeat_ok(r)) {
                    return Err(format!("bumps: repeat must be 1..={MAX_REPEAT}, got {repeat:?}"));
                }
            }
            Height::Bricks { count, mortar, bevel } => {
                if !count.iter().all(|&c| repeat_ok(c)) {
                    return Err(format!("bricks: count must be 1..={MAX_REPEAT}, got {count:?}"));
                }
                if !(mortar.is_finite() && mortar >= 0.0) {
                    return Err(format!("bricks: mortar must be finite and >= 0, got {mortar}"));
                }
                if !(bevel.is_finite() && bevel > 0.0) {
                    return Err(format!("bricks: bevel must be finite and > 0, got {bevel}"));
                }
                let edge = mortar * 0.5 + bevel;
                if edge <= mortar * 0.5 {
                    return Err(format!("bricks: bevel {bevel} is lost next to mortar {mortar}"));
                }
                // Past half a side the ramps of the two joints overlap and the top is never 1.
                let half = 0.5 / count[0].max(count[1]) as f32;
                if edge > half {
                    return Err(format!(
                        "bricks: mortar/2 + bevel = {edge} exceeds half the smaller brick side {half}"
                    ));
                }
            }
            Height::Noise { repeat, octaves, .. } => {
                if !repeat_ok(repeat) {
                    return Err(format!("noise: repeat must be 1..={MAX_REPEAT}, got {repeat}"));
                }
                if !(1..=MAX_OCTAVES).contains(&octaves) {
                    return Err(format!("noise: octaves must be 1..={MAX_OCTAVES}, got {octaves}"));
                }
            }
        }
        Ok(())
    }

    /// What height.wgsl's `HeightParams` holds: (kind, a, b, c) and (mortar, bevel, 0, 0), kind 0
    /// bumps (a, b = repeat), 1 bricks (a, b = count), 2 noise (a = repeat, b = octaves, c = seed).
    pub fn gpu_words(&self) -> ([u32; 4], [f32; 4]) {
        match *self {
            Height::Bumps { repeat } => ([0, repeat[0], repeat[1], 0], [0.0; 4]),
            Height::Bricks { count, mortar, bevel } => {
                ([1, count[0], count[1], 0], [mortar, bevel, 0.0, 0.0])
            }
            Height::Noise { repeat, octaves, seed } => ([2, repeat, octaves, seed], [0.0; 4]),
        }
    }
}

/// A height file's height at (u, v): its red channel bilinear with repeat (texel centres at
/// +0.5), the derivatives by central differences one texel apart,
/// `(h(u + 1/w) − h(u − 1/w))·w/2` for a map w texels wide (bump.wgsl's `height_image`).
pub fn sample_image(image: &crate::RgbaImage, u: f32, v: f32) -> HeightSample {
    let (w, h) = image.size();
    if w == 0 || h == 0 {
        return HeightSample::ZERO;
    }
    let (w, h) = (w as f32, h as f32);
    let (du, dv) = (1.0 / w, 1.0 / h);
    let b = |u: f32, v: f32| image.bilinear_repeat(u, v)[0];
    HeightSample { h: b(u, v), du: (b(u + du, v) - b(u - du, v)) * (w * 0.5), dv: (b(u, v + dv) - b(u, v - dv)) * (h * 0.5) }
}

/// sin²(π·r·u) and its derivative 2π·r·sin·cos. sin² has period 1 in r·u, so the angle is taken
/// from its fraction: it stays in [0, π), where GPU sin is accurate, however large r is.
fn bump(r: u32, u: f32) -> (f32, f32) {
    let x = u * r as f32;
    let a = PI * (x - x.floor());
    let (s, c) = (a.sin(), a.cos());
    (s * s, 2.0 * PI * r as f32 * s * c)
}

/// The position inside its brick, (fx, fy) in [0, 1)², for wrapped (u, v).
fn brick_cell(count: [u32; 2], u: f32, v: f32) -> (f32, f32) {
    let y = v * count[1] as f32;
    let row_f = y.floor();
    // Wrapped, so v = 1.0 is row 0 (odd counts would otherwise shift it wrongly).
    let row = (row_f as i32).rem_euclid(count[1] as i32);
    let x = u * count[0] as f32 + if row % 2 == 1 { 0.5 } else { 0.0 };
    (x - x.floor(), y - row_f)
}

fn bricks(count: [u32; 2], mortar: f32, bevel: f32, u: f32, v: f32) -> HeightSample {
    let (fx, fy) = brick_cell(count, u, v);
    let e0 = mortar * 0.5;
    let e1 = e0 + bevel;
    let (sx, gx) = smoothstep(e0, e1, fx.min(1.0 - fx) / count[0] as f32);
    let (sy, gy) = smoothstep(e0, e1, fy.min(1.0 - fy) / count[1] as f32);
    // The distance grows with u from the left joint and shrinks towards the right one.
    let gx = if fx < 0.5 { gx } else { -gx };
    let gy = if fy < 0.5 { gy } else { -gy };
    HeightSample { h: sx * sy, du: gx * sy, dv: sx * gy }
}

/// smoothstep(e0, e1, d) and its derivative 6t(1 − t)/(e1 − e0) (0 outside the ramp, as t is
/// clamped to 0 or 1 there).
fn smoothstep(e0: f32, e1: f32, d: f32) -> (f32, f32) {
    let w = e1 - e0;
    let t = ((d - e0) / w).clamp(0.0, 1.0);
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t) / w)
}

fn noise(repeat: u32, octaves: u32, seed: u32, u: f32, v: f32) -> HeightSample {
    let (mut sum, mut sum_u, mut sum_v, mut total, mut amp) = (0.0, 0.0, 0.0, 0.0, 1.0);
    for k in 0..octaves {
        let p = repeat << k;
        let (n, nx, ny) = perlin(p, seed, k, u, v);
        let pf = p as f32;
        sum += amp * n;
        sum_u += amp * (nx * pf);
        sum_v += amp * (ny * pf);
        total += amp;
        amp *= 0.5;
    }
    // total is a sum of powers of two, exact.
    HeightSample {
        h: 0.5 + 0.5 * (sum / total),
        du: 0.5 * (sum_u / total),
        dv: 0.5 * (sum_v / total),
    }
}

/// One octave of period `p` cells: the noise n at (u·p, v·p) and ∂n/∂x, ∂n/∂y (per cell).
fn perlin(p: u32, seed: u32, octave: u32, u: f32, v: f32) -> (f32, f32, f32) {
    let (x, y) = (u * p as f32, v * p as f32);
    let (xf, yf) = (x.floor(), y.floor());
    let (tx, ty) = (x - xf, y - yf);
    let n = p as i32;
    let (i0, j0) = (xf as i32, yf as i32);
    let (i1, j1) = ((i0 + 1).rem_euclid(n), (j0 + 1).rem_euclid(n));
    let (i0, j0) = (i0.rem_euclid(n), j0.rem_euclid(n));
    let g00 = gradient(i0, j0, seed, octave);
    let g10 = gradient(i1, j0, seed, octave);
    let g01 = gradient(i0, j1, seed, octave);
    let g11 = gradient(i1, j1, seed, octave);
    let va = g00[0] * tx + g00[1] * ty;
    let vb = g10[0] * (tx - 1.0) + g10[1] * ty;
    let vc = g01[0] * tx + g01[1] * (ty - 1.0);
    let vd = g11[0] * (tx - 1.0) + g11[1] * (ty - 1.0);
    let (a, b) = (fade(tx), fade(ty));
    let (da, db) = (fade_derivative(tx), fade_derivative(ty));
    let k1 = vb - va;
    let k2 = vc - va;
    let k3 = va - vb - vc + vd;
    let ab = a * b;
    let value = va + a * k1 + b * k2 + ab * k3;
    // d(va)/dx = g00.x, d(vb)/dx = g10.x, …; the fade's own derivative multiplies what a (or b)
    // multiplies.
    let dx = g00[0]
        + a * (g10[0] - g00[0])
        + b * (g01[0] - g00[0])
        + ab * (g00[0] - g10[0] - g01[0] + g11[0])
        + da * (k1 + b * k3);
    let dy = g00[1]
        + a * (g10[1] - g00[1])
        + b * (g01[1] - g00[1])
        + ab * (g00[1] - g10[1] - g01[1] + g11[1])
        + db * (k2 + a * k3);
    (value, dx, dy)
}

/// t³(t(6t − 15) + 10).
fn fade(t: f32) -> f32 {
    t * t * t * (t * (6.0 * t - 15.0) + 10.0)
}

/// 30t²(t − 1)², as 30·(t(t − 1))².
fn fade_derivative(t: f32) -> f32 {
    let w = t * (t - 1.0);
    30.0 * (w * w)
}

/// The gradient at wrapped lattice corner (i, j): one of 8 directions by a hash of the corner, the
/// seed and the octave (the octave term is 0 for octave 0, and keeps octaves from repeating each
/// other's gradients near the origin, where their lattices share indices).
fn gradient(i: i32, j: i32, seed: u32, octave: u32) -> [f32; 2] {
    let mut h = (i as u32).wrapping_mul(0x8da6_b343)
        ^ (j as u32).wrapping_mul(0xd816_3841)
        ^ seed.wrapping_mul(0xcb1a_b31f)
        ^ octave.wrapping_mul(0x27d4_eb2f);
    // murmur3's fmix32: every input bit reaches the low three.
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^= h >> 16;
    match h & 7 {
        0 => [1.0, 0.0],
        1 => [-1.0, 0.0],
        2 => [0.0, 1.0],
        3 => [0.0, -1.0],
        4 => [S, S],
        5 => [-S, S],
        6 => [S, -S],
        _ => [-S, -S],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variants() -> Vec<Height> {
        vec![
            Height::Bumps { repeat: [1, 1] },
            Height::Bumps { repeat: [3, 5] },
            Height::Bumps { repeat: [8, 2] },
            Height::Bricks { count: [4, 8], mortar: 0.02, bevel: 0.02 },
            Height::Bricks { count: [3, 5], mortar: 0.0, bevel: 0.08 },
            Height::Bricks { count: [5, 2], mortar: 0.01, bevel: 0.09 },
            Height::Noise { repeat: 1, octaves: 1, seed: 0 },
            Height::Noise { repeat: 4, octaves: 4, seed: 7 },
            Height::Noise { repeat: 2, octaves: 6, seed: 123_456 },
        ]
    }

    /// Points of an n × m grid offset from the lattice lines, in [0, 1)².
    fn grid(n: u32, m: u32) -> impl Iterator<Item = (f32, f32)> {
        (0..n).flat_map(move |i| {
            (0..m).map(move |j| ((i as f32 + 0.37) / n as f32, (j as f32 + 0.61) / m as f32))
        })
    }

    /// True within `margin` of a brick kink along one axis: a joint, a ramp end, the centre line.
    fn near_brick_kink(f: f32, count: u32, mortar: f32, bevel: f32, margin: f32) -> bool {
        let d = f.min(1.0 - f) / count as f32;
        let e0 = mortar * 0.5;
        [0.0, e0, e0 + bevel, 0.5 / count as f32].iter().any(|&k| (d - k).abs() < margin)
    }

    #[test]
    fn derivatives_match_central_differences() {
        for height in variants() {
            // Noise's finest octave (64 cells) would take e = 1e-3 across 0.064 of a cell, where
            // its third derivative makes the difference err by ~1e-2 of the scale; a quarter of
            // the step keeps e·p ≤ 0.016 (the rounding of h over 2e is still ≤ 2e-4 of it).
            let e = if matches!(height, Height::Noise { .. }) { 2.5e-4_f32 } else { 1e-3 };
            let (mut worst, mut scale) = (0.0_f32, 0.0_f32);
            for (u, v) in grid(97, 89) {
                if let Height::Bricks { count, mortar, bevel } = height {
                    let (fx, fy) = brick_cell(count, u, v);
                    // 2e: the stencil reaches e, and a row change moves the vertical joints.
                    if near_brick_kink(fx, count[0], mortar, bevel, 2.0 * e)
                        || near_brick_kink(fy, count[1], mortar, bevel, 2.0 * e)
                    {
                        continue;
                    }
                }
                let s = height.sample(u, v);
                // The true step (u ± e rounds), exact in f32 by Sterbenz.
                let (up, um, vp, vm) = (u + e, u - e, v + e, v - e);
                let fd_u = (height.sample(up, v).h - height.sample(um, v).h) / (up - um);
                let fd_v = (height.sample(u, vp).h - height.sample(u, vm).h) / (vp - vm);
                worst = worst.max((fd_u - s.du).abs()).max((fd_v - s.dv).abs());
                scale = scale.max(s.du.abs()).max(s.dv.abs());
            }
            let rel = worst / scale;
            eprintln!(
                "{height:?}: worst |fd - analytic| = {worst:e}, scale {scale}, relative {rel:e}"
            );
            // Central differences err by e²/6·h''' plus the rounding of h over 2e. Bumps r = 8:
            // (2π·8)³/2·e²/6 ≈ 1e-2 of a scale of 25; bricks 4 × 8: the ramp's |s'''| = 12/w³
            // (w = 0.02) gives 0.25 of 75; noise: ~5e-7 of rounding in h over 2e = 5e-4.
            // Measured worst relative: bumps 4.2e-4, bricks 3.3e-3, noise 1.9e-3.
            assert!(rel < 1e-2, "{height:?}: relative error {rel:e}");
        }
    }

    #[test]
    fn periodic_over_the_unit_square() {
        for height in variants() {
            let mut scale = 1.0_f32;
            let mut worst = [0.0_f32; 3];
            for (u, v) in grid(41, 37) {
                let s = height.sample(u, v);
                scale = scale.max(s.du.abs()).max(s.dv.abs());
                for (su, sv) in [(u + 1.0, v), (u, v + 1.0), (u - 1.0, v), (u + 1.0, v - 1.0)] {
                    let t = height.sample(su, sv);
                    worst[0] = worst[0].max((t.h - s.h).abs());
                    worst[1] = worst[1].max((t.du - s.du).abs());
                    worst[2] = worst[2].max((t.dv - s.dv).abs());
                }
            }
            eprintln!(
                "{height:?}: periodicity worst h {:e}, du {:e}, dv {:e} (scale {scale})",
                worst[0], worst[1], worst[2]
            );
            // u + 1 rounds u by up to 6e-8: h moves by |h_u|·δ (bricks: 75·6e-8), the derivatives
            // by |h_uu|·δ. Measured worst: h 4.5e-6, derivatives 1.1e-5 of their scale (bricks).
            assert!(worst[0] < 1e-5, "{height:?}: h differs by {:e}", worst[0]);
            assert!(worst[1].max(worst[2]) < 1e-4 * scale, "{height:?}: derivatives differ");
        }
    }

    #[test]
    fn heights_stay_in_range() {
        for height in variants() {
            for (u, v) in grid(257, 251) {
                let s = height.sample(u, v);
                assert!((0.0..=1.0).contains(&s.h), "{height:?} at ({u}, {v}): {s:?}");
                assert!(s.du.is_finite() && s.dv.is_finite(), "{height:?} at ({u}, {v}): {s:?}");
            }
        }
    }

    #[test]
    fn bricks_peak_at_centres_and_vanish_on_joints() {
        let bricks = Height::Bricks { count: [4, 8], mortar: 0.02, bevel: 0.02 };
        let (bu, bv) = (1.0 / 4.0, 1.0 / 8.0);
        // Row 0: a brick centre, then its vertical and horizontal joints.
        assert_eq!(bricks.sample(0.5 * bu, 0.5 * bv).h, 1.0);
        assert_eq!(bricks.sample(bu, 0.5 * bv).h, 0.0);
        assert_eq!(bricks.sample(0.5 * bu, 0.0).h, 0.0);
        // Row 1 is shifted by half a brick: a centre on row 0's joint and a joint on its centre.
        assert_eq!(bricks.sample(bu, 1.5 * bv).h, 1.0);
        assert_eq!(bricks.sample(0.5 * bu, 1.5 * bv).h, 0.0);
        let flat = bricks.sample(0.5 * bu, 0.5 * bv);
        assert_eq!((flat.du, flat.dv), (0.0, 0.0));
    }

    #[test]
    fn bumps_peak_at_their_tops() {
        let bumps = Height::Bumps { repeat: [3, 5] };
        let top = bumps.sample(0.5 / 3.0, 0.5 / 5.0);
        assert!((top.h - 1.0).abs() < 1e-6, "{top:?}");
        assert!(top.du.abs() < 1e-4 && top.dv.abs() < 1e-4, "{top:?}");
        assert_eq!(bumps.sample(0.0, 0.3).h, 0.0);
    }

    #[test]
    fn non_finite_input_gives_zeros() {
        for height in variants() {
            for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                assert_eq!(height.sample(x, 0.3), HeightSample::ZERO);
                assert_eq!(height.sample(0.3, x), HeightSample::ZERO);
            }
        }
    }

    #[test]
    fn check_refuses_each_bad_parameter() {
        for height in variants() {
            assert_eq!(height.check(), Ok(()), "{height:?}");
        }
        let bricks = |count, mortar, bevel| Height::Bricks { count, mortar, bevel };
        let bad = [
            Height::Bumps { repeat: [0, 1] },
            Height::Bumps { repeat: [1, 4097] },
            bricks([0, 4], 0.01, 0.01),
            bricks([4, 4097], 0.0, 1e-5),
            bricks([4, 4], -0.01, 0.01),
            bricks([4, 4], 0.01, 0.0),
            bricks([4, 4], 0.01, -0.01),
            bricks([4, 4], f32::NAN, 0.01),
            // A bevel lost in rounding next to the mortar: the ramp would divide by 0.
            bricks([4, 4], 0.1, 1e-12),
            bricks([4, 4], 0.01, f32::INFINITY),
            // Half of the smaller side (v: 1/16) is 0.0625 < 0.01 + 0.06.
            bricks([4, 8], 0.02, 0.06),
            bricks([8, 4], 0.02, 0.06),
            Height::Noise { repeat: 0, octaves: 1, seed: 0 },
            Height::Noise { repeat: 4097, octaves: 1, seed: 0 },
            Height::Noise { repeat: 4, octaves: 0, seed: 0 },
            Height::Noise { repeat: 4, octaves: 9, seed: 0 },
        ];
        for height in bad {
            assert!(height.check().is_err(), "{height:?} passed");
            assert_eq!(height.sample(0.3, 0.4), HeightSample::ZERO, "{height:?}");
        }
        assert!(bricks([4, 8], 0.0, 0.0625).check().is_ok(), "exactly half a side is allowed");
    }

    #[test]
    fn gpu_words_hold_the_parameters() {
        let b = Height::Bricks { count: [4, 8], mortar: 0.02, bevel: 0.03 };
        assert_eq!(b.gpu_words(), ([1, 4, 8, 0], [0.02, 0.03, 0.0, 0.0]));
        let n = Height::Noise { repeat: 3, octaves: 5, seed: 9 };
        assert_eq!(n.gpu_words(), ([2, 3, 5, 9], [0.0; 4]));
        assert_eq!(Height::Bumps { repeat: [2, 7] }.gpu_words(), ([0, 2, 7, 0], [0.0; 4]));
    }

    #[test]
    fn a_height_file_is_differentiated_one_texel_apart() {
        // A ramp h = x / 8 across 8 texels (repeating): 1/8 per texel, slope 1 per unit of u, inside
        // the ramp; across the wrap from 7/8 back to 0 the central difference sees the jump.
        let pixels = (0..8 * 4).map(|i| [(i % 8) as f32 / 8.0, 0.0, 0.0, 1.0]).collect();
        let image = crate::RgbaImage::from_pixels(8, 4, pixels).unwrap();
        let s = sample_image(&image, 0.5 / 8.0 + 3.0 / 8.0, 0.3);
        assert_eq!((s.h, s.du, s.dv), (3.0 / 8.0, 1.0, 0.0));
        let wrap = sample_image(&image, 0.5 / 8.0, 0.3);
        assert!(wrap.du < 0.0, "the wrap's jump: {wrap:?}");
        assert_eq!(sample_image(&crate::RgbaImage::filled(0, 0, [0.0; 4]), 0.5, 0.5), HeightSample::ZERO);
    }
}
