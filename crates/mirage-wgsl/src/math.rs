//! WGSL's scalar semantics where they differ from Rust's operators or need spelling out.
//! All float work stays in f32, as on the GPU.

/// WGSL `i32(f)`: truncate, saturating at the f32 values nearest the i32 range; NaN gives 0.
pub(crate) fn f32_to_i32(x: f32) -> i32 {
    // 2147483520 is the largest f32 below 2^31 (naga's constant evaluator uses the same bounds).
    x.clamp(-2147483648.0, 2147483520.0) as i32
}

/// WGSL `u32(f)`: truncate, saturating at 0 and the largest f32 below 2^32; NaN gives 0.
pub(crate) fn f32_to_u32(x: f32) -> u32 {
    x.clamp(0.0, 4294967040.0) as u32
}

/// WGSL `e1 / e2` on i32: division by zero and `i32::MIN / -1` yield `e1`.
pub(crate) fn div_i32(a: i32, b: i32) -> i32 {
    a.checked_div(b).unwrap_or(a)
}

/// WGSL `e1 % e2` on i32: the cases where division is undefined yield 0.
pub(crate) fn rem_i32(a: i32, b: i32) -> i32 {
    a.checked_rem(b).unwrap_or(0)
}

pub(crate) fn div_u32(a: u32, b: u32) -> u32 {
    a.checked_div(b).unwrap_or(a)
}

pub(crate) fn rem_u32(a: u32, b: u32) -> u32 {
    a.checked_rem(b).unwrap_or(0)
}

/// WGSL `sign`: 0 for ±0 (Rust's `signum` gives ±1) and for NaN.
pub(crate) fn sign_f32(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// WGSL `fract`: `x - floor(x)`, in [0, 1) (Rust's `fract` keeps the sign).
pub(crate) fn fract(x: f32) -> f32 {
    x - x.floor()
}

/// WGSL `clamp` on floats: `min(max(e, low), high)`; unlike `f32::clamp` it never panics.
pub(crate) fn clamp_f32(e: f32, low: f32, high: f32) -> f32 {
    e.max(low).min(high)
}

pub(crate) fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

pub(crate) fn smoothstep(low: f32, high: f32, x: f32) -> f32 {
    let t = clamp_f32((x - low) / (high - low), 0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

pub(crate) fn step(edge: f32, x: f32) -> f32 {
    if edge <= x { 1.0 } else { 0.0 }
}

pub(crate) fn first_leading_bit_i32(x: i32) -> u32 {
    // The highest bit that differs from the sign bit; -1 for 0 and -1.
    let v = if x < 0 { !x } else { x } as u32;
    if v == 0 {
        u32::MAX
    } else {
        31 - v.leading_zeros()
    }
}

pub(crate) fn first_leading_bit_u32(x: u32) -> u32 {
    if x == 0 {
        u32::MAX
    } else {
        31 - x.leading_zeros()
    }
}

pub(crate) fn first_trailing_bit(x: u32) -> u32 {
    if x == 0 { u32::MAX } else { x.trailing_zeros() }
}

/// Offset and count as WGSL clamps them for extractBits/insertBits.
fn bit_field(offset: u32, count: u32) -> (u32, u32) {
    let o = offset.min(32);
    (o, count.min(32 - o))
}

fn low_mask(count: u32) -> u32 {
    if count >= 32 {
        u32::MAX
    } else {
        (1 << count) - 1
    }
}

pub(crate) fn extract_bits_u32(e: u32, offset: u32, count: u32) -> u32 {
    let (o, c) = bit_field(offset, count);
    if c == 0 { 0 } else { (e >> o) & low_mask(c) }
}

pub(crate) fn extract_bits_i32(e: i32, offset: u32, count: u32) -> i32 {
    let (o, c) = bit_field(offset, count);
    if c == 0 {
        return 0;
    }
    // Move the field to the top, then shift back arithmetically to sign-extend it.
    ((e as u32) << (32 - o - c)) as i32 >> (32 - c)
}

pub(crate) fn insert_bits(e: u32, newbits: u32, offset: u32, count: u32) -> u32 {
    let (o, c) = bit_field(offset, count);
    if c == 0 {
        return e;
    }
    let mask = low_mask(c) << o;
    (e & !mask) | ((newbits << o) & mask)
}

/// `x * 2^e`, exact (f64 holds every f32 times any power of two that matters).
pub(crate) fn ldexp(x: f32, e: i32) -> f32 {
    (x as f64 * 2f64.powi(e.clamp(-400, 400))) as f32
}

/// WGSL `frexp`: `x = fract * 2^exp` with `|fract|` in [0.5, 1); zero, inf and NaN keep exp 0.
pub(crate) fn frexp(x: f32) -> (f32, i32) {
    if x == 0.0 || !x.is_finite() {
        return (x, 0);
    }
    // Every f32, subnormals included, is a normal f64.
    let bits = (x as f64).to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32 - 1022;
    let fract = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (fract as f32, exp)
}

pub(crate) fn determinant(m: &[f32], n: usize) -> f32 {
    let at = |c: usize, r: usize| m[c * n + r];
    match n {
        2 => at(0, 0) * at(1, 1) - at(1, 0) * at(0, 1),
        3 => {
            at(0, 0) * (at(1, 1) * at(2, 2) - at(2, 1) * at(1, 2))
                - at(1, 0) * (at(0, 1) * at(2, 2) - at(2, 1) * at(0, 2))
                + at(2, 0) * (at(0, 1) * at(1, 2) - at(1, 1) * at(0, 2))
        }
        _ => {
            // Laplace expansion along the first column.
            let mut total = 0.0;
            for skip_row in 0..4 {
                let mut minor = [0.0f32; 9];
                let mut k = 0;
                for c in 1..4 {
                    for r in (0..4).filter(|&r| r != skip_row) {
                        minor[k] = at(c, r);
                        k += 1;
                    }
                }
                let sign = if skip_row % 2 == 0 { 1.0 } else { -1.0 };
                total += sign * at(0, skip_row) * determinant(&minor, 3);
            }
            total
        }
    }
}

fn pack_bytes(b: [u32; 4]) -> u32 {
    (b[0] & 0xff) | (b[1] & 0xff) << 8 | (b[2] & 0xff) << 16 | (b[3] & 0xff) << 24
}

/// The packing builtins on the input's words; returns the output's words and their count.
pub(crate) fn pack(op: crate::instr::Packing, v: [u32; 4]) -> ([u32; 4], usize) {
    use crate::instr::Packing as P;
    let f = |i: usize| f32::from_bits(v[i]);
    // WGSL: floor(0.5 + scale * clamp(e, lo, 1)), as a two's complement integer.
    let snorm =
        |i: usize, scale: f32| (0.5 + scale * clamp_f32(f(i), -1.0, 1.0)).floor() as i32 as u32;
    let unorm = |i: usize, scale: f32| (0.5 + scale * clamp_f32(f(i), 0.0, 1.0)).floor() as u32;
    let one = |w: u32| ([w, 0, 0, 0], 1);
    let bytes = |i: usize| (v[0] >> (8 * i)) & 0xff;
    let halves = |i: usize| (v[0] >> (16 * i)) & 0xffff;
    match op {
        P::Pack4x8Snorm => one(pack_bytes([0, 1, 2, 3].map(|i| snorm(i, 127.0)))),
        P::Pack4x8Unorm => one(pack_bytes([0, 1, 2, 3].map(|i| unorm(i, 255.0)))),
        P::Pack2x16Snorm => one((snorm(0, 32767.0) & 0xffff) | snorm(1, 32767.0) << 16),
        P::Pack2x16Unorm => one((unorm(0, 65535.0) & 0xffff) | unorm(1, 65535.0) << 16),
        P::Pack4xI8 | P::Pack4xU8 => one(pack_bytes(v)),
        P::Pack4xI8Clamp => one(pack_bytes(v.map(|x| (x as i32).clamp(-128, 127) as u32))),
        P::Pack4xU8Clamp => one(pack_bytes(v.map(|x| x.min(255)))),
        P::Unpack4x8Snorm => (
            [0, 1, 2, 3].map(|i| (bytes(i) as u8 as i8 as f32 / 127.0).max(-1.0).to_bits()),
            4,
        ),
        P::Unpack4x8Unorm => ([0, 1, 2, 3].map(|i| (bytes(i) as f32 / 255.0).to_bits()), 4),
        P::Unpack2x16Snorm => {
            let h = |i| {
                (halves(i) as u16 as i16 as f32 / 32767.0)
                    .max(-1.0)
                    .to_bits()
            };
            ([h(0), h(1), 0, 0], 2)
        }
        P::Unpack2x16Unorm => {
            let h = |i| (halves(i) as f32 / 65535.0).to_bits();
            ([h(0), h(1), 0, 0], 2)
        }
        P::Unpack4xI8 => ([0, 1, 2, 3].map(|i| bytes(i) as u8 as i8 as i32 as u32), 4),
        P::Unpack4xU8 => ([0, 1, 2, 3].map(bytes), 4),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_saturate() {
        assert_eq!(f32_to_i32(3e9), 2147483520);
        assert_eq!(f32_to_i32(-3e9), i32::MIN);
        assert_eq!(f32_to_i32(f32::NAN), 0);
        assert_eq!(f32_to_i32(-1.7), -1);
        assert_eq!(f32_to_u32(-5.0), 0);
        assert_eq!(f32_to_u32(5e9), 4294967040);
    }

    #[test]
    fn bit_fields() {
        assert_eq!(extract_bits_u32(0b1101_0000, 4, 4), 0b1101);
        assert_eq!(extract_bits_i32(0b1101_0000, 4, 4), -3);
        assert_eq!(extract_bits_i32(-1, 0, 32), -1);
        assert_eq!(extract_bits_u32(0xdead_beef, 40, 8), 0);
        assert_eq!(insert_bits(0xffff_0000, 0xab, 4, 8), 0xffff_0ab0);
        assert_eq!(insert_bits(1, 0x1234_5678, 0, 32), 0x1234_5678);
        assert_eq!(first_leading_bit_i32(-1), u32::MAX);
        assert_eq!(first_leading_bit_i32(-2), 0);
        assert_eq!(first_leading_bit_i32(8), 3);
        assert_eq!(first_trailing_bit(8), 3);
    }

    #[test]
    fn frexp_and_ldexp_round_trip() {
        for x in [1.0f32, 0.75, -3.5, 1e-40, 6.5e37] {
            let (f, e) = frexp(x);
            assert!((0.5..1.0).contains(&f.abs()), "{x}: {f}");
            assert_eq!(ldexp(f, e), x);
        }
    }

    #[test]
    fn determinant_4x4() {
        #[rustfmt::skip]
        let m = [2.0, 0.0, 0.0, 0.0,  1.0, 3.0, 0.0, 0.0,  4.0, 5.0, 1.0, 0.0,  7.0, 8.0, 9.0, 0.5];
        assert_eq!(determinant(&m, 4), 3.0);
    }
}
