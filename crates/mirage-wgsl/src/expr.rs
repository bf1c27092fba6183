//! Expressions: each naga expression becomes an operand, a place in the frame, once.
//!
//! Values are immutable, so swizzles, member and constant-index accesses, bitcasts and
//! same-bits conversions alias their operand's words instead of copying them. An expression
//! whose operands are all constants runs at compile time and becomes a constant itself.

use naga::{
    Arena, BinaryOperator, Expression, Function, Handle, ImageClass, ImageDimension, ImageQuery,
    Literal, MathFunction, Module, RelationalFunction, SampleLevel, ScalarKind, Span, TypeInner,
    UnaryOperator,
    valid::{FunctionInfo, ModuleInfo},
};

use crate::compile::{BindingKind, Builder};
use crate::error::CompileError;
use crate::instr::{
    Bin, Conv, DynIndex, F1, F2, F3, I1, I2, I3, Instr, NO_SLOT, Packing, Slot, Tern, Un,
};
use crate::layout;
use crate::value::ScalarType;

/// Where a pointer points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Place {
    pub space: Space,
    /// Words into the frame, or bytes into the uniform buffer.
    pub offset: u32,
    /// A slot holding a further offset computed at run time, or NO_SLOT.
    pub dynamic: Slot,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Space {
    Frame,
    /// Index into `Tables::uniforms`.
    Uniform(u32),
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Operand {
    /// A value starting at `slot`; `konst` when it is known at compile time (in the initial frame).
    Value {
        slot: Slot,
        konst: bool,
    },
    Pointer(Place),
    /// Index into `Tables::textures`.
    Texture(u32),
    /// Index into `Tables::samplers`.
    Sampler(u32),
}

impl Operand {
    pub fn expect_value(self, span: Span) -> Result<(Slot, bool), CompileError> {
        match self {
            Operand::Value { slot, konst } => Ok((slot, konst)),
            _ => Err(CompileError {
                message: "internal error: expected a value".into(),
                span,
            }),
        }
    }
}

pub(crate) struct FnScope<'a> {
    pub handle: Handle<Function>,
    pub info: &'a FunctionInfo,
    /// The first word of each parameter (NO_SLOT for a texture or sampler).
    pub params: Vec<Slot>,
    /// The global each texture or sampler parameter is bound to in this copy of the function.
    pub handles: Vec<Option<Handle<naga::GlobalVariable>>>,
    pub locals: Vec<Slot>,
    pub span: Span,
}

/// An expression arena being compiled: a function's, or the module's global expressions.
pub(crate) struct Scope<'a> {
    module: &'a Module,
    info: &'a ModuleInfo,
    exprs: &'a Arena<Expression>,
    function: Option<FnScope<'a>>,
    memo: Vec<Option<Operand>>,
    /// Per expression: a `Load` that may read its variable in place (see `alias.rs`).
    aliasable: Vec<bool>,
    /// The expression the last appended instruction computes, and that instruction's index.
    pub last_computed: Option<(Handle<Expression>, usize)>,
    /// The statement being compiled, for errors about expressions without a span.
    pub statement_span: Span,
}

fn contiguous(srcs: &[Slot]) -> bool {
    srcs.windows(2).all(|w| w[1] == w[0] + 1)
}

fn stride(components: u32) -> u8 {
    if components == 1 { 0 } else { 1 }
}

fn texture_name(dim: ImageDimension, arrayed: bool, class: ImageClass) -> Option<&'static str> {
    Some(match class {
        ImageClass::Depth { .. } => "depth textures",
        ImageClass::Storage { .. } => "storage textures",
        ImageClass::External => "texture_external",
        ImageClass::Sampled { multi: true, .. } => "multisampled textures",
        ImageClass::Sampled { kind, .. } if kind != ScalarKind::Float => {
            "integer textures (texture_2d<i32>/<u32>)"
        }
        _ if arrayed => "texture arrays",
        _ => match dim {
            ImageDimension::D1 => "texture_1d",
            ImageDimension::D3 => "texture_3d",
            ImageDimension::Cube => "cube textures",
            ImageDimension::D2 => return None,
        },
    })
}

fn literal_bits(literal: Literal) -> Result<u32, &'static str> {
    Ok(match literal {
        Literal::F32(x) => x.to_bits(),
        Literal::I32(x) => x as u32,
        Literal::U32(x) => x,
        Literal::Bool(x) => x as u32,
        Literal::F16(_) => return Err("f16"),
        Literal::F64(_) => return Err("f64"),
        Literal::I64(_) | Literal::U64(_) => return Err("64-bit integers"),
        Literal::I16(_) | Literal::U16(_) => return Err("16-bit integers"),
        Literal::AbstractInt(_) | Literal::AbstractFloat(_) => {
            return Err("abstract numeric types (naga left a value unconcretised)");
        }
    })
}

fn binary_instr(op: BinaryOperator, st: ScalarType) -> Option<fn(Bin) -> Instr> {
    use BinaryOperator as B;
    use ScalarType as S;
    Some(match (op, st) {
        (B::Add, S::F32) => Instr::AddF,
        (B::Add, S::I32 | S::U32) => Instr::AddI,
        (B::Subtract, S::F32) => Instr::SubF,
        (B::Subtract, S::I32 | S::U32) => Instr::SubI,
        (B::Multiply, S::F32) => Instr::MulF,
        (B::Multiply, S::I32 | S::U32) => Instr::MulI,
        (B::Divide, S::F32) => Instr::DivF,
        (B::Divide, S::I32) => Instr::DivS,
        (B::Divide, S::U32) => Instr::DivU,
        (B::Modulo, S::F32) => Instr::RemF,
        (B::Modulo, S::I32) => Instr::RemS,
        (B::Modulo, S::U32) => Instr::RemU,
        (B::Equal, S::F32) => Instr::EqF,
        (B::Equal, _) => Instr::EqI,
        (B::NotEqual, S::F32) => Instr::NeF,
        (B::NotEqual, _) => Instr::NeI,
        (B::Less, S::F32) => Instr::LtF,
        (B::Less, S::I32) => Instr::LtS,
        (B::Less, S::U32) => Instr::LtU,
        (B::LessEqual, S::F32) => Instr::LeF,
        (B::LessEqual, S::I32) => Instr::LeS,
        (B::LessEqual, S::U32) => Instr::LeU,
        (B::Greater, S::F32) => Instr::GtF,
        (B::Greater, S::I32) => Instr::GtS,
        (B::Greater, S::U32) => Instr::GtU,
        (B::GreaterEqual, S::F32) => Instr::GeF,
        (B::GreaterEqual, S::I32) => Instr::GeS,
        (B::GreaterEqual, S::U32) => Instr::GeU,
        // On bools (0/1) the bitwise operators are the logical ones; naga has already turned
        // short-circuiting `&&`/`||` with side effects into control flow.
        (B::And | B::LogicalAnd, _) => Instr::And,
        (B::InclusiveOr | B::LogicalOr, _) => Instr::Or,
        (B::ExclusiveOr, _) => Instr::Xor,
        (B::ShiftLeft, S::I32 | S::U32) => Instr::Shl,
        (B::ShiftRight, S::I32) => Instr::ShrS,
        (B::ShiftRight, S::U32) => Instr::ShrU,
        _ => return None,
    })
}

fn float1(fun: MathFunction) -> Option<F1> {
    use MathFunction as M;
    Some(match fun {
        M::Floor => F1::Floor,
        M::Ceil => F1::Ceil,
        M::Round => F1::Round,
        M::Fract => F1::Fract,
        M::Trunc => F1::Trunc,
        M::Sqrt => F1::Sqrt,
        M::InverseSqrt => F1::InverseSqrt,
        M::Exp => F1::Exp,
        M::Exp2 => F1::Exp2,
        M::Log => F1::Log,
        M::Log2 => F1::Log2,
        M::Sin => F1::Sin,
        M::Cos => F1::Cos,
        M::Tan => F1::Tan,
        M::Asin => F1::Asin,
        M::Acos => F1::Acos,
        M::Atan => F1::Atan,
        M::Sinh => F1::Sinh,
        M::Cosh => F1::Cosh,
        M::Tanh => F1::Tanh,
        M::Asinh => F1::Asinh,
        M::Acosh => F1::Acosh,
        M::Atanh => F1::Atanh,
        M::Saturate => F1::Saturate,
        M::Radians => F1::Radians,
        M::Degrees => F1::Degrees,
        _ => return None,
    })
}

fn pack_op(fun: MathFunction) -> Option<Packing> {
    use MathFunction as M;
    Some(match fun {
        M::Pack4x8snorm => Packing::Pack4x8Snorm,
        M::Pack4x8unorm => Packing::Pack4x8Unorm,
        M::Pack2x16snorm => Packing::Pack2x16Snorm,
        M::Pack2x16unorm => Packing::Pack2x16Unorm,
        M::Pack4xI8 => Packing::Pack4xI8,
        M::Pack4xU8 => Packing::Pack4xU8,
        M::Pack4xI8Clamp => Packing::Pack4xI8Clamp,
        M::Pack4xU8Clamp => Packing::Pack4xU8Clamp,
        M::Unpack4x8snorm => Packing::Unpack4x8Snorm,
        M::Unpack4x8unorm => Packing::Unpack4x8Unorm,
        M::Unpack2x16snorm => Packing::Unpack2x16Snorm,
        M::Unpack2x16unorm => Packing::Unpack2x16Unorm,
        M::Unpack4xI8 => Packing::Unpack4xI8,
        M::Unpack4xU8 => Packing::Unpack4xU8,
        _ => return None,
    })
}

/// WGSL names of the builtins outside the subset.
fn unsupported_math(fun: MathFunction) -> &'static str {
    use MathFunction as M;
    match fun {
        M::QuantizeToF16 => "quantizeToF16",
        M::Pack2x16float => "pack2x16float",
        M::Unpack2x16float => "unpack2x16float",
        M::Dot4I8Packed => "dot4I8Packed",
        M::Dot4U8Packed => "dot4U8Packed",
        M::Outer => "outer products (not WGSL)",
        M::Inverse => "matrix inverse (not WGSL)",
        _ => "this builtin",
    }
}

impl<'a> Scope<'a> {
    pub fn global(
        module: &'a Module,
        info: &'a ModuleInfo,
        memo: Vec<Option<Operand>>,
    ) -> Scope<'a> {
        Scope {
            module,
            info,
            exprs: &module.global_expressions,
            function: None,
            memo,
            aliasable: Vec::new(),
            last_computed: None,
            statement_span: Span::UNDEFINED,
        }
    }

    pub fn function(module: &'a Module, info: &'a ModuleInfo, function: FnScope<'a>) -> Scope<'a> {
        let f = &module.functions[function.handle];
        Scope {
            module,
            info,
            exprs: &f.expressions,
            memo: vec![None; f.expressions.len()],
            aliasable: crate::alias::aliasable_loads(f),
            function: Some(function),
            last_computed: None,
            statement_span: Span::UNDEFINED,
        }
    }

    pub fn into_memo(self) -> Vec<Option<Operand>> {
        self.memo
    }

    /// How many expressions and statements read `h`.
    pub fn ref_count(&self, h: Handle<Expression>) -> usize {
        self.function
            .as_ref()
            .map_or(usize::MAX, |f| f.info[h].ref_count)
    }

    pub fn set(&mut self, h: Handle<Expression>, op: Operand) {
        self.memo[h.index()] = Some(op);
    }

    /// The best span for an error about `h`: its own, else the statement's, else the function's.
    pub fn span(&self, h: Handle<Expression>) -> Span {
        let own = self.exprs.get_span(h);
        if own.is_defined() {
            own
        } else if self.statement_span.is_defined() {
            self.statement_span
        } else {
            self.function.as_ref().map_or(Span::UNDEFINED, |f| f.span)
        }
    }

    pub fn unsupported(&self, h: Handle<Expression>, construct: &str) -> CompileError {
        CompileError::unsupported(construct, self.span(h))
    }

    pub fn inner(&self, h: Handle<Expression>) -> &'a TypeInner {
        let types = &self.module.types;
        match &self.function {
            Some(f) => f.info[h].ty.inner_with(types),
            None => self.info[h].inner_with(types),
        }
    }

    pub fn words(&self, h: Handle<Expression>) -> Result<u32, CompileError> {
        layout::words(self.module, self.inner(h)).map_err(|c| self.unsupported(h, &c))
    }

    fn scalar(&self, h: Handle<Expression>) -> Result<ScalarType, CompileError> {
        layout::element_scalar(self.inner(h))
            .ok_or_else(|| self.unsupported(h, "this operand type"))
    }

    fn components(&self, h: Handle<Expression>) -> u32 {
        layout::component_count(self.inner(h))
    }

    /// The type a pointer expression points to.
    pub fn pointee(&self, h: Handle<Expression>) -> Result<TypeInner, CompileError> {
        match *self.inner(h) {
            TypeInner::Pointer { base, .. } => Ok(self.module.types[base].inner.clone()),
            TypeInner::ValuePointer {
                size: Some(size),
                scalar,
                ..
            } => Ok(TypeInner::Vector { size, scalar }),
            TypeInner::ValuePointer {
                size: None, scalar, ..
            } => Ok(TypeInner::Scalar(scalar)),
            _ => Err(self.unsupported(h, "this pointer")),
        }
    }

    pub fn operand(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        if let Some(op) = self.memo[h.index()] {
            return Ok(op);
        }
        let op = self.compile(b, h)?;
        self.memo[h.index()] = Some(op);
        Ok(op)
    }

    pub fn value(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
    ) -> Result<(Slot, bool), CompileError> {
        let span = self.span(h);
        self.operand(b, h)?.expect_value(span)
    }

    pub fn place(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
    ) -> Result<Place, CompileError> {
        match self.operand(b, h)? {
            Operand::Pointer(place) => Ok(place),
            _ => Err(CompileError {
                message: "internal error: expected a pointer".into(),
                span: self.span(h),
            }),
        }
    }

    /// A global expression's operand (constants, override defaults).
    fn global_operand(
        &mut self,
        b: &mut Builder<'a>,
        g: Handle<Expression>,
        user: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        if self.function.is_none() {
            return self.operand(b, g);
        }
        b.global(g).map_err(|mut e| {
            if !e.span.is_defined() {
                e.span = self.span(user);
            }
            e
        })
    }

    /// The words `srcs` as one value: an alias when they are already contiguous.
    fn gather(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        konst: bool,
        srcs: &[Slot],
    ) -> Operand {
        if contiguous(srcs) {
            return Operand::Value {
                slot: srcs[0],
                konst,
            };
        }
        let dst = b.alloc(srcs.len() as u32);
        let first = b.code.len();
        if srcs.len() <= 4 {
            let mut src = [0; 4];
            src[..srcs.len()].copy_from_slice(srcs);
            b.emit(
                konst,
                Instr::Gather {
                    dst,
                    src,
                    n: srcs.len() as u8,
                },
            );
        } else {
            let mut i = 0;
            while i < srcs.len() {
                let mut j = i + 1;
                while j < srcs.len() && srcs[j] == srcs[j - 1] + 1 {
                    j += 1;
                }
                b.emit(
                    konst,
                    Instr::Copy {
                        dst: dst + i as u32,
                        src: srcs[i],
                        n: (j - i) as u32,
                    },
                );
                i = j;
            }
        }
        // One instruction computing the whole value may later write elsewhere instead.
        if !konst && b.code.len() == first + 1 {
            self.last_computed = Some((h, first));
        }
        Operand::Value { slot: dst, konst }
    }

    /// Allocates the result of `h` and emits the instruction `make` builds for it.
    fn op(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        konst: bool,
        make: impl FnOnce(Slot) -> Instr,
    ) -> Result<Operand, CompileError> {
        let dst = b.alloc(self.words(h)?);
        b.emit(konst, make(dst));
        if !konst {
            self.last_computed = Some((h, b.code.len() - 1));
        }
        Ok(Operand::Value { slot: dst, konst })
    }

    /// The value of a constant index, clamped to 0 below.
    fn constant_index(&self, b: &Builder<'a>, h: Handle<Expression>, slot: Slot) -> u32 {
        let bits = b.frame[slot as usize];
        match self.inner(h) {
            TypeInner::Scalar(s) if s.kind == ScalarKind::Sint => (bits as i32).max(0) as u32,
            _ => bits,
        }
    }

    fn compile(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        let module = self.module;
        let expr = &self.exprs[h];
        match *expr {
            Expression::Literal(literal) => {
                let bits = literal_bits(literal).map_err(|c| self.unsupported(h, c))?;
                let slot = b.alloc(1);
                b.frame[slot as usize] = bits;
                Ok(Operand::Value { slot, konst: true })
            }
            Expression::Constant(c) => self.global_operand(b, module.constants[c].init, h),
            Expression::Override(o) => match module.overrides[o].init {
                Some(init) => self.global_operand(b, init, h),
                None => Err(self.unsupported(
                    h,
                    "an override without a default value (the CPU sets no pipeline constants)",
                )),
            },
            Expression::ZeroValue(_) => {
                let slot = b.alloc(self.words(h)?);
                Ok(Operand::Value { slot, konst: true })
            }
            Expression::Compose { ref components, .. } => {
                self.words(h)?;
                let mut srcs = Vec::new();
                let mut konst = true;
                for &c in components {
                    let (slot, k) = self.value(b, c)?;
                    konst &= k;
                    srcs.extend(slot..slot + self.words(c)?);
                }
                Ok(self.gather(b, h, konst, &srcs))
            }
            Expression::Splat { size, value } => {
                let (slot, konst) = self.value(b, value)?;
                Ok(self.gather(b, h, konst, &vec![slot; size as usize]))
            }
            Expression::Swizzle {
                size,
                vector,
                pattern,
            } => {
                let (slot, konst) = self.value(b, vector)?;
                let srcs: Vec<Slot> = pattern[..size as usize]
                    .iter()
                    .map(|&p| slot + p as u32)
                    .collect();
                Ok(self.gather(b, h, konst, &srcs))
            }
            Expression::AccessIndex { base, index } => match self.operand(b, base)? {
                Operand::Value { slot, konst } => {
                    let (_, word, _) = layout::component(module, self.inner(base), index)
                        .map_err(|c| self.unsupported(h, &c))?;
                    Ok(Operand::Value {
                        slot: slot + word,
                        konst,
                    })
                }
                Operand::Pointer(mut place) => {
                    let pointee = self.pointee(base)?;
                    let (_, word, byte) = layout::component(module, &pointee, index)
                        .map_err(|c| self.unsupported(h, &c))?;
                    place.offset += if place.space == Space::Frame {
                        word
                    } else {
                        byte
                    };
                    Ok(Operand::Pointer(place))
                }
                _ => Err(self.unsupported(h, "indexing a texture or sampler")),
            },
            Expression::Access { base, index } => self.access(b, h, base, index),
            Expression::FunctionArgument(i) => match &self.function {
                // A texture or sampler parameter is the global this instance binds it to.
                Some(f) => match f.handles[i as usize] {
                    Some(g) => self.global_variable(b, h, g),
                    None => Ok(Operand::Value {
                        slot: f.params[i as usize],
                        konst: false,
                    }),
                },
                None => Err(self.unsupported(h, "a function argument outside a function")),
            },
            Expression::GlobalVariable(g) => self.global_variable(b, h, g),
            Expression::LocalVariable(l) => match &self.function {
                Some(f) => Ok(Operand::Pointer(Place {
                    space: Space::Frame,
                    offset: f.locals[l.index()],
                    dynamic: NO_SLOT,
                })),
                None => Err(self.unsupported(h, "a local variable outside a function")),
            },
            Expression::Load { pointer } => self.load(b, h, pointer),
            Expression::ImageSample {
                image,
                sampler,
                gather,
                coordinate,
                array_index,
                offset,
                level,
                depth_ref,
                clamp_to_edge,
            } => {
                if gather.is_some() {
                    return Err(self.unsupported(h, "textureGather"));
                }
                if depth_ref.is_some() {
                    return Err(self.unsupported(h, "textureSampleCompare (depth comparison)"));
                }
                let level = match level {
                    SampleLevel::Auto => {
                        return Err(self.unsupported(
                            h,
                            "textureSample (implicit derivatives; use textureSampleLevel)",
                        ));
                    }
                    SampleLevel::Bias(_) => {
                        return Err(self.unsupported(
                            h,
                            "textureSampleBias (implicit derivatives; use textureSampleLevel)",
                        ));
                    }
                    SampleLevel::Gradient { .. } => {
                        return Err(
                            self.unsupported(h, "textureSampleGrad (use textureSampleLevel)")
                        );
                    }
                    SampleLevel::Zero => NO_SLOT,
                    SampleLevel::Exact(level) => self.value(b, level)?.0,
                };
                if array_index.is_some() {
                    return Err(self.unsupported(h, "texture arrays"));
                }
                if offset.is_some() {
                    return Err(self.unsupported(h, "texture sampling with an offset"));
                }
                let tex = self.texture(b, h, image)?;
                let sampler = match self.operand(b, sampler)? {
                    Operand::Sampler(s) => s,
                    _ => return Err(self.unsupported(h, "this sampler")),
                };
                let coord = self.value(b, coordinate)?.0;
                self.op(b, h, false, |dst| Instr::TexSample {
                    dst,
                    tex,
                    sampler,
                    coord,
                    level,
                    clamp: clamp_to_edge,
                })
            }
            Expression::ImageLoad {
                image,
                coordinate,
                array_index,
                sample,
                level,
            } => {
                if sample.is_some() {
                    return Err(self.unsupported(h, "multisampled textures"));
                }
                if array_index.is_some() {
                    return Err(self.unsupported(h, "texture arrays"));
                }
                if let Some(level) = level {
                    self.require_level_zero(
                        b,
                        h,
                        level,
                        "textureLoad from a mip level other than a constant 0",
                    )?;
                }
                let tex = self.texture(b, h, image)?;
                let coord = self.value(b, coordinate)?.0;
                let signed = self.scalar(coordinate)? == ScalarType::I32;
                self.op(b, h, false, |dst| Instr::TexLoad {
                    dst,
                    tex,
                    coord,
                    signed,
                })
            }
            Expression::ImageQuery { image, query } => match query {
                ImageQuery::Size { level } => {
                    if let Some(level) = level {
                        self.require_level_zero(
                            b,
                            h,
                            level,
                            "textureDimensions of a mip level other than a constant 0",
                        )?;
                    }
                    let tex = self.texture(b, h, image)?;
                    self.op(b, h, false, |dst| Instr::TexSize { dst, tex })
                }
                ImageQuery::NumLevels => Err(self.unsupported(h, "textureNumLevels")),
                ImageQuery::NumLayers => Err(self.unsupported(h, "textureNumLayers")),
                ImageQuery::NumSamples => Err(self.unsupported(h, "textureNumSamples")),
            },
            Expression::Unary { op, expr } => {
                let (a, konst) = self.value(b, expr)?;
                let u = Un {
                    dst: 0,
                    a,
                    n: self.components(expr) as u8,
                };
                let st = self.scalar(expr)?;
                self.op(b, h, konst, |dst| {
                    let u = Un { dst, ..u };
                    match op {
                        UnaryOperator::Negate if st == ScalarType::F32 => Instr::NegF(u),
                        UnaryOperator::Negate => Instr::NegI(u),
                        UnaryOperator::LogicalNot => Instr::LogicalNot(u),
                        UnaryOperator::BitwiseNot => Instr::Not(u),
                    }
                })
            }
            Expression::Binary { op, left, right } => self.binary(b, h, op, left, right),
            Expression::Select {
                condition,
                accept,
                reject,
            } => self.select(b, h, condition, accept, reject),
            Expression::Relational { fun, argument } => {
                let (a, konst) = self.value(b, argument)?;
                let n = self.components(argument) as u8;
                self.op(b, h, konst, |dst| {
                    let u = Un { dst, a, n };
                    match fun {
                        RelationalFunction::All => Instr::All(u),
                        RelationalFunction::Any => Instr::Any(u),
                        RelationalFunction::IsNan => Instr::IsNan(u),
                        RelationalFunction::IsInf => Instr::IsInf(u),
                    }
                })
            }
            Expression::Math {
                fun,
                arg,
                arg1,
                arg2,
                arg3,
            } => self.math(b, h, fun, [Some(arg), arg1, arg2, arg3]),
            Expression::As {
                expr,
                kind,
                convert,
            } => self.convert(b, h, expr, kind, convert),
            Expression::CallResult(_) => Err(CompileError {
                message: "internal error: a call result used before its call".into(),
                span: self.span(h),
            }),
            Expression::Derivative { axis, ctrl, .. } => {
                let name = match axis {
                    naga::DerivativeAxis::X => "dpdx",
                    naga::DerivativeAxis::Y => "dpdy",
                    naga::DerivativeAxis::Width => "fwidth",
                };
                let variant = match ctrl {
                    naga::DerivativeControl::Coarse => "Coarse",
                    naga::DerivativeControl::Fine => "Fine",
                    naga::DerivativeControl::None => "",
                };
                Err(self.unsupported(
                    h,
                    &format!("{name}{variant} (derivatives need neighbouring pixels)"),
                ))
            }
            Expression::AtomicResult { .. } => Err(self.unsupported(h, "atomics")),
            Expression::WorkGroupUniformLoadResult { .. } => {
                Err(self.unsupported(h, "workgroupUniformLoad"))
            }
            Expression::ArrayLength(_) => {
                Err(self.unsupported(h, "arrayLength (runtime-sized arrays)"))
            }
            Expression::RayQueryVertexPositions { .. }
            | Expression::RayQueryProceedResult
            | Expression::RayQueryGetIntersection { .. } => Err(self.unsupported(h, "ray queries")),
            Expression::SubgroupBallotResult | Expression::SubgroupOperationResult { .. } => {
                Err(self.unsupported(h, "subgroup operations"))
            }
            Expression::CooperativeLoad { .. } | Expression::CooperativeMultiplyAdd { .. } => {
                Err(self.unsupported(h, "cooperative matrices"))
            }
        }
    }

    fn require_level_zero(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        level: Handle<Expression>,
        what: &str,
    ) -> Result<(), CompileError> {
        match self.value(b, level)? {
            (slot, true) if b.frame[slot as usize] == 0 => Ok(()),
            _ => Err(self.unsupported(h, what)),
        }
    }

    fn texture(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        image: Handle<Expression>,
    ) -> Result<u32, CompileError> {
        match self.operand(b, image)? {
            Operand::Texture(t) => Ok(t),
            _ => Err(self.unsupported(h, "this texture")),
        }
    }

    fn global_variable(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        g: Handle<naga::GlobalVariable>,
    ) -> Result<Operand, CompileError> {
        use naga::AddressSpace as A;
        let var = &self.module.global_variables[g];
        let binding = var.binding.as_ref().map(|rb| (rb.group, rb.binding));
        let need_binding = || self.unsupported(h, "a resource without @group/@binding");
        match var.space {
            A::Uniform => {
                let uniform = b.binding_id(BindingKind::Uniform, binding.ok_or_else(need_binding)?);
                Ok(Operand::Pointer(Place {
                    space: Space::Uniform(uniform),
                    offset: 0,
                    dynamic: NO_SLOT,
                }))
            }
            A::Handle => match self.module.types[var.ty].inner {
                TypeInner::Image {
                    dim,
                    arrayed,
                    class,
                } => match texture_name(dim, arrayed, class) {
                    Some(name) => Err(self.unsupported(h, name)),
                    None => Ok(Operand::Texture(b.binding_id(
                        BindingKind::Texture,
                        binding.ok_or_else(need_binding)?,
                    ))),
                },
                TypeInner::Sampler { comparison: false } => Ok(Operand::Sampler(
                    b.binding_id(BindingKind::Sampler, binding.ok_or_else(need_binding)?),
                )),
                TypeInner::Sampler { comparison: true } => {
                    Err(self.unsupported(h, "sampler_comparison"))
                }
                TypeInner::BindingArray { .. } => Err(self.unsupported(h, "binding arrays")),
                _ => Err(self.unsupported(h, "acceleration structures")),
            },
            A::Private => match b.private_slots.get(&g) {
                Some(&offset) => Ok(Operand::Pointer(Place {
                    space: Space::Frame,
                    offset,
                    dynamic: NO_SLOT,
                })),
                None => Err(CompileError {
                    message: "internal error: an unallocated private global".into(),
                    span: self.span(h),
                }),
            },
            A::Function => Err(self.unsupported(h, "a function-space global")),
            A::WorkGroup => Err(self.unsupported(h, "workgroup variables")),
            A::Storage { .. } => Err(self.unsupported(h, "storage buffers")),
            A::Immediate => Err(self.unsupported(h, "immediate data (push constants)")),
            A::TaskPayload => Err(self.unsupported(h, "task payloads")),
            A::RayPayload | A::IncomingRayPayload => Err(self.unsupported(h, "ray payloads")),
        }
    }

    fn access(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        base: Handle<Expression>,
        index: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        let module = self.module;
        let base_op = self.operand(b, base)?;
        let (index_slot, index_konst) = self.value(b, index)?;
        let signed = self.scalar(index)? == ScalarType::I32;
        let constant = index_konst.then(|| self.constant_index(b, index, index_slot));
        match base_op {
            Operand::Value { slot, konst } => {
                let ix = layout::indexed(module, self.inner(base))
                    .map_err(|c| self.unsupported(h, &c))?;
                if let Some(i) = constant {
                    return Ok(Operand::Value {
                        slot: slot + i.min(ix.len - 1) * ix.word_stride,
                        konst,
                    });
                }
                let desc = b.tables.dyn_index.len() as u32;
                b.tables.dyn_index.push(DynIndex {
                    len: ix.len,
                    stride: ix.word_stride,
                    n: ix.word_stride,
                    signed,
                });
                self.op(b, h, false, |dst| Instr::CopyDyn {
                    dst,
                    base: slot,
                    index: index_slot,
                    desc,
                })
            }
            Operand::Pointer(mut place) => {
                let pointee = self.pointee(base)?;
                let ix = layout::indexed(module, &pointee).map_err(|c| self.unsupported(h, &c))?;
                let stride = if place.space == Space::Frame {
                    ix.word_stride
                } else {
                    ix.byte_stride
                };
                if let Some(i) = constant {
                    place.offset += i.min(ix.len - 1) * stride;
                    return Ok(Operand::Pointer(place));
                }
                let desc = b.tables.dyn_index.len() as u32;
                b.tables.dyn_index.push(DynIndex {
                    len: ix.len,
                    stride,
                    n: 0,
                    signed,
                });
                let dst = b.alloc(1);
                b.emit(
                    false,
                    Instr::AddrIndex {
                        dst,
                        prev: place.dynamic,
                        index: index_slot,
                        desc,
                    },
                );
                place.dynamic = dst;
                Ok(Operand::Pointer(place))
            }
            _ => Err(self.unsupported(h, "indexing a texture or sampler")),
        }
    }

    fn load(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        pointer: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        let place = self.place(b, pointer)?;
        let n = self.words(h)?;
        match place.space {
            Space::Frame if place.dynamic == NO_SLOT && self.aliasable[h.index()] => {
                Ok(Operand::Value {
                    slot: place.offset,
                    konst: false,
                })
            }
            Space::Frame if place.dynamic == NO_SLOT => self.op(b, h, false, |dst| Instr::Copy {
                dst,
                src: place.offset,
                n,
            }),
            Space::Frame => self.op(b, h, false, |dst| Instr::LoadDyn {
                dst,
                base: place.offset,
                addr: place.dynamic,
                n,
            }),
            Space::Uniform(uniform) => {
                let pointee = self.pointee(pointer)?;
                let plan = b
                    .uniform_plan(&pointee)
                    .map_err(|c| self.unsupported(h, &c))?;
                let (offset, addr) = (place.offset, place.dynamic);
                match b.single_run(plan) {
                    Some(n) => self.op(b, h, false, |dst| Instr::LoadUniformWords {
                        dst,
                        uniform,
                        offset,
                        addr,
                        n,
                    }),
                    None => self.op(b, h, false, |dst| Instr::LoadUniform {
                        dst,
                        uniform,
                        offset,
                        addr,
                        plan,
                    }),
                }
            }
        }
    }

    fn binary(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        op: BinaryOperator,
        left: Handle<Expression>,
        right: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        let (a, ka) = self.value(b, left)?;
        let (bb, kb) = self.value(b, right)?;
        let konst = ka && kb;
        let (lt, rt) = (self.inner(left), self.inner(right));
        use TypeInner as T;
        if op == BinaryOperator::Multiply {
            match (lt, rt) {
                (&T::Matrix { columns, rows, .. }, &T::Matrix { columns: cols, .. }) => {
                    return self.op(b, h, konst, |dst| Instr::MatMat {
                        dst,
                        a,
                        b: bb,
                        rows: rows as u8,
                        inner: columns as u8,
                        cols: cols as u8,
                    });
                }
                (&T::Matrix { columns, rows, .. }, &T::Vector { .. }) => {
                    return self.op(b, h, konst, |dst| Instr::MatVec {
                        dst,
                        m: a,
                        v: bb,
                        cols: columns as u8,
                        rows: rows as u8,
                    });
                }
                (&T::Vector { .. }, &T::Matrix { columns, rows, .. }) => {
                    return self.op(b, h, konst, |dst| Instr::VecMat {
                        dst,
                        v: a,
                        m: bb,
                        cols: columns as u8,
                        rows: rows as u8,
                    });
                }
                _ => {}
            }
        }
        // Componentwise, a scalar operand broadcasting over the other's components.
        let (ca, cb) = (self.components(left), self.components(right));
        let st = self.scalar(left)?;
        let make = binary_instr(op, st)
            .ok_or_else(|| self.unsupported(h, "this operator on these types"))?;
        self.op(b, h, konst, |dst| {
            make(Bin {
                dst,
                a,
                b: bb,
                n: ca.max(cb) as u8,
                sa: stride(ca),
                sb: stride(cb),
            })
        })
    }

    fn select(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        condition: Handle<Expression>,
        accept: Handle<Expression>,
        reject: Handle<Expression>,
    ) -> Result<Operand, CompileError> {
        let (c, kc) = self.value(b, condition)?;
        let (a, ka) = self.value(b, accept)?;
        let (r, kr) = self.value(b, reject)?;
        let n = self.words(h)?;
        let konst = kc && ka && kr;
        if n <= 255 {
            let sa = stride(self.components(condition));
            return self.op(b, h, konst, |dst| {
                Instr::Select(Tern {
                    dst,
                    a: c,
                    b: a,
                    c: r,
                    n: n as u8,
                    sa,
                    sb: 1,
                    sc: 1,
                })
            });
        }
        // A large value under a scalar condition: branch around two copies.
        let dst = b.alloc(n);
        if konst {
            let src = if b.frame[c as usize] != 0 { a } else { r };
            b.emit(true, Instr::Copy { dst, src, n });
        } else {
            let skip = b.push(Instr::JumpIfNot { cond: c, target: 0 });
            b.push(Instr::Copy { dst, src: a, n });
            let done = b.push(Instr::Jump(0));
            let here = b.here();
            b.code[skip] = Instr::JumpIfNot {
                cond: c,
                target: here,
            };
            b.push(Instr::Copy { dst, src: r, n });
            let here = b.here();
            b.code[done] = Instr::Jump(here);
        }
        Ok(Operand::Value { slot: dst, konst })
    }

    fn math(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        fun: MathFunction,
        args: [Option<Handle<Expression>>; 4],
    ) -> Result<Operand, CompileError> {
        use MathFunction as M;
        let mut slots = [0; 4];
        let mut strides = [1; 4];
        let mut konst = true;
        let arg = args[0].expect("every builtin has an argument");
        let n = self.components(arg);
        for (i, a) in args.iter().enumerate() {
            if let Some(a) = *a {
                let (slot, k) = self.value(b, a)?;
                slots[i] = slot;
                konst &= k;
                if n > 1 && self.components(a) == 1 {
                    strides[i] = 0;
                }
            }
        }
        let st = self.scalar(arg)?;
        let [s0, s1, s2, s3] = slots;
        let n8 = n as u8;
        let un = |dst| Un { dst, a: s0, n: n8 };
        let bin = |dst| Bin {
            dst,
            a: s0,
            b: s1,
            n: n8,
            sa: strides[0],
            sb: strides[1],
        };
        let tern = |dst| Tern {
            dst,
            a: s0,
            b: s1,
            c: s2,
            n: n8,
            sa: strides[0],
            sb: strides[1],
            sc: strides[2],
        };
        let float = st == ScalarType::F32;
        let signed = st == ScalarType::I32;
        if let Some(f1) = float1(fun) {
            return self.op(b, h, konst, |dst| Instr::Float1(f1, un(dst)));
        }
        if let Some(p) = pack_op(fun) {
            let input = p.input_words();
            return self.op(b, h, konst, |dst| {
                Instr::Pack(
                    p,
                    Un {
                        dst,
                        a: s0,
                        n: input,
                    },
                )
            });
        }
        if fun == M::Abs && st == ScalarType::U32 {
            return Ok(Operand::Value { slot: s0, konst });
        }
        let d = b.alloc(self.words(h)?);
        let instr = match fun {
            M::Abs if float => Instr::Float1(F1::Abs, un(d)),
            M::Abs => Instr::Int1(I1::AbsS, un(d)),
            M::Sign if float => Instr::Float1(F1::Sign, un(d)),
            M::Sign => Instr::Int1(I1::SignS, un(d)),
            M::Min if float => Instr::Float2(F2::Min, bin(d)),
            M::Min => Instr::Int2(if signed { I2::MinS } else { I2::MinU }, bin(d)),
            M::Max if float => Instr::Float2(F2::Max, bin(d)),
            M::Max => Instr::Int2(if signed { I2::MaxS } else { I2::MaxU }, bin(d)),
            M::Clamp if float => Instr::Float3(F3::Clamp, tern(d)),
            M::Clamp => Instr::Int3(if signed { I3::ClampS } else { I3::ClampU }, tern(d)),
            M::Atan2 => Instr::Float2(F2::Atan2, bin(d)),
            M::Pow => Instr::Float2(F2::Pow, bin(d)),
            M::Step => Instr::Float2(F2::Step, bin(d)),
            M::Mix => Instr::Float3(F3::Mix, tern(d)),
            M::SmoothStep => Instr::Float3(F3::SmoothStep, tern(d)),
            M::Fma => Instr::Float3(F3::Fma, tern(d)),
            M::Modf => Instr::Modf(un(d)),
            M::Frexp => Instr::Frexp(un(d)),
            M::Ldexp => Instr::Ldexp(bin(d)),
            M::Dot if float => Instr::DotF(bin(d)),
            M::Dot => Instr::DotI(bin(d)),
            M::Cross => Instr::Cross(bin(d)),
            M::Distance => Instr::Distance(bin(d)),
            M::Length => Instr::Length(un(d)),
            M::Normalize => Instr::Normalize(un(d)),
            M::FaceForward => Instr::FaceForward(tern(d)),
            M::Reflect => Instr::Reflect(bin(d)),
            M::Refract => Instr::Refract(tern(d)),
            M::Transpose | M::Determinant => {
                let TypeInner::Matrix { columns, rows, .. } = *self.inner(arg) else {
                    return Err(self.unsupported(h, "this matrix"));
                };
                let (cols, rows) = (columns as u8, rows as u8);
                if fun == M::Transpose {
                    Instr::Transpose {
                        dst: d,
                        m: s0,
                        cols,
                        rows,
                    }
                } else {
                    Instr::Determinant {
                        dst: d,
                        m: s0,
                        n: cols,
                    }
                }
            }
            M::CountTrailingZeros => Instr::Int1(I1::CountTrailingZeros, un(d)),
            M::CountLeadingZeros => Instr::Int1(I1::CountLeadingZeros, un(d)),
            M::CountOneBits => Instr::Int1(I1::CountOneBits, un(d)),
            M::ReverseBits => Instr::Int1(I1::ReverseBits, un(d)),
            M::FirstTrailingBit => Instr::Int1(I1::FirstTrailingBit, un(d)),
            M::FirstLeadingBit => Instr::Int1(
                if signed {
                    I1::FirstLeadingBitS
                } else {
                    I1::FirstLeadingBitU
                },
                un(d),
            ),
            M::ExtractBits => Instr::ExtractBits {
                dst: d,
                e: s0,
                offset: s1,
                count: s2,
                n: n8,
                signed,
            },
            M::InsertBits => Instr::InsertBits {
                dst: d,
                e: s0,
                newbits: s1,
                offset: s2,
                count: s3,
                n: n8,
            },
            other => return Err(self.unsupported(h, unsupported_math(other))),
        };
        b.emit(konst, instr);
        if !konst {
            self.last_computed = Some((h, b.code.len() - 1));
        }
        Ok(Operand::Value { slot: d, konst })
    }

    fn convert(
        &mut self,
        b: &mut Builder<'a>,
        h: Handle<Expression>,
        expr: Handle<Expression>,
        kind: ScalarKind,
        convert: Option<u8>,
    ) -> Result<Operand, CompileError> {
        let (a, konst) = self.value(b, expr)?;
        let alias = Operand::Value { slot: a, konst };
        // A bitcast keeps the words: every supported scalar is 32 bits wide.
        let Some(width) = convert else {
            return Ok(alias);
        };
        let from = self.scalar(expr)?;
        let to = layout::scalar_type(naga::Scalar { kind, width })
            .map_err(|c| self.unsupported(h, &c))?;
        use ScalarType as S;
        let conv = match (from, to) {
            _ if from == to => return Ok(alias),
            // Two's complement reinterpretation, and bools already are 0/1.
            (S::I32, S::U32) | (S::U32, S::I32) | (S::Bool, S::I32 | S::U32) => return Ok(alias),
            (S::F32, S::I32) => Conv::F2S,
            (S::F32, S::U32) => Conv::F2U,
            (S::I32, S::F32) => Conv::S2F,
            (S::U32, S::F32) => Conv::U2F,
            (S::F32, S::Bool) => Conv::F2B,
            (S::I32 | S::U32, S::Bool) => Conv::I2B,
            (S::Bool, S::F32) => Conv::B2F,
            _ => return Err(self.unsupported(h, "this conversion")),
        };
        let n = self.components(expr) as u8;
        self.op(b, h, konst, |dst| Instr::Convert(conv, Un { dst, a, n }))
    }
}
