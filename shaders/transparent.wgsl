// transparent.wgsl, compiled after raster.wgsl and shade.wgsl's pixel library, is TransparentPass
// (crates/mirage-nodes/src/transparent): raster.wgsl's vertex stage and G-buffer values of each
// fragment, shaded by Shade's formula (shade_pixel); the pipeline's blend state blends the result
// onto the target, which the hardware stores in its format.

@group(1) @binding(0) var<uniform> shade_params: ShadeParams;
// The background's depth (a Raster's; NDC depth in x), when `transparent_has_depth` is 1.
@group(1) @binding(1) var transparent_depth: texture_2d<f32>;
// Depth peeling: the layer peeled before (its NDC depth in x; −1 before the first).
@group(1) @binding(2) var transparent_previous: texture_2d<f32>;

override transparent_has_depth: u32 = 0u;
// 1 for an 8-bit target, blended in an f32 scratch target: the source clamped to [0, 1] (NaN to
// 0) as a fixed-point target's blend clamps it.
override transparent_clamp: u32 = 0u;

// The depth test LESS against the background, without a depth write: the CPU's test in the same
// value (the fragment's interpolated NDC depth against the stored one).
fn transparent_in_front(in: RasterVaryings) -> bool {
    return transparent_has_depth == 0u || in.clip.z < textureLoad(transparent_depth, pixel_of(in.clip), 0).x;
}

// The fragment shaded (Shade's formula on its G-buffer values), with the G-buffer's depth texel
// (NDC depth, eye depth, distance, 1).
struct TransparentShaded {
    color: vec4<f32>,
    depth: vec4<f32>,
}

fn transparent_shaded(in: RasterVaryings, front_facing: bool) -> TransparentShaded {
    let g = raster_gbuffer(in, front_facing);
    return TransparentShaded(shade_pixel(vec2<i32>(0), g.depth, g.position, g.normal, g.albedo, g.material), g.depth);
}

@fragment
fn fs_transparent(in: RasterVaryings, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    if !transparent_in_front(in) {
        discard;
    }
    let c = transparent_shaded(in, front_facing).color;
    if transparent_clamp == 1u {
        return select(clamp(c, vec4<f32>(0.0), vec4<f32>(1.0)), vec4<f32>(0.0), c != c);
    }
    return c;
}

// Depth peeling: the nearest fragment behind the previous layer (the depth attachment keeps the
// nearest), its colour and its NDC depth.
struct PeelLayer {
    @location(0) color: vec4<f32>,
    @location(1) depth: vec4<f32>,
}

@fragment
fn fs_peel(in: RasterVaryings, @builtin(front_facing) front_facing: bool) -> PeelLayer {
    if !transparent_in_front(in) || !(in.clip.z > textureLoad(transparent_previous, pixel_of(in.clip), 0).x) {
        discard;
    }
    return PeelLayer(transparent_shaded(in, front_facing).color, vec4<f32>(in.clip.z, 0.0, 0.0, 1.0));
}

// mirage_core::blend::oit_weight: McGuire and Bavoil's equation (7).
fn oit_weight(z: f32, alpha: f32) -> f32 {
    let a = z / 5.0;
    let b = z / 200.0;
    let b3 = b * b * b;
    return alpha * clamp(10.0 / (1e-5 + a * a + b3 * b3), 1e-2, 3e3);
}

// Weighted blended OIT: (c·w, α·w) summed by the target's One + One blend, α for the revealage
// target's Zero + OneMinusSrc blend.
struct WeightedSums {
    @location(0) accum: vec4<f32>,
    @location(1) revealage: vec4<f32>,
}

@fragment
fn fs_weighted(in: RasterVaryings, @builtin(front_facing) front_facing: bool) -> WeightedSums {
    if !transparent_in_front(in) {
        discard;
    }
    let s = transparent_shaded(in, front_facing);
    let c = s.color;
    let w = oit_weight(s.depth.y, c.w);
    return WeightedSums(vec4<f32>(c.x * w, c.y * w, c.z * w, c.w * w), vec4<f32>(c.w));
}
