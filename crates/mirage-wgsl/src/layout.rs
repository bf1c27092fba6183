//! How naga types map onto frame words (packed, no padding) and onto uniform bytes (WGSL's
//! layout as naga computed it: member offsets, array strides, matrix column alignment).
//! Errors are the unsupported construct's name.

use naga::{ArraySize, Module, Scalar, ScalarKind, StructMember, TypeInner};

use crate::instr::Run;
use crate::value::{ScalarType, Shape, ValueType};

pub(crate) fn scalar_type(s: Scalar) -> Result<ScalarType, String> {
    Ok(match (s.kind, s.width) {
        (ScalarKind::Float, 4) => ScalarType::F32,
        (ScalarKind::Sint, 4) => ScalarType::I32,
        (ScalarKind::Uint, 4) => ScalarType::U32,
        (ScalarKind::Bool, _) => ScalarType::Bool,
        (ScalarKind::Float, 2) => return Err("f16".into()),
        (ScalarKind::Float, _) => return Err("f64".into()),
        (ScalarKind::Sint, 8) => return Err("i64".into()),
        (ScalarKind::Uint, 8) => return Err("u64".into()),
        (ScalarKind::Sint | ScalarKind::Uint, _) => return Err("16-bit integers".into()),
        (ScalarKind::AbstractInt | ScalarKind::AbstractFloat, _) => {
            return Err("abstract numeric types (naga left a value unconcretised)".into());
        }
    })
}

fn array_len(size: ArraySize) -> Result<u32, String> {
    match size {
        ArraySize::Constant(n) => Ok(n.get()),
        ArraySize::Pending(_) => Err("override-sized arrays".into()),
        ArraySize::Dynamic => Err("runtime-sized arrays".into()),
    }
}

fn matrix_scalar(scalar: Scalar) -> Result<(), String> {
    match scalar_type(scalar)? {
        ScalarType::F32 => Ok(()),
        _ => Err("non-f32 matrices".into()),
    }
}

/// What a value of a type that is not a plain value (a handle, a pointer…) is called.
fn not_a_value(inner: &TypeInner) -> String {
    match inner {
        TypeInner::Atomic(_) => "atomics",
        TypeInner::Pointer { .. } | TypeInner::ValuePointer { .. } => "pointers as values",
        TypeInner::Image { .. } => "textures as values",
        TypeInner::Sampler { .. } => "samplers as values",
        TypeInner::AccelerationStructure { .. } | TypeInner::RayQuery { .. } => "ray queries",
        TypeInner::BindingArray { .. } => "binding arrays",
        TypeInner::CooperativeMatrix { .. } => "cooperative matrices",
        _ => "this type",
    }
    .into()
}

pub(crate) fn shape(module: &Module, inner: &TypeInner) -> Result<Shape, String> {
    Ok(match *inner {
        TypeInner::Scalar(s) => Shape::Scalar(scalar_type(s)?),
        TypeInner::Vector { size, scalar } => Shape::Vector(size as u8, scalar_type(scalar)?),
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            matrix_scalar(scalar)?;
            Shape::Matrix {
                columns: columns as u8,
                rows: rows as u8,
            }
        }
        TypeInner::Array { base, size, .. } => Shape::Array(
            Box::new(shape(module, &module.types[base].inner)?),
            array_len(size)?,
        ),
        TypeInner::Struct { ref members, .. } => Shape::Struct(
            members
                .iter()
                .map(|m| shape(module, &module.types[m.ty].inner))
                .collect::<Result<_, _>>()?,
        ),
        ref other => return Err(not_a_value(other)),
    })
}

/// Frame words of a value of this type.
pub(crate) fn words(module: &Module, inner: &TypeInner) -> Result<u32, String> {
    Ok(match *inner {
        TypeInner::Scalar(s) => {
            scalar_type(s)?;
            1
        }
        TypeInner::Vector { size, scalar } => {
            scalar_type(scalar)?;
            size as u32
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            matrix_scalar(scalar)?;
            columns as u32 * rows as u32
        }
        TypeInner::Array { base, size, .. } => {
            array_len(size)? * words(module, &module.types[base].inner)?
        }
        TypeInner::Struct { ref members, .. } => {
            let mut total = 0;
            for m in members {
                total += words(module, &module.types[m.ty].inner)?;
            }
            total
        }
        ref other => return Err(not_a_value(other)),
    })
}

pub(crate) fn value_type(
    module: &Module,
    ty: naga::Handle<naga::Type>,
) -> Result<ValueType, String> {
    Ok(match module.types[ty].inner {
        TypeInner::Scalar(s) => ValueType::Scalar(scalar_type(s)?),
        TypeInner::Vector { size, scalar } => ValueType::Vector(size as u8, scalar_type(scalar)?),
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            matrix_scalar(scalar)?;
            ValueType::Matrix {
                columns: columns as u8,
                rows: rows as u8,
            }
        }
        ref other => {
            shape(module, other)?;
            ValueType::Other(ty)
        }
    })
}

/// The scalar type of a scalar, vector or matrix.
pub(crate) fn element_scalar(inner: &TypeInner) -> Option<ScalarType> {
    match *inner {
        TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. } => scalar_type(s).ok(),
        TypeInner::Matrix { .. } => Some(ScalarType::F32),
        _ => None,
    }
}

/// Components of a scalar (1), vector or matrix (C×R).
pub(crate) fn component_count(inner: &TypeInner) -> u32 {
    match *inner {
        TypeInner::Vector { size, .. } => size as u32,
        TypeInner::Matrix { columns, rows, .. } => columns as u32 * rows as u32,
        _ => 1,
    }
}

/// Byte distance between a matrix's columns in a uniform buffer (vecR's alignment).
fn column_stride(rows: naga::VectorSize) -> u32 {
    if rows == naga::VectorSize::Bi { 8 } else { 16 }
}

/// What indexing a vector, matrix or array gives.
pub(crate) struct Indexed {
    pub elem: TypeInner,
    pub len: u32,
    pub word_stride: u32,
    pub byte_stride: u32,
}

pub(crate) fn indexed(module: &Module, inner: &TypeInner) -> Result<Indexed, String> {
    Ok(match *inner {
        TypeInner::Vector { size, scalar } => Indexed {
            elem: TypeInner::Scalar(scalar),
            len: size as u32,
            word_stride: 1,
            byte_stride: 4,
        },
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => Indexed {
            elem: TypeInner::Vector { size: rows, scalar },
            len: columns as u32,
            word_stride: rows as u32,
            byte_stride: column_stride(rows),
        },
        TypeInner::Array { base, size, stride } => {
            let elem = module.types[base].inner.clone();
            Indexed {
                len: array_len(size)?,
                word_stride: words(module, &elem)?,
                byte_stride: stride,
                elem,
            }
        }
        ref other => return Err(not_a_value(other)),
    })
}

/// Element or member `index` of a composite: its type and its word and byte offsets.
pub(crate) fn component(
    module: &Module,
    inner: &TypeInner,
    index: u32,
) -> Result<(TypeInner, u32, u32), String> {
    if let TypeInner::Struct { ref members, .. } = *inner {
        return member(module, members, index as usize);
    }
    let ix = indexed(module, inner)?;
    let i = index.min(ix.len - 1);
    Ok((ix.elem, i * ix.word_stride, i * ix.byte_stride))
}

fn member(
    module: &Module,
    members: &[StructMember],
    index: usize,
) -> Result<(TypeInner, u32, u32), String> {
    let mut word = 0;
    for m in &members[..index] {
        word += words(module, &module.types[m.ty].inner)?;
    }
    let m = &members[index];
    Ok((module.types[m.ty].inner.clone(), word, m.offset))
}

/// Appends the runs that decode a value of this type from uniform bytes at `byte` into frame
/// words at `word`, merging runs that are contiguous in both.
pub(crate) fn uniform_runs(
    module: &Module,
    inner: &TypeInner,
    byte: u32,
    word: u32,
    out: &mut Vec<Run>,
) -> Result<(), String> {
    match *inner {
        TypeInner::Scalar(s) => {
            scalar_type(s)?;
            push_run(out, byte, word, 1);
        }
        TypeInner::Vector { size, scalar } => {
            scalar_type(scalar)?;
            push_run(out, byte, word, size as u32);
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            matrix_scalar(scalar)?;
            for c in 0..columns as u32 {
                push_run(
                    out,
                    byte + c * column_stride(rows),
                    word + c * rows as u32,
                    rows as u32,
                );
            }
        }
        TypeInner::Array { .. } => {
            let ix = indexed(module, inner)?;
            for i in 0..ix.len {
                uniform_runs(
                    module,
                    &ix.elem,
                    byte + i * ix.byte_stride,
                    word + i * ix.word_stride,
                    out,
                )?;
            }
        }
        TypeInner::Struct { ref members, .. } => {
            for i in 0..members.len() {
                let (member, w, b) = member(module, members, i)?;
                uniform_runs(module, &member, byte + b, word + w, out)?;
            }
        }
        ref other => return Err(not_a_value(other)),
    }
    Ok(())
}

fn push_run(out: &mut Vec<Run>, byte: u32, word: u32, count: u32) {
    match out.last_mut() {
        Some(last) if last.byte + 4 * last.count == byte && last.word + last.count == word => {
            last.count += count
        }
        _ => out.push(Run { byte, word, count }),
    }
}
