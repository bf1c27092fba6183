//! Helpers shared by the integration tests: parse, validate, compile, call.
#![allow(dead_code)]

use mirage_wgsl::{CompileError, Env, Program, Value};

pub fn module(src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    (module, info)
}

pub fn compile(src: &str, entry: &str) -> Result<Program, CompileError> {
    let (module, info) = module(src);
    Program::new(&module, &info, entry)
}

pub fn program(src: &str, entry: &str) -> Program {
    compile(src, entry).unwrap_or_else(|e| panic!("{e} at {:?}", e.span.location(src)))
}

/// Calls `entry` with no uniforms and no textures.
pub fn call(src: &str, entry: &str, args: &[Value]) -> Value {
    program(src, entry).call(args, &Env::EMPTY).unwrap()
}

pub fn f32_of(v: Value) -> f32 {
    v.as_f32().unwrap_or_else(|| panic!("not an f32: {v:?}"))
}

pub fn vec_of(v: &Value) -> Vec<f32> {
    v.as_f32s()
        .unwrap_or_else(|| panic!("not a float vector: {v:?}"))
        .to_vec()
}

pub fn assert_close(got: f32, want: f32) {
    let tolerance = 1e-6 * want.abs().max(1.0);
    assert!((got - want).abs() <= tolerance, "got {got}, want {want}");
}

pub fn assert_all_close(got: &[f32], want: &[f32]) {
    assert_eq!(got.len(), want.len(), "got {got:?}, want {want:?}");
    for (g, w) in got.iter().zip(want) {
        let tolerance = 1e-6 * w.abs().max(1.0);
        assert!((g - w).abs() <= tolerance, "got {got:?}, want {want:?}");
    }
}

/// The 1-based line and column of an error.
pub fn line_col(err: &CompileError, src: &str) -> (u32, u32) {
    assert!(err.span.is_defined(), "{err}: undefined span");
    let loc = err.span.location(src);
    (loc.line_number, loc.line_position)
}

/// The 1-based line and column where `needle` first occurs in `src`.
pub fn position_of(src: &str, needle: &str) -> (u32, u32) {
    let offset = src
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the source"));
    let before = &src[..offset];
    let line = before.matches('\n').count() as u32 + 1;
    let column = (offset - before.rfind('\n').map_or(0, |p| p + 1)) as u32 + 1;
    (line, column)
}
