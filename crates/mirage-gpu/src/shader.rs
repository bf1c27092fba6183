//! WGSL modules: every technique file is compiled after `shaders/common.wgsl`.

/// The shared prelude: the full-screen triangle and the colour helpers that mirror mirage-core.
pub const COMMON_WGSL: &str = include_str!("../../../shaders/common.wgsl");

/// The module source of a technique: `common.wgsl` followed by the technique's own file.
pub fn shader_source(technique: &str) -> String {
    let mut s = String::with_capacity(COMMON_WGSL.len() + technique.len() + 1);
    s.push_str(COMMON_WGSL);
    s.push('\n');
    s.push_str(technique);
    s
}
