// transparent_round.wgsl: TransparentPass's rounding of an Rgba32Float scratch target to the
// levels of the node's 8-bit target after each object (common.wgsl's `round_to`, as the CPU's
// PixelFormat::quantize_pixel), so that hardware blending in f32 followed by it is the 8-bit
// sequence of blends the CPU computes.

override transparent_round_format: u32 = 0u;

@group(0) @binding(1) var round_input: texture_2d<f32>;

@fragment
fn fs_round(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return round_to(transparent_round_format, textureLoad(round_input, pixel_of(position), 0));
}
