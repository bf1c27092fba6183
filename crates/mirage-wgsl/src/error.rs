//! Errors of compiling and of calling a program.

use crate::value::ValueType;

/// Compiling failed: an unsupported construct (the message names it as a WGSL author knows it)
/// or an entry that is not a regular function of the module.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
#[error("{message}")]
pub struct CompileError {
    pub message: String,
    /// The offending expression or statement; the enclosing function's span when naga has
    /// nothing finer; `Span::UNDEFINED` only when the module has no span for it at all.
    pub span: naga::Span,
}

impl CompileError {
    pub(crate) fn unsupported(construct: &str, span: naga::Span) -> CompileError {
        CompileError {
            message: format!("unsupported on the CPU: {construct}"),
            span,
        }
    }
}

/// A call failed. Every variant is the caller's or the shader's doing; none leaves the
/// program unusable.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum RuntimeError {
    /// The call ran more than [`crate::LOOP_LIMIT`] loop iterations, all loops together.
    #[error("the call ran more than {} loop iterations", crate::LOOP_LIMIT)]
    LoopLimit,
    #[error("the function takes {expected} arguments, got {got}")]
    ArgumentCount { expected: usize, got: usize },
    #[error("argument {index} is not a {expected:?}")]
    ArgumentType { index: usize, expected: ValueType },
    #[error("no bytes were given for the uniform at @group({group}) @binding({binding})")]
    MissingUniform { group: u32, binding: u32 },
    #[error(
        "the uniform at @group({group}) @binding({binding}) has {len} bytes; its type needs {needed}"
    )]
    UniformTooShort {
        group: u32,
        binding: u32,
        len: usize,
        needed: usize,
    },
}
