//! Runs a WGSL function on the CPU from naga's IR: the CPU side of mirage's WGSL-only nodes.
//!
//! A [`Program`] compiles one regular function of a validated [`naga::Module`] (and every
//! function it calls) once, then runs it per pixel from any number of threads. The GPU runs the
//! same WGSL as is; this crate makes the CPU agree with it.
//!
//! ```
//! use mirage_wgsl::{Env, NoTextures, Program, Value};
//!
//! let src = "
//!     struct Params { gain: f32 }
//!     @group(0) @binding(0) var<uniform> params: Params;
//!     fn brighten(c: vec4<f32>) -> vec4<f32> { return vec4(c.rgb * params.gain, c.a); }
//! ";
//! let module = naga::front::wgsl::parse_str(src).unwrap();
//! let info = naga::valid::Validator::new(
//!     naga::valid::ValidationFlags::all(),
//!     naga::valid::Capabilities::all(),
//! )
//! .validate(&module)
//! .unwrap();
//! let program = Program::new(&module, &info, "brighten").unwrap();
//! let gain = 2.0f32.to_le_bytes();
//! let env = Env { uniforms: &[((0, 0), &gain[..])], textures: &NoTextures };
//! let out = program.call(&[Value::vec4(0.1, 0.2, 0.3, 1.0)], &env).unwrap();
//! assert_eq!(out.as_vec4(), Some([0.2, 0.4, 0.6, 1.0]));
//! ```
//!
//! # How it runs
//!
//! The function becomes a flat list of register instructions (`instr.rs`) over one frame of
//! 32-bit words; a `match` loop runs them (`exec.rs`). WGSL has no recursion, so every function
//! owns a fixed region of the frame and every operand is a frame index fixed at compile time:
//! a call needs only a return-address slot (a function with texture or sampler parameters is
//! compiled, and owns a region, once per distinct set of globals they are bound to). A call
//! allocates nothing (frames are cached per thread, up to 8 programs alternating), looks
//! nothing up by name and never touches naga's arenas. While compiling: constant subexpressions are evaluated into the initial frame;
//! swizzles, member accesses and bitcasts alias their operand's words; a `Load` of a variable
//! reads it in place when no store can intervene before its last use (`alias.rs`); `x = a + b`
//! writes `x` directly; a comparison feeding a branch becomes one instruction.
//!
//! # Semantics
//!
//! Floats are f32 throughout, with Rust's f32 functions for the builtins. Where WGSL defines
//! results, they are WGSL's: integer `/` and `%` by zero (and `i32::MIN / -1`) give `e1` and 0;
//! integer arithmetic wraps; shift amounts are taken modulo 32; float→int conversions saturate
//! at the f32 values nearest the integer range (NaN gives 0); `round` rounds half to even;
//! `fract` is `x - floor(x)`; `sign(0.0)` is 0. Out-of-range dynamic indices clamp to the last
//! element (a behaviour WGSL's robustness allows). Private globals are reset at every call, as
//! every GPU invocation starts afresh. A call running more than [`LOOP_LIMIT`] loop iterations
//! in total fails with [`RuntimeError::LoopLimit`].
//!
//! Uniforms are read from the bytes the GPU's uniform buffer holds, by (group, binding), laid
//! out as naga lays them out (member offsets, array strides, 16-byte matrix columns except for
//! 2-row matrices). Textures go through [`Textures`]: `textureLoad` passes integer coordinates
//! (u32 coordinates past `i32::MAX` saturate to `i32::MAX`, i.e. stay outside the image),
//! `textureSampleLevel` passes the level through, `textureSampleBaseClampToEdge` clamps the
//! coordinates half a texel inside and samples level 0.
//!
//! # The subset
//!
//! Supported:
//! - types: `f32`, `i32`, `u32`, `bool`; `vecN` of those; `matCxR<f32>`; fixed-size arrays and
//!   structs, as values, variables, parameters, results and uniform contents;
//! - `const`s, `override`s with a default (the default is used), `var<private>` globals,
//!   `var<uniform>` globals, `texture_2d<f32>` and `sampler` globals, and `texture_2d<f32>` and
//!   `sampler` parameters of called functions (WGSL only passes a global, or the caller's own
//!   parameter, so each call binds them at compile time: a function is compiled once per
//!   distinct set of globals its handle parameters receive, and on a parameter every texture
//!   builtin behaves as on the global itself);
//! - every operator (matrix×vector, vector×matrix, matrix×matrix, scalar broadcasting), `select`,
//!   `all`, `any`, conversions and `bitcast`;
//! - builtins: `abs min max clamp saturate sign` (float and integer), `mix step smoothstep fma`,
//!   `sqrt inverseSqrt pow exp exp2 log log2`, all trigonometric and hyperbolic functions and
//!   their inverses, `atan2 radians degrees`, `floor ceil round fract trunc modf frexp ldexp`,
//!   `dot cross length distance normalize reflect refract faceForward`, `transpose
//!   determinant`, `countOneBits countLeadingZeros countTrailingZeros reverseBits firstLeadingBit
//!   firstTrailingBit extractBits insertBits`, `pack4x8snorm pack4x8unorm pack2x16snorm
//!   pack2x16unorm pack4xI8 pack4xU8 pack4xI8Clamp pack4xU8Clamp` and their `unpack`s;
//! - `textureLoad(t, coords, 0)`, `textureSampleLevel(t, s, uv, level)`,
//!   `textureSampleBaseClampToEdge(t, s, uv)`, `textureDimensions(t)` / `(t, 0)`;
//! - `if`, `switch` (with naga's fall-through for `case a, b:`), `loop` with `continuing` and
//!   `break if`, `for`, `while`, `break`, `continue`, `return`, assignments and compound
//!   assignments through any chain of members and (dynamic) indices, calls to user functions.
//!
//! Unsupported, a [`CompileError`] naming the construct at its span: `textureSample`,
//! `textureSampleBias` (implicit derivatives; use `textureSampleLevel`), `textureSampleGrad`,
//! `textureGather`, depth comparisons, texture offsets, texture arrays, cube/1D/3D/depth/
//! multisampled/integer/external/storage textures, `textureLoad` or `textureDimensions` at a
//! mip level other than a constant 0, `textureNumLevels`/`Layers`/`Samples`, `textureStore`,
//! `dpdx`/`dpdy`/`fwidth` (and their `Coarse`/`Fine` forms), `discard`, barriers, atomics,
//! storage buffers, workgroup variables, push constants, `arrayLength` and runtime-sized
//! arrays, `override`s without a default, pointer parameters, texture and sampler parameters
//! of the entry itself (a call passes only values), `f16`/`f64`/64-bit integers,
//! `quantizeToF16`, `pack2x16float`, `unpack2x16float`, `dot4I8Packed`/`dot4U8Packed`, subgroup
//! operations, ray queries.
//! Unsupported constructs in functions the entry never calls, and unused unsupported globals,
//! do not matter.
//!
//! # Speed
//!
//! `benches/call.rs` (`cargo bench -p mirage-wgsl`; `tests/native.rs` holds the results equal)
//! times calls against the same functions written in Rust. Measured when the crate was written,
//! best of 5 loops each, on a 2-core AMD EPYC VM shared with other builds (busy moments doubled
//! some timings):
//!
//! | function | interpreted | native Rust | ratio |
//! |---|---|---|---|
//! | sepia (3 `dot`s, `clamp`, `mix`, a uniform struct; `vec4` in and out) | 74–95 ns | 16–18 ns | 4.6–5.6× |
//! | 9-tap box filter (two nested `for` loops over `textureLoad`) | 450–520 ns | 28–40 ns | 13–17× |
//!
//! The native sepia reads its parameters from a Rust struct; the interpreted one decodes them
//! from the uniform bytes on every call. The native box filter calls the same `dyn Textures`.
//!
//! In machine instructions (stable across runs): a call of `fn f(c: vec4<f32>) -> vec4<f32>
//! { return c; }` costs about 480, sepia about 1,100, the box filter about 3,800. The fixed cost
//! of a call (argument and result conversion, the frame cache, entering the interpreter) is
//! about 40 ns; each instruction then costs 2–6 ns, about 10 machine instructions of which are
//! the dispatch. Sepia compiles to 11 instructions (the last one exits), each tap of the box
//! filter to 7.
mod alias;
mod compile;
mod env;
mod error;
mod exec;
mod expr;
mod instr;
mod layout;
mod math;
mod program;
mod stmt;
mod value;

pub use env::{Env, NoTextures, Textures};
pub use error::{CompileError, RuntimeError};
pub use naga;
pub use program::Program;
pub use value::{Components, ScalarType, Value, ValueType};

/// Loop iterations one call may run, all loops together: a runaway loop fails the pixel with
/// [`RuntimeError::LoopLimit`] instead of hanging the process.
pub const LOOP_LIMIT: u64 = 1 << 20;
