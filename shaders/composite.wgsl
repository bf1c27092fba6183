// composite.wgsl: mirage_core::composite::{mix, over} on premultiplied colour. The pixel
// library above the end marker reads its parameters from `mix_params` (see fog.wgsl).

// @pixel-library mix
struct MixParams {
    t: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// a·(1 − t) + b·t, as mirage-core writes it (not a + (b − a)·t, which loses b when a is huge).
fn mix_pixel(px: vec2<i32>, a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return a * (1.0 - mix_params.t) + b * mix_params.t;
}

// @end-pixel-library

// @pixel-library over
// src + dst·(1 − src.a). No parameters.
fn over_pixel(px: vec2<i32>, src: vec4<f32>, dst: vec4<f32>) -> vec4<f32> {
    return src + dst * (1.0 - src.a);
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> mix_params: MixParams;
@group(0) @binding(1) var input0: texture_2d<f32>;
@group(0) @binding(2) var input1: texture_2d<f32>;

@fragment
fn fs_mix(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    return round_to(TARGET_FORMAT_0, mix_pixel(p, textureLoad(input0, p, 0), textureLoad(input1, p, 0)));
}

// input0 is src, input1 dst.
@fragment
fn fs_over(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    return round_to(TARGET_FORMAT_0, over_pixel(p, textureLoad(input0, p, 0), textureLoad(input1, p, 0)));
}
