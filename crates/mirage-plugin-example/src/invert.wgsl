// invert.wgsl: mirrors mirage_plugin_example::inverted. The pixel library (between the
// markers) is what a fused GPU pass includes; the standalone pass below calls the same function.

// @pixel-library invert
struct InvertParams {
    amount: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// mirage_core::composite::mix, as the CPU side calls it: a·(1 − t) + b·t.
fn invert_pixel(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> {
    let inv = vec4<f32>(vec3<f32>(c.a) - c.rgb, c.a);
    return c * (1.0 - invert_params.amount) + inv * invert_params.amount;
}
// @end-pixel-library

@group(0) @binding(0) var<uniform> invert_params: InvertParams;
@group(0) @binding(1) var input0: texture_2d<f32>;

// Rounded to the output's format as the CPU stores it (common.wgsl).
@fragment
fn fs_invert(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    return round_to(TARGET_FORMAT_0, invert_pixel(px, textureLoad(input0, px, 0)));
}
