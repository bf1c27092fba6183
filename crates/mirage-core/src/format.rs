//! Pixel formats a resource can be declared with, and the rounding each implies.
//!
//! Precision and channel count are properties of the graph, not of the backend: both backends
//! store a resource in its declared format (a GPU texture of that format; on the CPU a
//! [`StoredImage`](crate::StoredImage) in the same layout), so both round it the same way.
//!
//! A format with fewer than four channels keeps the first ones; the others read back as a GPU
//! sampler returns them: green and blue 0, alpha 1.

use crate::Rgba;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PixelFormat {
    Rgba32Float,
    Rgba16Float,
    Rgba8Unorm,
    R32Float,
    Rg32Float,
    Rg16Float,
    R16Float,
    R8Unorm,
}

/// How one channel of a format is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    F32,
    F16,
    /// 8-bit unsigned normalised: [0, 1] in steps of 1/255.
    Unorm8,
}

impl PixelFormat {
    pub const ALL: [PixelFormat; 8] = [
        PixelFormat::Rgba32Float,
        PixelFormat::Rgba16Float,
        PixelFormat::Rgba8Unorm,
        PixelFormat::R32Float,
        PixelFormat::Rg32Float,
        PixelFormat::Rg16Float,
        PixelFormat::R16Float,
        PixelFormat::R8Unorm,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PixelFormat::Rgba32Float => "Rgba32Float",
            PixelFormat::Rgba16Float => "Rgba16Float",
            PixelFormat::Rgba8Unorm => "Rgba8Unorm",
            PixelFormat::R32Float => "R32Float",
            PixelFormat::Rg32Float => "Rg32Float",
            PixelFormat::Rg16Float => "Rg16Float",
            PixelFormat::R16Float => "R16Float",
            PixelFormat::R8Unorm => "R8Unorm",
        }
    }

    /// Channels stored: 1 (r), 2 (r, g) or 4 (r, g, b, a).
    pub fn channels(self) -> usize {
        match self {
            PixelFormat::Rgba32Float | PixelFormat::Rgba16Float | PixelFormat::Rgba8Unorm => 4,
            PixelFormat::Rg32Float | PixelFormat::Rg16Float => 2,
            PixelFormat::R32Float | PixelFormat::R16Float | PixelFormat::R8Unorm => 1,
        }
    }

    pub fn precision(self) -> Precision {
        match self {
            PixelFormat::Rgba32Float | PixelFormat::R32Float | PixelFormat::Rg32Float => Precision::F32,
            PixelFormat::Rgba16Float | PixelFormat::Rg16Float | PixelFormat::R16Float => Precision::F16,
            PixelFormat::Rgba8Unorm | PixelFormat::R8Unorm => Precision::Unorm8,
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    pub fn bytes_per_pixel(self) -> u64 {
        let channel = match self.precision() {
            Precision::F32 => 4,
            Precision::F16 => 2,
            Precision::Unorm8 => 1,
        };
        channel * self.channels() as u64
    }

    /// Rounds one pixel to what this format can hold (round to nearest, as GPUs store).
    #[inline]
    pub fn quantize_pixel(self, p: Rgba) -> Rgba {
        let rounded = match self.precision() {
            Precision::F32 => p,
            Precision::F16 => p.map(|c| half::f16::from_f32(c).to_f32()),
            Precision::Unorm8 => p.map(unorm8),
        };
        widen(self.channels(), rounded)
    }

    /// Rounds a row of pixels in place; a no-op for Rgba32Float.
    pub fn quantize(self, pixels: &mut [Rgba]) {
        match self {
            PixelFormat::Rgba32Float => {}
            PixelFormat::Rgba16Float => round_to_f16(pixels.as_flattened_mut()),
            // Channel by channel over the slice: the whole loop vectorises.
            PixelFormat::Rgba8Unorm => {
                for c in pixels.as_flattened_mut() {
                    *c = unorm8(*c);
                }
            }
            _ => {
                for p in pixels {
                    *p = self.quantize_pixel(*p);
                }
            }
        }
    }
}

/// The first `channels` channels of `p`; the others as a sampler reads a format without them
/// (green and blue 0, alpha 1).
#[inline]
pub fn widen(channels: usize, p: Rgba) -> Rgba {
    const MISSING: Rgba = [0.0, 0.0, 0.0, 1.0];
    std::array::from_fn(|i| if i < channels { p[i] } else { MISSING[i] })
}

/// The 8-bit code of a UNORM channel: [`unorm8`] is this code over 255.
#[inline]
pub fn unorm8_code(c: f32) -> u8 {
    // `max` returns the number when one operand is NaN: NaN stores 0.
    let c = c.max(0.0).min(1.0);
    // Round to nearest, ties to even: adding 2²³ leaves no fraction bits (the addition itself
    // rounds to even), and the integer, at most 255, is then the low bits of the mantissa. No
    // float-to-int conversion (Rust's saturates, lane by lane): it vectorises.
    const SHIFT: f32 = 8_388_608.0;
    (c * 255.0 + SHIFT).to_bits() as u8
}

/// [`unorm8_code`] of every channel of `channels` into `codes` (as far as both go), a whole
/// slice at a time (with AVX2 where the CPU has it): the same rounding.
pub fn unorm8_codes_into(channels: &[f32], codes: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { unorm8_codes_into_avx2(channels, codes) };
    }
    unorm8_codes_into_portable(channels, codes);
}

/// Thirty-two channels a step: [`unorm8_code`]'s operations lane by lane (`max_ps` and `min_ps`
/// give their second operand for NaN, as `max` and `min` give the number), then the low byte of
/// each lane packed in order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn unorm8_codes_into_avx2(channels: &[f32], codes: &mut [u8]) {
    use std::arch::x86_64::*;
    let n = channels.len().min(codes.len());
    let (channels, codes) = (&channels[..n], &mut codes[..n]);
    let mut ins = channels.chunks_exact(32);
    let mut outs = codes.chunks_exact_mut(32);
    let (zero, one, scale, shift, low) = (_mm256_set1_ps(0.0), _mm256_set1_ps(1.0), _mm256_set1_ps(255.0), _mm256_set1_ps(8_388_608.0), _mm256_set1_epi32(0xff));
    // packus works within each 128-bit half: the bytes come out as dwords 0, 4, 1, 5, … of the
    // order wanted.
    let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for (input, output) in (&mut ins).zip(&mut outs) {
        // SAFETY: 32 f32s read and 32 bytes written, unaligned, within the chunks.
        unsafe {
            let code = |k: usize| {
                let c = _mm256_min_ps(_mm256_max_ps(_mm256_loadu_ps(input.as_ptr().add(8 * k)), zero), one);
                _mm256_and_si256(_mm256_castps_si256(_mm256_add_ps(_mm256_mul_ps(c, scale), shift)), low)
            };
            let words = (_mm256_packus_epi32(code(0), code(1)), _mm256_packus_epi32(code(2), code(3)));
            let bytes = _mm256_permutevar8x32_epi32(_mm256_packus_epi16(words.0, words.1), order);
            _mm256_storeu_si256(output.as_mut_ptr().cast(), bytes);
        }
    }
    unorm8_codes_into_portable(ins.remainder(), outs.into_remainder());
}

#[inline(always)]
fn unorm8_codes_into_portable(channels: &[f32], codes: &mut [u8]) {
    for (code, &c) in codes.iter_mut().zip(channels) {
        *code = unorm8_code(c);
    }
}

/// The value of each code of `codes` into `values` (as far as both go): [`UNORM8`]'s, computed
/// as its entries are (the code over 255, a correctly rounded division), so that it vectorises
/// (with AVX2 where the CPU has it).
pub fn unorm8_values_into(codes: &[u8], values: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { unorm8_values_into_avx2(codes, values) };
    }
    unorm8_values_into_portable(codes, values);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn unorm8_values_into_avx2(codes: &[u8], values: &mut [f32]) {
    unorm8_values_into_portable(codes, values);
}

#[inline(always)]
fn unorm8_values_into_portable(codes: &[u8], values: &mut [f32]) {
    for (v, &code) in values.iter_mut().zip(codes) {
        *v = f32::from(code) / 255.0;
    }
}

/// The value of each 8-bit code, `code / 255` in f32: how stored 8-bit texels widen (a lookup
/// from a byte), the quotients [`unorm8`] divides.
pub static UNORM8: [f32; 256] = {
    let mut table = [0.0; 256];
    let mut code = 0;
    while code < 256 {
        table[code] = code as f32 / 255.0;
        code += 1;
    }
    table
};

/// Rounds each value to the nearest f16 (ties to even, as `half::f16::from_f32`): eight at a
/// time in registers with F16C where the CPU has it, else through half's slice conversions.
fn round_to_f16(values: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("f16c") && std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has F16C and AVX, checked just above.
        return unsafe { round_to_f16_f16c(values) };
    }
    round_to_f16_portable(values);
}

fn round_to_f16_portable(values: &mut [f32]) {
    use half::slice::HalfFloatSliceExt;
    let mut halves = [half::f16::ZERO; 256];
    for chunk in values.chunks_mut(256) {
        let halves = &mut halves[..chunk.len()];
        halves.convert_from_f32_slice(chunk);
        halves.convert_to_f32_slice(chunk);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "f16c,avx")]
fn round_to_f16_f16c(values: &mut [f32]) {
    use std::arch::x86_64::{_MM_FROUND_TO_NEAREST_INT, _mm256_cvtph_ps, _mm256_cvtps_ph, _mm256_loadu_ps, _mm256_storeu_ps};
    let mut chunks = values.chunks_exact_mut(8);
    for chunk in &mut chunks {
        // SAFETY: the chunk holds eight f32s; unaligned loads and stores.
        unsafe {
            let rounded = _mm256_cvtph_ps(_mm256_cvtps_ph::<_MM_FROUND_TO_NEAREST_INT>(_mm256_loadu_ps(chunk.as_ptr())));
            _mm256_storeu_ps(chunk.as_mut_ptr(), rounded);
        }
    }
    round_to_f16_portable(chunks.into_remainder());
}

/// The value an 8-bit UNORM channel stores: clamped, rounded to the nearest 1/255, ties to
/// even (the float-to-UNORM rule of D3D and of lavapipe: 0.3 · 255 = 76.5 stores 76).
/// The code divided by 255 rather than looked up in [`UNORM8`] (the same quotients): a
/// division vectorises, a lookup does not.
#[inline]
pub fn unorm8(c: f32) -> f32 {
    f32::from(unorm8_code(c)) / 255.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_values_of_whole_slices_are_those_of_one_channel_at_a_time() {
        // Every code, at every offset of a slice (the vector body and its tails).
        let codes: Vec<u8> = (0..=255u8).chain(0..=255).rev().collect();
        for start in 0..9 {
            let mut values = vec![f32::NAN; codes.len() - start];
            unorm8_values_into(&codes[start..], &mut values);
            assert!(values.iter().zip(&codes[start..]).all(|(v, &c)| v.to_bits() == UNORM8[c as usize].to_bits()));
        }
        let channels: Vec<f32> = (0..2000).map(|i| (i as f32 - 300.0) / 1300.0).chain([f32::NAN, -0.0, f32::INFINITY, f32::NEG_INFINITY, 0.5 / 255.0, 1.5 / 255.0]).collect();
        for start in 0..9 {
            let mut out = vec![7u8; channels.len() - start];
            unorm8_codes_into(&channels[start..], &mut out);
            assert!(out.iter().zip(&channels[start..]).all(|(&o, &c)| o == unorm8_code(c)));
        }
    }

    #[test]
    fn unorm8_rounds_to_nearest_and_clamps() {
        assert_eq!(unorm8(0.5), 128.0 / 255.0);
        assert_eq!(unorm8(0.3), 76.0 / 255.0, "76.5 is a tie: to even");
        assert_eq!(unorm8(0.31), 79.0 / 255.0);
        assert_eq!(unorm8(-1.0), 0.0);
        assert_eq!(unorm8(7.0), 1.0);
        assert_eq!(unorm8(f32::NAN), 0.0);
    }

    #[test]
    fn unorm8_code_is_round_ties_even() {
        // Every f32 within 64 ulps of each tie and each code, and a dense sweep of [0, 1].
        let check = |c: f32| assert_eq!(unorm8_code(c), (c.clamp(0.0, 1.0) * 255.0).round_ties_even() as u8, "{c}");
        for k in 0..=255u32 {
            for centre in [k as f32 / 255.0, (k as f32 + 0.5) / 255.0] {
                let mut c = centre;
                for _ in 0..64 {
                    check(c);
                    check(f32::from_bits(centre.to_bits().saturating_sub(c.to_bits() - centre.to_bits())));
                    c = f32::from_bits(c.to_bits() + 1);
                }
            }
        }
        for i in 0..=1_000_000u32 {
            check(i as f32 / 1_000_000.0);
        }
        // A slice at a time: the same codes, NaN and infinities included.
        let channels: Vec<f32> = (0..=400_000u32)
            .flat_map(|i| {
                let c = i as f32 / 200_000.0 - 0.5;
                [c, 1.0 - c, c * 0.37, f32::from_bits(i.wrapping_mul(2_654_435_761))]
            })
            .chain([f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, f32::MAX, f32::MIN_POSITIVE])
            .collect();
        let mut codes = vec![0u8; channels.len()];
        unorm8_codes_into(&channels, &mut codes);
        for (&c, &code) in channels.iter().zip(&codes) {
            assert_eq!(code, unorm8_code(c), "{c}");
        }
    }

    #[test]
    fn quantizing_a_row_is_quantizing_each_pixel() {
        // Every format's row path (vectorised where it has one) against the per-pixel rule,
        // over ties, edges, NaN and infinities.
        let pixels: Vec<Rgba> = (0..20_001u32)
            .map(|i| {
                let c = i as f32 / 10_000.0 - 0.5;
                [c, (i as f32 + 0.5) / 255.0, f32::from_bits(i.wrapping_mul(2_654_435_761)), [f32::NAN, f32::INFINITY, -1e30, 65520.0][i as usize % 4]]
            })
            .collect();
        for format in PixelFormat::ALL {
            let mut row = pixels.clone();
            format.quantize(&mut row);
            for (q, p) in row.iter().zip(&pixels) {
                let want = format.quantize_pixel(*p);
                assert!(q.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())), "{format:?} {p:?}: {q:?} != {want:?}");
            }
        }
    }

    #[test]
    fn a_stored_8_bit_value_rounds_to_itself_and_to_its_code() {
        // Widened texels need no rounding again (a pass may copy an 8-bit input unrounded).
        for code in 0..=255u8 {
            let v = UNORM8[code as usize];
            assert_eq!((unorm8_code(v), unorm8(v).to_bits()), (code, v.to_bits()), "code {code}");
        }
    }

    #[test]
    fn unorm8_ties_go_to_even_codes() {
        // c · 255 exactly k + 0.5 in f32 (k/255 + 0.5/255 rounds to it): ties to the even code.
        for (k, want) in [(0u32, 0u32), (1, 2), (2, 2), (127, 128), (128, 128), (253, 254), (254, 254)] {
            let c = (k as f32 + 0.5) / 255.0;
            assert_eq!(c * 255.0, k as f32 + 0.5, "the test needs an exact tie at {k}.5");
            assert_eq!(unorm8(c), want as f32 / 255.0, "{k}.5 rounds to even {want}");
        }
        // Just off a tie rounds to the nearer code.
        assert_eq!(unorm8(0.5 + 1e-4), 128.0 / 255.0);
        assert_eq!(unorm8(0.7), 178.0 / 255.0, "0.7 · 255 = 178.5 in f32: to even");
    }

    #[test]
    fn f16_rounds_to_nearest_even() {
        let h = |c: f32| PixelFormat::Rgba16Float.quantize_pixel([c, 0.0, 0.0, 1.0])[0];
        // Steps of 2⁻¹⁰ on [1, 2): 1 + 2⁻¹¹ is a tie between 1 (even) and 1 + 2⁻¹⁰ (odd).
        assert_eq!(h(1.0 + 2f32.powi(-11)), 1.0);
        assert_eq!(h(1.0 + 3.0 * 2f32.powi(-11)), 1.0 + 2f32.powi(-9), "tie between odd 1 and even 2 steps");
        assert_eq!(h(1.0 + 2f32.powi(-11) + 2f32.powi(-20)), 1.0 + 2f32.powi(-10), "above the tie");
        // 0.1 is 0x2E66 = 0.0999755859375 (the nearer of 0x2E66 and 0x2E67 = 0.10009765625).
        assert_eq!(h(0.1), 0.099_975_585_937_5);
        // Subnormals: steps of 2⁻²⁴; 2⁻²⁵ is a tie between 0 and 2⁻²⁴, so it goes to 0.
        assert_eq!(h(2f32.powi(-25)), 0.0);
        assert_eq!(h(3.0 * 2f32.powi(-25)), 2f32.powi(-23));
        // The largest finite half is 65504; up to 65520 (half a step of 32 above it) it holds.
        assert_eq!(h(65504.0), 65504.0);
        assert_eq!(h(65519.0), 65504.0);
        assert_eq!(h(65520.0), f32::INFINITY);
        assert_eq!(h(-1.0 - 2f32.powi(-11)), -1.0, "symmetric for negatives");
    }

    #[test]
    fn names_round_trip() {
        for f in PixelFormat::ALL {
            assert_eq!(PixelFormat::from_name(f.name()), Some(f));
        }
    }
}
