// What mirage adds to a WGSL-only node's file (after common.wgsl and the file itself, so the
// file's lines keep their numbers): helpers the node may call. Its `Params` struct, the
// uniform `params`, the input textures and the fragment entry point are generated after this.

// The bilinear lookup of `t` at `uv` ∈ [0, 1]² (texel centres at (i + ½)/size, clamped to the
// edge), as mirage_core's Image::bilinear: in WGSL, so that both backends run this one source
// (the GPU's samplers filter with fewer bits, and f32 textures need not be filterable).
fn sample_bilinear(t: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t));
    let p = uv * vec2<f32>(size) - 0.5;
    let p0 = floor(p);
    let f = p - p0;
    let lo = clamp(vec2<i32>(p0), vec2<i32>(0), size - 1);
    let hi = clamp(vec2<i32>(p0) + 1, vec2<i32>(0), size - 1);
    let top = lerp_texel(textureLoad(t, lo, 0), textureLoad(t, vec2<i32>(hi.x, lo.y), 0), f.x);
    let bottom = lerp_texel(textureLoad(t, vec2<i32>(lo.x, hi.y), 0), textureLoad(t, hi, 0), f.x);
    return lerp_texel(top, bottom, f.y);
}
