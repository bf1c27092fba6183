// transparent.wgsl, compiled after raster.wgsl and shade.wgsl's pixel library, is TransparentPass
// (crates/mirage-nodes/src/transparent): raster.wgsl's vertex stage and G-buffer values of each
// fragment, shaded by Shade's formula (shade_pixel); the pipeline's blend state blends the result
// onto the target, which the hardware stores in its format.

@group(1) @binding(0) var<uniform> shade_params: ShadeParams;
// The background's depth (a Raster's; NDC depth in x), when `transparent_has_depth` is 1.
@group(1) @binding(1) var transparent_depth: texture_2d<f32>;

override transparent_has_depth: u32 = 0u;
// 1 for an 8-bit target, blended in an f32 scratch target: the source clamped to [0, 1] (NaN to
// 0) as a fixed-point target's blend clamps it.
override transparent_clamp: u32 = 0u;

// The depth test LESS against the background, without a depth write: the CPU's test in the same
// value (the fragment's interpolated NDC depth against the stored one).
@fragment
fn fs_transparent(in: RasterVaryings, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    if transparent_has_depth == 1u && !(in.clip.z < textureLoad(transparent_depth, pixel_of(in.clip), 0).x) {
        discard;
    }
    let g = raster_gbuffer(in, front_facing);
    let c = shade_pixel(vec2<i32>(0), g.depth, g.position, g.normal, g.albedo, g.material);
    if transparent_clamp == 1u {
        return select(clamp(c, vec4<f32>(0.0), vec4<f32>(1.0)), vec4<f32>(0.0), c != c);
    }
    return c;
}
