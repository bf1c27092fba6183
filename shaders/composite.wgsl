// composite.wgsl: mirage_core::composite::{mix, over} on premultiplied colour: the pixel
// functions of the pixel nodes `Mix` and `Over`, one section each (mirage declares each one's
// `params` and the pass around it).

// @pixel-library mix
// a·(1 − t) + b·t, as mirage-core writes it (not a + (b − a)·t, which loses b when a is huge).
fn mix_pixel(px: vec2<i32>, a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return a * (1.0 - params.t) + b * params.t;
}
// @end-pixel-library

// @pixel-library over
// src + dst·(1 − src.a).
fn over_pixel(px: vec2<i32>, src: vec4<f32>, dst: vec4<f32>) -> vec4<f32> {
    return src + dst * (1.0 - src.a);
}
// @end-pixel-library
