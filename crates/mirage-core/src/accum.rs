//! The accumulation buffer (glAccum): a high-precision buffer written and read with a scale
//! factor. Each operation works on one pixel; both backends apply them per texel.

use crate::Rgba;

/// glAccum's operations, with their value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AccumOp {
    /// acc += value · C
    Accum(f32),
    /// acc = value · C
    Load(f32),
    /// out = value · acc
    Return(f32),
    /// acc *= value
    Mult(f32),
    /// acc += value
    Add(f32),
}

/// Applies a buffer-changing op (all but `Return`) to one accumulator pixel.
#[inline]
pub fn apply(op: AccumOp, acc: Rgba, c: Rgba) -> Rgba {
    std::array::from_fn(|i| apply_channel(op, acc[i], c[i]))
}

/// Each op on one channel of the accumulator and of the colour.
#[inline(always)]
fn apply_channel(op: AccumOp, acc: f32, c: f32) -> f32 {
    match op {
        AccumOp::Accum(v) => acc + v * c,
        AccumOp::Load(v) => v * c,
        AccumOp::Mult(v) => v * acc,
        AccumOp::Add(v) => acc + v,
        AccumOp::Return(_) => acc,
    }
}

/// [`apply`] to a row of accumulator pixels and their colours (as far as both go), the op
/// decided once for the row rather than per pixel, so that each loop is plain arithmetic over
/// the channels (it vectorises; with AVX where the CPU has it, eight channels at a time).
pub fn apply_row(op: AccumOp, acc: &mut [Rgba], c: &[Rgba]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above.
        return unsafe { apply_row_avx(op, acc, c) };
    }
    apply_row_portable(op, acc, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn apply_row_avx(op: AccumOp, acc: &mut [Rgba], c: &[Rgba]) {
    apply_row_portable(op, acc, c)
}

#[inline(always)]
fn apply_row_portable(op: AccumOp, acc: &mut [Rgba], c: &[Rgba]) {
    #[inline(always)]
    fn each(acc: &mut [f32], c: &[f32], f: impl Fn(f32, f32) -> f32) {
        for (a, c) in acc.iter_mut().zip(c) {
            *a = f(*a, *c);
        }
    }
    let n = acc.len().min(c.len());
    let (acc, c) = (acc[..n].as_flattened_mut(), c[..n].as_flattened());
    match op {
        AccumOp::Accum(v) => each(acc, c, |a, c| apply_channel(AccumOp::Accum(v), a, c)),
        AccumOp::Load(v) => each(acc, c, |a, c| apply_channel(AccumOp::Load(v), a, c)),
        AccumOp::Mult(v) => each(acc, c, |a, c| apply_channel(AccumOp::Mult(v), a, c)),
        AccumOp::Add(v) => each(acc, c, |a, c| apply_channel(AccumOp::Add(v), a, c)),
        AccumOp::Return(_) => {}
    }
}

/// `Return`: what the buffer gives back.
#[inline]
pub fn read(acc: Rgba, value: f32) -> Rgba {
    acc.map(|x| value * x)
}

/// Kahan-compensated `acc += v · c`: `comp` carries the low-order bits that f32 loses, so
/// thousands of subframes sum as if in higher precision.
#[inline]
pub fn accum_kahan(acc: &mut Rgba, comp: &mut Rgba, v: f32, c: Rgba) {
    for i in 0..4 {
        let y = v * c[i] - comp[i];
        let t = acc[i] + y;
        // Past f32's range the compensation would be ∞ − ∞ = NaN: the sum stays ±∞, as plain
        // f32 accumulation keeps it.
        comp[i] = if t.is_finite() { (t - acc[i]) - y } else { 0.0 };
        acc[i] = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ops_do_what_gl_accum_does() {
        let c = [0.5, 1.0, 2.0, 1.0];
        let acc = apply(AccumOp::Load(0.5), [9.0; 4], c);
        assert_eq!(acc, [0.25, 0.5, 1.0, 0.5]);
        let acc = apply(AccumOp::Accum(0.5), acc, c);
        assert_eq!(acc, [0.5, 1.0, 2.0, 1.0]);
        assert_eq!(apply(AccumOp::Mult(2.0), acc, c), [1.0, 2.0, 4.0, 2.0]);
        assert_eq!(apply(AccumOp::Add(1.0), acc, c), [1.5, 2.0, 3.0, 2.0]);
        assert_eq!(read(acc, 2.0), [1.0, 2.0, 4.0, 2.0]);
    }

    #[test]
    fn a_row_is_each_pixel_applied() {
        let acc: Vec<Rgba> = (0..37).map(|i| [i as f32 * 0.3, -1.5, 7.25, 1.0 / (i + 1) as f32]).collect();
        let c: Vec<Rgba> = (0..37).map(|i| [0.1, i as f32, -2.0 * i as f32, 0.75]).collect();
        for op in [AccumOp::Accum(0.0625), AccumOp::Load(0.5), AccumOp::Mult(3.0), AccumOp::Add(-0.25), AccumOp::Return(2.0)] {
            let mut row = acc.clone();
            apply_row(op, &mut row, &c);
            let each: Vec<Rgba> = acc.iter().zip(&c).map(|(a, c)| apply(op, *a, *c)).collect();
            assert_eq!(row, each, "{op:?}");
        }
    }

    #[test]
    fn kahan_keeps_what_plain_f32_loses() {
        // 2^20 additions of 1e-4 to 1.0: plain f32 stalls, compensated stays correctly rounded.
        let (mut plain, mut acc, mut comp) = ([1.0f32; 4], [1.0f32; 4], [0.0f32; 4]);
        let n = 1 << 20;
        for _ in 0..n {
            plain = apply(AccumOp::Accum(1e-4), plain, [1.0; 4]);
            accum_kahan(&mut acc, &mut comp, 1e-4, [1.0; 4]);
        }
        // The exact sum of the f32 nearest 1e-4 (the increment actually added), in f64.
        let exact = 1.0 + 1e-4f32 as f64 * n as f64;
        println!("2^20 × 1e-4: plain f32 off by {:e}, compensated by {:e}", (plain[0] as f64 - exact).abs(), (acc[0] as f64 - exact).abs());
        assert!((plain[0] as f64 - exact).abs() > 1e-2, "plain f32 drifts: {}", plain[0]);
        // Compensated: the f32 nearest the exact sum, half an ulp of 105.86 (2^-17 · 1/2).
        assert!((acc[0] as f64 - exact).abs() <= 2f64.powi(-18), "compensated: {}", acc[0]);
    }
}
