//! The public face: a compiled function and its calls.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::compile;
use crate::env::Env;
use crate::error::{CompileError, RuntimeError};
use crate::exec;
use crate::instr::{Instr, Slot, Tables};
use crate::value::{Components, ScalarType, Shape, Value, ValueType};

/// A function of a validated module, compiled once for the CPU.
pub struct Program {
    /// Identifies this program's frames in the per-thread cache.
    id: u64,
    code: Box<[Instr]>,
    /// Every call starts from this frame: constants evaluated, everything else zero.
    initial_frame: Box<[u32]>,
    tables: Tables,
    /// (first word, layout, words) of each parameter.
    params: Vec<(Slot, Shape, usize)>,
    param_types: Vec<ValueType>,
    result: Option<(Slot, Shape)>,
    result_words: usize,
    result_type: Option<ValueType>,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Frames cached per thread, so that a call allocates nothing and does not re-copy constants.
/// A few programs can alternate on one thread (a graph running several nodes per pixel).
const CACHED_FRAMES: usize = 8;

thread_local! {
    static FRAMES: RefCell<Vec<(u64, Vec<u32>)>> = const { RefCell::new(Vec::new()) };
}

impl Program {
    /// Compiles `entry`, a regular function of `module` (not an entry point; `module.functions`),
    /// and every function it calls. `info` is naga's validation result of the same module.
    /// Anything outside the supported subset is an error naming the construct, with the span
    /// of the offending expression or statement.
    pub fn new(
        module: &naga::Module,
        info: &naga::valid::ModuleInfo,
        entry: &str,
    ) -> Result<Program, CompileError> {
        let compiled = compile::compile(module, info, entry)?;
        Ok(Program {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            code: compiled.code.into_boxed_slice(),
            initial_frame: compiled.frame.into_boxed_slice(),
            tables: compiled.tables,
            params: compiled
                .params
                .into_iter()
                .map(|(slot, shape)| (slot, shape.clone(), shape.words()))
                .collect(),
            result_words: compiled.result.as_ref().map_or(0, |r| r.1.words()),
            param_types: compiled.param_types,
            result_type: compiled.result.as_ref().map(|r| r.2),
            result: compiled.result.map(|(slot, shape, _)| (slot, shape)),
        })
    }

    /// The entry's parameters' types and its return type, so the caller can check a signature.
    pub fn signature(&self) -> (&[ValueType], Option<ValueType>) {
        (&self.param_types, self.result_type)
    }

    /// Calls the entry with `args` (one per parameter, of its type). A function without a
    /// result returns `Value::Struct(vec![])`.
    pub fn call(&self, args: &[Value], env: &Env<'_>) -> Result<Value, RuntimeError> {
        if args.len() != self.params.len() {
            return Err(RuntimeError::ArgumentCount {
                expected: self.params.len(),
                got: args.len(),
            });
        }
        // Results up to a matrix come out as words and become a Value after the frame is
        // released; the large `Result<Value, _>` is then built once, in place.
        let mut words = [0u32; INLINE_RESULT_WORDS];
        let mut large = None;
        FRAMES
            .with(|cell| {
                let mut cached;
                let mut fresh;
                let frame: &mut [u32] = match cell.try_borrow_mut() {
                    Ok(frames) => {
                        cached = frames;
                        self.cached_frame(&mut cached)
                    }
                    // Re-entered from inside a call (a `Textures` implementation calling a program).
                    Err(_) => {
                        fresh = self.initial_frame.to_vec();
                        &mut fresh
                    }
                };
                self.write_args(frame, args)?;
                exec::run(&self.code, frame, env, &self.tables)?;
                if let Some((slot, shape)) = &self.result {
                    let n = self.result_words;
                    if n <= INLINE_RESULT_WORDS {
                        // A loop, not copy_from_slice: memcpy's call costs more than these few words.
                        for (w, f) in words
                            .iter_mut()
                            .zip(&frame[*slot as usize..*slot as usize + n])
                        {
                            *w = *f;
                        }
                    } else {
                        large = Some(shape.read(&frame[*slot as usize..]));
                    }
                }
                Ok(())
            })
            .map_err(|e: Box<RuntimeError>| *e)?;
        Ok(match (&self.result, large) {
            (_, Some(value)) => value,
            (Some((_, shape)), None) => shape.read(&words),
            (None, None) => Value::Struct(Vec::new()),
        })
    }

    #[inline]
    fn cached_frame<'f>(&self, frames: &'f mut Vec<(u64, Vec<u32>)>) -> &'f mut [u32] {
        let index = match frames.iter().position(|(id, _)| *id == self.id) {
            Some(i) => i,
            None => {
                let mut frame = if frames.len() == CACHED_FRAMES {
                    frames.remove(0).1
                } else {
                    Vec::new()
                };
                frame.clear();
                frame.extend_from_slice(&self.initial_frame);
                frames.push((self.id, frame));
                frames.len() - 1
            }
        };
        &mut frames[index].1
    }

    #[inline]
    fn write_args(&self, frame: &mut [u32], args: &[Value]) -> Result<(), Box<RuntimeError>> {
        for (index, ((slot, shape, words), arg)) in self.params.iter().zip(args).enumerate() {
            let out = &mut frame[*slot as usize..*slot as usize + *words];
            let written = match (shape, arg) {
                // The usual pixel arguments, without the general walk.
                (
                    Shape::Vector(n, ScalarType::F32),
                    Value::Vector {
                        len,
                        components: Components::F32(c),
                    },
                ) if len == n => {
                    out.iter_mut().zip(c).for_each(|(o, x)| *o = x.to_bits());
                    true
                }
                (Shape::Scalar(ScalarType::F32), Value::F32(x)) => {
                    out[0] = x.to_bits();
                    true
                }
                _ => shape.write(arg, out),
            };
            if !written {
                return Err(Box::new(RuntimeError::ArgumentType {
                    index,
                    expected: self.param_types[index],
                }));
            }
        }
        Ok(())
    }
}

/// Results of at most this many words (up to a mat4x4) avoid building a `Value` under the
/// frame's borrow.
const INLINE_RESULT_WORDS: usize = 16;

impl std::fmt::Debug for Program {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Program")
            .field("signature", &self.signature())
            .field("instructions", &self.code.len())
            .field("frame_words", &self.initial_frame.len())
            .finish_non_exhaustive()
    }
}

impl Program {
    #[doc(hidden)]
    pub fn disassemble(&self) -> String {
        self.code
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{i:3}: {c:?}\n"))
            .collect()
    }
}
