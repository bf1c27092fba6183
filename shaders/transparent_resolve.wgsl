// transparent_resolve.wgsl, compiled after blend.wgsl's pixel library, is TransparentPass's
// full-screen passes after the objects are drawn: a depth-peeled layer blended over what lies
// behind it by the blend equation (the layers back to front, each rounded to the target's
// format), and weighted blended OIT's resolve (mirage_core::blend::oit_resolve).

@group(0) @binding(0) var<uniform> blend_params: BlendParams;
@group(0) @binding(1) var resolve_a: texture_2d<f32>;
@group(0) @binding(2) var resolve_b: texture_2d<f32>;
@group(0) @binding(3) var resolve_c: texture_2d<f32>;

// a: the layer's colour, b: its depth (1 where the layer has no fragment), c: what lies behind.
@fragment
fn fs_peel_composite(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    let behind = textureLoad(resolve_c, p, 0);
    if !(textureLoad(resolve_b, p, 0).x < 1.0) {
        return round_to(TARGET_FORMAT_0, behind);
    }
    return round_to(TARGET_FORMAT_0, blend_pixel(p, textureLoad(resolve_a, p, 0), behind));
}

// a: Σ (c·w, α·w), b: the revealage (x), c: the background.
@fragment
fn fs_oit_resolve(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    let accum = textureLoad(resolve_a, p, 0);
    let r = textureLoad(resolve_b, p, 0).x;
    let bg = textureLoad(resolve_c, p, 0);
    let k = (1.0 - r) / max(accum.w, 1e-5);
    return round_to(TARGET_FORMAT_0, vec4<f32>(accum.x * k + bg.x * r, accum.y * k + bg.y * r, accum.z * k + bg.z * r, (1.0 - r) + bg.w * r));
}
