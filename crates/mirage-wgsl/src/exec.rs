//! The interpreter: one `match` per instruction over a frame of words.

use crate::env::Env;
use crate::error::RuntimeError;
use crate::instr::{
    Bin, Cmp, Conv, DynIndex, F1, F2, F3, I1, I2, I3, Instr, NO_SLOT, Slot, Tables, Tern, Un,
};
use crate::math;

#[inline(always)]
fn fl(w: u32) -> f32 {
    f32::from_bits(w)
}

/// `N` words at `at`, or one word repeated for a broadcast operand (stride 0).
#[inline(always)]
fn load<const N: usize>(f: &[u32], at: u32, stride: u8) -> [u32; N] {
    let at = at as usize;
    if stride == 0 {
        [f[at]; N]
    } else {
        f[at..at + N].try_into().expect("N words")
    }
}

#[inline(always)]
fn store<const N: usize>(f: &mut [u32], at: u32, words: [u32; N]) {
    f[at as usize..at as usize + N].copy_from_slice(&words);
}

#[inline(always)]
fn bin_n<const N: usize>(f: &mut [u32], b: Bin, op: impl Fn(u32, u32) -> u32) {
    let (x, y) = (load::<N>(f, b.a, b.sa), load::<N>(f, b.b, b.sb));
    store::<N>(f, b.dst, std::array::from_fn(|k| op(x[k], y[k])));
}

/// Componentwise binary operation, unrolled for vectors (one bounds check per operand);
/// matrices take the generic loop.
#[inline(always)]
fn bin(f: &mut [u32], b: Bin, op: impl Fn(u32, u32) -> u32) {
    match b.n {
        1 => bin_n::<1>(f, b, op),
        2 => bin_n::<2>(f, b, op),
        3 => bin_n::<3>(f, b, op),
        4 => bin_n::<4>(f, b, op),
        n => {
            let (dst, a, bb, sa, sb) = (
                b.dst as usize,
                b.a as usize,
                b.b as usize,
                b.sa as usize,
                b.sb as usize,
            );
            for k in 0..n as usize {
                f[dst + k] = op(f[a + k * sa], f[bb + k * sb]);
            }
        }
    }
}

#[inline(always)]
fn un_n<const N: usize>(f: &mut [u32], u: Un, op: impl Fn(u32) -> u32) {
    let x = load::<N>(f, u.a, 1);
    store(f, u.dst, x.map(op));
}

#[inline(always)]
fn un(f: &mut [u32], u: Un, op: impl Fn(u32) -> u32) {
    match u.n {
        1 => un_n::<1>(f, u, op),
        2 => un_n::<2>(f, u, op),
        3 => un_n::<3>(f, u, op),
        4 => un_n::<4>(f, u, op),
        n => {
            let (dst, a) = (u.dst as usize, u.a as usize);
            for k in 0..n as usize {
                f[dst + k] = op(f[a + k]);
            }
        }
    }
}

#[inline(always)]
fn tern_n<const N: usize>(f: &mut [u32], t: Tern, op: impl Fn(u32, u32, u32) -> u32) {
    let (x, y, z) = (
        load::<N>(f, t.a, t.sa),
        load::<N>(f, t.b, t.sb),
        load::<N>(f, t.c, t.sc),
    );
    store::<N>(f, t.dst, std::array::from_fn(|k| op(x[k], y[k], z[k])));
}

#[inline(always)]
fn tern(f: &mut [u32], t: Tern, op: impl Fn(u32, u32, u32) -> u32) {
    match t.n {
        1 => tern_n::<1>(f, t, op),
        2 => tern_n::<2>(f, t, op),
        3 => tern_n::<3>(f, t, op),
        4 => tern_n::<4>(f, t, op),
        n => {
            let (dst, a, b, c) = (t.dst as usize, t.a as usize, t.b as usize, t.c as usize);
            let (sa, sb, sc) = (t.sa as usize, t.sb as usize, t.sc as usize);
            for k in 0..n as usize {
                f[dst + k] = op(f[a + k * sa], f[b + k * sb], f[c + k * sc]);
            }
        }
    }
}

#[inline(always)]
fn ff(op: impl Fn(f32, f32) -> f32) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(fl(x), fl(y)).to_bits()
}

#[inline(always)]
fn fcmp(op: impl Fn(f32, f32) -> bool) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(fl(x), fl(y)) as u32
}

#[inline(always)]
fn ss(op: impl Fn(i32, i32) -> i32) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(x as i32, y as i32) as u32
}

#[inline(always)]
fn scmp(op: impl Fn(i32, i32) -> bool) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(x as i32, y as i32) as u32
}

#[inline(always)]
fn ucmp(op: impl Fn(u32, u32) -> bool) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(x, y) as u32
}

fn float1(op: F1) -> fn(f32) -> f32 {
    match op {
        F1::Abs => f32::abs,
        F1::Floor => f32::floor,
        F1::Ceil => f32::ceil,
        // WGSL rounds halfway cases to even.
        F1::Round => f32::round_ties_even,
        F1::Fract => math::fract,
        F1::Trunc => f32::trunc,
        F1::Sqrt => f32::sqrt,
        F1::InverseSqrt => |x| 1.0 / x.sqrt(),
        F1::Exp => f32::exp,
        F1::Exp2 => f32::exp2,
        F1::Log => f32::ln,
        F1::Log2 => f32::log2,
        F1::Sin => f32::sin,
        F1::Cos => f32::cos,
        F1::Tan => f32::tan,
        F1::Asin => f32::asin,
        F1::Acos => f32::acos,
        F1::Atan => f32::atan,
        F1::Sinh => f32::sinh,
        F1::Cosh => f32::cosh,
        F1::Tanh => f32::tanh,
        F1::Asinh => f32::asinh,
        F1::Acosh => f32::acosh,
        F1::Atanh => f32::atanh,
        F1::Sign => math::sign_f32,
        F1::Saturate => |x| math::clamp_f32(x, 0.0, 1.0),
        F1::Radians => f32::to_radians,
        F1::Degrees => f32::to_degrees,
    }
}

fn int1(op: I1) -> fn(u32) -> u32 {
    match op {
        I1::AbsS => |x| (x as i32).wrapping_abs() as u32,
        I1::SignS => |x| (x as i32).signum() as u32,
        I1::CountOneBits => u32::count_ones,
        I1::ReverseBits => u32::reverse_bits,
        I1::CountLeadingZeros => u32::leading_zeros,
        I1::CountTrailingZeros => u32::trailing_zeros,
        I1::FirstLeadingBitS => |x| math::first_leading_bit_i32(x as i32),
        I1::FirstLeadingBitU => math::first_leading_bit_u32,
        I1::FirstTrailingBit => math::first_trailing_bit,
    }
}

fn clamp_index(bits: u32, d: &DynIndex) -> usize {
    let i = if d.signed {
        (bits as i32).max(0) as u32
    } else {
        bits
    };
    i.min(d.len - 1) as usize
}

#[inline(always)]
fn dot_n<const N: usize>(f: &[u32], a: usize, b: usize) -> f32 {
    let (x, y) = (load::<N>(f, a as u32, 1), load::<N>(f, b as u32, 1));
    let mut sum = fl(x[0]) * fl(y[0]);
    for k in 1..N {
        sum += fl(x[k]) * fl(y[k]);
    }
    sum
}

#[inline(always)]
fn dot(f: &[u32], a: usize, b: usize, n: usize) -> f32 {
    match n {
        2 => dot_n::<2>(f, a, b),
        3 => dot_n::<3>(f, a, b),
        4 => dot_n::<4>(f, a, b),
        _ => (0..n).map(|k| fl(f[a + k]) * fl(f[b + k])).sum(),
    }
}

/// Copies `n` words; values never overlap their destination, and short copies (the common
/// case) stay inline instead of calling memmove.
#[inline(always)]
fn copy_words(f: &mut [u32], dst: usize, src: usize, n: usize) {
    match n {
        1 => f[dst] = f[src],
        2 => store(f, dst as u32, load::<2>(f, src as u32, 1)),
        3 => store(f, dst as u32, load::<3>(f, src as u32, 1)),
        4 => store(f, dst as u32, load::<4>(f, src as u32, 1)),
        _ => f.copy_within(src..src + n, dst),
    }
}

fn write4(f: &mut [u32], dst: Slot, v: [f32; 4]) {
    f[dst as usize..dst as usize + 4].copy_from_slice(&v.map(f32::to_bits));
}

/// The bytes of uniform `uniform`, checked to hold `needed` bytes.
#[inline(always)]
fn uniform_bytes<'e>(
    env: &Env<'e>,
    t: &Tables,
    uniform: u32,
    needed: usize,
) -> Result<&'e [u8], Box<RuntimeError>> {
    let (group, binding) = t.uniforms[uniform as usize];
    let bytes = env
        .uniforms
        .iter()
        .find(|(b, _)| *b == (group, binding))
        .map(|(_, bytes)| *bytes)
        .ok_or_else(|| Box::new(RuntimeError::MissingUniform { group, binding }))?;
    if bytes.len() < needed {
        let len = bytes.len();
        return Err(Box::new(RuntimeError::UniformTooShort {
            group,
            binding,
            len,
            needed,
        }));
    }
    Ok(bytes)
}

#[inline(always)]
fn decode_words(out: &mut [u32], bytes: &[u8]) {
    for (o, chunk) in out.iter_mut().zip(bytes.chunks_exact(4)) {
        *o = u32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
    }
}

/// Runs `code` from its first instruction until `Exit`. The error is boxed to keep the result
/// one register wide: every call returns through here.
pub(crate) fn run(
    code: &[Instr],
    f: &mut [u32],
    env: &Env<'_>,
    t: &Tables,
) -> Result<(), Box<RuntimeError>> {
    let mut pc = 0;
    let mut iterations: u64 = 0;
    loop {
        let instr = &code[pc];
        pc += 1;
        match *instr {
            Instr::AddF(b) => bin(f, b, ff(|x, y| x + y)),
            Instr::SubF(b) => bin(f, b, ff(|x, y| x - y)),
            Instr::MulF(b) => bin(f, b, ff(|x, y| x * y)),
            Instr::DivF(b) => bin(f, b, ff(|x, y| x / y)),
            Instr::RemF(b) => bin(f, b, ff(|x, y| x % y)),
            Instr::AddI(b) => bin(f, b, u32::wrapping_add),
            Instr::SubI(b) => bin(f, b, u32::wrapping_sub),
            Instr::MulI(b) => bin(f, b, u32::wrapping_mul),
            Instr::DivS(b) => bin(f, b, ss(math::div_i32)),
            Instr::DivU(b) => bin(f, b, math::div_u32),
            Instr::RemS(b) => bin(f, b, ss(math::rem_i32)),
            Instr::RemU(b) => bin(f, b, math::rem_u32),
            Instr::And(b) => bin(f, b, |x, y| x & y),
            Instr::Or(b) => bin(f, b, |x, y| x | y),
            Instr::Xor(b) => bin(f, b, |x, y| x ^ y),
            // WGSL uses the shift amount modulo the bit width.
            Instr::Shl(b) => bin(f, b, |x, y| x << (y & 31)),
            Instr::ShrS(b) => bin(f, b, |x, y| ((x as i32) >> (y & 31)) as u32),
            Instr::ShrU(b) => bin(f, b, |x, y| x >> (y & 31)),
            Instr::EqF(b) => bin(f, b, fcmp(|x, y| x == y)),
            Instr::NeF(b) => bin(f, b, fcmp(|x, y| x != y)),
            Instr::LtF(b) => bin(f, b, fcmp(|x, y| x < y)),
            Instr::LeF(b) => bin(f, b, fcmp(|x, y| x <= y)),
            Instr::GtF(b) => bin(f, b, fcmp(|x, y| x > y)),
            Instr::GeF(b) => bin(f, b, fcmp(|x, y| x >= y)),
            Instr::EqI(b) => bin(f, b, ucmp(|x, y| x == y)),
            Instr::NeI(b) => bin(f, b, ucmp(|x, y| x != y)),
            Instr::LtS(b) => bin(f, b, scmp(|x, y| x < y)),
            Instr::LeS(b) => bin(f, b, scmp(|x, y| x <= y)),
            Instr::GtS(b) => bin(f, b, scmp(|x, y| x > y)),
            Instr::GeS(b) => bin(f, b, scmp(|x, y| x >= y)),
            Instr::LtU(b) => bin(f, b, ucmp(|x, y| x < y)),
            Instr::LeU(b) => bin(f, b, ucmp(|x, y| x <= y)),
            Instr::GtU(b) => bin(f, b, ucmp(|x, y| x > y)),
            Instr::GeU(b) => bin(f, b, ucmp(|x, y| x >= y)),
            Instr::NegF(u) => un(f, u, |x| x ^ 0x8000_0000),
            Instr::NegI(u) => un(f, u, u32::wrapping_neg),
            Instr::Not(u) => un(f, u, |x| !x),
            Instr::LogicalNot(u) => un(f, u, |x| (x == 0) as u32),
            Instr::Float1(op, u) => {
                let g = float1(op);
                un(f, u, |x| g(fl(x)).to_bits())
            }
            Instr::Float2(op, b) => match op {
                F2::Min => bin(f, b, ff(f32::min)),
                F2::Max => bin(f, b, ff(f32::max)),
                F2::Pow => bin(f, b, ff(f32::powf)),
                F2::Atan2 => bin(f, b, ff(f32::atan2)),
                F2::Step => bin(f, b, ff(math::step)),
            },
            Instr::Float3(op, t3) => match op {
                F3::Clamp => tern(f, t3, |e, lo, hi| {
                    math::clamp_f32(fl(e), fl(lo), fl(hi)).to_bits()
                }),
                F3::Mix => tern(f, t3, |a, b, t| math::mix(fl(a), fl(b), fl(t)).to_bits()),
                F3::SmoothStep => tern(f, t3, |lo, hi, x| {
                    math::smoothstep(fl(lo), fl(hi), fl(x)).to_bits()
                }),
                F3::Fma => tern(f, t3, |a, b, c| fl(a).mul_add(fl(b), fl(c)).to_bits()),
            },
            Instr::Int1(op, u) => un(f, u, int1(op)),
            Instr::Int2(op, b) => match op {
                I2::MinS => bin(f, b, ss(i32::min)),
                I2::MaxS => bin(f, b, ss(i32::max)),
                I2::MinU => bin(f, b, u32::min),
                I2::MaxU => bin(f, b, u32::max),
            },
            Instr::Int3(op, t3) => match op {
                I3::ClampS => tern(f, t3, |e, lo, hi| {
                    (e as i32).max(lo as i32).min(hi as i32) as u32
                }),
                I3::ClampU => tern(f, t3, |e, lo, hi| e.max(lo).min(hi)),
            },
            Instr::Convert(op, u) => match op {
                Conv::F2S => un(f, u, |x| math::f32_to_i32(fl(x)) as u32),
                Conv::F2U => un(f, u, |x| math::f32_to_u32(fl(x))),
                Conv::S2F => un(f, u, |x| (x as i32 as f32).to_bits()),
                Conv::U2F => un(f, u, |x| (x as f32).to_bits()),
                Conv::F2B => un(f, u, |x| (fl(x) != 0.0) as u32),
                Conv::I2B => un(f, u, |x| (x != 0) as u32),
                Conv::B2F => un(f, u, |x| if x != 0 { 1.0f32.to_bits() } else { 0 }),
            },
            Instr::Select(t3) => tern(f, t3, |c, a, r| if c != 0 { a } else { r }),
            Instr::DotF(b) => {
                f[b.dst as usize] = dot(f, b.a as usize, b.b as usize, b.n as usize).to_bits()
            }
            Instr::Copy { dst, src, n } => copy_words(f, dst as usize, src as usize, n as usize),
            Instr::Zero { dst, n } => f[dst as usize..(dst + n) as usize].fill(0),
            Instr::Gather { dst, src, n } => {
                for (k, s) in src.iter().take(n as usize).enumerate() {
                    f[dst as usize + k] = f[*s as usize];
                }
            }
            Instr::CopyDyn {
                dst,
                base,
                index,
                desc,
            } => {
                let d = &t.dyn_index[desc as usize];
                let from = base as usize + clamp_index(f[index as usize], d) * d.stride as usize;
                copy_words(f, dst as usize, from, d.n as usize);
            }
            Instr::AddrIndex {
                dst,
                prev,
                index,
                desc,
            } => {
                let d = &t.dyn_index[desc as usize];
                let before = if prev == NO_SLOT { 0 } else { f[prev as usize] };
                f[dst as usize] = before + (clamp_index(f[index as usize], d) as u32) * d.stride;
            }
            Instr::LoadDyn { dst, base, addr, n } => {
                let from = (base + f[addr as usize]) as usize;
                copy_words(f, dst as usize, from, n as usize);
            }
            Instr::StoreDyn { base, addr, src, n } => {
                copy_words(
                    f,
                    (base + f[addr as usize]) as usize,
                    src as usize,
                    n as usize,
                );
            }
            Instr::Jump(target) => pc = target as usize,
            Instr::Branch {
                cmp,
                a,
                b,
                target,
                when,
            } => {
                let (x, y) = (f[a as usize], f[b as usize]);
                let holds = match cmp {
                    Cmp::EqF => fl(x) == fl(y),
                    Cmp::NeF => fl(x) != fl(y),
                    Cmp::LtF => fl(x) < fl(y),
                    Cmp::LeF => fl(x) <= fl(y),
                    Cmp::GtF => fl(x) > fl(y),
                    Cmp::GeF => fl(x) >= fl(y),
                    Cmp::EqI => x == y,
                    Cmp::NeI => x != y,
                    Cmp::LtS => (x as i32) < (y as i32),
                    Cmp::LeS => (x as i32) <= (y as i32),
                    Cmp::GtS => (x as i32) > (y as i32),
                    Cmp::GeS => (x as i32) >= (y as i32),
                    Cmp::LtU => x < y,
                    Cmp::LeU => x <= y,
                    Cmp::GtU => x > y,
                    Cmp::GeU => x >= y,
                };
                if holds == when {
                    pc = target as usize;
                }
            }
            Instr::JumpIf { cond, target } => {
                if f[cond as usize] != 0 {
                    pc = target as usize;
                }
            }
            Instr::JumpIfNot { cond, target } => {
                if f[cond as usize] == 0 {
                    pc = target as usize;
                }
            }
            Instr::LoopBack(target) => {
                iterations += 1;
                if iterations > crate::LOOP_LIMIT {
                    return Err(Box::new(RuntimeError::LoopLimit));
                }
                pc = target as usize;
            }
            Instr::Switch { selector, table } => {
                let s = f[selector as usize];
                let table = &t.switches[table as usize];
                pc = table
                    .cases
                    .iter()
                    .find(|c| c.0 == s)
                    .map_or(table.default, |c| c.1) as usize;
            }
            Instr::Call { target, ret } => {
                f[ret as usize] = pc as u32;
                pc = target as usize;
            }
            Instr::Ret { ret } => pc = f[ret as usize] as usize,
            Instr::Exit => return Ok(()),
            Instr::TexLoad {
                dst,
                tex,
                coord,
                signed,
            } => {
                let (x, y) = (f[coord as usize], f[coord as usize + 1]);
                // u32 coordinates past i32::MAX stay out of bounds.
                let to_i32 = |w: u32| {
                    if signed {
                        w as i32
                    } else {
                        w.min(i32::MAX as u32) as i32
                    }
                };
                write4(
                    f,
                    dst,
                    env.textures
                        .load(t.textures[tex as usize], to_i32(x), to_i32(y)),
                );
            }
            Instr::TexSample {
                dst,
                tex,
                sampler,
                coord,
                level,
                clamp,
            } => {
                let binding = t.textures[tex as usize];
                let (mut u, mut v) = (fl(f[coord as usize]), fl(f[coord as usize + 1]));
                if clamp {
                    // textureSampleBaseClampToEdge: keep the footprint half a texel inside.
                    let (w, h) = env.textures.dimensions(binding);
                    if w > 0 && h > 0 {
                        let (hu, hv) = (0.5 / w as f32, 0.5 / h as f32);
                        u = math::clamp_f32(u, hu, 1.0 - hu);
                        v = math::clamp_f32(v, hv, 1.0 - hv);
                    }
                }
                let level = if level == NO_SLOT {
                    0.0
                } else {
                    fl(f[level as usize])
                };
                write4(
                    f,
                    dst,
                    env.textures
                        .sample_level(binding, t.samplers[sampler as usize], u, v, level),
                );
            }
            Instr::LoadUniformWords {
                dst,
                uniform,
                offset,
                addr,
                n,
            } => {
                let base = offset as usize
                    + if addr == NO_SLOT {
                        0
                    } else {
                        f[addr as usize] as usize
                    };
                let bytes = uniform_bytes(env, t, uniform, base + 4 * n as usize)?;
                decode_words(&mut f[dst as usize..(dst + n) as usize], &bytes[base..]);
            }
            _ => rare(instr, f, env, t)?,
        }
    }
}

/// The instructions rare in hot loops (or dominated by their own work), out of line so that
/// the dispatch loop stays small and cheap to enter.
#[inline(never)]
fn rare(instr: &Instr, f: &mut [u32], env: &Env<'_>, t: &Tables) -> Result<(), Box<RuntimeError>> {
    match *instr {
        Instr::ExtractBits {
            dst,
            e,
            offset,
            count,
            n,
            signed,
        } => {
            let (o, c) = (f[offset as usize], f[count as usize]);
            for k in 0..n as usize {
                let x = f[e as usize + k];
                f[dst as usize + k] = if signed {
                    math::extract_bits_i32(x as i32, o, c) as u32
                } else {
                    math::extract_bits_u32(x, o, c)
                };
            }
        }
        Instr::InsertBits {
            dst,
            e,
            newbits,
            offset,
            count,
            n,
        } => {
            let (o, c) = (f[offset as usize], f[count as usize]);
            for k in 0..n as usize {
                f[dst as usize + k] =
                    math::insert_bits(f[e as usize + k], f[newbits as usize + k], o, c);
            }
        }
        Instr::All(u) => {
            f[u.dst as usize] = f[u.a as usize..][..u.n as usize].iter().all(|&x| x != 0) as u32
        }
        Instr::Any(u) => {
            f[u.dst as usize] = f[u.a as usize..][..u.n as usize].iter().any(|&x| x != 0) as u32
        }
        Instr::IsNan(u) => un(f, u, |x| fl(x).is_nan() as u32),
        Instr::IsInf(u) => un(f, u, |x| fl(x).is_infinite() as u32),
        Instr::DotI(b) => {
            let mut sum = 0u32;
            for k in 0..b.n as usize {
                sum = sum.wrapping_add(f[b.a as usize + k].wrapping_mul(f[b.b as usize + k]));
            }
            f[b.dst as usize] = sum;
        }
        Instr::Length(u) => {
            let a = u.a as usize;
            f[u.dst as usize] = dot(f, a, a, u.n as usize).sqrt().to_bits();
        }
        Instr::Distance(b) => {
            let mut sum = 0.0f32;
            for k in 0..b.n as usize {
                let d = fl(f[b.a as usize + k]) - fl(f[b.b as usize + k]);
                sum += d * d;
            }
            f[b.dst as usize] = sum.sqrt().to_bits();
        }
        Instr::Normalize(u) => {
            let len = dot(f, u.a as usize, u.a as usize, u.n as usize).sqrt();
            un(f, u, |x| (fl(x) / len).to_bits());
        }
        Instr::Cross(b) => {
            let a = |i: usize| fl(f[b.a as usize + i]);
            let c = |i: usize| fl(f[b.b as usize + i]);
            let v = [
                a(1) * c(2) - a(2) * c(1),
                a(2) * c(0) - a(0) * c(2),
                a(0) * c(1) - a(1) * c(0),
            ];
            f[b.dst as usize..b.dst as usize + 3].copy_from_slice(&v.map(f32::to_bits));
        }
        Instr::Reflect(b) => {
            let d = dot(f, b.b as usize, b.a as usize, b.n as usize);
            for k in 0..b.n as usize {
                let (i, n) = (fl(f[b.a as usize + k]), fl(f[b.b as usize + k]));
                f[b.dst as usize + k] = (i - 2.0 * d * n).to_bits();
            }
        }
        Instr::Refract(t3) => {
            let d = dot(f, t3.b as usize, t3.a as usize, t3.n as usize);
            let eta = fl(f[t3.c as usize]);
            let k = 1.0 - eta * eta * (1.0 - d * d);
            for c in 0..t3.n as usize {
                let (i, n) = (fl(f[t3.a as usize + c]), fl(f[t3.b as usize + c]));
                let r = if k < 0.0 {
                    0.0
                } else {
                    eta * i - (eta * d + k.sqrt()) * n
                };
                f[t3.dst as usize + c] = r.to_bits();
            }
        }
        Instr::FaceForward(t3) => {
            // -e1 unless dot(e2, e3) < 0 (NaN flips too: "otherwise").
            let d = dot(f, t3.b as usize, t3.c as usize, t3.n as usize);
            let flip = d >= 0.0 || d.is_nan();
            for k in 0..t3.n as usize {
                let x = f[t3.a as usize + k];
                f[t3.dst as usize + k] = if flip { x ^ 0x8000_0000 } else { x };
            }
        }
        Instr::Modf(u) => {
            for k in 0..u.n as usize {
                let x = fl(f[u.a as usize + k]);
                let whole = x.trunc();
                f[u.dst as usize + k] = (x - whole).to_bits();
                f[u.dst as usize + u.n as usize + k] = whole.to_bits();
            }
        }
        Instr::Frexp(u) => {
            for k in 0..u.n as usize {
                let (fract, exp) = math::frexp(fl(f[u.a as usize + k]));
                f[u.dst as usize + k] = fract.to_bits();
                f[u.dst as usize + u.n as usize + k] = exp as u32;
            }
        }
        Instr::Ldexp(b) => bin(f, b, |x, e| math::ldexp(fl(x), e as i32).to_bits()),
        Instr::Pack(op, u) => {
            let mut input = [0u32; 4];
            let n = u.n as usize;
            input[..n].copy_from_slice(&f[u.a as usize..u.a as usize + n]);
            let (out, count) = math::pack(op, input);
            f[u.dst as usize..u.dst as usize + count].copy_from_slice(&out[..count]);
        }
        Instr::MatVec {
            dst,
            m,
            v,
            cols,
            rows,
        } => {
            let (m, v, rows) = (m as usize, v as usize, rows as usize);
            for r in 0..rows {
                let mut sum = 0.0f32;
                for c in 0..cols as usize {
                    sum += fl(f[m + c * rows + r]) * fl(f[v + c]);
                }
                f[dst as usize + r] = sum.to_bits();
            }
        }
        Instr::VecMat {
            dst,
            v,
            m,
            cols,
            rows,
        } => {
            for c in 0..cols as usize {
                f[dst as usize + c] =
                    dot(f, v as usize, m as usize + c * rows as usize, rows as usize).to_bits();
            }
        }
        Instr::MatMat {
            dst,
            a,
            b,
            rows,
            inner,
            cols,
        } => {
            let (a, b, rows, inner) = (a as usize, b as usize, rows as usize, inner as usize);
            for c in 0..cols as usize {
                for r in 0..rows {
                    let mut sum = 0.0f32;
                    for k in 0..inner {
                        sum += fl(f[a + k * rows + r]) * fl(f[b + c * inner + k]);
                    }
                    f[dst as usize + c * rows + r] = sum.to_bits();
                }
            }
        }
        Instr::Transpose { dst, m, cols, rows } => {
            let (cols, rows) = (cols as usize, rows as usize);
            for c in 0..cols {
                for r in 0..rows {
                    f[dst as usize + r * cols + c] = f[m as usize + c * rows + r];
                }
            }
        }
        Instr::Determinant { dst, m, n } => {
            let n = n as usize;
            let mut entries = [0.0f32; 16];
            for (e, w) in entries.iter_mut().zip(&f[m as usize..m as usize + n * n]) {
                *e = fl(*w);
            }
            f[dst as usize] = math::determinant(&entries[..n * n], n).to_bits();
        }
        Instr::LoadUniform {
            dst,
            uniform,
            offset,
            addr,
            plan,
        } => {
            let base = offset as usize
                + if addr == NO_SLOT {
                    0
                } else {
                    f[addr as usize] as usize
                };
            let plan = t.plans[plan as usize];
            let bytes = uniform_bytes(env, t, uniform, base + plan.extent as usize)?;
            for run in &t.runs[plan.start as usize..(plan.start + plan.len) as usize] {
                let src = &bytes[base + run.byte as usize..][..4 * run.count as usize];
                decode_words(
                    &mut f[(dst + run.word) as usize..][..run.count as usize],
                    src,
                );
            }
        }
        Instr::TexSize { dst, tex } => {
            let (w, h) = env.textures.dimensions(t.textures[tex as usize]);
            f[dst as usize] = w;
            f[dst as usize + 1] = h;
        }
        _ => unreachable!("{instr:?} is dispatched by `run`"),
    }
    Ok(())
}
