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

/// The bindings of a standalone pixel pass ([`FullscreenPass`](crate::FullscreenPass)'s
/// convention): the uniform `params` of type `params_ty` at binding 0, then one
/// `texture_2d<f32>` per name at 1, 2, …
pub fn pixel_pass_bindings(params_ty: &str, textures: &[String]) -> String {
    let mut s = format!("@group(0) @binding(0) var<uniform> params: {params_ty};\n");
    for (i, name) in textures.iter().enumerate() {
        s.push_str(&format!("@group(0) @binding({}) var {name}: texture_2d<f32>;\n", i + 1));
    }
    s
}

/// The fragment entry point `fragment` of a standalone pixel pass: `function(px, args…)` at the
/// fragment's pixel, rounded to the target's format; each argument a texture loaded there.
pub fn pixel_pass_entry(fragment: &str, function: &str, loaded: &[String]) -> String {
    let args: String = loaded.iter().map(|t| format!(", textureLoad({t}, px, 0)")).collect();
    format!("@fragment\nfn {fragment}(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {{\n    let px = pixel_of(position);\n    return round_to(TARGET_FORMAT_0, {function}(px{args}));\n}}\n")
}
