// env_mip.wgsl: the next mip level of an environment map (mirage_core::envmap::EnvImage::half):
// each texel the mean of the 2 × 2 texels of the level above it covers, summed row by row.

@group(0) @binding(1) var mip_source: texture_2d<f32>;

@fragment
fn fs_env_mip(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position) * 2;
    let a = textureLoad(mip_source, p, 0);
    let b = textureLoad(mip_source, p + vec2<i32>(1, 0), 0);
    let c = textureLoad(mip_source, p + vec2<i32>(0, 1), 0);
    let d = textureLoad(mip_source, p + vec2<i32>(1, 1), 0);
    return (((a + b) + c) + d) * 0.25;
}
