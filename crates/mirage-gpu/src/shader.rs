//! WGSL modules: every technique file is compiled after `shaders/common.wgsl`.

/// The shared prelude: the full-screen triangle and the colour helpers that mirror mirage-core.
pub const COMMON_WGSL: &str = include_str!("../../../shaders/common.wgsl");

/// The code common.wgsl's `round_to` and `decode` take for a format's precision: 0 f32, 1 f16,
/// 2 8-bit UNORM (the channels a format lacks are the texture's business).
pub fn format_code(format: mirage_core::PixelFormat) -> u32 {
    use mirage_core::format::Precision;
    match format.precision() {
        Precision::F32 => 0,
        Precision::F16 => 1,
        Precision::Unorm8 => 2,
    }
}

/// The module source of a technique: `common.wgsl` followed by the technique's own file.
pub fn shader_source(technique: &str) -> String {
    let mut s = String::with_capacity(COMMON_WGSL.len() + technique.len() + 1);
    s.push_str(COMMON_WGSL);
    s.push('\n');
    s.push_str(technique);
    s
}
