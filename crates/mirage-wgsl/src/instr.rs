//! The compiled form: a flat list of register instructions over one frame of 32-bit words.
//!
//! Every value lives in the frame as consecutive words (f32 as its bits, i32/u32 as is, bool
//! as 0/1; vectors, matrix columns, array elements and struct members packed with no padding).
//! WGSL forbids recursion, so each function gets a fixed region of the frame and every slot
//! index is known at compile time: a call needs no stack, only a return-address slot.
//! Instructions stay at most 24 bytes; rarely used wide operands live in [`Tables`].

/// Index of the first word of a value in the frame.
pub(crate) type Slot = u32;
/// "No slot": an absent optional operand (no dynamic offset, implicit mip level 0).
pub(crate) const NO_SLOT: Slot = u32::MAX;

/// Componentwise binary operation on `n` components; a stride of 0 broadcasts a scalar operand.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bin {
    pub dst: Slot,
    pub a: Slot,
    pub b: Slot,
    pub n: u8,
    pub sa: u8,
    pub sb: u8,
}

/// Componentwise unary operation on `n` components (up to 16 for matrices).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Un {
    pub dst: Slot,
    pub a: Slot,
    pub n: u8,
}

/// Componentwise ternary operation; strides as in [`Bin`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tern {
    pub dst: Slot,
    pub a: Slot,
    pub b: Slot,
    pub c: Slot,
    pub n: u8,
    pub sa: u8,
    pub sb: u8,
    pub sc: u8,
}

/// One-argument float builtins.
#[derive(Clone, Copy, Debug)]
pub(crate) enum F1 {
    Abs,
    Floor,
    Ceil,
    Round,
    Fract,
    Trunc,
    Sqrt,
    InverseSqrt,
    Exp,
    Exp2,
    Log,
    Log2,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Asinh,
    Acosh,
    Atanh,
    Sign,
    Saturate,
    Radians,
    Degrees,
}

/// Two-argument float builtins.
#[derive(Clone, Copy, Debug)]
pub(crate) enum F2 {
    Min,
    Max,
    Pow,
    Atan2,
    Step,
}

/// Three-argument float builtins.
#[derive(Clone, Copy, Debug)]
pub(crate) enum F3 {
    Clamp,
    Mix,
    SmoothStep,
    Fma,
}

/// One-argument integer builtins (S: i32, U: u32, others the same on both).
#[derive(Clone, Copy, Debug)]
pub(crate) enum I1 {
    AbsS,
    SignS,
    CountOneBits,
    ReverseBits,
    CountLeadingZeros,
    CountTrailingZeros,
    FirstLeadingBitS,
    FirstLeadingBitU,
    FirstTrailingBit,
}

/// Two-argument integer builtins.
#[derive(Clone, Copy, Debug)]
pub(crate) enum I2 {
    MinS,
    MaxS,
    MinU,
    MaxU,
}

/// Three-argument integer builtins.
#[derive(Clone, Copy, Debug)]
pub(crate) enum I3 {
    ClampS,
    ClampU,
}

/// Value conversions between scalar kinds (same-bits conversions are aliases, not instructions).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Conv {
    F2S,
    F2U,
    S2F,
    U2F,
    F2B,
    I2B,
    B2F,
}

/// Data packing builtins: `a` is the vector (pack) or the u32 (unpack).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Packing {
    Pack4x8Snorm,
    Pack4x8Unorm,
    Pack2x16Snorm,
    Pack2x16Unorm,
    Pack4xI8,
    Pack4xU8,
    Pack4xI8Clamp,
    Pack4xU8Clamp,
    Unpack4x8Snorm,
    Unpack4x8Unorm,
    Unpack2x16Snorm,
    Unpack2x16Unorm,
    Unpack4xI8,
    Unpack4xU8,
}

impl Packing {
    /// Words of the builtin's argument.
    pub(crate) fn input_words(self) -> u8 {
        match self {
            Packing::Pack4x8Snorm
            | Packing::Pack4x8Unorm
            | Packing::Pack4xI8
            | Packing::Pack4xU8
            | Packing::Pack4xI8Clamp
            | Packing::Pack4xU8Clamp => 4,
            Packing::Pack2x16Snorm | Packing::Pack2x16Unorm => 2,
            _ => 1,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Instr {
    // Float arithmetic.
    AddF(Bin),
    SubF(Bin),
    MulF(Bin),
    DivF(Bin),
    RemF(Bin),
    // Integer arithmetic: two's complement makes i32 and u32 share add/sub/mul/shl/bitwise.
    AddI(Bin),
    SubI(Bin),
    MulI(Bin),
    DivS(Bin),
    DivU(Bin),
    RemS(Bin),
    RemU(Bin),
    And(Bin),
    Or(Bin),
    Xor(Bin),
    Shl(Bin),
    ShrS(Bin),
    ShrU(Bin),
    // Comparisons, producing bools. EqI/NeI compare bits: also right for bool.
    EqF(Bin),
    NeF(Bin),
    LtF(Bin),
    LeF(Bin),
    GtF(Bin),
    GeF(Bin),
    EqI(Bin),
    NeI(Bin),
    LtS(Bin),
    LeS(Bin),
    GtS(Bin),
    GeS(Bin),
    LtU(Bin),
    LeU(Bin),
    GtU(Bin),
    GeU(Bin),
    // Unary operators.
    NegF(Un),
    NegI(Un),
    Not(Un),
    LogicalNot(Un),
    // Builtins.
    Float1(F1, Un),
    Float2(F2, Bin),
    Float3(F3, Tern),
    Int1(I1, Un),
    Int2(I2, Bin),
    Int3(I3, Tern),
    /// extractBits(e, offset, count); `signed` sign-extends the field (i32).
    ExtractBits {
        dst: Slot,
        e: Slot,
        offset: Slot,
        count: Slot,
        n: u8,
        signed: bool,
    },
    InsertBits {
        dst: Slot,
        e: Slot,
        newbits: Slot,
        offset: Slot,
        count: Slot,
        n: u8,
    },
    Convert(Conv, Un),
    /// `a` is the condition (stride `sa`), `b` the accepted and `c` the rejected value.
    Select(Tern),
    All(Un),
    Any(Un),
    IsNan(Un),
    IsInf(Un),
    DotF(Bin),
    DotI(Bin),
    Length(Un),
    Distance(Bin),
    Normalize(Un),
    Cross(Bin),
    Reflect(Bin),
    /// refract(a, b, eta: c).
    Refract(Tern),
    FaceForward(Tern),
    /// Writes the fractional then the whole parts (a `__modf_result`).
    Modf(Un),
    /// Writes the fraction then the i32 exponents (a `__frexp_result`).
    Frexp(Un),
    Ldexp(Bin),
    Pack(Packing, Un),
    /// `m` has `cols` columns of `rows` floats.
    MatVec {
        dst: Slot,
        m: Slot,
        v: Slot,
        cols: u8,
        rows: u8,
    },
    VecMat {
        dst: Slot,
        v: Slot,
        m: Slot,
        cols: u8,
        rows: u8,
    },
    /// `a` is `inner` columns of `rows`; `b` is `cols` columns of `inner`.
    MatMat {
        dst: Slot,
        a: Slot,
        b: Slot,
        rows: u8,
        inner: u8,
        cols: u8,
    },
    Transpose {
        dst: Slot,
        m: Slot,
        cols: u8,
        rows: u8,
    },
    Determinant {
        dst: Slot,
        m: Slot,
        n: u8,
    },
    // Data movement.
    Copy {
        dst: Slot,
        src: Slot,
        n: u32,
    },
    Zero {
        dst: Slot,
        n: u32,
    },
    /// Up to four single words from anywhere (swizzles, vector constructors, splats).
    Gather {
        dst: Slot,
        src: [Slot; 4],
        n: u8,
    },
    /// Copies element `index` (clamped, per `Tables::dyn_index[desc]`) of the value at `base`.
    CopyDyn {
        dst: Slot,
        base: Slot,
        index: Slot,
        desc: u32,
    },
    /// `dst = (prev or 0) + clamp(index) * stride`: a dynamic word (or uniform byte) offset.
    AddrIndex {
        dst: Slot,
        prev: Slot,
        index: Slot,
        desc: u32,
    },
    LoadDyn {
        dst: Slot,
        base: Slot,
        addr: Slot,
        n: u32,
    },
    StoreDyn {
        base: Slot,
        addr: Slot,
        src: Slot,
        n: u32,
    },
    /// Decodes a value from uniform `uniform`'s bytes at `offset` (+ `addr`'s bytes) per a plan.
    LoadUniform {
        dst: Slot,
        uniform: u32,
        offset: u32,
        addr: Slot,
        plan: u32,
    },
    /// LoadUniform of `n` contiguous words (scalars, vectors, packed arrays): no plan.
    LoadUniformWords {
        dst: Slot,
        uniform: u32,
        offset: u32,
        addr: Slot,
        n: u32,
    },
    TexLoad {
        dst: Slot,
        tex: u32,
        coord: Slot,
        signed: bool,
    },
    /// `level` is NO_SLOT for level 0; `clamp` is textureSampleBaseClampToEdge.
    TexSample {
        dst: Slot,
        tex: u32,
        sampler: u32,
        coord: Slot,
        level: Slot,
        clamp: bool,
    },
    TexSize {
        dst: Slot,
        tex: u32,
    },
    // Control flow; targets are instruction indices.
    Jump(u32),
    /// A scalar comparison and the conditional jump on its result, in one: jumps when the
    /// comparison's result equals `when`.
    Branch {
        cmp: Cmp,
        a: Slot,
        b: Slot,
        target: u32,
        when: bool,
    },
    JumpIf {
        cond: Slot,
        target: u32,
    },
    JumpIfNot {
        cond: Slot,
        target: u32,
    },
    /// A loop's back edge: counts an iteration against LOOP_LIMIT.
    LoopBack(u32),
    Switch {
        selector: Slot,
        table: u32,
    },
    /// Stores the return address in `ret` and jumps to the callee.
    Call {
        target: u32,
        ret: Slot,
    },
    Ret {
        ret: Slot,
    },
    Exit,
}

/// The comparisons a [`Instr::Branch`] can make.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Cmp {
    EqF,
    NeF,
    LtF,
    LeF,
    GtF,
    GeF,
    EqI,
    NeI,
    LtS,
    LeS,
    GtS,
    GeS,
    LtU,
    LeU,
    GtU,
    GeU,
}

impl Instr {
    /// The comparison and operands of a scalar comparison instruction.
    pub(crate) fn as_scalar_comparison(&self) -> Option<(Cmp, Slot, Slot)> {
        let (cmp, b) = match *self {
            Instr::EqF(b) => (Cmp::EqF, b),
            Instr::NeF(b) => (Cmp::NeF, b),
            Instr::LtF(b) => (Cmp::LtF, b),
            Instr::LeF(b) => (Cmp::LeF, b),
            Instr::GtF(b) => (Cmp::GtF, b),
            Instr::GeF(b) => (Cmp::GeF, b),
            Instr::EqI(b) => (Cmp::EqI, b),
            Instr::NeI(b) => (Cmp::NeI, b),
            Instr::LtS(b) => (Cmp::LtS, b),
            Instr::LeS(b) => (Cmp::LeS, b),
            Instr::GtS(b) => (Cmp::GtS, b),
            Instr::GeS(b) => (Cmp::GeS, b),
            Instr::LtU(b) => (Cmp::LtU, b),
            Instr::LeU(b) => (Cmp::LeU, b),
            Instr::GtU(b) => (Cmp::GtU, b),
            Instr::GeU(b) => (Cmp::GeU, b),
            _ => return None,
        };
        (b.n == 1).then_some((cmp, b.a, b.b))
    }
}

/// Clamping rule of a dynamic index (WGSL robustness: out-of-range indices clamp).
#[derive(Clone, Copy, Debug)]
pub(crate) struct DynIndex {
    pub len: u32,
    /// Words (or bytes, for uniform addresses) per element.
    pub stride: u32,
    /// Words copied by CopyDyn.
    pub n: u32,
    pub signed: bool,
}

/// `count` words at `byte` in a uniform buffer go to `word` of the destination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Run {
    pub byte: u32,
    pub word: u32,
    pub count: u32,
}

/// How to decode one value from uniform bytes: `runs[start..start + len]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan {
    pub start: u32,
    pub len: u32,
    /// Bytes the plan reads past its offset, to check a buffer's length once per load.
    pub extent: u32,
}

#[derive(Clone, Debug)]
pub(crate) struct SwitchTable {
    /// (selector bits, target)
    pub cases: Vec<(u32, u32)>,
    pub default: u32,
}

/// Side tables the instructions index into.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tables {
    /// (group, binding) of each uniform global.
    pub uniforms: Vec<(u32, u32)>,
    pub textures: Vec<(u32, u32)>,
    pub samplers: Vec<(u32, u32)>,
    pub runs: Vec<Run>,
    pub plans: Vec<Plan>,
    pub dyn_index: Vec<DynIndex>,
    pub switches: Vec<SwitchTable>,
}

/// Whether reading `len` words from `src` with `stride` while writing `n` words to `dst`
/// componentwise is safe in place: disjoint, or reading exactly the word being written.
fn in_place_safe(dst: Slot, n: u8, src: Slot, stride: u8) -> bool {
    let len = if stride == 0 { 1 } else { n as u32 };
    src + len <= dst || dst + n as u32 <= src || (src == dst && (stride == 1 || n == 1))
}

impl Instr {
    /// Makes the instruction write its result to `dst` instead (an assignment's store folded into
    /// the instruction computing the value). False, unchanged, when that could read a word the
    /// instruction has already overwritten. `disjoint` says `dst` overlaps none of the
    /// instruction's operands (a function's own result slot), which makes any instruction
    /// computing a value retargetable.
    pub(crate) fn retarget(&mut self, dst: Slot, disjoint: bool) -> bool {
        use Instr as I;
        let bin_ok = |b: &Bin| {
            disjoint || (in_place_safe(dst, b.n, b.a, b.sa) && in_place_safe(dst, b.n, b.b, b.sb))
        };
        let un_ok = |u: &Un| disjoint || in_place_safe(dst, u.n, u.a, 1);
        let tern_ok = |t: &Tern| {
            disjoint
                || (in_place_safe(dst, t.n, t.a, t.sa)
                    && in_place_safe(dst, t.n, t.b, t.sb)
                    && in_place_safe(dst, t.n, t.c, t.sc))
        };
        match self {
            I::AddF(b)
            | I::SubF(b)
            | I::MulF(b)
            | I::DivF(b)
            | I::RemF(b)
            | I::AddI(b)
            | I::SubI(b)
            | I::MulI(b)
            | I::DivS(b)
            | I::DivU(b)
            | I::RemS(b)
            | I::RemU(b)
            | I::And(b)
            | I::Or(b)
            | I::Xor(b)
            | I::Shl(b)
            | I::ShrS(b)
            | I::ShrU(b)
            | I::EqF(b)
            | I::NeF(b)
            | I::LtF(b)
            | I::LeF(b)
            | I::GtF(b)
            | I::GeF(b)
            | I::EqI(b)
            | I::NeI(b)
            | I::LtS(b)
            | I::LeS(b)
            | I::GtS(b)
            | I::GeS(b)
            | I::LtU(b)
            | I::LeU(b)
            | I::GtU(b)
            | I::GeU(b)
            | I::Float2(_, b)
            | I::Int2(_, b)
            | I::Ldexp(b) => {
                if !bin_ok(b) {
                    return false;
                }
                b.dst = dst;
            }
            I::NegF(u)
            | I::NegI(u)
            | I::Not(u)
            | I::LogicalNot(u)
            | I::Float1(_, u)
            | I::Int1(_, u)
            | I::Convert(_, u)
            | I::IsNan(u)
            | I::IsInf(u) => {
                if !un_ok(u) {
                    return false;
                }
                u.dst = dst;
            }
            I::Float3(_, t) | I::Int3(_, t) | I::Select(t) => {
                if !tern_ok(t) {
                    return false;
                }
                t.dst = dst;
            }
            // These read all their operands before writing.
            I::DotF(b) | I::DotI(b) | I::Distance(b) => b.dst = dst,
            // These write while still reading.
            I::Normalize(u) | I::Modf(u) | I::Frexp(u) | I::Pack(_, u) if disjoint => u.dst = dst,
            I::Cross(b) | I::Reflect(b) if disjoint => b.dst = dst,
            I::Refract(t) | I::FaceForward(t) if disjoint => t.dst = dst,
            I::MatVec { dst: d, .. }
            | I::VecMat { dst: d, .. }
            | I::MatMat { dst: d, .. }
            | I::Transpose { dst: d, .. }
            | I::Determinant { dst: d, .. }
            | I::Copy { dst: d, .. }
            | I::Gather { dst: d, .. }
            | I::CopyDyn { dst: d, .. }
            | I::LoadDyn { dst: d, .. }
            | I::ExtractBits { dst: d, .. }
            | I::InsertBits { dst: d, .. }
                if disjoint =>
            {
                *d = dst
            }
            I::Length(u) | I::All(u) | I::Any(u) => u.dst = dst,
            I::TexLoad { dst: d, .. }
            | I::TexSample { dst: d, .. }
            | I::TexSize { dst: d, .. }
            | I::LoadUniform { dst: d, .. }
            | I::LoadUniformWords { dst: d, .. } => *d = dst,
            _ => return false,
        }
        true
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn instructions_stay_small() {
        assert!(
            size_of::<super::Instr>() <= 24,
            "{}",
            size_of::<super::Instr>()
        );
    }
}
