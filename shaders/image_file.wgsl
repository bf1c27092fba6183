// image_file.wgsl: copies the decoded image (uploaded once as Rgba32Float) into the output,
// rounded to its format as the CPU stores it (common.wgsl's `round_to`).

@group(0) @binding(1) var image_source: texture_2d<f32>;

@fragment
fn fs_copy(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return round_to(TARGET_FORMAT_0, textureLoad(image_source, pixel_of(position), 0));
}
