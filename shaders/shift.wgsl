// shift.wgsl: mirage_nodes::shift::shifted — the input moved by the subframe's image offset,
// bilinear with RgbaImage::bilinear's exact weights (four textureLoads, no sampler: a sampler's
// sub-texel weights come in 1/256 steps on lavapipe), clamped at the edges.

struct ShiftParams {
    // The subframe context's offset, in pixels.
    offset: vec2<f32>,
    _pad: vec2<f32>,
}

@group(0) @binding(0) var<uniform> shift_params: ShiftParams;
@group(0) @binding(1) var shift_input: texture_2d<f32>;

@fragment
fn fs_shift(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let size = textureDimensions(shift_input);
    let dims = vec2<f32>(size);
    // shifted(): the texture coordinate of the pixel centre moved back by the offset.
    let uv = (vec2<f32>(pixel_of(position)) + 0.5 - shift_params.offset) / dims;
    // RgbaImage::bilinear: texel space, the four neighbours clamped to the edge.
    let p = uv * dims - 0.5;
    let p0 = floor(p);
    let f = p - p0;
    let hi = vec2<f32>(size - vec2<u32>(1u));
    let lo = vec2<i32>(clamp(p0, vec2<f32>(0.0), hi));
    let up = vec2<i32>(clamp(p0 + 1.0, vec2<f32>(0.0), hi));
    let a = textureLoad(shift_input, lo, 0);
    let b = textureLoad(shift_input, vec2<i32>(up.x, lo.y), 0);
    let c = textureLoad(shift_input, vec2<i32>(lo.x, up.y), 0);
    let d = textureLoad(shift_input, up, 0);
    let top = lerp_texel(a, b, f.x);
    let bottom = lerp_texel(c, d, f.x);
    return round_to(TARGET_FORMAT_0, lerp_texel(top, bottom, f.y));
}
