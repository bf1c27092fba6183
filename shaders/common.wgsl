// common.wgsl: the prelude of every technique module (mirage-gpu's `shader_source` puts it
// first). It mirrors mirage-core: keep the constants identical to color.rs.
//
// Binding convention of a full-screen pass (mirage_gpu::FullscreenPass):
//   @group(0) @binding(0)      the node's uniform block, when it has one
//   @group(0) @binding(1 + i)  input i, a texture_2d<f32> read with textureLoad at the pixel
// Every resource has the plan's size, so the fragment's pixel is the texel to read.

// A triangle that covers the whole target: (-1,-1), (3,-1), (-1,3) in clip space.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// The integer pixel (x, y) of a fragment, row 0 at the top (pixel centres are at +0.5).
fn pixel_of(position: vec4<f32>) -> vec2<i32> {
    return vec2<i32>(floor(position.xy));
}

// IEC 61966-2-1 sRGB encode of one linear channel (mirage_core::color::srgb_encode).
fn srgb_encode(c: f32) -> f32 {
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

// Inverse of srgb_encode (mirage_core::color::srgb_decode).
fn srgb_decode(c: f32) -> f32 {
    if c <= 0.04045 {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

fn premultiply(p: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(p.rgb * p.a, p.a);
}

// Straight alpha from premultiplied; a fully transparent pixel becomes transparent black.
fn unpremultiply(p: vec4<f32>) -> vec4<f32> {
    if p.a > 0.0 {
        return vec4<f32>(p.rgb / p.a, p.a);
    }
    return vec4<f32>(0.0);
}
