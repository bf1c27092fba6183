//! `floor` without a libm call: x86-64's baseline (SSE2) has no rounding instruction, so
//! `f32::floor` calls `floorf`, and texture lookups floor two coordinates per sample.

/// ⌊x⌋, bit for bit as [`f32::floor`] (−0 stays −0; NaN and ±∞ are their own floor).
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    // From 2^23 on every f32 is an integer; ±0, ±∞ and NaN are their own floor too.
    if !(x.abs() < 8_388_608.0) || x == 0.0 {
        return x;
    }
    // Truncation toward zero, exact in this range, is the floor but for negative non-integers.
    let t = x as i32 as f32;
    if t > x { t - 1.0 } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_is_f32_floor_bit_for_bit() {
        let special = [0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, -1e-45, 8_388_607.5, -8_388_607.5, 8_388_608.0, -8_388_608.0, 16_777_217.0, f32::MAX, f32::MIN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, -f32::NAN];
        // And a stride through every f32 bit pattern, both signs.
        let stride = (0..u32::MAX).step_by(4099).map(f32::from_bits);
        for x in special.into_iter().chain(stride) {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e}) = {} against {}", floor(x), x.floor());
        }
    }
}
