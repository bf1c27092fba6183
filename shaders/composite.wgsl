// composite.wgsl: mirage_core::composite::{mix, over} on premultiplied colour.

struct MixParams {
    t: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> mix_params: MixParams;
@group(0) @binding(1) var input0: texture_2d<f32>;
@group(0) @binding(2) var input1: texture_2d<f32>;

// a·(1 − t) + b·t, as mirage-core writes it (not a + (b − a)·t, which loses b when a is huge).
@fragment
fn fs_mix(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    let a = textureLoad(input0, p, 0);
    let b = textureLoad(input1, p, 0);
    return a * (1.0 - mix_params.t) + b * mix_params.t;
}

// src + dst·(1 − src.a); input0 is src, input1 dst. No uniforms.
@fragment
fn fs_over(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    let src = textureLoad(input0, p, 0);
    let dst = textureLoad(input1, p, 0);
    return src + dst * (1.0 - src.a);
}
