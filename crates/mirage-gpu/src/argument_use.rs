//! Whether a WGSL function reads one of its arguments, from naga's analysis of the module: a
//! fused pass's background is the same at every pixel when its chain never reads the pixel it is
//! given, and is then computed once per frame instead of at every empty pixel (fused.rs).

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::{Block, Expression, Function, Handle, Module, Statement};

/// Whether `function` of the WGSL module `source` reads its argument `arg`, itself or through a
/// function it hands it to. Conservative: `true` where naga cannot say (the module does not
/// parse or validate, or has no such function).
pub(crate) fn reads_argument(source: &str, function: &str, arg: u32) -> bool {
    let Ok(module) = naga::front::wgsl::parse_str(source) else { return true };
    let Ok(info) = Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&module) else { return true };
    match module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(function)) {
        Some((handle, _)) => reads(&module, &info, handle, arg),
        None => true,
    }
}

/// An argument is read where its expression is used for anything but an argument of a call, or
/// where a callee reads the parameter it is handed as.
fn reads(module: &Module, info: &ModuleInfo, handle: Handle<Function>, arg: u32) -> bool {
    let f = &module.functions[handle];
    let Some((expr, _)) = f.expressions.iter().find(|(_, e)| matches!(e, Expression::FunctionArgument(i) if *i == arg)) else {
        return false;
    };
    let mut handed = Vec::new();
    handed_to(&f.body, expr, &mut handed);
    info[handle][expr].ref_count > handed.len() || handed.iter().any(|&(callee, i)| reads(module, info, callee, i))
}

/// Every (callee, parameter) that `block` hands `expr` to.
fn handed_to(block: &Block, expr: Handle<Expression>, out: &mut Vec<(Handle<Function>, u32)>) {
    for statement in block.iter() {
        match statement {
            Statement::Call { function, arguments, .. } => {
                out.extend(arguments.iter().enumerate().filter(|(_, a)| **a == expr).map(|(i, _)| (*function, i as u32)));
            }
            Statement::Block(b) => handed_to(b, expr, out),
            Statement::If { accept, reject, .. } => {
                handed_to(accept, expr, out);
                handed_to(reject, expr, out);
            }
            Statement::Switch { cases, .. } => cases.iter().for_each(|c| handed_to(&c.body, expr, out)),
            Statement::Loop { body, continuing, .. } => {
                handed_to(body, expr, out);
                handed_to(continuing, expr, out);
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::reads_argument;

    const MODULE: &str = "
        @group(0) @binding(0) var image: texture_2d<f32>;
        fn ignores(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> { return c * 2.0; }
        fn loads(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> { return c + textureLoad(image, px, 0); }
        fn branches(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> {
            var v = c;
            if c.x > 0.5 { v = v * f32(px.x); }
            return v;
        }
        fn passes_on(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> { return ignores(px, c) + ignores(vec2<i32>(0), c); }
        fn passes_to_reader(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> { return ignores(px, c) + branches(px, c); }
        fn swaps(c: vec4<f32>, px: vec2<i32>) -> vec4<f32> { return loads(px, c); }
    ";

    #[test]
    fn an_argument_is_read_where_it_reaches_a_value() {
        assert!(!reads_argument(MODULE, "ignores", 0));
        assert!(reads_argument(MODULE, "ignores", 1));
        assert!(reads_argument(MODULE, "loads", 0));
        assert!(reads_argument(MODULE, "branches", 0), "read inside a branch");
        assert!(!reads_argument(MODULE, "passes_on", 0), "handed only to a function that ignores it");
        assert!(reads_argument(MODULE, "passes_to_reader", 0), "handed to one that reads it");
        assert!(reads_argument(MODULE, "swaps", 1), "handed on as another parameter that is read");
        assert!(reads_argument(MODULE, "swaps", 0), "c, read by the callee");
    }

    #[test]
    fn what_naga_cannot_analyse_counts_as_read() {
        assert!(reads_argument(MODULE, "no_such_function", 0));
        assert!(reads_argument("fn broken(", "broken", 0));
        assert!(reads_argument("fn f(x: i32) -> i32 { return y; }", "f", 0), "does not validate");
    }
}
